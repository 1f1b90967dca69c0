//! CPU (f32 reference) vs GPU backend on the same sweep; throughput in UAV-steps/s
//! ("elements" in criterion's report). The GPU half is skipped without an adapter.
//!
//! cargo bench --bench gpu -- --warm-up-time 1 --measurement-time 3

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use swarmfield::scenario::Scenario;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::{Evaluator, Job};
use swarmfield::tune::gpu::consistency::{random_candidates, random_fields};
use swarmfield::tune::gpu::{uav_steps, GpuEvaluator, GpuOptions};

fn sweep(c: &mut Criterion) {
    let sc = Scenario::default_paper();
    let (nc, nf) = (64, 8);
    let cands = random_candidates(1, nc);
    let fields = random_fields(&sc, 1, nf).expect("fields");
    let job = Job {
        scenario: &sc,
        candidates: &cands,
        fields: &fields,
    };
    let mut cpu = CpuEvaluator::new(None).unwrap();
    let steps = uav_steps(&cpu.evaluate(&job, &|_| {}).expect("cpu"), sc.n());
    let mut g = c.benchmark_group(format!("sweep_{nc}x{nf}"));
    g.throughput(Throughput::Elements(steps));
    g.sample_size(10);
    eprintln!(
        "sweep {nc} x {nf}: {steps} UAV-steps per run; cpu = {}",
        cpu.name()
    );
    g.bench_function("cpu", |b| {
        b.iter(|| cpu.evaluate(&job, &|_| {}).expect("cpu"))
    });
    match GpuEvaluator::new(GpuOptions::default()) {
        Ok(mut gpu) => {
            eprintln!("gpu = {}", gpu.name());
            g.bench_function("gpu", |b| {
                b.iter(|| gpu.evaluate(&job, &|_| {}).expect("gpu"))
            });
        }
        Err(e) => eprintln!("skipping the GPU benchmark: {e}"),
    }
    g.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
