//! The hybrid switching law Phi (MODEL.md 3.9): per UAV and per step, FREE / APF / ESCAPE,
//! the S1 detector (anti-parallel test with hysteresis, stall fallback) and the tie-break.
//!
//! Keep in sync with `shaders/episode.wgsl` (`control_law`): same loops, same order.

use crate::control::avoidance::barrier;
use crate::control::avoidance::barrier_gradient;
use crate::control::consensus::{consensus, velocity_disagreement};
use crate::control::fields::{attraction, inter_uav, repulsion};
use crate::model::{Formation, Obstacle, Params};
use crate::real::{Real, V2};

/// Mode of one UAV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Mode {
    /// Outside every repulsive field: consensus only.
    #[default]
    Free = 0,
    /// Inside a field: consensus + APF forces.
    Apf = 1,
    /// Confined (S1): fields off, flies out on the avoidance gradient.
    Escape = 2,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Free => "free",
            Mode::Apf => "apf",
            Mode::Escape => "escape",
        }
    }
}

/// What triggered an ESCAPE episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum EscapeCause {
    #[default]
    None = 0,
    /// Attraction and net repulsion anti-parallel within theta_in.
    Angle = 1,
    /// The UAV stalled inside a field.
    Stall = 2,
}

/// Latched state of the hybrid law for one UAV.
#[derive(Debug, Clone, Copy, Default)]
pub struct Memory<T> {
    pub mode: Mode,
    pub cause: EscapeCause,
    /// Tie-break sign sigma_i, latched at ESCAPE entry (+1 / -1).
    pub sigma: T,
    /// Position at ESCAPE entry (m).
    pub entry: V2<T>,
    /// Position at the last stall checkpoint (m).
    pub checkpoint: V2<T>,
}

impl<T: Real> Memory<T> {
    pub fn new(x0: V2<T>) -> Self {
        Self {
            mode: Mode::Free,
            cause: EscapeCause::None,
            sigma: T::one(),
            entry: x0,
            checkpoint: x0,
        }
    }
}

/// A non-finite control: a bug or an input outside the numeric guards (MODEL.md 3.10).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("non-finite control for UAV {uav} (1-based) at step {step}")]
pub struct NumericFault {
    pub uav: usize,
    pub step: u32,
}

/// Mode changes of this step (for metrics and traces).
#[derive(Debug, Clone, Copy, Default)]
pub struct ModeUpdate {
    /// Bit i set: UAV i entered ESCAPE this step.
    pub escape_entered: u64,
}

/// Where the law takes the centre distances of the current state from. [`Direct`] computes them;
/// the episode runner passes the table it already filled while measuring the state, so every
/// distance is computed once per step. Both must return exactly `(x_i - Ob_o).norm()` and
/// `(x_i - x_j).norm()`, so the law's result does not depend on the source.
pub trait Distances<T> {
    /// `||x_i - Ob_o||` (m) for every obstacle `o`, in list order.
    fn obstacles(&self, i: usize) -> impl Iterator<Item = T>;
    /// `||x_i - x_j||` (m) for every UAV `j` in index order (0 for `j == i`).
    fn uavs(&self, i: usize) -> impl Iterator<Item = T>;
}

/// Distances computed on the fly from the state.
pub struct Direct<'a, T> {
    pub x: &'a [V2<T>],
    pub obstacles: &'a [Obstacle<T>],
}

impl<T: Real> Distances<T> for Direct<'_, T> {
    #[inline(always)]
    fn obstacles(&self, i: usize) -> impl Iterator<Item = T> {
        let xi = self.x[i];
        self.obstacles.iter().map(move |ob| (xi - ob.center).norm())
    }
    #[inline(always)]
    fn uavs(&self, i: usize) -> impl Iterator<Item = T> {
        let xi = self.x[i];
        self.x.iter().map(move |&xj| (xi - xj).norm())
    }
}

/// Computes `u` (m/s^2) for every UAV from the state at step `step` (Jacobi: all from the same
/// state) and advances each UAV's [`Memory`]. Summation order: neighbours and other UAVs by
/// ascending index, obstacles in list order.
#[allow(clippy::too_many_arguments)]
pub fn control_law<T: Real>(
    p: &Params<T>,
    f: &Formation<T>,
    obstacles: &[Obstacle<T>],
    x: &[V2<T>],
    v: &[V2<T>],
    mem: &mut [Memory<T>],
    step: u32,
    u: &mut [V2<T>],
) -> Result<ModeUpdate, NumericFault> {
    control_law_with(
        p,
        f,
        obstacles,
        x,
        v,
        mem,
        step,
        u,
        &Direct { x, obstacles },
    )
}

/// [`control_law`] with the state's distances supplied by `dist` (bit-identical results).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn control_law_with<T: Real, D: Distances<T>>(
    p: &Params<T>,
    f: &Formation<T>,
    obstacles: &[Obstacle<T>],
    x: &[V2<T>],
    v: &[V2<T>],
    mem: &mut [Memory<T>],
    step: u32,
    u: &mut [V2<T>],
    dist: &D,
) -> Result<ModeUpdate, NumericFault> {
    let n = x.len();
    let mut upd = ModeUpdate::default();
    let tick = p.stall_fallback && step > 0 && step % p.stall_steps == 0;
    // Obstacles farther than this are outside the repulsive field (d0) and the barrier's range
    // (R) with a margin that covers rounding (d > 1.0001 R implies s = ||x - Ob||^2 >= R^2 in
    // either precision), so they contribute exactly nothing and are skipped.
    let far = p.d0.max(p.detection_radius) * T::of(1.0001);
    for i in 0..n {
        let xi = x[i];
        let target = f.targets[i];
        let nbrs = f.neighbours(i);
        let phi = consensus(p, i, nbrs, x, v, &f.offsets, target);

        // One pass over the obstacles: net repulsion (always computed, it drives the S1
        // detector even in ESCAPE), barrier gradient, nearest obstacle.
        let mut f_rep = V2::zero();
        let mut grad = V2::zero();
        let mut g_sum = T::zero();
        let mut in_field = false;
        for (ob, d_raw) in obstacles.iter().zip(dist.obstacles(i)) {
            if d_raw > far {
                continue;
            }
            let rel = xi - ob.center;
            if d_raw < p.d0 {
                in_field = true;
                f_rep += unit(rel, d_raw).scale(repulsion(p, d_raw));
            }
            let r_cs = ob.radius + p.body_radius;
            grad += barrier_gradient(r_cs, p.detection_radius, rel);
            if p.gv_literal {
                g_sum += barrier(r_cs, p.detection_radius, rel.norm2());
            }
        }
        let att = attraction(p, xi, target);
        // Reference direction of the tie-break: away from the nearest obstacle ((1, 0) without
        // obstacles), or against the net barrier gradient (treats a cluster of obstacles as one;
        // identical for one). Only ESCAPE reads it, so it is formed only there.
        let away = || {
            let gn = grad.norm();
            if p.tie_break_gradient && gn > T::zero() {
                -(grad.scale(T::one() / gn))
            } else {
                // The nearest obstacle (the first one at the smallest distance).
                let mut nearest_d = T::infinity();
                let mut nearest = None;
                for (o, d) in dist.obstacles(i).enumerate() {
                    if d < nearest_d {
                        nearest_d = d;
                        nearest = Some(o);
                    }
                }
                match nearest {
                    Some(o) => unit(xi - obstacles[o].center, nearest_d),
                    None => V2::new(T::one(), T::zero()),
                }
            }
        };

        // Mode update.
        let m = &mut mem[i];
        let prev = m.mode;
        if !in_field {
            m.mode = Mode::Free;
            m.cause = EscapeCause::None;
        } else if !p.escape {
            m.mode = Mode::Apf;
        } else {
            let na = att.norm();
            let nr = f_rep.norm();
            let c = if na > T::zero() && nr > T::zero() {
                -(att.dot(f_rep)) / (na * nr)
            } else {
                T::zero()
            };
            let stay = match (m.mode, m.cause) {
                (Mode::Escape, EscapeCause::Angle) => c >= p.cos_out,
                (Mode::Escape, EscapeCause::Stall) => (xi - m.entry).norm() < p.stall_exit_distance,
                _ => false,
            };
            if stay {
                // Still confined.
            } else if m.mode == Mode::Escape {
                m.mode = Mode::Apf;
                m.cause = EscapeCause::None;
            } else {
                let to_goal = target - xi;
                let stalled = tick
                    && (xi - m.checkpoint).norm() < p.stall_distance
                    && to_goal.norm() > p.arrival_tolerance;
                let cause = if c >= p.cos_in {
                    EscapeCause::Angle
                } else if stalled {
                    EscapeCause::Stall
                } else {
                    EscapeCause::None
                };
                if cause == EscapeCause::None {
                    m.mode = Mode::Apf;
                } else {
                    m.mode = Mode::Escape;
                    m.cause = cause;
                    m.entry = xi;
                    let dg = to_goal.norm();
                    let s = if dg > T::zero() {
                        away().perp().dot(to_goal) / dg
                    } else {
                        T::zero()
                    };
                    m.sigma = if s.abs() < T::of(1e-6) || s > T::zero() {
                        T::one()
                    } else {
                        -T::one()
                    };
                }
            }
        }
        if tick {
            m.checkpoint = xi;
        }
        if m.mode == Mode::Escape && prev != Mode::Escape {
            upd.escape_entered |= 1u64 << (i as u32 & 63);
        }

        // Inter-UAV repulsion, j ascending.
        let mut fc = V2::zero();
        if p.inter_uav {
            for (j, (r, &xj)) in dist.uavs(i).zip(x).enumerate() {
                if j == i {
                    continue;
                }
                let a = inter_uav(p, r);
                if a > T::zero() {
                    fc += unit(xi - xj, r).scale(a);
                }
            }
        }

        let ui = match m.mode {
            Mode::Free => {
                if p.fc_everywhere {
                    phi + fc
                } else {
                    phi
                }
            }
            Mode::Apf => phi + att + f_rep + fc,
            Mode::Escape => {
                let gv = if p.gv_literal {
                    velocity_disagreement(i, nbrs, v).scale(g_sum)
                } else {
                    grad
                };
                let mut esc = -(gv.scale(p.inv_2wc2));
                let ne = esc.norm();
                if ne > p.a_cap {
                    esc = esc.scale(p.a_cap / ne);
                }
                let mut out = phi + esc;
                if !p.escape_target_term {
                    out += (xi - target).scale(p.alpha);
                }
                if p.tie_break {
                    let mag = (p.kappa_t * grad.norm() * p.inv_2wc2).min(p.a_cap);
                    out += away().perp().scale(mag * m.sigma);
                }
                if p.fc_everywhere {
                    out += fc;
                }
                out
            }
        };
        if !ui.is_finite() {
            return Err(NumericFault { uav: i + 1, step });
        }
        u[i] = ui;
    }
    Ok(upd)
}

/// `rel / d` with `d = ||rel||`, and `(1, 0)` when `d == 0` (MODEL.md 3.10).
#[inline(always)]
fn unit<T: Real>(rel: V2<T>, d: T) -> V2<T> {
    if d > T::zero() {
        rel.scale(T::one() / d)
    } else {
        V2::new(T::one(), T::zero())
    }
}

/// Velocity saturation (MODEL.md 1): per axis or on the norm.
#[inline(always)]
pub fn saturate<T: Real>(p: &Params<T>, v: V2<T>) -> V2<T> {
    if p.clamp_norm {
        let s = v.norm();
        if s > p.vmax {
            return v.scale(p.vmax / s);
        }
        v
    } else {
        V2::new(v.x.max(-p.vmax).min(p.vmax), v.y.max(-p.vmax).min(p.vmax))
    }
}
