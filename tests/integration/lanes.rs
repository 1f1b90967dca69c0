//! The CPU evaluator in SIMD lanes gives the scalar evaluator's `candidates.csv` byte for byte,
//! for every instruction set this machine runs (forced with `SWARMFIELD_CPU_ISA`), with 1 and 2
//! threads, on the standard fields, the dense fields, and a sweep where many episodes collide
//! or get trapped early (so lanes are refilled all the time).

use crate::support::{read_text, swarmfield, text};
use swarmfield::sim::lanes::LaneIsa;
use swarmfield::tune::cpu::ISA_ENV;

/// `candidates.csv` of a CPU sweep with `args`, `threads` workers and `isa` (`scalar` or a
/// [`LaneIsa`] name).
fn candidates(args: &[&str], threads: &str, isa: &str) -> String {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("s");
    let out_s = out.to_str().expect("utf-8 path");
    let mut all = vec![
        "sweep",
        "--backend",
        "cpu",
        "-q",
        "--threads",
        threads,
        "--out",
        out_s,
    ];
    all.extend_from_slice(args);
    let o = swarmfield(&all, &[(ISA_ENV, isa)]);
    assert!(
        o.status.success(),
        "{all:?} with {isa}: {}",
        text(&o.stderr)
    );
    let json = read_text(&out.join("sweep.json"));
    let want = if isa == "scalar" {
        "cpu-scalar".to_string()
    } else {
        format!("{isa} x")
    };
    assert!(json.contains(&want), "sweep.json names {want}: {json}");
    read_text(&out.join("candidates.csv"))
}

/// Lanes of every supported set, 1 and 2 threads, against scalar on one thread.
fn lanes_equal_scalar(args: &[&str]) -> String {
    let scalar = candidates(args, "1", "scalar");
    for isa in LaneIsa::supported() {
        for threads in ["1", "2"] {
            let got = candidates(args, threads, isa.name());
            assert!(
                got == scalar,
                "{} with {threads} thread(s) differs from scalar on {args:?}",
                isa.name()
            );
        }
    }
    scalar
}

#[test]
fn lanes_equal_scalar_on_the_standard_fields() {
    lanes_equal_scalar(&["--candidates", "40", "--fields", "6", "--seed", "5"]);
}

#[test]
fn lanes_equal_scalar_on_the_dense_fields() {
    lanes_equal_scalar(&[
        "--candidates",
        "24",
        "--fields",
        "6",
        "--seed",
        "11",
        "--field-variant",
        "dense",
        "--obstacles",
        "12",
    ]);
}

#[test]
fn lanes_equal_scalar_when_candidates_vary_the_repulsive_field() {
    // Lanes then hold different field parameters, so the packed repulsions move each lane's
    // own parameters along (on a weight-only sweep they are the same in every lane).
    let args = "--candidates 24 --fields 6 --seed 7 --param params.d0=3..7 \
                --param params.beta=0.5..3 --param params.m=1..50,log";
    lanes_equal_scalar(&args.split_whitespace().collect::<Vec<_>>());
}

#[test]
fn lanes_equal_scalar_when_candidates_vary_the_stall_window() {
    // Each lane then keeps its own stall period (an integer count, not a switch the lanes
    // share); a dense field makes UAVs stall, so the checkpoints matter.
    let args = "--candidates 20 --fields 4 --seed 3 --param controller.stall_window=0.2..3 \
                --param controller.stall_distance=0.05..0.5 --field-variant dense --obstacles 12";
    lanes_equal_scalar(&args.split_whitespace().collect::<Vec<_>>());
}

#[test]
fn lanes_equal_scalar_when_most_episodes_end_early() {
    // Weak damping and wide gains in crowded fields: collisions and traps at every length, so
    // lanes are refilled at different steps throughout.
    let csv = lanes_equal_scalar(&[
        "--candidates",
        "32",
        "--fields",
        "8",
        "--seed",
        "3",
        "--field-variant",
        "dense",
        "--obstacles",
        "16",
        "--wp-range",
        "0.5,40",
        "--wv-range",
        "0.05,0.5",
    ]);
    // The claim needs failures: check the sweep really has them.
    let failed: u64 = csv
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            f[6].parse::<u64>().unwrap()
                + f[7].parse::<u64>().unwrap()
                + f[8].parse::<u64>().unwrap()
        })
        .sum();
    assert!(failed > 32, "only {failed} failed episodes of 256");
}

#[test]
fn a_bad_isa_name_is_a_usage_error() {
    let o = swarmfield(
        &[
            "sweep",
            "--backend",
            "cpu",
            "-q",
            "--candidates",
            "2",
            "--fields",
            "1",
        ],
        &[(ISA_ENV, "avx9000")],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let e = text(&o.stderr);
    assert!(e.contains(ISA_ENV) && e.contains("scalar"), "{e}");
}
