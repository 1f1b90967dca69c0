//! `swarmfield consistency`: the same episodes on the CPU (f32 reference) and the GPU, and how
//! far they agree. Needs an adapter.

use super::common::{whole_u32, whole_u64, whole_usize, Format, RewardArgs, ScenarioArgs};
use super::io::{out, outln};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use swarmfield::error::{Error, Result};
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::{EpisodeResult, Evaluator, Job};
use swarmfield::tune::gpu::consistency::{compare, random_candidates, random_fields, Report};
use swarmfield::tune::gpu::context::AdapterError;
use swarmfield::tune::gpu::{uav_steps, GpuEvaluator, GpuOptions, DEFAULT_STEPS_PER_CHUNK};

#[derive(Args, Debug)]
pub struct ConsistencyArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Random candidates: wp ~ U[0.5, 5], wv ~ U[0.5, 10], wc = 0.5.
    #[arg(long, default_value_t = 256, value_parser = whole_usize)]
    pub candidates: usize,
    /// Random obstacle fields (the scenario's [random_field] spec, else docs/model.md 5's default).
    #[arg(long, default_value_t = 16, value_parser = whole_usize)]
    pub fields: usize,
    /// Seed of candidates (ChaCha8 stream 0) and fields (streams 2^32 + k).
    #[arg(long, default_value_t = 1, value_parser = whole_u64)]
    pub seed: u64,
    /// Pick the adapter whose name or backend contains SUBSTRING (case-insensitive).
    #[arg(long, value_name = "SUBSTRING")]
    pub adapter: Option<String>,
    /// Simulation steps per GPU dispatch.
    #[arg(long, default_value_t = DEFAULT_STEPS_PER_CHUNK, value_parser = whole_u32)]
    pub steps_per_chunk: u32,
    /// Flipped episodes listed in the text report (JSON lists all).
    #[arg(long, default_value_t = 20, value_parser = whole_usize)]
    pub show: usize,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub reward: RewardArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Flies `job` on `e` with a progress bar; returns results, seconds.
fn timed(e: &mut dyn Evaluator, job: &Job<'_>, show: bool) -> Result<(Vec<EpisodeResult>, f64)> {
    let pb = if show {
        ProgressBar::new(job.episodes())
    } else {
        ProgressBar::hidden()
    };
    pb.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:32.cyan/blue}] {human_pos}/{human_len} episodes  {per_sec}  ETA {eta}  {msg}",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    pb.set_message(if e.name().starts_with("gpu") {
        "gpu"
    } else {
        "cpu"
    });
    let t0 = std::time::Instant::now();
    let r = e.evaluate(job, &|d| pb.inc(d));
    pb.finish_and_clear();
    Ok((r?, t0.elapsed().as_secs_f64()))
}

pub fn run(a: ConsistencyArgs) -> Result<()> {
    a.reward.check()?;
    if a.candidates == 0 || a.fields == 0 {
        return Err(Error::Usage(
            "--candidates and --fields must be at least 1".into(),
        ));
    }
    if a.steps_per_chunk == 0 {
        return Err(Error::Usage("--steps-per-chunk must be at least 1".into()));
    }
    let sc = a.scenario.load()?;
    swarmfield::tune::gpu::consistency::check_size(&sc, a.candidates, a.fields)?;
    let opts = GpuOptions {
        adapter: a.adapter.clone(),
        steps_per_chunk: a.steps_per_chunk,
        ..Default::default()
    };
    let mut gpu = GpuEvaluator::new(opts).map_err(|e| match e {
        AdapterError::Device { .. } => Error::Backend(e.to_string()),
        _ => Error::Usage(format!("consistency needs a GPU adapter: {e}")),
    })?;
    let cands = random_candidates(a.seed, a.candidates);
    let fields = random_fields(&sc, a.seed, a.fields)?;
    let job = Job {
        scenario: &sc,
        candidates: &cands,
        fields: &fields,
    };
    let mut cpu = CpuEvaluator::new(None)?;
    let show = a.format == Format::Text && !a.quiet;
    let (rc, tc) = timed(&mut cpu, &job, show)?;
    let (rg, tg) = timed(&mut gpu, &job, show)?;
    let rep = compare(
        &cands,
        &fields,
        &rc,
        &rg,
        a.reward.c1,
        a.reward.c2,
        &gpu.name(),
        &cpu.name(),
    );
    let n = sc.n();
    let (sc_steps, sg_steps) = (uav_steps(&rc, n), uav_steps(&rg, n));
    match a.format {
        Format::Json => {
            let mut doc = serde_json::to_value(&rep).expect("json");
            doc["seed"] = serde_json::json!(a.seed);
            doc["cpu_seconds"] = serde_json::json!(tc);
            doc["gpu_seconds"] = serde_json::json!(tg);
            doc["cpu_uav_steps_per_s"] = serde_json::json!(sc_steps as f64 / tc.max(1e-9));
            doc["gpu_uav_steps_per_s"] = serde_json::json!(sg_steps as f64 / tg.max(1e-9));
            doc["version"] = serde_json::json!(1);
            outln!("{}", serde_json::to_string_pretty(&doc).expect("json"))?;
        }
        Format::Text => out!(
            "{}",
            text(&a, &sc.name, &rep, (tc, sc_steps), (tg, sg_steps))
        )?,
    }
    Ok(())
}

fn text(
    a: &ConsistencyArgs,
    scenario: &str,
    r: &Report,
    cpu: (f64, u64),
    gpu: (f64, u64),
) -> String {
    let mut o = format!(
        "consistency: {} candidates x {} fields = {} episodes, seed {}, scenario {scenario}\n",
        r.candidates, r.fields, r.episodes, a.seed
    );
    for (name, (t, s)) in [(&r.cpu_backend, cpu), (&r.adapter, gpu)] {
        o += &format!(
            "  {name}: {t:.2} s, {s} UAV-steps, {:.3e} UAV-steps/s\n",
            s as f64 / t.max(1e-9)
        );
    }
    o += &format!(
        "verdicts   {} of {} agree ({:.2} %; success / collision / timeout), {} flipped\n",
        r.episodes - r.verdict_flips,
        r.episodes,
        100.0 * r.verdict_agreement,
        r.verdict_flips,
    );
    o += &format!(
        "outcomes   {:.2} % identical (trapped and timeout told apart); {} records bit-identical\n",
        100.0 * r.outcome_agreement,
        r.identical_records
    );
    o += &format!(
        "reward     rel. diff max {:.3e}, median {:.3e} (over {} episodes arrived on both)\n",
        r.reward_rel_diff_max, r.reward_rel_diff_median, r.arrived_both
    );
    o += &format!(
        "t_f        rel. diff max {:.3e}, median {:.3e}\n",
        r.t_f_rel_diff_max, r.t_f_rel_diff_median
    );
    o += &format!(
        "ranking    top-1 cpu #{}, gpu #{} ({}), top-10 overlap {}/{}\n",
        r.top1_cpu,
        r.top1_gpu,
        if r.top1_agree { "agree" } else { "DIFFER" },
        r.top10_overlap,
        r.candidates.min(10)
    );
    if !r.flipped.is_empty() {
        o += "flipped    (a mode switch amplified a rounding difference):\n";
        for f in r.flipped.iter().take(a.show) {
            o += &format!(
                "  candidate {} (wp {:.3}, wv {:.3}), field {}: cpu {} at {:.2} s, gpu {} at {:.2} s\n",
                f.candidate, f.wp, f.wv, f.field, f.cpu, f.cpu_t, f.gpu, f.gpu_t
            );
        }
        if r.flipped.len() > a.show {
            o += &format!(
                "  ... {} more (--show N, or --format json)\n",
                r.flipped.len() - a.show
            );
        }
    }
    o
}
