//! CPU-vs-GPU agreement on the same episodes: verdicts, Reward and t_f differences, and the
//! candidate ranking. Used by `swarmfield consistency` and `tests/gpu_consistency.rs`.

use crate::model::Weights;
use crate::scenario::fields::{generate, Field};
use crate::scenario::Scenario;
use crate::sim::Outcome;
use crate::tune::evaluate::{Candidate, EpisodeResult};
use crate::tune::score::{ranking, CandidateStats};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// `count` candidates with wp ~ U[0.5, 5], wv ~ U[0.5, 10], wc = 0.5 (docs/model.md 5 step 1), from
/// ChaCha8 seeded with `seed` on stream 0 (the fields use streams 2^32 + k). One stream for all
/// candidates, unlike [`crate::tune::sampler`]'s stream per candidate: this is the sequence the
/// consistency figures in docs/gpu.md were measured on.
pub fn random_candidates(seed: u64, count: usize) -> Vec<Candidate> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(0);
    (0..count)
        .map(|i| {
            let wp = rng.random_range(0.5..5.0);
            let wv = rng.random_range(0.5..10.0);
            Candidate::new(i as u64, Weights { wp, wv, wc: 0.5 })
        })
        .collect()
}

/// Most episodes (candidates x fields) one consistency run flies: both backends' results and the
/// GPU's episode state are held at once, about 0.5 KiB an episode, so this keeps it near 2 GiB.
pub const MAX_EPISODES: u64 = 1 << 22;

/// Checks that `candidates x fields` episodes of `sc` fit [`MAX_EPISODES`] and the fields fit
/// [`crate::tune::sweep::max_fields`], before anything is allocated.
pub fn check_size(sc: &Scenario, candidates: usize, fields: usize) -> crate::Result<()> {
    let spec = sc.field_spec();
    let most_fields = crate::tune::sweep::max_fields(&spec);
    let episodes = (candidates as u64).saturating_mul(fields as u64);
    if fields as u64 > most_fields || episodes > MAX_EPISODES {
        return Err(crate::Error::Usage(format!(
            "--candidates {candidates} x --fields {fields} is too large: at most {MAX_EPISODES} episodes (candidates x fields) and {most_fields} fields of {} obstacles",
            spec.count
        )));
    }
    Ok(())
}

/// Fields 0..count of the scenario's random-field spec (docs/model.md 5 default if it has none).
pub fn random_fields(sc: &Scenario, seed: u64, count: usize) -> crate::Result<Vec<Field>> {
    let spec = sc.field_spec();
    let (s, t) = (sc.starts(), sc.targets());
    (0..count as u64)
        .map(|k| generate(&spec, seed, k, &s, &t).map_err(Into::into))
        .collect()
}

/// The verdict classes of the consistency report: success, collision, timeout (a trap is a
/// timeout detected early: the formation stopped short of the goal). A numeric fault is its
/// own class (it is a bug wherever it happens).
pub fn verdict(o: Outcome) -> &'static str {
    match o {
        Outcome::Arrived => "success",
        Outcome::Collided => "collision",
        Outcome::Timeout | Outcome::Trapped => "timeout",
        Outcome::NumericFault => "numeric_fault",
    }
}

/// One episode whose verdict differs between the backends.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flip {
    pub candidate: u64,
    pub field: u64,
    pub wp: f64,
    pub wv: f64,
    pub cpu: &'static str,
    pub gpu: &'static str,
    /// End time on each backend (s).
    pub cpu_t: f32,
    pub gpu_t: f32,
}

/// The agreement report (JSON keys are stable; see docs/gpu.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub episodes: u64,
    pub candidates: u64,
    pub fields: u64,
    /// Fraction of episodes with the same verdict ([`verdict`]: success / collision /
    /// timeout), 0..1.
    pub verdict_agreement: f64,
    pub verdict_flips: u64,
    /// Fraction with the same exact outcome (also separating trapped from timeout), 0..1.
    pub outcome_agreement: f64,
    /// Episodes arrived on both backends (where Reward and t_f are compared).
    pub arrived_both: u64,
    pub reward_rel_diff_max: f64,
    pub reward_rel_diff_median: f64,
    pub t_f_rel_diff_max: f64,
    pub t_f_rel_diff_median: f64,
    /// Episodes agreeing bit-for-bit in every field of the record.
    pub identical_records: u64,
    pub top1_cpu: u64,
    pub top1_gpu: u64,
    pub top1_agree: bool,
    /// Candidates in both top-10 lists (0..=10; fewer candidates: out of their number).
    pub top10_overlap: u64,
    pub adapter: String,
    pub cpu_backend: String,
    pub flipped: Vec<Flip>,
}

fn rel(a: f64, b: f64) -> f64 {
    let d = (a - b).abs();
    if d == 0.0 {
        0.0
    } else {
        d / a.abs().max(b.abs())
    }
}

fn max_median(mut v: Vec<f64>) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let med = if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
    };
    (v[v.len() - 1], med)
}

/// Compares candidate-major results of the same job from two backends; each side is ranked as a
/// sweep ranks ([`crate::tune::score::ranking`]).
#[allow(clippy::too_many_arguments)]
pub fn compare(
    candidates: &[Candidate],
    fields: &[Field],
    cpu: &[EpisodeResult],
    gpu: &[EpisodeResult],
    c1: f64,
    c2: f64,
    adapter: &str,
    cpu_backend: &str,
) -> Report {
    let nf = fields.len();
    assert_eq!(
        cpu.len(),
        gpu.len(),
        "both backends evaluate the same episodes"
    );
    let mut flipped = Vec::new();
    let (mut dr, mut dt) = (Vec::new(), Vec::new());
    let mut identical = 0u64;
    let mut same_outcome = 0u64;
    for (e, (a, b)) in cpu.iter().zip(gpu).enumerate() {
        if a == b {
            identical += 1;
        }
        if a.outcome == b.outcome {
            same_outcome += 1;
        }
        let c = &candidates[e / nf];
        if verdict(a.outcome()) != verdict(b.outcome()) {
            flipped.push(Flip {
                candidate: c.id,
                field: fields[e % nf].index,
                wp: c.weights.wp,
                wv: c.weights.wv,
                cpu: a.outcome().name(),
                gpu: b.outcome().name(),
                cpu_t: a.t_end,
                gpu_t: b.t_end,
            });
        } else if a.outcome() == Outcome::Arrived {
            dr.push(rel(a.reward(c1, c2), b.reward(c1, c2)));
            dt.push(rel(a.t_end as f64, b.t_end as f64));
        }
    }
    let arrived_both = dr.len() as u64;
    let (rmax, rmed) = max_median(dr);
    let (tmax, tmed) = max_median(dt);
    // docs/model.md 5's ranking of each backend's results (candidate-major, ids in order).
    let rank = |results: &[EpisodeResult]| {
        let stats: Vec<CandidateStats> = candidates
            .iter()
            .enumerate()
            .map(|(c, cand)| {
                CandidateStats::from_results(cand, &results[c * nf..(c + 1) * nf], 0, c1, c2)
            })
            .collect();
        ranking(&stats)
    };
    let (rc, rg) = (rank(cpu), rank(gpu));
    let k = rc.len().min(10);
    let overlap = rc[..k].iter().filter(|c| rg[..k].contains(c)).count() as u64;
    let episodes = cpu.len() as u64;
    Report {
        episodes,
        candidates: candidates.len() as u64,
        fields: nf as u64,
        verdict_agreement: if episodes == 0 {
            1.0
        } else {
            (episodes - flipped.len() as u64) as f64 / episodes as f64
        },
        verdict_flips: flipped.len() as u64,
        outcome_agreement: if episodes == 0 {
            1.0
        } else {
            same_outcome as f64 / episodes as f64
        },
        arrived_both,
        reward_rel_diff_max: rmax,
        reward_rel_diff_median: rmed,
        t_f_rel_diff_max: tmax,
        t_f_rel_diff_median: tmed,
        identical_records: identical,
        top1_cpu: candidates[rc[0]].id,
        top1_gpu: candidates[rg[0]].id,
        top1_agree: rc[0] == rg[0],
        top10_overlap: overlap,
        adapter: adapter.to_string(),
        cpu_backend: cpu_backend.to_string(),
        flipped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(outcome: Outcome, t: f32, err: f32) -> EpisodeResult {
        EpisodeResult {
            outcome: outcome.code(),
            steps: (t * 100.0) as u32,
            t_end: t,
            formation_error_integral: err,
            ..Default::default()
        }
    }

    #[test]
    fn oversized_runs_are_refused_before_allocating() {
        let sc = crate::scenario::Scenario::default_paper();
        assert!(check_size(&sc, 256, 16).is_ok());
        for (c, f) in [
            (u32::MAX as usize, 1),
            (1, 1_000_000_000),
            (1 << 12, 1 << 11),
        ] {
            assert!(matches!(check_size(&sc, c, f), Err(crate::Error::Usage(_))));
        }
    }

    #[test]
    fn top1_follows_the_sweep_ranking_on_each_backend() {
        use Outcome::*;
        let cands = random_candidates(3, 3);
        let fields: Vec<Field> = (0..2)
            .map(|index| Field::still(index, vec![], 0.5))
            .collect();
        // CPU: c2 arrives faster than c1 on both fields, c0 once; the GPU loses c2's second
        // arrival, so its best is c1.
        let cpu = vec![
            rec(Arrived, 20.0, 1.0),
            rec(Collided, 3.0, 0.1),
            rec(Arrived, 25.0, 1.0),
            rec(Arrived, 25.0, 1.0),
            rec(Arrived, 20.0, 1.0),
            rec(Arrived, 20.0, 1.0),
        ];
        let mut gpu = cpu.clone();
        gpu[5] = rec(Timeout, 60.0, 0.0);
        let rep = compare(&cands, &fields, &cpu, &gpu, 0.5, 0.1, "test", "cpu");
        assert_eq!((rep.top1_cpu, rep.top1_gpu, rep.top1_agree), (2, 1, false));
        assert_eq!(rep.top10_overlap, 3);
    }

    #[test]
    fn compare_counts_flips_and_ignores_them_in_diffs() {
        use Outcome::*;
        let cands = random_candidates(3, 2);
        let fields = vec![Field::still(0, vec![], 0.5), Field::still(1, vec![], 0.5)];
        let cpu = vec![
            rec(Arrived, 20.0, 1.0),
            rec(Arrived, 21.0, 1.0),
            rec(Arrived, 22.0, 1.0),
            rec(Collided, 2.0, 0.0),
        ];
        let mut gpu = cpu.clone();
        gpu[1] = rec(Collided, 5.0, 0.0);
        // Trapped and timeout are the same verdict, a different outcome.
        let mut cpu = cpu;
        cpu[3] = rec(Trapped, 5.0, 0.0);
        gpu[3] = rec(Timeout, 60.0, 0.0);
        gpu[2].formation_error_integral = 1.0 + 1e-3;
        let rep = compare(&cands, &fields, &cpu, &gpu, 0.5, 0.1, "test", "cpu");
        assert_eq!(rep.verdict_flips, 1);
        assert_eq!(rep.verdict_agreement, 0.75);
        assert_eq!(rep.arrived_both, 2);
        assert_eq!(rep.flipped[0].candidate, 0);
        assert_eq!(rep.flipped[0].field, 1);
        assert!(rep.reward_rel_diff_max > 0.0 && rep.reward_rel_diff_max < 1e-4);
        assert_eq!(rep.identical_records, 1);
        assert_eq!(rep.outcome_agreement, 0.5);
    }

    #[test]
    fn candidates_are_in_range_and_seeded() {
        let a = random_candidates(7, 100);
        assert_eq!(a, random_candidates(7, 100));
        assert_ne!(a, random_candidates(8, 100));
        for c in &a {
            assert!(
                (0.5..5.0).contains(&c.weights.wp)
                    && (0.5..10.0).contains(&c.weights.wv)
                    && c.weights.wc == 0.5
            );
        }
    }
}
