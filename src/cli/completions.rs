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

fn page(cmd: clap::Command) -> Result<Vec<u8>> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut buf)
        .map_err(Error::stdout)?;
    Ok(buf)
}

/// The roff man page of `swarmfield` on stdout (`swarmfield man > swarmfield.1`), or every page
/// into `--out`.
pub fn man(a: ManArgs) -> Result<()> {
    let cmd = super::Cli::command();
    let Some(dir) = a.out else {
        let buf = page(cmd)?;
        return write_out(format_args!("{}", String::from_utf8_lossy(&buf)));
    };
    swarmfield::output::ensure_dir(&dir)?;
    let mut pages = vec![("swarmfield.1".to_string(), page(cmd.clone())?)];
    for sub in cmd.get_subcommands() {
        let name = format!("swarmfield-{}", sub.get_name());
        pages.push((
            format!("{name}.1"),
            page(
                sub.clone()
                    .display_name(name.clone())
                    .bin_name(name.replace('-', " ")),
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
