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
//! Both are ask/tell strategies of the executor ([`crate::tune::exec`]). Resume: the store
//! ([`SearchStore`]; the run directory's appends every flown episode to `episodes.bin`, a
//! [`LogRecord`] each, as its call returns) replays the episodes it holds; a resumed run replays
//! the strategy from the start, taking those episodes instead of flying them, and the strategy
//! is a function of the results, so it makes the same decisions and writes the same files.
//! Neither strategy shards (each round or generation depends on the previous one): `--shard` is
//! refused.

use crate::error::{Error, Result};
use crate::scenario::fields::Field;
use crate::scenario::Scenario;
use crate::tune::cmaes::{default_lambda, Cmaes};
use crate::tune::evaluate::{Candidate, EpisodeResult, Evaluator};
use crate::tune::exec::{self, drive, Batch, Control, Exec, Journal};
use crate::tune::sampler::{CandidateStream, ParamRange};
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::settings::SweepSettings;
use crate::tune::sweep::{check_settings, sweep_fields};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::ops::Range;

/// ChaCha stream of the CMA-ES normal draws (next to the sampler's streams).
const CMAES_STREAM: u64 = (1 << 33) + 2;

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

/// How to run a search (what does not change its results): progress, stop flag, candidates
/// per evaluator call and the call limit.
pub type SearchOptions = Control;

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

/// One flown episode as a store records it (`episodes.bin`: these records back to back).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LogRecord {
    pub id: u32,
    pub field: u32,
    pub result: EpisodeResult,
}
pub const RECORD: usize = std::mem::size_of::<LogRecord>();
const _: () = assert!(RECORD == 56);

/// Where a search keeps its episodes and, once complete, its results (the run directory
/// implements it; `()` keeps nothing). Its [`Journal`] records every call's episodes and
/// replays those of an earlier part.
pub trait SearchStore {
    /// Opens the store for this search (fresh, or the same search to resume) and returns the
    /// backend to record.
    fn begin(
        &mut self,
        sc: &Scenario,
        set: &SweepSettings,
        strategy: &Strategy,
        fields: &[Field],
        backend: &str,
    ) -> Result<String>;
    /// The journal the executor hands every call's episodes to.
    fn journal(&mut self) -> &mut dyn Journal;
    /// The results of a complete search.
    fn end(&mut self, sc: &Scenario, set: &SweepSettings, report: &SearchReport) -> Result<()>;
}

/// A search kept in memory only.
impl SearchStore for () {
    fn begin(
        &mut self,
        _: &Scenario,
        _: &SweepSettings,
        _: &Strategy,
        _: &[Field],
        backend: &str,
    ) -> Result<String> {
        Ok(backend.to_string())
    }
    fn journal(&mut self) -> &mut dyn Journal {
        self
    }
    fn end(&mut self, _: &Scenario, _: &SweepSettings, _: &SearchReport) -> Result<()> {
        Ok(())
    }
}

/// Runs (or resumes, from what `store` holds) a search of `sc` with `ev`.
pub fn search(
    sc: &Scenario,
    set: &SweepSettings,
    strategy: &Strategy,
    opts: &SearchOptions,
    ev: &mut dyn Evaluator,
    store: &mut dyn SearchStore,
) -> Result<SearchReport> {
    check_settings(set)?;
    check_strategy(set, strategy)?;
    set.sampler.check_box(sc).map_err(Error::Usage)?;
    let fields = sweep_fields(sc, set)?;
    let backend = store.begin(sc, set, strategy, &fields, &ev.name())?;
    let budget = budget_episodes(set, strategy);
    opts.progress.add_length(budget);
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
    let mut exec = Exec::new(ev, opts);
    let usage = |e: crate::tune::sampler::SamplerError| Error::Usage(e.to_string());
    let stream = set
        .sampler
        .candidates(set.seed, set.candidates)
        .map_err(usage)?;
    let outcome = match *strategy {
        Strategy::Halving { eta, first_block } => {
            let mut stream = stream;
            let cands = stream.take(set.candidates).map_err(usage)?;
            let mut h = Halving {
                sc,
                set,
                fields: &fields,
                results: vec![Vec::new(); cands.len()],
                alive: (0..cands.len()).collect(),
                cands,
                plan: halving_plan(set.candidates, set.fields, eta, first_block),
                round: 0,
                report: &mut report,
            };
            drive(&mut h, &mut exec, store.journal())
        }
        Strategy::Cmaes { population, sigma0 } => {
            let dims: Vec<ParamRange> = stream.dims().to_vec();
            let lambda = Strategy::cmaes_population(population, dims.len());
            let mut rng = ChaCha8Rng::seed_from_u64(set.seed);
            rng.set_stream(CMAES_STREAM);
            let mut c = CmaesSearch {
                sc,
                set,
                fields: &fields,
                es: Cmaes::new(&vec![0.5; dims.len()], sigma0, lambda, rng),
                dims,
                stream,
                lambda,
                generations: set.candidates / lambda as u64,
                generation: 0,
                pending: None,
                best: None,
                report: &mut report,
            };
            drive(&mut c, &mut exec, store.journal())
        }
    };
    opts.progress.finish();
    report.episodes_run = exec.episodes;
    report.uav_steps_run = exec.uav_steps;
    report.wall_s = exec.wall_s();
    report.complete = outcome?;
    if report.complete {
        store.end(sc, set, &report)?;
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

/// Successive halving as ask/tell: one batch per round.
struct Halving<'a> {
    sc: &'a Scenario,
    set: &'a SweepSettings,
    fields: &'a [Field],
    cands: Vec<Candidate>,
    /// Per candidate (by index), its results on the fields of the rounds it flew.
    results: Vec<Vec<EpisodeResult>>,
    /// Indices of the candidates of the next round, ascending.
    alive: Vec<usize>,
    plan: Vec<PlannedRound>,
    round: usize,
    report: &'a mut SearchReport,
}

impl exec::Strategy for Halving<'_> {
    fn scenario(&self, _: usize) -> &Scenario {
        self.sc
    }
    fn fields(&self) -> &[Field] {
        self.fields
    }
    fn ask(&mut self) -> Result<Option<Batch>> {
        let Some(round) = self.plan.get(self.round) else {
            return Ok(None);
        };
        debug_assert_eq!(self.alive.len() as u64, round.candidates);
        Ok(Some(Batch {
            scenario: 0,
            candidates: self.alive.iter().map(|&i| self.cands[i]).collect(),
            fields: round.block.start as usize..round.block.end as usize,
            per_call: None,
        }))
    }
    fn tell(&mut self, batch: Batch, got: Vec<EpisodeResult>) -> Result<()> {
        let n_uavs = self.sc.n();
        let set = self.set;
        let k = batch.fields.len();
        for (q, &i) in self.alive.iter().enumerate() {
            self.results[i].extend_from_slice(&got[q * k..(q + 1) * k]);
        }
        let stats: Vec<CandidateStats> = self
            .alive
            .iter()
            .map(|&i| stats_of(&self.cands[i], &self.results[i], n_uavs, set))
            .collect();
        let order = ranking(&stats);
        let ranked: Vec<usize> = order.iter().map(|&q| self.alive[q]).collect();
        let r = self.round;
        let last = r + 1 == self.plan.len();
        let keep = if last {
            0
        } else {
            self.plan[r + 1].candidates as usize
        };
        self.report.rounds.push(Round {
            block: self.plan[r].block.clone(),
            ranked: ranked.iter().map(|&i| self.cands[i].id).collect(),
            survivors: ranked[..keep].iter().map(|&i| self.cands[i].id).collect(),
        });
        if last {
            self.report.best = ranked.first().copied();
            self.report.stats = self
                .cands
                .iter()
                .zip(&self.results)
                .map(|(c, r)| stats_of(c, r, n_uavs, set))
                .collect();
        }
        self.alive = ranked[..keep].to_vec();
        self.alive.sort_unstable();
        self.round += 1;
        Ok(())
    }
}

/// CMA-ES as ask/tell: one batch per generation.
struct CmaesSearch<'a> {
    sc: &'a Scenario,
    set: &'a SweepSettings,
    fields: &'a [Field],
    es: Cmaes,
    dims: Vec<ParamRange>,
    stream: CandidateStream,
    lambda: usize,
    generations: u64,
    generation: u64,
    /// The generation asked: its unit points, and the step size and mean it was drawn with.
    pending: Option<(Vec<Vec<f64>>, f64, Vec<f64>)>,
    best: Option<usize>,
    report: &'a mut SearchReport,
}

impl exec::Strategy for CmaesSearch<'_> {
    fn scenario(&self, _: usize) -> &Scenario {
        self.sc
    }
    fn fields(&self) -> &[Field] {
        self.fields
    }
    fn ask(&mut self) -> Result<Option<Batch>> {
        if self.generation >= self.generations {
            return Ok(None);
        }
        let g = self.generation;
        let sigma = self.es.sigma;
        let mean: Vec<f64> = self
            .es
            .mean
            .iter()
            .zip(&self.dims)
            .map(|(&u, p)| p.at(u.clamp(0.0, 1.0)))
            .collect();
        // Projection onto the box; `at` maps [0, 1) into [lo, hi).
        let xs: Vec<Vec<f64>> = self
            .es
            .ask()
            .into_iter()
            .map(|x| {
                x.into_iter()
                    .map(|u| u.clamp(0.0, 1.0 - f64::EPSILON))
                    .collect()
            })
            .collect();
        let lambda = self.lambda as u64;
        let candidates: Vec<Candidate> = xs
            .iter()
            .enumerate()
            .map(|(k, u)| {
                let (weights, settings) = self.stream.point(u);
                Candidate {
                    id: g * lambda + k as u64,
                    weights,
                    settings,
                }
            })
            .collect();
        self.pending = Some((xs, sigma, mean));
        Ok(Some(Batch {
            scenario: 0,
            candidates,
            fields: 0..self.fields.len(),
            per_call: None,
        }))
    }
    fn tell(&mut self, batch: Batch, got: Vec<EpisodeResult>) -> Result<()> {
        let (xs, sigma, mean) = self.pending.take().expect("tell follows ask");
        let n_uavs = self.sc.n();
        let k = self.fields.len();
        let stats: Vec<CandidateStats> = batch
            .candidates
            .iter()
            .enumerate()
            .map(|(q, c)| stats_of(c, &got[q * k..(q + 1) * k], n_uavs, self.set))
            .collect();
        let order = ranking(&stats);
        self.es.tell(&xs, &order);
        let report = &mut *self.report;
        let first = report.stats.len();
        report.stats.extend(stats);
        let gen_best = first + order[0];
        let best = match self.best {
            Some(b)
                if crate::tune::score::rank_cmp(&report.stats[b], &report.stats[gen_best])
                    != std::cmp::Ordering::Greater =>
            {
                b
            }
            _ => gen_best,
        };
        self.best = Some(best);
        report.best = Some(best);
        report.generations.push(Generation {
            sigma,
            mean,
            best: report.stats[gen_best].id,
            best_so_far: report.stats[best].id,
        });
        self.generation += 1;
        Ok(())
    }
}
