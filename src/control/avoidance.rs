//! The avoidance potential g of the optimal-consensus cost and its gradient (docs/model.md 3.8).
//! `r` is the configuration-space radius (obstacle radius + UAV body radius) and `R` the
//! detection radius; both in metres.

use crate::real::{Lane, Mask, V2};

/// `g = ((R^2 - s) / (s - r^2))^2` for `r^2 < s < R^2`, else 0, with `s = ||x - Ob||^2` (m^2).
#[inline(always)]
pub fn barrier<T: Lane>(r: T, big_r: T, s: T) -> T {
    let r2 = r * r;
    let big_r2 = big_r * big_r;
    let out = s.less_eq(r2) | s.greater_eq(big_r2);
    if out.all() {
        return T::zero();
    }
    let q = (big_r2 - s) / (s - r2);
    T::select(out, T::zero(), q * q)
}

/// `grad g = -4 (R^2 - r^2)(R^2 - s) / (s - r^2)^3 * (x - Ob)` for `r^2 < s < R^2`, else 0.
/// `rel = x - Ob` (m). It points toward the obstacle, so `-grad g` repels.
#[inline(always)]
pub fn barrier_gradient<T: Lane>(r: T, big_r: T, rel: V2<T>) -> V2<T> {
    let s = rel.norm2();
    let r2 = r * r;
    let big_r2 = big_r * big_r;
    let out = s.less_eq(r2) | s.greater_eq(big_r2);
    if out.all() {
        return V2::zero();
    }
    let den = s - r2;
    let coef = T::of(-4.0) * (big_r2 - r2) * (big_r2 - s) / (den * den * den);
    V2::select(out, V2::zero(), rel.scale(coef))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_difference() {
        let (r, big_r) = (0.55f64, 5.0);
        for d in [0.8, 1.5, 2.0, 3.5, 4.9] {
            let rel = V2::new(d * 0.6, d * 0.8);
            let g = barrier_gradient(r, big_r, rel);
            let h = 1e-6;
            let gx = (barrier(r, big_r, (rel + V2::new(h, 0.0)).norm2())
                - barrier(r, big_r, (rel - V2::new(h, 0.0)).norm2()))
                / (2.0 * h);
            assert!(
                (g.x - gx).abs() < 1e-4 * gx.abs().max(1.0),
                "d={d}: {} vs {gx}",
                g.x
            );
            // Points toward the obstacle.
            assert!(g.dot(rel) < 0.0);
        }
    }

    #[test]
    fn model_magnitudes_over_2wc2() {
        // docs/model.md 3.8 with r = 0.5, R = 5, 1/(2 wc^2) = 2: d = 4 -> 1.8, 3 -> 14, 2 -> 158 m/s^2.
        for (d, want) in [(4.0, 1.8), (3.0, 14.0), (2.0, 158.0)] {
            let a = barrier_gradient(0.5f64, 5.0, V2::new(d, 0.0)).norm() * 2.0;
            assert!((a / want - 1.0).abs() < 0.05, "d={d}: {a}");
        }
        assert_eq!(barrier_gradient(0.5f64, 5.0, V2::new(5.0, 0.0)), V2::zero());
    }
}
