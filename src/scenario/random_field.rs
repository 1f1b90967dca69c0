//! The `[random_field]` block: the constraints of the random obstacle fields (docs/model.md
//! section 5) that `sweep` and `validate --random-fields` draw. A variant is applied first and
//! every key given in the file overrides it.

use super::file::Point;
use super::layout::MAX_BODIES;
use super::overlay::{overlay, Overlaid};
use crate::model::check::{
    limits, require_at_most, require_coordinate, require_nonneg, require_positive,
};
use crate::model::motion::require_obstacle_speed;
use crate::model::ParamError;
use serde::{Deserialize, Serialize};

/// Constraints of the random-field generator. The defaults are the `default` variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FieldSpec {
    /// Number of obstacles, at most 64. Default 5.
    pub count: u32,
    /// Obstacle radius (m), in (0, 1e6]. Default 0.5.
    pub radius: f64,
    /// Centres are uniform in `[region_min, region_max]` (m), each coordinate within +-1e6.
    /// Default [-4, -4].
    pub region_min: [f64; 2],
    /// Upper corner of the centres' box (m), above `region_min` in both coordinates.
    /// Default [24, 24].
    pub region_max: [f64; 2],
    /// Minimum centre distance to every start and every target (m), above `radius` plus the UAV
    /// body radius (so no drawn obstacle touches a UAV at its start or target) and <= 1e6.
    /// Default 5.5.
    pub min_clearance: f64,
    /// Minimum distance between two centres (m), in [0, 1e6]. Default 8.
    pub min_separation: f64,
    /// Obstacle 0 lies within this distance of the start-centroid to target-centroid segment
    /// (m), in [0, 1e6]. Default 2.
    pub on_path_distance: f64,
    /// Rejection-sampling budget per obstacle, 1 to 1e6 (0 counts as 1). Default 5000.
    pub max_tries: u32,
    /// Speed range `[lo, hi]` (m/s) of moving obstacles, 0 <= lo <= hi <= 50: with hi > 0 each
    /// obstacle drifts at a speed uniform in the range, in a uniform direction, and bounces
    /// inside `[region_min, region_max]` (docs/model.md "Obstacle motion"). Default [0, 0]:
    /// the obstacles stand still.
    #[serde(
        skip_serializing_if = "is_still",
        deserialize_with = "crate::model::arrays::exact"
    )]
    pub obstacle_speed: [f64; 2],
}

fn is_still(s: &[f64; 2]) -> bool {
    *s == [0.0, 0.0]
}

impl Default for FieldSpec {
    fn default() -> Self {
        Self::standard()
    }
}

/// The variant a `[random_field]` block without `variant` starts from.
pub const DEFAULT_VARIANT: &str = "default";

impl FieldSpec {
    /// The default generator: 5 obstacles of 0.5 m in [-4, 24]^2, >= 5.5 m from starts and
    /// targets, >= 8 m apart, obstacle 0 within 2 m of the path.
    pub fn standard() -> Self {
        Self {
            count: 5,
            radius: 0.5,
            region_min: [-4.0, -4.0],
            region_max: [24.0, 24.0],
            min_clearance: 5.5,
            min_separation: 8.0,
            on_path_distance: 2.0,
            max_tries: 5000,
            obstacle_speed: [0.0, 0.0],
        }
    }

    /// The dense stress variant: region [2, 18]^2, centres >= 3 m apart. A variant sets only
    /// the keys of [`VariantKeys`].
    pub fn dense() -> Self {
        Self {
            region_min: [2.0, 2.0],
            region_max: [18.0, 18.0],
            min_separation: 3.0,
            ..Self::standard()
        }
    }

    /// The variant called `name` (`default`, also `standard`, or `dense`).
    pub fn variant(name: &str) -> Option<Self> {
        match name {
            "default" | "standard" => Some(Self::standard()),
            "dense" => Some(Self::dense()),
            _ => None,
        }
    }

    /// Checks every range and that the constraints can place obstacles clear of UAVs of body
    /// radius `body_radius` (m); the error names the first key out of range.
    pub fn validate(&self, body_radius: f64) -> Result<(), ParamError> {
        require_positive("radius", self.radius)?;
        require_coordinate("region_min", self.region_min)?;
        require_coordinate("region_max", self.region_max)?;
        require_nonneg("min_clearance", self.min_clearance)?;
        require_nonneg("min_separation", self.min_separation)?;
        require_nonneg("on_path_distance", self.on_path_distance)?;
        if !(self.region_min[0] < self.region_max[0] && self.region_min[1] < self.region_max[1]) {
            return Err(ParamError::new(
                "region_max",
                "must be above region_min in both coordinates",
            ));
        }
        for (key, x) in [
            ("radius", self.radius),
            ("min_clearance", self.min_clearance),
            ("min_separation", self.min_separation),
            ("on_path_distance", self.on_path_distance),
        ] {
            require_at_most(key, x, limits::LENGTH_MAX, "m")?;
        }
        let [lo, hi] = self.obstacle_speed;
        require_nonneg("obstacle_speed", lo)?;
        require_nonneg("obstacle_speed", hi)?;
        if lo > hi {
            return Err(ParamError::new(
                "obstacle_speed",
                format!("[{lo}, {hi}]: give [lo, hi] with lo <= hi"),
            ));
        }
        require_obstacle_speed("obstacle_speed", hi)?;
        let touch = self.radius + body_radius;
        if self.min_clearance <= touch {
            return Err(ParamError::new(
                "min_clearance",
                format!(
                    "{} m lets an obstacle touch a UAV at its start or target: it must be more than radius {} + body radius {body_radius} = {touch} m",
                    self.min_clearance, self.radius
                ),
            ));
        }
        if self.count as usize > MAX_BODIES {
            return Err(ParamError::new(
                "count",
                format!(
                    "{} obstacles; at most {MAX_BODIES} are supported",
                    self.count
                ),
            ));
        }
        if f64::from(self.max_tries) > MAX_TRIES {
            return Err(ParamError::new(
                "max_tries",
                format!("must be <= {MAX_TRIES:e}, got {}", self.max_tries),
            ));
        }
        Ok(())
    }
}

/// Margin (m) of the default region around the mission's starts and targets.
pub const MISSION_MARGIN_M: f64 = 4.0;

/// The default region of a scenario without a `[random_field]` block: the bounding box of its
/// starts and targets grown by [`MISSION_MARGIN_M`], so obstacles fall around the mission
/// whatever its heading.
pub fn mission_region(starts: &[[f64; 2]], targets: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in starts.iter().chain(targets) {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (
        [lo[0] - MISSION_MARGIN_M, lo[1] - MISSION_MARGIN_M],
        [hi[0] + MISSION_MARGIN_M, hi[1] + MISSION_MARGIN_M],
    )
}

fn centroid(p: &[[f64; 2]]) -> [f64; 2] {
    let n = p.len().max(1) as f64;
    let s = p.iter().fold([0.0, 0.0], |a, q| [a[0] + q[0], a[1] + q[1]]);
    [s[0] / n, s[1] / n]
}

/// A warning when the block's region misses the mission: the start or target centroid lies more
/// than [`MISSION_MARGIN_M`] outside it (e.g. the paper's diagonal box given to an east-bound
/// mission), so most drawn obstacles fall away from the path.
pub fn far_from_path(
    spec: &FieldSpec,
    starts: &[[f64; 2]],
    targets: &[[f64; 2]],
) -> Option<String> {
    let outside = |p: [f64; 2]| {
        let dx = (spec.region_min[0] - p[0])
            .max(p[0] - spec.region_max[0])
            .max(0.0);
        let dy = (spec.region_min[1] - p[1])
            .max(p[1] - spec.region_max[1])
            .max(0.0);
        dx.hypot(dy)
    };
    let (a, b) = (centroid(starts), centroid(targets));
    let d = outside(a).max(outside(b));
    (d > MISSION_MARGIN_M).then(|| {
        let (lo, hi) = mission_region(starts, targets);
        format!(
            "random_field: the region [{}, {}] x [{}, {}] lies up to {d:.1} m away from the mission (start centroid [{}, {}], target centroid [{}, {}]), so most random obstacles miss the path; give region_min = [{}, {}] and region_max = [{}, {}], or leave the block out to have the region follow the mission",
            spec.region_min[0], spec.region_max[0], spec.region_min[1], spec.region_max[1],
            a[0], a[1], b[0], b[1], lo[0], lo[1], hi[0], hi[1]
        )
    })
}

/// The largest rejection-sampling budget per obstacle: 64 obstacles of 1e6 tries each draw in
/// seconds.
const MAX_TRIES: f64 = 1e6;

overlay! {
    /// The `[random_field]` keys that a variant sets, as given in the file.
    pub struct VariantKeys {
        /// The variant's name; default [`DEFAULT_VARIANT`].
        variant: String,
        region_min: Point,
        region_max: Point,
        min_separation: f64,
    }
}

/// The `[random_field]` block as read: the variant's keys plus every other constraint.
pub type RandomFieldBlock = Overlaid<VariantKeys, FieldSpec>;

/// The checked generator constraints of a `[random_field]` block for UAVs of body radius
/// `body_radius` (m).
pub fn random_field(block: &RandomFieldBlock, body_radius: f64) -> Result<FieldSpec, ParamError> {
    let o = &block.overlay;
    let name = o.variant.as_deref().unwrap_or(DEFAULT_VARIANT);
    let base = FieldSpec::variant(name).ok_or_else(|| {
        ParamError::new(
            "variant",
            format!("unknown variant `{name}`; allowed: default, dense"),
        )
    })?;
    let mut spec = block.settings.clone();
    spec.region_min = o.region_min.map_or(base.region_min, |p| p.0);
    spec.region_max = o.region_max.map_or(base.region_max, |p| p.0);
    spec.min_separation = o.min_separation.unwrap_or(base.min_separation);
    spec.max_tries = spec.max_tries.max(1);
    spec.validate(body_radius)?;
    Ok(spec)
}
