//! The episode runner in SIMD lanes: `W` f32 episodes side by side, one per lane, through the
//! same step functions as [`run_episode`](super::run_episode) (the law and the steps of
//! `sim::episode` instantiated for [`F32s<W, K>`]), so that every lane's result equals the scalar
//! f32 run of that episode bit for bit.
//!
//! Episodes differ ~30x in length, so a lane whose episode ends takes the next episode of the
//! job at once ([`fly`] asks `next` for it): a lane group never idles on its slowest lane, and
//! only the tail of a job leaves lanes empty. Each episode's numbers depend only on the episode
//! (lanes never mix), so the results do not depend on which lane or group flew it.
//!
//! Disturbed episodes fly the same runner with the disturbed step of `sim::disturb` in place
//! of the plain law: each lane measures, hears and sees with its own episode's noise keys and
//! step, and the episodes of one group share the disturbances' switches ([`same_lane_class`]).
//!
//! The hot loop is compiled for each instruction set, chosen at run time ([`LaneIsa`]): AVX-512
//! (16 lanes), AVX2 (16), SSE2 (4, every x86-64) and NEON (4, every aarch64); each once for any
//! size, once for the built-in sizes with every length fixed ([`FIXED_SIZES`]) and once for
//! disturbed episodes, each variant a function of its own. With AVX2
//! the lane operations are the AVX2 kernels ([`Avx2`]: each value two 256-bit registers, so
//! the per-step bookkeeping of loops and indices is shared by twice the lanes); elsewhere they
//! are plain per-lane loops that the compiler turns into that set's vector code (with AVX-512,
//! [`Avx512`], the table permutes and running extremes still the AVX2 ones). Whatever the
//! runner calls per step is inlined into it: code left out of line is compiled for baseline
//! x86-64, not for the runner's instruction set.

use crate::control::fields::repulsion;
use crate::control::law::{control_law_lanes, Distances, Memory, Mode};
use crate::control::{Builtin, Controller};
use crate::model::motion::motion_time;
use crate::model::{Disturbed, Formation, Movement, Obstacle, Params};
use crate::real::lane::{compress, pick, F32s, Kernels, Mask32, Portable, Tag32, Tags};
#[cfg(all(target_arch = "x86_64", not(test)))]
use crate::real::lane::{Avx2, Avx512};
use crate::real::{Lane, Mask, V2};
use crate::sim::disturb::{apply_actuation_lanes, disturbed_law_lanes, Perception};
use crate::sim::episode::{
    accumulate_effort, check_arrival, contact_of, first_contact, formation_error_share, integrate,
    lower, measure, shared_radius, summarise, time, trap_check, Episode, EscapeLog, Running,
    Scratch, Table, NEVER,
};
use crate::sim::metrics::{Collision, EpisodeSummary, Outcome};
use crate::sim::noise::DrawKeys;

/// What every episode of a job shares: the formation, the initial state and the limits.
#[derive(Clone, Copy)]
pub struct LaneJob<'a> {
    pub formation: &'a Formation<f32>,
    /// Initial positions (m) and velocities (m/s).
    pub x0: &'a [V2<f32>],
    pub v0: &'a [V2<f32>],
    /// Timeout in steps (T_max / dt).
    pub max_steps: u32,
    /// Trap window in steps.
    pub trap_steps: u32,
}

/// One episode for a lane: its slot (the caller's index), the candidate's parameters and the
/// field's obstacles. Every episode of one [`fly`] call has the same number of obstacles and
/// parameters that differ only in their real values (weights), not in their switches.
#[derive(Clone, Copy)]
pub struct LaneEpisode<'a> {
    pub slot: usize,
    pub params: &'a Params<f32>,
    /// Where the obstacles stand at t = 0.
    pub obstacles: &'a [Obstacle<f32>],
    /// How they move (empty when they stand still).
    pub movement: &'a Movement<f32>,
    /// The field's noise key (`Disturbed::field`; unused without disturbances).
    pub noise_field: u32,
}

/// Lane-steps flown: `used` of them advanced an episode, `offered` = lanes x steps.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Occupancy {
    pub used: u64,
    pub offered: u64,
}

impl Occupancy {
    /// Fraction of lane-steps that did useful work.
    pub fn fraction(&self) -> f64 {
        if self.offered == 0 {
            1.0
        } else {
            self.used as f64 / self.offered as f64
        }
    }
}

/// The instruction sets the lane runner is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LaneIsa {
    /// x86-64 AVX-512F, 16 lanes.
    Avx512,
    /// x86-64 AVX2, 16 lanes (two 256-bit registers per value).
    Avx2,
    /// x86-64 baseline SSE2, 4 lanes.
    Sse2,
    /// aarch64 NEON, 4 lanes.
    Neon,
    /// Any other target: 4 lanes of portable code.
    Portable,
}

impl LaneIsa {
    pub fn name(self) -> &'static str {
        match self {
            LaneIsa::Avx512 => "avx512",
            LaneIsa::Avx2 => "avx2",
            LaneIsa::Sse2 => "sse2",
            LaneIsa::Neon => "neon",
            LaneIsa::Portable => "portable",
        }
    }
    /// Episodes flown side by side (the width each set's runner is compiled for).
    pub const fn lanes(self) -> usize {
        match self {
            LaneIsa::Avx512 => 16,
            LaneIsa::Avx2 => 16,
            _ => 4,
        }
    }
    /// The widest set this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
            {
                return LaneIsa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return LaneIsa::Avx2;
            }
            LaneIsa::Sse2
        }
        #[cfg(target_arch = "aarch64")]
        {
            LaneIsa::Neon
        }
        #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
        {
            LaneIsa::Portable
        }
    }
    /// Every set this CPU runs, widest first.
    pub fn supported() -> Vec<Self> {
        let all = [
            LaneIsa::Avx512,
            LaneIsa::Avx2,
            LaneIsa::Sse2,
            LaneIsa::Neon,
            LaneIsa::Portable,
        ];
        let best = Self::detect();
        let from = all.iter().position(|&i| i == best).unwrap_or(0);
        all[from..]
            .iter()
            .copied()
            .filter(|i| match i {
                LaneIsa::Neon => cfg!(target_arch = "aarch64"),
                LaneIsa::Sse2 => cfg!(target_arch = "x86_64"),
                LaneIsa::Portable => !cfg!(any(target_arch = "x86_64", target_arch = "aarch64")),
                _ => true,
            })
            .collect()
    }
    /// The set named `s` (as [`LaneIsa::name`] writes it) if this CPU runs it.
    pub fn parse_supported(s: &str) -> Option<Self> {
        Self::supported().into_iter().find(|i| i.name() == s)
    }
}

/// Flies episodes from `next` until it has none, `isa`'s lane count at a time, handing each
/// finished episode's summary to `done` with its slot. The summary's outcome, steps, end time,
/// collision, formation-error integral, control effort, clearance, spacing extremes and ESCAPE
/// entries (first, last and count per UAV) are those of [`run_episode`](super::run_episode)
/// with the [`Lean`](super::Lean) observer; the report-only diagnostics keep their initial
/// values.
/// `isa` must be one of [`LaneIsa::supported`] (else the portable 4-lane code runs).
///
/// The crate's own unit-test build compiles the portable runner only (every ISA then flies
/// it): the AVX runners are four more copies of the whole episode loop, minutes of compile
/// time, and the integration tests fly every ISA through the normal build.
pub fn fly<'a>(
    isa: LaneIsa,
    job: &LaneJob<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    fly_kernels::<_, Wide512, Wide256>(&Builtin, isa, job, next, done)
}

/// A law the SIMD lanes fly at every width they have, and the scalar f32 runner: every
/// `Sync` law written over [`Lane`] (`impl<T: Lane> Controller<T>`) is one.
pub trait LaneController:
    Controller<f32>
    + Controller<F32s<{ LaneIsa::Portable.lanes() }>>
    + Controller<F32s<MAX_LANES>>
    + Sync
{
}

impl<C> LaneController for C where
    C: Controller<f32>
        + Controller<F32s<{ LaneIsa::Portable.lanes() }>>
        + Controller<F32s<MAX_LANES>>
        + Sync
{
}

/// [`fly`] with the control law `law` in place of the one the parameters name: each lane's
/// summary is then that of
/// [`run_episode_controlled`](super::run_episode_controlled) with `law` in f32. The lanes of
/// a law of one's own are per-lane loops that the compiler vectorizes for each instruction set
/// (the built-in laws also fly AVX2 kernels written out); the values are the same either way.
pub fn fly_controlled<'a, C: LaneController>(
    law: &C,
    isa: LaneIsa,
    job: &LaneJob<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    fly_kernels::<_, Portable, Portable>(law, isa, job, next, done)
}

/// The kernels of the built-in laws' 16-lane runners: [`Avx512`] and [`Avx2`] where they are
/// compiled.
#[cfg(all(target_arch = "x86_64", not(test)))]
type Wide512 = Avx512;
#[cfg(all(target_arch = "x86_64", not(test)))]
type Wide256 = Avx2;
#[cfg(not(all(target_arch = "x86_64", not(test))))]
type Wide512 = Portable;
#[cfg(not(all(target_arch = "x86_64", not(test))))]
type Wide256 = Portable;

/// [`fly_controlled`] with the kernels `K512` and `K256` for the AVX-512 and the AVX2 runner.
fn fly_kernels<'a, C, K512: Kernels, K256: Kernels>(
    law: &C,
    isa: LaneIsa,
    job: &LaneJob<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy
where
    C: Controller<F32s<MAX_LANES, K512>>
        + Controller<F32s<MAX_LANES, K256>>
        + Controller<F32s<{ LaneIsa::Portable.lanes() }>>,
{
    let Some(first) = next() else {
        return Occupancy::default();
    };
    let v = variant(job, &first);
    // One function per instruction set and variant (sizes fixed, any size, disturbed): each
    // runner is then a function of its own, which keeps every one small enough for the
    // compiler to inline the lane kernels into it.
    macro_rules! by_variant {
        ($f:ident::<$($g:ty),*>) => {
            match v {
                FIXED => $f::<$($g,)* FIXED>(law, job, first, next, done),
                ANY => $f::<$($g,)* ANY>(law, job, first, next, done),
                _ => $f::<$($g,)* DISTURBED>(law, job, first, next, done),
            }
        };
    }
    #[cfg(all(target_arch = "x86_64", not(test)))]
    {
        if isa == LaneIsa::Avx512
            && std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2")
        {
            // SAFETY: the CPU has AVX-512F and AVX2 (checked above).
            return unsafe { by_variant!(fly_avx512::<C, K512>) };
        }
        if isa == LaneIsa::Avx2 && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above).
            return unsafe { by_variant!(fly_avx2::<C, K256>) };
        }
    }
    #[cfg(test)]
    let _ = isa;
    by_variant!(fly_portable::<C>)
}

/// The runner variants: every length fixed ([`FIXED_SIZES`]), any size, and disturbed
/// episodes (any size).
const FIXED: u8 = 0;
const ANY: u8 = 1;
const DISTURBED: u8 = 2;

/// The variant that flies `job` starting with `first`.
fn variant(job: &LaneJob<'_>, first: &LaneEpisode<'_>) -> u8 {
    if first.params.disturbance.on {
        DISTURBED
    } else if (job.x0.len(), first.obstacles.len()) == FIXED_SIZES {
        FIXED
    } else {
        ANY
    }
}

#[cfg(all(target_arch = "x86_64", not(test)))]
#[target_feature(enable = "avx512f")]
fn fly_avx512<'a, C: Controller<F32s<MAX_LANES, K>>, K: Kernels, const V: u8>(
    law: &C,
    job: &LaneJob<'a>,
    first: LaneEpisode<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    sized::<C, K, { LaneIsa::Avx512.lanes() }, V>(law, job, first, next, done)
}

#[cfg(all(target_arch = "x86_64", not(test)))]
#[target_feature(enable = "avx2")]
fn fly_avx2<'a, C: Controller<F32s<MAX_LANES, K>>, K: Kernels, const V: u8>(
    law: &C,
    job: &LaneJob<'a>,
    first: LaneEpisode<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    sized::<C, K, { LaneIsa::Avx2.lanes() }, V>(law, job, first, next, done)
}

#[inline(never)]
fn fly_portable<'a, C: Controller<F32s<{ LaneIsa::Portable.lanes() }>>, const V: u8>(
    law: &C,
    job: &LaneJob<'a>,
    first: LaneEpisode<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    sized::<C, Portable, { LaneIsa::Portable.lanes() }, V>(law, job, first, next, done)
}

use crate::model::params::params_fields;

/// The real fields of `Params` that [`repulsion`] reads, the only ones a packed batch needs
/// (`packing_moves_every_field_the_repulsion_reads` fails if one is missing).
macro_rules! repulsion_fields {
    ($m:ident) => {
        $m!(
            [d0, d_eps, inv_d0, ln_d0, beta, m, ln_m, inv_mass, ln_mass, a_cap, ln_a_cap],
            []
        )
    };
}

/// Bits `0..n` set for the `n` fields of a field list.
macro_rules! all_bits {
    ([$($r:ident),*], [$($s:ident),*]) => {
        u64::MAX >> (64 - [$(stringify!($r)),*].len())
    };
}

/// Sets lane `k` of every [`repulsion_fields`] field of `packed` that differs across the lanes
/// of `lp` to lane `lanes[k]` of `lp`. Bit `b` of `uniform` set says that the `b`-th of those
/// fields holds one value in every lane ([`uniform_fields`]): `packed` holds it already (a copy
/// of `lp`), and it needs no permute. A sweep over the weights varies none of them.
#[inline(always)]
fn pack_params<K: Kernels, const W: usize>(
    packed: &mut Params<F32s<W, K>>,
    lp: &Params<F32s<W, K>>,
    lanes: &[u32; W],
    uniform: u64,
) {
    macro_rules! repack {
        ([$($r:ident),*], [$($s:ident),*]) => {{
            let mut bit = 0;
            $(
                if uniform >> bit & 1 == 0 {
                    packed.$r = F32s::new(pick::<K, _, W>(&lp.$r.0, lanes));
                }
                bit += 1;
            )*
            let _ = bit;
        }};
    }
    if uniform == repulsion_fields!(all_bits) {
        return;
    }
    repulsion_fields!(repack)
}

/// Bit `b` set where the `b`-th [`repulsion_fields`] field of `lp` holds the same bits in every
/// lane (see [`pack_params`]).
fn uniform_fields<K: Kernels, const W: usize>(lp: &Params<F32s<W, K>>) -> u64 {
    macro_rules! scan {
        ([$($r:ident),*], [$($s:ident),*]) => {{
            let mut bits = 0u64;
            let mut bit = 0;
            $(
                let v = lp.$r.0;
                if v.iter().all(|x| x.to_bits() == v[0].to_bits()) {
                    bits |= 1 << bit;
                }
                bit += 1;
            )*
            const { assert!([$(stringify!($r)),*].len() <= 64) };
            let _ = bit;
            bits
        }};
    }
    repulsion_fields!(scan)
}

/// The lane runner's source for the law: the distance table and the repulsions formed ahead
/// ([`Group::form_repulsions`]).
struct Packed<'a, K: Kernels, const W: usize> {
    table: Table<'a, F32s<W, K>>,
    near: &'a [F32s<W, K>],
    rep: &'a [F32s<W, K>],
}

impl<K: Kernels, const W: usize> Distances<F32s<W, K>> for Packed<'_, K, W> {
    #[inline(always)]
    fn obstacles_sq(&self, i: usize) -> impl Iterator<Item = F32s<W, K>> {
        self.table.obstacles_sq(i)
    }
    #[inline(always)]
    fn uavs(&self, i: usize) -> impl Iterator<Item = F32s<W, K>> {
        self.table.uavs(i)
    }
    #[inline(always)]
    fn obstacle_distance(&self, i: usize, o: usize, _: F32s<W, K>) -> F32s<W, K> {
        self.near[i * self.table.n_obs + o]
    }
    #[inline(always)]
    fn repulsion(&self, _: &Params<F32s<W, K>>, i: usize, o: usize, _: F32s<W, K>) -> F32s<W, K> {
        self.rep[i * self.table.n_obs + o]
    }
}

/// The widest lane group (AVX-512 and AVX2: 16).
const MAX_LANES: usize = 16;

/// The first `W` entries of `a`.
#[inline(always)]
fn first<T, const W: usize, const N: usize>(a: &[T; N]) -> &[T; W] {
    a[..W].try_into().expect("W <= N")
}

/// `p` in every lane.
fn splat_params<K: Kernels, const W: usize>(p: &Params<f32>) -> Params<F32s<W, K>> {
    macro_rules! build {
        ([$($r:ident),*], [$($s:ident),*], [$($c:ident),*]) => {
            Params {
                $($r: F32s::splat(p.$r),)* $($s: p.$s,)* $($c: p.$c,)*
                disturbance: splat_disturbance(&p.disturbance),
            }
        };
    }
    params_fields!(build)
}

/// Puts `p` into lane `l` of `lp`. `p`'s switches must be `lp`'s; its counts are the lane
/// runner's to keep per lane ([`Group::start`]).
#[inline]
fn set_params_lane<K: Kernels, const W: usize>(
    lp: &mut Params<F32s<W, K>>,
    l: usize,
    p: &Params<f32>,
) {
    macro_rules! set {
        ([$($r:ident),*], [$($s:ident),*], [$($c:ident),*]) => {{
            $(lp.$r.0[l] = p.$r;)*
            assert!(true $(&& lp.$s == p.$s)*, "lane episodes must share the controller's switches");
        }};
    }
    params_fields!(set);
    let (ld, d) = (&mut lp.disturbance, &p.disturbance);
    assert!(
        same_disturbance_switches(d, &first_switches(ld)),
        "lane episodes must share the disturbances' switches"
    );
    // Misses and losses are read lane by lane (a lane at probability 1 or loss 0 misses and
    // loses nothing), so the group draws for them where any lane has them.
    ld.misses |= d.misses;
    ld.lossy |= d.lossy;
    ld.position_sigma.0[l] = d.position_sigma;
    ld.velocity_sigma.0[l] = d.velocity_sigma;
    ld.range_sigma.0[l] = d.range_sigma;
    ld.bearing_sigma.0[l] = d.bearing_sigma;
    ld.detection_probability.0[l] = d.detection_probability;
    ld.loss.0[l] = d.loss;
    ld.wind_mean[0].0[l] = d.wind_mean[0];
    ld.wind_mean[1].0[l] = d.wind_mean[1];
    ld.gust_decay.0[l] = d.gust_decay;
    ld.gust_kick.0[l] = d.gust_kick;
    ld.gust_sigma.0[l] = d.gust_sigma;
    ld.actuation_noise.0[l] = d.actuation_noise;
}

/// The switches of `d` that every lane of a group shares: on, the gust and the delay (the
/// ring's length).
fn first_switches<T: Copy>(d: &Disturbed<T>) -> (bool, bool, u32) {
    (d.on, d.gusty, d.delay_steps)
}

fn same_disturbance_switches(d: &Disturbed<f32>, s: &(bool, bool, u32)) -> bool {
    first_switches(d) == *s
}

/// Whether episodes of `a` and `b` may fly in one lane group: the same controller switches
/// and disturbance switches (their real values may differ lane by lane).
pub fn same_lane_class(a: &Params<f32>, b: &Params<f32>) -> bool {
    macro_rules! cmp {
        ([$($r:ident),*], [$($s:ident),*], [$($c:ident),*]) => {
            true $(&& a.$s == b.$s)*
        };
    }
    params_fields!(cmp) && first_switches(&a.disturbance) == first_switches(&b.disturbance)
}

/// `d` in every lane.
fn splat_disturbance<K: Kernels, const W: usize>(d: &Disturbed<f32>) -> Disturbed<F32s<W, K>> {
    let s = F32s::splat;
    Disturbed {
        on: d.on,
        seed: d.seed,
        field: d.field,
        position_sigma: s(d.position_sigma),
        velocity_sigma: s(d.velocity_sigma),
        range_sigma: s(d.range_sigma),
        bearing_sigma: s(d.bearing_sigma),
        detection_probability: s(d.detection_probability),
        misses: d.misses,
        loss: s(d.loss),
        lossy: d.lossy,
        delay_steps: d.delay_steps,
        wind_mean: [s(d.wind_mean[0]), s(d.wind_mean[1])],
        gusty: d.gusty,
        gust_decay: s(d.gust_decay),
        gust_kick: s(d.gust_kick),
        gust_sigma: s(d.gust_sigma),
        actuation_noise: s(d.actuation_noise),
    }
}

fn splat_v2<K: Kernels, const W: usize>(v: V2<f32>) -> V2<F32s<W, K>> {
    V2::new(F32s::splat(v.x), F32s::splat(v.y))
}

#[inline(always)]
fn set_v2<K: Kernels, const W: usize>(v: &mut V2<F32s<W, K>>, l: usize, to: V2<f32>) {
    v.x.0[l] = to.x;
    v.y.0[l] = to.y;
}

#[inline(always)]
fn get_v2<K: Kernels, const W: usize>(v: &V2<F32s<W, K>>, l: usize) -> V2<f32> {
    V2::new(v.x.0[l], v.y.0[l])
}

/// The state of `W` lanes.
struct Group<'a, K: Kernels, const W: usize> {
    job: LaneJob<'a>,
    n: usize,
    n_obs: usize,
    /// The scalar parameters of the first episode: the switches every lane shares.
    first: Params<f32>,
    params: Params<F32s<W, K>>,
    formation: Formation<F32s<W, K>>,
    obstacles: Vec<Obstacle<F32s<W, K>>>,
    x: Vec<V2<F32s<W, K>>>,
    v: Vec<V2<F32s<W, K>>>,
    u: Vec<V2<F32s<W, K>>>,
    mem: Vec<Memory<F32s<W, K>>>,
    pair_min: Vec<F32s<W, K>>,
    pair_max: Vec<F32s<W, K>>,
    trap_ref: Vec<V2<F32s<W, K>>>,
    arrival: Vec<Tag32<W, u32, K>>,
    /// ESCAPE entries of UAV i in lane l at `escape[i * W + l]`, as the scalar runner logs them.
    escape: Vec<EscapeLog>,
    entered: Vec<Mask32<W, K>>,
    s_obs: Vec<F32s<W, K>>,
    d_uav: Vec<F32s<W, K>>,
    /// [`shared_radius`] of `obstacles` (lanes without an episode included), from
    /// `one_radius`: whether each lane's obstacles share one radius.
    radius: Option<F32s<W, K>>,
    one_radius: [bool; W],
    /// The distance and the repulsion magnitude of every (UAV, obstacle) pair inside the field
    /// (d < d0) of the current state, laid out as `s_obs` ([`Group::form_repulsions`]). Lanes
    /// outside the field keep an earlier value: the law reads a lane only where it is inside.
    near: Vec<F32s<W, K>>,
    rep: Vec<F32s<W, K>>,
    /// [`uniform_fields`] of `params`.
    uniform: u64,
    /// `params` with the lanes of its non-uniform fields moved to the entries of a packed
    /// batch ([`pack_params`]).
    packed: Params<F32s<W, K>>,
    err_int: F32s<W, K>,
    effort: F32s<W, K>,
    min_clear: F32s<W, K>,
    k: [u32; W],
    /// `k mod trap_steps` and `k mod stall_steps` per lane, kept by counting (an integer
    /// division per lane and step costs more than the rest of the bookkeeping).
    trap_phase: [u32; W],
    stall_phase: [u32; W],
    /// Each lane's stall window in steps (a `--param controller.stall_window` differs per
    /// lane).
    stall_steps: [u32; W],
    lane: [Option<LaneEpisode<'a>>; W],
    /// The lanes holding an episode.
    active: Mask32<W, K>,
    /// Some lane's obstacles move.
    moving: bool,
    /// The episodes fly with disturbances (docs/model.md 9): what each UAV measures and
    /// hears, per lane, and each lane's noise keys.
    disturbed: bool,
    perception: Perception<F32s<W, K>>,
    keys: DrawKeys<W>,
    /// A starting lane's disturbance buffers, formed the scalar way.
    one: Perception<f32>,
    /// Scalar buffers for the summary of a finished lane.
    scratch: Scratch<f32>,
}

impl<'a, K: Kernels, const W: usize> Group<'a, K, W> {
    fn new(job: &LaneJob<'a>, first: &LaneEpisode<'a>) -> Self {
        let n = job.x0.len();
        let n_obs = first.obstacles.len();
        let pairs = n * n.saturating_sub(1) / 2;
        let f = job.formation;
        let formation = Formation {
            nbr_start: f.nbr_start.clone(),
            nbr_idx: f.nbr_idx.clone(),
            offsets: f.offsets.iter().map(|&o| splat_v2(o)).collect(),
            targets: f.targets.iter().map(|&t| splat_v2(t)).collect(),
            desired: f.desired.iter().map(|&d| F32s::splat(d)).collect(),
            spacing: F32s::splat(f.spacing),
            link_loss: f.link_loss.iter().map(|l| l.map(F32s::splat)).collect(),
        };
        let obstacles = first
            .obstacles
            .iter()
            .map(|o| Obstacle {
                center: splat_v2(o.center),
                radius: F32s::splat(o.radius),
            })
            .collect();
        let x: Vec<_> = job.x0.iter().map(|&x| splat_v2(x)).collect();
        Self {
            job: *job,
            n,
            n_obs,
            first: *first.params,
            params: splat_params(first.params),
            formation,
            obstacles,
            v: job.v0.iter().map(|&v| splat_v2(v)).collect(),
            u: vec![V2::zero(); n],
            mem: x.iter().map(|&x| Memory::new(x)).collect(),
            trap_ref: x.clone(),
            x,
            pair_min: vec![F32s::splat(f32::INFINITY); pairs],
            pair_max: vec![F32s::splat(0.0); pairs],
            arrival: vec![Tags::splat(NEVER); n],
            escape: vec![EscapeLog::NONE; n * W],
            entered: vec![Mask32::splat(false); n],
            s_obs: vec![F32s::splat(0.0); n * n_obs],
            d_uav: vec![F32s::splat(0.0); n * n],
            radius: None,
            one_radius: [shared_radius(first.obstacles).is_some(); W],
            near: vec![F32s::splat(1.0); n * n_obs],
            rep: vec![F32s::splat(0.0); n * n_obs],
            uniform: 0,
            packed: splat_params(first.params),
            err_int: F32s::splat(0.0),
            effort: F32s::splat(0.0),
            min_clear: F32s::splat(f32::INFINITY),
            k: [0; W],
            trap_phase: [0; W],
            stall_phase: [0; W],
            stall_steps: [first.params.stall_steps; W],
            lane: [None; W],
            active: Mask32::splat(false),
            moving: false,
            disturbed: first.params.disturbance.on,
            perception: {
                let mut p = Perception::default();
                if first.params.disturbance.on {
                    p.size_lanes(n, n_obs, first.params.disturbance.delay_steps);
                }
                p
            },
            keys: DrawKeys {
                seed: first.params.disturbance.seed.map(|w| [w; W]),
                field: [first.noise_field; W],
                step: [0; W],
            },
            one: Perception::default(),
            scratch: Scratch::default(),
        }
    }

    /// Starts episode `e` in lane `l`: the state of [`Scratch::reset`] and a fresh
    /// [`Running`], lane by lane.
    fn start(&mut self, l: usize, e: LaneEpisode<'a>) {
        assert_eq!(
            e.obstacles.len(),
            self.n_obs,
            "lane episodes must have the same number of obstacles"
        );
        set_params_lane(&mut self.params, l, e.params);
        for (lo, o) in self.obstacles.iter_mut().zip(e.obstacles) {
            set_v2(&mut lo.center, l, o.center);
            lo.radius.0[l] = o.radius;
        }
        // Scalar, and here rather than with the lanes' other flags: out of line, the lane
        // type's kernels would not be inlined.
        self.one_radius[l] = shared_radius(e.obstacles).is_some();
        self.radius = (self.one_radius.iter().all(|&b| b))
            .then(|| self.obstacles.first().map(|o| o.radius))
            .flatten();
        for i in 0..self.n {
            let x0 = self.job.x0[i];
            set_v2(&mut self.x[i], l, x0);
            set_v2(&mut self.v[i], l, self.job.v0[i]);
            set_v2(&mut self.u[i], l, V2::zero());
            set_v2(&mut self.trap_ref[i], l, x0);
            let m = &mut self.mem[i];
            m.mode.set_lane(l, Mode::Free);
            m.cause.set_lane(l, crate::control::law::EscapeCause::None);
            m.sigma.0[l] = 1.0;
            set_v2(&mut m.entry, l, x0);
            set_v2(&mut m.checkpoint, l, x0);
            self.arrival[i].set_lane(l, NEVER);
            self.escape[i * W + l] = EscapeLog::NONE;
        }
        for q in 0..self.pair_min.len() {
            self.pair_min[q].0[l] = f32::INFINITY;
            self.pair_max[q].0[l] = 0.0;
        }
        self.err_int.0[l] = 0.0;
        self.effort.0[l] = 0.0;
        self.min_clear.0[l] = f32::INFINITY;
        self.k[l] = 0;
        self.trap_phase[l] = 0;
        self.stall_phase[l] = 0;
        self.stall_steps[l] = e.params.stall_steps;
        if self.disturbed {
            let mut p = *e.params;
            p.disturbance.field = e.noise_field;
            self.keys.seed[0][l] = p.disturbance.seed[0];
            self.keys.seed[1][l] = p.disturbance.seed[1];
            self.keys.field[l] = e.noise_field;
            self.one.reset(&p, self.job.x0, self.job.v0, self.n_obs);
            self.perception.start_lane(l, &self.one);
        }
        self.lane[l] = Some(e);
        self.lanes_changed();
        self.params_changed();
    }

    /// The summary of lane `l`'s episode, ended at its step by `outcome` (`contact`: the
    /// [`first_contact`] code of a collision), through the scalar runner's [`summarise`].
    fn finish(
        &mut self,
        l: usize,
        outcome: Outcome,
        contact: Option<u32>,
    ) -> (usize, EpisodeSummary) {
        let e = self.lane[l]
            .take()
            .expect("a finished lane holds an episode");
        self.lanes_changed();
        let k = self.k[l];
        let ep = Episode {
            params: e.params,
            formation: self.job.formation,
            obstacles: e.obstacles,
            x0: self.job.x0,
            v0: self.job.v0,
            max_steps: self.job.max_steps,
            trap_steps: self.job.trap_steps,
        };
        let s = &mut self.scratch;
        s.reset(self.job.x0, self.job.v0, self.n_obs);
        for i in 0..self.n {
            s.x[i] = get_v2(&self.x[i], l);
            s.arrival[i] = self.arrival[i].lane(l);
            s.escape[i] = self.escape[i * W + l];
        }
        for q in 0..self.pair_min.len() {
            s.pair_min[q] = self.pair_min[q].0[l];
            s.pair_max[q] = self.pair_max[q].0[l];
        }
        let mut run = Running::new();
        run.err_int = self.err_int.0[l];
        run.effort = self.effort.0[l];
        run.min_clear = self.min_clear.0[l];
        run.collision = contact.map(|code| {
            let (kind, uav, other) = contact_of(code, self.n, self.n_obs);
            Collision {
                t: time(e.params, k),
                kind,
                uav,
                other,
            }
        });
        let fault =
            (outcome == Outcome::NumericFault).then(|| format!("non-finite control at step {k}"));
        (e.slot, summarise(&ep, s, k, outcome, run, fault))
    }

    /// Fills `rep` for the state `s_obs` measured: the (lane, UAV, obstacle) triples inside a
    /// field are packed `W` to a vector, with each lane's parameters moved along, so that the
    /// exp and ln of [`repulsion`] run on full vectors (on the standard fields about 3.6 of the
    /// 16 lanes are inside a field where one is; a slot's are appended at once, [`compress`]).
    /// Each value is `repulsion` of its own lane's parameters and distance, as the law would
    /// form it there, bit for bit. Inlined so that it compiles with the runner's instruction
    /// set.
    #[inline(always)]
    fn form_repulsions(&mut self, n_slots: usize) {
        // The entries of one slot are appended whole (up to W at once), so the buffers hold
        // two batches; a full batch leaves from the front and the rest moves down.
        const { assert!(W <= MAX_LANES) };
        let mut d = [0.0f32; 2 * MAX_LANES];
        let mut lanes = [0u32; 2 * MAX_LANES];
        let mut slots = [0u32; 2 * MAX_LANES];
        let mut m = 0;
        for s in 0..n_slots {
            let ss = self.s_obs[s];
            let inside = (self.active & Lane::less(ss, self.params.d0_sq)).bits();
            if inside == 0 {
                continue;
            }
            let ds = Lane::sqrt(ss);
            self.near[s] = ds;
            let k = compress::<K, W, { 2 * MAX_LANES }>(&ds.0, inside, &mut d, &mut lanes, m);
            slots[m..m + W].copy_from_slice(&[s as u32; W]);
            m += k;
            if m >= W {
                self.packed_repulsions(first(&d), first(&lanes), first(&slots), W);
                d.copy_within(W..2 * W, 0);
                lanes.copy_within(W..2 * W, 0);
                slots.copy_within(W..2 * W, 0);
                m -= W;
            }
        }
        if m > 0 {
            // The free places repeat the first entry, so that every entry is a distance inside
            // some lane's field (others could take the repulsion's overflow branch); their
            // results are dropped.
            for k in m..W {
                d[k] = d[0];
                lanes[k] = lanes[0];
            }
            self.packed_repulsions(first(&d), first(&lanes), first(&slots), m);
        }
    }

    /// [`repulsion`] of the packed distances `d`, entry `k` with the parameters of lane
    /// `lanes[k]`, stored at `rep[slots[k]]` in that lane for the first `m` entries.
    #[inline(always)]
    fn packed_repulsions(&mut self, d: &[f32; W], lanes: &[u32; W], slots: &[u32; W], m: usize) {
        pack_params(&mut self.packed, &self.params, lanes, self.uniform);
        let r = repulsion(&self.packed, F32s::new(*d));
        for k in 0..m {
            self.rep[slots[k] as usize].0[lanes[k] as usize] = r.0[k];
        }
    }

    /// Refreshes what depends on which lanes hold which episode.
    fn lanes_changed(&mut self) {
        self.active = Mask32::from_fn(|l| self.lane[l].is_some());
        self.moving = self.lane.iter().flatten().any(|e| e.movement.moves());
    }

    /// Refreshes what depends on the lanes' parameters (a lane took a new episode).
    fn params_changed(&mut self) {
        self.uniform = uniform_fields(&self.params);
        self.packed = self.params;
    }

    /// The step counters of every lane advance by one.
    #[inline(always)]
    fn advance_clock(&mut self) {
        for l in 0..W {
            self.k[l] += 1;
            self.trap_phase[l] = next_phase(self.trap_phase[l], self.job.trap_steps);
            self.stall_phase[l] = next_phase(self.stall_phase[l], self.stall_steps[l]);
        }
    }

    /// [`trap_due`](crate::sim::episode::trap_due) per lane, from the phase counters.
    #[inline(always)]
    fn trap_due(&self) -> Mask32<W, K> {
        if self.job.trap_steps == 0 {
            return Mask32::splat(false);
        }
        at_cycle_start(&self.k, &self.trap_phase)
    }

    /// [`stall_checkpoint`](crate::control::law::stall_checkpoint) per lane, from the phase counters.
    #[inline(always)]
    fn stall_tick(&self) -> Mask32<W, K> {
        if !self.first.stall_fallback {
            return Mask32::splat(false);
        }
        at_cycle_start(&self.k, &self.stall_phase)
    }

    /// Moves each lane's obstacles to where they stand at that lane's step: the scalar
    /// [`place_obstacles`](crate::sim::place_obstacles) lane by lane, so every lane sees the
    /// positions of the scalar run bit for bit.
    fn place_obstacles(&mut self) {
        if !self.moving {
            return;
        }
        for l in 0..W {
            let Some(e) = self.lane[l] else { continue };
            if !e.movement.moves() {
                continue;
            }
            let t = motion_time(self.k[l], e.params.dt);
            for (o, (lo, at0)) in self.obstacles.iter_mut().zip(e.obstacles).enumerate() {
                set_v2(&mut lo.center, l, e.movement.position(o, at0.center, t));
            }
        }
    }
}

/// The swarm and field sizes the runner is also compiled for with every length fixed: the
/// paper's four UAVs among the five obstacles of the built-in random fields (standard and
/// dense). Other sizes fly the same code with the lengths read at run time.
const FIXED_SIZES: (usize, usize) = (4, 5);

/// The lane runner for `W` lanes (see [`fly`]) of variant `V` (see [`variant`]).
#[inline(always)]
fn sized<'a, C: Controller<F32s<W, K>>, K: Kernels, const W: usize, const V: u8>(
    law: &C,
    job: &LaneJob<'a>,
    first: LaneEpisode<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    match V {
        FIXED => {
            run::<C, K, W, { FIXED_SIZES.0 }, { FIXED_SIZES.1 }, false>(law, job, first, next, done)
        }
        ANY => run::<C, K, W, 0, 0, false>(law, job, first, next, done),
        _ => run::<C, K, W, 0, 0, true>(law, job, first, next, done),
    }
}

/// The lane runner for `W` lanes with `N` UAVs among `O` obstacles (`N` = 0: the job's sizes;
/// see [`fly`]) flying `law`, with disturbances where `D`.
#[inline(always)]
fn run<
    'a,
    C: Controller<F32s<W, K>>,
    K: Kernels,
    const W: usize,
    const N: usize,
    const O: usize,
    const D: bool,
>(
    law: &C,
    job: &LaneJob<'a>,
    first: LaneEpisode<'a>,
    next: &mut dyn FnMut() -> Option<LaneEpisode<'a>>,
    done: &mut dyn FnMut(usize, EpisodeSummary),
) -> Occupancy {
    let mut occ = Occupancy::default();
    let mut g = Group::<K, W>::new(job, &first);
    assert_eq!(g.disturbed, D, "the runner's variant is the job's");
    g.start(0, first);
    for l in 1..W {
        if let Some(e) = next() {
            g.start(l, e);
        }
    }
    // With the sizes fixed (N UAVs, O obstacles, 0: as the job has them) every slice below
    // has a length the compiler knows, so the short loops over UAVs and obstacles are laid
    // out flat and their bounds checks go.
    let n = if N > 0 { N } else { g.n };
    let n_obs = if N > 0 { O } else { g.n_obs };
    let pairs = n * n.saturating_sub(1) / 2;
    // (UAV, obstacle) slots and (UAV, UAV) entries of the distance tables.
    let slots = n * n_obs;
    let n_sq = n * n;
    assert!(
        n == g.n && n_obs == g.n_obs,
        "the runner's sizes are the job's"
    );
    // Lanes whose episode ended in the law (numeric fault): refilled before the next checks.
    let mut refill = Mask32::<W, K>::splat(false);
    loop {
        // The checks of step k (measure, collision, arrival, timeout, trap), repeated for
        // lanes that took a new episode at step 0; a repeat changes nothing in the others
        // (the measurement is the same, arrival and extremes are idempotent, and the trap test,
        // never due at step 0, runs once).
        if refill.any() {
            crate::real::cold_path();
            for l in 0..W {
                if refill.lane(l) {
                    if let Some(e) = next() {
                        g.start(l, e);
                    }
                }
            }
            refill = Mask32::splat(false);
        }
        let mut first_pass = true;
        let meas = loop {
            g.place_obstacles();
            let meas = measure(
                &g.params,
                &g.x[..n],
                &g.obstacles[..n_obs],
                g.radius,
                &g.formation.desired[..pairs],
                &mut g.pair_min[..pairs],
                &mut g.pair_max[..pairs],
                &mut g.d_uav[..n_sq],
                &mut g.s_obs[..slots],
            );
            g.min_clear = lower(g.min_clear, meas.smallest_gap);
            let (hit, code) = first_contact(
                &g.params,
                n,
                &g.obstacles[..n_obs],
                &g.s_obs[..slots],
                &g.d_uav[..n_sq],
                &meas,
            );
            let k = Tag32::<W, u32, K>::from_codes(g.k);
            let arrived = check_arrival(
                &g.params,
                k,
                &g.x[..n],
                &g.formation.targets[..n],
                &mut g.arrival[..n],
            );
            let timeout = Mask32::<W, K>::from_fn(|l| g.k[l] >= job.max_steps);
            let trapped = if first_pass {
                let due = g.trap_due();
                trap_check(
                    &g.params,
                    due,
                    &g.x[..n],
                    &g.formation.targets[..n],
                    &mut g.trap_ref[..n],
                )
            } else {
                Mask32::splat(false)
            };
            first_pass = false;
            let ended = g.active & (hit | arrived | timeout | trapped);
            if !ended.any() {
                break meas;
            }
            crate::real::cold_path();
            for l in 0..W {
                if !ended.lane(l) {
                    continue;
                }
                let (outcome, contact) = if hit.lane(l) {
                    (Outcome::Collided, Some(code.lane(l)))
                } else if arrived.lane(l) {
                    (Outcome::Arrived, None)
                } else if timeout.lane(l) {
                    (Outcome::Timeout, None)
                } else {
                    (Outcome::Trapped, None)
                };
                let (slot, summary) = g.finish(l, outcome, contact);
                done(slot, summary);
                if let Some(e) = next() {
                    g.start(l, e);
                }
            }
        };
        let active = g.active;
        if !active.any() {
            return occ;
        }
        occ.offered += W as u64;
        occ.used += (0..W).filter(|&l| active.lane(l)).count() as u64;

        let tick = g.stall_tick();
        let law_fault = if D {
            let entered = &mut g.entered[..n];
            g.keys.step = g.k;
            let fresh = Mask32::<W, K>::from_fn(|l| g.k[l] == 0);
            disturbed_law_lanes(
                law,
                &g.params,
                &g.formation,
                &g.obstacles[..n_obs],
                &g.x[..n],
                &g.v[..n],
                &mut g.mem[..n],
                &g.keys,
                fresh,
                tick,
                &mut g.u[..n],
                &mut g.perception,
                |i, m| entered[i] = m,
            )
        } else {
            g.form_repulsions(slots);
            let entered = &mut g.entered[..n];
            let table = Packed {
                table: Table {
                    s_obs: &g.s_obs[..slots],
                    d_uav: &g.d_uav[..n_sq],
                    n,
                    n_obs,
                },
                near: &g.near[..slots],
                rep: &g.rep[..slots],
            };
            control_law_lanes(
                law,
                &g.params,
                &g.formation,
                &g.obstacles[..n_obs],
                &g.x[..n],
                &g.v[..n],
                &mut g.mem[..n],
                tick,
                &mut g.u[..n],
                &table,
                |i, m| entered[i] = m,
            )
        };
        let fault = law_fault.unwrap_or(Mask32::splat(true)) & active;
        for (i, &m) in g.entered[..n].iter().enumerate() {
            let new = m & !fault;
            if new.any() {
                crate::real::cold_path();
                for l in 0..W {
                    if new.lane(l) {
                        g.escape[i * W + l].record(g.k[l]);
                    }
                }
            }
        }
        if fault.any() {
            crate::real::cold_path();
            for l in 0..W {
                if fault.lane(l) {
                    let (slot, summary) = g.finish(l, Outcome::NumericFault, None);
                    done(slot, summary);
                }
            }
            refill = fault;
        }
        g.err_int += formation_error_share(&g.params, &meas);
        accumulate_effort(&g.params, &g.u[..n], &mut g.effort);
        if D {
            apply_actuation_lanes(&g.params, &g.keys, &mut g.u[..n], &mut g.perception);
        }
        integrate(&g.params, &mut g.x[..n], &mut g.v[..n], &g.u[..n]);
        g.advance_clock();
    }
}

/// The lanes past step 0 whose phase is 0, by vector compares (a per-lane loop of these tests
/// is not vectorized).
#[inline(always)]
fn at_cycle_start<K: Kernels, const W: usize>(k: &[u32; W], phase: &[u32; W]) -> Mask32<W, K> {
    let k = Tag32::<W, u32, K>::from_codes(*k);
    let phase = Tag32::<W, u32, K>::from_codes(*phase);
    phase.is(0) & !k.is(0)
}

/// The phase after `phase` in a cycle of `period` steps (`k mod period` one step on); 0
/// throughout for `period` 0.
#[inline(always)]
fn next_phase(phase: u32, period: u32) -> u32 {
    let p = phase + 1;
    if p >= period {
        0
    } else {
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ControllerConfig, PhysParams, Repulsion, SimSettings};

    /// Each real field of `Params` varied across four lanes alone, the entries of a packed
    /// batch taking other lanes' parameters, at distances that reach the clamp at d_eps, the
    /// log-space branch (capped and not), the cap, an uncapped value and the field's edge: every packed
    /// repulsion equals that lane's own; a field outside [`repulsion_fields`] changes no
    /// repulsion (so the list misses none the repulsion reads), and each listed field changes
    /// some (so these inputs would show a missing one).
    #[test]
    fn packing_moves_every_field_the_repulsion_reads() {
        type L = F32s<4, Portable>;
        macro_rules! names {
            ([$($r:ident),*], [$($s:ident),*]) => {
                [$(stringify!($r)),*]
            };
        }
        let listed = repulsion_fields!(names);
        let mut shown = std::collections::BTreeSet::new();
        for law in [Repulsion::Improved, Repulsion::Conventional] {
            let c = ControllerConfig {
                repulsion: law,
                ..ControllerConfig::default()
            };
            let usual = Params::<f32>::new(&SimSettings::default(), &PhysParams::default(), &c);
            // A tiny gain under a far cap: the clamp at d_eps and the log-space branch then
            // give uncapped values, where the gain and the mass show.
            let mut uncapped = usual;
            (uncapped.m, uncapped.ln_m) = (1e-20, 1e-20f32.ln());
            (uncapped.a_cap, uncapped.ln_a_cap) = (1e30, 1e30f32.ln());
            for base in [usual, uncapped] {
                let dists = [base.d_eps * 0.5, 0.05, 0.3, 2.5, 0.98 * base.d0];
                let lanes = [3u32, 0, 2, 1];
                macro_rules! each_field {
                    ([$($r:ident),*], [$($s:ident),*], [$($c:ident),*]) => {$({
                        let name = stringify!($r);
                        let mut lp: Params<L> = splat_params(&base);
                        for l in 0..4 {
                            lp.$r.0[l] = base.$r * (1.0 - 0.01 * l as f32);
                        }
                        let mut packed = lp;
                        pack_params(&mut packed, &lp, &lanes, uniform_fields(&lp));
                        for turn in 0..dists.len() {
                            let d: [f32; 4] =
                                std::array::from_fn(|k| dists[(k + turn) % dists.len()]);
                            let got = repulsion(&packed, F32s::new(d));
                            for k in 0..4 {
                                let mut own = base;
                                own.$r = lp.$r.0[lanes[k] as usize];
                                let want = repulsion(&own, d[k]);
                                let at = format!("{law:?}: field {name} at d = {}", d[k]);
                                assert_eq!(got.0[k].to_bits(), want.to_bits(), "{at}");
                                if want.to_bits() != repulsion(&base, d[k]).to_bits() {
                                    assert!(listed.contains(&name), "{at}: read, not listed");
                                    shown.insert(name);
                                }
                            }
                        }
                    })*};
                }
                params_fields!(each_field);
            }
        }
        let unseen: Vec<_> = listed.iter().filter(|n| !shown.contains(*n)).collect();
        assert!(
            unseen.is_empty(),
            "listed fields these inputs never show: {unseen:?}"
        );
    }

    #[test]
    fn counted_phases_are_the_step_modulo_the_period() {
        for period in [1u32, 2, 7, 500] {
            let mut phase = 0;
            for k in 0..3 * period + 5 {
                assert_eq!(phase, k % period, "period {period}, step {k}");
                phase = next_phase(phase, period);
            }
        }
        // Period 0 (no trap test): the phase stays 0 and the callers check the period.
        assert_eq!(next_phase(0, 0), 0);
    }
}
