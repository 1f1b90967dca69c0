//! `reproduce --calibrate` as data: a search over the settings the paper leaves unstated
//! (docs/model.md section 8) for the values under which our known-environment results come
//! closest to the paper's reported ones (docs/model.md section 6).
//!
//! - A [`Calibration`] assigns every [`Knob`] (damping, inter-UAV gain, obstacle radius, arrival
//!   tolerance, the S1 angles, the initial-velocity scale) plus the two categorical choices (the
//!   velocity clamp, Table 4 as two or five obstacles); [`Calibration::apply`] turns it into a
//!   checked scenario through the loader's own checks.
//! - [`evaluate`] flies the five presets on that scenario with the f64 runner `reproduce` uses
//!   ([`crate::study::fly`]) and [`score`]s them against a [`Target`]: the squared relative
//!   errors of t_f, max spacing and max spacing change of optimal and non-optimal IAPF, plus
//!   [`OUTCOME_WEIGHT`] per missed preset outcome (heavy penalties).
//! - [`search`] runs the tuner's CMA-ES ([`crate::tune::cmaes`]) in the unit cube of the knobs'
//!   ranges, once per combination of the categorical choices, from the given start, each
//!   generation flown in parallel (results in candidate order, so the search is the same for any
//!   thread count). Deterministic by seed; stops after the current generation when asked.
//! - [`sensitivity`] moves each knob across its range with the others at the optimum.
//! - [`calibrate`] runs all of it on the paper scenario, with the unknown-environment experiments
//!   of [`crate::study::reproduce`] under the default and the calibrated setting.

use crate::error::{Error, Result};
use crate::model::VelocityClamp;
use crate::progress::Progress;
use crate::scenario::setting::{ControllerKey, PhysKey};
use crate::scenario::{Preset, Scenario, SettingKey};
use crate::sim::{CollisionKind, EpisodeSummary, NoObserver, Outcome};
use crate::study::checks::edge_of;
use crate::study::fly;
use crate::study::reproduce::{
    judge, paper_row, rsho_settings, unknown_environment_on, Judgement, UnknownEnvironment,
};
use crate::tune::cmaes::{default_lambda, Cmaes};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// One continuous setting the paper leaves unstated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Knob {
    /// Absolute velocity damping alpha_v (s^-1), `params.alpha_v`.
    AlphaV,
    /// Inter-UAV gain k_c (N), `params.k_c`.
    KC,
    /// Radius r of every obstacle (m), also the random fields' `random_field.radius`.
    ObstacleRadius,
    /// Arrival tolerance eps_arr (m), `sim.arrival_tolerance`.
    ArrivalTolerance,
    /// S1 entry angle theta_in (deg), `controller.theta_in_deg`.
    ThetaIn,
    /// S1 hysteresis theta_out / theta_in (-), giving `controller.theta_out_deg`.
    ThetaHysteresis,
    /// Scale of every UAV's initial velocity (-): 1 is the paper's stated (1, 1) m/s.
    V0Scale,
}

impl Knob {
    pub const ALL: [Knob; 7] = [
        Knob::AlphaV,
        Knob::KC,
        Knob::ObstacleRadius,
        Knob::ArrivalTolerance,
        Knob::ThetaIn,
        Knob::ThetaHysteresis,
        Knob::V0Scale,
    ];

    fn index(self) -> usize {
        Knob::ALL.iter().position(|k| *k == self).expect("listed")
    }

    /// Short name with unit, as the tables print it.
    pub fn name(self) -> &'static str {
        match self {
            Knob::AlphaV => "alpha_v [1/s]",
            Knob::KC => "k_c [N]",
            Knob::ObstacleRadius => "r [m]",
            Knob::ArrivalTolerance => "eps_arr [m]",
            Knob::ThetaIn => "theta_in [deg]",
            Knob::ThetaHysteresis => "theta_out/theta_in [-]",
            Knob::V0Scale => "v0 scale [-]",
        }
    }

    /// Where the setting lives in a scenario file.
    pub fn key(self) -> &'static str {
        match self {
            Knob::AlphaV => "params.alpha_v",
            Knob::KC => "params.k_c",
            Knob::ObstacleRadius => "obstacle.radius",
            Knob::ArrivalTolerance => "sim.arrival_tolerance",
            Knob::ThetaIn => "controller.theta_in_deg",
            Knob::ThetaHysteresis => "controller.theta_out_deg / theta_in_deg",
            Knob::V0Scale => "uav.velocity / (1, 1) m/s",
        }
    }

    /// The key in `calibration.json` (unit-suffixed).
    pub fn json_key(self) -> &'static str {
        match self {
            Knob::AlphaV => "alpha_v_per_s",
            Knob::KC => "k_c_n",
            Knob::ObstacleRadius => "obstacle_radius_m",
            Knob::ArrivalTolerance => "arrival_tolerance_m",
            Knob::ThetaIn => "theta_in_deg",
            Knob::ThetaHysteresis => "theta_hysteresis",
            Knob::V0Scale => "v0_scale",
        }
    }

    /// The plausible range `[lo, hi]` searched.
    pub fn range(self) -> [f64; 2] {
        match self {
            Knob::AlphaV => [0.15, 1.5],
            Knob::KC => [1.0, 200.0],
            Knob::ObstacleRadius => [0.1, 1.0],
            Knob::ArrivalTolerance => [0.1, 1.0],
            Knob::ThetaIn => [2.0, 20.0],
            Knob::ThetaHysteresis => [1.0, 3.0],
            Knob::V0Scale => [0.0, 2.0],
        }
    }

    /// Searched on a log scale (a gain spanning two decades).
    pub fn log(self) -> bool {
        self == Knob::KC
    }

    /// Why this range is plausible.
    pub fn reason(self) -> &'static str {
        match self {
            Knob::AlphaV => "the paper has no absolute damping, which orbits the goal and times out (docs/model.md 3.11); 0.663 is critical damping of the centroid; from under a quarter of it (lightly damped, fast) to over twice (overdamped)",
            Knob::KC => "the literal F_c has gain 1, too weak to keep non-optimal IAPF apart (8.6); 50 = M uses F_c as an acceleration; up to 4 M, beyond which the field dominates the consensus",
            Knob::ObstacleRadius => "not reported (8.8); a stop in front of obstacle 1 needs r below about 0.15 m; 1 m is the formation's own spacing",
            Knob::ArrivalTolerance => "\"the formation reaches the target\" gives no distance (3.11); from twice the body size to the formation's spacing",
            Knob::ThetaIn => "S1 is \"three points co-linear\" (8.10): a small angle; 20 deg is far from co-linear",
            Knob::ThetaHysteresis => "1 is no hysteresis; the reconstruction's 10/5 = 2; 3 is a wide band",
            Knob::V0Scale => "the paper states (1, 1) m/s; 0 starts at rest, 2 twice as fast",
        }
    }

    /// `x` in unit coordinates of the range (log for [`Knob::log`]).
    pub fn to_unit(self, x: f64) -> f64 {
        let [lo, hi] = self.range();
        if self.log() {
            (x.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (x - lo) / (hi - lo)
        }
    }

    /// The value at unit coordinate `u`, projected onto the range.
    pub fn from_unit(self, u: f64) -> f64 {
        let [lo, hi] = self.range();
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.5
        };
        if self.log() {
            (lo.ln() + u * (hi.ln() - lo.ln())).exp()
        } else {
            lo + u * (hi - lo)
        }
    }
}

/// How many obstacles Table 4 has (docs/model.md section 4, 8.9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Table4 {
    /// De-duplicated: obstacles 1 and 2 (the default).
    Two,
    /// As extracted: obstacle 2 listed four times at (15, 12).
    Five,
}

impl Table4 {
    pub fn name(self) -> &'static str {
        match self {
            Table4::Two => "two obstacles",
            Table4::Five => "five obstacles (duplicates kept)",
        }
    }

    pub fn count(self) -> usize {
        match self {
            Table4::Two => 2,
            Table4::Five => 5,
        }
    }
}

/// The name a scenario file gives a clamp.
pub fn clamp_name(c: VelocityClamp) -> &'static str {
    match c {
        VelocityClamp::Axis => "axis",
        VelocityClamp::Norm => "norm",
    }
}

/// One assignment of every unstated setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Values of [`Knob::ALL`], in that order.
    pub values: [f64; Knob::ALL.len()],
    pub clamp: VelocityClamp,
    pub table4: Table4,
}

impl Calibration {
    /// The settings of `base` (a two-obstacle paper scenario): its values, v0 scale 1.
    pub fn of(base: &Scenario) -> Self {
        let c = &base.controller;
        let r = base
            .obstacles
            .first()
            .map_or(base.phys.obstacle_radius, |o| o.radius);
        Self {
            values: [
                base.phys.alpha_v,
                base.phys.k_c,
                r,
                base.sim.arrival_tolerance,
                c.theta_in_deg,
                c.theta_out_deg / c.theta_in_deg,
                1.0,
            ],
            clamp: base.sim.velocity_clamp,
            table4: Table4::Two,
        }
    }

    /// Equal to the bit (a logged evaluation is replayed only for the setting it was flown at).
    pub fn same_bits(&self, o: &Calibration) -> bool {
        self.clamp == o.clamp
            && self.table4 == o.table4
            && self
                .values
                .iter()
                .zip(&o.values)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }

    pub fn get(&self, k: Knob) -> f64 {
        self.values[k.index()]
    }

    pub fn set(&mut self, k: Knob, x: f64) {
        self.values[k.index()] = x;
    }

    /// `base` (the two-obstacle paper scenario) under this calibration, through the loader's
    /// checks; Table 4 with five obstacles repeats obstacle 2 three times, as the extracted
    /// table (and `scenarios/paper_known_literal.toml`) lists it.
    pub fn apply(&self, base: &Scenario) -> Result<Scenario> {
        let mut sc = base.clone();
        sc.set(SettingKey::Phys(PhysKey::AlphaV), self.get(Knob::AlphaV))?;
        sc.set(SettingKey::Phys(PhysKey::KC), self.get(Knob::KC))?;
        let theta_in = self.get(Knob::ThetaIn);
        let theta_out = (theta_in * self.get(Knob::ThetaHysteresis)).min(89.0);
        // Widen theta_out first, so that theta_in <= theta_out holds at every step.
        let out = SettingKey::Controller(ControllerKey::ThetaOut);
        sc.set(out, 89.0)?;
        sc.set(SettingKey::Controller(ControllerKey::ThetaIn), theta_in)?;
        sc.set(out, theta_out)?;
        sc = sc.with_setting(
            "sim.arrival_tolerance",
            toml::Value::Float(self.get(Knob::ArrivalTolerance)),
        )?;
        sc = sc.with_setting(
            "sim.velocity_clamp",
            toml::Value::String(clamp_name(self.clamp).into()),
        )?;
        let r = self.get(Knob::ObstacleRadius);
        sc.set(SettingKey::Phys(PhysKey::ObstacleRadius), r)?;
        for o in &mut sc.obstacles {
            o.radius = r;
        }
        if let Some(f) = &mut sc.random_field {
            f.radius = r;
        }
        let s = self.get(Knob::V0Scale);
        for (u, b) in sc.uavs.iter_mut().zip(&base.uavs) {
            u.velocity = [s * b.velocity[0], s * b.velocity[1]];
        }
        if self.table4 == Table4::Five {
            if sc.obstacles.len() != 2 {
                return Err(Error::Usage(format!(
                    "Table 4 with five obstacles needs the two-obstacle paper scenario, got {} obstacles",
                    sc.obstacles.len()
                )));
            }
            let second = sc.obstacles[1].clone();
            sc.obstacles.extend(std::iter::repeat_n(second, 3));
        }
        // Re-runs the placement check of [params]: starts and targets clear of the new radius.
        let sc = sc.with_setting(
            "params.body_radius",
            toml::Value::Float(sc.phys.body_radius),
        )?;
        Ok(sc)
    }
}

/// A number the paper reports for optimal or non-optimal IAPF.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Quantity {
    TfOptimal,
    TfNonoptimal,
    SpacingOptimal,
    SpacingNonoptimal,
    ChangeOptimal,
    ChangeNonoptimal,
}

impl Quantity {
    pub const ALL: [Quantity; 6] = [
        Quantity::TfOptimal,
        Quantity::TfNonoptimal,
        Quantity::SpacingOptimal,
        Quantity::SpacingNonoptimal,
        Quantity::ChangeOptimal,
        Quantity::ChangeNonoptimal,
    ];

    pub fn preset(self) -> Preset {
        match self {
            Quantity::TfOptimal | Quantity::SpacingOptimal | Quantity::ChangeOptimal => {
                Preset::IapfOptimal
            }
            _ => Preset::IapfNonoptimal,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Quantity::TfOptimal => "t_f, optimal IAPF [s]",
            Quantity::TfNonoptimal => "t_f, non-optimal IAPF [s]",
            Quantity::SpacingOptimal => "max spacing, optimal IAPF [m]",
            Quantity::SpacingNonoptimal => "max spacing, non-optimal IAPF [m]",
            Quantity::ChangeOptimal => "max spacing change, optimal IAPF [m]",
            Quantity::ChangeNonoptimal => "max spacing change, non-optimal IAPF [m]",
        }
    }

    /// The key in `calibration.json` (unit-suffixed).
    pub fn json_key(self) -> &'static str {
        match self {
            Quantity::TfOptimal => "tf_optimal_s",
            Quantity::TfNonoptimal => "tf_nonoptimal_s",
            Quantity::SpacingOptimal => "max_spacing_optimal_m",
            Quantity::SpacingNonoptimal => "max_spacing_nonoptimal_m",
            Quantity::ChangeOptimal => "max_change_optimal_m",
            Quantity::ChangeNonoptimal => "max_change_nonoptimal_m",
        }
    }

    /// The value in a flight: t_f only when it arrived.
    pub fn of(self, s: &EpisodeSummary) -> Option<f64> {
        match self {
            Quantity::TfOptimal | Quantity::TfNonoptimal => s.mission_time,
            Quantity::SpacingOptimal | Quantity::SpacingNonoptimal => Some(s.max_spacing),
            Quantity::ChangeOptimal | Quantity::ChangeNonoptimal => Some(s.max_spacing_change),
        }
    }

    /// The paper's value (docs/model.md section 6).
    pub fn paper(self) -> f64 {
        let r = paper_row(self.preset());
        let v = match self {
            Quantity::TfOptimal | Quantity::TfNonoptimal => r.t_f,
            Quantity::SpacingOptimal | Quantity::SpacingNonoptimal => r.max_spacing,
            _ => r.max_change,
        };
        v.expect("the paper reports every quantity")
    }
}

/// The outcome a preset's flight should have.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expected {
    Arrives,
    /// Trapped or timed out with one of these UAVs (0-based) short of its target (any, if empty).
    Stops {
        uavs: Vec<usize>,
    },
    /// This UAV touches this obstacle (0-based).
    HitsObstacle {
        uav: usize,
        obstacle: usize,
    },
    /// Two UAVs of this set touch (0-based).
    UavsCollide {
        among: Vec<usize>,
    },
}

fn uavs_text(v: &[usize]) -> String {
    v.iter()
        .map(|i| format!("UAV{}", i + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Expected {
    /// The outcome class of a flight (what a synthetic target expects).
    pub fn of(s: &EpisodeSummary) -> Self {
        match (s.outcome, s.collision) {
            (Outcome::Arrived, _) => Expected::Arrives,
            (Outcome::Collided, Some(c)) if c.kind == CollisionKind::UavObstacle => {
                Expected::HitsObstacle {
                    uav: c.uav,
                    obstacle: c.other,
                }
            }
            (Outcome::Collided, Some(c)) => Expected::UavsCollide {
                among: vec![c.uav.min(c.other), c.uav.max(c.other)],
            },
            _ => Expected::Stops {
                uavs: s.stuck.clone(),
            },
        }
    }

    /// How far the flight `s` is from this outcome: 0 matched; 0.25 the right kind of failure
    /// in the wrong place; 0.5 another failure; 1 an arrival where a failure was expected or
    /// the reverse.
    pub fn miss(&self, s: &EpisodeSummary) -> f64 {
        let arrived = s.success();
        let (kind, who) = match s.collision {
            Some(c) if s.outcome == Outcome::Collided => (Some(c.kind), Some((c.uav, c.other))),
            _ => (None, None),
        };
        match self {
            Expected::Arrives => {
                if arrived {
                    0.0
                } else {
                    1.0
                }
            }
            _ if arrived => 1.0,
            Expected::Stops { uavs } => match s.outcome {
                Outcome::Trapped | Outcome::Timeout => {
                    if uavs.is_empty() || s.stuck.iter().any(|i| uavs.contains(i)) {
                        0.0
                    } else {
                        0.25
                    }
                }
                _ => 0.5,
            },
            Expected::HitsObstacle { uav, obstacle } => match (kind, who) {
                (Some(CollisionKind::UavObstacle), Some((u, o))) if o == *obstacle => {
                    if u == *uav {
                        0.0
                    } else {
                        0.25
                    }
                }
                _ => 0.5,
            },
            Expected::UavsCollide { among } => match (kind, who) {
                (Some(CollisionKind::UavUav), Some((a, b))) => {
                    if among.contains(&a) && among.contains(&b) {
                        0.0
                    } else {
                        0.25
                    }
                }
                _ => 0.5,
            },
        }
    }

    /// In a few words, 1-based.
    pub fn text(&self) -> String {
        match self {
            Expected::Arrives => "arrives".into(),
            Expected::Stops { uavs } if uavs.is_empty() => "stops short of the target".into(),
            Expected::Stops { uavs } => format!("stops short ({} stuck)", uavs_text(uavs)),
            Expected::HitsObstacle { uav, obstacle } => {
                format!("UAV{} hits obstacle {}", uav + 1, obstacle + 1)
            }
            Expected::UavsCollide { among } => format!("two of {} collide", uavs_text(among)),
        }
    }
}

/// What the calibration aims at: the six numbers and the five presets' outcomes
/// ([`Preset::ALL`] order).
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Values of [`Quantity::ALL`], in that order.
    pub numbers: [f64; Quantity::ALL.len()],
    pub outcomes: Vec<Expected>,
}

impl Target {
    /// The paper's reported results (docs/model.md section 6).
    pub fn paper() -> Self {
        Self {
            numbers: Quantity::ALL.map(Quantity::paper),
            outcomes: vec![
                // Fig. 7a: UAV1 and UAV4 trapped at obstacle 1.
                Expected::Stops { uavs: vec![0, 3] },
                // Fig. 7b: UAV3 hits obstacle 2.
                Expected::HitsObstacle {
                    uav: 2,
                    obstacle: 1,
                },
                Expected::Arrives,
                Expected::Arrives,
                // Fig. 9a: the spacings of UAV2-UAV4 reach zero.
                Expected::UavsCollide {
                    among: vec![1, 2, 3],
                },
            ],
        }
    }

    /// A synthetic target: what `flights` (the five presets) produced. `None` when optimal or
    /// non-optimal IAPF did not arrive (no t_f to aim at).
    pub fn of_flights(flights: &[EpisodeSummary]) -> Option<Self> {
        let mut numbers = [0.0; Quantity::ALL.len()];
        for (n, q) in numbers.iter_mut().zip(Quantity::ALL) {
            *n = q.of(&flights[preset_index(q.preset())])?;
        }
        Some(Self {
            numbers,
            outcomes: flights.iter().map(Expected::of).collect(),
        })
    }
}

fn preset_index(p: Preset) -> usize {
    Preset::ALL.iter().position(|q| *q == p).expect("listed")
}

/// Weight of one missed outcome (a [`Expected::miss`] of 1) in the objective: as much as two
/// numbers 100 % off, so the search first reproduces what happens, then how fast.
pub const OUTCOME_WEIGHT: f64 = 2.0;
/// The term of a number the flight does not give (t_f of a flight that did not arrive).
pub const MISSING_TERM: f64 = 1.0;
/// Cap of one number's term, so one wild number cannot hide the others.
pub const TERM_CAP: f64 = 4.0;

/// The objective of one set of flights against a target; smaller is closer, 0 is a match.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Sum of the number terms and the weighted outcome misses.
    pub total: f64,
    /// Squared relative error of each of [`Quantity::ALL`] (capped at [`TERM_CAP`]).
    pub terms: [f64; Quantity::ALL.len()],
    /// [`Expected::miss`] of each preset ([`Preset::ALL`] order).
    pub misses: [f64; Preset::ALL.len()],
}

/// Relative error of `ours` against `target` (absolute where the target is 0).
pub fn relative_error(ours: f64, target: f64) -> f64 {
    if target.abs() < 1e-12 {
        ours - target
    } else {
        (ours - target) / target
    }
}

/// Scores the five presets' flights (`flights`, [`Preset::ALL`] order) against `target`.
pub fn score(target: &Target, flights: &[EpisodeSummary]) -> Score {
    let mut terms = [0.0; Quantity::ALL.len()];
    for ((t, q), want) in terms.iter_mut().zip(Quantity::ALL).zip(target.numbers) {
        *t = match q.of(&flights[preset_index(q.preset())]) {
            Some(x) if x.is_finite() => relative_error(x, want).powi(2).min(TERM_CAP),
            _ => MISSING_TERM,
        };
    }
    let mut misses = [0.0; Preset::ALL.len()];
    for ((m, e), s) in misses.iter_mut().zip(&target.outcomes).zip(flights) {
        *m = e.miss(s);
    }
    let total = terms.iter().sum::<f64>() + OUTCOME_WEIGHT * misses.iter().sum::<f64>();
    Score {
        total,
        terms,
        misses,
    }
}

/// Flies the five presets ([`Preset::ALL`] order) on `sc` with the f64 runner of `reproduce`,
/// keeping no trace; a numeric fault is a failed flight, not an error.
pub fn fly_presets(sc: &Scenario) -> Vec<EpisodeSummary> {
    Preset::ALL
        .iter()
        .map(|&p| fly::<f64, _>(&sc.clone().with_preset(p), &mut NoObserver))
        .collect()
}

/// One evaluated calibration: what `calibration.md` and the conclusion need of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub calibration: Calibration,
    /// Values of [`Quantity::ALL`] (t_f `None` without an arrival).
    pub numbers: [Option<f64>; Quantity::ALL.len()],
    /// Outcome label of each preset ([`Preset::ALL`] order).
    pub outcomes: Vec<String>,
    pub score: Score,
}

/// Flies `c` on `base` and scores it against `target`.
pub fn evaluate(base: &Scenario, target: &Target, c: &Calibration) -> Result<Evaluation> {
    let flights = fly_presets(&c.apply(base)?);
    Ok(evaluation(c, target, &flights))
}

fn evaluation(c: &Calibration, target: &Target, flights: &[EpisodeSummary]) -> Evaluation {
    Evaluation {
        calibration: *c,
        numbers: Quantity::ALL.map(|q| q.of(&flights[preset_index(q.preset())])),
        outcomes: flights.iter().map(|s| s.outcome_label()).collect(),
        score: score(target, flights),
    }
}

/// Episodes one evaluation flies (one per preset).
pub const EPISODES_PER_EVALUATION: u64 = 5;
/// Largest `--budget` (episodes): bounds the kept evaluations (a few hundred bytes each).
pub const MAX_BUDGET: u64 = 2_000_000;

/// What the search varies: these knobs within their ranges, every listed clamp and Table 4
/// reading (one CMA-ES run per combination).
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    pub knobs: Vec<Knob>,
    pub clamps: Vec<VelocityClamp>,
    pub table4: Vec<Table4>,
}

impl Space {
    /// Every unstated setting.
    pub fn paper() -> Self {
        Self {
            knobs: Knob::ALL.to_vec(),
            clamps: vec![VelocityClamp::Axis, VelocityClamp::Norm],
            table4: vec![Table4::Two, Table4::Five],
        }
    }

    /// The categorical combinations, clamp-major.
    pub fn combos(&self) -> Vec<(VelocityClamp, Table4)> {
        self.clamps
            .iter()
            .flat_map(|&c| self.table4.iter().map(move |&t| (c, t)))
            .collect()
    }

    /// CMA-ES population (the default for the number of knobs).
    pub fn lambda(&self) -> usize {
        default_lambda(self.knobs.len())
    }

    /// The smallest budget (episodes): per combination the start and one generation.
    pub fn min_budget(&self) -> u64 {
        self.combos().len() as u64 * (1 + self.lambda() as u64) * EPISODES_PER_EVALUATION
    }

    /// Generations per combination that `budget` episodes allow.
    pub fn generations(&self, budget: u64) -> u64 {
        let combos = self.combos().len().max(1) as u64;
        let per_combo = budget / EPISODES_PER_EVALUATION / combos;
        per_combo.saturating_sub(1) / self.lambda() as u64
    }
}

/// How to search.
#[derive(Debug, Clone)]
pub struct SearchOptions {
    /// Episodes at most (5 per evaluation), in [`Space::min_budget`]..=[`MAX_BUDGET`].
    pub budget: u64,
    pub seed: u64,
    /// Initial CMA-ES step in unit coordinates of the ranges.
    pub sigma0: f64,
    /// Raised to stop after the current generation (finished evaluations are kept).
    pub stop: Arc<AtomicBool>,
}

impl SearchOptions {
    pub fn new(budget: u64, seed: u64) -> Self {
        Self {
            budget,
            seed,
            sigma0: 0.3,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }
}

/// Width of the band at either end of a knob's range, as a fraction of its width (in its search
/// scale), in which a calibrated value is flagged: the range, not the paper's numbers, may have
/// stopped it there. A calibrated value is a CMA-ES mean, not a draw, and the samples are clamped
/// onto the range ([`Knob::from_unit`]), so a value pressed against a bound settles a few percent
/// short of it; the tuner's 2 % band ([`crate::study::checks::SEARCH_EDGE_BAND`], for uniform
/// draws that reach the bound) would miss those.
pub const CALIBRATION_EDGE_BAND: f64 = 0.05;

/// A calibrated knob within [`CALIBRATION_EDGE_BAND`] of an end of its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnobEdge {
    pub knob: Knob,
    pub value: f64,
    /// [`Knob::range`].
    pub range: [f64; 2],
    /// At the upper end (else the lower).
    pub upper: bool,
}

/// The knobs of `space` whose value in `c` lies at an edge of its range (the tuner's rule,
/// [`crate::study::checks::edge_of`], with [`CALIBRATION_EDGE_BAND`]), in `space` order.
pub fn knob_edges(space: &Space, c: &Calibration) -> Vec<KnobEdge> {
    space
        .knobs
        .iter()
        .filter_map(|&knob| {
            let range = knob.range();
            let value = c.get(knob);
            let upper = edge_of(range[0], range[1], knob.log(), value, CALIBRATION_EDGE_BAND)?;
            Some(KnobEdge {
                knob,
                value,
                range,
                upper,
            })
        })
        .collect()
}

/// The best of one categorical combination.
#[derive(Debug, Clone, PartialEq)]
pub struct ComboBest {
    pub clamp: VelocityClamp,
    pub table4: Table4,
    /// Index into [`SearchResult::evaluations`].
    pub best: usize,
}

/// What a search produced.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// Every evaluation in the order flown (per combination: the start, then each generation).
    pub evaluations: Vec<Evaluation>,
    /// Index of the lowest score (the first of equals).
    pub best: usize,
    pub combos: Vec<ComboBest>,
    pub lambda: usize,
    /// Generations per combination planned.
    pub generations: u64,
    pub episodes: u64,
    /// False when stopped before the budget was spent.
    pub complete: bool,
}

/// ChaCha stream of the calibration's normal draws, one per combination from here (apart from
/// the sweep's and the tuner's streams).
const CALIBRATION_STREAM: u64 = (1 << 34) + 1;

fn lowest(evals: &[Evaluation], range: std::ops::Range<usize>) -> usize {
    range
        .reduce(|a, b| {
            if evals[b].score.total < evals[a].score.total {
                b
            } else {
                a
            }
        })
        .expect("at least one evaluation")
}

/// CMA-ES over `space` from `start` (its values fix the knobs not in `space`), against `target`
/// on `base`. One unit of progress per episode.
pub fn search(
    base: &Scenario,
    target: &Target,
    space: &Space,
    start: &Calibration,
    opts: &SearchOptions,
    log: &mut EvalLog<'_>,
    pb: &dyn Progress,
) -> Result<SearchResult> {
    let min = space.min_budget();
    if opts.budget < min || opts.budget > MAX_BUDGET {
        return Err(Error::Usage(format!(
            "a calibration budget of {} episodes is outside {min}..={MAX_BUDGET} (per categorical combination the start and one generation of {} evaluations, {EPISODES_PER_EVALUATION} episodes each)",
            opts.budget,
            space.lambda()
        )));
    }
    if space.knobs.is_empty() || space.combos().is_empty() {
        return Err(Error::Usage(
            "a calibration space needs at least one knob, clamp and Table 4 reading".into(),
        ));
    }
    let lambda = space.lambda();
    let gens = space.generations(opts.budget);
    let combos = space.combos();
    pb.add_length(combos.len() as u64 * (1 + gens * lambda as u64) * EPISODES_PER_EVALUATION);
    let mut evals: Vec<Evaluation> = Vec::new();
    let mut bests = Vec::new();
    let mut complete = true;
    let mut fly_all = |cs: &[Calibration]| log.evaluate(base, target, cs, pb);
    for (k, &(clamp, table4)) in combos.iter().enumerate() {
        // The first start is always flown, so a stopped search still has a best.
        if k > 0 && opts.stop.load(Ordering::Relaxed) {
            complete = false;
            break;
        }
        pb.message(&format!(
            "calibration: clamp {}, Table 4 {}",
            clamp_name(clamp),
            table4.name()
        ));
        let first = evals.len();
        let mut c0 = *start;
        c0.clamp = clamp;
        c0.table4 = table4;
        evals.extend(fly_all(&[c0])?);
        let mean: Vec<f64> = space
            .knobs
            .iter()
            .map(|&kn| kn.to_unit(c0.get(kn)).clamp(0.0, 1.0))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
        rng.set_stream(CALIBRATION_STREAM + k as u64);
        let mut es = Cmaes::new(&mean, opts.sigma0, lambda, rng);
        for _ in 0..gens {
            if opts.stop.load(Ordering::Relaxed) {
                complete = false;
                break;
            }
            // A sample outside the cube is flown and told at its projection.
            let xs: Vec<Vec<f64>> = es
                .ask()
                .into_iter()
                .map(|x| {
                    x.into_iter()
                        .map(|u| {
                            if u.is_finite() {
                                u.clamp(0.0, 1.0)
                            } else {
                                0.5
                            }
                        })
                        .collect()
                })
                .collect();
            let cs: Vec<Calibration> = xs
                .iter()
                .map(|x| {
                    let mut c = c0;
                    for (&kn, &u) in space.knobs.iter().zip(x) {
                        c.set(kn, kn.from_unit(u));
                    }
                    c
                })
                .collect();
            let gen = fly_all(&cs)?;
            let mut order: Vec<usize> = (0..gen.len()).collect();
            order.sort_by(|&a, &b| gen[a].score.total.total_cmp(&gen[b].score.total));
            es.tell(&xs, &order);
            evals.extend(gen);
        }
        bests.push(ComboBest {
            clamp,
            table4,
            best: lowest(&evals, first..evals.len()),
        });
    }
    let episodes = evals.len() as u64 * EPISODES_PER_EVALUATION;
    let best = lowest(&evals, 0..evals.len());
    Ok(SearchResult {
        evaluations: evals,
        best,
        combos: bests,
        lambda,
        generations: gens,
        episodes,
        complete,
    })
}

/// One row of the sensitivity table: a setting moved across its range (a knob) or through its
/// choices (clamp, Table 4) with every other setting at the optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityRow {
    /// The knob's name, `velocity clamp` or `Table 4`.
    pub setting: String,
    /// The values tried, as text ("0.150", "norm").
    pub values: Vec<String>,
    pub evaluations: Vec<Evaluation>,
}

/// Each knob of `space` at `points` evenly spaced values of its range (in its search scale),
/// then every other clamp and Table 4 reading of `space`, the rest at `best`. One unit of
/// progress per episode.
pub fn sensitivity(
    base: &Scenario,
    target: &Target,
    space: &Space,
    best: &Calibration,
    points: usize,
    log: &mut EvalLog<'_>,
    pb: &dyn Progress,
) -> Result<Vec<SensitivityRow>> {
    let points = points.max(2);
    let mut plan: Vec<(String, Vec<String>, Vec<Calibration>)> = Vec::new();
    for &kn in &space.knobs {
        let (mut vals, mut cs) = (Vec::new(), Vec::new());
        for i in 0..points {
            let x = kn.from_unit(i as f64 / (points - 1) as f64);
            let mut c = *best;
            c.set(kn, x);
            vals.push(format!("{x:.3}"));
            cs.push(c);
        }
        plan.push((kn.name().to_string(), vals, cs));
    }
    if space.clamps.len() > 1 {
        let cs: Vec<Calibration> = space
            .clamps
            .iter()
            .map(|&cl| Calibration { clamp: cl, ..*best })
            .collect();
        let vals = space.clamps.iter().map(|&c| clamp_name(c).into()).collect();
        plan.push(("velocity clamp".into(), vals, cs));
    }
    if space.table4.len() > 1 {
        let cs: Vec<Calibration> = space
            .table4
            .iter()
            .map(|&t| Calibration { table4: t, ..*best })
            .collect();
        let vals = space
            .table4
            .iter()
            .map(|t| format!("{} obstacles", t.count()))
            .collect();
        plan.push(("Table 4".into(), vals, cs));
    }
    let total: u64 = plan.iter().map(|p| p.2.len() as u64).sum();
    pb.add_length(total * EPISODES_PER_EVALUATION);
    pb.message("calibration: sensitivity");
    plan.into_iter()
        .map(|(setting, values, cs)| {
            let evaluations = log.evaluate(base, target, &cs, pb)?;
            Ok(SensitivityRow {
                setting,
                values,
                evaluations,
            })
        })
        .collect()
}

/// The value of one quantity closest to the target over every evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    pub quantity: Quantity,
    pub target: f64,
    /// The closest value reached; `None` if no evaluation gave one.
    pub value: Option<f64>,
    /// Index into the evaluations it was taken from.
    pub evaluation: Option<usize>,
}

impl Closest {
    pub fn relative_error(&self) -> Option<f64> {
        self.value.map(|v| relative_error(v, self.target))
    }
}

/// Per quantity, the value closest to `target` over `evals`.
pub fn closest(target: &Target, evals: &[Evaluation]) -> Vec<Closest> {
    Quantity::ALL
        .iter()
        .enumerate()
        .map(|(qi, &q)| {
            let want = target.numbers[qi];
            // (index, value, |relative error|) of the closest so far.
            let mut best: Option<(usize, f64, f64)> = None;
            for (i, e) in evals.iter().enumerate() {
                let Some(v) = e.numbers[qi] else { continue };
                let d = relative_error(v, want).abs();
                if best.is_none_or(|b| d < b.2) {
                    best = Some((i, v, d));
                }
            }
            Closest {
                quantity: q,
                target: want,
                value: best.map(|b| b.1),
                evaluation: best.map(|b| b.0),
            }
        })
        .collect()
}

/// A relative error within this counts as reaching a paper number (its own rounding and the
/// reading of its figures are coarser).
pub const REACHED_WITHIN: f64 = 0.05;

/// How a paper number or outcome fares across the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reach {
    /// Under the calibrated setting.
    Calibrated,
    /// By some searched setting, but not together with the others (not at the optimum).
    Alone,
    /// By no setting searched.
    Never,
}

impl Reach {
    pub fn text(self) -> &'static str {
        match self {
            Reach::Calibrated => "reached under the calibrated setting",
            Reach::Alone => "reachable alone, not together with the others",
            Reach::Never => "not reached under any setting searched",
        }
    }

    pub fn key(self) -> &'static str {
        match self {
            Reach::Calibrated => "calibrated",
            Reach::Alone => "alone",
            Reach::Never => "never",
        }
    }
}

/// How quantity `c` fares given the calibrated evaluation `best`.
pub fn reach_number(c: &Closest, best: &Evaluation) -> Reach {
    let qi = Quantity::ALL
        .iter()
        .position(|q| *q == c.quantity)
        .expect("listed");
    let at_best = best.numbers[qi].map(|v| relative_error(v, c.target).abs());
    if at_best.is_some_and(|e| e <= REACHED_WITHIN) {
        Reach::Calibrated
    } else if c
        .relative_error()
        .is_some_and(|e| e.abs() <= REACHED_WITHIN)
    {
        Reach::Alone
    } else {
        Reach::Never
    }
}

/// How preset `k`'s outcome fares: matched at `best`, by some evaluation, or by none.
pub fn reach_outcome(k: usize, best: &Evaluation, evals: &[Evaluation]) -> Reach {
    if best.score.misses[k] == 0.0 {
        Reach::Calibrated
    } else if evals.iter().any(|e| e.score.misses[k] == 0.0) {
        Reach::Alone
    } else {
        Reach::Never
    }
}

/// Where a calibration keeps its evaluations as they finish, so that a killed run resumes
/// without flying them again (the run directory's, [`crate::output::calibration`], writes
/// `calibration-log.csv`; `()` keeps nothing).
pub trait EvalStore {
    /// Opens the store for the run `key` names (every setting its evaluations depend on, see
    /// [`log_key`]): the evaluations an earlier part of that run finished, in flight order;
    /// empty for a fresh run.
    fn begin(&mut self, key: &str) -> Result<Vec<Evaluation>>;
    /// Evaluations finished after the earlier ones, in flight order; durable when this returns.
    fn record(&mut self, evals: &[Evaluation]) -> Result<()>;
}

/// A calibration kept in memory only.
impl EvalStore for () {
    fn begin(&mut self, _: &str) -> Result<Vec<Evaluation>> {
        Ok(Vec::new())
    }
    fn record(&mut self, _: &[Evaluation]) -> Result<()> {
        Ok(())
    }
}

/// What an evaluation log must agree on to be resumed: the format, the base scenario, the
/// target, the space, the budget, the seed, the initial step and the sensitivity's points (the
/// unknown-environment settings are not in it: their sweeps are not logged).
pub fn log_key(base: &Scenario, target: &Target, space: &Space, opts: &CalibrateOptions) -> String {
    let knobs: Vec<&str> = space.knobs.iter().map(|k| k.json_key()).collect();
    let clamps: Vec<&str> = space.clamps.iter().map(|&c| clamp_name(c)).collect();
    let table4: Vec<String> = space.table4.iter().map(|t| t.count().to_string()).collect();
    format!(
        "version {LOG_VERSION}; scenario {}; target {:?}; knobs {}; clamps {}; table4 {}; budget {}; seed {}; sigma0 {:?}; sensitivity points {}",
        crate::tune::settings::scenario_hash(base),
        target,
        knobs.join(" "),
        clamps.join(" "),
        table4.join(" "),
        opts.search.budget,
        opts.search.seed,
        opts.search.sigma0,
        opts.sensitivity_points
    )
}

/// Format version of the evaluation log.
pub const LOG_VERSION: u32 = 1;

/// Evaluations flown in order through an [`EvalStore`]: what an earlier part of the run
/// finished is replayed (checked to be what this run asks), the rest flown in parallel and
/// recorded before the next call.
pub struct EvalLog<'a> {
    store: Option<&'a mut dyn EvalStore>,
    before: Vec<Evaluation>,
    next: usize,
}

impl<'a> EvalLog<'a> {
    /// A log kept nowhere.
    pub fn memory() -> EvalLog<'static> {
        EvalLog {
            store: None,
            before: Vec::new(),
            next: 0,
        }
    }

    /// Opens `store` for the run `key` names.
    pub fn open(store: &'a mut dyn EvalStore, key: &str) -> Result<Self> {
        let before = store.begin(key)?;
        Ok(Self {
            store: Some(store),
            before,
            next: 0,
        })
    }

    /// Evaluations replayed so far.
    pub fn replayed(&self) -> usize {
        self.next
    }

    /// `cs` evaluated on `base` against `target`, in order; one unit of progress per episode.
    pub fn evaluate(
        &mut self,
        base: &Scenario,
        target: &Target,
        cs: &[Calibration],
        pb: &dyn Progress,
    ) -> Result<Vec<Evaluation>> {
        let mut out = Vec::with_capacity(cs.len());
        while out.len() < cs.len() && self.next < self.before.len() {
            let e = &self.before[self.next];
            if !e.calibration.same_bits(&cs[out.len()]) {
                return Err(Error::Usage(format!(
                    "the evaluation log differs from this run at evaluation {} (written by another swarmfield version?); start again with --force",
                    self.next + 1
                )));
            }
            out.push(e.clone());
            self.next += 1;
            pb.inc(EPISODES_PER_EVALUATION);
        }
        let flown = cs[out.len()..]
            .par_iter()
            .map(|c| {
                let e = evaluate(base, target, c);
                pb.inc(EPISODES_PER_EVALUATION);
                e
            })
            .collect::<Result<Vec<_>>>()?;
        if let Some(s) = self.store.as_mut() {
            s.record(&flown)?;
        }
        out.extend(flown);
        Ok(out)
    }
}

/// What `reproduce --calibrate` was asked to do.
#[derive(Debug, Clone)]
pub struct CalibrateOptions {
    pub search: SearchOptions,
    /// Values per knob in the sensitivity table.
    pub sensitivity_points: usize,
    /// The small RSHO sweep of `reproduce --quick` for the unknown environment.
    pub quick: bool,
    /// Reward coefficients (docs/model.md section 5).
    pub c1: f64,
    pub c2: f64,
}

/// The five presets flown under one setting, with their score and the verdicts of `reproduce`.
#[derive(Debug, Clone)]
pub struct Setting {
    pub calibration: Calibration,
    pub scenario: Scenario,
    /// [`Preset::ALL`] order.
    pub flights: Vec<EpisodeSummary>,
    pub evaluation: Evaluation,
    /// `reproduce`'s verdict on each paper claim ([`judge`]), [`Preset::ALL`] order.
    pub verdicts: Vec<Judgement>,
}

impl Setting {
    /// Flies `c` on `base` and judges it. One unit of progress per episode.
    pub fn fly(
        base: &Scenario,
        target: &Target,
        c: &Calibration,
        pb: &dyn Progress,
    ) -> Result<Self> {
        pb.add_length(EPISODES_PER_EVALUATION);
        let scenario = c.apply(base)?;
        let flights = fly_presets(&scenario);
        pb.inc(EPISODES_PER_EVALUATION);
        let rows: Vec<(Preset, EpisodeSummary)> = Preset::ALL
            .iter()
            .copied()
            .zip(flights.iter().cloned())
            .collect();
        let verdicts = Preset::ALL
            .iter()
            .map(|&p| judge(p, &rows, scenario.phys.vmax))
            .collect();
        Ok(Self {
            calibration: *c,
            evaluation: evaluation(c, target, &flights),
            scenario,
            flights,
            verdicts,
        })
    }
}

/// The unknown-environment experiments under the default and the calibrated setting.
#[derive(Debug, Clone)]
pub struct UnknownPair {
    pub default: UnknownEnvironment,
    pub calibrated: UnknownEnvironment,
}

/// Everything `calibration.md` and `calibration.json` report.
#[derive(Debug, Clone)]
pub struct CalibrationStudy {
    pub target: Target,
    pub space: Space,
    pub search: SearchResult,
    pub default: Setting,
    pub best: Setting,
    /// The calibrated knobs at an edge of their range ([`knob_edges`]).
    pub edges: Vec<KnobEdge>,
    /// Empty when the search was stopped.
    pub sensitivity: Vec<SensitivityRow>,
    /// Over the search and the sensitivity runs.
    pub closest: Vec<Closest>,
    /// How each paper number ([`Quantity::ALL`]) and outcome ([`Preset::ALL`]) fares.
    pub reach_numbers: Vec<Reach>,
    pub reach_outcomes: Vec<Reach>,
    /// `None` when the search was stopped.
    pub unknown: Option<UnknownPair>,
}

impl CalibrationStudy {
    pub fn complete(&self) -> bool {
        self.search.complete && self.unknown.is_some()
    }
}

/// Calibrates the paper scenario against the paper's numbers: the search, the default and the
/// calibrated flights, the sensitivity table and the unknown environment under both settings
/// (skipped, with the sensitivity, when the search was stopped).
pub fn calibrate(
    opts: &CalibrateOptions,
    store: &mut dyn EvalStore,
    pb: &dyn Progress,
) -> Result<CalibrationStudy> {
    let base = Scenario::default_paper();
    let target = Target::paper();
    let space = Space::paper();
    let start = Calibration::of(&base);
    let key = log_key(&base, &target, &space, opts);
    let mut log = EvalLog::open(store, &key)?;
    let search = search(&base, &target, &space, &start, &opts.search, &mut log, pb)?;
    let best_c = search.evaluations[search.best].calibration;
    let default = Setting::fly(&base, &target, &start, pb)?;
    let best = Setting::fly(&base, &target, &best_c, pb)?;
    let stopped = || opts.search.stop.load(Ordering::Relaxed);
    let sensitivity = if search.complete && !stopped() {
        sensitivity(
            &base,
            &target,
            &space,
            &best_c,
            opts.sensitivity_points,
            &mut log,
            pb,
        )?
    } else {
        Vec::new()
    };
    let mut all = search.evaluations.clone();
    all.extend(
        sensitivity
            .iter()
            .flat_map(|r| r.evaluations.iter().cloned()),
    );
    let closest = closest(&target, &all);
    let reach_numbers = closest
        .iter()
        .map(|c| reach_number(c, &best.evaluation))
        .collect();
    let reach_outcomes = (0..Preset::ALL.len())
        .map(|k| reach_outcome(k, &best.evaluation, &all))
        .collect();
    let unknown = if search.complete && !stopped() {
        let set = rsho_settings(opts.search.seed, opts.quick, opts.c1, opts.c2);
        // A stop during the unknown environment's sweeps leaves the study partial (the search
        // and its flights are kept), as a stop during the search does.
        let stop = &opts.search.stop;
        let pair = unknown_environment_on(&default.scenario, &set, pb, stop).and_then(|d| {
            Ok(UnknownPair {
                default: d,
                calibrated: unknown_environment_on(&best.scenario, &set, pb, stop)?,
            })
        });
        match pair {
            Ok(p) => Some(p),
            Err(Error::Interrupted(_)) if stopped() => None,
            Err(e) => return Err(e),
        }
    } else {
        None
    };
    let edges = knob_edges(&space, &best_c);
    Ok(CalibrationStudy {
        target,
        space,
        search,
        default,
        edges,
        best,
        sensitivity,
        closest,
        reach_numbers,
        reach_outcomes,
        unknown,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    #[test]
    fn calibrated_knobs_within_five_percent_of_an_end_are_flagged() {
        let mut c = Calibration::of(&Scenario::default_paper());
        c.set(Knob::ObstacleRadius, 0.995);
        c.set(Knob::ArrivalTolerance, 0.955);
        c.set(Knob::ThetaIn, 2.5);
        c.set(Knob::AlphaV, 0.653);
        // 10 ^ (0.06 * log10(200)) is 6 % of the log width above 1 N: inside.
        c.set(Knob::KC, 200f64.powf(0.06));
        let e = knob_edges(&Space::paper(), &c);
        let at = |k: Knob| e.iter().find(|x| x.knob == k).map(|x| x.upper);
        assert_eq!(at(Knob::ObstacleRadius), Some(true), "{e:?}");
        assert_eq!(at(Knob::ArrivalTolerance), Some(true), "{e:?}");
        assert_eq!(at(Knob::ThetaIn), Some(false), "{e:?}");
        assert_eq!(at(Knob::AlphaV), None, "{e:?}");
        assert_eq!(at(Knob::KC), None, "{e:?}");
        let r = e.iter().find(|x| x.knob == Knob::ArrivalTolerance).unwrap();
        assert_eq!(r.range, [0.1, 1.0]);
        // 0.946 is 6 % of the width of [0.1, 1] below its end.
        c.set(Knob::ArrivalTolerance, 0.946);
        assert!(!knob_edges(&Space::paper(), &c)
            .iter()
            .any(|x| x.knob == Knob::ArrivalTolerance));
        // A knob outside the space is not flagged.
        let space = Space {
            knobs: vec![Knob::AlphaV],
            ..Space::paper()
        };
        assert!(knob_edges(&space, &c).is_empty());
    }

    #[test]
    fn units_round_trip_and_project_onto_the_range() {
        for k in Knob::ALL {
            let [lo, hi] = k.range();
            let mid = 0.5 * (lo + hi);
            assert!((k.from_unit(k.to_unit(mid)) - mid).abs() < 1e-9, "{k:?}");
            assert_eq!(k.from_unit(-3.0), lo);
            assert!((k.from_unit(7.0) - hi).abs() < 1e-9);
            assert!(k.from_unit(f64::NAN).is_finite());
        }
    }

    #[test]
    fn the_default_calibration_is_the_paper_scenario() {
        let base = Scenario::default_paper();
        let c = Calibration::of(&base);
        let sc = c.apply(&base).unwrap();
        assert_eq!(fly_presets(&sc), fly_presets(&base));
    }

    #[test]
    fn five_obstacles_fly_as_the_literal_table() {
        let base = Scenario::default_paper();
        let c = Calibration {
            table4: Table4::Five,
            ..Calibration::of(&base)
        };
        let five = c.apply(&base).unwrap();
        let literal = Scenario::from_toml(
            include_str!("../../scenarios/paper_known_literal.toml"),
            "literal",
        )
        .unwrap();
        assert_eq!(five.obstacles, literal.obstacles);
        let p = Preset::IapfOptimal;
        let a = fly::<f64, _>(&five.with_preset(p), &mut NoObserver);
        let b = fly::<f64, _>(&literal.with_preset(p), &mut NoObserver);
        assert_eq!(a, b);
    }

    #[test]
    fn apply_sets_every_knob() {
        let base = Scenario::default_paper();
        let mut c = Calibration::of(&base);
        for k in Knob::ALL {
            let [lo, hi] = k.range();
            c.set(k, lo + 0.3 * (hi - lo));
        }
        c.clamp = VelocityClamp::Norm;
        let sc = c.apply(&base).unwrap();
        assert_eq!(sc.phys.alpha_v, c.get(Knob::AlphaV));
        assert_eq!(sc.phys.k_c, c.get(Knob::KC));
        assert!(sc
            .obstacles
            .iter()
            .all(|o| o.radius == c.get(Knob::ObstacleRadius)));
        assert_eq!(sc.sim.arrival_tolerance, c.get(Knob::ArrivalTolerance));
        assert_eq!(sc.controller.theta_in_deg, c.get(Knob::ThetaIn));
        let h = sc.controller.theta_out_deg / sc.controller.theta_in_deg;
        assert!((h - c.get(Knob::ThetaHysteresis)).abs() < 1e-12);
        assert_eq!(sc.uavs[0].velocity[0], c.get(Knob::V0Scale));
        assert_eq!(sc.sim.velocity_clamp, VelocityClamp::Norm);
        assert_eq!(Calibration::of(&sc).values[..6], c.values[..6]);
    }

    #[test]
    fn outcome_misses_grade_the_kind_of_failure() {
        let base = Scenario::default_paper();
        let flights = fly_presets(&base);
        let apf = &flights[0];
        assert_eq!(Expected::of(apf).miss(apf), 0.0);
        assert_eq!(Expected::Arrives.miss(apf), 1.0);
        // Default apf touches obstacle 1 with UAV1: the paper's "stops in front" is another
        // failure.
        assert_eq!(Expected::Stops { uavs: vec![0, 3] }.miss(apf), 0.5);
        assert_eq!(
            Expected::HitsObstacle {
                uav: 2,
                obstacle: 0
            }
            .miss(apf),
            0.25
        );
        let opt = &flights[3];
        assert_eq!(Expected::Arrives.miss(opt), 0.0);
        assert_eq!(Expected::UavsCollide { among: vec![1, 2] }.miss(opt), 1.0);
    }

    #[test]
    fn the_objective_is_zero_on_a_synthetic_target_and_positive_elsewhere() {
        let base = Scenario::default_paper();
        let mut known = Calibration::of(&base);
        known.set(Knob::AlphaV, 0.45);
        known.set(Knob::ArrivalTolerance, 0.8);
        let flights = fly_presets(&known.apply(&base).unwrap());
        let target = Target::of_flights(&flights).expect("both IAPF presets arrive");
        let e = evaluate(&base, &target, &known).unwrap();
        assert_eq!(e.score.total, 0.0, "{:?}", e.score);
        let d = evaluate(&base, &target, &Calibration::of(&base)).unwrap();
        assert!(d.score.total > 1e-3, "{:?}", d.score);
        // The paper target is not met by the defaults: outcomes and numbers both miss.
        let p = evaluate(&base, &Target::paper(), &Calibration::of(&base)).unwrap();
        assert!(p.score.misses.iter().sum::<f64>() > 0.0);
        assert!(p.score.terms[0] > 0.05, "t_f 23.03 s vs 17.48 s");
    }

    #[test]
    fn the_search_recovers_a_known_setting_from_a_perturbed_start() {
        let base = Scenario::default_paper();
        let mut known = Calibration::of(&base);
        known.set(Knob::AlphaV, 0.45);
        known.set(Knob::ArrivalTolerance, 0.8);
        let target =
            Target::of_flights(&fly_presets(&known.apply(&base).unwrap())).expect("arrives");
        let space = Space {
            knobs: vec![Knob::AlphaV, Knob::ArrivalTolerance],
            clamps: vec![VelocityClamp::Axis],
            table4: vec![Table4::Two],
        };
        // Start at the defaults (0.663, 0.5), the perturbed setting.
        let start = Calibration::of(&base);
        let opts = SearchOptions::new(5 * (1 + 30 * space.lambda() as u64), 3);
        let r = search(
            &base,
            &target,
            &space,
            &start,
            &opts,
            &mut EvalLog::memory(),
            &Silent,
        )
        .unwrap();
        assert!(r.complete);
        let best = &r.evaluations[r.best];
        let tol = |k: Knob| 0.05 * (k.range()[1] - k.range()[0]);
        for k in [Knob::AlphaV, Knob::ArrivalTolerance] {
            assert!(
                (best.calibration.get(k) - known.get(k)).abs() <= tol(k),
                "{k:?}: found {} want {} (score {:?})",
                best.calibration.get(k),
                known.get(k),
                best.score
            );
        }
        assert!(best.score.total < 1e-3, "{:?}", best.score);
        // Deterministic by seed.
        let again = search(
            &base,
            &target,
            &space,
            &start,
            &opts,
            &mut EvalLog::memory(),
            &Silent,
        )
        .unwrap();
        assert_eq!(again, r);
    }

    #[test]
    fn budgets_outside_the_range_are_refused_and_a_stop_keeps_what_finished() {
        let base = Scenario::default_paper();
        let space = Space::paper();
        let start = Calibration::of(&base);
        let t = Target::paper();
        let e = search(
            &base,
            &t,
            &space,
            &start,
            &SearchOptions::new(10, 1),
            &mut EvalLog::memory(),
            &Silent,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains(&space.min_budget().to_string()), "{e}");
        let opts = SearchOptions::new(space.min_budget(), 1);
        opts.stop.store(true, Ordering::Relaxed);
        let r = search(
            &base,
            &t,
            &space,
            &start,
            &opts,
            &mut EvalLog::memory(),
            &Silent,
        )
        .unwrap();
        assert!(!r.complete);
        assert_eq!(r.evaluations.len(), 1, "only the first start was flown");
    }

    /// Keeps what it is told, and hands the first `keep` back to the next run.
    #[derive(Default)]
    struct Kept {
        evals: Vec<Evaluation>,
        key: String,
        keep: usize,
    }

    impl EvalStore for Kept {
        fn begin(&mut self, key: &str) -> Result<Vec<Evaluation>> {
            if !self.key.is_empty() && self.key != key {
                return Err(Error::Usage("another run".into()));
            }
            self.key = key.to_string();
            self.evals.truncate(self.keep);
            Ok(self.evals.clone())
        }
        fn record(&mut self, evals: &[Evaluation]) -> Result<()> {
            self.evals.extend_from_slice(evals);
            Ok(())
        }
    }

    #[test]
    fn a_search_resumed_from_part_of_its_log_replays_it_and_ends_as_one_run() {
        let base = Scenario::default_paper();
        let t = Target::paper();
        let mut space = Space::paper();
        space.clamps.truncate(1);
        space.table4.truncate(1);
        let start = Calibration::of(&base);
        let opts = SearchOptions::new(space.min_budget() * 2, 3);
        let key = "k";
        let mut store = Kept::default();
        let whole = {
            let mut log = EvalLog::open(&mut store, key).unwrap();
            search(&base, &t, &space, &start, &opts, &mut log, &Silent).unwrap()
        };
        assert_eq!(
            store.evals, whole.evaluations,
            "every evaluation is recorded"
        );
        for keep in [1, whole.evaluations.len() / 2, whole.evaluations.len()] {
            store.keep = keep;
            let mut log = EvalLog::open(&mut store, key).unwrap();
            let again = search(&base, &t, &space, &start, &opts, &mut log, &Silent).unwrap();
            assert_eq!(log.replayed(), keep);
            assert_eq!(again, whole, "resumed after {keep} evaluations");
        }
        // A log of another run (here: another seed's samples) is refused, not mixed in.
        store.keep = whole.evaluations.len();
        let mut log = EvalLog::open(&mut store, key).unwrap();
        let other = SearchOptions::new(space.min_budget() * 2, 4);
        let e = search(&base, &t, &space, &start, &other, &mut log, &Silent).unwrap_err();
        assert!(e.to_string().contains("evaluation 2"), "{e}");
    }
}
