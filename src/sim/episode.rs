//! The episode runner: control law, semi-implicit Euler (Jacobi update), the distance-based
//! collision judge, arrival / trap / timeout, and on-line metrics. Generic over the float type;
//! the `f32` instantiation is the path `shaders/episode.wgsl` mirrors (keep in sync).

use crate::control::law::{control_law_with, saturate, Distances, Memory};
use crate::model::{Formation, Obstacle, Params};
use crate::real::{Real, V2};
use crate::sim::metrics::{Collision, CollisionKind, EpisodeSummary, Outcome};

/// Receives every simulated state (for traces). `u` is the control applied from that state
/// (zero for the final state).
pub trait Observer<T> {
    /// Whether the runner accumulates the diagnostics that only reports read: control effort,
    /// path length, peak speeds, time per mode and the closest obstacle-centre distance.
    /// Sweeps set it to `false`; those fields of the summary then keep their initial values (0,
    /// or +inf for the distance). Nothing else (trajectory, outcome, spacing, clearance, Reward)
    /// depends on it.
    const DIAGNOSTICS: bool = true;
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

/// Observer that records nothing; the summary is complete.
pub struct NoObserver;
impl<T> Observer<T> for NoObserver {
    #[inline(always)]
    fn state(&mut self, _: u32, _: f64, _: &[V2<T>], _: &[V2<T>], _: &[V2<T>], _: &[Memory<T>]) {}
}

/// Observer for sweeps: records nothing and skips the report-only diagnostics
/// ([`Observer::DIAGNOSTICS`] is `false`).
pub struct Lean;
impl<T> Observer<T> for Lean {
    const DIAGNOSTICS: bool = false;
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
    /// Distances of the current state, filled by the measurement and read by the law:
    /// `d_obs[i * obstacles + o] = ||x_i - Ob_o||`, `d_uav[i * n + j] = ||x_i - x_j||` (m).
    d_obs: Vec<T>,
    d_uav: Vec<T>,
}

/// The distance table of [`Scratch`] as the law's [`Distances`] source.
struct Table<'a, T> {
    d_obs: &'a [T],
    d_uav: &'a [T],
    n: usize,
    n_obs: usize,
}

impl<T: Real> Distances<T> for Table<'_, T> {
    #[inline(always)]
    fn obstacles(&self, i: usize) -> impl Iterator<Item = T> {
        self.d_obs[i * self.n_obs..(i + 1) * self.n_obs]
            .iter()
            .copied()
    }
    #[inline(always)]
    fn uavs(&self, i: usize) -> impl Iterator<Item = T> {
        self.d_uav[i * self.n..(i + 1) * self.n].iter().copied()
    }
}

const NEVER: u32 = u32::MAX;

impl<T: Real> Scratch<T> {
    fn reset(&mut self, x0: &[V2<T>], v0: &[V2<T>], n_obs: usize) {
        let n = x0.len();
        self.d_obs.clear();
        self.d_obs.resize(n * n_obs, T::zero());
        self.d_uav.clear();
        self.d_uav.resize(n * n, T::zero());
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

/// `min` for values known not to be NaN (every distance and gap of a finite state): one compare
/// instead of the NaN-aware `Float::min`, with the same result.
#[inline(always)]
fn lower<T: Real>(a: T, b: T) -> T {
    if b < a {
        b
    } else {
        a
    }
}

/// `max` for values known not to be NaN (see [`lower`]).
#[inline(always)]
fn upper<T: Real>(a: T, b: T) -> T {
    if b > a {
        b
    } else {
        a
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
    let obstacles = ep.obstacles;
    let n_obs = obstacles.len();
    s.reset(ep.x0, ep.v0, n_obs);
    // Local slices: the optimiser then knows the buffers do not alias each other.
    let Scratch {
        x,
        v,
        u,
        mem,
        pair_min,
        pair_max,
        trap_ref,
        path,
        mode_steps,
        arrival,
        escape,
        d_obs,
        d_uav,
    } = s;
    let (x, v, u, mem) = (&mut x[..n], &mut v[..n], &mut u[..n], &mut mem[..n]);
    let (pair_min, pair_max) = (&mut pair_min[..], &mut pair_max[..]);
    let (trap_ref, path, mode_steps) = (&mut trap_ref[..n], &mut path[..n], &mut mode_steps[..n]);
    let (arrival, escape) = (&mut arrival[..n], &mut escape[..n]);
    let (d_obs, d_uav) = (&mut d_obs[..n * n_obs], &mut d_uav[..n * n]);
    let desired = &f.desired[..pair_min.len()];
    let targets = &f.targets[..n];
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
        // Measure state k. The first touching pair (row order) and the first obstacle contact
        // (UAV-major, obstacles in list order) are kept; an obstacle contact takes precedence
        // over a UAV pair touching at the same step.
        // The closest pair and the smallest gap of this step decide whether anything touched;
        // only then is the first contact looked up (min is exact, so the order does not matter).
        let mut e = T::zero();
        let mut pi = 0;
        let mut step_pair = T::infinity();
        for i in 0..n {
            let xi = x[i];
            for j in (i + 1)..n {
                let d = (xi - x[j]).norm();
                d_uav[i * n + j] = d;
                d_uav[j * n + i] = d;
                e += (d - desired[pi]).abs();
                pair_min[pi] = lower(pair_min[pi], d);
                pair_max[pi] = upper(pair_max[pi], d);
                step_pair = lower(step_pair, d);
                pi += 1;
            }
        }
        let mut step_gap = T::infinity();
        for i in 0..n {
            let xi = x[i];
            let row = &mut d_obs[i * n_obs..(i + 1) * n_obs];
            for (ob, slot) in obstacles.iter().zip(row.iter_mut()) {
                let d = (xi - ob.center).norm();
                *slot = d;
                if O::DIAGNOSTICS {
                    min_dist = lower(min_dist, d);
                }
                step_gap = lower(step_gap, d - ob.radius - p.body_radius);
            }
            if O::DIAGNOSTICS {
                let vi = v[i];
                peak = peak.max(vi.norm());
                peak_axis = peak_axis.max(vi.x.abs().max(vi.y.abs()));
            }
        }
        min_clear = lower(min_clear, step_gap);
        // Only the first contact of a run is recorded (a stepper may fly on through contacts).
        if collision.is_none() {
            let first_obs = (step_gap <= T::zero())
                .then(|| {
                    (0..n)
                        .flat_map(|i| (0..n_obs).map(move |o| (i, o)))
                        .find(|&(i, o)| {
                            d_obs[i * n_obs + o] - obstacles[o].radius - p.body_radius <= T::zero()
                        })
                })
                .flatten();
            let first_pair = (step_pair <= two_rho)
                .then(|| {
                    (0..n)
                        .flat_map(|i| ((i + 1)..n).map(move |j| (i, j)))
                        .find(|&(i, j)| d_uav[i * n + j] <= two_rho)
                })
                .flatten();
            if let Some((uav, other)) = first_obs {
                collision = Some(Collision {
                    t: time(k),
                    kind: CollisionKind::UavObstacle,
                    uav,
                    other,
                });
            } else if let Some((uav, other)) = first_pair {
                collision = Some(Collision {
                    t: time(k),
                    kind: CollisionKind::UavUav,
                    uav,
                    other,
                });
            }
        }
        if collision.is_some() && stepper.stops_on_collision() {
            outcome = Outcome::Collided;
            break;
        }
        let mut all_arrived = true;
        for i in 0..n {
            if (x[i] - targets[i]).norm() < p.arrival_tolerance {
                if arrival[i] == NEVER {
                    arrival[i] = k;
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
                let away = (x[i] - targets[i]).norm() >= p.arrival_tolerance;
                if away && (x[i] - trap_ref[i]).norm() >= p.stall_distance {
                    stuck = false;
                }
                trap_ref[i] = x[i];
            }
            if stuck {
                outcome = Outcome::Trapped;
                break;
            }
        }

        let table = Table {
            d_obs,
            d_uav,
            n,
            n_obs,
        };
        match control_law_with(p, f, obstacles, x, v, mem, k, u, &table) {
            Ok(upd) => {
                if upd.escape_entered != 0 {
                    for (i, first) in escape.iter_mut().enumerate().take(64) {
                        if upd.escape_entered & (1u64 << i) != 0 && *first == NEVER {
                            *first = k;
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
        obs.state(k, time(k), x, v, u, mem);
        err_int += e * dt;
        if O::DIAGNOSTICS {
            for i in 0..n {
                effort += u[i].norm2() * dt;
                mode_steps[i][mem[i].mode as usize] += 1;
            }
        }
        if let Err(msg) = stepper.advance(p, k, x, v, u) {
            stepper_fault = Some(msg);
            outcome = Outcome::NumericFault;
            break;
        }
        if O::DIAGNOSTICS {
            for i in 0..n {
                path[i] += v[i].norm() * dt;
            }
        }
        k += 1;
    }
    for ui in u.iter_mut() {
        *ui = V2::zero();
    }
    obs.state(k, time(k), x, v, u, mem);

    let t_end = time(k);
    let mut min_sp = T::infinity();
    let mut max_sp = T::zero();
    let mut max_change = T::zero();
    for q in 0..pair_min.len() {
        min_sp = min_sp.min(pair_min[q]);
        max_sp = max_sp.max(pair_max[q]);
        max_change = max_change.max(pair_max[q] - pair_min[q]);
    }
    let at = |k: u32| if k == NEVER { None } else { Some(time(k)) };
    let stuck = if matches!(outcome, Outcome::Trapped | Outcome::Timeout) {
        (0..n)
            .filter(|&i| (x[i] - targets[i]).norm() >= p.arrival_tolerance)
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
        path_length: path.iter().map(|l| l.f64()).collect(),
        peak_speed: peak.f64(),
        peak_axis_speed: peak_axis.f64(),
        mode_time: mode_steps
            .iter()
            .map(|m| [m[0] as f64 * dt64, m[1] as f64 * dt64, m[2] as f64 * dt64])
            .collect(),
        arrival_time: arrival.iter().map(|&k| at(k)).collect(),
        escape_entry: escape.iter().map(|&k| at(k)).collect(),
        stuck,
        numeric_fault: fault.map(|f| f.to_string()).or(stepper_fault),
    }
}
