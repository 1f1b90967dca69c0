//! Backend choice for sweeps: `--backend auto|gpu|cpu`, default from `SWARMFIELD_BACKEND`,
//! else `auto`. `auto` without a usable adapter falls back to the CPU and says so in one line;
//! `gpu` without one is a usage error (exit 2) that lists what wgpu found.

use super::GpuOptions;
#[cfg(feature = "gpu")]
use super::{context::AdapterError, GpuEvaluator};
use crate::error::{Error, Result};

/// Environment variable giving the default backend.
pub const BACKEND_ENV: &str = "SWARMFIELD_BACKEND";

/// Which compute backend a sweep runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum BackendChoice {
    /// The GPU if wgpu finds a usable adapter, else the CPU (with a one-line notice).
    Auto,
    /// The GPU; no adapter is an error.
    Gpu,
    /// The CPU, in SIMD lanes (`SWARMFIELD_CPU_ISA` may force the instruction set).
    Cpu,
    /// The CPU, one episode at a time (the reference the lanes equal bit for bit).
    CpuScalar,
}

impl BackendChoice {
    pub fn name(self) -> &'static str {
        match self {
            BackendChoice::Auto => "auto",
            BackendChoice::Gpu => "gpu",
            BackendChoice::Cpu => "cpu",
            BackendChoice::CpuScalar => "cpu-scalar",
        }
    }

    /// The flag if given, else `SWARMFIELD_BACKEND`, else `auto`.
    pub fn resolve(flag: Option<BackendChoice>) -> Result<BackendChoice> {
        if let Some(b) = flag {
            return Ok(b);
        }
        match std::env::var(BACKEND_ENV) {
            Ok(v) if !v.trim().is_empty() => Self::parse(&v).ok_or_else(|| {
                Error::Usage(format!(
                    "{BACKEND_ENV}={v:?}: allowed values are auto, gpu, cpu, cpu-scalar"
                ))
            }),
            _ => Ok(BackendChoice::Auto),
        }
    }

    pub fn parse(s: &str) -> Option<BackendChoice> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Some(BackendChoice::Auto),
            "gpu" => Some(BackendChoice::Gpu),
            "cpu" => Some(BackendChoice::Cpu),
            "cpu-scalar" => Some(BackendChoice::CpuScalar),
            _ => None,
        }
    }
}

/// The one line `auto` prints (stderr) when it falls back.
#[cfg(feature = "gpu")]
pub fn fallback_line(why: &AdapterError) -> String {
    format!("note: --backend auto: {why}; falling back to the CPU backend")
}

/// What a backend choice resolved to.
pub enum Selected {
    #[cfg(feature = "gpu")]
    Gpu(Box<GpuEvaluator>),
    /// CPU; `fallback` holds the notice when `auto` found no adapter.
    Cpu { fallback: Option<String> },
}

impl Selected {
    /// The GPU evaluator (stopping between chunks once `cancel` is raised), or `None` for the
    /// CPU with the fallback notice: the same code whether or not this build has the GPU.
    pub fn into_gpu(
        self,
        cancel: std::sync::Arc<std::sync::atomic::AtomicBool>,
    ) -> (
        Option<Box<dyn crate::tune::evaluate::Evaluator + Send>>,
        Option<String>,
    ) {
        match self {
            #[cfg(feature = "gpu")]
            Selected::Gpu(g) => (Some(Box::new((*g).with_cancel(cancel))), None),
            Selected::Cpu { fallback } => {
                let _ = cancel;
                (None, fallback)
            }
        }
    }
}

/// Resolves a choice to a GPU evaluator or "use the CPU". No printing.
pub fn select(choice: BackendChoice, opts: &GpuOptions) -> Result<Selected> {
    if matches!(choice, BackendChoice::Cpu | BackendChoice::CpuScalar) {
        if let Some(a) = &opts.adapter {
            return Err(Error::Usage(format!(
                "--adapter {a:?} needs --backend gpu or auto, not {}",
                choice.name()
            )));
        }
        return Ok(Selected::Cpu { fallback: None });
    }
    #[cfg(not(feature = "gpu"))]
    return match choice {
        // Built without the GPU backend on purpose: `auto` is the CPU, without a notice.
        BackendChoice::Auto if opts.adapter.is_none() => Ok(Selected::Cpu { fallback: None }),
        _ => Err(Error::Usage(format!(
            "--backend {}: this build has no GPU backend (built without the `gpu` feature; the Python package takes it with `pip install ./python --config-settings=build-args=--features=gpu`)",
            choice.name()
        ))),
    };
    #[cfg(feature = "gpu")]
    match GpuEvaluator::new(opts.clone()) {
        // `auto` wants speed: an adapter that emulates a GPU on the CPU (llvmpipe/lavapipe) is
        // slower than the CPU backend, so it is used only when asked for by name or by `gpu`.
        Ok(g) if choice == BackendChoice::Auto && opts.adapter.is_none() && g.adapter().device_type == "Cpu" => {
            Ok(Selected::Cpu {
                fallback: Some(format!(
                    "note: --backend auto: the best adapter, {}, emulates a GPU on the CPU; using the CPU backend (--backend gpu forces it)",
                    g.adapter().name
                )),
            })
        }
        Ok(g) => Ok(Selected::Gpu(Box::new(g))),
        // A named adapter that does not exist is a typo, whatever the mode.
        Err(e @ AdapterError::NoMatch { .. }) => Err(Error::Usage(e.to_string())),
        Err(e) if choice == BackendChoice::Auto => Ok(Selected::Cpu {
            fallback: Some(fallback_line(&e)),
        }),
        Err(e @ AdapterError::NoAdapter { .. }) => Err(Error::Usage(format!("--backend gpu: {e}"))),
        Err(e) => Err(Error::Backend(e.to_string())),
    }
}
