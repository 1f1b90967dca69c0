//! The checks every settings block shares: a value's key and what is allowed in one
//! [`ParamError`], finite / positive / bounded numbers and points, and the validation limits of
//! docs/model.md 4. The parameter blocks ([`super::params`]), the disturbance model
//! ([`super::disturbance`]), obstacle motion and the scenario's layout all use them.

/// A parameter outside its allowed range: the key as a scenario writes it and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {msg}")]
pub struct ParamError {
    pub field: String,
    pub msg: String,
}

impl ParamError {
    pub fn new(field: &str, msg: impl Into<String>) -> Self {
        Self {
            field: field.to_string(),
            msg: msg.into(),
        }
    }
}

/// `x` when it is a finite number.
pub fn require_finite(field: &str, x: f64) -> Result<f64, ParamError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(ParamError::new(
            field,
            format!("must be a finite number, got {x}"),
        ))
    }
}

/// `x` when it is finite and > 0.
pub fn require_positive(field: &str, x: f64) -> Result<f64, ParamError> {
    require_finite(field, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(ParamError::new(field, format!("must be > 0, got {x}")))
    }
}

/// `x` when it is finite and >= 0.
pub fn require_nonneg(field: &str, x: f64) -> Result<f64, ParamError> {
    require_finite(field, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(ParamError::new(field, format!("must be >= 0, got {x}")))
    }
}

/// Validation limits (docs/model.md section 4, "Validation limits"). They keep every quantity
/// of an accepted scenario finite in f32 and f64 through a whole episode: positions stay within
/// `COORD_MAX + SPEED_MAX * dt * MAX_STEPS <= 5e8 m` (the speed is clamped), so a linear term of
/// at most `GAIN_MAX` per metre, summed over 64 neighbours, stays below 1e17 m/s^2 and its square
/// below f32's 3.4e38; the capped fields are bounded by `A_CAP_MAX`.
pub mod limits {
    /// Largest |coordinate| of a start, target, offset, obstacle centre or field corner (m).
    pub const COORD_MAX: f64 = 1e6;
    /// Largest length parameter (radii, tolerances, distances) (m).
    pub const LENGTH_MAX: f64 = 1e6;
    /// Smallest distance clamp `d_eps` (m): `m / d_eps^3` stays finite in f32.
    pub const D_EPS_MIN: f64 = 1e-6;
    /// Largest speed limit and initial velocity component (m/s).
    pub const SPEED_MAX: f64 = 1e3;
    /// Largest acceleration per metre or per m/s of a linear term: `k / M`, `alpha`, `wp / wc`
    /// (s^-2), `alpha_v`, `wv / wc` (s^-1).
    pub const GAIN_MAX: f64 = 1e6;
    /// Largest gain of a capped field, `m` (N m) and `k_c` (N).
    pub const FIELD_GAIN_MAX: f64 = 1e12;
    /// UAV mass range (kg).
    pub const MASS_MIN: f64 = 1e-3;
    pub const MASS_MAX: f64 = 1e12;
    /// Largest field cap `a_cap` (m/s^2).
    pub const A_CAP_MAX: f64 = 1e9;
    /// Largest exponent `beta`, `mu` (-) and tie-break gain `kappa_t` (-).
    pub const EXPONENT_MAX: f64 = 1e3;
    /// `ln` of the largest power `(p0 / d_eps)^mu` the inter-UAV field may reach: f32 overflows
    /// above e^88.7.
    pub const LN_POWER_MAX: f64 = 88.0;
    /// Control weight `wc` range (-): `1 / (2 wc^2)` stays below 5e5.
    pub const WC_MIN: f64 = 1e-3;
    pub const WC_MAX: f64 = 1e6;
    /// Largest stall window (s).
    pub const WINDOW_MAX: f64 = 1e6;
    /// Most steps of an episode (`t_max / dt`) and of a trap window (`trap_window / dt`).
    pub const MAX_STEPS: f64 = 1e7;
}

/// `x` when it is at most `max` (the checks of finiteness and sign come first).
pub fn require_at_most(field: &str, x: f64, max: f64, unit: &str) -> Result<f64, ParamError> {
    if x <= max {
        Ok(x)
    } else {
        Err(ParamError::new(
            field,
            format!(
                "must be <= {max:e}{} (validation limit, docs/model.md 4), got {}",
                with_space(unit),
                num(x)
            ),
        ))
    }
}

/// `x` when it is at least `min` (the checks of finiteness and sign come first).
pub fn require_at_least(field: &str, x: f64, min: f64, unit: &str) -> Result<f64, ParamError> {
    if x >= min {
        Ok(x)
    } else {
        Err(ParamError::new(
            field,
            format!(
                "must be >= {min:e}{} (validation limit, docs/model.md 4), got {}",
                with_space(unit),
                num(x)
            ),
        ))
    }
}

/// `x` for a message: plain when short, in exponent form when far from 1 (`1e300`).
pub fn num(x: f64) -> String {
    if x != 0.0 && !(1e-5..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn with_space(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// `p` when both coordinates are finite and within `limits::COORD_MAX` (m).
pub fn require_coordinate(field: &str, p: [f64; 2]) -> Result<[f64; 2], ParamError> {
    require_bounded_point(field, p, limits::COORD_MAX, "m")
}

/// `v` when both components are finite and within `limits::SPEED_MAX` (m/s).
pub fn require_velocity(field: &str, v: [f64; 2]) -> Result<[f64; 2], ParamError> {
    require_bounded_point(field, v, limits::SPEED_MAX, "m/s")
}

fn require_bounded_point(
    field: &str,
    p: [f64; 2],
    max: f64,
    unit: &str,
) -> Result<[f64; 2], ParamError> {
    require_point(field, p)?;
    if p.iter().all(|c| c.abs() <= max) {
        Ok(p)
    } else {
        Err(ParamError::new(
            field,
            format!(
                "[{}, {}] is out of range: each component must be within +-{max:e} {unit} (validation limit, docs/model.md 4)",
                num(p[0]), num(p[1])
            ),
        ))
    }
}

/// The number of steps `span / dt`, at most `limits::MAX_STEPS`; `field` is the span's key.
pub(crate) fn require_steps(field: &str, span: f64, dt: f64) -> Result<(), ParamError> {
    let steps = span / dt;
    if steps <= limits::MAX_STEPS {
        Ok(())
    } else {
        Err(ParamError::new(
            field,
            format!(
                "sim.{field} / sim.dt = {steps:.3e} steps; at most {:e} are allowed (validation limit, docs/model.md 4): raise sim.dt or lower sim.{field}",
                limits::MAX_STEPS
            ),
        ))
    }
}

/// `p` when both coordinates are finite.
pub fn require_point(field: &str, p: [f64; 2]) -> Result<[f64; 2], ParamError> {
    if p.iter().all(|v| v.is_finite()) {
        Ok(p)
    } else {
        Err(ParamError::new(
            field,
            format!(
                "must be two finite numbers [x, y], got [{}, {}]",
                p[0], p[1]
            ),
        ))
    }
}
