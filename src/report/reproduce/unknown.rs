//! Section 3: the unknown environment (paper Sec. 4.2, Figs. 11-15): the RSHO sweep with its
//! records, chosen weights and scatter, then both experiments' table, verdicts and figures.

use super::markdown::{
    cell, contact_text, figure_block, figure_link, num, score_text, weights_text,
};
use super::{draw_flight, Options, Section};
use crate::error::Result;
use crate::model::Weights;
use crate::output::tunedir as files;
use crate::progress::Progress;
use crate::report::figures::{self, ContactMark};
use crate::study::reproduce::{Flown, PaperExp, RshoSweep, UnknownEnvironment, EXP1_FIELD};
use std::path::Path;

/// The sweep's folder, relative to report.md.
const DIR: &str = "unknown";

/// Folders of the experiments' flights (chosen weights, HJB weights), relative to report.md.
const FLIGHT_DIRS: [[&str; 2]; 2] = [
    ["unknown/exp1-rsho", "unknown/exp1-hjb"],
    ["unknown/exp2-rsho", "unknown/exp2-hjb"],
];

/// Section 3: writes the sweep's records and scatter and the four flights' figures into
/// `opts.out/unknown`, and returns the section.
pub(super) fn unknown_section(
    opts: &Options,
    u: &UnknownEnvironment,
    pb: &dyn Progress,
) -> Result<Section> {
    let sweep = &u.sweep;
    let set = &sweep.settings;
    let dir = opts.out.join(DIR);
    crate::output::ensure_dir(&dir)?;
    write_sweep_records(&dir, sweep)?;
    let title = format!(
        "RSHO sweep: {} candidates x {} random fields, seed {}",
        set.candidates, set.fields, opts.seed
    );
    figures::sweep_scatter_of(
        &dir,
        &sweep.report.stats,
        &title,
        figures::ScatterColour::default(),
        &opts.page,
    )?;
    let mut marks = Vec::new();
    for (e, dirs) in [&u.exp1, &u.exp2].into_iter().zip(FLIGHT_DIRS) {
        let mut m = Vec::new();
        for (f, rel) in [&e.rsho, &e.hjb].into_iter().zip(dirs) {
            pb.message(&format!("unknown environment: figures of {rel}"));
            m.push(draw_flight(opts, rel, f, false)?);
        }
        marks.push(m);
    }
    Ok(Section {
        title: "Unknown environment (paper Sec. 4.2, Figs. 11-15)".into(),
        body: sweep_text(opts, sweep) + &experiments_text(opts, u, &marks),
    })
}

/// Both experiments: one table beside the paper's values, then per experiment the claim, the
/// verdict, and each flight's rapier record (`marks` per experiment and flight, in
/// [`FLIGHT_DIRS`] order) and figures.
fn experiments_text(
    opts: &Options,
    u: &UnknownEnvironment,
    marks: &[Vec<Vec<ContactMark>>],
) -> String {
    let mut b = String::new();
    b += &format!(
        "Both weight sets then fly in f64 (the fast simulator of the known-environment section), each validated with rapier: \
         Experiment 1 on field {EXP1_FIELD} of the sweep (obstacles {}), Experiment 2 on the Table 4 field (its HJB flight is the `iapf-optimal` \
         flight of section 1). Paper values (docs/model.md section 6) in parentheses.\n\n",
        u.exp1.rsho.scenario.obstacles
            .iter()
            .map(|o| format!("({:.2}, {:.2})", o.center[0], o.center[1]))
            .collect::<Vec<_>>()
            .join(", ")
    );
    b += "| experiment | weights (wp, wv, wc) | outcome | t_f [s] | max spacing [m] | min spacing [m] | max change [m] | min clearance [m] | Reward | rapier contacts |\n";
    b += "|---|---|---|---|---|---|---|---|---|---|\n";
    let chosen = u.sweep.best.weights;
    for (exp, e) in [
        ("1 (random field)", &u.exp1),
        ("2 (Table 4 field)", &u.exp2),
    ] {
        b += &exp_row(exp, "RSHO", chosen, &e.rsho, &e.paper_rsho, opts);
        b += &exp_row(exp, "HJB", Weights::OPTIMAL, &e.hjb, &e.paper_hjb, opts);
    }
    b += "\n(The paper's field of Experiment 1 is its own random draw, so its spacing numbers are a reference for the size, not the digit.)\n\n";
    let heads = [
        (
            "Experiment 1",
            "Experiment 1: random field (paper Figs. 11-13)",
            &u.exp1,
        ),
        (
            "Experiment 2",
            "Experiment 2: Table 4 field (paper Figs. 14-15)",
            &u.exp2,
        ),
    ];
    for (((label, head, e), dirs), m) in heads.into_iter().zip(FLIGHT_DIRS).zip(marks) {
        b += &format!(
            "### {head}\n\nPaper: {}. Here: {}.\n\nVerdict: **{}**. Compared: {}.\n\n",
            e.claim,
            e.judgement.reason,
            e.judgement.label,
            e.judgement.basis.trim_start_matches("compared: ")
        );
        for ((who, rel), m) in ["chosen weights", "HJB weights"]
            .into_iter()
            .zip(dirs)
            .zip(m)
        {
            b += &format!("{who}: {}.\n\n", contact_text(m));
            b += &figure_block(rel, &format!("{label}, {who}"), false);
        }
    }
    b
}

/// The sweep's own records beside the report (same formats as `sweep --out`, through the tuner's
/// writers), so the ranking can be checked without rerunning it: `candidates.csv`, `fields.json`
/// and `best.toml`. No `sweep.json`: it holds wall times, and the report's folder does not.
fn write_sweep_records(dir: &Path, sweep: &RshoSweep) -> Result<()> {
    let set = &sweep.settings;
    let mut csv = files::CsvWriter::create(&dir.join(files::CANDIDATES_CSV))?;
    for s in &sweep.report.stats {
        csv.line(&files::csv_row(s))?;
    }
    csv.flush()?;
    files::write_file(
        &dir.join(files::FIELDS_JSON),
        &files::fields_json(&set.field_spec, set.seed, &sweep.fields),
    )?;
    files::write_best(dir, &sweep.best, set, "reproduce: best of all candidates")
}

/// The sweep: its settings, the chosen weights, a winner at the edge of the box, the HJB weights'
/// rank and the scatter.
fn sweep_text(opts: &Options, sweep: &RshoSweep) -> String {
    let set = &sweep.settings;
    let (n_cand, n_fields) = (set.candidates, set.fields);
    let best = &sweep.best;
    let mut b = String::new();
    b += &format!(
        "RSHO random search (docs/model.md section 5) with the CPU tuner: {} sweep, {n_cand} candidates (wp uniform in [{}, {}), \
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
        sweep.report.episodes_run,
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
    if !sweep.edges.is_empty() {
        let edges: Vec<String> = sweep
            .edges
            .iter()
            .map(|e| {
                format!(
                    "{} = {:.4} at the {} end of [{}, {})",
                    e.weight,
                    e.value,
                    if e.upper { "upper" } else { "lower" },
                    e.range[0],
                    e.range[1]
                )
            })
            .collect();
        b += &format!(
            "The winner lies at the edge of the sampled box ({}): a wider range might score higher; the box is \
             docs/model.md section 5's.\n\n",
            edges.join(", ")
        );
    }
    if let Some((rank, h)) = &sweep.hjb {
        b += &format!(
            "The HJB weights (2, 4, 0.5) rank {rank} of {n_cand}: success {}/{} fields, mean Reward over the successful \
             episodes {}, paper-strict {}.\n\n",
            h.arrived,
            h.episodes,
            score_text(h.mean_reward_success),
            score_text(h.mean_reward),
        );
    }
    b += &figure_link("RSHO sweep scatter", DIR, figures::SWEEP);
    b
}

/// One row of the experiments table, the paper's values in parentheses.
fn exp_row(
    exp: &str,
    who: &str,
    w: Weights,
    f: &Flown,
    paper: &PaperExp,
    opts: &Options,
) -> String {
    let s = &f.summary;
    let p = |x: Option<f64>| x.map(|v| format!(" ({v})")).unwrap_or_default();
    format!(
        "| {exp} | {who} {} | {} | {}{} | {}{} | {}{} | {}{} | {} | {} | {} |\n",
        weights_text(w),
        cell(&s.outcome_label()),
        num(s.t_end),
        p(paper.t_f),
        num(s.max_spacing),
        p(paper.max_spacing),
        num(s.min_spacing),
        p(paper.min_spacing),
        num(s.max_spacing_change),
        p(paper.max_change),
        num(s.min_clearance),
        num(s.reward(opts.c1, opts.c2)),
        f.contacts()
    )
}
