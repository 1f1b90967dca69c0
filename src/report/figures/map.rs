//! The x-y map of the path map and the animation: bounds that hold the whole flight, one metre the
//! same length on both axes, and the obstacles with their field radius d0.

use super::frame::{
    axis_range, mesh, text_style, tick, y_label_width, Chart, DrawResult, MARGIN, X_LABEL,
};
use super::inputs::Flight;
use super::layout::{Ctx, Fit, Notes};
use super::options::Axis;
use super::style::{self, size};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Bounds of a path-map-like figure: every position, start, target and obstacle field ring.
fn map_bounds(f: &Flight) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut add = |p: [f64; 2], r: f64| {
        for a in 0..2 {
            if p[a].is_finite() {
                lo[a] = lo[a].min(p[a] - r);
                hi[a] = hi[a].max(p[a] + r);
            }
        }
    };
    for s in &f.trace.samples {
        add(s.x, 0.0);
    }
    for u in &f.scenario.uavs {
        add(u.start, 0.0);
        add(u.target, f.scenario.sim.arrival_tolerance);
    }
    for o in &f.scenario.obstacles {
        add(o.center, f.scenario.phys.d0.max(o.radius));
    }
    for k in 0..f.scenario.obstacles.len() {
        for p in obstacle_track(f, k) {
            add([p.0, p.1], f.scenario.obstacles[k].radius);
        }
    }
    if !lo[0].is_finite() {
        return ([0.0, 0.0], [1.0, 1.0]);
    }
    let pad = 0.04 * (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1.0);
    ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad])
}

/// The map's extent (m): what [`map_bounds`] holds, or the page's limits for the figure.
pub(super) fn map_view(f: &Flight, ctx: &Ctx) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = map_bounds(f);
    for (a, axis) in [Axis::X, Axis::Y].into_iter().enumerate() {
        if let Some(r) = ctx.limits(axis) {
            (lo[a], hi[a]) = (r.start, r.end);
        }
    }
    (lo, hi)
}

/// How a map of flight `f` fills a body, for placing its legend.
pub(super) fn map_fit(f: &Flight, ctx: &Ctx) -> Fit {
    let (lo, hi) = map_view(f, ctx);
    Fit::Map {
        dx: hi[0] - lo[0],
        dy: hi[1] - lo[1],
    }
}

/// Builds an equal-scale x-y chart of flight `f` on `area` with tick labels of `tick_px` and
/// axis descriptions of `axis_px` pixels, cropped to the map's extent: the plot takes the
/// extent's shape, centred in the area, rather than the area's shape. Returns the chart with its
/// scale (pixels per metre).
pub(super) fn map_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    f: &Flight,
    ctx: &Ctx,
    tick_px: f64,
    axis_px: f64,
) -> DrawResult<(Chart<'a, DB>, f64)>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = map_view(f, ctx);
    let (dx, dy) = ((hi[0] - lo[0]).max(1e-9), (hi[1] - lo[1]).max(1e-9));
    let (w, h) = area.dim_in_pixel();
    let y_label = y_label_width(area, lo[1]..hi[1], &tick);
    let aw = w.saturating_sub(2 * MARGIN + y_label).max(1) as f64;
    let ah = h.saturating_sub(2 * MARGIN + X_LABEL).max(1) as f64;
    let s = (aw / dx).min(ah / dy);
    let (pw, ph) = ((dx * s).floor().max(1.0), (dy * s).floor().max(1.0));
    let (ex, ey) = ((aw - pw) as u32, (ah - ph) as u32);
    // The extent widened by the sub-pixel rest, so that a metre is s pixels on both axes.
    let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
    let (hx, hy) = (pw / s / 2.0, ph / s / 2.0);
    let mut chart = ChartBuilder::on(area)
        .margin_top(MARGIN + ey / 2)
        .margin_bottom(MARGIN + ey - ey / 2)
        .margin_left(MARGIN + ex / 2)
        .margin_right(MARGIN + ex - ex / 2)
        .x_label_area_size(X_LABEL)
        .y_label_area_size(y_label)
        .build_cartesian_2d(axis_range(cx - hx..cx + hx), axis_range(cy - hy..cy + hy))?;
    mesh(&mut chart, tick_px, axis_px)
        .x_desc("x [m]")
        .y_desc("y [m]")
        .draw()?;
    let (xr, _) = chart.plotting_area().get_pixel_range();
    let x = chart.x_range();
    let px_per_m = (xr.end - xr.start) as f64 / (x.end - x.start);
    Ok((chart, px_per_m))
}

/// Points of a moving obstacle's track over the flight (m), from t = 0 to the end of the run;
/// empty for one standing still.
pub(super) fn obstacle_track(f: &Flight, k: usize) -> Vec<(f64, f64)> {
    let o = &f.scenario.obstacles[k];
    if o.motion.is_still() {
        return Vec::new();
    }
    let m = crate::model::Movement::<f64>::new([&o.motion]);
    let c0 = crate::real::V2::of(o.center);
    const POINTS: usize = 400;
    let t_end = f.summary.t_end.max(0.0);
    (0..=POINTS)
        .map(|i| {
            let p = m.position(0, c0, t_end * i as f64 / POINTS as f64);
            (p.x, p.y)
        })
        .collect()
}

/// Where obstacle `k` is at time `t` (s): its start for a still one.
pub(super) fn obstacle_at(f: &Flight, k: usize, t: f64) -> (f64, f64) {
    let o = &f.scenario.obstacles[k];
    if o.motion.is_still() {
        return (o.center[0], o.center[1]);
    }
    let m = crate::model::Movement::<f64>::new([&o.motion]);
    let p = m.position(0, crate::real::V2::of(o.center), t);
    (p.x, p.y)
}

/// Obstacles: light field disc of radius d0 with its ring, the body, and (with `names`) a name
/// ("obstacle k", or "k" where the long one does not fit; none where neither fits).
/// With `times` empty (a map of the whole flight) a moving obstacle is drawn where it starts,
/// with its track over the flight dashed and its body's outline where it is at the end; with
/// `times` (a frame or snapshots) it is drawn where it is at each of them, on its track.
pub(super) fn draw_obstacles<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    f: &Flight,
    px_per_m: f64,
    mut names: Option<&mut Notes>,
    times: &[f64],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let d0 = f.scenario.phys.d0;
    let px = |m: f64| disc_px(m * px_per_m, 2);
    let places = |k: usize| -> Vec<(f64, f64)> {
        if times.is_empty() || f.scenario.obstacles[k].motion.is_still() {
            vec![obstacle_at(f, k, 0.0)]
        } else {
            times.iter().map(|&t| obstacle_at(f, k, t)).collect()
        }
    };
    for k in 0..f.scenario.obstacles.len() {
        for c in places(k) {
            chart.draw_series(std::iter::once(Circle::new(
                c,
                px(d0),
                style::FIELD.mix(0.10).filled(),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                c,
                px(d0),
                style::FIELD.stroke_width(2),
            )))?;
        }
    }
    for (k, o) in f.scenario.obstacles.iter().enumerate() {
        let track = obstacle_track(f, k);
        if let Some(&end) = track.last() {
            chart.draw_series(DashedLineSeries::new(
                track,
                10,
                6,
                style::OBSTACLE.stroke_width(2),
            ))?;
            if times.is_empty() {
                chart.draw_series(std::iter::once(Circle::new(
                    end,
                    px(o.radius),
                    style::OBSTACLE.stroke_width(2),
                )))?;
            }
        }
        let at = places(k);
        for &c in &at {
            chart.draw_series(std::iter::once(Circle::new(
                c,
                px(o.radius),
                style::OBSTACLE.filled(),
            )))?;
        }
        if let Some(notes) = names.as_deref_mut() {
            let off = (f64::from(px(o.radius)) * std::f64::consts::FRAC_1_SQRT_2) as i32 + 3;
            let (bx, by) = chart.backend_coord(&at[0]);
            let pos = Pos::new(HPos::Left, VPos::Top);
            let label = [format!("obstacle {}", k + 1), format!("{}", k + 1)]
                .into_iter()
                .find(|l| notes.reserve(l, size::NOTE, (bx + off, by + off), pos));
            if let Some(label) = label {
                chart.draw_series(std::iter::once(
                    EmptyElement::at(at[0])
                        + Text::new(label, (off, off), text_style(size::NOTE).pos(pos)),
                ))?;
            }
        }
    }
    Ok(())
}

/// Pixel radius of the arrival-tolerance ring around a target at `px_per_m` (at least 4 px).
pub(super) fn tolerance_px(f: &Flight, px_per_m: f64) -> i32 {
    disc_px(f.scenario.sim.arrival_tolerance * px_per_m, 4)
}

/// Smallest body radius drawn (px): a body smaller than this on the map would vanish.
const BODY_PX_MIN: i32 = 3;

/// Pixel radius of a UAV body at `px_per_m`: the body radius rho to scale, at least
/// [`BODY_PX_MIN`].
pub(super) fn body_px(f: &Flight, px_per_m: f64) -> i32 {
    disc_px(f.scenario.phys.body_radius * px_per_m, BODY_PX_MIN)
}

/// Whether [`body_px`] draws the body to scale (not enlarged to its minimum).
pub(super) fn body_to_scale(f: &Flight, px_per_m: f64) -> bool {
    (f.scenario.phys.body_radius * px_per_m).round() >= BODY_PX_MIN as f64
}

/// Largest disc radius drawn (px): far beyond any canvas, and rasterising a larger one would
/// take minutes.
const DISC_PX_MAX: i32 = 100_000;

/// A radius of `px` pixels rounded, at least `min` and at most [`DISC_PX_MAX`] (NaN gives `min`).
fn disc_px(px: f64, min: i32) -> i32 {
    (px.round() as i32).clamp(min, DISC_PX_MAX)
}
