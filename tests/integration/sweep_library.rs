//! Sweep determinism, sharding, resume and ranking, through the library API with small
//! sweeps so the suite stays quick.

use crate::support::merge;
use crate::support::Call;
use std::path::Path;
use swarmfield::model::Weights;
use swarmfield::output::sweep::SWEEP_VERSION;
use swarmfield::scenario::Scenario;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::score::rank_cmp;
use swarmfield::tune::sweep::{Shard, SweepReport, SweepSettings};

fn run(set: &SweepSettings, opts: Call, threads: usize) -> SweepReport {
    let mut ev = CpuEvaluator::new(Some(threads)).unwrap();
    opts.sweep(&Scenario::default_paper(), set, &mut ev, 5)
        .unwrap()
}

fn to(dir: &Path) -> Call {
    Call {
        out: Some(dir.to_path_buf()),
        ..Default::default()
    }
}

fn read(dir: &Path, f: &str) -> Vec<u8> {
    std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
}

#[test]
fn same_seed_same_csv_with_one_and_two_threads_and_other_seed_other_fields() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(7, 12, 3);
    run(&set, to(&t.path().join("t1")), 1);
    run(
        &set,
        Call {
            chunk: Some(5),
            ..to(&t.path().join("t2"))
        },
        2,
    );
    let csv1 = read(&t.path().join("t1"), "candidates.csv");
    assert_eq!(csv1, read(&t.path().join("t2"), "candidates.csv"));
    assert_eq!(String::from_utf8_lossy(&csv1).lines().count(), 13);
    assert_eq!(
        read(&t.path().join("t1"), "best.toml"),
        read(&t.path().join("t2"), "best.toml")
    );

    run(&SweepSettings::paper(8, 12, 3), to(&t.path().join("s8")), 2);
    assert_ne!(
        read(&t.path().join("t1"), "fields.json"),
        read(&t.path().join("s8"), "fields.json")
    );
    assert_ne!(csv1, read(&t.path().join("s8"), "candidates.csv"));
}

#[test]
fn shards_merged_equal_a_single_run_byte_for_byte() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(3, 11, 3);
    run(&set, to(&t.path().join("single")), 2);
    let mut dirs = Vec::new();
    for i in [3, 1, 2] {
        let d = t.path().join(format!("s{i}"));
        let r = run(
            &set,
            Call {
                shard: Some(Shard { index: i, count: 3 }),
                ..to(&d)
            },
            2,
        );
        assert!(r.complete && r.stats.len() < 11);
        dirs.push(d);
    }
    let out = t.path().join("merged");
    merge(&dirs, &out, 5, false).unwrap();
    for f in ["candidates.csv", "fields.json", "best.toml"] {
        assert_eq!(
            read(&t.path().join("single"), f),
            read(&out, f),
            "{f} differs"
        );
    }
    // sweep.json: the merged document is the single run's, apart from timing, the shard and
    // the list of merged directories.
    let json =
        |d: &Path| -> serde_json::Value { serde_json::from_slice(&read(d, "sweep.json")).unwrap() };
    let (single, merged) = (json(&t.path().join("single")), json(&out));
    for k in [
        "version",
        "backend",
        "best",
        "top",
        "settings",
        "candidates",
        "episodes",
        "uav_steps",
        "complete",
        "seed",
        "total_candidates",
        "rejected",
        "numeric_faults",
    ] {
        assert_eq!(single[k], merged[k], "sweep.json key {k}");
    }
    assert_eq!(merged["version"], SWEEP_VERSION);
    assert!(single["shard"].is_null() && merged["shard"].is_null());
    assert_eq!(merged["merged_from"].as_array().unwrap().len(), 3);
    assert!(single.get("merged_from").is_none());
    // A missing shard is refused.
    assert!(merge(&dirs[..2], &t.path().join("partial"), 5, false).is_err());
}

#[test]
fn interrupted_then_resumed_equals_uninterrupted() {
    let t = tempfile::tempdir().unwrap();
    let set = SweepSettings::paper(5, 10, 3);
    let whole = t.path().join("whole");
    run(&set, to(&whole), 2);

    let part = t.path().join("part");
    let r = run(
        &set,
        Call {
            max_calls: Some(2),
            chunk: Some(2),
            ..to(&part)
        },
        2,
    );
    assert!(!r.complete);
    assert_eq!(r.stats.len(), 4, "two calls of two candidates");
    assert!(!part.join("best.toml").exists());
    let doc: serde_json::Value = serde_json::from_slice(&read(&part, "sweep.json")).unwrap();
    assert_eq!(doc["complete"], serde_json::Value::Bool(false));
    // A kill in the middle of a write leaves a torn row; resume must drop it.
    let mut csv = read(&part, "candidates.csv");
    csv.extend_from_slice(b"4,1.2345,6.7");
    std::fs::write(part.join("candidates.csv"), csv).unwrap();

    let r = run(
        &set,
        Call {
            resume: true,
            ..to(&part)
        },
        1,
    );
    assert!(r.complete);
    assert_eq!(r.episodes_run, 6 * 3);
    for f in ["candidates.csv", "fields.json", "best.toml"] {
        assert_eq!(read(&whole, f), read(&part, f), "{f} differs");
    }
    // Resuming with other settings is refused.
    let mut ev = CpuEvaluator::new(Some(1)).unwrap();
    let other = SweepSettings { c1: 0.7, ..set };
    let e = Call {
        resume: true,
        ..to(&part)
    }
    .sweep(&Scenario::default_paper(), &other, &mut ev, 5)
    .unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
}

#[test]
fn paper_optimum_beats_the_control_group_and_collisions_give_minus_infinity() {
    let mut set = SweepSettings::paper(1, 64, 8);
    set.sampler.include = vec![
        Weights {
            wp: 2.0,
            wv: 4.0,
            wc: set.sampler.wc,
        },
        Weights::NON_OPTIMAL,
    ];
    let r = run(&set, Call::default(), 2);
    assert_eq!(r.stats.len(), 64);
    let (opt, non) = (&r.stats[0], &r.stats[1]);
    assert_eq!(
        (opt.weights, non.weights),
        (Weights::OPTIMAL, Weights::NON_OPTIMAL)
    );
    assert_eq!(
        rank_cmp(opt, non),
        std::cmp::Ordering::Less,
        "{opt:?}\n{non:?}"
    );
    let collided: Vec<_> = r.stats.iter().filter(|s| s.collided > 0).collect();
    assert!(
        !collided.is_empty(),
        "no candidate collided anywhere; the check below would be empty"
    );
    for s in collided {
        assert_eq!(
            s.mean_reward,
            f64::NEG_INFINITY,
            "candidate {} collided but scored {}",
            s.id,
            s.mean_reward
        );
    }
}
