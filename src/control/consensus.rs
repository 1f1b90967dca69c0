//! The improved optimal-consensus protocol (docs/model.md 3.6):
//! `phi_i = -(wp/wc) sum_j a_ij [(x_i - delta_i) - (x_j - delta_j)] - (wv/wc) sum_j a_ij (v_i - v_j)
//!          - alpha (x_i - x_g,i) - alpha_v v_i` (m/s^2).

use crate::model::Params;
use crate::real::{Lane, V2};

/// `phi_i` for UAV `i`; `nbrs` are its neighbours in ascending order (fixed summation order).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn consensus<T: Lane>(
    p: &Params<T>,
    i: usize,
    nbrs: &[u32],
    x: &[V2<T>],
    v: &[V2<T>],
    offsets: &[V2<T>],
    target: V2<T>,
) -> V2<T> {
    let ei = x[i] - offsets[i];
    let mut dp = V2::zero();
    let mut dv = V2::zero();
    for &j in nbrs {
        let j = j as usize;
        dp += ei - (x[j] - offsets[j]);
        dv += v[i] - v[j];
    }
    -(dp.scale(p.kp)) - dv.scale(p.kv) - (x[i] - target).scale(p.alpha) - v[i].scale(p.alpha_v)
}

/// Velocity disagreement `sum_j a_ij (v_i - v_j)` (m/s), used by the literal `g_v`.
#[inline(always)]
pub fn velocity_disagreement<T: Lane>(i: usize, nbrs: &[u32], v: &[V2<T>]) -> V2<T> {
    let mut dv = V2::zero();
    for &j in nbrs {
        dv += v[i] - v[j as usize];
    }
    dv
}
