//! The tuner (RSHO): random obstacle fields, candidate sampling, scoring and the evaluation
//! backends.

pub mod cmaes;
pub mod cpu;
pub mod evaluate;
pub mod files;
pub mod gpu;
pub mod merge;
pub mod pareto;
pub mod sampler;
pub mod score;
pub mod search;
pub mod sweep;
