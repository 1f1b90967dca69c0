//! The rapier2d co-simulation of the paper scenario (iapf-optimal, ~2300 steps, 4 UAVs,
//! 2 obstacles), next to the fast simulator on the same episode.
//!
//! `cargo bench --bench cosim -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use swarmfield::physics::{
    cosimulate, fly_fast, validate_episode, PhysicsSettings, ValidateOptions,
};
use swarmfield::scenario::{Preset, Scenario};
use swarmfield::sim::NoObserver;

fn bench(c: &mut Criterion) {
    let sc = Scenario::default_paper().with_preset(Preset::IapfOptimal);
    let set = PhysicsSettings::default();
    let mut g = c.benchmark_group("paper_iapf_optimal");
    g.sample_size(20);
    g.bench_function("cosim_rapier", |b| {
        b.iter(|| {
            black_box(
                cosimulate(&sc, &sc.obstacles, &set, &mut NoObserver)
                    .unwrap()
                    .summary
                    .steps,
            )
        })
    });
    g.bench_function("fast_f64", |b| {
        b.iter(|| black_box(fly_fast(&sc, &sc.obstacles, &mut NoObserver).unwrap().steps))
    });
    g.bench_function("validate_episode", |b| {
        b.iter(|| {
            black_box(
                validate_episode(&sc, &sc.obstacles, &ValidateOptions::default())
                    .unwrap()
                    .compared_steps,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
