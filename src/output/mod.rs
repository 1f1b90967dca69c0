//! Output: trajectory traces, metrics JSON, weights files.

pub mod metrics_json;
pub mod trace;
pub mod weights;

/// Creates an output directory (and parents), with a clear error.
pub fn ensure_dir(dir: &std::path::Path) -> crate::error::Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| crate::error::Error::io(dir, format!("cannot create output directory: {e}")))
}
