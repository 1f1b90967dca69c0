//! The episode runner: control law, semi-implicit Euler (Jacobi update), the distance-based
//! collision judge, arrival / trap / timeout, and on-line metrics. Generic over the float type;
//! the `f32` instantiation is the path `shaders/episode.wgsl` mirrors (keep in sync).

use crate::control::law::{control_law, saturate, Memory};
use crate::model::{Formation, Obstacle, Params};
use crate::real::{Real, V2};
use crate::sim::metrics::{Collision, CollisionKind, EpisodeSummary, Outcome};

/// Receives every simulated state (for traces). `u` is the control applied from that state
/// (zero for the final state).
pub trait Observer<T> {
    fn state(
        &mut self,
        step: u32,
        t: f64,
        x: &[V2<T>],
        v: &[V2<T>],
        u: &[V2<T>],
        mem: &[Memory<T>],
    );
}

/// Observer that records nothing (sweeps).
pub struct NoObserver;
impl<T> Observer<T> for NoObserver {
    #[inline(always)]
    fn state(&mut self, _: u32, _: f64, _: &[V2<T>], _: &[V2<T>], _: &[V2<T>], _: &[Memory<T>]) {}
}

/// One episode to fly: everything borrowed, nothing allocated.
#[derive(Clone, Copy)]
pub struct Episode<'a, T> {
    pub params: &'a Params<T>,
    pub formation: &'a Formation<T>,
    pub obstacles: &'a [Obstacle<T>],
    /// Initial positions (m) and velocities (m/s).
    pub x0: &'a [V2<T>],
    pub v0: &'a [V2<T>],
    /// Timeout in steps (T_max / dt).
    pub max_steps: u32,
    /// Trap window in steps.
    pub trap_steps: u32,
}

/// Reusable per-thread buffers, so the step loop never allocates.
#[derive(Debug, Default)]
pub struct Scratch<T> {
    pub x: Vec<V2<T>>,
    pub v: Vec<V2<T>>,
    pub u: Vec<V2<T>>,
    pub mem: Vec<Memory<T>>,
    pair_min: Vec<T>,
    pair_max: Vec<T>,
    trap_ref: Vec<V2<T>>,
    path: Vec<T>,
    mode_steps: Vec<[u32; 3]>,
    arrival: Vec<u32>,
    escape: Vec<u32>,
}

const NEVER: u32 = u32::MAX;

impl<T: Real> Scratch<T> {
    fn reset(&mut self, x0: &[V2<T>], v0: &[V2<T>]) {
        let n = x0.len();
        let pairs = n * n.saturating_sub(1) / 2;
        self.x.clear();
        self.x.extend_from_slice(x0);
        self.v.clear();
        self.v.extend_from_slice(v0);
        self.u.clear();
        self.u.resize(n, V2::zero());
        self.mem.clear();
        self.mem.extend(x0.iter().map(|&x| Memory::new(x)));
        self.pair_min.clear();
        self.pair_min.resize(pairs, T::infinity());
        self.pair_max.clear();
        self.pair_max.resize(pairs, T::zero());
        self.trap_ref.clear();
        self.trap_ref.extend_from_slice(x0);
        self.path.clear();
        self.path.resize(n, T::zero());
        self.mode_steps.clear();
        self.mode_steps.resize(n, [0; 3]);
        self.arrival.clear();
        self.arrival.resize(n, NEVER);
        self.escape.clear();
        self.escape.resize(n, NEVER);
    }
}

/// Semi-implicit Euler, Jacobi: `v <- sat(v + dt u)`, then `x <- x + dt v` for every UAV.
#[inline(always)]
pub fn integrate<T: Real>(p: &Params<T>, x: &mut [V2<T>], v: &mut [V2<T>], u: &[V2<T>]) {
    for i in 0..x.len() {
        v[i] = saturate(p, v[i] + u[i].scale(p.dt));
        x[i] += v[i].scale(p.dt);
    }
}

/// Advances the state by one step from the control computed at that state: the fast
/// simulator's semi-implicit Euler ([`EulerStepper`]) or an external engine (the rapier
/// co-simulation in `physics::cosim`). A hook so that arrival, trap, timeout and every metric
/// stay one piece of code whichever integrator moves the UAVs.
pub trait Stepper<T> {
    /// Moves `x` (m) and `v` (m/s) from step `k` to step `k + 1` under the control `u` (m/s^2).
    /// An `Err` ends the run as [`Outcome::NumericFault`] with that message.
    fn advance(
        &mut self,
        p: &Params<T>,
        k: u32,
        x: &mut [V2<T>],
        v: &mut [V2<T>],
        u: &[V2<T>],
    ) -> Result<(), String>;
    /// Whether the distance-based collision judge ends the run (the fast simulator: yes). When
    /// it does not, the summary's `collision` holds the first contact the judge saw and
    /// `outcome` says how the run ended (arrived, trapped, timeout).
    fn stops_on_collision(&self) -> bool {
        true
    }
}

/// The fast simulator's integrator: [`integrate`].
pub struct EulerStepper;
impl<T: Real> Stepper<T> for EulerStepper {
    #[inline(always)]
    fn advance(
        &mut self,
        p: &Params<T>,
        _k: u32,
        x: &mut [V2<T>],
        v: &mut [V2<T>],
        u: &[V2<T>],
    ) -> Result<(), String> {
        integrate(p, x, v, u);
        Ok(())
    }
}

/// Flies one episode to arrival, collision, trap or timeout and returns its metrics.
pub fn run_episode<T: Real, O: Observer<T>>(
    ep: &Episode<'_, T>,
    s: &mut Scratch<T>,
    obs: &mut O,
) -> EpisodeSummary {
    run_episode_with(ep, s, obs, &mut EulerStepper)
}

/// [`run_episode`] with another integrator (see [`Stepper`]).
pub fn run_episode_with<T: Real, O: Observer<T>, S: Stepper<T>>(
    ep: &Episode<'_, T>,
    s: &mut Scratch<T>,
    obs: &mut O,
    stepper: &mut S,
) -> EpisodeSummary {
    let p = ep.params;
    let f = ep.formation;
    let n = ep.x0.len();
    s.reset(ep.x0, ep.v0);
    let dt = p.dt;
    let two_rho = p.body_radius + p.body_radius;

    let mut err_int = T::zero();
    let mut effort = T::zero();
    let mut min_clear = T::infinity();
    let mut min_dist = T::infinity();
    let mut peak = T::zero();
    let mut peak_axis = T::zero();
    let mut collision: Option<Collision> = None;
    let outcome;
    let mut fault = None;
    let mut stepper_fault: Option<String> = None;
    let mut k: u32 = 0;
    let time = |k: u32| k as f64 * p.dt.f64();

    loop {
        // Measure state k.
        let mut e = T::zero();
        let mut pi = 0;
        for i in 0..n {
            for j in (i + 1)..n {
                let d = (s.x[i] - s.x[j]).norm();
                e += (d - f.desired[pi]).abs();
                s.pair_min[pi] = s.pair_min[pi].min(d);
                s.pair_max[pi] = s.pair_max[pi].max(d);
                if collision.is_none() && d <= two_rho {
                    collision = Some(Collision {
                        t: time(k),
                        kind: CollisionKind::UavUav,
                        uav: i,
                        other: j,
                    });
                }
                pi += 1;
            }
        }
        for i in 0..n {
            for (o, ob) in ep.obstacles.iter().enumerate() {
                let d = (s.x[i] - ob.center).norm();
                min_dist = min_dist.min(d);
                let gap = d - ob.radius - p.body_radius;
                min_clear = min_clear.min(gap);
                if gap <= T::zero() {
                    // Obstacle contacts take precedence over a UAV pair touching at the same step.
                    if collision.is_none_or(|c| c.kind == CollisionKind::UavUav && c.t == time(k)) {
                        collision = Some(Collision {
                            t: time(k),
                            kind: CollisionKind::UavObstacle,
                            uav: i,
                            other: o,
                        });
                    }
                }
            }
            let vi = s.v[i];
            peak = peak.max(vi.norm());
            peak_axis = peak_axis.max(vi.x.abs().max(vi.y.abs()));
        }
        if collision.is_some() && stepper.stops_on_collision() {
            outcome = Outcome::Collided;
            break;
        }
        let mut all_arrived = true;
        for i in 0..n {
            if (s.x[i] - f.targets[i]).norm() < p.arrival_tolerance {
                if s.arrival[i] == NEVER {
                    s.arrival[i] = k;
                }
            } else {
                all_arrived = false;
            }
        }
        if all_arrived {
            outcome = Outcome::Arrived;
            break;
        }
        if k >= ep.max_steps {
            outcome = Outcome::Timeout;
            break;
        }
        if k > 0 && ep.trap_steps > 0 && k % ep.trap_steps == 0 {
            let mut stuck = true;
            for i in 0..n {
                let away = (s.x[i] - f.targets[i]).norm() >= p.arrival_tolerance;
                if away && (s.x[i] - s.trap_ref[i]).norm() >= p.stall_distance {
                    stuck = false;
                }
                s.trap_ref[i] = s.x[i];
            }
            if stuck {
                outcome = Outcome::Trapped;
                break;
            }
        }

        match control_law(p, f, ep.obstacles, &s.x, &s.v, &mut s.mem, k, &mut s.u) {
            Ok(upd) => {
                if upd.escape_entered != 0 {
                    for i in 0..n.min(64) {
                        if upd.escape_entered & (1u64 << i) != 0 && s.escape[i] == NEVER {
                            s.escape[i] = k;
                        }
                    }
                }
            }
            Err(nf) => {
                fault = Some(nf);
                outcome = Outcome::NumericFault;
                break;
            }
        }
        obs.state(k, time(k), &s.x, &s.v, &s.u, &s.mem);
        err_int += e * dt;
        for i in 0..n {
            effort += s.u[i].norm2() * dt;
            s.mode_steps[i][s.mem[i].mode as usize] += 1;
        }
        if let Err(msg) = stepper.advance(p, k, &mut s.x, &mut s.v, &s.u) {
            stepper_fault = Some(msg);
            outcome = Outcome::NumericFault;
            break;
        }
        for i in 0..n {
            s.path[i] += s.v[i].norm() * dt;
        }
        k += 1;
    }
    for u in s.u.iter_mut() {
        *u = V2::zero();
    }
    obs.state(k, time(k), &s.x, &s.v, &s.u, &s.mem);

    let t_end = time(k);
    let mut min_sp = T::infinity();
    let mut max_sp = T::zero();
    let mut max_change = T::zero();
    for q in 0..s.pair_min.len() {
        min_sp = min_sp.min(s.pair_min[q]);
        max_sp = max_sp.max(s.pair_max[q]);
        max_change = max_change.max(s.pair_max[q] - s.pair_min[q]);
    }
    let at = |k: u32| if k == NEVER { None } else { Some(time(k)) };
    let stuck = if matches!(outcome, Outcome::Trapped | Outcome::Timeout) {
        (0..n)
            .filter(|&i| (s.x[i] - f.targets[i]).norm() >= p.arrival_tolerance)
            .collect()
    } else {
        Vec::new()
    };
    let dt64 = p.dt.f64();
    EpisodeSummary {
        outcome,
        steps: k,
        t_end,
        mission_time: (outcome == Outcome::Arrived).then_some(t_end),
        collision,
        formation_error_integral: err_int.f64(),
        min_clearance: min_clear.f64(),
        min_obstacle_distance: min_dist.f64(),
        min_spacing: if n > 1 { min_sp.f64() } else { 0.0 },
        max_spacing: max_sp.f64(),
        max_spacing_change: max_change.f64(),
        control_effort: effort.f64(),
        path_length: s.path.iter().map(|l| l.f64()).collect(),
        peak_speed: peak.f64(),
        peak_axis_speed: peak_axis.f64(),
        mode_time: s
            .mode_steps
            .iter()
            .map(|m| [m[0] as f64 * dt64, m[1] as f64 * dt64, m[2] as f64 * dt64])
            .collect(),
        arrival_time: s.arrival.iter().map(|&k| at(k)).collect(),
        escape_entry: s.escape.iter().map(|&k| at(k)).collect(),
        stuck,
        numeric_fault: fault.map(|f| f.to_string()).or(stepper_fault),
    }
}
