//! The TOML file format as written by users: every key optional except the UAVs' start and
//! target, unknown keys rejected. The settings blocks deserialize straight into their structs
//! (`SimSettings`, `PhysParams`, `ControllerConfig`, `FieldSpec`), whose doc comments give each
//! key's unit, range and default; documented key by key in `scenarios/README.md`.

use crate::model::{Disturbance, PhysParams, SimSettings};
use crate::scenario::controller::ControllerBlock;
use crate::scenario::random_field::RandomFieldBlock;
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

/// A whole scenario file; the loader checks it into a [`crate::scenario::Scenario`].
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Label in reports; default the file path.
    pub name: Option<String>,
    /// Free text; default empty.
    pub description: Option<String>,
    /// Keep exact duplicate obstacles; default false: warn and drop them.
    #[serde(default)]
    pub allow_duplicates: bool,
    #[serde(default)]
    pub sim: SimSettings,
    #[serde(default)]
    pub params: PhysParams,
    #[serde(default)]
    pub controller: ControllerBlock,
    #[serde(default)]
    pub graph: GraphFile,
    #[serde(default)]
    pub uav: Vec<UavFile>,
    #[serde(default)]
    pub obstacle: Vec<ObstacleFile>,
    pub random_field: Option<RandomFieldBlock>,
    /// Sensing, communication, wind and actuation disturbances; default all off.
    #[serde(default)]
    pub disturbance: Disturbance,
}

/// The `[graph]` block: a named family or an explicit adjacency matrix, not both.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraphFile {
    /// `paper`, `complete`, `ring`, `path` or `star`; default `paper` for 4 UAVs, else
    /// `complete`.
    pub family: Option<String>,
    /// n x n, 0/1, symmetric, zero diagonal, connected.
    pub adjacency: Option<Vec<Vec<f64>>>,
}

/// One `[[uav]]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UavFile {
    /// Initial position (m).
    pub start: Point,
    /// Target x_g,i (m).
    pub target: Point,
    /// Initial velocity (m/s); default [1, 1].
    pub velocity: Option<Point>,
    /// Formation offset delta_i (m), given for every UAV or for none; default the start minus
    /// the start of UAV 1.
    pub offset: Option<Point>,
}

/// One `[[obstacle]]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleFile {
    /// Centre (m) at t = 0; required unless `waypoints` is given (the obstacle then starts at
    /// the first waypoint, and a given `center` must equal it).
    pub center: Option<Point>,
    /// Radius (m), > 0; default `params.obstacle_radius`.
    pub radius: Option<f64>,
    /// Constant velocity (m/s), at most 50 m/s; default none (the obstacle stands still).
    pub velocity: Option<Point>,
    /// Closed polyline (m), 2 to 64 points, travelled at `speed` from the first point back to
    /// it; not with `velocity`.
    pub waypoints: Option<Vec<Point>>,
    /// Speed along `waypoints` (m/s), in (0, 50].
    pub speed: Option<f64>,
    /// With `velocity`: the box `[[x_min, y_min], [x_max, y_max]]` (m) inside which the centre
    /// bounces (specular reflection at each wall); it must hold `center`.
    #[serde(default, deserialize_with = "crate::model::arrays::exact_opt")]
    pub bounce: Option<[Point; 2]>,
}
