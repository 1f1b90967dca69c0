//! The velocity figure: vx (top) and vy (bottom) of every UAV over time with the +/- vmax limits
//! and the ESCAPE intervals.

use super::frame::{
    axis_range, curve, fmt_num, frame, legend, mesh, save, scales, t_range, text_style, thin,
    uav_rows, DrawResult, Glyph, StaticFigure, LEGEND_W, MARGIN, X_LABEL, Y_LABEL,
};
use super::inputs::Flight;
use super::options::Page;
use super::style::{self, size};
use super::VELOCITY;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Writes `velocity.{svg,png}`: vx and vy of every UAV over time with +/- vmax.
pub fn velocity(dir: &Path, f: &Flight, page: &Page) -> Result<Vec<PathBuf>> {
    save(&Velocity(f), &dir.join(VELOCITY), page)
}

struct Velocity<'a>(&'a Flight<'a>);

impl StaticFigure for Velocity<'_> {
    const SIZE: (u32, u32) = (1200, 860);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, raster: bool) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let f = self.0;
        let vmax = f.scenario.phys.vmax;
        let (plot, leg) = frame(
            root,
            &format!("Velocity: {}", f.title()),
            &f.subtitle(),
            LEGEND_W,
        )?;
        for (axis, panel) in plot.split_evenly((2, 1)).iter().enumerate() {
            draw_panel(panel, f, axis, raster)?;
        }
        let mut rows = uav_rows(f.scenario.n(), Glyph::Line);
        rows.push((
            Glyph::Dashed(style::LIMIT),
            format!("±vmax ({} m/s)", fmt_num(vmax)),
        ));
        rows.extend(super::escape::legend_rows(f));
        legend(&leg, "Legend", &rows)?;
        Ok(())
    }
}

/// One velocity component (`axis` 0 = vx on top, 1 = vy below with the time axis).
fn draw_panel<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    f: &Flight,
    axis: usize,
    raster: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let vmax = f.scenario.phys.vmax;
    let (t0, t1) = t_range(f);
    let lim = vmax * 1.2;
    let y_range = axis_range(-lim..lim);
    // The limit lines stay inside the axes even for a vmax beyond them.
    let v_line = vmax.min(y_range.end);
    let mut chart = ChartBuilder::on(panel)
        .margin(MARGIN)
        .margin_bottom(if axis == 0 { 4 } else { MARGIN })
        .x_label_area_size(if axis == 0 { 36 } else { X_LABEL })
        .y_label_area_size(Y_LABEL)
        .build_cartesian_2d(axis_range(t0..t1), y_range)?;
    let mut m = mesh(&mut chart, size::TICK, size::AXIS);
    m.y_desc(if axis == 0 { "vx [m/s]" } else { "vy [m/s]" })
        .x_labels(12)
        .y_labels(7);
    if axis == 1 {
        m.x_desc("time t [s]");
    }
    m.draw()?;
    for v in [v_line, -v_line] {
        chart.draw_series(DashedLineSeries::new(
            [(t0, v), (t1, v)],
            12,
            8,
            style::LIMIT.stroke_width(2),
        ))?;
    }
    chart.draw_series(std::iter::once(
        EmptyElement::at((t1, v_line))
            + Text::new(
                format!("+vmax = {} m/s", fmt_num(vmax)),
                (-8, 6),
                text_style(size::NOTE)
                    .color(&style::LIMIT)
                    .pos(Pos::new(HPos::Right, VPos::Top)),
            ),
    ))?;
    super::escape::draw_escape(&mut chart, f)?;
    let (sx, sy) = scales(&chart);
    for i in 0..f.scenario.n() {
        let pts = (0..f.trace.steps()).map(|k| {
            let s = f.trace.at(k, i);
            (s.t, s.v[axis])
        });
        curve(
            &mut chart,
            &thin(pts, sx, sy, 2.0),
            style::uav_color(i),
            2,
            raster,
        )?;
    }
    Ok(())
}
