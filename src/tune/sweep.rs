//! Random search (`swarmfield sweep`) as a [`Strategy`]: candidates and fields from the seed,
//! the slice of a shard, chunks of whole candidates flown by the executor ([`drive`]), each
//! chunk's rows handed to a [`SweepStore`] (the run directory writes them to `candidates.csv`;
//! `()` keeps them in memory only), clean stop on request (Ctrl-C) and resume from what the
//! store holds.
//!
//! Everything a row contains is a function of (settings, candidate id), so a resumed, sharded or
//! re-threaded sweep writes the same bytes as a single uninterrupted one.

use crate::error::{Error, Result};
use crate::scenario::fields::{generate, Field};
use crate::scenario::FieldSpec;
use crate::scenario::Scenario;
use crate::tune::evaluate::{EpisodeResult, Evaluator};
use crate::tune::exec::{drive, Batch, Control, Exec, Strategy};
use crate::tune::sampler::{CandidateStream, SamplerError};
use crate::tune::score::CandidateStats;
pub use crate::tune::settings::SweepSettings;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

/// `--shard i/N`: the `i`-th (1-based) of `N` contiguous slices of the candidate ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// Parses `i/N` with `1 <= i <= N`.
    pub fn parse(s: &str) -> std::result::Result<Shard, String> {
        let bad =
            || format!("`{s}`: give i/N with 1 <= i <= N, e.g. 3/16 (shards are numbered from 1)");
        let (a, b) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = a.trim().parse().map_err(|_| bad())?;
        let count: u32 = b.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Candidate ids of this shard out of `total`.
    pub fn range(&self, total: u64) -> Range<u64> {
        let n = self.count as u64;
        let i = self.index as u64 - 1;
        (total * i / n)..(total * (i + 1) / n)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// How to run a sweep (everything that does not change its results).
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// The slice of the candidates this run flies (all without).
    pub shard: Option<Shard>,
    /// Progress, stop flag, chunk size (candidates per call) and call limit.
    pub run: Control,
}

/// What a sweep call produced.
#[derive(Debug, Clone)]
pub struct SweepReport {
    pub backend: String,
    pub settings: SweepSettings,
    pub shard: Option<Shard>,
    /// Candidate ids this run covers.
    pub slice: Range<u64>,
    /// Finished candidates of the slice (earlier runs included on resume), by id.
    pub stats: Vec<CandidateStats>,
    pub complete: bool,
    /// Draws the R1 rule rejected while building the candidate list.
    pub rejected: u64,
    /// This call: wall time (s), episodes and UAV-steps flown.
    pub wall_s: f64,
    pub episodes_run: u64,
    pub uav_steps_run: u64,
    /// Wall time over all calls of this sweep directory (resume adds up).
    pub total_wall_s: f64,
}

impl SweepReport {
    pub fn uav_steps_per_s(&self) -> f64 {
        rate(self.uav_steps_run as f64, self.wall_s)
    }
    pub fn episodes_per_s(&self) -> f64 {
        rate(self.episodes_run as f64, self.wall_s)
    }
    /// Candidate evaluations (a candidate on all fields) per second.
    pub fn evaluations_per_s(&self) -> f64 {
        rate(
            self.episodes_run as f64 / self.settings.fields.max(1) as f64,
            self.wall_s,
        )
    }
    pub fn numeric_faults(&self) -> u64 {
        self.stats.iter().map(|s| s.numeric_fault as u64).sum()
    }
}

/// `x / t`, 0 for no time (a rate per second of `t` s).
pub fn rate(x: f64, t: f64) -> f64 {
    if t > 0.0 {
        x / t
    } else {
        0.0
    }
}

/// Checks the settings that do not depend on the scenario.
pub fn check_settings(s: &SweepSettings) -> Result<()> {
    if s.candidates == 0 {
        return Err(Error::Usage("--candidates must be at least 1".into()));
    }
    if s.fields == 0 {
        return Err(Error::Usage("--fields must be at least 1".into()));
    }
    if s.own_obstacles && s.fields != 1 {
        return Err(Error::Usage(format!(
            "--fields scenario flies one field (the scenario's own obstacles), not {}",
            s.fields
        )));
    }
    if s.fields > u32::MAX as u64 {
        return Err(Error::Usage(format!(
            "--fields {} is too large (at most {})",
            s.fields,
            u32::MAX
        )));
    }
    let most = max_fields(&s.field_spec);
    if s.fields > most {
        return Err(Error::Usage(format!(
            "--fields {} is too large: at most {most} fields of {} obstacles fit the {} MiB the fields may take",
            s.fields,
            s.field_spec.count,
            FIELDS_MEMORY_BUDGET >> 20
        )));
    }
    for (n, v) in [("--c1", s.c1), ("--c2", s.c2)] {
        if !v.is_finite() || v < 0.0 {
            return Err(Error::Usage(format!(
                "{n} must be a finite number >= 0, got {v}"
            )));
        }
    }
    s.sampler.check().map_err(|e| Error::Usage(e.to_string()))
}

/// Memory the fields of one sweep may take (bytes): every candidate is flown on every field, so
/// they are all held at once, with their `fields.json` text.
pub const FIELDS_MEMORY_BUDGET: u64 = 1 << 30;

/// Bytes one field of `spec` takes in memory and in `fields.json` (an upper estimate).
fn field_bytes(spec: &FieldSpec) -> u64 {
    let per_obstacle = (std::mem::size_of::<[f64; 2]>() + 48) as u64;
    (std::mem::size_of::<Field>() + 64) as u64 + spec.count as u64 * per_obstacle
}

/// Most `--fields` of `spec` that fit [`FIELDS_MEMORY_BUDGET`] (at least 1).
pub fn max_fields(spec: &FieldSpec) -> u64 {
    (FIELDS_MEMORY_BUDGET / field_bytes(spec)).max(1)
}

/// Draws the R1 rule rejects over all candidates of `stream` (0 without the rule): the count
/// `sweep.json` reports, the same for every shard. Walks the candidates without keeping them.
fn all_rejected(stream: &CandidateStream, stop: &AtomicBool) -> Result<u64> {
    let mut walk = stream.clone();
    if walk.rejects() {
        let total = walk.total();
        walk_to(&mut walk, total, stop)?;
    }
    Ok(walk.rejected())
}

/// Moves `stream` to candidate `id`, honouring `stop` (a walk through rejected Halton draws
/// takes time proportional to `id`).
fn walk_to(stream: &mut CandidateStream, id: u64, stop: &AtomicBool) -> Result<()> {
    while stream.next_id() < id {
        if stop.load(Ordering::SeqCst) {
            return Err(Error::Interrupted(
                "stopped while drawing the candidates before the first one to fly; nothing was evaluated"
                    .into(),
            ));
        }
        let to = (stream.next_id() + 4096).min(id);
        stream
            .skip_to(to)
            .map_err(|e| Error::Usage(e.to_string()))?;
    }
    Ok(())
}

/// The fields of a sweep (field `k` from `(seed, k)` only), or the scenario's own obstacles as
/// its one field.
pub fn sweep_fields(sc: &Scenario, s: &SweepSettings) -> Result<Vec<Field>> {
    if s.own_obstacles {
        return crate::scenario::fields::own_field(sc, "--fields scenario").map(|f| vec![f]);
    }
    let (starts, targets) = (sc.starts(), sc.targets());
    (0..s.fields)
        .map(|k| {
            generate(&s.field_spec, s.seed, k, &starts, &targets)
                .map_err(|e| crate::scenario::fields::field_error(e, sc))
        })
        .collect()
}

/// What a store held of an earlier part of the same sweep.
#[derive(Debug, Clone, Default)]
pub struct Resumed {
    /// Its finished candidates, in id order from the slice's start.
    pub stats: Vec<CandidateStats>,
    /// Its wall time.
    pub wall_s: f64,
    /// The backend to record (the earlier parts' and this run's, see
    /// the run directory's resume check).
    pub backend: String,
}

/// Where a sweep keeps its rows and state (the run directory implements it; `()` keeps
/// nothing). The sweep calls [`begin`](Self::begin), then [`started`](Self::started), then
/// [`rows`](Self::rows) for every finished chunk, then [`end`](Self::end).
pub trait SweepStore {
    /// Opens the store for this sweep: `None` for a fresh start, or what an earlier part of
    /// the same sweep finished (checked to belong to it).
    fn begin(
        &mut self,
        sc: &Scenario,
        set: &SweepSettings,
        shard: Option<Shard>,
        fields: &[Field],
        backend: &str,
    ) -> Result<Option<Resumed>>;
    /// The sweep's state before its first new row.
    fn started(&mut self, sc: &Scenario, report: &SweepReport) -> Result<()>;
    /// Finished candidates, in id order; durable when this returns.
    fn rows(&mut self, rows: &[CandidateStats]) -> Result<()>;
    /// The sweep's end, complete or stopped.
    fn end(&mut self, sc: &Scenario, report: &SweepReport) -> Result<()>;
}

/// A sweep kept in memory only.
impl SweepStore for () {
    fn begin(
        &mut self,
        _: &Scenario,
        _: &SweepSettings,
        _: Option<Shard>,
        _: &[Field],
        _: &str,
    ) -> Result<Option<Resumed>> {
        Ok(None)
    }
    fn started(&mut self, _: &Scenario, _: &SweepReport) -> Result<()> {
        Ok(())
    }
    fn rows(&mut self, _: &[CandidateStats]) -> Result<()> {
        Ok(())
    }
    fn end(&mut self, _: &Scenario, _: &SweepReport) -> Result<()> {
        Ok(())
    }
}

/// Random search as ask/tell: chunks of the slice in id order, rows to the store as they
/// return.
struct RandomSearch<'a> {
    sc: &'a Scenario,
    set: &'a SweepSettings,
    fields: &'a [Field],
    stream: CandidateStream,
    next: u64,
    end: u64,
    chunk: u64,
    store: &'a mut dyn SweepStore,
    report: &'a mut SweepReport,
}

impl Strategy for RandomSearch<'_> {
    fn scenario(&self, _: usize) -> &Scenario {
        self.sc
    }
    fn fields(&self) -> &[Field] {
        self.fields
    }
    fn ask(&mut self) -> Result<Option<Batch>> {
        if self.next >= self.end {
            return Ok(None);
        }
        let n = self.chunk.min(self.end - self.next);
        let candidates = self
            .stream
            .take(n)
            .map_err(|e| Error::Usage(e.to_string()))?;
        Ok(Some(Batch {
            scenario: 0,
            candidates,
            fields: 0..self.fields.len(),
            per_call: Some(n as usize),
        }))
    }
    fn tell(&mut self, batch: Batch, results: Vec<EpisodeResult>) -> Result<()> {
        let k = self.fields.len();
        let rows: Vec<CandidateStats> = batch
            .candidates
            .iter()
            .enumerate()
            .map(|(c, cand)| {
                CandidateStats::from_results(
                    cand,
                    &results[c * k..(c + 1) * k],
                    self.sc.n(),
                    self.set.c1,
                    self.set.c2,
                )
            })
            .collect();
        self.store.rows(&rows)?;
        self.next += rows.len() as u64;
        self.report.stats.extend(rows);
        Ok(())
    }
}

/// Runs (or continues, from what `store` holds) a sweep of `sc` with `ev`.
pub fn sweep(
    sc: &Scenario,
    set: &SweepSettings,
    opts: &SweepOptions,
    ev: &mut dyn Evaluator,
    store: &mut dyn SweepStore,
) -> Result<SweepReport> {
    check_settings(set)?;
    set.sampler.check_box(sc).map_err(Error::Usage)?;
    let usage = |e: SamplerError| Error::Usage(e.to_string());
    let mut stream = set
        .sampler
        .candidates(set.seed, set.candidates)
        .map_err(usage)?;
    let stop = &opts.run.stop;
    let rejected = all_rejected(&stream, stop)?;
    let fields = sweep_fields(sc, set)?;
    let slice = opts
        .shard
        .map_or(0..set.candidates, |s| s.range(set.candidates));

    let mut report = SweepReport {
        backend: ev.name(),
        settings: set.clone(),
        shard: opts.shard,
        slice: slice.clone(),
        stats: Vec::new(),
        complete: false,
        rejected,
        wall_s: 0.0,
        episodes_run: 0,
        uav_steps_run: 0,
        total_wall_s: 0.0,
    };
    let mut next = slice.start;
    if let Some(r) = store.begin(sc, set, opts.shard, &fields, &report.backend)? {
        next = slice.start + r.stats.len() as u64;
        report.stats = r.stats;
        report.total_wall_s = r.wall_s;
        report.backend = r.backend;
    }
    report.complete = next == slice.end;
    store.started(sc, &report)?;

    let k = set.fields;
    opts.run.progress.add_length((slice.end - next) * k);
    let mut exec = Exec::new(ev, &opts.run);
    let chunk = exec.per_call(k);
    walk_to(&mut stream, next, stop)?;
    let mut strategy = RandomSearch {
        sc,
        set,
        fields: &fields,
        stream,
        next,
        end: slice.end,
        chunk,
        store: &mut *store,
        report: &mut report,
    };
    drive(&mut strategy, &mut exec, &mut ())?;
    let next = strategy.next;
    opts.run.progress.finish();
    report.wall_s = exec.wall_s();
    report.episodes_run = exec.episodes;
    report.uav_steps_run = exec.uav_steps;
    report.total_wall_s += report.wall_s;
    report.complete = next == slice.end;
    store.end(sc, &report)?;
    Ok(report)
}
