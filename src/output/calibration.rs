//! `calibration.json`: the machine-readable side of `reproduce --calibrate`
//! ([`crate::study::calibrate`]). Stable keys `version`, `best`, `default`, `conclusion`,
//! `edges`, `outcomes`, `sensitivity`, `space`, `unknown`; settings by their `calibration.json` knob keys
//! (`alpha_v_per_s`, `k_c_n`, `obstacle_radius_m`, `arrival_tolerance_m`, `theta_in_deg`,
//! `theta_hysteresis`, `v0_scale`), numbers by their quantity keys (`tf_optimal_s`, ...).

use crate::output::{sig, sig_opt};
use crate::scenario::Preset;
use crate::study::calibrate::{
    clamp_name, CalibrationStudy, Evaluation, Knob, Quantity, Setting, CALIBRATION_EDGE_BAND,
    MISSING_TERM, OUTCOME_WEIGHT, REACHED_WITHIN, TERM_CAP,
};
use crate::study::reproduce::UnknownEnvironment;
use serde::Serialize;
use std::collections::BTreeMap;

/// Format version of `calibration.json`.
pub const CALIBRATION_VERSION: u32 = 1;

/// The `calibration.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct CalibrationDoc {
    /// The calibrated setting (lowest objective found).
    pub best: SettingDoc,
    /// The `--budget` in episodes (5 per evaluated setting).
    pub budget_episodes: u64,
    /// False when the search was stopped (Ctrl-C): no sensitivity, no unknown environment.
    pub complete: bool,
    /// Per paper number: how close the search came.
    pub conclusion: Vec<ConclusionDoc>,
    /// The defaults of docs/model.md section 4.
    pub default: SettingDoc,
    /// The edge band: a fraction of a range's width, in its search scale (log for `k_c_n`).
    pub edge_band: f64,
    /// The calibrated settings within `edge_band` of an end of their range: the range, not the
    /// paper's numbers, may have stopped them there.
    pub edges: Vec<EdgeDoc>,
    /// Episodes flown by the search.
    pub episodes: u64,
    /// CMA-ES generations per categorical combination.
    pub generations: u64,
    pub objective: ObjectiveDoc,
    /// Per preset: the paper's outcome, ours under both settings.
    pub outcomes: Vec<OutcomeDoc>,
    /// CMA-ES population per generation.
    pub population: usize,
    pub seed: u64,
    pub sensitivity: Vec<SensitivityDoc>,
    pub space: SpaceDoc,
    pub swarmfield_version: String,
    /// The unknown-environment experiments under both settings; null when stopped.
    pub unknown: Option<UnknownDoc>,
    /// [`CALIBRATION_VERSION`].
    pub version: u32,
}

/// One setting: values, objective and results.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SettingDoc {
    /// `axis` or `norm` (`sim.velocity_clamp`).
    pub clamp: String,
    /// By quantity key; null where the flight gives none (t_f without an arrival).
    pub numbers: BTreeMap<String, Option<f64>>,
    /// The objective (0 = the paper's numbers and outcomes exactly).
    pub objective: f64,
    /// Outcome label per preset, in preset order.
    pub outcomes: Vec<String>,
    /// By knob key.
    pub settings: BTreeMap<String, f64>,
    /// Obstacles of the Table 4 field (2 de-duplicated, 5 as extracted).
    pub table4_obstacles: usize,
    /// `reproduce`'s verdict per preset with its tolerance ("holds within 25 % (...)",
    /// "direction holds, size does not (...)", "partly holds", "does not hold", ...).
    pub verdicts: Vec<String>,
}

/// A calibrated setting at an edge of its range.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct EdgeDoc {
    /// `upper` or `lower`.
    pub end: String,
    pub hi: f64,
    /// The knob key (`obstacle_radius_m`, ...).
    pub key: String,
    pub lo: f64,
    /// The range is searched on a log scale.
    pub log: bool,
    pub value: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ConclusionDoc {
    /// The calibrated setting's value.
    pub calibrated: Option<f64>,
    /// The closest value any setting searched gave.
    pub closest: Option<f64>,
    pub closest_relative_error: Option<f64>,
    pub paper: f64,
    /// Quantity key.
    pub quantity: String,
    /// "calibrated" (within `reached_within` under the calibrated setting), "alone" (by some
    /// setting, not the calibrated one) or "never".
    pub reach: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct OutcomeDoc {
    pub calibrated: String,
    pub default: String,
    pub paper: String,
    pub preset: String,
    /// As in [`ConclusionDoc::reach`].
    pub reach: String,
}

/// The objective's constants (docs/model.md 8.29).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ObjectiveDoc {
    pub missing_term: f64,
    pub outcome_weight: f64,
    pub reached_within: f64,
    pub term_cap: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SpaceDoc {
    pub clamps: Vec<String>,
    pub knobs: Vec<KnobDoc>,
    pub table4_obstacles: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct KnobDoc {
    pub default: f64,
    pub hi: f64,
    /// The knob key (`alpha_v_per_s`, ...).
    pub key: String,
    pub lo: f64,
    pub log: bool,
    pub reason: String,
    /// Where it lives in a scenario file.
    pub scenario_key: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SensitivityDoc {
    /// Per quantity key, the value at each tried value.
    pub numbers: BTreeMap<String, Vec<Option<f64>>>,
    pub objective: Vec<f64>,
    /// Per tried value, the outcome label of each preset.
    pub outcomes: Vec<Vec<String>>,
    /// The knob key, `velocity_clamp` or `table4`.
    pub setting: String,
    pub values: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct UnknownDoc {
    pub calibrated: UnknownSideDoc,
    pub default: UnknownSideDoc,
}

#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct UnknownSideDoc {
    /// Fields on which the chosen weights arrived, of `fields`.
    pub chosen_arrived: u32,
    pub chosen_wc: f64,
    pub chosen_wp: f64,
    pub chosen_wv: f64,
    /// Experiment 1's verdict with its tolerance and evidence (`reproduce`'s label).
    pub exp1_verdict: String,
    pub exp2_chosen_tf_s: Option<f64>,
    pub exp2_hjb_tf_s: Option<f64>,
    /// Experiment 2's verdict with its tolerance and significance (`reproduce`'s label).
    pub exp2_verdict: String,
    pub fields: u64,
    /// Rank of the HJB weights (1 = best); null if not ranked.
    pub hjb_rank: Option<usize>,
}

fn numbers(e: &Evaluation) -> BTreeMap<String, Option<f64>> {
    Quantity::ALL
        .iter()
        .zip(e.numbers)
        .map(|(q, v)| (q.json_key().to_string(), sig_opt(v)))
        .collect()
}

fn setting(s: &Setting) -> SettingDoc {
    let c = &s.calibration;
    SettingDoc {
        clamp: clamp_name(c.clamp).into(),
        numbers: numbers(&s.evaluation),
        objective: sig(s.evaluation.score.total),
        outcomes: s.evaluation.outcomes.clone(),
        settings: Knob::ALL
            .iter()
            .map(|k| (k.json_key().to_string(), c.get(*k)))
            .collect(),
        table4_obstacles: c.table4.count(),
        verdicts: s.verdicts.iter().map(|j| j.label.clone()).collect(),
    }
}

fn unknown_side(u: &UnknownEnvironment) -> UnknownSideDoc {
    let b = &u.sweep.best;
    UnknownSideDoc {
        chosen_arrived: b.arrived,
        chosen_wc: b.weights.wc,
        chosen_wp: b.weights.wp,
        chosen_wv: b.weights.wv,
        exp1_verdict: u.exp1.judgement.label.clone(),
        exp2_chosen_tf_s: sig_opt(u.exp2.rsho.summary.mission_time),
        exp2_hjb_tf_s: sig_opt(u.exp2.hjb.summary.mission_time),
        exp2_verdict: u.exp2.judgement.label.clone(),
        fields: u.sweep.settings.fields,
        hjb_rank: u.sweep.hjb.as_ref().map(|h| h.0),
    }
}

impl CalibrationDoc {
    pub fn of(st: &CalibrationStudy, budget: u64, seed: u64) -> Self {
        let best_eval = &st.best.evaluation;
        let conclusion = st
            .closest
            .iter()
            .zip(&st.reach_numbers)
            .map(|(c, r)| {
                let qi = Quantity::ALL
                    .iter()
                    .position(|q| *q == c.quantity)
                    .expect("listed");
                ConclusionDoc {
                    calibrated: sig_opt(best_eval.numbers[qi]),
                    closest: sig_opt(c.value),
                    closest_relative_error: sig_opt(c.relative_error()),
                    paper: c.target,
                    quantity: c.quantity.json_key().into(),
                    reach: r.key().into(),
                }
            })
            .collect();
        let outcomes = Preset::ALL
            .iter()
            .enumerate()
            .map(|(k, p)| OutcomeDoc {
                calibrated: st.best.evaluation.outcomes[k].clone(),
                default: st.default.evaluation.outcomes[k].clone(),
                paper: st.target.outcomes[k].text(),
                preset: p.name().into(),
                reach: st.reach_outcomes[k].key().into(),
            })
            .collect();
        let sensitivity = st
            .sensitivity
            .iter()
            .map(|r| SensitivityDoc {
                numbers: Quantity::ALL
                    .iter()
                    .enumerate()
                    .map(|(qi, q)| {
                        let v = r
                            .evaluations
                            .iter()
                            .map(|e| sig_opt(e.numbers[qi]))
                            .collect();
                        (q.json_key().to_string(), v)
                    })
                    .collect(),
                objective: r.evaluations.iter().map(|e| sig(e.score.total)).collect(),
                outcomes: r.evaluations.iter().map(|e| e.outcomes.clone()).collect(),
                setting: r.setting.clone(),
                values: r.values.clone(),
            })
            .collect();
        let start = &st.default.calibration;
        CalibrationDoc {
            best: setting(&st.best),
            budget_episodes: budget,
            complete: st.complete(),
            conclusion,
            default: setting(&st.default),
            edge_band: CALIBRATION_EDGE_BAND,
            edges: st
                .edges
                .iter()
                .map(|e| EdgeDoc {
                    end: if e.upper { "upper" } else { "lower" }.into(),
                    hi: e.range[1],
                    key: e.knob.json_key().into(),
                    lo: e.range[0],
                    log: e.knob.log(),
                    value: e.value,
                })
                .collect(),
            episodes: st.search.episodes,
            generations: st.search.generations,
            objective: ObjectiveDoc {
                missing_term: MISSING_TERM,
                outcome_weight: OUTCOME_WEIGHT,
                reached_within: REACHED_WITHIN,
                term_cap: TERM_CAP,
            },
            outcomes,
            population: st.search.lambda,
            seed,
            sensitivity,
            space: SpaceDoc {
                clamps: st
                    .space
                    .clamps
                    .iter()
                    .map(|c| clamp_name(*c).into())
                    .collect(),
                knobs: st
                    .space
                    .knobs
                    .iter()
                    .map(|k| KnobDoc {
                        default: start.get(*k),
                        hi: k.range()[1],
                        key: k.json_key().into(),
                        lo: k.range()[0],
                        log: k.log(),
                        reason: k.reason().into(),
                        scenario_key: k.key().into(),
                    })
                    .collect(),
                table4_obstacles: st.space.table4.iter().map(|t| t.count()).collect(),
            },
            swarmfield_version: env!("CARGO_PKG_VERSION").into(),
            unknown: st.unknown.as_ref().map(|u| UnknownDoc {
                calibrated: unknown_side(&u.calibrated),
                default: unknown_side(&u.default),
            }),
            version: CALIBRATION_VERSION,
        }
    }
}
