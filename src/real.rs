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
