//! Formation snapshots: the formation's shape at chosen times over the path map. Each snapshot
//! shows every UAV body to scale, the communication graph's links between them, the desired shape
//! (the offsets delta_i placed on the formation's centroid) ghosted behind it, and the time.

use super::frame::{
    curve, fmt_num, frame, save, text_style, thin, uav_rows, Chart, DrawResult, Glyph, StaticFigure,
};
use super::inputs::Flight;
use super::layout::{Ctx, Legend, Notes};
use super::map::{body_px, body_to_scale, draw_obstacles, map_chart, map_fit, tolerance_px};
use super::options::Page;
use super::style::{self, size};
use super::SNAPSHOTS;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

/// Writes `snapshots.{svg,png}` into `dir`: the formation at the trace samples `steps`.
pub fn snapshots(dir: &Path, f: &Flight, steps: &[usize], page: &Page) -> Result<Vec<PathBuf>> {
    let steps: Vec<usize> = steps
        .iter()
        .copied()
        .filter(|&k| k < f.trace.steps())
        .collect();
    save(&Snapshots { f, steps: &steps }, &dir.join(SNAPSHOTS), page)
}

struct Snapshots<'a> {
    f: &'a Flight<'a>,
    steps: &'a [usize],
}

impl StaticFigure for Snapshots<'_> {
    const SIZE: (u32, u32) = (1120, 940);

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, ctx: &Ctx) -> DrawResult
    where
        DB::ErrorType: 'static,
    {
        let f = self.f;
        let raster = ctx.raster;
        let times: Vec<String> = self
            .steps
            .iter()
            .map(|&k| fmt_num(f.trace.at(k, 0).t))
            .collect();
        // Laid out with the longer of the body notes; the right one is set once the scale is known.
        let super::frame::Framed { plot, mut legend } = frame(
            root,
            ctx,
            &format!("Formation snapshots: {}", f.title()),
            &format!("{}; t = {} s", f.subtitle(), times.join(", ")),
            &Legend::new("", legend_rows(f, false)),
            map_fit(f, ctx),
        )?;
        let (mut chart, ppm) = map_chart(&plot, f, ctx, size::TICK, size::AXIS)?;
        if let Some(l) = legend.as_mut().filter(|_| body_to_scale(f, ppm)) {
            l.replace_text(&body_note(f, false), &body_note(f, true));
        }
        let mut notes = Notes::new(&chart);
        let at: Vec<f64> = self.steps.iter().map(|&k| f.trace.at(k, 0).t).collect();
        draw_obstacles(&mut chart, f, ppm, Some(&mut notes), &at)?;
        let tol_px = tolerance_px(f, ppm);
        for (i, u) in f.scenario.uavs.iter().enumerate() {
            let c = style::uav_color(i);
            curve(
                &mut chart,
                &thin(f.path(i), ppm, ppm, 2.0),
                style::faint(c),
                2,
                raster,
            )?;
            chart.draw_series(std::iter::once(Circle::new(
                (u.target[0], u.target[1]),
                tol_px,
                style::faint(c).stroke_width(2),
            )))?;
        }
        for &k in self.steps {
            draw_snapshot(&mut chart, f, k, ppm, &mut notes)?;
        }
        if let Some(l) = &legend {
            l.draw()?;
        }
        Ok(())
    }
}

/// The ghosted desired shape, the graph's links, the bodies and the time of sample `k`.
fn draw_snapshot<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    f: &Flight,
    k: usize,
    ppm: f64,
    notes: &mut Notes,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let pos: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let x = f.trace.at(k, i).x;
            (x[0], x[1])
        })
        .collect();
    let ghost = desired_shape(f, &pos);
    let r = body_px(f, ppm);
    let links = || {
        (0..n).flat_map(move |i| {
            f.scenario
                .graph
                .neighbours(i)
                .filter(move |&j| j > i)
                .map(move |j| (i, j))
        })
    };
    for (i, j) in links() {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![ghost[i], ghost[j]],
            style::GHOST.stroke_width(1),
        )))?;
    }
    for &g in &ghost {
        chart.draw_series(std::iter::once(Circle::new(
            g,
            r,
            style::GHOST.stroke_width(1),
        )))?;
    }
    for (i, j) in links() {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![pos[i], pos[j]],
            style::SNAPSHOT_LINK.stroke_width(2),
        )))?;
    }
    for (i, &p) in pos.iter().enumerate() {
        chart.draw_series(std::iter::once(Circle::new(
            p,
            r,
            style::uav_color(i).filled(),
        )))?;
    }
    // The time above the formation's highest body.
    let top = pos
        .iter()
        .copied()
        .fold(pos[0], |a, b| if b.1 > a.1 { b } else { a });
    let cx = pos.iter().map(|p| p.0).sum::<f64>() / n as f64;
    // Where the label would overlap another or leave the plot it is left out: the subtitle
    // lists every time.
    // Above the formation, else below it, shifted sideways to stay in the plot.
    let label = format!("t = {} s", fmt_num(f.trace.at(k, 0).t));
    let low = pos
        .iter()
        .copied()
        .fold(pos[0], |a, b| if b.1 < a.1 { b } else { a });
    let places = [
        ((cx, top.1), -(r + 6), VPos::Bottom),
        ((cx, low.1), r + 6, VPos::Top),
    ];
    for (anchor, dy, v) in places {
        let at = Pos::new(HPos::Center, v);
        let (bx, by) = chart.backend_coord(&anchor);
        if let Some(dx) = notes.reserve_inside(&label, size::NOTE, (bx, by + dy), at) {
            chart.draw_series(std::iter::once(
                EmptyElement::at(anchor)
                    + Text::new(label, (dx, dy), text_style(size::NOTE).pos(at)),
            ))?;
            break;
        }
    }
    Ok(())
}

/// The desired shape on the formation's centroid: `c + delta_i - mean(delta)`, where `c` is the
/// mean of the positions `pos` (m).
fn desired_shape(f: &Flight, pos: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let n = pos.len().max(1) as f64;
    let mean = |v: &mut dyn Iterator<Item = (f64, f64)>| {
        let (sx, sy) = v.fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        (sx / n, sy / n)
    };
    let c = mean(&mut pos.iter().copied());
    let d = mean(&mut f.scenario.uavs.iter().map(|u| (u.offset[0], u.offset[1])));
    f.scenario
        .uavs
        .iter()
        .map(|u| (c.0 + u.offset[0] - d.0, c.1 + u.offset[1] - d.1))
        .collect()
}

/// The legend note on the UAV body: drawn `to_scale` or larger.
fn body_note(f: &Flight, to_scale: bool) -> String {
    let rho = fmt_num(f.scenario.phys.body_radius);
    if to_scale {
        format!("radius {rho} m, to scale")
    } else {
        format!("radius {rho} m, drawn larger")
    }
}

/// UAV paths, bodies (drawn `to_scale` or larger), links, the desired shape, targets, obstacles
/// and their field.
fn legend_rows(f: &Flight, to_scale: bool) -> Vec<(Glyph, String)> {
    let mut rows = uav_rows(f.scenario.n(), Glyph::Line);
    rows.push((Glyph::Disc(style::REFERENCE), "UAV body".into()));
    rows.push((Glyph::Note, body_note(f, to_scale)));
    rows.push((Glyph::Line(style::SNAPSHOT_LINK), "graph link".into()));
    rows.push((Glyph::Ring(style::GHOST), "desired shape".into()));
    rows.push((Glyph::Note, "on the centroid".into()));
    rows.push((
        Glyph::Ring(RGBColor(0x50, 0x50, 0x50)),
        format!("target ({} m)", fmt_num(f.scenario.sim.arrival_tolerance)),
    ));
    if !f.scenario.obstacles.is_empty() {
        rows.push((Glyph::Disc(style::OBSTACLE), "obstacle".into()));
        rows.push((
            Glyph::Field,
            format!("field d0 = {} m", fmt_num(f.scenario.phys.d0)),
        ));
    }
    rows
}
