//! The spacing figure: the distance d_ij along every link of the communication graph over time
//! (labelled by pair), the closest pair of any two UAVs, the desired link distances and the
//! collision distance 2 rho, with the ESCAPE intervals. Above [`MAX_EDGE_CURVES`] links the
//! curves would be an unreadable bundle, so the figure shows the band between the shortest and
//! the longest link and the formation error instead.

use super::frame::{
    axis_descs, curve, fmt_num, frame, mesh, save, scales, t_range, text_style, thin, xy_chart,
    DrawResult, Glyph, StaticFigure,
};
use super::inputs::Flight;
use super::layout::{Ctx, Fit, Legend, Notes};
use super::options::Axis;
use super::options::Page;
use super::style::{self, size};
use super::SPACING;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Writes `spacing.{svg,png}`: the link distances over time with the desired distances, the
/// closest pair and the collision distance 2 rho.
pub fn spacing(dir: &Path, f: &Flight, page: &Page) -> Result<Vec<PathBuf>> {
    save(&Spacing(f), &dir.join(SPACING), page)
}

/// Most links drawn (and named) one by one.
pub const MAX_EDGE_CURVES: usize = 12;
/// The band between the shortest and the longest link (many links).
const BAND: RGBColor = RGBColor(0x60, 0x60, 0x80);
/// Its fill (opaque, so the band reads the same in every format).
const BAND_FILL: RGBColor = RGBColor(0xD0, 0xD0, 0xDC);
/// The closest pair of any two UAVs.
const CLOSEST: RGBColor = RGBColor(0x00, 0x00, 0x00);
/// The formation error curve (many links).
const ERROR: RGBColor = RGBColor(0x1B, 0x5E, 0x20);

/// The graph's links `(i, j)`, `i < j`, in row order, with the index of the pair in the
/// formation's `desired` list.
fn links(f: &Flight) -> Vec<(usize, usize, usize)> {
    let n = f.scenario.n();
    let mut out = Vec::new();
    let mut q = 0;
    for i in 0..n {
        for j in (i + 1)..n {
            if f.scenario.graph.a(i, j) != 0 {
                out.push((i, j, q));
            }
            q += 1;
        }
    }
    out
}

/// Distinct values of `d` (m), ascending.
fn levels(mut d: Vec<f64>) -> Vec<f64> {
    d.sort_by(|a, b| a.total_cmp(b));
    d.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    d
}

struct Spacing<'a>(&'a Flight<'a>);

impl StaticFigure for Spacing<'_> {
    const SIZE: (u32, u32) = (1200, 700);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let f = self.0;
        let raster = ctx.raster;
        let n = f.scenario.n();
        let coll = 2.0 * f.scenario.phys.body_radius;
        let (t0, t1) = ctx.limits(Axis::X).map_or(t_range(f), |r| (r.start, r.end));
        let desired = f.scenario.formation::<f64>().desired;
        let links = links(f);
        let levels = levels(links.iter().map(|l| desired[l.2]).collect());
        let all_pairs = links.len() < n * (n - 1) / 2;
        let many = links.len() > MAX_EDGE_CURVES;
        let mut rows = legend_rows(&links, &levels, coll, all_pairs || many);
        rows.extend(super::escape::legend_rows(f));
        let framed = frame(
            root,
            ctx,
            &format!("Link spacing: {}", f.title()),
            &f.subtitle(),
            &Legend::new("Links", rows),
            Fit::Area,
        )?;
        let plot = &framed.plot;
        let steps = f.trace.steps();
        let dist = |k: usize, i: usize, j: usize| {
            let (a, b) = (f.trace.at(k, i).x, f.trace.at(k, j).x);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        };
        // Per step: every link's distance, the closest pair and the mean pair error.
        let mut link_d: Vec<Vec<f64>> = vec![Vec::with_capacity(steps); links.len()];
        let mut closest = Vec::with_capacity(steps);
        let mut error = Vec::with_capacity(steps);
        let pairs = (n * (n - 1) / 2).max(1) as f64;
        for k in 0..steps {
            let mut min = f64::INFINITY;
            let mut e = 0.0;
            let mut q = 0;
            for i in 0..n {
                for j in (i + 1)..n {
                    let d = dist(k, i, j);
                    min = min.min(d);
                    e += (d - desired[q]).abs();
                    q += 1;
                }
            }
            closest.push(min);
            error.push(e / pairs);
            for (l, &(i, j, _)) in links.iter().enumerate() {
                link_d[l].push(dist(k, i, j));
            }
        }
        let mut ymax = levels.iter().cloned().fold(coll, f64::max);
        for d in link_d.iter().flatten().chain(&error) {
            if d.is_finite() {
                ymax = ymax.max(*d);
            }
        }
        let y = ctx.limits(Axis::Y).unwrap_or(0.0..ymax * 1.08);
        let mut chart = xy_chart(plot, t0..t1, y)?;
        let (xd, yd) = axis_descs(
            &chart,
            ("time t [s]", "t [s]"),
            ("distance d_ij [m]", "d_ij [m]"),
        );
        mesh(&mut chart, size::TICK, size::AXIS)
            .x_desc(xd)
            .y_desc(yd)
            .draw()?;
        super::escape::draw_escape(&mut chart, f)?;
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
        // The line's name where it fits inside the plot (the legend names it too).
        let label = format!("collision distance 2ρ = {} m", fmt_num(coll));
        let pos = Pos::new(HPos::Right, VPos::Bottom);
        let (bx, by) = chart.backend_coord(&(t1, coll));
        if Notes::new(&chart).reserve(&label, size::NOTE, (bx - 8, by - 6), pos) {
            chart.draw_series(std::iter::once(
                EmptyElement::at((t1, coll))
                    + Text::new(
                        label,
                        (-8, -6),
                        text_style(size::NOTE).color(&style::LIMIT).pos(pos),
                    ),
            ))?;
        }
        let (sx, sy) = scales(&chart);
        let t = |k: usize| f.trace.at(k, 0).t;
        let series = |v: &[f64]| thin((0..steps).map(|k| (t(k), v[k])), sx, sy, 2.0);
        if many {
            let lo: Vec<f64> = (0..steps)
                .map(|k| link_d.iter().map(|d| d[k]).fold(f64::INFINITY, f64::min))
                .collect();
            let hi: Vec<f64> = (0..steps)
                .map(|k| {
                    link_d
                        .iter()
                        .map(|d| d[k])
                        .fold(f64::NEG_INFINITY, f64::max)
                })
                .collect();
            let mut band = series(&hi);
            band.extend(series(&lo).into_iter().rev());
            chart.draw_series(std::iter::once(Polygon::new(band, BAND_FILL.filled())))?;
            curve(&mut chart, &series(&hi), BAND, 1, raster)?;
            curve(&mut chart, &series(&lo), BAND, 1, raster)?;
            curve(&mut chart, &series(&error), ERROR, 2, raster)?;
        } else {
            for (l, d) in link_d.iter().enumerate() {
                curve(&mut chart, &series(d), style::pair_color(l), 2, raster)?;
            }
        }
        if all_pairs || many {
            curve(&mut chart, &series(&closest), CLOSEST, 1, raster)?;
        }
        framed.draw_legend()?;
        Ok(())
    }
}

/// The links (named one by one up to [`MAX_EDGE_CURVES`], else the band and the formation
/// error), the closest pair (with `closest`), the desired distances `levels` and the collision
/// distance `coll` (m).
fn legend_rows(
    links: &[(usize, usize, usize)],
    levels: &[f64],
    coll: f64,
    closest: bool,
) -> Vec<(Glyph, String)> {
    let mut rows: Vec<(Glyph, String)> = if links.len() <= MAX_EDGE_CURVES {
        links
            .iter()
            .enumerate()
            .map(|(l, &(i, j, _))| {
                (
                    Glyph::Line(style::pair_color(l)),
                    format!("UAV{}-UAV{}", i + 1, j + 1),
                )
            })
            .collect()
    } else {
        vec![
            (
                Glyph::Square(BAND_FILL),
                format!("{} links, min to max", links.len()),
            ),
            (Glyph::Line(ERROR), "formation error".into()),
            (Glyph::Note, "mean |d_ij - δ_ij|, all pairs".into()),
        ]
    };
    if closest {
        rows.push((Glyph::Line(CLOSEST), "closest pair, any".into()));
    }
    // The desired distances, three per line so long lists stay inside the legend column.
    rows.push((
        Glyph::Dashed(style::REFERENCE),
        "desired link distance".into(),
    ));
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
