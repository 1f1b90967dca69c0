//! `swarmfield run`: fly one scenario with the fast simulator.

use super::common::{Format, RewardArgs, ScenarioArgs};
use crate::error::{Error, Result};
use crate::output::{ensure_dir, metrics_json::metrics_json, trace::Trace};
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use clap::Args;
use std::path::PathBuf;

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

/// Flies `sc` at f64 with a full trace; a numeric fault is an error, never a silent NaN.
pub fn fly_traced(sc: &Scenario) -> Result<(EpisodeSummary, Trace)> {
    let mut trace = Trace::new(sc.n());
    let s = sc.fly::<f64, _>(&mut trace);
    if let Some(f) = &s.numeric_fault {
        return Err(Error::Numeric(format!("{}: {f}", sc.source)));
    }
    Ok((s, trace))
}

pub fn run(a: RunArgs) -> Result<()> {
    a.reward.check()?;
    if a.plot && a.out.is_none() {
        return Err(Error::Usage(
            "--plot needs --out DIR (the directory the figures are written to)".into(),
        ));
    }
    let sc = a.scenario.load()?;
    let (s, trace) = fly_traced(&sc)?;
    let doc = metrics_json(&sc, &s, a.reward.c1, a.reward.c2);
    if let Some(dir) = &a.out {
        ensure_dir(dir)?;
        let p = dir.join("trajectory.csv");
        let f = std::fs::File::create(&p).map_err(|e| Error::io(&p, e))?;
        trace
            .write_csv(std::io::BufWriter::new(f))
            .map_err(|e| Error::io(&p, e))?;
        let p = dir.join("metrics.json");
        std::fs::write(&p, serde_json::to_string_pretty(&doc).expect("json"))
            .map_err(|e| Error::io(&p, e))?;
        if a.plot {
            let flight = crate::report::figures::Flight::new(&sc, &trace, &s);
            crate::report::figures::flight_figures(dir, &flight, true)?;
        }
    }
    match a.format {
        Format::Json => println!("{}", serde_json::to_string_pretty(&doc).expect("json")),
        Format::Text => print!("{}", summary_text(&sc, &s, a.reward.c1, a.reward.c2)),
    }
    if let (Some(dir), Format::Text) = (&a.out, a.format) {
        println!(
            "wrote {}/trajectory.csv and {}/metrics.json",
            dir.display(),
            dir.display()
        );
        if a.plot {
            println!(
                "wrote {}/{{path_map,velocity,spacing}}.{{svg,png}} and {}/formation.gif",
                dir.display(),
                dir.display()
            );
        }
    }
    Ok(())
}

/// One readable line per collision.
pub fn collision_line(s: &EpisodeSummary) -> Option<String> {
    s.collision.map(|c| match c.kind {
        CollisionKind::UavObstacle => format!(
            "UAV{} hit obstacle {} at t = {:.2} s",
            c.uav + 1,
            c.other + 1,
            c.t
        ),
        CollisionKind::UavUav => format!(
            "UAV{} and UAV{} touched at t = {:.2} s",
            c.uav + 1,
            c.other + 1,
            c.t
        ),
    })
}

/// The readable summary of a run.
pub fn summary_text(sc: &Scenario, s: &EpisodeSummary, c1: f64, c2: f64) -> String {
    let mut o = String::new();
    let uavs = |v: &[usize]| {
        v.iter()
            .map(|i| format!("UAV{}", i + 1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    o += &format!(
        "scenario    {} ({} UAVs, {} obstacles)\ncontroller  {}\n",
        sc.name,
        sc.n(),
        sc.obstacles.len(),
        sc.controller_label()
    );
    let outcome = match s.outcome {
        Outcome::Arrived => format!("arrived, mission time t_f = {:.2} s", s.t_end),
        Outcome::Collided => format!("collided: {}", collision_line(s).unwrap_or_default()),
        Outcome::Trapped => format!(
            "trapped at t = {:.2} s: {} stopped short of the target",
            s.t_end,
            uavs(&s.stuck)
        ),
        Outcome::Timeout => format!(
            "timed out at {:.2} s: {} not within tolerance",
            s.t_end,
            uavs(&s.stuck)
        ),
        Outcome::NumericFault => format!(
            "numeric fault: {}",
            s.numeric_fault.clone().unwrap_or_default()
        ),
    };
    o += &format!("outcome     {outcome}\n");
    o += &format!(
        "spacing     min {:.2} m, max {:.2} m, max change {:.2} m\n",
        s.min_spacing, s.max_spacing, s.max_spacing_change
    );
    if !sc.obstacles.is_empty() {
        o += &format!(
            "clearance   {:.2} m to an obstacle surface ({:.2} m to a centre)\n",
            s.min_clearance, s.min_obstacle_distance
        );
    }
    o += &format!(
        "formation   error integral {:.3} m s, control effort {:.1} m^2/s^3, peak speed {:.2} m/s (axis {:.2})\n",
        s.formation_error_integral, s.control_effort, s.peak_speed, s.peak_axis_speed
    );
    let esc: Vec<String> = s
        .escape_entry
        .iter()
        .enumerate()
        .filter_map(|(i, t)| t.map(|t| format!("UAV{} at {:.2} s", i + 1, t)))
        .collect();
    o += &format!(
        "escape      {}\n",
        if esc.is_empty() {
            "none".to_string()
        } else {
            esc.join(", ")
        }
    );
    let r = s.reward(c1, c2);
    o += &format!(
        "reward      {} (c1 = {c1}, c2 = {c2})\n",
        if r.is_finite() {
            format!("{r:.3}")
        } else {
            "-inf".into()
        }
    );
    o
}
