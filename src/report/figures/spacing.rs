//! The spacing figure: every pairwise distance d_ij over time, the desired pair distances and the
//! collision distance 2 rho.

use super::frame::{
    curve, fmt_num, frame, legend, mesh, save, scales, t_range, text_style, thin, xy_chart,
    DrawResult, Glyph, StaticFigure, LEGEND_W,
};
use super::inputs::Flight;
use super::style::{self, size};
use super::SPACING;
use crate::error::Result;
use crate::scenario::Scenario;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Writes `spacing.{svg,png}`: every pairwise distance over time with the desired spacings and
/// the collision distance 2 rho.
pub fn spacing(dir: &Path, f: &Flight) -> Result<Vec<PathBuf>> {
    save(&Spacing(f), &dir.join(SPACING))
}

/// Most pairs the spacing figure names one by one in its legend.
const MAX_PAIR_LEGEND: usize = 12;
/// The one colour of every pair when there are too many to name.
const ALL_PAIRS: RGBColor = RGBColor(0x60, 0x60, 0x80);

/// Distinct desired pair distances (m), ascending.
fn desired_levels(sc: &Scenario) -> Vec<f64> {
    let mut lv: Vec<f64> = sc.formation::<f64>().desired;
    lv.sort_by(|a, b| a.total_cmp(b));
    lv.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    lv
}

struct Spacing<'a>(&'a Flight<'a>);

impl StaticFigure for Spacing<'_> {
    const SIZE: (u32, u32) = (1200, 700);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let f = self.0;
        let n = f.scenario.n();
        let coll = 2.0 * f.scenario.phys.body_radius;
        let (plot, leg) = frame(
            root,
            &format!("Pair spacing: {}", f.title()),
            &f.outcome_line(),
            LEGEND_W,
        )?;
        let (t0, t1) = t_range(f);
        let levels = desired_levels(f.scenario);
        let mut ymax = levels.iter().cloned().fold(coll, f64::max);
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
            .collect();
        let dist = |k: usize, i: usize, j: usize| {
            let (a, b) = (f.trace.at(k, i).x, f.trace.at(k, j).x);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        };
        for k in 0..f.trace.steps() {
            for &(i, j) in &pairs {
                ymax = ymax.max(dist(k, i, j));
            }
        }
        let ymax = ymax * 1.08;
        let mut chart = xy_chart(&plot, t0..t1, 0.0..ymax)?;
        mesh(&mut chart, size::TICK, size::AXIS)
            .x_desc("time t [s]")
            .y_desc("pair distance d_ij [m]")
            .x_labels(12)
            .y_labels(10)
            .draw()?;
        for &d in &levels {
            chart.draw_series(DashedLineSeries::new(
                [(t0, d), (t1, d)],
                12,
                8,
                style::REFERENCE.stroke_width(2),
            ))?;
        }
        chart.draw_series(LineSeries::new(
            [(t0, coll), (t1, coll)],
            style::LIMIT.stroke_width(2),
        ))?;
        chart.draw_series(std::iter::once(
            EmptyElement::at((t1, coll))
                + Text::new(
                    format!("collision distance 2ρ = {} m", fmt_num(coll)),
                    (-8, -6),
                    text_style(size::NOTE)
                        .color(&style::LIMIT)
                        .pos(Pos::new(HPos::Right, VPos::Bottom)),
                ),
        ))?;
        let named = pairs.len() <= MAX_PAIR_LEGEND;
        let (sx, sy) = scales(&chart);
        for (q, &(i, j)) in pairs.iter().enumerate() {
            let c = if named {
                style::pair_color(q)
            } else {
                ALL_PAIRS
            };
            let pts = (0..f.trace.steps()).map(move |k| (f.trace.at(k, i).t, dist(k, i, j)));
            curve(&mut chart, &thin(pts, sx, sy, 2.0), c, 2, raster)?;
        }
        legend(&leg, "Pairs", &legend_rows(&pairs, &levels, coll))?;
        Ok(())
    }
}

/// The pairs (named one by one up to [`MAX_PAIR_LEGEND`]), the desired distances `levels` and the
/// collision distance `coll` (m).
fn legend_rows(pairs: &[(usize, usize)], levels: &[f64], coll: f64) -> Vec<(Glyph, String)> {
    let mut rows: Vec<(Glyph, String)> = if pairs.len() <= MAX_PAIR_LEGEND {
        pairs
            .iter()
            .enumerate()
            .map(|(q, &(i, j))| {
                (
                    Glyph::Line(style::pair_color(q)),
                    format!("UAV{}-UAV{}", i + 1, j + 1),
                )
            })
            .collect()
    } else {
        vec![(Glyph::Line(ALL_PAIRS), format!("all {} pairs", pairs.len()))]
    };
    // The desired distances, three per line so long lists stay inside the legend column.
    rows.push((Glyph::Dashed(style::REFERENCE), "desired spacing".into()));
    const PER_LINE: usize = 3;
    const MAX_LINES: usize = 3;
    let chunks: Vec<String> = levels
        .chunks(PER_LINE)
        .map(|c| c.iter().map(|d| fmt_num(*d)).collect::<Vec<_>>().join(", "))
        .collect();
    for (k, c) in chunks.iter().take(MAX_LINES).enumerate() {
        let last = k + 1 == chunks.len().min(MAX_LINES);
        let more = if last && chunks.len() > MAX_LINES {
            ", ..."
        } else {
            ""
        };
        rows.push((
            Glyph::Note,
            format!("{c}{}{more}", if last { " m" } else { "," }),
        ));
    }
    rows.push((
        Glyph::Line(style::LIMIT),
        format!("collision {} m", fmt_num(coll)),
    ));
    rows
}
