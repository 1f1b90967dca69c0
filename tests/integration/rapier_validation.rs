//! The rapier2d co-simulation against the fast simulator: contacts where the distance
//! judge says collision, none where it does not, close contact-free agreement, and agreement over
//! random fields.

use crate::support::load_scenario;
use std::sync::atomic::AtomicBool;
use swarmfield::physics::{
    validate_episode, validate_fields, Agreement, Body, ContactKind, Disagreement, ValidateOptions,
};
use swarmfield::scenario::{FieldSpec, Preset, Scenario};
use swarmfield::sim::{CollisionKind, Outcome};

/// The stated bound on the contact-free position difference between the co-simulation (rapier,
/// f32 state) and the fast simulator (f64) over the paper flight (m). Measured: 3.6e-5 m.
const PAPER_BOUND_M: f64 = 1e-4;

#[test]
fn collide_scenario_reports_the_right_uav_obstacle_contact_when_the_distance_judge_crosses() {
    let sc = load_scenario("collide_obstacle.toml");
    let v = validate_episode(&sc, &sc.obstacles, &ValidateOptions::default()).unwrap();
    let fc = v
        .fast
        .collision
        .expect("the fast simulator must see the collision");
    assert_eq!(
        (fc.kind, fc.uav, fc.other),
        (CollisionKind::UavObstacle, 1, 1)
    );
    let c = v.contacts.first().expect("rapier must report a contact");
    assert_eq!(c.kind, ContactKind::UavObstacle);
    assert_eq!(
        (c.a, c.b),
        (Body::Uav(1), Body::Obstacle(1)),
        "UAV2 on obstacle 2: {}",
        c.line()
    );
    assert!(
        (c.t - fc.t).abs() <= 3.0 * sc.sim.dt + 1e-9,
        "rapier contact at {} s, fast-sim crossing of r + rho at {} s",
        c.t,
        fc.t
    );
    assert!(c.max_force > 0.0 && c.max_impulse > 0.0);
    // Nobody touches obstacle 1 or the other UAV, and the verdicts agree.
    assert!(
        v.contacts
            .iter()
            .all(|c| (c.a, c.b) == (Body::Uav(1), Body::Obstacle(1))),
        "{:?}",
        v.contacts
    );
    assert!(v.verdicts_agree());
    // The bodies really collide: UAV2 ends the run short of obstacle 2, not through it.
    assert!(
        v.cosim.min_clearance > -0.01,
        "rapier let UAV2 sink {} m into the obstacle",
        -v.cosim.min_clearance
    );
    assert!(v.cosim.outcome != Outcome::Arrived);
}

#[test]
fn head_on_pair_touches_without_the_inter_uav_field_and_not_with_it() {
    let mut sc = load_scenario("head_on_pair.toml");
    assert!(sc.controller.inter_uav);
    let with = validate_episode(&sc, &sc.obstacles, &ValidateOptions::default()).unwrap();
    assert!(
        with.contacts.is_empty(),
        "with the field: {:?}",
        with.contacts
    );
    assert!(!with.fast_collided && with.verdicts_agree());

    sc.controller.inter_uav = false;
    let without = validate_episode(&sc, &sc.obstacles, &ValidateOptions::default()).unwrap();
    let c = without
        .contacts
        .first()
        .expect("without the field the UAVs must touch");
    assert_eq!(
        (c.kind, c.a, c.b),
        (ContactKind::UavUav, Body::Uav(0), Body::Uav(1))
    );
    let fc = without.fast.collision.expect("fast simulator collision");
    assert_eq!(fc.kind, CollisionKind::UavUav);
    assert!(
        (c.t - fc.t).abs() <= 3.0 * sc.sim.dt + 1e-9,
        "{} vs {}",
        c.t,
        fc.t
    );
    assert!(without.verdicts_agree());
}

#[test]
fn paper_scenario_iapf_optimal_has_no_contact_and_tracks_the_fast_simulator() {
    let sc = Scenario::default_paper().with_preset(Preset::IapfOptimal);
    let v = validate_episode(&sc, &sc.obstacles, &ValidateOptions::default()).unwrap();
    assert!(v.contacts.is_empty(), "{:?}", v.contacts);
    assert_eq!(v.fast.outcome, Outcome::Arrived);
    assert_eq!(v.cosim.outcome, Outcome::Arrived);
    // Contact-free, the whole flight is compared.
    assert_eq!(v.compared_steps as u32, v.fast.steps.min(v.cosim.steps) + 1);
    assert!(
        v.max_position_diff_before_contact < PAPER_BOUND_M,
        "position difference {} m over the paper flight exceeds the stated bound {PAPER_BOUND_M} m",
        v.max_position_diff_before_contact
    );
    assert!(
        v.max_position_diff_before_contact > 0.0,
        "f32 rapier state cannot match f64 exactly"
    );
    assert!((v.fast.t_end - v.cosim.t_end).abs() < 1e-9);
}

#[test]
fn random_fields_agree_for_two_presets_or_disagree_in_an_explained_way() {
    let fields = 100;
    for preset in [Preset::IapfNonoptimal, Preset::ApfOptimal] {
        let sc = Scenario::default_paper().with_preset(preset);
        let spec = sc.random_field.clone().unwrap_or_else(FieldSpec::standard);
        let rows = validate_fields(
            &sc,
            &spec,
            7,
            fields,
            &ValidateOptions::default(),
            &|| {},
            &AtomicBool::new(false),
        )
        .unwrap();
        assert_eq!(rows.len() as u64, fields);
        let a = Agreement::of(&rows);
        let disagree = a.episodes() - a.agreeing();
        let explained = a.grazing + a.marginal + a.diverged;
        assert_eq!(
            a.unexplained,
            0,
            "{preset}: unexplained disagreements: {:?}",
            unexplained(&rows)
        );
        assert_eq!(
            disagree, explained,
            "{preset}: every disagreement is counted under its kind"
        );
        // Explained kinds are edge cases, not a licence to disagree wholesale.
        assert!(
            disagree * 20 <= a.episodes(),
            "{preset}: {disagree} of {} disagree",
            a.episodes()
        );
        // The table must exercise collisions for both simulators.
        assert!(
            a.table[1][1] > 0,
            "{preset}: no episode collided in both: {:?}",
            a.table
        );
        assert!(
            a.table[0][0] > 0,
            "{preset}: no episode clear in both: {:?}",
            a.table
        );
        for r in &rows {
            if let Some(Disagreement::Grazing { gap_m, bound_m, .. }) = r.disagreement {
                assert!((0.0..=bound_m).contains(&gap_m));
            }
        }
    }
}

fn unexplained(rows: &[swarmfield::physics::FieldValidation]) -> Vec<u64> {
    rows.iter()
        .filter(|r| r.disagreement == Some(Disagreement::Unexplained))
        .map(|r| r.index)
        .collect()
}
