//! Disturbances (docs/model.md 9): every switch at zero flies bit for bit as without the block;
//! the noise is a function of (seed, field, step, UAV, stream), not of evaluation order, thread
//! count or lanes; the SIMD lanes fly disturbed episodes bit for bit as the scalar path, for
//! every controller; position noise does not raise the success rate; links that never deliver
//! break the formation; the binary flies and sweeps a disturbed scenario.

use crate::support::{read_text, swarmfield, text};
use swarmfield::control::law::Memory;
use swarmfield::model::Weights;
use swarmfield::real::{Real, V2};
use swarmfield::scenario::fields::{generate, Field};
use swarmfield::scenario::{Preset, Scenario, SettingKey, Settings};
use swarmfield::sim::lanes::LaneIsa;
use swarmfield::sim::{Observer, Outcome};
use swarmfield::study::fly;
use swarmfield::tune::cpu::{CpuEvaluator, ISA_ENV};
use swarmfield::tune::evaluate::{Candidate, EpisodeResult, Evaluator, Job};

/// Every state, velocity and control of a flight, as bits.
struct Bits(Vec<u64>);
impl<T: Real> Observer<T> for Bits {
    fn state(&mut self, k: u32, _: f64, x: &[V2<T>], v: &[V2<T>], u: &[V2<T>], _: &[Memory<T>]) {
        self.0.push(k as u64);
        for a in x.iter().chain(v).chain(u) {
            self.0.push(a.x.f64().to_bits());
            self.0.push(a.y.f64().to_bits());
        }
    }
}

/// Largest `| ||x_i - x_j|| - desired |` over a flight (m), per listed pair.
struct PairError {
    pairs: Vec<(usize, usize, f64)>,
    max: Vec<f64>,
}
impl<T: Real> Observer<T> for PairError {
    fn state(&mut self, _: u32, _: f64, x: &[V2<T>], _: &[V2<T>], _: &[V2<T>], _: &[Memory<T>]) {
        for (m, &(i, j, d)) in self.max.iter_mut().zip(&self.pairs) {
            let (dx, dy) = (x[i].x.f64() - x[j].x.f64(), x[i].y.f64() - x[j].y.f64());
            *m = m.max(((dx * dx + dy * dy).sqrt() - d).abs());
        }
    }
}

fn set(sc: &Scenario, pairs: &[(&str, toml::Value)]) -> Scenario {
    let mut sc = sc.clone();
    for (k, v) in pairs {
        sc = sc
            .with_setting(k, v.clone())
            .unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    sc
}

/// Every disturbance on, moderately.
fn all_on(sc: &Scenario) -> Scenario {
    set(
        sc,
        &[
            ("sensing.position_sigma", 0.05.into()),
            ("sensing.velocity_sigma", 0.05.into()),
            ("sensing.range_sigma", 0.1.into()),
            ("sensing.bearing_sigma", 0.05.into()),
            ("sensing.detection_probability", 0.9.into()),
            ("comm.loss", 0.2.into()),
            ("comm.delay_steps", 3.into()),
            ("wind.mean_x", 0.05.into()),
            ("wind.gust_sigma", 0.1.into()),
            ("actuation.noise", 0.05.into()),
            ("disturbance.seed", 17.into()),
        ],
    )
}

fn fields(sc: &Scenario, seed: u64, count: u64) -> Vec<Field> {
    let spec = sc.field_spec();
    (0..count)
        .map(|i| generate(&spec, seed, i, &sc.starts(), &sc.targets()).expect("field"))
        .collect()
}

fn evaluate(
    ev: &mut CpuEvaluator,
    sc: &Scenario,
    c: &[Candidate],
    f: &[Field],
) -> Vec<EpisodeResult> {
    let job = Job {
        scenario: sc,
        candidates: c,
        fields: f,
    };
    ev.evaluate(&job, &|_| {}).expect("cpu evaluation")
}

fn weights() -> Vec<Candidate> {
    [
        Weights::OPTIMAL,
        Weights::NON_OPTIMAL,
        Weights {
            wp: 3.0,
            wv: 2.0,
            wc: 0.5,
        },
    ]
    .iter()
    .enumerate()
    .map(|(i, &w)| Candidate::new(i as u64, w))
    .collect()
}

#[test]
fn every_disturbance_at_zero_flies_bit_for_bit_as_without_the_block() {
    for sc in [
        Scenario::default_paper(),
        crate::support::load_scenario("fig3_pair.toml"),
    ] {
        // A seed and a gust time constant alone switch nothing on.
        let zero = set(
            &sc,
            &[
                ("disturbance.seed", 99.into()),
                ("wind.gust_time_constant", 3.0.into()),
                ("sensing.position_sigma", 0.0.into()),
                ("comm.loss", 0.0.into()),
            ],
        );
        assert!(zero.disturbance.is_off());
        let (mut a, mut b) = (Bits(Vec::new()), Bits(Vec::new()));
        assert_eq!(fly::<f64, _>(&sc, &mut a), fly::<f64, _>(&zero, &mut b));
        assert!(a.0 == b.0, "{}: f64 trajectory changed", sc.name);
        let (mut a, mut b) = (Bits(Vec::new()), Bits(Vec::new()));
        assert_eq!(fly::<f32, _>(&sc, &mut a), fly::<f32, _>(&zero, &mut b));
        assert!(a.0 == b.0, "{}: f32 trajectory changed", sc.name);
    }
    // Candidates carrying zero disturbance settings score as those without.
    let sc = Scenario::default_paper();
    let f = fields(&sc, 3, 4);
    let plain = weights();
    let mut zeroed = plain.clone();
    for c in &mut zeroed {
        c.settings
            .push(SettingKey::parse("sensing.position_sigma").unwrap(), 0.0);
        c.settings
            .push(SettingKey::parse("comm.loss").unwrap(), 0.0);
    }
    let mut ev = CpuEvaluator::new(Some(1)).unwrap();
    assert_eq!(
        evaluate(&mut ev, &sc, &plain, &f),
        evaluate(&mut ev, &sc, &zeroed, &f)
    );
}

#[test]
fn the_noise_depends_on_seed_and_field_not_on_order_threads_or_lanes() {
    let sc = all_on(&Scenario::default_paper());
    let f = fields(&sc, 5, 6);
    let c = weights();
    let lanes = evaluate(&mut CpuEvaluator::new(Some(1)).unwrap(), &sc, &c, &f);
    let scalar = evaluate(&mut CpuEvaluator::scalar(Some(2)).unwrap(), &sc, &c, &f);
    assert_eq!(lanes, scalar);
    // Candidates in reverse order and a subset of the fields: each episode as before.
    let mut ev = CpuEvaluator::scalar(Some(1)).unwrap();
    let rev: Vec<Candidate> = c.iter().rev().copied().collect();
    let back = evaluate(&mut ev, &sc, &rev, &f[2..5]);
    for (ci, cand) in rev.iter().enumerate() {
        for fi in 0..3 {
            let want = scalar[cand.id as usize * f.len() + fi + 2];
            assert_eq!(
                back[ci * 3 + fi],
                want,
                "candidate {} field {}",
                cand.id,
                fi + 2
            );
        }
    }
    // The disturbances act, and the seed changes them.
    let plain = evaluate(&mut ev, &Scenario::default_paper(), &c, &f);
    assert_ne!(plain, scalar);
    let other = set(&sc, &[("disturbance.seed", 18.into())]);
    assert_ne!(evaluate(&mut ev, &other, &c, &f), scalar);
}

#[test]
fn disturbed_lanes_give_the_scalar_records_bit_for_bit_for_every_isa_and_controller() {
    let base = all_on(&Scenario::default_paper());
    // Values the lanes read lane by lane (a sigma at zero, detections and links that never
    // fail), and switches that split the job into lane groups of their own (no delay, no
    // gust).
    let variants: &[&[(&str, f64)]] = &[
        &[],
        &[
            ("sensing.position_sigma", 0.0),
            ("sensing.bearing_sigma", 0.3),
        ],
        &[("sensing.detection_probability", 1.0), ("comm.loss", 0.0)],
        &[
            ("sensing.range_sigma", 0.0),
            ("actuation.noise", 0.0),
            ("wind.mean_x", 0.0),
            ("sensing.detection_probability", 0.5),
        ],
        &[("comm.delay_steps", 0.0)],
        &[("wind.gust_sigma", 0.0), ("comm.loss", 0.6)],
    ];
    let mut candidates = Vec::new();
    for (v, pairs) in variants.iter().enumerate() {
        for (w, weights) in [Weights::OPTIMAL, Weights::NON_OPTIMAL]
            .into_iter()
            .enumerate()
        {
            let mut c = Candidate::new((2 * v + w) as u64, weights);
            for &(k, x) in pairs.iter() {
                c.settings.push(SettingKey::parse(k).unwrap(), x);
            }
            candidates.push(c);
        }
    }
    // Standing and moving obstacles (lanes of one group fly both).
    let mut f = fields(&base, 8, 4);
    let mut moving = base.field_spec();
    moving.obstacle_speed = [0.3, 1.0];
    f.extend(
        (0..3).map(|i| {
            generate(&moving, 9, i, &base.starts(), &base.targets()).expect("moving field")
        }),
    );
    let bits = |r: &[EpisodeResult]| -> Vec<u32> { bytemuck::cast_slice(r).to_vec() };
    for preset in [
        Preset::IapfOptimal,
        Preset::Cbf,
        Preset::Orca,
        Preset::Flocking,
    ] {
        let sc = base.clone().with_preset(preset);
        let want = evaluate(
            &mut CpuEvaluator::scalar(Some(1)).unwrap(),
            &sc,
            &candidates,
            &f,
        );
        let outcomes: std::collections::BTreeSet<_> = want.iter().map(|r| r.outcome).collect();
        assert!(
            outcomes.len() >= 2,
            "{}: the job should end in several ways: {outcomes:?}",
            preset.name()
        );
        for isa in LaneIsa::supported() {
            for threads in [1, 2] {
                let mut ev = CpuEvaluator::with_isa(Some(threads), Some(isa)).unwrap();
                let got = evaluate(&mut ev, &sc, &candidates, &f);
                assert!(
                    bits(&got) == bits(&want),
                    "{} in {} x{} lanes on {threads} thread(s)",
                    preset.name(),
                    isa.name(),
                    isa.lanes()
                );
                let note = ev.lane_note().unwrap_or_default();
                assert!(
                    note.contains(&format!(
                        "{} episodes in lanes, 0 one at a time",
                        want.len()
                    )),
                    "{note}"
                );
            }
        }
    }
}

/// The Wilson 95 % interval's upper end for `k` successes of `n`.
fn wilson_upper(k: usize, n: usize) -> f64 {
    let (n, p, z) = (n as f64, k as f64 / n as f64, 1.96f64);
    let c = p + z * z / (2.0 * n);
    let r = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    (c + r) / (1.0 + z * z / n)
}

#[test]
fn position_noise_does_not_raise_the_success_rate() {
    let sc = Scenario::default_paper();
    let f = fields(&sc, 21, 24);
    let key = SettingKey::parse("sensing.position_sigma").unwrap();
    let levels = [0.0, 0.1, 0.25, 0.5];
    let c: Vec<Candidate> = levels
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let mut settings = Settings::default();
            settings.push(key, s);
            Candidate {
                id: i as u64,
                weights: Weights::OPTIMAL,
                settings,
            }
        })
        .collect();
    let r = evaluate(&mut CpuEvaluator::new(None).unwrap(), &sc, &c, &f);
    let n = f.len();
    let arrived: Vec<usize> = (0..levels.len())
        .map(|i| {
            r[i * n..(i + 1) * n]
                .iter()
                .filter(|e| e.outcome() == Outcome::Arrived)
                .count()
        })
        .collect();
    for i in 1..levels.len() {
        assert!(
            arrived[i] as f64 / n as f64 <= wilson_upper(arrived[i - 1], n),
            "success at sigma {} ({} of {n}) above the interval at {} ({})",
            levels[i],
            arrived[i],
            levels[i - 1],
            arrived[i - 1]
        );
    }
    assert_ne!(
        r[..n],
        r[(levels.len() - 1) * n..],
        "the noise changed nothing"
    );
}

/// Four UAVs on a path graph 1-2-3-4, flying north-east in a row.
const LINE: &str = "name = \"line\"\n[graph]\nfamily = \"path\"\n\
    [[uav]]\nstart = [0.0, 0.0]\ntarget = [20.0, 20.0]\nvelocity = [0.0, 0.0]\n\
    [[uav]]\nstart = [-1.0, 0.0]\ntarget = [19.0, 20.0]\nvelocity = [1.0, 0.0]\n\
    [[uav]]\nstart = [-2.0, 0.0]\ntarget = [18.0, 20.0]\nvelocity = [0.0, 1.0]\n\
    [[uav]]\nstart = [-3.0, 0.0]\ntarget = [17.0, 20.0]\nvelocity = [1.0, 1.0]\n";

#[test]
fn links_that_never_deliver_break_the_formation_of_a_line_graph() {
    let sc = Scenario::from_toml(LINE, "line.toml").unwrap();
    let lost = set(&sc, &[("comm.loss", 1.0.into())]);
    let a = fly::<f64, _>(&sc, &mut swarmfield::sim::NoObserver);
    let b = fly::<f64, _>(&lost, &mut swarmfield::sim::NoObserver);
    assert!(
        b.formation_error_integral > 3.0 * a.formation_error_integral,
        "formation error {} with every link lost vs {} with none",
        b.formation_error_integral,
        a.formation_error_integral
    );
    assert!(
        b.max_spacing_change > 5.0 * a.max_spacing_change,
        "spacing change {} m with every link lost vs {} m with none",
        b.max_spacing_change,
        a.max_spacing_change
    );
}

#[test]
fn a_bridge_link_that_never_delivers_breaks_the_formation_and_is_named() {
    let line = LINE;
    let with_link = |a: u32, b: u32, loss: f64| {
        format!("{line}[[disturbance.comm.link]]\nuavs = [{a}, {b}]\nloss = {loss}\n")
    };
    let clean = Scenario::from_toml(line, "line.toml").unwrap();
    // The middle edge 2-3 is a bridge of the path 1-2-3-4; 1-2 is one too, 3-4 as well, and
    // losing 2-3 is the case that splits the formation in halves.
    let cut = Scenario::from_toml(&with_link(3, 2, 1.0), "cut.toml").unwrap();
    assert!(
        cut.warnings.iter().any(|w| w.contains("disconnected")),
        "{:?}",
        cut.warnings
    );
    // The same link at loss 0 is the clean flight, bit for bit.
    let kept = Scenario::from_toml(&with_link(2, 3, 0.0), "kept.toml").unwrap();
    assert!(kept.warnings.iter().all(|w| !w.contains("disconnected")));
    let mut a = Bits(Vec::new());
    let mut b = Bits(Vec::new());
    fly::<f64, _>(&clean, &mut a);
    fly::<f64, _>(&kept, &mut b);
    assert!(a.0 == b.0, "a link at loss 0 changed the flight");
    let a = fly::<f64, _>(&clean, &mut swarmfield::sim::NoObserver);
    let b = fly::<f64, _>(&cut, &mut swarmfield::sim::NoObserver);
    assert!(
        b.formation_error_integral > 3.0 * a.formation_error_integral,
        "formation error {} with the bridge lost vs {} with none",
        b.formation_error_integral,
        a.formation_error_integral
    );
    // Only the bridge: the halves' own edges still deliver, so the pairs 1-2 and 3-4 keep
    // closer to their spacing than the pair across the cut.
    let desired = cut.formation::<f64>().desired;
    let mut worst = PairError {
        pairs: vec![(0, 1, desired[0]), (1, 2, desired[3])],
        max: vec![0.0; 2],
    };
    fly::<f64, _>(&cut, &mut worst);
    let [m_a, m_b] = [worst.max[0], worst.max[1]];
    assert!(
        m_a < m_b,
        "pair 1-2 {m_a} m off its spacing vs pair 2-3 {m_b} m"
    );
    // Bad links: one line naming the entry.
    for (toml, expect) in [
        (
            with_link(1, 3, 1.0),
            "comm.link[1].uavs: UAVs 1 and 3 are not neighbours",
        ),
        (with_link(2, 2, 1.0), "names UAV 2 twice"),
        (with_link(2, 5, 1.0), "UAV 5 does not exist"),
        (with_link(2, 3, 1.5), "comm.link[1].loss: is a probability"),
        (
            format!(
                "{}[[disturbance.comm.link]]\nuavs = [2, 3]\nloss = 0.5\n",
                with_link(3, 2, 1.0)
            ),
            "comm.link[2].uavs: the link 2-3 is already given by comm.link[1]",
        ),
    ] {
        let e = Scenario::from_toml(&toml, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(expect), "{e}");
    }
}

#[test]
fn the_binary_flies_and_sweeps_a_disturbed_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let base = read_text(&crate::support::scenario_path("paper_known.toml"));
    let path = dir.path().join("noisy.toml");
    std::fs::write(
        &path,
        format!(
            "{base}\n[disturbance]\nseed = 3\n[disturbance.sensing]\nposition_sigma = 0.05\n\
             [disturbance.comm]\nloss = 0.2\ndelay_steps = 2\n[disturbance.wind]\nmean = [0.05, 0.0]\n"
        ),
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let run_dir = dir.path().join("run");
    let o = swarmfield(
        &[
            "run",
            p,
            "--out",
            run_dir.to_str().unwrap(),
            "--plot",
            "--no-gif",
        ],
        &[],
    );
    assert!(o.status.success(), "run: {}", text(&o.stderr));
    let resolved = read_text(&run_dir.join("scenario.resolved.toml"));
    assert!(resolved.contains("[disturbance.comm]"), "{resolved}");
    // The flight's noisy estimates: columns of trajectory.csv and dots on the path map.
    let csv = read_text(&run_dir.join("trajectory.csv"));
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",x_meas,y_meas,vx_meas,vy_meas"),
        "{}",
        csv.lines().next().unwrap()
    );
    let map = read_text(&run_dir.join("path_map.svg"));
    assert!(
        map.contains("measured position"),
        "no measured positions drawn"
    );
    // Per-candidate noise levels: lanes and scalar give the same candidates.csv.
    let sweep = |isa: &str, out: &str| {
        let out = dir.path().join(out);
        let o = swarmfield(
            &[
                "sweep",
                p,
                "--backend",
                "cpu",
                "-q",
                "--candidates",
                "6",
                "--fields",
                "3",
                "--seed",
                "4",
                "--param",
                "sensing.position_sigma=0..0.3",
                "--out",
                out.to_str().unwrap(),
            ],
            &[(ISA_ENV, isa)],
        );
        assert!(o.status.success(), "sweep: {}", text(&o.stderr));
        read_text(&out.join("candidates.csv"))
    };
    // `auto` and `gpu` fly a disturbed scenario (the kernel has the disturbances' twin); `gpu`
    // fails only where no adapter is usable, in one line.
    let args = |backend: &'static str| {
        [
            "sweep",
            p,
            "--backend",
            backend,
            "-q",
            "--candidates",
            "2",
            "--fields",
            "1",
        ]
    };
    let o = swarmfield(&args("auto"), &[]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "auto: {err}");
    assert!(
        !err.contains("[disturbance]"),
        "auto does not avoid the GPU for disturbances: {err}"
    );
    let o = swarmfield(&args("gpu"), &[]);
    let err = text(&o.stderr);
    if !o.status.success() {
        assert_eq!(o.status.code(), Some(2), "gpu: {err}");
        let errors: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "{err}");
        assert!(errors[0].contains("adapters seen"), "{err}");
    }
    let scalar = sweep("scalar", "s");
    for isa in swarmfield::sim::lanes::LaneIsa::supported() {
        assert_eq!(sweep(isa.name(), isa.name()), scalar, "{}", isa.name());
    }
}

#[test]
fn validate_flies_each_random_field_with_that_fields_noise() {
    use swarmfield::physics::{fly_fast_keyed, validate_episode, validate_fields, ValidateOptions};
    use swarmfield::sim::NoObserver;
    let sc = all_on(&Scenario::default_paper());
    let opts = ValidateOptions::default();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let rows = validate_fields(&sc, &sc.field_spec(), 3, 2, &opts, &|| {}, &stop).unwrap();
    for r in &rows {
        let keyed = ValidateOptions {
            noise_key: r.index as u32,
            ..opts
        };
        let v = validate_episode(&sc, &r.obstacles, &keyed).unwrap();
        assert_eq!(v.fast.outcome, r.fast_outcome, "field {}", r.index);
        assert_eq!(
            v.max_position_diff_before_contact.to_bits(),
            r.max_position_diff_before_contact.to_bits(),
            "field {}",
            r.index
        );
    }
    // The key matters: field 1's obstacles flown with field 0's noise fly otherwise.
    let obstacles = &rows[1].obstacles;
    let a = fly_fast_keyed(&sc, obstacles, 1, &mut NoObserver).unwrap();
    let b = fly_fast_keyed(&sc, obstacles, 0, &mut NoObserver).unwrap();
    assert_ne!(
        a.formation_error_integral.to_bits(),
        b.formation_error_integral.to_bits()
    );
}
