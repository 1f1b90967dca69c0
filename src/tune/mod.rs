//! The tuner (RSHO): random obstacle fields, candidate sampling, scoring and the evaluation
//! backends.

pub mod cmaes;
pub mod cpu;
pub mod evaluate;
pub mod exec;
pub mod gpu;
pub mod holdout;
pub mod pareto;
pub mod sampler;
pub mod score;
pub mod search;
pub mod settings;
pub mod sweep;
