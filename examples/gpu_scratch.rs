use swarmfield::scenario::Scenario;
use swarmfield::tune::evaluate::{Candidate, Evaluator, Job};
use swarmfield::tune::gpu::consistency::random_fields;
use swarmfield::tune::gpu::*;
fn main() {
    let sc = Scenario::default_paper();
    let cands = [Candidate { id: 0, weights: swarmfield::model::Weights::OPTIMAL }];
    let fields = random_fields(&sc, 1, 1).unwrap();
    let job = Job { scenario: &sc, candidates: &cands, fields: &fields };
    let cpu = ReferenceCpuEvaluator.evaluate(&job, &|_| {}).unwrap();
    for chunk in [10u32, 480, 490, 1000, 3000] {
        let mut g = GpuEvaluator::new(GpuOptions { steps_per_chunk: chunk, ..Default::default() }).unwrap();
        let (fr, r) = g.trace(&job).unwrap();
        for (a, b) in cpu.iter().zip(&r) { println!("chunk {chunk}: cpu {:?} {} gpu {:?} {}", a.outcome(), a.steps, b.outcome(), b.steps); }
        for f in fr.iter().take(2) { println!("   k {} x {:?}", f.k[0], &f.x[..]); }
    }
}
