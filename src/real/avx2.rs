//! AVX2 kernels of the lane operations ([`super::lane`]) on `W` lanes, `W` a multiple of 8:
//! one 256-bit instruction per 8 lanes. Each gives exactly the bits of the portable per-lane
//! loop it stands for (IEEE add, sub, mul, div and sqrt; ordered, quiet compares; blends on the
//! mask's sign bit, every mask lane being all ones or zero).
//!
//! The portable loops are what the compiler vectorizes by itself, but it first splits a
//! `[f32; W]` into `W` scalars and does not always rebuild full vectors (sums carried round
//! a loop are the usual victims): written with the 256-bit types, a lane value stays one
//! register.
//!
//! Every function here requires a CPU with AVX2; each is inlined into its caller, so it
//! compiles to the vector instructions only where the caller is compiled for AVX2 (the lane
//! runner's AVX2 loop).

use std::arch::x86_64::*;

/// Register `c` of `a`: lanes `8c..8c + 8`.
#[inline(always)]
unsafe fn load<const W: usize>(a: &[f32; W], c: usize) -> __m256 {
    unsafe { _mm256_loadu_ps(a.as_ptr().add(8 * c)) }
}

#[inline(always)]
unsafe fn load_u<const W: usize>(a: &[u32; W], c: usize) -> __m256 {
    unsafe { _mm256_loadu_ps(a.as_ptr().add(8 * c) as *const f32) }
}

#[inline(always)]
unsafe fn store<const W: usize>(out: &mut [f32; W], c: usize, v: __m256) {
    unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(8 * c), v) }
}

#[inline(always)]
unsafe fn store_u<const W: usize>(out: &mut [u32; W], c: usize, v: __m256) {
    unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(8 * c) as *mut f32, v) }
}

/// A lane-wise function of two float arrays, 8 lanes per instruction.
macro_rules! float2 {
    ($(#[$doc:meta])* $name:ident, |$a:ident, $b:ident| $body:expr) => {
        $(#[$doc])*
        #[inline(always)]
        pub(super) unsafe fn $name<const W: usize>(x: &[f32; W], y: &[f32; W]) -> [f32; W] {
            let mut out = [0.0f32; W];
            // SAFETY: lanes 8c..8c+8 lie inside every array (W is a multiple of 8); the
            // caller runs on a CPU with AVX2.
            unsafe {
                for c in 0..W / 8 {
                    let $a = load(x, c);
                    let $b = load(y, c);
                    store(&mut out, c, $body);
                }
            }
            out
        }
    };
}

/// A lane-wise comparison of two float arrays into a mask.
macro_rules! compare {
    ($(#[$doc:meta])* $name:ident, $pred:ident) => {
        $(#[$doc])*
        #[inline(always)]
        pub(super) unsafe fn $name<const W: usize>(x: &[f32; W], y: &[f32; W]) -> [u32; W] {
            let mut out = [0u32; W];
            // SAFETY: as in `float2`.
            unsafe {
                for c in 0..W / 8 {
                    store_u(&mut out, c, _mm256_cmp_ps::<$pred>(load(x, c), load(y, c)));
                }
            }
            out
        }
    };
}

/// A lane-wise function of two mask arrays.
macro_rules! mask2 {
    ($name:ident, |$a:ident, $b:ident| $body:expr) => {
        #[inline(always)]
        pub(super) unsafe fn $name<const W: usize>(x: &[u32; W], y: &[u32; W]) -> [u32; W] {
            let mut out = [0u32; W];
            // SAFETY: as in `float2`.
            unsafe {
                for c in 0..W / 8 {
                    let $a = load_u(x, c);
                    let $b = load_u(y, c);
                    store_u(&mut out, c, $body);
                }
            }
            out
        }
    };
}

float2!(add, |a, b| _mm256_add_ps(a, b));
float2!(sub, |a, b| _mm256_sub_ps(a, b));
float2!(mul, |a, b| _mm256_mul_ps(a, b));
float2!(div, |a, b| _mm256_div_ps(a, b));
float2!(
    /// `o` where `o < a`, else `a`: `vminps` with `o` first, NaN and signed zeros included.
    lower,
    |a, o| _mm256_min_ps(o, a)
);
float2!(
    /// `o` where `o > a`, else `a` (see [`lower`]).
    upper,
    |a, o| _mm256_max_ps(o, a)
);
float2!(
    /// `Float::min` as the portable code spells it: `o` where `o < a`, else `a`; `o` where `a`
    /// is NaN.
    min,
    |a, o| _mm256_blendv_ps(_mm256_min_ps(o, a), o, _mm256_cmp_ps::<_CMP_UNORD_Q>(a, a))
);
float2!(
    /// `Float::max` spelt as [`min`].
    max,
    |a, o| _mm256_blendv_ps(_mm256_max_ps(o, a), o, _mm256_cmp_ps::<_CMP_UNORD_Q>(a, a))
);

compare!(less, _CMP_LT_OQ);
compare!(less_eq, _CMP_LE_OQ);
compare!(greater, _CMP_GT_OQ);
compare!(greater_eq, _CMP_GE_OQ);

mask2!(and, |a, b| _mm256_and_ps(a, b));
mask2!(or, |a, b| _mm256_or_ps(a, b));

/// A lane-wise function of one float array.
macro_rules! float1 {
    ($name:ident, |$a:ident| $body:expr) => {
        #[inline(always)]
        pub(super) unsafe fn $name<const W: usize>(x: &[f32; W]) -> [f32; W] {
            let mut out = [0.0f32; W];
            // SAFETY: as in `float2`.
            unsafe {
                for c in 0..W / 8 {
                    let $a = load(x, c);
                    store(&mut out, c, $body);
                }
            }
            out
        }
    };
}

float1!(sqrt, |a| _mm256_sqrt_ps(a));
float1!(neg, |a| _mm256_xor_ps(a, _mm256_set1_ps(-0.0)));
float1!(abs, |a| _mm256_andnot_ps(_mm256_set1_ps(-0.0), a));

/// All ones where the lane is finite: `|x| < inf` (false for NaN, as `is_finite`).
#[inline(always)]
pub(super) unsafe fn is_finite<const W: usize>(x: &[f32; W]) -> [u32; W] {
    let mut out = [0u32; W];
    // SAFETY: as in `float2`.
    unsafe {
        let inf = _mm256_set1_ps(f32::INFINITY);
        for c in 0..W / 8 {
            let a = _mm256_andnot_ps(_mm256_set1_ps(-0.0), load(x, c));
            store_u(&mut out, c, _mm256_cmp_ps::<_CMP_LT_OQ>(a, inf));
        }
    }
    out
}

/// The complement of a mask.
#[inline(always)]
pub(super) unsafe fn not<const W: usize>(x: &[u32; W]) -> [u32; W] {
    let mut out = [0u32; W];
    // SAFETY: as in `float2`.
    unsafe {
        let ones = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
        for c in 0..W / 8 {
            store_u(&mut out, c, _mm256_xor_ps(load_u(x, c), ones));
        }
    }
    out
}

/// `a` where the mask `m` is set, else `b` (32-bit lanes of any kind).
#[inline(always)]
pub(super) unsafe fn blend<const W: usize>(m: &[u32; W], a: &[u32; W], b: &[u32; W]) -> [u32; W] {
    let mut out = [0u32; W];
    // SAFETY: as in `float2`.
    unsafe {
        for c in 0..W / 8 {
            store_u(
                &mut out,
                c,
                _mm256_blendv_ps(load_u(b, c), load_u(a, c), load_u(m, c)),
            );
        }
    }
    out
}

/// [`blend`] of floats.
#[inline(always)]
pub(super) unsafe fn select<const W: usize>(m: &[u32; W], a: &[f32; W], b: &[f32; W]) -> [f32; W] {
    let mut out = [0.0f32; W];
    // SAFETY: as in `float2`.
    unsafe {
        for c in 0..W / 8 {
            store(
                &mut out,
                c,
                _mm256_blendv_ps(load(b, c), load(a, c), load_u(m, c)),
            );
        }
    }
    out
}

/// All ones where the 32-bit lane equals `v`.
#[inline(always)]
pub(super) unsafe fn equals<const W: usize>(x: &[u32; W], v: u32) -> [u32; W] {
    let mut out = [0u32; W];
    // SAFETY: as in `float2`.
    unsafe {
        let want = _mm256_set1_epi32(v as i32);
        for c in 0..W / 8 {
            let e = _mm256_cmpeq_epi32(_mm256_castps_si256(load_u(x, c)), want);
            store_u(&mut out, c, _mm256_castsi256_ps(e));
        }
    }
    out
}

/// Bit `k` set where mask lane `k` is (`W` at most 32).
#[inline(always)]
pub(super) unsafe fn bits<const W: usize>(m: &[u32; W]) -> u32 {
    let mut b = 0u32;
    // SAFETY: as in `float2`.
    unsafe {
        for c in 0..W / 8 {
            b |= (_mm256_movemask_ps(load_u(m, c)) as u32) << (8 * c);
        }
    }
    b
}

/// Some lane of the mask set.
#[inline(always)]
pub(super) unsafe fn any<const W: usize>(m: &[u32; W]) -> bool {
    // SAFETY: as in `float2`.
    unsafe {
        let mut acc = load_u(m, 0);
        for c in 1..W / 8 {
            acc = _mm256_or_ps(acc, load_u(m, c));
        }
        _mm256_testz_ps(acc, acc) == 0
    }
}

/// Every lane of the mask set.
#[inline(always)]
pub(super) unsafe fn all<const W: usize>(m: &[u32; W]) -> bool {
    // SAFETY: as in `float2`.
    unsafe {
        let mut acc = load_u(m, 0);
        for c in 1..W / 8 {
            acc = _mm256_and_ps(acc, load_u(m, c));
        }
        _mm256_testc_ps(acc, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) != 0
    }
}
