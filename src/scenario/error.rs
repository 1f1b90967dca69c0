//! The loader's one-line errors: TOML and type errors with the key path and position, range
//! errors with the key path.

use crate::model::ParamError;

/// A scenario that cannot be used: one line naming the file, the field and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {field}: {msg}")]
pub struct ScenarioError {
    pub file: String,
    pub field: String,
    pub msg: String,
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map(|p| p + 1).unwrap_or(0) + 1;
    (line, col)
}

/// `uav[0].start` -> `uav[1].start`: messages number UAVs and obstacles from 1 like the paper.
pub(super) fn one_based(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut rest = path;
    while let Some(open) = rest.find('[') {
        out.push_str(&rest[..=open]);
        rest = &rest[open + 1..];
        let close = rest.find(']').unwrap_or(rest.len());
        match rest[..close].parse::<usize>() {
            Ok(k) => out.push_str(&(k + 1).to_string()),
            Err(_) => out.push_str(&rest[..close]),
        }
        rest = &rest[close..];
    }
    out.push_str(rest);
    out
}

/// One line for a TOML or type error: the field path when known, else line and column.
pub(super) fn toml_error(
    text: &str,
    source: &str,
    path: Option<String>,
    e: &toml::de::Error,
) -> ScenarioError {
    let at = e.span().map(|s| {
        let (l, c) = line_col(text, s.start);
        format!("line {l}, column {c}")
    });
    let field = match (path.filter(|p| !p.is_empty() && p != "."), at) {
        (Some(p), Some(at)) => format!("{p} ({at})"),
        (Some(p), None) => p,
        (None, Some(at)) => at,
        (None, None) => "(syntax)".to_string(),
    };
    let msg = e.message().replace('\n', " ").trim().to_string();
    ScenarioError {
        file: source.to_string(),
        field,
        msg,
    }
}

/// Turns range errors into scenario errors of one file.
pub(super) struct Checker<'a> {
    pub file: &'a str,
}

impl Checker<'_> {
    pub fn err(&self, field: impl Into<String>, msg: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.to_string(),
            field: field.into(),
            msg: msg.into(),
        }
    }

    /// A range check whose field is already the full path (`uav[2].start`).
    pub fn check<T>(&self, r: Result<T, ParamError>) -> Result<T, ScenarioError> {
        r.map_err(|e| self.err(e.field, e.msg))
    }

    /// A range check of block `block`, whose field is a key of that block.
    pub fn check_block<T>(
        &self,
        block: &str,
        r: Result<T, ParamError>,
    ) -> Result<T, ScenarioError> {
        r.map_err(|e| self.err(format!("{block}.{}", e.field), e.msg))
    }
}
