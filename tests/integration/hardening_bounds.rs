//! Whatever a scenario file says, the loader returns a checked scenario or one error line, and
//! a scenario it accepts never ends in a numeric fault (docs/model.md 4, "Validation limits").

use swarmfield::sim::{NoObserver, Outcome};
use swarmfield::study::fly;
use swarmfield::Scenario;

const BASE: &str = include_str!("../../scenarios/paper_known.toml");

/// The values that break naive range checks: zeros of both signs, denormal-scale, huge,
/// negative and non-finite.
const EXTREMES: [&str; 8] = [
    "0.0", "-0.0", "1e-300", "1e300", "-1.0", "nan", "inf", "-inf",
];

/// Numeric keys of the blocks that are not setting keys (or whose setting names are not file
/// keys), added to the base file one at a time; the `[params]` and `[controller]` keys come from
/// [`SettingKey::all`], so a new parameter is mutated without editing this list.
const OTHER_KEYS: [(&str, &[&str]); 6] = [
    ("sim", &["dt", "t_max", "arrival_tolerance", "trap_window"]),
    (
        "random_field",
        &[
            "radius",
            "min_clearance",
            "min_separation",
            "on_path_distance",
            "count",
            "max_tries",
        ],
    ),
    (
        "disturbance.sensing",
        &[
            "position_sigma",
            "velocity_sigma",
            "range_sigma",
            "bearing_sigma",
            "detection_probability",
        ],
    ),
    ("disturbance.comm", &["loss", "delay_steps"]),
    ("disturbance.wind", &["gust_sigma", "gust_time_constant"]),
    ("disturbance.actuation", &["noise"]),
];

/// Every `(block, key)` the mutations add.
fn keys() -> Vec<(String, String)> {
    use swarmfield::scenario::SettingKey;
    let mut v: Vec<(String, String)> = SettingKey::all()
        .into_iter()
        .filter(|k| !matches!(k, SettingKey::Disturbance(_)))
        .map(|k| (k.block().to_string(), k.field().to_string()))
        .collect();
    for (block, ks) in OTHER_KEYS {
        v.extend(ks.iter().map(|k| (block.to_string(), k.to_string())));
    }
    v
}

/// Loads `text`; an accepted scenario flies a few hundred steps at both precisions without a
/// numeric fault, a rejected one gives one line.
fn check(text: &str, what: &str) {
    match Scenario::from_toml(text, "fuzz.toml") {
        Err(e) => {
            let line = e.to_string();
            assert!(
                !line.contains('\n'),
                "{what}: error is not one line: {line}"
            );
            assert!(line.starts_with("fuzz.toml: "), "{what}: {line}");
        }
        Ok(mut sc) => {
            sc.sim.t_max = sc.sim.t_max.min(200.0 * sc.sim.dt);
            let s = fly::<f64, _>(&sc, &mut NoObserver);
            assert_ne!(
                s.outcome,
                Outcome::NumericFault,
                "{what}: {:?}",
                s.numeric_fault
            );
            assert!(
                s.control_effort.is_finite(),
                "{what}: effort {}",
                s.control_effort
            );
            let s = fly::<f32, _>(&sc, &mut NoObserver);
            assert_ne!(
                s.outcome,
                Outcome::NumericFault,
                "{what} (f32): {:?}",
                s.numeric_fault
            );
        }
    }
}

/// Every number of `line` (`key = 1.0` or `key = [1.0, 2.0]`) replaced in turn by `x`.
fn mutations(line: &str, x: &str) -> Vec<String> {
    let Some((key, value)) = line.split_once(" = ") else {
        return Vec::new();
    };
    let v = value.trim();
    if let Some(inner) = v.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
        let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
        if parts.iter().any(|p| p.parse::<f64>().is_err()) {
            return Vec::new();
        }
        (0..parts.len())
            .map(|i| {
                let mut q: Vec<&str> = parts.clone();
                q[i] = x;
                format!("{key} = [{}]", q.join(", "))
            })
            .collect()
    } else if v.parse::<f64>().is_ok() {
        vec![format!("{key} = {x}")]
    } else {
        Vec::new()
    }
}

/// The mutated scenario texts, each with a description: every number of the base replaced by
/// each extreme, every line deleted, every key line duplicated, every settings key added with
/// each extreme.
fn mutated_cases() -> Vec<(String, String)> {
    let lines: Vec<&str> = BASE.lines().collect();
    let with_line = |i: usize, new: &str| {
        let mut l: Vec<&str> = lines.clone();
        l[i] = new;
        l.join("\n")
    };
    let mut cases = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        for x in EXTREMES {
            for m in mutations(line, x) {
                cases.push((with_line(i, &m), format!("line {}: {m}", i + 1)));
            }
        }
        let mut deleted = lines.clone();
        deleted.remove(i);
        cases.push((deleted.join("\n"), format!("line {} deleted", i + 1)));
        if line.contains(" = ") {
            let mut dup = lines.clone();
            dup.insert(i, line);
            cases.push((dup.join("\n"), format!("line {} duplicated", i + 1)));
        }
    }
    for (block, key) in keys() {
        for x in EXTREMES {
            // A block the base lacks is appended; one it has gets the key at its end.
            let text = if BASE.contains(&format!("[{block}]\n")) {
                BASE.replace(
                    &format!("[{block}]\n"),
                    &format!("[{block}]\n{key} = {x}\n"),
                )
            } else {
                format!("{BASE}\n[{block}]\n{key} = {x}\n")
            };
            cases.push((text, format!("{block}.{key} = {x}")));
        }
    }
    cases
}

#[test]
fn mutated_scenario_files_load_or_fail_in_one_line_and_never_fault() {
    let cases = mutated_cases();
    assert!(cases.len() > 400, "only {} mutations", cases.len());
    for (text, what) in &cases {
        check(text, what);
    }
}

/// What one run of the binary did: exit code (None when killed by a signal), its stderr, peak
/// resident memory and wall time.
#[cfg(target_os = "linux")]
struct Run {
    code: Option<i32>,
    stderr: String,
    peak_rss_kib: i64,
    wall: std::time::Duration,
}

/// Runs the binary with `args`, stdin closed and stderr to a file (so a chatty child cannot
/// block on a full pipe), killing it after `limit`; the peak memory is the child's own
/// (`wait4`), not that of every child this test process ever had.
#[cfg(target_os = "linux")]
fn run_bounded(args: &[&str], dir: &std::path::Path, limit: std::time::Duration) -> Run {
    use std::process::Stdio;
    use std::time::Instant;
    let err_path = dir.join("stderr.txt");
    let err = std::fs::File::create(&err_path).unwrap();
    let t0 = Instant::now();
    // Reaped below by wait4 (which also gives its rusage), not by Child::wait.
    #[allow(clippy::zombie_processes)]
    let child = crate::support::bin()
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(err)
        .spawn()
        .expect("spawn swarmfield");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 fills it for the child we spawned and own.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        let r = unsafe { libc::wait4(pid, &mut status, libc::WNOHANG, &mut usage) };
        assert!(r >= 0, "wait4 failed for {args:?}");
        if r == pid {
            break;
        }
        if t0.elapsed() > limit {
            unsafe { libc::kill(pid, libc::SIGKILL) };
            unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
            panic!("{args:?} still running after {limit:?}: a hang");
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    Run {
        code,
        stderr: crate::support::read_text(&err_path),
        peak_rss_kib: usage.ru_maxrss,
        wall: t0.elapsed(),
    }
}

/// The binary on a sample of the same mutated files, through the three commands that fly
/// them: each run ends by itself within the wall-time bound, under the memory bound, exits 0
/// or 2 (never a signal, a panic's 101 or an abort), and a rejection is exactly one line.
#[cfg(target_os = "linux")]
#[test]
fn the_binary_on_mutated_files_exits_0_or_2_within_time_and_memory_bounds() {
    const WALL: std::time::Duration = std::time::Duration::from_secs(60);
    const PEAK_RSS_KIB: i64 = 512 * 1024;
    let dir = tempfile::tempdir().unwrap();
    let cases = mutated_cases();
    // Every 5th case: all mutation kinds are represented and the run stays a few seconds.
    let sample: Vec<&(String, String)> = cases.iter().step_by(5).collect();
    assert!(sample.len() > 80, "only {} cases", sample.len());
    let (mut accepted, mut rejected) = (0, 0);
    for (text, what) in sample {
        let file = dir.path().join("case.toml");
        std::fs::write(&file, text).unwrap();
        let file = file.to_str().unwrap();
        for cmd in [
            &["run", file][..],
            &["validate", file],
            &[
                "sweep",
                file,
                "--candidates",
                "2",
                "--fields",
                "1",
                "--backend",
                "cpu",
            ],
        ] {
            let r = run_bounded(cmd, dir.path(), WALL);
            let ctx = format!("{what}, {}: {}", cmd[0], r.stderr);
            assert!(!r.stderr.contains("panicked"), "{ctx}");
            assert!(
                r.peak_rss_kib < PEAK_RSS_KIB,
                "{ctx}: {} KiB",
                r.peak_rss_kib
            );
            assert!(r.wall < WALL, "{ctx}");
            match r.code {
                Some(0) => accepted += 1,
                Some(2) => {
                    let lines: Vec<&str> = r.stderr.lines().filter(|l| !l.is_empty()).collect();
                    let errors = lines.iter().filter(|l| l.starts_with("error: ")).count();
                    assert_eq!(errors, 1, "{ctx}");
                    assert!(lines.last().unwrap().starts_with("error: "), "{ctx}");
                    rejected += 1;
                }
                other => panic!("{ctx}: exit {other:?}"),
            }
        }
    }
    // The sample exercises both sides of the loader.
    assert!(
        accepted > 0 && rejected > 0,
        "{accepted} accepted, {rejected} rejected"
    );
}

#[test]
fn a_scenario_at_every_upper_limit_flies_without_numeric_fault() {
    // The largest gains, exponents, speeds and coordinates the limits allow, the UAVs far from
    // their targets and next to an obstacle, both precisions.
    let text = r#"
        [sim]
        dt = 0.05
        t_max = 10.0
        arrival_tolerance = 1e-6
        [params]
        mass = 1e-3
        k = 1e3
        alpha = 1e6
        alpha_v = 1e6
        m = 1e12
        k_c = 1e12
        beta = 1e3
        d_eps = 1e-6
        p0 = 1e6
        mu = 3.1
        a_cap = 1e9
        vmax = 1e3
        d0 = 1e6
        detection_radius = 1e6
        [controller]
        wp = 1e3
        wv = 1e3
        wc = 1e-3
        kappa_t = 1e3
        [[uav]]
        start = [-1e6, -1e6]
        velocity = [1e3, -1e3]
        target = [1e6, 1e6]
        [[uav]]
        start = [-1e6, -999999.8]
        velocity = [-1e3, 1e3]
        target = [-1e6, 1e6]
        [[obstacle]]
        center = [-999999.0, -1e6]
        radius = 0.5
    "#;
    let sc = Scenario::from_toml(text, "limits").unwrap();
    for p in swarmfield::Preset::ALL {
        let sc = sc.clone().with_preset(p);
        let s = fly::<f64, _>(&sc, &mut NoObserver);
        assert_ne!(
            s.outcome,
            Outcome::NumericFault,
            "{p}: {:?}",
            s.numeric_fault
        );
        assert!(s.control_effort.is_finite(), "{p}: {}", s.control_effort);
        assert!(s.formation_error_integral.is_finite(), "{p}");
        let s = fly::<f32, _>(&sc, &mut NoObserver);
        assert_ne!(
            s.outcome,
            Outcome::NumericFault,
            "{p} (f32): {:?}",
            s.numeric_fault
        );
    }
}
