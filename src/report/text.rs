//! Text renderings shared by the front ends and the reports: the run summary, outcome and
//! collision lines, table cells and the sweep's top table. Pure functions of results.

use crate::output::compare::CompareRow;
use crate::scenario::Scenario;
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use crate::study::TopValidation;
use crate::tune::score::{ranking, CandidateStats};

/// Formats an optional time.
pub fn fmt_t(t: Option<f64>) -> String {
    t.map(|t| format!("{t:.2}")).unwrap_or_else(|| "-".into())
}

/// One line on a failed run whose UAVs `uavs` (0-based) were in a limit cycle.
pub fn oscillation_line(uavs: &[usize]) -> String {
    let names: Vec<String> = uavs.iter().map(|i| format!("UAV{}", i + 1)).collect();
    format!(
        "oscillating {} swung back and forth over the last trap window without progress: a limit cycle between obstacles too close together for the fields, not a standstill (docs/model.md 8.20)\n",
        names.join(", ")
    )
}

/// `n` and `noun`, plural unless `n` is 1: "1 UAV", "4 UAVs", "0 obstacles".
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// The scenario's size: "4 UAVs, 5 obstacles".
pub fn size(sc: &Scenario) -> String {
    format!(
        "{}, {}",
        count(sc.n(), "UAV"),
        count(sc.obstacles.len(), "obstacle")
    )
}

/// The two header lines of a run summary: the scenario with its size, and the controller.
pub fn scenario_lines(sc: &Scenario) -> String {
    format!(
        "scenario    {} ({})\ncontroller  {}\n",
        sc.name,
        size(sc),
        sc.controller_label()
    )
}

/// Minus infinity as text and CSV spell it (`-inf`), else `x` with `p` decimals.
pub fn fmt_reward(x: f64, p: usize) -> String {
    if x.is_finite() {
        format!("{x:.p$}")
    } else if x < 0.0 {
        "-inf".into()
    } else {
        "-".into()
    }
}

/// The table of `compare`: one line per controller, clearance as the surface gap.
pub fn compare_table(sc: &Scenario, rows: &[CompareRow], c1: f64, c2: f64) -> String {
    let mut o = format!(
        "scenario {} ({}), c1 = {c1}, c2 = {c2}\n",
        sc.name,
        size(sc)
    );
    let outcome = |r: &CompareRow| {
        if r.oscillating.is_empty() {
            r.summary.outcome_label()
        } else {
            "oscillating".into()
        }
    };
    // Columns as wide as their longest entry, so long labels (tuned weights) stay aligned.
    let wc = rows
        .iter()
        .map(|r| r.scenario.controller_label().len())
        .chain([26])
        .max()
        .unwrap_or(26);
    let wo = rows
        .iter()
        .map(|r| outcome(r).len())
        .chain([28])
        .max()
        .unwrap_or(28);
    o += &format!(
        "{:<wc$} {:<wo$} {:>7} {:>7} {:>7} {:>7} {:>8} {:>9}  escape\n",
        "controller", "outcome", "t [s]", "max d", "min d", "max chg", "min clr", "Reward"
    );
    for r in rows {
        let s = &r.summary;
        let esc = s
            .escape_uavs()
            .iter()
            .map(|i| (i + 1).to_string())
            .collect::<Vec<_>>()
            .join(",");
        o += &format!(
            "{:<wc$} {:<wo$} {:>7} {:>7.2} {:>7.2} {:>7.2} {:>8} {:>9}  {}\n",
            r.scenario.controller_label(),
            outcome(r),
            fmt_t(Some(s.t_end)),
            s.max_spacing,
            s.min_spacing,
            s.max_spacing_change,
            if s.min_clearance.is_finite() {
                format!("{:.2}", s.min_clearance)
            } else {
                "-".into()
            },
            fmt_reward(s.reward(c1, c2), 3),
            if esc.is_empty() { "-".into() } else { esc }
        );
    }
    o += "(t = mission time when arrived, else the time the run ended; d = UAV spacing in m; min clr = smallest gap between a UAV body and an obstacle surface in m)\n";
    // Settings a row flies at other values than the scenario (a weights file's extra keys).
    for r in rows {
        let changed: Vec<String> = crate::scenario::SettingKey::all()
            .into_iter()
            .filter(|k| !k.weight())
            .filter_map(|k| {
                let (a, b) = (sc.get(k), r.scenario.get(k));
                (a.to_bits() != b.to_bits()).then(|| format!("{k} = {b} (scenario: {a})"))
            })
            .collect();
        if !changed.is_empty() {
            o += &format!(
                "{}: {}\n",
                r.scenario.controller_label(),
                changed.join(", ")
            );
        }
    }
    o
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
    o += &scenario_lines(sc);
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
    o += &format!("control     peak |u| {:.3e} m/s^2", s.peak_control);
    if s.saturated_time > 0.0 {
        o += &format!(", at the actuator limit {:.2} s per UAV", s.saturated_time);
    }
    o += "\n";
    let esc: Vec<String> = (0..s.escape_entry.len())
        .filter_map(|i| {
            let first = s.escape_entry[i]?;
            let count = s.escape_entries.get(i).copied().unwrap_or(1);
            let last = s.escape_last_entry.get(i).copied().flatten();
            Some(match (count, last) {
                (2.., Some(last)) => format!(
                    "UAV{} {count} times (first at {first:.2} s, last at {last:.2} s)",
                    i + 1
                ),
                _ => format!("UAV{} at {first:.2} s", i + 1),
            })
        })
        .collect();
    o += &format!(
        "escape      {}\n",
        if esc.is_empty() {
            "none".to_string()
        } else {
            esc.join("; ")
        }
    );
    o += &format!(
        "reward      {} (c1 = {c1}, c2 = {c2})\n",
        fmt_reward(s.reward(c1, c2), 3)
    );
    o
}

/// The top-`k` table printed at the end of a sweep or merge.
pub fn top_table(stats: &[CandidateStats], k: usize) -> String {
    let order = ranking(stats);
    let opt = |x: f64, w: usize, p: usize| {
        if x.is_nan() {
            format!("{:>w$}", "-")
        } else if x == f64::NEG_INFINITY {
            format!("{:>w$}", "-inf")
        } else {
            format!("{x:>w$.p$}")
        }
    };
    let mut o = format!(
        "{:>4} {:>8} {:>8} {:>8} {:>6} {:>8} {:>7} {:>7} {:>10} {:>10} {:>7} {:>7} {:>7} {:>7}\n",
        "rank",
        "id",
        "wp",
        "wv",
        "wc",
        "success",
        "collide",
        "timeout",
        "reward",
        "strict",
        "t_f",
        "worst",
        "form e",
        "max chg"
    );
    for (r, &i) in order.iter().take(k).enumerate() {
        let s = &stats[i];
        o += &format!(
            "{:>4} {:>8} {:>8.4} {:>8.4} {:>6.3} {:>7.1}% {:>6.1}% {:>6.1}% {} {} {} {} {} {}\n",
            r + 1,
            s.id,
            s.weights.wp,
            s.weights.wv,
            s.weights.wc,
            100.0 * s.success_rate(),
            100.0 * s.collision_rate(),
            100.0 * s.timeout_rate(),
            opt(s.mean_reward_success, 10, 4),
            opt(s.mean_reward, 10, 4),
            opt(s.mean_tf, 7, 2),
            opt(s.worst_tf, 7, 2),
            opt(s.mean_formation_error, 7, 3),
            opt(s.mean_max_spacing_change, 7, 3),
        );
    }
    o += "(ranked by success rate, then mean Reward over the successful episodes (\"reward\"), then id; \"strict\" = mean Reward over all fields, -inf if any failed)\n";
    o
}

/// One line on a candidate re-flown in rapier (`sweep --validate-top`).
pub fn top_validation_line(v: &TopValidation) -> String {
    let a = &v.agreement;
    let w = v.stats.weights;
    format!(
            "candidate {} (wp {:.4}, wv {:.4}, wc {}): rapier contacts on {}/{} fields ({} contacts); f64 fast simulator and rapier agree on {}/{} verdicts ({} grazing, {} marginal, {} diverged, {} unexplained); the f32 sweep counted {} collisions",
            v.stats.id,
            w.wp,
            w.wv,
            w.wc,
            v.fields_with_contact,
            v.fields,
            v.contacts,
            a.agreeing(),
            a.episodes(),
            a.grazing,
            a.marginal,
            a.diverged,
            a.unexplained,
            v.stats.collided
        )
}

/// The hold-out table of `sweep --holdout`: each re-scored candidate's training and hold-out
/// rank, success rate and mean Reward over the successful episodes, in hold-out rank order.
pub fn holdout_table(r: &crate::tune::holdout::HoldoutReport) -> String {
    let opt = |x: f64, w: usize, p: usize| {
        if x.is_finite() {
            format!("{x:>w$.p$}")
        } else {
            format!("{:>w$}", "-")
        }
    };
    let mut o = format!(
        "{:>5} {:>5} {:>8} {:>8} {:>8} {:>6} {:>8} {:>10} {:>8} {:>15} {:>10} {:>7}\n",
        "hold",
        "train",
        "id",
        "wp",
        "wv",
        "wc",
        "train ok",
        "train rew",
        "held ok",
        "95% interval",
        "held rew",
        "t_f"
    );
    for row in &r.rows {
        let (t, h) = (&row.training, &row.holdout);
        o += &format!(
            "{:>5} {:>5} {:>8} {:>8.4} {:>8.4} {:>6.3} {:>7.1}% {} {:>7.1}% {:>15} {} {}{}\n",
            row.holdout_rank,
            row.training_rank,
            t.id,
            t.weights.wp,
            t.weights.wv,
            t.weights.wc,
            100.0 * t.success_rate(),
            opt(t.mean_reward_success, 10, 4),
            100.0 * h.success_rate(),
            format!(
                "[{:.1}, {:.1}]%",
                100.0 * row.success_ci95.0,
                100.0 * row.success_ci95.1
            ),
            opt(h.mean_reward_success, 10, 4),
            opt(h.mean_tf, 7, 2),
            if row.chosen { "  best.toml" } else { "" }
        );
    }
    o += &format!(
        "(hold-out fields {}..{}, never flown by the search; \"hold\" ranks by the sweep's rule on them, \"train\" is the search's order; rew = mean Reward over the successful episodes)\n",
        r.fields.start,
        r.fields.end - 1
    );
    o
}
