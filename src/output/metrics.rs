//! `metrics.json` (and `run --format json`, one entry of `compare --format json`): the stable
//! JSON form of an episode's metrics. Keys listed in the README are stable; more may be added.
//! UAV and obstacle numbers are 1-based as in the paper.

use crate::output::{finite_or_null, WeightsDoc};
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use serde::Serialize;

/// Format version of `metrics.json`.
pub const METRICS_VERSION: u32 = 1;

/// The metrics document of one episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricsDoc {
    /// Formation-integrity coefficient of the Reward (1/m).
    pub c1: f64,
    /// Mission-time coefficient of the Reward (1/s).
    pub c2: f64,
    /// The first collision, if any (the run stops there).
    pub collisions: Vec<CollisionDoc>,
    pub control_effort: f64,
    pub controller: String,
    /// UAVs that entered ESCAPE mode.
    pub escape_uavs: Vec<usize>,
    pub formation_error_integral: f64,
    pub max_spacing_change_m: f64,
    pub max_spacing_m: f64,
    /// Smallest gap between a UAV body and an obstacle surface (m).
    #[serde(serialize_with = "finite_or_null")]
    pub min_clearance_m: f64,
    /// Closest approach of a UAV centre to an obstacle centre (m).
    #[serde(serialize_with = "finite_or_null")]
    pub min_obstacle_distance_m: f64,
    pub min_spacing_m: f64,
    /// Null unless every UAV arrived (s).
    pub mission_time_s: Option<f64>,
    pub numeric_fault: Option<String>,
    /// "arrived" | "trapped" | "collided" | "timeout" | "numeric_fault".
    pub outcome: &'static str,
    pub peak_axis_speed_mps: f64,
    pub peak_speed_mps: f64,
    /// The controller preset of a `compare` row; absent elsewhere.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<&'static str>,
    /// docs/model.md section 5 Reward; null for -inf (no arrival).
    #[serde(serialize_with = "finite_or_null")]
    pub reward: f64,
    pub scenario: String,
    pub stuck_uavs: Vec<usize>,
    pub t_end_s: f64,
    pub uavs: Vec<UavDoc>,
    /// [`METRICS_VERSION`].
    pub version: u32,
    /// The scenario loader's warnings.
    pub warnings: Vec<String>,
    pub weights: WeightsDoc,
}

/// A collision: `other` is the obstacle number for uav-obstacle, the UAV number for uav-uav.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionDoc {
    /// "uav-obstacle" | "uav-uav".
    pub kind: &'static str,
    pub other: usize,
    pub t: f64,
    pub uav: usize,
}

/// One UAV's record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UavDoc {
    pub arrival_time_s: Option<f64>,
    pub escape_entry_s: Option<f64>,
    pub outcome: UavOutcome,
    pub path_length_m: f64,
    pub time_apf_s: f64,
    pub time_escape_s: f64,
    pub time_free_s: f64,
    pub uav: usize,
}

/// How one UAV's flight ended, with the time (s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum UavOutcome {
    CollidedObstacle { obstacle: usize, t: f64 },
    CollidedUav { t: f64, uav: usize },
    Arrived { t: Option<f64> },
    Trapped { t: f64 },
    Timeout { t: f64 },
    InFlight { t: f64 },
}

fn uav_outcome(s: &EpisodeSummary, i: usize) -> UavOutcome {
    let hit = s
        .collision
        .filter(|c| c.uav == i || (c.kind == CollisionKind::UavUav && c.other == i));
    match (hit, s.outcome) {
        (Some(c), _) if c.kind == CollisionKind::UavObstacle => UavOutcome::CollidedObstacle {
            obstacle: c.other + 1,
            t: c.t,
        },
        (Some(c), _) => {
            let other = if c.uav == i { c.other } else { c.uav };
            UavOutcome::CollidedUav {
                t: c.t,
                uav: other + 1,
            }
        }
        (None, Outcome::Arrived) => UavOutcome::Arrived {
            t: s.arrival_time[i],
        },
        (None, Outcome::Trapped) if s.stuck.contains(&i) => UavOutcome::Trapped { t: s.t_end },
        (None, Outcome::Timeout) if s.stuck.contains(&i) => UavOutcome::Timeout { t: s.t_end },
        // The run ended for another UAV's reason; this one was at its target.
        (None, Outcome::Trapped | Outcome::Timeout) => UavOutcome::Arrived {
            t: s.arrival_time[i],
        },
        _ => UavOutcome::InFlight { t: s.t_end },
    }
}

impl MetricsDoc {
    /// The document of episode `s` of `sc`, with the Reward coefficients `c1`, `c2`.
    pub fn new(sc: &Scenario, s: &EpisodeSummary, c1: f64, c2: f64) -> Self {
        let collisions = s
            .collision
            .iter()
            .map(|c| CollisionDoc {
                kind: match c.kind {
                    CollisionKind::UavObstacle => "uav-obstacle",
                    CollisionKind::UavUav => "uav-uav",
                },
                other: c.other + 1,
                t: c.t,
                uav: c.uav + 1,
            })
            .collect();
        let uavs = (0..sc.n())
            .map(|i| UavDoc {
                arrival_time_s: s.arrival_time[i],
                escape_entry_s: s.escape_entry[i],
                outcome: uav_outcome(s, i),
                path_length_m: s.path_length[i],
                time_apf_s: s.mode_time[i][1],
                time_escape_s: s.mode_time[i][2],
                time_free_s: s.mode_time[i][0],
                uav: i + 1,
            })
            .collect();
        Self {
            c1,
            c2,
            collisions,
            control_effort: s.control_effort,
            controller: sc.controller_label(),
            escape_uavs: s.escape_uavs().iter().map(|i| i + 1).collect(),
            formation_error_integral: s.formation_error_integral,
            max_spacing_change_m: s.max_spacing_change,
            max_spacing_m: s.max_spacing,
            mission_time_s: s.mission_time,
            min_clearance_m: s.min_clearance,
            min_obstacle_distance_m: s.min_obstacle_distance,
            min_spacing_m: s.min_spacing,
            numeric_fault: s.numeric_fault.clone(),
            outcome: s.outcome.name(),
            peak_axis_speed_mps: s.peak_axis_speed,
            peak_speed_mps: s.peak_speed,
            preset: None,
            reward: s.reward(c1, c2),
            scenario: sc.name.clone(),
            stuck_uavs: s.stuck.iter().map(|i| i + 1).collect(),
            t_end_s: s.t_end,
            uavs,
            version: METRICS_VERSION,
            warnings: sc.warnings.clone(),
            weights: sc.controller.weights.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::keys_sorted;
    use crate::study::fly_traced;

    #[test]
    fn keys_are_sorted_and_non_finite_numbers_are_null() {
        // apf-optimal hits obstacle 1 on the paper scenario: -inf Reward, a uav-obstacle
        // collision and a collided UAV.
        let sc = Scenario::default_paper().with_preset(crate::scenario::Preset::ApfOptimal);
        let (s, _) = fly_traced(&sc).unwrap();
        assert_eq!(s.outcome, Outcome::Collided);
        let mut doc = MetricsDoc::new(&sc, &s, 0.5, 0.1);
        doc.preset = Some("apf-optimal");
        assert!(keys_sorted(&doc));
        let v = serde_json::to_value(&doc).unwrap();
        assert!(v["reward"].is_null());
        assert_eq!(v["version"], METRICS_VERSION);
        assert_eq!(v["collisions"][0]["kind"], "uav-obstacle");
        let hit = v["uavs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|u| u["outcome"]["kind"] == "collided_obstacle")
            .expect("one UAV collided with an obstacle");
        assert_eq!(hit["outcome"]["obstacle"], v["collisions"][0]["other"]);
    }
}
