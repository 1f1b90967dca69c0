//! `--resume` and `merge` never mix in rows, backends or directories that do not belong to the
//! sweep: foreign or edited rows are refused with the file and line named, a resume on another
//! backend needs `--force-backend` and is then recorded, and `merge --out` neither replaces a
//! finished sweep without `--force` nor writes into one of its inputs.

use crate::support::merge;
use crate::support::Call;
use crate::support::{swarmfield, text};
use std::path::{Path, PathBuf};
use swarmfield::error::Error;
use swarmfield::scenario::Scenario;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::{EpisodeResult, Evaluator, Job};
use swarmfield::tune::sweep::{Shard, SweepReport, SweepSettings};

fn opts(dir: &Path) -> Call {
    Call {
        out: Some(dir.to_path_buf()),
        ..Default::default()
    }
}

fn run_with(
    ev: &mut dyn Evaluator,
    set: &SweepSettings,
    o: &Call,
) -> swarmfield::error::Result<SweepReport> {
    o.sweep(&Scenario::default_paper(), set, ev, 5)
}

fn run(set: &SweepSettings, o: &Call) -> swarmfield::error::Result<SweepReport> {
    run_with(&mut CpuEvaluator::new(Some(2)).unwrap(), set, o)
}

fn resume(dir: &Path) -> Call {
    Call {
        resume: true,
        ..opts(dir)
    }
}

fn csv_lines(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("candidates.csv"))
        .unwrap()
        .lines()
        .map(String::from)
        .collect()
}

fn write_lines(dir: &Path, lines: &[String]) {
    std::fs::write(dir.join("candidates.csv"), lines.join("\n") + "\n").unwrap();
}

/// A sweep of `set` in `dir` stopped after `n` candidates.
fn interrupted(set: &SweepSettings, dir: &Path, n: u64) {
    let r = run(
        set,
        &Call {
            max_calls: Some(n),
            chunk: Some(1),
            ..opts(dir)
        },
    )
    .unwrap();
    assert!(!r.complete);
}

fn assert_refused(r: swarmfield::error::Result<SweepReport>, mentions: &[&str]) {
    let e = r.expect_err("the resume must be refused");
    assert_eq!(e.exit_code(), 2, "{e}");
    let msg = e.to_string();
    for m in mentions {
        assert!(msg.contains(m), "`{msg}` does not mention `{m}`");
    }
}

#[test]
fn resume_refuses_rows_of_another_seed_edited_values_and_nan() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(3, 6, 2);
    let whole = t.path().join("whole");
    run(&set, &opts(&whole)).unwrap();
    let other = t.path().join("seed4");
    run(&SweepSettings::paper(4, 6, 2), &opts(&other)).unwrap();
    let good = csv_lines(&whole);
    let foreign = csv_lines(&other);

    let part = t.path().join("part");
    interrupted(&set, &part, 3);
    let head = csv_lines(&part);
    assert_eq!(head[..], good[..4]);

    // Each tampering of row 2 (line 3): a row of the seed-4 sweep with the same id, an edited
    // success count with rates left alone, a NaN in a mean that must be a number, an edited rate.
    let edit = |col: usize, v: &str| {
        let mut c: Vec<String> = good[2].split(',').map(String::from).collect();
        c[col] = v.into();
        c.join(",")
    };
    let arrived: u32 = good[2].split(',').nth(5).unwrap().parse().unwrap();
    let cases = [
        foreign[2].clone(),
        edit(5, &(arrived ^ 1).to_string()),
        edit(17, "NaN"),
        edit(10, "1.5"),
    ];
    for bad in cases {
        let mut lines = head.clone();
        lines[2] = bad.clone();
        write_lines(&part, &lines);
        assert_refused(run(&set, &resume(&part)), &["candidates.csv", "line 3"]);
        // The refusal leaves the file as it was, so nothing is lost.
        assert_eq!(csv_lines(&part), lines, "{bad}");
    }

    // Removing the bad line and the ones after it re-evaluates them: the result is the
    // uninterrupted run's, byte for byte.
    write_lines(&part, &head[..2]);
    assert!(run(&set, &resume(&part)).unwrap().complete);
    for f in ["candidates.csv", "best.toml"] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(part.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn merge_refuses_a_foreign_row_naming_the_file_and_line() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(3, 6, 2);
    let other = t.path().join("seed4");
    run(&SweepSettings::paper(4, 6, 2), &opts(&other)).unwrap();
    let foreign = csv_lines(&other);
    let mut dirs = Vec::new();
    for i in 1..=2 {
        let d = t.path().join(format!("s{i}"));
        let o = Call {
            shard: Some(Shard { index: i, count: 2 }),
            ..opts(&d)
        };
        run(&set, &o).unwrap();
        dirs.push(d);
    }
    // Shard 2 holds candidates 3..6; its second row is candidate 4.
    let mut lines = csv_lines(&dirs[1]);
    lines[2] = foreign[5].clone();
    write_lines(&dirs[1], &lines);
    let out = t.path().join("merged");
    let e = merge(&dirs, &out, 5, false).expect_err("a foreign row must be refused");
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains(&dirs[1].join("candidates.csv").display().to_string())
            && msg.contains("line 3"),
        "{msg}"
    );
    assert!(!out.join("candidates.csv").exists());
}

/// A CPU evaluator that calls itself a GPU, so that a backend change is tested without one.
struct NamedGpu(CpuEvaluator);

impl Evaluator for NamedGpu {
    fn name(&self) -> String {
        "gpu: test adapter".into()
    }
    fn evaluate(
        &mut self,
        job: &Job<'_>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> swarmfield::error::Result<Vec<EpisodeResult>> {
        self.0.evaluate(job, progress)
    }
}

#[test]
fn resume_on_another_backend_is_refused_unless_forced_and_then_recorded() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(3, 6, 2);
    let part = t.path().join("part");
    interrupted(&set, &part, 2);
    let mut gpu = NamedGpu(CpuEvaluator::new(Some(1)).unwrap());
    let e = run_with(&mut gpu, &set, &resume(&part)).expect_err("backend change");
    assert!(matches!(e, Error::Usage(_)), "{e}");
    assert!(e.to_string().contains("--force-backend"), "{e}");
    assert_eq!(csv_lines(&part).len(), 3, "the refusal writes nothing");

    // Another CPU thread count is the same backend.
    let r = run_with(
        &mut CpuEvaluator::new(Some(1)).unwrap(),
        &set,
        &Call {
            max_calls: Some(1),
            ..resume(&part)
        },
    )
    .unwrap();
    let cpu_name = CpuEvaluator::new(Some(1)).unwrap().name();
    assert!(cpu_name.starts_with("cpu (1 thread"), "{cpu_name}");
    assert_eq!(r.backend, cpu_name);

    let forced = Call {
        force_backend: true,
        ..resume(&part)
    };
    let r = run_with(&mut gpu, &set, &forced).unwrap();
    assert!(r.complete);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(part.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(doc["backend"], format!("{cpu_name} + gpu: test adapter"));
}

fn cli(args: &[&str]) -> (i32, String) {
    let o = swarmfield(args, &[]);
    (o.status.code().unwrap_or(-1), text(&o.stderr))
}

fn cli_sweep(dir: &Path, seed: &str, extra: &[&str]) {
    let d = dir.to_str().unwrap();
    let mut a = vec![
        "sweep",
        "--candidates",
        "4",
        "--fields",
        "2",
        "--seed",
        seed,
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        d,
    ];
    a.extend_from_slice(extra);
    let (code, err) = cli(&a);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn merge_out_never_replaces_a_finished_sweep_without_force_nor_an_input() {
    let t = tempfile::tempdir().unwrap();
    let s: Vec<PathBuf> = (1..=2).map(|i| t.path().join(format!("s{i}"))).collect();
    cli_sweep(&s[0], "3", &["--shard", "1/2"]);
    cli_sweep(&s[1], "3", &["--shard", "2/2"]);
    let finished = t.path().join("finished");
    cli_sweep(&finished, "9", &[]);
    let before = std::fs::read(finished.join("candidates.csv")).unwrap();
    let (a, b) = (s[0].to_str().unwrap(), s[1].to_str().unwrap());

    let f = finished.to_str().unwrap();
    let (code, err) = cli(&["merge", a, b, "--out", f]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(f) && err.contains("--force"), "{err}");
    assert_eq!(
        std::fs::read(finished.join("candidates.csv")).unwrap(),
        before
    );

    let shard1 = std::fs::read(s[0].join("candidates.csv")).unwrap();
    for force in [false, true] {
        let mut args = vec!["merge", a, b, "--out", a];
        if force {
            args.push("--force");
        }
        let (code, err) = cli(&args);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("one of the shard directories"), "{err}");
        assert_eq!(std::fs::read(s[0].join("candidates.csv")).unwrap(), shard1);
    }

    let (code, err) = cli(&["merge", a, b, "--out", f, "--force"]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(
        std::fs::read(finished.join("candidates.csv")).unwrap(),
        before
    );
}

#[test]
fn resume_with_another_shard_names_what_the_run_there_was() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(3, 6, 2);
    let part = t.path().join("part");
    interrupted(&set, &part, 1);
    let e = run(
        &set,
        &Call {
            shard: Some(Shard { index: 1, count: 2 }),
            ..resume(&part)
        },
    )
    .expect_err("other shard");
    let msg = e.to_string();
    assert!(
        msg.contains("a run without --shard")
            && msg.contains("--shard 1/2")
            && !msg.contains("null"),
        "{msg}"
    );
}
