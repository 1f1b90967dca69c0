//! The paper's controller variants as named presets.

use crate::model::{ControllerConfig, Repulsion, Weights};
use serde::{Deserialize, Serialize};

/// A named controller variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Conventional repulsion, no escape, optimal weights (paper Fig. 7a).
    Apf,
    /// Conventional repulsion + escape, optimal weights (Fig. 7b).
    ApfOptimal,
    /// Improved repulsion + escape, weights 1/1/1 (Fig. 7c).
    IapfNonoptimal,
    /// Improved repulsion + escape, weights 2/4/0.5 (Fig. 7d; the default).
    #[default]
    IapfOptimal,
    /// As `iapf-optimal` without the inter-UAV field (Fig. 9a).
    IapfOptimalNoInteruav,
}

impl Preset {
    pub const ALL: [Preset; 5] = [
        Preset::Apf,
        Preset::ApfOptimal,
        Preset::IapfNonoptimal,
        Preset::IapfOptimal,
        Preset::IapfOptimalNoInteruav,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Apf => "apf",
            Preset::ApfOptimal => "apf-optimal",
            Preset::IapfNonoptimal => "iapf-nonoptimal",
            Preset::IapfOptimal => "iapf-optimal",
            Preset::IapfOptimalNoInteruav => "iapf-optimal-no-interuav",
        }
    }

    /// Sets the fields a preset defines (repulsion law, escape, inter-UAV field, weights) and
    /// leaves the rest of `c` (angles, tie-break, stall test) as it is.
    pub fn apply(self, c: &mut ControllerConfig) {
        let (rep, escape, inter, w) = match self {
            Preset::Apf => (Repulsion::Conventional, false, true, Weights::OPTIMAL),
            Preset::ApfOptimal => (Repulsion::Conventional, true, true, Weights::OPTIMAL),
            Preset::IapfNonoptimal => (Repulsion::Improved, true, true, Weights::NON_OPTIMAL),
            Preset::IapfOptimal => (Repulsion::Improved, true, true, Weights::OPTIMAL),
            Preset::IapfOptimalNoInteruav => (Repulsion::Improved, true, false, Weights::OPTIMAL),
        };
        c.repulsion = rep;
        c.escape = escape;
        c.inter_uav = inter;
        c.weights = w;
    }

    pub fn config(self) -> ControllerConfig {
        let mut c = ControllerConfig::default();
        self.apply(&mut c);
        c
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
