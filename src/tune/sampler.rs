//! Candidate weights for RSHO (docs/model.md section 5, step 1): wc fixed, (wp, wv) from a rectangle,
//! either i.i.d. uniform or a low-discrepancy Halton sequence, optionally rejecting weights that
//! violate `wv^2 lambda_2 >= 2 wp wc` (R1 >= 0, docs/model.md 3.7), plus fixed `--include` candidates.
//!
//! Determinism: uniform candidate `j` (0-based among the drawn ones) uses the ChaCha stream `j`
//! of the sweep seed, so it depends only on `(seed, j)`; fields use streams `2^32 + k`, the Halton
//! shift stream `2^33`, so they can never collide. A rejected uniform draw is redrawn from the same
//! stream. Halton candidate `j` is the `j`-th accepted point of the shifted sequence. The whole list
//! is cheap to build and every process (thread, shard, resumed run) builds the same one.

use crate::model::Weights;
use crate::tune::evaluate::Candidate;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// ChaCha stream of the Halton shift (above the candidate streams `< 2^32` and the field streams
/// `2^32 + k`, `k < 2^32`).
const HALTON_SHIFT_STREAM: u64 = 1 << 33;

/// Most draws tried for one candidate before the rejection rule is declared unsatisfiable.
pub const MAX_TRIES: u32 = 10_000;

/// How the free weights are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// I.i.d. uniform draws (the paper's random search).
    Uniform,
    /// Halton sequence (bases 2, 3) with a seeded random shift: covers the rectangle more evenly
    /// than i.i.d. draws for the same budget.
    Halton,
}

impl SamplerKind {
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Uniform => "uniform",
            SamplerKind::Halton => "halton",
        }
    }
}

/// The candidate set of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SamplerSpec {
    pub kind: SamplerKind,
    /// Range of wp, `[low, high)` (-).
    pub wp: [f64; 2],
    /// Range of wv, `[low, high)` (-).
    pub wv: [f64; 2],
    /// The fixed wc of drawn candidates (-).
    pub wc: f64,
    /// `Some(lambda_2)`: reject draws with `wv^2 lambda_2 < 2 wp wc`.
    pub reject_r1: Option<f64>,
    /// Fixed candidates evaluated first (ids 0..), never rejected.
    pub include: Vec<Weights>,
}

impl Default for SamplerSpec {
    /// docs/model.md section 5: wc = 0.5, wp in [0.5, 5), wv in [0.5, 10), uniform, no rejection.
    fn default() -> Self {
        Self {
            kind: SamplerKind::Uniform,
            wp: [0.5, 5.0],
            wv: [0.5, 10.0],
            wc: 0.5,
            reject_r1: None,
            include: Vec::new(),
        }
    }
}

/// Why a candidate set cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SamplerError {
    #[error(
        "{name} = [{lo}, {hi}] is empty or invalid: give two finite numbers low < high, both >= 0"
    )]
    BadRange {
        name: &'static str,
        lo: f64,
        hi: f64,
    },
    #[error("--wc {0} is not allowed: wc must be a finite number > 0")]
    BadWc(f64),
    #[error("--candidates must be at least 1")]
    NoCandidates,
    #[error("--candidates {total} is smaller than the number of --include candidates ({include})")]
    TooFewForIncludes { total: u64, include: usize },
    #[error("--candidates {0} is too large (at most 4294967295)")]
    TooMany(u64),
    #[error("--reject-r1: no weights in wp {wp:?} x wv {wv:?} with wc = {wc} satisfy wv^2 lambda_2 >= 2 wp wc (lambda_2 = {lambda2}) after {tries} draws; widen the ranges or drop --reject-r1")]
    Unsatisfiable {
        wp: [f64; 2],
        wv: [f64; 2],
        wc: f64,
        lambda2: f64,
        tries: u32,
    },
}

/// The candidates, and how many draws the R1 rule rejected.
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateSet {
    pub candidates: Vec<Candidate>,
    pub rejected: u64,
}

impl SamplerSpec {
    /// Checks ranges and wc.
    pub fn check(&self) -> Result<(), SamplerError> {
        for (name, r) in [("--wp-range", self.wp), ("--wv-range", self.wv)] {
            if !(r[0].is_finite() && r[1].is_finite() && r[0] >= 0.0 && r[0] < r[1]) {
                return Err(SamplerError::BadRange {
                    name,
                    lo: r[0],
                    hi: r[1],
                });
            }
        }
        if !(self.wc.is_finite() && self.wc > 0.0) {
            return Err(SamplerError::BadWc(self.wc));
        }
        Ok(())
    }

    fn accept(&self, w: &Weights) -> bool {
        self.reject_r1.is_none_or(|l2| w.r1_nonnegative(l2))
    }

    fn weights(&self, u: f64, v: f64) -> Weights {
        Weights {
            wp: self.wp[0] + (self.wp[1] - self.wp[0]) * u,
            wv: self.wv[0] + (self.wv[1] - self.wv[0]) * v,
            wc: self.wc,
        }
    }

    /// The `total` candidates of a sweep with master `seed`: the included ones first, then
    /// `total - include.len()` drawn ones. Ids are `0..total`.
    pub fn candidates(&self, seed: u64, total: u64) -> Result<CandidateSet, SamplerError> {
        self.check()?;
        if total == 0 {
            return Err(SamplerError::NoCandidates);
        }
        if total > u32::MAX as u64 {
            return Err(SamplerError::TooMany(total));
        }
        if (total as usize) < self.include.len() {
            return Err(SamplerError::TooFewForIncludes {
                total,
                include: self.include.len(),
            });
        }
        let mut out = Vec::with_capacity(total as usize);
        for (c, w) in self.include.iter().enumerate() {
            out.push(Candidate {
                id: c as u64,
                weights: *w,
            });
        }
        let drawn = total - self.include.len() as u64;
        let first = self.include.len() as u64;
        let mut rejected = 0u64;
        let unsat = || SamplerError::Unsatisfiable {
            wp: self.wp,
            wv: self.wv,
            wc: self.wc,
            lambda2: self.reject_r1.unwrap_or(0.0),
            tries: MAX_TRIES,
        };
        match self.kind {
            SamplerKind::Uniform => {
                for j in 0..drawn {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(j);
                    let mut tries = 0;
                    let w = loop {
                        let w = self.weights(rng.random::<f64>(), rng.random::<f64>());
                        if self.accept(&w) {
                            break w;
                        }
                        rejected += 1;
                        tries += 1;
                        if tries >= MAX_TRIES {
                            return Err(unsat());
                        }
                    };
                    out.push(Candidate {
                        id: first + j,
                        weights: w,
                    });
                }
            }
            SamplerKind::Halton => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(HALTON_SHIFT_STREAM);
                let shift = [rng.random::<f64>(), rng.random::<f64>()];
                let mut q: u64 = 0;
                let mut misses = 0u32;
                while (out.len() as u64) < total {
                    q += 1;
                    let u = (radical_inverse(q, 2) + shift[0]).fract();
                    let v = (radical_inverse(q, 3) + shift[1]).fract();
                    let w = self.weights(u, v);
                    if self.accept(&w) {
                        out.push(Candidate {
                            id: out.len() as u64,
                            weights: w,
                        });
                        misses = 0;
                    } else {
                        rejected += 1;
                        misses += 1;
                        if misses >= MAX_TRIES {
                            return Err(unsat());
                        }
                    }
                }
            }
        }
        Ok(CandidateSet {
            candidates: out,
            rejected,
        })
    }
}

/// Van der Corput radical inverse of `i` in `base` (in [0, 1)).
pub fn radical_inverse(mut i: u64, base: u64) -> f64 {
    let inv = 1.0 / base as f64;
    let mut f = inv;
    let mut r = 0.0;
    while i > 0 {
        r += (i % base) as f64 * f;
        i /= base;
        f *= inv;
    }
    r
}

/// Parses `wp,wv` (wc = `wc`) or `wp,wv,wc`.
pub fn parse_include(s: &str, wc: f64) -> Result<Weights, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Result<Vec<f64>, _> = parts.iter().map(|p| p.parse::<f64>()).collect();
    let bad = || {
        format!("--include `{s}`: give wp,wv or wp,wv,wc as finite numbers (wp, wv >= 0, wc > 0), e.g. --include 2,4")
    };
    let nums = nums.map_err(|_| bad())?;
    let w = match nums.as_slice() {
        [wp, wv] => Weights {
            wp: *wp,
            wv: *wv,
            wc,
        },
        [wp, wv, wc] => Weights {
            wp: *wp,
            wv: *wv,
            wc: *wc,
        },
        _ => return Err(bad()),
    };
    if !(w.wp.is_finite()
        && w.wv.is_finite()
        && w.wc.is_finite()
        && w.wp >= 0.0
        && w.wv >= 0.0
        && w.wc > 0.0)
    {
        return Err(bad());
    }
    Ok(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_candidates_stay_in_range_and_depend_only_on_seed_and_index() {
        let s = SamplerSpec::default();
        let a = s.candidates(7, 200).unwrap();
        for c in &a.candidates {
            assert!(c.weights.wp >= 0.5 && c.weights.wp < 5.0);
            assert!(c.weights.wv >= 0.5 && c.weights.wv < 10.0);
            assert_eq!(c.weights.wc, 0.5);
        }
        // A shorter list is a prefix of the longer one (candidate j does not see the total).
        let b = s.candidates(7, 50).unwrap();
        assert_eq!(&a.candidates[..50], &b.candidates[..]);
        // Includes shift ids, not the drawn values of later draws' streams.
        let with = SamplerSpec {
            include: vec![Weights::OPTIMAL],
            ..s.clone()
        };
        let c = with.candidates(7, 51).unwrap();
        assert_eq!(c.candidates[0].weights, Weights::OPTIMAL);
        assert_eq!(c.candidates[1].weights, a.candidates[0].weights);
        assert_eq!(c.candidates[1].id, 1);
        assert_ne!(s.candidates(8, 50).unwrap().candidates, b.candidates);
    }

    #[test]
    fn rejection_enforces_r1_and_counts() {
        // wp in [4, 5], wv in [0.5, 2.5], wc 0.5, lambda_2 = 2: wv^2 >= wp/2 needs wv >= ~1.41.
        let s = SamplerSpec {
            wp: [4.0, 5.0],
            wv: [0.5, 2.5],
            reject_r1: Some(2.0),
            ..SamplerSpec::default()
        };
        for kind in [SamplerKind::Uniform, SamplerKind::Halton] {
            let set = SamplerSpec { kind, ..s.clone() }
                .candidates(3, 300)
                .unwrap();
            assert_eq!(set.candidates.len(), 300);
            assert!(set.rejected > 0, "{kind:?}");
            assert!(set.candidates.iter().all(|c| c.weights.r1_nonnegative(2.0)));
        }
        let impossible = SamplerSpec {
            wp: [4.0, 5.0],
            wv: [0.1, 0.2],
            reject_r1: Some(2.0),
            ..SamplerSpec::default()
        };
        assert!(matches!(
            impossible.candidates(1, 3),
            Err(SamplerError::Unsatisfiable { .. })
        ));
    }

    #[test]
    fn halton_covers_the_rectangle_evenly() {
        // Every cell of a 8 x 8 grid receives points from the first 256 Halton candidates, which
        // i.i.d. draws of the same size usually fail to do.
        let s = SamplerSpec {
            kind: SamplerKind::Halton,
            wp: [0.0, 1.0],
            wv: [0.0, 1.0],
            ..SamplerSpec::default()
        };
        let set = s.candidates(11, 256).unwrap();
        let mut cells = [0u32; 64];
        for c in &set.candidates {
            let i = (c.weights.wp * 8.0) as usize;
            let j = (c.weights.wv * 8.0) as usize;
            cells[i.min(7) * 8 + j.min(7)] += 1;
        }
        assert!(cells.iter().all(|&n| n >= 2), "{cells:?}");
        assert!(
            (radical_inverse(1, 2) - 0.5).abs() < 1e-15
                && (radical_inverse(5, 3) - 7.0 / 9.0).abs() < 1e-15
        );
    }

    #[test]
    fn bad_specs_are_typed_errors() {
        let s = SamplerSpec {
            wp: [2.0, 2.0],
            ..SamplerSpec::default()
        };
        assert!(matches!(
            s.candidates(0, 10),
            Err(SamplerError::BadRange { .. })
        ));
        assert_eq!(
            SamplerSpec::default().candidates(0, 0),
            Err(SamplerError::NoCandidates)
        );
        let inc = SamplerSpec {
            include: vec![Weights::OPTIMAL; 3],
            ..SamplerSpec::default()
        };
        assert!(matches!(
            inc.candidates(0, 2),
            Err(SamplerError::TooFewForIncludes { .. })
        ));
        assert_eq!(parse_include("2,4", 0.5).unwrap(), Weights::OPTIMAL);
        assert_eq!(parse_include("1, 1, 1", 0.5).unwrap(), Weights::NON_OPTIMAL);
        assert!(
            parse_include("1", 0.5).is_err()
                && parse_include("1,x", 0.5).is_err()
                && parse_include("1,1,0", 0.5).is_err()
        );
    }
}
