//! Bad sweep/merge flags give one clear line on stderr and exit code 2 (through the binary).

use std::process::Command;

fn swarmfield(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_swarmfield"))
        .args(args)
        .output()
        .expect("run swarmfield");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn assert_usage(args: &[&str], mentions: &str) {
    let (code, err) = swarmfield(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr:\n{err}");
    let first = err.lines().next().unwrap_or("");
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
