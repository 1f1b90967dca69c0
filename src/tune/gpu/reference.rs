//! TEMPORARY: a minimal CPU evaluator (a rayon loop over [`episode_f32`]) so that the GPU
//! backend can be tested and compared before the tune branch lands. At merge, replace every
//! use of [`ReferenceCpuEvaluator`] by the tune branch's `CpuEvaluator` and delete this file.

use crate::error::Result;
use crate::sim::Scratch;
use crate::tune::evaluate::{episode_f32, EpisodeResult, Evaluator, Job};
use rayon::prelude::*;

/// Flies every episode with the f32 reference path, in parallel; results do not depend on the
/// thread count (each episode is independent and written to its own slot).
#[derive(Debug, Default, Clone, Copy)]
pub struct ReferenceCpuEvaluator;

impl Evaluator for ReferenceCpuEvaluator {
    fn name(&self) -> String {
        format!(
            "cpu: reference f32 ({} threads)",
            rayon::current_num_threads()
        )
    }

    fn evaluate(
        &mut self,
        job: &Job<'_>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<EpisodeResult>> {
        let nf = job.fields.len();
        let total = job.episodes() as usize;
        let out = (0..total)
            .into_par_iter()
            .map_init(Scratch::<f32>::default, |s, e| {
                let r = episode_f32(
                    job.scenario,
                    &job.candidates[e / nf],
                    &job.fields[e % nf],
                    s,
                );
                progress(1);
                r
            })
            .collect();
        Ok(out)
    }
}
