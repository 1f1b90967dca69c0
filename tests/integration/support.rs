//! Helpers that several integration tests share: the binary, the shipped scenarios and reading
//! files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use swarmfield::Scenario;

/// A `WGPU_BACKEND` value naming a backend that has no adapters on this platform: with it wgpu
/// sees no adapter, so adapter-less behaviour is tested on every machine.
pub const NO_ADAPTERS: &str = if cfg!(target_os = "macos") {
    "dx12"
} else {
    "metal"
};

/// The swarmfield binary, without the caller's `SWARMFIELD_BACKEND`, so that each test chooses
/// the backend itself.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_swarmfield"));
    c.env_remove("SWARMFIELD_BACKEND");
    c
}

/// Runs the binary with `args` and the extra environment variables `env`.
pub fn swarmfield(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = bin();
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run swarmfield")
}

/// A captured stdout or stderr as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The path of `scenarios/NAME`.
pub fn scenario_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// Loads `scenarios/NAME`.
pub fn load_scenario(name: &str) -> Scenario {
    let p = scenario_path(name);
    Scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Reads a text file; a failure names the file.
pub fn read_text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}
