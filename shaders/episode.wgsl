// swarmfield sweep kernel: one invocation flies one episode (candidate, field) for up to
// `dispatch.chunk_steps` steps, keeping its state in storage buffers between dispatches.
//
// This is the WGSL twin of the f32 instantiation of
//   src/control/fields.rs, consensus.rs, avoidance.rs, law.rs (control_law and its steps),
//   src/sim/noise.rs, disturb.rs (the disturbances' draws, disturbed_law, apply_actuation),
//   src/sim/episode.rs (run_episode_moving's step loop and its steps)
// with the same function names, written in the same order of operations (same loops, same
// association of every sum and product). Change one, change the other. Buffer structs and
// shared constants: keep in sync with src/tune/gpu/layout.rs (tests/gpu_shader.rs compares
// sizes, offsets and constant values).
//
// Not bit-identical to Rust: WGSL's sqrt, division and pow are not required to be correctly
// rounded, and drivers may contract a*b+c into an FMA. exp and ln are computed by exp_f32 and
// ln_f32 below (not the builtins, which are far less accurate). The consistency test measures
// what remains.

// Every constant up to the buffer structs has its twin in src/tune/gpu/layout.rs
// (shared_constants); tests/gpu_shader.rs compares the values.
const MAX_UAVS: u32 = 32u;
const MAX_OBSTACLES: u32 = 32u;
const MAX_PAIRS: u32 = 496u;
const MAX_NBR_IDX: u32 = 992u;
const NBR_START_LEN: u32 = 36u;
const WORKGROUP_SIZE: u32 = 64u;
// Stands in for +inf as the start of running minima (f32::MAX; the CPU record clamps +inf to it).
const F32_MAX: f32 = 3.40282347e38;
// Largest ln (d0/d)^beta the improved repulsion forms directly (control/fields.rs).
const POWER_LN_MAX: f32 = 88.0;

// layout.rs: FLAGS, the bits GpuParams::new packs
const FLAG_CLAMP_NORM: u32 = 1u;
const FLAG_IMPROVED: u32 = 2u;
const FLAG_ESCAPE: u32 = 4u;
const FLAG_INTER_UAV: u32 = 8u;
const FLAG_FC_EVERYWHERE: u32 = 16u;
const FLAG_FC_SMOOTH: u32 = 32u;
const FLAG_GV_LITERAL: u32 = 64u;
const FLAG_TIE_BREAK: u32 = 128u;
const FLAG_STALL_FALLBACK: u32 = 256u;
const FLAG_TIE_BREAK_GRADIENT: u32 = 512u;
const FLAG_ESCAPE_TARGET_TERM: u32 = 1024u;
const FLAG_U_LIMIT: u32 = 2048u;
const FLAG_U_CLAMP_NORM: u32 = 4096u;

// Outcome::code (layout.rs: OUT_*)
const OUT_ARRIVED: u32 = 0u;
const OUT_TRAPPED: u32 = 1u;
const OUT_COLLIDED: u32 = 2u;
const OUT_TIMEOUT: u32 = 3u;
const OUT_NUMERIC_FAULT: u32 = 4u;

// Mode / EscapeCause as u32 (layout.rs: MODE_*, CAUSE_*)
const MODE_FREE: u32 = 0u;
const MODE_APF: u32 = 1u;
const MODE_ESCAPE: u32 = 2u;
const CAUSE_NONE: u32 = 0u;
const CAUSE_ANGLE: u32 = 1u;
const CAUSE_STALL: u32 = 2u;

// layout.rs: status
const STATUS_FRESH: u32 = 0u;
const STATUS_RUNNING: u32 = 1u;
const STATUS_DONE: u32 = 2u;

// Candidate.dist_flags (layout.rs: DIST_*): Disturbed::on, misses, lossy, gusty.
const DIST_ON: u32 = 1u;
const DIST_MISSES: u32 = 2u;
const DIST_LOSSY: u32 = 4u;
const DIST_GUSTY: u32 = 8u;

// Words of an episode's disturbance state in `noise` (layout.rs: noise_words): the gust, then
// per neighbour-list entry q the last delivered x, v and its age, then the ring of measured
// states, delay_steps + 1 slots of n UAVs (x, v).
const GUST_WORDS: u32 = 2u;
const LINK_WORDS: u32 = 5u;
const RING_WORDS: u32 = 4u;

// Obstacle motion of a field (Field.motion).
const MOTION_STILL: u32 = 0u;
const MOTION_DRIFT: u32 = 1u;
const MOTION_BOUNCE: u32 = 2u;

struct Params {
    dt: f32,
    vmax: f32,
    k: f32,
    m: f32,
    ln_m: f32,
    d0: f32,
    inv_d0: f32,
    ln_d0: f32,
    beta: f32,
    p0: f32,
    mu: f32,
    k_c: f32,
    alpha: f32,
    alpha_v: f32,
    inv_mass: f32,
    ln_mass: f32,
    body_radius: f32,
    detection_radius: f32,
    d_eps: f32,
    a_cap: f32,
    ln_a_cap: f32,
    kappa_t: f32,
    cos_in: f32,
    cos_out: f32,
    stall_distance: f32,
    stall_exit_distance: f32,
    arrival_tolerance: f32,
    u_max: f32,
    flags: u32,
    stall_steps: u32,
    n: u32,
    n_pairs: u32,
    max_steps: u32,
    trap_steps: u32,
}

struct Dispatch {
    episode_base: u32,
    batch_len: u32,
    n_fields: u32,
    cand_base: u32,
    chunk_steps: u32,
    noise_stride: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Scene {
    nbr_start: array<u32, NBR_START_LEN>,
    nbr_idx: array<u32, MAX_NBR_IDX>,
    offsets: array<vec2<f32>, MAX_UAVS>,
    targets: array<vec2<f32>, MAX_UAVS>,
    x0: array<vec2<f32>, MAX_UAVS>,
    v0: array<vec2<f32>, MAX_UAVS>,
    desired: array<f32, MAX_PAIRS>,
    // Per nbr_idx slot: that link's own loss probability, or -1 for the candidate's loss.
    link_loss: array<f32, MAX_NBR_IDX>,
}

// The weights' law coefficients and the candidate's disturbances (Disturbed<f32>).
struct Candidate {
    kp: f32,
    kv: f32,
    inv_2wc2: f32,
    dist_flags: u32,
    seed_lo: u32,
    seed_hi: u32,
    delay_steps: u32,
    position_sigma: f32,
    velocity_sigma: f32,
    range_sigma: f32,
    bearing_sigma: f32,
    detection_probability: f32,
    loss: f32,
    actuation_noise: f32,
    wind_mean: vec2<f32>,
    gust_decay: f32,
    gust_kick: f32,
    gust_sigma: f32,
    _pad: u32,
}

struct Obstacle {
    center: vec2<f32>,
    velocity: vec2<f32>,
    radius: f32,
    _pad: f32,
}

struct Field {
    count: u32,
    motion: u32,
    // The episode's noise key (the field's index, Disturbed::field).
    key: u32,
    _pad: u32,
    lo: vec2<f32>,
    hi: vec2<f32>,
    obstacles: array<Obstacle, MAX_OBSTACLES>,
}

struct EpisodeState {
    k: u32,
    status: u32,
    outcome: u32,
    collision: u32,
    has_collision: u32,
    escape_mask: u32,
    err_int: f32,
    min_clear: f32,
    effort: f32,
}

struct States {
    done_count: atomic<u32>,
    // Episodes whose chunk ended early without finishing: the driver cut the loops short.
    cut_count: atomic<u32>,
    _pad: array<u32, 2>,
    items: array<EpisodeState>,
}

struct UavState {
    x: vec2<f32>,
    v: vec2<f32>,
    entry: vec2<f32>,
    checkpoint: vec2<f32>,
    trap_ref: vec2<f32>,
    sigma: f32,
    mode: u32,
    cause: u32,
    _pad: u32,
}

struct PairState {
    min: f32,
    max: f32,
}

struct EpisodeResult {
    outcome: u32,
    steps: u32,
    escape_mask: u32,
    collision: u32,
    t_end: f32,
    formation_error_integral: f32,
    min_spacing: f32,
    max_spacing: f32,
    max_spacing_change: f32,
    min_clearance: f32,
    control_effort: f32,
    _pad: u32,
}

// One Params per candidate slot (as `candidates`): a candidate's `--param` settings reach every
// physics and controller value the kernel reads.
@group(0) @binding(0) var<storage, read> cand_params: array<Params>;
@group(0) @binding(1) var<uniform> dispatch: Dispatch;
@group(0) @binding(2) var<storage, read> scene: Scene;
@group(0) @binding(3) var<storage, read> candidates: array<Candidate>;
@group(0) @binding(4) var<storage, read> fields: array<Field>;
@group(0) @binding(5) var<storage, read_write> states: States;
@group(0) @binding(6) var<storage, read_write> uavs: array<UavState>;
@group(0) @binding(7) var<storage, read_write> pairs: array<PairState>;
@group(0) @binding(8) var<storage, read_write> results: array<EpisodeResult>;
// Disturbance state kept between dispatches, dispatch.noise_stride words per episode (f32 as
// their bits); unused without disturbances.
@group(0) @binding(9) var<storage, read_write> noise: array<u32>;

// Per-invocation copies of the hot state (Scratch::x, v, u and the modes of Memory).
// This invocation's candidate's parameters.
var<private> params: Params;
var<private> xs: array<vec2<f32>, MAX_UAVS>;
var<private> vs: array<vec2<f32>, MAX_UAVS>;
var<private> us: array<vec2<f32>, MAX_UAVS>;
var<private> modes: array<u32, MAX_UAVS>;
var<private> causes: array<u32, MAX_UAVS>;
var<private> sigmas: array<f32, MAX_UAVS>;
// Per-candidate law coefficients and the episode's field / UAV-buffer / pair-buffer base.
var<private> cand: Candidate;
var<private> field_idx: u32;
var<private> ubase: u32;
var<private> pbase: u32;
var<private> escape_entered: u32;
// Time (s) of the step being flown, as the obstacle motion reads it (motion_time).
var<private> motion_t: f32;
// Under disturbances (Perception): the episode's base in `noise`, the gust, the measured own
// states, the swarm and the obstacles as the UAV being computed knows them.
var<private> viewing: bool;
var<private> nbase: u32;
var<private> gust: vec2<f32>;
var<private> xm: array<vec2<f32>, MAX_UAVS>;
var<private> vm: array<vec2<f32>, MAX_UAVS>;
var<private> view_x: array<vec2<f32>, MAX_UAVS>;
var<private> view_v: array<vec2<f32>, MAX_UAVS>;
var<private> seen: array<Obstacle, MAX_OBSTACLES>;
var<private> seen_count: u32;

fn has(flag: u32) -> bool {
    return (params.flags & flag) != 0u;
}

fn dist(flag: u32) -> bool {
    return (cand.dist_flags & flag) != 0u;
}

// Rust's u32::saturating_sub / saturating_add.
fn saturating_sub(a: u32, b: u32) -> u32 {
    return select(a - b, 0u, b > a);
}

fn saturating_add(a: u32, b: u32) -> u32 {
    let s = a + b;
    return select(s, 0xFFFFFFFFu, s < a);
}

// V2::norm2 / norm / dot / perp, spelled out so no builtin reassociates them.
fn norm2(a: vec2<f32>) -> f32 {
    return a.x * a.x + a.y * a.y;
}

fn norm(a: vec2<f32>) -> f32 {
    return sqrt(a.x * a.x + a.y * a.y);
}

fn dot2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.x + a.y * b.y;
}

fn perp(a: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(-a.y, a.x);
}

// Bit test, immune to fast-math assumptions about NaN and inf.
fn finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// ---- exp and ln ----------------------------------------------------------------------
// Twin of src/real/exp_ln.rs (the f32 exp and ln of every CPU path), same names, constants,
// tables and order of operations; tests/gpu_shader.rs compares constants and tables. WGSL's
// builtin exp is exp2(x * log2 e) (up to 17 ULP off on llvmpipe) and its log is log2(x) * ln 2.
// Domain here: exp on [EXP_MIN_ARG, EXP_MAX_ARG], ln on positive normal numbers (the Rust twin
// also handles the rest of f32).

// 2^(j/32) split into an f32 head and tail.
var<private> EXP2_HI: array<f32, 32> = array<f32, 32>(0x1.0p+0f, 0x1.059b0ep+0f, 0x1.0b5586p+0f, 0x1.11301ep+0f, 0x1.172b84p+0f, 0x1.1d4874p+0f, 0x1.2387a6p+0f, 0x1.29e9ep+0f, 0x1.306fep+0f, 0x1.371a74p+0f, 0x1.3dea64p+0f, 0x1.44e086p+0f, 0x1.4bfdaep+0f, 0x1.5342b6p+0f, 0x1.5ab07ep+0f, 0x1.6247ecp+0f, 0x1.6a09e6p+0f, 0x1.71f75ep+0f, 0x1.7a1148p+0f, 0x1.82589ap+0f, 0x1.8ace54p+0f, 0x1.93737cp+0f, 0x1.9c4918p+0f, 0x1.a5503cp+0f, 0x1.ae89fap+0f, 0x1.b7f77p+0f, 0x1.c199bep+0f, 0x1.cb720ep+0f, 0x1.d5818ep+0f, 0x1.dfc974p+0f, 0x1.ea4afap+0f, 0x1.f50766p+0f);
var<private> EXP2_LO: array<f32, 32> = array<f32, 32>(0.0, -0x1.9d4f52p-25f, 0x1.9f3122p-25f, -0x1.fdb496p-25f, -0x1.c15742p-27f, -0x1.d2e8cap-25f, 0x1.ceac48p-25f, -0x1.5c0424p-25f, 0x1.4636e2p-25f, -0x1.18aac6p-25f, 0x1.824684p-25f, 0x1.8624b4p-30f, -0x1.593abcp-25f, -0x1.2c561p-25f, -0x1.5bd5ecp-27f, -0x1.f8b55p-25f, 0x1.9fcef4p-26f, 0x1.1d8beep-25f, -0x1.829fdp-25f, -0x1.accc7cp-26f, 0x1.15506ep-27f, -0x1.e64744p-25f, 0x1.51f848p-27f, -0x1.b83b54p-25f, -0x1.a94b14p-26f, -0x1.a09438p-25f, -0x1.3d56b2p-27f, -0x1.8837ccp-27f, -0x1.822dbcp-27f, -0x1.908c94p-25f, 0x1.52486cp-27f, -0x1.246ebp-26f);
// ln 2 / 32 as head (12 significant bits, so k * head is exact for |k| < 4096) and tail.
const LN2_32_HI: f32 = 0x1.62ep-6f;
const LN2_32_LO: f32 = 0x1.0bfbe8p-20f;
const INV_LN2_32: f32 = 0x1.715476p+5f;
// ln(1 + j/32) as head (a multiple of 2^-17) and tail.
var<private> LNC_HI: array<f32, 32> = array<f32, 32>(0.0, 0x1.f82p-6f, 0x1.f0ap-5f, 0x1.6f1p-4f, 0x1.e27p-4f, 0x1.2954p-3f, 0x1.5ff4p-3f, 0x1.9524p-3f, 0x1.c9p-3f, 0x1.fb9p-3f, 0x1.1676p-2f, 0x1.2e8ep-2f, 0x1.4618p-2f, 0x1.5d1cp-2f, 0x1.739ep-2f, 0x1.89a4p-2f, 0x1.9f32p-2f, 0x1.b45p-2f, 0x1.c9p-2f, 0x1.dd46p-2f, 0x1.f128p-2f, 0x1.0255p-1f, 0x1.0be7p-1f, 0x1.154cp-1f, 0x1.1e86p-1f, 0x1.2796p-1f, 0x1.307dp-1f, 0x1.393ep-1f, 0x1.41d9p-1f, 0x1.4a5p-1f, 0x1.52a3p-1f, 0x1.5ad4p-1f);
var<private> LNC_LO: array<f32, 32> = array<f32, 32>(0.0, 0x1.361cfp-19f, 0x1.86008cp-20f, -0x1.6ba8d4p-19f, 0x1.db8abcp-22f, 0x1.2f82p-19f, -0x1.f1eb0ep-20f, 0x1.a9cf46p-19f, -0x1.070cacp-20f, 0x1.86d5e4p-19f, -0x1.aa2a2cp-21f, 0x1.5d708ep-21f, 0x1.78438cp-19f, -0x1.2053fcp-21f, -0x1.012886p-19f, -0x1.8f27d8p-19f, 0x1.f65fccp-21f, -0x1.10866ep-19f, -0x1.070cacp-19f, 0x1.409838p-19f, 0x1.ebf5ep-19f, 0x1.52d2e8p-20f, 0x1.721296p-20f, 0x1.e97a6ap-20f, -0x1.431f7ep-22f, -0x1.ed764ep-21f, 0x1.ccd3c4p-19f, 0x1.a6ac54p-22f, -0x1.7b98d6p-25f, -0x1.e893fp-19f, -0x1.6cd21ep-20f, 0x1.30d67cp-23f);
// ln 2 as head (16 significant bits, a multiple of 2^-17, so e * head is exact) and tail.
const LN2_HI: f32 = 0x1.62e4p-1f;
const LN2_LO: f32 = 0x1.7f7d1cp-20f;
// 1/6, 1/24 (e^r - 1) and 1/3, 1/5 (ln(1 + r)).
const EXP_C3: f32 = 0x1.555556p-3f;
const EXP_C4: f32 = 0x1.555556p-5f;
const LN_C3: f32 = 0x1.555556p-2f;
const LN_C5: f32 = 0x1.99999ap-3f;
const EXP_MAX_ARG: f32 = 88.72;
const EXP_MIN_ARG: f32 = -87.33;

fn exp_f32(x: f32) -> f32 {
    if x > EXP_MAX_ARG {
        return bitcast<f32>(0x7f800000u);
    }
    if x < EXP_MIN_ARG {
        return 0.0;
    }
    // x = k ln2/32 + r, |r| <= ln2/64; exp(x) = 2^(k div 32) 2^((k mod 32)/32) e^r.
    let kf = round(x * INV_LN2_32);
    let k = i32(kf);
    let r = (x - kf * LN2_32_HI) - kf * LN2_32_LO;
    // e^r - 1 to 1e-12 on |r| <= 0.0109.
    let p = r + r * r * (0.5 + r * (EXP_C3 + r * EXP_C4));
    let j = u32(k & 31);
    let t = EXP2_HI[j];
    let y = t + (t * p + EXP2_LO[j]);
    return ldexp(y, k >> 5u);
}

fn ln_f32(x: f32) -> f32 {
    if !(x > 0.0) {
        return bitcast<f32>(0xff800000u);
    }
    // x = 2^e m, m in [1, 2); m = c (1 + r) with c = 1 + j/32 from the top five mantissa bits,
    // so m - c is exact and |r| < 1/32; ln x = e ln2 + ln c + ln(1 + r).
    let b = bitcast<u32>(x);
    var e = i32(b >> 23u) - 127;
    var m = bitcast<f32>((b & 0x007fffffu) | 0x3f800000u);
    var j = (b >> 18u) & 31u;
    if e == -1 && j == 31u {
        // x in [31/32, 1): take c = 1 (r = x - 1 exactly) instead of -ln2 + ln(63/32), whose
        // cancellation would cost the small result its relative accuracy.
        e = 0;
        j = 0u;
        m = x;
    }
    let c = 1.0 + f32(j) * 0.03125;
    let r = (m - c) / c;
    // ln(1 + r) to 1e-10 relative on |r| < 1/32.
    let p = r - r * r * (0.5 - r * (LN_C3 - r * (0.25 - r * LN_C5)));
    // Both heads are multiples of 2^-17 below 2^7, so h is exact (no error term needed; a
    // TwoSum would not survive the driver's float reassociation anyway).
    let ef = f32(e);
    let h = ef * LN2_HI + LNC_HI[j];
    let lo = (ef * LN2_LO + LNC_LO[j]) + p;
    return h + lo;
}

// x^y for x > 0: x * x for y == 2 (one rounding), else exp_f32(y ln_f32(x)).
fn powf_f32(x: f32, y: f32) -> f32 {
    if y == 2.0 {
        return x * x;
    }
    return exp_f32(y * ln_f32(x));
}

// ---- noise.rs ------------------------------------------------------------------------
// Twin of src/sim/noise.rs (docs/model.md 9.1), same names and order of operations:
// Philox4x32-10, the uniform of a word, Acklam's inverse normal (with ln_f32, the twin of
// Real::ln_shared), and the polynomial cos / sin of the bearing noise. Straight-line code (the
// Rust loops unrolled), since llvmpipe counts every loop iteration against its limit; the
// constants are checked against Rust by tests/gpu_shader.rs.

const PHILOX_M0: u32 = 0xD2511F53u;
const PHILOX_M1: u32 = 0xCD9E8D57u;
const PHILOX_W0: u32 = 0x9E3779B9u;
const PHILOX_W1: u32 = 0xBB67AE85u;

// Stream (the third counter word's high half) and the UAV word of the common gust.
const STREAM_SENSING: u32 = 1u;
const STREAM_ACTUATION: u32 = 2u;
const STREAM_LINK: u32 = 3u;
const STREAM_OBSTACLE: u32 = 4u;
const STREAM_GUST: u32 = 5u;
const COMMON: u32 = 0xFFFFFFFFu;

// 2^-24: a uniform is an odd multiple of it.
const UNIFORM_SCALE: f32 = 1.0 / 16777216.0;

// Acklam's coefficients, each the f32 rounding of the f64 value as Rust's T::of rounds it.
const ACKLAM_A0: f32 = -3.969683028665376e1;
const ACKLAM_A1: f32 = 2.209460984245205e2;
const ACKLAM_A2: f32 = -2.759285104469687e2;
const ACKLAM_A3: f32 = 1.38357751867269e2;
const ACKLAM_A4: f32 = -3.066479806614716e1;
const ACKLAM_A5: f32 = 2.506628277459239;
const ACKLAM_B0: f32 = -5.447609879822406e1;
const ACKLAM_B1: f32 = 1.615858368580409e2;
const ACKLAM_B2: f32 = -1.556989798598866e2;
const ACKLAM_B3: f32 = 6.680131188771972e1;
const ACKLAM_B4: f32 = -1.328068155288572e1;
const ACKLAM_C0: f32 = -7.784894002430293e-3;
const ACKLAM_C1: f32 = -3.223964580411365e-1;
const ACKLAM_C2: f32 = -2.400758277161838;
const ACKLAM_C3: f32 = -2.549732539343734;
const ACKLAM_C4: f32 = 4.374664141464968;
const ACKLAM_C5: f32 = 2.938163982698783;
const ACKLAM_D0: f32 = 7.784695709041462e-3;
const ACKLAM_D1: f32 = 3.224671290700398e-1;
const ACKLAM_D2: f32 = 2.445134137142996;
const ACKLAM_D3: f32 = 3.754408661907416;
const ACKLAM_P_LOW: f32 = 0.02425;

// 1 / k of the Taylor terms of sin (k = 210, 156, 110, 72, 42, 20, 6) and cos (k = 240, 182,
// 132, 90, 56, 30, 12, 2), innermost first.
const SIN_C0: f32 = 1.0 / 210.0;
const SIN_C1: f32 = 1.0 / 156.0;
const SIN_C2: f32 = 1.0 / 110.0;
const SIN_C3: f32 = 1.0 / 72.0;
const SIN_C4: f32 = 1.0 / 42.0;
const SIN_C5: f32 = 1.0 / 20.0;
const SIN_C6: f32 = 1.0 / 6.0;
const COS_C0: f32 = 1.0 / 240.0;
const COS_C1: f32 = 1.0 / 182.0;
const COS_C2: f32 = 1.0 / 132.0;
const COS_C3: f32 = 1.0 / 90.0;
const COS_C4: f32 = 1.0 / 56.0;
const COS_C5: f32 = 1.0 / 30.0;
const COS_C6: f32 = 1.0 / 12.0;
const COS_C7: f32 = 1.0 / 2.0;

// (hi, lo) words of the 64-bit product a b. WGSL has no 64-bit integers: the product is
// assembled from 16-bit halves, and every partial sum below stays under 2^32.
fn mulhilo(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xFFFFu;
    let a1 = a >> 16u;
    let b0 = b & 0xFFFFu;
    let b1 = b >> 16u;
    let t = a0 * b0;
    let m1 = a1 * b0 + (t >> 16u);
    let m2 = a0 * b1 + (m1 & 0xFFFFu);
    return vec2<u32>(a1 * b1 + (m1 >> 16u) + (m2 >> 16u), a * b);
}

// One Philox round under key k.
fn philox_round(c: vec4<u32>, k: vec2<u32>) -> vec4<u32> {
    let p0 = mulhilo(PHILOX_M0, c.x);
    let p1 = mulhilo(PHILOX_M1, c.z);
    return vec4<u32>(p1.x ^ c.y ^ k.x, p1.y, p0.x ^ c.w ^ k.y, p0.y);
}

// Philox4x32 with 10 rounds: four random words for counter ctr under key key. The rounds are
// written out (Rust loops over them) so that draws spend none of llvmpipe's loop budget.
fn philox4x32_10(ctr: vec4<u32>, key: vec2<u32>) -> vec4<u32> {
    let w = vec2<u32>(PHILOX_W0, PHILOX_W1);
    var k = key;
    var c = philox_round(ctr, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    k += w;
    c = philox_round(c, k);
    return c;
}

// The four words of draw (step, uav, stream, index) of the episode with noise key `field`
// under `seed` (low, high word).
fn draw(seed: vec2<u32>, field: u32, step: u32, uav: u32, stream: u32, index: u32) -> vec4<u32> {
    return philox4x32_10(vec4<u32>(step, uav, (stream << 16u) | (index & 0xFFFFu), field), seed);
}

// w as a uniform number in (0, 1): (2 (w >> 9) + 1) 2^-24, exact. Rust's `uniform`: in WGSL that
// name is the address space of `var<uniform>`.
fn uniform01(w: u32) -> f32 {
    return f32((w >> 9u) * 2u + 1u) * UNIFORM_SCALE;
}

// The lower-tail formula at p in (0, P_LOW): q = sqrt(-2 ln p), C(q) / D(q).
fn tail(p: f32) -> f32 {
    let q = sqrt(-2.0 * ln_f32(p));
    let num = ((((ACKLAM_C0 * q + ACKLAM_C1) * q + ACKLAM_C2) * q + ACKLAM_C3) * q + ACKLAM_C4) * q + ACKLAM_C5;
    let den = (((ACKLAM_D0 * q + ACKLAM_D1) * q + ACKLAM_D2) * q + ACKLAM_D3) * q + 1.0;
    return num / den;
}

// The standard normal quantile of p in (0, 1) (Acklam), odd about 1/2.
fn inverse_normal(p: f32) -> f32 {
    if p < ACKLAM_P_LOW {
        return tail(p);
    } else if p > 1.0 - ACKLAM_P_LOW {
        return -tail(1.0 - p);
    }
    let q = p - 0.5;
    let r = q * q;
    let num = (((((ACKLAM_A0 * r + ACKLAM_A1) * r + ACKLAM_A2) * r + ACKLAM_A3) * r + ACKLAM_A4) * r + ACKLAM_A5) * q;
    let den = ((((ACKLAM_B0 * r + ACKLAM_B1) * r + ACKLAM_B2) * r + ACKLAM_B3) * r + ACKLAM_B4) * r + 1.0;
    return num / den;
}

// w as a standard normal number.
fn normal(w: u32) -> f32 {
    return inverse_normal(uniform01(w));
}

// (cos a, sin a) by their Taylor series to a^16 and a^15 in Horner form (add and mul only).
fn cos_sin(a: f32) -> vec2<f32> {
    let a2 = a * a;
    var s = 1.0;
    s = 1.0 - a2 * SIN_C0 * s;
    s = 1.0 - a2 * SIN_C1 * s;
    s = 1.0 - a2 * SIN_C2 * s;
    s = 1.0 - a2 * SIN_C3 * s;
    s = 1.0 - a2 * SIN_C4 * s;
    s = 1.0 - a2 * SIN_C5 * s;
    s = 1.0 - a2 * SIN_C6 * s;
    var c = 1.0;
    c = 1.0 - a2 * COS_C0 * c;
    c = 1.0 - a2 * COS_C1 * c;
    c = 1.0 - a2 * COS_C2 * c;
    c = 1.0 - a2 * COS_C3 * c;
    c = 1.0 - a2 * COS_C4 * c;
    c = 1.0 - a2 * COS_C5 * c;
    c = 1.0 - a2 * COS_C6 * c;
    c = 1.0 - a2 * COS_C7 * c;
    return vec2<f32>(c, a * s);
}

// ---- fields.rs -------------------------------------------------------------------------

fn attraction(x: vec2<f32>, goal: vec2<f32>) -> vec2<f32> {
    return (x - goal) * (-(params.k * params.inv_mass));
}

fn repulsion_conventional(d_in: f32) -> f32 {
    if d_in >= params.d0 {
        return 0.0;
    }
    let d = max(d_in, params.d_eps);
    let a = params.m * (1.0 / d - params.inv_d0) / (d * d) * params.inv_mass;
    return min(a, params.a_cap);
}

// The power as exp(beta (ln d0 - ln d)); in log space where that would overflow; capped at
// a_cap (docs/model.md 3.10).
fn repulsion_improved(d_in: f32) -> f32 {
    if d_in >= params.d0 {
        return 0.0;
    }
    let d = max(d_in, params.d_eps);
    let gap = 1.0 / d - params.inv_d0;
    if gap <= 0.0 {
        return 0.0;
    }
    let ln_power = params.beta * (params.ln_d0 - ln_f32(d));
    if ln_power > POWER_LN_MAX {
        let ln_a = params.ln_m + ln_f32(gap) + ln_power - params.ln_mass;
        // exp(ln a_cap) rounds above a_cap in f32: clamp once more so the cap is exact.
        return min(exp_f32(min(ln_a, params.ln_a_cap)), params.a_cap);
    }
    return direct_repulsion(gap, ln_power);
}

// m gap e^ln_power / M for ln_power <= POWER_LN_MAX: finite or +inf (then capped), never NaN.
fn direct_repulsion(gap: f32, ln_power: f32) -> f32 {
    return min(params.m * gap * exp_f32(ln_power) * params.inv_mass, params.a_cap);
}

fn repulsion(d: f32) -> f32 {
    if has(FLAG_IMPROVED) {
        return repulsion_improved(d);
    }
    return repulsion_conventional(d);
}

fn inter_uav(r_in: f32) -> f32 {
    if r_in >= params.p0 {
        return 0.0;
    }
    let r = max(r_in, params.d_eps);
    let q = params.p0 / r;
    var s = powf_f32(q, params.mu);
    if has(FLAG_FC_SMOOTH) {
        s = s - 1.0;
    }
    return min(params.k_c * s * params.inv_mass, params.a_cap);
}

// ---- avoidance.rs ----------------------------------------------------------------------

fn barrier(r: f32, big_r: f32, s: f32) -> f32 {
    let r2 = r * r;
    let big_r2 = big_r * big_r;
    if s <= r2 || s >= big_r2 {
        return 0.0;
    }
    let q = (big_r2 - s) / (s - r2);
    return q * q;
}

fn barrier_gradient(r: f32, big_r: f32, rel: vec2<f32>) -> vec2<f32> {
    let s = norm2(rel);
    let r2 = r * r;
    let big_r2 = big_r * big_r;
    if s <= r2 || s >= big_r2 {
        return vec2<f32>(0.0, 0.0);
    }
    let den = s - r2;
    let coef = -4.0 * (big_r2 - r2) * (big_r2 - s) / (den * den * den);
    return rel * coef;
}

// ---- consensus.rs ----------------------------------------------------------------------

fn consensus(i: u32, goal: vec2<f32>) -> vec2<f32> {
    let ei = law_x(i) - scene.offsets[i];
    var dp = vec2<f32>(0.0, 0.0);
    var dv = vec2<f32>(0.0, 0.0);
    for (var q = scene.nbr_start[i]; q < scene.nbr_start[i + 1u]; q++) {
        let j = scene.nbr_idx[q];
        dp += ei - (law_x(j) - scene.offsets[j]);
        dv += law_v(i) - law_v(j);
    }
    return -(dp * cand.kp) - dv * cand.kv - (law_x(i) - goal) * params.alpha - law_v(i) * params.alpha_v;
}

fn velocity_disagreement(i: u32) -> vec2<f32> {
    var dv = vec2<f32>(0.0, 0.0);
    for (var q = scene.nbr_start[i]; q < scene.nbr_start[i + 1u]; q++) {
        dv += law_v(i) - law_v(scene.nbr_idx[q]);
    }
    return dv;
}

// ---- law.rs: control_law ---------------------------------------------------------------
// The swarm and the obstacles as the law of the UAV being computed knows them (the `x`, `v`
// and `obstacles` of uav_control): the true state for control_law, that UAV's view
// (view_x, view_v, seen) for disturbed_law.
fn law_x(j: u32) -> vec2<f32> {
    if viewing {
        return view_x[j];
    }
    return xs[j];
}

fn law_v(j: u32) -> vec2<f32> {
    if viewing {
        return view_v[j];
    }
    return vs[j];
}

fn law_obstacle_count() -> u32 {
    if viewing {
        return seen_count;
    }
    return fields[field_idx].count;
}

fn law_obstacle(o: u32) -> Obstacle {
    if viewing {
        return seen[o];
    }
    return obstacle(o);
}

// Fills us[] from the state at `step` (Jacobi) and advances the modes; sets escape_entered.
// Returns false on a non-finite control (Outcome::NumericFault). Distances are computed where
// they are used, as by the Rust `Direct` source (equal to the episode's tables).
fn control_law(step: u32) -> bool {
    let n = params.n;
    escape_entered = 0u;
    let tick = stall_checkpoint(step);
    let far = far_field();
    for (var i = 0u; i < n; i++) {
        let ui = uav_control(i, tick, far);
        if !(finite(ui.x) && finite(ui.y)) {
            return false;
        }
        us[i] = ui;
    }
    return true;
}

// The control of UAV i from the swarm and obstacles as it knows them (law_x, law_obstacle),
// advancing its modes; its ESCAPE entry sets its bit of escape_entered.
fn uav_control(i: u32, tick: bool, far: f32) -> vec2<f32> {
    let xi = law_x(i);
    let goal = scene.targets[i];
    let phi = consensus(i, goal);
    let ff = field_forces(xi);
    let att = attraction(xi, goal);

    let prev = modes[i];
    update_mode(i, xi, goal, att, ff, tick, far);
    if modes[i] == MODE_ESCAPE && prev != MODE_ESCAPE {
        escape_entered |= 1u << (i & 31u);
    }

    let fc = inter_uav_repulsion(i);
    var ui: vec2<f32>;
    if modes[i] == MODE_FREE {
        ui = free_control(phi, fc);
    } else if modes[i] == MODE_APF {
        ui = apf_control(phi, att, ff.f_rep, fc);
    } else {
        ui = escape_control(i, xi, goal, phi, barrier_terms(far, xi), fc);
    }
    return limit_command(ui);
}

// law.rs: limit_command (the actuator limit; a non-finite component stays non-finite).
fn limit_command(u: vec2<f32>) -> vec2<f32> {
    if !has(FLAG_U_LIMIT) {
        return u;
    }
    if has(FLAG_U_CLAMP_NORM) {
        return cap_norm(u, params.u_max);
    }
    return vec2<f32>(limit_axis(u.x), limit_axis(u.y));
}

// law.rs: limit_axis.
fn limit_axis(c: f32) -> f32 {
    let fin = finite(c);
    var hi = c;
    if c > params.u_max && fin {
        hi = params.u_max;
    }
    if c < -params.u_max && fin {
        return -params.u_max;
    }
    return hi;
}

// Every stall_steps steps after the start, with the stall fallback on.
fn stall_checkpoint(step: u32) -> bool {
    return has(FLAG_STALL_FALLBACK) && step > 0u && step % params.stall_steps == 0u;
}

// Twin of model::motion::motion_time: f32(k) * dt.
fn motion_time(k: u32) -> f32 {
    return f32(k) * params.dt;
}

// Twin of model::motion::fold: s folded into [0, span] by reflection at both ends.
fn fold(s: f32, span: f32) -> f32 {
    let period = span + span;
    let m = s - period * floor(s / period);
    if m > span {
        return period - m;
    }
    return m;
}

// Obstacle o of the episode's field where it stands at motion_t: the twin of
// model::motion::obstacle_position for the motions a random field has (still, drift, bounce).
fn obstacle(o: u32) -> Obstacle {
    var ob = fields[field_idx].obstacles[o];
    let kind = fields[field_idx].motion;
    if kind == MOTION_DRIFT {
        ob.center = vec2<f32>(ob.center.x + ob.velocity.x * motion_t, ob.center.y + ob.velocity.y * motion_t);
    } else if kind == MOTION_BOUNCE {
        let lo = fields[field_idx].lo;
        let hi = fields[field_idx].hi;
        ob.center = vec2<f32>(
            lo.x + fold(ob.center.x - lo.x + ob.velocity.x * motion_t, hi.x - lo.x),
            lo.y + fold(ob.center.y - lo.y + ob.velocity.y * motion_t, hi.y - lo.y),
        );
    }
    return ob;
}

// Centre distance (m) beyond which an obstacle contributes exactly nothing.
fn far_field() -> f32 {
    return max(params.d0, params.detection_radius) * 1.0001;
}

// `rel / d` with d = |rel|, and (1, 0) when d == 0 (law.rs: unit).
fn unit(rel: vec2<f32>, d: f32) -> vec2<f32> {
    if d > 0.0 {
        return rel * (1.0 / d);
    }
    return vec2<f32>(1.0, 0.0);
}

// The repulsive-field terms of one UAV's law (m/s^2, -), from one pass over the obstacles.
struct FieldForces {
    f_rep: vec2<f32>,
    in_field: bool,
}

fn field_forces(xi: vec2<f32>) -> FieldForces {
    var ff = FieldForces(vec2<f32>(0.0, 0.0), false);
    let n_obs = law_obstacle_count();
    for (var o = 0u; o < n_obs; o++) {
        let ob = law_obstacle(o);
        let d_raw = norm(xi - ob.center);
        if d_raw < params.d0 {
            ff.in_field = true;
            ff.f_rep += unit(xi - ob.center, d_raw) * repulsion(d_raw);
        }
    }
    return ff;
}

// The avoidance barrier's terms of one UAV's law (1/m, -), from one pass over the obstacles;
// formed only where ESCAPE reads them (at entry and in ESCAPE).
struct BarrierTerms {
    grad: vec2<f32>,
    g_sum: f32,
}

fn barrier_terms(far: f32, xi: vec2<f32>) -> BarrierTerms {
    var bt = BarrierTerms(vec2<f32>(0.0, 0.0), 0.0);
    let n_obs = law_obstacle_count();
    for (var o = 0u; o < n_obs; o++) {
        let ob = law_obstacle(o);
        let d_raw = norm(xi - ob.center);
        if d_raw > far {
            continue;
        }
        let rel = xi - ob.center;
        let r_cs = ob.radius + params.body_radius;
        bt.grad += barrier_gradient(r_cs, params.detection_radius, rel);
        if has(FLAG_GV_LITERAL) {
            bt.g_sum += barrier(r_cs, params.detection_radius, norm2(rel));
        }
    }
    return bt;
}

// Unit direction the tie-break's tangent turns about: against the net barrier gradient, or
// away from the nearest obstacle (the first at the smallest distance), (1, 0) without any.
fn tie_break_reference(xi: vec2<f32>, grad: vec2<f32>) -> vec2<f32> {
    let gn = norm(grad);
    if has(FLAG_TIE_BREAK_GRADIENT) && gn > 0.0 {
        return -(grad * (1.0 / gn));
    }
    let n_obs = law_obstacle_count();
    var nearest_d = F32_MAX;
    var nearest_set = false;
    var nearest = 0u;
    for (var o = 0u; o < n_obs; o++) {
        let d = norm(xi - law_obstacle(o).center);
        // Rust starts from +inf, so the first obstacle always becomes the nearest.
        if !nearest_set || d < nearest_d {
            nearest_set = true;
            nearest_d = d;
            nearest = o;
        }
    }
    if !nearest_set {
        return vec2<f32>(1.0, 0.0);
    }
    return unit(xi - law_obstacle(nearest).center, nearest_d);
}

// The S1 detector and the mode switch of UAV i, then the stall checkpoint.
fn update_mode(i: u32, xi: vec2<f32>, goal: vec2<f32>, att: vec2<f32>, ff: FieldForces, tick: bool, far: f32) {
    if !ff.in_field {
        modes[i] = MODE_FREE;
        causes[i] = CAUSE_NONE;
    } else if !has(FLAG_ESCAPE) {
        modes[i] = MODE_APF;
    } else {
        let c = anti_parallel_cosine(att, ff.f_rep);
        if stays_in_escape(i, xi, c) {
            // Still confined.
        } else if modes[i] == MODE_ESCAPE {
            modes[i] = MODE_APF;
            causes[i] = CAUSE_NONE;
        } else {
            let to_goal = goal - xi;
            let cause = escape_cause(c, stalled(tick, xi, uavs[ubase + i].checkpoint, to_goal));
            if cause == CAUSE_NONE {
                modes[i] = MODE_APF;
            } else {
                enter_escape(i, cause, xi, tie_break_sign(to_goal, xi, far));
            }
        }
    }
    if tick {
        uavs[ubase + i].checkpoint = xi;
    }
}

// cos of the angle between the attraction and the reversed net repulsion; 0 if either vanishes.
fn anti_parallel_cosine(att: vec2<f32>, f_rep: vec2<f32>) -> f32 {
    let na = norm(att);
    let nr = norm(f_rep);
    if na > 0.0 && nr > 0.0 {
        return -(dot2(att, f_rep)) / (na * nr);
    }
    return 0.0;
}

// Exit rule of ESCAPE (hysteresis): angle-triggered holds while c >= cos theta_out,
// stall-triggered until stall_exit_distance from the entry point. False outside ESCAPE.
fn stays_in_escape(i: u32, xi: vec2<f32>, c: f32) -> bool {
    if modes[i] == MODE_ESCAPE && causes[i] == CAUSE_ANGLE {
        return c >= params.cos_out;
    }
    if modes[i] == MODE_ESCAPE && causes[i] == CAUSE_STALL {
        return norm(xi - uavs[ubase + i].entry) < params.stall_exit_distance;
    }
    return false;
}

// At a checkpoint: moved less than stall_distance since the last one, still away from the goal.
fn stalled(tick: bool, xi: vec2<f32>, checkpoint: vec2<f32>, to_goal: vec2<f32>) -> bool {
    return tick && norm(xi - checkpoint) < params.stall_distance && norm(to_goal) > params.arrival_tolerance;
}

// Entry rule of ESCAPE: the angle test first, then the stall test.
fn escape_cause(c: f32, is_stalled: bool) -> u32 {
    if c >= params.cos_in {
        return CAUSE_ANGLE;
    }
    if is_stalled {
        return CAUSE_STALL;
    }
    return CAUSE_NONE;
}

// Tie-break sign latched at ESCAPE entry: the side of tie_break_reference(xi, grad) on which
// the goal lies (+1 when straight along it or on the goal). The reference, with the barrier
// gradient it turns about, is formed only when needed (Rust passes it as a lazy value).
fn tie_break_sign(to_goal: vec2<f32>, xi: vec2<f32>, far: f32) -> f32 {
    let dg = norm(to_goal);
    var s = 0.0;
    if dg > 0.0 {
        s = dot2(perp(tie_break_reference(xi, barrier_terms(far, xi).grad)), to_goal) / dg;
    }
    if abs(s) < 1e-6 || s > 0.0 {
        return 1.0;
    }
    return -1.0;
}

fn enter_escape(i: u32, cause: u32, xi: vec2<f32>, sigma: f32) {
    modes[i] = MODE_ESCAPE;
    causes[i] = cause;
    uavs[ubase + i].entry = xi;
    sigmas[i] = sigma;
}

// Net inter-UAV repulsion on UAV i (m/s^2), j ascending; zero with the field off.
fn inter_uav_repulsion(i: u32) -> vec2<f32> {
    var fc = vec2<f32>(0.0, 0.0);
    if has(FLAG_INTER_UAV) {
        let xi = law_x(i);
        for (var j = 0u; j < params.n; j++) {
            if j == i {
                continue;
            }
            let r = norm(xi - law_x(j));
            let a = inter_uav(r);
            if a > 0.0 {
                fc += unit(xi - law_x(j), r) * a;
            }
        }
    }
    return fc;
}

fn free_control(phi: vec2<f32>, fc: vec2<f32>) -> vec2<f32> {
    if has(FLAG_FC_EVERYWHERE) {
        return phi + fc;
    }
    return phi;
}

fn apf_control(phi: vec2<f32>, att: vec2<f32>, f_rep: vec2<f32>, fc: vec2<f32>) -> vec2<f32> {
    return phi + att + f_rep + fc;
}

fn escape_control(i: u32, xi: vec2<f32>, goal: vec2<f32>, phi: vec2<f32>, bar: BarrierTerms, fc: vec2<f32>) -> vec2<f32> {
    var gv = bar.grad;
    if has(FLAG_GV_LITERAL) {
        gv = velocity_disagreement(i) * bar.g_sum;
    }
    var out = phi + avoidance_acceleration(gv);
    if !has(FLAG_ESCAPE_TARGET_TERM) {
        out += (xi - goal) * params.alpha;
    }
    if has(FLAG_TIE_BREAK) {
        out += tie_break(bar.grad, tie_break_reference(xi, bar.grad), sigmas[i]);
    }
    if has(FLAG_FC_EVERYWHERE) {
        out += fc;
    }
    return out;
}

// -g_v / (2 wc^2) (m/s^2), its norm capped at a_cap.
fn avoidance_acceleration(gv: vec2<f32>) -> vec2<f32> {
    return cap_norm(-(gv * cand.inv_2wc2), params.a_cap);
}

// law.rs: cap_norm (v scaled down to norm m where its norm exceeds it).
fn cap_norm(v: vec2<f32>, m: f32) -> vec2<f32> {
    let s = norm(v);
    if s > m {
        return v * (m / s);
    }
    return v;
}

// sigma kappa_t |grad| / (2 wc^2) perp(away) (m/s^2), magnitude capped at a_cap.
fn tie_break(grad: vec2<f32>, away: vec2<f32>, sigma: f32) -> vec2<f32> {
    let mag = min(params.kappa_t * norm(grad) * cand.inv_2wc2, params.a_cap);
    return perp(away) * (mag * sigma);
}

// law.rs: saturate
fn saturate(v: vec2<f32>) -> vec2<f32> {
    if has(FLAG_CLAMP_NORM) {
        return cap_norm(v, params.vmax);
    }
    return vec2<f32>(min(max(v.x, -params.vmax), params.vmax), min(max(v.y, -params.vmax), params.vmax));
}

// ---- disturb.rs: disturbed_law, apply_actuation ------------------------------------------
// What each UAV measures and hears, and the control it applies (docs/model.md 9). The ring,
// the last delivered states and the gust live in `noise` between dispatches; the collision
// judge, arrival, the trap test and the metrics keep reading the true state (xs, vs).

fn noise_load2(at: u32) -> vec2<f32> {
    return vec2<f32>(bitcast<f32>(noise[at]), bitcast<f32>(noise[at + 1u]));
}

fn noise_store2(at: u32, v: vec2<f32>) {
    noise[at] = bitcast<u32>(v.x);
    noise[at + 1u] = bitcast<u32>(v.y);
}

// Word of neighbour-list entry q's last delivered state (x, v, age).
fn link_at(q: u32) -> u32 {
    return nbase + GUST_WORDS + q * LINK_WORDS;
}

// Word of ring slot `slot` of UAV j (x, v).
fn ring_at(slot: u32, j: u32) -> u32 {
    return nbase + GUST_WORDS + scene.nbr_start[params.n] * LINK_WORDS + (slot * params.n + j) * RING_WORDS;
}

fn noise_seed() -> vec2<u32> {
    return vec2<u32>(cand.seed_lo, cand.seed_hi);
}

// Perception::reset: before the first delivery a receiver knows each neighbour's initial
// state; the gust starts from its stationary law.
fn reset_perception() {
    for (var i = 0u; i < params.n; i++) {
        for (var q = scene.nbr_start[i]; q < scene.nbr_start[i + 1u]; q++) {
            let j = scene.nbr_idx[q];
            let at = link_at(q);
            noise_store2(at, scene.x0[j]);
            noise_store2(at + 2u, scene.v0[j]);
            noise[at + 4u] = 0u;
        }
    }
    if dist(DIST_GUSTY) {
        let w = draw(noise_seed(), fields[field_idx].key, 0u, COMMON, STREAM_GUST, 0u);
        gust = vec2<f32>(normal(w.x), normal(w.y)) * cand.gust_sigma;
    } else {
        gust = vec2<f32>(0.0, 0.0);
    }
}

// Gaussian noise of sigma s on both axes of x from words a, b (nothing when s == 0).
fn noisy(x: vec2<f32>, s: f32, a: u32, b: u32) -> vec2<f32> {
    if s == 0.0 {
        return x;
    }
    return x + vec2<f32>(normal(a), normal(b)) * s;
}

// The control of every UAV at step k under sensing and link disturbances, into us[]; false on
// a non-finite control. Summation orders are the plain law's.
fn disturbed_law(k: u32) -> bool {
    let n = params.n;
    let seed = noise_seed();
    let key = fields[field_idx].key;
    // Own measurement, and the ring of what each UAV would send.
    for (var j = 0u; j < n; j++) {
        let w = draw(seed, key, k, j, STREAM_SENSING, 0u);
        xm[j] = noisy(xs[j], cand.position_sigma, w.x, w.y);
        vm[j] = noisy(vs[j], cand.velocity_sigma, w.z, w.w);
    }
    let slots = cand.delay_steps + 1u;
    let now = k % slots;
    for (var j = 0u; j < n; j++) {
        let at = ring_at(now, j);
        noise_store2(at, xm[j]);
        noise_store2(at + 2u, vm[j]);
    }
    // A message sent now carries the state of `delay` steps ago (the first state before then).
    let sent = saturating_sub(k, cand.delay_steps) % slots;
    for (var i = 0u; i < n; i++) {
        for (var q = scene.nbr_start[i]; q < scene.nbr_start[i + 1u]; q++) {
            let j = scene.nbr_idx[q];
            var loss = cand.loss;
            if scene.link_loss[q] >= 0.0 {
                loss = scene.link_loss[q];
            }
            var delivered = true;
            if dist(DIST_LOSSY) && loss != 0.0 {
                let w = draw(seed, key, k, i, STREAM_LINK, j);
                delivered = uniform01(w.x) >= loss;
            }
            let e = link_at(q);
            if delivered {
                let r = ring_at(sent, j);
                noise[e] = noise[r];
                noise[e + 1u] = noise[r + 1u];
                noise[e + 2u] = noise[r + 2u];
                noise[e + 3u] = noise[r + 3u];
                noise[e + 4u] = 0u;
            } else {
                noise[e + 4u] = saturating_add(noise[e + 4u], 1u);
            }
        }
    }
    let tick = stall_checkpoint(k);
    let far = far_field();
    let obstacle_noise = dist(DIST_MISSES) || cand.range_sigma > 0.0 || cand.bearing_sigma > 0.0;
    escape_entered = 0u;
    let n_obs = fields[field_idx].count;
    for (var i = 0u; i < n; i++) {
        // The swarm as UAV i knows it: itself measured, neighbours as last heard, the others
        // (only the inter-UAV field reads them) as they measure themselves.
        for (var j = 0u; j < n; j++) {
            view_x[j] = xm[j];
            view_v[j] = vm[j];
        }
        for (var q = scene.nbr_start[i]; q < scene.nbr_start[i + 1u]; q++) {
            let j = scene.nbr_idx[q];
            let e = link_at(q);
            view_x[j] = noise_load2(e);
            view_v[j] = noise_load2(e + 2u);
        }
        let xi = xm[i];
        seen_count = 0u;
        for (var o = 0u; o < n_obs; o++) {
            let ob = obstacle(o);
            let rel = ob.center - xs[i];
            let r = norm(rel);
            if r > params.detection_radius {
                // Outside the sensor's reach the obstacle is where the map says.
                seen[seen_count] = ob;
                seen_count++;
                continue;
            }
            // Within it the sensor measures the relative position, placed from xm[i].
            var w = vec4<u32>(0u, 0u, 0u, 0u);
            if obstacle_noise {
                w = draw(seed, key, k, i, STREAM_OBSTACLE, o);
            }
            if dist(DIST_MISSES) && uniform01(w.x) >= cand.detection_probability {
                continue;
            }
            var m = rel;
            if cand.bearing_sigma > 0.0 {
                let cs = cos_sin(normal(w.z) * cand.bearing_sigma);
                m = vec2<f32>(cs.x * m.x - cs.y * m.y, cs.y * m.x + cs.x * m.y);
            }
            if cand.range_sigma > 0.0 && r > 0.0 {
                let range = max(r + normal(w.y) * cand.range_sigma, 0.0);
                m = m * (range / r);
            }
            seen[seen_count] = Obstacle(xi + m, ob.velocity, ob.radius, 0.0);
            seen_count++;
        }
        let ui = uav_control(i, tick, far);
        if !(finite(ui.x) && finite(ui.y)) {
            return false;
        }
        us[i] = ui;
    }
    return true;
}

// The control applied at step k: u (1 + noise N(0, 1)) per axis, plus the wind mean + gust;
// then the gust's exact Ornstein-Uhlenbeck step to k + 1.
fn apply_actuation(k: u32) {
    let seed = noise_seed();
    let key = fields[field_idx].key;
    let wind = cand.wind_mean + gust;
    let windy = wind.x != 0.0 || wind.y != 0.0;
    for (var i = 0u; i < params.n; i++) {
        if cand.actuation_noise > 0.0 {
            let w = draw(seed, key, k, i, STREAM_ACTUATION, 0u);
            us[i].x = us[i].x * (1.0 + cand.actuation_noise * normal(w.x));
            us[i].y = us[i].y * (1.0 + cand.actuation_noise * normal(w.y));
        }
        if windy {
            us[i] += wind;
        }
    }
    if dist(DIST_GUSTY) {
        let w = draw(seed, key, k + 1u, COMMON, STREAM_GUST, 0u);
        let z = vec2<f32>(normal(w.x), normal(w.y));
        gust = gust * cand.gust_decay + z * cand.gust_kick;
    }
}

// ---- episode.rs: run_episode_with --------------------------------------------------------
// The kernel keeps no distance tables (the law and the judge recompute the equal distances),
// no arrival or ESCAPE-entry times (only the ESCAPE mask) and none of the report-only
// diagnostics (measure_diagnostics, accumulate_path).

// episode.rs: integrate (semi-implicit Euler, Jacobi).
fn integrate() {
    for (var i = 0u; i < params.n; i++) {
        vs[i] = saturate(vs[i] + us[i] * params.dt);
        xs[i] += vs[i] * params.dt;
    }
}

// Formation error (m), closest pair (m) and smallest obstacle gap (m) of one state; F32_MAX
// stands for Rust's +inf.
struct Measurement {
    formation_error: f32,
    closest_pair: f32,
    smallest_gap: f32,
}

// Measures the state and widens each pair's running extremes.
fn measure() -> Measurement {
    let n = params.n;
    var e = 0.0;
    var pi = 0u;
    var closest_pair = F32_MAX;
    for (var i = 0u; i < n; i++) {
        for (var j = i + 1u; j < n; j++) {
            let d = norm(xs[i] - xs[j]);
            e += abs(d - scene.desired[pi]);
            let pr = pairs[pbase + pi];
            pairs[pbase + pi] = PairState(min(pr.min, d), max(pr.max, d));
            closest_pair = min(closest_pair, d);
            pi++;
        }
    }
    var smallest_gap = F32_MAX;
    let n_obs = fields[field_idx].count;
    for (var i = 0u; i < n; i++) {
        for (var o = 0u; o < n_obs; o++) {
            let ob = obstacle(o);
            let d = norm(xs[i] - ob.center);
            smallest_gap = min(smallest_gap, d - ob.radius - params.body_radius);
        }
    }
    return Measurement(e, closest_pair, smallest_gap);
}

// A contact of the collision judge, packed as EpisodeResult::collision.
struct Contact {
    found: bool,
    code: u32,
}

// The first UAV-obstacle contact (UAV-major, obstacles in list order), else the first touching
// UAV pair (row order); an obstacle contact takes precedence over a pair at the same step.
fn first_contact(meas: Measurement) -> Contact {
    let n = params.n;
    let n_obs = fields[field_idx].count;
    if meas.smallest_gap <= 0.0 {
        for (var i = 0u; i < n; i++) {
            for (var o = 0u; o < n_obs; o++) {
                let ob = obstacle(o);
                if norm(xs[i] - ob.center) - ob.radius - params.body_radius <= 0.0 {
                    return Contact(true, (i & 0xffu) | ((o & 0xffu) << 8u));
                }
            }
        }
    }
    let two_rho = params.body_radius + params.body_radius;
    if meas.closest_pair <= two_rho {
        for (var i = 0u; i < n; i++) {
            for (var j = i + 1u; j < n; j++) {
                if norm(xs[i] - xs[j]) <= two_rho {
                    return Contact(true, (i & 0xffu) | ((j & 0xffu) << 8u) | (1u << 16u));
                }
            }
        }
    }
    return Contact(false, 0u);
}

// Whether every UAV is within the arrival tolerance of its target.
fn check_arrival() -> bool {
    var all_arrived = true;
    for (var i = 0u; i < params.n; i++) {
        if !(norm(xs[i] - scene.targets[i]) < params.arrival_tolerance) {
            all_arrived = false;
        }
    }
    return all_arrived;
}

// Every trap_steps steps: trapped when no UAV away from its target moved stall_distance.
fn trap_check(k: u32) -> bool {
    if k == 0u || params.trap_steps == 0u || k % params.trap_steps != 0u {
        return false;
    }
    var stuck = true;
    for (var i = 0u; i < params.n; i++) {
        let away = norm(xs[i] - scene.targets[i]) >= params.arrival_tolerance;
        if away && norm(xs[i] - uavs[ubase + i].trap_ref) >= params.stall_distance {
            stuck = false;
        }
        uavs[ubase + i].trap_ref = xs[i];
    }
    return stuck;
}

fn record_escape_entries(st: ptr<function, EpisodeState>) {
    (*st).escape_mask |= escape_entered;
}

// The formation-error integral and accumulate_effort (the commanded u, UAVs in order).
fn accumulate_metrics(st: ptr<function, EpisodeState>, meas: Measurement) {
    (*st).err_int += meas.formation_error * params.dt;
    for (var i = 0u; i < params.n; i++) {
        (*st).effort += norm2(us[i]) * params.dt;
    }
}

// Spacing extremes and the shared result record. t_end is rewritten on the host from `steps`
// exactly as the CPU computes it (k as f64 * dt).
fn summarise(local: u32, st: ptr<function, EpisodeState>, outcome: u32) {
    (*st).outcome = outcome;
    (*st).status = STATUS_DONE;
    var min_sp = F32_MAX;
    var max_sp = 0.0;
    var max_change = 0.0;
    for (var q = 0u; q < params.n_pairs; q++) {
        let pr = pairs[pbase + q];
        min_sp = min(min_sp, pr.min);
        max_sp = max(max_sp, pr.max);
        max_change = max(max_change, pr.max - pr.min);
    }
    if params.n <= 1u {
        min_sp = 0.0;
    }
    var r: EpisodeResult;
    r.outcome = outcome;
    r.steps = (*st).k;
    r.escape_mask = (*st).escape_mask;
    r.collision = select(0u, (*st).collision, (*st).has_collision != 0u);
    r.t_end = f32((*st).k) * params.dt;
    r.formation_error_integral = (*st).err_int;
    r.min_spacing = min_sp;
    r.max_spacing = max_sp;
    r.max_spacing_change = max_change;
    r.min_clearance = (*st).min_clear;
    r.control_effort = (*st).effort;
    r._pad = 0u;
    results[local] = r;
    atomicAdd(&states.done_count, 1u);
}

// Scratch::reset + Memory::new(x0): the episode's first dispatch.
fn reset(st: ptr<function, EpisodeState>) {
    for (var i = 0u; i < params.n; i++) {
        var u: UavState;
        u.x = scene.x0[i];
        u.v = scene.v0[i];
        u.entry = scene.x0[i];
        u.checkpoint = scene.x0[i];
        u.trap_ref = scene.x0[i];
        u.sigma = 1.0;
        u.mode = MODE_FREE;
        u.cause = CAUSE_NONE;
        u._pad = 0u;
        uavs[ubase + i] = u;
    }
    for (var q = 0u; q < params.n_pairs; q++) {
        pairs[pbase + q] = PairState(F32_MAX, 0.0);
    }
    (*st).k = 0u;
    (*st).status = STATUS_RUNNING;
    (*st).outcome = 0u;
    (*st).collision = 0u;
    (*st).has_collision = 0u;
    (*st).escape_mask = 0u;
    (*st).err_int = 0.0;
    (*st).min_clear = F32_MAX;
    (*st).effort = 0.0;
    if viewing {
        reset_perception();
    }
}

// The hot state between the storage buffers (kept between dispatches) and private copies.
fn load_uavs() {
    for (var i = 0u; i < params.n; i++) {
        let u = uavs[ubase + i];
        xs[i] = u.x;
        vs[i] = u.v;
        modes[i] = u.mode;
        causes[i] = u.cause;
        sigmas[i] = u.sigma;
        us[i] = vec2<f32>(0.0, 0.0);
    }
}

fn store_uavs() {
    for (var i = 0u; i < params.n; i++) {
        uavs[ubase + i].x = xs[i];
        uavs[ubase + i].v = vs[i];
        uavs[ubase + i].mode = modes[i];
        uavs[ubase + i].cause = causes[i];
        uavs[ubase + i].sigma = sigmas[i];
    }
}

// run_episode_with's step loop, for up to dispatch.chunk_steps steps of one episode.
@compute @workgroup_size(WORKGROUP_SIZE)
fn step_chunk(@builtin(global_invocation_id) gid: vec3<u32>) {
    let local = gid.x;
    if local >= dispatch.batch_len {
        return;
    }
    var st = states.items[local];
    if st.status == STATUS_DONE {
        return;
    }
    // Counted from the first episode of candidates[0] (global candidate dispatch.cand_base).
    let episode = dispatch.episode_base + local;
    cand = candidates[episode / dispatch.n_fields];
    params = cand_params[episode / dispatch.n_fields];
    field_idx = episode % dispatch.n_fields;
    ubase = local * params.n;
    pbase = local * params.n_pairs;
    viewing = dist(DIST_ON);
    nbase = local * dispatch.noise_stride;

    if st.status == STATUS_FRESH {
        reset(&st);
    } else if viewing {
        gust = noise_load2(nbase);
    }
    load_uavs();

    var step = 0u;
    loop {
        if step >= dispatch.chunk_steps {
            break;
        }
        motion_t = motion_time(st.k);
        let meas = measure();
        st.min_clear = min(st.min_clear, meas.smallest_gap);
        let contact = first_contact(meas);
        if contact.found {
            st.has_collision = 1u;
            st.collision = contact.code;
            summarise(local, &st, OUT_COLLIDED);
            break;
        }
        if check_arrival() {
            summarise(local, &st, OUT_ARRIVED);
            break;
        }
        if st.k >= params.max_steps {
            summarise(local, &st, OUT_TIMEOUT);
            break;
        }
        if trap_check(st.k) {
            summarise(local, &st, OUT_TRAPPED);
            break;
        }

        var law_ok: bool;
        if viewing {
            law_ok = disturbed_law(st.k);
        } else {
            law_ok = control_law(st.k);
        }
        if !law_ok {
            summarise(local, &st, OUT_NUMERIC_FAULT);
            break;
        }
        record_escape_entries(&st);
        accumulate_metrics(&st, meas);
        if viewing {
            apply_actuation(st.k);
        }
        integrate();
        st.k += 1u;
        step++;
    }

    // Straight-line check (no loop, so it runs even if the driver's loop limiter fired):
    // llvmpipe ends every loop of an invocation group after 65535 iterations in total, which
    // would silently truncate the chunk and leave a half-updated state.
    if st.status != STATUS_DONE && step < dispatch.chunk_steps {
        atomicAdd(&states.cut_count, 1u);
    }

    store_uavs();
    if viewing {
        noise_store2(nbase, gust);
    }
    states.items[local] = st;
}
