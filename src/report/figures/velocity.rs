//! The velocity figure: vx (top) and vy (bottom) of every UAV over time with the +/- vmax limits
//! and the ESCAPE intervals.

use super::frame::{
    axis_descs, axis_range, curve, fmt_num, frame, mesh, save, scales, t_range, text_style, thin,
    tick, uav_rows, y_label_width, DrawResult, Glyph, StaticFigure, MARGIN, X_LABEL,
};
use super::inputs::Flight;
use super::layout::{Ctx, Fit, Legend, Notes};
use super::options::Axis;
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let f = self.0;
        let vmax = f.scenario.phys.vmax;
        let mut rows = uav_rows(f.scenario.n(), Glyph::Line);
        rows.push((
            Glyph::Dashed(style::LIMIT),
            format!("±vmax ({} m/s)", fmt_num(vmax)),
        ));
        rows.extend(super::escape::legend_rows(f));
        let framed = frame(
            root,
            ctx,
            &format!("Velocity: {}", f.title()),
            &f.subtitle(),
            &Legend::new("", rows),
            Fit::Area,
        )?;
        for (axis, panel) in framed.plot.split_evenly((2, 1)).iter().enumerate() {
            draw_panel(panel, f, axis, ctx)?;
        }
        framed.draw_legend()?;
        Ok(())
    }
}

/// One velocity component (`axis` 0 = vx on top, 1 = vy below with the time axis).
fn draw_panel<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    f: &Flight,
    axis: usize,
    ctx: &Ctx,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let raster = ctx.raster;
    let vmax = f.scenario.phys.vmax;
    let (t0, t1) = ctx.limits(Axis::X).map_or(t_range(f), |r| (r.start, r.end));
    let lim = vmax * 1.2;
    let y_range = axis_range(ctx.limits(Axis::Y).unwrap_or(-lim..lim));
    // The limit lines stay inside the axes even for a vmax beyond them.
    let v_line = vmax.min(y_range.end);
    let mut chart = ChartBuilder::on(panel)
        .margin(MARGIN)
        .margin_bottom(if axis == 0 { 4 } else { MARGIN })
        .x_label_area_size(if axis == 0 { 36 } else { X_LABEL })
        .y_label_area_size(y_label_width(panel, y_range.clone(), &tick))
        .build_cartesian_2d(axis_range(t0..t1), y_range)?;
    let (xd, yd) = axis_descs(
        &chart,
        ("time t [s]", "t [s]"),
        if axis == 0 {
            ("vx [m/s]", "vx")
        } else {
            ("vy [m/s]", "vy")
        },
    );
    let mut m = mesh(&mut chart, size::TICK, size::AXIS);
    m.y_desc(yd);
    if axis == 1 {
        m.x_desc(xd);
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
    // The line's name where it fits inside the plot (the legend names it too).
    let label = format!("+vmax = {} m/s", fmt_num(vmax));
    let pos = Pos::new(HPos::Right, VPos::Top);
    let (bx, by) = chart.backend_coord(&(t1, v_line));
    if Notes::new(&chart).reserve(&label, size::NOTE, (bx - 8, by + 6), pos) {
        chart.draw_series(std::iter::once(
            EmptyElement::at((t1, v_line))
                + Text::new(
                    label,
                    (-8, 6),
                    text_style(size::NOTE).color(&style::LIMIT).pos(pos),
                ),
        ))?;
    }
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
