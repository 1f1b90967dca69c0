//! `swarmfield merge`: combine the shard directories of one sweep.

use super::figures::PageArgs;
use super::io::Report;
use clap::Args;
use std::path::PathBuf;
use swarmfield::error::Result;
use swarmfield::output::merge::merge;
use swarmfield::report::figures::ScatterColour;
use swarmfield::report::text::top_table;

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Shard output directories (each a finished `sweep --shard i/N --out DIR`).
    #[arg(required = true, value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Directory for the merged candidates.csv, fields.json, best.toml, sweep.json.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Overwrite a sweep (or merge) already in --out; --out is never one of the DIRs.
    #[arg(long)]
    pub force: bool,
    /// Rows of the top table.
    #[arg(long, default_value_t = 10, value_parser = super::common::whole_usize)]
    pub top: usize,
    /// Also draw sweep_scatter.svg/.png (and pareto.svg/.png with --objectives) into --out.
    #[arg(long)]
    pub plot: bool,
    /// As `sweep --objectives`: write pareto.csv of the merged candidates (give the shards'
    /// own flags, so the merge writes what a single run would).
    #[arg(long, value_name = "NAME[:min|max],...")]
    pub objectives: Option<String>,
    /// As `sweep --pick`: best.toml is the Pareto candidate best by this objective.
    #[arg(long, value_name = "NAME[:min|max]", requires = "objectives")]
    pub pick: Option<String>,

    #[command(flatten)]
    pub page: PageArgs,
}

pub fn run(a: MergeArgs) -> Result<()> {
    let page = a.page.page()?;
    let (objectives, picked) =
        super::sweep::objectives_and_pick(a.objectives.as_deref(), a.pick.as_deref())?;
    let _out = swarmfield::output::rundir::RunDir::open(&a.out)?;
    let choice = swarmfield::output::tunedir::Choice {
        objectives: objectives.clone(),
        pick: picked,
    };
    let r = merge(&a.dirs, &a.out, a.top, a.force, &choice)?;
    // The merged files are the result: a closed or full stdout does not stop the figures.
    let mut rep = Report::new(true);
    rep.line(format_args!(
        "merged {} directories: {} candidates x {} fields, seed {}, backend {}",
        r.shards,
        r.stats.len(),
        r.fields,
        r.seed,
        r.backends.join(" + ")
    ))?;
    rep.text(format_args!("{}", top_table(&r.stats, a.top)))?;
    rep.line(format_args!(
        "shards together: {} UAV-steps in {:.2} s of sweep time ({:.3e} UAV-steps/s)",
        r.uav_steps,
        r.wall_s,
        if r.wall_s > 0.0 {
            r.uav_steps as f64 / r.wall_s
        } else {
            0.0
        }
    ))?;
    let name = swarmfield::scenario::Scenario::load(
        &a.out.join(swarmfield::output::files::RESOLVED_SCENARIO),
    )
    .map(|sc| sc.name)
    .unwrap_or_else(|_| "the merged sweep".into());
    let title = format!(
        "RSHO sweep (seed {}, {} fields, {} shards)",
        r.seed, r.fields, r.shards
    );
    super::sweep::report_files(
        &mut rep,
        &a.out,
        &r.written,
        &title,
        &name,
        r.settings.seed,
        &r.stats,
        objectives.as_deref(),
        &r.chosen,
        a.plot.then_some((&page, ScatterColour::default())),
    )?;
    rep.finish()
}
