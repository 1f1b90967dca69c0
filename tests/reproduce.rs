//! `reproduce --quick` writes report.md, every figure it links exists and is a valid file of its
//! type, the known-environment table has a row and a verdict per preset, and the report is
//! byte-identical for the same options.

use std::path::Path;
use swarmfield::report::reproduce::{reproduce, Options};
use swarmfield::Preset;

/// Targets of markdown links and images, `](target)`.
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
    assert!(bytes.len() > 1000, "{rel} is only {} bytes", bytes.len());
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
    let report = reproduce(&opts).expect("reproduce --quick");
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
        assert!(
            ["| holds |", "| partly holds |", "| does not hold |"]
                .iter()
                .any(|v| row.ends_with(v)),
            "{p}: no verdict in {row}"
        );
        assert!(
            md.contains(&format!("### {} (paper Fig.", p.name())),
            "{p}: no section"
        );
    }
    // MODEL.md section 7 acceptance, seen through the report: optimal IAPF arrives and its claim holds.
    let opt = md
        .lines()
        .find(|l| l.starts_with("| iapf-optimal |"))
        .unwrap();
    assert!(
        opt.contains("| arrived (arrives) |") && opt.ends_with("| holds |"),
        "{opt}"
    );
    // Sections still waiting for other components say so instead of inventing results.
    assert!(
        md.contains("rapier validation: pending")
            || md.contains("rapier validation: 0 contacts")
            || md.contains("contact(s)")
    );
    assert!(
        !md.contains("## Not finished"),
        "a complete run has no unfinished marker"
    );
    assert!(
        !md.contains(&a.path().display().to_string()),
        "no absolute paths in the report"
    );

    let b = tempfile::tempdir().unwrap();
    reproduce(&Options {
        quick: true,
        ..Options::new(b.path())
    })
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
