//! The robustness figures: per varied setting, the success rate against its levels with the
//! Wilson 95 % interval as error bars, one curve per controller. The other varied settings are
//! marginalised by pooling: a point's counts are summed over every cell at that level
//! ([`crate::study::robustness::marginal`]), and its interval is the pooled one.

use super::frame::{
    axis_descs, frame, log_tick, mesh_with, on_axis, save, tick, xy_chart, DrawResult, Glyph,
    StaticFigure,
};
use super::layout::{Ctx, Fit, Legend};
use super::options::Axis;
use super::style::{self, size};
use crate::error::Result;
use crate::study::robustness::{marginal, CellStats, MarginalPoint, Plan};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// File stem of the figure of setting `key`: `robustness_` and the key with `.` as `_`.
pub fn robustness_stem(key: &str) -> String {
    format!("robustness_{}", key.replace('.', "_"))
}

struct Curves<'a> {
    key: String,
    labels: Vec<&'a str>,
    points: Vec<Vec<MarginalPoint>>,
    title: &'a str,
    pooled: bool,
}

/// Writes one figure per varied setting of `plan` into `dir` (SVG, PNG and with `page.pdf` a
/// PDF); returns the files.
pub fn robustness_figures(
    dir: &Path,
    plan: &Plan,
    cells: &[CellStats],
    title: &str,
    page: &super::Page,
) -> Result<Vec<PathBuf>> {
    crate::output::ensure_dir(dir)?;
    let mut out = Vec::new();
    for (a, axis) in plan.grid.axes.iter().enumerate() {
        let fig = Curves {
            key: axis.key.name(),
            labels: plan.controllers.iter().map(|c| c.label.as_str()).collect(),
            points: marginal(plan, cells, a),
            title,
            pooled: plan.grid.axes.len() > 1,
        };
        out.extend(save(&fig, &dir.join(robustness_stem(&fig.key)), page)?);
    }
    Ok(out)
}

impl StaticFigure for Curves<'_> {
    const SIZE: (u32, u32) = (1200, 900);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let n = self
            .points
            .first()
            .and_then(|p| p.first())
            .map_or(0, |p| p.success.n);
        let sub = format!(
            "Wilson 95 % bars, {n} episodes per point{}",
            if self.pooled {
                ", the other varied settings pooled"
            } else {
                ""
            }
        );
        let rows: Vec<(Glyph, String)> = self
            .labels
            .iter()
            .enumerate()
            .map(|(c, l)| (Glyph::Line(style::pair_color(c)), l.to_string()))
            .collect();
        let framed = frame(
            root,
            ctx,
            self.title,
            &sub,
            &Legend::new("controller", rows),
            Fit::Area,
        )?;
        let plot = &framed.plot;
        let log = ctx.log(Axis::X, false);
        let (lo, hi) = self
            .points
            .iter()
            .flatten()
            .map(|p| on_axis(log, p.level))
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
        let pad = if hi > lo { (hi - lo) * 0.05 } else { 0.5 };
        let (lo, hi) = if lo.is_finite() {
            (lo - pad, hi + pad)
        } else {
            (0.0, 1.0)
        };
        let x = ctx
            .limits(Axis::X)
            .map_or(lo..hi, |r| on_axis(log, r.start)..on_axis(log, r.end));
        let y = ctx.limits(Axis::Y).unwrap_or(0.0..1.02);
        let mut chart = xy_chart(plot, x, y)?;
        let x_fmt: &dyn Fn(&f64) -> String = if log { &log_tick } else { &tick };
        let (xd, yd) = axis_descs(&chart, (&self.key, &self.key), ("success rate", "success"));
        mesh_with(&mut chart, size::TICK, size::AXIS, x_fmt, &tick)
            .x_desc(xd)
            .y_desc(yd)
            .draw()?;
        let span = hi - lo;
        // Controllers side by side at each level, so that overlapping bars stay visible.
        let k = self.points.len().max(1) as f64;
        for (c, pts) in self.points.iter().enumerate() {
            let color = style::pair_color(c);
            let dx = span * 0.008 * (c as f64 - (k - 1.0) / 2.0);
            let line: Vec<(f64, f64)> = pts
                .iter()
                .map(|p| (on_axis(log, p.level) + dx, p.success.rate))
                .filter(|p| p.0.is_finite())
                .collect();
            chart.draw_series(LineSeries::new(line.iter().copied(), color.stroke_width(3)))?;
            chart.draw_series(
                line.iter()
                    .map(|&(x, y)| Circle::new((x, y), 6, color.filled())),
            )?;
            for p in pts.iter().filter(|p| on_axis(log, p.level).is_finite()) {
                let x = on_axis(log, p.level) + dx;
                chart.draw_series(std::iter::once(ErrorBar::new_vertical(
                    x,
                    p.success.lo,
                    p.success.rate,
                    p.success.hi,
                    color.stroke_width(2),
                    12,
                )))?;
            }
        }
        framed.draw_legend()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stem_names_the_setting() {
        assert_eq!(robustness_stem("comm.loss"), "robustness_comm_loss");
    }
}
