//! What makes a tuning run what it is: its settings ([`SweepSettings`]) and the hash of the
//! scenario it flies (both recorded in its documents and compared by `--resume` and `merge`).

use crate::scenario::{FieldSpec, Scenario};
use crate::tune::sampler::SamplerSpec;

/// What makes two sweep runs the same sweep (checked by `--resume` and `merge`).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSettings {
    pub seed: u64,
    /// Candidates of the whole sweep (all shards).
    pub candidates: u64,
    pub fields: u64,
    /// Fly the scenario's own obstacles as the one field (`sweep --fields scenario`) instead of
    /// `fields` random fields from `field_spec`.
    pub own_obstacles: bool,
    pub field_spec: FieldSpec,
    pub sampler: SamplerSpec,
    pub c1: f64,
    pub c2: f64,
}

/// A 64-bit FNV-1a hash of everything in the scenario that changes an episode.
pub fn scenario_hash(sc: &Scenario) -> String {
    let mut text = format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}",
        sc.sim,
        sc.phys,
        sc.controller,
        sc.graph.rows(),
        sc.uavs
    );
    // Only a disturbed scenario hashes its disturbances: undisturbed hashes stay as they were.
    if !sc.disturbance.is_off() {
        text.push_str(&format!("|{:?}", sc.disturbance));
    }
    text_hash(&text)
}

/// The 64-bit FNV-1a hash of `text` as 16 hex digits (the scenario hash and the Python
/// package's field key).
pub fn text_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl SweepSettings {
    /// docs/model.md section 5 defaults: the standard field generator, uniform (wp, wv) in
    /// [0.5, 5) x [0.5, 10) with wc = 0.5, c1 = 0.5, c2 = 0.1.
    pub fn paper(seed: u64, candidates: u64, fields: u64) -> Self {
        Self {
            seed,
            candidates,
            fields,
            own_obstacles: false,
            field_spec: FieldSpec::standard(),
            sampler: SamplerSpec::default(),
            c1: 0.5,
            c2: 0.1,
        }
    }
}
