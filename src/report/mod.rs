//! Reports: the plotters figures ([`figures`]), their shared look ([`style`]) and the paper
//! reproduction report ([`reproduce`]). Reads results of the other modules, changes none.

pub mod figures;
pub mod reproduce;
pub mod style;
pub mod text;
pub mod validation;
