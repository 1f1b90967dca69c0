//! Episode outcome and metrics (docs/model.md section 5) and the Reward.

use serde::Serialize;

/// What ended an episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// All UAVs within the arrival tolerance of their targets.
    Arrived,
    /// No UAV that has not arrived moved over the trap window.
    Trapped,
    /// A UAV touched an obstacle or another UAV.
    Collided,
    /// T_max reached.
    Timeout,
    /// The law produced a non-finite control (counted, never hidden).
    NumericFault,
}

impl Outcome {
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Arrived => "arrived",
            Outcome::Trapped => "trapped",
            Outcome::Collided => "collided",
            Outcome::Timeout => "timeout",
            Outcome::NumericFault => "numeric_fault",
        }
    }
    /// Stable small code shared with the GPU result buffer.
    pub const fn code(self) -> u32 {
        match self {
            Outcome::Arrived => 0,
            Outcome::Trapped => 1,
            Outcome::Collided => 2,
            Outcome::Timeout => 3,
            Outcome::NumericFault => 4,
        }
    }
    pub fn from_code(c: u32) -> Self {
        match c {
            0 => Outcome::Arrived,
            1 => Outcome::Trapped,
            2 => Outcome::Collided,
            3 => Outcome::Timeout,
            _ => Outcome::NumericFault,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionKind {
    UavObstacle,
    UavUav,
}

/// The collision that ended a run. Indices are 0-based here; output writes them 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Collision {
    /// Time (s).
    pub t: f64,
    pub kind: CollisionKind,
    pub uav: usize,
    /// Obstacle index or the other UAV's index.
    pub other: usize,
}

/// Everything measured over one episode (f64 for reporting, whatever precision it ran at).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeSummary {
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: u32,
    /// Time at the end of the run (s).
    pub t_end: f64,
    /// Mission time t_f (s), when arrived.
    pub mission_time: Option<f64>,
    pub collision: Option<Collision>,
    /// Integral over [0, t_end) of sum_{i<j} |d_ij - delta_ij| (m s).
    pub formation_error_integral: f64,
    /// Min over t, i, o of the gap between UAV body and obstacle surface (m); +inf without obstacles.
    pub min_clearance: f64,
    /// Min over t, i, o of the centre distance UAV-obstacle (m).
    pub min_obstacle_distance: f64,
    pub min_spacing: f64,
    pub max_spacing: f64,
    /// max over pairs of (max_t d_ij - min_t d_ij) (m).
    pub max_spacing_change: f64,
    /// Integral of sum_i |u_i|^2 (m^2/s^3).
    pub control_effort: f64,
    /// Path length per UAV (m).
    pub path_length: Vec<f64>,
    /// Max over t, i of ||v_i|| (m/s).
    pub peak_speed: f64,
    /// Max over t, i of max(|vx|, |vy|) (m/s).
    pub peak_axis_speed: f64,
    /// Diagnostics: peak command `max_k max_i |u_i|` (m/s^2), after the actuator limit.
    pub peak_control: f64,
    /// Diagnostics: mean over the UAVs of the time each one's command was at the actuator limit
    /// (s); 0 without a limit.
    pub saturated_time: f64,
    /// Time each UAV spent in FREE / APF / ESCAPE (s).
    pub mode_time: Vec<[f64; 3]>,
    /// First time each UAV was within the arrival tolerance (s).
    pub arrival_time: Vec<Option<f64>>,
    /// First ESCAPE entry per UAV (s).
    pub escape_entry: Vec<Option<f64>>,
    /// Latest ESCAPE entry per UAV (s); equals the first when it entered once.
    pub escape_last_entry: Vec<Option<f64>>,
    /// How many times each UAV entered ESCAPE. The lane runner, which serves sweeps, keeps only
    /// whether it did (0 or 1) and the first entry at step 0.
    pub escape_entries: Vec<u32>,
    /// Non-arrived UAVs at the end (0-based) when trapped or timed out.
    pub stuck: Vec<usize>,
    /// Set when the law produced a non-finite control.
    pub numeric_fault: Option<String>,
}

impl EpisodeSummary {
    pub fn success(&self) -> bool {
        self.outcome == Outcome::Arrived
    }
    /// How the run ended in a few words, naming the bodies of a collision (1-based), e.g.
    /// "collided UAV1-obstacle 1"; the outcome's name otherwise.
    pub fn outcome_label(&self) -> String {
        match (self.outcome, self.collision) {
            (Outcome::Collided, Some(c)) => match c.kind {
                CollisionKind::UavObstacle => {
                    format!("collided UAV{}-obstacle {}", c.uav + 1, c.other + 1)
                }
                CollisionKind::UavUav => format!("collided UAV{}-UAV{}", c.uav + 1, c.other + 1),
            },
            (o, _) => o.name().to_string(),
        }
    }
    /// UAVs that entered ESCAPE, 0-based.
    pub fn escape_uavs(&self) -> Vec<usize> {
        self.escape_entry
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|_| i))
            .collect()
    }
    pub fn reward(&self, c1: f64, c2: f64) -> f64 {
        reward(
            self.outcome,
            self.t_end,
            self.formation_error_integral,
            c1,
            c2,
        )
    }
}

/// Reward of docs/model.md section 5: `-(c1/t_f) int e dt - c2 t_f`, and `-inf` for any failure
/// (collision, trap, timeout, numeric fault).
pub fn reward(outcome: Outcome, t_f: f64, error_integral: f64, c1: f64, c2: f64) -> f64 {
    if outcome != Outcome::Arrived || t_f <= 0.0 {
        return f64::NEG_INFINITY;
    }
    -(c1 / t_f) * error_integral - c2 * t_f
}
