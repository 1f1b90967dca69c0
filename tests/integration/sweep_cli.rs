//! Bad sweep/merge flags give one clear line on stderr and exit code 2 (through the binary);
//! backend selection for `sweep` with wgpu's adapters hidden, so these run on every machine.

use crate::support::{bin, text, NO_ADAPTERS};

fn run_env(args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut c = bin();
    c.args(args).env("WGPU_BACKEND", NO_ADAPTERS);
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().expect("run swarmfield");
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

fn swarmfield(args: &[&str]) -> (i32, String) {
    let (code, _, err) = run_env(args, &[]);
    (code, err)
}

fn assert_usage(args: &[&str], mentions: &str) {
    let (code, err) = swarmfield(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr:\n{err}");
    // A `note:` line (e.g. the auto backend's CPU fallback) may precede the error.
    let first = err.lines().find(|l| !l.starts_with("note:")).unwrap_or("");
    assert!(
        first.starts_with("error:"),
        "{args:?}: first line is not an error line: {err}"
    );
    assert!(
        first.contains(mentions),
        "{args:?}: `{first}` does not mention `{mentions}`"
    );
}

#[test]
fn bad_sweep_flags_exit_2_with_a_clear_line() {
    assert_usage(&["sweep", "--candidates", "0"], "--candidates");
    assert_usage(&["sweep", "--fields", "0"], "--fields");
    assert_usage(&["sweep", "--wp-range", "2,2"], "--wp-range");
    assert_usage(&["sweep", "--wv-range", "5,1"], "--wv-range");
    assert_usage(&["sweep", "--shard", "0/0"], "--shard");
    assert_usage(&["sweep", "--shard", "5/4"], "--shard");
    assert_usage(&["sweep", "--include", "2"], "--include");
    assert_usage(
        &[
            "sweep",
            "--candidates",
            "1",
            "--include",
            "2,4",
            "--include",
            "1,1",
        ],
        "--include",
    );
    assert_usage(&["sweep", "--c1=-1"], "--c1");
    assert_usage(&["sweep", "--backend", "quantum"], "--backend");
    assert_usage(&["sweep", "--field-variant", "sparse"], "--field-variant");
}

#[test]
fn unusable_output_directories_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let file = t.path().join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let under = file.join("out");
    let under = under.to_str().unwrap();
    assert_usage(
        &[
            "sweep",
            "--candidates",
            "1",
            "--fields",
            "1",
            "-q",
            "--out",
            under,
        ],
        "a-file",
    );
    // --resume needs an earlier sweep there.
    let empty = t.path().join("empty");
    assert_usage(
        &[
            "sweep",
            "--candidates",
            "1",
            "--fields",
            "1",
            "-q",
            "--resume",
            "--out",
            empty.to_str().unwrap(),
        ],
        "sweep.json",
    );
    assert_usage(
        &[
            "merge",
            empty.to_str().unwrap(),
            "--out",
            t.path().join("m").to_str().unwrap(),
        ],
        "sweep.json",
    );
}

#[test]
fn sweep_backend_gpu_without_adapter_exits_2_and_auto_falls_back_to_the_cpu() {
    assert_usage(
        &[
            "sweep",
            "--candidates",
            "1",
            "--fields",
            "1",
            "--backend",
            "gpu",
        ],
        "--backend gpu",
    );
    let (code, _, err) = run_env(
        &["sweep", "--candidates", "1", "--fields", "1"],
        &[("SWARMFIELD_BACKEND", "gpu")],
    );
    assert_eq!(code, 2, "{err}");

    let (code, out, err) = run_env(
        &[
            "sweep",
            "--candidates",
            "2",
            "--fields",
            "1",
            "-q",
            "--backend",
            "auto",
        ],
        &[],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        err.lines()
            .filter(|l| l.contains("falling back to the CPU"))
            .count(),
        1,
        "{err}"
    );
    assert!(out.contains("backend cpu ("), "{out}");
    assert!(
        out.lines().any(|l| l.starts_with("throughput: 2 episodes")),
        "{out}"
    );
}

#[test]
fn merge_of_shards_with_objectives_writes_the_pareto_set_and_pick_of_a_single_run() {
    let t = tempfile::tempdir().unwrap();
    let d = |n: &str| t.path().join(n).display().to_string();
    let common = [
        "sweep",
        "--candidates",
        "60",
        "--fields",
        "2",
        "--seed",
        "11",
        "--objectives",
        "success,effort",
        "--pick",
        "effort",
        "-q",
        "--backend",
        "cpu",
    ];
    let sweep = |out: &str, extra: &[&str]| {
        let mut args = common.to_vec();
        args.extend(["--out", out]);
        args.extend(extra);
        let (code, err) = swarmfield(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
    };
    sweep(&d("single"), &[]);
    sweep(&d("s1"), &["--shard", "1/2"]);
    sweep(&d("s2"), &["--shard", "2/2"]);
    let (code, err) = swarmfield(&[
        "merge",
        &d("s1"),
        &d("s2"),
        "--out",
        &d("merged"),
        "--objectives",
        "success,effort",
        "--pick",
        "effort",
    ]);
    assert_eq!(code, 0, "{err}");
    for f in ["candidates.csv", "pareto.csv", "best.toml"] {
        let a = std::fs::read(t.path().join("single").join(f)).unwrap();
        let b = std::fs::read(t.path().join("merged").join(f))
            .unwrap_or_else(|e| panic!("merged/{f}: {e}"));
        assert!(a == b, "{f} of the merge differs from the single run's");
    }
}

#[test]
fn field_and_box_rejections_name_the_file_flag_and_limit() {
    let head_on = crate::support::scenario_path("head_on_pair.toml");
    let head_on = head_on.to_str().unwrap();
    // A shipped scenario whose starts leave the standard field no room: the file and the
    // generator are named (after the loader's warning about its offsets).
    let (code, err) = swarmfield(&["sweep", head_on, "--candidates", "2", "--fields", "1"]);
    assert_eq!(code, 2, "{err}");
    let line = err.lines().find(|l| l.starts_with("error:")).unwrap_or("");
    assert!(
        line.contains("head_on_pair.toml") && line.contains("standard random field"),
        "{err}"
    );
    assert_usage(
        &[
            "sweep",
            "--obstacles",
            "100000",
            "--candidates",
            "2",
            "--fields",
            "1",
        ],
        "at most 64",
    );
    let (code, err) = swarmfield(&[
        "sweep",
        "--wc",
        "1e300",
        "--candidates",
        "2",
        "--fields",
        "1",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--wc") && err.contains("1e300") && err.len() < 400,
        "{err}"
    );
}

#[test]
fn a_refused_resume_leaves_nothing_in_the_directory_but_its_lock() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("empty");
    let out = d.to_str().unwrap();
    assert_usage(
        &[
            "sweep",
            "--candidates",
            "2",
            "--fields",
            "1",
            "--resume",
            "--out",
            out,
        ],
        "--resume needs",
    );
    let left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != swarmfield::output::rundir::LOCK_FILE)
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn help_and_version_into_a_full_stdout_fail_in_one_line() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return; // no /dev/full on this platform
    };
    for flag in ["--help", "--version"] {
        let o = bin()
            .arg(flag)
            .stdout(full.try_clone().unwrap())
            .output()
            .unwrap();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{flag}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{flag}: {err}");
        assert!(
            err.starts_with("error: cannot write to stdout"),
            "{flag}: {err}"
        );
    }
}
