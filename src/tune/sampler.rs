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
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum, schemars::JsonSchema,
)]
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

/// The candidates of a sweep, drawn on demand: candidate `c` is produced without materialising
/// candidates `0..c`, so memory stays independent of `--candidates`. Uniform candidates are
/// seekable; Halton candidates with `--reject-r1` are the accepted points in sequence order, so
/// reaching id `c` walks the sequence (time O(c), memory O(1)).
#[derive(Debug, Clone)]
pub struct CandidateStream {
    spec: SamplerSpec,
    seed: u64,
    total: u64,
    next: u64,
    rejected: u64,
    halton_shift: [f64; 2],
    /// Index of the last Halton point used (1-based sequence).
    halton_q: u64,
}

impl CandidateStream {
    /// Ids are `0..total()`.
    pub fn total(&self) -> u64 {
        self.total
    }

    /// Id of the candidate the next [`CandidateStream::draw`] returns.
    pub fn next_id(&self) -> u64 {
        self.next
    }

    /// Whether the R1 rule is on (draws can be rejected).
    pub fn rejects(&self) -> bool {
        self.spec.reject_r1.is_some()
    }

    /// Draws the R1 rule rejected for the candidates drawn or skipped so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    fn unsatisfiable(&self) -> SamplerError {
        let s = &self.spec;
        SamplerError::Unsatisfiable {
            wp: s.wp,
            wv: s.wv,
            wc: s.wc,
            lambda2: s.reject_r1.unwrap_or(0.0),
            tries: MAX_TRIES,
        }
    }

    /// The next candidate, `None` after the last one.
    pub fn draw(&mut self) -> Result<Option<Candidate>, SamplerError> {
        if self.next >= self.total {
            return Ok(None);
        }
        let id = self.next;
        let first = self.spec.include.len() as u64;
        let weights = if id < first {
            self.spec.include[id as usize]
        } else {
            match self.spec.kind {
                SamplerKind::Uniform => self.uniform(id - first)?,
                SamplerKind::Halton => self.halton()?,
            }
        };
        self.next += 1;
        Ok(Some(Candidate { id, weights }))
    }

    /// Drawn candidate `j`: ChaCha stream `j`, redrawn from the same stream while rejected.
    fn uniform(&mut self, j: u64) -> Result<Weights, SamplerError> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(j);
        let mut tries = 0;
        loop {
            let w = self.spec.weights(rng.random::<f64>(), rng.random::<f64>());
            if self.spec.accept(&w) {
                return Ok(w);
            }
            self.rejected += 1;
            tries += 1;
            if tries >= MAX_TRIES {
                return Err(self.unsatisfiable());
            }
        }
    }

    /// The next accepted point of the shifted Halton sequence.
    fn halton(&mut self) -> Result<Weights, SamplerError> {
        let mut misses = 0u32;
        loop {
            self.halton_q += 1;
            let q = self.halton_q;
            let u = (radical_inverse(q, 2) + self.halton_shift[0]).fract();
            let v = (radical_inverse(q, 3) + self.halton_shift[1]).fract();
            let w = self.spec.weights(u, v);
            if self.spec.accept(&w) {
                return Ok(w);
            }
            self.rejected += 1;
            misses += 1;
            if misses >= MAX_TRIES {
                return Err(self.unsatisfiable());
            }
        }
    }

    /// Up to `n` next candidates (fewer at the end).
    pub fn take(&mut self, n: u64) -> Result<Vec<Candidate>, SamplerError> {
        let n = n.min(self.total - self.next);
        let mut out = Vec::with_capacity(n as usize);
        for _ in 0..n {
            match self.draw()? {
                Some(c) => out.push(c),
                None => break,
            }
        }
        Ok(out)
    }

    /// Moves to id `id` (at most `total()`). Without rejection this is a jump; with rejection the
    /// skipped candidates are drawn so that [`CandidateStream::rejected`] counts them.
    pub fn skip_to(&mut self, id: u64) -> Result<(), SamplerError> {
        let id = id.min(self.total);
        if self.spec.reject_r1.is_none() {
            if id > self.next {
                let first = self.spec.include.len() as u64;
                // Without rejection the drawn candidate `j` is Halton point `j + 1`.
                self.halton_q = id.saturating_sub(first);
                self.next = id;
            }
            return Ok(());
        }
        while self.next < id {
            self.draw()?;
        }
        Ok(())
    }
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
    /// `total - include.len()` drawn ones. Ids are `0..total`. Checks the settings and draws the
    /// first drawn candidate, so an unsatisfiable R1 rule is reported here.
    pub fn candidates(&self, seed: u64, total: u64) -> Result<CandidateStream, SamplerError> {
        self.check()?;
        if total == 0 {
            return Err(SamplerError::NoCandidates);
        }
        if total > u32::MAX as u64 {
            return Err(SamplerError::TooMany(total));
        }
        if total < self.include.len() as u64 {
            return Err(SamplerError::TooFewForIncludes {
                total,
                include: self.include.len(),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(HALTON_SHIFT_STREAM);
        let halton_shift = [rng.random::<f64>(), rng.random::<f64>()];
        let stream = CandidateStream {
            spec: self.clone(),
            seed,
            total,
            next: 0,
            rejected: 0,
            halton_shift,
            halton_q: 0,
        };
        let first = self.include.len() as u64;
        if first < total {
            let mut probe = stream.clone();
            probe.next = first;
            probe.draw()?;
        }
        Ok(stream)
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

    /// All `total` candidates and the rejected draws.
    fn all(s: &SamplerSpec, seed: u64, total: u64) -> (Vec<Candidate>, u64) {
        let mut st = s.candidates(seed, total).unwrap();
        let c = st.take(total).unwrap();
        assert_eq!(st.draw(), Ok(None));
        (c, st.rejected())
    }

    #[test]
    fn uniform_candidates_stay_in_range_and_depend_only_on_seed_and_index() {
        let s = SamplerSpec::default();
        let (a, _) = all(&s, 7, 200);
        for c in &a {
            assert!(c.weights.wp >= 0.5 && c.weights.wp < 5.0);
            assert!(c.weights.wv >= 0.5 && c.weights.wv < 10.0);
            assert_eq!(c.weights.wc, 0.5);
        }
        // A shorter list is a prefix of the longer one (candidate j does not see the total).
        let (b, _) = all(&s, 7, 50);
        assert_eq!(&a[..50], &b[..]);
        // Includes shift ids, not the drawn values of later draws' streams.
        let with = SamplerSpec {
            include: vec![Weights::OPTIMAL],
            ..s.clone()
        };
        let (c, _) = all(&with, 7, 51);
        assert_eq!(c[0].weights, Weights::OPTIMAL);
        assert_eq!(c[1].weights, a[0].weights);
        assert_eq!(c[1].id, 1);
        assert_ne!(all(&s, 8, 50).0, b);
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
            let (set, rejected) = all(&SamplerSpec { kind, ..s.clone() }, 3, 300);
            assert_eq!(set.len(), 300);
            assert!(rejected > 0, "{kind:?}");
            assert!(set.iter().all(|c| c.weights.r1_nonnegative(2.0)));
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
        let (set, _) = all(&s, 11, 256);
        let mut cells = [0u32; 64];
        for c in &set {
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
        assert!(matches!(
            SamplerSpec::default().candidates(0, 0),
            Err(SamplerError::NoCandidates)
        ));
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

    #[test]
    fn the_largest_candidate_count_is_drawn_on_demand_and_seekable() {
        // u32::MAX candidates: building the stream allocates nothing proportional to the count,
        // and a far id is reached by seeking, giving the same candidate as a sequential draw.
        for kind in [SamplerKind::Uniform, SamplerKind::Halton] {
            let s = SamplerSpec {
                kind,
                include: vec![Weights::OPTIMAL],
                ..SamplerSpec::default()
            };
            let mut far = s.candidates(5, u32::MAX as u64).unwrap();
            assert_eq!(far.total(), u32::MAX as u64);
            far.skip_to(u32::MAX as u64 - 1).unwrap();
            let last = far.draw().unwrap().unwrap();
            assert_eq!(last.id, u32::MAX as u64 - 1);
            assert_eq!(far.draw(), Ok(None));
            let (seq, _) = all(&s, 5, 300);
            let mut st = s.candidates(5, 300).unwrap();
            st.skip_to(200).unwrap();
            assert_eq!(st.take(1000).unwrap(), seq[200..]);
        }
        // With rejection, skipping counts the rejections of the skipped candidates.
        let r = SamplerSpec {
            wp: [4.0, 5.0],
            wv: [0.5, 2.5],
            reject_r1: Some(2.0),
            kind: SamplerKind::Halton,
            ..SamplerSpec::default()
        };
        let (seq, rejected) = all(&r, 3, 100);
        let mut st = r.candidates(3, 100).unwrap();
        st.skip_to(60).unwrap();
        assert_eq!(st.take(40).unwrap(), seq[60..]);
        assert_eq!(st.rejected(), rejected);
    }
}
