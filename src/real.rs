//! The float type the model is written in. Scenario runs use `f64`, sweeps `f32`; the WGSL kernel
//! mirrors the `f32` instantiation. Everything numeric in `control` and `sim` is generic over
//! [`Real`] so that there is one source of truth per formula. The model's `exp`, `ln` and `powf`
//! go through [`Real::exp_shared`] and its siblings, so f32 uses one software pair everywhere.

#[cfg(target_arch = "x86_64")]
mod avx2;
pub mod exp_ln;
pub mod lane;

pub use lane::{Lane, Mask};

use num_traits::Float;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Marks the branch it is called in as rarely taken, so that the compiler lays the common path
/// out straight and puts spill code in the rare one (`std::hint::cold_path`, Rust 1.95; no hint
/// with an older compiler).
#[rustversion::since(1.95)]
#[inline(always)]
#[allow(clippy::incompatible_msrv)]
pub(crate) fn cold_path() {
    std::hint::cold_path()
}

/// See the Rust 1.95 version.
#[rustversion::before(1.95)]
#[inline(always)]
pub(crate) fn cold_path() {}

/// A float usable by the controller and simulator (`f32` or `f64`).
pub trait Real: Float + Debug + Default + Send + Sync + AddAssign + SubAssign + 'static {
    /// Lossy conversion from a scenario value (always stored as `f64`).
    fn of(x: f64) -> Self;
    /// Widening conversion for reporting.
    fn f64(self) -> f64;
    /// `e^x` as the model computes it: for `f32` the software [`exp_ln::exp_f32`] shared with
    /// the lane evaluator and the WGSL kernel, so every f32 path rounds alike; `std` for `f64`.
    fn exp_shared(self) -> Self;
    /// `ln x`: [`exp_ln::ln_f32`] for `f32`, `std` for `f64` (see [`Real::exp_shared`]).
    fn ln_shared(self) -> Self;
    /// `x^y` for `x > 0`: [`exp_ln::powf_f32`] for `f32`, `std` for `f64`.
    fn powf_shared(self, y: Self) -> Self;
    /// The bound `b` with `s < b` exactly when `s.sqrt() < self`, for every `s >= 0` and NaN
    /// (the `sqrt_bound!` macro): a distance compared only against `self` can be compared squared.
    fn sqrt_bound(self) -> Self;
}

/// [`Real::sqrt_bound`] for one float type, on its bit pattern: the smallest `s >= 0` whose
/// rounded square root is at least `t` (the rounded root is monotone in `s`, so below that
/// bound every root is below `t` and from it on none is); 0 for `t <= 0` or NaN (no root is
/// below), +inf where no finite `s` reaches `t`.
macro_rules! sqrt_bound {
    ($t:ident, $f:ty) => {{
        let t: $f = $t;
        if t.is_nan() || t <= 0.0 {
            return 0.0;
        }
        let up = |s: $f| <$f>::from_bits(s.to_bits() + 1);
        let down = |s: $f| <$f>::from_bits(s.to_bits() - 1);
        // t * t is within an ulp or two of the bound, so each walk takes a few steps (below
        // the smallest positive float, that float is the bound).
        let mut s = t * t;
        if s == 0.0 {
            s = <$f>::from_bits(1);
        }
        while s > 0.0 && down(s).sqrt() >= t {
            s = down(s);
        }
        while s < <$f>::INFINITY && s.sqrt() < t {
            s = up(s);
        }
        s
    }};
}

impl Real for f32 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn exp_shared(self) -> Self {
        exp_ln::exp_f32(self)
    }
    #[inline(always)]
    fn ln_shared(self) -> Self {
        exp_ln::ln_f32(self)
    }
    #[inline(always)]
    fn powf_shared(self, y: Self) -> Self {
        exp_ln::powf_f32(self, y)
    }
    fn sqrt_bound(self) -> Self {
        sqrt_bound!(self, f32)
    }
}

impl Real for f64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn exp_shared(self) -> Self {
        self.exp()
    }
    #[inline(always)]
    fn ln_shared(self) -> Self {
        self.ln()
    }
    #[inline(always)]
    fn powf_shared(self, y: Self) -> Self {
        self.powf(y)
    }
    fn sqrt_bound(self) -> Self {
        sqrt_bound!(self, f64)
    }
}

/// A planar vector (m, m/s, m/s^2 or N depending on use). Plain `#[repr(C)]` pair so that it maps
/// one-to-one onto a WGSL `vec2<f32>`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct V2<T> {
    pub x: T,
    pub y: T,
}

impl<T: Real> V2<T> {
    #[inline(always)]
    pub fn to_f64(self) -> [f64; 2] {
        [self.x.f64(), self.y.f64()]
    }
}

impl<T: Lane> V2<T> {
    #[inline(always)]
    pub fn new(x: T, y: T) -> Self {
        Self { x, y }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(T::zero(), T::zero())
    }
    #[inline(always)]
    pub fn of(p: [f64; 2]) -> Self {
        Self::new(T::of(p[0]), T::of(p[1]))
    }
    /// `a` where `m`, else `b` (per lane; `if` for one float).
    #[inline(always)]
    pub fn select(m: T::Mask, a: Self, b: Self) -> Self {
        Self::new(T::select(m, a.x, b.x), T::select(m, a.y, b.y))
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y
    }
    #[inline(always)]
    pub fn norm2(self) -> T {
        self.x * self.x + self.y * self.y
    }
    #[inline(always)]
    pub fn norm(self) -> T {
        self.norm2().sqrt()
    }
    /// Counter-clockwise perpendicular `(-y, x)`.
    #[inline(always)]
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        Self::new(self.x * s, self.y * s)
    }
    #[inline(always)]
    pub fn is_finite(self) -> T::Mask {
        self.x.is_finite() & self.y.is_finite()
    }
}

impl<T: Lane> Add for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}
impl<T: Lane> Sub for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}
impl<T: Lane> Neg for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}
impl<T: Lane> Mul<T> for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: T) -> Self {
        self.scale(s)
    }
}
impl<T: Lane> AddAssign for V2<T> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        self.x += o.x;
        self.y += o.y;
    }
}
impl<T: Lane> SubAssign for V2<T> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        self.x -= o.x;
        self.y -= o.y;
    }
}

#[cfg(test)]
mod tests {
    use super::Real;

    /// `s < t.sqrt_bound()` agrees with `s.sqrt() < t` at the bound, a few floats either side
    /// of it, and at random `s` of every magnitude.
    fn check_bound<F: Real>(t: F, around: impl Fn(F) -> Vec<F>, random: &[F]) {
        let b = t.sqrt_bound();
        for s in around(b).into_iter().chain(random.iter().copied()) {
            if s >= F::zero() || s.is_nan() {
                assert_eq!(s < b, s.sqrt() < t, "t = {t:?}, bound {b:?}, s = {s:?}");
            }
        }
    }

    #[test]
    fn sqrt_bound_splits_the_squares_exactly_where_the_root_reaches_the_bound() {
        let mut state = 0x2545f4914f6cdd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let near32 = |b: f32| {
            let k = b.to_bits();
            (k.saturating_sub(3)..=k.saturating_add(3).min(f32::INFINITY.to_bits()))
                .map(f32::from_bits)
                .collect()
        };
        let near64 = |b: f64| {
            let k = b.to_bits();
            (k.saturating_sub(3)..=k.saturating_add(3).min(f64::INFINITY.to_bits()))
                .map(f64::from_bits)
                .collect()
        };
        // Positive floats of every exponent (finite, subnormals included), and the odd ends.
        let s32: Vec<f32> = (0..4000)
            .map(|_| f32::from_bits((next() as u32) & 0x7f7f_ffff))
            .collect();
        let s64: Vec<f64> = (0..4000)
            .map(|_| f64::from_bits(next() & 0x7fef_ffff_ffff_ffff))
            .collect();
        let special = [
            0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            1e-300,
            1e300,
            5.0,
            0.8,
            1e-6,
            1e6,
        ];
        for &t in &special {
            check_bound(t as f32, near32, &s32);
            check_bound(t, near64, &s64);
        }
        for &t in &s32 {
            check_bound(t, near32, &s32[..50]);
        }
        for &t in &s64 {
            check_bound(t, near64, &s64[..50]);
        }
        assert_eq!(5.0f32.sqrt_bound().sqrt(), 5.0);
        assert!(f32::from_bits(5.0f32.sqrt_bound().to_bits() - 1).sqrt() < 5.0);
    }
}
