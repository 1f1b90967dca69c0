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
/// Runs the binary with `args`, asserts that it succeeded and returns its stdout.
pub fn ok(args: &[&str]) -> String {
    let o = swarmfield(args, &[]);
    assert!(
        o.status.success(),
        "{args:?}: {}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    text(&o.stdout)
}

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

/// A library run with its output directory, as the CLI makes one: the run's options and the
/// run directory's mode in one flat struct, so a test states only what it changes.
#[derive(Default, Clone)]
pub struct Call {
    pub out: Option<PathBuf>,
    pub resume: bool,
    pub force: bool,
    pub force_backend: bool,
    pub shard: Option<swarmfield::tune::sweep::Shard>,
    pub max_calls: Option<u64>,
    pub chunk: Option<u64>,
}

impl Call {
    pub fn control(&self) -> swarmfield::tune::exec::Control {
        swarmfield::tune::exec::Control {
            chunk: self.chunk,
            max_calls: self.max_calls,
            ..Default::default()
        }
    }

    pub fn mode(&self) -> swarmfield::output::rundir::Mode {
        swarmfield::output::rundir::Mode {
            resume: self.resume,
            force: self.force,
            force_backend: self.force_backend,
        }
    }

    pub fn sweep(
        &self,
        sc: &Scenario,
        set: &swarmfield::tune::settings::SweepSettings,
        ev: &mut dyn swarmfield::tune::evaluate::Evaluator,
        top: usize,
    ) -> swarmfield::error::Result<swarmfield::tune::sweep::SweepReport> {
        use swarmfield::output::tunedir::SweepDir;
        let opts = swarmfield::tune::sweep::SweepOptions {
            shard: self.shard,
            run: self.control(),
        };
        match &self.out {
            Some(d) => {
                let mut dir = SweepDir::new(d, self.mode(), top, Default::default());
                swarmfield::tune::sweep::sweep(sc, set, &opts, ev, &mut dir)
            }
            None => swarmfield::tune::sweep::sweep(sc, set, &opts, ev, &mut ()),
        }
    }

    pub fn search(
        &self,
        sc: &Scenario,
        set: &swarmfield::tune::settings::SweepSettings,
        st: &swarmfield::tune::search::Strategy,
        ev: &mut dyn swarmfield::tune::evaluate::Evaluator,
    ) -> swarmfield::error::Result<swarmfield::tune::search::SearchReport> {
        use swarmfield::output::tunedir::SearchDir;
        let opts = self.control();
        match &self.out {
            Some(d) => {
                let mut dir = SearchDir::new(d, self.mode(), Default::default());
                swarmfield::tune::search::search(sc, set, st, &opts, ev, &mut dir)
            }
            None => swarmfield::tune::search::search(sc, set, st, &opts, ev, &mut ()),
        }
    }

    pub fn robustness(
        &self,
        plan: &swarmfield::study::robustness::Plan,
        ev: &mut dyn swarmfield::tune::evaluate::Evaluator,
    ) -> swarmfield::error::Result<swarmfield::study::robustness::Report> {
        use swarmfield::output::robustness::RobustnessDir;
        let opts = self.control();
        match &self.out {
            Some(d) => {
                let mut dir = RobustnessDir::new(d, self.mode());
                swarmfield::study::robustness::run(plan, &opts, ev, &mut dir)
            }
            None => swarmfield::study::robustness::run(plan, &opts, ev, &mut ()),
        }
    }
}

/// `merge` with no `--objectives`.
pub fn merge(
    dirs: &[PathBuf],
    out: &Path,
    top: usize,
    force: bool,
) -> swarmfield::error::Result<swarmfield::output::merge::MergeReport> {
    swarmfield::output::merge::merge(dirs, out, top, force, &Default::default())
}
