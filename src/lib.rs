//! swarmfield: design and validation of multi-UAV formation controllers after Li et al.,
//! "Multi-UAV Obstacle Avoidance and Formation Control in Unknown Environments" (Drones 2024).
//!
//! Layout (each layer uses only those before it): [`model`] (graph, parameters, formation) ->
//! [`control`] (fields, consensus, avoidance barrier, hybrid law) -> [`sim`] (integrator,
//! episode runner, metrics); [`scenario`] (files, validation, presets) beside them ->
//! [`physics`] (rapier2d co-simulation) and [`tune`] (random fields, RSHO, CPU and GPU
//! evaluators), which return data -> [`study`] (flights, comparisons, re-validation shared by
//! the front ends) -> [`report`] (text, figures, the reproduction report) and [`output`]
//! (CSV/JSON files). [`progress`] is how long work reports to a front end. The command line is
//! a front end in the binary and not part of the library.

// Index loops are deliberate: they mirror the WGSL kernel line for line.
#![allow(clippy::needless_range_loop)]

pub mod control;
pub mod error;
pub mod model;
pub mod output;
pub mod physics;
pub mod progress;
pub mod real;
pub mod report;
pub mod scenario;
pub mod sim;
pub mod study;
pub mod tune;

pub use error::{Error, Result};
pub use real::{Real, V2};
pub use scenario::{Preset, Scenario, ScenarioError};
