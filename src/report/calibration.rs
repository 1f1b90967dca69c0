//! `swarmfield reproduce --calibrate`: runs the calibration study
//! ([`crate::study::calibrate::calibrate`]) and writes `calibration.md`, `calibration.json`
//! ([`crate::output::calibration`]) and `paper_known_calibrated.toml` (the paper scenario under
//! the calibrated setting, which `run`, `compare`, `validate` and `reproduce` read).
//!
//! Sections of `calibration.md`: what was searched (ranges and reasons, the objective), the
//! calibrated setting, the paper's numbers and outcomes under it beside the defaults, which
//! claims hold, the sensitivity table, the conclusion, and the unknown-environment experiments
//! under both settings. No timestamps or absolute paths: the same options give the same bytes.

use crate::error::{Error, Result};
use crate::output::calibration::CalibrationDoc;
use crate::output::calibration_log::CalibrationLog;
use crate::output::rundir::Mode;
use crate::progress::Progress;
use crate::scenario::resolved::resolved_toml;
use crate::scenario::Preset;
use crate::study::calibrate::{
    calibrate as run_study, clamp_name, relative_error, CalibrateOptions, CalibrationStudy,
    Evaluation, Knob, Quantity, Reach, SearchOptions, Setting, CALIBRATION_EDGE_BAND, MISSING_TERM,
    OUTCOME_WEIGHT, REACHED_WITHIN, TERM_CAP,
};
use crate::study::reproduce::{paper_row, UnknownEnvironment};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

pub const CALIBRATION_MD: &str = "calibration.md";
pub const CALIBRATION_JSON: &str = "calibration.json";
pub const CALIBRATED_TOML: &str = "paper_known_calibrated.toml";

/// Values per knob in the sensitivity table.
pub const SENSITIVITY_POINTS: usize = 5;

/// What `reproduce --calibrate` was asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    pub out: PathBuf,
    /// Episodes the search may fly (5 per evaluated setting).
    pub budget: u64,
    pub seed: u64,
    /// The small RSHO sweep for the unknown environment.
    pub quick: bool,
    pub c1: f64,
    pub c2: f64,
    /// Raised to stop after the current generation; what finished is written.
    pub stop: Arc<AtomicBool>,
    /// Continue the calibration in `out` (its evaluation log), or replace it.
    pub mode: Mode,
}

impl Options {
    pub fn new(out: impl Into<PathBuf>, budget: u64) -> Self {
        Self {
            out: out.into(),
            budget,
            seed: 1,
            quick: false,
            c1: 0.5,
            c2: 0.1,
            stop: Arc::new(AtomicBool::new(false)),
            mode: Mode::default(),
        }
    }
}

/// The budget of `reproduce --calibrate` without `--budget` (episodes).
pub const DEFAULT_BUDGET: u64 = 20_000;

/// Runs the study and writes its three files into `opts.out`; returns the path of
/// `calibration.md`. A stopped search still writes them (marked partial) and then returns
/// [`Error::Interrupted`].
pub fn calibrate(opts: &Options, pb: &dyn Progress) -> Result<PathBuf> {
    let _out = crate::output::rundir::RunDir::open(&opts.out)?;
    let mut search = SearchOptions::new(opts.budget, opts.seed);
    search.stop = opts.stop.clone();
    let mut log = CalibrationLog::new(&opts.out, opts.mode);
    let study = run_study(
        &CalibrateOptions {
            search,
            sensitivity_points: SENSITIVITY_POINTS,
            quick: opts.quick,
            c1: opts.c1,
            c2: opts.c2,
        },
        &mut log,
        pb,
    )?;
    let md = opts.out.join(CALIBRATION_MD);
    write(&md, &markdown(opts, &study))?;
    let doc = CalibrationDoc::of(&study, opts.budget, opts.seed);
    let json = serde_json::to_string_pretty(&doc).expect("json") + "\n";
    write(&opts.out.join(CALIBRATION_JSON), &json)?;
    write(
        &opts.out.join(CALIBRATED_TOML),
        &calibrated_toml(opts, &study),
    )?;
    pb.finish();
    if !study.complete() {
        return Err(Error::Interrupted(format!(
            "the calibration stopped after {} episodes; {} holds the best setting found so far; rerun with --resume --out {} to continue",
            study.search.episodes,
            md.display(),
            opts.out.display()
        )));
    }
    Ok(md)
}

fn write(path: &Path, text: &str) -> Result<()> {
    crate::output::rundir::write_bytes(path, text.as_bytes())
}

/// The command line that reproduces this run.
pub fn command(opts: &Options) -> String {
    format!(
        "swarmfield reproduce --calibrate --budget {} --seed {}{} --out <DIR>",
        opts.budget,
        opts.seed,
        if opts.quick { " --quick" } else { "" }
    )
}

/// `paper_known_calibrated.toml`: the resolved paper scenario under the calibrated setting,
/// headed by how it was found.
pub fn calibrated_toml(opts: &Options, st: &CalibrationStudy) -> String {
    let mut sc = st.best.scenario.clone();
    sc.name = "paper_known_calibrated".into();
    sc.description = format!(
        "the paper scenario under the setting of `{}` (objective {:.4}, defaults {:.4})",
        command(opts),
        st.best.evaluation.score.total,
        st.default.evaluation.score.total
    );
    let mut s = String::new();
    s += "# The paper's known environment under the calibrated setting: the unstated settings (damping,\n";
    s += "# inter-UAV gain, obstacle radius, arrival tolerance, S1 angles, initial-velocity scale, velocity\n";
    s += "# clamp, Table 4 reading) at the values whose known-environment results came closest to the\n";
    s += "# paper's (docs/model.md 8.29). Found by:\n";
    s += &format!("#   {}\n", command(opts));
    s += "# The defaults stay those of docs/model.md section 4; README explains why.\n";
    s += &resolved_toml(&sc);
    s
}

/// Two decimals, `-` for none.
fn num(x: Option<f64>) -> String {
    match x {
        Some(v) if v.is_finite() => {
            let s = format!("{v:.2}");
            if s == "-0.00" {
                "0.00".into()
            } else {
                s
            }
        }
        _ => "-".into(),
    }
}

/// A value with its relative error to `target` in parentheses.
fn with_error(x: Option<f64>, target: f64) -> String {
    match x {
        Some(v) => format!(
            "{} ({:+.0} %)",
            num(Some(v)),
            100.0 * relative_error(v, target)
        ),
        None => "- (no arrival)".into(),
    }
}

/// The calibrated value of `k`, marked where it lies at an edge of its range.
fn calibrated_cell(st: &CalibrationStudy, k: Knob) -> String {
    let x = value_text(k, st.best.calibration.get(k));
    match st.edges.iter().find(|e| e.knob == k) {
        Some(e) => format!(
            "{x} (at the {} edge)",
            if e.upper { "upper" } else { "lower" }
        ),
        None => x,
    }
}

fn value_text(k: Knob, x: f64) -> String {
    match k {
        Knob::KC | Knob::ThetaIn => format!("{x:.2}"),
        _ => format!("{x:.3}"),
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn setting_line(s: &Setting) -> String {
    let c = &s.calibration;
    let sc = &s.scenario;
    let v0 = sc.uavs.first().map_or([0.0; 2], |u| u.velocity);
    [
        format!("alpha_v = {:.3} 1/s", sc.phys.alpha_v),
        format!("k_c = {:.2} N", sc.phys.k_c),
        format!("r = {:.3} m", c.get(Knob::ObstacleRadius)),
        format!("eps_arr = {:.3} m", sc.sim.arrival_tolerance),
        format!(
            "theta_in / theta_out = {:.2} / {:.2} deg",
            sc.controller.theta_in_deg, sc.controller.theta_out_deg
        ),
        format!("initial velocity ({:.3}, {:.3}) m/s", v0[0], v0[1]),
        format!("{} velocity clamp", clamp_name(c.clamp)),
        format!("Table 4 as {}", c.table4.name()),
    ]
    .join(", ")
}

/// The whole `calibration.md`.
pub fn markdown(opts: &Options, st: &CalibrationStudy) -> String {
    let mut s = String::new();
    s += "# swarmfield calibration report\n\n";
    s += &format!(
        "Which of the paper's unstated settings reproduce its known-environment numbers (Li et al., Drones 2024, 8, 714; \
         docs/model.md section 6 and 8.29). swarmfield {}; command `{}`.\n\n",
        env!("CARGO_PKG_VERSION"),
        command(opts)
    );
    if !st.complete() {
        s += &format!(
            "**Partial**: the search stopped after {} of {} episodes; the sensitivity table and the unknown environment were not run.\n\n",
            st.search.episodes, opts.budget
        );
    }
    let sections = [
        ("What was searched", searched(opts, st)),
        ("The calibrated setting", calibrated(st)),
        (
            "The paper's numbers under the calibrated setting",
            numbers(st),
        ),
        ("Which claims hold", claims(st)),
        ("Sensitivity", sensitivity(st)),
        ("Conclusion", conclusion(st)),
        (
            "Unknown environment under the calibrated setting",
            unknown(st),
        ),
    ];
    for (k, (title, body)) in sections.iter().enumerate() {
        s += &format!("## {}. {title}\n\n{body}\n", k + 1);
    }
    s
}

fn searched(opts: &Options, st: &CalibrationStudy) -> String {
    let mut b = String::new();
    b += "Each setting the paper does not state, with the range searched and why it is plausible; every other setting is the \
          default of docs/model.md section 4.\n\n";
    b += "| setting | scenario key | range | default | calibrated | why this range |\n|---|---|---|---|---|---|\n";
    for &k in &st.space.knobs {
        let [lo, hi] = k.range();
        b += &format!(
            "| {} | `{}` | {} .. {}{} | {} | {} | {} |\n",
            k.name(),
            k.key(),
            value_text(k, lo),
            value_text(k, hi),
            if k.log() { " (log)" } else { "" },
            value_text(k, st.default.calibration.get(k)),
            calibrated_cell(st, k),
            cell(k.reason())
        );
    }
    b += &format!(
        "| velocity clamp | `sim.velocity_clamp` | {} | {} | {} | the paper's \"velocity limit\" may be per axis (its figures plot vx and vy) or on the speed (8.4) |\n",
        st.space.clamps.iter().map(|c| clamp_name(*c)).collect::<Vec<_>>().join(", "),
        clamp_name(st.default.calibration.clamp),
        clamp_name(st.best.calibration.clamp)
    );
    b += &format!(
        "| Table 4 | `[[obstacle]]` | {} | {} | {} | the extracted table lists (15, 12) four times (8.9) |\n\n",
        st.space.table4.iter().map(|t| format!("{} obstacles", t.count())).collect::<Vec<_>>().join(", "),
        st.default.calibration.table4.count(),
        st.best.calibration.table4.count()
    );
    b += &format!(
        "Search: the tuner's CMA-ES in the unit cube of the ranges (k_c on a log scale), one run per combination of the velocity clamp \
         and the Table 4 reading ({} combinations), each from the defaults with step 0.3, population {}, {} generations; \
         {} episodes flown of a budget of {} (5 per setting: every preset on the paper scenario, f64, the runner `reproduce` uses).\n\n",
        st.search.combos.len(),
        st.search.lambda,
        st.search.generations,
        st.search.episodes,
        opts.budget
    );
    b += &format!(
        "Objective (0 = the paper exactly): the squared relative errors of the six numbers of section 3 (t_f, max spacing and max \
         spacing change of optimal and non-optimal IAPF; each capped at {TERM_CAP}, {MISSING_TERM} for a t_f of a flight that does not \
         arrive), plus {OUTCOME_WEIGHT} per missed preset outcome: 0 when the outcome is the paper's, 0.25 for the right kind of \
         failure in the wrong place (another UAV, another obstacle), 0.5 for another failure, 1 for an arrival where the paper fails \
         or the reverse.\n\n"
    );
    b += "Best of each combination:\n\n| clamp | Table 4 | objective | outcomes (apf, apf-optimal, iapf-nonoptimal, iapf-optimal, no inter-UAV) |\n|---|---|---|---|\n";
    for c in &st.search.combos {
        let e = &st.search.evaluations[c.best];
        b += &format!(
            "| {} | {} | {:.4} | {} |\n",
            clamp_name(c.clamp),
            c.table4.count(),
            e.score.total,
            cell(&e.outcomes.join("; "))
        );
    }
    b
}

/// The calibrated settings at an edge of their range, one sentence; empty when none is.
fn edges_text(st: &CalibrationStudy) -> String {
    if st.edges.is_empty() {
        return format!(
            "No calibrated setting lies within {:.0} % of an end of its range.\n",
            100.0 * CALIBRATION_EDGE_BAND
        );
    }
    let list: Vec<String> = st
        .edges
        .iter()
        .map(|e| {
            format!(
                "{} = {} at the {} end of [{}, {}]{}",
                e.knob.name(),
                value_text(e.knob, e.value),
                if e.upper { "upper" } else { "lower" },
                value_text(e.knob, e.range[0]),
                value_text(e.knob, e.range[1]),
                if e.knob.log() { " (log scale)" } else { "" }
            )
        })
        .collect();
    format!(
        "**At the edge of its range** (within {:.0} % of the width): {}. The range, not the paper's numbers, may have \
         stopped these; a value there says the paper's numbers pull past the plausible setting.\n",
        100.0 * CALIBRATION_EDGE_BAND,
        list.join("; ")
    )
}

fn calibrated(st: &CalibrationStudy) -> String {
    format!(
        "Objective {:.4} (defaults {:.4}). The setting: {}.\n\n{}\n`{CALIBRATED_TOML}` in this folder is the paper scenario under it \
         (`swarmfield compare {CALIBRATED_TOML}` flies the five presets). The shipped defaults do not change (README: \
         `reproduce --calibrate`).\n",
        st.best.evaluation.score.total,
        st.default.evaluation.score.total,
        setting_line(&st.best),
        edges_text(st)
    )
}

fn numbers(st: &CalibrationStudy) -> String {
    let mut b = String::new();
    b += "Relative errors to the paper in parentheses; \"closest\" is the value nearest the paper's over every setting flown (search and \
          sensitivity), whatever the other numbers were there.\n\n";
    b += "| number | paper | default | calibrated | closest (any setting) |\n|---|---|---|---|---|\n";
    for (qi, q) in Quantity::ALL.iter().enumerate() {
        let t = st.target.numbers[qi];
        b += &format!(
            "| {} | {} | {} | {} | {} |\n",
            q.name(),
            t,
            with_error(st.default.evaluation.numbers[qi], t),
            with_error(st.best.evaluation.numbers[qi], t),
            with_error(st.closest[qi].value, t)
        );
    }
    let gain = |e: &Evaluation| match (e.numbers[0], e.numbers[1]) {
        (Some(o), Some(n)) if n > 0.0 => Some(100.0 * (n - o) / n),
        _ => None,
    };
    b += &format!(
        "| time gain of the optimal weights [%] | 32 | {} | {} | - |\n\n",
        num(gain(&st.default.evaluation)),
        num(gain(&st.best.evaluation))
    );
    b += "| preset | paper | default | calibrated |\n|---|---|---|---|\n";
    for (k, p) in Preset::ALL.iter().enumerate() {
        b += &format!(
            "| {} | {} | {} | {} |\n",
            p.name(),
            cell(&st.target.outcomes[k].text()),
            cell(&st.default.evaluation.outcomes[k]),
            cell(&st.best.evaluation.outcomes[k])
        );
    }
    b
}

fn claims(st: &CalibrationStudy) -> String {
    let mut b = String::new();
    b += "`reproduce`'s verdict on each claim of the paper, judged from the flights under each setting.\n\n";
    b += "| preset | claim | default | calibrated | why (calibrated) |\n|---|---|---|---|---|\n";
    for (k, p) in Preset::ALL.iter().enumerate() {
        b += &format!(
            "| {} | {} | {} | {} | {} |\n",
            p.name(),
            cell(paper_row(*p).claim),
            cell(&st.default.verdicts[k].label),
            cell(&st.best.verdicts[k].label),
            cell(&st.best.verdicts[k].reason)
        );
    }
    b
}

/// `lo–hi` of the values, with a `*` where the span exceeds 1 % of the paper's value.
fn span(vals: &[Option<f64>], target: f64) -> String {
    let xs: Vec<f64> = vals.iter().flatten().copied().collect();
    if xs.is_empty() {
        return "-".into();
    }
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let missing = if xs.len() < vals.len() {
        " (+ none)"
    } else {
        ""
    };
    let moves = hi - lo > 0.01 * target.abs() || !missing.is_empty();
    format!(
        "{}–{}{missing}{}",
        num(Some(lo)),
        num(Some(hi)),
        if moves { " *" } else { "" }
    )
}

fn sensitivity(st: &CalibrationStudy) -> String {
    if st.sensitivity.is_empty() {
        return "Not run (the search was stopped).\n".into();
    }
    let mut b = String::new();
    b += "Each setting moved across its range (five values evenly spaced in its search scale) or through its choices, every other setting \
          at the calibrated value. Cells give the range of each number over those values; `*` marks a number that moves by more than \
          1 % of the paper's value (or loses its arrival, `+ none`). The last column lists the presets whose outcome changes.\n\n";
    b += "| setting | values | objective |";
    for q in Quantity::ALL {
        b += &format!(" {} |", q.name());
    }
    b += " outcomes that change |\n|---|---|---|";
    b += &"---|".repeat(Quantity::ALL.len());
    b += "---|\n";
    let best_outcomes = &st.best.evaluation.outcomes;
    for r in &st.sensitivity {
        let obj: Vec<Option<f64>> = r.evaluations.iter().map(|e| Some(e.score.total)).collect();
        b += &format!(
            "| {} | {} | {} |",
            r.setting,
            r.values.join(", "),
            span(&obj, 0.0).trim_end_matches(" *")
        );
        for (qi, _) in Quantity::ALL.iter().enumerate() {
            let v: Vec<Option<f64>> = r.evaluations.iter().map(|e| e.numbers[qi]).collect();
            b += &format!(" {} |", span(&v, st.target.numbers[qi]));
        }
        let changed: Vec<String> = Preset::ALL
            .iter()
            .enumerate()
            .filter(|(k, _)| {
                r.evaluations
                    .iter()
                    .any(|e| e.outcomes[*k] != best_outcomes[*k])
            })
            .map(|(k, p)| {
                let mut seen: Vec<&str> = Vec::new();
                for e in &r.evaluations {
                    if !seen.contains(&e.outcomes[k].as_str()) {
                        seen.push(&e.outcomes[k]);
                    }
                }
                format!("{}: {}", p.name(), seen.join(" / "))
            })
            .collect();
        b += &format!(
            " {} |\n",
            if changed.is_empty() {
                "none".into()
            } else {
                cell(&changed.join("; "))
            }
        );
    }
    b
}

fn conclusion(st: &CalibrationStudy) -> String {
    let mut b = String::new();
    b += &format!(
        "A number counts as reached within {:.0} % of the paper's value (its own rounding and figure reading are coarser). \
         Every setting searched lies in the plausible range of section 1, so \"reachable\" means reachable with a defensible setting.\n\n",
        100.0 * REACHED_WITHIN
    );
    for (qi, q) in Quantity::ALL.iter().enumerate() {
        let c = &st.closest[qi];
        let t = st.target.numbers[qi];
        let r = st.reach_numbers[qi];
        b += &format!(
            "- {} (paper {t}): {}; calibrated {}, closest {}.\n",
            q.name(),
            r.text(),
            with_error(st.best.evaluation.numbers[qi], t),
            with_error(c.value, t)
        );
    }
    for (k, p) in Preset::ALL.iter().enumerate() {
        let r = st.reach_outcomes[k];
        b += &format!(
            "- `{}` outcome (paper: {}): {}; calibrated: {}.\n",
            p.name(),
            st.target.outcomes[k].text(),
            match r {
                Reach::Calibrated => "reached under the calibrated setting",
                Reach::Alone => "reached by some setting searched, not the calibrated one",
                Reach::Never => "reached by no setting searched",
            },
            st.best.evaluation.outcomes[k]
        );
    }
    let count = |v: &[Reach], r: Reach| v.iter().filter(|x| **x == r).count();
    b += &format!(
        "\nIn short: under the calibrated setting {} of the paper's 6 numbers and {} of its 5 outcomes come out together; {} more numbers \
         and {} more outcomes are reachable only one at a time; {} numbers and {} outcomes are reached by no setting searched.\n",
        count(&st.reach_numbers, Reach::Calibrated),
        count(&st.reach_outcomes, Reach::Calibrated),
        count(&st.reach_numbers, Reach::Alone),
        count(&st.reach_outcomes, Reach::Alone),
        count(&st.reach_numbers, Reach::Never),
        count(&st.reach_outcomes, Reach::Never),
    );
    b
}

fn side(u: &UnknownEnvironment) -> [String; 6] {
    let b = &u.sweep.best;
    let w = b.weights;
    [
        format!("({:.3}, {:.3}, {})", w.wp, w.wv, w.wc),
        format!("{}/{} fields", b.arrived, u.sweep.settings.fields),
        u.sweep
            .hjb
            .as_ref()
            .map_or("-".into(), |h| format!("{}", h.0)),
        format!(
            "{}: {}",
            u.exp1.judgement.label,
            u.exp1.rsho.summary.outcome_label()
        ),
        format!(
            "{} vs {} s",
            num(u.exp2.rsho.summary.mission_time),
            num(u.exp2.hjb.summary.mission_time)
        ),
        u.exp2.judgement.label.clone(),
    ]
}

fn unknown(st: &CalibrationStudy) -> String {
    let Some(u) = &st.unknown else {
        return "Not run (the search was stopped).\n".into();
    };
    let set = &u.default.sweep.settings;
    let mut b = String::new();
    b += &format!(
        "`reproduce`'s RSHO sweep ({} candidates x {} random fields, seed {}, the HJB weights included) and both experiments, once on the \
         paper scenario with the defaults and once under the calibrated setting (its random fields drawn with the calibrated obstacle \
         radius, its Table 4 field for Experiment 2).\n\n",
        set.candidates, set.fields, set.seed
    );
    b += "| | default | calibrated |\n|---|---|---|\n";
    let (d, c) = (side(&u.default), side(&u.calibrated));
    let rows = [
        "chosen weights (wp, wv, wc)",
        "chosen weights arrive on",
        "rank of the HJB weights",
        "Exp. 1 (random field): verdict",
        "Exp. 2 (Table 4): chosen vs HJB t_f",
        "Exp. 2 verdict (chosen faster than HJB)",
    ];
    for (k, name) in rows.iter().enumerate() {
        b += &format!("| {name} | {} | {} |\n", cell(&d[k]), cell(&c[k]));
    }
    let v = |u: &UnknownEnvironment| (u.exp1.judgement.verdict, u.exp2.judgement.verdict);
    let (d1, d2) = v(&u.default);
    let (c1, c2) = v(&u.calibrated);
    let (same1, same2) = (d1 == c1, d2 == c2);
    b += "\n";
    b += &if same1 && same2 {
        format!(
            "RSHO's conclusions do not change under the calibrated setting: Experiment 1 {} and Experiment 2 {} under both.\n",
            d1.word(),
            d2.word()
        )
    } else {
        format!(
            "RSHO's conclusions change under the calibrated setting: Experiment 1 {} (default: {}), Experiment 2 {} (default: {}).\n",
            c1.word(),
            d1.word(),
            c2.word(),
            d2.word()
        )
    };
    b
}
