//! `swarmfield validate` from the outside: files and stable JSON keys, and bad input as one line
//! with exit code 2.

use crate::support::{bin, scenario_path};
use swarmfield::output::validation::VALIDATION_VERSION;

#[test]
fn out_dir_gets_contacts_trajectory_and_validation_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .arg("validate")
        .arg(scenario_path("collide_obstacle.toml"))
        .arg("--out")
        .arg(dir.path())
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("validation.json")).unwrap())
            .unwrap();
    assert_eq!(doc, file);
    assert_eq!(doc["version"], VALIDATION_VERSION);
    let c = &doc["contacts"][0];
    for key in ["t_s", "kind", "a", "b", "max_force_n", "max_penetration_m"] {
        assert!(!c[key].is_null(), "contact key {key} missing: {c}");
    }
    assert_eq!(c["kind"], "uav-obstacle");
    assert_eq!(
        (c["a"].as_str(), c["b"].as_str()),
        (Some("UAV2"), Some("obstacle 2"))
    );
    assert!(doc["max_position_diff_before_contact_m"].as_f64().unwrap() < 1e-4);
    assert_eq!(doc["verdicts_agree"], true);

    let contacts = std::fs::read_to_string(dir.path().join("contacts.csv")).unwrap();
    assert!(
        contacts.starts_with("t,t_end,duration_s,kind,a,b,"),
        "{contacts}"
    );
    assert_eq!(
        contacts.lines().count(),
        1 + doc["contacts"].as_array().unwrap().len()
    );
    let traj = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    assert!(traj.starts_with("t,uav,x,y,vx,vy,ux,uy,mode"));
}

#[test]
fn text_summary_says_no_contact_for_the_paper_flight() {
    let out = bin().args(["validate"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("no contact"), "{text}");
    assert!(text.contains("verdicts    agree"), "{text}");
}

#[test]
fn random_fields_print_the_agreement_table_as_json() {
    let out = bin()
        .args([
            "validate",
            "--random-fields",
            "4",
            "--seed",
            "3",
            "--controller",
            "apf-optimal",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let t = &doc["table"];
    let sum: u64 = [
        "fast_collided_rapier_contact",
        "fast_collided_rapier_none",
        "fast_clear_rapier_contact",
        "fast_clear_rapier_none",
    ]
    .iter()
    .map(|k| t[*k].as_u64().unwrap())
    .sum();
    assert_eq!(sum, 4);
    assert_eq!(doc["fields"].as_array().unwrap().len(), 4);
    assert_eq!(doc["seed"], 3);
    assert_eq!(doc["version"], VALIDATION_VERSION);
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    for args in [
        vec!["validate", "--random-fields", "0"],
        vec!["validate", "--restitution", "1.5"],
        vec!["validate", "--friction", "-1"],
        vec!["validate", "--solver-iterations", "0"],
        vec!["validate", "no/such/file.toml"],
        vec!["validate", "--seed", "3"],
    ] {
        let out = bin().args(&args).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn random_field_results_do_not_depend_on_the_thread_count() {
    let run = |threads: &str| {
        let out = bin()
            .args([
                "validate",
                "--random-fields",
                "6",
                "--seed",
                "11",
                "--controller",
                "apf-optimal",
            ])
            .args(["--format", "json", "--threads", threads])
            .output()
            .unwrap();
        assert!(out.status.success());
        let mut doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let o = doc.as_object_mut().unwrap();
        o.remove("wall_s");
        o.remove("threads");
        doc
    };
    assert_eq!(run("1"), run("2"));
}

#[test]
fn plot_draws_the_cosimulated_flight_with_rapier_contacts() {
    // apf-optimal on the paper scenario: rapier records two UAV-obstacle contacts.
    let dir = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["validate", "--controller", "apf-optimal", "--plot", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "path_map.svg",
        "path_map.png",
        "velocity.svg",
        "spacing.png",
        "formation.gif",
    ] {
        let len = std::fs::metadata(dir.path().join(f))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 1000, "{f} missing or empty");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("validation.json")).unwrap())
            .unwrap();
    let contacts = doc["contacts"].as_array().unwrap().len();
    assert!(contacts >= 1);
    // Every rapier contact is listed in the path map's legend.
    let svg = std::fs::read_to_string(dir.path().join("path_map.svg")).unwrap();
    let marked: usize = svg
        .split("contact (")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .and_then(|n| n.parse().ok())
        .expect("the path map's legend counts the contacts");
    assert!(
        marked >= contacts,
        "{marked} marks for {contacts} rapier contacts"
    );
    // --plot needs --out and a single scenario.
    let out = bin().args(["validate", "--plot"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = bin()
        .args(["validate", "--plot", "--random-fields", "3", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn random_field_rows_reach_fields_csv_as_they_finish_so_a_killed_run_keeps_them() {
    let full = tempfile::tempdir().unwrap();
    let o = bin()
        .args([
            "validate",
            "--random-fields",
            "6",
            "--seed",
            "3",
            "--threads",
            "1",
        ])
        .arg("--out")
        .arg(full.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let complete = std::fs::read_to_string(full.path().join("fields.csv")).unwrap();
    assert_eq!(complete.lines().count(), 7, "{complete}");

    // The same run with many more fields, killed once two rows are on disk.
    let cut = tempfile::tempdir().unwrap();
    let mut child = bin()
        .args([
            "validate",
            "--random-fields",
            "100000",
            "--seed",
            "3",
            "--threads",
            "1",
        ])
        .arg("--out")
        .arg(cut.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let csv = cut.path().join("fields.csv");
    let rows_on_disk = || {
        std::fs::read_to_string(&csv)
            .map(|t| t.lines().count().saturating_sub(1))
            .unwrap_or(0)
    };
    // A hang guard, not a timing assertion: the rows appear within well under a minute.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while rows_on_disk() < 2 && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = kept.lines().collect();
    assert!(lines.len() >= 3, "{kept}");
    // Every complete line kept is the uninterrupted run's line (field k depends only on seed, k).
    let want: Vec<&str> = complete.lines().collect();
    for (k, l) in lines.iter().enumerate().take(want.len()) {
        if kept.ends_with('\n') || k + 1 < lines.len() {
            assert_eq!(*l, want[k], "line {}", k + 1);
        }
    }
}

#[test]
fn the_headline_is_the_outcome_agreement_and_every_parted_flight_is_explained() {
    let dir = tempfile::tempdir().unwrap();
    let o = bin()
        .arg("validate")
        .arg(scenario_path("octet_ring.toml"))
        .args(["--random-fields", "12", "-q", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let csv = std::fs::read_to_string(dir.path().join("fields.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 12);
    let same_end = rows
        .iter()
        .filter(|r| r[col("fast_outcome")] == r[col("rapier_outcome")])
        .count();
    assert!(rows.iter().all(|r| (r[col("outcomes_agree")] == "true")
        == (r[col("fast_outcome")] == r[col("rapier_outcome")])));
    assert!(
        out.contains(&format!("outcomes agree on {same_end} / 12 fields")),
        "{out}"
    );
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("validation.json")).unwrap())
            .unwrap();
    assert_eq!(doc["outcomes_agreeing"], same_end);
    // Every flight that parted by more than 1 mm has a time and a cause, and the counts add up.
    let parted = rows
        .iter()
        .filter(|r| !r[col("parted_t")].is_empty())
        .count();
    let counts = &doc["parted"];
    let total: u64 = ["mode_switch", "contact", "rounding"]
        .iter()
        .map(|k| counts[k].as_u64().unwrap())
        .sum();
    assert_eq!(total as usize, parted);
    for (r, f) in rows.iter().zip(doc["fields"].as_array().unwrap()) {
        let diff: f64 = r[col("max_position_diff_m")].parse().unwrap();
        assert_eq!(r[col("parted_t")].is_empty(), diff <= 1e-3, "{r:?}");
        assert_eq!(f["parted"].is_null(), r[col("parted_t")].is_empty());
    }
    assert!(parted > 0, "octet_ring's flights part on some field: {out}");
}
