//! `swarmfield reproduce`: the paper's experiments end to end, written as `report.md`; with
//! `--calibrate`, the search over the paper's unstated settings, written as `calibration.md`.

use super::common::{whole_u64, RewardArgs};
use super::figures::PageArgs;
use super::io::outln;
use super::progress::{install_ctrlc, install_exit_on_ctrlc, Bar};
use clap::Args;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use swarmfield::error::{Error, Result};
use swarmfield::output::rundir::Mode;
use swarmfield::report::calibration::{self, DEFAULT_BUDGET};
use swarmfield::report::reproduce::{reproduce, Options};
use swarmfield::study::calibrate::{Space, MAX_BUDGET};

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Scenario of every experiment (e.g. scenarios/paper_known_calibrated.toml). Default: the
    /// built-in paper scenario. The calibration always starts from the built-in one.
    pub scenario: Option<PathBuf>,
    /// Directory for report.md and its figures (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Small RSHO sweep (under a minute) instead of the full-size one.
    #[arg(long)]
    pub quick: bool,
    /// Seed of every random draw (random fields, RSHO candidates, the calibration's search).
    #[arg(long, default_value_t = 1, value_parser = whole_u64)]
    pub seed: u64,
    /// Instead of report.md: search the paper's unstated settings (damping, inter-UAV gain,
    /// obstacle radius, arrival tolerance, S1 angles, initial velocity, clamp form, Table 4
    /// reading) for the values that reproduce its known-environment numbers; writes
    /// calibration.md, calibration.json and paper_known_calibrated.toml.
    #[arg(long)]
    pub calibrate: bool,
    /// Episodes the calibration search may fly (5 per setting tried; default 20000).
    #[arg(long, value_name = "EPISODES", value_parser = whole_u64)]
    pub budget: Option<u64>,
    /// With --calibrate: continue the calibration in --out (killed or stopped) from its
    /// calibration-log.csv; the same --budget and --seed.
    #[arg(long, requires = "calibrate")]
    pub resume: bool,
    /// With --calibrate: replace a calibration in --out.
    #[arg(long, requires = "calibrate", conflicts_with = "resume")]
    pub force: bool,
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
    if a.calibrate {
        if a.scenario.is_some() {
            return Err(Error::Usage(
                "--calibrate searches from the built-in paper scenario; leave out the scenario file"
                    .into(),
            ));
        }
        return run_calibrate(a);
    }
    if a.budget.is_some() {
        return Err(Error::Usage(
            "--budget applies to the calibration search; add --calibrate".into(),
        ));
    }
    let opts = Options {
        out: a.out,
        quick: a.quick,
        seed: a.seed,
        c1: a.reward.c1,
        c2: a.reward.c2,
        page: a.page.page()?,
        scenario: super::common::load_scenario(a.scenario.as_deref())?,
        scenario_path: a.scenario.clone(),
    };
    let bar = Bar::counting(!a.quiet, "flights");
    install_exit_on_ctrlc(
        "reproduce",
        "the figures written so far are whole; report.md is written when every section has run",
    );
    let report = reproduce(&opts, &bar)?;
    outln!("wrote {}", report.display())?;
    Ok(())
}

fn run_calibrate(a: ReproduceArgs) -> Result<()> {
    let budget = a.budget.unwrap_or(DEFAULT_BUDGET);
    let min = Space::paper().min_budget();
    if !(min..=MAX_BUDGET).contains(&budget) {
        return Err(Error::Usage(format!(
            "--budget must be in {min}..={MAX_BUDGET} episodes (per clamp form and Table 4 reading the defaults and one CMA-ES generation), got {budget}"
        )));
    }
    let stop = Arc::new(AtomicBool::new(false));
    install_ctrlc(
        &stop,
        "generation",
        "every finished generation is in calibration-log.csv; --resume continues from it",
    );
    let opts = calibration::Options {
        out: a.out,
        budget,
        seed: a.seed,
        quick: a.quick,
        c1: a.reward.c1,
        c2: a.reward.c2,
        stop,
        mode: Mode {
            resume: a.resume,
            force: a.force,
            force_backend: false,
        },
    };
    let bar = Bar::counting(!a.quiet, "flights");
    let md = calibration::calibrate(&opts, &bar)?;
    outln!("wrote {}", md.display())?;
    Ok(())
}
