//! The crate's user-facing error type. Every variant renders as one line naming what was wrong
//! and what is allowed; [`Error::exit_code`] is 2 for bad input, 1 for failures of the run.

use crate::scenario::fields::FieldError;
use crate::scenario::ScenarioError;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    #[error("{}", one_line(&.0.to_string()))]
    Scenario(#[from] ScenarioError),
    /// A bad flag or flag combination.
    #[error("{}", one_line(.0))]
    Usage(String),
    #[error("{}: {}", one_line(path), one_line(msg))]
    Io { path: String, msg: String },
    #[error("{}", one_line(&.0.to_string()))]
    Field(#[from] FieldError),
    /// The law produced a non-finite number (never silently continued).
    #[error("numeric fault: {}", one_line(.0))]
    Numeric(String),
    /// A compute backend failed (adapter, device loss, ...).
    #[error("backend: {}", one_line(.0))]
    Backend(String),
    /// A physics co-simulation failure (NaN body, quarantined body, ...).
    #[error("physics: {}", one_line(.0))]
    Physics(String),
    /// Stdout could not be written (a full disk, a closed pipe): the results were not delivered.
    #[error("cannot write to stdout: {}", one_line(.0))]
    Stdout(String),
    /// The run was interrupted (Ctrl-C); finished results are kept.
    #[error("interrupted: {}", one_line(.0))]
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

/// `text` with its control characters escaped (a newline as `\n`, others as `\u{..}`), so that
/// a path or a scenario name from the user cannot break an error or a warning over several lines.
pub fn one_line(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return text.into();
    }
    let mut out = String::with_capacity(text.len() + 8);
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out.into()
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_in_paths_and_messages_stay_on_one_line() {
        let e = Error::io("out\ndir\r/\u{1b}[31m", "cannot create:\nbad");
        let s = e.to_string();
        assert_eq!(s.lines().count(), 1, "{s}");
        assert!(!s.chars().any(char::is_control), "{s}");
        assert!(s.contains("out\\ndir\\r/\\u{1b}[31m"), "{s}");
        assert_eq!(one_line("plain ünïcode"), "plain ünïcode");
    }
}
