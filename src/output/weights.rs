//! The weights file (`best.toml` of a sweep): a `[controller]` block with wp, wv, wc that
//! `run --weights` and `validate --weights` accept.

use crate::error::{Error, Result};
use crate::model::Weights;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct WeightsFile {
    controller: WeightsBlock,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct WeightsBlock {
    wp: f64,
    wv: f64,
    wc: f64,
    /// Free-form provenance (sweep seed, score); ignored when read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    note: Option<String>,
}

/// Reads a weights file; every weight must be finite, wp, wv >= 0 and wc > 0.
pub fn load(path: &Path) -> Result<Weights> {
    let text = crate::scenario::source::read_input(path).map_err(|e| {
        use crate::scenario::source::InputError;
        match e {
            InputError::Io(e) => Error::io(path, format!("cannot read weights file: {e}")),
            e => Error::io(path, format!("weights file: {e}")),
        }
    })?;
    let f: WeightsFile = toml::from_str(&text).map_err(|e| {
        Error::io(
            path,
            format!(
                "not a weights file ([controller] with wp, wv, wc): {}",
                e.message()
            ),
        )
    })?;
    let b = f.controller;
    for (name, v, min_ok) in [
        ("wp", b.wp, b.wp >= 0.0),
        ("wv", b.wv, b.wv >= 0.0),
        ("wc", b.wc, b.wc > 0.0),
    ] {
        if !v.is_finite() || !min_ok {
            return Err(Error::io(
                path,
                format!("controller.{name} = {v} is not allowed (wp, wv >= 0, wc > 0, finite)"),
            ));
        }
    }
    Ok(Weights {
        wp: b.wp,
        wv: b.wv,
        wc: b.wc,
    })
}

/// Renders a weights file with an optional provenance note.
pub fn to_toml(w: &Weights, note: Option<&str>) -> String {
    let f = WeightsFile {
        controller: WeightsBlock {
            wp: w.wp,
            wv: w.wv,
            wc: w.wc,
            note: note.map(str::to_string),
        },
    };
    toml::to_string(&f).expect("weights serialise")
}

/// Writes a weights file.
pub fn save(path: &Path, w: &Weights, note: Option<&str>) -> Result<()> {
    std::fs::write(path, to_toml(w, note)).map_err(|e| Error::io(path, e))
}
