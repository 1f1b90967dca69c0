//! Sweep orchestration (`swarmfield sweep`): candidates and fields from the seed, the slice of a
//! shard, chunks of whole candidates through an [`Evaluator`], rows appended to `candidates.csv`
//! as each chunk returns, a progress bar, clean stop on request (Ctrl-C) and `--resume`.
//!
//! Everything a row contains is a function of (settings, candidate id), so a resumed, sharded or
//! re-threaded sweep writes the same bytes as a single uninterrupted one.

use crate::error::{Error, Result};
use crate::output::sweep::{ShardDoc, SweepDoc};
use crate::progress::ProgressSink;
use crate::scenario::fields::{generate, Field};
use crate::scenario::FieldSpec;
use crate::scenario::Scenario;
use crate::tune::evaluate::{evaluate_until, Evaluator, Job};
pub use crate::tune::files::SweepSettings;
use crate::tune::files::{self, CANDIDATES_CSV, FIELDS_JSON, SWEEP_JSON};
use crate::tune::sampler::{CandidateStream, SamplerError};
use crate::tune::score::{ranking, CandidateStats};
use serde_json::Value;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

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

    /// The `shard` object of `sweep.json`.
    pub fn json(&self, total: u64) -> Value {
        serde_json::to_value(ShardDoc::new(self, total)).expect("json")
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
    /// Output directory; `None` keeps results in memory only.
    pub out: Option<PathBuf>,
    /// Continue the sweep in `out` (same settings required).
    pub resume: bool,
    /// Overwrite an existing sweep in `out`.
    pub force: bool,
    /// With `resume`: continue a sweep whose rows another backend wrote (`sweep.json` then
    /// names every backend, in order).
    pub force_backend: bool,
    pub shard: Option<Shard>,
    /// Receives the episodes as they finish.
    pub progress: ProgressSink,
    /// Set to stop after the current chunk (the CLI's Ctrl-C handler).
    pub stop: Arc<AtomicBool>,
    /// Stop after this many candidates were finished by this call (a library hook that
    /// simulates an interruption).
    pub max_candidates: Option<u64>,
    /// Candidates per chunk (default: the backend's `chunk_episodes() / fields`).
    pub chunk_candidates: Option<u64>,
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
pub(crate) fn rate(x: f64, t: f64) -> f64 {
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

/// The fields of a sweep (field `k` from `(seed, k)` only).
pub fn sweep_fields(sc: &Scenario, s: &SweepSettings) -> Result<Vec<Field>> {
    let (starts, targets) = (sc.starts(), sc.targets());
    (0..s.fields)
        .map(|k| {
            generate(&s.field_spec, s.seed, k, &starts, &targets)
                .map_err(|e| crate::scenario::fields::field_error(e, sc))
        })
        .collect()
}

/// The `sweep.json` document.
pub fn sweep_json(sc: &Scenario, r: &SweepReport, top: usize) -> SweepDoc {
    SweepDoc::of_sweep(sc, r, top)
}

/// State of an output directory at the start of a run.
struct Resumed {
    stats: Vec<CandidateStats>,
    csv_len: u64,
    wall_s: f64,
    /// The backend to record: the earlier parts' backends and this run's, joined by ` + `.
    backend: String,
}

/// What decides whether two backends give the same rows: the CPU's thread count does not, the
/// GPU adapter may (f32 arithmetic on other hardware).
pub fn backend_family(name: &str) -> &str {
    if name.starts_with("cpu") {
        "cpu"
    } else {
        name
    }
}

/// The `backend` of a resumed sweep: the earlier one with its last part replaced by `now` when
/// they are the same family; another family only with `force_backend` (then appended, so
/// `sweep.json` names every backend in the order they wrote rows). The one check of every
/// resumable run (random search, halving, CMA-ES, the robustness study).
pub fn resumed_backend(
    dir: &Path,
    before: &str,
    now: &str,
    has_rows: bool,
    force_backend: bool,
) -> Result<String> {
    if !has_rows || before.is_empty() {
        return Ok(now.to_string());
    }
    let mut parts: Vec<&str> = before.split(" + ").collect();
    let last = parts.last().copied().unwrap_or("");
    if backend_family(last) == backend_family(now) {
        *parts.last_mut().expect("one part") = now;
    } else if force_backend {
        parts.push(now);
    } else {
        return Err(Error::Usage(format!(
            "--resume {}: its rows were written by {last}, this run uses {now}; the backends' rows differ in the last bits, so resume with the same --backend, or give --force-backend to mix them (sweep.json then names both)",
            dir.display()
        )));
    }
    Ok(parts.join(" + "))
}

fn prepare_out(
    dir: &Path,
    sc: &Scenario,
    set: &SweepSettings,
    opts: &SweepOptions,
    fields_text: &str,
    backend_now: &str,
) -> Result<Option<Resumed>> {
    crate::output::ensure_dir(dir)?;
    let csv = dir.join(CANDIDATES_CSV);
    if opts.resume {
        let doc = files::read_sweep_json(dir).map_err(|e| match e {
            Error::Io { path, msg } => Error::Io {
                path,
                msg: format!("{msg} (--resume needs the directory of an earlier sweep)"),
            },
            e => e,
        })?;
        let want = set.to_json(sc);
        let have = files::normalise(&doc["settings"]);
        if have != want {
            let diff: Vec<String> = files::differing_keys(&want, &have)
                .map(|(k, v)| {
                    format!(
                        "{k} = {} there, {v} now",
                        have.get(k.as_str()).cloned().unwrap_or(Value::Null)
                    )
                })
                .collect();
            return Err(Error::Usage(format!(
                "--resume {}: the sweep there has other settings ({}); use the same flags or a new --out",
                dir.display(),
                diff.join("; ")
            )));
        }
        let shard_now = opts
            .shard
            .map(|s| s.json(set.candidates))
            .unwrap_or(Value::Null);
        if files::normalise(&doc["shard"]) != shard_now {
            let was = match (
                doc["shard"]["index"].as_u64(),
                doc["shard"]["count"].as_u64(),
            ) {
                (Some(i), Some(n)) => format!("--shard {i}/{n}"),
                _ => "a run without --shard".into(),
            };
            let now = opts
                .shard
                .map_or("without --shard".into(), |s| format!("with --shard {s}"));
            return Err(Error::Usage(format!(
                "--resume {}: the sweep there is {was}, this run is {now}; resume it with the same --shard",
                dir.display()
            )));
        }
        // The CSV is created after the first sweep.json, so a kill between the two leaves none.
        let contents = if csv.exists() {
            files::read_csv(&csv)?
        } else {
            files::CsvContents::default()
        };
        // Rows are checked against what this sweep would write; a row that does not belong
        // (another seed, an edited number) refuses the resume rather than being mixed in or
        // silently dropped: the user decides what to keep.
        let slice = opts
            .shard
            .map_or(0..set.candidates, |s| s.range(set.candidates));
        let width = slice.end - slice.start;
        if contents.rows.len() as u64 > width {
            return Err(Error::io(
                &csv,
                format!(
                    "holds {} rows, but the sweep (slice) has {width} candidates",
                    contents.rows.len()
                ),
            ));
        }
        // The rows on disk are checked against the candidates drawn afresh from (seed, id).
        let mut cand = set
            .sampler
            .candidates(set.seed, set.candidates)
            .map_err(|e| Error::Usage(e.to_string()))?;
        cand.skip_to(slice.start)
            .map_err(|e| Error::Usage(e.to_string()))?;
        for (q, (row, line)) in contents.rows.iter().zip(&contents.lines).enumerate() {
            let expected = cand
                .draw()
                .map_err(|e| Error::Usage(e.to_string()))?
                .ok_or_else(|| Error::io(&csv, "holds more rows than the sweep has candidates"))?;
            files::check_row(line, row, &expected, set.fields).map_err(|e| {
                Error::io(
                    &csv,
                    format!(
                        "line {} (row {}) does not belong to this sweep: {e}; remove that line and the ones after it to re-evaluate them, or start again with --force",
                        q + 2,
                        q + 1
                    ),
                )
            })?;
        }
        let backend = resumed_backend(
            dir,
            doc["backend"].as_str().unwrap_or(""),
            backend_now,
            !contents.rows.is_empty(),
            opts.force_backend,
        )?;
        let wall_s = doc["wall_s"].as_f64().unwrap_or(0.0);
        return Ok(Some(Resumed {
            stats: contents.rows,
            csv_len: contents.complete_len,
            wall_s,
            backend,
        }));
    }
    if csv.exists() && !opts.force {
        return Err(Error::Usage(format!(
            "{} already holds a sweep; continue it with --resume, overwrite it with --force, or choose another --out",
            dir.display()
        )));
    }
    // The old rows go first: a kill before the new sweep.json is written leaves no sweep
    // there rather than the old rows under the new settings.
    for f in [CANDIDATES_CSV, SWEEP_JSON, files::BEST_TOML] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    files::write_file(&dir.join(FIELDS_JSON), fields_text)?;
    Ok(None)
}

/// Runs (or continues) a sweep of `sc` with `ev`.
pub fn sweep(
    sc: &Scenario,
    set: &SweepSettings,
    opts: &SweepOptions,
    ev: &mut dyn Evaluator,
    top: usize,
) -> Result<SweepReport> {
    check_settings(set)?;
    set.sampler.check_box(sc).map_err(Error::Usage)?;
    let usage = |e: SamplerError| Error::Usage(e.to_string());
    let mut stream = set
        .sampler
        .candidates(set.seed, set.candidates)
        .map_err(usage)?;
    let rejected = all_rejected(&stream, &opts.stop)?;
    let fields = sweep_fields(sc, set)?;
    let slice = opts
        .shard
        .map_or(0..set.candidates, |s| s.range(set.candidates));
    let fields_text = files::fields_json(&set.field_spec, set.seed, &fields);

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

    // Output directory: fresh or resumed.
    let mut writer = None;
    let mut next = slice.start;
    let header = files::csv_header(&set.sampler.setting_keys());
    if let Some(dir) = &opts.out {
        let mut csv_len = 0;
        if let Some(r) = prepare_out(dir, sc, set, opts, &fields_text, &report.backend)? {
            for (q, s) in r.stats.iter().enumerate() {
                if s.id != slice.start + q as u64 || s.episodes as u64 != set.fields {
                    return Err(Error::io(
                            dir.join(CANDIDATES_CSV),
                            format!("row {} is candidate {} with {} episodes; expected candidate {} with {} (the file was edited?)", q + 1, s.id, s.episodes, slice.start + q as u64, set.fields),
                        ));
                }
            }
            next = slice.start + r.stats.len() as u64;
            if next > slice.end {
                return Err(Error::io(
                    dir.join(CANDIDATES_CSV),
                    "holds more rows than the sweep has candidates",
                ));
            }
            report.stats = r.stats;
            report.total_wall_s = r.wall_s;
            report.backend = r.backend;
            csv_len = r.csv_len;
        }
        report.complete = next == slice.end;
        files::write_file(
            &dir.join(SWEEP_JSON),
            &(serde_json::to_string_pretty(&sweep_json(sc, &report, top)).expect("json") + "\n"),
        )?;
        writer = Some(files::CsvWriter::append(
            &dir.join(CANDIDATES_CSV),
            csv_len,
            &header,
        )?);
    }

    let k = set.fields;
    let chunk = opts
        .chunk_candidates
        .unwrap_or_else(|| (ev.chunk_episodes() / k).max(1))
        .max(1);
    let remaining = (slice.end - next) * k;
    let bar = &opts.progress;
    bar.add_length(remaining);
    let t0 = Instant::now();
    let n_uavs = sc.n();
    let mut finished_here = 0u64;
    walk_to(&mut stream, next, &opts.stop)?;
    while next < slice.end {
        if opts.stop.load(Ordering::SeqCst)
            || opts.max_candidates.is_some_and(|m| finished_here >= m)
        {
            break;
        }
        let end = (next + chunk).min(slice.end);
        let cands = stream.take(end - next).map_err(usage)?;
        let job = Job {
            scenario: sc,
            candidates: &cands,
            fields: &fields,
        };
        let inc = |n: u64| bar.inc(n);
        let results = match evaluate_until(ev, &job, &opts.stop, &inc) {
            Ok(r) => r,
            // A backend that honours the stop flag itself (the GPU) ends the chunk early: the
            // chunk's candidates stay unfinished, as if stopped before it.
            Err(Error::Interrupted(_)) if opts.stop.load(Ordering::SeqCst) => break,
            Err(e) => return Err(e),
        };
        for (c, cand) in cands.iter().enumerate() {
            let s = CandidateStats::from_results(
                cand,
                &results[c * k as usize..(c + 1) * k as usize],
                n_uavs,
                set.c1,
                set.c2,
            );
            if let Some(w) = writer.as_mut() {
                w.line(&files::csv_row(&s))?;
            }
            report.uav_steps_run += s.uav_steps;
            report.stats.push(s);
        }
        if let Some(w) = writer.as_mut() {
            w.flush()?;
        }
        report.episodes_run += job.episodes();
        finished_here += cands.len() as u64;
        next = end;
    }
    bar.finish();
    report.wall_s = t0.elapsed().as_secs_f64();
    report.total_wall_s += report.wall_s;
    report.complete = next == slice.end;

    if let Some(dir) = &opts.out {
        if report.complete {
            if let Some(&b) = ranking(&report.stats).first() {
                let scope = match opts.shard {
                    Some(s) => format!("best of shard {s}"),
                    None => "best of all candidates".into(),
                };
                files::write_best(dir, &report.stats[b], set, &scope)?;
            }
        }
        files::write_file(
            &dir.join(SWEEP_JSON),
            &(serde_json::to_string_pretty(&sweep_json(sc, &report, top)).expect("json") + "\n"),
        )?;
    }
    Ok(report)
}
