//! Writing the tool's output files so that a failed write never leaves a truncated file behind.

use std::io::Write;
use std::path::Path;

pub use super::rundir::{write_atomic, write_bytes};

/// The resolved scenario in every output directory ([`crate::scenario::resolved::resolved_toml`]).
pub const RESOLVED_SCENARIO: &str = "scenario.resolved.toml";

/// Writes `DIR/scenario.resolved.toml` of `sc`.
pub fn write_resolved_scenario(
    dir: &Path,
    sc: &crate::scenario::Scenario,
) -> crate::error::Result<()> {
    let text = crate::scenario::resolved::resolved_toml(sc);
    write_atomic(&dir.join(RESOLVED_SCENARIO), |w| {
        w.write_all(text.as_bytes())
    })
}
