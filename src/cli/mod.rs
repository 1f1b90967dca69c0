//! Command-line interface: one file per subcommand. Typed errors become one line on stderr and
//! exit code 2 for bad input.

pub mod common;
pub mod compare;
pub mod consistency;
pub mod devices;
pub mod io;
pub mod merge;
pub mod progress;
pub mod reproduce;
pub mod run;
pub mod sweep;
pub mod validate;

use self::io::note;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "swarmfield",
    version,
    about = "Design and validate multi-UAV formation controllers (IAPF + optimal consensus, RSHO tuning)",
    long_about = "Design and validate multi-UAV formation controllers after Li et al., Drones 2024, 8, 714: \
                  an improved artificial potential field with an escape mode on top of an optimal-consensus \
                  formation protocol. Units: metres, seconds, m/s, m/s^2."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Fly one scenario with the fast simulator and print (or write) its metrics.
    Run(run::RunArgs),
    /// Fly the paper's five controller variants on one scenario, side by side.
    Compare(compare::CompareArgs),
    /// Run the paper's experiments and write report.md with the figures inline.
    Reproduce(reproduce::ReproduceArgs),
    /// Co-simulate a scenario in rapier2d (rigid bodies, real contacts) and cross-check the
    /// fast simulator's collision verdict, on its obstacles or on many random fields.
    Validate(validate::ValidateArgs),
    /// List the GPU adapters wgpu can see and what `--backend` resolves to.
    Devices(devices::DevicesArgs),
    /// Fly the same random sweep on the CPU (f32) and the GPU and report their agreement.
    Consistency(consistency::ConsistencyArgs),
    /// RSHO: random search of the consensus weights over random obstacle fields.
    Sweep(sweep::SweepArgs),
    /// Combine the shard directories of one sweep into the output of a single run.
    Merge(merge::MergeArgs),
}

/// Parses the command line, dispatches, prints errors as one line.
pub fn main() -> ExitCode {
    reset_sigpipe();
    quiet_mesa();
    let cli = Cli::parse();
    let res = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Devices(a) => devices::run(a),
        Command::Consistency(a) => consistency::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => merge::run(a),
    };
    match res {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            note!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// `swarmfield run | head` must end quietly, not panic on a closed pipe.
fn reset_sigpipe() {
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Mesa's Vulkan drivers print "XDG_RUNTIME_DIR is invalid" on every adapter probe of a headless
/// machine; point it at the temp dir for this process only, before any thread starts.
fn quiet_mesa() {
    #[cfg(unix)]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
}
