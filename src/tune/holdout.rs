//! Held-out re-scoring (`sweep --holdout N`): after a search, its best candidates are flown again
//! on `N` fields that no strategy saw and ranked there by the same rule.
//!
//! Field `k` of a sweep is drawn from its own counter-based stream (ChaCha8 seeded with the
//! master seed, stream `2^32 | k`, [`crate::scenario::fields::generate`]), so field `k` depends
//! on `(seed, k)` only. The hold-out flies fields `F..F+N` where `F` is the number of training
//! fields: their streams are not those of fields `0..F`, and the bound `F + N <= 2^32`
//! ([`check_holdout`]) keeps `2^32 | k` from wrapping onto a training stream. With the
//! scenario's own obstacles as the one training field (`--fields scenario`, `F = 1`), the
//! hold-out fields are random fields of the run's generator.
//!
//! Candidates are re-flown through the executor ([`fly_all`]) on the run's evaluator, whose
//! records do not depend on the backend or the thread count, and every number here is a
//! function of (settings, the training statistics), so a resumed run computes the same hold-out.

use crate::error::{Error, Result};
use crate::scenario::fields::{generate, Field};
use crate::scenario::Scenario;
use crate::tune::evaluate::{Candidate, Evaluator};
use crate::tune::exec::{fly_all, Control, Exec};
use crate::tune::score::{rank_cmp, ranking, wilson, CandidateStats, Z95};
use crate::tune::search::Round;
use crate::tune::settings::SweepSettings;
use crate::tune::sweep::max_fields;
use std::ops::Range;

/// Candidates re-scored when `--holdout-top` is not given.
pub const DEFAULT_TOP: usize = 5;

/// How many fields past the training ones, and how many of the best candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HoldoutSpec {
    pub fields: u64,
    pub top: usize,
}

/// One re-scored candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldoutRow {
    /// 1-based rank in the search's own order.
    pub training_rank: usize,
    pub training: CandidateStats,
    /// 1-based rank among the re-scored candidates on the hold-out fields.
    pub holdout_rank: usize,
    pub holdout: CandidateStats,
    /// Wilson 95 % interval of the hold-out success rate.
    pub success_ci95: (f64, f64),
    /// The candidate `best.toml` holds.
    pub chosen: bool,
}

/// What the hold-out found, rows in hold-out rank order.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldoutReport {
    /// Field indices of the hold-out (training: `0..fields.start`, or the scenario's own
    /// obstacles).
    pub fields: Range<u64>,
    pub rows: Vec<HoldoutRow>,
    pub episodes_run: u64,
    pub wall_s: f64,
}

/// Checks `--holdout` against the run: at least one field, no more than `--fields` may take,
/// and every index below `2^32` (see the module doc).
pub fn check_holdout(set: &SweepSettings, spec: &HoldoutSpec) -> Result<()> {
    let n = spec.fields;
    if n == 0 {
        return Err(Error::Usage(
            "--holdout must be at least 1 (leave it out for no hold-out)".into(),
        ));
    }
    if spec.top == 0 {
        return Err(Error::Usage("--holdout-top must be at least 1".into()));
    }
    let most = max_fields(&set.field_spec);
    if n > most {
        return Err(Error::Usage(format!(
            "--holdout {n} is too large: at most {most} fields of {} obstacles fit the memory the fields may take (the --fields limit)",
            set.field_spec.count
        )));
    }
    let room = (1u64 << 32) - set.fields;
    if n > room {
        return Err(Error::Usage(format!(
            "--holdout {n} is too large: fields {}.. would pass field index 2^32 - 1; at most {room} with --fields {}",
            set.fields, set.fields
        )));
    }
    Ok(())
}

/// Field indices of the hold-out: the `n` after the training fields.
pub fn holdout_range(set: &SweepSettings, n: u64) -> Range<u64> {
    set.fields..set.fields + n
}

/// The hold-out fields, drawn from the run's generator and seed.
pub fn holdout_fields(sc: &Scenario, set: &SweepSettings, n: u64) -> Result<Vec<Field>> {
    let (starts, targets) = (sc.starts(), sc.targets());
    holdout_range(set, n)
        .map(|k| {
            generate(&set.field_spec, set.seed, k, &starts, &targets)
                .map_err(|e| crate::scenario::fields::field_error(e, sc))
        })
        .collect()
}

/// The search's own order of `stats` (indices): successive halving's is its last round's
/// ranking, then each earlier round's eliminated candidates in that round's order (its winner is
/// the first); the other strategies rank every candidate by the sweep's rule.
pub fn training_order(stats: &[CandidateStats], rounds: &[Round]) -> Vec<usize> {
    if rounds.is_empty() {
        return ranking(stats);
    }
    let index: std::collections::HashMap<u64, usize> =
        stats.iter().enumerate().map(|(i, s)| (s.id, i)).collect();
    let mut seen = std::collections::HashSet::new();
    let mut order = Vec::with_capacity(stats.len());
    for r in rounds.iter().rev() {
        for id in &r.ranked {
            if seen.insert(*id) {
                if let Some(&i) = index.get(id) {
                    order.push(i);
                }
            }
        }
    }
    // Candidates no round lists (none in a complete search) keep the sweep's rule.
    let rest: Vec<usize> = ranking(stats)
        .into_iter()
        .filter(|&i| seen.insert(stats[i].id))
        .collect();
    order.extend(rest);
    order
}

/// Re-flies the first `spec.top` of `order` (indices into `stats`, the search's order), and
/// `chosen` (the candidate `best.toml` holds) where it is not among them, on the hold-out
/// fields with `ev`, and ranks them there. `Interrupted` when `ctl.stop` was raised.
#[allow(clippy::too_many_arguments)]
pub fn holdout(
    sc: &Scenario,
    set: &SweepSettings,
    stats: &[CandidateStats],
    order: &[usize],
    chosen: Option<usize>,
    spec: &HoldoutSpec,
    ev: &mut dyn Evaluator,
    ctl: &Control,
) -> Result<HoldoutReport> {
    check_holdout(set, spec)?;
    let fields = holdout_fields(sc, set, spec.fields)?;
    let mut picked: Vec<(usize, usize)> = order
        .iter()
        .take(spec.top)
        .enumerate()
        .map(|(r, &i)| (r + 1, i))
        .collect();
    if let Some(c) = chosen {
        if !picked.iter().any(|&(_, i)| i == c) {
            let r = order.iter().position(|&i| i == c).unwrap_or(order.len());
            picked.push((r + 1, c));
        }
    }
    let cands: Vec<Candidate> = picked
        .iter()
        .map(|&(_, i)| {
            let s = &stats[i];
            Candidate {
                id: s.id,
                weights: s.weights,
                settings: s.settings,
            }
        })
        .collect();
    ctl.progress.add_length(cands.len() as u64 * spec.fields);
    let mut exec = Exec::new(ev, ctl);
    let results = fly_all(&mut exec, sc, &cands, &fields)?;
    ctl.progress.finish();
    let k = fields.len();
    let mut rows: Vec<HoldoutRow> = picked
        .iter()
        .zip(&cands)
        .enumerate()
        .map(|(q, (&(rank, i), c))| {
            let h = CandidateStats::from_results(
                c,
                &results[q * k..(q + 1) * k],
                sc.n(),
                set.c1,
                set.c2,
            );
            HoldoutRow {
                training_rank: rank,
                training: stats[i].clone(),
                holdout_rank: 0,
                success_ci95: wilson(h.arrived as u64, h.episodes as u64, Z95),
                holdout: h,
                chosen: chosen == Some(i),
            }
        })
        .collect();
    rows.sort_by(|a, b| rank_cmp(&a.holdout, &b.holdout));
    for (r, row) in rows.iter_mut().enumerate() {
        row.holdout_rank = r + 1;
    }
    Ok(HoldoutReport {
        fields: holdout_range(set, spec.fields),
        rows,
        episodes_run: exec.episodes,
        wall_s: exec.wall_s(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_holdout_fields_follow_the_training_ones_and_stay_below_2_pow_32() {
        let mut set = SweepSettings::paper(0, 4, 8);
        let ok = HoldoutSpec { fields: 3, top: 2 };
        check_holdout(&set, &ok).unwrap();
        assert_eq!(holdout_range(&set, 3), 8..11);
        set.fields = (1u64 << 32) - 2;
        assert!(check_holdout(&set, &ok).is_err());
        assert!(check_holdout(&set, &HoldoutSpec { fields: 2, top: 1 }).is_ok());
        assert!(check_holdout(&set, &HoldoutSpec { fields: 0, top: 1 }).is_err());
    }
}
