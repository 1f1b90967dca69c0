//! `swarmfield sweep`: RSHO random search of the consensus weights over random obstacle fields.

use super::common::{load_scenario, whole_u32, whole_u64, whole_usize, RewardArgs};
use super::io::{note, Report};
use super::progress::{install_ctrlc, Bar};
use clap::Args;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use swarmfield::error::{Error, Result};
use swarmfield::model::Weights;
use swarmfield::progress::{Progress, ProgressSink};
use swarmfield::report::figures::sweep_scatter_of;
use swarmfield::report::text::{top_table, top_validation_line};
use swarmfield::scenario::FieldSpec;
use swarmfield::scenario::Scenario;
use swarmfield::study::validate_top;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::Evaluator;
use swarmfield::tune::files::SweepSettings;
use swarmfield::tune::gpu::backend::{select, BackendChoice, Selected};
use swarmfield::tune::gpu::{GpuOptions, DEFAULT_STEPS_PER_CHUNK};
use swarmfield::tune::sampler::{parse_include, SamplerKind, SamplerSpec};
use swarmfield::tune::sweep::{check_settings, sweep, Shard, SweepOptions};

fn parse_range(s: &str) -> std::result::Result<[f64; 2], String> {
    let bad =
        || format!("`{s}`: give LOW,HIGH as two finite numbers with 0 <= LOW < HIGH, e.g. 0.5,5");
    let (a, b) = s.split_once(',').ok_or_else(bad)?;
    let lo: f64 = a.trim().parse().map_err(|_| bad())?;
    let hi: f64 = b.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(bad());
    }
    Ok([lo, hi])
}

fn parse_positive_u64(s: &str) -> std::result::Result<u64, String> {
    match s.parse::<u64>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("`{s}` is not a whole number >= 1")),
    }
}

fn parse_shard(s: &str) -> std::result::Result<Shard, String> {
    Shard::parse(s)
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Scenario file (formation, parameters, controller switches and the [random_field] block).
    /// Default: the built-in paper scenario.
    pub scenario: Option<PathBuf>,
    /// Candidates in the whole sweep, including --include ones.
    #[arg(long, default_value_t = 256, value_parser = parse_positive_u64)]
    pub candidates: u64,
    /// Random obstacle fields every candidate flies (common random numbers).
    #[arg(long, default_value_t = 10, value_parser = parse_positive_u64)]
    pub fields: u64,
    /// Master seed: field k depends only on (seed, k), candidate c only on (seed, c).
    #[arg(long, default_value_t = 0, value_parser = whole_u64)]
    pub seed: u64,
    #[command(flatten)]
    pub reward: RewardArgs,
    /// Range of wp as LOW,HIGH.
    #[arg(long, value_name = "LOW,HIGH", default_value = "0.5,5", value_parser = parse_range, allow_hyphen_values = true)]
    pub wp_range: [f64; 2],
    /// Range of wv as LOW,HIGH.
    #[arg(long, value_name = "LOW,HIGH", default_value = "0.5,10", value_parser = parse_range, allow_hyphen_values = true)]
    pub wv_range: [f64; 2],
    /// The fixed wc of drawn candidates.
    #[arg(long, default_value_t = 0.5)]
    pub wc: f64,
    /// How (wp, wv) are drawn.
    #[arg(long, value_enum, default_value_t = SamplerKind::Uniform)]
    pub sampler: SamplerKind,
    /// Reject draws violating wv^2 lambda_2 >= 2 wp wc (R1 >= 0, docs/model.md 3.7); the count is reported.
    #[arg(long)]
    pub reject_r1: bool,
    /// A fixed candidate wp,wv (with --wc) or wp,wv,wc; repeatable; evaluated first (ids 0, 1, ...).
    #[arg(long, value_name = "WP,WV[,WC]", allow_hyphen_values = true)]
    pub include: Vec<String>,
    /// Random-field generator: default (docs/model.md 5) or dense (stress). Default: the scenario's
    /// [random_field] block, else `default`.
    #[arg(long, value_name = "default|dense")]
    pub field_variant: Option<String>,
    /// Obstacles per field (overrides the generator's count).
    #[arg(long, value_parser = whole_u32)]
    pub obstacles: Option<u32>,
    /// Output directory for candidates.csv, fields.json, best.toml, sweep.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Rows of the top table (and of sweep.json's `top`).
    #[arg(long, default_value_t = 10, value_parser = whole_usize)]
    pub top: usize,
    /// Continue the interrupted sweep in --out (same flags).
    #[arg(long, requires = "out")]
    pub resume: bool,
    /// Overwrite a sweep already in --out.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// With --resume: continue even though the earlier rows came from another backend (CPU vs
    /// GPU, or another GPU adapter); sweep.json then names each backend in order.
    #[arg(long, requires = "resume")]
    pub force_backend: bool,
    /// Evaluate only the i-th of N contiguous slices of the candidates (1-based, e.g. 3/16);
    /// combine the shard directories with `swarmfield merge`.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    pub shard: Option<Shard>,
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
    /// Re-fly the K best candidates on every field through the rapier2d co-simulation and report
    /// contacts and verdict agreement.
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = whole_usize)]
    pub validate_top: usize,
    /// Also draw sweep_scatter.svg/.png (candidates in the (wp, wv) plane by mean Reward) into
    /// --out.
    #[arg(long, requires = "out")]
    pub plot: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

impl SweepArgs {
    /// Scenario, field generator and settings from the flags.
    pub fn settings(&self) -> Result<(Scenario, SweepSettings)> {
        self.reward.check()?;
        let sc = load_scenario(self.scenario.as_deref())?;
        let mut spec = match &self.field_variant {
            Some(v) => FieldSpec::variant(v).ok_or_else(|| {
                Error::Usage(format!(
                    "--field-variant `{v}` is not known; allowed: default, dense"
                ))
            })?,
            None => sc.field_spec(),
        };
        if let Some(n) = self.obstacles {
            spec.count = n;
        }
        if !(self.wc.is_finite() && self.wc > 0.0) {
            return Err(Error::Usage(format!(
                "--wc {} is not allowed: wc must be a finite number > 0",
                self.wc
            )));
        }
        let include: Vec<Weights> = self
            .include
            .iter()
            .map(|s| parse_include(s, self.wc))
            .collect::<std::result::Result<_, _>>()
            .map_err(Error::Usage)?;
        let sampler = SamplerSpec {
            kind: self.sampler,
            wp: self.wp_range,
            wv: self.wv_range,
            wc: self.wc,
            // Rounded to 1e-9 so that eigen-solver noise (2 - 1e-15) does not flip boundary cases.
            reject_r1: self
                .reject_r1
                .then(|| (sc.graph.algebraic_connectivity() * 1e9).round() / 1e9),
            include,
        };
        let set = SweepSettings {
            seed: self.seed,
            candidates: self.candidates,
            fields: self.fields,
            field_spec: spec,
            sampler,
            c1: self.reward.c1,
            c2: self.reward.c2,
        };
        Ok((sc, set))
    }
}

/// The evaluator for `--backend`: a GPU when one is chosen and usable, else the CPU; one note
/// line on stderr when `auto` falls back.
fn evaluator(a: &SweepArgs, stop: &Arc<AtomicBool>) -> Result<Box<dyn Evaluator>> {
    let choice = BackendChoice::resolve(a.backend)?;
    let cpu = || -> Result<Box<dyn Evaluator>> { Ok(Box::new(CpuEvaluator::new(a.threads)?)) };
    let opts = GpuOptions {
        adapter: a.adapter.clone(),
        steps_per_chunk: a.steps_per_chunk,
        ..Default::default()
    };
    if a.steps_per_chunk == 0 {
        return Err(Error::Usage("--steps-per-chunk must be at least 1".into()));
    }
    match select(choice, &opts)? {
        Selected::Gpu(g) => Ok(Box::new(g.with_cancel(stop.clone()))),
        Selected::Cpu { fallback } => {
            if let Some(line) = fallback {
                note!("{line}");
            }
            cpu()
        }
    }
}

pub fn run(a: SweepArgs) -> Result<()> {
    // With --out the files are the result: a broken terminal does not stop the sweep.
    let mut rep = Report::new(a.out.is_some());
    let (sc, set) = a.settings()?;
    // Input errors first, before a GPU is probed.
    check_settings(&set)?;
    if let Some(t) = a.threads {
        swarmfield::tune::cpu::check_threads(t).map_err(Error::Usage)?;
    }
    set.sampler
        .candidates(set.seed, set.candidates)
        .map_err(|e| Error::Usage(e.to_string()))?;
    if let Some(dir) = &a.out {
        swarmfield::output::ensure_dir(dir)?;
        let mut flown = sc.clone();
        flown.random_field = Some(set.field_spec.clone());
        swarmfield::output::files::write_resolved_scenario(dir, &flown)?;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let mut ev = evaluator(&a, &stop)?;
    install_ctrlc(&stop, "chunk", "finished rows are on disk");
    let opts = SweepOptions {
        out: a.out.clone(),
        resume: a.resume,
        force: a.force,
        force_backend: a.force_backend,
        shard: a.shard,
        progress: ProgressSink::new(Bar::episodes(!a.quiet)),
        stop: stop.clone(),
        max_candidates: None,
        chunk_candidates: None,
    };
    let slice = a
        .shard
        .map_or(0..set.candidates, |s| s.range(set.candidates));
    rep.line(format_args!(
        "sweep of {} ({}): {} candidates{} x {} fields ({}, r = {} m), seed {}, sampler {}, wp in [{}, {}), wv in [{}, {}), wc = {}, c1 = {}, c2 = {}, backend {}",
        sc.name,
        swarmfield::report::text::count(sc.n(), "UAV"),
        slice.end - slice.start,
        a.shard.map(|s| format!(" (shard {s}: ids {}..{} of {})", slice.start, slice.end, set.candidates)).unwrap_or_default(),
        set.fields,
        swarmfield::report::text::count(set.field_spec.count as usize, "obstacle"),
        set.field_spec.radius,
        set.seed,
        set.sampler.kind.name(),
        set.sampler.wp[0],
        set.sampler.wp[1],
        set.sampler.wv[0],
        set.sampler.wv[1],
        set.sampler.wc,
        set.c1,
        set.c2,
        ev.name()
    ))?;
    let r = sweep(&sc, &set, &opts, ev.as_mut(), a.top)?;
    if set.sampler.reject_r1.is_some() {
        rep.line(format_args!(
            "R1 rule (wv^2 lambda_2 >= 2 wp wc, lambda_2 = {}): {} draws rejected",
            set.sampler.reject_r1.unwrap_or(0.0),
            r.rejected
        ))?;
    }
    if !r.stats.is_empty() {
        if !r.complete {
            rep.line(format_args!(
                "PARTIAL ranking: interrupted with {} of {} candidates finished; the table ranks only those",
                r.stats.len(),
                slice.end - slice.start
            ))?;
        }
        rep.text(format_args!("{}", top_table(&r.stats, a.top)))?;
    }
    rep.line(format_args!(
        "throughput: {} episodes, {} UAV-steps in {:.2} s: {:.3e} UAV-steps/s, {:.1} episodes/s, {:.2} candidate-evaluations/s ({})",
        r.episodes_run,
        r.uav_steps_run,
        r.wall_s,
        r.uav_steps_per_s(),
        r.episodes_per_s(),
        r.evaluations_per_s(),
        r.backend
    ))?;
    if r.complete {
        if let Some(&b) = swarmfield::tune::score::ranking(&r.stats).first() {
            match swarmfield::study::checks::winner_warnings(&sc, &set, r.stats[b].weights) {
                Ok(lines) => lines.iter().for_each(|w| note!("warning: {w}")),
                Err(e) => note!("warning: the winner could not be checked: {e}"),
            }
        }
    }
    let faults = r.numeric_faults();
    if faults > 0 {
        note!("warning: {faults} episodes ended in a numeric fault (non-finite control); they count as failures (column numeric_fault)");
    }
    // The sweep's files are its result: a failed re-validation is reported after them and the
    // figure, not instead of them.
    let mut top_failed = None;
    if r.complete && a.validate_top > 0 {
        rep.line(format_args!("validate-top {}: the best candidates in the rapier2d co-simulation on the sweep's fields", a.validate_top))?;
        let bar = Bar::episodes(!a.quiet);
        bar.add_length(a.validate_top.min(r.stats.len()) as u64 * set.fields);
        let top = validate_top(&sc, &set, &r.stats, a.validate_top, &|| bar.inc(1), &stop);
        bar.finish();
        match top {
            Ok(top) => {
                for v in top {
                    rep.line(format_args!("  {}", top_validation_line(&v)))?;
                }
            }
            Err(e) => top_failed = Some(e),
        }
    }
    if let Some(dir) = &a.out {
        if r.complete {
            rep.line(format_args!(
                "wrote {0}/candidates.csv, {0}/fields.json, {0}/best.toml, {0}/sweep.json, {0}/{1}",
                dir.display(),
                swarmfield::output::files::RESOLVED_SCENARIO
            ))?;
            if a.plot {
                let title = format!(
                    "RSHO sweep of {} (seed {}, {} fields)",
                    sc.name, set.seed, set.fields
                );
                for f in sweep_scatter_of(dir, &r.stats, &title)? {
                    rep.line(format_args!("wrote {}", f.display()))?;
                }
            }
        }
    }
    if let Some(e) = top_failed {
        return Err(e);
    }
    if !r.complete {
        let done = r.stats.len();
        let total = slice.end - slice.start;
        let how = match &a.out {
            Some(d) => format!("rerun with --resume --out {} to continue", d.display()),
            None => "no --out was given, so nothing was saved".into(),
        };
        return Err(Error::Interrupted(format!(
            "{done} of {total} candidates finished; {how}"
        )));
    }
    rep.finish()
}
