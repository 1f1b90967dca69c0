//! The one run loop. A [`Strategy`] says what to fly next ([`Strategy::ask`]) and takes the
//! results ([`Strategy::tell`]); [`drive`] flies each batch through an [`Exec`], which owns the
//! chunking into evaluator calls, the stop flag (checked between calls and, for a job beyond a
//! call, within it), the progress count, the time and the episode and UAV-step counters. A
//! [`Journal`] sees every call's results as they return (the search's episode log) and can
//! replay results an earlier run recorded. Random search, successive halving, CMA-ES and the
//! robustness grid are strategies; none of them touches the filesystem (their stores, in
//! `output`, do).

use crate::error::{Error, Result};
use crate::progress::ProgressSink;
use crate::scenario::fields::Field;
use crate::scenario::Scenario;
use crate::tune::evaluate::{evaluate_until, Candidate, EpisodeResult, Evaluator, Job};
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How a run is driven (nothing here changes its results).
#[derive(Clone, Default, Debug)]
pub struct Control {
    /// Receives the episodes as they finish.
    pub progress: ProgressSink,
    /// Set to stop after the current evaluator call (the CLI's Ctrl-C handler).
    pub stop: Arc<AtomicBool>,
    /// Candidates per evaluator call at most (default: the backend's
    /// [`Evaluator::chunk_episodes`] over the episodes of one candidate).
    pub chunk: Option<u64>,
    /// Stop after this many evaluator calls of this run (a library hook that simulates an
    /// interruption).
    pub max_calls: Option<u64>,
}

/// What to fly next: candidates of one scenario on a block of the strategy's fields.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Index of the scenario ([`Strategy::scenario`]).
    pub scenario: usize,
    pub candidates: Vec<Candidate>,
    /// Indices into [`Strategy::fields`].
    pub fields: Range<usize>,
    /// Candidates per evaluator call, `None` for [`Exec::per_call`] of the batch's fields; each
    /// call's results reach the [`Journal`] before the next call.
    pub per_call: Option<usize>,
}

/// A search or study as ask/tell: the executor flies what it asks and tells it the results.
pub trait Strategy {
    /// The scenario of batches that name index `i`.
    fn scenario(&self, i: usize) -> &Scenario;
    /// The fields batches index into.
    fn fields(&self) -> &[Field];
    /// The next batch, `None` when the run is complete.
    fn ask(&mut self) -> Result<Option<Batch>>;
    /// The results of `batch`, candidate-major (`results[c * fields + f]`).
    fn tell(&mut self, batch: Batch, results: Vec<EpisodeResult>) -> Result<()>;
}

/// Sees each evaluator call's results as it returns (to make them durable before the next
/// call), and may hand back results an earlier run recorded instead of flying them again.
pub trait Journal {
    /// Results of the first whole candidates of `cands` on `fields` that the journal holds,
    /// candidate-major (a resumed run replays them); empty by default.
    fn replay(&mut self, cands: &[Candidate], fields: Range<usize>) -> Result<Vec<EpisodeResult>> {
        let _ = (cands, fields);
        Ok(Vec::new())
    }
    /// Results of one call, candidate-major.
    fn record(
        &mut self,
        cands: &[Candidate],
        fields: Range<usize>,
        results: &[EpisodeResult],
    ) -> Result<()> {
        let _ = (cands, fields, results);
        Ok(())
    }
}

/// A journal that keeps nothing.
impl Journal for () {}

/// Flies jobs through an evaluator in chunks, counting what it flew.
pub struct Exec<'a> {
    ev: &'a mut dyn Evaluator,
    ctl: &'a Control,
    calls: u64,
    /// Episodes and UAV-steps flown (not replayed) so far.
    pub episodes: u64,
    pub uav_steps: u64,
    started: Instant,
}

impl<'a> Exec<'a> {
    pub fn new(ev: &'a mut dyn Evaluator, ctl: &'a Control) -> Self {
        Self {
            ev,
            ctl,
            calls: 0,
            episodes: 0,
            uav_steps: 0,
            started: Instant::now(),
        }
    }

    /// The backend's name.
    pub fn backend(&self) -> String {
        self.ev.name()
    }

    /// Candidates per call for candidates of `episodes` episodes each.
    pub fn per_call(&self, episodes: u64) -> u64 {
        self.ctl
            .chunk
            .unwrap_or_else(|| self.ev.chunk_episodes() / episodes.max(1))
            .max(1)
    }

    /// Whether the run should stop before its next call (the stop flag, or the call limit).
    pub fn stopping(&self) -> bool {
        self.ctl.stop.load(Ordering::SeqCst) || self.ctl.max_calls.is_some_and(|m| self.calls >= m)
    }

    /// The progress sink (for episodes a journal replays).
    pub fn progress(&self) -> &ProgressSink {
        &self.ctl.progress
    }

    /// Seconds since the executor was made.
    pub fn wall_s(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// One call: every episode of `job`, in calls of the backend's size with the stop flag
    /// checked between them ([`evaluate_until`]); `Interrupted` when it was raised.
    pub fn call(&mut self, job: &Job<'_>) -> Result<Vec<EpisodeResult>> {
        let bar = &self.ctl.progress;
        let results = evaluate_until(self.ev, job, &self.ctl.stop, &|n| bar.inc(n))?;
        self.calls += 1;
        self.episodes += job.episodes();
        let steps: u64 = results.iter().map(|r| r.steps as u64).sum();
        self.uav_steps += steps * job.scenario.n() as u64;
        Ok(results)
    }
}

/// Flies `s` until it asks nothing more (`Ok(true)`) or the run is stopped between calls
/// (`Ok(false)`; what was told stays told, the batch in flight is dropped).
pub fn drive(s: &mut dyn Strategy, exec: &mut Exec<'_>, journal: &mut dyn Journal) -> Result<bool> {
    while let Some(batch) = s.ask()? {
        let k = batch.fields.len();
        let mut results = journal.replay(&batch.candidates, batch.fields.clone())?;
        let replayed = results.len() / k.max(1);
        exec.progress().inc(results.len() as u64);
        let per = batch
            .per_call
            .unwrap_or_else(|| exec.per_call(k as u64) as usize)
            .max(1);
        let sc = s.scenario(batch.scenario);
        let fields = &s.fields()[batch.fields.clone()];
        for cands in batch.candidates[replayed..].chunks(per) {
            if exec.stopping() {
                return Ok(false);
            }
            let job = Job {
                scenario: sc,
                candidates: cands,
                fields,
            };
            let got = match exec.call(&job) {
                Ok(r) => r,
                // A backend that honours the stop flag itself (the GPU) ends the call early:
                // its candidates stay unfinished, as if stopped before it.
                Err(Error::Interrupted(_)) => return Ok(false),
                Err(e) => return Err(e),
            };
            journal.record(cands, batch.fields.clone(), &got)?;
            results.extend(got);
        }
        s.tell(batch, results)?;
    }
    Ok(true)
}

/// Every candidate of `cands` on every field of `fields`, candidate-major, in the executor's
/// calls; `Interrupted` when stopped before the end.
pub fn fly_all(
    exec: &mut Exec<'_>,
    sc: &Scenario,
    cands: &[Candidate],
    fields: &[Field],
) -> Result<Vec<EpisodeResult>> {
    struct All<'a> {
        sc: &'a Scenario,
        fields: &'a [Field],
        batch: Option<Batch>,
        results: Option<Vec<EpisodeResult>>,
    }
    impl Strategy for All<'_> {
        fn scenario(&self, _: usize) -> &Scenario {
            self.sc
        }
        fn fields(&self) -> &[Field] {
            self.fields
        }
        fn ask(&mut self) -> Result<Option<Batch>> {
            Ok(self.batch.take())
        }
        fn tell(&mut self, _: Batch, results: Vec<EpisodeResult>) -> Result<()> {
            self.results = Some(results);
            Ok(())
        }
    }
    let mut all = All {
        sc,
        fields,
        batch: Some(Batch {
            scenario: 0,
            candidates: cands.to_vec(),
            fields: 0..fields.len(),
            per_call: None,
        }),
        results: None,
    };
    if !drive(&mut all, exec, &mut ())? {
        return Err(Error::Interrupted("stopped between evaluator calls".into()));
    }
    Ok(all.results.unwrap_or_default())
}
