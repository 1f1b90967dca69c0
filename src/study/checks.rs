//! Sanity checks of a search's winner that a user should hear about: a searched setting at the
//! edge of its range (the box, not the search, may have chosen them) and a control effort many times
//! that of the HJB weights on the scenario's own obstacles (a winner that buys its Reward with
//! chattering).

use crate::error::Result;
use crate::model::Weights;
use crate::scenario::setting::ControllerKey;
use crate::scenario::{Scenario, SettingKey};
use crate::study::flight::fly_summary;
use crate::tune::sampler::ParamRange;
use crate::tune::score::CandidateStats;
use crate::tune::settings::SweepSettings;

/// The winner's control effort above this many times the HJB weights' is worth a warning.
pub const EFFORT_RATIO_WARN: f64 = 5.0;

/// Width of the edge band of a searched range, as a fraction of its width: a random search's
/// uniform draws reach the bound, so a winner within 2 % of it is pressed against it.
pub const SEARCH_EDGE_BAND: f64 = 0.02;

/// Where the winner's `x` lies within [`SEARCH_EDGE_BAND`] of the width of `d` (in the range's
/// scale, log for a log range) from one of its ends: `Some(true)` at the upper end, `Some(false)`
/// at the lower.
pub fn at_edge(d: &ParamRange, x: f64) -> Option<bool> {
    edge_of(d.lo, d.hi, d.log, x, SEARCH_EDGE_BAND)
}

/// Where `x` lies within `band` (a fraction of the width, in the range's scale: log when `log`)
/// of an end of `[lo, hi]`: `Some(true)` at the upper end, `Some(false)` at the lower, `None`
/// inside, or for an empty, reversed or non-finite range (or a log range reaching 0).
pub fn edge_of(lo: f64, hi: f64, log: bool, x: f64, band: f64) -> Option<bool> {
    let (lo, hi, x) = if log {
        (lo.ln(), hi.ln(), x.ln())
    } else {
        (lo, hi, x)
    };
    let m = band * (hi - lo);
    if !m.is_finite() || m <= 0.0 || x.is_nan() {
        return None;
    }
    if x >= hi - m {
        Some(true)
    } else if x <= lo + m {
        Some(false)
    } else {
        None
    }
}

/// The value candidate `c` flies for `key` on `sc`.
fn value_of(sc: &Scenario, c: &CandidateStats, key: SettingKey) -> f64 {
    match key {
        SettingKey::Controller(ControllerKey::Wp) => c.weights.wp,
        SettingKey::Controller(ControllerKey::Wv) => c.weights.wv,
        SettingKey::Controller(ControllerKey::Wc) => c.weights.wc,
        k => c
            .settings
            .iter()
            .find(|&(s, _)| s == k)
            .map(|(_, x)| x)
            .unwrap_or_else(|| k.get(&sc.phys, &sc.controller, &sc.disturbance)),
    }
}

/// Warnings about the winner `c` of the search `set` of `sc` (any strategy: random search,
/// halving and CMA-ES search the same box), one readable line each: every dimension of the box
/// (the weights and each `--param`) where it lies at an edge, and its control effort against
/// the HJB weights'.
pub fn winner_warnings(
    sc: &Scenario,
    set: &SweepSettings,
    c: &CandidateStats,
) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for d in set.sampler.dims() {
        let x = value_of(sc, c, d.key);
        let Some(upper) = at_edge(&d, x) else {
            continue;
        };
        let given = set.sampler.params.iter().any(|p| p.key == d.key);
        let widen = match d.key {
            SettingKey::Controller(ControllerKey::Wp) if !given => "--wp-range".to_string(),
            SettingKey::Controller(ControllerKey::Wv) if !given => "--wv-range".to_string(),
            _ => format!("--param {}", d.flag()),
        };
        out.push(format!(
            "the winner's {} = {x:.4} lies at the {} edge of the searched range [{}, {}){}: the box may have limited the search; widen {widen}",
            d.key,
            if upper { "upper" } else { "lower" },
            d.lo,
            d.hi,
            if d.log { " (log scale)" } else { "" },
        ));
    }
    let winner = fly_summary(&sc.clone().with_candidate(c.weights, &c.settings))?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_edge_is_two_percent_of_the_range_in_its_scale() {
        let lin = ParamRange {
            key: SettingKey::parse("params.d0").unwrap(),
            lo: 2.5,
            hi: 6.0,
            log: false,
        };
        assert_eq!(at_edge(&lin, 2.506), Some(false));
        assert_eq!(at_edge(&lin, 5.95), Some(true));
        assert_eq!(at_edge(&lin, 4.0), None);
        let log = ParamRange {
            lo: 0.01,
            hi: 100.0,
            log: true,
            ..lin
        };
        // 0.012 is 0.5 % of the linear width from the lower end but 2 % of the log width is
        // a factor 1.2: 0.0119 is at the edge, 0.013 is not.
        assert_eq!(at_edge(&log, 0.0119), Some(false));
        assert_eq!(at_edge(&log, 0.013), None);
        assert_eq!(at_edge(&log, 95.0), Some(true));
    }

    #[test]
    fn every_searched_dimension_at_its_edge_is_named_with_its_flag() {
        use crate::tune::sampler::SamplerSpec;
        let sc = Scenario::default_paper();
        let d0 = ParamRange {
            key: SettingKey::parse("params.d0").unwrap(),
            lo: 2.5,
            hi: 6.0,
            log: false,
        };
        let mut set = SweepSettings::paper(1, 8, 2);
        set.sampler = SamplerSpec {
            params: vec![d0],
            ..SamplerSpec::default()
        };
        let mut settings = crate::scenario::setting::Settings::default();
        settings.push(d0.key, 2.506);
        let mut cand = crate::tune::evaluate::Candidate::new(
            0,
            Weights {
                wp: 0.51,
                wv: 4.0,
                wc: 0.5,
            },
        );
        cand.settings = settings;
        let c = CandidateStats::from_results(&cand, &[], sc.n(), 0.5, 0.1);
        let w = winner_warnings(&sc, &set, &c).unwrap();
        assert!(
            w.iter().any(|l| l.contains("controller.wp = 0.5100")
                && l.contains("lower edge")
                && l.contains("--wp-range")),
            "{w:?}"
        );
        assert!(w.iter().any(|l| l.contains("params.d0 = 2.5060") && l.contains("--param params.d0=2.5..6")), "{w:?}");
        assert!(!w.iter().any(|l| l.contains("controller.wv")), "{w:?}");
    }
}
