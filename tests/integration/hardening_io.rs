//! The binary on hostile terminals and inputs: a stdout or stderr that cannot be written, negative
//! numbers in numeric flags, scenario paths that are not regular files, and control characters
//! in names. Every case must end with a normal exit code and a one-line error, never a panic
//! (exit 101), a hang or an unbounded read.

use crate::support::{bin, scenario_path, swarmfield, text};
use std::process::{Output, Stdio};

/// Exit code of a Rust panic: must never be seen.
const PANIC: i32 = 101;

fn assert_no_panic(o: &Output, what: &str) {
    let err = text(&o.stderr);
    assert_ne!(o.status.code(), Some(PANIC), "{what} panicked: {err}");
    assert!(!err.contains("panicked"), "{what} panicked: {err}");
}

/// `/dev/full` answers every write with ENOSPC.
#[cfg(target_os = "linux")]
fn dev_full() -> Stdio {
    Stdio::from(std::fs::File::create("/dev/full").expect("/dev/full"))
}

#[cfg(target_os = "linux")]
#[test]
fn full_stdout_ends_with_one_error_line_and_exit_1() {
    let dup = tempfile::tempdir().unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["run".into()],
        vec!["run".into(), "--format".into(), "json".into()],
        vec!["compare".into()],
        vec![
            "run".into(),
            "--out".into(),
            dup.path().join("run").display().to_string(),
        ],
    ];
    for args in cases {
        let o = bin()
            .args(&args)
            .stdout(dev_full())
            .output()
            .expect("run swarmfield");
        let what = args.join(" ");
        assert_no_panic(&o, &what);
        assert_eq!(o.status.code(), Some(1), "{what}");
        let err = text(&o.stderr);
        let lines: Vec<&str> = err.lines().collect();
        assert_eq!(lines.len(), 1, "{what}: {err}");
        assert!(
            lines[0].starts_with("error: cannot write to stdout"),
            "{what}: {err}"
        );
    }
}

#[cfg(target_os = "linux")]
#[test]
fn full_stderr_does_not_stop_a_run_with_warnings() {
    // Without allow_duplicates the literal scenario's duplicate obstacles are dropped with a
    // warning on stderr each.
    let text_in = std::fs::read_to_string(scenario_path("paper_known_literal.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("dup.toml");
    let body: String = text_in
        .lines()
        .filter(|l| !l.contains("allow_duplicates"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&p, body).unwrap();
    let warned = bin().arg("run").arg(&p).output().unwrap();
    assert!(
        text(&warned.stderr).contains("warning:"),
        "the scenario must warn"
    );
    let o = bin()
        .arg("run")
        .arg(&p)
        .stderr(dev_full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(o.stdout, warned.stdout, "stdout must not depend on stderr");
}

#[cfg(target_os = "linux")]
#[test]
fn sweep_with_out_writes_its_files_when_stdout_is_full() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let o = bin()
        .args(["sweep", "--candidates", "3", "--fields", "1", "--quiet"])
        .args(["--backend", "cpu", "--out"])
        .arg(&out)
        .stdout(dev_full())
        .output()
        .unwrap();
    assert_no_panic(&o, "sweep --out > /dev/full");
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("cannot write to stdout"));
    for f in ["candidates.csv", "fields.json", "best.toml", "sweep.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("candidates.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "header and 3 candidates: {csv}");
}

/// Every numeric flag of every subcommand is covered by the binary's own unit test, which walks
/// clap's command definition; this checks the same end to end for one flag of each kind.
#[test]
fn negative_number_is_the_flags_value_and_is_rejected_with_its_range() {
    let cases: [(&[&str], &str, &str); 5] = [
        (&["run", "--c2", "-1"], "--c2", ">= 0"),
        (&["sweep", "--seed", "-1"], "--seed", "0..="),
        (
            &["sweep", "--wp-range", "-1,2"],
            "--wp-range",
            "0 <= LOW < HIGH",
        ),
        (
            &["validate", "--restitution", "-0.5"],
            "--restitution",
            "[0, 1]",
        ),
        (
            &["merge", "d", "--out", "o", "--top", "-3"],
            "--top",
            "0..=",
        ),
    ];
    for (args, flag, range) in cases {
        let o = bin().args(args).output().unwrap();
        let err = text(&o.stderr);
        let first = err.lines().next().unwrap_or_default();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
        let value = args.last().unwrap();
        assert!(
            first.contains(flag) && first.contains(value) && first.contains(range),
            "{args:?}: the first line must name the flag, the value and the range: {first}"
        );
    }
}

/// Runs `swarmfield ARGS`, killed after `secs` seconds: the answer must come well before.
fn within(secs: u64, args: &[&str]) -> Output {
    let mut child = bin()
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed().as_secs() >= secs {
            child.kill().unwrap();
            panic!("{args:?} still running after {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn assert_rejected(o: &Output, path: &str, fragment: &str) {
    let err = text(&o.stderr);
    assert_no_panic(o, path);
    assert_eq!(o.status.code(), Some(2), "{path}: {err}");
    assert_eq!(err.lines().count(), 1, "{path}: {err}");
    assert!(
        err.contains(path) && err.contains(fragment),
        "{path}: {err}"
    );
}

#[cfg(unix)]
#[test]
fn scenario_and_weights_that_are_not_regular_files_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("scenario.fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let fifo = fifo.to_str().unwrap();
    let dir_path = dir.path().to_str().unwrap();
    for p in ["/dev/zero", "/dev/urandom", fifo, dir_path] {
        assert_rejected(&within(20, &["run", p]), p, "not a regular file");
        assert_rejected(&within(20, &["sweep", p]), p, "not a regular file");
        assert_rejected(
            &within(20, &["run", "--weights", p]),
            p,
            "not a regular file",
        );
    }
}

#[test]
fn scenario_files_over_4_mib_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("huge.toml");
    // Valid TOML (comments), so only the size can be the reason.
    let line = "# padding padding padding padding padding padding padding padding\n";
    std::fs::write(&p, line.repeat(4 * 1024 * 1024 / line.len() + 1)).unwrap();
    let p = p.to_str().unwrap();
    assert_rejected(&within(20, &["run", p]), p, "larger than 4 MiB");
    assert_rejected(
        &within(20, &["run", "--weights", p]),
        p,
        "larger than 4 MiB",
    );
}

#[test]
fn dash_reads_the_scenario_from_stdin_with_the_same_limit() {
    use std::io::Write;
    let file = scenario_path("obstacle_free.toml");
    let from_file = bin().arg("run").arg(&file).output().unwrap();
    let piped = |input: Vec<u8>| {
        let mut child = bin()
            .args(["run", "-"])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        // The binary may stop reading at the limit; a broken pipe here is expected then.
        let _ = stdin.write_all(&input);
        drop(stdin);
        child.wait_with_output().unwrap()
    };
    let o = piped(std::fs::read(&file).unwrap());
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        text(&o.stdout),
        text(&from_file.stdout).replace(&file.display().to_string(), "<stdin>")
    );
    let o = piped(vec![b' '; 5 * 1024 * 1024]);
    assert_rejected(&o, "<stdin>", "larger than 4 MiB");
}

#[test]
fn control_characters_in_paths_are_escaped_in_the_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("two\nlines\r.toml");
    let o = bin().arg("run").arg(&missing).output().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("two\\nlines\\r.toml"), "{err}");
    let o = bin()
        .args(["run", "--out"])
        .arg(dir.path().join("out\nput").join("\u{1b}[31m"))
        .output()
        .unwrap();
    // The directory may be creatable; the point is that nothing prints raw control characters.
    let err = text(&o.stderr);
    assert!(!err.contains('\u{1b}'), "{err}");
}

#[test]
fn a_failed_write_of_run_out_leaves_no_partial_file() {
    let dir = tempfile::tempdir().unwrap();
    // A non-empty directory where metrics.json goes: the final rename must fail.
    std::fs::create_dir_all(dir.path().join("metrics.json").join("keep")).unwrap();
    let o = bin()
        .args(["run", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let err = text(&o.stderr);
    assert_no_panic(&o, "run --out");
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("metrics.json"), "{err}");
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.ends_with(".tmp")),
        "temporary left behind: {names:?}"
    );
    // trajectory.csv, written before, is whole: every row has the header's columns.
    let csv = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let cols = csv.lines().next().unwrap().split(',').count();
    assert!(csv.ends_with('\n'));
    assert!(csv.lines().all(|l| l.split(',').count() == cols));
}

/// Runs the binary with its stdout a pipe whose read end is closed at once.
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = bin()
        .args(args)
        .env("SWARMFIELD_BACKEND", "cpu")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

fn names(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_closed_stdout_stops_neither_robustness_nor_merge_before_their_files() {
    let t = tempfile::tempdir().unwrap();
    let p = |name: &str| t.path().join(name).display().to_string();
    let study = |out: &str| {
        vec![
            "robustness".to_string(),
            "--vary".into(),
            "params.k_c=0.5,1".into(),
            "--fields".into(),
            "2".into(),
            "-q".into(),
            "--out".into(),
            out.to_string(),
        ]
    };
    let args = study(&p("open"));
    let o = swarmfield(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        &[("SWARMFIELD_BACKEND", "cpu")],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let args = study(&p("closed"));
    let o = with_closed_stdout(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_no_panic(&o, "robustness with a closed stdout");
    assert_eq!(
        names(&t.path().join("open")),
        names(&t.path().join("closed"))
    );

    // run, compare and validate with --out: the files are the result there too (a closed pipe
    // used to end them by SIGPIPE).
    for cmd in ["run", "compare", "validate"] {
        let (open, closed) = (p(&format!("{cmd}_open")), p(&format!("{cmd}_closed")));
        let o = swarmfield(&[cmd, "--out", &open], &[("SWARMFIELD_BACKEND", "cpu")]);
        assert!(o.status.success(), "{cmd}: {}", text(&o.stderr));
        let o = with_closed_stdout(&[cmd, "--out", &closed]);
        assert_no_panic(&o, cmd);
        assert!(
            o.status.code().is_some(),
            "{cmd} killed by a signal: {:?}",
            o.status
        );
        assert_eq!(
            names(std::path::Path::new(&open)),
            names(std::path::Path::new(&closed)),
            "{cmd}"
        );
    }

    for s in ["1/2", "2/2"] {
        let out = p(&format!("shard{}", &s[..1]));
        let o = swarmfield(
            &[
                "sweep",
                "--candidates",
                "40",
                "--fields",
                "2",
                "--shard",
                s,
                "-q",
                "--out",
                &out,
            ],
            &[("SWARMFIELD_BACKEND", "cpu")],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
    }
    let merge = |out: &str| {
        vec![
            "merge".to_string(),
            p("shard1"),
            p("shard2"),
            "--plot".into(),
            "--objectives".into(),
            "success,effort".into(),
            "--pick".into(),
            "effort".into(),
            "--out".into(),
            out.to_string(),
        ]
    };
    let args = merge(&p("merged_open"));
    let o = swarmfield(&args.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let args = merge(&p("merged_closed"));
    let o = with_closed_stdout(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_no_panic(&o, "merge with a closed stdout");
    let want = names(&t.path().join("merged_open"));
    assert!(
        want.iter().any(|n| n == "pareto.csv") && want.iter().any(|n| n.ends_with(".png")),
        "{want:?}"
    );
    assert_eq!(want, names(&t.path().join("merged_closed")));
    for f in ["best.toml", "pareto.csv", "candidates.csv"] {
        assert_eq!(
            std::fs::read(t.path().join("merged_open").join(f)).unwrap(),
            std::fs::read(t.path().join("merged_closed").join(f)).unwrap(),
            "{f}"
        );
    }
}
