//! `reproduce --quick` writes report.md, every figure it links exists and is a valid file of its
//! type, the known-environment table has a row and a verdict per preset, the unknown-environment
//! section has the sweep scatter, the chosen weights and both experiments beside the HJB weights,
//! and the report is byte-identical for the same options.

use std::path::Path;
use swarmfield::progress::Silent;
use swarmfield::report::reproduce::{reproduce, Options};
use swarmfield::Preset;

/// Targets of markdown links and images, `](target)`.
/// How every verdict label begins (`study::verdict::Verdict::word`, or "holds within" / "holds on").
const VERDICTS: [&str; 4] = [
    "holds",
    "direction holds, size does not",
    "partly holds",
    "does not hold",
];

fn links(md: &str) -> Vec<String> {
    md.split("](")
        .skip(1)
        .filter_map(|rest| rest.split_once(')').map(|(t, _)| t.to_string()))
        .collect()
}

fn check_file(dir: &Path, rel: &str) {
    assert!(
        !rel.starts_with('/') && !rel.contains(".."),
        "link `{rel}` must stay inside the report folder"
    );
    let p = dir.join(rel);
    let bytes = std::fs::read(&p)
        .unwrap_or_else(|e| panic!("report links {rel}, which cannot be read: {e}"));
    assert!(bytes.len() > 200, "{rel} is only {} bytes", bytes.len());
    match p.extension().and_then(|e| e.to_str()) {
        Some("png") => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{rel} is not a PNG"),
        Some("gif") => assert_eq!(&bytes[..6], b"GIF89a", "{rel} is not a GIF"),
        Some("svg") => {
            let s = String::from_utf8(bytes).expect("SVG is text");
            assert!(
                s.contains("<svg") && s.trim_end().ends_with("</svg>"),
                "{rel} is not a complete SVG"
            );
        }
        // The sweep's records beside the scatter.
        Some("csv" | "json" | "toml") => {
            let s = String::from_utf8(bytes).expect("text");
            assert!(s.ends_with('\n'), "{rel} is not a finished text file");
        }
        other => panic!("unexpected figure type {other:?} for {rel}"),
    }
}

#[test]
fn quick_report_links_only_existing_valid_figures_and_is_deterministic() {
    let a = tempfile::tempdir().unwrap();
    let opts = Options {
        quick: true,
        ..Options::new(a.path())
    };
    let report = reproduce(&opts, &Silent).expect("reproduce --quick");
    assert_eq!(report, a.path().join("report.md"));
    let md = std::fs::read_to_string(&report).unwrap();

    let targets = links(&md);
    assert!(
        targets.len() >= 5 * 6,
        "expected the figures of five presets, found {} links",
        targets.len()
    );
    for t in &targets {
        check_file(a.path(), t);
    }
    assert!(
        targets.iter().any(|t| t.ends_with(".gif")),
        "the formation animation is in the report"
    );

    // One table row per preset, each with a verdict, and one sentence per preset below it.
    for p in Preset::ALL {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {} |", p.name())))
            .unwrap_or_else(|| panic!("no table row for {p}"));
        let cells = row.matches(" | ").count() + 1;
        assert_eq!(cells, 10, "{p}: row has {cells} cells: {row}");
        let verdict = row.trim_end_matches(" |").rsplit(" | ").next().unwrap();
        assert!(
            VERDICTS.iter().any(|v| verdict.starts_with(v)),
            "{p}: no verdict in {row}"
        );
        assert!(
            md.contains(&format!("### {} (paper Fig.", p.name())),
            "{p}: no section"
        );
    }
    // docs/model.md section 7 acceptance, seen through the report: optimal IAPF arrives and the
    // directions of its claim hold (its time gain is judged against the paper's 32 %).
    let opt = md
        .lines()
        .find(|l| l.starts_with("| iapf-optimal |"))
        .unwrap();
    assert!(
        opt.contains("| arrived (arrives) |")
            && (opt.contains("| holds within 25 %")
                || opt.contains("| direction holds, size does not (time gain ")),
        "{opt}"
    );
    // Every flight has its rapier record, none is pending any more.
    assert!(
        !md.contains("pending"),
        "nothing is pending in a complete run"
    );
    assert!(
        !md.contains("Pending"),
        "nothing is pending in a complete run"
    );
    let records = md.matches("rapier validation: ").count();
    assert!(
        records >= 5 + 1 + 4,
        "one rapier record per flight (5 presets, Fig. 9a, 4 unknown-environment flights), found {records}"
    );

    // The unknown environment: the sweep scatter, the chosen weights, both experiments beside
    // the HJB weights, each flight's figures.
    let unknown = &md[md
        .find("Unknown environment")
        .expect("unknown-environment section")..];
    for fig in [
        "unknown/sweep_scatter.png",
        "unknown/sweep_scatter.svg",
        "unknown/exp1-rsho/path_map.png",
        "unknown/exp1-hjb/path_map.png",
        "unknown/exp2-rsho/path_map.png",
        "unknown/exp2-hjb/spacing.png",
    ] {
        assert!(targets.iter().any(|t| t == fig), "the report links {fig}");
    }
    let chosen = unknown
        .lines()
        .find(|l| l.starts_with("**Chosen weights: (wp, wv, wc) = ("))
        .expect("chosen weights line");
    let weights = chosen
        .split_once("= (")
        .and_then(|(_, r)| r.split_once(')'))
        .map(|(w, _)| w.to_string())
        .unwrap();
    let parsed: Vec<f64> = weights.split(", ").map(|x| x.parse().unwrap()).collect();
    assert_eq!(parsed.len(), 3, "{chosen}");
    assert!(
        (0.5..5.0).contains(&parsed[0]) && (0.5..10.0).contains(&parsed[1]) && parsed[2] == 0.5,
        "chosen weights inside the sampled box: {chosen}"
    );
    assert!(
        unknown.contains("The HJB weights (2, 4, 0.5) rank "),
        "HJB rank reported"
    );
    for (exp, who, w) in [
        ("1 (random field)", "RSHO", weights.as_str()),
        ("1 (random field)", "HJB", "2, 4, 0.5"),
        ("2 (Table 4 field)", "RSHO", weights.as_str()),
        ("2 (Table 4 field)", "HJB", "2, 4, 0.5"),
    ] {
        let head = format!("| {exp} | {who} ({w}) |");
        let row = unknown
            .lines()
            .find(|l| l.starts_with(&head))
            .unwrap_or_else(|| panic!("no row {head}"));
        assert_eq!(row.matches(" | ").count() + 1, 10, "{row}");
    }
    // Paper values beside ours.
    assert!(unknown.contains("(1.46)") && unknown.contains("(0.76)") && unknown.contains("(0.24)"));
    assert!(unknown.contains("(17.32)") && unknown.contains("(17.48)"));
    for h in ["### Experiment 1", "### Experiment 2"] {
        let part = &unknown[unknown.find(h).unwrap_or_else(|| panic!("no {h}"))..];
        let here = part.lines().find(|l| l.starts_with("Paper: ")).unwrap();
        assert!(
            VERDICTS
                .iter()
                .any(|v| here.contains(&format!("Here: {v}"))),
            "{h}: no verdict in {here}"
        );
        assert!(
            part.contains("\n\nVerdict: **") && part.contains("Compared: "),
            "{h}: no tolerance"
        );
    }
    // The closing section names both experiments.
    let closing = &md[md.find("What reproduces and what does not").unwrap()..];
    assert!(closing.contains("Experiment 1") && closing.contains("Experiment 2"));
    // The quick sweep's 6 fields back no success rate: Experiment 1 cannot simply hold.
    let exp1 = &unknown[unknown.find("### Experiment 1").unwrap()..];
    assert!(
        !exp1.contains("Verdict: **holds on 1 field and"),
        "a quick sweep is flagged: {exp1}"
    );
    assert!(closing.contains("Tolerances (docs/model.md section 6)"));
    assert!(
        !md.contains("## Not finished"),
        "a complete run has no unfinished marker"
    );
    assert!(
        !md.contains(&a.path().display().to_string()),
        "no absolute paths in the report"
    );

    let b = tempfile::tempdir().unwrap();
    reproduce(
        &Options {
            quick: true,
            ..Options::new(b.path())
        },
        &Silent,
    )
    .unwrap();
    assert_eq!(
        md,
        std::fs::read_to_string(b.path().join("report.md")).unwrap(),
        "report differs between runs"
    );
    for t in &targets {
        assert_eq!(
            std::fs::read(a.path().join(t)).unwrap(),
            std::fs::read(b.path().join(t)).unwrap(),
            "{t} differs between runs"
        );
    }
}

#[test]
fn reproduce_cli_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_swarmfield"))
        .args(["reproduce", "--quick", "--seed", "7", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(
        md.contains("--seed 7 --quick"),
        "the report records how it was made"
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_swarmfield"))
        .args(["reproduce", "--quick"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "--out is required");
}

#[test]
fn reproduce_flies_a_given_scenario_such_as_the_calibrated_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = crate::support::scenario_path("paper_known_calibrated.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_swarmfield"))
        .args(["reproduce", "--quick", "-q"])
        .arg(&file)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    let sc = swarmfield::Scenario::load(&file).unwrap();
    assert!(
        md.contains(&format!("Scenario `{}`", sc.name)),
        "the report flew another scenario"
    );
    assert!(
        md.contains("paper_known_calibrated.toml --out"),
        "the command line names the file"
    );
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_swarmfield"))
        .args(["reproduce", "--calibrate", "--out"])
        .arg(dir.path())
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}
