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

/// Register `c` of `a` (32-bit lanes of any kind): lanes `8c..8c + 8`.
#[inline(always)]
unsafe fn load<T: Copy, const W: usize>(a: &[T; W], c: usize) -> __m256 {
    const { assert!(std::mem::size_of::<T>() == 4) };
    unsafe { _mm256_loadu_ps(a.as_ptr().add(8 * c) as *const f32) }
}

/// Sets register `c` of `out` (see [`load`]) to the bits of `v`.
#[inline(always)]
unsafe fn store<T: Copy, const W: usize>(out: &mut [T; W], c: usize, v: __m256) {
    const { assert!(std::mem::size_of::<T>() == 4) };
    unsafe { _mm256_storeu_ps(out.as_mut_ptr().add(8 * c) as *mut f32, v) }
}

/// A lane-wise function of two arrays of `$t` (floats or masks) into an array of `$o`, 8
/// lanes per instruction.
macro_rules! binary {
    ($(#[$doc:meta])* $name:ident, $t:ty => $o:ty, |$a:ident, $b:ident| $body:expr) => {
        $(#[$doc])*
        #[inline(always)]
        pub(super) unsafe fn $name<const W: usize>(x: &[$t; W], y: &[$t; W]) -> [$o; W] {
            let mut out = [<$o>::default(); W];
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

/// A lane-wise function of one array (see [`binary`]).
macro_rules! unary {
    ($(#[$doc:meta])* $name:ident, $t:ty => $o:ty, |$a:ident| $body:expr) => {
        $(#[$doc])*
        #[inline(always)]
        pub(super) unsafe fn $name<const W: usize>(x: &[$t; W]) -> [$o; W] {
            let mut out = [<$o>::default(); W];
            // SAFETY: as in `binary`.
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

binary!(add, f32 => f32, |a, b| _mm256_add_ps(a, b));
binary!(sub, f32 => f32, |a, b| _mm256_sub_ps(a, b));
binary!(mul, f32 => f32, |a, b| _mm256_mul_ps(a, b));
binary!(div, f32 => f32, |a, b| _mm256_div_ps(a, b));
binary!(
    /// `o` where `o < a`, else `a`: `vminps` with `o` first, NaN and signed zeros included.
    lower,
    f32 => f32,
    |a, o| _mm256_min_ps(o, a)
);
binary!(
    /// `o` where `o > a`, else `a` (see [`lower`]).
    upper,
    f32 => f32,
    |a, o| _mm256_max_ps(o, a)
);
binary!(
    /// `Float::min` as the portable code spells it: `o` where `o < a`, else `a`; `o` where `a`
    /// is NaN.
    min,
    f32 => f32,
    |a, o| _mm256_blendv_ps(_mm256_min_ps(o, a), o, _mm256_cmp_ps::<_CMP_UNORD_Q>(a, a))
);
binary!(
    /// `Float::max` spelt as [`min`].
    max,
    f32 => f32,
    |a, o| _mm256_blendv_ps(_mm256_max_ps(o, a), o, _mm256_cmp_ps::<_CMP_UNORD_Q>(a, a))
);

binary!(less, f32 => u32, |a, b| _mm256_cmp_ps::<_CMP_LT_OQ>(a, b));
binary!(less_eq, f32 => u32, |a, b| _mm256_cmp_ps::<_CMP_LE_OQ>(a, b));
binary!(greater, f32 => u32, |a, b| _mm256_cmp_ps::<_CMP_GT_OQ>(a, b));
binary!(greater_eq, f32 => u32, |a, b| _mm256_cmp_ps::<_CMP_GE_OQ>(a, b));

binary!(and, u32 => u32, |a, b| _mm256_and_ps(a, b));
binary!(or, u32 => u32, |a, b| _mm256_or_ps(a, b));

unary!(sqrt, f32 => f32, |a| _mm256_sqrt_ps(a));
unary!(neg, f32 => f32, |a| _mm256_xor_ps(a, _mm256_set1_ps(-0.0)));
unary!(abs, f32 => f32, |a| _mm256_andnot_ps(_mm256_set1_ps(-0.0), a));
unary!(
    /// All ones where the lane is finite: `|x| < inf` (false for NaN, as `is_finite`).
    is_finite,
    f32 => u32,
    |a| _mm256_cmp_ps::<_CMP_LT_OQ>(
        _mm256_andnot_ps(_mm256_set1_ps(-0.0), a),
        _mm256_set1_ps(f32::INFINITY)
    )
);
unary!(
    /// The complement of a mask.
    not,
    u32 => u32,
    |a| _mm256_xor_ps(a, _mm256_castsi256_ps(_mm256_set1_epi32(-1)))
);

/// `a` where the mask `m` is set, else `b`: lanes of any 32-bit kind (floats, masks, tags).
#[inline(always)]
pub(super) unsafe fn blend<T: Copy, const W: usize>(
    m: &[u32; W],
    a: &[T; W],
    b: &[T; W],
) -> [T; W] {
    let mut out = *b;
    // SAFETY: as in `binary`; each result lane is the bits of a lane of `a` or `b`.
    unsafe {
        for c in 0..W / 8 {
            store(
                &mut out,
                c,
                _mm256_blendv_ps(load(b, c), load(a, c), load(m, c)),
            );
        }
    }
    out
}

/// All ones where the 32-bit lane equals `v`.
#[inline(always)]
pub(super) unsafe fn equals<const W: usize>(x: &[u32; W], v: u32) -> [u32; W] {
    let mut out = [0u32; W];
    // SAFETY: as in `binary`.
    unsafe {
        let want = _mm256_set1_epi32(v as i32);
        for c in 0..W / 8 {
            let e = _mm256_cmpeq_epi32(_mm256_castps_si256(load(x, c)), want);
            store(&mut out, c, _mm256_castsi256_ps(e));
        }
    }
    out
}

/// Bit `k` set where mask lane `k` is (`W` at most 32).
#[inline(always)]
pub(super) unsafe fn bits<const W: usize>(m: &[u32; W]) -> u32 {
    let mut b = 0u32;
    // SAFETY: as in `binary`.
    unsafe {
        for c in 0..W / 8 {
            b |= (_mm256_movemask_ps(load(m, c)) as u32) << (8 * c);
        }
    }
    b
}

/// Some lane of the mask set.
#[inline(always)]
pub(super) unsafe fn any<const W: usize>(m: &[u32; W]) -> bool {
    // SAFETY: as in `binary`.
    unsafe {
        let mut acc = load(m, 0);
        for c in 1..W / 8 {
            acc = _mm256_or_ps(acc, load(m, c));
        }
        _mm256_testz_ps(acc, acc) == 0
    }
}

/// Every lane of the mask set.
#[inline(always)]
pub(super) unsafe fn all<const W: usize>(m: &[u32; W]) -> bool {
    // SAFETY: as in `binary`.
    unsafe {
        let mut acc = load(m, 0);
        for c in 1..W / 8 {
            acc = _mm256_and_ps(acc, load(m, c));
        }
        _mm256_testc_ps(acc, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) != 0
    }
}
