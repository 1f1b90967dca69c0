//! The controller as a plug-in: [`Controller`] maps what one UAV knows at a step to its
//! acceleration command. The episode runners (`sim::episode`, the disturbed view of
//! `sim::disturb`, the SIMD lanes of `sim::lanes`) call it once per UAV and step, so a law
//! written once over [`Lane`] flies the f64 and f32 scalar paths and every lane width.
//!
//! [`Builtin`] is the law a scenario names (`[controller] kind`): the paper's hybrid IAPF
//! ([`Iapf`]) or one of the baselines (docs/controllers.md). A law of one's own implements
//! [`Controller`] and flies through [`crate::sim::run_episode_controlled`], sweeps on the CPU
//! through [`crate::tune::cpu::CpuEvaluator::with_controller`] and is validated against rapier
//! through [`crate::physics::validate_episode_controlled`].

use crate::control::law::{uav_control, Distances, Memory};
use crate::model::{ControllerKind, Formation, Obstacle, Params};
use crate::real::{Lane, Mask, V2};

/// What UAV `i`'s law reads at one step: the parameters, the formation (graph, offsets,
/// targets), the obstacles it senses and the swarm's states as it knows them.
pub struct View<'a, T: Lane, D> {
    pub p: &'a Params<T>,
    pub f: &'a Formation<T>,
    /// The obstacles as UAV `i` senses them, where they stand now, one per obstacle of the
    /// field: one it missed this step (a disturbance) stands at infinity, so a law that reads
    /// obstacles only within a finite range leaves it out.
    pub obstacles: &'a [Obstacle<T>],
    /// Positions (m) and velocities (m/s) of every UAV as UAV `i` knows them.
    pub x: &'a [V2<T>],
    pub v: &'a [V2<T>],
    pub i: usize,
    /// The lanes at a stall checkpoint of the IAPF's S1 detector.
    pub tick: T::Mask,
    /// [`crate::control::law::far_field`] of `p`.
    pub far: T,
    /// The distances of this state (`x`), computed once per step.
    pub dist: &'a D,
}

impl<T: Lane, D: Distances<T>> View<'_, T, D> {
    /// Every other UAV `j` within the detection radius of UAV `i` in some lane, by ascending
    /// index, as `(j, d, near)`: `d` its distance (m), `near` the lanes where it is within.
    #[inline(always)]
    pub fn sensed_uavs(&self) -> SensedUavs<T, impl Iterator<Item = T> + '_> {
        SensedUavs {
            all: self.dist.uavs(self.i).enumerate(),
            own: self.i,
            range: self.p.detection_radius,
        }
    }

    /// Every obstacle whose disc comes within the detection radius of UAV `i` in some lane, in
    /// list order, as `(o, s, near)`: `s` the squared centre distance (m^2), `near` the lanes
    /// where it is within.
    #[inline(always)]
    pub fn sensed_obstacles(&self) -> SensedObstacles<'_, T, impl Iterator<Item = T> + '_> {
        SensedObstacles {
            all: self.dist.obstacles_sq(self.i).enumerate(),
            obstacles: self.obstacles,
            range: self.p.detection_radius,
        }
    }
}

/// [`View::sensed_uavs`]. A plain iterator rather than a callback: a law's body stays in the
/// caller's function, where the lanes' instruction set is enabled.
pub struct SensedUavs<T: Lane, I> {
    all: std::iter::Enumerate<I>,
    own: usize,
    range: T,
}

impl<T: Lane, I: Iterator<Item = T>> Iterator for SensedUavs<T, I> {
    type Item = (usize, T, T::Mask);
    #[inline(always)]
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let (j, d) = self.all.next()?;
            if j == self.own {
                continue;
            }
            let near = d.less(self.range);
            if near.any() {
                return Some((j, d, near));
            }
        }
    }
}

/// [`View::sensed_obstacles`].
pub struct SensedObstacles<'a, T: Lane, I> {
    all: std::iter::Enumerate<I>,
    obstacles: &'a [Obstacle<T>],
    range: T,
}

impl<'a, T: Lane, I: Iterator<Item = T>> Iterator for SensedObstacles<'a, T, I> {
    type Item = (&'a Obstacle<T>, T, T::Mask);
    #[inline(always)]
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let (o, sq) = self.all.next()?;
            let ob = &self.obstacles[o];
            let reach = self.range + ob.radius;
            let near = sq.less(reach * reach);
            if near.any() {
                return Some((ob, sq, near));
            }
        }
    }
}

/// A formation controller: one step of UAV `i`'s law.
///
/// The runner keeps one [`Memory`] per UAV for the law's latched state and reads its `mode`
/// for the traces and the time-per-mode metrics; a law without modes leaves it `Free`, the
/// baselines use `Free` / `Apf` / `Escape` for "nominal", "constrained" and "fallback"
/// (docs/controllers.md). The command is bounded by the actuator limit afterwards
/// ([`crate::control::law::limit_command`]) only where the law says so: every built-in law
/// applies it itself.
pub trait Controller<T: Lane> {
    /// The acceleration command of UAV `view.i` (m/s^2), advancing its memory `m`; `entered`
    /// hears the lanes where the UAV entered its fallback mode (`Escape`) this step.
    fn control<D: Distances<T>>(
        &self,
        view: &View<'_, T, D>,
        m: &mut Memory<T>,
        entered: impl FnOnce(T::Mask),
    ) -> V2<T>;
}

/// The paper's hybrid IAPF law (docs/model.md 3.9) with the switches of `[controller]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Iapf;

impl<T: Lane> Controller<T> for Iapf {
    #[inline(always)]
    fn control<D: Distances<T>>(
        &self,
        s: &View<'_, T, D>,
        m: &mut Memory<T>,
        entered: impl FnOnce(T::Mask),
    ) -> V2<T> {
        uav_control(
            s.p,
            s.f,
            s.obstacles,
            s.x,
            s.v,
            m,
            s.tick,
            s.i,
            s.far,
            s.dist,
            entered,
        )
    }
}

/// The law the parameters name (`Params::kind`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Builtin;

impl<T: Lane> Controller<T> for Builtin {
    #[inline(always)]
    fn control<D: Distances<T>>(
        &self,
        s: &View<'_, T, D>,
        m: &mut Memory<T>,
        entered: impl FnOnce(T::Mask),
    ) -> V2<T> {
        match s.p.kind {
            ControllerKind::Iapf => Iapf.control(s, m, entered),
            ControllerKind::Cbf => crate::control::cbf::Cbf.control(s, m, entered),
            ControllerKind::Orca => crate::control::orca::Orca.control(s, m, entered),
            ControllerKind::Flocking => crate::control::flocking::Flocking.control(s, m, entered),
        }
    }
}
