//! Candidates for RSHO (docs/model.md section 5, step 1): wc fixed, (wp, wv) from a rectangle,
//! either i.i.d. uniform or a low-discrepancy Halton or scrambled Sobol sequence, optionally
//! rejecting weights that violate `wv^2 lambda_2 >= 2 wp wc` (R1 >= 0, docs/model.md 3.7), plus
//! fixed `--include` candidates. `--param KEY=LO..HI[,log]` ([`ParamRange`]) replaces the range
//! of wp or wv or adds a dimension for any other numeric setting ([`SettingKey`]); the box is
//! then wp, wv, then the other parameters in the order given.
//!
//! Determinism: uniform candidate `j` (0-based among the drawn ones) uses the ChaCha stream `j`
//! of the sweep seed, so it depends only on `(seed, j)`; fields use streams `2^32 + k`, the Halton
//! shift stream `2^33`, so they can never collide. A rejected uniform draw is redrawn from the same
//! stream; the dimensions of one draw come from the stream in box order. Halton (Sobol) candidate
//! `j` is the `j`-th accepted point of the shifted (scrambled) sequence. The whole list is cheap
//! to build and every process (thread, shard, resumed run) builds the same one.

use crate::model::Weights;
use crate::scenario::setting::{ControllerKey, MAX_SETTINGS};
use crate::scenario::{SettingKey, Settings};
use crate::tune::evaluate::Candidate;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// ChaCha stream of the Sobol scramble seed (next to the Halton shift stream).
const SOBOL_SEED_STREAM: u64 = (1 << 33) + 1;

/// Points of one scrambled Sobol block: the generator's longest sequence (2^16). Longer
/// candidate lists use further independently scrambled blocks.
const SOBOL_BLOCK: u64 = 1 << 16;

/// Halton bases of the box dimensions (the first primes).
const HALTON_BASES: [u64; 2 + MAX_SETTINGS] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29];

/// `--param KEY=LO..HI[,log]`: one dimension of the search box, `[lo, hi)`; `log` draws
/// `ln x` uniformly (both bounds > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRange {
    pub key: SettingKey,
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl ParamRange {
    /// The value at `u` in [0, 1).
    pub fn at(&self, u: f64) -> f64 {
        if self.log {
            (self.lo.ln() + (self.hi.ln() - self.lo.ln()) * u).exp()
        } else {
            self.lo + (self.hi - self.lo) * u
        }
    }

    /// Where `x` lies in the box, the inverse of [`ParamRange::at`] (CMA-ES searches this unit
    /// coordinate).
    pub fn unit(&self, x: f64) -> f64 {
        if self.log {
            (x.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (x - self.lo) / (self.hi - self.lo)
        }
    }

    /// Parses `KEY=LO..HI` or `KEY=LO..HI,log`.
    pub fn parse(s: &str) -> Result<ParamRange, String> {
        let form = "give KEY=LO..HI or KEY=LO..HI,log, e.g. --param params.d0=3..8";
        let (key, range) = s
            .split_once('=')
            .ok_or_else(|| format!("--param `{s}`: {form}"))?;
        let key = SettingKey::parse(key.trim()).map_err(|e| format!("--param {e}"))?;
        let (range, log) = match range.split_once(',') {
            Some((r, "log")) => (r, true),
            Some((_, other)) => {
                return Err(format!(
                    "--param `{s}`: `{other}` is not an option (the only one is `log`); {form}"
                ))
            }
            None => (range, false),
        };
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| format!("--param `{s}`: {form}"))?;
        let num = |t: &str| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("--param `{s}`: `{t}` is not a finite number; {form}"))
        };
        let p = ParamRange {
            key,
            lo: num(lo)?,
            hi: num(hi)?,
            log,
        };
        p.check().map_err(|e| e.to_string())?;
        Ok(p)
    }

    fn check(&self) -> Result<(), SamplerError> {
        if !(self.lo.is_finite() && self.hi.is_finite() && self.lo < self.hi) {
            return Err(SamplerError::BadParam {
                key: self.key.name(),
                lo: self.lo,
                hi: self.hi,
                why: "the range is empty or inverted: give LO < HIGH",
            });
        }
        if self.log && self.lo <= 0.0 {
            return Err(SamplerError::BadParam {
                key: self.key.name(),
                lo: self.lo,
                hi: self.hi,
                why: "a log range needs both bounds > 0",
            });
        }
        Ok(())
    }

    /// The `--param` text that gives this range.
    pub fn flag(&self) -> String {
        format!(
            "{}={}..{}{}",
            self.key,
            self.lo,
            self.hi,
            if self.log { ",log" } else { "" }
        )
    }
}

/// ChaCha stream of the Halton shift (above the candidate streams `< 2^32` and the field streams
/// `2^32 + k`, `k < 2^32`).
const HALTON_SHIFT_STREAM: u64 = 1 << 33;

/// Most draws tried for one candidate before the rejection rule is declared unsatisfiable.
pub const MAX_TRIES: u32 = 10_000;

/// How the free weights are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SamplerKind {
    /// I.i.d. uniform draws (the paper's random search).
    Uniform,
    /// Halton sequence (bases 2, 3, 5, ...) with a seeded random shift: covers the rectangle more
    /// evenly than i.i.d. draws for the same budget.
    Halton,
    /// Owen-scrambled Sobol sequence (Burley's hash-based scrambling, seeded): even coverage
    /// like Halton and better in more than two dimensions. Blocks of 2^16 points are scrambled
    /// independently.
    Sobol,
}

impl SamplerKind {
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Uniform => "uniform",
            SamplerKind::Halton => "halton",
            SamplerKind::Sobol => "sobol",
        }
    }
}

/// The candidate set of a sweep.
#[derive(Debug, Clone, PartialEq)]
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
    /// Fixed candidates evaluated first (ids 0..), never rejected. They take the scenario's
    /// value of every `params` setting.
    pub include: Vec<Weights>,
    /// `--param` ranges in the order given: one for `controller.wp` or `controller.wv`
    /// replaces `wp` or `wv`, one for `controller.wc` makes wc vary, any other adds a dimension.
    pub params: Vec<ParamRange>,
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
            params: Vec::new(),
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
    #[error("--param {key}={lo}..{hi}: {why}")]
    BadParam {
        key: String,
        lo: f64,
        hi: f64,
        why: &'static str,
    },
    #[error("--param {0} is given twice")]
    DuplicateParam(String),
    #[error("--param: at most {MAX_SETTINGS} settings besides wp, wv and wc can vary (got {0})")]
    TooManyParams(usize),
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
    /// The box, in draw order.
    dims: Vec<ParamRange>,
    halton_shift: Vec<f64>,
    sobol_seed: u32,
    /// Index of the last Halton or Sobol point used (1-based sequence).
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
        let (weights, settings) = if id < first {
            (self.spec.include[id as usize], Settings::default())
        } else {
            match self.spec.kind {
                SamplerKind::Uniform => self.uniform(id - first)?,
                SamplerKind::Halton | SamplerKind::Sobol => self.sequence()?,
            }
        };
        self.next += 1;
        Ok(Some(Candidate {
            id,
            weights,
            settings,
        }))
    }

    /// The point of the box at unit coordinates `u` (one per dimension).
    pub fn point(&self, u: &[f64]) -> (Weights, Settings) {
        self.spec.point(&self.dims, u)
    }

    /// The box, in draw order.
    pub fn dims(&self) -> &[ParamRange] {
        &self.dims
    }

    /// Unit coordinates of quasi-random point `q` (1-based).
    fn sequence_point(&self, q: u64, u: &mut [f64]) {
        match self.spec.kind {
            SamplerKind::Sobol => {
                let i = q - 1;
                let block = i / SOBOL_BLOCK;
                // Each block of 2^16 points gets its own scramble seed.
                let seed = self
                    .sobol_seed
                    .wrapping_add((block as u32).wrapping_mul(0x9e37_79b9));
                for (d, x) in u.iter_mut().enumerate() {
                    *x = sobol_burley::sample((i % SOBOL_BLOCK) as u32, d as u32, seed) as f64;
                }
            }
            _ => {
                for (d, x) in u.iter_mut().enumerate() {
                    *x = (radical_inverse(q, HALTON_BASES[d]) + self.halton_shift[d]).fract();
                }
            }
        }
    }

    /// Drawn candidate `j`: ChaCha stream `j`, redrawn from the same stream while rejected.
    fn uniform(&mut self, j: u64) -> Result<(Weights, Settings), SamplerError> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(j);
        let mut tries = 0;
        let mut u = vec![0.0; self.dims.len()];
        loop {
            for x in u.iter_mut() {
                *x = rng.random::<f64>();
            }
            let w = self.point(&u);
            if self.spec.accept(&w.0) {
                return Ok(w);
            }
            self.rejected += 1;
            tries += 1;
            if tries >= MAX_TRIES {
                return Err(self.unsatisfiable());
            }
        }
    }

    /// The next accepted point of the shifted Halton or scrambled Sobol sequence.
    fn sequence(&mut self) -> Result<(Weights, Settings), SamplerError> {
        let mut misses = 0u32;
        let mut u = vec![0.0; self.dims.len()];
        loop {
            self.halton_q += 1;
            self.sequence_point(self.halton_q, &mut u);
            let w = self.point(&u);
            if self.spec.accept(&w.0) {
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
    /// The box in draw order: wp, wv (their `--param` range if given, else `wp`, `wv`), then
    /// every other `--param` in the order given.
    pub fn dims(&self) -> Vec<ParamRange> {
        let find = |k: ControllerKey| {
            self.params
                .iter()
                .find(|p| p.key == SettingKey::Controller(k))
                .copied()
        };
        let lin = |k: ControllerKey, r: [f64; 2]| ParamRange {
            key: SettingKey::Controller(k),
            lo: r[0],
            hi: r[1],
            log: false,
        };
        let mut d = vec![
            find(ControllerKey::Wp).unwrap_or(lin(ControllerKey::Wp, self.wp)),
            find(ControllerKey::Wv).unwrap_or(lin(ControllerKey::Wv, self.wv)),
        ];
        d.extend(self.params.iter().copied().filter(|p| {
            !matches!(
                p.key,
                SettingKey::Controller(ControllerKey::Wp | ControllerKey::Wv)
            )
        }));
        d
    }

    /// The non-weight settings that vary, in column order of `candidates.csv`.
    pub fn setting_keys(&self) -> Vec<SettingKey> {
        self.params
            .iter()
            .map(|p| p.key)
            .filter(|k| !k.weight())
            .collect()
    }

    /// The point of box `dims` at unit coordinates `u`.
    fn point(&self, dims: &[ParamRange], u: &[f64]) -> (Weights, Settings) {
        let mut w = Weights {
            wp: 0.0,
            wv: 0.0,
            wc: self.wc,
        };
        let mut s = Settings::default();
        for (p, &x) in dims.iter().zip(u) {
            let v = p.at(x);
            match p.key {
                SettingKey::Controller(ControllerKey::Wp) => w.wp = v,
                SettingKey::Controller(ControllerKey::Wv) => w.wv = v,
                SettingKey::Controller(ControllerKey::Wc) => w.wc = v,
                k => s.push(k, v),
            }
        }
        (w, s)
    }

    /// Checks ranges and wc.
    pub fn check(&self) -> Result<(), SamplerError> {
        for (i, p) in self.params.iter().enumerate() {
            p.check()?;
            if self.params[..i].iter().any(|q| q.key == p.key) {
                return Err(SamplerError::DuplicateParam(p.key.name()));
            }
        }
        let n = self.setting_keys().len();
        if n > MAX_SETTINGS {
            return Err(SamplerError::TooManyParams(n));
        }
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
        let dims = self.dims();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(HALTON_SHIFT_STREAM);
        let halton_shift = dims.iter().map(|_| rng.random::<f64>()).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(SOBOL_SEED_STREAM);
        let sobol_seed = rng.random::<u32>();
        let stream = CandidateStream {
            spec: self.clone(),
            seed,
            total,
            next: 0,
            rejected: 0,
            dims,
            halton_shift,
            sobol_seed,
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

/// Most dimensions whose box corners [`SamplerSpec::check_box`] tries (2^10 corners).
const MAX_CORNER_DIMS: usize = 2 + MAX_SETTINGS;

impl SamplerSpec {
    /// Checks that every corner of the box is a valid scenario (each block's own validation).
    /// Every limit of the blocks is monotone in each setting, so valid corners mean every
    /// candidate of the box is valid. The error is one line naming the corner and the key.
    pub fn check_box(&self, sc: &crate::scenario::Scenario) -> Result<(), String> {
        self.check().map_err(|e| e.to_string())?;
        let mut dims = self.dims();
        if !dims
            .iter()
            .any(|p| p.key == SettingKey::Controller(ControllerKey::Wc))
        {
            dims.push(ParamRange {
                key: SettingKey::Controller(ControllerKey::Wc),
                lo: self.wc,
                hi: self.wc,
                log: false,
            });
        }
        let d = dims.len().min(MAX_CORNER_DIMS + 1);
        for corner in 0u32..(1 << d) {
            let mut s = sc.clone();
            // Weights first, all at once: their limits are ratios to wc.
            let value = |q: usize| {
                let p = &dims[q];
                if corner >> q & 1 == 0 {
                    p.lo
                } else {
                    p.hi
                }
            };
            let mut w = s.controller.weights;
            for (q, p) in dims.iter().enumerate().take(d) {
                match p.key {
                    SettingKey::Controller(ControllerKey::Wp) => w.wp = value(q),
                    SettingKey::Controller(ControllerKey::Wv) => w.wv = value(q),
                    SettingKey::Controller(ControllerKey::Wc) => w.wc = value(q),
                    _ => {}
                }
            }
            let shown = || {
                (0..d)
                    .map(|q| format!("{} = {}", dims[q].key, short(value(q))))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let bad = |e: crate::scenario::ScenarioError| {
                format!(
                    "the search box (--wp-range, --wv-range, --wc, --param) is not valid at its corner ({}): {}: {}",
                    shown(),
                    e.field,
                    e.msg
                )
            };
            s.set(SettingKey::Controller(ControllerKey::Wc), w.wc)
                .map_err(bad)?;
            s.set(SettingKey::Controller(ControllerKey::Wp), w.wp)
                .map_err(bad)?;
            s.set(SettingKey::Controller(ControllerKey::Wv), w.wv)
                .map_err(bad)?;
            for (q, p) in dims.iter().enumerate().take(d) {
                if !p.key.weight() {
                    s.set(p.key, value(q)).map_err(bad)?;
                }
            }
        }
        // The fixed candidates meet the limits the box does.
        for w in &self.include {
            sc.with_checked_weights(*w).map_err(|e| {
                format!(
                    "--include {},{},{}: {}: {}",
                    short(w.wp),
                    short(w.wv),
                    short(w.wc),
                    e.field,
                    e.msg
                )
            })?;
        }
        Ok(())
    }
}

/// `x` as a user reads it in a message: plain decimals while short, else in exponent form
/// (`1e300`, not three hundred digits).
fn short(x: f64) -> String {
    let s = format!("{x}");
    if s.len() > 16 {
        format!("{x:e}")
    } else {
        s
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
    fn sobol_covers_a_four_dimensional_box_evenly_and_is_seekable() {
        // wp, wv and two more settings. Each coordinate of the first 256 scrambled Sobol points
        // falls once into each of 256 equal bins, and (wp, wv) once into each cell of a
        // 16 x 16 grid (net properties Owen scrambling keeps); i.i.d. draws practically never.
        let s = SamplerSpec {
            kind: SamplerKind::Sobol,
            wp: [0.0, 1.0],
            wv: [0.0, 1.0],
            params: vec![
                ParamRange::parse("params.d0=1..5").unwrap(),
                ParamRange::parse("params.k_c=1..100,log").unwrap(),
            ],
            ..SamplerSpec::default()
        };
        let (set, _) = all(&s, 4, 256);
        let mut bins = vec![[0u32; 4]; 256];
        let mut cells = vec![0u32; 256];
        for c in &set {
            let v: Vec<(SettingKey, f64)> = c.settings.iter().collect();
            let u = [
                c.weights.wp,
                c.weights.wv,
                (v[0].1 - 1.0) / 4.0,
                v[1].1.ln() / 100f64.ln(),
            ];
            for (d, x) in u.iter().enumerate() {
                assert!((0.0..1.0).contains(x));
                bins[((x * 256.0) as usize).min(255)][d] += 1;
            }
            cells[((u[0] * 16.0) as usize).min(15) * 16 + ((u[1] * 16.0) as usize).min(15)] += 1;
        }
        assert!(bins.iter().all(|b| *b == [1; 4]), "{bins:?}");
        assert!(cells.iter().all(|&n| n == 1), "{cells:?}");
        let mut st = s.candidates(4, 256).unwrap();
        st.skip_to(200).unwrap();
        assert_eq!(st.take(100).unwrap(), set[200..]);
        assert_ne!(all(&s, 5, 16).0, set[..16]);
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
