//! `swarmfield completions SHELL` and `swarmfield man`: shell completions and the man page,
//! generated from the command definitions so they never drift from `--help`.

use super::io::write_out;
use clap::{Args, CommandFactory};
use swarmfield::error::{Error, Result};

#[derive(Args, Debug)]
pub struct CompletionsArgs {
    /// The shell to complete for, e.g. `swarmfield completions bash > /etc/bash_completion.d/swarmfield`.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

#[derive(Args, Debug)]
pub struct ManArgs {
    /// Write swarmfield.1 and one swarmfield-COMMAND.1 per subcommand into DIR instead of
    /// printing the main page.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
}

pub fn completions(a: CompletionsArgs) -> Result<()> {
    let mut cmd = super::Cli::command();
    let mut buf = Vec::new();
    clap_complete::generate(a.shell, &mut cmd, "swarmfield", &mut buf);
    write_out(format_args!("{}", String::from_utf8_lossy(&buf)))
}

/// The exit codes every command shares (`Error::exit_code`).
const EXIT_STATUS: &str = "0 on success. 2 for bad input: a flag, a scenario or weights file, a value out of its range, or a file that cannot be read or written (a full disk included); the message is one line naming the flag or file and field. 1 for a failure while running: a numeric fault of the physics co-simulation, a GPU backend error. 130 when stopped by Ctrl-C: finished results are kept, and commands with --resume continue from them.";

/// A few command lines for the page of `name` (`swarmfield` for the main page).
fn examples(name: &str) -> &'static [(&'static str, &'static str)] {
    match name {
        "run" => &[
            ("Fly the built-in paper scenario and print its metrics", "swarmfield run"),
            (
                "Fly a scenario with tuned weights; write trajectory, metrics and figures",
                "swarmfield run scenarios/octet_ring.toml --weights best.toml --plot --out out/run",
            ),
        ],
        "sweep" => &[
            (
                "Random search of (wp, wv) on 64 random fields",
                "swarmfield sweep --candidates 1024 --fields 64 --out out/sweep",
            ),
            (
                "CMA-ES over the weights and a repulsion setting, resumable",
                "swarmfield sweep --strategy cmaes --param params.d0=3..8 --out out/cma",
            ),
            ("Continue after a kill or Ctrl-C", "swarmfield sweep --resume --out out/sweep"),
        ],
        "robustness" => &[(
            "Two controllers under growing link loss",
            "swarmfield robustness --controller iapf-optimal --controller apf --vary comm.loss=0,0.1,0.3 --out out/rob",
        )],
        "validate" => &[(
            "The fast simulator against rapier on 200 random fields",
            "swarmfield validate --random-fields 200 --out out/val",
        )],
        "reproduce" => &[
            ("The paper's experiments, quickly", "swarmfield reproduce --quick --out out/paper"),
            (
                "Calibrate the paper's unstated settings; resume after a stop",
                "swarmfield reproduce --calibrate --out out/cal && swarmfield reproduce --calibrate --resume --out out/cal",
            ),
        ],
        "compare" => &[("Every preset on the paper scenario", "swarmfield compare")],
        "merge" => &[(
            "Join the shards of a sweep",
            "swarmfield merge out/shard-0 out/shard-1 --out out/sweep",
        )],
        _ => &[
            ("Fly the built-in paper scenario", "swarmfield run"),
            ("Tune the weights", "swarmfield sweep --candidates 1024 --fields 64 --out out/sweep"),
            ("Every command's page", "swarmfield man --out man/"),
        ],
    }
}

/// Text as roff: backslashes as `\e`, hyphens as `\-`, a leading dot or quote escaped.
fn roff_text(s: &str) -> String {
    let s = s.replace('\\', "\\e").replace('-', "\\-");
    if s.starts_with('.') || s.starts_with('\'') {
        format!("\\&{s}")
    } else {
        s
    }
}

fn page(cmd: clap::Command, name: &str) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    let man = clap_mangen::Man::new(cmd.clone());
    let err = Error::stdout;
    man.render_title(&mut buf).map_err(err)?;
    man.render_name_section(&mut buf).map_err(err)?;
    man.render_synopsis_section(&mut buf).map_err(err)?;
    man.render_description_section(&mut buf).map_err(err)?;
    man.render_options_section(&mut buf).map_err(err)?;
    if cmd.has_subcommands() {
        man.render_subcommands_section(&mut buf).map_err(err)?;
    }
    if cmd.get_after_long_help().is_some() || cmd.get_after_help().is_some() {
        man.render_extra_section(&mut buf).map_err(err)?;
    }
    let mut extra = format!(
        ".SH \"EXIT STATUS\"\n{}\n.SH EXAMPLES\n",
        roff_text(EXIT_STATUS)
    );
    for (what, line) in examples(name) {
        extra += &format!(".TP\n{}\n.B {}\n", roff_text(what), roff_text(line));
    }
    buf.extend_from_slice(extra.as_bytes());
    if cmd.get_version().is_some() {
        man.render_version_section(&mut buf).map_err(err)?;
    }
    Ok(buf)
}

/// The roff man page of `swarmfield` on stdout (`swarmfield man > swarmfield.1`), or every page
/// into `--out`.
pub fn man(a: ManArgs) -> Result<()> {
    let cmd = super::Cli::command();
    let Some(dir) = a.out else {
        let buf = page(cmd, "swarmfield")?;
        return write_out(format_args!("{}", String::from_utf8_lossy(&buf)));
    };
    swarmfield::output::ensure_dir(&dir)?;
    let mut pages = vec![("swarmfield.1".to_string(), page(cmd.clone(), "swarmfield")?)];
    for sub in cmd.get_subcommands() {
        let name = format!("swarmfield-{}", sub.get_name());
        pages.push((
            format!("{name}.1"),
            page(
                sub.clone()
                    .display_name(name.clone())
                    .bin_name(name.replace('-', " ")),
                sub.get_name(),
            )?,
        ));
    }
    for (file, bytes) in &pages {
        swarmfield::output::files::write_atomic(&dir.join(file), |w| {
            std::io::Write::write_all(w, bytes)
        })?;
    }
    super::io::outln!("wrote {} man pages into {}", pages.len(), dir.display())
}
