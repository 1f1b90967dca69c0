//! `swarmfield robustness`: the files and their documented columns, bad `--vary` input, resume
//! and determinism (thread count, backend, chunking), on small grids so the suite stays quick.

use crate::support::Call;
use crate::support::{bin, text, NO_ADAPTERS};
use std::path::Path;
use swarmfield::output::schema::schemas;
use swarmfield::scenario::{Preset, Scenario};
use swarmfield::study::robustness::{self, Axis, Controller, Grid, Plan};
use swarmfield::tune::cpu::CpuEvaluator;

/// The columns docs/robustness.md documents in its `robustness.csv` table, after the varied
/// settings: every backticked column name in the table's first column, in order.
fn documented_columns() -> Vec<String> {
    let doc = read(&Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/robustness.md"));
    let table = doc
        .split("| column | meaning |")
        .nth(1)
        .expect("docs/robustness.md has the column table");
    let mut cols = Vec::new();
    for line in table.lines().skip(2).take_while(|l| l.starts_with('|')) {
        let first = line.split('|').nth(1).unwrap_or_default();
        // The varied settings' row names a flag (`--vary`), not a column.
        cols.extend(
            first
                .split('`')
                .skip(1)
                .step_by(2)
                .filter(|c| !c.starts_with("--"))
                .map(str::to_string),
        );
    }
    let lead: Vec<&str> = cols.iter().take(2).map(String::as_str).collect();
    assert_eq!(
        lead,
        ["cell", "controller"],
        "the table starts with the lead columns"
    );
    cols.split_off(2)
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin()
        .args(args)
        .env("WGPU_BACKEND", NO_ADAPTERS)
        .output()
        .expect("run swarmfield");
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_small_grid_writes_every_file_with_the_documented_columns() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("r");
    let o = out.to_str().unwrap();
    let (code, stdout, err) = run(&[
        "robustness",
        "--controller",
        "iapf-optimal",
        "--controller",
        "iapf-nonoptimal",
        "--vary",
        "params.k_c=0.5,2",
        "--vary",
        "controller.kappa_t=0.5",
        "--fields",
        "3",
        "--seed",
        "5",
        "--out",
        o,
        "-q",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("throughput:"), "{stdout}");
    for f in [
        "robustness.csv",
        "robustness.json",
        "fields.json",
        "scenario.resolved.toml",
        "robustness_params_k_c.svg",
        "robustness_params_k_c.png",
        "robustness_controller_kappa_t.svg",
        "robustness_controller_kappa_t.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = read(&out.join("robustness.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut want = vec!["cell", "controller", "params.k_c", "controller.kappa_t"];
    let documented = documented_columns();
    want.extend(documented.iter().map(String::as_str));
    assert_eq!(header, want);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 2 controllers x 2 x 1 levels, controller-major, the first --vary slowest.
    assert_eq!(rows.len(), 4);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (c, k) = (col("controller"), col("params.k_c"));
    let got: Vec<(&str, &str)> = rows.iter().map(|r| (r[c], r[k])).collect();
    assert_eq!(
        got,
        [
            ("iapf-optimal", "0.5"),
            ("iapf-optimal", "2"),
            ("iapf-nonoptimal", "0.5"),
            ("iapf-nonoptimal", "2"),
        ]
    );
    for r in &rows {
        assert_eq!(r.len(), header.len());
        let n: u64 = r[col("episodes")].parse().unwrap();
        let parts: u64 = ["arrived", "collided", "timeout", "trapped", "numeric_fault"]
            .iter()
            .map(|h| r[col(h)].parse::<u64>().unwrap())
            .sum();
        assert_eq!((n, parts), (3, 3));
        let f = |h: &str| r[col(h)].parse::<f64>().unwrap();
        for rate in ["success", "collision", "timeout"] {
            let (p, lo, hi) = (
                f(&format!("{rate}_rate")),
                f(&format!("{rate}_lo")),
                f(&format!("{rate}_hi")),
            );
            assert!(
                0.0 <= lo && lo <= p && p <= hi && hi <= 1.0,
                "{rate}: {r:?}"
            );
            // Three episodes never pin the rate down.
            assert!(hi - lo > 0.3, "{rate}: {r:?}");
        }
    }
    let doc: serde_json::Value = serde_json::from_str(&read(&out.join("robustness.json"))).unwrap();
    let (_, schema) = schemas()
        .into_iter()
        .find(|(n, _)| *n == "robustness.schema.json")
        .expect("a robustness schema");
    let v = jsonschema::validator_for(&serde_json::to_value(&schema).unwrap()).unwrap();
    let errors: Vec<String> = v.iter_errors(&doc).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(doc["version"], 1);
    assert_eq!(doc["complete"], true);
    assert_eq!(doc["cells"].as_array().unwrap().len(), 4);
    let cell = &doc["cells"][3];
    assert_eq!(cell["controller"], "iapf-nonoptimal");
    assert_eq!(cell["settings"]["params.k_c"], 2.0);
    assert!(cell["success"]["ci95"].as_array().unwrap().len() == 2);
    assert_eq!(doc["plan"]["settings"][0]["key"], "params.k_c");
}

/// Asserts one `error:` line naming `mentions`, and exit 2.
fn assert_usage(args: &[&str], mentions: &str) {
    let (code, _, err) = run(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr:\n{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("note:")).collect();
    assert_eq!(lines.len(), 1, "{args:?}: not one line: {err}");
    assert!(
        lines[0].starts_with("error:") && lines[0].contains(mentions),
        "{args:?}: `{}` does not mention `{mentions}`",
        lines[0]
    );
}

#[test]
fn bad_vary_input_is_one_line_and_exit_2() {
    let t = tempfile::tempdir().unwrap();
    let o = t.path().join("bad");
    let o = o.to_str().unwrap();
    let base = |vary: &'static str| -> Vec<String> {
        ["robustness", "--fields", "1", "--out", o, "--vary", vary]
            .iter()
            .map(|s| s.to_string())
            .collect()
    };
    let check = |vary: &'static str, mentions: &str| {
        let a = base(vary);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        assert_usage(&a, mentions);
    };
    check("params.nope=1,2", "params.nope");
    check("params.k_c=", "params.k_c");
    check("params.k_c", "KEY=v1,v2");
    check("params.k_c=1,x", "`x` is not a number");
    check("params.k_c=1,inf", "not a finite number");
    check("params.d0=1,-1", "params.d0=-1");
    check("disturbance.seed=1,2", "disturbance.seed");
    check("comm.loss=0,1.5", "comm.loss=1.5");
    check("sensing.position_sigma=-0.1", "sensing.position_sigma");
    check("comm.delay_steps=0.5", "comm.delay_steps");
    // clap's own message for a missing flag names it (usage lines follow).
    let (code, _, err) = run(&["robustness", "--out", o]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.starts_with("error:") && err.contains("required") && err.contains("--vary"),
        "{err}"
    );
    assert_usage(
        &[
            "robustness",
            "--vary",
            "params.k_c=1",
            "--vary",
            "params.k_c=2",
            "--out",
            o,
        ],
        "twice",
    );
    // Nothing disturbed: every repeat would fly the same episode.
    assert_usage(
        &[
            "robustness",
            "--vary",
            "params.k_c=1",
            "--repeats",
            "2",
            "--out",
            o,
        ],
        "--repeats",
    );
    assert_usage(
        &[
            "robustness",
            "--vary",
            "params.k_c=1",
            "--repeats",
            "0",
            "--out",
            o,
        ],
        "--repeats",
    );
}

fn plan(fields: u64) -> Plan {
    let sc = Scenario::default_paper();
    Plan {
        controllers: [Preset::IapfOptimal, Preset::ApfOptimal]
            .iter()
            .map(|&p| Controller {
                label: p.name().into(),
                scenario: sc.clone().with_preset(p),
            })
            .collect(),
        grid: Grid {
            axes: vec![
                Axis::parse("params.k_c=0.5,1,2").unwrap(),
                Axis::parse("params.d0=4,5").unwrap(),
            ],
        },
        fields,
        field_spec: sc.field_spec(),
        repeats: 1,
        seed: 3,
    }
}

fn study(p: &Plan, dir: &Path, threads: usize, opts: Call) -> robustness::Report {
    let mut ev = CpuEvaluator::new(Some(threads)).unwrap();
    let opts = Call {
        out: Some(dir.to_path_buf()),
        ..opts
    };
    opts.robustness(p, &mut ev).unwrap()
}

#[test]
fn a_resumed_study_writes_the_same_csv_as_an_uninterrupted_one() {
    let t = tempfile::tempdir().unwrap();
    let p = plan(3);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let full = study(&p, &a, 2, Call::default());
    assert!(full.complete);
    assert_eq!(full.cells.len(), 12);
    let part = study(
        &p,
        &b,
        1,
        Call {
            max_calls: Some(3),
            chunk: Some(2),
            ..Default::default()
        },
    );
    assert!(!part.complete);
    assert_eq!(part.cells.len(), 6, "three calls of two cells");
    // A run killed mid-write leaves a torn last line; resume cuts it.
    let csv = b.join("robustness.csv");
    let mut text = read(&csv);
    text.push_str("6,iapf-opt");
    std::fs::write(&csv, text).unwrap();
    let rest = study(
        &p,
        &b,
        2,
        Call {
            resume: true,
            ..Default::default()
        },
    );
    assert!(rest.complete);
    assert_eq!(rest.episodes_run, 6 * 3);
    assert_eq!(read(&a.join("robustness.csv")), read(&csv));
    assert_eq!(rest.cells, full.cells);
    let doc: serde_json::Value = serde_json::from_str(&read(&b.join("robustness.json"))).unwrap();
    assert_eq!(doc["cells"].as_array().unwrap().len(), 12);

    // Another plan is refused, naming what differs; a study is not overwritten silently.
    let mut other = plan(3);
    other.seed = 4;
    let mut ev = CpuEvaluator::new(Some(1)).unwrap();
    let resume = Call {
        out: Some(b.clone()),
        resume: true,
        ..Default::default()
    };
    let e = resume.robustness(&other, &mut ev).unwrap_err().to_string();
    assert!(e.contains("seed"), "{e}");
    let fresh = Call {
        out: Some(b.clone()),
        ..Default::default()
    };
    let e = fresh.robustness(&p, &mut ev).unwrap_err().to_string();
    assert!(e.contains("--resume"), "{e}");
}

#[test]
fn rows_do_not_depend_on_threads_chunking_or_the_cpu_path() {
    let t = tempfile::tempdir().unwrap();
    let p = plan(2);
    let one = t.path().join("one");
    study(&p, &one, 1, Call::default());
    let two = t.path().join("two");
    study(
        &p,
        &two,
        2,
        Call {
            chunk: Some(1),
            ..Default::default()
        },
    );
    let csv = read(&one.join("robustness.csv"));
    assert_eq!(csv, read(&two.join("robustness.csv")));
    // The scalar path through the binary, and the scenario's own obstacles with --fields 0.
    let scalar = t.path().join("scalar");
    let s = scalar.to_str().unwrap();
    let args = [
        "robustness",
        "--controller",
        "iapf-optimal",
        "--controller",
        "apf-optimal",
        "--vary",
        "params.k_c=0.5,1,2",
        "--vary",
        "params.d0=4,5",
        "--fields",
        "2",
        "--seed",
        "3",
        "--backend",
        "cpu-scalar",
        "--threads",
        "2",
        "-q",
        "--out",
        s,
    ];
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    assert_eq!(csv, read(&scalar.join("robustness.csv")));
    let own = t.path().join("own");
    let (code, _, err) = run(&[
        "robustness",
        "--controller",
        "apf",
        "--vary",
        "params.k_c=1",
        "--fields",
        "0",
        "-q",
        "--out",
        own.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    // The paper's apf collides on its own obstacles (README), every time.
    let row = read(&own.join("robustness.csv"));
    let row: Vec<&str> = row.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((row[3], row[5]), ("1", "1"), "{row:?}");
}

#[test]
fn repeats_fly_each_cell_with_noise_seeds_seed_plus_r() {
    let t = tempfile::tempdir().unwrap();
    let sc = Scenario::default_paper();
    let p = Plan {
        controllers: vec![Controller {
            label: "iapf-optimal".into(),
            scenario: sc.clone(),
        }],
        grid: Grid {
            axes: vec![Axis::parse("sensing.position_sigma=0,0.1").unwrap()],
        },
        fields: 2,
        field_spec: sc.field_spec(),
        repeats: 3,
        seed: 10,
    };
    let key = p.seed_key().expect("a disturbance is varied");
    assert_eq!(key.name(), "disturbance.seed");
    let (_, cands) = p.candidates(1);
    let seeds: Vec<f64> = cands
        .iter()
        .map(|c| c.settings.iter().find(|(k, _)| *k == key).unwrap().1)
        .collect();
    assert_eq!(seeds, [10.0, 11.0, 12.0]);
    let r = study(&p, &t.path().join("rep"), 2, Call::default());
    assert!(r.complete);
    assert!(r.cells.iter().all(|c| c.episodes == 6));
    // Undisturbed, the seed is left out, so the cells fly on any backend.
    assert_eq!(plan(1).seed_key(), None);
}
