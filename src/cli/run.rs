//! `swarmfield run`: fly one scenario with the fast simulator.

use super::common::{Format, RewardArgs, ScenarioArgs};
use super::io::{out, outln};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use swarmfield::error::{Error, Result};
use swarmfield::output::{ensure_dir, files::write_atomic, metrics::MetricsDoc};
use swarmfield::report::text::summary_text;
use swarmfield::study::{fly_summary, fly_traced};

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Directory for trajectory.csv (t, uav, x, y, vx, vy, ux, uy, mode) and metrics.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub reward: RewardArgs,
    /// Also draw the figures into --out: path_map, velocity, spacing (SVG and PNG) and
    /// formation.gif (see docs/figures.md).
    #[arg(long, requires = "out")]
    pub plot: bool,
}

pub fn run(a: RunArgs) -> Result<()> {
    a.reward.check()?;
    if a.plot && a.out.is_none() {
        return Err(Error::Usage(
            "--plot needs --out DIR (the directory the figures are written to)".into(),
        ));
    }
    let sc = a.scenario.load()?;
    // The trajectory is kept only for the files that need it.
    let (s, trace) = match a.out {
        Some(_) => fly_traced(&sc).map(|(s, t)| (s, Some(t)))?,
        None => (fly_summary(&sc)?, None),
    };
    let doc = MetricsDoc::new(&sc, &s, a.reward.c1, a.reward.c2);
    if let (Some(dir), Some(trace)) = (&a.out, &trace) {
        ensure_dir(dir)?;
        write_atomic(&dir.join("trajectory.csv"), |w| trace.write_csv(w))?;
        let json = serde_json::to_string_pretty(&doc).expect("json");
        write_atomic(&dir.join("metrics.json"), |w| w.write_all(json.as_bytes()))?;
        if a.plot {
            let flight = swarmfield::report::figures::Flight::new(&sc, trace, &s);
            swarmfield::report::figures::flight_figures(dir, &flight, true)?;
        }
    }
    match a.format {
        Format::Json => outln!("{}", serde_json::to_string_pretty(&doc).expect("json"))?,
        Format::Text => out!("{}", summary_text(&sc, &s, a.reward.c1, a.reward.c2))?,
    }
    if let (Some(dir), Format::Text) = (&a.out, a.format) {
        outln!(
            "wrote {}/trajectory.csv and {}/metrics.json",
            dir.display(),
            dir.display()
        )?;
        if a.plot {
            outln!(
                "wrote {}/{{path_map,velocity,spacing}}.{{svg,png}} and {}/formation.gif",
                dir.display(),
                dir.display()
            )?;
        }
    }
    Ok(())
}
