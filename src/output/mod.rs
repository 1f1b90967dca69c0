//! Output: the JSON documents (`metrics.json`, `validation.json`, `sweep.json`), the CSV files of
//! `validate`, trajectory traces and weights files.
//!
//! Every document is one typed struct whose `version` key (an integer) names its format. Keys
//! are declared in alphabetical order at every level, the order readers have always seen; the
//! tests of each document check it. Every key of a physical quantity ends in its unit (`_m`,
//! `_s`, `_mps`, `_n`, `_ns`, `_m2_s3`, ...). Measured numbers are rounded to
//! [`SIGNIFICANT_DIGITS`] ([`sig`]). Non-finite numbers (a `-inf` Reward) are written as `null`
//! ([`finite_or_null`]); text and CSV spell minus infinity `-inf`.

pub mod calibration;
pub mod calibration_log;
pub mod compare;
pub mod files;
pub mod holdout;
pub mod merge;
pub mod metrics;
pub mod replay;
pub mod robustness;
pub mod rundir;
pub mod schema;
pub mod search;
pub mod sweep;
pub mod trace;
pub mod tunedir;
pub mod validation;
pub mod weights;

use serde::{Serialize, Serializer};

/// Creates an output directory (and parents), with a clear error.
pub fn ensure_dir(dir: &std::path::Path) -> crate::error::Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| crate::error::Error::io(dir, format!("cannot create output directory: {e}")))
}

/// Significant digits of every measured number in a document: far below what the model
/// resolves (times are multiples of dt, the sweep flies in f32, rapier in f32), and enough that
/// no sum of steps prints as `8.370000000000001`.
pub const SIGNIFICANT_DIGITS: i32 = 9;

/// `x` rounded to [`SIGNIFICANT_DIGITS`]; non-finite numbers and 0 unchanged. The scaled value
/// is an exact integer divided by an exact power of ten, so the result is the double nearest to
/// the short decimal and prints as it.
pub fn sig(x: f64) -> f64 {
    if !x.is_finite() || x == 0.0 {
        return x;
    }
    let k = SIGNIFICANT_DIGITS - 1 - x.abs().log10().floor() as i32;
    if !(-300..=300).contains(&k) {
        return x;
    }
    let r = if k >= 0 {
        let p = 10f64.powi(k);
        (x * p).round() / p
    } else {
        let p = 10f64.powi(-k);
        (x / p).round() * p
    };
    if r.is_finite() {
        r
    } else {
        x
    }
}

/// [`sig`] of an optional number.
pub fn sig_opt(x: Option<f64>) -> Option<f64> {
    x.map(sig)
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct WeightsDoc {
    pub wc: f64,
    pub wp: f64,
    pub wv: f64,
}

impl From<crate::model::Weights> for WeightsDoc {
    fn from(w: crate::model::Weights) -> Self {
        Self {
            wc: sig(w.wc),
            wp: sig(w.wp),
            wv: sig(w.wv),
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

#[cfg(test)]
mod tests {
    use super::sig;

    #[test]
    fn rounded_numbers_print_short() {
        assert_eq!(format!("{}", sig(837.0 * 0.01)), "8.37");
        assert_eq!(format!("{}", sig(0.1f32 as f64)), "0.100000001");
        assert_eq!(sig(-2.5617465312e-7), -2.56174653e-7);
        assert_eq!(
            serde_json::to_string(&sig(-2.5617465312e-7)).unwrap(),
            "-2.56174653e-7"
        );
        assert_eq!(sig(1.0e300 * 7.0), 7e300);
        assert_eq!(sig(f64::NEG_INFINITY), f64::NEG_INFINITY);
        assert_eq!(sig(0.0), 0.0);
        assert_eq!(sig(123456789012.0), 123456789000.0);
    }
}
