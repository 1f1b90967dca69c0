//! The CPU backend: every episode of a [`Job`] on a rayon pool, each by the core f32 step
//! ([`run_episode`] with the [`Lean`] observer, i.e. exactly [`episode_f32`]).
//!
//! Fast the plain way: per-candidate `Params` and per-field obstacles are converted once per job,
//! each rayon task reuses one [`Scratch`] (no allocation in the step loop), episodes stop at
//! arrival / collision / trap / timeout, and the distance table of a step is shared by the
//! collision judge and the law. Results land in their own slot (`c * fields + f`), so the output
//! does not depend on the thread count or on scheduling.
//!
//! [`episode_f32`]: crate::tune::evaluate::episode_f32

use crate::error::{Error, Result};
use crate::model::{Formation, Obstacle, Params};
use crate::real::V2;
use crate::sim::{run_episode, Episode, Lean, Scratch};
use crate::tune::evaluate::{summary_to_result, EpisodeResult, Evaluator, Job};
use rayon::prelude::*;

/// A job converted to f32 once: what every episode reads.
pub struct PreparedJob {
    /// Per candidate, in job order.
    pub params: Vec<Params<f32>>,
    /// All fields' obstacles back to back; field `f` is `obstacles[offsets[f]..offsets[f + 1]]`.
    pub obstacles: Vec<Obstacle<f32>>,
    pub offsets: Vec<usize>,
    pub formation: Formation<f32>,
    pub x0: Vec<V2<f32>>,
    pub v0: Vec<V2<f32>>,
    pub max_steps: u32,
    pub trap_steps: u32,
}

impl PreparedJob {
    pub fn new(job: &Job<'_>) -> Self {
        let sc = job.scenario;
        let params = job.candidates.iter().map(|c| c.params(sc)).collect();
        let mut obstacles = Vec::new();
        let mut offsets = vec![0];
        for f in job.fields {
            obstacles.extend(f.centers.iter().map(|&p| Obstacle::of(p, f.radius)));
            offsets.push(obstacles.len());
        }
        Self {
            params,
            obstacles,
            offsets,
            formation: sc.formation(),
            x0: sc.x0(),
            v0: sc.v0(),
            max_steps: sc.max_steps(),
            trap_steps: sc.trap_steps(),
        }
    }

    pub fn fields(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Candidate `c` (job order) on field `f`.
    #[inline]
    pub fn episode(&self, c: usize, f: usize, scratch: &mut Scratch<f32>) -> EpisodeResult {
        let ep = Episode {
            params: &self.params[c],
            formation: &self.formation,
            obstacles: &self.obstacles[self.offsets[f]..self.offsets[f + 1]],
            x0: &self.x0,
            v0: &self.v0,
            max_steps: self.max_steps,
            trap_steps: self.trap_steps,
        };
        summary_to_result(&run_episode(&ep, scratch, &mut Lean))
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
        let k = self.fields();
        out.par_iter_mut()
            .enumerate()
            .for_each_init(Scratch::default, |scratch, (q, slot)| {
                let e = first + q;
                *slot = self.episode(e / k, e % k, scratch);
                progress(1);
            });
    }
}

/// The CPU evaluator: a rayon pool of `threads` workers (the global pool when not given).
pub struct CpuEvaluator {
    pool: Option<rayon::ThreadPool>,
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
    /// `threads = None`: rayon's global pool (all cores, or `RAYON_NUM_THREADS`).
    pub fn new(threads: Option<usize>) -> Result<Self> {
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
        Ok(Self { pool })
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
        format!("cpu ({t} thread{})", if t == 1 { "" } else { "s" })
    }

    fn evaluate(
        &mut self,
        job: &Job<'_>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<EpisodeResult>> {
        let prep = PreparedJob::new(job);
        let mut out = vec![EpisodeResult::default(); job.episodes() as usize];
        match &self.pool {
            Some(p) => p.install(|| prep.fly_into(0, &mut out, progress)),
            None => prep.fly_into(0, &mut out, progress),
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Weights;
    use crate::scenario::{FieldSpec, Scenario};
    use crate::tune::evaluate::{episode_f32, Candidate};
    use crate::tune::fields::generate;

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
}
