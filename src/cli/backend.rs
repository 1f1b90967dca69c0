//! The compute-backend flags of `sweep` and `robustness`, and the evaluator they choose.

use super::common::{whole_u32, whole_usize};
use super::io::note;
use clap::Args;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use swarmfield::error::{Error, Result};
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::Evaluator;
use swarmfield::tune::gpu::backend::{select, BackendChoice, Selected};
use swarmfield::tune::gpu::{GpuOptions, DEFAULT_STEPS_PER_CHUNK};

#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// Compute backend (default: SWARMFIELD_BACKEND, else auto). `auto` takes a real GPU when
    /// wgpu finds one and the CPU otherwise (a CPU-emulated adapter such as llvmpipe only with
    /// `--backend gpu`).
    #[arg(long, value_enum)]
    pub backend: Option<BackendChoice>,
    /// GPU adapter: case-insensitive substring of its name or backend.
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// GPU: steps every episode advances per dispatch.
    #[arg(long, default_value_t = DEFAULT_STEPS_PER_CHUNK, value_parser = whole_u32)]
    pub steps_per_chunk: u32,
    /// CPU worker threads, 1 to 4 per core (at most 256) (default: all cores, or
    /// RAYON_NUM_THREADS).
    #[arg(long, value_parser = whole_usize)]
    pub threads: Option<usize>,
}

impl BackendArgs {
    /// The flags' own checks (before anything is flown or a GPU is probed).
    pub fn check(&self) -> Result<()> {
        if let Some(t) = self.threads {
            swarmfield::tune::cpu::check_threads(t).map_err(Error::Usage)?;
        }
        if self.steps_per_chunk == 0 {
            return Err(Error::Usage("--steps-per-chunk must be at least 1".into()));
        }
        Ok(())
    }

    /// The evaluator: a GPU when one is chosen and usable, else the CPU (a note line on stderr
    /// says why when `auto` falls back for a reason other than having no GPU).
    pub fn evaluator(&self, stop: &Arc<AtomicBool>) -> Result<Box<dyn Evaluator>> {
        self.check()?;
        let choice = BackendChoice::resolve(self.backend)?;
        let opts = GpuOptions {
            adapter: self.adapter.clone(),
            steps_per_chunk: self.steps_per_chunk,
            ..Default::default()
        };
        match select(choice, &opts)? {
            Selected::Gpu(g) => Ok(Box::new(g.with_cancel(stop.clone()))),
            Selected::Cpu { fallback } => {
                if let Some(line) = fallback {
                    note!("{line}");
                }
                let cpu = if choice == BackendChoice::CpuScalar {
                    CpuEvaluator::scalar(self.threads)?
                } else {
                    CpuEvaluator::new(self.threads)?
                };
                Ok(Box::new(cpu.with_cancel(stop.clone())))
            }
        }
    }
}
