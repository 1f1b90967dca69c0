//! The animated formation flight (GIF): obstacles with their fields, the trails so far, the
//! current positions, the formation links and the UAVs in ESCAPE, one frame per sampled step.

use super::frame::{curve, frame, legend, thin, uav_rows, DrawResult, Glyph};
use super::inputs::Flight;
use super::map::{draw_obstacles, map_chart, tolerance_px};
use super::style;
use crate::control::Mode;
use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Canvas size in pixels.
const SIZE: (u32, u32) = (720, 660);
/// At most this many distinct frames (the run is sampled evenly).
const MAX_FRAMES: usize = 60;
/// Delay between frames (ms).
const FRAME_DELAY_MS: u32 = 100;
/// Copies of the last frame, so the final formation stays on screen for a moment.
const HOLD_FRAMES: usize = 8;
/// Width of the legend column (px).
const LEGEND_W: u32 = 150;

/// Writes an animated GIF of the formation flying: obstacles with their fields, the trails so
/// far, the current positions (numbered), the formation links of the graph, and a ring around
/// every UAV that is in ESCAPE.
pub fn animation(path: &Path, f: &Flight) -> Result<()> {
    style::ensure_fonts();
    let steps = f.trace.steps();
    if steps == 0 {
        return Err(Error::Usage("cannot animate an empty trace".into()));
    }
    let stride = steps.div_ceil(MAX_FRAMES).max(1);
    let mut frames: Vec<usize> = (0..steps).step_by(stride).collect();
    if *frames.last().unwrap_or(&0) != steps - 1 {
        frames.push(steps - 1);
    }
    frames.extend(std::iter::repeat_n(steps - 1, HOLD_FRAMES));
    let err = |e: &dyn std::fmt::Display| Error::io(path, format!("cannot write GIF: {e}"));
    let root = BitMapBackend::gif(path, SIZE, FRAME_DELAY_MS)
        .map_err(|e| err(&e))?
        .into_drawing_area();
    for &k in &frames {
        draw_frame(&root, f, k).map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(())
}

/// The frame of step `k`.
fn draw_frame<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &Flight, k: usize) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = f.scenario.n();
    let t = f.trace.at(k, 0).t;
    let (plot, leg) = frame(root, &f.title(), &format!("t = {t:.2} s"), LEGEND_W)?;
    let (mut chart, ppm) = map_chart(&plot, f, 16.0, 18.0)?;
    draw_obstacles(&mut chart, f, ppm, false)?;
    let tol_px = tolerance_px(f, ppm);
    for (i, u) in f.scenario.uavs.iter().enumerate() {
        chart.draw_series(std::iter::once(Circle::new(
            (u.target[0], u.target[1]),
            tol_px,
            style::uav_color(i).stroke_width(2),
        )))?;
    }
    for i in 0..n {
        curve(
            &mut chart,
            &thin(f.path(i).take(k + 1), ppm, ppm, 2.0),
            style::uav_color(i),
            2,
            true,
        )?;
    }
    for i in 0..n {
        for j in f.scenario.graph.neighbours(i).filter(|&j| j > i) {
            let (a, b) = (f.trace.at(k, i).x, f.trace.at(k, j).x);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(a[0], a[1]), (b[0], b[1])],
                style::LINK.stroke_width(1),
            )))?;
        }
    }
    for i in 0..n {
        let s = f.trace.at(k, i);
        let p = (s.x[0], s.x[1]);
        if s.mode == Mode::Escape {
            chart.draw_series(std::iter::once(Circle::new(p, 13, BLACK.stroke_width(3))))?;
        }
        chart.draw_series(std::iter::once(Circle::new(
            p,
            7,
            style::uav_color(i).filled(),
        )))?;
        chart.draw_series(std::iter::once(Circle::new(p, 7, BLACK.stroke_width(1))))?;
    }
    let mut rows = uav_rows(n, Glyph::Disc);
    rows.push((Glyph::Ring(BLACK), "ESCAPE".into()));
    rows.push((Glyph::Line(style::LINK), "link".into()));
    legend(&leg, "", &rows)?;
    Ok(())
}
