//! The crate's user-facing error type. Every variant renders as one line naming what was wrong
//! and what is allowed; [`Error::exit_code`] is 2 for bad input, 1 for failures of the run.

use crate::scenario::ScenarioError;
use crate::tune::fields::FieldError;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A bad flag or flag combination.
    #[error("{0}")]
    Usage(String),
    #[error("{path}: {msg}")]
    Io { path: String, msg: String },
    #[error("{0}")]
    Field(#[from] FieldError),
    /// The law produced a non-finite number (never silently continued).
    #[error("numeric fault: {0}")]
    Numeric(String),
    /// A compute backend failed (adapter, device loss, ...).
    #[error("backend: {0}")]
    Backend(String),
    /// A physics co-simulation failure (NaN body, quarantined body, ...).
    #[error("physics: {0}")]
    Physics(String),
    /// Stdout could not be written (a full disk, a closed pipe): the results were not delivered.
    #[error("cannot write to stdout: {0}")]
    Stdout(String),
    /// The run was interrupted (Ctrl-C); finished results are kept.
    #[error("interrupted: {0}")]
    Interrupted(String),
}

impl Error {
    /// Process exit code: 2 for anything the user can fix in the input, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Scenario(_) | Error::Usage(_) | Error::Io { .. } | Error::Field(_) => 2,
            Error::Interrupted(_) => 130,
            _ => 1,
        }
    }

    /// A failed write to stdout.
    pub fn stdout(e: std::io::Error) -> Self {
        Error::Stdout(e.to_string())
    }

    pub fn io(path: impl AsRef<std::path::Path>, e: impl std::fmt::Display) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            msg: e.to_string(),
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
