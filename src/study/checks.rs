//! Sanity checks of a sweep's winner that a user should hear about: weights at the edge of the
//! sampled box (the box, not the search, may have chosen them) and a control effort many times
//! that of the HJB weights on the scenario's own obstacles (a winner that buys its Reward with
//! chattering).

use crate::error::Result;
use crate::model::Weights;
use crate::scenario::Scenario;
use crate::study::flight::fly_summary;
use crate::study::reproduce::BoxEdge;
use crate::tune::settings::SweepSettings;

/// The winner's control effort above this many times the HJB weights' is worth a warning.
pub const EFFORT_RATIO_WARN: f64 = 5.0;

/// Warnings about the winner `w` of the sweep `set` of `sc`, one readable line each.
pub fn winner_warnings(sc: &Scenario, set: &SweepSettings, w: Weights) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for edge in [
        BoxEdge::of("wp", w.wp, set.sampler.wp),
        BoxEdge::of("wv", w.wv, set.sampler.wv),
    ]
    .into_iter()
    .flatten()
    {
        out.push(format!(
            "the winner's {} = {:.4} lies at the {} edge of the sampled range [{}, {}): the box may have limited the search; widen --{}-range",
            edge.weight,
            edge.value,
            if edge.upper { "upper" } else { "lower" },
            edge.range[0],
            edge.range[1],
            edge.weight
        ));
    }
    let winner = fly_summary(&sc.clone().with_weights(w))?;
    let hjb = fly_summary(&sc.clone().with_weights(Weights::OPTIMAL))?;
    let ratio = winner.control_effort / hjb.control_effort;
    if hjb.control_effort > 0.0 && ratio > EFFORT_RATIO_WARN {
        out.push(format!(
            "on the scenario's own obstacles the winner's control effort is {ratio:.1} times that of the HJB weights (2, 4, 0.5): {:.1} vs {:.1} m^2/s^3; check its flight (`run --weights best.toml --plot`) for chattering",
            winner.control_effort, hjb.control_effort
        ));
    }
    Ok(out)
}
