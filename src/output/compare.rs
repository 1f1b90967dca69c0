//! Output of `compare`: one row per controller flown on the scenario, as metrics documents
//! (`compare.json`), CSV (`compare.csv`) and a Markdown table (`compare.md`).

use crate::error::Result;
use crate::output::metrics::MetricsDoc;
use crate::output::sig;
use crate::scenario::{Preset, Scenario};
use crate::sim::EpisodeSummary;
use crate::study::oscillation::oscillating_uavs;

/// One controller of a comparison: the preset it starts from, the scenario as flown (preset and
/// weights applied) and its episode.
#[derive(Debug, Clone)]
pub struct CompareRow {
    pub preset: Preset,
    pub scenario: Scenario,
    pub summary: EpisodeSummary,
    /// UAVs in a limit cycle at the end (0-based), [`oscillating_uavs`].
    pub oscillating: Vec<usize>,
}

impl CompareRow {
    /// The row of `summary`, a flight of `scenario`; looks for a limit cycle when it failed.
    pub fn new(preset: Preset, scenario: Scenario, summary: EpisodeSummary) -> Result<Self> {
        let oscillating = oscillating_uavs(&scenario, &summary)?;
        Ok(Self {
            preset,
            scenario,
            summary,
            oscillating,
        })
    }

    /// The row's metrics document, with `preset` set.
    pub fn doc(&self, c1: f64, c2: f64) -> MetricsDoc {
        MetricsDoc {
            preset: Some(self.preset.name()),
            ..MetricsDoc::new(&self.scenario, &self.summary, c1, c2)
        }
        .with_oscillation(&self.oscillating)
    }

    /// The row's cells: controller, outcome, t (mission time when arrived, else the end of the
    /// run), spacings, surface clearance, Reward and ESCAPE UAVs; `-inf`, `-` as in the text.
    fn cells(&self, c1: f64, c2: f64) -> [String; 9] {
        let s = &self.summary;
        let num = |x: f64| {
            if x.is_finite() {
                format!("{}", sig(x))
            } else if x < 0.0 {
                "-inf".into()
            } else {
                "-".into()
            }
        };
        let esc = s
            .escape_uavs()
            .iter()
            .map(|i| (i + 1).to_string())
            .collect::<Vec<_>>();
        [
            self.scenario.controller_label(),
            if self.oscillating.is_empty() {
                s.outcome_label()
            } else {
                "oscillating".into()
            },
            num(s.t_end),
            num(s.max_spacing),
            num(s.min_spacing),
            num(s.max_spacing_change),
            num(s.min_clearance),
            num(s.reward(c1, c2)),
            if esc.is_empty() {
                "-".into()
            } else {
                esc.join(" ")
            },
        ]
    }
}

/// Column names of `compare.csv` and `compare.md`, with units.
pub const COMPARE_COLUMNS: [&str; 9] = [
    "controller",
    "outcome",
    "t_s",
    "max_spacing_m",
    "min_spacing_m",
    "max_spacing_change_m",
    "min_clearance_m",
    "reward",
    "escape_uavs",
];

/// `compare.csv`: a header and one line per row. A cell holding a comma (a custom controller's
/// label) is quoted.
pub fn compare_csv(rows: &[CompareRow], c1: f64, c2: f64) -> String {
    let quote = |c: &str| {
        if c.contains([',', '"']) {
            format!("\"{}\"", c.replace('"', "\"\""))
        } else {
            c.to_string()
        }
    };
    let mut o = COMPARE_COLUMNS.join(",") + "\n";
    for r in rows {
        let cells: Vec<String> = r.cells(c1, c2).iter().map(|c| quote(c)).collect();
        o += &(cells.join(",") + "\n");
    }
    o
}

/// `compare.md`: the table in Markdown, with the Reward coefficients under it.
pub fn compare_markdown(rows: &[CompareRow], c1: f64, c2: f64) -> String {
    let mut o = format!("| {} |\n", COMPARE_COLUMNS.join(" | "));
    o += &format!("|{}\n", "---|".repeat(COMPARE_COLUMNS.len()));
    for r in rows {
        let cells: Vec<String> = r
            .cells(c1, c2)
            .iter()
            .map(|c| c.replace('|', "\\|"))
            .collect();
        o += &format!("| {} |\n", cells.join(" | "));
    }
    o += &format!(
        "\nc1 = {c1} 1/m, c2 = {c2} 1/s; t_s is the mission time when arrived, else the time the run ended; min_clearance_m is the gap between a UAV body and an obstacle surface.\n"
    );
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::compare;

    #[test]
    fn csv_and_markdown_have_one_line_per_row_and_the_surface_clearance() {
        let sc = Scenario::default_paper();
        let rows: Vec<CompareRow> = compare(&sc)
            .unwrap()
            .into_iter()
            .map(|(p, s)| CompareRow::new(p, sc.clone().with_preset(p), s).unwrap())
            .collect();
        let csv = compare_csv(&rows, 0.5, 0.1);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 1 + rows.len());
        let col = COMPARE_COLUMNS
            .iter()
            .position(|c| *c == "min_clearance_m")
            .unwrap();
        for (line, r) in lines[1..].iter().zip(&rows) {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), COMPARE_COLUMNS.len(), "{line}");
            let clr: f64 = cells[col].parse().unwrap();
            // The surface gap is the centre distance less obstacle radius and body radius.
            let expect = r.summary.min_obstacle_distance - 0.5 - sc.phys.body_radius;
            assert!((clr - expect).abs() < 1e-6, "{clr} vs {expect}");
        }
        // apf collides: its Reward is spelled -inf.
        assert!(lines[1].contains(",-inf,"), "{}", lines[1]);
        let md = compare_markdown(&rows, 0.5, 0.1);
        assert_eq!(
            md.lines().filter(|l| l.starts_with("| ")).count(),
            1 + rows.len()
        );
    }
}
