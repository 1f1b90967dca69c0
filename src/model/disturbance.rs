//! Disturbances (docs/model.md section 9): the `[disturbance]` block of a scenario, with its
//! sub-tables `[disturbance.sensing]`, `[disturbance.comm]`, `[disturbance.wind]` and
//! `[disturbance.actuation]`. Every switch is off by default, and a block that is off flies
//! bit for bit as a scenario without it. [`Disturbed`] is the per-candidate numeric form the
//! episode steps read (inside [`crate::model::Params`]).

use super::check::{limits, num, require_at_most, require_finite, require_nonneg, ParamError};
use super::graph::Graph;
use crate::real::Real;
use serde::{Deserialize, Serialize};

/// Largest bearing noise sigma (rad): the measured bearing is rotated by a polynomial sine and
/// cosine that are accurate for the angles this allows (docs/model.md 9.2).
pub const BEARING_SIGMA_MAX: f64 = 0.5;
/// Most steps of link delay: the ring buffer of `delay_steps + 1` states per UAV stays small.
pub const DELAY_STEPS_MAX: u32 = 10_000;
/// Largest noise seed: a seed is also a setting value (f64), exact up to 2^53.
pub const SEED_MAX: u64 = 1 << 53;
/// Largest wind acceleration component and gust sigma (m/s^2).
pub const WIND_MAX: f64 = 1e3;
/// Largest relative actuator noise sigma (-).
pub const ACTUATION_NOISE_MAX: f64 = 10.0;

/// `[disturbance.sensing]`: what each UAV's own sensors get wrong (docs/model.md 9.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Sensing {
    /// Sigma of the Gaussian noise on the measured own position, per axis per step (m), in
    /// [0, 1e6]. Default 0.
    pub position_sigma: f64,
    /// Sigma of the Gaussian noise on the measured own velocity, per axis per step (m/s), in
    /// [0, 1e3]. Default 0.
    pub velocity_sigma: f64,
    /// Sigma of the Gaussian noise on the range to an obstacle within the detection radius
    /// (m), in [0, 1e6]. Default 0.
    pub range_sigma: f64,
    /// Sigma of the Gaussian noise on the bearing to an obstacle within the detection radius
    /// (rad), in [0, 0.5]. Default 0.
    pub bearing_sigma: f64,
    /// Probability that an obstacle within the detection radius is detected at a step (-), in
    /// [0, 1]; a missed obstacle is absent from the avoidance terms that step. Default 1.
    pub detection_probability: f64,
}

impl Default for Sensing {
    fn default() -> Self {
        Self {
            position_sigma: 0.0,
            velocity_sigma: 0.0,
            range_sigma: 0.0,
            bearing_sigma: 0.0,
            detection_probability: 1.0,
        }
    }
}

/// `[disturbance.comm]`: the links of the communication graph (docs/model.md 9.3).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Comm {
    /// Probability that a message on a directed edge is lost at a step (-), in [0, 1]; 1
    /// removes every edge. Default 0.
    pub loss: f64,
    /// Every delivered message carries the sender's state from this many steps ago (steps),
    /// an integer >= 0, below the mission's steps and at most 10000. Default 0.
    pub delay_steps: u32,
    /// `[[disturbance.comm.link]]`: edges whose loss differs from `loss`. Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub link: Vec<LinkLoss>,
}

/// One `[[disturbance.comm.link]]`: the loss of one edge of the graph, in both directions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkLoss {
    /// The edge's two UAVs, numbered from 1 as in the scenario's `[[uav]]` list.
    #[serde(deserialize_with = "crate::model::arrays::exact")]
    pub uavs: [u32; 2],
    /// Probability that a message on this edge (either direction) is lost at a step (-), in
    /// [0, 1]; it replaces `comm.loss` on this edge. 1 removes the edge.
    pub loss: f64,
}

/// `[disturbance.wind]`: an acceleration on every UAV (docs/model.md 9.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Wind {
    /// Constant part `[ax, ay]` (m/s^2), each component within +-1e3. Default [0, 0].
    #[serde(deserialize_with = "crate::model::arrays::exact")]
    pub mean: [f64; 2],
    /// Stationary sigma of the Ornstein-Uhlenbeck gust, per axis (m/s^2), in [0, 1e3].
    /// Default 0.
    pub gust_sigma: f64,
    /// Correlation time of the gust (s), > 0 and at most 1e6. Default 1.
    pub gust_time_constant: f64,
}

impl Default for Wind {
    fn default() -> Self {
        Self {
            mean: [0.0, 0.0],
            gust_sigma: 0.0,
            gust_time_constant: 1.0,
        }
    }
}

/// `[disturbance.actuation]`: the control the UAV applies (docs/model.md 9.5).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Actuation {
    /// Relative sigma of the multiplicative noise on each axis of the applied control (-), in
    /// [0, 10]: `u_applied = u (1 + noise N(0, 1))`. Default 0.
    pub noise: f64,
}

/// The `[disturbance]` block: all off by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Disturbance {
    pub sensing: Sensing,
    pub comm: Comm,
    pub wind: Wind,
    pub actuation: Actuation,
    /// Seed of the noise (docs/model.md 9.1), an integer in [0, 2^53]. Default 0.
    pub seed: u64,
}

fn require_unit(field: &str, x: f64) -> Result<f64, ParamError> {
    require_finite(field, x)?;
    if (0.0..=1.0).contains(&x) {
        Ok(x)
    } else {
        Err(ParamError::new(
            field,
            format!("is a probability: must be in [0, 1], got {}", num(x)),
        ))
    }
}

fn require_sigma(field: &str, x: f64, max: f64, unit: &str) -> Result<f64, ParamError> {
    require_nonneg(field, x)?;
    require_at_most(field, x, max, unit)
}

impl Disturbance {
    /// Whether every switch is off (the seed and the gust time constant then do nothing).
    pub fn is_off(&self) -> bool {
        let s = &self.sensing;
        s.position_sigma == 0.0
            && s.velocity_sigma == 0.0
            && s.range_sigma == 0.0
            && s.bearing_sigma == 0.0
            && s.detection_probability == 1.0
            && self.comm.loss == 0.0
            && self.comm.link.iter().all(|l| l.loss == 0.0)
            && self.comm.delay_steps == 0
            && self.wind.mean == [0.0, 0.0]
            && self.wind.gust_sigma == 0.0
            && self.actuation.noise == 0.0
    }

    /// Checks every range for a mission of `max_steps` steps; the error names the first key
    /// out of range as `sensing.position_sigma` (the loader prefixes `disturbance.`).
    pub fn validate(&self, max_steps: u32) -> Result<(), ParamError> {
        use limits::{LENGTH_MAX, SPEED_MAX, WINDOW_MAX};
        let s = &self.sensing;
        require_sigma("sensing.position_sigma", s.position_sigma, LENGTH_MAX, "m")?;
        require_sigma("sensing.velocity_sigma", s.velocity_sigma, SPEED_MAX, "m/s")?;
        require_sigma("sensing.range_sigma", s.range_sigma, LENGTH_MAX, "m")?;
        require_nonneg("sensing.bearing_sigma", s.bearing_sigma)?;
        if s.bearing_sigma > BEARING_SIGMA_MAX {
            return Err(ParamError::new(
                "sensing.bearing_sigma",
                format!(
                    "must be <= {BEARING_SIGMA_MAX} rad (the bearing rotation is accurate up to there, docs/model.md 9.2), got {}",
                    num(s.bearing_sigma)
                ),
            ));
        }
        require_unit("sensing.detection_probability", s.detection_probability)?;
        require_unit("comm.loss", self.comm.loss)?;
        for (k, l) in self.comm.link.iter().enumerate() {
            require_unit(&format!("comm.link[{}].loss", k + 1), l.loss)?;
        }
        let k = self.comm.delay_steps;
        let bound = DELAY_STEPS_MAX.min(max_steps.saturating_sub(1));
        if k > bound {
            return Err(ParamError::new(
                "comm.delay_steps",
                format!(
                    "{k} steps is too long: the delay must be below the mission's {max_steps} steps (sim.t_max / sim.dt) and at most {DELAY_STEPS_MAX}, so at most {bound} here"
                ),
            ));
        }
        let w = &self.wind;
        for (axis, a) in ["x", "y"].iter().zip(w.mean) {
            let field = format!("wind.mean ({axis})");
            require_finite(&field, a)?;
            if a.abs() > WIND_MAX {
                return Err(ParamError::new(
                    "wind.mean",
                    format!(
                        "each component must be within +-{WIND_MAX:e} m/s^2, got {} on {axis}",
                        num(a)
                    ),
                ));
            }
        }
        require_sigma("wind.gust_sigma", w.gust_sigma, WIND_MAX, "m/s^2")?;
        require_finite("wind.gust_time_constant", w.gust_time_constant)?;
        if w.gust_time_constant <= 0.0 {
            return Err(ParamError::new(
                "wind.gust_time_constant",
                format!("must be > 0 s, got {}", num(w.gust_time_constant)),
            ));
        }
        require_at_most(
            "wind.gust_time_constant",
            w.gust_time_constant,
            WINDOW_MAX,
            "s",
        )?;
        require_sigma(
            "actuation.noise",
            self.actuation.noise,
            ACTUATION_NOISE_MAX,
            "",
        )?;
        if self.seed > SEED_MAX {
            return Err(ParamError::new(
                "seed",
                format!("must be <= 2^53 = {SEED_MAX}, got {}", self.seed),
            ));
        }
        Ok(())
    }
}

impl Disturbance {
    /// Checks that every `[[disturbance.comm.link]]` names an edge of `graph` once; the error
    /// names the entry as `comm.link[2].uavs` (1-based).
    pub fn check_links(&self, graph: &Graph) -> Result<(), ParamError> {
        let n = graph.n();
        let mut seen = Vec::with_capacity(self.comm.link.len());
        for (k, l) in self.comm.link.iter().enumerate() {
            let field = format!("comm.link[{}].uavs", k + 1);
            let [a, b] = l.uavs;
            for u in [a, b] {
                if u == 0 || u as usize > n {
                    return Err(ParamError::new(
                        &field,
                        format!("UAV {u} does not exist: UAVs are numbered 1 to {n}"),
                    ));
                }
            }
            if a == b {
                return Err(ParamError::new(
                    &field,
                    format!("names UAV {a} twice: a link joins two different UAVs"),
                ));
            }
            if graph.a(a as usize - 1, b as usize - 1) == 0 {
                return Err(ParamError::new(
                    &field,
                    format!("UAVs {a} and {b} are not neighbours in the graph: only its edges carry messages"),
                ));
            }
            let key = (a.min(b), a.max(b));
            if let Some(first) = seen.iter().position(|&s| s == key) {
                return Err(ParamError::new(
                    &field,
                    format!(
                        "the link {}-{} is already given by comm.link[{}]",
                        key.0,
                        key.1,
                        first + 1
                    ),
                ));
            }
            seen.push(key);
        }
        Ok(())
    }

    /// The warning when the links that never deliver (`loss = 1`, given or by `comm.loss`)
    /// leave a graph that is not connected: the consensus then cannot hold the formation.
    pub fn broken_graph_warning(&self, graph: &Graph) -> Option<String> {
        let n = graph.n();
        let loss = |i: usize, j: usize| {
            self.comm
                .link
                .iter()
                .find(|l| {
                    let [a, b] = l.uavs;
                    (a as usize, b as usize) == (i + 1, j + 1)
                        || (a as usize, b as usize) == (j + 1, i + 1)
                })
                .map_or(self.comm.loss, |l| l.loss)
        };
        let kept = graph.without_edges(|i, j| loss(i, j) >= 1.0);
        let lost = kept.n_edges() < graph.n_edges();
        (lost && !kept.is_connected()).then(|| {
            format!(
                "disturbance.comm: the links with loss 1 leave a disconnected graph ({} of {} edges remain for {n} UAVs): the consensus cannot hold the formation together",
                kept.n_edges(),
                graph.n_edges()
            )
        })
    }
}

/// The disturbances as the episode steps read them, converted to `T` and precomputed (docs/
/// model.md 9). Part of a candidate's [`crate::model::Params`], so that per-candidate settings
/// reach every backend the same way. `field` is the episode's noise key (the field index):
/// candidates on the same field and seed see the same noise.
#[derive(Debug, Clone, Copy)]
pub struct Disturbed<T> {
    /// Any switch on; when false the steps draw nothing and fly as without disturbances.
    pub on: bool,
    /// The noise seed, low and high words.
    pub seed: [u32; 2],
    /// The episode's noise key: the field index (0 for a scenario's own obstacles).
    pub field: u32,
    pub position_sigma: T,
    pub velocity_sigma: T,
    pub range_sigma: T,
    pub bearing_sigma: T,
    pub detection_probability: T,
    /// Whether detections may be missed (`detection_probability < 1`).
    pub misses: bool,
    /// Loss probability of every link without its own `[[disturbance.comm.link]]` (those are
    /// in [`crate::model::Formation::link_loss`]).
    pub loss: T,
    /// Whether messages may be lost (`loss > 0` on some link).
    pub lossy: bool,
    pub delay_steps: u32,
    pub wind_mean: [T; 2],
    /// Gust on (`gust_sigma > 0`).
    pub gusty: bool,
    /// OU step factor `a = exp(-dt / tau)` (-).
    pub gust_decay: T,
    /// OU innovation sigma `sigma sqrt(1 - a^2)` (m/s^2).
    pub gust_kick: T,
    /// Stationary gust sigma (m/s^2): the gust's initial draw.
    pub gust_sigma: T,
    pub actuation_noise: T,
}

impl<T: Real> Disturbed<T> {
    /// Everything off.
    pub fn off() -> Self {
        Self::new(&Disturbance::default(), 0.01)
    }

    /// `d` for steps of `dt` (s).
    pub fn new(d: &Disturbance, dt: f64) -> Self {
        let s = &d.sensing;
        let w = &d.wind;
        let a = (-dt / w.gust_time_constant).exp();
        Self {
            on: !d.is_off(),
            seed: [d.seed as u32, (d.seed >> 32) as u32],
            field: 0,
            position_sigma: T::of(s.position_sigma),
            velocity_sigma: T::of(s.velocity_sigma),
            range_sigma: T::of(s.range_sigma),
            bearing_sigma: T::of(s.bearing_sigma),
            detection_probability: T::of(s.detection_probability),
            misses: s.detection_probability < 1.0,
            loss: T::of(d.comm.loss),
            lossy: d.comm.loss > 0.0 || d.comm.link.iter().any(|l| l.loss > 0.0),
            delay_steps: d.comm.delay_steps,
            wind_mean: [T::of(w.mean[0]), T::of(w.mean[1])],
            gusty: w.gust_sigma > 0.0,
            gust_decay: T::of(a),
            gust_kick: T::of(w.gust_sigma * (1.0 - a * a).max(0.0).sqrt()),
            gust_sigma: T::of(w.gust_sigma),
            actuation_noise: T::of(d.actuation.noise),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(d: Disturbance) -> String {
        d.validate(6000).unwrap_err().to_string()
    }

    #[test]
    fn the_default_is_off_and_valid() {
        let d = Disturbance::default();
        assert!(d.is_off());
        d.validate(1).unwrap();
        assert!(!Disturbed::<f32>::off().on);
    }

    #[test]
    fn each_bad_value_names_its_key_and_what_is_allowed() {
        let mut d = Disturbance::default();
        d.sensing.position_sigma = -0.1;
        assert!(err(d).starts_with("sensing.position_sigma: must be >= 0"));
        let mut d = Disturbance::default();
        d.sensing.velocity_sigma = f64::NAN;
        assert!(err(d).contains("finite"));
        let mut d = Disturbance::default();
        d.sensing.bearing_sigma = 1.0;
        assert!(err(d).starts_with("sensing.bearing_sigma: must be <= 0.5"));
        let mut d = Disturbance::default();
        d.sensing.detection_probability = 1.5;
        assert!(err(d).contains("[0, 1]"));
        let mut d = Disturbance::default();
        d.comm.loss = -0.01;
        assert!(err(d).starts_with("comm.loss"));
        let mut d = Disturbance::default();
        d.comm.delay_steps = 6000;
        assert!(err(d.clone()).contains("at most 5999"), "{}", err(d));
        let mut d = Disturbance::default();
        d.wind.mean = [0.0, 1e4];
        assert!(err(d).starts_with("wind.mean"));
        let mut d = Disturbance::default();
        d.wind.gust_time_constant = 0.0;
        assert!(err(d).contains("must be > 0 s"));
        let mut d = Disturbance::default();
        d.actuation.noise = 11.0;
        assert!(err(d).starts_with("actuation.noise"));
        let d = Disturbance {
            seed: SEED_MAX + 1,
            ..Default::default()
        };
        assert!(err(d).starts_with("seed"));
    }

    #[test]
    fn the_gust_discretisation_keeps_the_stationary_variance() {
        let mut d = Disturbance::default();
        d.wind.gust_sigma = 2.0;
        d.wind.gust_time_constant = 0.5;
        let g = Disturbed::<f64>::new(&d, 0.01);
        let var = g.gust_decay * g.gust_decay * 4.0 + g.gust_kick * g.gust_kick;
        assert!((var - 4.0).abs() < 1e-12, "{var}");
        assert!(g.on && g.gusty);
    }
}
