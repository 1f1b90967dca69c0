//! Prints the exact result of many episodes, to check that a change to the control law or the
//! episode runner leaves every number bit for bit as it was: f32 `EpisodeResult` records (raw
//! bits) on 40 default and 40 dense fields for six weight sets, full f64 summaries on 24 fields,
//! and the five presets on the paper scenario. Build it on both versions and `diff` the outputs.
//!
//! cargo run --release --example episode_fingerprint > after.txt

use swarmfield::model::Weights;
use swarmfield::scenario::fields::generate;
use swarmfield::scenario::{FieldSpec, Scenario};
use swarmfield::sim::{NoObserver, Scratch};
use swarmfield::study::fly;
use swarmfield::tune::evaluate::{episode_f32, Candidate};
use swarmfield::Preset;

fn main() {
    let sc = Scenario::default_paper();
    let mut s = Scratch::default();
    let ws = [
        (2.0, 4.0, 0.5),
        (1.0, 1.0, 1.0),
        (0.7, 3.0, 0.5),
        (4.5, 1.0, 0.5),
        (3.0, 9.0, 0.5),
        (0.5, 0.5, 0.5),
    ];
    for spec in [FieldSpec::standard(), FieldSpec::dense()] {
        for k in 0..40 {
            let f = generate(&spec, 3, k, &sc.starts(), &sc.targets()).expect("field");
            for (c, &(wp, wv, wc)) in ws.iter().enumerate() {
                let cand = Candidate::new(c as u64, Weights { wp, wv, wc });
                let r = episode_f32(&sc, &cand, &f, &mut s);
                let bits: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&r));
                println!("{k} {c} {bits:?}");
            }
        }
    }
    for k in 0..24 {
        let f =
            generate(&FieldSpec::standard(), 11, k, &sc.starts(), &sc.targets()).expect("field");
        for &(wp, wv, wc) in &ws {
            let mut s2 = sc.clone().with_weights(Weights { wp, wv, wc });
            s2.obstacles = f.obstacle_specs();
            println!("{:?}", fly::<f64, _>(&s2, &mut NoObserver));
        }
    }
    for p in Preset::ALL {
        println!(
            "{:?}",
            fly::<f64, _>(&sc.clone().with_preset(p), &mut NoObserver)
        );
    }
}
