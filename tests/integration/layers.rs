//! The layer rules of the tree (README, "Layers"), read from the sources: the tuner, the
//! studies, the physics and the simulation return data, and only `output` writes files. A
//! `use` of a layer above, or a file write outside `output`, fails here naming the file and
//! line.

use std::path::{Path, PathBuf};

fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The code of a source file without its comments and without its `#[cfg(test)]` module (tests
/// may write scratch files), line by line with 1-based numbers.
fn code_lines(p: &Path) -> Vec<(usize, String)> {
    let text = std::fs::read_to_string(p).unwrap();
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let code = line.split("//").next().unwrap_or("");
        out.push((i + 1, code.to_string()));
    }
    out
}

fn src(layer: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("src")
        .join(layer)
}

/// Every line of `layer` that names one of `forbidden`.
fn violations(layer: &str, forbidden: &[&str]) -> Vec<String> {
    let mut bad = Vec::new();
    for p in sources(&src(layer)) {
        for (n, code) in code_lines(&p) {
            for f in forbidden {
                if code.contains(f) {
                    bad.push(format!("{}:{n}: {f}", p.display()));
                }
            }
        }
    }
    bad
}

/// What writes or removes a file.
const WRITES: &[&str] = &[
    "fs::write",
    "File::create",
    ".write(true)",
    ".append(true)",
    ".create(true)",
    "fs::rename",
    "fs::remove_file",
    "create_dir",
];

#[test]
fn the_tuner_uses_no_layer_above_it_and_touches_no_file() {
    let mut forbidden = vec![
        "crate::output",
        "crate::report",
        "crate::physics",
        "crate::study",
        "std::fs",
    ];
    forbidden.extend(WRITES);
    let bad = violations("tune", &forbidden);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn studies_physics_and_simulation_return_data() {
    let mut bad = Vec::new();
    let mut study = vec!["crate::output", "crate::report", "std::fs"];
    study.extend(WRITES);
    bad.extend(violations("study", &study));
    let mut physics = vec![
        "crate::output",
        "crate::report",
        "crate::tune",
        "crate::study",
    ];
    physics.extend(WRITES);
    bad.extend(violations("physics", &physics));
    for layer in ["sim", "model", "control", "real"] {
        let mut below = vec![
            "crate::output",
            "crate::report",
            "crate::tune",
            "crate::study",
            "crate::physics",
        ];
        below.extend(WRITES);
        bad.extend(violations(layer, &below));
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn only_the_output_layer_writes_files() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut bad = Vec::new();
    for dir in [root.join("src"), root.join("python/src")] {
        for p in sources(&dir) {
            if p.starts_with(root.join("src/output")) {
                continue;
            }
            for (n, code) in code_lines(&p) {
                for f in WRITES {
                    if code.contains(f) {
                        bad.push(format!("{}:{n}: {f}", p.display()));
                    }
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn the_shared_model_checks_leave_params_and_disturbance_independent() {
    let d = src("model").join("disturbance.rs");
    for (n, code) in code_lines(&d) {
        assert!(
            !code.contains("params::") && !code.contains("crate::model::Params"),
            "{}:{n} imports params",
            d.display()
        );
    }
}
