//! The tuner beyond random search: `--param` boxes, the Pareto set, successive halving and
//! CMA-ES (library API with small jobs, plus the CLI's bad-input lines).

use crate::support::Call;
use crate::support::{bin, text, NO_ADAPTERS};
use std::path::Path;
use swarmfield::error::Result;
use swarmfield::output::tunedir::{header_keys, parse_csv_row};
use swarmfield::scenario::Scenario;
use swarmfield::sim::Outcome;
use swarmfield::tune::cpu::CpuEvaluator;
use swarmfield::tune::evaluate::{Candidate, EpisodeResult, Evaluator, Job};
use swarmfield::tune::pareto::{dominates, parse_objectives};
use swarmfield::tune::sampler::ParamRange;
use swarmfield::tune::score::{ranking, CandidateStats};
use swarmfield::tune::search::{SearchReport, Strategy};
use swarmfield::tune::sweep::{sweep_fields, SweepSettings};

fn usage(args: &[&str], mentions: &str) {
    let out = bin()
        .args(args)
        .env("WGPU_BACKEND", NO_ADAPTERS)
        .output()
        .unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("note:")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {err}");
    assert!(
        lines[0].starts_with("error:") && lines[0].contains(mentions),
        "{args:?}: `{}` does not mention `{mentions}`",
        lines[0]
    );
}

#[test]
fn bad_param_strategy_and_objective_flags_are_one_line_exit_2() {
    let s = |extra: &[&str]| {
        let mut v = vec!["sweep", "--candidates", "4", "--fields", "2"];
        v.extend_from_slice(extra);
        v.iter().map(|x| x.to_string()).collect::<Vec<_>>()
    };
    let cases: &[(&[&str], &str)] = &[
        (&["--param", "params.nope=1..2"], "params.nope"),
        (&["--param", "params.d0=3..3"], "empty or inverted"),
        (&["--param", "params.d0=6..3"], "empty or inverted"),
        (&["--param", "params.d0=0..3,log"], "log range"),
        (&["--param", "params.d0=-1..3,log"], "log range"),
        (&["--param", "params.d0=1..x"], "not a finite number"),
        (&["--param", "params.d0"], "KEY=LO..HI"),
        (&["--param", "params.d0=1..3,lin"], "lin"),
        (&["--param", "params.d0=-1..3"], "params.d0"),
        (
            &["--param", "params.d0=3..4", "--param", "params.d0=3..5"],
            "twice",
        ),
        (&["--strategy", "halving", "--eta", "1"], "--eta"),
        (
            &["--strategy", "cmaes", "--population", "8"],
            "--candidates",
        ),
        (&["--strategy", "halving", "--shard", "1/2"], "--shard"),
        (&["--objectives", "effort:up"], "effort:up"),
        (&["--objectives", "tf:up"], "tf:up"),
    ];
    for (extra, mentions) in cases {
        let args = s(extra);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        usage(&args, mentions);
    }
}

#[test]
fn a_param_box_varies_each_setting_in_its_range_and_writes_its_columns() {
    let sc = Scenario::default_paper();
    let mut set = SweepSettings::paper(3, 6, 2);
    set.sampler.kind = swarmfield::tune::sampler::SamplerKind::Sobol;
    for p in [
        "params.d0=3..6",
        "controller.wc=0.25..1,log",
        "controller.wp=1..2",
    ] {
        set.sampler.params.push(ParamRange::parse(p).unwrap());
    }
    let t = tempfile::tempdir().unwrap();
    let opts = Call {
        out: Some(t.path().to_path_buf()),
        ..Default::default()
    };
    let mut ev = CpuEvaluator::new(Some(2)).unwrap();
    let r = opts.sweep(&sc, &set, &mut ev, 3).unwrap();
    for s in &r.stats {
        let (k, d0) = s.settings.iter().next().unwrap();
        assert_eq!(k.name(), "params.d0");
        assert!((3.0..6.0).contains(&d0));
        assert!((0.25..1.0).contains(&s.weights.wc));
        assert!((1.0..2.0).contains(&s.weights.wp));
        assert!((0.5..10.0).contains(&s.weights.wv));
    }
    let csv = std::fs::read_to_string(t.path().join("candidates.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("id,wp,wv,wc,params.d0,episodes,"),
        "{header}"
    );
    let keys = header_keys(header).unwrap();
    for (line, s) in csv.lines().skip(1).zip(&r.stats) {
        assert_eq!(&parse_csv_row(line, &keys).unwrap(), s);
    }
    // The candidate really flies with its d0: the same episode with the scenario's d0 set.
    let fields = sweep_fields(&sc, &set).unwrap();
    let c = Candidate {
        id: 0,
        weights: r.stats[0].weights,
        settings: r.stats[0].settings,
    };
    let mut with = sc.clone();
    with.set_all(&c.settings).unwrap();
    let mut scratch = Default::default();
    let a = swarmfield::tune::evaluate::episode_f32(&sc, &c, &fields[0], &mut scratch);
    let b = swarmfield::tune::evaluate::episode_f32(
        &with,
        &Candidate::new(0, c.weights),
        &fields[0],
        &mut scratch,
    );
    assert_eq!(a, b);
    // Resume refuses nothing and adds nothing: the finished directory resumes to the same bytes.
    let again = Call {
        resume: true,
        ..opts.clone()
    };
    again.sweep(&sc, &set, &mut ev, 3).unwrap();
    assert_eq!(
        std::fs::read_to_string(t.path().join("candidates.csv")).unwrap(),
        csv
    );
    // Two shards merged: the single run's rows, header included.
    let mut dirs = Vec::new();
    for i in 1..=2 {
        let d = t.path().join(format!("s{i}"));
        let o = Call {
            out: Some(d.clone()),
            shard: Some(swarmfield::tune::sweep::Shard { index: i, count: 2 }),
            ..Default::default()
        };
        o.sweep(&sc, &set, &mut ev, 3).unwrap();
        dirs.push(d);
    }
    let all = t.path().join("all");
    crate::support::merge(&dirs, &all, 3, false).unwrap();
    assert_eq!(
        std::fs::read_to_string(all.join("candidates.csv")).unwrap(),
        csv
    );
    assert_eq!(
        std::fs::read(all.join("best.toml")).unwrap(),
        std::fs::read(t.path().join("best.toml")).unwrap()
    );
}

/// Column `name` of a candidates.csv row (NaN for an empty cell).
fn col(header: &str, line: &str, name: &str) -> f64 {
    let i = header.split(',').position(|h| h == name).unwrap();
    line.split(',').nth(i).unwrap().parse().unwrap_or(f64::NAN)
}

#[test]
fn the_pareto_csv_holds_exactly_the_non_dominated_candidates() {
    pareto_case(
        "success:max,tf:min,spacing_change:min",
        &[
            ("success_rate", 1.0),
            ("mean_tf", -1.0),
            ("mean_max_spacing_change", -1.0),
        ],
        "spacing_change:min",
        "mean_max_spacing_change",
        true,
    );
}

#[test]
fn an_effort_objective_gives_a_consistent_front_and_picks_the_least_effort() {
    pareto_case(
        "success,tf,effort",
        &[
            ("success_rate", 1.0),
            ("mean_tf", -1.0),
            ("mean_control_effort", -1.0),
        ],
        "effort",
        "mean_control_effort",
        false,
    );
}

/// Sweeps 40 candidates x 3 fields with `--objectives objectives --pick pick` and checks,
/// from the files alone (`cols`: each objective's candidates.csv column and sign, +1 to
/// maximise), that `pareto.csv` holds exactly the non-dominated rows and that `best.toml` is
/// the front's smallest `pick_col`.
fn pareto_case(objectives: &str, cols: &[(&str, f64)], pick: &str, pick_col: &str, plot: bool) {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("p");
    let mut cmd = bin();
    cmd.args([
        "sweep",
        "--candidates",
        "40",
        "--fields",
        "3",
        "--seed",
        "5",
        "-q",
        "--threads",
        "2",
        "--backend",
        "cpu",
        "--objectives",
        objectives,
        "--pick",
        pick,
    ]);
    if plot {
        cmd.arg("--plot");
    }
    let run = cmd.arg("--out").arg(&out).output().unwrap();
    assert!(run.status.success(), "{}", text(&run.stderr));
    let all = std::fs::read_to_string(out.join("candidates.csv")).unwrap();
    let front = std::fs::read_to_string(out.join("pareto.csv")).unwrap();
    let header = all.lines().next().unwrap();
    assert_eq!(front.lines().next(), Some(header));
    let objs = parse_objectives(objectives).unwrap();
    assert_eq!(objs.len(), cols.len());
    // Oriented values (larger is better, undefined worst), from the files alone.
    let score = |line: &str| -> Vec<f64> {
        cols.iter()
            .map(|&(c, sign)| {
                let x = col(header, line, c);
                if x.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    sign * x
                }
            })
            .collect()
    };
    let rows: Vec<&str> = all.lines().skip(1).collect();
    let in_front: Vec<&str> = front.lines().skip(1).collect();
    assert!(!in_front.is_empty());
    for r in &in_front {
        assert!(rows.contains(r), "pareto row not a candidate row: {r}");
        assert!(
            !rows.iter().any(|o| dominates(&score(o), &score(r))),
            "dominated: {r}"
        );
    }
    for r in &rows {
        if !rows.iter().any(|o| dominates(&score(o), &score(r))) {
            assert!(in_front.contains(r), "non-dominated but missing: {r}");
        }
    }
    // --pick: best.toml is the front's smallest `pick_col`.
    let best = std::fs::read_to_string(out.join("best.toml")).unwrap();
    let chosen = in_front
        .iter()
        .min_by(|a, b| {
            let f = |l: &str| {
                let x = col(header, l, pick_col);
                if x.is_nan() {
                    f64::INFINITY
                } else {
                    x
                }
            };
            f(a).total_cmp(&f(b))
        })
        .unwrap();
    let wp = chosen.split(',').nth(1).unwrap();
    assert!(best.contains(&format!("wp = {wp}")), "{best}\n{chosen}");
    if plot {
        assert!(out.join("pareto.svg").exists() && out.join("pareto.png").exists());
    }
}

fn run_search(
    sc: &Scenario,
    set: &SweepSettings,
    st: Strategy,
    ev: &mut dyn Evaluator,
    out: Option<&Path>,
) -> SearchReport {
    let opts = Call {
        out: out.map(Path::to_path_buf),
        ..Default::default()
    };
    opts.search(sc, set, &st, ev).unwrap()
}

#[test]
fn halving_keeps_exactly_the_top_half_by_a_brute_force_re_ranking() {
    let sc = Scenario::default_paper();
    let set = SweepSettings::paper(11, 64, 16);
    let st = Strategy::Halving {
        eta: 2,
        first_block: 2,
    };
    let mut ev = CpuEvaluator::new(Some(2)).unwrap();
    let r = run_search(&sc, &set, st, &mut ev, None);
    // Every candidate on every field, once.
    let cands = set
        .sampler
        .candidates(set.seed, 64)
        .unwrap()
        .take(64)
        .unwrap();
    let fields = sweep_fields(&sc, &set).unwrap();
    let job = Job {
        scenario: &sc,
        candidates: &cands,
        fields: &fields,
    };
    let all = ev.evaluate(&job, &|_| {}).unwrap();
    assert_eq!(r.rounds.len(), 4, "blocks 2, 4, 8 and the last 2 fields");
    let mut alive: Vec<u64> = (0..64).collect();
    for round in &r.rounds {
        let seen = round.block.end as usize;
        let stats: Vec<CandidateStats> = alive
            .iter()
            .map(|&id| {
                let c = &cands[id as usize];
                let eps = &all[id as usize * 16..id as usize * 16 + seen];
                CandidateStats::from_results(c, eps, sc.n(), set.c1, set.c2)
            })
            .collect();
        let ranked: Vec<u64> = ranking(&stats).iter().map(|&i| alive[i]).collect();
        assert_eq!(round.ranked, ranked);
        let keep = if round.survivors.is_empty() {
            0
        } else {
            alive.len().div_ceil(2)
        };
        assert_eq!(round.survivors, ranked[..keep]);
        alive = ranked[..keep].to_vec();
        alive.sort_unstable();
    }
    assert_eq!(r.budget_episodes, 64 * 2 + 32 * 4 + 16 * 8 + 8 * 2);
    assert_eq!(r.episodes_run, r.budget_episodes);
}

/// A double whose episodes follow a rule of (candidate weights, field) instead of the model.
struct Rule<F: Fn(&Candidate, usize) -> EpisodeResult>(F);

impl<F: Fn(&Candidate, usize) -> EpisodeResult> Evaluator for Rule<F> {
    fn name(&self) -> String {
        "rule".into()
    }
    fn evaluate(&mut self, job: &Job<'_>, _: &(dyn Fn(u64) + Sync)) -> Result<Vec<EpisodeResult>> {
        let mut out = Vec::new();
        for c in job.candidates {
            for f in job.fields {
                out.push((self.0)(c, f.index as usize));
            }
        }
        Ok(out)
    }
}

fn arrived(t: f32) -> EpisodeResult {
    EpisodeResult {
        outcome: Outcome::Arrived.code(),
        steps: (t * 100.0) as u32,
        t_end: t,
        ..Default::default()
    }
}

#[test]
fn a_candidate_that_leads_on_every_block_is_never_eliminated() {
    let sc = Scenario::default_paper();
    let set = SweepSettings::paper(4, 64, 16);
    let leader = 37u64;
    // Everyone else: a pseudo-random mix of arrivals (slower than the leader) and collisions.
    let rule = |c: &Candidate, f: usize| {
        if c.id == leader {
            return arrived(10.0);
        }
        let h = (c.id.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (f as u64 * 0x85eb_ca6b)) % 97;
        if h < 20 {
            EpisodeResult {
                outcome: Outcome::Collided.code(),
                t_end: 2.0,
                ..Default::default()
            }
        } else {
            arrived(11.0 + h as f32 / 10.0)
        }
    };
    let st = Strategy::Halving {
        eta: 2,
        first_block: 1,
    };
    let r = run_search(&sc, &set, st, &mut Rule(rule), None);
    // The random-search winner over all fields is the leader.
    let t = tempfile::tempdir().unwrap();
    let rand = Call {
        out: Some(t.path().to_path_buf()),
        ..Default::default()
    }
    .sweep(&sc, &set, &mut Rule(rule), 1)
    .unwrap();
    assert_eq!(rand.stats[ranking(&rand.stats)[0]].id, leader);
    for round in &r.rounds {
        assert_eq!(round.ranked[0], leader);
        assert!(round.survivors.is_empty() || round.survivors.contains(&leader));
    }
    assert_eq!(r.stats[r.best.unwrap()].id, leader);
}

#[test]
fn cmaes_converges_on_a_quadratic_through_an_evaluator_double() {
    let sc = Scenario::default_paper();
    // Arrival time 10 + (wp - 3.1)^2 + (wv - 6.3)^2 / 4: the Reward (-c2 t_f here) peaks there.
    let rule = |c: &Candidate, _f: usize| {
        let w = c.weights;
        arrived((10.0 + (w.wp - 3.1).powi(2) + (w.wv - 6.3).powi(2) / 4.0) as f32)
    };
    let set = SweepSettings::paper(2, 6 * 60, 1);
    let st = Strategy::Cmaes {
        population: 6,
        sigma0: 0.3,
    };
    let r = run_search(&sc, &set, st, &mut Rule(rule), None);
    let b = r.stats[r.best.unwrap()].weights;
    assert!(
        (b.wp - 3.1).abs() < 0.05 && (b.wv - 6.3).abs() < 0.1,
        "{b:?}"
    );
    let last = r.generations.last().unwrap();
    assert!((last.mean[0] - 3.1).abs() < 0.05 && (last.mean[1] - 6.3).abs() < 0.1);
    assert!(last.sigma < 0.05);
}

#[test]
fn cmaes_and_halving_are_deterministic_by_seed_and_resume_to_the_same_files() {
    let sc = Scenario::default_paper();
    let t = tempfile::tempdir().unwrap();
    let files = ["candidates.csv", "best.toml", "search.json", "fields.json"];
    for (name, st, set) in [
        (
            "cmaes",
            Strategy::Cmaes {
                population: 4,
                sigma0: 0.3,
            },
            SweepSettings::paper(9, 12, 2),
        ),
        (
            "halving",
            Strategy::Halving {
                eta: 2,
                first_block: 1,
            },
            SweepSettings::paper(9, 8, 3),
        ),
    ] {
        let whole = t.path().join(format!("{name}-whole"));
        let mut one = CpuEvaluator::new(Some(1)).unwrap();
        run_search(&sc, &set, st, &mut one, Some(&whole));
        // Interrupted after each single evaluator call, resumed until complete, on 2 threads.
        let parts = t.path().join(format!("{name}-parts"));
        let mut two = CpuEvaluator::new(Some(2)).unwrap();
        let mut opts = Call {
            out: Some(parts.clone()),
            max_calls: Some(1),
            chunk: Some(3),
            ..Default::default()
        };
        let mut runs = 0;
        loop {
            let r = opts.search(&sc, &set, &st, &mut two).unwrap();
            runs += 1;
            if r.complete {
                break;
            }
            opts.resume = true;
            assert!(runs < 50);
        }
        assert!(runs > 2, "{name}: the test should really interrupt");
        for f in files.iter().chain(match st {
            Strategy::Halving { .. } => &["rounds.csv"],
            Strategy::Cmaes { .. } => &["generations.csv"],
        }) {
            // search.json names the evaluator, thread count included; all else is equal.
            let read = |d: &Path| {
                let text = std::fs::read_to_string(d.join(f)).unwrap();
                if *f != "search.json" {
                    return text;
                }
                let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
                let b = v["backend"].as_str().unwrap().to_string();
                assert!(b.starts_with("cpu ("), "{name}: backend {b}");
                v["backend"] = serde_json::Value::Null;
                v.to_string()
            };
            assert_eq!(read(&whole), read(&parts), "{name}: {f}");
        }
        // A search whose log predates the effort in the records is not resumed.
        let doc = parts.join("search.json");
        let text = std::fs::read_to_string(&doc).unwrap();
        let old = text.replace("\"version\": 2", "\"version\": 1");
        assert_ne!(old, text);
        std::fs::write(&doc, old).unwrap();
        let e = opts
            .search(&sc, &set, &st, &mut two)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("older swarmfield") && !e.contains('\n'),
            "{name}: {e}"
        );
        // Another seed, another search.
        let other = SweepSettings {
            seed: 10,
            ..set.clone()
        };
        let r = run_search(&sc, &other, st, &mut one, None);
        let mine = std::fs::read_to_string(whole.join("candidates.csv")).unwrap();
        assert_ne!(
            swarmfield::output::tunedir::csv_row(&r.stats[0]),
            mine.lines().nth(1).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn best_toml_carries_the_varied_settings_and_run_applies_them() {
    let t = tempfile::tempdir().unwrap();
    let sweep_dir = t.path().join("s");
    let st = bin()
        .args([
            "sweep",
            "--candidates",
            "6",
            "--fields",
            "2",
            "--seed",
            "4",
            "-q",
        ])
        .args([
            "--param",
            "params.k_c=0.5..2",
            "--param",
            "controller.kappa_t=0.2..0.8",
        ])
        .arg("--out")
        .arg(&sweep_dir)
        .env("SWARMFIELD_BACKEND", "cpu")
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", text(&st.stderr));
    let best = std::fs::read_to_string(sweep_dir.join("best.toml")).unwrap();
    let table: toml::Table = toml::from_str(&best).unwrap();
    let k_c = table["params"]["k_c"].as_float().unwrap();
    let kappa = table["controller"]["kappa_t"].as_float().unwrap();
    assert!(
        (0.5..2.0).contains(&k_c) && (0.2..0.8).contains(&kappa),
        "{best}"
    );

    // `run --weights` flies with every setting of the file, as the resolved scenario shows.
    let run_dir = t.path().join("r");
    let st = bin()
        .args(["run", "--weights"])
        .arg(sweep_dir.join("best.toml"))
        .arg("--out")
        .arg(&run_dir)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", text(&st.stderr));
    let resolved: toml::Table =
        toml::from_str(&std::fs::read_to_string(run_dir.join("scenario.resolved.toml")).unwrap())
            .unwrap();
    assert_eq!(resolved["params"]["k_c"].as_float(), Some(k_c));
    assert_eq!(resolved["controller"]["kappa_t"].as_float(), Some(kappa));

    // A setting the scenario refuses is one line naming the file, exit 2.
    let bad = t.path().join("bad.toml");
    std::fs::write(&bad, best.replace(&format!("k_c = {k_c}"), "k_c = -3.0")).unwrap();
    let st = bin().args(["run", "--weights"]).arg(&bad).output().unwrap();
    assert_eq!(st.status.code(), Some(2), "{}", text(&st.stderr));
    let err = text(&st.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("bad.toml") && err.contains("k_c"), "{err}");
}

#[test]
fn a_cmaes_winner_pushed_to_the_box_edge_is_flagged_like_a_random_searchs() {
    // A wv range far below the optimum: CMA-ES drives its samples into the box's faces, where
    // they are clamped, so its winner sits on at least one edge.
    let o = bin()
        .args([
            "sweep",
            "--strategy",
            "cmaes",
            "--candidates",
            "48",
            "--fields",
            "4",
        ])
        .args([
            "--seed",
            "2",
            "--wv-range",
            "0.5,0.6",
            "--backend",
            "cpu",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    let best = out
        .lines()
        .find(|l| l.starts_with("best:"))
        .expect("a best line");
    let value = |k: &str| -> f64 {
        let s = &best[best.find(&format!("{k} = ")).unwrap() + k.len() + 3..];
        s[..s.find([',', ')']).unwrap()].parse().unwrap()
    };
    let mut edges = 0;
    for (k, lo, hi, flag) in [
        ("wp", 0.5, 5.0, "--wp-range"),
        ("wv", 0.5, 0.6, "--wv-range"),
    ] {
        let x = value(k);
        let m = 0.02 * (hi - lo);
        let at = x <= lo + m || x >= hi - m;
        let warned = err
            .lines()
            .any(|l| l.contains(&format!("controller.{k} = ")) && l.contains(flag));
        assert_eq!(at, warned, "{k} = {x}: {err}");
        edges += usize::from(at);
    }
    assert!(edges > 0, "the search reached no edge: {best}");
}
