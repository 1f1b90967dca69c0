//! Reports: the plotters figures ([`figures`], with their shared look in [`figures::style`]) and
//! the paper reproduction report ([`reproduce`]). Reads results of the other modules, changes none.

pub mod calibration;
#[cfg(feature = "figures")]
pub mod figures;
#[cfg(feature = "figures")]
pub mod reproduce;
pub mod text;
pub mod validation;
