//! Sizes the tool accepts never abort, hang or take memory out of proportion to the work done:
//! the candidates are drawn on demand, oversized field sets and thread counts are refused with a
//! usage error naming the limit.

use crate::support::Call;
use swarmfield::error::Error;
use swarmfield::scenario::Scenario;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::sweep::{max_fields, Shard, SweepSettings};

#[test]
fn the_largest_accepted_candidate_count_sweeps_without_building_the_list() {
    // u32::MAX candidates x 1 field: the last shard's first candidate is reached by seeking and
    // flown after a single interruption point, with no allocation proportional to the count.
    let total = u32::MAX as u64;
    let set = SweepSettings::paper(7, total, 1);
    let opts = Call {
        shard: Some(Shard {
            index: 1000,
            count: 1000,
        }),
        max_calls: Some(1),
        chunk: Some(1),
        ..Default::default()
    };
    let mut ev = CpuEvaluator::new(Some(1)).unwrap();
    let r = opts
        .sweep(&Scenario::default_paper(), &set, &mut ev, 5)
        .unwrap();
    assert!(!r.complete);
    assert_eq!(r.stats.len(), 1);
    assert_eq!(r.stats[0].id, r.slice.start);
    assert_eq!(r.slice.end, total);
}

#[test]
fn too_many_fields_is_a_usage_error_naming_the_limit() {
    let set = SweepSettings::paper(7, 1, 1_000_000_000);
    let most = max_fields(&set.field_spec);
    assert!(most >= 10_000, "the limit must allow real sweeps: {most}");
    let mut ev = CpuEvaluator::new(Some(1)).unwrap();
    let e = Call::default()
        .sweep(&Scenario::default_paper(), &set, &mut ev, 5)
        .unwrap_err();
    match e {
        Error::Usage(m) => assert!(m.contains(&most.to_string()), "{m}"),
        e => panic!("{e}"),
    }
}

#[test]
fn a_thread_count_beyond_the_cores_is_refused() {
    assert!(matches!(
        CpuEvaluator::new(Some(100_000)),
        Err(Error::Usage(_))
    ));
}

#[test]
fn too_many_random_fields_to_validate_is_a_usage_error_naming_the_limit() {
    use swarmfield::physics::max_validation_fields;
    let most = max_validation_fields(&Scenario::default_paper().field_spec());
    // Enough for any run that ends this year (a field takes about a tenth of a second).
    assert!(most >= 100_000, "{most}");
    let over = (most + 1).to_string();
    let out = crate::support::swarmfield(&["validate", "--random-fields", &over], &[]);
    let err = crate::support::text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("--random-fields") && err.contains(&format!("at most {most}")),
        "{err}"
    );
}

#[test]
fn a_billion_random_fields_stream_rows_and_stop_on_request() {
    // validate --random-fields 1e9: rows arrive as fields finish; the consumer stops the run
    // after the first one, so nothing proportional to the field count is ever allocated.
    use std::sync::atomic::{AtomicBool, Ordering};
    use swarmfield::physics::{validate_fields_each, ValidateOptions};
    use swarmfield::scenario::FieldSpec;
    let sc = Scenario::default_paper();
    let stop = AtomicBool::new(false);
    let mut rows = Vec::new();
    validate_fields_each(
        &sc,
        &FieldSpec::standard(),
        7,
        1_000_000_000,
        &ValidateOptions::default(),
        &|| stop.store(true, Ordering::SeqCst),
        &stop,
        &mut |r| {
            rows.push(r.index);
            Ok(())
        },
    )
    .unwrap();
    assert!(!rows.is_empty() && rows.len() <= 256, "{}", rows.len());
    assert!(rows.windows(2).all(|w| w[0] < w[1]));
}

/// Counts the states it sees and asks to stop from the first poll on.
struct StopAtOnce {
    states: u32,
}

impl swarmfield::sim::Observer<f64> for StopAtOnce {
    fn state(
        &mut self,
        _: u32,
        _: f64,
        _: &[swarmfield::real::V2<f64>],
        _: &[swarmfield::real::V2<f64>],
        _: &[swarmfield::real::V2<f64>],
        _: &[swarmfield::control::law::Memory<f64>],
    ) {
        self.states += 1;
    }
    fn stop_requested(&self) -> bool {
        true
    }
}

#[test]
fn an_episode_ends_at_the_first_stop_poll() {
    use swarmfield::sim::STOP_CHECK_STEPS;
    use swarmfield::study::{fly, fly_summary};
    let sc = Scenario::default_paper();
    let full = fly_summary(&sc).unwrap();
    assert!(full.steps > STOP_CHECK_STEPS, "{}", full.steps);
    let mut obs = StopAtOnce { states: 0 };
    let s = fly::<f64, _>(&sc, &mut obs);
    assert!(s.steps <= STOP_CHECK_STEPS, "{}", s.steps);
    assert_eq!(obs.states, s.steps + 1);
}

#[test]
fn a_run_without_files_keeps_no_trajectory_and_reports_the_same_summary() {
    use swarmfield::study::{fly_summary, fly_traced};
    let sc = Scenario::default_paper();
    let (traced, trace) = fly_traced(&sc).unwrap();
    assert!(trace.steps() > 1);
    assert_eq!(fly_summary(&sc).unwrap(), traced);
}

#[test]
fn a_raised_stop_interrupts_a_validation_episode() {
    use std::sync::atomic::AtomicBool;
    use swarmfield::physics::{validate_episode_until, ValidateOptions};
    let sc = Scenario::default_paper();
    let e = validate_episode_until(
        &sc,
        &sc.obstacles,
        &ValidateOptions::default(),
        &AtomicBool::new(true),
    )
    .unwrap_err();
    assert!(matches!(e, Error::Interrupted(_)), "{e}");
}

#[test]
fn run_out_streams_the_trajectory_with_the_bytes_of_the_recorded_one() {
    // Without --plot the trajectory goes to disk as the episode flies (memory independent of
    // its length); with --plot it is recorded for the figures. Both files must be the same.
    let streamed = tempfile::tempdir().unwrap();
    let recorded = tempfile::tempdir().unwrap();
    for (dir, plot) in [(&streamed, false), (&recorded, true)] {
        let mut cmd = crate::support::bin();
        cmd.args(["run", "--out"]).arg(dir.path());
        if plot {
            cmd.arg("--plot");
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let a = std::fs::read(streamed.path().join("trajectory.csv")).unwrap();
    let b = std::fs::read(recorded.path().join("trajectory.csv")).unwrap();
    assert!(a.len() > 1000);
    assert!(a == b, "streamed and recorded trajectory.csv differ");
    let m1 = std::fs::read(streamed.path().join("metrics.json")).unwrap();
    let m2 = std::fs::read(recorded.path().join("metrics.json")).unwrap();
    assert_eq!(m1, m2);
}
