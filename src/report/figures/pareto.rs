//! The Pareto figure of a multi-objective sweep: one scatter panel per pair of objectives,
//! every candidate grey, the non-dominated set red. Candidates whose statistic is undefined
//! (no successful episode) are left out of the panels that need it.

use super::frame::{
    axis_descs, frame, log_tick, mesh_with, on_axis, save, spans_decades, tick, xy_chart,
    DrawResult, StaticFigure,
};
use super::layout::{Ctx, Fit, Legend};
use super::options::Axis;
use super::style::{self, size};
use crate::error::Result;
use crate::tune::pareto::Objective;
use crate::tune::score::CandidateStats;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// File stem of the figure.
pub const PARETO: &str = "pareto";

/// Front colour.
const FRONT: RGBColor = RGBColor(0xD0, 0x20, 0x20);

struct Pareto<'a> {
    stats: &'a [CandidateStats],
    front: &'a [usize],
    objs: &'a [Objective],
    title: &'a str,
}

/// Writes `pareto.{svg,png}` (and `.pdf` when `page` asks) into `dir`; `front` indexes `stats`. Returns the files written.
pub fn pareto_figure(
    dir: &Path,
    stats: &[CandidateStats],
    front: &[usize],
    objs: &[Objective],
    title: &str,
    page: &super::options::Page,
) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    save(
        &Pareto {
            stats,
            front,
            objs,
            title,
        },
        &dir.join(PARETO),
        page,
    )
}

impl StaticFigure for Pareto<'_> {
    const SIZE: (u32, u32) = (1400, 1000);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let sub = format!(
            "{} candidates (grey), {} non-dominated (red); objectives {}",
            self.stats.len(),
            self.front.len(),
            self.objs
                .iter()
                .map(|o| format!("{} {}", o.stat.quantity().0, sense(*o)))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let framed = frame(
            root,
            ctx,
            self.title,
            &sub,
            &Legend::new("", Vec::new()),
            Fit::Area,
        )?;
        let plot = &framed.plot;
        let pairs: Vec<(usize, usize)> = (0..self.objs.len())
            .flat_map(|a| (a + 1..self.objs.len()).map(move |b| (a, b)))
            .collect();
        if pairs.is_empty() {
            return Ok(());
        }
        let cols = (pairs.len() as f64).sqrt().ceil() as usize;
        let rows = pairs.len().div_ceil(cols);
        let panels = plot.split_evenly((rows, cols));
        let in_front: Vec<bool> = {
            let mut v = vec![false; self.stats.len()];
            for &i in self.front {
                v[i] = true;
            }
            v
        };
        for (area, &(a, b)) in panels.iter().zip(&pairs) {
            let (oa, ob) = (self.objs[a], self.objs[b]);
            let pts: Vec<(f64, f64, bool)> = self
                .stats
                .iter()
                .zip(&in_front)
                .map(|(s, &f)| (oa.stat.of(s), ob.stat.of(s), f))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let bounds = |f: fn(&(f64, f64, bool)) -> f64| {
                pts.iter()
                    .map(f)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                        (l.min(x), h.max(x))
                    })
            };
            let (bx, by) = (bounds(|p| p.0), bounds(|p| p.1));
            // Log axes where the values span two decades (effort runs over many), unless asked.
            let lx = ctx.log(Axis::X, spans_decades(bx.0, bx.1));
            let ly = ctx.log(Axis::Y, spans_decades(by.0, by.1));
            let range = |(lo, hi): (f64, f64), log: bool, axis: Axis| {
                let (lo, hi) = match ctx.limits(axis) {
                    Some(r) => (r.start, r.end),
                    None if lo.is_finite() => (lo, hi),
                    None => (0.0, 1.0),
                };
                let (lo, hi) = (on_axis(log, lo), on_axis(log, hi));
                // A single value gets a range around it (5 % of itself, or of one unit).
                let pad = if hi - lo > 1e-12 * lo.abs().max(1.0) {
                    (hi - lo) * 0.05
                } else {
                    0.05 * lo.abs().max(1.0)
                };
                (lo - pad)..(hi + pad)
            };
            let mut chart = xy_chart(area, range(bx, lx, Axis::X), range(by, ly, Axis::Y))?;
            let fmt = |log: bool| -> &'static dyn Fn(&f64) -> String {
                if log {
                    &log_tick
                } else {
                    &tick
                }
            };
            let (xn, yn) = (axis_name(oa, lx), axis_name(ob, ly));
            let (xs, ys) = (short_name(oa, lx), short_name(ob, ly));
            let (xd, yd) = axis_descs(&chart, (&xn, &xs), (&yn, &ys));
            mesh_with(&mut chart, size::TICK, size::AXIS, fmt(lx), fmt(ly))
                .x_desc(xd)
                .y_desc(yd)
                .draw()?;
            let pts: Vec<(f64, f64, bool)> = pts
                .iter()
                .map(|&(x, y, f)| (on_axis(lx, x), on_axis(ly, y), f))
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart.draw_series(
                pts.iter()
                    .filter(|p| !p.2)
                    .map(|p| Circle::new((p.0, p.1), 3, style::FAILED.filled())),
            )?;
            chart.draw_series(
                pts.iter()
                    .filter(|p| p.2)
                    .map(|p| Circle::new((p.0, p.1), 5, FRONT.filled())),
            )?;
        }
        Ok(())
    }
}

/// The axis' symbol, unit and scale (`t_f [s]`, `effort [m²/s³], log`).
fn short_name(o: Objective, log: bool) -> String {
    let (_, unit) = o.stat.quantity();
    let sym = o.stat.symbol();
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" [{unit}]")
    };
    format!("{sym}{unit}{}", if log { ", log" } else { "" })
}

fn sense(o: Objective) -> &'static str {
    match o.sense {
        crate::tune::pareto::Sense::Min => "min",
        crate::tune::pareto::Sense::Max => "max",
    }
}

/// An axis' description: the quantity, its unit and the scale (`control effort [m²/s³], log`);
/// the direction is in the subtitle.
fn axis_name(o: Objective, log: bool) -> String {
    let (q, unit) = o.stat.quantity();
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" [{unit}]")
    };
    format!("{q}{unit}{}", if log { ", log" } else { "" })
}
