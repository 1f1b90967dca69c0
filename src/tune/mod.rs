//! The tuner (RSHO): random obstacle fields, candidate sampling, scoring and the evaluation
//! backends.

pub mod evaluate;
pub mod fields;
pub mod gpu;
