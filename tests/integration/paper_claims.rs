//! The paper's qualitative claims under docs/model.md (section 7 acceptance) and the behaviour of the
//! shipped scenarios. These assert what a control engineer would check, not numbers copied from
//! a run.

use crate::support::{load_scenario, read_text, scenario_path};
use swarmfield::control::Mode;
use swarmfield::model::Graph;
use swarmfield::output::trace::Trace;
use swarmfield::sim::{CollisionKind, EpisodeSummary, NoObserver, Outcome};
use swarmfield::study;
use swarmfield::{Preset, Scenario};

fn fly(sc: &Scenario, p: Preset) -> EpisodeSummary {
    study::fly::<f64, _>(&sc.clone().with_preset(p), &mut NoObserver)
}

fn arrived_clean(s: &EpisodeSummary) -> bool {
    s.outcome == Outcome::Arrived && s.collision.is_none()
}

#[test]
fn paper_graph_and_offsets() {
    let sc = Scenario::default_paper();
    assert_eq!(sc.graph, Graph::paper());
    let offsets: Vec<[f64; 2]> = sc.uavs.iter().map(|u| u.offset).collect();
    assert_eq!(
        offsets,
        vec![[0.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [-1.0, -1.0]]
    );
    let f = sc.formation::<f64>();
    // Pairs in row order: 1-2, 1-3, 1-4, 2-3, 2-4, 3-4.
    let want = [1.0, 1.0, 2f64.sqrt(), 2f64.sqrt(), 1.0, 1.0];
    for (got, want) in f.desired.iter().zip(want) {
        assert!((got - want).abs() < 1e-12);
    }
    // Targets are x_g,1 + delta_i.
    for u in &sc.uavs {
        assert_eq!([u.target[0] - 20.0, u.target[1] - 20.0], u.offset);
    }
}

#[test]
fn paper_known_environment_claims() {
    let sc = Scenario::default_paper();
    let opt = fly(&sc, Preset::IapfOptimal);
    let non = fly(&sc, Preset::IapfNonoptimal);
    assert!(arrived_clean(&opt), "{opt:?}");
    assert!(arrived_clean(&non), "{non:?}");
    assert!(opt.max_spacing_change < non.max_spacing_change);
    assert!(opt.reward(0.5, 0.1) > non.reward(0.5, 0.1));
    assert!(opt.mission_time.unwrap() < non.mission_time.unwrap());
    for p in [Preset::Apf, Preset::ApfOptimal] {
        let s = fly(&sc, p);
        assert_ne!(
            s.outcome,
            Outcome::Arrived,
            "{p} should fail on the paper scenario"
        );
    }
    // Conventional APF without escape gets no help at obstacle 1.
    let apf = fly(&sc, Preset::Apf);
    assert!(apf.escape_uavs().is_empty());
    assert!(
        apf.min_obstacle_distance < 1.0,
        "conventional APF lets UAVs reach obstacle 1"
    );
}

#[test]
fn uav1_and_uav4_enter_escape_at_obstacle_1() {
    let sc = Scenario::default_paper();
    let mut trace = Trace::new(4);
    let s = study::fly::<f64, _>(&sc, &mut trace);
    let ob1 = sc.obstacles[0].center;
    for uav in [0usize, 3] {
        let t =
            s.escape_entry[uav].unwrap_or_else(|| panic!("UAV{} never entered ESCAPE", uav + 1));
        let k = (t / sc.sim.dt).round() as usize;
        let smp = trace.at(k, uav);
        assert_eq!(smp.mode, Mode::Escape);
        let d = ((smp.x[0] - ob1[0]).powi(2) + (smp.x[1] - ob1[1]).powi(2)).sqrt();
        assert!(
            d < sc.phys.d0,
            "UAV{} entered ESCAPE {d} m from obstacle 1",
            uav + 1
        );
    }
}

#[test]
fn fig3_obstacle_ahead_traps_apf_but_not_iapf() {
    let sc = load_scenario("fig3_ahead.toml");
    let apf = fly(&sc, Preset::Apf);
    assert!(
        matches!(apf.outcome, Outcome::Trapped | Outcome::Collided),
        "{:?}",
        apf.outcome
    );
    let iapf = fly(&sc, Preset::IapfOptimal);
    assert!(arrived_clean(&iapf), "{iapf:?}");
}

#[test]
fn fig3_obstacle_behind_is_not_a_trap() {
    let sc = load_scenario("fig3_behind.toml");
    for p in Preset::ALL {
        let s = fly(&sc, p);
        assert!(arrived_clean(&s), "{p}: {s:?}");
        // Repulsion and attraction are parallel: the anti-parallel test must not fire.
        assert!(
            s.escape_uavs().is_empty(),
            "{p}: escape fired for {:?}",
            s.escape_uavs()
        );
    }
}

#[test]
fn fig3_cancelling_pair_is_escaped_by_iapf() {
    let sc = load_scenario("fig3_pair.toml");
    let s = fly(&sc, Preset::IapfOptimal);
    assert!(arrived_clean(&s), "{s:?}");
    // The net repulsion of two obstacles triggers the detector for the UAVs on the diagonal.
    let esc = s.escape_uavs();
    assert!(esc.contains(&0) && esc.contains(&3), "{esc:?}");
}

fn goal_near(d: f64, beyond: bool) -> Scenario {
    let sc = load_scenario("goal_near_obstacle.toml");
    let mut sc = sc;
    let s = if beyond { 1.0 } else { -1.0 };
    let c = 20.0 + s * d / 2f64.sqrt();
    sc.obstacles[0].center = [c, c];
    sc
}

#[test]
fn goal_near_obstacle_limits() {
    // The shipped file is the documented limit D = 5.4 m.
    let shipped = load_scenario("goal_near_obstacle.toml");
    let c = shipped.obstacles[0].center;
    let d = ((20.0 - c[0]).powi(2) + (20.0 - c[1]).powi(2)).sqrt();
    assert!(
        (d - 5.4).abs() < 1e-3,
        "goal_near_obstacle.toml should place the obstacle 5.4 m from (20, 20), not {d}"
    );
    assert_ne!(fly(&shipped, Preset::Apf).outcome, Outcome::Arrived);
    assert!(arrived_clean(&fly(&shipped, Preset::IapfOptimal)));
    // Documented limit (README, scenario file): closer than the field radius it fails. If this
    // starts to pass, the controller improved: update the documented distance.
    let closer = goal_near(5.0, false);
    assert_ne!(
        fly(&closer, Preset::IapfOptimal).outcome,
        Outcome::Arrived,
        "update the documented D_min"
    );
    // Obstacle beyond the target: IAPF needs 4.2 m.
    assert!(arrived_clean(&fly(
        &goal_near(4.2, true),
        Preset::IapfOptimal
    )));
    assert_ne!(
        fly(&goal_near(4.0, true), Preset::IapfOptimal).outcome,
        Outcome::Arrived,
        "update the documented D_min"
    );
}

#[test]
fn eight_uav_ring_arrives() {
    let sc = load_scenario("octet_ring.toml");
    assert_eq!(sc.n(), 8);
    let s = fly(&sc, Preset::IapfOptimal);
    assert!(arrived_clean(&s), "{s:?}");
    let apf = fly(&sc, Preset::Apf);
    assert_ne!(apf.outcome, Outcome::Arrived);
}

#[test]
fn no_interuav_field_lets_uavs_closer() {
    let sc = Scenario::default_paper();
    let with = fly(&sc, Preset::IapfOptimal);
    let without = fly(&sc, Preset::IapfOptimalNoInteruav);
    assert!(without.min_spacing < with.min_spacing);
    if let Some(c) = without.collision {
        assert_eq!(c.kind, CollisionKind::UavUav);
    }
}

#[test]
fn literal_table4_warns_or_keeps_duplicates() {
    let lit = load_scenario("paper_known_literal.toml");
    assert_eq!(lit.obstacles.len(), 5);
    assert!(lit.warnings.iter().any(|w| w.contains("duplicates")));
    // Without allow_duplicates the loader drops the copies and gives the paper scenario.
    let text = read_text(&scenario_path("paper_known_literal.toml"))
        .replace("allow_duplicates = true", "");
    let dedup = Scenario::from_toml(&text, "literal-dedup").unwrap();
    assert_eq!(dedup.obstacles.len(), 2);
    // Three copies dropped (the file also leaves the velocities to their default, a fourth
    // warning).
    assert_eq!(
        dedup
            .warnings
            .iter()
            .filter(|w| w.contains("duplicate"))
            .count(),
        3,
        "{:?}",
        dedup.warnings
    );
    let a = fly(&dedup, Preset::IapfOptimal);
    let b = fly(&Scenario::default_paper(), Preset::IapfOptimal);
    assert_eq!(a, b);
}

#[test]
fn runs_are_bit_identical() {
    let sc = Scenario::default_paper();
    let mut t1 = Trace::new(4);
    let mut t2 = Trace::new(4);
    let s1 = study::fly::<f64, _>(&sc, &mut t1);
    let s2 = study::fly::<f64, _>(&sc, &mut t2);
    assert_eq!(s1, s2);
    assert_eq!(t1.samples.len(), t2.samples.len());
    for (a, b) in t1.samples.iter().zip(&t2.samples) {
        assert_eq!(a.x[0].to_bits(), b.x[0].to_bits());
        assert_eq!(a.x[1].to_bits(), b.x[1].to_bits());
        assert_eq!(a.v[0].to_bits(), b.v[0].to_bits());
        assert_eq!(a.u[1].to_bits(), b.u[1].to_bits());
    }
}

#[test]
fn the_summary_counts_every_escape_entry_the_trace_shows() {
    let sc = load_scenario("paper_known.toml");
    let (s, trace) = swarmfield::study::fly_traced(&sc).unwrap();
    let mut several = false;
    for i in 0..sc.n() {
        // An entry is a state whose law left the UAV in ESCAPE after a state that did not.
        let entries: Vec<f64> = (0..trace.steps())
            .filter(|&k| {
                trace.at(k, i).mode == Mode::Escape
                    && (k == 0 || trace.at(k - 1, i).mode != Mode::Escape)
            })
            .map(|k| trace.at(k, i).t)
            .collect();
        assert_eq!(s.escape_entries[i] as usize, entries.len(), "UAV{}", i + 1);
        assert_eq!(s.escape_entry[i], entries.first().copied(), "UAV{}", i + 1);
        assert_eq!(
            s.escape_last_entry[i],
            entries.last().copied(),
            "UAV{}",
            i + 1
        );
        several |= entries.len() > 1;
    }
    assert!(
        several,
        "no UAV entered ESCAPE twice: the test shows nothing"
    );
    let text = swarmfield::report::text::summary_text(&sc, &s, 0.5, 0.1);
    let line = text.lines().find(|l| l.starts_with("escape")).unwrap();
    assert!(line.contains(" times (first at "), "{line}");
}
