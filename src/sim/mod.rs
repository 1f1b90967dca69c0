//! The fast simulator: semi-implicit Euler on the double integrators, the distance-based
//! collision judge, arrival/timeout/trap detection, and the episode metrics.

pub mod episode;
pub mod metrics;

pub use episode::{integrate, run_episode, Episode, Lean, NoObserver, Observer, Scratch};
pub use metrics::{reward, Collision, CollisionKind, EpisodeSummary, Outcome};
