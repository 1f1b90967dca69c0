//! The stable JSON form of an episode's metrics (`metrics.json`, `run --format json`).
//! Keys listed in the README are stable; more may be added.

use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use serde_json::{json, Value};

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// Overall outcome string: "arrived" | "trapped" | "collided" | "timeout" | "numeric_fault".
pub fn outcome_name(o: Outcome) -> &'static str {
    o.name()
}

/// Builds the metrics document. UAV and obstacle numbers are 1-based as in the paper.
pub fn metrics_json(sc: &Scenario, s: &EpisodeSummary, c1: f64, c2: f64) -> Value {
    let collisions: Vec<Value> = s
        .collision
        .iter()
        .map(|c| {
            // `other` is the obstacle number for uav-obstacle, the UAV number for uav-uav (1-based).
            let kind = match c.kind {
                CollisionKind::UavObstacle => "uav-obstacle",
                CollisionKind::UavUav => "uav-uav",
            };
            json!({"t": c.t, "kind": kind, "uav": c.uav + 1, "other": c.other + 1})
        })
        .collect();
    let per_uav: Vec<Value> = (0..sc.n())
        .map(|i| {
            let hit = s
                .collision
                .filter(|c| c.uav == i || (c.kind == CollisionKind::UavUav && c.other == i));
            let outcome = match (hit, s.outcome) {
                (Some(c), _) if c.kind == CollisionKind::UavObstacle => {
                    json!({"kind": "collided_obstacle", "t": c.t, "obstacle": c.other + 1})
                }
                (Some(c), _) => {
                    let other = if c.uav == i { c.other } else { c.uav };
                    json!({"kind": "collided_uav", "t": c.t, "uav": other + 1})
                }
                (None, Outcome::Arrived) => json!({"kind": "arrived", "t": s.arrival_time[i]}),
                (None, Outcome::Trapped) if s.stuck.contains(&i) => {
                    json!({"kind": "trapped", "t": s.t_end})
                }
                (None, Outcome::Timeout) if s.stuck.contains(&i) => {
                    json!({"kind": "timeout", "t": s.t_end})
                }
                // The run ended for another UAV's reason; this one was at its target.
                (None, Outcome::Trapped | Outcome::Timeout) => {
                    json!({"kind": "arrived", "t": s.arrival_time[i]})
                }
                _ => json!({"kind": "in_flight", "t": s.t_end}),
            };
            json!({
                "uav": i + 1,
                "outcome": outcome,
                "arrival_time_s": s.arrival_time[i],
                "escape_entry_s": s.escape_entry[i],
                "path_length_m": s.path_length[i],
                "time_free_s": s.mode_time[i][0],
                "time_apf_s": s.mode_time[i][1],
                "time_escape_s": s.mode_time[i][2],
            })
        })
        .collect();
    let w = sc.controller.weights;
    json!({
        "scenario": sc.name,
        "controller": sc.controller_label(),
        "weights": {"wp": w.wp, "wv": w.wv, "wc": w.wc},
        "outcome": outcome_name(s.outcome),
        "mission_time_s": s.mission_time,
        "t_end_s": s.t_end,
        "collisions": collisions,
        "min_clearance_m": num(s.min_clearance),
        "min_obstacle_distance_m": num(s.min_obstacle_distance),
        "max_spacing_m": s.max_spacing,
        "min_spacing_m": s.min_spacing,
        "max_spacing_change_m": s.max_spacing_change,
        "formation_error_integral": s.formation_error_integral,
        "control_effort": s.control_effort,
        "peak_speed_mps": s.peak_speed,
        "peak_axis_speed_mps": s.peak_axis_speed,
        "escape_uavs": s.escape_uavs().iter().map(|i| i + 1).collect::<Vec<_>>(),
        "reward": num(s.reward(c1, c2)),
        "c1": c1,
        "c2": c2,
        "stuck_uavs": s.stuck.iter().map(|i| i + 1).collect::<Vec<_>>(),
        "numeric_fault": s.numeric_fault,
        "uavs": per_uav,
        "warnings": sc.warnings,
    })
}
