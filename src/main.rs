use swarmfield::sim::NoObserver;
fn main() {
    let sc = swarmfield::Scenario::default_paper();
    for p in swarmfield::Preset::ALL {
        let s = sc.clone().with_preset(p).fly::<f64, _>(&mut NoObserver);
        println!("{p}: {:?} t={:.2} maxd={:.2} mind={:.2} chg={:.2} clr={:.2} R={:.3} esc={:?} coll={:?}", s.outcome, s.t_end, s.max_spacing, s.min_spacing, s.max_spacing_change, s.min_obstacle_distance, s.reward(0.5,0.1), s.escape_uavs(), s.collision);
    }
}
