//! The `[random_field]` block: the constraints of the random obstacle fields (docs/model.md
//! section 5) that `sweep` and `validate --random-fields` draw. A variant is applied first and
//! every key given in the file overrides it.

use super::file::Point;
use super::layout::MAX_BODIES;
use super::overlay::{overlay, Overlaid};
use crate::model::params::{
    limits, require_at_most, require_coordinate, require_nonneg, require_positive,
};
use crate::model::ParamError;
use serde::{Deserialize, Serialize};

/// Constraints of the random-field generator. The defaults are the `default` variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
