//! Choice of the sweep's compute backend (`--backend`). Every backend implements
//! [`Evaluator`]; add a variant here and an arm in [`make_evaluator`] to plug one in.

use crate::error::Result;
use crate::tune::cpu::CpuEvaluator;
use crate::tune::evaluate::Evaluator;

/// `--backend` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BackendKind {
    /// rayon over episodes on the CPU cores (the reference backend).
    #[default]
    Cpu,
}

impl BackendKind {
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Cpu => "cpu",
        }
    }
}

/// Options every backend may read.
#[derive(Debug, Clone, Copy, Default)]
pub struct BackendOptions {
    /// CPU worker threads (`None`: all cores or `RAYON_NUM_THREADS`).
    pub threads: Option<usize>,
}

/// Builds the evaluator for `kind`.
pub fn make_evaluator(kind: BackendKind, opts: BackendOptions) -> Result<Box<dyn Evaluator>> {
    match kind {
        BackendKind::Cpu => Ok(Box::new(CpuEvaluator::new(opts.threads)?)),
    }
}
