//! A sweep's best candidates re-flown through the rapier2d co-simulation.

use crate::error::Result;
use crate::physics::{validate_fields, Agreement, ValidateOptions};
use crate::scenario::Scenario;
use crate::tune::score::{ranking, CandidateStats};
use crate::tune::settings::SweepSettings;
use std::sync::atomic::{AtomicBool, Ordering};

/// What the co-simulation found for one candidate.
#[derive(Debug, Clone)]
pub struct TopValidation {
    pub stats: CandidateStats,
    /// Fields validated (all of the sweep's, fewer when stopped).
    pub fields: u64,
    /// Fields on which rapier's bodies touched something, and the contacts over all fields.
    pub fields_with_contact: u64,
    pub contacts: u64,
    /// Fast simulator (f64) and rapier verdicts: `[fast collided][rapier collided]`.
    pub agreement: Agreement,
}

/// Re-flies the `k` best candidates (ranking order) on every field of the sweep through the
/// rapier2d co-simulation ([`validate_fields`], same generator, seed and field indices) and
/// reports contacts and verdict agreement. The fast simulator of that cross-check runs at f64,
/// so a rare verdict may differ from the f32 sweep's (docs/model.md 7). `tick` is called once per
/// field flown; `stop` ends the work after the current field.
pub fn validate_top(
    sc: &Scenario,
    set: &SweepSettings,
    stats: &[CandidateStats],
    k: usize,
    tick: &(dyn Fn() + Sync),
    stop: &AtomicBool,
) -> Result<Vec<TopValidation>> {
    let order = ranking(stats);
    let mut out = Vec::new();
    for s in order.iter().take(k).map(|&i| &stats[i]) {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        let sc_w = sc.clone().with_weights(s.weights);
        let rows = validate_fields(
            &sc_w,
            &set.field_spec,
            set.seed,
            set.fields,
            &ValidateOptions::default(),
            tick,
            stop,
        )?;
        out.push(TopValidation {
            stats: s.clone(),
            fields: rows.len() as u64,
            fields_with_contact: rows.iter().filter(|r| r.rapier_collided).count() as u64,
            contacts: rows.iter().map(|r| r.contacts as u64).sum(),
            agreement: Agreement::of(&rows),
        });
    }
    Ok(out)
}
