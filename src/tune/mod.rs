//! The tuner (RSHO): random obstacle fields, candidate sampling, scoring and the evaluation
//! backends.

pub mod cpu;
pub mod evaluate;
pub mod fields;
pub mod files;
pub mod gpu;
pub mod merge;
pub mod sampler;
pub mod score;
pub mod sweep;
