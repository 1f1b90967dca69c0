//! A fixed f32 sweep workload for profiling the episode kernel: 4 weight sets x 32 default fields
//! x 2 passes = 256 episodes through `episode_f32`, one thread. Prints the UAV-steps flown.
//! `NOBS=n` changes the obstacles per field (default 5).
//!
//! cargo build --release --example sweep_workload
//! valgrind --tool=cachegrind --cache-sim=no target/release/examples/sweep_workload   # instructions
//! perf stat -e task-clock target/release/examples/sweep_workload                     # CPU time

use swarmfield::model::Weights;
use swarmfield::scenario::fields::generate;
use swarmfield::scenario::{FieldSpec, Scenario};
use swarmfield::sim::Scratch;
use swarmfield::tune::evaluate::{episode_f32, Candidate};

fn main() {
    let sc = Scenario::default_paper();
    let count: u32 = std::env::var("NOBS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let spec = FieldSpec {
        count,
        ..FieldSpec::standard()
    };
    let fields: Vec<_> = (0..32)
        .map(|k| generate(&spec, 7, k, &sc.starts(), &sc.targets()).expect("field"))
        .collect();
    let weights = [
        (2.0, 4.0, 0.5),
        (1.0, 1.0, 1.0),
        (0.7, 3.0, 0.5),
        (3.0, 9.0, 0.5),
    ];
    let mut s = Scratch::default();
    let mut uav_steps = 0u64;
    let t = std::time::Instant::now();
    for _ in 0..2 {
        for f in &fields {
            for (c, &(wp, wv, wc)) in weights.iter().enumerate() {
                let cand = Candidate::new(c as u64, Weights { wp, wv, wc });
                uav_steps += episode_f32(&sc, &cand, f, &mut s).steps as u64 * sc.n() as u64;
            }
        }
    }
    let el = t.elapsed().as_secs_f64();
    println!(
        "{uav_steps} UAV-steps in {el:.3} s: {:.3e} UAV-steps/s",
        uav_steps as f64 / el
    );
}
