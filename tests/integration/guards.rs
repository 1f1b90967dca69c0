//! Numeric guards (docs/model.md 3.10): whatever the geometry, no NaN reaches the state.

use swarmfield::control::{control_law, Memory};
use swarmfield::model::{
    ControllerConfig, EscapeGv, Formation, Graph, Obstacle, Params, PhysParams, SimSettings,
};
use swarmfield::sim::{NoObserver, Outcome};
use swarmfield::study::fly;
use swarmfield::{Scenario, V2};

fn law_is_finite<T: swarmfield::Real>(x: [[f64; 2]; 2], ob: [f64; 2], gv: EscapeGv) {
    let ctl = ControllerConfig {
        escape_gv: gv,
        ..ControllerConfig::default()
    };
    let p: Params<T> = Params::new(&SimSettings::default(), &PhysParams::default(), &ctl);
    let g = Graph::family("complete", 2).unwrap();
    let f = Formation::<T>::new(&g, &[[0.0, 0.0], [1.0, 0.0]], &[[10.0, 10.0], [11.0, 10.0]]);
    let obs = [Obstacle::of(ob, 0.5)];
    let xs: Vec<V2<T>> = x.iter().map(|&p| V2::of(p)).collect();
    let vs = vec![V2::of([3.0, -3.0]), V2::of([-3.0, 3.0])];
    let mut mem: Vec<Memory<T>> = xs.iter().map(|&p| Memory::new(p)).collect();
    let mut u = vec![V2::zero(); 2];
    for step in 0..3 {
        let r = control_law(&p, &f, &obs, &xs, &vs, &mut mem, step, &mut u);
        assert!(r.is_ok(), "{r:?}");
        assert!(u.iter().all(|v| v.is_finite()), "{u:?}");
    }
}

#[test]
fn law_is_finite_at_degenerate_geometry() {
    // UAV exactly on an obstacle centre, UAVs on top of each other, just outside the
    // configuration-space radius, both precisions, both g_v variants.
    let cases = [
        ([[5.0, 5.0], [5.0, 5.0]], [5.0, 5.0]),
        ([[5.0, 5.0], [5.0 + 1e-9, 5.0]], [5.0, 5.0 + 0.5500001]),
        ([[5.0, 5.0], [9.0, 9.0]], [5.0, 5.0 + 1e-7]),
        ([[0.0, 0.0], [1e-30, 0.0]], [0.0, 0.56]),
    ];
    for (x, ob) in cases {
        for gv in [EscapeGv::Gradient, EscapeGv::Literal] {
            law_is_finite::<f64>(x, ob, gv);
            law_is_finite::<f32>(x, ob, gv);
        }
    }
}

#[test]
fn extreme_scenario_stays_finite() {
    // Huge gains, a start just outside the contact radius, flying straight at the obstacle.
    let text = r#"
        [params]
        m = 1e12
        k = 1e6
        beta = 80.0
        k_c = 1e9
        [sim]
        t_max = 5.0
        [[uav]]
        start = [0.0, 0.0]
        velocity = [3.0, 0.0]
        target = [10.0, 0.0]
        [[uav]]
        start = [0.0, 0.11]
        velocity = [3.0, 0.0]
        target = [10.0, 0.11]
        [[obstacle]]
        center = [0.5501, 0.0]
        radius = 0.5
    "#;
    let sc = Scenario::from_toml(text, "extreme").unwrap();
    for p in swarmfield::Preset::ALL {
        let s = fly::<f32, _>(&sc.clone().with_preset(p), &mut NoObserver);
        assert_ne!(
            s.outcome,
            Outcome::NumericFault,
            "{p}: {:?}",
            s.numeric_fault
        );
        assert!(s.formation_error_integral.is_finite());
        let s = fly::<f64, _>(&sc.clone().with_preset(p), &mut NoObserver);
        assert_ne!(
            s.outcome,
            Outcome::NumericFault,
            "{p}: {:?}",
            s.numeric_fault
        );
    }
}
