//! The GPU sweep backend: `shaders/episode.wgsl` on wgpu, one invocation per episode.
//! See docs/gpu.md.

pub mod context;
pub mod layout;

/// The kernel source (embedded so the binary needs no files at run time).
pub const SHADER_SOURCE: &str = include_str!("../../../shaders/episode.wgsl");
