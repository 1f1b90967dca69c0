//! Obstacle-free flight from random starts: the formation converges to the targets with the
//! desired spacing, and no velocity component ever exceeds vmax (per-axis clamp).

use proptest::prelude::*;
use swarmfield::output::trace::Trace;
use swarmfield::sim::Outcome;
use swarmfield::study::fly;
use swarmfield::Scenario;

fn scenario(jitter: &[(f64, f64)], v0: &[(f64, f64)]) -> Scenario {
    // Formation offsets stay the nominal 1 m square; starts are perturbed around it.
    let base = [(0.0, 0.0), (-1.0, 0.0), (0.0, -1.0), (-1.0, -1.0)];
    let mut s = String::from("[sim]\nt_max = 60.0\n");
    for i in 0..4 {
        let (bx, by) = base[i];
        s += &format!(
            "[[uav]]\nstart = [{}, {}]\nvelocity = [{}, {}]\ntarget = [{}, {}]\noffset = [{bx}, {by}]\n",
            bx + jitter[i].0,
            by + jitter[i].1,
            v0[i].0,
            v0[i].1,
            bx + 20.0,
            by + 20.0
        );
    }
    Scenario::from_toml(&s, "obstacle-free").unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn converges_with_spacing_and_respects_vmax(
        jitter in prop::collection::vec((-0.3f64..0.3, -0.3f64..0.3), 4),
        v0 in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 4),
    ) {
        let sc = scenario(&jitter, &v0);
        let mut trace = Trace::new(4);
        let s = fly::<f64, _>(&sc, &mut trace);
        prop_assert_eq!(s.outcome, Outcome::Arrived);
        let vmax = sc.phys.vmax;
        for smp in &trace.samples {
            prop_assert!(smp.v[0].abs() <= vmax + 1e-12 && smp.v[1].abs() <= vmax + 1e-12, "{:?}", smp);
        }
        // At arrival every pair is within 5 cm of its desired distance.
        let k = trace.steps() - 1;
        let f = sc.formation::<f64>();
        let mut q = 0;
        for i in 0..4 {
            for j in (i + 1)..4 {
                let a = trace.at(k, i).x;
                let b = trace.at(k, j).x;
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
                prop_assert!((d - f.desired[q]).abs() < 0.05, "pair {}-{}: {} vs {}", i + 1, j + 1, d, f.desired[q]);
                q += 1;
            }
        }
    }
}

#[test]
fn norm_clamp_bounds_the_speed() {
    let mut sc = scenario(&[(0.0, 0.0); 4], &[(3.0, 3.0); 4]);
    sc.sim.velocity_clamp = swarmfield::model::VelocityClamp::Norm;
    let mut trace = Trace::new(4);
    let s = fly::<f64, _>(&sc, &mut trace);
    assert_eq!(s.outcome, Outcome::Arrived);
    // The initial state is given; every integrated state obeys ||v|| <= vmax.
    for smp in &trace.samples[4..] {
        assert!((smp.v[0].powi(2) + smp.v[1].powi(2)).sqrt() <= sc.phys.vmax + 1e-12);
    }
}
