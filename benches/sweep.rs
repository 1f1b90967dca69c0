//! Throughput of the sweep's f32 path: one episode kernel and the whole CPU evaluator (scalar
//! and in SIMD lanes, 1 thread and all threads), on the default paper set-up (4 UAVs, 5-obstacle standard fields). Criterion's "thrpt" line is
//! in UAV-steps per second.
//!
//! cargo bench --bench sweep -- --warm-up-time 1 --measurement-time 3

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use swarmfield::model::Weights;
use swarmfield::scenario::Scenario;
use swarmfield::sim::lanes::LaneIsa;
use swarmfield::sim::Scratch;
use swarmfield::tune::cpu::{CpuEvaluator, PreparedJob};
use swarmfield::tune::evaluate::{Candidate, Evaluator, Job};
use swarmfield::tune::sampler::SamplerSpec;
use swarmfield::tune::sweep::{sweep_fields, SweepSettings};

fn uav_steps(sc: &Scenario, job: &Job<'_>) -> u64 {
    let mut ev = CpuEvaluator::scalar(Some(1)).unwrap();
    ev.evaluate(job, &|_| {})
        .unwrap()
        .iter()
        .map(|r| r.steps as u64 * sc.n() as u64)
        .sum()
}

fn benches(c: &mut Criterion) {
    let sc = Scenario::default_paper();
    let fields = sweep_fields(&sc, &SweepSettings::paper(7, 1, 16)).unwrap();

    // One candidate, the paper optimum, on 16 fields, one after the other on one core.
    let opt = [Candidate::new(0, Weights::OPTIMAL)];
    let job = Job {
        scenario: &sc,
        candidates: &opt,
        fields: &fields,
    };
    let prep = PreparedJob::new(&job);
    let mut g = c.benchmark_group("episode_kernel_f32");
    g.throughput(Throughput::Elements(uav_steps(&sc, &job)));
    g.bench_function("optimal weights x 16 fields, 1 thread", |b| {
        let mut s = Scratch::default();
        b.iter(|| {
            for f in 0..fields.len() {
                std::hint::black_box(prep.episode(0, f, &mut s));
            }
        })
    });
    g.finish();

    // The evaluator on a sweep-like job: 16 drawn candidates x 16 fields.
    let cands = SamplerSpec::default()
        .candidates(7, 16)
        .unwrap()
        .take(16)
        .unwrap();
    let job = Job {
        scenario: &sc,
        candidates: &cands,
        fields: &fields,
    };
    let mut g = c.benchmark_group("cpu_evaluator");
    g.throughput(Throughput::Elements(uav_steps(&sc, &job)));
    g.sample_size(10);
    // Scalar and lanes side by side on the same job, one thread and all threads.
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, all] {
        let isa = LaneIsa::detect();
        let lanes = format!("{} x{}", isa.name(), isa.lanes());
        for (name, mut ev) in [
            (
                "scalar".to_string(),
                CpuEvaluator::scalar(Some(threads)).unwrap(),
            ),
            (
                lanes,
                CpuEvaluator::with_isa(Some(threads), Some(isa)).unwrap(),
            ),
        ] {
            g.bench_function(
                format!("16 candidates x 16 fields, {name}, {threads} threads"),
                |b| b.iter(|| std::hint::black_box(ev.evaluate(&job, &|_| {}).unwrap())),
            );
        }
    }
    g.finish();
}

criterion_group!(sweep_benches, benches);
criterion_main!(sweep_benches);
