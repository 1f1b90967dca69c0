//! Numeric parameters (MODEL.md section 4). The `f64` structs are what a scenario holds; the
//! generic [`Params`] is the flattened, precomputed form the per-step law reads, instantiated at
//! `f64` for scenario runs and `f32` for sweeps.

use crate::real::Real;
use serde::{Deserialize, Serialize};

/// Velocity saturation (MODEL.md 1, 8.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum VelocityClamp {
    /// Each component clamped to `[-vmax, vmax]` (default; the paper plots vx and vy).
    #[default]
    Axis,
    /// `||v|| <= vmax`.
    Norm,
}

/// Obstacle repulsion law (MODEL.md 3.2 / 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Repulsion {
    /// Khatib: `m (1/d - 1/d0) / d^2`.
    Conventional,
    /// Power function: `m (1/d - 1/d0) (d0/d)^beta`.
    Improved,
}

/// The velocity part `g_v` of the avoidance term used in ESCAPE (MODEL.md 3.8, 8.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EscapeGv {
    /// `g_v,i = grad g(x_i)`: a barrier that pushes away from the obstacle (default).
    Gradient,
    /// `g_v,i = G_i sum_j a_ij (v_i - v_j)`: the paper's literal formula.
    Literal,
}

/// Reference of the tie-break tangent (MODEL.md 3.9).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TieBreakRef {
    /// Tangent about the nearest obstacle (MODEL.md's literal rule).
    Nearest,
    /// Tangent to the net barrier gradient: the same as `nearest` when one obstacle is within
    /// R, and it goes around a cluster instead of into the gap between two obstacles (default).
    Gradient,
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimSettings {
    /// Integration step (s).
    pub dt: f64,
    /// Mission timeout T_max (s).
    pub t_max: f64,
    /// Arrival tolerance eps_arr (m): all UAVs within it of their targets ends the mission.
    pub arrival_tolerance: f64,
    pub velocity_clamp: VelocityClamp,
    /// A run is declared trapped (and stopped) when no UAV that has not arrived moved more than
    /// `stall_distance` over this many seconds (s).
    pub trap_window: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            dt: 0.01,
            t_max: 60.0,
            arrival_tolerance: 0.5,
            velocity_clamp: VelocityClamp::Axis,
            trap_window: 5.0,
        }
    }
}

/// Physical and field parameters (MODEL.md table 4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhysParams {
    /// Attraction gain k (N/m).
    pub k: f64,
    /// Repulsion gain m (N m).
    pub m: f64,
    /// Repulsive field radius d0 (m).
    pub d0: f64,
    /// Power of the improved repulsion beta (-).
    pub beta: f64,
    /// Inter-UAV field radius p0 (m).
    pub p0: f64,
    /// Inter-UAV field exponent mu (-).
    pub mu: f64,
    /// Inter-UAV field gain k_c (N); 50 = M (default), 1 = literal paper.
    pub k_c: f64,
    /// Speed limit vmax (m/s).
    pub vmax: f64,
    /// Target term gain alpha (s^-2).
    pub alpha: f64,
    /// Absolute velocity damping alpha_v (s^-1); 0 = literal paper.
    pub alpha_v: f64,
    /// UAV mass M (kg).
    pub mass: f64,
    /// Default obstacle radius r (m), used when an obstacle gives none.
    pub obstacle_radius: f64,
    /// Detection radius R of the avoidance barrier g (m).
    pub detection_radius: f64,
    /// UAV body radius rho (m).
    pub body_radius: f64,
    /// Distance clamp before division d_eps (m).
    pub d_eps: f64,
    /// Cap on any field acceleration a_cap (m/s^2).
    pub a_cap: f64,
}

impl Default for PhysParams {
    fn default() -> Self {
        Self {
            k: 10.0,
            m: 40.0,
            d0: 5.0,
            beta: 20.0,
            p0: 0.8,
            mu: 2.0,
            k_c: 50.0,
            vmax: 3.0,
            alpha: 0.11,
            alpha_v: 2.0 * 0.11f64.sqrt(),
            mass: 50.0,
            obstacle_radius: 0.5,
            detection_radius: 5.0,
            body_radius: 0.05,
            d_eps: 1e-3,
            a_cap: 1e6,
        }
    }
}

/// Consensus weights wp, wv, wc (MODEL.md 3.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    pub wp: f64,
    pub wv: f64,
    pub wc: f64,
}

impl Weights {
    /// HJB "optimal" weights of the paper (2, 4, 0.5).
    pub const OPTIMAL: Weights = Weights {
        wp: 2.0,
        wv: 4.0,
        wc: 0.5,
    };
    /// The paper's control group (1, 1, 1).
    pub const NON_OPTIMAL: Weights = Weights {
        wp: 1.0,
        wv: 1.0,
        wc: 1.0,
    };

    /// `R1 >= 0` condition of MODEL.md 3.7: `wv^2 lambda_2 >= 2 wp wc`.
    pub fn r1_nonnegative(&self, lambda2: f64) -> bool {
        self.wv * self.wv * lambda2 >= 2.0 * self.wp * self.wc
    }
}

/// The hybrid law's switches (MODEL.md 3.9, 8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    pub repulsion: Repulsion,
    /// ESCAPE mode enabled.
    pub escape: bool,
    /// Inter-UAV repulsion enabled.
    pub inter_uav: bool,
    /// Apply F_c in every mode (true, MODEL.md 8.5) or only in APF mode (paper).
    pub fc_everywhere: bool,
    /// Smooth inter-UAV field `k_c ((p0/r)^mu - 1)` instead of the literal jump at p0.
    pub fc_smooth: bool,
    pub escape_gv: EscapeGv,
    /// Tangential tie-break in ESCAPE (MODEL.md 3.9).
    pub tie_break: bool,
    /// What the tie-break's tangent turns about.
    pub tie_break_ref: TieBreakRef,
    /// Tie-break gain kappa_t (-).
    pub kappa_t: f64,
    /// Keep the target term -alpha (x - x_g) of phi in ESCAPE (MODEL.md 8.11; the paper's law).
    pub escape_target_term: bool,
    /// S1 entry angle theta_in (deg).
    pub theta_in_deg: f64,
    /// S1 exit angle theta_out (deg).
    pub theta_out_deg: f64,
    /// Stall fallback of the S1 detector.
    pub stall_fallback: bool,
    /// Stall test window (s); positions are compared at this period.
    pub stall_window: f64,
    /// A UAV that moved less than this over one window is stalled (m).
    pub stall_distance: f64,
    /// A stall-triggered ESCAPE ends after moving this far from its entry point (m).
    pub stall_exit_distance: f64,
    pub weights: Weights,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            repulsion: Repulsion::Improved,
            escape: true,
            inter_uav: true,
            fc_everywhere: true,
            fc_smooth: false,
            escape_gv: EscapeGv::Gradient,
            tie_break: true,
            tie_break_ref: TieBreakRef::Gradient,
            kappa_t: 1.0,
            escape_target_term: true,
            theta_in_deg: 5.0,
            theta_out_deg: 10.0,
            stall_fallback: true,
            stall_window: 1.0,
            stall_distance: 0.1,
            stall_exit_distance: 1.0,
            weights: Weights::OPTIMAL,
        }
    }
}

/// Everything the per-step law needs, precomputed and converted to `T`. Built once per episode
/// (cheap: no allocation).
#[derive(Debug, Clone, Copy)]
pub struct Params<T> {
    pub dt: T,
    pub vmax: T,
    pub clamp_norm: bool,
    pub k: T,
    pub m: T,
    /// ln m, for the improved repulsion in log space.
    pub ln_m: T,
    pub d0: T,
    pub inv_d0: T,
    pub ln_d0: T,
    pub beta: T,
    pub p0: T,
    pub mu: T,
    pub k_c: T,
    pub alpha: T,
    pub alpha_v: T,
    pub inv_mass: T,
    pub ln_mass: T,
    pub body_radius: T,
    pub detection_radius: T,
    pub d_eps: T,
    pub a_cap: T,
    pub ln_a_cap: T,
    /// wp / wc (s^-2).
    pub kp: T,
    /// wv / wc (s^-1).
    pub kv: T,
    /// 1 / (2 wc^2).
    pub inv_2wc2: T,
    pub improved: bool,
    pub escape: bool,
    pub inter_uav: bool,
    pub fc_everywhere: bool,
    pub fc_smooth: bool,
    pub gv_literal: bool,
    pub tie_break: bool,
    pub tie_break_gradient: bool,
    pub kappa_t: T,
    pub escape_target_term: bool,
    pub cos_in: T,
    pub cos_out: T,
    pub stall_fallback: bool,
    /// Steps per stall window (>= 1).
    pub stall_steps: u32,
    pub stall_distance: T,
    pub stall_exit_distance: T,
    pub arrival_tolerance: T,
}

impl<T: Real> Params<T> {
    pub fn new(sim: &SimSettings, p: &PhysParams, c: &ControllerConfig) -> Self {
        let w = c.weights;
        Self {
            dt: T::of(sim.dt),
            vmax: T::of(p.vmax),
            clamp_norm: sim.velocity_clamp == VelocityClamp::Norm,
            k: T::of(p.k),
            m: T::of(p.m),
            ln_m: T::of(p.m.ln()),
            d0: T::of(p.d0),
            inv_d0: T::of(1.0 / p.d0),
            ln_d0: T::of(p.d0.ln()),
            beta: T::of(p.beta),
            p0: T::of(p.p0),
            mu: T::of(p.mu),
            k_c: T::of(p.k_c),
            alpha: T::of(p.alpha),
            alpha_v: T::of(p.alpha_v),
            inv_mass: T::of(1.0 / p.mass),
            ln_mass: T::of(p.mass.ln()),
            body_radius: T::of(p.body_radius),
            detection_radius: T::of(p.detection_radius),
            d_eps: T::of(p.d_eps),
            a_cap: T::of(p.a_cap),
            ln_a_cap: T::of(p.a_cap.ln()),
            kp: T::of(w.wp / w.wc),
            kv: T::of(w.wv / w.wc),
            inv_2wc2: T::of(1.0 / (2.0 * w.wc * w.wc)),
            improved: c.repulsion == Repulsion::Improved,
            escape: c.escape,
            inter_uav: c.inter_uav,
            fc_everywhere: c.fc_everywhere,
            fc_smooth: c.fc_smooth,
            gv_literal: c.escape_gv == EscapeGv::Literal,
            tie_break: c.tie_break,
            tie_break_gradient: c.tie_break_ref == TieBreakRef::Gradient,
            kappa_t: T::of(c.kappa_t),
            escape_target_term: c.escape_target_term,
            cos_in: T::of(c.theta_in_deg.to_radians().cos()),
            cos_out: T::of(c.theta_out_deg.to_radians().cos()),
            stall_fallback: c.stall_fallback,
            stall_steps: ((c.stall_window / sim.dt).round() as u32).max(1),
            stall_distance: T::of(c.stall_distance),
            stall_exit_distance: T::of(c.stall_exit_distance),
            arrival_tolerance: T::of(sim.arrival_tolerance),
        }
    }
}
