//! `swarmfield compare`: the paper's controller variants on one scenario.

use super::common::{load_scenario, Format, RewardArgs};
use super::io::outln;
use clap::Args;
use swarmfield::error::Result;
use swarmfield::output::metrics::MetricsDoc;
use swarmfield::report::text::fmt_t;
use swarmfield::study::compare;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Scenario file (default: the built-in paper scenario).
    pub scenario: Option<std::path::PathBuf>,
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub reward: RewardArgs,
}

pub fn run(a: CompareArgs) -> Result<()> {
    a.reward.check()?;
    let sc = load_scenario(a.scenario.as_deref())?;
    let rows = compare(&sc)?;
    if a.format == Format::Json {
        let docs: Vec<_> = rows
            .iter()
            .map(|(p, s)| MetricsDoc {
                preset: Some(p.name()),
                ..MetricsDoc::new(&sc.clone().with_preset(*p), s, a.reward.c1, a.reward.c2)
            })
            .collect();
        outln!("{}", serde_json::to_string_pretty(&docs).expect("json"))?;
        return Ok(());
    }
    outln!(
        "scenario {} ({} UAVs, {} obstacles), c1 = {}, c2 = {}",
        sc.name,
        sc.n(),
        sc.obstacles.len(),
        a.reward.c1,
        a.reward.c2
    )?;
    outln!(
        "{:<26} {:<28} {:>7} {:>7} {:>7} {:>7} {:>8} {:>9}  escape",
        "preset",
        "outcome",
        "t [s]",
        "max d",
        "min d",
        "max chg",
        "min clr",
        "Reward"
    )?;
    for (p, s) in &rows {
        let r = s.reward(a.reward.c1, a.reward.c2);
        let esc = s
            .escape_uavs()
            .iter()
            .map(|i| (i + 1).to_string())
            .collect::<Vec<_>>()
            .join(",");
        outln!(
            "{:<26} {:<28} {:>7} {:>7.2} {:>7.2} {:>7.2} {:>8} {:>9}  {}",
            p.name(),
            s.outcome_label(),
            fmt_t(Some(s.t_end)),
            s.max_spacing,
            s.min_spacing,
            s.max_spacing_change,
            if s.min_obstacle_distance.is_finite() {
                format!("{:.2}", s.min_obstacle_distance)
            } else {
                "-".into()
            },
            if r.is_finite() {
                format!("{r:.3}")
            } else {
                "-inf".into()
            },
            if esc.is_empty() { "-".into() } else { esc }
        )?;
    }
    outln!("(t = mission time when arrived, else the time the run ended; min clr = closest approach to an obstacle centre)")?;
    Ok(())
}
