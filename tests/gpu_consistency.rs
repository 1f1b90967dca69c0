//! GPU vs CPU on a real adapter (lavapipe in CI). Without an adapter every test prints why it
//! skips and passes, unless SWARMFIELD_REQUIRE_GPU=1 (CI), which makes that a failure.

use swarmfield::control::Memory;
use swarmfield::model::{Obstacle, Weights};
use swarmfield::real::V2;
use swarmfield::scenario::Scenario;
use swarmfield::sim::{run_episode, Episode, Observer, Scratch};
use swarmfield::tune::evaluate::{Candidate, Evaluator, Job};
use swarmfield::tune::fields::Field;
use swarmfield::tune::gpu::{GpuEvaluator, GpuOptions};

fn gpu(opts: GpuOptions) -> Option<GpuEvaluator> {
    match GpuEvaluator::new(opts) {
        Ok(g) => Some(g),
        Err(e) => {
            if std::env::var("SWARMFIELD_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("SWARMFIELD_REQUIRE_GPU=1 but no GPU adapter: {e}");
            }
            eprintln!("skipping GPU test: {e}");
            None
        }
    }
}

/// Every CPU state of one f32 episode (positions and modes per step).
struct Rec {
    x: Vec<Vec<V2<f32>>>,
    modes: Vec<Vec<u8>>,
}
impl Observer<f32> for Rec {
    fn state(&mut self, _k: u32, _t: f64, x: &[V2<f32>], _v: &[V2<f32>], _u: &[V2<f32>], mem: &[Memory<f32>]) {
        self.x.push(x.to_vec());
        self.modes.push(mem.iter().map(|m| m.mode as u8).collect());
    }
}

fn paper_field(sc: &Scenario) -> Field {
    Field { index: 0, centers: sc.obstacles.iter().map(|o| o.center).collect(), radius: sc.obstacles[0].radius }
}

/// The CPU f32 trajectory exactly as `episode_f32` flies it.
fn cpu_trace(sc: &Scenario, c: &Candidate, field: &Field) -> Rec {
    let sw = sc.clone().with_weights(c.weights);
    let params = sw.params::<f32>();
    let formation = sc.formation::<f32>();
    let obstacles: Vec<Obstacle<f32>> = field.centers.iter().map(|&p| Obstacle::of(p, field.radius)).collect();
    let (x0, v0) = (sc.x0::<f32>(), sc.v0::<f32>());
    let ep = Episode {
        params: &params,
        formation: &formation,
        obstacles: &obstacles,
        x0: &x0,
        v0: &v0,
        max_steps: sc.max_steps(),
        trap_steps: sc.trap_steps(),
    };
    let mut rec = Rec { x: Vec::new(), modes: Vec::new() };
    run_episode(&ep, &mut Scratch::default(), &mut rec);
    rec
}

#[test]
fn paper_trajectory_matches_cpu_before_first_mode_switch() {
    let every = 10;
    let Some(mut g) = gpu(GpuOptions { steps_per_chunk: every, ..Default::default() }) else { return };
    let sc = Scenario::default_paper();
    let c = Candidate { id: 0, weights: Weights::OPTIMAL };
    let field = paper_field(&sc);
    let cpu = cpu_trace(&sc, &c, &field);
    let job = Job { scenario: &sc, candidates: std::slice::from_ref(&c), fields: std::slice::from_ref(&field) };
    let (frames, res) = g.trace(&job).expect("gpu trace");
    let switch = cpu.modes.iter().position(|m| m.iter().any(|&x| x != 0)).expect("the paper flight switches modes");
    let mut worst = 0f32;
    for f in &frames {
        let k = f.k[0] as usize;
        for (i, p) in f.x.iter().enumerate() {
            let q = cpu.x[k.min(cpu.x.len() - 1)][i];
            let d = ((p[0] - q.x).powi(2) + (p[1] - q.y).powi(2)).sqrt();
            if k < switch {
                worst = worst.max(d);
            }
        }
    }
    eprintln!("first mode switch at step {switch}; max |x_gpu - x_cpu| before it: {worst:e} m; gpu {:?} cpu steps {}", res[0].outcome(), cpu.x.len() - 1);
    for f in frames.iter().take(40) {
        let k = f.k[0] as usize;
        eprintln!("k {k}: gpu {:?} cpu {:?} mode {:?}", f.x[0], cpu.x[k.min(cpu.x.len()-1)][0], f.mode);
    }
    assert!(worst < 1e-4, "trajectories differ by {worst} m before the first mode switch");
}
