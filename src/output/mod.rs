//! Output: the JSON documents (`metrics.json`, `validation.json`, `sweep.json`), the CSV files of
//! `validate`, trajectory traces and weights files.
//!
//! Every document is one typed struct whose `version` key (an integer) names its format. Keys
//! are declared in alphabetical order at every level, the order readers have always seen; the
//! tests of each document check it. Non-finite numbers are written as `null`
//! ([`finite_or_null`]).

pub mod files;
pub mod metrics;
pub mod sweep;
pub mod trace;
pub mod validation;
pub mod weights;

use serde::{Serialize, Serializer};

/// Creates an output directory (and parents), with a clear error.
pub fn ensure_dir(dir: &std::path::Path) -> crate::error::Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| crate::error::Error::io(dir, format!("cannot create output directory: {e}")))
}

/// `#[serde(serialize_with)]` for numbers that may be NaN or infinite (a `-inf` Reward, an
/// undefined mean): JSON has no such numbers, so they are written as `null`.
pub fn finite_or_null<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_finite() {
        s.serialize_f64(*x)
    } else {
        s.serialize_none()
    }
}

/// `#[serde(serialize_with)]` for a library type whose fields are declared in another order
/// (e.g. [`crate::scenario::FieldSpec`]): written through a `serde_json::Value`, whose
/// objects sort their keys like the rest of the document.
pub fn sorted_keys<T: Serialize, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    serde_json::to_value(v)
        .map_err(serde::ser::Error::custom)?
        .serialize(s)
}

/// The consensus weights as written in every document.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WeightsDoc {
    pub wc: f64,
    pub wp: f64,
    pub wv: f64,
}

impl From<crate::model::Weights> for WeightsDoc {
    fn from(w: crate::model::Weights) -> Self {
        Self {
            wc: w.wc,
            wp: w.wp,
            wv: w.wv,
        }
    }
}

/// Test helper: true when `doc` serialises with the keys of every object in alphabetical order
/// (a `serde_json::Value` always sorts them), so the struct's declaration order is the order
/// on disk.
#[cfg(test)]
pub(crate) fn keys_sorted<T: Serialize>(doc: &T) -> bool {
    let direct = serde_json::to_string(doc).expect("json");
    let sorted = serde_json::to_string(&serde_json::to_value(doc).expect("json")).expect("json");
    direct == sorted
}
