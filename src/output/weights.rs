//! The tuned-controller file (`best.toml` of a sweep): a `[controller]` block with wp, wv, wc,
//! and every other setting the sweep varied in its own block (`[params] k_c = ...`,
//! `[controller] kappa_t = ...`), which `run`, `validate`, `compare` and `robustness` accept
//! with `--weights`. A file with the weights alone is the common case.

use crate::error::{Error, Result};
use crate::model::Weights;
use std::path::Path;

/// Most settings besides the weights a file may carry (a sweep varies at most 8).
pub const MAX_FILE_SETTINGS: usize = 64;

/// What a tuned-controller file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Tuned {
    pub weights: Weights,
    /// Every other setting as (dotted scenario key, value), in file order; applied over a
    /// scenario with [`crate::Scenario::with_setting`], whose checks they pass through.
    pub settings: Vec<(String, toml::Value)>,
}

/// Reads a weights file; every weight must be finite, wp, wv >= 0 and wc > 0.
pub fn load(path: &Path) -> Result<Weights> {
    Ok(load_tuned(path)?.weights)
}

/// Reads a tuned-controller file: the weights (as [`load`]) and the other settings, unchecked
/// until applied to a scenario.
pub fn load_tuned(path: &Path) -> Result<Tuned> {
    let text = crate::scenario::source::read_input(path).map_err(|e| {
        use crate::scenario::source::InputError;
        match e {
            InputError::Io(e) => Error::io(path, format!("cannot read weights file: {e}")),
            e => Error::io(path, format!("weights file: {e}")),
        }
    })?;
    parse(&text).map_err(|e| Error::io(path, e))
}

fn parse(text: &str) -> std::result::Result<Tuned, String> {
    let not_weights =
        |why: String| format!("not a weights file ([controller] with wp, wv, wc): {why}");
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| not_weights(e.message().into()))?;
    let Some(toml::Value::Table(mut ctl)) = table.remove("controller") else {
        return Err(not_weights("no [controller] block".into()));
    };
    let mut weight = |name: &str| -> std::result::Result<f64, String> {
        let v = match ctl.remove(name) {
            Some(toml::Value::Float(x)) => x,
            Some(toml::Value::Integer(i)) => i as f64,
            Some(_) => return Err(format!("controller.{name} is not a number")),
            None => return Err(not_weights(format!("controller.{name} is missing"))),
        };
        let ok = if name == "wc" { v > 0.0 } else { v >= 0.0 };
        if !v.is_finite() || !ok {
            return Err(format!(
                "controller.{name} = {v} is not allowed (wp, wv >= 0, wc > 0, finite)"
            ));
        }
        Ok(v)
    };
    let weights = Weights {
        wp: weight("wp")?,
        wv: weight("wv")?,
        wc: weight("wc")?,
    };
    match ctl.remove("note") {
        None | Some(toml::Value::String(_)) => {}
        Some(_) => return Err("controller.note is not a string".into()),
    }
    let mut settings = Vec::new();
    flatten("controller", ctl, &mut settings)?;
    for (block, v) in table {
        match v {
            toml::Value::Table(t) => flatten(&block, t, &mut settings)?,
            _ => return Err(format!("`{block}` is not a block; allowed: [controller], [params], [sim] and the scenario's other blocks")),
        }
    }
    if settings.len() > MAX_FILE_SETTINGS {
        return Err(format!(
            "{} settings besides the weights; allowed at most {MAX_FILE_SETTINGS}",
            settings.len()
        ));
    }
    Ok(Tuned { weights, settings })
}

/// The leaves of `t` as dotted keys under `prefix` (nested tables give `a.b.c`).
fn flatten(
    prefix: &str,
    t: toml::Table,
    out: &mut Vec<(String, toml::Value)>,
) -> std::result::Result<(), String> {
    for (k, v) in t {
        let key = format!("{prefix}.{k}");
        match v {
            toml::Value::Table(t) => flatten(&key, t, out)?,
            v => {
                if out.len() >= MAX_FILE_SETTINGS {
                    return Err(format!(
                        "more than {MAX_FILE_SETTINGS} settings besides the weights"
                    ));
                }
                out.push((key, v));
            }
        }
    }
    Ok(())
}

/// Renders a tuned-controller file: the weights and a provenance note in `[controller]`, each
/// other setting (dotted scenario key, value) in its block.
pub fn to_toml(w: &Weights, settings: &[(String, f64)], note: Option<&str>) -> String {
    let mut root = toml::Table::new();
    let mut ctl = toml::Table::new();
    ctl.insert("wp".into(), w.wp.into());
    ctl.insert("wv".into(), w.wv.into());
    ctl.insert("wc".into(), w.wc.into());
    if let Some(n) = note {
        ctl.insert("note".into(), n.into());
    }
    root.insert("controller".into(), ctl.into());
    for (key, x) in settings {
        let mut parts: Vec<&str> = key.split('.').collect();
        let leaf = parts.pop().unwrap_or_default();
        let mut t = &mut root;
        for p in parts {
            t = t
                .entry(p)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .expect("setting keys name blocks, never values");
        }
        t.insert(leaf.into(), (*x).into());
    }
    toml::to_string(&root).expect("weights serialise")
}

/// Writes a tuned-controller file (atomically).
pub fn save(
    path: &Path,
    w: &Weights,
    settings: &[(String, f64)],
    note: Option<&str>,
) -> Result<()> {
    crate::output::rundir::write_bytes(path, to_toml(w, settings, note).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_round_trip_through_their_blocks() {
        let w = Weights {
            wp: 2.5,
            wv: 3.0,
            wc: 0.75,
        };
        let set = vec![
            ("params.k_c".to_string(), 1.25),
            ("controller.kappa_t".to_string(), 0.5),
            ("disturbance.sensing.position_sigma".to_string(), 0.1),
        ];
        let t = parse(&to_toml(&w, &set, Some("seed 1"))).unwrap();
        assert_eq!(t.weights, w);
        let mut got: Vec<(String, f64)> = t
            .settings
            .iter()
            .map(|(k, v)| (k.clone(), v.as_float().unwrap()))
            .collect();
        got.sort_by(|a, b| a.0.cmp(&b.0));
        let mut want = set.clone();
        want.sort_by(|a, b| a.0.cmp(&b.0));
        assert_eq!(got, want);
    }

    #[test]
    fn a_weights_only_file_has_no_settings_and_bad_files_say_why() {
        let t = parse("[controller]\nwp = 2\nwv = 4.0\nwc = 0.5\nnote = \"x\"\n").unwrap();
        assert!(t.settings.is_empty());
        for (text, why) in [
            ("[params]\nk_c = 1\n", "no [controller]"),
            ("[controller]\nwp = 2\nwv = 4\n", "wc is missing"),
            ("[controller]\nwp = -1\nwv = 4\nwc = 1\n", "not allowed"),
            ("[controller]\nwp = 1\nwv = 4\nwc = 1\nnote = 3\n", "note"),
            (
                "x = 1\n[controller]\nwp = 1\nwv = 4\nwc = 1\n",
                "not a block",
            ),
        ] {
            let e = parse(text).unwrap_err();
            assert!(e.contains(why), "{text:?}: {e}");
        }
    }
}
