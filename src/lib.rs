//! swarmfield: design and validation of multi-UAV formation controllers after Li et al.,
//! "Multi-UAV Obstacle Avoidance and Formation Control in Unknown Environments" (Drones 2024).
//!
//! Layout: [`model`] (graph, parameters, formation) -> [`control`] (fields, consensus,
//! avoidance barrier, hybrid law) -> [`sim`] (integrator, episode runner, metrics) ->
//! [`scenario`] (files, presets) -> [`tune`] (random fields, RSHO) -> [`output`] (CSV/JSON).

// Index loops are deliberate: they mirror the WGSL kernel line for line.
#![allow(clippy::needless_range_loop)]

pub mod cli;
pub mod control;
pub mod error;
pub mod model;
pub mod output;
pub mod physics;
pub mod real;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod tune;

pub use error::{Error, Result};
pub use real::{Real, V2};
pub use scenario::{Preset, Scenario, ScenarioError};
