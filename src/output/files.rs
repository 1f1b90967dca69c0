//! Writing the tool's output files so that a failed write never leaves a truncated file behind.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `path` through a temporary file in the same directory, renamed over `path` once
/// everything is written and flushed: a reader sees the old file or the whole new one, and a
/// full disk leaves no truncated file (the temporary is removed).
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> crate::error::Result<()> {
    let tmp = temporary_name(path);
    let res = (|| {
        let f = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(f);
        write(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    res.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        crate::error::Error::io(path, e)
    })
}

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

/// `DIR/.NAME.tmp`: hidden, and on the same file system as the target so the rename is atomic.
fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_atomic_write_keeps_the_old_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("metrics.json");
        std::fs::write(&p, "old").unwrap();
        let e = write_atomic(&p, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(e.is_err());
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        write_atomic(&p, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
