//! `holdout.json` of `sweep --holdout N`: the best candidates of the search re-scored on `N`
//! fields it never flew, with their training and hold-out ranks side by side. Every number is a
//! function of the run's settings, so the file is the same bytes on every backend, thread count
//! and resume.

use crate::error::Result;
use crate::output::rundir::RunDir;
use crate::output::{sig, sorted_keys};
use crate::scenario::FieldSpec;
use crate::tune::holdout::{HoldoutReport, HoldoutRow};
use crate::tune::score::CandidateStats;
use crate::tune::settings::SweepSettings;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const HOLDOUT_JSON: &str = "holdout.json";

/// Format version of `holdout.json`.
pub const HOLDOUT_VERSION: u32 = 1;

/// The `holdout.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct HoldoutDoc {
    /// The re-scored candidates in hold-out rank order.
    pub candidates: Vec<HoldoutCandidateDoc>,
    /// The generator of the hold-out fields (the run's).
    #[serde(serialize_with = "sorted_keys")]
    pub field_spec: FieldSpec,
    /// Field indices `[first, end)` of the hold-out: field k comes from (seed, k) alone.
    pub holdout_fields: IndexRange,
    pub seed: u64,
    /// `random`, `halving` or `cmaes`.
    pub strategy: String,
    /// Field indices `[first, end)` the search flew; `null` when it flew the scenario's own
    /// obstacles (`--fields scenario`).
    pub training_fields: Option<IndexRange>,
    /// [`HOLDOUT_VERSION`].
    pub version: u32,
}

/// Field indices `[first, end)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct IndexRange {
    pub end: u64,
    pub first: u64,
}

/// One candidate.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct HoldoutCandidateDoc {
    /// Whether `best.toml` holds it (re-scored even where it is not among the top).
    pub best_toml: bool,
    pub holdout: HoldoutStatsDoc,
    pub id: u64,
    /// The `--param` settings it varied, by scenario key; absent for the (wp, wv) search.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, f64>,
    pub training: StatsDoc,
    pub wc: f64,
    pub wp: f64,
    pub wv: f64,
}

/// Statistics over the training fields the candidate flew.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct StatsDoc {
    pub arrived: u32,
    pub episodes: u32,
    /// Mean Reward over the successful episodes; `null` without one.
    pub mean_reward_success: Option<f64>,
    /// Mean t_f over the successful episodes (s); `null` without one.
    pub mean_tf_s: Option<f64>,
    /// 1-based rank in the search's order (halving: its rounds').
    pub rank: usize,
    pub success_rate: f64,
}

/// Statistics over the hold-out fields.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct HoldoutStatsDoc {
    pub arrived: u32,
    pub collided: u32,
    pub episodes: u32,
    pub mean_reward_success: Option<f64>,
    pub mean_tf_s: Option<f64>,
    /// 1-based rank among the re-scored candidates (the sweep's rule on the hold-out fields).
    pub rank: usize,
    pub success_rate: f64,
    /// Wilson score 95 % interval `[lo, hi]` of the success rate.
    pub success_rate_ci95: [f64; 2],
    /// Timeouts and trapped runs.
    pub timeout: u32,
    pub worst_tf_s: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then(|| sig(x))
}

fn stats_doc(s: &CandidateStats, rank: usize) -> StatsDoc {
    StatsDoc {
        arrived: s.arrived,
        episodes: s.episodes,
        mean_reward_success: finite(s.mean_reward_success),
        mean_tf_s: finite(s.mean_tf),
        rank,
        success_rate: sig(s.success_rate()),
    }
}

impl HoldoutCandidateDoc {
    fn new(r: &HoldoutRow) -> Self {
        let (t, h) = (&r.training, &r.holdout);
        Self {
            best_toml: r.chosen,
            holdout: HoldoutStatsDoc {
                arrived: h.arrived,
                collided: h.collided,
                episodes: h.episodes,
                mean_reward_success: finite(h.mean_reward_success),
                mean_tf_s: finite(h.mean_tf),
                rank: r.holdout_rank,
                success_rate: sig(h.success_rate()),
                success_rate_ci95: [sig(r.success_ci95.0), sig(r.success_ci95.1)],
                timeout: h.timeout + h.trapped,
                worst_tf_s: finite(h.worst_tf),
            },
            id: t.id,
            settings: t.settings.iter().map(|(k, x)| (k.name(), x)).collect(),
            training: stats_doc(t, r.training_rank),
            wc: t.weights.wc,
            wp: t.weights.wp,
            wv: t.weights.wv,
        }
    }
}

impl HoldoutDoc {
    pub fn new(set: &SweepSettings, strategy: &str, report: &HoldoutReport) -> Self {
        Self {
            candidates: report.rows.iter().map(HoldoutCandidateDoc::new).collect(),
            field_spec: set.field_spec.clone(),
            holdout_fields: IndexRange {
                end: report.fields.end,
                first: report.fields.start,
            },
            seed: set.seed,
            strategy: strategy.to_string(),
            training_fields: (!set.own_obstacles).then_some(IndexRange {
                end: set.fields,
                first: 0,
            }),
            version: HOLDOUT_VERSION,
        }
    }
}

/// Writes `DIR/holdout.json` atomically under the run directory's lock; returns its path.
pub fn write_holdout(dir: &Path, doc: &HoldoutDoc) -> Result<PathBuf> {
    let text = serde_json::to_string_pretty(doc).expect("json") + "\n";
    RunDir::open(dir)?.write(HOLDOUT_JSON, text.as_bytes())
}

#[cfg(test)]
mod tests {
    #[test]
    fn keys_are_in_alphabetical_order() {
        let doc = super::IndexRange { end: 3, first: 1 };
        assert!(crate::output::keys_sorted(&doc));
        let s = super::StatsDoc {
            arrived: 1,
            episodes: 2,
            mean_reward_success: None,
            mean_tf_s: None,
            rank: 1,
            success_rate: 0.5,
        };
        assert!(crate::output::keys_sorted(&s));
    }
}
