//! One full paper-scenario episode (optimal IAPF, 23 s of flight, 2303 steps x 4 UAVs) at f64
//! with and without a trace, and at f32.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use swarmfield::output::trace::Trace;
use swarmfield::sim::NoObserver;
use swarmfield::study::fly;
use swarmfield::Scenario;

fn paper_episode(c: &mut Criterion) {
    let sc = Scenario::default_paper();
    c.bench_function("paper_episode_f64", |b| {
        b.iter(|| black_box(fly::<f64, _>(&sc, &mut NoObserver)))
    });
    c.bench_function("paper_episode_f64_traced", |b| {
        b.iter(|| {
            let mut t = Trace::new(4);
            black_box(fly::<f64, _>(&sc, &mut t))
        })
    });
    c.bench_function("paper_episode_f32", |b| {
        b.iter(|| black_box(fly::<f32, _>(&sc, &mut NoObserver)))
    });
}

criterion_group!(benches, paper_episode);
criterion_main!(benches);
