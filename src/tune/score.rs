//! Per-candidate statistics over the fields and the ranking of docs/model.md section 5.
//!
//! Ranking (lexicographic): more arrivals first (success rate, the same K fields for everyone),
//! then the higher mean Reward over the successful episodes, then the lower candidate id. A
//! candidate without any success has no success mean; it ranks as `-inf` there. Rewards are
//! compared with `f64::total_cmp`, so the order is total and identical on every machine.
//! The paper-strict score (mean Reward over all fields, `-inf` as soon as one fails) is reported
//! next to it.

use crate::model::Weights;
use crate::scenario::Settings;
use crate::sim::Outcome;
use crate::tune::evaluate::{Candidate, EpisodeResult};
use std::cmp::Ordering;

/// Two-sided 95 % standard-normal quantile, z = Phi^-1(0.975).
pub const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval of `k` successes in `n` trials at quantile `z` (1.96 for 95 %):
/// centre `(p + z^2/2n) / (1 + z^2/n)`, half width `z / (1 + z^2/n) sqrt(p(1-p)/n + z^2/4n^2)`
/// with `p = k/n`. Returns `(lo, hi)` within [0, 1]; `(0, 1)` for `n = 0` (nothing is known).
pub fn wilson(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k.min(n) as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At k = 0 (k = n) the lower (upper) bound is exactly 0 (1); rounding must not move it.
    let lo = if k == 0.0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// What a sweep reports per candidate. The `mean_*` / `worst_*` quality figures are over the
/// successful (arrived) episodes and NaN when there is none.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateStats {
    pub id: u64,
    pub weights: Weights,
    /// The `--param` settings it varied (empty for the paper's search).
    pub settings: Settings,
    /// Episodes flown (= fields).
    pub episodes: u32,
    pub arrived: u32,
    pub collided: u32,
    pub timeout: u32,
    /// Stopped early because nobody moved over the trap window (a timeout that was cut short).
    pub trapped: u32,
    pub numeric_fault: u32,
    /// Paper-strict: mean Reward over all episodes, `-inf` if any failed.
    pub mean_reward: f64,
    /// Mean Reward over the successful episodes (NaN without success).
    pub mean_reward_success: f64,
    /// Mean and worst mission time t_f (s).
    pub mean_tf: f64,
    pub worst_tf: f64,
    /// Mean of the time-averaged formation error `(1/t_f) int sum_{i<j} |d_ij - delta_ij| dt` (m).
    pub mean_formation_error: f64,
    /// Mean of the max spacing change `max_pairs (max_t d_ij - min_t d_ij)` (m).
    pub mean_max_spacing_change: f64,
    /// Mean control effort `sum_k sum_i |u_i|^2 dt` (m^2/s^3).
    pub mean_control_effort: f64,
    /// UAV-steps flown over all episodes (throughput bookkeeping).
    pub uav_steps: u64,
}

impl CandidateStats {
    /// Reduces one candidate's episodes (fields in order, so the sums are deterministic).
    pub fn from_results(
        c: &Candidate,
        results: &[EpisodeResult],
        n_uavs: usize,
        c1: f64,
        c2: f64,
    ) -> Self {
        let mut s = CandidateStats {
            id: c.id,
            weights: c.weights,
            settings: c.settings,
            episodes: results.len() as u32,
            arrived: 0,
            collided: 0,
            timeout: 0,
            trapped: 0,
            numeric_fault: 0,
            mean_reward: f64::NAN,
            mean_reward_success: f64::NAN,
            mean_tf: f64::NAN,
            worst_tf: f64::NAN,
            mean_formation_error: f64::NAN,
            mean_max_spacing_change: f64::NAN,
            mean_control_effort: f64::NAN,
            uav_steps: 0,
        };
        let (mut r_sum, mut tf_sum, mut tf_max, mut fe_sum, mut chg_sum, mut eff_sum) =
            (0.0, 0.0, f64::NEG_INFINITY, 0.0, 0.0, 0.0);
        for r in results {
            s.uav_steps += r.steps as u64 * n_uavs as u64;
            match r.outcome() {
                Outcome::Arrived => s.arrived += 1,
                Outcome::Collided => s.collided += 1,
                Outcome::Timeout => s.timeout += 1,
                Outcome::Trapped => s.trapped += 1,
                Outcome::NumericFault => s.numeric_fault += 1,
            }
            if r.outcome() == Outcome::Arrived {
                let tf = r.t_end as f64;
                // -inf only for an arrival at t = 0 (a start inside the tolerance), kept visible.
                r_sum += r.reward(c1, c2);
                tf_sum += tf;
                tf_max = tf_max.max(tf);
                fe_sum += if tf > 0.0 {
                    r.formation_error_integral as f64 / tf
                } else {
                    0.0
                };
                chg_sum += r.max_spacing_change as f64;
                eff_sum += r.control_effort as f64;
            }
        }
        let ok = s.arrived as f64;
        if s.arrived > 0 {
            s.mean_reward_success = r_sum / ok;
            s.mean_tf = tf_sum / ok;
            s.worst_tf = tf_max;
            s.mean_formation_error = fe_sum / ok;
            s.mean_max_spacing_change = chg_sum / ok;
            s.mean_control_effort = eff_sum / ok;
        }
        s.mean_reward = if s.episodes > 0 && s.arrived == s.episodes {
            s.mean_reward_success
        } else {
            f64::NEG_INFINITY
        };
        s
    }

    pub fn success_rate(&self) -> f64 {
        self.rate(self.arrived)
    }
    pub fn collision_rate(&self) -> f64 {
        self.rate(self.collided)
    }
    /// Timeouts and trapped runs (both mean "did not arrive in time").
    pub fn timeout_rate(&self) -> f64 {
        self.rate(self.timeout + self.trapped)
    }
    fn rate(&self, k: u32) -> f64 {
        if self.episodes == 0 {
            0.0
        } else {
            k as f64 / self.episodes as f64
        }
    }

    /// The success-mean as the ranking sees it (`-inf` without success).
    pub fn rank_score(&self) -> f64 {
        if self.arrived == 0 || self.mean_reward_success.is_nan() {
            f64::NEG_INFINITY
        } else {
            self.mean_reward_success
        }
    }
}

/// docs/model.md section 5 order: `Less` means `a` ranks before (better than) `b`. Candidates of one
/// sweep have the same number of episodes, so comparing arrivals is comparing success rates.
pub fn rank_cmp(a: &CandidateStats, b: &CandidateStats) -> Ordering {
    b.success_rate()
        .total_cmp(&a.success_rate())
        .then_with(|| b.rank_score().total_cmp(&a.rank_score()))
        .then_with(|| a.id.cmp(&b.id))
}

/// Indices of `stats` in rank order.
pub fn ranking(stats: &[CandidateStats]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..stats.len()).collect();
    idx.sort_by(|&a, &b| rank_cmp(&stats[a], &stats[b]));
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(outcome: Outcome, t: f32, err: f32) -> EpisodeResult {
        EpisodeResult {
            outcome: outcome.code(),
            steps: (t * 100.0) as u32,
            t_end: t,
            formation_error_integral: err,
            control_effort: 2.0 * t,
            ..Default::default()
        }
    }

    fn stats(id: u64, eps: &[EpisodeResult]) -> CandidateStats {
        CandidateStats::from_results(&Candidate::new(id, Weights::OPTIMAL), eps, 4, 0.5, 0.1)
    }

    #[test]
    fn statistics_by_hand() {
        let s = stats(
            0,
            &[
                ep(Outcome::Arrived, 20.0, 10.0),
                ep(Outcome::Arrived, 25.0, 5.0),
            ],
        );
        // Reward = -(c1/t) int - c2 t: -0.25 - 2 = -2.25 and -0.1 - 2.5 = -2.6.
        assert!((s.mean_reward_success - (-2.425)).abs() < 1e-12);
        assert_eq!(s.mean_reward, s.mean_reward_success);
        assert_eq!((s.mean_tf, s.worst_tf), (22.5, 25.0));
        assert!((s.mean_formation_error - 0.35).abs() < 1e-12);
        assert_eq!(s.mean_control_effort, 45.0);
        assert_eq!(s.uav_steps, 4 * (2000 + 2500));
        assert_eq!(s.success_rate(), 1.0);
    }

    #[test]
    fn one_failure_makes_the_strict_mean_minus_infinity() {
        let s = stats(
            0,
            &[
                ep(Outcome::Arrived, 20.0, 1.0),
                ep(Outcome::Collided, 3.0, 0.1),
                ep(Outcome::Arrived, 21.0, 1.0),
            ],
        );
        assert_eq!(s.mean_reward, f64::NEG_INFINITY);
        assert!(s.mean_reward_success.is_finite());
        assert_eq!((s.arrived, s.collided), (2, 1));
        let none = stats(1, &[ep(Outcome::Timeout, 60.0, 1.0)]);
        assert!(none.mean_reward_success.is_nan() && none.mean_tf.is_nan());
        assert!(none.mean_control_effort.is_nan());
        // Only the arrivals count: (40 + 42) / 2.
        assert_eq!(s.mean_control_effort, 41.0);
        assert_eq!(none.rank_score(), f64::NEG_INFINITY);
        assert_eq!(none.timeout_rate(), 1.0);
    }

    #[test]
    fn ranking_is_success_then_reward_then_id() {
        let good = [
            ep(Outcome::Arrived, 20.0, 1.0),
            ep(Outcome::Arrived, 20.0, 1.0),
        ];
        let fast = [
            ep(Outcome::Arrived, 10.0, 1.0),
            ep(Outcome::Arrived, 10.0, 1.0),
        ];
        // Higher success rate beats a better reward on fewer fields.
        let half = [
            ep(Outcome::Arrived, 5.0, 0.0),
            ep(Outcome::Collided, 1.0, 0.0),
        ];
        // Early collisions on every field must not win a tie at zero success.
        let crash = [
            ep(Outcome::Collided, 0.5, 0.0),
            ep(Outcome::Collided, 0.5, 0.0),
        ];
        let slow_fail = [
            ep(Outcome::Timeout, 60.0, 0.0),
            ep(Outcome::Timeout, 60.0, 0.0),
        ];
        let all = vec![
            stats(0, &half),
            stats(1, &good),
            stats(2, &fast),
            stats(3, &crash),
            stats(4, &good),
            stats(5, &slow_fail),
        ];
        let order: Vec<u64> = ranking(&all).into_iter().map(|i| all[i].id).collect();
        assert_eq!(order, vec![2, 1, 4, 0, 3, 5]);
    }
}
