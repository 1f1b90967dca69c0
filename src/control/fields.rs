//! APF force fields (docs/model.md 3.1-3.4). Magnitudes are returned as accelerations `|F| / M`
//! (m/s^2), capped at `a_cap` (docs/model.md 3.10), so that f32 never overflows; multiply by the mass
//! for newtons. A branch on the distance is a [`Lane::select`], so several episodes can be
//! evaluated side by side; a formula whose every lane is outside its range is skipped.

use crate::model::Params;
use crate::real::{Lane, Mask, V2};

/// Attraction `F_att / M = -(k/M) (x - x_g)` (m/s^2), docs/model.md 3.1.
#[inline(always)]
pub fn attraction<T: Lane>(p: &Params<T>, x: V2<T>, target: V2<T>) -> V2<T> {
    (x - target).scale(-(p.k * p.inv_mass))
}

/// Conventional (Khatib) repulsion magnitude `m (1/d - 1/d0) / d^2 / M` (m/s^2) for `d < d0`,
/// else 0. `d` is the centre distance (m), clamped at `d_eps`. docs/model.md 3.2.
#[inline(always)]
pub fn repulsion_conventional<T: Lane>(p: &Params<T>, d: T) -> T {
    let out = d.greater_eq(p.d0);
    if out.all() {
        return T::zero();
    }
    let d = d.max(p.d_eps);
    let a = p.m * (T::one() / d - p.inv_d0) / (d * d) * p.inv_mass;
    T::select(out, T::zero(), a.min(p.a_cap))
}

/// Largest `ln (d0/d)^beta` (-) the improved repulsion forms directly: `e^88` is finite in f32
/// with a margin (the largest finite f32 is `e^88.72`).
pub const POWER_LN_MAX: f64 = 88.0;

/// Improved (power-function) repulsion magnitude `m (1/d - 1/d0) (d0/d)^beta / M` (m/s^2) for
/// `d < d0`, else 0, capped at `a_cap`. The power is `exp(beta (ln d0 - ln d))`; where that
/// would overflow (its logarithm above [`POWER_LN_MAX`]) the whole magnitude is formed in log
/// space instead, so nothing overflows. docs/model.md 3.3, 3.10.
#[inline(always)]
pub fn repulsion_improved<T: Lane>(p: &Params<T>, d: T) -> T {
    let out = d.greater_eq(p.d0);
    if out.all() {
        return T::zero();
    }
    let d = d.max(p.d_eps);
    let gap = T::one() / d - p.inv_d0;
    let none = out | gap.less_eq(T::zero());
    if none.all() {
        return T::zero();
    }
    let ln_power = p.beta * (p.ln_d0 - d.ln_shared());
    let huge = ln_power.greater(T::of(POWER_LN_MAX));
    let a = if !huge.any() {
        direct_repulsion(p, gap, ln_power)
    } else {
        crate::real::cold_path();
        // Lanes outside the field take `gap = 1` into the logarithm (their result is
        // discarded): a non-positive input would send every lane through `ln`'s special-value
        // path.
        let ln_gap = T::select(none, T::one(), gap).ln_shared();
        let ln_a = p.ln_m + ln_gap + ln_power - p.ln_mass;
        // exp(ln a_cap) rounds above a_cap in f32: clamp once more so the cap is exact.
        let logged = ln_a.min(p.ln_a_cap).exp_shared().min(p.a_cap);
        let direct = direct_repulsion(p, gap, ln_power.min(T::of(POWER_LN_MAX)));
        T::select(huge, logged, direct)
    };
    T::select(none, T::zero(), a)
}

/// `min(m gap e^ln_power / M, a_cap)` (m/s^2) for `ln_power <= POWER_LN_MAX`: `m gap` is at
/// most `m / d_eps` and the power at most `e^88`, so the product is finite or +inf, never NaN,
/// and +inf is capped.
#[inline(always)]
fn direct_repulsion<T: Lane>(p: &Params<T>, gap: T, ln_power: T) -> T {
    (p.m * gap * ln_power.exp_shared() * p.inv_mass).min(p.a_cap)
}

/// Obstacle repulsion magnitude of the configured law (m/s^2).
#[inline(always)]
pub fn repulsion<T: Lane>(p: &Params<T>, d: T) -> T {
    if p.improved {
        repulsion_improved(p, d)
    } else {
        repulsion_conventional(p, d)
    }
}

/// Inter-UAV repulsion magnitude `k_c (p0/r)^mu / M` (m/s^2) for `r < p0`, else 0; with
/// `fc_smooth` the field is `k_c ((p0/r)^mu - 1) / M`, continuous at `p0`. docs/model.md 3.4, 8.7.
#[inline(always)]
pub fn inter_uav<T: Lane>(p: &Params<T>, r: T) -> T {
    let out = r.greater_eq(p.p0);
    if out.all() {
        return T::zero();
    }
    let r = r.max(p.d_eps);
    let mut s = (p.p0 / r).powf_shared(p.mu);
    if p.fc_smooth {
        s -= T::one();
    }
    T::select(out, T::zero(), (p.k_c * s * p.inv_mass).min(p.a_cap))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ControllerConfig, PhysParams, SimSettings};

    fn params() -> Params<f64> {
        Params::new(
            &SimSettings::default(),
            &PhysParams::default(),
            &ControllerConfig::default(),
        )
    }

    #[test]
    fn improved_repulsion_matches_model_magnitudes() {
        // docs/model.md 3.3: d = 4.5 -> 7.3 N, 4.0 -> 174 N, 3.5 -> 4.3e3 N, 3.0 -> 1.5e5 N; at
        // d = 2.0 (1.1e9 N) the acceleration cap a_cap * M = 5e7 N applies.
        let p = params();
        assert!((repulsion_improved(&p, 2.0) - 1e6).abs() < 1e-3);
        for (d, newtons) in [(4.5, 7.3), (4.0, 174.0), (3.5, 4.3e3), (3.0, 1.5e5)] {
            let f = repulsion_improved(&p, d) * 50.0;
            assert!(
                (f / newtons - 1.0).abs() < 0.03,
                "d={d}: {f} N vs {newtons} N"
            );
        }
        // Hand value at d = 4: 40 * (1/4 - 1/5) * (5/4)^20 = 2 * 86.736...
        let exact = 40.0 * (0.25 - 0.2) * 1.25f64.powi(20);
        assert!((repulsion_improved(&p, 4.0) * 50.0 - exact).abs() < 1e-9 * exact);
    }

    #[test]
    fn improved_repulsion_is_continuous_at_d0() {
        let p = params();
        assert_eq!(repulsion_improved(&p, 5.0), 0.0);
        let just_inside = repulsion_improved(&p, 5.0 - 1e-9);
        assert!((0.0..1e-7).contains(&just_inside), "{just_inside}");
        // Monotone inside the field.
        let mut last = 0.0;
        for k in 1..400 {
            let d = 5.0 - k as f64 * 0.01;
            let a = repulsion_improved(&p, d);
            assert!(a >= last, "not monotone at d = {d}");
            last = a;
        }
    }

    #[test]
    fn conventional_repulsion_by_hand() {
        let p = params();
        // 40 (1/2 - 1/5) / 4 = 3 N.
        assert!((repulsion_conventional(&p, 2.0) * 50.0 - 3.0).abs() < 1e-12);
        assert_eq!(repulsion_conventional(&p, 5.0), 0.0);
        // Balance with 100 N of attraction near 0.70 m (docs/model.md 3.3).
        let f = repulsion_conventional(&p, 0.70) * 50.0;
        assert!((f - 100.0).abs() < 10.0, "{f}");
    }

    #[test]
    fn huge_fields_are_capped_not_infinite_in_f32() {
        let p: Params<f32> = Params::new(
            &SimSettings::default(),
            &PhysParams::default(),
            &ControllerConfig::default(),
        );
        for d in [0.0f32, 1e-6, 0.01, 0.05, 0.5] {
            let a = repulsion_improved(&p, d);
            assert!(a.is_finite() && a <= 1e6, "d={d}: {a}");
        }
    }

    #[test]
    fn improved_repulsion_log_form_takes_over_where_the_power_would_overflow() {
        // beta = 100, d0 = 5: the power's log reaches POWER_LN_MAX at d = 5 e^-0.88 = 2.07 m.
        // A tiny gain keeps the magnitude below the cap there, so capping the power instead
        // of switching to the log form would be visibly wrong.
        let phys = PhysParams {
            beta: 100.0,
            m: 1e-35,
            ..PhysParams::default()
        };
        let exact = |d: f64| 1e-35 * (1.0 / d - 0.2) * (5.0 / d).powf(100.0) / 50.0;
        let p64: Params<f64> =
            Params::new(&SimSettings::default(), &phys, &ControllerConfig::default());
        let p32: Params<f32> =
            Params::new(&SimSettings::default(), &phys, &ControllerConfig::default());
        let switch = 5.0 * (-POWER_LN_MAX / 100.0).exp();
        for d in [2.3, switch * (1.0 + 1e-9), switch * (1.0 - 1e-9), 2.0, 1.9] {
            let want = exact(d).min(1e6);
            assert!(want < 1e6, "d={d}: the case needs an uncapped magnitude");
            let a64 = repulsion_improved(&p64, d);
            assert!(
                (a64 / want - 1.0).abs() < 1e-12,
                "f64 d={d}: {a64} vs {want}"
            );
            let a32 = repulsion_improved(&p32, d as f32) as f64;
            assert!(
                (a32 / want - 1.0).abs() < 1e-3,
                "f32 d={d}: {a32} vs {want}"
            );
        }
    }

    #[test]
    fn inter_uav_by_hand() {
        let p = params();
        // k_c (0.8/0.4)^2 / M = 50 * 4 / 50 = 4 m/s^2.
        assert!((inter_uav(&p, 0.4) - 4.0).abs() < 1e-12);
        assert_eq!(inter_uav(&p, 0.8), 0.0);
        assert_eq!(inter_uav(&p, 1.0), 0.0);
    }
}
