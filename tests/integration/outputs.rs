//! Provenance of every output directory from the outside: JSON Schemas generated from the serde
//! types equal the committed `docs/schemas/` and accept the files real runs write; the resolved
//! scenario flies the same run again; trajectory thinning and the `.npy` export; `compare --out`.

use crate::support::{bin, scenario_path, text};
use std::path::Path;
use swarmfield::output::schema::{schema_text, schemas};

fn schema_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/schemas")
}

/// `SWARMFIELD_WRITE_SCHEMAS=1 cargo test --test integration schemas` rewrites them.
#[test]
fn committed_schemas_equal_the_generated_ones() {
    let write = std::env::var_os("SWARMFIELD_WRITE_SCHEMAS").is_some();
    for (name, s) in schemas() {
        let path = schema_dir().join(name);
        let want = schema_text(&s);
        if write {
            std::fs::create_dir_all(schema_dir()).unwrap();
            std::fs::write(&path, &want).unwrap();
        }
        let have = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            have == want,
            "{} is stale: regenerate with SWARMFIELD_WRITE_SCHEMAS=1 cargo test --test integration schemas",
            path.display()
        );
    }
}

fn validator(name: &str) -> jsonschema::Validator {
    let (_, s) = schemas().into_iter().find(|(n, _)| *n == name).unwrap();
    jsonschema::validator_for(&serde_json::to_value(&s).unwrap()).unwrap()
}

fn assert_valid(schema: &str, doc: &serde_json::Value, what: &str) {
    let v = validator(schema);
    let errors: Vec<String> = v.iter_errors(doc).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{what} against {schema}: {errors:?}");
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn run_ok(args: &[&str]) -> std::process::Output {
    let out = bin().args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
    out
}

#[test]
fn real_outputs_validate_against_the_schemas() {
    let dir = tempfile::tempdir().unwrap();
    let d = |s: &str| dir.path().join(s).to_str().unwrap().to_string();
    // A collision (null Reward, collided UAV outcomes) and an arrival.
    for (preset, sub) in [("apf", "run-apf"), ("iapf-optimal", "run-iapf")] {
        run_ok(&["run", "--controller", preset, "--out", &d(sub)]);
        let doc = read_json(&dir.path().join(sub).join("metrics.json"));
        assert_valid("metrics.schema.json", &doc, sub);
    }
    let out = run_ok(&["compare", "--format", "json", "--out", &d("compare")]);
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_valid("compare.schema.json", &doc, "compare");
    assert_eq!(doc, read_json(&dir.path().join("compare/compare.json")));

    run_ok(&[
        "validate",
        "--controller",
        "apf-optimal",
        "--out",
        &d("val"),
    ]);
    let doc = read_json(&dir.path().join("val/validation.json"));
    assert!(!doc["contacts"].as_array().unwrap().is_empty());
    assert_valid("validation.schema.json", &doc, "validate");

    run_ok(&[
        "validate",
        "--random-fields",
        "3",
        "--seed",
        "2",
        "-q",
        "--out",
        &d("fields"),
    ]);
    let doc = read_json(&dir.path().join("fields/validation.json"));
    assert_valid(
        "validation_fields.schema.json",
        &doc,
        "validate --random-fields",
    );

    run_ok(&[
        "sweep",
        "--candidates",
        "6",
        "--fields",
        "2",
        "--seed",
        "3",
        "--backend",
        "cpu",
        "-q",
        "--out",
        &d("sweep"),
    ]);
    let doc = read_json(&dir.path().join("sweep/sweep.json"));
    assert_valid("sweep.schema.json", &doc, "sweep");
    for strategy in ["halving", "cmaes"] {
        let out = d(strategy);
        run_ok(&[
            "sweep",
            "--strategy",
            strategy,
            "--candidates",
            "8",
            "--fields",
            "2",
            "--backend",
            "cpu",
            "-q",
            "--out",
            &out,
        ]);
        let doc = read_json(&dir.path().join(strategy).join("search.json"));
        assert_valid("search.schema.json", &doc, strategy);
        assert_eq!(doc["complete"], true, "{strategy}");
        assert!(doc["best"]["id"].is_u64(), "{strategy}: {doc}");
    }
    for sub in ["run-apf", "compare", "val", "fields", "sweep"] {
        let p = dir.path().join(sub).join("scenario.resolved.toml");
        swarmfield::Scenario::load(&p).unwrap_or_else(|e| panic!("{sub}: {e}"));
    }
    // A document of the wrong kind is refused, so the schemas do constrain.
    let metrics = read_json(&dir.path().join("run-apf/metrics.json"));
    assert!(!validator("sweep.schema.json").is_valid(&metrics));
}

#[test]
fn every_output_directory_has_a_resolved_scenario_that_flies_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a");
    let b = dir.path().join("b");
    let sc = scenario_path("fig3_pair.toml");
    run_ok(&[
        "run",
        sc.to_str().unwrap(),
        "--controller",
        "iapf-nonoptimal",
        "--out",
        a.to_str().unwrap(),
    ]);
    let resolved = a.join("scenario.resolved.toml");
    run_ok(&[
        "run",
        resolved.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(a.join("trajectory.csv")).unwrap(),
        std::fs::read(b.join("trajectory.csv")).unwrap()
    );
    let (ma, mb) = (
        read_json(&a.join("metrics.json")),
        read_json(&b.join("metrics.json")),
    );
    for key in [
        "outcome",
        "t_end_s",
        "reward",
        "control_effort_m2_s3",
        "uavs",
        "controller",
    ] {
        assert_eq!(ma[key], mb[key], "{key}");
    }
    // The resolved file of the resolved file is the same file, and stdin works too.
    assert_eq!(
        std::fs::read_to_string(&resolved).unwrap(),
        std::fs::read_to_string(b.join("scenario.resolved.toml")).unwrap()
    );
    let mut child = bin()
        .args(["run", "-", "--format", "json"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&std::fs::read(&resolved).unwrap())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let mc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(ma["reward"], mc["reward"]);
}

#[test]
fn run_thins_the_trajectory_and_writes_npy_obstacles_and_edges() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full");
    let thin = dir.path().join("thin");
    run_ok(&["run", "--out", full.to_str().unwrap()]);
    run_ok(&[
        "run",
        "--out",
        thin.to_str().unwrap(),
        "--every",
        "10",
        "--npy",
    ]);
    let rows = |p: &Path| std::fs::read_to_string(p).unwrap().lines().count() - 1;
    let (f, t) = (
        rows(&full.join("trajectory.csv")),
        rows(&thin.join("trajectory.csv")),
    );
    let states = f / 4;
    assert_eq!(t, states.div_ceil(10) * 4);
    let npy = std::fs::read(thin.join("trajectory.npy")).unwrap();
    assert_eq!(npy.len(), 128 + t * 8 * 8);
    assert_eq!(
        std::fs::read_to_string(thin.join("obstacles.csv")).unwrap(),
        "obstacle,x_m,y_m,radius_m\n1,5,5,0.5\n2,15,12,0.5\n"
    );
    // One row per edge of the paper graph (Figure 6).
    let g = swarmfield::Scenario::default_paper().graph;
    let edges = (0..g.n())
        .map(|i| g.neighbours(i).filter(|&j| j > i).count())
        .sum::<usize>();
    assert_eq!(rows(&thin.join("edges.csv")), edges);
    let e = bin()
        .args(["run", "--out"])
        .arg(&thin)
        .args(["--every", "0"])
        .output()
        .unwrap();
    assert_eq!(e.status.code(), Some(2));
    assert!(text(&e.stderr).contains("--every"), "{}", text(&e.stderr));
}

#[test]
fn compare_writes_json_csv_and_markdown_with_a_weights_row() {
    let dir = tempfile::tempdir().unwrap();
    let w = dir.path().join("w.toml");
    std::fs::write(&w, "[controller]\nwp = 4.99\nwv = 2.34\nwc = 0.5\n").unwrap();
    let out = run_ok(&[
        "compare",
        "--weights",
        w.to_str().unwrap(),
        "--format",
        "csv",
        "--out",
        dir.path().join("c").to_str().unwrap(),
    ]);
    let csv = text(&out.stdout);
    assert_eq!(csv.lines().count(), 1 + 6, "{csv}");
    assert!(csv.starts_with("controller,outcome,t_s,"), "{csv}");
    assert!(csv.contains("wp=4.99"), "{csv}");
    assert_eq!(
        csv,
        std::fs::read_to_string(dir.path().join("c/compare.csv")).unwrap()
    );
    for f in ["compare.json", "compare.md", "scenario.resolved.toml"] {
        assert!(dir.path().join("c").join(f).is_file(), "{f}");
    }
}

#[test]
fn completions_and_man_page_are_generated() {
    let out = run_ok(&["completions", "bash"]);
    assert!(text(&out.stdout).contains("swarmfield"));
    let out = run_ok(&["man"]);
    assert!(text(&out.stdout).starts_with(".ie") || text(&out.stdout).contains(".TH"));
    let dir = tempfile::tempdir().unwrap();
    run_ok(&["man", "--out", dir.path().to_str().unwrap()]);
    assert!(dir.path().join("swarmfield-sweep.1").is_file());
    // Every page says what the exit codes mean and shows command lines that run.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let p = e.unwrap().path();
        let page = std::fs::read_to_string(&p).unwrap();
        let name = p.display().to_string();
        assert!(
            page.contains(".SH \"EXIT STATUS\"") && page.contains("130"),
            "{name}"
        );
        assert!(page.contains(".SH EXAMPLES\n.TP\n"), "{name}");
        assert!(page.contains(".B swarmfield"), "{name}");
    }
    let sweep = std::fs::read_to_string(dir.path().join("swarmfield-sweep.1")).unwrap();
    assert!(
        sweep.contains("\\-\\-resume"),
        "the sweep page shows --resume"
    );
}

/// A 6-UAV hexagon of circumradius `r` (m) flying 30 m east past two obstacles 6 m apart.
fn hexagon_through_a_gap(r: f64) -> swarmfield::Scenario {
    let mut t = String::from("name = \"hexagon\"\n");
    for k in 0..6 {
        let a = (60.0 * k as f64).to_radians();
        let (x, y) = (r * a.cos(), r * a.sin());
        t += &format!(
            "[[uav]]\nstart = [{x}, {y}]\ntarget = [{}, {y}]\nvelocity = [1.0, 0.0]\n",
            30.0 + x
        );
    }
    t += "[[obstacle]]\ncenter = [15.0, 3.0]\n[[obstacle]]\ncenter = [15.0, -3.0]\n";
    swarmfield::Scenario::from_toml(&t, "hexagon.toml").unwrap()
}

#[test]
fn a_limit_cycle_between_close_obstacles_is_oscillating_and_a_standstill_is_not() {
    use swarmfield::study::{fly_summary, oscillation::oscillating_uavs};
    // 2 m between neighbours: the formation swings in the gap until the timeout.
    let swinging = hexagon_through_a_gap(2.0);
    let s = fly_summary(&swinging).unwrap();
    assert!(!s.success());
    assert!(
        !oscillating_uavs(&swinging, &s).unwrap().is_empty(),
        "{:?}",
        s.outcome
    );
    // 1 m between neighbours: trapped standing in front of the gap.
    let standing = hexagon_through_a_gap(1.0);
    let s = fly_summary(&standing).unwrap();
    assert_eq!(s.outcome, swarmfield::sim::Outcome::Trapped);
    assert!(oscillating_uavs(&standing, &s).unwrap().is_empty());
    // An arrival never oscillates.
    let paper = swarmfield::Scenario::default_paper();
    let s = fly_summary(&paper).unwrap();
    assert!(oscillating_uavs(&paper, &s).unwrap().is_empty());
}

#[test]
fn random_fields_follow_an_east_bound_mission() {
    use swarmfield::scenario::fields::generate;
    let east = hexagon_through_a_gap(1.0);
    assert!(east.random_field.is_none());
    let spec = east.field_spec();
    let (s, t) = (east.starts(), east.targets());
    for k in 0..20 {
        let f = generate(&spec, 7, k, &s, &t).unwrap();
        for c in &f.centers {
            assert!(c[0] >= -5.0 && c[0] <= 35.0 && c[1].abs() <= 5.0, "{c:?}");
        }
        // Obstacle 1 is on the path (the y = 0 line here).
        assert!(f.centers[0][1].abs() <= spec.on_path_distance + 1e-9);
    }
    // The paper's diagonal box given to the same mission is far from its path: a warning.
    let mut toml = super_toml_of(&east);
    toml += "[random_field]\nvariant = \"default\"\n";
    let sc = swarmfield::Scenario::from_toml(&toml, "east.toml").unwrap();
    assert!(
        sc.warnings
            .iter()
            .any(|w| w.contains("random_field") && w.contains("miss the path")),
        "{:?}",
        sc.warnings
    );
    // The paper scenario keeps its fields: its block names the default box.
    let paper = swarmfield::Scenario::default_paper();
    assert_eq!(
        paper.field_spec(),
        swarmfield::scenario::FieldSpec::standard()
    );
    assert!(paper.warnings.is_empty(), "{:?}", paper.warnings);
}

/// The scenario's resolved TOML without its `[random_field]` block.
fn super_toml_of(sc: &swarmfield::Scenario) -> String {
    let text = swarmfield::scenario::resolved::resolved_toml(sc);
    text[..text.find("[random_field]").unwrap()].to_string()
}

#[test]
fn compare_with_a_tuned_file_keeps_the_table_aligned_and_names_its_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    let w = dir.path().join("best.toml");
    std::fs::write(
        &w,
        "[controller]\nwp = 4.964489488505743\nwv = 0.5859883975981919\nwc = 0.5\n\n[params]\nd0 = 5.25\n",
    )
    .unwrap();
    let out = text(&run_ok(&["compare", "--weights", w.to_str().unwrap()]).stdout);
    let lines: Vec<&str> = out.lines().collect();
    let head = lines
        .iter()
        .position(|l| l.starts_with("controller"))
        .unwrap();
    let col = lines[head].find("outcome").unwrap();
    let rows: Vec<&&str> = lines[head + 1..]
        .iter()
        .take_while(|l| !l.starts_with('('))
        .collect();
    assert!(rows.len() >= 6, "{out}");
    for r in &rows {
        // Every row's outcome starts under the header's, after a space.
        assert_eq!(&r[col - 1..col], " ", "{out}");
        assert_ne!(&r[col..col + 1], " ", "{out}");
    }
    assert!(out.contains("params.d0 = 5.25 (scenario: 5)"), "{out}");
}
