//! The terminal side of every subcommand. Results go to stdout through [`out!`] and
//! [`outln!`], which return [`Error::Stdout`] when stdout cannot be written (a full disk, a
//! pipe closed while SIGPIPE is ignored) instead of panicking. Notes and warnings go to stderr
//! through [`note!`], which drops write errors: when stderr is broken there is nowhere left to
//! report them, and a warning must never end the work.

use std::io::Write;
use swarmfield::error::{Error, Result};

/// Writes `args` to stdout and flushes, so a failed write is seen here and not at exit.
pub fn write_out(args: std::fmt::Arguments) -> Result<()> {
    let mut so = std::io::stdout().lock();
    so.write_fmt(args)
        .and_then(|()| so.flush())
        .map_err(Error::stdout)
}

/// Writes `args` and a newline to stdout (see [`write_out`]).
pub fn write_out_line(args: std::fmt::Arguments) -> Result<()> {
    let mut so = std::io::stdout().lock();
    so.write_fmt(args)
        .and_then(|()| so.write_all(b"\n"))
        .and_then(|()| so.flush())
        .map_err(Error::stdout)
}

/// Writes `args` and a newline to stderr; a failed write is dropped.
pub fn write_note(args: std::fmt::Arguments) {
    let mut se = std::io::stderr().lock();
    let _ = se.write_fmt(args).and_then(|()| se.write_all(b"\n"));
}

/// `print!` that returns a [`Result`].
macro_rules! out {
    ($($t:tt)*) => { $crate::cli::io::write_out(format_args!($($t)*)) };
}

/// `println!` that returns a [`Result`].
macro_rules! outln {
    ($($t:tt)*) => { $crate::cli::io::write_out_line(format_args!($($t)*)) };
}

/// `eprintln!` that never panics.
macro_rules! note {
    ($($t:tt)*) => { $crate::cli::io::write_note(format_args!($($t)*)) };
}

pub(crate) use {note, out, outln};

/// Stdout of a command whose result is its output files (`sweep --out`): when `keep_going`, a
/// failed write is noted once on stderr and kept, the work goes on, and [`Report::finish`]
/// returns the error after the files are written. Otherwise a failed write is returned at once.
pub struct Report {
    keep_going: bool,
    failed: Option<Error>,
}

impl Report {
    pub fn new(keep_going: bool) -> Self {
        Self {
            keep_going,
            failed: None,
        }
    }

    /// Writes one line (see [`write_out_line`]).
    pub fn line(&mut self, args: std::fmt::Arguments) -> Result<()> {
        self.keep(write_out_line(args))
    }

    /// Writes text as it is (see [`write_out`]).
    pub fn text(&mut self, args: std::fmt::Arguments) -> Result<()> {
        self.keep(write_out(args))
    }

    fn keep(&mut self, r: Result<()>) -> Result<()> {
        match r {
            Err(e) if self.keep_going => {
                if self.failed.is_none() {
                    note!("warning: {e}; the work goes on and its files are written");
                    self.failed = Some(e);
                }
                Ok(())
            }
            r => r,
        }
    }

    /// The first failed write, if any.
    pub fn finish(self) -> Result<()> {
        self.failed.map_or(Ok(()), Err)
    }
}
