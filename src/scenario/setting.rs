//! Key-addressed settings of a checked scenario: `params.d0 = 4` applied to a [`Scenario`]
//! as if the file had said it, with the loader's checks and its one-line errors. The keys are
//! those of the `[sim]`, `[params]` and `[controller]` blocks (scenarios/README.md); a bare
//! key (`d0`) names the one block that has it.

use super::error::Checker;
use super::overlay::struct_fields;
use super::{layout, Scenario, ScenarioError};
use crate::model::{ControllerConfig, PhysParams, SimSettings};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The blocks a setting may address, in the order a bare key is looked up.
const BLOCKS: [&str; 3] = ["sim", "params", "controller"];

/// The `[controller]` keys that live in its weights.
const WEIGHT_KEYS: [&str; 3] = ["wp", "wv", "wc"];

/// The keys of `block` that a setting may change.
fn keys(block: &str) -> Vec<&'static str> {
    match block {
        "sim" => struct_fields::<SimSettings>().to_vec(),
        // Obstacles without a radius took `obstacle_radius` when the file was read.
        "params" => struct_fields::<PhysParams>()
            .iter()
            .copied()
            .filter(|k| *k != "obstacle_radius")
            .collect(),
        "controller" => {
            let mut k = struct_fields::<ControllerConfig>().to_vec();
            k.extend(WEIGHT_KEYS);
            k
        }
        _ => Vec::new(),
    }
}

/// `(block, key)` of a dotted or bare key.
fn resolve(key: &str, ck: &Checker) -> Result<(&'static str, String), ScenarioError> {
    if let Some((block, k)) = key.split_once('.') {
        let Some(b) = BLOCKS.iter().copied().find(|b| *b == block) else {
            return Err(ck.err(
                key,
                format!("unknown block `{block}`; settings address sim, params or controller"),
            ));
        };
        if !keys(b).contains(&k) {
            let allowed = keys(b).join(", ");
            return Err(ck.err(key, format!("unknown key of [{b}]; allowed: {allowed}")));
        }
        return Ok((b, k.to_string()));
    }
    match BLOCKS.iter().copied().find(|b| keys(b).contains(&key)) {
        Some(b) => Ok((b, key.to_string())),
        None if key == "obstacle_radius" => Err(ck.err(
            "params.obstacle_radius",
            "applies when the scenario file is read (to obstacles without a radius); set it in the file",
        )),
        None => Err(ck.err(
            key,
            "unknown key; give a key of [sim], [params] or [controller] (scenarios/README.md), e.g. params.d0",
        )),
    }
}

/// `block` with `key` set to `value`, through the block's own deserializer (so a wrong type is
/// refused as in a file).
fn set<T: Serialize + DeserializeOwned>(
    block: &T,
    key: &str,
    value: toml::Value,
    field: &str,
    ck: &Checker,
) -> Result<T, ScenarioError> {
    let toml::Value::Table(mut table) =
        toml::Value::try_from(block).map_err(|e| ck.err(field, e.to_string()))?
    else {
        return Err(ck.err(field, "a settings block is a table"));
    };
    // Fields the file does not give directly (the controller's weights table) stay out.
    let fields = struct_fields::<T>();
    table.retain(|k, _| fields.contains(&k));
    table.insert(key.to_string(), value);
    toml::Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| ck.err(field, e.message().trim().to_string()))
}

fn as_f64(value: &toml::Value, field: &str, ck: &Checker) -> Result<f64, ScenarioError> {
    match value {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        other => Err(ck.err(
            field,
            format!("invalid type: {}, expected a number", other.type_str()),
        )),
    }
}

impl Scenario {
    /// The scenario with one setting changed, checked as the loader checks a file: `key` is
    /// `block.key` (`params.d0`, `controller.wp`, `sim.dt`) or a bare key of one block. A key
    /// the controller preset sets (repulsion, escape, inter_uav, wp, wv, wc) makes the
    /// controller custom unless the value is the preset's (weights keep the preset, as
    /// [`Scenario::with_weights`] does). Errors name `block.key`.
    pub fn with_setting(&self, key: &str, value: toml::Value) -> Result<Scenario, ScenarioError> {
        let ck = Checker { file: &self.source };
        let (block, k) = resolve(key, &ck)?;
        let field = format!("{block}.{k}");
        let mut sc = self.clone();
        match block {
            "sim" => {
                sc.sim = set(&sc.sim, &k, value, &field, &ck)?;
                ck.check_block("sim", sc.sim.validate())?;
                layout::mission(&sc.uavs, &sc.sim, &ck)?;
            }
            "params" => {
                sc.phys = set(&sc.phys, &k, value, &field, &ck)?;
                ck.check_block("params", sc.phys.validate())?;
                layout::placement(&sc.uavs, &sc.obstacles, &sc.phys, &ck)?;
                if let Some(spec) = &sc.random_field {
                    ck.check_block("random_field", spec.validate(sc.phys.body_radius))?;
                }
            }
            _ => {
                if WEIGHT_KEYS.contains(&k.as_str()) {
                    let x = as_f64(&value, &field, &ck)?;
                    let w = &mut sc.controller.weights;
                    match k.as_str() {
                        "wp" => w.wp = x,
                        "wv" => w.wv = x,
                        _ => w.wc = x,
                    }
                } else {
                    let weights = sc.controller.weights;
                    sc.controller = set(&sc.controller, &k, value, &field, &ck)?;
                    sc.controller.weights = weights;
                }
                ck.check_block("controller", sc.controller.validate())?;
                // Other weights keep the preset (its label then shows them, as `--weights` does);
                // another law, escape or inter-UAV switch does not.
                if let Some(p) = sc.preset {
                    let mut c = sc.controller;
                    p.apply(&mut c);
                    c.weights = sc.controller.weights;
                    if c != sc.controller {
                        sc.preset = None;
                    }
                }
            }
        }
        Ok(sc)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_setting_is_checked_like_the_file_and_named_in_the_error() {
        let sc = Scenario::default_paper();
        let d0 = sc
            .with_setting("params.d0", toml::Value::Float(4.0))
            .unwrap();
        assert_eq!(d0.phys.d0, 4.0);
        assert_eq!(d0.with_setting("d0", 3.into()).unwrap().phys.d0, 3.0);
        let e = sc.with_setting("params.d0", (-1.0).into()).unwrap_err();
        assert_eq!(e.field, "params.d0");
        assert!(e.msg.contains("> 0"), "{e}");
        let e = sc.with_setting("sim.dt", "fast".into()).unwrap_err();
        assert_eq!(e.field, "sim.dt");
        let e = sc.with_setting("params.nope", 1.into()).unwrap_err();
        assert!(e.msg.contains("allowed") && e.msg.contains("d0"), "{e}");
        // Cross-block checks run too: a body that now reaches an obstacle at a start.
        let e = sc
            .with_setting("params.body_radius", 1e5.into())
            .unwrap_err();
        assert!(e.field.starts_with("uav["), "{e}");
    }

    #[test]
    fn a_switch_the_preset_sets_makes_the_controller_custom() {
        let sc = Scenario::default_paper();
        assert!(sc.preset.is_some());
        let w = sc.with_setting("controller.wp", 3.0.into()).unwrap();
        assert_eq!(w.controller.weights.wp, 3.0);
        assert_eq!(w.preset, sc.preset);
        assert!(
            w.controller_label().contains("wp=3"),
            "{}",
            w.controller_label()
        );
        let same = sc.with_setting("escape", true.into()).unwrap();
        assert_eq!(same.preset, sc.preset);
        let off = sc.with_setting("escape", false.into()).unwrap();
        assert!(!off.controller.escape && off.preset.is_none());
        let e = sc.with_setting("wc", 0.0.into()).unwrap_err();
        assert_eq!(e.field, "controller.wc");
    }
}
