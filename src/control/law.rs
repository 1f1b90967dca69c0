//! The hybrid switching law Phi (docs/model.md 3.9): per UAV and per step, FREE / APF / ESCAPE,
//! the S1 detector (anti-parallel test with hysteresis, stall fallback) and the tie-break.
//!
//! Written once over [`Lane`]: for one float (`f32`, `f64`) every branch is the plain `if` it
//! reads as; for lanes of f32 (several episodes side by side, `sim::lanes`) a branch on a
//! per-episode value is a [`Lane::select`] of both sides, each side formed only where some lane
//! takes it, so each lane gets exactly the scalar f32 numbers.
//!
//! `shaders/iapf.wgsl` is the twin of the `f32` instantiation: `control_law` and every step
//! below under the same name, with the same loops in the same order. Change one, change the
//! other.

use crate::control::avoidance::barrier;
use crate::control::avoidance::barrier_gradient;
use crate::control::consensus::{consensus, velocity_disagreement};
use crate::control::controller::{Builtin, Controller, View};
use crate::control::fields::{attraction, inter_uav, repulsion};
use crate::model::{Formation, Obstacle, Params};
use crate::real::lane::{TagValue, Tags};
use crate::real::{Lane, Mask, Real, V2};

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

impl TagValue for Mode {
    #[inline(always)]
    fn code(self) -> u32 {
        self as u32
    }
    #[inline(always)]
    fn from_code(c: u32) -> Self {
        match c {
            0 => Mode::Free,
            1 => Mode::Apf,
            _ => Mode::Escape,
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

impl TagValue for EscapeCause {
    #[inline(always)]
    fn code(self) -> u32 {
        self as u32
    }
    #[inline(always)]
    fn from_code(c: u32) -> Self {
        match c {
            0 => EscapeCause::None,
            1 => EscapeCause::Angle,
            _ => EscapeCause::Stall,
        }
    }
}

/// Latched state of the hybrid law for one UAV (one per lane for lanes).
#[derive(Debug, Clone, Copy)]
pub struct Memory<T: Lane> {
    pub mode: T::Tag<Mode>,
    pub cause: T::Tag<EscapeCause>,
    /// Tie-break sign sigma_i, latched at ESCAPE entry (+1 / -1).
    pub sigma: T,
    /// Position at ESCAPE entry (m).
    pub entry: V2<T>,
    /// Position at the last stall checkpoint (m).
    pub checkpoint: V2<T>,
}

impl<T: Lane> Memory<T> {
    pub fn new(x0: V2<T>) -> Self {
        Self {
            mode: Tags::splat(Mode::Free),
            cause: Tags::splat(EscapeCause::None),
            sigma: T::one(),
            entry: x0,
            checkpoint: x0,
        }
    }
}

/// A non-finite control: a bug or an input outside the numeric guards (docs/model.md 3.10).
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
/// distance is computed once per step. Both must return exactly `(x_i - Ob_o).norm2()` and
/// `(x_i - x_j).norm()`, so the law's result does not depend on the source. Obstacle distances
/// come squared: the law takes the root only where a UAV is inside a field (or in ESCAPE),
/// and the root of the same square is the same distance.
pub trait Distances<T> {
    /// `||x_i - Ob_o||^2` (m^2) for every obstacle `o`, in list order.
    fn obstacles_sq(&self, i: usize) -> impl Iterator<Item = T>;
    /// `||x_i - x_j||` (m) for every UAV `j` in index order (0 for `j == i`).
    fn uavs(&self, i: usize) -> impl Iterator<Item = T>;
    /// `||x_i - Ob_o||` (m), the root of the square `s` that [`Distances::obstacles_sq`] gave;
    /// the law asks only where `d < d0`. A source may hand out roots it formed ahead, which
    /// must equal `s.sqrt()` bit for bit.
    #[inline(always)]
    fn obstacle_distance(&self, i: usize, o: usize, s: T) -> T
    where
        T: Lane,
    {
        let _ = (i, o);
        s.sqrt()
    }
    /// The obstacle repulsion magnitude [`repulsion`] (m/s^2) of UAV `i` at the distance `d`
    /// (m, the root of [`Distances::obstacles_sq`]) from obstacle `o`; the law reads it only
    /// where `d < d0`. Formed here by default; a source may hand out values it formed ahead,
    /// which must equal `repulsion(p, d)` bit for bit (the lane runner packs the lanes inside a
    /// field so that its exp and ln run on full vectors).
    #[inline(always)]
    fn repulsion(&self, p: &Params<T>, i: usize, o: usize, d: T) -> T
    where
        T: Lane,
    {
        let _ = (i, o);
        repulsion(p, d)
    }
}

/// Distances computed on the fly from the state.
pub struct Direct<'a, T> {
    pub x: &'a [V2<T>],
    pub obstacles: &'a [Obstacle<T>],
}

impl<T: Lane> Distances<T> for Direct<'_, T> {
    #[inline(always)]
    fn obstacles_sq(&self, i: usize) -> impl Iterator<Item = T> {
        DirectObstacles {
            xi: self.x[i],
            all: self.obstacles.iter(),
        }
    }
    #[inline(always)]
    fn uavs(&self, i: usize) -> impl Iterator<Item = T> {
        DirectUavs {
            xi: self.x[i],
            all: self.x.iter(),
        }
    }
}

/// [`Direct::obstacles_sq`]: iterator structs rather than closures, which would be compiled
/// without the lane runner's instruction set.
struct DirectObstacles<'a, T> {
    xi: V2<T>,
    all: std::slice::Iter<'a, Obstacle<T>>,
}

impl<T: Lane> Iterator for DirectObstacles<'_, T> {
    type Item = T;
    #[inline(always)]
    fn next(&mut self) -> Option<T> {
        let ob = self.all.next()?;
        Some((self.xi - ob.center).norm2())
    }
}

/// [`Direct::uavs`].
struct DirectUavs<'a, T> {
    xi: V2<T>,
    all: std::slice::Iter<'a, V2<T>>,
}

impl<T: Lane> Iterator for DirectUavs<'_, T> {
    type Item = T;
    #[inline(always)]
    fn next(&mut self) -> Option<T> {
        let &xj = self.all.next()?;
        Some((self.xi - xj).norm())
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
        &Builtin,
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
pub fn control_law_with<T: Real, C: Controller<T>, D: Distances<T>>(
    c: &C,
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
    let mut upd = ModeUpdate::default();
    let tick = stall_checkpoint(p, step);
    control_law_lanes(
        c,
        p,
        f,
        obstacles,
        x,
        v,
        mem,
        tick,
        u,
        dist,
        |i, entered| {
            if entered {
                upd.escape_entered |= 1u64 << (i as u32 & 63);
            }
        },
    )
    .map_err(|uav| NumericFault { uav: uav + 1, step })?;
    Ok(upd)
}

/// The law for one float or for lanes: `tick` marks the lanes at a stall checkpoint
/// ([`stall_checkpoint`]); `entered(i, m)` hears, per UAV, the lanes where UAV `i` entered
/// ESCAPE this step. Returns the lanes whose control came out non-finite (no lane for one
/// float: there the first such UAV ends the step, as `Err(i)`, 0-based).
///
/// Per UAV, in this order: the consensus term, the obstacle terms ([`field_forces`]), the
/// attraction, the mode update ([`update_mode`]), the inter-UAV repulsion
/// ([`inter_uav_repulsion`]), then the control of the mode ([`free_control`],
/// [`apf_control`] or [`escape_control`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn control_law_lanes<T: Lane, C: Controller<T>, D: Distances<T>>(
    c: &C,
    p: &Params<T>,
    f: &Formation<T>,
    obstacles: &[Obstacle<T>],
    x: &[V2<T>],
    v: &[V2<T>],
    mem: &mut [Memory<T>],
    tick: T::Mask,
    u: &mut [V2<T>],
    dist: &D,
    mut entered: impl FnMut(usize, T::Mask),
) -> Result<T::Mask, usize> {
    let n = x.len();
    let far = far_field(p);
    let mut fault = T::Mask::splat(false);
    for i in 0..n {
        let view = View {
            p,
            f,
            obstacles,
            x,
            v,
            i,
            tick,
            far,
            dist,
        };
        let ui = c.control(&view, &mut mem[i], |m| entered(i, m));
        let bad = !ui.is_finite();
        if bad.any() {
            if T::LANES == 1 {
                return Err(i);
            }
            fault = fault | bad;
        }
        u[i] = ui;
    }
    Ok(fault)
}

/// The control of UAV `i` (m/s^2) as [`control_law_lanes`] computes it, from the states `x`
/// (m) and `v` (m/s) as UAV `i` knows them, advancing its memory `m`; `entered` hears the
/// lanes where it entered ESCAPE. `far` is [`far_field`]. The disturbed runner
/// (`sim::disturb`) calls it per UAV with that UAV's view of the swarm and the obstacles.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn uav_control<T: Lane, D: Distances<T>>(
    p: &Params<T>,
    f: &Formation<T>,
    obstacles: &[Obstacle<T>],
    x: &[V2<T>],
    v: &[V2<T>],
    m: &mut Memory<T>,
    tick: T::Mask,
    i: usize,
    far: T,
    dist: &D,
    entered: impl FnOnce(T::Mask),
) -> V2<T> {
    let xi = x[i];
    let target = f.targets[i];
    let nbrs = f.neighbours(i);
    let phi = consensus(p, i, nbrs, x, v, &f.offsets, target);
    let ff = field_forces(p, xi, obstacles, dist, i);
    let att = attraction(p, xi, target);
    // The barrier terms and the tie-break reference are formed only where ESCAPE reads them
    // (at entry and in ESCAPE; a step with an entry forms the terms twice, for the latch and
    // for the control: rare, and cheaper than carrying them through the mode update).
    let away = Away {
        p,
        far,
        xi,
        obstacles,
        dist,
        i,
    };

    let was_escape = m.mode.is(Mode::Escape);
    update_mode(p, m, xi, target, att, &ff, tick, away);
    entered(m.mode.is(Mode::Escape) & !was_escape);

    let fc = inter_uav_repulsion(p, i, x, dist.uavs(i));
    let mut ui = V2::zero();
    let free = m.mode.is(Mode::Free);
    if free.any() {
        ui = V2::select(free, free_control(p, phi, fc), ui);
    }
    let apf = m.mode.is(Mode::Apf);
    if apf.any() {
        ui = V2::select(apf, apf_control(phi, att, ff.f_rep, fc), ui);
    }
    let esc = m.mode.is(Mode::Escape);
    if esc.any() {
        crate::real::cold_path();
        let bar = away.barrier();
        let e = escape_control(p, i, nbrs, v, xi, target, phi, &bar, fc, m.sigma, away);
        ui = V2::select(esc, e, ui);
    }
    limit_command(p, ui)
}

/// Whether step `step` is a stall checkpoint: every `stall_steps` steps (one stall window)
/// after the start, when the stall fallback is on.
#[inline(always)]
pub fn stall_checkpoint<T: Lane>(p: &Params<T>, step: u32) -> bool {
    p.stall_fallback && step > 0 && step % p.stall_steps == 0
}

/// Centre distance (m) beyond which an obstacle is outside both the repulsive field (d0) and
/// the barrier's range (R), with a margin that covers rounding (d > 1.0001 R implies
/// s = ||x - Ob||^2 >= R^2 in either precision): such an obstacle contributes exactly nothing.
#[inline(always)]
pub fn far_field<T: Lane>(p: &Params<T>) -> T {
    p.d0.max(p.detection_radius) * T::of(1.0001)
}

/// The repulsive-field terms of one UAV's law, from one pass over the obstacles.
#[derive(Debug, Clone, Copy)]
struct FieldForces<T: Lane> {
    /// Net obstacle repulsion `sum_o F_rep,o / M` (m/s^2).
    f_rep: V2<T>,
    /// Inside at least one repulsive field (`d < d0`).
    in_field: T::Mask,
}

/// [`FieldForces`] of UAV `i` at `xi` (m), with `dist` giving `||xi - Ob_o||^2` (m^2) in list
/// order, its root ([`Distances::obstacle_distance`]) and the repulsion magnitude
/// ([`Distances::repulsion`]). Only obstacles within d0 contribute (d0 is within
/// [`far_field`]); `s < d0_sq` is that test on the square, exactly. The net repulsion is
/// formed in every mode: it drives the S1 detector even in ESCAPE. (The source itself rather
/// than closures over it: a closure is compiled without the lane runner's instruction set.)
#[inline(always)]
fn field_forces<T: Lane, D: Distances<T>>(
    p: &Params<T>,
    xi: V2<T>,
    obstacles: &[Obstacle<T>],
    dist: &D,
    i: usize,
) -> FieldForces<T> {
    let s = dist.obstacles_sq(i);
    let mut ff = FieldForces {
        f_rep: V2::zero(),
        in_field: T::Mask::splat(false),
    };
    for (o, (ob, s)) in obstacles.iter().zip(s).enumerate() {
        let inside = s.less(p.d0_sq);
        // The sum starts at +0 and so never holds -0: adding +0 in a lane that takes no term
        // leaves it bit for bit, as not adding would (and keeps lane sums out of memory).
        if inside.any() {
            let d_raw = dist.obstacle_distance(i, o, s);
            ff.in_field = ff.in_field | inside;
            let f = unit(xi - ob.center, d_raw).scale(dist.repulsion(p, i, o, d_raw));
            ff.f_rep += V2::select(inside, f, V2::zero());
        }
    }
    ff
}

/// The avoidance barrier's terms of one UAV's law (docs/model.md 3.8), from one pass over the
/// obstacles; ESCAPE reads them, so they are formed only there.
#[derive(Debug, Clone, Copy)]
struct BarrierTerms<T: Lane> {
    /// Net barrier gradient `sum_o grad g_o` (1/m); points toward the obstacles.
    grad: V2<T>,
    /// `sum_o g_o` (-), summed only for the literal `g_v`.
    g_sum: T,
}

/// [`BarrierTerms`] of a UAV at `xi` (m); `s` yields `||xi - Ob_o||^2` (m^2) in list order.
/// Obstacles beyond `far` (m, [`far_field`]) are skipped.
#[inline(always)]
fn barrier_terms<T: Lane>(
    p: &Params<T>,
    far: T,
    xi: V2<T>,
    obstacles: &[Obstacle<T>],
    s: impl Iterator<Item = T>,
) -> BarrierTerms<T> {
    let mut bt = BarrierTerms {
        grad: V2::zero(),
        g_sum: T::zero(),
    };
    for (ob, s) in obstacles.iter().zip(s) {
        let near = !s.sqrt().greater(far);
        if !near.any() {
            continue;
        }
        let rel = xi - ob.center;
        let r_cs = ob.radius + p.body_radius;
        let g = barrier_gradient(r_cs, p.detection_radius, rel);
        bt.grad += V2::select(near, g, V2::zero());
        if p.gv_literal {
            let gs = bt.g_sum + barrier(r_cs, p.detection_radius, rel.norm2());
            bt.g_sum = T::select(near, gs, bt.g_sum);
        }
    }
    bt
}

/// A value formed only where it is read. A trait with an inlined method rather than a closure:
/// a closure called from two places is compiled once, out of line, and so without the
/// instruction set of the lane runner that calls it.
trait Lazy<V>: Copy {
    fn get(self) -> V;
}

/// What UAV `i` at `xi` needs to form its [`BarrierTerms`] and [`tie_break_reference`]
/// (`far`: [`far_field`]); [`Lazy::get`] gives the reference.
struct Away<'a, T: Lane, D> {
    p: &'a Params<T>,
    far: T,
    xi: V2<T>,
    obstacles: &'a [Obstacle<T>],
    dist: &'a D,
    i: usize,
}

impl<T: Lane, D: Distances<T>> Away<'_, T, D> {
    #[inline(always)]
    fn barrier(self) -> BarrierTerms<T> {
        barrier_terms(
            self.p,
            self.far,
            self.xi,
            self.obstacles,
            self.dist.obstacles_sq(self.i),
        )
    }

    /// [`tie_break_reference`] about the net barrier gradient `grad` (1/m).
    #[inline(always)]
    fn reference(self, grad: V2<T>) -> V2<T> {
        tie_break_reference(
            self.p,
            self.xi,
            grad,
            self.obstacles,
            self.dist.obstacles_sq(self.i),
        )
    }
}

impl<T: Lane, D> Clone for Away<'_, T, D> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T: Lane, D> Copy for Away<'_, T, D> {}

impl<T: Lane, D: Distances<T>> Lazy<V2<T>> for Away<'_, T, D> {
    #[inline(always)]
    fn get(self) -> V2<T> {
        self.reference(self.barrier().grad)
    }
}

/// Unit reference direction the tie-break's tangent turns about: against the net barrier
/// gradient `grad` (1/m) with `tie_break_gradient` (treats a cluster of obstacles as one;
/// identical for one), else, or where the gradient vanishes, away from the nearest obstacle
/// (the first at the smallest of the distances, m, the roots of the squares `s`), and `(1, 0)`
/// without obstacles.
#[inline(always)]
fn tie_break_reference<T: Lane>(
    p: &Params<T>,
    xi: V2<T>,
    grad: V2<T>,
    obstacles: &[Obstacle<T>],
    s: impl Iterator<Item = T>,
) -> V2<T> {
    let gn = grad.norm();
    let use_grad = T::Mask::splat(p.tie_break_gradient) & gn.greater(T::zero());
    let along = -(grad.scale(T::one() / gn));
    if use_grad.all() {
        return along;
    }
    let mut nearest_d = T::infinity();
    let mut nearest = V2::zero();
    let mut found = T::Mask::splat(false);
    for (ob, s) in obstacles.iter().zip(s) {
        let d = s.sqrt();
        let closer = d.less(nearest_d);
        nearest_d = T::select(closer, d, nearest_d);
        nearest = V2::select(closer, ob.center, nearest);
        found = found | closer;
    }
    let away = V2::select(
        found,
        unit(xi - nearest, nearest_d),
        V2::new(T::one(), T::zero()),
    );
    V2::select(use_grad, along, away)
}

/// The S1 detector and the mode switch of one UAV (docs/model.md 3.9), then the stall checkpoint.
///
/// Outside every field the UAV is FREE; inside, APF unless it is confined: attraction and net
/// repulsion anti-parallel within theta_in ([`anti_parallel_cosine`] >= cos theta_in), or,
/// with the stall fallback, [`stalled`] at a checkpoint. A confined UAV enters ESCAPE with the
/// tie-break sign latched ([`enter_escape`]) and stays until [`stays_in_escape`] fails.
/// `tick` marks a stall checkpoint ([`stall_checkpoint`]); `away` gives the tie-break
/// reference ([`tie_break_reference`]), formed only at ESCAPE entry.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn update_mode<T: Lane>(
    p: &Params<T>,
    m: &mut Memory<T>,
    xi: V2<T>,
    target: V2<T>,
    att: V2<T>,
    ff: &FieldForces<T>,
    tick: T::Mask,
    away: impl Lazy<V2<T>>,
) {
    let inside = ff.in_field;
    m.mode.set(!inside, Mode::Free);
    m.cause.set(!inside, EscapeCause::None);
    if !p.escape {
        m.mode.set(inside, Mode::Apf);
    } else if inside.any() {
        let c = anti_parallel_cosine(att, ff.f_rep);
        let stays = inside & stays_in_escape(p, m, xi, c);
        let was_escape = m.mode.is(Mode::Escape);
        // Leaves ESCAPE for APF; or, not in ESCAPE, tests the entry rule.
        let leave = inside & !stays & was_escape;
        let test = inside & !stays & !was_escape;
        m.mode.set(leave, Mode::Apf);
        m.cause.set(leave, EscapeCause::None);
        if test.any() {
            let to_goal = target - xi;
            let (angle, stall) = escape_cause(p, c, stalled(p, tick, xi, m.checkpoint, to_goal));
            let enter = test & (angle | stall);
            m.mode.set(test & !enter, Mode::Apf);
            if enter.any() {
                crate::real::cold_path();
                enter_escape(m, enter, angle, xi, tie_break_sign(to_goal, away));
            }
        }
    }
    if tick.any() {
        m.checkpoint = V2::select(tick, xi, m.checkpoint);
    }
}

/// `cos` of the angle between the attraction `att` and the reversed net repulsion `-f_rep`
/// (both m/s^2): 1 when they are exactly anti-parallel, 0 when either vanishes.
#[inline(always)]
fn anti_parallel_cosine<T: Lane>(att: V2<T>, f_rep: V2<T>) -> T {
    let na = att.norm();
    let nr = f_rep.norm();
    let both = na.greater(T::zero()) & nr.greater(T::zero());
    T::select(both, -(att.dot(f_rep)) / (na * nr), T::zero())
}

/// Exit rule of ESCAPE (hysteresis): an angle-triggered ESCAPE holds while the cosine `c` of
/// [`anti_parallel_cosine`] is at least cos theta_out (theta_out > theta_in); a stall-triggered
/// one until the UAV at `xi` (m) is `stall_exit_distance` (m) from its entry point. False
/// outside ESCAPE.
#[inline(always)]
fn stays_in_escape<T: Lane>(p: &Params<T>, m: &Memory<T>, xi: V2<T>, c: T) -> T::Mask {
    let esc = m.mode.is(Mode::Escape);
    if !esc.any() {
        return esc;
    }
    crate::real::cold_path();
    let angle = esc & m.cause.is(EscapeCause::Angle) & c.greater_eq(p.cos_out);
    let by_stall = esc & m.cause.is(EscapeCause::Stall);
    if !by_stall.any() {
        return angle;
    }
    angle | (by_stall & (xi - m.entry).norm().less(p.stall_exit_distance))
}

/// The stall fallback's test at a checkpoint (`tick`): the UAV at `xi` (m) moved less than
/// `stall_distance` (m) since the last checkpoint `checkpoint` while still farther than the
/// arrival tolerance from its target (`to_goal = target - xi`, m).
#[inline(always)]
fn stalled<T: Lane>(
    p: &Params<T>,
    tick: T::Mask,
    xi: V2<T>,
    checkpoint: V2<T>,
    to_goal: V2<T>,
) -> T::Mask {
    if !tick.any() {
        return tick;
    }
    tick & (xi - checkpoint).norm().less(p.stall_distance)
        & to_goal.norm().greater(p.arrival_tolerance)
}

/// Entry rule of ESCAPE: the angle test (`c >= cos theta_in`) first, then the stall test.
/// Returns (angle-triggered, stall-triggered); neither: no entry.
#[inline(always)]
fn escape_cause<T: Lane>(p: &Params<T>, c: T, stalled: T::Mask) -> (T::Mask, T::Mask) {
    let angle = c.greater_eq(p.cos_in);
    (angle, !angle & stalled)
}

/// Tie-break sign sigma (+1 / -1) latched at ESCAPE entry: the side of the reference
/// direction `away()` ([`tie_break_reference`]) on which the goal lies (`to_goal`, m); +1 when
/// the goal is (nearly) straight along it or the UAV is on the goal.
#[inline(always)]
fn tie_break_sign<T: Lane>(to_goal: V2<T>, away: impl Lazy<V2<T>>) -> T {
    let dg = to_goal.norm();
    let s = T::select(
        dg.greater(T::zero()),
        away.get().perp().dot(to_goal) / dg,
        T::zero(),
    );
    T::select(
        s.abs().less(T::of(1e-6)) | s.greater(T::zero()),
        T::one(),
        -T::one(),
    )
}

/// Switches the lanes `enter` of one UAV to ESCAPE, caused by the angle test where `angle` and
/// else by the stall test, latching the entry point `xi` (m) and the tie-break sign `sigma`.
#[inline(always)]
fn enter_escape<T: Lane>(m: &mut Memory<T>, enter: T::Mask, angle: T::Mask, xi: V2<T>, sigma: T) {
    m.mode.set(enter, Mode::Escape);
    m.cause.set(enter & angle, EscapeCause::Angle);
    m.cause.set(enter & !angle, EscapeCause::Stall);
    m.entry = V2::select(enter, xi, m.entry);
    m.sigma = T::select(enter, sigma, m.sigma);
}

/// Net inter-UAV repulsion `sum_j F_c,ij / M` (m/s^2) on UAV `i`, j ascending; `r` yields
/// `||x_i - x_j||` (m) in index order. Zero with `inter_uav` off.
#[inline(always)]
fn inter_uav_repulsion<T: Lane>(
    p: &Params<T>,
    i: usize,
    x: &[V2<T>],
    r: impl Iterator<Item = T>,
) -> V2<T> {
    let mut fc = V2::zero();
    if p.inter_uav {
        let xi = x[i];
        for (j, (r, &xj)) in r.zip(x).enumerate() {
            // Beyond p0 in every lane the pair adds exactly nothing ([`inter_uav`]'s own test).
            if j == i || r.greater_eq(p.p0).all() {
                continue;
            }
            let a = inter_uav(p, r);
            let on = a.greater(T::zero());
            if on.any() {
                fc = V2::select(on, fc + unit(xi - xj, r).scale(a), fc);
            }
        }
    }
    fc
}

/// FREE: consensus `phi` only, plus the inter-UAV repulsion `fc` with `fc_everywhere`
/// (m/s^2).
#[inline(always)]
fn free_control<T: Lane>(p: &Params<T>, phi: V2<T>, fc: V2<T>) -> V2<T> {
    if p.fc_everywhere {
        phi + fc
    } else {
        phi
    }
}

/// APF: consensus + attraction + net obstacle repulsion + inter-UAV repulsion (m/s^2).
#[inline(always)]
fn apf_control<T: Lane>(phi: V2<T>, att: V2<T>, f_rep: V2<T>, fc: V2<T>) -> V2<T> {
    phi + att + f_rep + fc
}

/// ESCAPE: the APF fields are off; consensus plus the avoidance term
/// ([`avoidance_acceleration`]), without phi's target term unless `escape_target_term`, plus
/// the tie-break ([`tie_break`]) and, with `fc_everywhere`, the inter-UAV repulsion (m/s^2).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn escape_control<T: Lane, D: Distances<T>>(
    p: &Params<T>,
    i: usize,
    nbrs: &[u32],
    v: &[V2<T>],
    xi: V2<T>,
    target: V2<T>,
    phi: V2<T>,
    bar: &BarrierTerms<T>,
    fc: V2<T>,
    sigma: T,
    away: Away<'_, T, D>,
) -> V2<T> {
    let gv = if p.gv_literal {
        velocity_disagreement(i, nbrs, v).scale(bar.g_sum)
    } else {
        bar.grad
    };
    let mut out = phi + avoidance_acceleration(p, gv);
    if !p.escape_target_term {
        out += (xi - target).scale(p.alpha);
    }
    if p.tie_break {
        out += tie_break(p, bar.grad, away.reference(bar.grad), sigma);
    }
    if p.fc_everywhere {
        out += fc;
    }
    out
}

/// Avoidance term of the optimal-consensus law, `-g_v / (2 wc^2)` (m/s^2), with its norm
/// capped at `a_cap`.
#[inline(always)]
fn avoidance_acceleration<T: Lane>(p: &Params<T>, gv: V2<T>) -> V2<T> {
    cap_norm(-(gv.scale(p.inv_2wc2)), p.a_cap)
}

/// `v` scaled down to norm `max` where its norm exceeds it (lanes at or below unchanged; a NaN
/// norm leaves `v` as it is, an infinite one makes it NaN).
#[inline(always)]
pub(crate) fn cap_norm<T: Lane>(v: V2<T>, max: T) -> V2<T> {
    let s = v.norm();
    let over = s.greater(max);
    if over.any() {
        V2::select(over, v.scale(max / s), v)
    } else {
        v
    }
}

/// Tangential tie-break `sigma kappa_t |grad| / (2 wc^2) perp(away)` (m/s^2), its magnitude
/// capped at `a_cap`: turns the UAV round the obstacle on the latched side `sigma`.
#[inline(always)]
fn tie_break<T: Lane>(p: &Params<T>, grad: V2<T>, away: V2<T>, sigma: T) -> V2<T> {
    let mag = (p.kappa_t * grad.norm() * p.inv_2wc2).min(p.a_cap);
    away.perp().scale(mag * sigma)
}

/// `rel / d` with `d = ||rel||`, and `(1, 0)` when `d == 0` (docs/model.md 3.10).
#[inline(always)]
fn unit<T: Lane>(rel: V2<T>, d: T) -> V2<T> {
    let pos = d.greater(T::zero());
    if pos.all() {
        return rel.scale(T::one() / d);
    }
    crate::real::cold_path();
    V2::select(pos, rel.scale(T::one() / d), V2::new(T::one(), T::zero()))
}

/// The actuator limit (docs/model.md 1): the command `u` bounded by u_max on its norm or per
/// component, when `sim.u_max` is finite. A non-finite component stays non-finite, so the
/// law's finiteness check still sees a numeric fault.
#[inline(always)]
pub fn limit_command<T: Lane>(p: &Params<T>, u: V2<T>) -> V2<T> {
    if !p.u_limit {
        return u;
    }
    if p.u_clamp_norm {
        cap_norm(u, p.u_max)
    } else {
        V2::new(limit_axis(p, u.x), limit_axis(p, u.y))
    }
}

/// One component within [-u_max, u_max]; a NaN or infinite one unchanged.
#[inline(always)]
fn limit_axis<T: Lane>(p: &Params<T>, c: T) -> T {
    let finite = c.is_finite();
    let hi = T::select(c.greater(p.u_max) & finite, p.u_max, c);
    T::select(c.less(-p.u_max) & finite, -p.u_max, hi)
}

/// Velocity saturation (docs/model.md 1): per axis or on the norm.
#[inline(always)]
pub fn saturate<T: Lane>(p: &Params<T>, v: V2<T>) -> V2<T> {
    if p.clamp_norm {
        cap_norm(v, p.vmax)
    } else {
        V2::new(v.x.max(-p.vmax).min(p.vmax), v.y.max(-p.vmax).min(p.vmax))
    }
}

#[cfg(test)]
mod tests {
    //! Claims of the S1 detector and the tie-break, each on one UAV at the origin flying to
    //! (10, 0) with one obstacle 3 m away (inside its field, d0 = 5 m) at bearing theta from
    //! the goal direction: attraction and net repulsion are then anti-parallel within theta.
    use super::*;
    use crate::model::{ControllerConfig, PhysParams, SimSettings, VelocityClamp};

    const TARGET: [f64; 2] = [10.0, 0.0];

    fn params(c: ControllerConfig) -> Params<f64> {
        Params::new(&SimSettings::default(), &PhysParams::default(), &c)
    }

    /// Default switches (theta_in 5 deg, theta_out 10 deg, stall window 1 s = 100 steps,
    /// stall distance 0.1 m, stall exit distance 1 m).
    fn defaults() -> ControllerConfig {
        ControllerConfig::default()
    }

    fn lone_uav() -> Formation<f64> {
        Formation {
            nbr_start: vec![0, 0],
            nbr_idx: vec![],
            offsets: vec![V2::zero()],
            targets: vec![V2::of(TARGET)],
            desired: vec![],
            spacing: 1.0,
            link_loss: vec![],
        }
    }

    /// The obstacle 3 m from `x` at `theta_deg` from the direction to the goal.
    fn obstacle_at(x: V2<f64>, theta_deg: f64) -> Obstacle<f64> {
        let t = theta_deg.to_radians();
        Obstacle {
            center: x + V2::new(t.cos(), t.sin()).scale(3.0),
            radius: 0.5,
        }
    }

    /// One step of the law at `x` (m) with the obstacle at `theta_deg`; returns u (m/s^2) and
    /// whether the UAV entered ESCAPE this step.
    fn step(
        p: &Params<f64>,
        mem: &mut Memory<f64>,
        x: V2<f64>,
        theta_deg: f64,
        k: u32,
    ) -> (V2<f64>, bool) {
        let mut u = [V2::zero()];
        let upd = control_law(
            p,
            &lone_uav(),
            &[obstacle_at(x, theta_deg)],
            &[x],
            &[V2::zero()],
            std::slice::from_mut(mem),
            k,
            &mut u,
        )
        .expect("finite");
        (u[0], upd.escape_entered & 1 != 0)
    }

    #[test]
    fn angle_detector_has_hysteresis_between_theta_in_and_theta_out() {
        let p = params(ControllerConfig {
            stall_fallback: false,
            ..defaults()
        });
        let x = V2::zero();
        let mut mem = Memory::new(x);
        // (bearing in deg, expected mode): 7 deg lies between theta_in and theta_out and keeps
        // whichever mode the UAV is in.
        let path = [
            (20.0, Mode::Apf),
            (7.0, Mode::Apf),
            (3.0, Mode::Escape),
            (7.0, Mode::Escape),
            (9.5, Mode::Escape),
            (12.0, Mode::Apf),
            (7.0, Mode::Apf),
            (-4.0, Mode::Escape),
        ];
        for (k, &(theta, want)) in path.iter().enumerate() {
            step(&p, &mut mem, x, theta, k as u32 + 1);
            assert_eq!(mem.mode, want, "step {k}: bearing {theta} deg");
            if want == Mode::Escape {
                assert_eq!(mem.cause, EscapeCause::Angle);
            }
        }
        // Outside every field the UAV is FREE whatever its history.
        let mut u = [V2::zero()];
        let far = Obstacle::of([0.0, 6.0], 0.5);
        control_law(
            &p,
            &lone_uav(),
            &[far],
            &[x],
            &[V2::zero()],
            std::slice::from_mut(&mut mem),
            9,
            &mut u,
        )
        .unwrap();
        assert_eq!((mem.mode, mem.cause), (Mode::Free, EscapeCause::None));
    }

    #[test]
    fn stall_fallback_enters_escape_at_a_checkpoint_when_the_uav_barely_moved() {
        let p = params(defaults());
        let window = p.stall_steps;
        assert_eq!(window, 100, "1 s stall window at dt = 0.01 s");
        // 60 deg: far from anti-parallel, so only the stall test can confine the UAV.
        let creep = |total: f64| {
            let mut mem = Memory::new(V2::zero());
            for k in 1..=window {
                let x = V2::new(total * k as f64 / window as f64, 0.0);
                let (_, entered) = step(&p, &mut mem, x, 60.0, k);
                if k < window {
                    assert_eq!(
                        mem.mode,
                        Mode::Apf,
                        "no test between checkpoints (step {k})"
                    );
                } else {
                    assert_eq!(
                        mem.checkpoint, x,
                        "checkpoint moves to the state at the tick"
                    );
                    assert_eq!(entered, mem.mode == Mode::Escape);
                }
            }
            (mem.mode, mem.cause)
        };
        // Moved 0.05 m < stall_distance (0.1 m) over one window: stalled.
        assert_eq!(creep(0.05), (Mode::Escape, EscapeCause::Stall));
        // Moved 0.15 m: not stalled.
        assert_eq!(creep(0.15), (Mode::Apf, EscapeCause::None));
        // Without the fallback the same creep never leaves APF.
        let off = params(ControllerConfig {
            stall_fallback: false,
            ..defaults()
        });
        let mut mem = Memory::new(V2::zero());
        for k in 1..=2 * window {
            step(&off, &mut mem, V2::zero(), 60.0, k);
        }
        assert_eq!(mem.mode, Mode::Apf);
        // A UAV that stalls on its goal (within the arrival tolerance) is not confined.
        let near_goal = V2::new(9.8, 0.0);
        let mut mem = Memory::new(near_goal);
        step(&p, &mut mem, near_goal, 60.0, window);
        assert_eq!(mem.mode, Mode::Apf);
    }

    #[test]
    fn stall_escape_ends_at_stall_exit_distance_from_its_entry_point() {
        let p = params(defaults());
        let entry = V2::new(0.0, 0.0);
        let stalled = Memory {
            mode: Mode::Escape,
            cause: EscapeCause::Stall,
            sigma: 1.0,
            entry,
            checkpoint: entry,
        };
        // 60 deg would end an angle-triggered ESCAPE (cos 60 < cos theta_out); a stall-triggered
        // one holds until the UAV is stall_exit_distance (1 m) from where it entered.
        for (dx, want) in [(0.0, Mode::Escape), (0.9, Mode::Escape), (1.1, Mode::Apf)] {
            let mut mem = stalled;
            step(&p, &mut mem, V2::new(dx, 0.0), 60.0, 1);
            assert_eq!(mem.mode, want, "{dx} m from the entry point");
        }
        let mut angle = Memory {
            cause: EscapeCause::Angle,
            ..stalled
        };
        step(&p, &mut angle, V2::new(0.5, 0.0), 60.0, 1);
        assert_eq!(angle.mode, Mode::Apf, "the angle rule exits at once");
    }

    #[test]
    fn tie_break_sign_is_latched_at_escape_entry() {
        let on = params(defaults());
        let off = params(ControllerConfig {
            tie_break: false,
            ..defaults()
        });
        let x = V2::zero();
        // The tie-break's share of u and the tangent it turns along (perp of the direction away
        // from the obstacle): their dot product has the sign applied.
        let applied = |mem: &Memory<f64>, theta: f64| {
            let (with, _) = step(&on, &mut mem.clone(), x, theta, 1);
            let (without, _) = step(&off, &mut mem.clone(), x, theta, 1);
            let away = (x - obstacle_at(x, theta).center).scale(1.0 / 3.0);
            (with - without).dot(away.perp())
        };
        // Entering with the obstacle 3 deg left of the goal direction latches +1 ...
        let mut mem = Memory::new(x);
        let (_, entered) = step(&on, &mut mem, x, 3.0, 1);
        assert!(entered && mem.mode == Mode::Escape);
        assert_eq!(mem.sigma, 1.0);
        // ... as a fresh entry 3 deg right would latch -1.
        let mut fresh = Memory::new(x);
        step(&on, &mut fresh, x, -3.0, 1);
        assert_eq!((fresh.mode, fresh.sigma), (Mode::Escape, -1.0));
        // Swinging the obstacle to the right while staying in ESCAPE keeps +1, in the memory
        // and in the control.
        for theta in [1.0, -1.0, -3.0, -8.0] {
            let before = mem;
            let (_, entered) = step(&on, &mut mem, x, theta, 2);
            assert!(!entered && mem.mode == Mode::Escape, "{theta} deg");
            assert_eq!(mem.sigma, 1.0, "{theta} deg");
            assert!(applied(&before, theta) > 0.0, "{theta} deg");
        }
        assert!(applied(&fresh, -3.0) < 0.0);
    }

    #[test]
    fn the_actuator_limit_bounds_the_norm_or_each_component_and_keeps_a_fault_visible() {
        let sim = |clamp| SimSettings {
            u_max: 2.0,
            u_clamp: clamp,
            ..SimSettings::default()
        };
        let c = ControllerConfig::default();
        let norm: Params<f64> = Params::new(&sim(VelocityClamp::Norm), &PhysParams::default(), &c);
        let axis: Params<f64> = Params::new(&sim(VelocityClamp::Axis), &PhysParams::default(), &c);
        let off: Params<f64> = params(c);
        let u = V2::new(3.0, -4.0);
        let n = limit_command(&norm, u);
        assert!((n.norm() - 2.0).abs() < 1e-12 && (n.x / n.y + 0.75).abs() < 1e-12);
        let a = limit_command(&axis, u);
        assert_eq!((a.x, a.y), (2.0, -2.0));
        assert_eq!(limit_command(&off, u).x, 3.0);
        let small = V2::new(0.5, -1.0);
        for p in [&norm, &axis] {
            assert_eq!(limit_command(p, small).x, 0.5);
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let l = limit_command(p, V2::new(bad, 1.0));
                assert!(!(l.x.is_finite() && l.y.is_finite()), "{bad} hidden: {l:?}");
            }
        }
    }
}
