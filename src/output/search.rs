//! `search.json` of `sweep --strategy halving|cmaes`: the settings and strategy a `--resume`
//! compares, the backend that flew the episodes, and, once the search is complete, its budget,
//! the candidates it evaluated and the winner. Written at the start (`complete: false`, no
//! winner yet) and again when the search ends; `episodes.bin` beside it holds every episode.

use crate::output::{sorted_keys, sweep::SettingsDoc};
use serde::Serialize;
use std::collections::BTreeMap;

/// The `search.json` document.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SearchDoc {
    /// The evaluator that flew the episodes, e.g. `cpu (2 threads, avx2 x16)`; the backends of
    /// every part joined by ` + ` when a resume was forced onto another backend family.
    pub backend: String,
    /// The winner; absent until the search is complete, `null` when nothing ranks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub best: Option<Option<SearchBestDoc>>,
    /// Episodes the strategy flies in all; absent until the search is complete.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub budget_episodes: Option<u64>,
    /// Candidates evaluated (on any number of fields); absent until the search is complete.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub candidates_evaluated: Option<u64>,
    pub complete: bool,
    #[serde(serialize_with = "sorted_keys")]
    pub settings: SettingsDoc,
    pub strategy: StrategyDoc,
    /// [`crate::output::tunedir::SEARCH_VERSION`].
    pub version: u32,
}

/// The strategy and its settings as given (`population` 0: the CMA-ES default for the box).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum StrategyDoc {
    Halving {
        eta: u32,
        first_block: u64,
        /// `halving`.
        name: String,
    },
    Cmaes {
        /// `cmaes`.
        name: String,
        population: usize,
        sigma0: f64,
    },
}

impl From<&crate::tune::search::Strategy> for StrategyDoc {
    fn from(s: &crate::tune::search::Strategy) -> Self {
        use crate::tune::search::Strategy;
        match *s {
            Strategy::Halving { eta, first_block } => StrategyDoc::Halving {
                eta,
                first_block,
                name: "halving".into(),
            },
            Strategy::Cmaes { population, sigma0 } => StrategyDoc::Cmaes {
                name: "cmaes".into(),
                population,
                sigma0,
            },
        }
    }
}

/// The winner of a complete search.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct SearchBestDoc {
    /// Fields it was flown on (halving: the fields of its last round).
    pub episodes: u32,
    pub id: u64,
    /// Mean Reward over its successful episodes; `null` without one.
    pub mean_reward_success: Option<f64>,
    /// The `--param` settings it varied, by scenario key.
    pub settings: BTreeMap<String, f64>,
    pub success_rate: f64,
    pub wc: f64,
    pub wp: f64,
    pub wv: f64,
}

impl SearchBestDoc {
    pub fn new(s: &crate::tune::score::CandidateStats) -> Self {
        Self {
            episodes: s.episodes,
            id: s.id,
            mean_reward_success: s
                .mean_reward_success
                .is_finite()
                .then_some(s.mean_reward_success),
            settings: s.settings.iter().map(|(k, x)| (k.name(), x)).collect(),
            success_rate: s.success_rate(),
            wc: s.weights.wc,
            wp: s.weights.wp,
            wv: s.weights.wv,
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn keys_are_in_alphabetical_order() {
        let doc = super::SearchBestDoc {
            episodes: 2,
            id: 1,
            mean_reward_success: None,
            settings: Default::default(),
            success_rate: 0.5,
            wc: 0.5,
            wp: 1.0,
            wv: 2.0,
        };
        assert!(crate::output::keys_sorted(&doc));
    }
}
