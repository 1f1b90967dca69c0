//! The bad-scenario corpus: every file in tests/bad_scenarios/ must be rejected with one clear
//! line naming the file and containing the fragment given in its `# expect:` header, both by the
//! library and by the binary (exit code 2, no panic).

use std::path::{Path, PathBuf};
use std::process::Command;
use swarmfield::Scenario;

fn corpus() -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenarios");
    let mut out: Vec<(PathBuf, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let first = text.lines().next().unwrap_or_default();
            let fragment = first
                .strip_prefix("# expect: ")
                .unwrap_or_else(|| panic!("{}: no `# expect:` header", p.display()));
            (p.clone(), fragment.trim().to_string())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn corpus_is_large_enough() {
    assert!(
        corpus().len() >= 12,
        "the issue asks for at least 12 bad scenarios"
    );
}

#[test]
fn library_rejects_each_with_the_expected_message() {
    for (path, fragment) in corpus() {
        let err = Scenario::load(&path)
            .expect_err(&format!("{} should be rejected", path.display()))
            .to_string();
        assert!(
            err.contains(&fragment),
            "{}: message `{err}` lacks `{fragment}`",
            path.display()
        );
        assert!(
            err.starts_with(&path.display().to_string()),
            "{}: message must name the file: `{err}`",
            path.display()
        );
        assert!(
            !err.contains('\n'),
            "{}: message must be one line: `{err}`",
            path.display()
        );
    }
}

#[test]
fn binary_exits_2_with_one_line_and_no_panic() {
    let bin = env!("CARGO_BIN_EXE_swarmfield");
    for (path, fragment) in corpus() {
        let out = Command::new(bin).arg("run").arg(&path).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: stderr {stderr}",
            path.display()
        );
        assert!(!stderr.contains("panicked"), "{}: {stderr}", path.display());
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{}: {stderr}",
            path.display()
        );
        assert!(stderr.contains(&fragment), "{}: {stderr}", path.display());
    }
}

#[test]
fn unknown_preset_flag_and_missing_file_exit_2() {
    let bin = env!("CARGO_BIN_EXE_swarmfield");
    let out = Command::new(bin)
        .args(["run", "--controller", "nope"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // A prefix of presets is answered with those presets, a typo with the nearest one.
    for (given, want) in [
        (
            "iapf",
            "iapf-nonoptimal or iapf-optimal or iapf-optimal-no-interuav",
        ),
        ("iapf-optimall", "did you mean iapf-optimal?"),
    ] {
        for cmd in ["run", "robustness"] {
            let out = Command::new(bin)
                .args([cmd, "--controller", given])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(err.contains(want), "{cmd} --controller {given}: {err}");
        }
    }
    let out = Command::new(bin)
        .args(["run", "/nonexistent/scenario.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read"));
}

#[test]
fn run_json_has_the_stable_keys() {
    let bin = env!("CARGO_BIN_EXE_swarmfield");
    let out = Command::new(bin)
        .args(["run", "--controller", "apf", "--format", "json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "outcome",
        "mission_time_s",
        "collisions",
        "min_clearance_m",
        "max_spacing_m",
        "min_spacing_m",
        "max_spacing_change_m",
        "formation_error_integral_m_s",
        "control_effort_m2_s3",
        "peak_speed_mps",
        "escape_uavs",
        "reward",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["outcome"], "collided");
    assert!(v["mission_time_s"].is_null());
    let c = &v["collisions"][0];
    assert_eq!(
        (c["kind"].as_str(), c["uav"].as_u64(), c["other"].as_u64()),
        (Some("uav-obstacle"), Some(1), Some(1))
    );
    assert!(v["reward"].is_null(), "a -inf Reward is written as null");
}

#[test]
fn run_out_writes_trajectory_and_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_swarmfield");
    let out = Command::new(bin)
        .args(["run", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    let csv = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,uav,x,y,vx,vy,ux,uy,mode"));
    // 4 UAVs per state; the last state is the arrival.
    assert_eq!((csv.lines().count() - 1) % 4, 0);
    assert!(csv.contains(",escape"));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(m["outcome"], "arrived");
    assert_eq!(m["escape_uavs"].as_array().unwrap().len(), 3);
}

/// Weights reach a scenario from a file (`--weights`) and from `--include` under the limits a
/// scenario file's `[controller]` meets: a ratio wp / wc beyond the validation limit is one
/// line naming where the weights came from and the limit, not a flight with infinite effort.
#[test]
fn weights_from_a_file_or_an_include_meet_the_scenario_limits() {
    let t = tempfile::tempdir().unwrap();
    let w = t.path().join("w.toml");
    std::fs::write(&w, "[controller]\nwp = 1e300\nwv = 1\nwc = 0.5\n").unwrap();
    let w = w.to_str().unwrap();
    for args in [
        vec!["run", "--weights", w],
        vec!["compare", "--weights", w],
        vec![
            "sweep",
            "--candidates",
            "2",
            "--fields",
            "1",
            "--include",
            "1e300,1",
        ],
    ] {
        let o = crate::support::swarmfield(&args, &[]);
        let err = crate::support::text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        let source = if args[0] == "sweep" { "--include" } else { w };
        assert!(err.contains(source), "{args:?}: names the source: {err}");
        assert!(
            err.contains("1e6") && err.contains("1e300"),
            "{args:?}: {err}"
        );
        assert!(err.len() < 300, "{args:?}: no 300-digit numbers: {err}");
    }
}
