//! Random obstacle fields (docs/model.md section 5), drawn to a scenario's [`FieldSpec`]. Field `k`
//! of a sweep depends only on `(seed, k)`: the generator is a ChaCha stream selected by `k`, so
//! results never depend on thread count, shard split or evaluation order.

use crate::model::{MotionSpec, Movement};
use crate::real::Real;
use crate::scenario::{FieldSpec, ObstacleSpec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Why a field could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FieldError {
    /// `obstacle` counts from 1, like every obstacle in messages.
    #[error("random field {field}: could not place obstacle {obstacle} after {tries} {} (constraints too tight: count, region, min_clearance, min_separation or on_path_distance)", if *tries == 1 { "try" } else { "tries" })]
    Infeasible {
        field: u64,
        obstacle: u32,
        tries: u32,
    },
    #[error("random field: region_min must be below region_max in both coordinates")]
    EmptyRegion,
}

/// A field generator failure as the user's error: it names the scenario file and the block
/// that set the generator (or the standard one it fell back to), so the one line says what to
/// change.
pub fn field_error(e: FieldError, sc: &crate::scenario::Scenario) -> crate::error::Error {
    let block = if sc.random_field.is_some() {
        "[random_field]"
    } else {
        "the standard random field (the scenario has no [random_field] block)"
    };
    crate::error::Error::io(&sc.source, format!("{block}: {e}"))
}

/// One generated field: obstacle centres (m) at t = 0 and radius (m), and how they move.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Field {
    pub index: u64,
    pub centers: Vec<[f64; 2]>,
    pub radius: f64,
    /// Velocity of each obstacle (m/s) when they move ([`FieldSpec::obstacle_speed`]), each
    /// bouncing inside `bounce`; empty when they stand still.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocities: Vec<[f64; 2]>,
    /// The box `[min, max]` (m) the moving centres bounce in (the generator's region).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounce: Option<[[f64; 2]; 2]>,
}

impl Field {
    /// Obstacles standing still at `centers`.
    pub fn still(index: u64, centers: Vec<[f64; 2]>, radius: f64) -> Self {
        Self {
            index,
            centers,
            radius,
            velocities: Vec::new(),
            bounce: None,
        }
    }

    /// Each obstacle's motion, in list order.
    pub fn motions(&self) -> Vec<MotionSpec> {
        (0..self.centers.len())
            .map(|o| match (self.velocities.get(o), self.bounce) {
                (Some(&v), Some([lo, hi])) => MotionSpec::Bounce {
                    velocity: v,
                    region_min: lo,
                    region_max: hi,
                },
                (Some(&v), None) => MotionSpec::Velocity(v),
                _ => MotionSpec::Still,
            })
            .collect()
    }

    /// The obstacles' motion in float type `T` (empty when they stand still).
    pub fn movement<T: Real>(&self) -> Movement<T> {
        Movement::new(&self.motions())
    }

    /// Whether the obstacles move.
    pub fn moves(&self) -> bool {
        self.velocities.iter().any(|v| *v != [0.0, 0.0])
    }

    /// The field's obstacles as scenario obstacles.
    pub fn obstacle_specs(&self) -> Vec<ObstacleSpec> {
        self.centers
            .iter()
            .zip(self.motions())
            .map(|(&center, motion)| ObstacleSpec {
                center,
                radius: self.radius,
                motion,
            })
            .collect()
    }
}

fn dist_to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let l2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if l2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1]];
    (q[0] * q[0] + q[1] * q[1]).sqrt()
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

fn centroid(p: &[[f64; 2]]) -> [f64; 2] {
    let n = p.len().max(1) as f64;
    [
        p.iter().map(|q| q[0]).sum::<f64>() / n,
        p.iter().map(|q| q[1]).sum::<f64>() / n,
    ]
}

/// Most distance tests (a candidate centre against one start, target or placed obstacle) spent on
/// one field before it is declared infeasible: bounds the time of a field whatever `count` and
/// `max_tries` are (about 0.1 s).
pub const MAX_DISTANCE_TESTS: u64 = 50_000_000;

/// Draws field `index` of the sweep with master `seed`, for the given starts and targets. Each
/// obstacle gets `spec.max_tries` draws, and the whole field [`MAX_DISTANCE_TESTS`].
pub fn generate(
    spec: &FieldSpec,
    seed: u64,
    index: u64,
    starts: &[[f64; 2]],
    targets: &[[f64; 2]],
) -> Result<Field, FieldError> {
    if !(spec.region_min[0] < spec.region_max[0] && spec.region_min[1] < spec.region_max[1]) {
        return Err(FieldError::EmptyRegion);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Stream 0 is reserved for candidates' sampler; fields use streams 2^32 + k.
    rng.set_stream((1u64 << 32) | index);
    let a = centroid(starts);
    let b = centroid(targets);
    let mut centers: Vec<[f64; 2]> = Vec::new();
    let max_tries = spec.max_tries.max(1);
    let fixed = (starts.len() + targets.len()) as u64;
    let mut tests = 0u64;
    let mut all_tries = 0u64;
    for o in 0..spec.count {
        let mut placed = false;
        let mut tries = 0u32;
        while tries < max_tries {
            tests += fixed + centers.len() as u64;
            if tests > MAX_DISTANCE_TESTS {
                return Err(FieldError::Infeasible {
                    field: index,
                    obstacle: o + 1,
                    tries: all_tries.min(u32::MAX as u64) as u32,
                });
            }
            tries += 1;
            all_tries += 1;
            let c = [
                rng.random_range(spec.region_min[0]..spec.region_max[0]),
                rng.random_range(spec.region_min[1]..spec.region_max[1]),
            ];
            // The radius term keeps an obstacle off every start and target even for a spec
            // whose min_clearance is below its radius (the scenario's validation rejects those).
            if starts
                .iter()
                .chain(targets)
                .any(|&p| dist(p, c) < spec.min_clearance || dist(p, c) <= spec.radius)
            {
                continue;
            }
            if centers.iter().any(|&q| dist(q, c) < spec.min_separation) {
                continue;
            }
            if o == 0 && dist_to_segment(c, a, b) > spec.on_path_distance {
                continue;
            }
            centers.push(c);
            placed = true;
            break;
        }
        if !placed {
            return Err(FieldError::Infeasible {
                field: index,
                obstacle: o + 1,
                tries,
            });
        }
    }
    // Velocities are drawn after every centre, so a still field's centres are those of a
    // moving one.
    let [lo, hi] = spec.obstacle_speed;
    let (velocities, bounce) = if hi > 0.0 {
        let v = (0..centers.len())
            .map(|_| {
                let speed = rng.random_range(lo..=hi);
                let heading = rng.random_range(0.0..std::f64::consts::TAU);
                [speed * heading.cos(), speed * heading.sin()]
            })
            .collect();
        (v, Some([spec.region_min, spec.region_max]))
    } else {
        (Vec::new(), None)
    };
    Ok(Field {
        index,
        centers,
        radius: spec.radius,
        velocities,
        bounce,
    })
}

/// The scenario's own obstacles as one field (they must share one radius, as a field's do);
/// `flag` is the option that asked for them, for the messages.
pub fn own_field(sc: &crate::scenario::Scenario, flag: &str) -> crate::error::Result<Field> {
    let radius = sc
        .obstacles
        .first()
        .map_or(sc.phys.obstacle_radius, |o| o.radius);
    if sc.obstacles.iter().any(|o| o.radius != radius) {
        return Err(crate::error::Error::Usage(format!(
            "{flag} flies the scenario's own obstacles, but {} gives obstacles of different radii; the evaluators take one radius per field: give --fields N for random fields",
            sc.source
        )));
    }
    if sc
        .obstacles
        .iter()
        .any(|o| o.motion != crate::model::MotionSpec::Still)
    {
        return Err(crate::error::Error::Usage(format!(
            "{flag} flies the scenario's own obstacles, but {} moves some of them; the evaluators move random-field obstacles only: give --fields N (with [random_field] obstacle_speed for moving ones)",
            sc.source
        )));
    }
    Ok(Field::still(
        0,
        sc.obstacles.iter().map(|o| o.center).collect(),
        radius,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const STARTS: [[f64; 2]; 4] = [[0.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [-1.0, -1.0]];
    const TARGETS: [[f64; 2]; 4] = [[20.0, 20.0], [19.0, 20.0], [20.0, 19.0], [19.0, 19.0]];

    fn check(spec: &FieldSpec, f: &Field) {
        assert_eq!(f.centers.len(), spec.count as usize);
        for (o, &c) in f.centers.iter().enumerate() {
            assert!(c[0] >= spec.region_min[0] && c[0] < spec.region_max[0]);
            assert!(c[1] >= spec.region_min[1] && c[1] < spec.region_max[1]);
            for &p in STARTS.iter().chain(&TARGETS) {
                assert!(dist(p, c) >= spec.min_clearance);
            }
            for &q in &f.centers[..o] {
                assert!(dist(q, c) >= spec.min_separation);
            }
        }
        let a = centroid(&STARTS);
        let b = centroid(&TARGETS);
        assert!(dist_to_segment(f.centers[0], a, b) <= spec.on_path_distance);
    }

    #[test]
    fn ten_thousand_fields_honour_every_constraint() {
        for spec in [FieldSpec::standard(), FieldSpec::dense()] {
            for k in 0..5000 {
                let f = generate(&spec, 99, k, &STARTS, &TARGETS).unwrap();
                check(&spec, &f);
            }
        }
    }

    #[test]
    fn field_depends_only_on_seed_and_index() {
        let s = FieldSpec::standard();
        let a = generate(&s, 7, 12, &STARTS, &TARGETS).unwrap();
        let b = generate(&s, 7, 12, &STARTS, &TARGETS).unwrap();
        assert_eq!(a, b);
        let c = generate(&s, 8, 12, &STARTS, &TARGETS).unwrap();
        assert_ne!(a.centers, c.centers);
        let d = generate(&s, 7, 13, &STARTS, &TARGETS).unwrap();
        assert_ne!(a.centers, d.centers);
    }

    #[test]
    fn impossible_constraints_give_typed_error() {
        let spec = FieldSpec {
            min_separation: 100.0,
            max_tries: 200,
            ..FieldSpec::standard()
        };
        let e = generate(&spec, 1, 0, &STARTS, &TARGETS).unwrap_err();
        assert!(
            matches!(e, FieldError::Infeasible { obstacle: 2, .. }),
            "{e}"
        );
    }

    #[test]
    fn no_obstacle_body_covers_a_start_or_target_even_without_clearance() {
        let spec = FieldSpec {
            count: 3,
            radius: 3.0,
            min_clearance: 0.0,
            min_separation: 0.0,
            on_path_distance: 100.0,
            region_min: [-2.0, -2.0],
            region_max: [2.0, 2.0],
            ..FieldSpec::standard()
        };
        for k in 0..200 {
            if let Ok(f) = generate(&spec, 3, k, &STARTS, &TARGETS) {
                for &c in &f.centers {
                    for &p in STARTS.iter().chain(&TARGETS) {
                        assert!(dist(p, c) > spec.radius, "field {k}: {c:?} covers {p:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn an_infeasible_field_counts_obstacles_from_1_and_words_one_try() {
        let spec = FieldSpec {
            min_clearance: 1e5,
            max_tries: 0,
            ..FieldSpec::standard()
        };
        let e = generate(&spec, 1, 0, &STARTS, &TARGETS).unwrap_err();
        assert!(
            matches!(
                e,
                FieldError::Infeasible {
                    obstacle: 1,
                    tries: 1,
                    ..
                }
            ),
            "{e}"
        );
        let msg = e.to_string();
        assert!(msg.contains("obstacle 1 after 1 try "), "{msg}");
    }

    #[test]
    fn a_huge_obstacle_count_gives_up_within_the_distance_test_budget() {
        // A million obstacles that would fit individually: placing them all costs O(count^2)
        // distance tests, so the generator stops at its budget with the typed error.
        let spec = FieldSpec {
            count: 1_000_000,
            radius: 0.01,
            min_separation: 0.0,
            min_clearance: 0.0,
            on_path_distance: 1e9,
            ..FieldSpec::standard()
        };
        let e = generate(&spec, 1, 0, &STARTS, &TARGETS).unwrap_err();
        // It stopped at the budget, long before the last obstacle.
        match e {
            FieldError::Infeasible { obstacle, .. } => assert!(obstacle < 100_000, "{obstacle}"),
            _ => panic!("{e}"),
        }
    }
}
