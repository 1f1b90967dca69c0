//! The Pareto figure of a multi-objective sweep: one scatter panel per pair of objectives,
//! every candidate grey, the non-dominated set red. Candidates whose statistic is undefined
//! (no successful episode) are left out of the panels that need it.

use super::frame::{frame, mesh, save, xy_chart, DrawResult, StaticFigure};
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let sub = format!(
            "{} candidates (grey), {} non-dominated (red); objectives {}",
            self.stats.len(),
            self.front.len(),
            self.objs
                .iter()
                .map(|o| o.label())
                .collect::<Vec<_>>()
                .join(", ")
        );
        let (plot, _) = frame(root, self.title, &sub, 0)?;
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
            let range = |f: fn(&(f64, f64, bool)) -> f64| {
                let (lo, hi) = pts
                    .iter()
                    .map(f)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                        (l.min(x), h.max(x))
                    });
                if lo.is_finite() {
                    lo..hi
                } else {
                    0.0..1.0
                }
            };
            let mut chart = xy_chart(area, range(|p| p.0), range(|p| p.1))?;
            mesh(&mut chart, size::TICK, size::AXIS)
                .x_desc(oa.label())
                .y_desc(ob.label())
                .draw()?;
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
