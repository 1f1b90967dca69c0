//! Moving obstacles (docs/model.md, Obstacle motion): a crossing obstacle is hit and both
//! simulators report the contact at the same step; motion at zero flies exactly as standing
//! still; lanes give the scalar `candidates.csv` on moving random fields; bad motion input is one
//! line and exit 2; the GPU backend refuses moving fields instead of ignoring their motion.

use crate::support::{load_scenario, read_text, scenario_path, swarmfield, text};
use swarmfield::model::MotionSpec;
use swarmfield::physics::{validate_episode, ValidateOptions};
use swarmfield::scenario::fields::generate;
use swarmfield::scenario::FieldSpec;
use swarmfield::sim::{CollisionKind, Outcome};
use swarmfield::study::fly_summary;
use swarmfield::tune::cpu::ISA_ENV;
use swarmfield::Scenario;

#[test]
fn a_crossing_obstacle_is_hit_and_both_simulators_report_it_at_the_same_step() {
    let sc = load_scenario("moving_crossing.toml");
    assert!(matches!(sc.obstacles[0].motion, MotionSpec::Velocity(_)));
    let v = validate_episode(&sc, &sc.obstacles, &ValidateOptions::default()).unwrap();
    let hit = v
        .fast
        .collision
        .expect("the fast simulator reports the hit");
    assert_eq!(v.fast.outcome, Outcome::Collided);
    assert_eq!(
        (hit.kind, hit.uav, hit.other),
        (CollisionKind::UavObstacle, 0, 0)
    );
    let c = v.contacts.first().expect("rapier reports a contact");
    assert_eq!(
        (c.a, c.b),
        (
            swarmfield::physics::Body::Uav(0),
            swarmfield::physics::Body::Obstacle(0)
        )
    );
    let dt = sc.sim.dt;
    assert_eq!(
        (c.t / dt).round() as i64,
        (hit.t / dt).round() as i64,
        "rapier at {} s, fast simulator at {} s",
        c.t,
        hit.t
    );
    assert!(v.verdicts_agree());
    // Where it stood at t = 0 it is nowhere near the UAVs' lines: the motion made the hit.
    let mut still = sc.clone();
    still.obstacles[0].motion = MotionSpec::Still;
    let s = fly_summary(&still).unwrap();
    assert_ne!(s.outcome, Outcome::Collided, "{s:?}");
}

/// `base` with its `[[obstacle]]` tables given `extra` keys.
fn with_obstacle_keys(base: &str, extra: &str) -> String {
    base.replace("[[obstacle]]\n", &format!("[[obstacle]]\n{extra}\n"))
}

#[test]
fn a_zero_velocity_flies_exactly_as_a_still_obstacle() {
    let base = read_text(&scenario_path("paper_known.toml"));
    let dir = tempfile::tempdir().unwrap();
    let mut traj = Vec::new();
    for (name, text_) in [
        ("still.toml", base.clone()),
        (
            "zero.toml",
            with_obstacle_keys(&base, "velocity = [0.0, 0.0]"),
        ),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, text_).unwrap();
        let sc = Scenario::load(&p).unwrap();
        let moving = sc.obstacles.iter().any(|o| !o.motion.is_still());
        assert_eq!(moving, name == "zero.toml");
        let out = dir.path().join(name.replace(".toml", ""));
        let o = swarmfield(
            &["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()],
            &[],
        );
        assert!(o.status.success(), "{}", text(&o.stderr));
        traj.push(read_text(&out.join("trajectory.csv")));
    }
    assert!(traj[0] == traj[1], "a zero velocity changed the trajectory");
}

/// A scenario file: the paper's formation among moving random fields.
fn moving_field_scenario(dir: &std::path::Path) -> std::path::PathBuf {
    let base = read_text(&scenario_path("paper_known.toml"));
    let text_ = base.replace(
        "[random_field]\n",
        "[random_field]\nobstacle_speed = [0.5, 2.5]\n",
    );
    let p = dir.join("moving_fields.toml");
    std::fs::write(&p, text_).unwrap();
    p
}

fn sweep_csv(scenario: &str, isa: &str, threads: &str, extra: &[&str]) -> (String, String) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s");
    let mut args = vec![
        "sweep",
        scenario,
        "--backend",
        "cpu",
        "-q",
        "--threads",
        threads,
        "--candidates",
        "24",
        "--fields",
        "6",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = swarmfield(&args, &[(ISA_ENV, isa)]);
    assert!(o.status.success(), "{args:?}: {}", text(&o.stderr));
    (
        read_text(&out.join("candidates.csv")),
        read_text(&out.join("fields.json")),
    )
}

#[test]
fn lanes_give_the_scalar_candidates_on_moving_random_fields() {
    let dir = tempfile::tempdir().unwrap();
    let p = moving_field_scenario(dir.path());
    let p = p.to_str().unwrap();
    let (scalar, fields) = sweep_csv(p, "scalar", "1", &[]);
    assert!(fields.contains("velocities"), "fields.json: {fields}");
    for isa in swarmfield::sim::lanes::LaneIsa::supported() {
        let (lanes, _) = sweep_csv(p, isa.name(), "2", &[]);
        assert!(lanes == scalar, "{} differs from scalar", isa.name());
    }
    // The motion changes the results: the same fields standing still fly differently.
    let (still, still_fields) = sweep_csv(
        scenario_path("paper_known.toml").to_str().unwrap(),
        "scalar",
        "1",
        &[],
    );
    assert!(!still_fields.contains("velocities"));
    assert_ne!(still, scalar);
}

#[test]
fn moving_fields_keep_the_still_fields_centres_and_stay_in_their_region() {
    let sc = Scenario::default_paper();
    let still = FieldSpec::standard();
    let moving = FieldSpec {
        obstacle_speed: [1.0, 2.0],
        ..FieldSpec::standard()
    };
    for k in 0..8 {
        let a = generate(&still, 3, k, &sc.starts(), &sc.targets()).unwrap();
        let b = generate(&moving, 3, k, &sc.starts(), &sc.targets()).unwrap();
        assert_eq!(a.centers, b.centers);
        assert!(a.velocities.is_empty() && !a.moves());
        assert_eq!(b.velocities.len(), b.centers.len());
        for v in &b.velocities {
            let s = v[0].hypot(v[1]);
            assert!((1.0 - 1e-12..=2.0 + 1e-12).contains(&s), "speed {s}");
        }
        let m = b.movement::<f64>();
        for step in (0..20_000).step_by(97) {
            let t = step as f64 * 0.01;
            for (o, &c) in b.centers.iter().enumerate() {
                let p = m.position(o, swarmfield::real::V2::of(c), t).to_f64();
                for a in 0..2 {
                    assert!(
                        p[a] >= moving.region_min[a] - 1e-9 && p[a] <= moving.region_max[a] + 1e-9,
                        "field {k} obstacle {o} at {p:?}, t = {t}"
                    );
                }
            }
        }
    }
}

#[test]
fn bad_motion_input_is_one_line_and_exit_2() {
    let base = read_text(&scenario_path("moving_crossing.toml"));
    let still = base.replace("velocity = [0.0, 1.5]\n", "");
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            with_obstacle_keys(&still, "waypoints = [[1.0, 1.0]]\nspeed = 1.0"),
            "obstacle[1].waypoints",
        ),
        (
            with_obstacle_keys(
                &still.replace("center = [10.0, -6.0]\n", ""),
                "waypoints = [[9.0, -6.0], [9.0, -6.0]]\nspeed = 1.0",
            ),
            "zero length",
        ),
        (
            with_obstacle_keys(&still, "velocity = [60.0, 0.0]"),
            "50 m/s",
        ),
        (
            with_obstacle_keys(
                &still,
                "waypoints = [[10.0, -6.0], [10.0, 6.0]]\nspeed = 80.0",
            ),
            "obstacle[1].speed",
        ),
        (
            with_obstacle_keys(&still, "velocity = [nan, 0.0]"),
            "obstacle[1].velocity",
        ),
        (
            with_obstacle_keys(&still, "waypoints = [[10.0, -6.0], [10.0, 6.0]]"),
            "obstacle[1].speed",
        ),
        (
            with_obstacle_keys(
                &still,
                "waypoints = [[1.0, -6.0], [10.0, 6.0]]\nspeed = 1.0",
            ),
            "obstacle[1].center",
        ),
        (
            with_obstacle_keys(&still, "velocity = [1.0, 0.0]\nspeed = 1.0"),
            "obstacle[1].speed",
        ),
        (
            format!("{still}\n[random_field]\nobstacle_speed = [2.0, 1.0]\n"),
            "random_field.obstacle_speed",
        ),
        (
            format!("{still}\n[random_field]\nobstacle_speed = [0.0, 51.0]\n"),
            "random_field.obstacle_speed",
        ),
    ];
    for (k, (body, want)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{k}.toml"));
        std::fs::write(&p, body).unwrap();
        let o = swarmfield(&["run", p.to_str().unwrap()], &[]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "case {k}: {err}");
        assert!(err.contains(want), "case {k}: want {want:?} in {err}");
    }
}

#[test]
fn the_gpu_field_record_carries_the_motion_the_cpu_flies() {
    use swarmfield::tune::gpu::layout::{motion, GpuField};
    let sc = Scenario::default_paper();
    let spec = FieldSpec {
        obstacle_speed: [1.0, 2.0],
        ..FieldSpec::standard()
    };
    let f = generate(&spec, 1, 0, &sc.starts(), &sc.targets()).unwrap();
    let g = GpuField::new(&f).unwrap();
    assert_eq!(g.motion, motion::BOUNCE);
    assert_eq!(g.lo, [spec.region_min[0] as f32, spec.region_min[1] as f32]);
    assert_eq!(g.hi, [spec.region_max[0] as f32, spec.region_max[1] as f32]);
    for (o, v) in f.velocities.iter().enumerate() {
        assert_eq!(g.obstacles[o].velocity, [v[0] as f32, v[1] as f32]);
    }
    let still = generate(&FieldSpec::standard(), 1, 0, &sc.starts(), &sc.targets()).unwrap();
    let g = GpuField::new(&still).unwrap();
    assert_eq!(g.motion, motion::STILL);
    assert!(g.obstacles.iter().all(|o| o.velocity == [0.0, 0.0]));
}
