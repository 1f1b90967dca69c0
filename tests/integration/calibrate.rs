//! `reproduce --calibrate` from the outside: a small budget writes calibration.md with every
//! section, a calibration.json that its schema accepts and whose best setting is at least as
//! good as the defaults, and a calibrated scenario that loads and flies; bad flags are one line
//! and exit code 2.

use crate::support::{bin, read_text, text};
use swarmfield::output::schema::schemas;
use swarmfield::study::calibrate::Space;
use swarmfield::Scenario;

#[test]
fn a_small_calibration_writes_every_section_and_a_scenario_that_flies() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let budget = Space::paper().min_budget().to_string();
    let run = bin()
        .args([
            "reproduce",
            "--calibrate",
            "--budget",
            &budget,
            "--quick",
            "-q",
        ])
        .args(["--seed", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run.stderr));
    assert!(text(&run.stdout).contains("calibration.md"));

    let md = read_text(&out.join("calibration.md"));
    for (k, title) in [
        "What was searched",
        "The calibrated setting",
        "The paper's numbers under the calibrated setting",
        "Which claims hold",
        "Sensitivity",
        "Conclusion",
        "Unknown environment under the calibrated setting",
    ]
    .iter()
    .enumerate()
    {
        assert!(
            md.contains(&format!("## {}. {title}\n", k + 1)),
            "missing {title}"
        );
    }
    assert!(!md.contains("Partial") && !md.contains("Not run"), "{md}");
    assert!(md.contains("RSHO's conclusions"));
    // One sensitivity row per knob and categorical choice.
    let rows = md
        .lines()
        .skip_while(|l| !l.starts_with("## 5."))
        .filter(|l| l.starts_with("| ") && !l.starts_with("| setting"))
        .take_while(|l| !l.starts_with("## 6."))
        .count();
    assert!(
        rows >= Space::paper().knobs.len() + 2,
        "{rows} sensitivity rows"
    );

    let doc: serde_json::Value =
        serde_json::from_str(&read_text(&out.join("calibration.json"))).unwrap();
    let (_, schema) = schemas()
        .into_iter()
        .find(|(n, _)| *n == "calibration.schema.json")
        .expect("calibration schema");
    let v = jsonschema::validator_for(&serde_json::to_value(&schema).unwrap()).unwrap();
    let errors: Vec<String> = v.iter_errors(&doc).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(doc["complete"], true);
    assert_eq!(doc["version"], 1);
    let obj = |k: &str| doc[k]["objective"].as_f64().unwrap();
    assert!(
        obj("best") <= obj("default"),
        "the start is among the flown settings"
    );
    assert_eq!(doc["conclusion"].as_array().unwrap().len(), 6);
    assert_eq!(doc["outcomes"].as_array().unwrap().len(), 5);
    assert!(doc["unknown"]["calibrated"]["fields"].as_u64().unwrap() > 0);

    // The calibrated scenario loads and flies as the calibration says.
    let sc = Scenario::load(&out.join("paper_known_calibrated.toml")).unwrap();
    let want = doc["best"]["settings"]["alpha_v_per_s"].as_f64().unwrap();
    assert_eq!(sc.phys.alpha_v, want);
    let flown = bin()
        .args(["compare", "--format", "json"])
        .arg(out.join("paper_known_calibrated.toml"))
        .output()
        .unwrap();
    assert!(flown.status.success(), "{}", text(&flown.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&flown.stdout).unwrap();
    let opt = &rows.as_array().unwrap()[3];
    assert_eq!(
        opt["max_spacing_m"].as_f64().unwrap(),
        doc["best"]["numbers"]["max_spacing_optimal_m"]
            .as_f64()
            .unwrap()
    );
}

#[test]
fn bad_calibrate_flags_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (args, needle) in [
        (vec!["--calibrate", "--budget", "10"], "--budget"),
        (vec!["--calibrate", "--budget", "999999999999"], "--budget"),
        (vec!["--budget", "500"], "--calibrate"),
    ] {
        let o = bin()
            .args(["reproduce", "--out", out])
            .args(&args)
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    let o = bin()
        .args(["reproduce", "--out", out, "--calibrate", "--budget", "x"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).lines().next().unwrap().contains("--budget"));
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "nothing is written on bad input"
    );
}
