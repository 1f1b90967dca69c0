//! The TOML file format, exactly as written by users: every field optional (defaults are
//! MODEL.md section 4), unknown keys rejected. Documented field by field in
//! `scenarios/README.md`.

use crate::model::{EscapeGv, Repulsion, TieBreakRef, VelocityClamp};
use crate::scenario::Preset;
use serde::{Deserialize, Serialize};

/// A planar point `[x, y]` (m or m/s); rejects any other length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point(pub [f64; 2]);

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        match v.as_slice() {
            [x, y] => Ok(Point([*x, *y])),
            _ => Err(serde::de::Error::custom(format!(
                "expected a point [x, y] of 2 numbers, got {} numbers",
                v.len()
            ))),
        }
    }
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub name: Option<String>,
    pub description: Option<String>,
    /// Keep exact duplicate obstacles (default: warn and drop them).
    pub allow_duplicates: Option<bool>,
    pub sim: Option<SimFile>,
    pub params: Option<ParamsFile>,
    pub controller: Option<ControllerFile>,
    pub graph: Option<GraphFile>,
    #[serde(default)]
    pub uav: Vec<UavFile>,
    #[serde(default)]
    pub obstacle: Vec<ObstacleFile>,
    pub random_field: Option<RandomFieldFile>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimFile {
    pub dt: Option<f64>,
    pub t_max: Option<f64>,
    pub arrival_tolerance: Option<f64>,
    pub velocity_clamp: Option<VelocityClamp>,
    pub trap_window: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParamsFile {
    pub k: Option<f64>,
    pub m: Option<f64>,
    pub d0: Option<f64>,
    pub beta: Option<f64>,
    pub p0: Option<f64>,
    pub mu: Option<f64>,
    pub k_c: Option<f64>,
    pub vmax: Option<f64>,
    pub alpha: Option<f64>,
    pub alpha_v: Option<f64>,
    pub mass: Option<f64>,
    pub obstacle_radius: Option<f64>,
    pub detection_radius: Option<f64>,
    pub body_radius: Option<f64>,
    pub d_eps: Option<f64>,
    pub a_cap: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    pub preset: Option<Preset>,
    pub repulsion: Option<Repulsion>,
    pub escape: Option<bool>,
    pub inter_uav: Option<bool>,
    pub fc_everywhere: Option<bool>,
    pub fc_smooth: Option<bool>,
    pub escape_gv: Option<EscapeGv>,
    pub tie_break: Option<bool>,
    pub tie_break_ref: Option<TieBreakRef>,
    pub kappa_t: Option<f64>,
    pub escape_target_term: Option<bool>,
    pub theta_in_deg: Option<f64>,
    pub theta_out_deg: Option<f64>,
    pub stall_fallback: Option<bool>,
    pub stall_window: Option<f64>,
    pub stall_distance: Option<f64>,
    pub stall_exit_distance: Option<f64>,
    pub wp: Option<f64>,
    pub wv: Option<f64>,
    pub wc: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GraphFile {
    /// paper | complete | ring | path | star
    pub family: Option<String>,
    pub adjacency: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct UavFile {
    pub start: Point,
    pub target: Point,
    pub velocity: Option<Point>,
    pub offset: Option<Point>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleFile {
    pub center: Point,
    pub radius: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RandomFieldFile {
    /// default | dense
    pub variant: Option<String>,
    pub count: Option<u32>,
    pub radius: Option<f64>,
    pub region_min: Option<Point>,
    pub region_max: Option<Point>,
    pub min_clearance: Option<f64>,
    pub min_separation: Option<f64>,
    pub on_path_distance: Option<f64>,
    pub max_tries: Option<u32>,
}
