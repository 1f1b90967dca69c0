//! The disturbed step (docs/model.md 9): what each UAV measures and hears, and the control it
//! applies, under the disturbances of [`crate::model::Disturbed`]. The episode runner calls it
//! in place of the plain law when any disturbance is on; the collision judge, arrival, trap and
//! metrics keep reading the true state. Every draw comes from [`crate::sim::noise`], keyed by
//! (seed, field, step, UAV, stream).

use crate::control::controller::{Controller, View};
use crate::control::law::{far_field, stall_checkpoint, Direct, Memory, ModeUpdate, NumericFault};
use crate::model::{Formation, Obstacle, Params};
use crate::real::lane::{F32s, Kernels};
use crate::real::{Lane, Mask, Real, V2};
use crate::sim::noise::{
    cos_sin, draw, normal, normal_lanes, uniform_lanes, DrawKeys, LaneWords, Stream, COMMON,
};

/// Per-episode buffers of the disturbed step, sized once per episode (the delay ring holds
/// `delay_steps + 1` states per UAV, bounded by the scenario check). In the SIMD lanes each
/// lane holds its own episode's buffers; the ring's write slot is common to the lanes.
#[derive(Debug, Default)]
pub struct Perception<T> {
    /// Measured own position (m) and velocity (m/s) of each UAV at this step.
    xm: Vec<V2<T>>,
    vm: Vec<V2<T>>,
    /// Ring of measured states, `delay_steps + 1` slots of `n`; slot `pos` takes this step's,
    /// and the slot after it holds the state of `delay_steps` steps ago (every slot holds the
    /// first state until then).
    hist_x: Vec<V2<T>>,
    hist_v: Vec<V2<T>>,
    pos: usize,
    /// Last delivered state of `j` at receiver `i`: `last[i n + j]`.
    last_x: Vec<V2<T>>,
    last_v: Vec<V2<T>>,
    /// The swarm as one receiver knows it this step.
    view_x: Vec<V2<T>>,
    view_v: Vec<V2<T>>,
    /// The obstacles as one receiver sees them this step, one per obstacle: a missed one at
    /// infinity, where every law's obstacle terms leave it out.
    seen: Vec<Obstacle<T>>,
    /// The common wind gust (m/s^2).
    gust: V2<T>,
}

impl<T: Lane> Perception<T> {
    /// Sizes the buffers for `n` UAVs among `n_obs` obstacles with a ring of `delay_steps + 1`
    /// slots, every value zero.
    fn size(&mut self, n: usize, n_obs: usize, delay_steps: u32) {
        let slots = delay_steps as usize + 1;
        let fill = |buf: &mut Vec<V2<T>>, len: usize| {
            buf.clear();
            buf.resize(len, V2::zero());
        };
        fill(&mut self.xm, n);
        fill(&mut self.vm, n);
        fill(&mut self.hist_x, slots * n);
        fill(&mut self.hist_v, slots * n);
        fill(&mut self.view_x, n);
        fill(&mut self.view_v, n);
        fill(&mut self.last_x, n * n);
        fill(&mut self.last_v, n * n);
        self.pos = 0;
        self.seen.clear();
        self.seen.resize(
            n_obs,
            Obstacle {
                center: V2::zero(),
                radius: T::zero(),
            },
        );
        self.gust = V2::zero();
    }
}

impl<T: Real> Perception<T> {
    /// Sizes the buffers for `n` UAVs starting at `x0` / `v0`: before the first delivery a
    /// receiver knows each neighbour's initial state.
    pub(crate) fn reset(&mut self, p: &Params<T>, x0: &[V2<T>], v0: &[V2<T>], n_obs: usize) {
        let n = x0.len();
        let d = &p.disturbance;
        self.size(n, n_obs, d.delay_steps);
        for i in 0..n {
            self.last_x[i * n..(i + 1) * n].copy_from_slice(x0);
            self.last_v[i * n..(i + 1) * n].copy_from_slice(v0);
        }
        self.gust = if d.gusty {
            let w = draw(d.seed, d.field, 0, COMMON, Stream::Gust, 0);
            V2::new(normal::<T>(w[0]), normal::<T>(w[1])).scale(d.gust_sigma)
        } else {
            V2::zero()
        };
    }
}

impl<const W: usize, K: Kernels> Perception<F32s<W, K>> {
    /// Sizes the lanes' buffers (see [`Perception::reset`]); each lane is then set by
    /// [`Self::start_lane`].
    pub(crate) fn size_lanes(&mut self, n: usize, n_obs: usize, delay_steps: u32) {
        self.size(n, n_obs, delay_steps);
    }

    /// Lane `l` starts the episode whose scalar buffers `one` has just been reset.
    pub(crate) fn start_lane(&mut self, l: usize, one: &Perception<f32>) {
        let set = |to: &mut [V2<F32s<W, K>>], from: &[V2<f32>]| {
            for (a, b) in to.iter_mut().zip(from) {
                a.x.0[l] = b.x;
                a.y.0[l] = b.y;
            }
        };
        set(&mut self.last_x, &one.last_x);
        set(&mut self.last_v, &one.last_v);
        set(std::slice::from_mut(&mut self.gust), &[one.gust]);
    }
}

impl<T> Perception<T> {
    /// The own positions (m) and velocities (m/s) the UAVs measured at the last step.
    pub(crate) fn measured(&self) -> (&[V2<T>], &[V2<T>]) {
        (&self.xm, &self.vm)
    }
}

/// Gaussian noise of sigma `s` on both axes of `x` from words `a`, `b` of `w`, in the lanes of
/// `on` (`s > 0`): elsewhere `x` as it is, so an unused switch changes no bit. Everything the
/// lanes call per step is an inlined function, not a closure: a closure is compiled out of
/// line without the lane runner's instruction set.
#[inline(always)]
fn noisy<T: Lane, const L: usize>(
    x: V2<T>,
    s: T,
    on: T::Mask,
    w: &LaneWords<L>,
    a: usize,
    b: usize,
) -> V2<T> {
    if !on.any() {
        return x;
    }
    let z = V2::new(normal_lanes::<T, L>(w, a), normal_lanes::<T, L>(w, b));
    V2::select(on, x + z.scale(s), x)
}

/// The keys of one episode's draws at step `k`.
fn keys_at<T: Lane>(p: &Params<T>, k: u32) -> DrawKeys<1> {
    DrawKeys {
        seed: [[p.disturbance.seed[0]], [p.disturbance.seed[1]]],
        field: [p.disturbance.field],
        step: [k],
    }
}

/// The control of every UAV at step `k` (m/s^2) under sensing and link disturbances, one
/// episode ([`disturbed_law_lanes`] in one lane).
#[allow(clippy::too_many_arguments)]
pub(crate) fn disturbed_law<T: Real, C: Controller<T>>(
    law: &C,
    p: &Params<T>,
    f: &Formation<T>,
    obstacles: &[Obstacle<T>],
    x: &[V2<T>],
    v: &[V2<T>],
    mem: &mut [Memory<T>],
    k: u32,
    u: &mut [V2<T>],
    s: &mut Perception<T>,
) -> Result<ModeUpdate, NumericFault> {
    let mut upd = ModeUpdate::default();
    let tick = stall_checkpoint(p, k);
    let keys = keys_at(p, k);
    let run = disturbed_law_lanes(
        law,
        p,
        f,
        obstacles,
        x,
        v,
        mem,
        &keys,
        k == 0,
        tick,
        u,
        s,
        |i, entered| {
            if entered {
                upd.escape_entered |= 1u64 << (i as u32 & 63);
            }
        },
    );
    match run {
        Ok(_) => Ok(upd),
        Err(i) => Err(NumericFault {
            uav: i + 1,
            step: k,
        }),
    }
}

/// The control applied at step `k` ([`apply_actuation_lanes`] in one lane).
pub(crate) fn apply_actuation<T: Real>(
    p: &Params<T>,
    k: u32,
    u: &mut [V2<T>],
    s: &mut Perception<T>,
) {
    apply_actuation_lanes(p, &keys_at(p, k), u, s)
}

/// The control of every UAV at the step of `keys` (m/s^2) under sensing and link
/// disturbances: each UAV measures its own state, receives its neighbours' (lossy, delayed)
/// messages, sees the obstacles within the detection radius through noisy range and bearing
/// (or misses them), and runs the law ([`Controller::control`]) on that view. Summation orders
/// are the plain law's. Written over lanes (`L` = `T::LANES` episodes, one per lane, each with
/// its keys): `fresh` marks the lanes at their episode's step 0, `tick` the stall checkpoints,
/// `entered` hears the lanes where a UAV entered ESCAPE. The lanes whose control is not finite
/// are returned (one lane: `Err` with the first such UAV).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn disturbed_law_lanes<T: Lane, C: Controller<T>, const L: usize>(
    law: &C,
    p: &Params<T>,
    f: &Formation<T>,
    obstacles: &[Obstacle<T>],
    x: &[V2<T>],
    v: &[V2<T>],
    mem: &mut [Memory<T>],
    keys: &DrawKeys<L>,
    fresh: T::Mask,
    tick: T::Mask,
    u: &mut [V2<T>],
    s: &mut Perception<T>,
    mut entered: impl FnMut(usize, T::Mask),
) -> Result<T::Mask, usize> {
    const { assert!(L >= 1) };
    debug_assert_eq!(T::LANES, L);
    let d = &p.disturbance;
    let n = x.len();
    let zero = T::zero();
    // Own measurement, and the ring of what each UAV would send.
    let pos_on = d.position_sigma.greater(zero);
    let vel_on = d.velocity_sigma.greater(zero);
    let sensing = (pos_on | vel_on).any();
    for j in 0..n {
        if sensing {
            let w = keys.draw(0, j as u32, Stream::Sensing, 0);
            s.xm[j] = noisy(x[j], d.position_sigma, pos_on, &w, 0, 1);
            s.vm[j] = noisy(v[j], d.velocity_sigma, vel_on, &w, 2, 3);
        } else {
            s.xm[j] = x[j];
            s.vm[j] = v[j];
        }
    }
    let slots = d.delay_steps as usize + 1;
    if fresh.any() {
        // A message sent before `delay` steps have passed carries the first state.
        for q in 0..slots {
            for j in 0..n {
                let e = q * n + j;
                s.hist_x[e] = V2::select(fresh, s.xm[j], s.hist_x[e]);
                s.hist_v[e] = V2::select(fresh, s.vm[j], s.hist_v[e]);
            }
        }
    }
    let now = s.pos * n;
    s.hist_x[now..now + n].copy_from_slice(&s.xm);
    s.hist_v[now..now + n].copy_from_slice(&s.vm);
    // A message sent now carries the state of `delay` steps ago.
    let sent = (s.pos + 1) % slots * n;
    s.pos = (s.pos + 1) % slots;
    for i in 0..n {
        for (slot, &j) in f.neighbours(i).iter().enumerate() {
            let j = j as usize;
            let loss = f.link_loss(i, slot).unwrap_or(d.loss);
            let e = i * n + j;
            let mut delivered = T::Mask::splat(true);
            if d.lossy {
                let risky = loss.greater(zero);
                if risky.any() {
                    let w = keys.draw(0, i as u32, Stream::Link, j as u32);
                    delivered = !risky | uniform_lanes::<T, L>(&w, 0).greater_eq(loss);
                }
            }
            s.last_x[e] = V2::select(delivered, s.hist_x[sent + j], s.last_x[e]);
            s.last_v[e] = V2::select(delivered, s.hist_v[sent + j], s.last_v[e]);
        }
    }
    let far = far_field(p);
    let bearing_on = d.bearing_sigma.greater(zero);
    let range_on = d.range_sigma.greater(zero);
    let obstacle_noise = d.misses || (bearing_on | range_on).any();
    let nowhere = V2::new(T::infinity(), T::infinity());
    let mut fault = T::Mask::splat(false);
    for i in 0..n {
        // The swarm as UAV i knows it: itself measured, neighbours as last heard, the others
        // (only the inter-UAV field reads them) as they measure themselves.
        s.view_x.copy_from_slice(&s.xm);
        s.view_v.copy_from_slice(&s.vm);
        for &j in f.neighbours(i) {
            let e = i * n + j as usize;
            s.view_x[j as usize] = s.last_x[e];
            s.view_v[j as usize] = s.last_v[e];
        }
        let xi = s.xm[i];
        for (o, ob) in obstacles.iter().enumerate() {
            let rel = ob.center - x[i];
            let r = rel.norm();
            // Outside the sensor's reach the obstacle is where the map says.
            let within = !r.greater(p.detection_radius);
            if !within.any() {
                s.seen[o] = *ob;
                continue;
            }
            // Within it the sensor measures the relative position, placed from x^_i.
            let w = if obstacle_noise {
                keys.draw(0, i as u32, Stream::Obstacle, o as u32)
            } else {
                [[0; L]; 4]
            };
            let mut m = rel;
            if bearing_on.any() {
                let (c, sn) = cos_sin(normal_lanes::<T, L>(&w, 2) * d.bearing_sigma);
                let turned = V2::new(c * m.x - sn * m.y, sn * m.x + c * m.y);
                m = V2::select(bearing_on, turned, m);
            }
            let ranged = range_on & r.greater(zero);
            if ranged.any() {
                let range = (r + normal_lanes::<T, L>(&w, 1) * d.range_sigma).max(zero);
                m = V2::select(ranged, m.scale(range / r), m);
            }
            let mut center = V2::select(within, xi + m, ob.center);
            if d.misses {
                let missed =
                    within & uniform_lanes::<T, L>(&w, 0).greater_eq(d.detection_probability);
                center = V2::select(missed, nowhere, center);
            }
            s.seen[o] = Obstacle {
                center,
                radius: ob.radius,
            };
        }
        let dist = Direct {
            x: &s.view_x,
            obstacles: &s.seen,
        };
        let view = View {
            p,
            f,
            obstacles: &s.seen,
            x: &s.view_x,
            v: &s.view_v,
            i,
            tick,
            far,
            dist: &dist,
        };
        let ui = law.control(&view, &mut mem[i], |m| entered(i, m));
        let bad = !ui.is_finite();
        if bad.any() {
            if L == 1 {
                return Err(i);
            }
            fault = fault | bad;
        }
        u[i] = ui;
    }
    Ok(fault)
}

/// The lanes where `a` is zero (a function, not a closure: see [`noisy`]).
#[inline(always)]
fn still<T: Lane>(a: T) -> T::Mask {
    !(a.less(T::zero()) | a.greater(T::zero()))
}

/// The control applied at the step of `keys` (m/s^2): `u (1 + noise N(0, 1))` per axis, plus
/// the wind `mean + gust`; then the gust's exact Ornstein-Uhlenbeck step to the next step.
#[inline(always)]
pub(crate) fn apply_actuation_lanes<T: Lane, const L: usize>(
    p: &Params<T>,
    keys: &DrawKeys<L>,
    u: &mut [V2<T>],
    s: &mut Perception<T>,
) {
    let d = &p.disturbance;
    let zero = T::zero();
    let wind = V2::new(d.wind_mean[0], d.wind_mean[1]) + s.gust;
    let windy = !(still(wind.x) & still(wind.y));
    let noisy = d.actuation_noise.greater(zero);
    for (i, ui) in u.iter_mut().enumerate() {
        if noisy.any() {
            let w = keys.draw(0, i as u32, Stream::Actuation, 0);
            let shaken = V2::new(
                ui.x * (T::one() + d.actuation_noise * normal_lanes::<T, L>(&w, 0)),
                ui.y * (T::one() + d.actuation_noise * normal_lanes::<T, L>(&w, 1)),
            );
            *ui = V2::select(noisy, shaken, *ui);
        }
        if windy.any() {
            *ui = V2::select(windy, *ui + wind, *ui);
        }
    }
    if d.gusty {
        let w = keys.draw(1, COMMON, Stream::Gust, 0);
        let z = V2::new(normal_lanes::<T, L>(&w, 0), normal_lanes::<T, L>(&w, 1));
        s.gust = s.gust.scale(d.gust_decay) + z.scale(d.gust_kick);
    }
}
