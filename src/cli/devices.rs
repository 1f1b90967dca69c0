//! `swarmfield devices`: the adapters wgpu can see (backend, type, name, driver, key limits)
//! and what a sweep's `--backend` choice resolves to; `--probe` flies a tiny sweep on it.

use super::common::Format;
use super::io::{note, out, outln};
use clap::Args;
use serde_json::json;
use swarmfield::error::{Error, Result};
use swarmfield::scenario::Scenario;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::{Candidate, Evaluator, Job};
use swarmfield::tune::gpu::backend::{select, BackendChoice, Selected};
use swarmfield::tune::gpu::consistency::random_fields;
use swarmfield::tune::gpu::context::{list_adapters, AdapterSummary};
use swarmfield::tune::gpu::{uav_steps, GpuOptions};

#[derive(Args, Debug)]
pub struct DevicesArgs {
    /// Backend choice to resolve, as `sweep --backend` would (default: SWARMFIELD_BACKEND, else auto).
    #[arg(long, value_enum)]
    pub backend: Option<BackendChoice>,
    /// Pick the adapter whose name or backend contains SUBSTRING (case-insensitive).
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// Also fly a probe sweep (2 candidates x 2 random fields of the built-in scenario) on the
    /// selected backend and print its outcomes and UAV-steps/s.
    #[arg(long)]
    pub probe: bool,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn mib(b: u64) -> String {
    format!("{} MiB", b >> 20)
}

fn adapter_text(a: &AdapterSummary) -> String {
    format!(
        "adapter {}: {}\n  backend {}, type {}, driver {} ({})\n  compute {}, workgroups/dim {}, invocations/workgroup {}, storage binding {}, buffer {}, storage buffers/stage {}, subgroup {}..{}\n",
        a.index,
        a.name,
        a.backend,
        a.device_type,
        if a.driver.is_empty() { "-" } else { &a.driver },
        if a.driver_info.is_empty() { "-" } else { &a.driver_info },
        if a.compute { "yes" } else { "no" },
        a.max_compute_workgroups_per_dimension,
        a.max_compute_invocations_per_workgroup,
        mib(a.max_storage_buffer_binding_size),
        mib(a.max_buffer_size),
        a.max_storage_buffers_per_shader_stage,
        a.subgroup_min_size,
        a.subgroup_max_size
    )
}

pub fn run(a: DevicesArgs) -> Result<()> {
    let found = list_adapters();
    let choice = BackendChoice::resolve(a.backend)?;
    let opts = GpuOptions {
        adapter: a.adapter.clone(),
        ..Default::default()
    };
    // Listing first, so that a failing `--backend gpu` still shows what was found.
    if a.format == Format::Text {
        if found.is_empty() {
            outln!(
                "no adapters found (wgpu backends: WGPU_BACKEND={})",
                std::env::var("WGPU_BACKEND").unwrap_or_else(|_| "<all>".into())
            )?;
        }
        for ad in &found {
            out!("{}", adapter_text(ad))?;
        }
    }
    let sel = select(choice, &opts)?;
    let (mut eval, selected, fallback): (Box<dyn Evaluator>, String, Option<String>) = match sel {
        Selected::Gpu(g) => {
            let name = g.name();
            (g, name, None)
        }
        Selected::Cpu { fallback } => {
            if let Some(l) = &fallback {
                note!("{l}");
            }
            let e = CpuEvaluator::new(None)?;
            let name = e.name();
            (Box::new(e), name, fallback)
        }
    };
    let probe = if a.probe {
        Some(probe(eval.as_mut())?)
    } else {
        None
    };
    match a.format {
        Format::Json => {
            let doc = json!({
                "adapters": found,
                "backend": choice.name(),
                "selected": selected,
                "fallback": fallback,
                "probe": probe,
                "version": 1,
            });
            outln!("{}", serde_json::to_string_pretty(&doc).expect("json"))?;
        }
        Format::Text => {
            outln!("--backend {}: {selected}", choice.name())?;
            if let Some(p) = probe {
                outln!(
                    "probe: {} episodes, outcomes {}, {:.3e} UAV-steps/s",
                    p["episodes"],
                    p["outcomes"]
                        .as_array()
                        .map(|v| v
                            .iter()
                            .map(|s| s.as_str().unwrap_or("?"))
                            .collect::<Vec<_>>()
                            .join(" "))
                        .unwrap_or_default(),
                    p["uav_steps_per_s"].as_f64().unwrap_or(0.0)
                )?;
            }
        }
    }
    Ok(())
}

/// The probe: paper weights (optimal and non-optimal) on random fields 0 and 1 (seed 1) of the
/// built-in scenario.
fn probe(eval: &mut dyn Evaluator) -> Result<serde_json::Value> {
    let sc = Scenario::default_paper();
    let cands = [
        Candidate::new(0, swarmfield::model::Weights::OPTIMAL),
        Candidate::new(1, swarmfield::model::Weights::NON_OPTIMAL),
    ];
    let fields = random_fields(&sc, 1, 2)?;
    let job = Job {
        scenario: &sc,
        candidates: &cands,
        fields: &fields,
    };
    let t0 = std::time::Instant::now();
    let res = eval.evaluate(&job, &|_| {})?;
    let secs = t0.elapsed().as_secs_f64();
    if res.len() != 4 {
        return Err(Error::Backend(format!(
            "probe returned {} results for 4 episodes",
            res.len()
        )));
    }
    let steps = uav_steps(&res, sc.n());
    Ok(json!({
        "episodes": res.len(),
        "outcomes": res.iter().map(|r| r.outcome().name()).collect::<Vec<_>>(),
        "t_end": res.iter().map(|r| r.t_end).collect::<Vec<_>>(),
        "uav_steps": steps,
        "seconds": secs,
        "uav_steps_per_s": steps as f64 / secs.max(1e-9),
    }))
}
