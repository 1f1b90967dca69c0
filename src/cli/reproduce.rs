//! `swarmfield reproduce`: the paper's experiments end to end, written as `report.md`.

use super::common::{whole_u64, RewardArgs};
use super::figures::PageArgs;
use super::io::outln;
use super::progress::Bar;
use clap::Args;
use std::path::PathBuf;
use swarmfield::error::Result;
use swarmfield::report::reproduce::{reproduce, Options};

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Directory for report.md and its figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Small RSHO sweep (under a minute) instead of the full-size one.
    #[arg(long)]
    pub quick: bool,
    /// Seed of every random draw (random fields, RSHO candidates).
    #[arg(long, default_value_t = 1, value_parser = whole_u64)]
    pub seed: u64,
    #[command(flatten)]
    pub reward: RewardArgs,
    #[command(flatten)]
    pub page: PageArgs,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

pub fn run(a: ReproduceArgs) -> Result<()> {
    a.reward.check()?;
    let opts = Options {
        out: a.out,
        quick: a.quick,
        seed: a.seed,
        c1: a.reward.c1,
        c2: a.reward.c2,
        page: a.page.page()?,
    };
    let bar = Bar::counting(!a.quiet, "flights");
    let report = reproduce(&opts, &bar)?;
    outln!("wrote {}", report.display())?;
    Ok(())
}
