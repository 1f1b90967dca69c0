//! The sweep scatter: every candidate in the (wp, wv) plane coloured by its success-only mean
//! Reward (or its success rate, or the paper-strict Reward), candidates that failed somewhere
//! marked, those without a colour drawn as failures, the winner ringed and a reference point (the
//! HJB weights) squared, with a colour bar.

use super::frame::{
    axis_descs, fmt_num, frame, log_tick, mesh_with, on_axis, save, text_style, tick, xy_chart,
    DrawResult, Glyph, StaticFigure,
};
use super::inputs::{ScatterColour, Sweep, SweepPoint};
use super::layout::{text_width, Ctx, Fit, Legend};
use super::options::Axis;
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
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
        let framed = frame(
            root,
            ctx,
            s.title,
            &subtitle,
            &Legend::new("", legend_rows(s)),
            Fit::Area,
        )?;
        if values.is_empty() {
            draw_points(&framed.plot, s, (rmin, rmax), ctx)?;
        } else {
            let bar_w = colour_bar_width((rmin, rmax));
            let (w, _) = framed.plot.dim_in_pixel();
            let (plot, bar) = framed.plot.split_horizontally(w.saturating_sub(bar_w));
            draw_points(&plot, s, (rmin, rmax), ctx)?;
            colour_bar(&bar, (rmin, rmax), s.colour)?;
        }
        framed.draw_legend()?;
        Ok(())
    }
}

/// The chart: failures, then the successful candidates coloured within `(rmin, rmax)`, the
/// reference square and the winner's ring.
fn draw_points<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    s: &Sweep,
    (rmin, rmax): (f64, f64),
    ctx: &Ctx,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (lx, ly) = (ctx.log(Axis::X, false), ctx.log(Axis::Y, false));
    // Every point in axis units (log10 of the weight on a log axis).
    let at = |wp: f64, wv: f64| (on_axis(lx, wp), on_axis(ly, wv));
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let refpt = s.reference.map(|r| (r.0, r.1));
    for p in s.points.iter().map(|p| (p.wp, p.wv)).chain(refpt) {
        let p = at(p.0, p.1);
        if p.0.is_finite() && p.1.is_finite() {
            lo = [lo[0].min(p.0), lo[1].min(p.1)];
            hi = [hi[0].max(p.0), hi[1].max(p.1)];
        }
    }
    if !lo[0].is_finite() {
        lo = [0.0, 0.0];
        hi = [1.0, 1.0];
    }
    let pad = |a: usize| ((hi[a] - lo[a]) * 0.05).max(if [lx, ly][a] { 0.02 } else { 0.1 });
    let (px, py) = (pad(0), pad(1));
    let range = |a: usize, axis: Axis, log: bool, p: f64| {
        ctx.limits(axis).map_or((lo[a] - p)..(hi[a] + p), |r| {
            on_axis(log, r.start)..on_axis(log, r.end)
        })
    };
    let mut chart = xy_chart(plot, range(0, Axis::X, lx, px), range(1, Axis::Y, ly, py))?;
    let fmt = |log: bool| -> &'static dyn Fn(&f64) -> String {
        if log {
            &log_tick
        } else {
            &tick
        }
    };
    let (xd, yd) = axis_descs(
        &chart,
        ("position weight wp", "wp"),
        ("velocity weight wv", "wv"),
    );
    mesh_with(&mut chart, size::TICK, size::AXIS, fmt(lx), fmt(ly))
        .x_desc(xd)
        .y_desc(yd)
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
            .map(|p| Circle::new(at(p.wp, p.wv), 6, style::FAILED.stroke_width(2))),
    )?;
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| value(p).is_none() && p.collided)
            .map(|p| Cross::new(at(p.wp, p.wv), 6, style::CONTACT.stroke_width(2))),
    )?;
    // A coloured candidate that failed somewhere gets a thin dark outline (in the success-rate
    // mode its colour says so already).
    let partial = |p: &SweepPoint| s.colour != ScatterColour::SuccessRate && p.success_rate < 1.0;
    chart.draw_series(s.points.iter().filter_map(|p| {
        value(p).map(|v| Circle::new(at(p.wp, p.wv), 7, style::sequential(frac(v)).filled()))
    }))?;
    chart.draw_series(
        s.points
            .iter()
            .filter(|p| value(p).is_some() && partial(p))
            .map(|p| Circle::new(at(p.wp, p.wv), 7, style::PARTIAL.stroke_width(2))),
    )?;
    // Names go to the legend: in-plot labels of nearby points would overlap.
    if let Some((x, y, _)) = s.reference {
        chart.draw_series(std::iter::once(
            EmptyElement::at(at(x, y)) + Rectangle::new([(-9, -9), (9, 9)], BLACK.stroke_width(3)),
        ))?;
    }
    if let Some(w) = s.winner_index() {
        let p = s.points[w];
        chart.draw_series(std::iter::once(Circle::new(
            at(p.wp, p.wv),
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

/// Bar, gaps and the longest number of the colour bar (px).
fn colour_bar_width((rmin, rmax): (f64, f64)) -> u32 {
    let num =
        text_width(&bar_label(rmin), size::NOTE).max(text_width(&bar_label(rmax), size::NOTE));
    (12.0 + 22.0 + 6.0 + num + 8.0 + size::NOTE * 1.3 + 8.0).ceil() as u32
}

fn bar_label(r: f64) -> String {
    format!("{r:.3}")
}

/// The colour bar of the coloured value from `rmin` (bottom) to `rmax` (top, the best) in a
/// strip right of the plot, named along its side.
fn colour_bar<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    (rmin, rmax): (f64, f64),
    colour: ScatterColour,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (w, h) = strip.dim_in_pixel();
    let (top, bottom) = (30, h as i32 - 70);
    let bh = (bottom - top).max(2);
    let bx = 12;
    for q in 0..bh {
        let c = style::sequential(1.0 - q as f64 / (bh - 1) as f64);
        strip.draw(&Rectangle::new(
            [(bx, top + q), (bx + 22, top + q + 1)],
            c.filled(),
        ))?;
    }
    strip.draw(&Rectangle::new(
        [(bx, top), (bx + 22, top + bh)],
        BLACK.stroke_width(1),
    ))?;
    let st = text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Center));
    strip.draw(&Text::new(bar_label(rmax), (bx + 28, top + 8), st.clone()))?;
    strip.draw(&Text::new(bar_label(rmin), (bx + 28, top + bh - 8), st))?;
    // The name runs along the strip's right edge, cut to the bar's length.
    let name = super::layout::fit_text(
        &format!("{} (top: best)", colour.label()),
        size::NOTE,
        bh as f64,
    );
    strip.draw(&Text::new(
        name,
        (w as i32 - (size::NOTE * 0.9) as i32, top + bh / 2),
        text_style(size::NOTE)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    Ok(())
}
