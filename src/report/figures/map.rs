//! The x-y map of the path map and the animation: bounds that hold the whole flight, one metre the
//! same length on both axes, and the obstacles with their field radius d0.

use super::frame::{mesh, text_style, xy_chart, Chart, DrawResult, MARGIN, X_LABEL, Y_LABEL};
use super::inputs::Flight;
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

/// Expands `lo..hi` so that one metre has the same length in pixels on both axes of an area of
/// `w x h` pixels.
fn equal_aspect(lo: [f64; 2], hi: [f64; 2], w: u32, h: u32) -> ([f64; 2], [f64; 2]) {
    let (sx, sy) = (hi[0] - lo[0], hi[1] - lo[1]);
    let want = w.max(1) as f64 / h.max(1) as f64;
    let (nx, ny) = if sx / sy < want {
        (sy * want, sy)
    } else {
        (sx, sx / want)
    };
    let (cx, cy) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
    (
        [cx - nx / 2.0, cy - ny / 2.0],
        [cx + nx / 2.0, cy + ny / 2.0],
    )
}

/// Builds an equal-aspect x-y chart of flight `f` on `area` with tick labels of `tick_px` and
/// axis descriptions of `axis_px` pixels; returns it with its scale (pixels per metre).
pub(super) fn map_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    f: &Flight,
    tick_px: f64,
    axis_px: f64,
) -> DrawResult<(Chart<'a, DB>, f64)>
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = map_bounds(f);
    let (w, h) = area.dim_in_pixel();
    let (lo, hi) = equal_aspect(
        lo,
        hi,
        w.saturating_sub(2 * MARGIN + Y_LABEL),
        h.saturating_sub(2 * MARGIN + X_LABEL),
    );
    let mut chart = xy_chart(area, lo[0]..hi[0], lo[1]..hi[1])?;
    mesh(&mut chart, tick_px, axis_px)
        .x_desc("x [m]")
        .y_desc("y [m]")
        .x_labels(10)
        .y_labels(10)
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

/// Obstacles: light field disc of radius d0 with its ring, the body, and (with `names`) a name.
/// With `times` empty (a map of the whole flight) a moving obstacle is drawn where it starts,
/// with its track over the flight dashed and its body's outline where it is at the end; with
/// `times` (a frame or snapshots) it is drawn where it is at each of them, on its track.
pub(super) fn draw_obstacles<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    f: &Flight,
    px_per_m: f64,
    names: bool,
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
        if names {
            let off = px(o.radius) + 6;
            chart.draw_series(std::iter::once(
                EmptyElement::at(at[0])
                    + Text::new(
                        format!("obstacle {}", k + 1),
                        (off, off),
                        text_style(size::NOTE).pos(Pos::new(HPos::Left, VPos::Top)),
                    ),
            ))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_gives_same_scale_on_both_axes() {
        let (lo, hi) = equal_aspect([0.0, 0.0], [10.0, 20.0], 800, 400);
        let sx = 800.0 / (hi[0] - lo[0]);
        let sy = 400.0 / (hi[1] - lo[1]);
        assert!((sx - sy).abs() < 1e-9);
        // The original box is still inside.
        assert!(lo[0] <= 0.0 && lo[1] <= 0.0 && hi[0] >= 10.0 && hi[1] >= 20.0);
    }
}
