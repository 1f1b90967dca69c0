//! `sweep.json`: settings, backend, progress, wall time, throughput and the best candidates of a
//! sweep ([`SweepDoc::of_sweep`]) or of merged shards ([`SweepDoc::of_merge`]). Stable keys
//! `backend`, `candidates`, `fields`, `episodes`, `wall_s`, `uav_steps_per_s`, `best`.

use crate::model::Weights;
use crate::output::merge::MergeReport;
use crate::output::{finite_or_null, sig, sorted_keys};
use crate::scenario::{FieldSpec, Scenario, SettingKey};
use crate::tune::sampler::{ParamRange, SamplerKind, SamplerSpec};
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::settings::{scenario_hash, SweepSettings};
use crate::tune::sweep::{rate, Shard, SweepReport};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Format version of `sweep.json`.
///
/// 2: `mean_tf_s`, `worst_tf_s` (were `mean_tf`, `worst_tf`); measured numbers rounded to
/// [`crate::output::SIGNIFICANT_DIGITS`] (the settings are written exactly, `--resume` and
/// `merge` compare them).
pub const SWEEP_VERSION: u32 = 2;

/// The `sweep.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SweepDoc {
    /// The evaluator (`cpu (2 threads)`, the GPU adapter); the backends of merged shards, or of
    /// the parts of a sweep resumed with `--force-backend` in the order they wrote rows, joined
    /// by ` + `.
    pub backend: String,
    /// The first of the ranking (docs/model.md section 5); null before any candidate finished.
    pub best: Option<CandidateDoc>,
    /// Finished candidates.
    pub candidates: usize,
    pub complete: bool,
    pub episodes: u64,
    pub episodes_per_s: f64,
    /// Candidates (each on every field) per second.
    pub evaluations_per_s: f64,
    pub fields: u64,
    /// The shard directories of a merge; absent for a sweep.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub merged_from: Option<Vec<String>>,
    pub numeric_faults: u64,
    /// Draws the R1 rule rejected.
    pub rejected: Option<u64>,
    pub seed: u64,
    pub settings: SettingsDoc,
    pub shard: Option<ShardDoc>,
    /// The swarmfield release that wrote the file (provenance; the format is `version`).
    pub swarmfield_version: String,
    /// The best candidates in rank order (`--top`).
    pub top: Vec<CandidateDoc>,
    /// Candidates of the whole sweep (all shards).
    pub total_candidates: u64,
    pub uav_steps: u64,
    pub uav_steps_per_s: f64,
    /// [`SWEEP_VERSION`].
    pub version: u32,
    /// Sweep time (s): summed over resumed runs, or over the merged shards.
    pub wall_s: f64,
}

/// One candidate's scores; rates in 0..1, times in s, undefined means null.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct CandidateDoc {
    pub collision_rate: f64,
    pub id: u64,
    /// Paper-strict mean Reward (null for -inf: a failure on some field).
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub mean_reward: f64,
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub mean_reward_success: f64,
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub mean_tf_s: f64,
    /// The `--param` settings it varied, by scenario key; absent for the (wp, wv) search.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub settings: std::collections::BTreeMap<String, f64>,
    pub success_rate: f64,
    pub timeout_rate: f64,
    pub wc: f64,
    #[serde(serialize_with = "finite_or_null")]
    #[schemars(with = "Option<f64>")]
    pub worst_tf_s: f64,
    pub wp: f64,
    pub wv: f64,
}

impl From<&CandidateStats> for CandidateDoc {
    fn from(s: &CandidateStats) -> Self {
        Self {
            collision_rate: sig(s.collision_rate()),
            id: s.id,
            mean_reward: sig(s.mean_reward),
            mean_reward_success: sig(s.mean_reward_success),
            mean_tf_s: sig(s.mean_tf),
            settings: s.settings.iter().map(|(k, x)| (k.name(), sig(x))).collect(),
            success_rate: sig(s.success_rate()),
            timeout_rate: sig(s.timeout_rate()),
            wc: sig(s.weights.wc),
            worst_tf_s: sig(s.worst_tf),
            wp: sig(s.weights.wp),
            wv: sig(s.weights.wv),
        }
    }
}

/// What makes two runs the same sweep (compared by `--resume` and `merge`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SettingsDoc {
    pub c1: f64,
    pub c2: f64,
    pub candidates: u64,
    #[serde(serialize_with = "sorted_keys")]
    pub field_spec: FieldSpec,
    pub fields: u64,
    /// `sweep --fields scenario`: the one field is the scenario's own obstacles; absent for
    /// random fields.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub own_obstacles: bool,
    pub sampler: SamplerDoc,
    pub scenario: String,
    /// [`scenario_hash`] of the scenario swept.
    pub scenario_hash: String,
    pub seed: u64,
    /// The scenario's `[disturbance]` block (docs/model.md 9); absent when all off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<crate::model::Disturbance>,
}

/// The candidate sampler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SamplerDoc {
    /// `--include` candidates as `[wp, wv, wc]`.
    pub include: Vec<[f64; 3]>,
    pub kind: SamplerKind,
    /// lambda_2 of the R1 rejection rule, null without it.
    pub reject_r1_lambda2: Option<f64>,
    /// `--param` ranges in the order given; absent for the paper's (wp, wv) search.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<ParamDoc>,
    pub wc: f64,
    pub wp_range: [f64; 2],
    pub wv_range: [f64; 2],
}

/// One `--param` range, `[lo, hi)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ParamDoc {
    pub hi: f64,
    /// The scenario key, e.g. `params.d0`.
    #[schemars(with = "String")]
    pub key: SettingKey,
    pub lo: f64,
    /// Drawn uniformly in ln x.
    pub log: bool,
}

impl SettingsDoc {
    pub fn new(s: &SweepSettings, sc: &Scenario) -> Self {
        Self {
            c1: s.c1,
            c2: s.c2,
            candidates: s.candidates,
            field_spec: s.field_spec.clone(),
            fields: s.fields,
            own_obstacles: s.own_obstacles,
            sampler: SamplerDoc {
                include: s
                    .sampler
                    .include
                    .iter()
                    .map(|w| [w.wp, w.wv, w.wc])
                    .collect(),
                kind: s.sampler.kind,
                reject_r1_lambda2: s.sampler.reject_r1,
                params: s
                    .sampler
                    .params
                    .iter()
                    .map(|p| ParamDoc {
                        hi: p.hi,
                        key: p.key,
                        lo: p.lo,
                        log: p.log,
                    })
                    .collect(),
                wc: s.sampler.wc,
                wp_range: s.sampler.wp,
                wv_range: s.sampler.wv,
            },
            scenario: sc.name.clone(),
            scenario_hash: scenario_hash(sc),
            seed: s.seed,
            disturbance: (!sc.disturbance.is_off()).then(|| sc.disturbance.clone()),
        }
    }

    /// The settings read back (the scenario is named, not stored).
    pub fn sweep_settings(&self) -> SweepSettings {
        SweepSettings {
            seed: self.seed,
            candidates: self.candidates,
            fields: self.fields,
            own_obstacles: self.own_obstacles,
            field_spec: self.field_spec.clone(),
            sampler: SamplerSpec {
                kind: self.sampler.kind,
                wp: self.sampler.wp_range,
                wv: self.sampler.wv_range,
                wc: self.sampler.wc,
                reject_r1: self.sampler.reject_r1_lambda2,
                include: self
                    .sampler
                    .include
                    .iter()
                    .map(|&[wp, wv, wc]| Weights { wp, wv, wc })
                    .collect(),
                params: self
                    .sampler
                    .params
                    .iter()
                    .map(|p| ParamRange {
                        key: p.key,
                        lo: p.lo,
                        hi: p.hi,
                        log: p.log,
                    })
                    .collect(),
            },
            c1: self.c1,
            c2: self.c2,
        }
    }
}

/// The candidate ids of one shard: `first..end`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ShardDoc {
    pub count: u32,
    pub end: u64,
    pub first: u64,
    /// 1-based.
    pub index: u32,
}

impl ShardDoc {
    pub fn new(s: &Shard, total: u64) -> Self {
        let r = s.range(total);
        Self {
            count: s.count,
            end: r.end,
            first: r.start,
            index: s.index,
        }
    }
}

/// What `sweep.json` derives from the finished candidates.
struct Ranked {
    best: Option<CandidateDoc>,
    top: Vec<CandidateDoc>,
    episodes: u64,
    uav_steps: u64,
    numeric_faults: u64,
}

fn ranked(stats: &[CandidateStats], top: usize) -> Ranked {
    let order = ranking(stats);
    Ranked {
        best: order.first().map(|&i| CandidateDoc::from(&stats[i])),
        top: order
            .iter()
            .take(top)
            .map(|&i| CandidateDoc::from(&stats[i]))
            .collect(),
        episodes: stats.iter().map(|s| s.episodes as u64).sum(),
        uav_steps: stats.iter().map(|s| s.uav_steps).sum(),
        numeric_faults: stats.iter().map(|s| s.numeric_fault as u64).sum(),
    }
}

impl SweepDoc {
    /// The document of sweep run `r` of `sc`, with the `top` best candidates.
    pub fn of_sweep(sc: &Scenario, r: &SweepReport, top: usize) -> Self {
        let k = ranked(&r.stats, top);
        let wall = r.total_wall_s;
        Self {
            backend: r.backend.clone(),
            best: k.best,
            candidates: r.stats.len(),
            complete: r.complete,
            episodes: k.episodes,
            episodes_per_s: sig(rate(k.episodes as f64, wall)),
            evaluations_per_s: sig(rate(r.stats.len() as f64, wall)),
            fields: r.settings.fields,
            merged_from: None,
            numeric_faults: k.numeric_faults,
            rejected: Some(r.rejected),
            seed: r.settings.seed,
            settings: SettingsDoc::new(&r.settings, sc),
            shard: r.shard.map(|s| ShardDoc::new(&s, r.settings.candidates)),
            swarmfield_version: env!("CARGO_PKG_VERSION").to_string(),
            top: k.top,
            total_candidates: r.settings.candidates,
            uav_steps: k.uav_steps,
            uav_steps_per_s: sig(rate(k.uav_steps as f64, wall)),
            version: SWEEP_VERSION,
            wall_s: sig(wall),
        }
    }

    /// The document of merged shards `m` (from `dirs`, with the shards' `settings` and R1
    /// rejection count), with the `top` best candidates.
    pub fn of_merge(
        m: &MergeReport,
        settings: SettingsDoc,
        rejected: Option<u64>,
        dirs: &[PathBuf],
        top: usize,
    ) -> Self {
        let k = ranked(&m.stats, top);
        Self {
            backend: m.backends.join(" + "),
            best: k.best,
            candidates: m.stats.len(),
            complete: true,
            episodes: k.episodes,
            episodes_per_s: sig(rate(k.episodes as f64, m.wall_s)),
            evaluations_per_s: sig(rate(m.stats.len() as f64, m.wall_s)),
            fields: settings.fields,
            merged_from: Some(dirs.iter().map(|d| d.display().to_string()).collect()),
            numeric_faults: k.numeric_faults,
            rejected,
            seed: settings.seed,
            shard: None,
            swarmfield_version: env!("CARGO_PKG_VERSION").to_string(),
            top: k.top,
            total_candidates: settings.candidates,
            uav_steps: k.uav_steps,
            uav_steps_per_s: sig(rate(k.uav_steps as f64, m.wall_s)),
            version: SWEEP_VERSION,
            wall_s: sig(m.wall_s),
            settings,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::keys_sorted;
    use crate::tune::evaluate::{Candidate, EpisodeResult};

    fn stats(id: u64, outcome: crate::sim::Outcome) -> CandidateStats {
        let r = EpisodeResult {
            outcome: outcome.code(),
            steps: 2000,
            t_end: 20.0,
            formation_error_integral: 1.0,
            ..Default::default()
        };
        let c = Candidate::new(id, Weights::OPTIMAL);
        CandidateStats::from_results(&c, &[r], 4, 0.5, 0.1)
    }

    #[test]
    fn keys_are_sorted_and_settings_read_back() {
        use crate::sim::Outcome::{Arrived, Collided};
        let sc = Scenario::default_paper();
        let mut settings = SweepSettings::paper(5, 2, 1);
        settings.sampler.include = vec![Weights::OPTIMAL];
        settings.sampler.reject_r1 = Some(2.0);
        let r = SweepReport {
            backend: "cpu".into(),
            settings: settings.clone(),
            shard: Some(Shard { index: 1, count: 2 }),
            slice: 0..1,
            stats: vec![stats(0, Collided), stats(1, Arrived)],
            complete: true,
            rejected: 3,
            wall_s: 1.0,
            episodes_run: 2,
            uav_steps_run: 16000,
            total_wall_s: 2.0,
        };
        let doc = SweepDoc::of_sweep(&sc, &r, 10);
        assert!(keys_sorted(&doc));
        let v = serde_json::to_value(&doc).unwrap();
        assert_eq!(v["version"], SWEEP_VERSION);
        assert_eq!(v["best"]["id"], 1);
        assert!(
            v["top"][1]["mean_reward"].is_null(),
            "-inf is written as null"
        );
        assert_eq!(v["uav_steps_per_s"], 8000.0);
        assert!(v.get("merged_from").is_none());
        let back: SettingsDoc = serde_json::from_value(v["settings"].clone()).unwrap();
        assert_eq!(back.sweep_settings(), settings);
        assert_eq!(back, doc.settings);
    }
}
