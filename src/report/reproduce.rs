//! `swarmfield reproduce`: runs the paper's experiments and writes `report.md` with the figures
//! inline.
//!
//! Done here: the known environment (paper Tables 2-4, Figs. 7-9): the five controller presets on
//! the paper scenario (via [`crate::study::compare`]), a table beside the paper's reported
//! values (MODEL.md section 6) with one sentence per row saying whether the qualitative claim
//! holds, and each flight's figures.
//!
//! Every flight is validated by the rapier co-simulation ([`rapier_contacts`]); the unknown
//! environment section runs an RSHO sweep with the CPU tuner and flies its winner beside the HJB
//! weights ([`unknown_environment_section`]).
//!
//! The report is rewritten after every finished section (atomically), so an interrupted run keeps
//! what it finished. It contains no timestamps or absolute paths: the same options give the same
//! bytes.

use super::figures::{self, ContactMark, Flight};
use super::text::outcome_cell;
use crate::error::{Error, Result};
use crate::model::Weights;
use crate::progress::Progress;
use crate::scenario::ObstacleSpec;
use crate::scenario::{Preset, Scenario};
use crate::sim::{CollisionKind, EpisodeSummary, Outcome};
use crate::study::{compare, fly_traced};
use crate::tune::cpu::CpuEvaluator;
use crate::tune::files;
use crate::tune::score::ranking;
use crate::tune::sweep::{sweep, sweep_fields, SweepOptions, SweepSettings};
use std::path::{Path, PathBuf};

/// What `reproduce` was asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    /// Output directory (report.md and the figure folders).
    pub out: PathBuf,
    /// Small sweep (under a minute) instead of the full-size one.
    pub quick: bool,
    /// Seed of every random draw (random fields, RSHO candidates).
    pub seed: u64,
    /// Reward coefficients (MODEL.md section 5).
    pub c1: f64,
    pub c2: f64,
}

impl Options {
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            quick: false,
            seed: 1,
            c1: 0.5,
            c2: 0.1,
        }
    }
}

/// One finished section of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub title: String,
    /// Markdown body; figure links are relative to `report.md`.
    pub body: String,
}

/// How a qualitative claim of the paper fares in this run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Holds,
    Partly,
    DoesNotHold,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Partly => "partly holds",
            Verdict::DoesNotHold => "does not hold",
        }
    }
}

/// What the paper reports for one preset (MODEL.md section 6); `None` where it gives no number.
#[derive(Debug, Clone, Copy)]
pub struct PaperRow {
    pub figures: &'static str,
    pub outcome: &'static str,
    pub t_f: Option<f64>,
    pub max_spacing: Option<f64>,
    pub max_change: Option<f64>,
    /// The qualitative claim, as one short phrase.
    pub claim: &'static str,
}

/// The paper's known-environment results per preset.
pub fn paper_row(p: Preset) -> PaperRow {
    match p {
        Preset::Apf => PaperRow {
            figures: "7a, 8a",
            outcome: "fails: UAV1, UAV4 trapped at obstacle 1",
            t_f: None,
            max_spacing: None,
            max_change: None,
            claim: "conventional APF fails at obstacle 1",
        },
        Preset::ApfOptimal => PaperRow {
            figures: "7b",
            outcome: "fails: UAV3 hits obstacle 2",
            t_f: None,
            max_spacing: None,
            max_change: None,
            claim: "escape clears obstacle 1, then the slow conventional repulsion lets UAV3 hit obstacle 2",
        },
        Preset::IapfNonoptimal => PaperRow {
            figures: "7c, 8c, 9b",
            outcome: "arrives",
            t_f: Some(25.7),
            max_spacing: Some(12.0),
            max_change: Some(10.6),
            claim: "arrives, later than the optimal weights and with a badly deformed formation",
        },
        Preset::IapfOptimal => PaperRow {
            figures: "7d, 8d, 9c",
            outcome: "arrives",
            t_f: Some(17.48),
            max_spacing: Some(1.6),
            max_change: Some(1.18),
            claim: "arrives without collision, each velocity axis within vmax, faster (paper: 32 %) and tighter than non-optimal",
        },
        Preset::IapfOptimalNoInteruav => PaperRow {
            figures: "9a",
            outcome: "UAV2-UAV4 spacings reach zero (collisions)",
            t_f: None,
            max_spacing: None,
            max_change: None,
            claim: "without the inter-UAV field the UAVs collide",
        },
    }
}

/// Judges the paper's claim for preset `p` from this run's results `rows` (all five presets);
/// returns the verdict and one sentence saying why.
pub fn judge(p: Preset, rows: &[(Preset, EpisodeSummary)], vmax: f64) -> (Verdict, String) {
    let get = |q: Preset| rows.iter().find(|(r, _)| *r == q).map(|(_, s)| s);
    let Some(s) = get(p) else {
        return (Verdict::DoesNotHold, "not run".into());
    };
    let opt = get(Preset::IapfOptimal);
    let non = get(Preset::IapfNonoptimal);
    let hit_obstacle = |s: &EpisodeSummary| match s.collision {
        Some(c) if c.kind == CollisionKind::UavObstacle => Some((c.uav, c.other, c.t)),
        _ => None,
    };
    match p {
        Preset::Apf => match (s.outcome, hit_obstacle(s)) {
            (Outcome::Arrived, _) => (Verdict::DoesNotHold, format!("does not hold: the formation arrives at {:.2} s", s.t_end)),
            (Outcome::Collided, Some((u, 0, t))) => (
                Verdict::Holds,
                format!(
                    "holds: the mission fails at obstacle 1; where the paper's UAV1 and UAV4 stop in front of it, here UAV{} reaches the disc at {t:.2} s (with r = 0.5 m the conventional trap lies inside the disc, MODEL.md 8.8)",
                    u + 1
                ),
            ),
            (Outcome::Trapped | Outcome::Timeout, _) if s.stuck.iter().any(|&i| i == 0 || i == 3) => {
                (Verdict::Holds, format!("holds: {} stay short of the target ({})", uav_list(&s.stuck), s.outcome.name()))
            }
            _ => (Verdict::Partly, format!("partly holds: the mission fails, but not at obstacle 1 ({})", outcome_cell(s))),
        },
        Preset::ApfOptimal => match (s.outcome, hit_obstacle(s)) {
            (Outcome::Arrived, _) => (Verdict::DoesNotHold, format!("does not hold: the formation arrives at {:.2} s", s.t_end)),
            (Outcome::Collided, Some((2, 1, t))) => (Verdict::Holds, format!("holds: UAV3 hits obstacle 2 at {t:.2} s")),
            (Outcome::Collided, Some((u, 1, t))) => {
                (Verdict::Holds, format!("holds: the run ends at obstacle 2 (UAV{} at {t:.2} s; the paper names UAV3)", u + 1))
            }
            (Outcome::Collided, Some((u, o, t))) => (
                Verdict::Partly,
                format!(
                    "partly holds: conventional repulsion with escape still ends in a collision, but already at obstacle {} (UAV{} at {t:.2} s), before obstacle 2",
                    o + 1,
                    u + 1
                ),
            ),
            _ => (Verdict::Partly, format!("partly holds: the mission fails ({}), but not by hitting obstacle 2", outcome_cell(s))),
        },
        Preset::IapfNonoptimal => {
            let (Some(o), true) = (opt, s.success()) else {
                return (Verdict::DoesNotHold, format!("does not hold: {}", outcome_cell(s)));
            };
            let later = o.success() && s.t_end > o.t_end;
            let looser = s.max_spacing_change > o.max_spacing_change;
            let v = if later && looser { Verdict::Holds } else { Verdict::Partly };
            (
                v,
                format!(
                    "{}: arrives at {:.2} s (paper 25.7 s){}; max change {:.2} m vs {:.2} m with the optimal weights (paper 10.6 m vs 1.18 m)",
                    v.word(),
                    s.t_end,
                    if later { format!(", later than the optimal weights ({:.2} s)", o.t_end) } else { ", not later than the optimal weights".into() },
                    s.max_spacing_change,
                    o.max_spacing_change
                ),
            )
        }
        Preset::IapfOptimal => {
            if !s.success() {
                return (Verdict::DoesNotHold, format!("does not hold: {}", outcome_cell(s)));
            }
            let in_limit = s.peak_axis_speed <= vmax + 1e-9;
            let Some(n) = non.filter(|n| n.success()) else {
                return (Verdict::Partly, "partly holds: arrives, but the non-optimal run did not, so there is no time comparison".into());
            };
            let gain = 100.0 * (n.t_end - s.t_end) / n.t_end;
            let better = gain > 0.0 && s.max_spacing_change < n.max_spacing_change;
            let v = if in_limit && better { Verdict::Holds } else { Verdict::Partly };
            (
                v,
                format!(
                    "{}: arrives without collision at {:.2} s with peak |v| per axis {:.2} m/s, {:.1} % faster than non-optimal (paper 32 %) and with the smaller max change ({:.2} m vs {:.2} m)",
                    v.word(),
                    s.t_end,
                    s.peak_axis_speed,
                    gain,
                    s.max_spacing_change,
                    n.max_spacing_change
                ),
            )
        }
        Preset::IapfOptimalNoInteruav => match s.collision {
            Some(c) if c.kind == CollisionKind::UavUav => {
                (Verdict::Holds, format!("holds: UAV{} and UAV{} touch at {:.2} s", c.uav + 1, c.other + 1, c.t))
            }
            _ if s.success() => (
                Verdict::DoesNotHold,
                format!(
                    "does not hold: the formation arrives at {:.2} s and the closest pair stays {:.2} m apart (collision at 2ρ), so the consensus term alone keeps the UAVs apart here",
                    s.t_end, s.min_spacing
                ),
            ),
            _ => (Verdict::Partly, format!("partly holds: the run fails ({}), but not by UAVs touching", outcome_cell(s))),
        },
    }
}

fn uav_list(v: &[usize]) -> String {
    v.iter()
        .map(|i| format!("UAV{}", i + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Two decimals, "-inf" for minus infinity, and no "-0.00".
fn num(x: f64) -> String {
    if x.is_finite() {
        let s = format!("{x:.2}");
        if s == "-0.00" {
            "0.00".into()
        } else {
            s
        }
    } else if x > 0.0 {
        "inf".into()
    } else {
        "-inf".into()
    }
}

/// A markdown table cell: pipes escaped so they cannot split the row.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn opt_num(x: Option<f64>) -> String {
    x.map(|v| format!("{v}")).unwrap_or_else(|| "-".into())
}

/// The rapier2d co-simulation of `sc` (same controller, rigid bodies, default material),
/// returning every contact it recorded (empty = "0 contacts"). Every flight of the report
/// passes through here; its contacts are listed in the report and drawn on the flight's path map
/// at the touching UAV's position.
pub fn rapier_contacts(sc: &Scenario) -> Result<Option<Vec<ContactMark>>> {
    use crate::physics::{validate_episode, ValidateOptions};
    let opts = ValidateOptions {
        keep_traces: true,
        ..ValidateOptions::default()
    };
    let v = validate_episode(sc, &sc.obstacles, &opts)?;
    Ok(Some(figures::contact_marks(sc, &v)))
}

/// One line on a flight's rapier record.
fn contact_text(c: &Option<Vec<ContactMark>>) -> String {
    match c {
        None => "rapier validation: pending (the co-simulation is not in this build yet)".into(),
        Some(v) if v.is_empty() => "rapier validation: 0 contacts".into(),
        Some(v) => format!(
            "rapier validation: {} contact(s): {}",
            v.len(),
            v.iter()
                .map(|c| format!("{} at {:.2} s", c.what, c.t))
                .collect::<Vec<_>>()
                .join("; ")
        ),
    }
}

/// A flown, validated and drawn flight.
struct Flown {
    summary: EpisodeSummary,
    contacts: Option<Vec<ContactMark>>,
}

/// Flies `sc`, validates it ([`rapier_contacts`]) and writes its figures into `out/rel`.
fn fly_and_draw(out: &Path, rel: &str, sc: &Scenario, animate: bool) -> Result<Flown> {
    let (summary, trace) = fly_traced(sc)?;
    let contacts = rapier_contacts(sc)?;
    let marks = contacts.clone().unwrap_or_default();
    let flight = Flight::new(sc, &trace, &summary).with_contacts(&marks);
    figures::flight_figures(&out.join(rel), &flight, animate)?;
    Ok(Flown { summary, contacts })
}

/// Markdown for a flight's figures in `rel` (PNG inline, SVG linked).
fn figure_block(rel: &str, label: &str, gif: bool) -> String {
    let mut s = String::new();
    for (stem, what) in [
        (figures::PATH_MAP, "Path map"),
        (figures::VELOCITY, "Velocity"),
        (figures::SPACING, "Pair spacing"),
    ] {
        s += &format!("![{what}, {label}]({rel}/{stem}.png)\n[SVG]({rel}/{stem}.svg)\n\n");
    }
    if gif {
        s += &format!(
            "![Formation flight, {label}]({rel}/{})\n\n",
            figures::ANIMATION
        );
    }
    s
}

/// Section 1: the known environment, five presets.
/// Returns the section and each preset's verdict.
pub fn known_environment_section(
    opts: &Options,
    pb: &dyn Progress,
) -> Result<(Section, Vec<(Preset, Verdict)>)> {
    let sc = Scenario::default_paper();
    pb.message("known environment: flying the five presets");
    let rows = compare(&sc)?;
    let vmax = sc.phys.vmax;
    let mut flown = Vec::new();
    for (p, s) in &rows {
        pb.message(&format!("known environment: figures of {}", p.name()));
        let f = fly_and_draw(
            &opts.out,
            &format!("known/{}", p.name()),
            &sc.clone().with_preset(*p),
            *p == Preset::IapfOptimal,
        )?;
        // The figures and the table come from the same deterministic flight.
        if f.summary != *s {
            return Err(Error::Numeric(format!(
                "{}: two flights of the same preset differ",
                p.name()
            )));
        }
        flown.push(f);
        pb.inc(1);
    }
    let mut b = String::new();
    b += &format!(
        "Scenario `{}` ({}): {} UAVs, obstacles {}. Every preset flies with the MODEL.md defaults \
         (alpha_v = {:.3} s^-1, k_c = {} N, tie-break on, r + rho = {} m). Paper values from MODEL.md \
         section 6 are in parentheses; `-` where the paper gives no number.\n\n",
        sc.name,
        sc.description,
        sc.n(),
        sc.obstacles.iter().map(|o| format!("({}, {})", o.center[0], o.center[1])).collect::<Vec<_>>().join(", "),
        sc.phys.alpha_v,
        sc.phys.k_c,
        sc.phys.obstacle_radius + sc.phys.body_radius,
    );
    b += "| preset | paper fig. | outcome (paper) | t [s] (paper) | max spacing [m] (paper) | max change [m] (paper) | min clearance [m] | Reward | claim | verdict |\n";
    b += "|---|---|---|---|---|---|---|---|---|---|\n";
    let mut sentences = Vec::new();
    for ((p, s), _) in rows.iter().zip(&flown) {
        let pr = paper_row(*p);
        let (v, sentence) = judge(*p, &rows, vmax);
        b += &format!(
            "| {} | {} | {} ({}) | {} ({}) | {} ({}) | {} ({}) | {} | {} | {} | {} |\n",
            p.name(),
            pr.figures,
            cell(&outcome_cell(s)),
            cell(pr.outcome),
            num(s.t_end),
            opt_num(pr.t_f),
            num(s.max_spacing),
            opt_num(pr.max_spacing),
            num(s.max_spacing_change),
            opt_num(pr.max_change),
            num(s.min_clearance),
            num(s.reward(opts.c1, opts.c2)),
            cell(pr.claim),
            v.word()
        );
        sentences.push((*p, v, sentence));
    }
    b += "\n(t = mission time when arrived, else the time the run ended; min clearance = closest gap between a UAV body and an obstacle surface, 0 or less at a contact.)\n\n";
    for ((p, _, sentence), f) in sentences.iter().zip(&flown) {
        let pr = paper_row(*p);
        b += &format!("### {} (paper Fig. {})\n\n", p.name(), pr.figures);
        b += &format!("Paper: {}. Here: {}.\n\n", pr.claim, sentence);
        b += &format!("{}.\n\n", contact_text(&f.contacts));
        b += &figure_block(
            &format!("known/{}", p.name()),
            p.name(),
            *p == Preset::IapfOptimal,
        );
    }
    let verdicts = sentences.iter().map(|(p, v, _)| (*p, *v)).collect();
    Ok((
        Section {
            title: "Known environment (paper Tables 2-4, Figs. 7-9)".into(),
            body: b,
        },
        verdicts,
    ))
}

/// Fig. 9a equivalent: optimal IAPF without the inter-UAV field, with the rapier contact record
/// (listed and drawn on the path map).
pub fn fig9a_section(opts: &Options, pb: &dyn Progress) -> Result<Section> {
    pb.message("Fig. 9a: no inter-UAV field");
    let sc = Scenario::default_paper().with_preset(Preset::IapfOptimalNoInteruav);
    let rel = "fig9a";
    let f = fly_and_draw(&opts.out, rel, &sc, false)?;
    pb.inc(1);
    let s = &f.summary;
    let mut b = String::new();
    b += &format!(
        "Optimal IAPF with the inter-UAV field switched off. The paper reports the spacings of UAV2, UAV3 and UAV4 \
         reaching zero. Fast simulator: {}, closest pair {:.2} m (collision at 2ρ = {:.2} m).\n\n",
        outcome_cell(s),
        s.min_spacing,
        2.0 * sc.phys.body_radius
    );
    b += &format!("{}.\n\n", contact_text(&f.contacts));
    b += &format!(
        "![Pair spacing, no inter-UAV field]({rel}/{}.png)\n[SVG]({rel}/{}.svg)\n\n",
        figures::SPACING,
        figures::SPACING
    );
    b += &format!(
        "![Path map, no inter-UAV field]({rel}/{}.png)\n[SVG]({rel}/{}.svg)\n\n",
        figures::PATH_MAP,
        figures::PATH_MAP
    );
    Ok(Section {
        title: "Figure 9a: no inter-UAV field, contact record".into(),
        body: b,
    })
}

/// Sweep size of the unknown-environment section: `(candidates, fields)`, full or `--quick`.
pub fn sweep_size(quick: bool) -> (u64, u64) {
    if quick {
        (48, 6)
    } else {
        (1024, 64)
    }
}

/// The random field of Experiment 1 (index into the sweep's fields).
pub const EXP1_FIELD: u64 = 0;

/// The paper's unknown-environment numbers (MODEL.md section 6); `None` where it gives none.
struct PaperExp {
    t_f: Option<f64>,
    max_spacing: Option<f64>,
    min_spacing: Option<f64>,
    max_change: Option<f64>,
}

const NO_PAPER: PaperExp = PaperExp {
    t_f: None,
    max_spacing: None,
    min_spacing: None,
    max_change: None,
};

/// `(wp, wv, wc)` with at most four decimals: "(4.4447, 2.6185, 0.5)", "(2, 4, 0.5)".
fn weights_text(w: Weights) -> String {
    let short = |x: f64| {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    format!("({}, {}, {})", short(w.wp), short(w.wv), short(w.wc))
}

/// A score: four decimals, `-inf` for a failure, `-` for none.
fn score_text(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x.is_finite() {
        format!("{x:.4}")
    } else {
        "-inf".into()
    }
}

/// Judges Experiment 1 (the chosen weights on a random field): success, no collision (fast
/// simulator and rapier), each velocity axis within vmax.
fn judge_exp1(f: &Flown, vmax: f64) -> (Verdict, String) {
    let s = &f.summary;
    if !s.success() {
        return (
            Verdict::DoesNotHold,
            format!(
                "does not hold: the chosen weights do not arrive on this field ({})",
                outcome_cell(s)
            ),
        );
    }
    let contacts = f.contacts.as_ref().map_or(0, |c| c.len());
    let in_limit = s.peak_axis_speed <= vmax + 1e-9;
    let v = if contacts == 0 && in_limit {
        Verdict::Holds
    } else {
        Verdict::Partly
    };
    (
        v,
        format!(
            "{}: the chosen weights arrive at {:.2} s with {} rapier contact(s) and peak |v| per axis {:.2} m/s (limit {vmax}); the spacing numbers belong to another field (the paper's is not published): within [{:.2}, {:.2}] m, max change {:.2} m here (paper [0.76, 1.46] m, 0.24 m)",
            v.word(),
            s.t_end,
            contacts,
            s.peak_axis_speed,
            s.min_spacing,
            s.max_spacing,
            s.max_spacing_change
        ),
    )
}

/// Judges Experiment 2 (Table 4 field): the chosen weights arrive and are faster than HJB.
fn judge_exp2(rsho: &EpisodeSummary, hjb: &EpisodeSummary) -> (Verdict, String) {
    if !rsho.success() {
        return (
            Verdict::DoesNotHold,
            format!(
                "does not hold: the chosen weights do not arrive ({})",
                outcome_cell(rsho)
            ),
        );
    }
    if !hjb.success() {
        return (
            Verdict::Partly,
            format!("partly holds: the chosen weights arrive at {:.2} s, but the HJB weights do not ({}), so there is no time comparison", rsho.t_end, outcome_cell(hjb)),
        );
    }
    let gain = hjb.t_end - rsho.t_end;
    if gain > 0.0 {
        (
            Verdict::Holds,
            format!(
                "holds: the chosen weights arrive at {:.2} s, {:.2} s before the HJB weights ({:.2} s; paper 17.32 s vs 17.48 s, 0.16 s); max spacing change {:.2} m vs {:.2} m with HJB ({})",
                rsho.t_end,
                gain,
                hjb.t_end,
                rsho.max_spacing_change,
                hjb.max_spacing_change,
                if rsho.max_spacing_change > hjb.max_spacing_change {
                    "larger, as the paper reports"
                } else {
                    "not larger, unlike the paper"
                }
            ),
        )
    } else {
        (
            Verdict::DoesNotHold,
            format!(
                "does not hold: the chosen weights arrive at {:.2} s, not before the HJB weights ({:.2} s; paper 17.32 s vs 17.48 s)",
                rsho.t_end, hjb.t_end
            ),
        )
    }
}

/// One row of the experiments table.
fn exp_row(
    exp: &str,
    who: &str,
    w: Weights,
    f: &Flown,
    paper: &PaperExp,
    c1: f64,
    c2: f64,
) -> String {
    let s = &f.summary;
    let p = |x: Option<f64>| x.map(|v| format!(" ({v})")).unwrap_or_default();
    let contacts = f.contacts.as_ref().map_or(0, |c| c.len());
    format!(
        "| {exp} | {who} {} | {} | {}{} | {}{} | {}{} | {}{} | {} | {} | {} |\n",
        weights_text(w),
        cell(&outcome_cell(s)),
        num(s.t_end),
        p(paper.t_f),
        num(s.max_spacing),
        p(paper.max_spacing),
        num(s.min_spacing),
        p(paper.min_spacing),
        num(s.max_spacing_change),
        p(paper.max_change),
        num(s.min_clearance),
        num(s.reward(c1, c2)),
        contacts
    )
}

/// The unknown environment (paper Sec. 4.2): an RSHO sweep (full size, or small with
/// `opts.quick`) seeded by `opts.seed` with the CPU tuner, its chosen weights and the sweep
/// scatter (into `opts.out/unknown`), then the flight of those weights on a random field of the
/// sweep (Experiment 1) and on the Table 4 field (Experiment 2), each beside the HJB weights
/// (2, 4, 0.5) and each through `fly_and_draw` (validated by rapier and drawn). Returns the
/// section and the two experiments' verdicts.
pub fn unknown_environment_section(
    opts: &Options,
    pb: &dyn Progress,
) -> Result<(Section, Vec<(&'static str, Verdict)>)> {
    let sc = Scenario::default_paper();
    let vmax = sc.phys.vmax;
    let (n_cand, n_fields) = sweep_size(opts.quick);
    let hjb = Weights::OPTIMAL;
    let mut set = SweepSettings::paper(opts.seed, n_cand, n_fields);
    set.c1 = opts.c1;
    set.c2 = opts.c2;
    set.sampler.include = vec![hjb];
    // The sweep and the four flights.
    pb.add_length(5);
    pb.message(&format!(
        "unknown environment: RSHO sweep, {n_cand} candidates x {n_fields} fields"
    ));
    let mut ev = CpuEvaluator::new(None)?;
    let r = sweep(&sc, &set, &SweepOptions::default(), &mut ev, 0)?;
    if !r.complete {
        return Err(Error::Interrupted("the RSHO sweep stopped early".into()));
    }
    // Throughput is machine-dependent, so it goes to stderr, never into the report.
    pb.note(&format!(
        "reproduce: RSHO sweep {} episodes, {} UAV-steps in {:.2} s: {:.3e} UAV-steps/s ({})",
        r.episodes_run,
        r.uav_steps_run,
        r.wall_s,
        r.uav_steps_per_s(),
        r.backend
    ));
    pb.inc(1);

    let dir = opts.out.join("unknown");
    crate::output::ensure_dir(&dir)?;
    let fields = sweep_fields(&sc, &set)?;
    // The sweep's own records, so the ranking can be checked without rerunning it.
    let mut csv = String::from(files::CSV_HEADER);
    csv.push('\n');
    for s in &r.stats {
        csv += &files::csv_row(s);
        csv.push('\n');
    }
    files::write_file(&dir.join(files::CANDIDATES_CSV), &csv)?;
    files::write_file(
        &dir.join(files::FIELDS_JSON),
        &files::fields_json(&set.field_spec, set.seed, &fields),
    )?;
    let order = ranking(&r.stats);
    let best = r.stats[order[0]].clone();
    files::write_best(&dir, &best, &set, "reproduce: best of all candidates")?;
    let hjb_rank = order
        .iter()
        .position(|&i| r.stats[i].id == 0)
        .map(|k| k + 1)
        .unwrap_or(0);
    let hjb_stats = r.stats.iter().find(|s| s.id == 0).cloned();
    let title = format!(
        "RSHO sweep: {n_cand} candidates x {n_fields} random fields, seed {}",
        opts.seed
    );
    figures::sweep_scatter_of(&dir, &r.stats, &title)?;

    // Experiment 1: field EXP1_FIELD of the sweep.
    let field = &fields[EXP1_FIELD as usize];
    let mut sc1 = sc.clone();
    sc1.name = format!("random field {EXP1_FIELD}");
    sc1.description = format!(
        "field {EXP1_FIELD} of the sweep (seed {}): {} obstacles, r = {} m",
        opts.seed,
        field.centers.len(),
        field.radius
    );
    sc1.obstacles = field
        .centers
        .iter()
        .map(|&c| ObstacleSpec {
            center: c,
            radius: field.radius,
        })
        .collect();
    sc1.random_field = None;
    let sc2 = Scenario::default_paper();
    let mut flights = Vec::new();
    for (rel, base, w, what) in [
        ("unknown/exp1-rsho", &sc1, best.weights, "Experiment 1"),
        ("unknown/exp1-hjb", &sc1, hjb, "Experiment 1"),
        ("unknown/exp2-rsho", &sc2, best.weights, "Experiment 2"),
        ("unknown/exp2-hjb", &sc2, hjb, "Experiment 2"),
    ] {
        pb.message(&format!("unknown environment: {what}, {rel}"));
        flights.push(fly_and_draw(
            &opts.out,
            rel,
            &base.clone().with_weights(w),
            false,
        )?);
        pb.inc(1);
    }
    let (v1, s1) = judge_exp1(&flights[0], vmax);
    let (v2, s2) = judge_exp2(&flights[2].summary, &flights[3].summary);

    let mut b = String::new();
    b += &format!(
        "RSHO random search (MODEL.md section 5) with the CPU tuner: {} sweep, {n_cand} candidates (wp uniform in [{}, {}), \
         wv in [{}, {}), wc = {}, draws violating R1 redrawn; candidate 0 is the HJB weights (2, 4, 0.5), included as a fixed \
         candidate) x {n_fields} random fields (standard generator: {} obstacles of r = {} m each), seed {}, c1 = {}, \
         c2 = {}; {} episodes in f32. Ranking: success rate, then mean Reward over the successful episodes, then id. \
         The sweep's rows are in [unknown/candidates.csv](unknown/candidates.csv), its fields in \
         [unknown/fields.json](unknown/fields.json), the winner in [unknown/best.toml](unknown/best.toml).\n\n",
        if opts.quick { "a small (`--quick`)" } else { "a full-size" },
        set.sampler.wp[0],
        set.sampler.wp[1],
        set.sampler.wv[0],
        set.sampler.wv[1],
        set.sampler.wc,
        set.field_spec.count,
        set.field_spec.radius,
        opts.seed,
        opts.c1,
        opts.c2,
        r.episodes_run,
    );
    b += &format!(
        "**Chosen weights: (wp, wv, wc) = {}** (candidate {}), success {}/{} fields ({:.1} %), mean Reward over the \
         successful episodes {}, paper-strict mean Reward {}, mean t_f {} s over the successful episodes.\n\n",
        weights_text(best.weights),
        best.id,
        best.arrived,
        best.episodes,
        100.0 * best.success_rate(),
        score_text(best.mean_reward_success),
        score_text(best.mean_reward),
        num(best.mean_tf),
    );
    // A winner at the edge of the sampled box says the box, not the search, limited it.
    let edge = |name: &str, x: f64, r: [f64; 2]| {
        let m = 0.02 * (r[1] - r[0]);
        let end = if x < r[0] + m {
            "lower"
        } else if x > r[1] - m {
            "upper"
        } else {
            return None;
        };
        Some(format!(
            "{name} = {x:.4} at the {end} end of [{}, {})",
            r[0], r[1]
        ))
    };
    let edges: Vec<String> = [
        edge("wp", best.weights.wp, set.sampler.wp),
        edge("wv", best.weights.wv, set.sampler.wv),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !edges.is_empty() {
        b += &format!(
            "The winner lies at the edge of the sampled box ({}): a wider range might score higher; the box is \
             MODEL.md section 5's.\n\n",
            edges.join(", ")
        );
    }
    if let Some(h) = &hjb_stats {
        b += &format!(
            "The HJB weights (2, 4, 0.5) rank {hjb_rank} of {n_cand}: success {}/{} fields, mean Reward over the successful \
             episodes {}, paper-strict {}.\n\n",
            h.arrived,
            h.episodes,
            score_text(h.mean_reward_success),
            score_text(h.mean_reward),
        );
    }
    b += &format!(
        "![RSHO sweep scatter](unknown/{0}.png)\n[SVG](unknown/{0}.svg)\n\n",
        figures::SWEEP
    );
    b += &format!(
        "Both weight sets then fly in f64 (the fast simulator of the known-environment section), each validated with rapier: \
         Experiment 1 on field {EXP1_FIELD} of the sweep (obstacles {}), Experiment 2 on the Table 4 field (its HJB flight is the `iapf-optimal` \
         flight of section 1). Paper values (MODEL.md section 6) in parentheses.\n\n",
        sc1.obstacles
            .iter()
            .map(|o| format!("({:.2}, {:.2})", o.center[0], o.center[1]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    b += "| experiment | weights (wp, wv, wc) | outcome | t_f [s] | max spacing [m] | min spacing [m] | max change [m] | min clearance [m] | Reward | rapier contacts |\n";
    b += "|---|---|---|---|---|---|---|---|---|---|\n";
    let exp1_paper = PaperExp {
        t_f: None,
        max_spacing: Some(1.46),
        min_spacing: Some(0.76),
        max_change: Some(0.24),
    };
    let exp2_rsho = PaperExp {
        t_f: Some(17.32),
        ..NO_PAPER
    };
    let exp2_hjb = PaperExp {
        t_f: Some(17.48),
        ..NO_PAPER
    };
    let (c1, c2) = (opts.c1, opts.c2);
    b += &exp_row(
        "1 (random field)",
        "RSHO",
        best.weights,
        &flights[0],
        &exp1_paper,
        c1,
        c2,
    );
    b += &exp_row(
        "1 (random field)",
        "HJB",
        hjb,
        &flights[1],
        &NO_PAPER,
        c1,
        c2,
    );
    b += &exp_row(
        "2 (Table 4 field)",
        "RSHO",
        best.weights,
        &flights[2],
        &exp2_rsho,
        c1,
        c2,
    );
    b += &exp_row(
        "2 (Table 4 field)",
        "HJB",
        hjb,
        &flights[3],
        &exp2_hjb,
        c1,
        c2,
    );
    b += "\n(The paper's field of Experiment 1 is its own random draw, so its spacing numbers are a reference for the size, not the digit.)\n\n";
    for (label, head, paper, sentence, idx) in [
        (
            "Experiment 1",
            "Experiment 1: random field (paper Figs. 11-13)",
            "success without collision, speeds within 3 m/s, spacing between 0.76 m and 1.46 m, max change 0.24 m",
            &s1,
            [0usize, 1],
        ),
        (
            "Experiment 2",
            "Experiment 2: Table 4 field (paper Figs. 14-15)",
            "the RSHO weights arrive in 17.32 s, 0.16 s before the HJB weights (17.48 s), with larger spacing variation",
            &s2,
            [2, 3],
        ),
    ] {
        b += &format!("### {head}\n\nPaper: {paper}. Here: {sentence}.\n\n");
        for (k, who) in idx.iter().zip(["chosen weights", "HJB weights"]) {
            let rel = ["unknown/exp1-rsho", "unknown/exp1-hjb", "unknown/exp2-rsho", "unknown/exp2-hjb"][*k];
            b += &format!("{who}: {}.\n\n", contact_text(&flights[*k].contacts));
            b += &figure_block(rel, &format!("{label}, {who}"), false);
        }
    }
    Ok((
        Section {
            title: "Unknown environment (paper Sec. 4.2, Figs. 11-15)".into(),
            body: b,
        },
        vec![
            ("Experiment 1 (random field)", v1),
            ("Experiment 2 (Table 4 field)", v2),
        ],
    ))
}

/// The closing section: what reproduces, what does not, and why.
fn closing_section(known: &[(Preset, Verdict)], unknown: &[(&'static str, Verdict)]) -> Section {
    let mut b = String::new();
    let list = |v: Verdict| {
        known
            .iter()
            .filter(|(_, w)| *w == v)
            .map(|(p, _)| format!("`{}`", p.name()))
            .chain(
                unknown
                    .iter()
                    .filter(|(_, w)| *w == v)
                    .map(|(e, _)| e.to_string()),
            )
            .collect::<Vec<_>>()
    };
    for (v, head) in [
        (Verdict::Holds, "Claims that hold"),
        (Verdict::Partly, "Claims that partly hold"),
        (Verdict::DoesNotHold, "Claims that do not hold"),
    ] {
        let l = list(v);
        b += &format!(
            "- {head}: {}.\n",
            if l.is_empty() {
                "none".into()
            } else {
                l.join(", ")
            }
        );
    }
    b += "\nEvery flight above was also flown in the rapier2d co-simulation; its contact record is given beside each \
          flight (\"0 contacts\" or the list).\n";
    b += "\nWhy results differ from the paper (choices of MODEL.md section 8): Table 4 is de-duplicated to two \
          obstacles (8.9); a deterministic tie-break breaks the mirror-symmetric deadlock of the paper's own start \
          (8.2); the common mode is damped with alpha_v = 0.663 s^-1 so the formation stops at the goal (8.3); the \
          inter-UAV field acts as an acceleration with k_c = 50 (8.6); obstacles have radius r = 0.5 m, which the \
          paper does not report (8.8). Arrival means every UAV within 0.5 m of its target, so mission times are not \
          comparable to the digit.\n";
    b += "\nUnknown environment: the paper does not publish its random fields, its sweep size or its chosen \
          weights, so Experiment 1 flies a field of this run's own generator (MODEL.md section 5) and the chosen \
          weights are this sweep's winner; what can be compared is the kind of result (success without collision, \
          spacing of the order of a metre, a small time gain over HJB on the Table 4 field), not the numbers. The \
          sweep ranks by success rate before Reward (MODEL.md section 5) and scores in f32, while the flights \
          above run in f64, so a rare verdict of the sweep can differ from its flight (MODEL.md section 7). The \
          README's \"Departures\" section lists every departure of this implementation from the paper.\n";
    Section {
        title: "What reproduces and what does not".into(),
        body: b,
    }
}

/// Assembles the report text from finished sections; `pending` names those not yet run.
fn render(opts: &Options, sections: &[Section], pending: &[&str]) -> String {
    let mut s = String::new();
    s += "# swarmfield reproduction report\n\n";
    s += "Li et al., \"Multi-UAV Obstacle Avoidance and Formation Control in Unknown Environments\", Drones 2024, 8, 714, \
          reproduced with the specification in MODEL.md.\n\n";
    s += &format!(
        "swarmfield {}; command `swarmfield reproduce --out <DIR> --seed {}{}`; Reward coefficients c1 = {}, c2 = {}.\n\n",
        env!("CARGO_PKG_VERSION"),
        opts.seed,
        if opts.quick { " --quick" } else { "" },
        opts.c1,
        opts.c2
    );
    for (k, sec) in sections.iter().enumerate() {
        s += &format!("## {}. {}\n\n{}\n", k + 1, sec.title, sec.body);
    }
    if !pending.is_empty() {
        s += &format!(
            "## Not finished\n\nThis run stopped before: {}.\n",
            pending.join(", ")
        );
    }
    s
}

/// Writes `text` to `path` through a temporary file, so a reader never sees half a report.
fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("md.tmp");
    std::fs::write(&tmp, text).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// Runs every section and writes `opts.out/report.md`; returns its path.
pub fn reproduce(opts: &Options, pb: &dyn Progress) -> Result<PathBuf> {
    crate::output::ensure_dir(&opts.out)?;
    let report = opts.out.join("report.md");
    // Five presets and the Fig. 9a flight; the unknown environment adds its work with `inc_length`.
    pb.add_length(6);
    let mut sections = Vec::new();
    let save = |sections: &[Section], pending: &[&str]| {
        write_atomic(&report, &render(opts, sections, pending))
    };

    let (known, verdicts) = known_environment_section(opts, pb)?;
    sections.push(known);
    save(
        &sections,
        &["Figure 9a", "unknown environment", "closing section"],
    )?;
    sections.push(fig9a_section(opts, pb)?);
    save(&sections, &["unknown environment", "closing section"])?;
    let (unknown, unknown_verdicts) = unknown_environment_section(opts, pb)?;
    sections.push(unknown);
    save(&sections, &["closing section"])?;
    sections.push(closing_section(&verdicts, &unknown_verdicts));
    save(&sections, &[])?;
    pb.finish();
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Collision;

    fn summary(outcome: Outcome, t: f64, change: f64) -> EpisodeSummary {
        EpisodeSummary {
            outcome,
            steps: (t / 0.01) as u32,
            t_end: t,
            mission_time: (outcome == Outcome::Arrived).then_some(t),
            collision: None,
            formation_error_integral: 1.0,
            min_clearance: 2.0,
            min_obstacle_distance: 2.5,
            min_spacing: 0.5,
            max_spacing: 1.5,
            max_spacing_change: change,
            control_effort: 1.0,
            path_length: vec![28.0; 4],
            peak_speed: 3.0,
            peak_axis_speed: 3.0,
            mode_time: vec![[0.0; 3]; 4],
            arrival_time: vec![None; 4],
            escape_entry: vec![None; 4],
            stuck: vec![],
            numeric_fault: None,
        }
    }

    fn collided(t: f64, kind: CollisionKind, uav: usize, other: usize) -> EpisodeSummary {
        let mut s = summary(Outcome::Collided, t, 0.1);
        s.collision = Some(Collision {
            t,
            kind,
            uav,
            other,
        });
        s
    }

    #[test]
    fn verdicts_follow_the_results_not_the_preset() {
        let good = vec![
            (Preset::Apf, collided(2.0, CollisionKind::UavObstacle, 0, 0)),
            (
                Preset::ApfOptimal,
                collided(9.0, CollisionKind::UavObstacle, 2, 1),
            ),
            (Preset::IapfNonoptimal, summary(Outcome::Arrived, 25.0, 3.0)),
            (Preset::IapfOptimal, summary(Outcome::Arrived, 20.0, 0.5)),
            (
                Preset::IapfOptimalNoInteruav,
                collided(5.0, CollisionKind::UavUav, 1, 2),
            ),
        ];
        for p in Preset::ALL {
            assert_eq!(
                judge(p, &good, 3.0).0,
                Verdict::Holds,
                "{p}: {}",
                judge(p, &good, 3.0).1
            );
        }
        // Swap the roles: optimal slower and looser than non-optimal, conventional APF arrives,
        // no-inter-UAV run arrives.
        let bad = vec![
            (Preset::Apf, summary(Outcome::Arrived, 22.0, 0.2)),
            (
                Preset::ApfOptimal,
                collided(2.6, CollisionKind::UavObstacle, 0, 0),
            ),
            (Preset::IapfNonoptimal, summary(Outcome::Arrived, 20.0, 0.5)),
            (Preset::IapfOptimal, summary(Outcome::Arrived, 25.0, 3.0)),
            (
                Preset::IapfOptimalNoInteruav,
                summary(Outcome::Arrived, 23.0, 0.6),
            ),
        ];
        assert_eq!(judge(Preset::Apf, &bad, 3.0).0, Verdict::DoesNotHold);
        assert_eq!(judge(Preset::ApfOptimal, &bad, 3.0).0, Verdict::Partly);
        assert_eq!(judge(Preset::IapfNonoptimal, &bad, 3.0).0, Verdict::Partly);
        assert_eq!(judge(Preset::IapfOptimal, &bad, 3.0).0, Verdict::Partly);
        assert_eq!(
            judge(Preset::IapfOptimalNoInteruav, &bad, 3.0).0,
            Verdict::DoesNotHold
        );
        // A speed above vmax breaks the optimal claim.
        let mut fast = good.clone();
        fast[3].1.peak_axis_speed = 3.5;
        assert_eq!(judge(Preset::IapfOptimal, &fast, 3.0).0, Verdict::Partly);
    }

    #[test]
    fn experiment_verdicts_follow_the_results() {
        let fast = summary(Outcome::Arrived, 17.3, 0.6);
        let slow = summary(Outcome::Arrived, 17.5, 0.5);
        assert_eq!(judge_exp2(&fast, &slow).0, Verdict::Holds);
        assert!(judge_exp2(&fast, &slow)
            .1
            .contains("larger, as the paper reports"));
        assert_eq!(judge_exp2(&slow, &fast).0, Verdict::DoesNotHold);
        let failed = collided(3.0, CollisionKind::UavObstacle, 1, 0);
        assert_eq!(judge_exp2(&failed, &slow).0, Verdict::DoesNotHold);
        assert_eq!(judge_exp2(&fast, &failed).0, Verdict::Partly);

        let flown = |s: EpisodeSummary, contacts: usize| Flown {
            summary: s,
            contacts: Some(
                (0..contacts)
                    .map(|_| ContactMark {
                        t: 1.0,
                        pos: [0.0, 0.0],
                        what: "UAV1 - obstacle 1".into(),
                    })
                    .collect(),
            ),
        };
        assert_eq!(judge_exp1(&flown(fast.clone(), 0), 3.0).0, Verdict::Holds);
        // A rapier contact or a speed above vmax breaks the claim.
        assert_eq!(judge_exp1(&flown(fast.clone(), 1), 3.0).0, Verdict::Partly);
        let mut too_fast = fast.clone();
        too_fast.peak_axis_speed = 3.2;
        assert_eq!(judge_exp1(&flown(too_fast, 0), 3.0).0, Verdict::Partly);
        assert_eq!(judge_exp1(&flown(failed, 0), 3.0).0, Verdict::DoesNotHold);
    }

    #[test]
    fn weights_are_printed_short() {
        assert_eq!(weights_text(Weights::OPTIMAL), "(2, 4, 0.5)");
        let w = Weights {
            wp: 4.994_512_3,
            wv: 2.338_7,
            wc: 0.5,
        };
        assert_eq!(weights_text(w), "(4.9945, 2.3387, 0.5)");
    }

    #[test]
    fn contact_text_says_zero_or_lists() {
        assert!(contact_text(&None).contains("pending"));
        assert!(contact_text(&Some(vec![])).contains("0 contacts"));
        let c = vec![ContactMark {
            t: 1.5,
            pos: [1.0, 2.0],
            what: "UAV2 - UAV3".into(),
        }];
        assert!(contact_text(&Some(c)).contains("UAV2 - UAV3 at 1.50 s"));
    }
}
