//! The sweep scatter: every candidate in the (wp, wv) plane coloured by its success-only mean
//! Reward (or its success rate, or the paper-strict Reward), candidates that failed somewhere
//! marked, those without a colour drawn as failures, the winner ringed and a reference point (the
//! HJB weights) squared, with a colour bar.

use super::frame::{
    fmt_num, frame, legend, mesh, save, text_style, xy_chart, DrawResult, Glyph, StaticFigure,
    LEGEND_W,
};
use super::inputs::{ScatterColour, Sweep, SweepPoint};
use super::options::Page;
use super::style::{self, size};
use super::SWEEP;
use crate::error::Result;
use crate::model::Weights;
use crate::tune::score::{ranking, CandidateStats};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Writes `sweep_scatter.{svg,png}` (and `.pdf` when `page` asks) into `dir`.
pub fn sweep_scatter(dir: &Path, s: &Sweep, page: &Page) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    save(&Scatter(s), &dir.join(SWEEP), page)
}

/// Draws `sweep_scatter.{svg,png}` into `dir` from a tuner's candidate statistics, coloured by
/// `colour`; the winner (ranking order) ringed and the HJB weights (2, 4) marked when the sweep's
/// wc is theirs (0.5). Returns the files written.
pub fn sweep_scatter_of(
    dir: &Path,
    stats: &[CandidateStats],
    title: &str,
    colour: ScatterColour,
    page: &Page,
) -> Result<Vec<PathBuf>> {
    let points: Vec<SweepPoint> = stats
        .iter()
        .map(|s| SweepPoint {
            wp: s.weights.wp,
            wv: s.weights.wv,
            success_rate: s.success_rate(),
            reward_success: s.mean_reward_success,
            reward_strict: s.mean_reward,
            collided: s.collided > 0,
        })
        .collect();
    let winner = ranking(stats).first().copied();
    let hjb = Weights::OPTIMAL;
    let reference =
        stats
            .iter()
            .any(|s| s.weights.wc == hjb.wc)
            .then_some((hjb.wp, hjb.wv, "HJB (2, 4, 0.5)"));
    sweep_scatter(
        dir,
        &Sweep {
            points: &points,
            winner,
            reference,
            title,
            colour,
        },
        page,
    )
}

struct Scatter<'a>(&'a Sweep<'a>);

impl StaticFigure for Scatter<'_> {
    const SIZE: (u32, u32) = (1100, 900);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let s = self.0;
        let values: Vec<f64> = s.points.iter().filter_map(|p| s.colour.value(p)).collect();
        let (rmin, rmax) = values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| {
                (a.min(r), b.max(r))
            });
        let all = s.points.iter().filter(|p| p.success_rate >= 1.0).count();
        let some = s
            .points
            .iter()
            .filter(|p| p.success_rate > 0.0 && p.success_rate < 1.0)
            .count();
        let none = s.points.len() - all - some;
        let subtitle = format!(
            "{} candidates: {all} arrived on every field, {some} on some, {none} on none",
            s.points.len()
        );
        let (plot, leg) = frame(root, s.title, &subtitle, LEGEND_W)?;
        draw_points(&plot, s, (rmin, rmax))?;
        let below = legend(&leg, "Legend", &legend_rows(s))?;
        if !values.is_empty() {
            colour_bar(&leg, below, (rmin, rmax), s.colour)?;
        }
        Ok(())
    }
}

/// The chart: failures, then the successful candidates coloured within `(rmin, rmax)`, the
/// reference square and the winner's ring.
fn draw_points<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    s: &Sweep,
    (rmin, rmax): (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let refpt = s.reference.map(|r| (r.0, r.1));
    for p in s.points.iter().map(|p| (p.wp, p.wv)).chain(refpt) {
        lo = [lo[0].min(p.0), lo[1].min(p.1)];
        hi = [hi[0].max(p.0), hi[1].max(p.1)];
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let pad = |a: usize| ((hi[a] - lo[a]) * 0.05).max(0.1);
    let (px, py) = (pad(0), pad(1));
    let mut chart = xy_chart(plot, (lo[0] - px)..(hi[0] + px), (lo[1] - py)..(hi[1] + py))?;
    mesh(&mut chart, size::TICK, size::AXIS)
        .x_desc("position weight wp")
        .y_desc("velocity weight wv")
        .draw()?;
    let frac = |r: f64| {
        if rmax > rmin {
            (r - rmin) / (rmax - rmin)
        } else {
            1.0
        }
    };
    let value = |p: &SweepPoint| s.colour.value(p);
    // Candidates without a value first, so the coloured ones are drawn on top of them.
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| value(p).is_none() && !p.collided)
            .map(|p| Circle::new((p.wp, p.wv), 6, style::FAILED.stroke_width(2))),
    )?;
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| value(p).is_none() && p.collided)
            .map(|p| Cross::new((p.wp, p.wv), 6, style::CONTACT.stroke_width(2))),
    )?;
    // A coloured candidate that failed somewhere gets a thin dark outline (in the success-rate
    // mode its colour says so already).
    let partial = |p: &SweepPoint| s.colour != ScatterColour::SuccessRate && p.success_rate < 1.0;
    chart.draw_series(s.points.iter().filter_map(|p| {
        value(p).map(|v| Circle::new((p.wp, p.wv), 7, style::sequential(frac(v)).filled()))
    }))?;
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| value(p).is_some() && partial(p))
            .map(|p| Circle::new((p.wp, p.wv), 7, style::PARTIAL.stroke_width(2))),
    )?;
    // Names go to the legend: in-plot labels of nearby points would overlap.
    if let Some((x, y, _)) = s.reference {
        chart.draw_series(std::iter::once(
            EmptyElement::at((x, y)) + Rectangle::new([(-9, -9), (9, 9)], BLACK.stroke_width(3)),
        ))?;
    }
    if let Some(w) = s.winner_index() {
        let p = s.points[w];
        chart.draw_series(std::iter::once(Circle::new(
            (p.wp, p.wv),
            15,
            BLACK.stroke_width(3),
        )))?;
    }
    Ok(())
}

/// The marker kinds, then the winner's and the reference's weights.
fn legend_rows(s: &Sweep) -> Vec<(Glyph, String)> {
    let mut rows = vec![(
        Glyph::Disc(style::sequential(0.75)),
        s.colour.label().to_string(),
    )];
    if s.colour != ScatterColour::SuccessRate {
        rows.push((Glyph::Ring(style::PARTIAL), "failed on some field".into()));
    }
    let none = match s.colour {
        ScatterColour::StrictReward => "failed somewhere",
        _ => "arrived nowhere",
    };
    rows.push((Glyph::Cross(style::CONTACT), format!("{none}, collided")));
    rows.push((Glyph::Ring(style::FAILED), format!("{none}, no collision")));
    if let Some(w) = s.winner_index() {
        let p = s.points[w];
        rows.push((Glyph::Ring(BLACK), "winner".into()));
        rows.push((
            Glyph::Note,
            format!("wp = {}, wv = {}", fmt_num(p.wp), fmt_num(p.wv)),
        ));
        rows.push((
            Glyph::Note,
            format!("success {:.0} %", 100.0 * p.success_rate),
        ));
        if p.reward_success.is_finite() {
            rows.push((
                Glyph::Note,
                format!("Reward {:.3} (successes)", p.reward_success),
            ));
        }
    }
    if let Some((x, y, label)) = s.reference {
        rows.push((Glyph::SquareOutline, label.to_string()));
        rows.push((
            Glyph::Note,
            format!("wp = {}, wv = {}", fmt_num(x), fmt_num(y)),
        ));
    }
    rows
}

/// The colour bar of the coloured value from `rmin` (bottom) to `rmax` (top), `below` the
/// legend rows.
fn colour_bar<DB: DrawingBackend>(
    leg: &DrawingArea<DB, Shift>,
    below: i32,
    (rmin, rmax): (f64, f64),
    colour: ScatterColour,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let top = below + 34;
    let (bh, bx) = (260, 24);
    for q in 0..bh {
        let c = style::sequential(1.0 - q as f64 / (bh - 1) as f64);
        leg.draw(&Rectangle::new(
            [(bx, top + q), (bx + 26, top + q + 1)],
            c.filled(),
        ))?;
    }
    leg.draw(&Rectangle::new(
        [(bx, top), (bx + 26, top + bh)],
        BLACK.stroke_width(1),
    ))?;
    let lab = |r: f64| format!("{r:.3}");
    let st = text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center));
    leg.draw(&Text::new(
        format!("{} (best)", lab(rmax)),
        (bx + 36, top),
        st.clone(),
    ))?;
    leg.draw(&Text::new(lab(rmin), (bx + 36, top + bh), st))?;
    leg.draw(&Text::new(
        colour.label().to_string(),
        (bx, top - 22),
        text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center)),
    ))?;
    Ok(())
}
