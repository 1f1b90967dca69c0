//! The actuator limit `sim.u_max`: every command a flight applies is within it (on the norm or
//! per component, undisturbed and disturbed), it changes the flight where it binds, the lanes
//! fly it as the scalar path does, and a scenario without it hashes and resolves as before.

use crate::support::{read_text, swarmfield, text};
use swarmfield::control::Memory;
use swarmfield::real::V2;
use swarmfield::scenario::resolved::resolved_toml;
use swarmfield::sim::lanes::LaneIsa;
use swarmfield::sim::Observer;
use swarmfield::study::fly;
use swarmfield::tune::cpu::ISA_ENV;
use swarmfield::tune::settings::scenario_hash;
use swarmfield::Scenario;

/// The largest command norm and component of a flight.
#[derive(Default)]
struct Peak {
    norm: f64,
    axis: f64,
    steps: usize,
}

impl Observer<f64> for Peak {
    fn state(
        &mut self,
        _: u32,
        _: f64,
        _: &[V2<f64>],
        _: &[V2<f64>],
        u: &[V2<f64>],
        _: &[Memory<f64>],
    ) {
        for ui in u {
            self.norm = self.norm.max(ui.norm());
            self.axis = self.axis.max(ui.x.abs()).max(ui.y.abs());
        }
        self.steps += 1;
    }
}

fn limited(sc: &Scenario, u_max: f64, clamp: &str) -> Scenario {
    sc.with_setting("sim.u_max", u_max.into())
        .and_then(|s| s.with_setting("sim.u_clamp", clamp.into()))
        .unwrap()
}

#[test]
fn every_applied_command_is_within_the_limit_and_the_limit_binds() {
    let base = Scenario::default_paper();
    let noisy = base
        .with_setting("sensing.position_sigma", 0.05.into())
        .and_then(|s| s.with_setting("comm.loss", 0.1.into()))
        .unwrap();
    for sc in [&base, &noisy] {
        let mut free = Peak::default();
        let unlimited = fly::<f64, _>(sc, &mut free);
        assert_eq!(unlimited.peak_control, free.norm);
        assert_eq!(unlimited.saturated_time, 0.0);
        let u_max = 0.5 * free.norm;
        for clamp in ["norm", "axis"] {
            let mut peak = Peak::default();
            let s = fly::<f64, _>(&limited(sc, u_max, clamp), &mut peak);
            let bound = if clamp == "norm" {
                peak.norm
            } else {
                peak.axis
            };
            // The scaled command's norm may round one ulp above u_max.
            assert!(
                bound <= u_max * (1.0 + 1e-12),
                "{clamp}: peak {bound} over u_max {u_max}"
            );
            assert!(
                bound >= 0.999 * u_max,
                "{clamp}: the limit never binds ({bound})"
            );
            assert!(
                s.control_effort < unlimited.control_effort,
                "{clamp}: a binding limit lowers the effort"
            );
            // The summary reports the peak command and the time at the limit.
            assert_eq!(s.peak_control, peak.norm, "{clamp}");
            assert!(
                s.saturated_time > 0.0 && s.saturated_time <= s.t_end,
                "{clamp}: {} s at the limit",
                s.saturated_time
            );
        }
    }
}

#[test]
fn a_scenario_without_a_limit_hashes_and_resolves_as_before_and_one_with_it_does_not() {
    let base = Scenario::default_paper();
    let inf = base
        .with_setting("sim.u_max", f64::INFINITY.into())
        .unwrap();
    assert_eq!(scenario_hash(&inf), scenario_hash(&base));
    assert!(!resolved_toml(&base).contains("u_max"));
    let on = limited(&base, 5.0, "norm");
    assert_ne!(scenario_hash(&on), scenario_hash(&base));
    let text = resolved_toml(&on);
    assert!(text.contains("u_max = 5.0"), "{text}");
    let back = Scenario::from_toml(&text, "resolved.toml").unwrap();
    assert_eq!(back.sim, on.sim);
    let axis = limited(&base, 5.0, "axis");
    assert_ne!(scenario_hash(&axis), scenario_hash(&on));
    for bad in ["0", "-1", "nan", "1e12"] {
        let e = Scenario::from_toml(
            &format!(
                "{}\n[sim]\nu_max = {bad}\n",
                swarmfield::scenario::DEFAULT_SCENARIO
            ),
            "t.toml",
        );
        let e = e.expect_err(bad).to_string();
        assert!(e.contains("sim.u_max") && !e.contains('\n'), "{e}");
    }
}

#[test]
fn lanes_fly_a_limited_sweep_as_the_scalar_path_does() {
    let dir = tempfile::tempdir().unwrap();
    let mut runs = Vec::new();
    for (name, extra) in [
        ("free", ""),
        ("norm", "[sim]\nu_max = 1.5\n"),
        ("axis", "[sim]\nu_max = 1.5\nu_clamp = \"axis\"\n"),
    ] {
        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &file,
            format!("{}\n{extra}", swarmfield::scenario::DEFAULT_SCENARIO),
        )
        .unwrap();
        let mut got = Vec::new();
        let lanes = LaneIsa::supported();
        let isas = std::iter::once("scalar").chain(lanes.iter().map(|i| i.name()));
        for isa in isas {
            let out = dir.path().join(format!("{name}-{isa}"));
            let o = swarmfield(
                &[
                    "sweep",
                    file.to_str().unwrap(),
                    "--backend",
                    "cpu",
                    "-q",
                    "--candidates",
                    "12",
                    "--fields",
                    "3",
                    "--seed",
                    "4",
                    "--out",
                    out.to_str().unwrap(),
                ],
                &[(ISA_ENV, isa)],
            );
            assert!(o.status.success(), "{name} {isa}: {}", text(&o.stderr));
            got.push(read_text(&out.join("candidates.csv")));
        }
        assert!(
            got.iter().all(|g| g == &got[0]),
            "{name}: the lanes differ from scalar"
        );
        runs.push(got.swap_remove(0));
    }
    assert_ne!(runs[0], runs[1], "the norm limit changes the sweep");
    assert_ne!(runs[1], runs[2], "axis and norm limits differ");
}
