//! The CPU backend: every episode of a [`Job`] on a rayon pool, each by the core f32 step
//! ([`run_episode`](crate::sim::run_episode) with the [`Lean`] observer, i.e. exactly
//! [`episode_f32`]), either one episode at a time (scalar) or in SIMD lanes
//! ([`crate::sim::lanes`], the default: the widest instruction set the CPU runs, or the one
//! `SWARMFIELD_CPU_ISA` names), with the same results bit for bit.
//!
//! Fast the plain way: per-candidate `Params` and per-field obstacles are converted once per job,
//! each rayon task reuses one [`Scratch`] (no allocation in the step loop), episodes stop at
//! arrival / collision / trap / timeout, and the distance table of a step is shared by the
//! collision judge and the law. Results land in their own slot (`c * fields + f`), so the output
//! does not depend on the thread count or on scheduling.
//!
//! [`episode_f32`]: crate::tune::evaluate::episode_f32

use crate::control::{Builtin, Controller};
use crate::error::{Error, Result};
use crate::model::{Formation, Movement, Obstacle, Params};
use crate::real::V2;
use crate::sim::lanes::{self, LaneController, LaneEpisode, LaneIsa, LaneJob, Occupancy};
use crate::sim::{run_episode_controlled, Episode, EpisodeSummary, EulerStepper, Lean, Scratch};
use crate::tune::evaluate::{summary_to_result, EpisodeResult, Evaluator, Job};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// A job converted to f32 once: what every episode reads.
pub struct PreparedJob {
    /// Per candidate, in job order.
    pub params: Vec<Params<f32>>,
    /// All fields' obstacles back to back; field `f` is `obstacles[offsets[f]..offsets[f + 1]]`.
    pub obstacles: Vec<Obstacle<f32>>,
    pub offsets: Vec<usize>,
    /// Each field's noise key (its index, docs/model.md 9.1).
    pub field_keys: Vec<u32>,
    /// Per field, how its obstacles move (empty when they stand still).
    pub movements: Vec<Movement<f32>>,
    pub formation: Formation<f32>,
    pub x0: Vec<V2<f32>>,
    pub v0: Vec<V2<f32>>,
    pub max_steps: u32,
    pub trap_steps: u32,
    /// Raised: no further episode is started (those in flight finish); see
    /// [`CpuEvaluator::with_cancel`].
    pub cancel: Option<Arc<AtomicBool>>,
}

impl PreparedJob {
    pub fn new(job: &Job<'_>) -> Self {
        let sc = job.scenario;
        let params = job.candidates.iter().map(|c| c.params(sc)).collect();
        let mut obstacles = Vec::new();
        let mut offsets = vec![0];
        let mut movements = Vec::with_capacity(job.fields.len());
        for f in job.fields {
            obstacles.extend(f.centers.iter().map(|&p| Obstacle::of(p, f.radius)));
            offsets.push(obstacles.len());
            movements.push(f.movement());
        }
        Self {
            params,
            obstacles,
            offsets,
            field_keys: job.fields.iter().map(|f| f.index as u32).collect(),
            movements,
            formation: sc.formation(),
            x0: sc.x0(),
            v0: sc.v0(),
            max_steps: sc.max_steps(),
            trap_steps: sc.trap_steps(),
            cancel: None,
        }
    }

    /// Whether the cancel flag is raised.
    fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }

    pub fn fields(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Candidate `c` (job order) on field `f`.
    #[inline]
    pub fn episode(&self, c: usize, f: usize, scratch: &mut Scratch<f32>) -> EpisodeResult {
        summary_to_result(&self.summary(c, f, scratch))
    }

    /// The scalar runner's summary of candidate `c` on field `f` (what [`Self::episode`] packs).
    pub fn summary(&self, c: usize, f: usize, scratch: &mut Scratch<f32>) -> EpisodeSummary {
        self.summary_by(&Builtin, c, f, scratch)
    }

    /// [`Self::summary`] flown by `law`.
    fn summary_by<C: Controller<f32>>(
        &self,
        law: &C,
        c: usize,
        f: usize,
        scratch: &mut Scratch<f32>,
    ) -> EpisodeSummary {
        let mut params = self.params[c];
        params.disturbance.field = self.field_keys[f];
        let ep = Episode {
            params: &params,
            formation: &self.formation,
            obstacles: &self.obstacles[self.offsets[f]..self.offsets[f + 1]],
            x0: &self.x0,
            v0: &self.v0,
            max_steps: self.max_steps,
            trap_steps: self.trap_steps,
        };
        run_episode_controlled(
            law,
            &ep,
            &self.movements[f],
            scratch,
            &mut Lean,
            &mut EulerStepper,
        )
    }

    /// Whether every field has the same number of obstacles (what the lane runner needs).
    pub fn lanes_fit(&self) -> bool {
        let n0 = self.offsets[1] - self.offsets[0];
        self.offsets.windows(2).all(|w| w[1] - w[0] == n0)
    }

    /// Each candidate's lane class: candidates of one class may share a lane group
    /// ([`lanes::same_lane_class`]); classes are numbered in order of first appearance.
    fn lane_classes(&self) -> Vec<usize> {
        let mut reps: Vec<&Params<f32>> = Vec::new();
        self.params
            .iter()
            .map(
                |p| match reps.iter().position(|r| lanes::same_lane_class(r, p)) {
                    Some(k) => k,
                    None => {
                        reps.push(p);
                        reps.len() - 1
                    }
                },
            )
            .collect()
    }

    /// [`PreparedJob::fly_into`] in `isa`'s SIMD lanes: one lane group per rayon worker, each
    /// taking the job's next episode whenever one of its lanes is free; results land in their
    /// own slot, so they do not depend on the thread count, the lane count or the order in
    /// which the groups took the episodes. Needs [`PreparedJob::lanes_fit`] (else it flies
    /// the scalar way). Returns the lane occupancy.
    pub fn fly_lanes_into(
        &self,
        isa: LaneIsa,
        first: usize,
        out: &mut [EpisodeResult],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Occupancy {
        self.fly_lanes_into_by(&Builtin, isa, first, out, progress)
    }

    /// [`Self::fly_lanes_into`] flown by `law`.
    fn fly_lanes_into_by(
        &self,
        law: &dyn CpuLaw,
        isa: LaneIsa,
        first: usize,
        out: &mut [EpisodeResult],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Occupancy {
        if out.is_empty() {
            return Occupancy::default();
        }
        if !self.lanes_fit() {
            self.fly_into_by(law, first, out, progress);
            return Occupancy::default();
        }
        self.fly_lanes_by(law, isa, first, out, &|s| summary_to_result(&s), progress)
    }

    /// The lanes' flight of episodes `first..first + out.len()`, each summary mapped by `map`
    /// into its slot (needs [`PreparedJob::lanes_fit`]).
    pub fn fly_lanes_with<R: Send>(
        &self,
        isa: LaneIsa,
        first: usize,
        out: &mut [R],
        map: &(dyn Fn(EpisodeSummary) -> R + Sync),
        progress: &(dyn Fn(u64) + Sync),
    ) -> Occupancy {
        self.fly_lanes_by(&Builtin, isa, first, out, map, progress)
    }

    /// [`Self::fly_lanes_with`] flown by `law`.
    fn fly_lanes_by<R: Send>(
        &self,
        law: &dyn CpuLaw,
        isa: LaneIsa,
        first: usize,
        out: &mut [R],
        map: &(dyn Fn(EpisodeSummary) -> R + Sync),
        progress: &(dyn Fn(u64) + Sync),
    ) -> Occupancy {
        let k = self.fields();
        let job = LaneJob {
            formation: &self.formation,
            x0: &self.x0,
            v0: &self.v0,
            max_steps: self.max_steps,
            trap_steps: self.trap_steps,
        };
        let total = out.len();
        // By lane class (candidates whose switches differ fly in different groups), then
        // field-major: the lanes of a group mostly fly one field (different candidates), so
        // their UAVs meet the same obstacles and the lanes' branches agree.
        let class = self.lane_classes();
        let mut order: Vec<usize> = (0..total).collect();
        order.sort_by_key(|&q| (class[(first + q) / k], (first + q) % k, (first + q) / k));
        let results = Mutex::new(out);
        let occ = Mutex::new(Occupancy::default());
        let groups = rayon::current_num_threads().max(1);
        let mut start = 0;
        while start < total {
            let c0 = class[(first + order[start]) / k];
            let len = order[start..]
                .iter()
                .take_while(|&&q| class[(first + q) / k] == c0)
                .count();
            self.fly_lane_class(
                law,
                isa,
                &job,
                first,
                &order[start..start + len],
                &results,
                &occ,
                groups,
                map,
                progress,
            );
            start += len;
        }
        occ.into_inner().unwrap_or_else(|e| e.into_inner())
    }

    /// The episodes `first + q` for `q` in `order` (one lane class) in lane groups on
    /// `groups` rayon workers, each result into `results[q]`.
    #[allow(clippy::too_many_arguments)]
    fn fly_lane_class<R: Send>(
        &self,
        law: &dyn CpuLaw,
        isa: LaneIsa,
        job: &LaneJob<'_>,
        first: usize,
        order: &[usize],
        results: &Mutex<&mut [R]>,
        occ: &Mutex<Occupancy>,
        groups: usize,
        map: &(dyn Fn(EpisodeSummary) -> R + Sync),
        progress: &(dyn Fn(u64) + Sync),
    ) {
        let k = self.fields();
        let total = order.len();
        let next_q = AtomicUsize::new(0);
        rayon::scope(|sc| {
            for _ in 0..groups {
                sc.spawn(|_| {
                    let mut next = || {
                        if self.cancelled() {
                            return None;
                        }
                        let q = next_q.fetch_add(1, Ordering::Relaxed);
                        (q < total).then(|| {
                            let q = order[q];
                            let e = first + q;
                            let (c, f) = (e / k, e % k);
                            LaneEpisode {
                                slot: q,
                                params: &self.params[c],
                                obstacles: &self.obstacles[self.offsets[f]..self.offsets[f + 1]],
                                movement: &self.movements[f],
                                noise_field: self.field_keys[f],
                            }
                        })
                    };
                    let mut finished: Vec<(usize, R)> = Vec::new();
                    let mut done = |slot: usize, s: EpisodeSummary| {
                        finished.push((slot, map(s)));
                        progress(1);
                    };
                    let o = law.fly_lanes(isa, job, &mut next, &mut done);
                    let mut r = results.lock().unwrap_or_else(|e| e.into_inner());
                    for (slot, res) in finished {
                        r[slot] = res;
                    }
                    let mut t = occ.lock().unwrap_or_else(|e| e.into_inner());
                    t.used += o.used;
                    t.offered += o.offered;
                });
            }
        });
    }

    /// Flies episodes `first..first + out.len()` (candidate-major) into `out` on the current
    /// rayon pool, calling `progress(1)` per episode. Episodes are scheduled one by one (their
    /// lengths differ by 30x, so coarser blocks leave a core idle at the end of a job); each
    /// rayon task keeps one [`Scratch`].
    pub fn fly_into(
        &self,
        first: usize,
        out: &mut [EpisodeResult],
        progress: &(dyn Fn(u64) + Sync),
    ) {
        self.fly_into_by(&Builtin, first, out, progress)
    }

    /// [`Self::fly_into`] flown by `law`.
    fn fly_into_by(
        &self,
        law: &dyn CpuLaw,
        first: usize,
        out: &mut [EpisodeResult],
        progress: &(dyn Fn(u64) + Sync),
    ) {
        let k = self.fields();
        out.par_iter_mut()
            .enumerate()
            .for_each_init(Scratch::default, |scratch, (q, slot)| {
                if self.cancelled() {
                    return;
                }
                let e = first + q;
                *slot = summary_to_result(&law.summary(self, e / k, e % k, scratch));
                progress(1);
            });
    }
}

/// A law as the CPU evaluator flies it: one episode the scalar way, or episodes in lanes.
trait CpuLaw: Send + Sync {
    fn summary(
        &self,
        job: &PreparedJob,
        c: usize,
        f: usize,
        s: &mut Scratch<f32>,
    ) -> EpisodeSummary;
    fn fly_lanes<'a>(
        &self,
        isa: LaneIsa,
        job: &LaneJob<'a>,
        next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
        done: &mut dyn FnMut(usize, EpisodeSummary),
    ) -> Occupancy;
}

impl CpuLaw for Builtin {
    fn summary(
        &self,
        job: &PreparedJob,
        c: usize,
        f: usize,
        s: &mut Scratch<f32>,
    ) -> EpisodeSummary {
        job.summary_by(self, c, f, s)
    }
    fn fly_lanes<'a>(
        &self,
        isa: LaneIsa,
        job: &LaneJob<'a>,
        next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
        done: &mut dyn FnMut(usize, EpisodeSummary),
    ) -> Occupancy {
        // The built-in laws' lanes with the AVX2 kernels written out.
        lanes::fly(isa, job, next, done)
    }
}

/// A law of one's own ([`CpuEvaluator::with_controller`]).
struct Own<C>(C);

impl<C: LaneController + Send> CpuLaw for Own<C> {
    fn summary(
        &self,
        job: &PreparedJob,
        c: usize,
        f: usize,
        s: &mut Scratch<f32>,
    ) -> EpisodeSummary {
        job.summary_by(&self.0, c, f, s)
    }
    fn fly_lanes<'a>(
        &self,
        isa: LaneIsa,
        job: &LaneJob<'a>,
        next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
        done: &mut dyn FnMut(usize, EpisodeSummary),
    ) -> Occupancy {
        lanes::fly_controlled(&self.0, isa, job, next, done)
    }
}

/// The CPU evaluator: a rayon pool of `threads` workers (the global pool when not given),
/// flying in SIMD lanes of `isa` or, without one, one episode at a time, the law the
/// scenario names or one of one's own ([`CpuEvaluator::with_controller`]).
pub struct CpuEvaluator {
    law: Box<dyn CpuLaw>,
    pool: Option<rayon::ThreadPool>,
    isa: Option<LaneIsa>,
    occupancy: Occupancy,
    /// Episodes a lane evaluator flew one at a time (fields of unequal size).
    scalar_episodes: u64,
    /// Episodes a lane evaluator flew in lanes.
    lane_episodes: u64,
    cancel: Option<Arc<AtomicBool>>,
}

/// Environment variable forcing the CPU evaluator's instruction set: one of
/// [`LaneIsa::supported`]'s names (`avx512`, `avx2`, `sse2`, `neon`, `portable`) or `scalar`.
pub const ISA_ENV: &str = "SWARMFIELD_CPU_ISA";

/// The lane instruction set for the CPU evaluator: `SWARMFIELD_CPU_ISA` if set (`scalar`:
/// none), else the widest this CPU runs.
pub fn lane_isa_from_env() -> Result<Option<LaneIsa>> {
    match std::env::var(ISA_ENV) {
        Ok(v) if !v.trim().is_empty() => {
            let v = v.trim().to_ascii_lowercase();
            if v == "scalar" {
                return Ok(None);
            }
            LaneIsa::parse_supported(&v).map(Some).ok_or_else(|| {
                let names: Vec<&str> = LaneIsa::supported().iter().map(|i| i.name()).collect();
                Error::Usage(format!(
                    "{ISA_ENV}={v:?}: this CPU runs {} or scalar",
                    names.join(", ")
                ))
            })
        }
        _ => Ok(Some(LaneIsa::detect())),
    }
}

/// Most worker threads `--threads` accepts: 4 per available core, at most 256 (more only add
/// memory and scheduling cost; results never depend on the count).
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (4 * cores).clamp(1, 256)
}

/// Checks a `--threads` count: 1 to [`max_threads`].
pub fn check_threads(t: usize) -> std::result::Result<usize, String> {
    let most = max_threads();
    if t == 0 {
        Err("--threads must be at least 1".into())
    } else if t <= most {
        Ok(t)
    } else {
        Err(format!(
            "--threads {t} is out of range: give 1 to {most} (4 per core, at most 256)"
        ))
    }
}

impl CpuEvaluator {
    /// `threads = None`: rayon's global pool (all cores, or `RAYON_NUM_THREADS`). Flies in
    /// lanes as [`lane_isa_from_env`] says.
    pub fn new(threads: Option<usize>) -> Result<Self> {
        Self::with_isa(threads, lane_isa_from_env()?)
    }

    /// One episode at a time (`--backend cpu-scalar`).
    pub fn scalar(threads: Option<usize>) -> Result<Self> {
        Self::with_isa(threads, None)
    }

    /// In lanes of `isa` (`None`: scalar); `isa` must be one of [`LaneIsa::supported`].
    pub fn with_isa(threads: Option<usize>, isa: Option<LaneIsa>) -> Result<Self> {
        if let Some(t) = threads {
            check_threads(t).map_err(Error::Usage)?;
        }
        let pool = match threads {
            None => None,
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| Error::Backend(format!("cpu: cannot start {t} threads: {e}")))?,
            ),
        };
        Ok(Self {
            law: Box::new(Builtin),
            pool,
            isa,
            occupancy: Occupancy::default(),
            scalar_episodes: 0,
            lane_episodes: 0,
            cancel: None,
        })
    }

    /// The evaluator with a cancel flag (the CLI's Ctrl-C flag): once it is raised, a call
    /// starts no further episode and returns [`Error::Interrupted`] when those in flight have
    /// finished (its results are dropped, as if stopped before it), so a stop takes an
    /// episode's time, not a chunk's.
    pub fn with_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// The evaluator flying `law` in place of the law the scenario names: every episode of a
    /// job, in lanes or one at a time, is then [`run_episode_controlled`] with `law` in f32,
    /// each in its own slot (the results do not depend on the thread count or the lanes).
    pub fn with_controller<C: LaneController + Send + 'static>(mut self, law: C) -> Self {
        self.law = Box::new(Own(law));
        self
    }

    /// The lane instruction set, `None` when scalar.
    pub fn isa(&self) -> Option<LaneIsa> {
        self.isa
    }

    /// Lane occupancy over every `evaluate` so far (lanes only).
    pub fn occupancy(&self) -> Occupancy {
        self.occupancy
    }

    pub fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads())
    }
}

impl Evaluator for CpuEvaluator {
    fn name(&self) -> String {
        let t = self.threads();
        let s = if t == 1 { "" } else { "s" };
        match self.isa {
            Some(isa) => format!("cpu ({t} thread{s}, {} x{})", isa.name(), isa.lanes()),
            None => format!("cpu-scalar ({t} thread{s})"),
        }
    }

    fn evaluate(
        &mut self,
        job: &Job<'_>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<EpisodeResult>> {
        let mut prep = PreparedJob::new(job);
        prep.cancel = self.cancel.clone();
        if self.isa.is_some() {
            if prep.lanes_fit() {
                self.lane_episodes += job.episodes();
            } else {
                self.scalar_episodes += job.episodes();
            }
        }
        let mut out = vec![EpisodeResult::default(); job.episodes() as usize];
        let law = &*self.law;
        let fly = |out: &mut [EpisodeResult]| match self.isa {
            Some(isa) => prep.fly_lanes_into_by(law, isa, 0, out, progress),
            None => {
                prep.fly_into_by(law, 0, out, progress);
                Occupancy::default()
            }
        };
        let o = match &self.pool {
            Some(p) => p.install(|| fly(&mut out)),
            None => fly(&mut out),
        };
        self.occupancy.used += o.used;
        self.occupancy.offered += o.offered;
        if prep.cancelled() {
            return Err(Error::Interrupted(
                "stopped within an evaluator call; its episodes are dropped".into(),
            ));
        }
        Ok(out)
    }

    fn lane_occupancy(&self) -> Option<f64> {
        (self.occupancy.offered > 0).then(|| self.occupancy.fraction())
    }

    fn lane_note(&self) -> Option<String> {
        self.isa?;
        let mut parts = Vec::new();
        if let Some(f) = self.lane_occupancy() {
            parts.push(format!("lane occupancy {:.1} %", 100.0 * f));
        }
        parts.push(format!(
            "{} episodes in lanes, {} one at a time (fields of unequal size)",
            self.lane_episodes, self.scalar_episodes
        ));
        (!parts.is_empty()).then(|| parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Weights;
    use crate::scenario::fields::generate;
    use crate::scenario::{FieldSpec, Scenario};
    use crate::tune::evaluate::{episode_f32, Candidate};

    #[test]
    fn thread_counts_are_bounded_by_a_multiple_of_the_cores() {
        let most = max_threads();
        assert!((1..=256).contains(&most));
        assert_eq!(check_threads(most), Ok(most));
        assert!(check_threads(0).is_err());
        let e = check_threads(100_000).unwrap_err();
        assert!(e.contains(&most.to_string()), "{e}");
        // Refused before any thread is started.
        assert!(matches!(
            CpuEvaluator::new(Some(100_000)),
            Err(Error::Usage(_))
        ));
    }

    #[test]
    fn a_raised_cancel_flag_ends_a_call_after_the_episodes_in_flight() {
        use std::sync::atomic::AtomicU64;
        let sc = Scenario::default_paper();
        let fields: Vec<_> = (0..32)
            .map(|k| generate(&FieldSpec::standard(), 5, k, &sc.starts(), &sc.targets()).unwrap())
            .collect();
        let candidates: Vec<Candidate> = (0..16)
            .map(|i| Candidate::new(i, Weights::OPTIMAL))
            .collect();
        let job = Job {
            scenario: &sc,
            candidates: &candidates,
            fields: &fields,
        };
        for isa in [LaneIsa::supported().first().copied(), None] {
            let flag = Arc::new(AtomicBool::new(false));
            let mut ev = CpuEvaluator::with_isa(Some(2), isa)
                .unwrap()
                .with_cancel(flag.clone());
            let flown = AtomicU64::new(0);
            let r = ev.evaluate(&job, &|n| {
                if flown.fetch_add(n, Ordering::SeqCst) + n >= 10 {
                    flag.store(true, Ordering::SeqCst);
                }
            });
            assert!(matches!(r, Err(Error::Interrupted(_))), "{isa:?}");
            // The episodes in flight (two groups of at most 16 lanes) finish; no more start.
            let f = flown.into_inner();
            assert!(
                f < 10 + 2 * 16 + 2,
                "{isa:?}: {f} of 512 episodes flown after the stop"
            );
            // Lowered again, the same evaluator flies the whole job as one without the flag.
            flag.store(false, Ordering::SeqCst);
            let again = ev.evaluate(&job, &|_| {}).unwrap();
            let plain = CpuEvaluator::with_isa(Some(2), isa)
                .unwrap()
                .evaluate(&job, &|_| {})
                .unwrap();
            assert_eq!(again, plain, "{isa:?}");
        }
    }

    #[test]
    fn cpu_evaluator_equals_the_reference_episode_in_slot_order() {
        let sc = Scenario::default_paper();
        let fields: Vec<_> = (0..3)
            .map(|k| generate(&FieldSpec::standard(), 5, k, &sc.starts(), &sc.targets()).unwrap())
            .collect();
        let candidates = [
            Candidate::new(0, Weights::OPTIMAL),
            Candidate::new(1, Weights::NON_OPTIMAL),
            Candidate::new(
                2,
                Weights {
                    wp: 0.6,
                    wv: 7.0,
                    wc: 0.5,
                },
            ),
        ];
        let job = Job {
            scenario: &sc,
            candidates: &candidates,
            fields: &fields,
        };
        let done = std::sync::atomic::AtomicU64::new(0);
        let got = CpuEvaluator::new(Some(2))
            .unwrap()
            .evaluate(&job, &|n| {
                done.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            })
            .unwrap();
        assert_eq!(done.into_inner(), 9);
        let mut s = Scratch::default();
        for (c, cand) in candidates.iter().enumerate() {
            for (f, field) in fields.iter().enumerate() {
                assert_eq!(
                    got[c * 3 + f],
                    episode_f32(&sc, cand, field, &mut s),
                    "candidate {c} field {f}"
                );
            }
        }
    }

    #[test]
    fn lanes_give_the_scalar_records_bit_for_bit_for_every_supported_isa() {
        let sc = Scenario::default_paper();
        let spec = FieldSpec {
            count: 9,
            ..FieldSpec::dense()
        };
        // A radius per field, so that the radius the lanes' obstacles share differs across the
        // lanes of a group.
        let fields: Vec<_> = (0..5)
            .map(|k| {
                let mut f = generate(&spec, 9, k, &sc.starts(), &sc.targets()).unwrap();
                f.radius = 0.3 + 0.1 * k as f64;
                f
            })
            .collect();
        // Damped and undamped, slow and fast gains: arrivals, collisions and traps of many
        // lengths, so lanes are refilled at different steps.
        let mut candidates = gains(7, 2.0, [0.1, 4.0, 9.0]);
        // A gain no scenario check would pass (infinite in f32): its control is not finite at
        // once, so its lanes end in the law (numeric fault) and are refilled before the next
        // step's checks.
        candidates.insert(
            3,
            Candidate::new(
                7,
                Weights {
                    wp: 1e300,
                    wv: 1.0,
                    wc: 0.5,
                },
            ),
        );
        let job = Job {
            scenario: &sc,
            candidates: &candidates,
            fields: &fields,
        };
        let bits = |r: Vec<EpisodeResult>| bytemuck::cast_slice::<EpisodeResult, u32>(&r).to_vec();
        let want = bits(
            CpuEvaluator::scalar(Some(1))
                .unwrap()
                .evaluate(&job, &|_| {})
                .unwrap(),
        );
        let outcomes: std::collections::BTreeSet<u32> = want.chunks(12).map(|r| r[0]).collect();
        assert!(
            outcomes.len() >= 2,
            "the job should end in several ways: {outcomes:?}"
        );
        let fault = crate::sim::Outcome::NumericFault.code();
        let faulted = want.chunks(12).filter(|r| r[0] == fault).count();
        assert_eq!(
            faulted,
            fields.len(),
            "the overflowing candidate faults on every field"
        );
        // Word 10, the control effort, is compared too: every episode that flew has some.
        assert!(want
            .chunks(12)
            .all(|r| r[1] == 0 || f32::from_bits(r[10]) > 0.0));
        for isa in crate::sim::lanes::LaneIsa::supported() {
            for threads in [1, 2] {
                let mut ev = CpuEvaluator::with_isa(Some(threads), Some(isa)).unwrap();
                let got = bits(ev.evaluate(&job, &|_| {}).unwrap());
                assert!(
                    got == want,
                    "{} x{} on {threads} thread(s)",
                    isa.name(),
                    isa.lanes()
                );
                let occ = ev.occupancy();
                assert!(occ.used > 0 && occ.used <= occ.offered);
            }
        }
    }

    /// `n` candidates with wp rising by `step` from 0.5 and wv cycling through `wv`.
    fn gains(n: u64, step: f64, wv: [f64; 3]) -> Vec<Candidate> {
        (0..n)
            .map(|c| {
                Candidate::new(
                    c,
                    Weights {
                        wp: 0.5 + step * c as f64,
                        wv: wv[c as usize % 3],
                        wc: 0.5,
                    },
                )
            })
            .collect()
    }

    #[test]
    fn lanes_report_every_escape_entry_as_the_scalar_runner_does() {
        let sc = Scenario::default_paper();
        let fields: Vec<_> = (0..8)
            .map(|k| generate(&FieldSpec::dense(), 3, k, &sc.starts(), &sc.targets()).unwrap())
            .collect();
        let candidates = gains(6, 1.5, [0.5, 4.0, 9.0]);
        let job = Job {
            scenario: &sc,
            candidates: &candidates,
            fields: &fields,
        };
        let prep = PreparedJob::new(&job);
        let total = candidates.len() * fields.len();
        let k = fields.len();
        let mut scratch = Scratch::default();
        let want: Vec<_> = (0..total)
            .map(|e| {
                let s = prep.summary(e / k, e % k, &mut scratch);
                (s.escape_entry, s.escape_last_entry, s.escape_entries)
            })
            .collect();
        let entries: u32 = want.iter().flat_map(|w| w.2.iter()).sum();
        assert!(entries > total as u32, "the job should enter ESCAPE often");
        for isa in crate::sim::lanes::LaneIsa::supported() {
            let mut got = vec![(Vec::new(), Vec::new(), Vec::new()); total];
            let map = |s: crate::sim::EpisodeSummary| {
                (s.escape_entry, s.escape_last_entry, s.escape_entries)
            };
            prep.fly_lanes_with(isa, 0, &mut got, &map, &|_| {});
            assert!(got == want, "{}: the ESCAPE log differs", isa.name());
        }
    }

    /// Sums `|u_i|^2 dt` of the commanded controls the runner reports, in step then UAV order.
    struct EffortSum(f32, f32);
    impl crate::sim::Observer<f32> for EffortSum {
        fn state(
            &mut self,
            _: u32,
            _: f64,
            _: &[V2<f32>],
            _: &[V2<f32>],
            u: &[V2<f32>],
            _: &[crate::control::law::Memory<f32>],
        ) {
            for ui in u {
                self.0 += ui.norm2() * self.1;
            }
        }
    }

    #[test]
    fn the_sweep_record_carries_the_effort_of_the_commanded_controls() {
        use crate::tune::evaluate::episode_f32_observed;
        let sc = Scenario::default_paper();
        let dt = Candidate::new(0, Weights::OPTIMAL).params::<f32>(&sc).dt;
        let mut s = Scratch::default();
        let cands = [
            Candidate::new(0, Weights::OPTIMAL),
            Candidate::new(1, Weights::NON_OPTIMAL),
        ];
        for k in 0..3 {
            let field = generate(&FieldSpec::dense(), 4, k, &sc.starts(), &sc.targets()).unwrap();
            for c in &cands {
                let lean = episode_f32(&sc, c, &field, &mut s);
                let mut sum = EffortSum(0.0, dt);
                let full = episode_f32_observed(&sc, c, &field, &mut s, &mut sum);
                assert!(lean.control_effort > 0.0);
                assert_eq!(lean.control_effort, sum.0, "field {k}: the definition");
                assert_eq!(lean.control_effort as f64, full.control_effort, "field {k}");
                assert_eq!(lean, crate::tune::evaluate::summary_to_result(&full));
            }
        }
    }
}
