//! Multi-objective view of a sweep (`--objectives`): per-candidate statistics each to be
//! minimised or maximised, the non-dominated (Pareto) set of the evaluated candidates, and
//! `--pick`, the objective that chooses the winner among that set.
//!
//! The objectives are the per-candidate statistics the sweep computes (the columns of
//! `candidates.csv`). A statistic that is undefined for a candidate (a mean over its successful episodes when it
//! never arrived) counts as the worst possible value of that objective.

use crate::tune::score::{rank_cmp, CandidateStats};
use std::cmp::Ordering;

/// A per-candidate statistic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stat {
    /// Success rate (-), column `success_rate`.
    Success,
    /// Collision rate (-).
    Collision,
    /// Timeout (and trapped) rate (-).
    Timeout,
    /// Mean Reward over the successful episodes (-), `mean_reward_success`.
    Reward,
    /// Mean mission time t_f over the successful episodes (s), `mean_tf`.
    Tf,
    /// Worst mission time (s), `worst_tf`.
    WorstTf,
    /// Mean time-averaged formation error (m), `mean_formation_error`.
    FormationError,
    /// Mean max spacing change (m), `mean_max_spacing_change`.
    SpacingChange,
    /// Mean control effort over the successful episodes (m^2/s^3), `mean_control_effort`.
    Effort,
}

/// The names `--objectives` accepts, with their statistic and natural direction.
const STATS: &[(&str, Stat, Sense)] = &[
    ("success", Stat::Success, Sense::Max),
    ("collision", Stat::Collision, Sense::Min),
    ("timeout", Stat::Timeout, Sense::Min),
    ("reward", Stat::Reward, Sense::Max),
    ("tf", Stat::Tf, Sense::Min),
    ("worst_tf", Stat::WorstTf, Sense::Min),
    ("formation_error", Stat::FormationError, Sense::Min),
    ("spacing_change", Stat::SpacingChange, Sense::Min),
    ("effort", Stat::Effort, Sense::Min),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    Min,
    Max,
}

/// One objective: a statistic and whether smaller or larger is better.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Objective {
    pub stat: Stat,
    pub sense: Sense,
}

impl Stat {
    pub fn name(self) -> &'static str {
        STATS.iter().find(|e| e.1 == self).expect("listed").0
    }

    /// The quantity's short name and unit, for axes ("" for a rate or a Reward); the mean over
    /// the candidate's episodes, as [`Stat::of`].
    pub fn quantity(self) -> (&'static str, &'static str) {
        match self {
            Stat::Success => ("success rate", ""),
            Stat::Collision => ("collision rate", ""),
            Stat::Timeout => ("timeout rate", ""),
            Stat::Reward => ("Reward (successes)", ""),
            Stat::Tf => ("mission time t_f", "s"),
            Stat::WorstTf => ("worst t_f", "s"),
            Stat::FormationError => ("formation error", "m"),
            Stat::SpacingChange => ("max spacing change", "m"),
            Stat::Effort => ("control effort", "m²/s³"),
        }
    }

    /// A short symbol for the quantity, for narrow axes.
    pub fn symbol(self) -> &'static str {
        match self {
            Stat::Success => "success",
            Stat::Collision => "collisions",
            Stat::Timeout => "timeouts",
            Stat::Reward => "Reward",
            Stat::Tf => "t_f",
            Stat::WorstTf => "max t_f",
            Stat::FormationError => "e_f",
            Stat::SpacingChange => "Δd",
            Stat::Effort => "effort",
        }
    }

    /// The value for `s` (NaN when undefined).
    pub fn of(self, s: &CandidateStats) -> f64 {
        match self {
            Stat::Success => s.success_rate(),
            Stat::Collision => s.collision_rate(),
            Stat::Timeout => s.timeout_rate(),
            Stat::Reward => s.mean_reward_success,
            Stat::Tf => s.mean_tf,
            Stat::WorstTf => s.worst_tf,
            Stat::FormationError => s.mean_formation_error,
            Stat::SpacingChange => s.mean_max_spacing_change,
            Stat::Effort => s.mean_control_effort,
        }
    }
}

impl Objective {
    /// `NAME` or `NAME:min` / `NAME:max`.
    pub fn parse(s: &str) -> Result<Objective, String> {
        let (name, sense) = match s.trim().split_once(':') {
            Some((n, "min")) => (n, Some(Sense::Min)),
            Some((n, "max")) => (n, Some(Sense::Max)),
            Some((_, other)) => {
                return Err(format!(
                    "objective `{s}`: `{other}` is not a direction; give min or max"
                ))
            }
            None => (s.trim(), None),
        };
        let &(_, stat, natural) = STATS
            .iter()
            .find(|e| e.0 == name)
            .ok_or_else(|| format!("objective `{name}` is not known; allowed: {}", names()))?;
        Ok(Objective {
            stat,
            sense: sense.unwrap_or(natural),
        })
    }

    /// The value oriented so that larger is better; undefined is `-inf`.
    pub fn score(&self, s: &CandidateStats) -> f64 {
        let x = self.stat.of(s);
        if x.is_nan() {
            return f64::NEG_INFINITY;
        }
        match self.sense {
            Sense::Max => x,
            Sense::Min => -x,
        }
    }

    pub fn label(&self) -> String {
        format!(
            "{}:{}",
            self.stat.name(),
            match self.sense {
                Sense::Min => "min",
                Sense::Max => "max",
            }
        )
    }
}

fn names() -> String {
    STATS.iter().map(|e| e.0).collect::<Vec<_>>().join(", ")
}

/// Parses `--objectives a:max,b:min,...` (at least one, no repeats).
pub fn parse_objectives(s: &str) -> Result<Vec<Objective>, String> {
    let objs: Vec<Objective> = s
        .split(',')
        .filter(|p| !p.trim().is_empty())
        .map(Objective::parse)
        .collect::<Result<_, _>>()
        .map_err(|e| format!("--objectives: {e}"))?;
    if objs.is_empty() {
        return Err(format!(
            "--objectives: give at least one of {}, e.g. success:max,tf:min",
            names()
        ));
    }
    for (i, o) in objs.iter().enumerate() {
        if objs[..i].iter().any(|p| p.stat == o.stat) {
            return Err(format!("--objectives: {} is given twice", o.stat.name()));
        }
    }
    Ok(objs)
}

/// Whether `a` dominates `b`: at least as good in every objective and better in one.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (x, y) in a.iter().zip(b) {
        if x < y {
            return false;
        }
        better |= x > y;
    }
    better
}

/// Indices (into `stats`, ascending) of the candidates no other candidate dominates. Points
/// are visited best-first in lexicographic order, so a point can only be dominated by one
/// visited before it, and (dominance being transitive) by one of the front found so far: time
/// O(n front), not O(n^2).
pub fn pareto_front(stats: &[CandidateStats], objs: &[Objective]) -> Vec<usize> {
    let v: Vec<Vec<f64>> = stats
        .iter()
        .map(|s| objs.iter().map(|o| o.score(s)).collect())
        .collect();
    let mut order: Vec<usize> = (0..stats.len()).collect();
    order.sort_by(|&a, &b| {
        v[b].iter()
            .zip(&v[a])
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| *o != Ordering::Equal)
            .unwrap_or(Ordering::Equal)
    });
    let mut front: Vec<usize> = Vec::new();
    for i in order {
        if !front.iter().any(|&f| dominates(&v[f], &v[i])) {
            front.push(i);
        }
    }
    front.sort_unstable();
    front
}

/// The winner `--pick OBJ` chooses among `front` (indices into `stats`): the best by `pick`,
/// ties by the paper's ranking.
pub fn pick(stats: &[CandidateStats], front: &[usize], pick: &Objective) -> Option<usize> {
    front.iter().copied().min_by(|&a, &b| {
        pick.score(&stats[b])
            .total_cmp(&pick.score(&stats[a]))
            .then_with(|| rank_cmp(&stats[a], &stats[b]))
    })
}

/// What a run keeps of `stats` under `--objectives`/`--pick`: the Pareto set (with
/// objectives), and the candidate `best.toml` holds with whether `--pick` chose it (else it is
/// `winner`, the run's own).
pub fn choose(
    stats: &[CandidateStats],
    objectives: Option<&[Objective]>,
    by: Option<&Objective>,
    winner: Option<usize>,
) -> (Option<Vec<usize>>, Option<(usize, bool)>) {
    let front = objectives.map(|objs| pareto_front(stats, objs));
    let picked = match (&front, by) {
        (Some(f), Some(p)) => pick(stats, f, p),
        _ => None,
    };
    let best = picked.map(|b| (b, true)).or(winner.map(|b| (b, false)));
    (front, best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_directions_and_bad_input() {
        let o = parse_objectives("success,tf:min,spacing_change:max,effort").unwrap();
        assert_eq!(o[0].sense, Sense::Max);
        assert_eq!(o[1].sense, Sense::Min);
        assert_eq!(o[2].sense, Sense::Max);
        assert_eq!((o[3].stat, o[3].sense), (Stat::Effort, Sense::Min));
        assert_eq!(o[3].label(), "effort:min");
        for bad in [
            "",
            "nope",
            "tf:up",
            "tf,tf",
            "effort:up",
            "effort,effort:max",
        ] {
            let e = parse_objectives(bad).unwrap_err();
            assert!(e.starts_with("--objectives") && !e.contains('\n'), "{e}");
        }
    }

    /// `n` candidates with coarse random values (so ties, duplicates and undefined means
    /// occur; effort only with `effort`) and their scores under `objs`.
    fn random_candidates(
        rng: &mut rand_chacha::ChaCha8Rng,
        n: u64,
        effort: bool,
        objs: &[Objective],
    ) -> (Vec<CandidateStats>, Vec<Vec<f64>>) {
        use rand::Rng;
        let all: Vec<CandidateStats> = (0..n)
            .map(|i| {
                let arrived = rng.random_range(0..5);
                let tf = rng.random_range(0..6) as f64;
                let chg = if effort {
                    0.0
                } else {
                    rng.random_range(0..6) as f64
                };
                let eff = if effort {
                    rng.random_range(0..6) as f64 * 10.0
                } else {
                    0.0
                };
                stats_with_effort(i, arrived, tf, chg, eff)
            })
            .collect();
        let v = all
            .iter()
            .map(|s| objs.iter().map(|o| o.score(s)).collect())
            .collect();
        (all, v)
    }

    fn stats(id: u64, arrived: u32, tf: f64, chg: f64) -> CandidateStats {
        stats_with_effort(id, arrived, tf, chg, 0.0)
    }

    fn stats_with_effort(id: u64, arrived: u32, tf: f64, chg: f64, eff: f64) -> CandidateStats {
        CandidateStats {
            id,
            weights: crate::model::Weights::OPTIMAL,
            settings: Default::default(),
            episodes: 4,
            arrived,
            collided: 4 - arrived,
            timeout: 0,
            trapped: 0,
            numeric_fault: 0,
            mean_reward: f64::NEG_INFINITY,
            mean_reward_success: if arrived > 0 { -tf } else { f64::NAN },
            mean_tf: if arrived > 0 { tf } else { f64::NAN },
            worst_tf: tf,
            mean_formation_error: 0.0,
            mean_max_spacing_change: if arrived > 0 { chg } else { f64::NAN },
            mean_control_effort: if arrived > 0 { eff } else { f64::NAN },
            uav_steps: 0,
        }
    }

    #[test]
    fn the_front_equals_a_brute_force_check_on_random_candidates() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let objs = parse_objectives("success:max,tf:min,spacing_change:min").unwrap();
        for _ in 0..30 {
            let n = rng.random_range(1..80);
            let (all, v) = random_candidates(&mut rng, n, false, &objs);
            let brute: Vec<usize> = (0..n as usize)
                .filter(|&i| !(0..n as usize).any(|j| dominates(&v[j], &v[i])))
                .collect();
            assert_eq!(pareto_front(&all, &objs), brute);
        }
        // A candidate that never arrived is worst in the undefined objectives.
        let two = [stats(0, 0, 0.0, 0.0), stats(1, 0, 9.0, 9.0)];
        assert_eq!(pareto_front(&two, &objs), vec![0, 1]);
        let p = Objective::parse("tf:min").unwrap();
        let three = [
            stats(0, 4, 5.0, 1.0),
            stats(1, 4, 3.0, 2.0),
            stats(2, 4, 3.0, 1.0),
        ];
        assert_eq!(pareto_front(&three, &objs), vec![2]);
        assert_eq!(pick(&three, &[0, 1], &p), Some(1));
    }

    #[test]
    fn effort_fronts_hold_no_dominated_candidate_and_pick_the_least_effort() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let objs = parse_objectives("success,tf,effort").unwrap();
        let pick_effort = Objective::parse("effort").unwrap();
        for _ in 0..30 {
            let n = rng.random_range(1..60);
            let (all, v) = random_candidates(&mut rng, n, true, &objs);
            let front = pareto_front(&all, &objs);
            for &i in &front {
                assert!(!(0..n as usize).any(|j| dominates(&v[j], &v[i])));
            }
            for i in 0..n as usize {
                if !front.contains(&i) {
                    assert!(front.iter().any(|&f| dominates(&v[f], &v[i])));
                }
            }
            // --pick effort: no front member has less effort (undefined counts as worst).
            let w = pick(&all, &front, &pick_effort).unwrap();
            let e = |i: usize| pick_effort.score(&all[i]);
            assert!(front.iter().all(|&f| e(f) <= e(w)));
        }
        // Less effort alone puts a slower candidate on the front; no success makes it worst.
        let two = [
            stats_with_effort(0, 4, 3.0, 0.0, 50.0),
            stats_with_effort(1, 4, 5.0, 0.0, 20.0),
            stats_with_effort(2, 0, 1.0, 0.0, 1.0),
        ];
        let o = parse_objectives("tf,effort").unwrap();
        assert_eq!(pareto_front(&two, &o), vec![0, 1]);
        assert_eq!(pick(&two, &[0, 1], &pick_effort), Some(1));
    }
}
