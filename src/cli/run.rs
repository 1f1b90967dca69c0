//! `swarmfield run`: fly one scenario with the fast simulator.

use super::common::{Format, RewardArgs, ScenarioArgs};
use super::figures::FigureArgs;
use super::io::{out, outln};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use swarmfield::error::{Error, Result};
use swarmfield::output::{ensure_dir, files::write_atomic, metrics::MetricsDoc, trace::CsvTrace};
use swarmfield::report::text::summary_text;
use swarmfield::scenario::Scenario;
use swarmfield::sim::EpisodeSummary;
use swarmfield::study::{fly, fly_summary, fly_traced};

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
    /// Also draw the figures into --out: path_map, snapshots, velocity, spacing (SVG and PNG)
    /// and formation.gif (see docs/figures.md).
    #[arg(long, requires = "out")]
    pub plot: bool,
    #[command(flatten)]
    pub figures: FigureArgs,
}

pub fn run(a: RunArgs) -> Result<()> {
    a.reward.check()?;
    let figure_opts = a.figures.options()?;
    if a.plot && a.out.is_none() {
        return Err(Error::Usage(
            "--plot needs --out DIR (the directory the figures are written to)".into(),
        ));
    }
    let sc = a.scenario.load()?;
    // The trajectory is held in memory only for the figures; trajectory.csv alone is written
    // while the episode flies.
    let (s, trace) = match (&a.out, a.plot) {
        (Some(_), true) => fly_traced(&sc).map(|(s, t)| (s, Some(t)))?,
        (Some(dir), false) => {
            ensure_dir(dir)?;
            (fly_to_csv(&sc, &dir.join("trajectory.csv"))?, None)
        }
        (None, _) => (fly_summary(&sc)?, None),
    };
    let doc = MetricsDoc::new(&sc, &s, a.reward.c1, a.reward.c2);
    if let Some(dir) = &a.out {
        ensure_dir(dir)?;
        if let Some(trace) = &trace {
            write_atomic(&dir.join("trajectory.csv"), |w| trace.write_csv(w))?;
        }
        let json = serde_json::to_string_pretty(&doc).expect("json");
        write_atomic(&dir.join("metrics.json"), |w| w.write_all(json.as_bytes()))?;
        if let (true, Some(trace)) = (a.plot, &trace) {
            let flight = swarmfield::report::figures::Flight::new(&sc, trace, &s);
            swarmfield::report::figures::flight_figures(dir, &flight, &figure_opts)?;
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
            outln!("{}", super::figures::wrote_line(dir, &a.figures))?;
        }
    }
    Ok(())
}

/// Flies `sc` at f64 writing `path` (trajectory.csv) as it goes, through a temporary file that
/// replaces `path` only when the whole flight is written; a numeric fault leaves no file.
fn fly_to_csv(sc: &Scenario, path: &std::path::Path) -> Result<EpisodeSummary> {
    let mut summary = None;
    let written = write_atomic(path, |w| {
        let mut csv = CsvTrace::new(w);
        let s = fly::<f64, _>(sc, &mut csv);
        csv.finish()?;
        let faulted = s.numeric_fault.is_some();
        summary = Some(s);
        if faulted {
            // Abandons the temporary file; the fault itself is reported below.
            return Err(std::io::Error::other("numeric fault"));
        }
        Ok(())
    });
    match summary {
        Some(s) => match &s.numeric_fault {
            Some(f) => Err(Error::Numeric(format!("{}: {f}", sc.source))),
            None => written.map(|()| s),
        },
        None => written.and(Err(Error::io(path, "the flight wrote nothing"))),
    }
}
