//! The `[[uav]]`, `[graph]` and `[[obstacle]]` blocks, and where UAVs may be placed among the
//! obstacles.

use super::error::Checker;
use super::file::{GraphFile, ObstacleFile, UavFile};
use super::{ObstacleSpec, ScenarioError, Uav};
use crate::model::check::{
    limits, require_at_most, require_coordinate, require_positive, require_velocity,
};
use crate::model::{Graph, MotionSpec, PhysParams, SimSettings};

/// The most UAVs, and the most obstacles, a scenario may have.
pub(crate) const MAX_BODIES: usize = 64;

/// The UAVs, numbered from 1 in messages; offsets are given for all or derived from the starts.
pub(super) fn uavs(raw: &[UavFile], ck: &Checker) -> Result<Vec<Uav>, ScenarioError> {
    if raw.is_empty() {
        return Err(ck.err(
            "uav",
            "no UAVs: give at least one [[uav]] table with start and target",
        ));
    }
    let given_offsets = raw.iter().filter(|u| u.offset.is_some()).count();
    if given_offsets != 0 && given_offsets != raw.len() {
        return Err(ck.err(
            "uav.offset",
            "give an offset for every UAV or for none (then they are derived from the starts)",
        ));
    }
    let s0 = raw[0].start.0;
    let mut uavs = Vec::with_capacity(raw.len());
    for (i, u) in raw.iter().enumerate() {
        let f = |name: &str| format!("uav[{}].{name}", i + 1);
        let start = ck.check(require_coordinate(&f("start"), u.start.0))?;
        let target = ck.check(require_coordinate(&f("target"), u.target.0))?;
        let velocity = ck.check(require_velocity(
            &f("velocity"),
            u.velocity.map(|p| p.0).unwrap_or([1.0, 1.0]),
        ))?;
        let offset = match u.offset {
            Some(o) => ck.check(require_coordinate(&f("offset"), o.0))?,
            None => [start[0] - s0[0], start[1] - s0[1]],
        };
        uavs.push(Uav {
            start,
            velocity,
            target,
            offset,
        });
    }
    let n = uavs.len();
    if n > MAX_BODIES {
        return Err(ck.err(
            "uav",
            format!("{n} UAVs; at most {MAX_BODIES} are supported"),
        ));
    }
    Ok(uavs)
}

/// A warning when the targets are not the formation's shape: UAV i's target relative to UAV 1's
/// differs from its offset relative to UAV 1's by more than the arrival tolerance `tol` (m).
/// Consensus then pulls towards the shape and the target term towards the targets, and the
/// UAVs settle between them, possibly outside the tolerance.
pub(super) fn shape_mismatch(uavs: &[Uav], tol: f64) -> Option<String> {
    let (g0, o0) = (uavs.first()?.target, uavs[0].offset);
    let (i, err) = uavs
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, u)| {
            let e = [
                (u.target[0] - g0[0]) - (u.offset[0] - o0[0]),
                (u.target[1] - g0[1]) - (u.offset[1] - o0[1]),
            ];
            (i, e[0].hypot(e[1]))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    (err > tol).then(|| {
        format!(
            "the targets do not match the formation offsets: UAV{}'s target is {err:.2} m from where the offsets place it relative to UAV1's target (arrival tolerance {tol} m); consensus and the target term pull apart, so the UAVs may never all arrive (give offsets equal to the target differences)",
            i + 1
        )
    })
}

/// The communication graph of `n` UAVs.
pub(super) fn graph(g: &GraphFile, n: usize, ck: &Checker) -> Result<Graph, ScenarioError> {
    match (&g.family, &g.adjacency) {
        (Some(_), Some(_)) => Err(ck.err("graph", "give either family or adjacency, not both")),
        (_, Some(rows)) => {
            if rows.len() != n {
                return Err(ck.err(
                    "graph.adjacency",
                    format!("has {} rows but the scenario has {n} UAVs", rows.len()),
                ));
            }
            Graph::from_rows(rows).map_err(|e| ck.err("graph.adjacency", e.to_string()))
        }
        (fam, None) => {
            let fam = fam.clone().unwrap_or_else(|| {
                if n == 4 {
                    "paper".into()
                } else {
                    "complete".into()
                }
            });
            Graph::family(&fam, n).map_err(|e| ck.err("graph.family", e.to_string()))
        }
    }
}

/// The obstacles, without exact duplicates unless `allow_duplicates`; each dropped or kept
/// duplicate is a warning.
pub(super) fn obstacles(
    raw: &[ObstacleFile],
    allow_duplicates: bool,
    phys: &PhysParams,
    ck: &Checker,
    warnings: &mut Vec<String>,
) -> Result<Vec<ObstacleSpec>, ScenarioError> {
    let mut obstacles: Vec<ObstacleSpec> = Vec::with_capacity(raw.len());
    for (o, ob) in raw.iter().enumerate() {
        let f = |name: &str| format!("obstacle[{}].{name}", o + 1);
        let motion = motion(ob, o, ck)?;
        let center = match (&motion, ob.center) {
            (MotionSpec::Waypoints { points, .. }, c) => {
                if c.is_some_and(|c| c.0 != points[0]) {
                    return Err(ck.err(
                        f("center"),
                        "differs from the first waypoint, where the obstacle starts: leave center out or give the first waypoint",
                    ));
                }
                points[0]
            }
            (_, Some(c)) => ck.check(require_coordinate(&f("center"), c.0))?,
            (_, None) => {
                return Err(ck.err(
                    f("center"),
                    "missing: give center = [x, y] (or waypoints, whose first point is the start)",
                ))
            }
        };
        let radius = ck.check(require_positive(
            &f("radius"),
            ob.radius.unwrap_or(phys.obstacle_radius),
        ))?;
        let radius = ck.check(require_at_most(
            &f("radius"),
            radius,
            limits::LENGTH_MAX,
            "m",
        ))?;
        let spec = ObstacleSpec {
            center,
            radius,
            motion,
        };
        if let Some(k) = obstacles.iter().position(|q| *q == spec) {
            if !allow_duplicates {
                warnings.push(format!(
                    "obstacle[{}] duplicates obstacle[{}] at ({}, {}); dropped (set allow_duplicates = true to keep it)",
                    o + 1,
                    k + 1,
                    center[0],
                    center[1]
                ));
                continue;
            }
            warnings.push(format!(
                "obstacle[{}] duplicates obstacle[{}]; kept (allow_duplicates = true)",
                o + 1,
                k + 1
            ));
        }
        obstacles.push(spec);
    }
    if obstacles.len() > MAX_BODIES {
        return Err(ck.err(
            "obstacle",
            format!(
                "{} obstacles; at most {MAX_BODIES} are supported",
                obstacles.len()
            ),
        ));
    }
    Ok(obstacles)
}

/// The motion of `[[obstacle]]` number `o` (from 0): `velocity`, or `waypoints` with `speed`,
/// or none.
fn motion(ob: &ObstacleFile, o: usize, ck: &Checker) -> Result<MotionSpec, ScenarioError> {
    let field = format!("obstacle[{}]", o + 1);
    if ob.bounce.is_some() && ob.velocity.is_none() {
        return Err(ck.err(
            format!("{field}.bounce"),
            "a bounce box needs a velocity = [vx, vy] (m/s) to move with",
        ));
    }
    let m = match (ob.velocity, &ob.waypoints, ob.speed) {
        (Some(_), Some(_), _) => {
            return Err(ck.err(
                field,
                "give either velocity or waypoints (with speed), not both",
            ))
        }
        (Some(_), None, Some(_)) => {
            return Err(ck.err(
                format!("{field}.speed"),
                "speed belongs to waypoints; with velocity the speed is |velocity|",
            ))
        }
        (Some(v), None, None) => match ob.bounce {
            Some([lo, hi]) => MotionSpec::Bounce {
                velocity: v.0,
                region_min: ck.check(require_coordinate(&format!("{field}.bounce"), lo.0))?,
                region_max: ck.check(require_coordinate(&format!("{field}.bounce"), hi.0))?,
            },
            None => MotionSpec::Velocity(v.0),
        },
        (None, Some(_), None) => {
            return Err(ck.err(
                format!("{field}.speed"),
                "missing: waypoints need a speed (m/s)",
            ))
        }
        (None, Some(w), Some(speed)) => MotionSpec::Waypoints {
            points: w.iter().map(|p| p.0).collect(),
            speed,
        },
        (None, None, Some(_)) => {
            return Err(ck.err(
                format!("{field}.speed"),
                "speed without waypoints: give waypoints = [[x, y], ...] too",
            ))
        }
        (None, None, None) => MotionSpec::Still,
    };
    let center = ob.center.map_or([0.0, 0.0], |c| c.0);
    ck.check(m.validate(&field, center))?;
    Ok(m)
}

/// Starts and targets lie outside every obstacle (body included) and no two bodies touch at
/// the start.
pub(super) fn placement(
    uavs: &[Uav],
    obstacles: &[ObstacleSpec],
    phys: &PhysParams,
    ck: &Checker,
) -> Result<(), ScenarioError> {
    for (i, u) in uavs.iter().enumerate() {
        for (o, ob) in obstacles.iter().enumerate() {
            let touch = ob.radius + phys.body_radius;
            for (what, p) in [("start", u.start), ("target", u.target)] {
                let d = ((p[0] - ob.center[0]).powi(2) + (p[1] - ob.center[1]).powi(2)).sqrt();
                if d <= touch {
                    return Err(ck.err(
                        format!("uav[{}].{what}", i + 1),
                        format!(
                            "({}, {}) is inside obstacle {} (centre ({}, {}), radius {} + body radius {}); it must be more than {touch} m from the centre",
                            p[0], p[1], o + 1, ob.center[0], ob.center[1], ob.radius, phys.body_radius
                        ),
                    ));
                }
            }
        }
    }
    for i in 0..uavs.len() {
        for j in (i + 1)..uavs.len() {
            let a = uavs[i].start;
            let b = uavs[j].start;
            if ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() <= 2.0 * phys.body_radius {
                return Err(ck.err(
                    format!("uav[{}].start", j + 1),
                    format!("overlaps uav[{}].start (bodies touch)", i + 1),
                ));
            }
        }
    }
    Ok(())
}

/// Some UAV starts outside its arrival tolerance: otherwise the mission is complete at step 0,
/// with no flight to measure, and a zero mission time would make the Reward undefined
/// (docs/model.md 3.11).
pub(super) fn mission(uavs: &[Uav], sim: &SimSettings, ck: &Checker) -> Result<(), ScenarioError> {
    let arrived = |u: &Uav| {
        ((u.start[0] - u.target[0]).powi(2) + (u.start[1] - u.target[1]).powi(2)).sqrt()
            < sim.arrival_tolerance
    };
    if uavs.iter().all(arrived) {
        return Err(ck.err(
            "uav",
            format!(
                "every UAV starts within sim.arrival_tolerance ({} m) of its target: the mission is complete at t = 0 and there is nothing to fly or score; move a start or a target",
                sim.arrival_tolerance
            ),
        ));
    }
    Ok(())
}
