//! Search strategies beyond the paper's random search (`sweep --strategy halving|cmaes`), on the
//! same candidates, fields, evaluators and ranking as [`crate::tune::sweep`]:
//!
//! - **halving**: successive halving across fields (the resource is fields, as irace's instances).
//!   Round r flies the survivors on the next block of `first_block * eta^r` fields (the last
//!   block cut to the field budget); the survivors of a round are the best `ceil(n / eta)` by the
//!   ranking over all fields they have seen. The budget in episodes follows from
//!   (candidates, fields, eta, first block) and is known before anything is flown
//!   ([`halving_plan`]).
//! - **cmaes**: CMA-ES ([`crate::tune::cmaes`]) in the unit cube of the search box, each
//!   generation one evaluator call of `population` candidates on every field, ranked by the
//!   sweep's rule. A sample outside the box is evaluated and told at its projection onto the box.
//!   Candidate ids are `generation * population + k`; the budget is `candidates * fields`
//!   episodes, as for random search.
//!
//! Resume: every flown episode is appended to `episodes.bin` (candidate id, field, the 48-byte
//! [`EpisodeResult`]) as its chunk returns. A resumed run replays the strategy from the start,
//! taking the episodes the log already holds instead of flying them; the strategy is a function
//! of those results, so it makes the same decisions and writes the same files. Neither
//! strategy shards (each round or generation depends on the previous one): `--shard` is refused.

use crate::error::{Error, Result};
use crate::output::search::{SearchBestDoc, SearchDoc, StrategyDoc};
use crate::output::sweep::SettingsDoc;
use crate::progress::ProgressSink;
use crate::scenario::fields::Field;
use crate::scenario::Scenario;
use crate::tune::cmaes::{default_lambda, Cmaes};
use crate::tune::evaluate::{evaluate_until, Candidate, EpisodeResult, Evaluator, Job};
use crate::tune::files::{self, SweepSettings, CANDIDATES_CSV, FIELDS_JSON};
use crate::tune::sampler::ParamRange;
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::sweep::{check_settings, sweep_fields};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Value};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// ChaCha stream of the CMA-ES normal draws (next to the sampler's streams).
const CMAES_STREAM: u64 = (1 << 33) + 2;

pub const EPISODES_LOG: &str = "episodes.bin";

/// Format version of `search.json`, and so of the `episodes.bin` beside it.
///
/// 2: the records carry the control effort (version 1's hold 0 in that word).
pub const SEARCH_VERSION: u32 = 2;
pub const SEARCH_JSON: &str = "search.json";
pub const ROUNDS_CSV: &str = "rounds.csv";
pub const GENERATIONS_CSV: &str = "generations.csv";

/// A strategy other than random search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Strategy {
    /// Successive halving: keep the best `1/eta` after each block of fields.
    Halving {
        /// >= 2.
        eta: u32,
        /// Fields of the first block, >= 1.
        first_block: u64,
    },
    /// CMA-ES with `population` candidates per generation and initial step `sigma0` in unit
    /// coordinates of the box.
    Cmaes { population: usize, sigma0: f64 },
}

impl Strategy {
    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Halving { .. } => "halving",
            Strategy::Cmaes { .. } => "cmaes",
        }
    }

    fn doc(&self) -> StrategyDoc {
        match *self {
            Strategy::Halving { eta, first_block } => StrategyDoc::Halving {
                eta,
                first_block,
                name: "halving".into(),
            },
            Strategy::Cmaes { population, sigma0 } => StrategyDoc::Cmaes {
                name: "cmaes".into(),
                population,
                sigma0,
            },
        }
    }

    /// The CMA-ES population for a box of `dims` dimensions (0 = the default).
    pub fn cmaes_population(population: usize, dims: usize) -> usize {
        if population == 0 {
            default_lambda(dims)
        } else {
            population
        }
    }
}

/// One round of successive halving: how many candidates fly which block of fields.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRound {
    pub candidates: u64,
    pub block: Range<u64>,
}

/// The rounds of successive halving of `n` candidates over `fields` fields, before anything is
/// flown: block r has `first * eta^r` fields (the last cut to the budget), and `ceil(n / eta)`
/// (at least 1) candidates go on after each round.
pub fn halving_plan(n: u64, fields: u64, eta: u32, first: u64) -> Vec<PlannedRound> {
    let mut out = Vec::new();
    let (mut seen, mut block, mut alive) = (0u64, first.max(1), n);
    while seen < fields {
        let b = block.min(fields - seen);
        out.push(PlannedRound {
            candidates: alive,
            block: seen..seen + b,
        });
        seen += b;
        alive = alive.div_ceil(eta as u64).max(1);
        block = block.saturating_mul(eta as u64);
    }
    out
}

/// Episodes a strategy flies in all (`candidates * fields` for CMA-ES, the plan's sum for
/// halving).
pub fn budget_episodes(set: &SweepSettings, strategy: &Strategy) -> u64 {
    match *strategy {
        Strategy::Halving { eta, first_block } => {
            halving_plan(set.candidates, set.fields, eta, first_block)
                .iter()
                .map(|r| r.candidates * (r.block.end - r.block.start))
                .sum()
        }
        Strategy::Cmaes { population, .. } => {
            let lambda = Strategy::cmaes_population(population, set.sampler.dims().len()) as u64;
            (set.candidates / lambda) * lambda * set.fields
        }
    }
}

/// How to run a search (what does not change its results).
#[derive(Debug, Clone, Default)]
pub struct SearchOptions {
    pub out: Option<PathBuf>,
    pub resume: bool,
    pub force: bool,
    pub progress: ProgressSink,
    pub stop: Arc<AtomicBool>,
    /// Stop after this many evaluator calls of this run (a library hook that simulates an
    /// interruption).
    pub max_calls: Option<u64>,
    /// Candidates per evaluator call at most (default: the backend's chunk size).
    pub chunk_candidates: Option<u64>,
    /// With `resume`: continue a search whose episodes another backend family flew
    /// (`search.json` then names every backend, in order).
    pub force_backend: bool,
}

/// A finished round of successive halving.
#[derive(Debug, Clone, PartialEq)]
pub struct Round {
    pub block: Range<u64>,
    /// Ids of the candidates flown this round, in rank order over fields `0..block.end`.
    pub ranked: Vec<u64>,
    /// Ids that go on to the next round (the first `ceil(n / eta)` of `ranked`); empty after
    /// the last round.
    pub survivors: Vec<u64>,
}

/// A finished CMA-ES generation.
#[derive(Debug, Clone, PartialEq)]
pub struct Generation {
    /// Step size and mean (in box values, dims order) before this generation was drawn.
    pub sigma: f64,
    pub mean: Vec<f64>,
    /// Best of the generation and best so far (ids).
    pub best: u64,
    pub best_so_far: u64,
}

/// What a search produced.
#[derive(Debug, Clone)]
pub struct SearchReport {
    pub backend: String,
    pub strategy: Strategy,
    /// Every evaluated candidate's statistics over the fields it flew, by id.
    pub stats: Vec<CandidateStats>,
    /// Index into `stats` of the winner (the first of the last round / of all generations).
    pub best: Option<usize>,
    pub rounds: Vec<Round>,
    pub generations: Vec<Generation>,
    pub budget_episodes: u64,
    /// Episodes flown by this call (not those replayed from the log).
    pub episodes_run: u64,
    pub uav_steps_run: u64,
    pub complete: bool,
    pub wall_s: f64,
}

/// One record of `episodes.bin`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
struct LogRecord {
    id: u32,
    field: u32,
    result: EpisodeResult,
}
const RECORD: usize = std::mem::size_of::<LogRecord>();
const _: () = assert!(RECORD == 56);

/// Flies (candidates, block of fields) jobs in chunks, taking episodes from the log first.
struct Runner<'a> {
    sc: &'a Scenario,
    fields: &'a [Field],
    ev: &'a mut dyn Evaluator,
    replay: Vec<LogRecord>,
    cursor: usize,
    log: Option<crate::output::rundir::Appender>,
    opts: &'a SearchOptions,
    chunk_episodes: u64,
    calls: u64,
    flown: u64,
    uav_steps: u64,
    n_uavs: u64,
}

impl Runner<'_> {
    /// Results of `cands` on fields `block`, candidate-major.
    fn eval(&mut self, cands: &[Candidate], block: Range<u64>) -> Result<Vec<EpisodeResult>> {
        let k = (block.end - block.start) as usize;
        let mut out = Vec::with_capacity(cands.len() * k);
        let mut rest = cands;
        // Replayed candidates first: whole candidates whose records the log holds.
        while let Some(c) = rest.first() {
            if self.cursor + k > self.replay.len() {
                break;
            }
            for (q, rec) in self.replay[self.cursor..self.cursor + k].iter().enumerate() {
                let f = block.start + q as u64;
                if rec.id as u64 != c.id || rec.field as u64 != f {
                    return Err(Error::Usage(format!(
                        "--resume: {EPISODES_LOG} holds candidate {} on field {} where this search flies candidate {} on field {f}; it belongs to another search: start again with --force",
                        rec.id, rec.field, c.id
                    )));
                }
                out.push(rec.result);
            }
            self.cursor += k;
            self.opts.progress.inc(k as u64);
            rest = &rest[1..];
        }
        if !rest.is_empty() && self.cursor < self.replay.len() {
            // The log's tail is part of a candidate the strategy now flies afresh (a kill in the
            // middle of its chunk): cut the log back to the whole candidates replayed so far, so
            // the new records follow them in the order a replay reads.
            if let Some(log) = self.log.as_mut() {
                log.truncate((self.cursor * RECORD) as u64)?;
            }
            self.replay.truncate(self.cursor);
        }
        let per = self
            .opts
            .chunk_candidates
            .unwrap_or(self.chunk_episodes / k.max(1) as u64)
            .max(1) as usize;
        for chunk in rest.chunks(per) {
            if self.opts.stop.load(Ordering::SeqCst)
                || self.opts.max_calls.is_some_and(|m| self.calls >= m)
            {
                return Err(Error::Interrupted("stopped between evaluator calls".into()));
            }
            let job = Job {
                scenario: self.sc,
                candidates: chunk,
                fields: &self.fields[block.start as usize..block.end as usize],
            };
            let bar = &self.opts.progress;
            let results = evaluate_until(self.ev, &job, &self.opts.stop, &|n| bar.inc(n))?;
            self.calls += 1;
            self.flown += job.episodes();
            if let Some(log) = self.log.as_mut() {
                for (q, r) in results.iter().enumerate() {
                    let rec = LogRecord {
                        id: chunk[q / k].id as u32,
                        field: (block.start + (q % k) as u64) as u32,
                        result: *r,
                    };
                    log.push(bytemuck::bytes_of(&rec));
                }
                // Durable at whole candidates: what a resume replays.
                log.commit()?;
            }
            self.uav_steps += results.iter().map(|r| r.steps as u64).sum::<u64>() * self.n_uavs;
            out.extend(results);
        }
        Ok(out)
    }
}

/// Reads the whole records of `episodes.bin` and cuts off a torn last one.
fn read_log(path: &Path) -> Result<Vec<LogRecord>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, format!("cannot read: {e}")))?;
    let whole = bytes.len() / RECORD * RECORD;
    Ok(bytes[..whole]
        .chunks_exact(RECORD)
        .map(bytemuck::pod_read_unaligned)
        .collect())
}

/// What a resume compares: the settings and the strategy.
fn search_doc(sc: &Scenario, set: &SweepSettings, strategy: &Strategy) -> Value {
    files::normalise(&json!({
        "settings": set.to_json(sc),
        "strategy": strategy.doc(),
    }))
}

/// `search.json` before the search is complete.
fn started_doc(
    sc: &Scenario,
    set: &SweepSettings,
    strategy: &Strategy,
    backend: &str,
) -> SearchDoc {
    SearchDoc {
        backend: backend.to_string(),
        best: None,
        budget_episodes: None,
        candidates_evaluated: None,
        complete: false,
        settings: SettingsDoc::new(set, sc),
        strategy: strategy.doc(),
        version: SEARCH_VERSION,
    }
}

fn write_search_json(dir: &Path, doc: &SearchDoc) -> Result<()> {
    files::write_file(
        &dir.join(SEARCH_JSON),
        &(serde_json::to_string_pretty(doc).expect("json") + "\n"),
    )
}

/// Prepares `dir`: a fresh search, or the log of the same search to resume.
fn prepare(
    dir: &Path,
    sc: &Scenario,
    set: &SweepSettings,
    strategy: &Strategy,
    opts: &SearchOptions,
    fields_text: &str,
    backend_now: &str,
) -> Result<(Vec<LogRecord>, String)> {
    crate::output::ensure_dir(dir)?;
    let doc_path = dir.join(SEARCH_JSON);
    let log_path = dir.join(EPISODES_LOG);
    let want = search_doc(sc, set, strategy);
    if opts.resume {
        let text = std::fs::read_to_string(&doc_path).map_err(|e| {
            Error::io(
                &doc_path,
                format!("cannot read: {e} (--resume needs the directory of an earlier search)"),
            )
        })?;
        let have: Value = serde_json::from_str(&text)
            .map_err(|e| Error::io(&doc_path, format!("not a search.json: {e}")))?;
        if have["version"] != json!(SEARCH_VERSION) {
            return Err(Error::Usage(format!(
                "--resume {}: the search there was written by an older swarmfield (its {EPISODES_LOG} records hold no control effort); start again with --force or a new --out",
                dir.display()
            )));
        }
        let have_backend = have["backend"].as_str().map(str::to_string);
        let have = json!({"settings": have["settings"], "strategy": have["strategy"]});
        if files::normalise(&have) != want {
            return Err(Error::Usage(format!(
                "--resume {}: the search there has other settings or another strategy; use the same flags or a new --out",
                dir.display()
            )));
        }
        let records = if log_path.exists() {
            read_log(&log_path)?
        } else {
            Vec::new()
        };
        let backend = crate::tune::sweep::resumed_backend(
            dir,
            have_backend.as_deref().unwrap_or(""),
            backend_now,
            !records.is_empty(),
            opts.force_backend,
        )?;
        return Ok((records, backend));
    }
    let held = [CANDIDATES_CSV, SEARCH_JSON, EPISODES_LOG]
        .iter()
        .any(|f| dir.join(f).exists());
    if held && !opts.force {
        return Err(Error::Usage(format!(
            "{} already holds a sweep; continue it with --resume, overwrite it with --force, or choose another --out",
            dir.display()
        )));
    }
    // The old log and document go first, so a kill before the new ones are written leaves no
    // search there rather than the old episodes under the new settings.
    for f in [
        EPISODES_LOG,
        SEARCH_JSON,
        CANDIDATES_CSV,
        files::BEST_TOML,
        ROUNDS_CSV,
        GENERATIONS_CSV,
    ] {
        let _ = std::fs::remove_file(dir.join(f));
    }
    files::write_file(&dir.join(FIELDS_JSON), fields_text)?;
    write_search_json(dir, &started_doc(sc, set, strategy, backend_now))?;
    crate::output::rundir::Appender::create(&log_path)?;
    Ok((Vec::new(), backend_now.to_string()))
}

/// Runs (or resumes) a search of `sc` with `ev`.
pub fn search(
    sc: &Scenario,
    set: &SweepSettings,
    strategy: &Strategy,
    opts: &SearchOptions,
    ev: &mut dyn Evaluator,
) -> Result<SearchReport> {
    check_settings(set)?;
    check_strategy(set, strategy)?;
    set.sampler.check_box(sc).map_err(Error::Usage)?;
    let fields = sweep_fields(sc, set)?;
    let fields_text = files::fields_json(&set.field_spec, set.seed, &fields);
    let mut replay = Vec::new();
    let mut log = None;
    let mut backend = ev.name();
    if let Some(dir) = &opts.out {
        (replay, backend) = prepare(dir, sc, set, strategy, opts, &fields_text, &backend)?;
        // Drop a torn record, then append (the log is created when a kill came before it).
        log = Some(crate::output::rundir::Appender::resume(
            &dir.join(EPISODES_LOG),
            (replay.len() * RECORD) as u64,
        )?);
    }
    let budget = budget_episodes(set, strategy);
    opts.progress.add_length(budget);
    let chunk_episodes = ev.chunk_episodes().max(1);
    let t0 = Instant::now();
    let mut runner = Runner {
        sc,
        fields: &fields,
        ev,
        replay,
        cursor: 0,
        log,
        opts,
        chunk_episodes,
        calls: 0,
        flown: 0,
        uav_steps: 0,
        n_uavs: sc.n() as u64,
    };
    let mut report = SearchReport {
        backend,
        strategy: *strategy,
        stats: Vec::new(),
        best: None,
        rounds: Vec::new(),
        generations: Vec::new(),
        budget_episodes: budget,
        episodes_run: 0,
        uav_steps_run: 0,
        complete: false,
        wall_s: 0.0,
    };
    let outcome = match *strategy {
        Strategy::Halving { eta, first_block } => {
            halving(&mut runner, set, eta, first_block, &mut report)
        }
        Strategy::Cmaes { population, sigma0 } => {
            cmaes(&mut runner, set, population, sigma0, &mut report)
        }
    };
    opts.progress.finish();
    report.episodes_run = runner.flown;
    report.uav_steps_run = runner.uav_steps;
    report.wall_s = t0.elapsed().as_secs_f64();
    match outcome {
        Ok(()) => report.complete = true,
        Err(Error::Interrupted(_)) => return Ok(report),
        Err(e) => return Err(e),
    }
    if let Some(dir) = &opts.out {
        write_files(dir, sc, set, &report)?;
    }
    Ok(report)
}

/// The strategies' own input checks (one line, exit 2).
pub fn check_strategy(set: &SweepSettings, strategy: &Strategy) -> Result<()> {
    match *strategy {
        Strategy::Halving { eta, first_block } => {
            if eta < 2 {
                return Err(Error::Usage(format!(
                    "--eta {eta}: successive halving keeps 1/eta per round; give eta >= 2"
                )));
            }
            if first_block == 0 || first_block > set.fields {
                return Err(Error::Usage(format!(
                    "--first-block {first_block}: give 1 to --fields ({})",
                    set.fields
                )));
            }
        }
        Strategy::Cmaes { population, sigma0 } => {
            let lambda = Strategy::cmaes_population(population, set.sampler.dims().len());
            if lambda < 2 {
                return Err(Error::Usage(format!(
                    "--population {population}: CMA-ES needs at least 2 candidates per generation"
                )));
            }
            if set.candidates < lambda as u64 {
                return Err(Error::Usage(format!(
                    "--candidates {} is smaller than one CMA-ES generation ({lambda}); give at least {lambda}",
                    set.candidates
                )));
            }
            if !(sigma0.is_finite() && sigma0 > 0.0 && sigma0 <= 1.0) {
                return Err(Error::Usage(format!(
                    "--sigma0 {sigma0}: give the initial step in unit coordinates of the box, in (0, 1]"
                )));
            }
            if !set.sampler.include.is_empty() || set.sampler.reject_r1.is_some() {
                return Err(Error::Usage(
                    "--strategy cmaes draws its own candidates: --include and --reject-r1 are for random search and halving".into(),
                ));
            }
        }
    }
    Ok(())
}

fn stats_of(
    c: &Candidate,
    results: &[EpisodeResult],
    n: usize,
    set: &SweepSettings,
) -> CandidateStats {
    CandidateStats::from_results(c, results, n, set.c1, set.c2)
}

fn halving(
    run: &mut Runner<'_>,
    set: &SweepSettings,
    eta: u32,
    first_block: u64,
    report: &mut SearchReport,
) -> Result<()> {
    let mut stream = set
        .sampler
        .candidates(set.seed, set.candidates)
        .map_err(|e| Error::Usage(e.to_string()))?;
    let cands = stream
        .take(set.candidates)
        .map_err(|e| Error::Usage(e.to_string()))?;
    let n_uavs = run.sc.n();
    // Per candidate (by index), its results on fields 0..seen.
    let mut results: Vec<Vec<EpisodeResult>> = vec![Vec::new(); cands.len()];
    let mut alive: Vec<usize> = (0..cands.len()).collect();
    let plan = halving_plan(set.candidates, set.fields, eta, first_block);
    for (r, round) in plan.iter().enumerate() {
        debug_assert_eq!(alive.len() as u64, round.candidates);
        let flying: Vec<Candidate> = alive.iter().map(|&i| cands[i]).collect();
        let got = run.eval(&flying, round.block.clone())?;
        let k = (round.block.end - round.block.start) as usize;
        for (q, &i) in alive.iter().enumerate() {
            results[i].extend_from_slice(&got[q * k..(q + 1) * k]);
        }
        let stats: Vec<CandidateStats> = alive
            .iter()
            .map(|&i| stats_of(&cands[i], &results[i], n_uavs, set))
            .collect();
        let order = ranking(&stats);
        let ranked: Vec<usize> = order.iter().map(|&q| alive[q]).collect();
        let last = r + 1 == plan.len();
        let keep = if last {
            0
        } else {
            plan[r + 1].candidates as usize
        };
        report.rounds.push(Round {
            block: round.block.clone(),
            ranked: ranked.iter().map(|&i| cands[i].id).collect(),
            survivors: ranked[..keep].iter().map(|&i| cands[i].id).collect(),
        });
        if last {
            report.best = ranked.first().copied();
        }
        alive = ranked[..keep].to_vec();
        alive.sort_unstable();
    }
    report.stats = cands
        .iter()
        .zip(&results)
        .map(|(c, r)| stats_of(c, r, n_uavs, set))
        .collect();
    Ok(())
}

fn cmaes(
    run: &mut Runner<'_>,
    set: &SweepSettings,
    population: usize,
    sigma0: f64,
    report: &mut SearchReport,
) -> Result<()> {
    let stream = set
        .sampler
        .candidates(set.seed, set.candidates)
        .map_err(|e| Error::Usage(e.to_string()))?;
    let dims: Vec<ParamRange> = stream.dims().to_vec();
    let lambda = Strategy::cmaes_population(population, dims.len());
    let generations = set.candidates / lambda as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(set.seed);
    rng.set_stream(CMAES_STREAM);
    let mut es = Cmaes::new(&vec![0.5; dims.len()], sigma0, lambda, rng);
    let n_uavs = run.sc.n();
    let all = 0..set.fields;
    let mut best: Option<usize> = None;
    for g in 0..generations {
        let sigma = es.sigma;
        let mean: Vec<f64> = es
            .mean
            .iter()
            .zip(&dims)
            .map(|(&u, p)| p.at(u.clamp(0.0, 1.0)))
            .collect();
        // Projection onto the box; `at` maps [0, 1) into [lo, hi).
        let xs: Vec<Vec<f64>> = es
            .ask()
            .into_iter()
            .map(|x| {
                x.into_iter()
                    .map(|u| u.clamp(0.0, 1.0 - f64::EPSILON))
                    .collect()
            })
            .collect();
        let cands: Vec<Candidate> = xs
            .iter()
            .enumerate()
            .map(|(k, u)| {
                let (weights, settings) = stream.point(u);
                Candidate {
                    id: g * lambda as u64 + k as u64,
                    weights,
                    settings,
                }
            })
            .collect();
        let got = run.eval(&cands, all.clone())?;
        let k = set.fields as usize;
        let stats: Vec<CandidateStats> = cands
            .iter()
            .enumerate()
            .map(|(q, c)| stats_of(c, &got[q * k..(q + 1) * k], n_uavs, set))
            .collect();
        let order = ranking(&stats);
        es.tell(&xs, &order);
        let first = report.stats.len();
        report.stats.extend(stats);
        let gen_best = first + order[0];
        best = Some(match best {
            Some(b)
                if crate::tune::score::rank_cmp(&report.stats[b], &report.stats[gen_best])
                    != std::cmp::Ordering::Greater =>
            {
                b
            }
            _ => gen_best,
        });
        report.generations.push(Generation {
            sigma,
            mean,
            best: report.stats[gen_best].id,
            best_so_far: report.stats[best.expect("set")].id,
        });
    }
    report.best = best;
    Ok(())
}

/// The files of a finished search: `candidates.csv`, `best.toml`, `rounds.csv` or
/// `generations.csv`, `search.json`.
fn write_files(dir: &Path, sc: &Scenario, set: &SweepSettings, r: &SearchReport) -> Result<()> {
    let header = files::csv_header(&set.sampler.setting_keys());
    let mut w = files::CsvWriter::create_with(&dir.join(CANDIDATES_CSV), &header)?;
    for s in &r.stats {
        w.line(&files::csv_row(s))?;
    }
    w.flush()?;
    if let Some(b) = r.best {
        let scope = match r.strategy {
            Strategy::Halving { .. } => "halving: first of the last round",
            Strategy::Cmaes { .. } => "cmaes: best of all generations",
        };
        files::write_best(dir, &r.stats[b], set, scope)?;
    }
    let ids = |v: &[u64]| v.iter().map(u64::to_string).collect::<Vec<_>>().join(" ");
    match r.strategy {
        Strategy::Halving { .. } => {
            let mut t = String::from(
                "round,first_field,end_field,candidates,survivors,ranked_ids,survivor_ids\n",
            );
            for (q, x) in r.rounds.iter().enumerate() {
                t += &format!(
                    "{},{},{},{},{},{},{}\n",
                    q + 1,
                    x.block.start,
                    x.block.end,
                    x.ranked.len(),
                    x.survivors.len(),
                    ids(&x.ranked),
                    ids(&x.survivors)
                );
            }
            files::write_file(&dir.join(ROUNDS_CSV), &t)?;
        }
        Strategy::Cmaes { .. } => {
            let dims = set.sampler.dims();
            let mut t = String::from("generation,sigma");
            for p in &dims {
                t += &format!(",mean_{}", p.key);
            }
            t += ",best_id,best_so_far_id\n";
            for (g, x) in r.generations.iter().enumerate() {
                t += &format!("{g},{}", x.sigma);
                for m in &x.mean {
                    t += &format!(",{m}");
                }
                t += &format!(",{},{}\n", x.best, x.best_so_far);
            }
            files::write_file(&dir.join(GENERATIONS_CSV), &t)?;
        }
    }
    let doc = SearchDoc {
        best: Some(r.best.map(|b| SearchBestDoc::new(&r.stats[b]))),
        budget_episodes: Some(r.budget_episodes),
        candidates_evaluated: Some(r.stats.len() as u64),
        complete: true,
        ..started_doc(sc, set, &r.strategy, &r.backend)
    };
    write_search_json(dir, &doc)
}
