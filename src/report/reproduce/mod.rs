//! `swarmfield reproduce`: runs the paper's experiments ([`crate::study::reproduce`]) and writes
//! `report.md` with the figures inline.
//!
//! Sections: the known environment (paper Tables 2-4, Figs. 7-9: the five presets in a table
//! beside the paper's values, docs/model.md section 6, with one sentence per claim and each flight's
//! figures), Fig. 9a (no inter-UAV field), the unknown environment (the RSHO sweep, its records
//! and scatter, both experiments) and what reproduces. Every flight's rapier record is listed and
//! drawn on its path map.
//!
//! The report is rewritten after every finished section (atomically), so an interrupted run keeps
//! what it finished. It contains no timestamps or absolute paths: the same options give the same
//! bytes.

mod closing;
mod known;
mod markdown;
mod unknown;

use super::figures::{self, ContactMark, Flight};
use crate::error::Result;
use crate::progress::Progress;
use crate::scenario::Scenario;
use crate::study::reproduce::{self as study, Flown};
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
    /// Reward coefficients (docs/model.md section 5).
    pub c1: f64,
    pub c2: f64,
    /// Page of every static figure (size, font, resolution, PDF).
    pub page: figures::Page,
    /// The scenario of every experiment (default: the built-in paper scenario); e.g.
    /// `scenarios/paper_known_calibrated.toml`.
    pub scenario: Scenario,
    /// Where the scenario came from, for the report's command line (`None`: built in).
    pub scenario_path: Option<PathBuf>,
}

impl Options {
    pub fn new(out: impl Into<PathBuf>) -> Self {
        Self {
            out: out.into(),
            quick: false,
            seed: 1,
            c1: 0.5,
            c2: 0.1,
            page: figures::Page::default(),
            scenario: Scenario::default_paper(),
            scenario_path: None,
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

/// Runs every section and writes `opts.out/report.md`; returns its path.
pub fn reproduce(opts: &Options, pb: &dyn Progress) -> Result<PathBuf> {
    let _out = crate::output::rundir::RunDir::open(&opts.out)?;
    let report = opts.out.join("report.md");
    let mut sections = Vec::new();
    let save = |sections: &[Section], pending: &[&str]| {
        write_atomic(&report, &render(opts, sections, pending))
    };

    let known = study::known_environment_on(&opts.scenario, pb)?;
    sections.push(known::known_section(opts, &known, pb)?);
    save(
        &sections,
        &["Figure 9a", "unknown environment", "closing section"],
    )?;
    let fig9a = study::fig9a_on(&opts.scenario, pb)?;
    sections.push(known::fig9a_section(opts, &fig9a)?);
    save(&sections, &["unknown environment", "closing section"])?;
    let set = study::rsho_settings(opts.seed, opts.quick, opts.c1, opts.c2);
    let unknown = study::unknown_environment_on(&opts.scenario, &set, pb, &Default::default())?;
    sections.push(unknown::unknown_section(opts, &unknown, pb)?);
    save(&sections, &["closing section"])?;
    sections.push(closing::closing_section(&known, &unknown));
    save(&sections, &[])?;
    pb.finish();
    Ok(report)
}

/// Draws the figures of flight `f` into `out/rel` (with the GIF when `animate`); returns rapier's
/// contacts as marks, which the path map shows and the report lists.
fn draw_flight(opts: &Options, rel: &str, f: &Flown, animate: bool) -> Result<Vec<ContactMark>> {
    let marks = figures::contact_marks(&f.scenario, &f.validation);
    let flight = Flight::new(&f.scenario, &f.trace, &f.summary).with_contacts(&marks);
    let fig = figures::FigureOptions {
        gif: animate,
        page: opts.page.clone(),
        ..Default::default()
    };
    figures::flight_figures(&opts.out.join(rel), &flight, &fig)?;
    Ok(marks)
}

/// Assembles the report text from finished sections; `pending` names those not yet run.
fn render(opts: &Options, sections: &[Section], pending: &[&str]) -> String {
    let mut s = String::new();
    s += "# swarmfield reproduction report\n\n";
    s += "Li et al., \"Multi-UAV Obstacle Avoidance and Formation Control in Unknown Environments\", Drones 2024, 8, 714, \
          reproduced with the specification in docs/model.md.\n\n";
    s += &format!(
        "swarmfield {}; command `swarmfield reproduce {}--out <DIR> --seed {}{}`; Reward coefficients c1 = {}, c2 = {}.\n\n",
        env!("CARGO_PKG_VERSION"),
        opts.scenario_path
            .as_ref()
            .map_or(String::new(), |p| format!("{} ", p.display())),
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

/// Writes `text` to `path` atomically, so a reader never sees half a report.
fn write_atomic(path: &Path, text: &str) -> Result<()> {
    crate::output::rundir::write_bytes(path, text.as_bytes())
}
