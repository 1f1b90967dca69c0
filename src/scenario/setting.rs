//! Numeric scenario settings addressed by their scenario key (`params.d0`, `controller.wp`, ...):
//! what `sweep --param` varies. A value is set through [`Scenario::set`], which re-checks the
//! block with its own `validate`, so a value out of range gives the loader's one-line error.
//!
//! Every settable key is an `f64` of the `[params]` or `[controller]` block; none of them is an
//! integer, so no rounding is involved. The consensus weights (`controller.wp`, `wv`, `wc`) are
//! settings like the others here; the tuner keeps them in a candidate's [`Weights`] and the rest
//! in its [`Settings`].

use super::error::{Checker, ScenarioError};
use super::Scenario;
use crate::model::{ControllerConfig, PhysParams, Weights};

/// One numeric setting of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SettingKey {
    Phys(PhysKey),
    Controller(ControllerKey),
}

macro_rules! keys {
    ($(#[$m:meta])* $name:ident, $ty:ty { $($v:ident => $k:ident,)* }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum $name { $($v,)* }
        impl $name {
            const ALL: &'static [($name, &'static str)] = &[$(($name::$v, stringify!($k)),)*];
            fn get(self, b: &$ty) -> f64 {
                match self { $($name::$v => keys!(@get b $k),)* }
            }
            fn set(self, b: &mut $ty, x: f64) {
                match self { $($name::$v => keys!(@set b $k x),)* }
            }
        }
    };
    (@get $b:ident wp) => { $b.weights.wp };
    (@get $b:ident wv) => { $b.weights.wv };
    (@get $b:ident wc) => { $b.weights.wc };
    (@get $b:ident $k:ident) => { $b.$k };
    (@set $b:ident wp $x:ident) => { $b.weights.wp = $x };
    (@set $b:ident wv $x:ident) => { $b.weights.wv = $x };
    (@set $b:ident wc $x:ident) => { $b.weights.wc = $x };
    (@set $b:ident $k:ident $x:ident) => { $b.$k = $x };
}

keys!(
    /// The numeric keys of `[params]`.
    PhysKey, PhysParams {
    K => k, M => m, D0 => d0, Beta => beta, P0 => p0, Mu => mu, KC => k_c, Vmax => vmax,
    Alpha => alpha, AlphaV => alpha_v, Mass => mass, ObstacleRadius => obstacle_radius,
    DetectionRadius => detection_radius, BodyRadius => body_radius, DEps => d_eps,
    ACap => a_cap,
});

keys!(
    /// The numeric keys of `[controller]`.
    ControllerKey, ControllerConfig {
    Wp => wp, Wv => wv, Wc => wc, KappaT => kappa_t, ThetaIn => theta_in_deg,
    ThetaOut => theta_out_deg, StallWindow => stall_window, StallDistance => stall_distance,
    StallExitDistance => stall_exit_distance,
});

impl SettingKey {
    /// Every settable key, in block order.
    pub fn all() -> Vec<SettingKey> {
        PhysKey::ALL
            .iter()
            .map(|&(k, _)| SettingKey::Phys(k))
            .chain(
                ControllerKey::ALL
                    .iter()
                    .map(|&(k, _)| SettingKey::Controller(k)),
            )
            .collect()
    }

    /// The key as a scenario writes it, e.g. `params.d0`.
    pub fn name(self) -> String {
        format!("{}.{}", self.block(), self.field())
    }

    /// `params` or `controller`.
    pub fn block(self) -> &'static str {
        match self {
            SettingKey::Phys(_) => "params",
            SettingKey::Controller(_) => "controller",
        }
    }

    /// The key within its block, e.g. `d0`.
    pub fn field(self) -> &'static str {
        match self {
            SettingKey::Phys(k) => PhysKey::ALL.iter().find(|e| e.0 == k).expect("listed").1,
            SettingKey::Controller(k) => {
                ControllerKey::ALL
                    .iter()
                    .find(|e| e.0 == k)
                    .expect("listed")
                    .1
            }
        }
    }

    /// Parses `block.key`; the error lists what is allowed.
    pub fn parse(s: &str) -> Result<SettingKey, String> {
        SettingKey::all()
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<String> = SettingKey::all().iter().map(|k| k.name()).collect();
                format!(
                    "`{s}` is not a numeric scenario setting; allowed: {}",
                    names.join(", ")
                )
            })
    }

    /// One of the consensus weights (kept in a candidate's [`Weights`]).
    pub fn weight(self) -> bool {
        matches!(
            self,
            SettingKey::Controller(ControllerKey::Wp | ControllerKey::Wv | ControllerKey::Wc)
        )
    }

    /// Whether the setting is a whole number (none of the settable keys is).
    pub fn integer(self) -> bool {
        false
    }

    pub fn get(self, phys: &PhysParams, ctl: &ControllerConfig) -> f64 {
        match self {
            SettingKey::Phys(k) => k.get(phys),
            SettingKey::Controller(k) => k.get(ctl),
        }
    }

    /// Sets the raw value, unchecked (see [`Scenario::set`] for the checked setter).
    pub fn set(self, phys: &mut PhysParams, ctl: &mut ControllerConfig, x: f64) {
        match self {
            SettingKey::Phys(k) => k.set(phys, x),
            SettingKey::Controller(k) => k.set(ctl, x),
        }
    }
}

impl serde::Serialize for SettingKey {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.name())
    }
}

impl<'de> serde::Deserialize<'de> for SettingKey {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        SettingKey::parse(&s).map_err(serde::de::Error::custom)
    }
}

impl std::fmt::Display for SettingKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

/// Most non-weight settings one candidate can carry.
pub const MAX_SETTINGS: usize = 8;

/// The non-weight settings of one candidate: up to [`MAX_SETTINGS`] (key, value) pairs, applied
/// over the scenario's values. Fixed-size so that a candidate stays `Copy`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Settings {
    len: u8,
    keys: [Option<SettingKey>; MAX_SETTINGS],
    values: [f64; MAX_SETTINGS],
}

impl Settings {
    /// Adds `key = x`. Panics past [`MAX_SETTINGS`] (callers check the count up front).
    pub fn push(&mut self, key: SettingKey, x: f64) {
        let i = self.len as usize;
        assert!(i < MAX_SETTINGS, "at most {MAX_SETTINGS} settings");
        self.keys[i] = Some(key);
        self.values[i] = x;
        self.len += 1;
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// The pairs in the order they were added.
    pub fn iter(&self) -> impl Iterator<Item = (SettingKey, f64)> + '_ {
        (0..self.len as usize).map(|i| (self.keys[i].expect("set"), self.values[i]))
    }

    /// Writes every pair into the blocks.
    pub fn apply(&self, phys: &mut PhysParams, ctl: &mut ControllerConfig) {
        for (k, x) in self.iter() {
            k.set(phys, ctl, x);
        }
    }
}

impl Scenario {
    /// The current value of a setting.
    pub fn get(&self, key: SettingKey) -> f64 {
        key.get(&self.phys, &self.controller)
    }

    /// Sets `key` to `x` and re-checks its block (the loader's per-block validation), so an
    /// out-of-range value is the usual one-line error naming `block.key`. On error the
    /// scenario is unchanged. A controller key makes the controller custom (no preset label).
    pub fn set(&mut self, key: SettingKey, x: f64) -> Result<(), ScenarioError> {
        let (mut phys, mut ctl) = (self.phys, self.controller);
        key.set(&mut phys, &mut ctl, x);
        let ck = Checker { file: &self.source };
        match key {
            SettingKey::Phys(_) => ck.check_block("params", phys.validate())?,
            SettingKey::Controller(_) => ck.check_block("controller", ctl.validate())?,
        }
        self.phys = phys;
        if ctl != self.controller {
            self.controller = ctl;
            self.preset = None;
        }
        Ok(())
    }

    /// Sets every pair of `s` (checked as [`Scenario::set`]).
    pub fn set_all(&mut self, s: &Settings) -> Result<(), ScenarioError> {
        for (k, x) in s.iter() {
            self.set(k, x)?;
        }
        Ok(())
    }

    /// The scenario flown by a candidate: its weights and settings over this scenario's values
    /// (unchecked: the sweep checks its box up front).
    pub fn with_candidate(mut self, w: Weights, s: &Settings) -> Self {
        self.controller.weights = w;
        s.apply(&mut self.phys, &mut self.controller);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_round_trips_by_name_and_value() {
        let sc = Scenario::default_paper();
        for k in SettingKey::all() {
            assert_eq!(SettingKey::parse(&k.name()), Ok(k));
            let mut s = sc.clone();
            let x = sc.get(k);
            // A nearby value that every block accepts.
            let y = if k == SettingKey::Controller(ControllerKey::ThetaOut) {
                x * 1.01
            } else {
                x * 0.99
            };
            s.set(k, y).unwrap_or_else(|e| panic!("{k}: {e}"));
            assert_eq!(s.get(k), y, "{k}");
        }
        assert!(SettingKey::parse("params.nope")
            .unwrap_err()
            .contains("params.d0"));
    }

    #[test]
    fn an_out_of_range_value_is_the_blocks_error_and_changes_nothing() {
        let mut sc = Scenario::default_paper();
        let d0 = SettingKey::parse("params.d0").unwrap();
        let e = sc.set(d0, -1.0).unwrap_err().to_string();
        assert!(e.contains("params.d0") && e.contains("> 0"), "{e}");
        assert_eq!(sc.get(d0), 5.0);
        let wc = SettingKey::parse("controller.wc").unwrap();
        let e = sc.set(wc, 0.0).unwrap_err().to_string();
        assert!(e.contains("controller.wc"), "{e}");
    }
}
