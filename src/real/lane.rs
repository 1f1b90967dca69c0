//! The number type the law and the episode steps are written in: one float (`f32`, `f64`, every
//! [`Real`]) or `W` f32 values side by side ([`F32s`]), one episode per lane. A comparison gives
//! a [`Lane::Mask`] (`bool` for one float), a branch on a per-episode value is a
//! [`Lane::select`], and per-lane small integers (mode, escape cause, step counts) are
//! [`Lane::Tag`]s. So the formulas stay single-source: the scalar instantiation is the plain
//! code it always was (`select` of a `bool` is `if`), the lane instantiation runs the same
//! operations on every lane, in the same order, with IEEE-exact add, mul, div and sqrt and the
//! shared software exp/ln ([`super::exp_ln`]), so each lane's numbers equal the scalar f32 ones
//! bit for bit.

use super::Real;
use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// A comparison result: one `bool` or one per lane.
pub trait Mask:
    Copy + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// The same answer in every lane.
    fn splat(b: bool) -> Self;
    /// True in at least one lane.
    fn any(self) -> bool;
    /// True in every lane.
    fn all(self) -> bool;
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

/// A per-lane small value (a mode, a cause, a step count) stored as `u32`.
pub trait TagValue: Copy + Debug + PartialEq + Send + Sync + 'static {
    fn code(self) -> u32;
    fn from_code(c: u32) -> Self;
}

impl TagValue for u32 {
    #[inline(always)]
    fn code(self) -> u32 {
        self
    }
    #[inline(always)]
    fn from_code(c: u32) -> Self {
        c
    }
}

/// One [`TagValue`] per lane.
pub trait Tags<E: TagValue, M: Mask>: Copy + Debug + Send + Sync {
    fn splat(e: E) -> Self;
    /// Where the lane holds `e`.
    fn is(self, e: E) -> M;
    /// Sets the lanes of `m` to `e`.
    fn set(&mut self, m: M, e: E);
    /// `a` where `m`, else `b`.
    fn select(m: M, a: Self, b: Self) -> Self;
}

impl<E: TagValue> Tags<E, bool> for E {
    #[inline(always)]
    fn splat(e: E) -> Self {
        e
    }
    #[inline(always)]
    fn is(self, e: E) -> bool {
        self == e
    }
    #[inline(always)]
    fn set(&mut self, m: bool, e: E) {
        if m {
            *self = e;
        }
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

/// One float or `W` lanes of f32 (see the module doc). Method names differ from
/// `num_traits::Float`'s where the meaning differs (comparisons), so the two never clash.
pub trait Lane:
    Copy
    + Debug
    + Default
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    type Mask: Mask;
    type Tag<E: TagValue>: Tags<E, Self::Mask>;
    /// Values side by side: 1 for one float.
    const LANES: usize;
    /// The same value (a scenario value, always `f64`) in every lane, rounded to the lane type.
    fn of(x: f64) -> Self;
    fn zero() -> Self;
    fn one() -> Self;
    fn infinity() -> Self;
    fn less(self, o: Self) -> Self::Mask;
    fn less_eq(self, o: Self) -> Self::Mask;
    fn greater(self, o: Self) -> Self::Mask;
    fn greater_eq(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `Float::min`: the smaller, the other one when one is NaN, `self` on a tie.
    fn min(self, o: Self) -> Self;
    /// `Float::max`: the larger, the other one when one is NaN, `self` on a tie.
    fn max(self, o: Self) -> Self;
    /// `o` where `o < self`, else `self`: `min` for values known not to be NaN, in one compare
    /// (x86's `minps` with `o` first).
    fn lower(self, o: Self) -> Self;
    /// `o` where `o > self`, else `self` (see [`Lane::lower`]).
    fn upper(self, o: Self) -> Self;
    fn is_finite(self) -> Self::Mask;
    /// [`Real::exp_shared`] per lane.
    fn exp_shared(self) -> Self;
    /// [`Real::ln_shared`] per lane.
    fn ln_shared(self) -> Self;
    /// [`Real::powf_shared`] per lane.
    fn powf_shared(self, y: Self) -> Self;
}

/// `Float::min` spelt out (`o < a ? o : a`, then `o` where `a` is NaN: what it compiles to on
/// x86-64), so that a tie of +0 and -0 resolves the same way in every instantiation.
#[inline(always)]
fn min_of<T: Real>(a: T, o: T) -> T {
    let m = if o < a { o } else { a };
    if a.is_nan() {
        o
    } else {
        m
    }
}

/// `Float::max` spelt out, as [`min_of`].
#[inline(always)]
fn max_of<T: Real>(a: T, o: T) -> T {
    let m = if o > a { o } else { a };
    if a.is_nan() {
        o
    } else {
        m
    }
}

impl<T: Real> Lane for T {
    type Mask = bool;
    type Tag<E: TagValue> = E;
    const LANES: usize = 1;
    #[inline(always)]
    fn of(x: f64) -> Self {
        Real::of(x)
    }
    #[inline(always)]
    fn zero() -> Self {
        num_traits::Zero::zero()
    }
    #[inline(always)]
    fn one() -> Self {
        num_traits::One::one()
    }
    #[inline(always)]
    fn infinity() -> Self {
        num_traits::Float::infinity()
    }
    #[inline(always)]
    fn less(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn less_eq(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn greater(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn greater_eq(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        num_traits::Float::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        num_traits::Float::abs(self)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        min_of(self, o)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        max_of(self, o)
    }
    #[inline(always)]
    fn lower(self, o: Self) -> Self {
        if o < self {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn upper(self, o: Self) -> Self {
        if o > self {
            o
        } else {
            self
        }
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        num_traits::Float::is_finite(self)
    }
    #[inline(always)]
    fn exp_shared(self) -> Self {
        Real::exp_shared(self)
    }
    #[inline(always)]
    fn ln_shared(self) -> Self {
        Real::ln_shared(self)
    }
    #[inline(always)]
    fn powf_shared(self, y: Self) -> Self {
        Real::powf_shared(self, y)
    }
}

/// `W` f32 lanes. Every operation is a plain loop over the lanes that the compiler turns into
/// vector instructions of the target (the lane evaluator compiles its hot loop once per ISA),
/// except where the compiler's own choice is slow: `lower` / `upper` (and [`pick`]) use AVX2
/// instructions directly once [`detect_kernels`] has found them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F32s<const W: usize>(pub [f32; W]);

impl<const W: usize> Default for F32s<W> {
    #[inline(always)]
    fn default() -> Self {
        Self([0.0; W])
    }
}

/// One mask bit per lane, as all-ones / all-zeros `u32` so that selects are bitwise blends.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Mask32<const W: usize>(pub [u32; W]);

impl<const W: usize> Mask32<W> {
    #[inline(always)]
    pub fn lane(self, k: usize) -> bool {
        self.0[k] != 0
    }
    /// Bit `k` set where lane `k` is (`W` at most 32): one `movmsk` on x86-64.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        const { assert!(W <= 32) };
        let mut b = 0u32;
        for k in 0..W {
            b |= (self.0[k] >> 31) << k;
        }
        b
    }
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> bool) -> Self {
        let mut m = [0u32; W];
        for (k, slot) in m.iter_mut().enumerate() {
            *slot = ones(f(k));
        }
        Self(m)
    }
}

/// All ones for `true`, zero for `false`: a mask lane, as a vector compare writes it.
#[inline(always)]
fn ones(b: bool) -> u32 {
    (b as u32).wrapping_neg()
}

/// `a` where the mask lane `m` is set, else `b`: decided on the sign bit alone (every mask
/// lane is all ones or zero), which is what a blend instruction reads.
#[inline(always)]
fn blend(m: u32, a: u32, b: u32) -> u32 {
    b ^ ((a ^ b) & m)
}

impl<const W: usize> BitAnd for Mask32<W> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        let mut m = self.0;
        for k in 0..W {
            m[k] &= o.0[k];
        }
        Self(m)
    }
}
impl<const W: usize> BitOr for Mask32<W> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        let mut m = self.0;
        for k in 0..W {
            m[k] |= o.0[k];
        }
        Self(m)
    }
}
impl<const W: usize> Not for Mask32<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        let mut m = self.0;
        for x in m.iter_mut() {
            *x = !*x;
        }
        Self(m)
    }
}

impl<const W: usize> Mask for Mask32<W> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self([if b { u32::MAX } else { 0 }; W])
    }
    /// An or-reduction compared with zero: one vector test (`ptest`) on x86-64.
    #[inline(always)]
    fn any(self) -> bool {
        let mut a = 0;
        for x in self.0 {
            a |= x;
        }
        a != 0
    }
    /// No lane clear: the same test on the complement.
    #[inline(always)]
    fn all(self) -> bool {
        let mut a = 0;
        for x in self.0 {
            a |= !x;
        }
        a == 0
    }
}

/// `W` [`TagValue`]s.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub struct Tag32<const W: usize, E>(pub [u32; W], std::marker::PhantomData<E>);

impl<const W: usize, E: TagValue> Tag32<W, E> {
    /// Lane `l` holds `codes[l]`.
    #[inline(always)]
    pub fn from_codes(codes: [u32; W]) -> Self {
        Self(codes, std::marker::PhantomData)
    }
    #[inline(always)]
    pub fn lane(self, k: usize) -> E {
        E::from_code(self.0[k])
    }
    #[inline(always)]
    pub fn set_lane(&mut self, k: usize, e: E) {
        self.0[k] = e.code();
    }
}

impl<const W: usize, E: TagValue> Tags<E, Mask32<W>> for Tag32<W, E> {
    #[inline(always)]
    fn splat(e: E) -> Self {
        Self([e.code(); W], std::marker::PhantomData)
    }
    #[inline(always)]
    fn is(self, e: E) -> Mask32<W> {
        let c = e.code();
        let mut m = [0u32; W];
        for k in 0..W {
            m[k] = ones(self.0[k] == c);
        }
        Mask32(m)
    }
    #[inline(always)]
    fn set(&mut self, m: Mask32<W>, e: E) {
        let c = e.code();
        for k in 0..W {
            self.0[k] = blend(m.0[k], c, self.0[k]);
        }
    }
    #[inline(always)]
    fn select(m: Mask32<W>, a: Self, b: Self) -> Self {
        let mut r = b;
        for k in 0..W {
            r.0[k] = blend(m.0[k], a.0[k], b.0[k]);
        }
        r
    }
}

impl<const W: usize> F32s<W> {
    #[inline(always)]
    pub fn splat(x: f32) -> Self {
        Self([x; W])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        Self(r)
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut r = self.0;
        for k in 0..W {
            r[k] = f(r[k], o.0[k]);
        }
        Self(r)
    }
    /// A lane-wise comparison, written as a plain loop so it compiles to one vector compare.
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f32, f32) -> bool) -> Mask32<W> {
        let mut m = [0u32; W];
        for k in 0..W {
            m[k] = ones(f(self.0[k], o.0[k]));
        }
        Mask32(m)
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt, $tra:ident, $fa:ident) => {
        impl<const W: usize> $tr for F32s<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const W: usize> $tra for F32s<W> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = self.zip(o, |a, b| a $op b);
            }
        }
    };
}
lane_op!(Add, add, +, AddAssign, add_assign);
lane_op!(Sub, sub, -, SubAssign, sub_assign);
lane_op!(Mul, mul, *, MulAssign, mul_assign);
lane_op!(Div, div, /, DivAssign, div_assign);

impl<const W: usize> Neg for F32s<W> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const W: usize> Lane for F32s<W> {
    type Mask = Mask32<W>;
    type Tag<E: TagValue> = Tag32<W, E>;
    const LANES: usize = W;
    #[inline(always)]
    fn of(x: f64) -> Self {
        Self::splat(x as f32)
    }
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::splat(1.0)
    }
    #[inline(always)]
    fn infinity() -> Self {
        Self::splat(f32::INFINITY)
    }
    #[inline(always)]
    fn less(self, o: Self) -> Mask32<W> {
        self.cmp(o, |a, b| a < b)
    }
    #[inline(always)]
    fn less_eq(self, o: Self) -> Mask32<W> {
        self.cmp(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn greater(self, o: Self) -> Mask32<W> {
        self.cmp(o, |a, b| a > b)
    }
    #[inline(always)]
    fn greater_eq(self, o: Self) -> Mask32<W> {
        self.cmp(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn select(m: Mask32<W>, a: Self, b: Self) -> Self {
        let mut r = [0.0f32; W];
        for k in 0..W {
            r[k] = f32::from_bits(blend(m.0[k], a.0[k].to_bits(), b.0[k].to_bits()));
        }
        Self(r)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f32::abs)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, min_of)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, max_of)
    }
    /// With AVX2, `vminps` itself: written as a compare and a pick, a running minimum kept in
    /// memory (`m = lower(m, d)`) compiles to a masked store, which costs about ten times a
    /// plain one on AMD cores.
    #[inline(always)]
    fn lower(self, o: Self) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if W % 8 == 0 && has_avx2() {
                // SAFETY: the CPU has AVX2 (checked above).
                return Self(unsafe { pick_ordered_avx2::<W, false>(&self.0, &o.0) });
            }
        }
        self.zip(o, |a, b| if b < a { b } else { a })
    }
    /// As [`Lane::lower`] (`vmaxps`).
    #[inline(always)]
    fn upper(self, o: Self) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if W % 8 == 0 && has_avx2() {
                // SAFETY: the CPU has AVX2 (checked above).
                return Self(unsafe { pick_ordered_avx2::<W, true>(&self.0, &o.0) });
            }
        }
        self.zip(o, |a, b| if b > a { b } else { a })
    }
    #[inline(always)]
    fn is_finite(self) -> Mask32<W> {
        let mut m = [0u32; W];
        for k in 0..W {
            m[k] = ones(self.0[k].is_finite());
        }
        Mask32(m)
    }
    #[inline(always)]
    fn exp_shared(self) -> Self {
        Self(super::exp_ln::exp_f32_lanes(&self.0))
    }
    #[inline(always)]
    fn ln_shared(self) -> Self {
        Self(super::exp_ln::ln_f32_lanes(&self.0))
    }
    #[inline(always)]
    fn powf_shared(self, y: Self) -> Self {
        Self(super::exp_ln::powf_f32_lanes(&self.0, &y.0))
    }
}

/// Whether [`detect_kernels`] found AVX2 on this CPU.
#[cfg(target_arch = "x86_64")]
static AVX2: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Looks up once whether this CPU has the vector extensions of the lane kernels below
/// ([`pick`], and `lower` / `upper` of [`F32s`]). Until it is called, and on a CPU without
/// them, the lanes run the portable code, which gives the same values. Reading the answer is a
/// plain load: the standard detection macro's first-call path is a function call, which in a
/// hot loop makes the compiler move every vector register to the stack around it.
pub fn detect_kernels() {
    #[cfg(target_arch = "x86_64")]
    AVX2.store(
        std::arch::is_x86_feature_detected!("avx2"),
        std::sync::atomic::Ordering::Relaxed,
    );
}

#[inline(always)]
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        AVX2.load(std::sync::atomic::Ordering::Relaxed)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `table[j[l] mod N]` in every lane `l`, for `N` a power of two: with AVX2 (`W` a multiple of
/// 8, `N` 8, 16 or 32) the table sits in `N / 8` registers, `vpermps` picks within each by
/// the index's low three bits and blends on bits 3 and 4 choose the register; else a load per
/// lane. The same entries either way, so the same values. A packed gather would do the same
/// loads but costs several times as much (on the Zen 3 machine measured, the gathers took about
/// a tenth of the lane loop's time).
#[inline(always)]
pub fn pick<const N: usize, const W: usize>(table: &[f32; N], j: &[u32; W]) -> [f32; W] {
    const { assert!(N.is_power_of_two()) };
    #[cfg(target_arch = "x86_64")]
    {
        if W % 8 == 0 && (N == 8 || N == 16 || N == 32) && has_avx2() {
            // SAFETY: the CPU has AVX2 (checked above).
            return unsafe { pick_avx2(table, j) };
        }
    }
    let mut out = [0.0f32; W];
    for l in 0..W {
        out[l] = table[j[l] as usize & (N - 1)];
    }
    out
}

/// [`pick`] with AVX2 permutes, 8 lanes at a time (`W` a multiple of 8, `N` 8, 16 or 32).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pick_avx2<const N: usize, const W: usize>(table: &[f32; N], j: &[u32; W]) -> [f32; W] {
    use std::arch::x86_64::{
        __m256i, _mm256_blendv_ps, _mm256_castsi256_ps, _mm256_loadu_ps, _mm256_loadu_si256,
        _mm256_permutevar8x32_ps, _mm256_slli_epi32, _mm256_storeu_ps,
    };
    let mut out = [0.0f32; W];
    // SAFETY: the table has N entries (N / 8 loads of 8); lanes 8c..8c+8 lie inside both
    // arrays (W is a multiple of 8); the permutes read only the low three index bits and the
    // blends only the sign bit, so every index selects within the table.
    unsafe {
        let t = table.as_ptr();
        let t0 = _mm256_loadu_ps(t);
        for c in 0..W / 8 {
            let idx = _mm256_loadu_si256(j.as_ptr().add(8 * c) as *const __m256i);
            let mut v = _mm256_permutevar8x32_ps(t0, idx);
            if N >= 16 {
                let bit3 = _mm256_castsi256_ps(_mm256_slli_epi32::<28>(idx));
                v = _mm256_blendv_ps(
                    v,
                    _mm256_permutevar8x32_ps(_mm256_loadu_ps(t.add(8)), idx),
                    bit3,
                );
                if N == 32 {
                    let high = _mm256_blendv_ps(
                        _mm256_permutevar8x32_ps(_mm256_loadu_ps(t.add(16)), idx),
                        _mm256_permutevar8x32_ps(_mm256_loadu_ps(t.add(24)), idx),
                        bit3,
                    );
                    let bit4 = _mm256_castsi256_ps(_mm256_slli_epi32::<27>(idx));
                    v = _mm256_blendv_ps(v, high, bit4);
                }
            }
            _mm256_storeu_ps(out.as_mut_ptr().add(8 * c), v);
        }
    }
    out
}

/// `o` where `o < a` (`o > a` for `UPPER`), else `a`, 8 lanes at a time (`W` a multiple of 8):
/// `vminps` / `vmaxps` with `o` first return exactly that, NaN and signed zeros included.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn pick_ordered_avx2<const W: usize, const UPPER: bool>(
    a: &[f32; W],
    o: &[f32; W],
) -> [f32; W] {
    use std::arch::x86_64::{_mm256_loadu_ps, _mm256_max_ps, _mm256_min_ps, _mm256_storeu_ps};
    let mut out = [0.0f32; W];
    // SAFETY: lanes 8c..8c+8 lie inside all three arrays (W is a multiple of 8).
    unsafe {
        for c in 0..W / 8 {
            let va = _mm256_loadu_ps(a.as_ptr().add(8 * c));
            let vo = _mm256_loadu_ps(o.as_ptr().add(8 * c));
            let r = if UPPER {
                _mm256_max_ps(vo, va)
            } else {
                _mm256_min_ps(vo, va)
            };
            _mm256_storeu_ps(out.as_mut_ptr().add(8 * c), r);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `pick` against plain indexing for every table size the exp/ln and the lane permutes
    /// use, at the lane widths that take the AVX2 path (8, 16) and one that does not (4).
    fn pick_indexes<const N: usize, const W: usize>() {
        let table: [f32; N] = std::array::from_fn(|k| (k as f32 + 0.25) * -1.5);
        for start in 0..(3 * N as u32) {
            let j: [u32; W] = std::array::from_fn(|l| start.wrapping_mul(7) + 5 * l as u32);
            let got = pick(&table, &j);
            for l in 0..W {
                assert_eq!(got[l], table[j[l] as usize % N], "N={N} W={W} j={}", j[l]);
            }
        }
    }

    #[test]
    fn pick_equals_indexing() {
        detect_kernels();
        pick_indexes::<8, 8>();
        pick_indexes::<16, 16>();
        pick_indexes::<32, 8>();
        pick_indexes::<32, 16>();
        pick_indexes::<4, 4>();
        pick_indexes::<32, 4>();
    }

    /// `lower` and `upper` of lanes give each lane the scalar answer, on the
    /// inputs where the order of the operands shows: ties of +0 and -0, NaN on either side.
    fn extremes_per_lane<const W: usize>() {
        let vals = [1.5f32, -2.0, 0.0, -0.0, f32::NAN, f32::INFINITY, 7.25, -0.0];
        let a: [f32; W] = std::array::from_fn(|l| vals[l % vals.len()]);
        for shift in 0..vals.len() {
            let o: [f32; W] = std::array::from_fn(|l| vals[(l * 3 + shift) % vals.len()]);
            let lo = Lane::lower(F32s(a), F32s(o)).0;
            let hi = Lane::upper(F32s(a), F32s(o)).0;
            for l in 0..W {
                let want = (Lane::lower(a[l], o[l]), Lane::upper(a[l], o[l]));
                assert_eq!(
                    (lo[l].to_bits(), hi[l].to_bits()),
                    (want.0.to_bits(), want.1.to_bits()),
                    "lower and upper of {} and {}",
                    a[l],
                    o[l]
                );
            }
        }
    }

    #[test]
    fn lane_extremes_equal_the_scalar_ones() {
        detect_kernels();
        extremes_per_lane::<4>();
        extremes_per_lane::<8>();
        extremes_per_lane::<16>();
    }

    #[test]
    fn mask_bits_name_the_set_lanes() {
        let m = Mask32::<8>::from_fn(|k| k % 3 == 0);
        assert_eq!(m.bits(), 0b0100_1001);
        assert_eq!(Mask32::<16>::splat(true).bits(), 0xffff);
        assert_eq!(Mask32::<4>::splat(false).bits(), 0);
    }
}
