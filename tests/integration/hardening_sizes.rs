//! Sizes the tool accepts never abort, hang or take memory out of proportion to the work done:
//! the candidates are drawn on demand, oversized field sets and thread counts are refused with a
//! usage error naming the limit.

use swarmfield::error::Error;
use swarmfield::scenario::Scenario;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::sweep::{max_fields, sweep, Shard, SweepOptions, SweepSettings};

#[test]
fn the_largest_accepted_candidate_count_sweeps_without_building_the_list() {
    // u32::MAX candidates x 1 field: the last shard's first candidate is reached by seeking and
    // flown after a single interruption point, with no allocation proportional to the count.
    let total = u32::MAX as u64;
    let set = SweepSettings::paper(7, total, 1);
    let opts = SweepOptions {
        shard: Some(Shard {
            index: 1000,
            count: 1000,
        }),
        max_candidates: Some(1),
        chunk_candidates: Some(1),
        ..Default::default()
    };
    let mut ev = CpuEvaluator::new(Some(1)).unwrap();
    let r = sweep(&Scenario::default_paper(), &set, &opts, &mut ev, 5).unwrap();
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
    let e = sweep(
        &Scenario::default_paper(),
        &set,
        &SweepOptions::default(),
        &mut ev,
        5,
    )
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
