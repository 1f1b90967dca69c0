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
use std::marker::PhantomData;
use std::ops::{
    Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub, SubAssign,
};

/// Returns `$avx` (an expression of the [`super::avx2`] kernels) from the enclosing function
/// where the kernels `$k` say so (`$flag`: [`Kernels::AVX2`] unless named) and the width `$w`
/// is a multiple of 8; else the portable code after it runs.
macro_rules! avx2_kernel {
    ($k:ty, $w:expr, $avx:expr) => {
        avx2_kernel!($k, AVX2, $w, $avx)
    };
    ($k:ty, $flag:ident, $w:expr, $avx:expr) => {
        #[cfg(target_arch = "x86_64")]
        {
            if <$k as Kernels>::$flag && $w % 8 == 0 {
                // SAFETY: lanes with the AVX2 kernels exist only on a CPU with AVX2 (see `Avx2`).
                #[allow(unused_unsafe)]
                return unsafe { $avx };
            }
        }
    };
}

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
    /// `v[l]` in lane `l` (`v` holds at least [`Lane::LANES`] values): values exact in f32 and
    /// in the lane type (noise uniforms), so no lane type rounds them.
    fn from_exact(v: &[f32]) -> Self;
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
    fn from_exact(v: &[f32]) -> Self {
        Real::of(v[0] as f64)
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

/// Which instructions the operations of [`F32s`], [`Mask32`] and [`Tag32`] compile to; the
/// values are the same either way.
pub trait Kernels: Copy + Debug + Default + PartialEq + Send + Sync + 'static {
    /// The AVX2 kernels of [`super::avx2`], for widths that are a multiple of 8.
    const AVX2: bool;
    /// Only [`pick`] and `lower` / `upper` with AVX2 instructions (table permutes, `vminps`
    /// and `vmaxps`: what the compiler does not find by itself), the rest per-lane loops.
    const AVX2_PICKS: bool = Self::AVX2;
}

/// Plain per-lane loops that the compiler vectorizes for the instruction set of the code
/// they are inlined into: any CPU.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Portable;

impl Kernels for Portable {
    const AVX2: bool = false;
}

/// The AVX2 kernels: one 256-bit instruction per 8 lanes and operation. Their operations
/// execute AVX2 instructions wherever they run, so only code reached after the CPU was found
/// to have AVX2 may name this type (the lane runner's AVX2 loop).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Avx2;

#[cfg(target_arch = "x86_64")]
impl Kernels for Avx2 {
    const AVX2: bool = true;
}

/// Per-lane loops, which the compiler vectorizes for AVX-512, with [`pick`], `lower` and
/// `upper` from the AVX2 kernels (AVX-512F CPUs have AVX2). As [`Avx2`], only code reached
/// after the CPU was found to have both may name it (the lane runner's AVX-512 loop).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Avx512;

#[cfg(target_arch = "x86_64")]
impl Kernels for Avx512 {
    const AVX2: bool = false;
    const AVX2_PICKS: bool = true;
}

/// `W` f32 lanes, operated on by the kernels `K`: plain per-lane loops that the compiler turns
/// into vector instructions of the code they are inlined into ([`Portable`]; the lane runner
/// compiles its hot loop once per instruction set), or AVX2 instructions written out
/// ([`Avx2`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F32s<const W: usize, K: Kernels = Portable>(pub [f32; W], pub PhantomData<K>);

impl<const W: usize, K: Kernels> F32s<W, K> {
    /// The lanes `a`.
    #[inline(always)]
    pub fn new(a: [f32; W]) -> Self {
        Self(a, PhantomData)
    }
}

impl<const W: usize, K: Kernels> Default for F32s<W, K> {
    #[inline(always)]
    fn default() -> Self {
        Self::new([0.0; W])
    }
}

/// One mask bit per lane, as all-ones / all-zeros `u32` so that selects are bitwise blends.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Mask32<const W: usize, K: Kernels = Portable>(pub [u32; W], pub PhantomData<K>);

impl<const W: usize, K: Kernels> Mask32<W, K> {
    /// The mask lanes `m` (each all ones or zero).
    #[inline(always)]
    pub fn new(m: [u32; W]) -> Self {
        Self(m, PhantomData)
    }
    #[inline(always)]
    pub fn lane(self, k: usize) -> bool {
        self.0[k] != 0
    }
    /// Bit `k` set where lane `k` is (`W` at most 32): one `movmsk` on x86-64.
    #[inline(always)]
    pub fn bits(self) -> u32 {
        const { assert!(W <= 32) };
        avx2_kernel!(K, W, super::avx2::bits(&self.0));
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
        Self::new(m)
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

impl<const W: usize, K: Kernels> BitAnd for Mask32<W, K> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::and(&self.0, &o.0)));
        let mut m = self.0;
        for k in 0..W {
            m[k] &= o.0[k];
        }
        Self::new(m)
    }
}
impl<const W: usize, K: Kernels> BitOr for Mask32<W, K> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::or(&self.0, &o.0)));
        let mut m = self.0;
        for k in 0..W {
            m[k] |= o.0[k];
        }
        Self::new(m)
    }
}
impl<const W: usize, K: Kernels> Not for Mask32<W, K> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::not(&self.0)));
        let mut m = self.0;
        for x in m.iter_mut() {
            *x = !*x;
        }
        Self::new(m)
    }
}

impl<const W: usize, K: Kernels> Mask for Mask32<W, K> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self::new([if b { u32::MAX } else { 0 }; W])
    }
    /// An or-reduction compared with zero: one vector test (`ptest`) on x86-64.
    #[inline(always)]
    fn any(self) -> bool {
        avx2_kernel!(K, W, super::avx2::any(&self.0));
        let mut a = 0;
        for x in self.0 {
            a |= x;
        }
        a != 0
    }
    /// No lane clear: the same test on the complement.
    #[inline(always)]
    fn all(self) -> bool {
        avx2_kernel!(K, W, super::avx2::all(&self.0));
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
pub struct Tag32<const W: usize, E, K: Kernels = Portable>(pub [u32; W], PhantomData<(E, K)>);

impl<const W: usize, E: TagValue, K: Kernels> Tag32<W, E, K> {
    /// Lane `l` holds `codes[l]`.
    #[inline(always)]
    pub fn from_codes(codes: [u32; W]) -> Self {
        Self(codes, PhantomData)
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

impl<const W: usize, E: TagValue, K: Kernels> Tags<E, Mask32<W, K>> for Tag32<W, E, K> {
    #[inline(always)]
    fn splat(e: E) -> Self {
        Self([e.code(); W], PhantomData)
    }
    #[inline(always)]
    fn is(self, e: E) -> Mask32<W, K> {
        let c = e.code();
        avx2_kernel!(K, W, Mask32::new(super::avx2::equals(&self.0, c)));
        let mut m = [0u32; W];
        for k in 0..W {
            m[k] = ones(self.0[k] == c);
        }
        Mask32::new(m)
    }
    #[inline(always)]
    fn set(&mut self, m: Mask32<W, K>, e: E) {
        let c = e.code();
        avx2_kernel!(K, W, {
            self.0 = super::avx2::blend(&m.0, &[c; W], &self.0);
        });
        for k in 0..W {
            self.0[k] = blend(m.0[k], c, self.0[k]);
        }
    }
    #[inline(always)]
    fn select(m: Mask32<W, K>, a: Self, b: Self) -> Self {
        avx2_kernel!(
            K,
            W,
            Self(super::avx2::blend(&m.0, &a.0, &b.0), PhantomData)
        );
        let mut r = b;
        for k in 0..W {
            r.0[k] = blend(m.0[k], a.0[k], b.0[k]);
        }
        r
    }
}

impl<const W: usize, K: Kernels> F32s<W, K> {
    #[inline(always)]
    pub fn splat(x: f32) -> Self {
        Self::new([x; W])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut r = self.0;
        for x in r.iter_mut() {
            *x = f(*x);
        }
        Self::new(r)
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut r = self.0;
        for k in 0..W {
            r[k] = f(r[k], o.0[k]);
        }
        Self::new(r)
    }
    /// A lane-wise comparison, written as a plain loop so it compiles to one vector compare.
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f32, f32) -> bool) -> Mask32<W, K> {
        let mut m = [0u32; W];
        for k in 0..W {
            m[k] = ones(f(self.0[k], o.0[k]));
        }
        Mask32::new(m)
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt, $tra:ident, $fa:ident) => {
        impl<const W: usize, K: Kernels> $tr for F32s<W, K> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                avx2_kernel!(K, W, Self::new(super::avx2::$f(&self.0, &o.0)));
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const W: usize, K: Kernels> $tra for F32s<W, K> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                avx2_kernel!(K, W, { self.0 = super::avx2::$f(&self.0, &o.0); });
                *self = self.zip(o, |a, b| a $op b);
            }
        }
    };
}
lane_op!(Add, add, +, AddAssign, add_assign);
lane_op!(Sub, sub, -, SubAssign, sub_assign);
lane_op!(Mul, mul, *, MulAssign, mul_assign);
lane_op!(Div, div, /, DivAssign, div_assign);

impl<const W: usize, K: Kernels> Neg for F32s<W, K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::neg(&self.0)));
        self.map(|a| -a)
    }
}

impl<const W: usize, K: Kernels> Lane for F32s<W, K> {
    type Mask = Mask32<W, K>;
    type Tag<E: TagValue> = Tag32<W, E, K>;
    const LANES: usize = W;
    #[inline(always)]
    fn of(x: f64) -> Self {
        Self::splat(x as f32)
    }
    #[inline(always)]
    fn from_exact(v: &[f32]) -> Self {
        let mut a = [0.0f32; W];
        a.copy_from_slice(&v[..W]);
        Self::new(a)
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
    fn less(self, o: Self) -> Mask32<W, K> {
        avx2_kernel!(K, W, Mask32::new(super::avx2::less(&self.0, &o.0)));
        self.cmp(o, |a, b| a < b)
    }
    #[inline(always)]
    fn less_eq(self, o: Self) -> Mask32<W, K> {
        avx2_kernel!(K, W, Mask32::new(super::avx2::less_eq(&self.0, &o.0)));
        self.cmp(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn greater(self, o: Self) -> Mask32<W, K> {
        avx2_kernel!(K, W, Mask32::new(super::avx2::greater(&self.0, &o.0)));
        self.cmp(o, |a, b| a > b)
    }
    #[inline(always)]
    fn greater_eq(self, o: Self) -> Mask32<W, K> {
        avx2_kernel!(K, W, Mask32::new(super::avx2::greater_eq(&self.0, &o.0)));
        self.cmp(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn select(m: Mask32<W, K>, a: Self, b: Self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::blend(&m.0, &a.0, &b.0)));
        let mut r = [0.0f32; W];
        for k in 0..W {
            r[k] = f32::from_bits(blend(m.0[k], a.0[k].to_bits(), b.0[k].to_bits()));
        }
        Self::new(r)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::sqrt(&self.0)));
        self.map(f32::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::abs(&self.0)));
        self.map(f32::abs)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::min(&self.0, &o.0)));
        self.zip(o, min_of)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        avx2_kernel!(K, W, Self::new(super::avx2::max(&self.0, &o.0)));
        self.zip(o, max_of)
    }
    /// With AVX2, `vminps` itself: written as a compare and a pick, a running minimum kept in
    /// memory (`m = lower(m, d)`) compiles to a masked store, which costs about ten times a
    /// plain one on AMD cores.
    #[inline(always)]
    fn lower(self, o: Self) -> Self {
        avx2_kernel!(
            K,
            AVX2_PICKS,
            W,
            Self::new(super::avx2::lower(&self.0, &o.0))
        );
        self.zip(o, |a, b| if b < a { b } else { a })
    }
    /// As [`Lane::lower`] (`vmaxps`).
    #[inline(always)]
    fn upper(self, o: Self) -> Self {
        avx2_kernel!(
            K,
            AVX2_PICKS,
            W,
            Self::new(super::avx2::upper(&self.0, &o.0))
        );
        self.zip(o, |a, b| if b > a { b } else { a })
    }
    #[inline(always)]
    fn is_finite(self) -> Mask32<W, K> {
        avx2_kernel!(K, W, Mask32::new(super::avx2::is_finite(&self.0)));
        let mut m = [0u32; W];
        for k in 0..W {
            m[k] = ones(self.0[k].is_finite());
        }
        Mask32::new(m)
    }
    #[inline(always)]
    fn exp_shared(self) -> Self {
        Self::new(super::exp_ln::exp_f32_lanes::<K, W>(&self.0))
    }
    #[inline(always)]
    fn ln_shared(self) -> Self {
        Self::new(super::exp_ln::ln_f32_lanes::<K, W>(&self.0))
    }
    #[inline(always)]
    fn powf_shared(self, y: Self) -> Self {
        Self::new(super::exp_ln::powf_f32_lanes::<K, W>(&self.0, &y.0))
    }
}

/// `table[j[l] mod N]` in every lane `l`, for `N` a power of two: with kernels `K` that take
/// the AVX2 picks (`W` a multiple of 8, `N` 8, 16 or 32) the table sits in `N / 8` registers,
/// `vpermps` picks within each by the index's low three bits and blends on bits 3 and 4 choose
/// the register; else a load per lane. The same entries either way, so the same values. A packed gather would do the same
/// loads but costs several times as much (on the Zen 3 machine measured, the gathers took about
/// a tenth of the lane loop's time).
#[inline(always)]
pub fn pick<K: Kernels, const N: usize, const W: usize>(
    table: &[f32; N],
    j: &[u32; W],
) -> [f32; W] {
    const { assert!(N.is_power_of_two()) };
    #[cfg(target_arch = "x86_64")]
    {
        if K::AVX2_PICKS && W % 8 == 0 && (N == 8 || N == 16 || N == 32) {
            // SAFETY: kernels that take the AVX2 picks exist only on a CPU with AVX2 (see
            // `Avx2`, `Avx512`).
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
/// Requires a CPU with AVX2. Always inlined, as the kernels of [`super::avx2`] are, so that it
/// compiles into the AVX2 runner's code: left out of line, each call spills the runner's
/// live vector registers.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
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

/// Left-packs the lanes of `v` that `bits` marks (bit `l` for lane `l`): writes them in lane
/// order to `out[at..]` and their lane numbers to `lanes[at..]`, and returns how many. Entries
/// up to `at + W` of both may be overwritten (`at + W <= N`). With kernels that take the AVX2
/// picks (`W` a multiple of 8) one permute per 8 lanes from a table of the 256 packings; else a
/// loop over the set bits. The same entries either way.
#[inline(always)]
pub fn compress<K: Kernels, const W: usize, const N: usize>(
    v: &[f32; W],
    bits: u32,
    out: &mut [f32; N],
    lanes: &mut [u32; N],
    at: usize,
) -> usize {
    assert!(at + W <= N, "compress: {at} + {W} entries exceed {N}");
    #[cfg(target_arch = "x86_64")]
    {
        if K::AVX2_PICKS && W % 8 == 0 {
            // SAFETY: kernels that take the AVX2 picks exist only on a CPU with AVX2; `at + W`
            // is within both arrays (asserted above).
            return unsafe { compress_avx2(v, bits, out, lanes, at) };
        }
    }
    let mut k = at;
    let mut b = bits & (u32::MAX >> (32 - W));
    while b != 0 {
        let l = b.trailing_zeros() as usize;
        b &= b - 1;
        out[k] = v[l];
        lanes[k] = l as u32;
        k += 1;
    }
    k - at
}

/// For each 8-bit mask: the positions of its set bits in ascending order, one per byte from the
/// lowest (unused bytes 0), and how many.
#[cfg(target_arch = "x86_64")]
static LEFT_PACK: [(u64, u32); 256] = {
    let mut t = [(0u64, 0u32); 256];
    let mut m = 0;
    while m < 256 {
        let (mut packed, mut n, mut l) = (0u64, 0u32, 0);
        while l < 8 {
            if m >> l & 1 == 1 {
                packed |= (l as u64) << (8 * n);
                n += 1;
            }
            l += 1;
        }
        t[m] = (packed, n);
        m += 1;
    }
    t
};

/// [`compress`] with AVX2 permutes. Requires a CPU with AVX2 and `at + W <= N`; inlined, as
/// [`pick_avx2`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn compress_avx2<const W: usize, const N: usize>(
    v: &[f32; W],
    bits: u32,
    out: &mut [f32; N],
    lanes: &mut [u32; N],
    at: usize,
) -> usize {
    use std::arch::x86_64::{
        __m256i, _mm256_add_epi32, _mm256_cvtepu8_epi32, _mm256_loadu_ps, _mm256_permutevar8x32_ps,
        _mm256_set1_epi32, _mm256_storeu_ps, _mm256_storeu_si256, _mm_cvtsi64_si128,
    };
    let mut k = at;
    // SAFETY: each register's 8 entries are written at `k <= at + 8 c`, so within
    // `at + W <= N`; the permute indices are lane numbers 0..8.
    unsafe {
        for c in 0..W / 8 {
            let (packed, n) = LEFT_PACK[(bits >> (8 * c) & 0xff) as usize];
            let idx = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(packed as i64));
            let x = _mm256_loadu_ps(v.as_ptr().add(8 * c));
            _mm256_storeu_ps(out.as_mut_ptr().add(k), _mm256_permutevar8x32_ps(x, idx));
            let l = _mm256_add_epi32(idx, _mm256_set1_epi32(8 * c as i32));
            _mm256_storeu_si256(lanes.as_mut_ptr().add(k) as *mut __m256i, l);
            k += n as usize;
        }
    }
    k - at
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `pick` against plain indexing for every table size the exp/ln and the lane permutes
    /// use, at the lane widths that take the AVX2 path (8, 16) and one that does not (4).
    fn pick_indexes<K: Kernels, const N: usize, const W: usize>() {
        let table: [f32; N] = std::array::from_fn(|k| (k as f32 + 0.25) * -1.5);
        for start in 0..(3 * N as u32) {
            let j: [u32; W] = std::array::from_fn(|l| start.wrapping_mul(7) + 5 * l as u32);
            let got = pick::<K, N, W>(&table, &j);
            for l in 0..W {
                assert_eq!(got[l], table[j[l] as usize % N], "N={N} W={W} j={}", j[l]);
            }
        }
    }

    fn picks<K: Kernels>() {
        pick_indexes::<K, 8, 8>();
        pick_indexes::<K, 16, 16>();
        pick_indexes::<K, 32, 8>();
        pick_indexes::<K, 32, 16>();
        pick_indexes::<K, 4, 4>();
        pick_indexes::<K, 32, 4>();
    }

    /// `compress` against the set bits in order, for every mask of 8 lanes and random masks
    /// of 16, at both ends of the output.
    fn compresses<K: Kernels, const W: usize>() {
        let v: [f32; W] = std::array::from_fn(|l| l as f32 * 1.5 - 3.0);
        let mut rng = 0x9e37_79b9u32;
        for t in 0..600u32 {
            let bits = if t < 256 {
                t | t << 8
            } else {
                rng ^= rng << 13;
                rng ^= rng >> 17;
                rng ^= rng << 5;
                rng
            } & (u32::MAX >> (32 - W));
            for at in [0, 3, 32 - W] {
                let mut out = [f32::NAN; 32];
                let mut lanes = [u32::MAX; 32];
                let n = compress::<K, W, 32>(&v, bits, &mut out, &mut lanes, at);
                let want: Vec<usize> = (0..W).filter(|&l| bits >> l & 1 == 1).collect();
                assert_eq!(n, want.len(), "bits {bits:#x}");
                for (k, &l) in want.iter().enumerate() {
                    assert_eq!(
                        (out[at + k], lanes[at + k]),
                        (v[l], l as u32),
                        "bits {bits:#x}"
                    );
                }
                assert!(out[..at].iter().all(|x| x.is_nan()), "wrote before {at}");
            }
        }
    }

    #[test]
    fn compress_packs_the_marked_lanes_in_order() {
        compresses::<Portable, 4>();
        compresses::<Portable, 16>();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            compresses::<Avx2, 8>();
            compresses::<Avx2, 16>();
        }
    }

    #[test]
    fn pick_equals_indexing() {
        picks::<Portable>();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            picks::<Avx2>();
            picks::<Avx512>();
        }
    }

    /// Inputs where the kernels could differ from the scalar code: signed zeros, NaN,
    /// infinities, subnormals, the extremes of the finite range.
    const EDGES: [f32; 12] = [
        1.5,
        -2.0,
        0.0,
        -0.0,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        7.25,
        1e-40,
        -f32::MIN_POSITIVE,
        f32::MAX,
        0.1,
    ];

    /// An operation's name, its lanes and the scalar operation each lane should equal.
    type FloatCase<const W: usize> = (&'static str, [f32; W], fn(f32, f32) -> f32);
    type MaskCase<const W: usize, K> = (&'static str, Mask32<W, K>, fn(f32, f32) -> bool);

    fn same(a: f32, b: f32) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Every operation of `F32s<W, K>` against the scalar `f32` one in each lane, on every
    /// pairing of [`EDGES`] (the lanes hold different pairs), masks and tags included.
    fn lanes_give_the_scalar_answers<K: Kernels, const W: usize>() {
        let n = EDGES.len();
        for shift in 0..n * n {
            let a: [f32; W] = std::array::from_fn(|l| EDGES[(l + shift) % n]);
            let b: [f32; W] = std::array::from_fn(|l| EDGES[(l * 5 + shift / n) % n]);
            let (x, y) = (F32s::<W, K>::new(a), F32s::<W, K>::new(b));
            let m = Lane::less(x, y);
            let floats: [FloatCase<W>; 10] = [
                ("+", (x + y).0, |p, q| p + q),
                ("-", (x - y).0, |p, q| p - q),
                ("*", (x * y).0, |p, q| p * q),
                ("/", (x / y).0, |p, q| p / q),
                ("min", Lane::min(x, y).0, Lane::min),
                ("max", Lane::max(x, y).0, Lane::max),
                ("lower", Lane::lower(x, y).0, Lane::lower),
                ("upper", Lane::upper(x, y).0, Lane::upper),
                (
                    "select",
                    Lane::select(m, x, y).0,
                    |p, q| if p < q { p } else { q },
                ),
                ("neg sqrt abs", (-x).sqrt().abs().0, |p, _| {
                    (-p).sqrt().abs()
                }),
            ];
            for (name, got, want) in floats {
                for l in 0..W {
                    let w = want(a[l], b[l]);
                    assert!(
                        same(got[l], w),
                        "{name} of {} and {}: {} vs {w}",
                        a[l],
                        b[l],
                        got[l]
                    );
                }
            }
            let masks: [MaskCase<W, K>; 7] = [
                ("<", m, |p, q| p < q),
                ("<=", Lane::less_eq(x, y), |p, q| p <= q),
                (">", Lane::greater(x, y), |p, q| p > q),
                (">=", Lane::greater_eq(x, y), |p, q| p >= q),
                ("finite", Lane::is_finite(x), |p, _| p.is_finite()),
                ("and not", m & !Lane::is_finite(y), |p, q| {
                    p < q && !q.is_finite()
                }),
                ("or", m | Lane::is_finite(y), |p, q| p < q || q.is_finite()),
            ];
            for (name, got, want) in masks {
                let bits = got.bits();
                for l in 0..W {
                    let w = want(a[l], b[l]);
                    assert_eq!(got.lane(l), w, "{name} of {} and {}", a[l], b[l]);
                    assert_eq!(bits >> l & 1 == 1, w, "bit {l} of {name}");
                }
                assert_eq!(got.any(), (0..W).any(|l| got.lane(l)), "any of {name}");
                assert_eq!(got.all(), (0..W).all(|l| got.lane(l)), "all of {name}");
            }
            let codes: [u32; W] = std::array::from_fn(|l| ((l + shift) % 3) as u32);
            let mut t = Tag32::<W, u32, K>::from_codes(codes);
            let is1 = t.is(1);
            t.set(m, 7);
            let picked = Tags::select(is1, t, Tags::splat(9));
            for l in 0..W {
                assert_eq!(is1.lane(l), codes[l] == 1);
                let after = if m.lane(l) { 7 } else { codes[l] };
                assert_eq!(t.lane(l), after);
                assert_eq!(picked.lane(l), if codes[l] == 1 { after } else { 9 });
            }
        }
    }

    #[test]
    fn lane_operations_give_each_lane_the_scalar_answer() {
        lanes_give_the_scalar_answers::<Portable, 4>();
        lanes_give_the_scalar_answers::<Portable, 8>();
        lanes_give_the_scalar_answers::<Portable, 16>();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            lanes_give_the_scalar_answers::<Avx2, 8>();
            lanes_give_the_scalar_answers::<Avx2, 16>();
            // Its AVX2 picks are all the AVX-512 kernels run beyond the compiler's own code.
            lanes_give_the_scalar_answers::<Avx512, 16>();
        }
    }

    #[test]
    fn mask_bits_name_the_set_lanes() {
        let m = Mask32::<8>::from_fn(|k| k % 3 == 0);
        assert_eq!(m.bits(), 0b0100_1001);
        assert_eq!(Mask32::<16>::splat(true).bits(), 0xffff);
        assert_eq!(Mask32::<4>::splat(false).bits(), 0);
    }
}
