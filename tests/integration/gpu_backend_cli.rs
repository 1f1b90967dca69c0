//! Backend selection from the command line, with adapters hidden from wgpu (WGPU_BACKEND set
//! to a backend this platform does not have), so these run on every machine.
//! `devices --backend` (and `--probe`, which flies episodes on the chosen backend) and
//! `consistency` go through the same selection as `sweep`, whose own assertions are in
//! `sweep_cli.rs`.

use crate::support::{swarmfield, text, NO_ADAPTERS};

#[test]
fn backend_gpu_without_adapter_exits_2_listing_what_was_found() {
    let o = swarmfield(
        &["devices", "--backend", "gpu"],
        &[("WGPU_BACKEND", NO_ADAPTERS)],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(
        err.contains("--backend gpu") && err.contains("adapters seen: none"),
        "{err}"
    );
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error:")).count(),
        1,
        "one error line: {err}"
    );
    // The environment default behaves like the flag.
    let o = swarmfield(
        &["devices"],
        &[("WGPU_BACKEND", NO_ADAPTERS), ("SWARMFIELD_BACKEND", "gpu")],
    );
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn backend_auto_without_adapter_falls_back_to_cpu_with_one_line() {
    let o = swarmfield(
        &["devices", "--backend", "auto", "--probe"],
        &[("WGPU_BACKEND", NO_ADAPTERS)],
    );
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    assert_eq!(o.status.code(), Some(0), "stderr: {err}");
    let notes: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("falling back to the CPU"))
        .collect();
    assert_eq!(notes.len(), 1, "exactly one fallback line: {err}");
    assert!(out.contains("--backend auto: cpu"), "{out}");
    // CPU results: the optimal weights arrive on field 0 (docs/model.md 5: 100 % on default fields).
    let probe = out
        .lines()
        .find(|l| l.starts_with("probe:"))
        .expect("probe line");
    assert!(
        probe.contains("4 episodes") && probe.contains("arrived"),
        "{probe}"
    );
    // JSON says the same.
    let o = swarmfield(
        &["devices", "--probe", "--format", "json"],
        &[("WGPU_BACKEND", NO_ADAPTERS)],
    );
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(doc["selected"].as_str().unwrap().starts_with("cpu"));
    assert!(doc["fallback"].as_str().unwrap().contains("falling back"));
    assert_eq!(doc["probe"]["outcomes"][0], "arrived");
}

#[test]
fn backend_cpu_is_used_without_probing_adapters() {
    let o = swarmfield(
        &["devices", "--backend", "cpu"],
        &[("WGPU_BACKEND", NO_ADAPTERS)],
    );
    assert_eq!(o.status.code(), Some(0));
    assert!(text(&o.stdout).contains("--backend cpu: cpu"));
    assert!(!text(&o.stderr).contains("falling back"));
}

#[test]
fn bad_backend_env_value_is_a_usage_error() {
    let o = swarmfield(&["devices"], &[("SWARMFIELD_BACKEND", "tpu")]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("SWARMFIELD_BACKEND") && err.contains("auto, gpu, cpu"),
        "{err}"
    );
}

#[test]
fn consistency_without_adapter_exits_2() {
    let o = swarmfield(
        &["consistency", "--candidates", "2", "--fields", "1"],
        &[("WGPU_BACKEND", NO_ADAPTERS)],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("consistency needs a GPU adapter"));
}

#[test]
fn unknown_adapter_name_exits_2_listing_adapters() {
    // With adapters visible (if any), a filter that matches none lists them all.
    let o = swarmfield(
        &[
            "devices",
            "--backend",
            "auto",
            "--adapter",
            "no-such-adapter-xyz",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("\"no-such-adapter-xyz\" matches no adapter") && err.contains("found:"),
        "{err}"
    );
}
