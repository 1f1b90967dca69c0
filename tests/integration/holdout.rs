//! `sweep --holdout N`: the best candidates re-scored on fields the search never flew, for
//! random search and successive halving; the same bytes on 1 and 2 threads and after a resume;
//! the bad values.

use crate::support::{load_scenario, ok, read_text, swarmfield, text};
use serde_json::Value;
use std::path::Path;

fn json(p: &Path) -> Value {
    serde_json::from_str(&read_text(p)).unwrap()
}

fn sweep(dir: &Path, threads: &str, extra: &[&str]) -> String {
    let mut args = vec![
        "sweep",
        "--candidates",
        "12",
        "--fields",
        "3",
        "--seed",
        "4",
        "--holdout",
        "3",
        "--backend",
        "cpu",
        "--threads",
        threads,
        "-q",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn a_sweep_rescores_its_top_on_fresh_fields_the_same_on_any_thread_count_and_resume() {
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let printed = sweep(&a, "2", &[]);
    assert!(
        printed.contains(
            "hold-out: the 5 best of the random search re-scored on 3 fresh fields (3..5)"
        ),
        "{printed}"
    );
    let doc = json(&a.join("holdout.json"));
    assert_eq!(
        doc["training_fields"],
        serde_json::json!({"first": 0, "end": 3})
    );
    assert_eq!(
        doc["holdout_fields"],
        serde_json::json!({"first": 3, "end": 6})
    );
    assert_eq!(doc["strategy"], "random");
    let cands = doc["candidates"].as_array().unwrap();
    assert_eq!(cands.len(), 5, "the default --holdout-top");
    // The training ranks are the sweep's top 5, its winner the one best.toml holds.
    let top: Vec<u64> = json(&a.join("sweep.json"))["top"]
        .as_array()
        .unwrap()
        .iter()
        .take(5)
        .map(|c| c["id"].as_u64().unwrap())
        .collect();
    let mut by_train: Vec<(u64, u64)> = cands
        .iter()
        .map(|c| {
            (
                c["training"]["rank"].as_u64().unwrap(),
                c["id"].as_u64().unwrap(),
            )
        })
        .collect();
    by_train.sort();
    assert_eq!(by_train.iter().map(|x| x.1).collect::<Vec<_>>(), top);
    for (q, c) in cands.iter().enumerate() {
        assert_eq!(c["holdout"]["rank"].as_u64().unwrap(), q as u64 + 1);
        assert_eq!(c["holdout"]["episodes"], 3);
        assert_eq!(c["training"]["episodes"], 3);
        assert_eq!(c["best_toml"], c["training"]["rank"] == 1);
        let ci = &c["holdout"]["success_rate_ci95"];
        let p = c["holdout"]["success_rate"].as_f64().unwrap();
        assert!(ci[0].as_f64().unwrap() <= p && p <= ci[1].as_f64().unwrap());
    }
    // The hold-out fields are none of the training fields recorded in fields.json.
    let sc = load_scenario("paper_known.toml");
    let mut set = swarmfield::tune::settings::SweepSettings::paper(4, 12, 3);
    set.field_spec = sc.field_spec();
    let held = swarmfield::tune::holdout::holdout_fields(&sc, &set, 3).unwrap();
    let fields = json(&a.join("fields.json"));
    let train: Vec<&Value> = fields["fields"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| &f["centers"])
        .collect();
    assert_eq!(train.len(), 3);
    assert_eq!(held.iter().map(|h| h.index).collect::<Vec<_>>(), [3, 4, 5]);
    for h in &held {
        let c = serde_json::to_value(&h.centers).unwrap();
        assert!(
            !train.contains(&&c),
            "a hold-out field equals a training field"
        );
    }
    // One thread: the same bytes.
    sweep(&b, "1", &[]);
    assert_eq!(
        read_text(&a.join("holdout.json")),
        read_text(&b.join("holdout.json"))
    );
    // A resume of an interrupted sweep (its last rows cut off) recomputes the same hold-out.
    let csv = read_text(&b.join("candidates.csv"));
    let kept: Vec<&str> = csv.lines().take(5).collect();
    std::fs::write(b.join("candidates.csv"), kept.join("\n") + "\n").unwrap();
    std::fs::remove_file(b.join("holdout.json")).unwrap();
    sweep(&b, "2", &["--resume"]);
    assert_eq!(read_text(&a.join("candidates.csv")), csv);
    assert_eq!(
        read_text(&a.join("holdout.json")),
        read_text(&b.join("holdout.json"))
    );
}

#[test]
fn halving_rescores_its_rounds_order_and_best_toml_is_among_them() {
    let t = tempfile::tempdir().unwrap();
    let run = |d: &str, threads: &str| {
        let dir = t.path().join(d);
        ok(&[
            "sweep",
            "--strategy",
            "halving",
            "--candidates",
            "8",
            "--fields",
            "4",
            "--holdout",
            "2",
            "--holdout-top",
            "3",
            "--backend",
            "cpu",
            "--threads",
            threads,
            "-q",
            "--out",
            dir.to_str().unwrap(),
        ]);
        dir
    };
    let (a, b) = (run("a", "2"), run("b", "1"));
    assert_eq!(
        read_text(&a.join("holdout.json")),
        read_text(&b.join("holdout.json"))
    );
    let doc = json(&a.join("holdout.json"));
    assert_eq!(doc["strategy"], "halving");
    assert_eq!(
        doc["holdout_fields"],
        serde_json::json!({"first": 4, "end": 6})
    );
    let cands = doc["candidates"].as_array().unwrap();
    assert_eq!(cands.len(), 3);
    let best = json(&a.join("search.json"))["best"]["id"].as_u64().unwrap();
    let first = cands
        .iter()
        .find(|c| c["training"]["rank"] == 1)
        .expect("training rank 1");
    assert_eq!(
        first["id"].as_u64().unwrap(),
        best,
        "halving's winner is its first"
    );
    assert_eq!(first["best_toml"], true);
}

#[test]
fn bad_holdout_values_are_one_line_usage_errors() {
    for (args, want) in [
        (&["--holdout", "0"][..], "--holdout"),
        (
            &["--holdout", "99999999999"][..],
            "--holdout 99999999999 is too large",
        ),
        (&["--holdout", "-1"][..], "--holdout"),
        (&["--holdout-top", "3"][..], "--holdout"),
        (
            &["--holdout", "2", "--holdout-top", "0"][..],
            "--holdout-top",
        ),
        (
            &["--holdout", "2", "--shard", "1/2"][..],
            "--holdout ranks the whole sweep",
        ),
    ] {
        let mut all = vec!["sweep", "--candidates", "4", "--fields", "2", "-q"];
        all.extend_from_slice(args);
        let o = swarmfield(&all, &[]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {err}");
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{all:?}: {err}");
        assert!(lines[0].contains(want), "{all:?}: {err}");
    }
}

#[test]
fn with_the_scenarios_own_obstacles_the_holdout_draws_random_fields() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("s");
    ok(&[
        "sweep",
        "--fields",
        "scenario",
        "--candidates",
        "3",
        "--holdout",
        "2",
        "--backend",
        "cpu",
        "-q",
        "--out",
        d.to_str().unwrap(),
    ]);
    let doc = json(&d.join("holdout.json"));
    assert_eq!(doc["training_fields"], Value::Null);
    assert_eq!(
        doc["holdout_fields"],
        serde_json::json!({"first": 1, "end": 3})
    );
    assert_eq!(doc["candidates"].as_array().unwrap().len(), 3);
}
