//! Obstacle motion (docs/model.md "Obstacle motion"): an obstacle stands still, drifts at a
//! constant velocity, goes round a closed polyline of waypoints at a constant speed, or drifts
//! and bounces inside a box. Every kind has a closed-form position `p(t)`, so the scalar and
//! lane runners, the WGSL kernel and rapier compute the same position at a step without
//! integrating anything.

use crate::model::check::{require_coordinate, require_finite, require_positive, ParamError};
use crate::real::{Real, V2};

/// Fastest an obstacle may move (m/s): a fast ground vehicle or another UAV. At the default
/// dt = 0.01 s it moves at most 0.5 m (the default obstacle radius) per step, so the collision
/// judge, which samples the distance once per step, cannot step over a UAV in one step.
pub const MAX_OBSTACLE_SPEED: f64 = 50.0;

/// `s` (m/s) when it is finite and at most [`MAX_OBSTACLE_SPEED`].
pub fn require_obstacle_speed(field: &str, s: f64) -> Result<f64, ParamError> {
    require_finite(field, s)?;
    if s <= MAX_OBSTACLE_SPEED {
        Ok(s)
    } else {
        Err(ParamError::new(
            field,
            format!(
                "an obstacle speed of {s} m/s is above the {MAX_OBSTACLE_SPEED} m/s allowed (docs/model.md, Obstacle motion)"
            ),
        ))
    }
}

/// Most waypoints of one obstacle's polyline.
pub const MAX_WAYPOINTS: usize = 64;

/// How an obstacle moves, as the scenario gives it (f64, m and m/s).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum MotionSpec {
    /// Stands at its centre (the default).
    #[default]
    Still,
    /// `p(t) = c + v t`, velocity `v` (m/s).
    Velocity([f64; 2]),
    /// Round the closed polyline `points[0] -> points[1] -> ... -> points[0]` (m) at `speed`
    /// (m/s), starting at `points[0]`.
    Waypoints { points: Vec<[f64; 2]>, speed: f64 },
    /// `c + v t` folded back into `[region_min, region_max]` (m) per axis: a specular
    /// reflection at each wall. The centre bounces, not the rim.
    Bounce {
        velocity: [f64; 2],
        region_min: [f64; 2],
        region_max: [f64; 2],
    },
}

impl MotionSpec {
    pub fn is_still(&self) -> bool {
        matches!(self, MotionSpec::Still)
    }

    /// Checks the values of `field` (e.g. `obstacle[2]`): finite, points within the coordinate
    /// bound, at least 2 waypoints enclosing a non-zero length, a non-empty bounce box holding
    /// `center`, and no speed above [`MAX_OBSTACLE_SPEED`].
    pub fn validate(&self, field: &str, center: [f64; 2]) -> Result<(), ParamError> {
        let speed = require_obstacle_speed;
        match self {
            MotionSpec::Still => Ok(()),
            MotionSpec::Velocity(v) => {
                let key = format!("{field}.velocity");
                require_finite(&key, v[0])?;
                require_finite(&key, v[1])?;
                speed(&key, v[0].hypot(v[1])).map(|_| ())
            }
            MotionSpec::Waypoints { points, speed: s } => {
                let key = format!("{field}.waypoints");
                if points.len() < 2 {
                    return Err(ParamError::new(
                        &key,
                        format!(
                            "{} point(s): a closed polyline needs at least 2 waypoints [[x, y], ...]",
                            points.len()
                        ),
                    ));
                }
                if points.len() > MAX_WAYPOINTS {
                    return Err(ParamError::new(
                        &key,
                        format!(
                            "{} points; at most {MAX_WAYPOINTS} are supported",
                            points.len()
                        ),
                    ));
                }
                for (k, &p) in points.iter().enumerate() {
                    require_coordinate(&format!("{key}[{}]", k + 1), p)?;
                }
                if perimeter(points) <= 0.0 {
                    return Err(ParamError::new(
                        &key,
                        "every waypoint is the same point: the polyline has zero length",
                    ));
                }
                let key = format!("{field}.speed");
                require_positive(&key, *s)?;
                speed(&key, *s).map(|_| ())
            }
            MotionSpec::Bounce {
                velocity,
                region_min,
                region_max,
            } => {
                let key = format!("{field}.velocity");
                require_finite(&key, velocity[0])?;
                require_finite(&key, velocity[1])?;
                speed(&key, velocity[0].hypot(velocity[1]))?;
                let inside = (0..2).all(|a| {
                    region_min[a] < region_max[a]
                        && region_min[a] <= center[a]
                        && center[a] <= region_max[a]
                });
                if !inside {
                    return Err(ParamError::new(
                        field,
                        "the bounce region must be non-empty and hold the obstacle's centre",
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Length of the closed polyline through `points` (m), in f64.
fn perimeter(points: &[[f64; 2]]) -> f64 {
    let m = points.len();
    (0..m)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % m]);
            (b[0] - a[0]).hypot(b[1] - a[1])
        })
        .sum()
}

/// One vertex of a polyline table: its position (m) and the arc length from the first vertex
/// (m). A loop's table ends with its first vertex again at the perimeter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vertex<T> {
    pub at: V2<T>,
    pub arc: T,
}

/// One obstacle's motion in float type `T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Motion<T> {
    Still,
    Drift {
        velocity: V2<T>,
    },
    /// Vertices `first..first + count` of the [`Movement`]'s table (the closing vertex
    /// included), at `speed` (m/s); `perimeter` is the last vertex's arc (m).
    Loop {
        speed: T,
        perimeter: T,
        first: u32,
        count: u32,
    },
    Bounce {
        velocity: V2<T>,
        lo: V2<T>,
        hi: V2<T>,
    },
}

/// The motion of every obstacle of one field or scenario, in list order, and the polyline
/// vertices they share. `motions` is empty when nothing moves: the runners then skip every
/// motion step, so a still world flies exactly as without motion.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Movement<T> {
    pub motions: Vec<Motion<T>>,
    pub vertices: Vec<Vertex<T>>,
}

impl<T: Real> Movement<T> {
    /// The movement of obstacles with these specs (empty when all stand still). Arc lengths are
    /// summed in f64 and then rounded, so every float type and backend reads the same table.
    pub fn new<'a>(specs: impl IntoIterator<Item = &'a MotionSpec>) -> Self {
        let specs: Vec<&MotionSpec> = specs.into_iter().collect();
        if specs.iter().all(|s| s.is_still()) {
            return Self::default();
        }
        let mut vertices = Vec::new();
        let motions = specs
            .iter()
            .map(|s| match s {
                MotionSpec::Still => Motion::Still,
                MotionSpec::Velocity(v) => Motion::Drift {
                    velocity: V2::of(*v),
                },
                MotionSpec::Waypoints { points, speed } => {
                    let first = vertices.len() as u32;
                    let mut arc = 0.0;
                    let m = points.len();
                    for k in 0..=m {
                        let p = points[k % m];
                        if k > 0 {
                            let q = points[k - 1];
                            arc += (p[0] - q[0]).hypot(p[1] - q[1]);
                        }
                        vertices.push(Vertex {
                            at: V2::of(p),
                            arc: T::of(arc),
                        });
                    }
                    Motion::Loop {
                        speed: T::of(*speed),
                        perimeter: T::of(arc),
                        first,
                        count: (m + 1) as u32,
                    }
                }
                MotionSpec::Bounce {
                    velocity,
                    region_min,
                    region_max,
                } => Motion::Bounce {
                    velocity: V2::of(*velocity),
                    lo: V2::of(*region_min),
                    hi: V2::of(*region_max),
                },
            })
            .collect();
        Self { motions, vertices }
    }

    /// Whether some obstacle moves.
    pub fn moves(&self) -> bool {
        !self.motions.is_empty()
    }

    /// Centre (m) at time `t` (s) of obstacle `o`, which stands at `c0` at t = 0.
    #[inline]
    pub fn position(&self, o: usize, c0: V2<T>, t: T) -> V2<T> {
        match self.motions.get(o) {
            None => c0,
            Some(m) => obstacle_position(m, &self.vertices, c0, t),
        }
    }
}

/// Time (s) of step `k` at step `dt` (s) as the motion reads it: `f32(k) * dt` in the kernel.
#[inline]
pub fn motion_time<T: Real>(k: u32, dt: T) -> T {
    T::of(k as f64) * dt
}

/// `s` folded into `[0, span]` by reflection at both ends: a triangle wave of period `2 span`.
#[inline]
pub fn fold<T: Real>(s: T, span: T) -> T {
    let period = span + span;
    let m = s - period * (s / period).floor();
    if m > span {
        period - m
    } else {
        m
    }
}

/// The closed-form centre `p(t)` (m) of an obstacle moving by `m`, standing at `c0` at t = 0
/// (a loop starts at its first vertex whatever `c0`). docs/model.md "Obstacle motion".
#[inline]
pub fn obstacle_position<T: Real>(m: &Motion<T>, vertices: &[Vertex<T>], c0: V2<T>, t: T) -> V2<T> {
    match *m {
        Motion::Still => c0,
        Motion::Drift { velocity } => V2::new(c0.x + velocity.x * t, c0.y + velocity.y * t),
        Motion::Bounce { velocity, lo, hi } => V2::new(
            lo.x + fold(c0.x - lo.x + velocity.x * t, hi.x - lo.x),
            lo.y + fold(c0.y - lo.y + velocity.y * t, hi.y - lo.y),
        ),
        Motion::Loop {
            speed,
            perimeter,
            first,
            count,
        } => {
            let path = &vertices[first as usize..(first + count) as usize];
            let travelled = speed * t;
            let s = travelled - perimeter * (travelled / perimeter).floor();
            // The segment whose arc interval holds s; zero-length segments are never picked.
            for w in path.windows(2) {
                if s < w[1].arc {
                    let f = (s - w[0].arc) / (w[1].arc - w[0].arc);
                    return V2::new(
                        w[0].at.x + (w[1].at.x - w[0].at.x) * f,
                        w[0].at.y + (w[1].at.y - w[0].at.y) * f,
                    );
                }
            }
            path[0].at
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(m: &Movement<f64>, c0: [f64; 2], t: f64) -> [f64; 2] {
        m.position(0, V2::of(c0), t).to_f64()
    }

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9
    }

    #[test]
    fn still_obstacles_give_an_empty_movement() {
        let m = Movement::<f32>::new(&[MotionSpec::Still, MotionSpec::Still]);
        assert!(!m.moves());
        assert_eq!(m.position(1, V2::new(1.0, 2.0), 7.0), V2::new(1.0, 2.0));
    }

    #[test]
    fn drift_is_linear_in_time() {
        let m = Movement::new(&[MotionSpec::Velocity([1.5, -2.0])]);
        assert!(close(at(&m, [1.0, 1.0], 2.0), [4.0, -3.0]));
        assert!(close(at(&m, [1.0, 1.0], 0.0), [1.0, 1.0]));
    }

    #[test]
    fn a_loop_goes_round_its_polyline_and_repeats() {
        // A 4 m x 2 m rectangle, perimeter 12 m, at 2 m/s: 6 s per lap.
        let pts = vec![[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]];
        let m = Movement::new(&[MotionSpec::Waypoints {
            points: pts,
            speed: 2.0,
        }]);
        let c0 = [9.0, 9.0]; // ignored: a loop starts at its first waypoint
        assert!(close(at(&m, c0, 0.0), [0.0, 0.0]));
        assert!(close(at(&m, c0, 1.0), [2.0, 0.0]));
        assert!(close(at(&m, c0, 2.5), [4.0, 1.0]));
        assert!(close(at(&m, c0, 4.0), [2.0, 2.0]));
        assert!(close(at(&m, c0, 5.5), [0.0, 1.0]));
        assert!(close(at(&m, c0, 6.0 + 2.5), [4.0, 1.0]));
        // Two points: there and back.
        let m = Movement::new(&[MotionSpec::Waypoints {
            points: vec![[0.0, 0.0], [3.0, 0.0]],
            speed: 1.0,
        }]);
        assert!(close(at(&m, c0, 4.0), [2.0, 0.0]));
    }

    #[test]
    fn a_bounce_reflects_at_the_walls_and_stays_inside() {
        let m = Movement::new(&[MotionSpec::Bounce {
            velocity: [1.0, 0.5],
            region_min: [0.0, 0.0],
            region_max: [4.0, 10.0],
        }]);
        // x: 3 -> 4 at t = 1, back to 0 at t = 5, 1 at t = 6.
        assert!(close(at(&m, [3.0, 5.0], 1.0), [4.0, 5.5]));
        assert!(close(at(&m, [3.0, 5.0], 3.0), [2.0, 6.5]));
        assert!(close(at(&m, [3.0, 5.0], 6.0), [1.0, 8.0]));
        for k in 0..2000 {
            let p = at(&m, [3.0, 5.0], k as f64 * 0.37);
            assert!(
                (0.0..=4.0).contains(&p[0]) && (0.0..=10.0).contains(&p[1]),
                "{p:?}"
            );
        }
        // The path is continuous: no jump larger than |v| dt.
        let mut last = at(&m, [3.0, 5.0], 0.0);
        for k in 1..5000 {
            let p = at(&m, [3.0, 5.0], k as f64 * 0.01);
            assert!((p[0] - last[0]).hypot(p[1] - last[1]) <= 1.2 * 0.01 + 1e-9);
            last = p;
        }
    }

    #[test]
    fn bad_motions_are_refused_naming_the_key() {
        let c = [0.0, 0.0];
        let e = |m: MotionSpec| m.validate("obstacle[1]", c).unwrap_err().field;
        let one = MotionSpec::Waypoints {
            points: vec![[1.0, 1.0]],
            speed: 1.0,
        };
        assert_eq!(e(one), "obstacle[1].waypoints");
        let zero = MotionSpec::Waypoints {
            points: vec![[1.0, 1.0], [1.0, 1.0]],
            speed: 1.0,
        };
        assert_eq!(e(zero), "obstacle[1].waypoints");
        let fast = MotionSpec::Waypoints {
            points: vec![[1.0, 1.0], [2.0, 1.0]],
            speed: 51.0,
        };
        assert_eq!(e(fast), "obstacle[1].speed");
        assert_eq!(
            e(MotionSpec::Velocity([40.0, 40.0])),
            "obstacle[1].velocity"
        );
        assert_eq!(
            e(MotionSpec::Velocity([f64::NAN, 0.0])),
            "obstacle[1].velocity"
        );
        let ok = MotionSpec::Waypoints {
            points: vec![[1.0, 1.0], [2.0, 1.0]],
            speed: 3.0,
        };
        assert!(ok.validate("obstacle[1]", c).is_ok());
    }
}
