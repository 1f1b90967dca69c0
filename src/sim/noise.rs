//! The disturbances' random numbers (docs/model.md 9.1): Philox4x32-10, a counter-based
//! generator (Salmon et al., SC'11), keyed by the noise seed and counted by (step, UAV, stream,
//! field), so that every draw is a pure function of those and does not depend on the order of
//! evaluation, the thread count, the lane width or the backend. A 32-bit word becomes a
//! uniform in (0, 1) exactly, and a standard normal by Acklam's rational approximation of the
//! inverse normal CDF, which uses only add, mul, div, sqrt and the shared `ln`
//! ([`Real::ln_shared`](crate::real::Real::ln_shared)); the bearing rotation uses a polynomial sine and cosine. Nothing here
//! allocates or keeps state. The transforms are written over [`Lane`], so the SIMD lanes draw
//! what the scalar path draws, lane by lane.

use crate::real::{Lane, Mask};

pub const PHILOX_M0: u32 = 0xD251_1F53;
pub const PHILOX_M1: u32 = 0xCD9E_8D57;
pub const PHILOX_W0: u32 = 0x9E37_79B9;
pub const PHILOX_W1: u32 = 0xBB67_AE85;

/// `(hi, lo)` words of the 64-bit product `a b`.
#[inline(always)]
fn mulhilo(a: u32, b: u32) -> (u32, u32) {
    let p = a as u64 * b as u64;
    ((p >> 32) as u32, p as u32)
}

/// Philox4x32 with 10 rounds: four random words for counter `ctr` under key `key`.
#[inline(always)]
pub fn philox4x32_10(ctr: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut c = ctr;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(PHILOX_W0);
            k[1] = k[1].wrapping_add(PHILOX_W1);
        }
        let (hi0, lo0) = mulhilo(PHILOX_M0, c[0]);
        let (hi1, lo1) = mulhilo(PHILOX_M1, c[2]);
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0];
    }
    c
}

/// What a draw is for: the third counter word is `stream << 16 | index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum Stream {
    /// Own position (words 0, 1) and velocity (words 2, 3) noise of a UAV.
    Sensing = 1,
    /// Actuator noise of a UAV (words 0, 1).
    Actuation = 2,
    /// The message from neighbour `index` to the UAV (word 0).
    Link = 3,
    /// Obstacle `index` as seen by the UAV: detection (word 0), range (1), bearing (2).
    Obstacle = 4,
    /// The common wind gust (words 0, 1), drawn with [`COMMON`] as the UAV.
    Gust = 5,
}

/// The UAV word of draws shared by every UAV (the gust).
pub const COMMON: u32 = u32::MAX;

/// The four words of draw `(step, uav, stream, index)` of the episode with noise key `field`
/// under `seed` (low and high words).
#[inline(always)]
pub fn draw(
    seed: [u32; 2],
    field: u32,
    step: u32,
    uav: u32,
    stream: Stream,
    index: u32,
) -> [u32; 4] {
    philox4x32_10(
        [step, uav, (stream as u32) << 16 | (index & 0xFFFF), field],
        seed,
    )
}

/// `2^-24`: a uniform of [`uniform`] is an odd multiple of it.
pub const UNIFORM_SCALE: f64 = 1.0 / 16_777_216.0;

/// `w` as a uniform number in (0, 1): `(2 (w >> 9) + 1) 2^-24`, exact in f32 and f64 (the
/// top 23 bits; never 0 or 1).
#[inline(always)]
pub fn uniform<T: Lane>(w: u32) -> T {
    T::of(((w >> 9) * 2 + 1) as f64) * T::of(UNIFORM_SCALE)
}

/// The four words of one draw in each of `L` lanes: `w[word][lane]`.
pub type LaneWords<const L: usize> = [[u32; L]; 4];

/// [`philox4x32_10`] in each of `L` lanes, word by word across the lanes (so that the
/// compiler vectorizes it): lane `l` is `philox4x32_10` of `(ctr[0][l], .., ctr[3][l])` under
/// `(key[0][l], key[1][l])`.
#[inline(always)]
pub fn philox_lanes<const L: usize>(ctr: LaneWords<L>, key: [[u32; L]; 2]) -> LaneWords<L> {
    let mut c = ctr;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            for l in 0..L {
                k[0][l] = k[0][l].wrapping_add(PHILOX_W0);
                k[1][l] = k[1][l].wrapping_add(PHILOX_W1);
            }
        }
        let mut n = [[0u32; L]; 4];
        for l in 0..L {
            let (hi0, lo0) = mulhilo(PHILOX_M0, c[0][l]);
            let (hi1, lo1) = mulhilo(PHILOX_M1, c[2][l]);
            n[0][l] = hi1 ^ c[1][l] ^ k[0][l];
            n[1][l] = lo1;
            n[2][l] = hi0 ^ c[3][l] ^ k[1][l];
            n[3][l] = lo0;
        }
        c = n;
    }
    c
}

/// [`uniform`] of word `word` of each lane's draw `w`, lane by lane (the f32 uniform is exact,
/// so it is the f64 one too).
#[inline(always)]
pub fn uniform_lanes<T: Lane, const L: usize>(w: &LaneWords<L>, word: usize) -> T {
    let mut u = [0.0f32; L];
    for l in 0..L {
        // (2 (w >> 9) + 1) < 2^24: exact in f32, as is the power of two.
        u[l] = ((w[word][l] >> 9) * 2 + 1) as f32 * UNIFORM_SCALE as f32;
    }
    T::from_exact(&u)
}

/// [`normal`] of word `word` of each lane's draw `w`.
#[inline(always)]
pub fn normal_lanes<T: Lane, const L: usize>(w: &LaneWords<L>, word: usize) -> T {
    inverse_normal(uniform_lanes::<T, L>(w, word))
}

/// Where the draws of `L` episodes flown side by side come from: each lane's noise seed (low
/// and high words), field key and step ([`draw`]'s words other than the UAV, the stream and
/// the index).
#[derive(Debug, Clone, Copy)]
pub struct DrawKeys<const L: usize> {
    pub seed: [[u32; L]; 2],
    pub field: [u32; L],
    pub step: [u32; L],
}

impl<const L: usize> DrawKeys<L> {
    /// [`draw`] `(step + ahead, uav, stream, index)` in every lane.
    #[inline(always)]
    pub fn draw(&self, ahead: u32, uav: u32, stream: Stream, index: u32) -> LaneWords<L> {
        let mut step = self.step;
        for s in &mut step {
            *s += ahead;
        }
        philox_lanes(
            [
                step,
                [uav; L],
                [(stream as u32) << 16 | (index & 0xFFFF); L],
                self.field,
            ],
            self.seed,
        )
    }
}

/// Acklam's inverse normal CDF coefficients: central region numerator `A` and denominator `B`,
/// tails `C` and `D`.
pub const A: [f64; 6] = [
    -3.969_683_028_665_376e1,
    2.209_460_984_245_205e2,
    -2.759_285_104_469_687e2,
    1.383_577_518_672_69e2,
    -3.066_479_806_614_716e1,
    2.506_628_277_459_239,
];
pub const B: [f64; 5] = [
    -5.447_609_879_822_406e1,
    1.615_858_368_580_409e2,
    -1.556_989_798_598_866e2,
    6.680_131_188_771_972e1,
    -1.328_068_155_288_572e1,
];
pub const C: [f64; 6] = [
    -7.784_894_002_430_293e-3,
    -3.223_964_580_411_365e-1,
    -2.400_758_277_161_838,
    -2.549_732_539_343_734,
    4.374_664_141_464_968,
    2.938_163_982_698_783,
];
pub const D: [f64; 4] = [
    7.784_695_709_041_462e-3,
    3.224_671_290_700_398e-1,
    2.445_134_137_142_996,
    3.754_408_661_907_416,
];
/// Below this probability (and above one minus it) the tail formula applies.
pub const P_LOW: f64 = 0.02425;

/// The lower-tail formula at `p` in (0, P_LOW): `q = sqrt(-2 ln p)`, C(q) / D(q).
#[inline(always)]
fn tail<T: Lane>(p: T) -> T {
    let q = (T::of(-2.0) * p.ln_shared()).sqrt();
    let num = ((((T::of(C[0]) * q + T::of(C[1])) * q + T::of(C[2])) * q + T::of(C[3])) * q
        + T::of(C[4]))
        * q
        + T::of(C[5]);
    let den =
        (((T::of(D[0]) * q + T::of(D[1])) * q + T::of(D[2])) * q + T::of(D[3])) * q + T::one();
    num / den
}

/// The standard normal quantile of `p` in (0, 1) (Acklam; relative error below 1.2e-9 in
/// exact arithmetic). Symmetric: the upper tail is minus the lower tail at `1 - p`, which is
/// exact for the uniforms of [`uniform`]. Each lane takes the formula of its own region.
#[inline(always)]
pub fn inverse_normal<T: Lane>(p: T) -> T {
    let lo = T::of(P_LOW);
    let low = p.less(lo);
    let high = p.greater(T::one() - lo);
    let q = p - T::of(0.5);
    let r = q * q;
    let num = (((((T::of(A[0]) * r + T::of(A[1])) * r + T::of(A[2])) * r + T::of(A[3])) * r
        + T::of(A[4]))
        * r
        + T::of(A[5]))
        * q;
    let den = ((((T::of(B[0]) * r + T::of(B[1])) * r + T::of(B[2])) * r + T::of(B[3])) * r
        + T::of(B[4]))
        * r
        + T::one();
    let mut z = num / den;
    if low.any() {
        z = T::select(low, tail(p), z);
    }
    if high.any() {
        z = T::select(high, -tail(T::one() - p), z);
    }
    z
}

/// `w` as a standard normal number.
#[inline(always)]
pub fn normal<T: Lane>(w: u32) -> T {
    inverse_normal(uniform::<T>(w))
}

/// `(cos a, sin a)` by their Taylor series to `a^16` and `a^15`, in nested (Horner) form:
/// add and mul only, accurate to about 1e-7 for |a| <= 2.7 (the bearing noise: sigma <= 0.5
/// rad times the largest normal of [`normal`], 5.33).
#[inline(always)]
pub fn cos_sin<T: Lane>(a: T) -> (T, T) {
    let a2 = a * a;
    let term = |inner: T, k: f64| T::one() - a2 * T::of(1.0 / k) * inner;
    let mut s = T::one();
    for k in SIN_K {
        s = term(s, k);
    }
    let mut c = T::one();
    for k in COS_K {
        c = term(c, k);
    }
    (c, a * s)
}

/// The divisors of the Horner steps of [`cos_sin`], innermost first: `(2j)(2j + 1)` for sin,
/// `(2j - 1)(2j)` for cos.
pub const SIN_K: [f64; 7] = [210.0, 156.0, 110.0, 72.0, 42.0, 20.0, 6.0];
pub const COS_K: [f64; 8] = [240.0, 182.0, 132.0, 90.0, 56.0, 30.0, 12.0, 2.0];

#[cfg(test)]
mod tests {
    use super::*;

    /// Known-answer vectors of the Random123 distribution (kat_vectors, philox4x32_10).
    #[test]
    fn philox_matches_the_reference_vectors() {
        assert_eq!(
            philox4x32_10([0; 4], [0; 2]),
            [0x6627_e8d5, 0xe169_c58d, 0xbc57_ac4c, 0x9b00_dbd8]
        );
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f_276d, 0x41c8_3b0e, 0xa20b_c7c6, 0x6d54_51fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f_6a88, 0x85a3_08d3, 0x1319_8a2e, 0x0370_7344],
                [0xa409_3822, 0x299f_31d0]
            ),
            [0xd16c_fe09, 0x94fd_cceb, 0x5001_e420, 0x2412_6ea1]
        );
    }

    #[test]
    fn uniforms_lie_strictly_inside_the_unit_interval_and_are_exact_in_f32() {
        for w in [0u32, 1, 511, 512, u32::MAX - 1, u32::MAX, 0x8000_0000] {
            let u32_ = uniform::<f32>(w);
            let u64_ = uniform::<f64>(w);
            assert!(u32_ > 0.0 && u32_ < 1.0, "{w}: {u32_}");
            assert_eq!(u32_ as f64, u64_, "{w}");
            assert_eq!(1.0 - u32_, (1.0 - u64_) as f32, "{w}");
        }
    }

    #[test]
    fn the_quantile_matches_known_values_and_is_odd() {
        for (p, z) in [
            (0.5, 0.0),
            (0.975, 1.959_963_984_540_054),
            (0.841_344_746_068_542_9, 1.0),
            (0.001, -3.090_232_306_167_813),
            (0.02425, -1.972_961_051_311_885),
            (1e-6, -4.753_424_308_822_899),
        ] {
            let got = inverse_normal::<f64>(p);
            assert!((got - z).abs() < 1e-8, "p = {p}: {got} vs {z}");
        }
        for w in [0u32, 12345, 0x7fff_ffff, 0xdead_beef] {
            let p = uniform::<f32>(w);
            let q = 1.0 - p;
            assert_eq!(inverse_normal(p), -inverse_normal(q), "{w}");
        }
    }

    #[test]
    fn cos_sin_match_the_library_on_the_bearing_range() {
        for i in -270..=270 {
            let a = i as f64 * 0.01;
            let (c, s) = cos_sin(a);
            assert!(
                (c - a.cos()).abs() < 2e-7 && (s - a.sin()).abs() < 2e-7,
                "{a}"
            );
        }
    }

    /// 1e6 normals of one stream: mean, variance, lag-1 correlation, the tail mass beyond 2
    /// sigma and the fraction of uniforms below 1/2 all within about 5 standard errors of
    /// theirs; the two words of a draw and neighbouring counters uncorrelated. A generator that
    /// repeats, sticks, or correlates neighbours fails.
    #[test]
    fn a_million_draws_have_the_moments_of_independent_normals() {
        const N: usize = 1_000_000;
        let seed = [0x1234_5678, 9];
        let mut z = Vec::with_capacity(N);
        let mut z_other = Vec::with_capacity(N);
        let mut below_half = 0usize;
        for k in 0..N as u32 {
            // Steps, UAVs and fields all vary, as in an episode sweep.
            let w = draw(seed, k % 7, k / 7, k % 5, Stream::Sensing, 0);
            z.push(normal::<f32>(w[0]) as f64);
            z_other.push(normal::<f32>(w[1]) as f64);
            below_half += usize::from(uniform::<f64>(w[2]) < 0.5);
        }
        let n = N as f64;
        let mean = z.iter().sum::<f64>() / n;
        let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let lag1 = z
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (n * var);
        let cross = z.iter().zip(&z_other).map(|(a, b)| a * b).sum::<f64>() / n;
        let tails = z.iter().filter(|x| x.abs() > 2.0).count() as f64 / n;
        let se = 1.0 / n.sqrt();
        assert!(mean.abs() < 5.0 * se, "mean {mean}");
        // Var of the sample variance of normals is 2 / n.
        assert!(
            (var - 1.0).abs() < 5.0 * (2.0f64).sqrt() * se,
            "variance {var}"
        );
        assert!(lag1.abs() < 5.0 * se, "lag-1 correlation {lag1}");
        assert!(cross.abs() < 5.0 * se, "cross-word correlation {cross}");
        // P(|Z| > 2) = 0.0455.
        let p2 = 0.045_500_263_896_358_4;
        assert!(
            (tails - p2).abs() < 5.0 * (p2 * (1.0 - p2) / n).sqrt(),
            "tails {tails}"
        );
        let half = below_half as f64 / n;
        assert!((half - 0.5).abs() < 5.0 * 0.5 * se, "uniform halves {half}");
    }
}
