//! Flocking with obstacle avoidance: Algorithm 3 of R. Olfati-Saber, "Flocking for Multi-Agent
//! Dynamic Systems: Algorithms and Theory", IEEE Trans. Autom. Control 51(3), 2006, for UAVs as
//! 2-D double integrators `q'' = u`. Equation numbers of the paper are not cited: its text could
//! not be consulted while this was written; the definitions below are the paper's as widely
//! reproduced, each named as the paper names it.
//!
//! Three species of agents act on each flock member (an *α-agent*, one UAV):
//! - the other α-agents through the smooth pairwise potential of an α-lattice (spacing `d`,
//!   interaction range `r`): the gradient term `φ_α(||q_j - q_i||_σ) n_ij` and the velocity
//!   consensus `a_ij (p_j - p_i)` (the paper's Algorithm 1);
//! - one *β-agent* per obstacle: the point of the obstacle's boundary nearest the UAV, moving
//!   with the UAV's velocity projected on the boundary's tangent, with a
//!   repulsive-only potential of range `d'`;
//! - the *γ-agent*, a navigation reference `(q_r, p_r)` (the navigational feedback of
//!   Algorithm 2).
//!
//! The law (Algorithm 3), with the paper's six gains:
//!
//! ```text
//! u_i = c1α Σ_j φ_α(||q_j - q_i||_σ) n_ij + c2α Σ_j a_ij(q) (p_j - p_i)          (α)
//!     + c1β Σ_k φ_β(||q̂_ik - q_i||_σ) n̂_ik + c2β Σ_k b_ik(q) (p̂_ik - p_i)        (β)
//!     - c1γ σ_1(q_i - q_r) - c2γ (p_i - p_r)                                        (γ)
//! ```
//!
//! Every quantity the paper writes in the σ-norm (distances `r`, `d`, `d'`) is compared in the
//! σ-norm here, and the σ-norms of the constant distances are formed once in
//! [`FlockingParams::new`].
//!
//! Written once over [`Lane`]: for one float every branch is the plain `if` it reads as; for
//! lanes of f32 a data-dependent branch is a [`Lane::select`] of both sides, and a term is
//! skipped only where every lane skips it, so each lane gets exactly the scalar f32 numbers.
//! Summation order: other UAVs by ascending index, obstacles in the order the iterator gives.
//! The law allocates nothing.
//!
//! The bump function needs a cosine, which [`Lane`] does not have: [`bump`] uses
//! `(1 + cos θ) / 2 = sin²((π - θ) / 2)` and a fixed odd Taylor polynomial for the sine
//! ([`sin_quarter_turn`]), built from adds and multiplies only, so it rounds alike in every
//! instantiation.

use crate::control::controller::{Controller, View};
use crate::control::law::{limit_command, Distances, Memory, Mode};
pub use crate::model::FlockingConfig;
use crate::model::Params;
use crate::real::lane::Tags;
use crate::real::{Lane, Mask, V2};

/// `||z||_σ` of a length `x >= 0` (m) in f64, for the constants of [`FlockingParams`].
fn sigma_norm_f64(eps: f64, x: f64) -> f64 {
    let s = x * x;
    s / ((1.0 + eps * s).sqrt() + 1.0)
}

/// The bump function `ρ_h` of one `h`, with its constant precomputed.
#[derive(Debug, Clone, Copy)]
pub struct Bump<T> {
    /// h (-).
    pub h: T,
    /// `π / (2 (1 - h))`: the sine's argument per unit of `1 - z`.
    pub k: T,
}

impl<T: Lane> Bump<T> {
    /// `ρ_h` for `h` in [0, 1).
    pub fn new(h: f64) -> Self {
        Self {
            h: T::of(h),
            k: T::of(std::f64::consts::FRAC_PI_2 / (1.0 - h)),
        }
    }
}

/// Everything [`flocking_control`] needs, converted to `T` and with the σ-norms of the
/// constant distances precomputed. Built once per episode; no allocation.
#[derive(Debug, Clone, Copy)]
pub struct FlockingParams<T> {
    /// ε (m^-2).
    pub epsilon: T,
    /// ρ_h of the α-interactions.
    pub bump_alpha: Bump<T>,
    /// ρ_h of the β-interactions.
    pub bump_beta: Bump<T>,
    /// `(a + b) / 2` and `(a - b) / 2` of φ.
    pub half_sum_ab: T,
    pub half_diff_ab: T,
    /// `c = |a - b| / sqrt(4 a b)`, so that φ(0) = 0.
    pub c: T,
    /// The lattice spacing d, range r and obstacle range d' (m).
    pub d: T,
    pub r: T,
    pub d_prime: T,
    /// `r_α = ||r||_σ`, `d_α = ||d||_σ`, `d_β = ||d'||_σ` (σ-units).
    pub r_alpha: T,
    pub d_alpha: T,
    pub d_beta: T,
    /// The gains c1α, c2α, c1β, c2β, c1γ, c2γ.
    pub c1_alpha: T,
    pub c2_alpha: T,
    pub c1_beta: T,
    pub c2_beta: T,
    pub c1_gamma: T,
    pub c2_gamma: T,
}

impl<T: Lane> FlockingParams<T> {
    /// The parameters of `cfg` (validated) for the lattice spacing `d` (m, > 0): the distance
    /// every UAV keeps to its neighbours, the formation's spacing (the caller's choice).
    pub fn new(cfg: &FlockingConfig, d: f64) -> Self {
        let eps = cfg.epsilon;
        let r = cfg.ratio * d;
        let d_prime = cfg.d_beta_ratio * d;
        Self {
            epsilon: T::of(eps),
            bump_alpha: Bump::new(cfg.h_alpha),
            bump_beta: Bump::new(cfg.h_beta),
            half_sum_ab: T::of(0.5 * (cfg.a + cfg.b)),
            half_diff_ab: T::of(0.5 * (cfg.a - cfg.b)),
            c: T::of((cfg.a - cfg.b).abs() / (4.0 * cfg.a * cfg.b).sqrt()),
            d: T::of(d),
            r: T::of(r),
            d_prime: T::of(d_prime),
            r_alpha: T::of(sigma_norm_f64(eps, r)),
            d_alpha: T::of(sigma_norm_f64(eps, d)),
            d_beta: T::of(sigma_norm_f64(eps, d_prime)),
            c1_alpha: T::of(cfg.c1_alpha),
            c2_alpha: T::of(cfg.c2_alpha),
            c1_beta: T::of(cfg.c1_beta),
            c2_beta: T::of(cfg.c2_beta),
            c1_gamma: T::of(cfg.c1_gamma),
            c2_gamma: T::of(cfg.c2_gamma),
        }
    }
}

impl<T: Lane> FlockingParams<T> {
    /// The parameters as [`with_spacing`] stored them in the law's parameters (per lane, for
    /// lanes).
    #[inline(always)]
    pub fn of(p: &Params<T>) -> Self {
        Self {
            epsilon: p.fl_epsilon,
            bump_alpha: Bump {
                h: p.fl_h_alpha,
                k: p.fl_k_alpha,
            },
            bump_beta: Bump {
                h: p.fl_h_beta,
                k: p.fl_k_beta,
            },
            half_sum_ab: p.fl_half_sum_ab,
            half_diff_ab: p.fl_half_diff_ab,
            c: p.fl_c,
            d: p.fl_d,
            r: p.fl_r,
            d_prime: p.fl_d_prime,
            r_alpha: p.fl_r_alpha,
            d_alpha: p.fl_d_alpha,
            d_beta: p.fl_d_beta,
            c1_alpha: p.fl_c1_alpha,
            c2_alpha: p.fl_c2_alpha,
            c1_beta: p.fl_c1_beta,
            c2_beta: p.fl_c2_beta,
            c1_gamma: p.fl_c1_gamma,
            c2_gamma: p.fl_c2_gamma,
        }
    }

    /// Stores these in `p` (read back by [`FlockingParams::of`]).
    pub fn store(&self, p: &mut Params<T>) {
        p.fl_epsilon = self.epsilon;
        p.fl_h_alpha = self.bump_alpha.h;
        p.fl_k_alpha = self.bump_alpha.k;
        p.fl_h_beta = self.bump_beta.h;
        p.fl_k_beta = self.bump_beta.k;
        p.fl_half_sum_ab = self.half_sum_ab;
        p.fl_half_diff_ab = self.half_diff_ab;
        p.fl_c = self.c;
        p.fl_d = self.d;
        p.fl_r = self.r;
        p.fl_d_prime = self.d_prime;
        p.fl_r_alpha = self.r_alpha;
        p.fl_d_alpha = self.d_alpha;
        p.fl_d_beta = self.d_beta;
        p.fl_c1_alpha = self.c1_alpha;
        p.fl_c2_alpha = self.c2_alpha;
        p.fl_c1_beta = self.c1_beta;
        p.fl_c2_beta = self.c2_beta;
        p.fl_c1_gamma = self.c1_gamma;
        p.fl_c2_gamma = self.c2_gamma;
    }
}

/// `p` with the flocking law's parameters for `cfg` at the lattice spacing `d` (m): the
/// formation's spacing ([`crate::model::Formation::spacing`]).
pub fn with_spacing<T: Lane>(mut p: Params<T>, cfg: &FlockingConfig, d: f64) -> Params<T> {
    FlockingParams::<T>::new(cfg, d).store(&mut p);
    p
}

/// `||z||_σ` and `σ_ε(z)` together, sharing the root `sqrt(1 + ε ||z||²)`.
#[inline(always)]
fn sigma_pair<T: Lane>(eps: T, z: V2<T>) -> (T, V2<T>) {
    let s = z.norm2();
    let root = (T::one() + eps * s).sqrt();
    (s / (root + T::one()), V2::new(z.x / root, z.y / root))
}

/// The σ-norm `||z||_σ = (sqrt(1 + ε ||z||²) - 1) / ε`, written as
/// `||z||² / (sqrt(1 + ε ||z||²) + 1)` (the same number without the cancellation at small z).
/// Unlike `||z||` it is differentiable everywhere, at z = 0 too, which the paper's potentials
/// need.
#[inline(always)]
pub fn sigma_norm<T: Lane>(eps: T, z: V2<T>) -> T {
    sigma_pair(eps, z).0
}

/// The gradient of the σ-norm, `σ_ε(z) = z / sqrt(1 + ε ||z||²) = z / (1 + ε ||z||_σ)`;
/// `n_ij = σ_ε(q_j - q_i)` is the direction of the α-interaction.
#[inline(always)]
pub fn sigma_grad<T: Lane>(eps: T, z: V2<T>) -> V2<T> {
    sigma_pair(eps, z).1
}

/// `σ_1(z) = z / sqrt(1 + z²)` (the σ_ε of ε = 1 on a number): a smooth sign-like sigmoid.
#[inline(always)]
pub fn sigma_1<T: Lane>(z: T) -> T {
    z / (T::one() + z * z).sqrt()
}

/// `σ_1(z) = z / sqrt(1 + ||z||²)` on a vector (the γ-agent's saturated position error).
#[inline(always)]
pub fn sigma_1_vec<T: Lane>(z: V2<T>) -> V2<T> {
    let root = (T::one() + z.norm2()).sqrt();
    V2::new(z.x / root, z.y / root)
}

/// `sin x` for `x` in [0, π/2]: the Taylor polynomial through `x^23` (truncation below 2e-18,
/// under an f64 ulp of the result), evaluated by Horner in `x²`.
#[inline(always)]
pub fn sin_quarter_turn<T: Lane>(x: T) -> T {
    const C: [f64; 11] = SIN_QUARTER_TURN;
    let x2 = x * x;
    let mut p = T::of(C[0]);
    for &c in &C[1..] {
        p = p * x2 + T::of(c);
    }
    x + x * x2 * p
}

/// The coefficients of [`sin_quarter_turn`], `(-1)^k / (2k + 1)!` for k = 11 down to 1 (the
/// kernel's `SIN_QUARTER`).
pub const SIN_QUARTER_TURN: [f64; 11] = [
    -1.0 / 25_852_016_738_884_976_640_000.0,
    1.0 / 51_090_942_171_709_440_000.0,
    -1.0 / 121_645_100_408_832_000.0,
    1.0 / 355_687_428_096_000.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 39_916_800.0,
    1.0 / 362_880.0,
    -1.0 / 5_040.0,
    1.0 / 120.0,
    -1.0 / 6.0,
];

/// The bump function: `ρ_h(z) = 1` for `z < h`, `(1 + cos(π (z - h) / (1 - h))) / 2`
/// for `z` in [h, 1], 0 for `z >= 1`. It is C¹ and makes the interaction ranges finite
/// (smooth adjacency). Evaluated as `sin²(π (1 - z) / (2 (1 - h)))`, the same number (see the
/// module doc).
#[inline(always)]
pub fn bump<T: Lane>(b: &Bump<T>, z: T) -> T {
    let quarter = T::of(std::f64::consts::FRAC_PI_2);
    // Clamped to [0, π/2], where the polynomial holds; the ends are selected below anyway.
    let x = ((T::one() - z) * b.k).upper(T::zero()).lower(quarter);
    let s = sin_quarter_turn(x);
    let inside = T::select(z.greater_eq(T::one()), T::zero(), s * s);
    T::select(z.less(b.h), T::one(), inside)
}

/// The uneven sigmoid `φ(z) = ((a + b) σ_1(z + c) + (a - b)) / 2`, with
/// `c = |a - b| / sqrt(4 a b)` so that φ(0) = 0 (for 0 < a <= b): it runs from `-b` (short
/// range) to `a` (long range).
#[inline(always)]
pub fn phi<T: Lane>(fp: &FlockingParams<T>, z: T) -> T {
    fp.half_sum_ab * sigma_1(z + fp.c) + fp.half_diff_ab
}

/// The action function of the α-lattice, `φ_α(z) = ρ_h(z / r_α) φ(z - d_α)`, z the
/// σ-norm of the separation: negative (repulsive) inside d, zero at d, positive (attractive)
/// beyond, and zero from r on. It is the derivative of the pairwise potential
/// `ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds`, whose minimum is the lattice spacing.
#[inline(always)]
pub fn phi_alpha<T: Lane>(fp: &FlockingParams<T>, z: T) -> T {
    bump(&fp.bump_alpha, z / fp.r_alpha) * phi(fp, z - fp.d_alpha)
}

/// The spatial adjacency `a_ij = ρ_h(||q_j - q_i||_σ / r_α)`, z the σ-norm: 1 near,
/// 0 from r on (the graph is induced by the positions).
#[inline(always)]
pub fn adjacency<T: Lane>(fp: &FlockingParams<T>, z: T) -> T {
    bump(&fp.bump_alpha, z / fp.r_alpha)
}

/// The action function of the obstacles, `φ_β(z) = ρ_h(z / d_β) (σ_1(z - d_β) - 1)`,
/// z the σ-norm of the separation from the β-agent: never positive (repulsion only), bounded
/// by 2, and zero from `d'` on.
#[inline(always)]
pub fn phi_beta<T: Lane>(fp: &FlockingParams<T>, z: T) -> T {
    bump(&fp.bump_beta, z / fp.d_beta) * (sigma_1(z - fp.d_beta) - T::one())
}

/// The β-adjacency `b_ik = ρ_h(||q̂_ik - q_i||_σ / d_β)`.
#[inline(always)]
pub fn obstacle_adjacency<T: Lane>(fp: &FlockingParams<T>, z: T) -> T {
    bump(&fp.bump_beta, z / fp.d_beta)
}

/// The β-agent `(q̂, p̂)` of a UAV at `q` with velocity `p` for a disc obstacle of centre `y`
/// and radius `radius` (m) (the paper's spherical obstacle, a disc in 2-D): with
/// `μ = R / ||q - y||`, `a = (q - y) / ||q - y||` and `P = I - a aᵀ`,
/// `q̂ = μ q + (1 - μ) y` (computed as `y + μ (q - y)`, the same point) is the boundary point
/// nearest `q`, and `p̂ = μ P p` is the UAV's velocity projected on the boundary's tangent and
/// scaled to the boundary's radius. Defined outside the obstacle (the paper's setting); at the
/// centre itself the direction is undefined and the result is not finite.
#[inline(always)]
pub fn beta_agent<T: Lane>(q: V2<T>, p: V2<T>, y: V2<T>, radius: T) -> (V2<T>, V2<T>) {
    let rel = q - y;
    let dist = rel.norm();
    let mu = radius / dist;
    let a = V2::new(rel.x / dist, rel.y / dist);
    let q_hat = y + rel.scale(mu);
    let p_hat = (p - a.scale(a.dot(p))).scale(mu);
    (q_hat, p_hat)
}

/// The γ-agent's navigational feedback `f_γ = -c1γ σ_1(q - q_r) - c2γ (p - p_r)`:
/// a pull toward the reference position that saturates at c1γ (so a far reference does not
/// swamp the lattice) and a damping toward the reference velocity.
#[inline(always)]
pub fn gamma_term<T: Lane>(
    fp: &FlockingParams<T>,
    q: V2<T>,
    p: V2<T>,
    q_r: V2<T>,
    p_r: V2<T>,
) -> V2<T> {
    -(sigma_1_vec(q - q_r).scale(fp.c1_gamma)) - (p - p_r).scale(fp.c2_gamma)
}

/// u_i (m/s^2) of UAV `i` (Algorithm 3; see the module doc): positions `x` (m) and velocities
/// `v` (m/s) of every UAV, the disc obstacles as (centre (m), radius (m)) in list order, and the
/// γ-agent `(q_r, p_r)` (m, m/s). Every other UAV is a candidate α-neighbour; the bump makes the
/// terms of those at `r` or beyond exactly zero, so the neighbour graph is the spatially induced
/// one of the paper. Which reference a UAV follows (a common flock target, its formation slot)
/// is the caller's choice.
#[inline(always)]
pub fn flocking_control<T: Lane>(
    fp: &FlockingParams<T>,
    i: usize,
    x: &[V2<T>],
    v: &[V2<T>],
    obstacles: impl Iterator<Item = (V2<T>, T)>,
    q_r: V2<T>,
    p_r: V2<T>,
) -> V2<T> {
    let (qi, pi) = (x[i], v[i]);
    // α: Σ_j φ_α(||q_j - q_i||_σ) n_ij and Σ_j a_ij (p_j - p_i); φ_α's bump is a_ij.
    let mut grad_a = V2::zero();
    let mut cons_a = V2::zero();
    for j in 0..x.len() {
        if j == i {
            continue;
        }
        let (z, n) = sigma_pair(fp.epsilon, x[j] - qi);
        let far = z.greater_eq(fp.r_alpha);
        if far.all() {
            continue;
        }
        let a_ij = adjacency(fp, z);
        let phi_a = a_ij * phi(fp, z - fp.d_alpha);
        grad_a += V2::select(far, V2::zero(), n.scale(phi_a));
        cons_a += V2::select(far, V2::zero(), (v[j] - pi).scale(a_ij));
    }
    // β: Σ_k φ_β(||q̂_k - q_i||_σ) n̂_ik and Σ_k b_ik (p̂_k - p_i).
    let mut grad_b = V2::zero();
    let mut cons_b = V2::zero();
    for (y, radius) in obstacles {
        let (q_hat, p_hat) = beta_agent(qi, pi, y, radius);
        let (z, n) = sigma_pair(fp.epsilon, q_hat - qi);
        // Not within the range, NaN included: an obstacle at infinity (a missed detection,
        // `sim::disturb`) is no β-agent.
        let far = !z.less(fp.d_beta);
        if far.all() {
            continue;
        }
        let b_ik = obstacle_adjacency(fp, z);
        let phi_b = b_ik * (sigma_1(z - fp.d_beta) - T::one());
        grad_b += V2::select(far, V2::zero(), n.scale(phi_b));
        cons_b += V2::select(far, V2::zero(), (p_hat - pi).scale(b_ik));
    }
    let u_alpha = grad_a.scale(fp.c1_alpha) + cons_a.scale(fp.c2_alpha);
    let u_beta = grad_b.scale(fp.c1_beta) + cons_b.scale(fp.c2_beta);
    u_alpha + u_beta + gamma_term(fp, qi, pi, q_r, p_r)
}

/// Olfati-Saber's flocking (`[controller] kind = "flocking"`, docs/controllers.md): the
/// lattice spacing is the formation's ([`crate::model::Formation::spacing`]), each UAV's
/// γ-agent is its target at rest (`q_r = x_g,i`, `p_r = 0`), the β-agents are the obstacles it
/// senses. Mode `apf` where some obstacle is within the β range d' of the UAV, `free` elsewhere.
#[derive(Debug, Clone, Copy, Default)]
pub struct Flocking;

impl<T: Lane> Controller<T> for Flocking {
    #[inline(always)]
    fn control<D: Distances<T>>(
        &self,
        s: &View<'_, T, D>,
        m: &mut Memory<T>,
        entered: impl FnOnce(T::Mask),
    ) -> V2<T> {
        let p = s.p;
        let fp = FlockingParams::of(p);
        let xi = s.x[s.i];
        let mut near = T::Mask::splat(false);
        for ob in s.obstacles {
            let reach = ob.radius + fp.d_prime;
            near = near | (xi - ob.center).norm2().less(reach * reach);
        }
        m.mode.set(near, Mode::Apf);
        m.mode.set(!near, Mode::Free);
        entered(T::Mask::splat(false));
        let u = flocking_control(
            &fp,
            s.i,
            s.x,
            s.v,
            s.obstacles.iter().map(|o| (o.center, o.radius)),
            s.f.targets[s.i],
            V2::zero(),
        );
        limit_command(p, u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::lane::{F32s, Kernels, Portable};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The paper's lattice spacing (m).
    const D: f64 = 7.0;

    fn params(cfg: &FlockingConfig) -> FlockingParams<f64> {
        cfg.validate().unwrap();
        FlockingParams::new(cfg, D)
    }

    /// Even and uneven sigmoids: a = b (c = 0) and a < b.
    fn configs() -> [FlockingConfig; 2] {
        let uneven = FlockingConfig {
            a: 2.0,
            b: 5.0,
            ..FlockingConfig::default()
        };
        [FlockingConfig::default(), uneven]
    }

    #[test]
    fn phi_alpha_vanishes_at_the_spacing_and_changes_sign_there() {
        for cfg in configs() {
            let fp = params(&cfg);
            assert!(phi(&fp, 0.0).abs() < 1e-14, "φ(0) = {}", phi(&fp, 0.0));
            assert!(phi_alpha(&fp, fp.d_alpha).abs() < 1e-14);
            for k in 1..50 {
                let t = k as f64 / 50.0;
                // Repulsion between 0 and d, attraction between d and r.
                let inside = phi_alpha(&fp, t * fp.d_alpha);
                let outside = phi_alpha(&fp, fp.d_alpha + t * (fp.r_alpha - fp.d_alpha));
                assert!(inside < 0.0, "φ_α({t} d_α) = {inside}");
                assert!(outside > 0.0, "φ_α at {t} of (d_α, r_α): {outside}");
            }
            // Bounded by the sigmoid's ends -b and a.
            assert!(phi_alpha(&fp, 0.0) > -cfg.b && phi_alpha(&fp, 0.0) < -0.5 * cfg.b);
            assert!(phi(&fp, 1e6) < cfg.a && phi(&fp, 1e6) > 0.99 * cfg.a);
            assert!(phi(&fp, -1e6) > -cfg.b && phi(&fp, -1e6) < -0.99 * cfg.b);
        }
    }

    #[test]
    fn phi_alpha_and_the_adjacency_vanish_from_the_range_on() {
        let fp = params(&FlockingConfig::default());
        for z in [fp.r_alpha, fp.r_alpha * 1.0001, 2.0 * fp.r_alpha, 1e6] {
            assert_eq!(phi_alpha(&fp, z), 0.0, "z = {z}");
            assert_eq!(adjacency(&fp, z), 0.0, "z = {z}");
        }
        let below = fp.r_alpha * 0.999;
        assert!(phi_alpha(&fp, below) > 0.0 && adjacency(&fp, below) > 0.0);
        assert_eq!(adjacency(&fp, 0.0), 1.0);
        // The same in metres: a pair exactly r apart adds nothing to u.
        let x = [V2::new(0.0, 0.0), V2::new(fp.r, 0.0)];
        let v = [V2::new(0.0, 0.0), V2::new(1.0, -2.0)];
        let none = std::iter::empty();
        let u = flocking_control(&fp, 0, &x, &v, none, x[0], v[0]);
        assert_eq!(u, V2::zero());
    }

    #[test]
    fn bump_is_one_below_h_continuous_at_h_and_zero_from_one_on() {
        for h in [0.0, 0.2, 0.5, 0.9] {
            let b = Bump::<f64>::new(h);
            for k in 0..100 {
                let z = h * k as f64 / 100.0;
                assert_eq!(bump(&b, z), 1.0, "h = {h}, z = {z}");
            }
            assert!(
                (bump(&b, h) - 1.0).abs() < 1e-15,
                "h = {h}: {}",
                bump(&b, h)
            );
            assert!((bump(&b, h + 1e-9) - 1.0).abs() < 1e-12);
            for z in [1.0, 1.0 + 1e-12, 3.0, 1e300] {
                assert_eq!(bump(&b, z), 0.0, "h = {h}, z = {z}");
            }
            assert!(bump(&b, 1.0 - 1e-6) > 0.0 && bump(&b, 1.0 - 1e-6) < 1e-9);
            // The paper's cosine form, and decreasing on [h, 1].
            let mut last = 1.0;
            for k in 0..=1000 {
                let z = h + (1.0 - h) * k as f64 / 1000.0;
                let want = 0.5 * (1.0 + (std::f64::consts::PI * (z - h) / (1.0 - h)).cos());
                let got = bump(&b, z);
                assert!(
                    (got - want).abs() < 1e-15,
                    "h = {h}, z = {z}: {got} vs {want}"
                );
                assert!(got <= last);
                last = got;
            }
        }
        // The polynomial sine against std's, within two ulps of 1.
        for k in 0..=1000 {
            let x = std::f64::consts::FRAC_PI_2 * k as f64 / 1000.0;
            let e = (sin_quarter_turn(x) - x.sin()).abs();
            assert!(e <= 2.0 * f64::EPSILON, "x = {x}: off by {e:e}");
            let xf = x as f32;
            let e = (sin_quarter_turn(xf) - xf.sin()).abs();
            assert!(e <= 2.0 * f32::EPSILON, "x = {xf}: off by {e:e}");
        }
    }

    /// `ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds` by composite Simpson.
    fn psi_alpha(fp: &FlockingParams<f64>, z: f64) -> f64 {
        let n = 2000;
        let h = (z - fp.d_alpha) / n as f64;
        let mut sum = phi_alpha(fp, fp.d_alpha) + phi_alpha(fp, z);
        for k in 1..n {
            let w = if k % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * phi_alpha(fp, fp.d_alpha + k as f64 * h);
        }
        sum * h / 3.0
    }

    /// The lattice term of u_i is minus the gradient, in q_i, of the pairwise potentials
    /// `Σ_j ψ_α(||q_j - q_i||_σ)`: φ_α is the derivative of ψ_α in the σ-norm and n_ij carries
    /// the chain rule. Checked by central differences of the quadrature, at several pairs
    /// across the range (velocities and gains off but c1α = 1).
    #[test]
    fn the_lattice_term_is_minus_the_gradient_of_the_pair_potential() {
        for cfg in configs() {
            let cfg = FlockingConfig {
                c1_alpha: 1.0,
                c2_alpha: 0.0,
                c1_gamma: 0.0,
                c2_gamma: 0.0,
                ..cfg
            };
            let fp = params(&cfg);
            let others = [
                V2::new(3.0, 1.0),
                V2::new(-4.5, 3.0),
                V2::new(1.0, -7.5),
                V2::new(0.5, 0.8),
            ];
            let potential = |q: V2<f64>| -> f64 {
                others
                    .iter()
                    .map(|&o| psi_alpha(&fp, sigma_norm(fp.epsilon, o - q)))
                    .sum()
            };
            for qi in [V2::new(0.0, 0.0), V2::new(1.0, 2.0), V2::new(-2.0, -1.5)] {
                let mut x = vec![qi];
                x.extend_from_slice(&others);
                let v = vec![V2::zero(); x.len()];
                let u = flocking_control(&fp, 0, &x, &v, std::iter::empty(), qi, V2::zero());
                let h = 1e-5;
                let gx =
                    (potential(qi + V2::new(h, 0.0)) - potential(qi - V2::new(h, 0.0))) / (2.0 * h);
                let gy =
                    (potential(qi + V2::new(0.0, h)) - potential(qi - V2::new(0.0, h))) / (2.0 * h);
                let tol = 1e-6 * (1.0 + u.norm());
                assert!(
                    (u.x + gx).abs() < tol && (u.y + gy).abs() < tol,
                    "q_i = {qi:?}: u = {u:?}, -grad = ({}, {})",
                    -gx,
                    -gy
                );
            }
            // ψ_α has its minimum 0 at the spacing.
            for k in 1..40 {
                let z = fp.r_alpha * k as f64 / 40.0;
                if (z - fp.d_alpha).abs() > 1e-9 {
                    assert!(psi_alpha(&fp, z) > 0.0, "ψ_α({z})");
                }
            }
        }
    }

    #[test]
    fn sigma_grad_is_the_gradient_of_the_sigma_norm() {
        for eps in [0.1, 1.0, 0.01] {
            for z in [
                V2::new(0.0, 0.0),
                V2::new(0.3, -0.2),
                V2::new(3.0, 4.0),
                V2::new(-20.0, 7.0),
            ] {
                let g = sigma_grad(eps, z);
                let h = 1e-6;
                let gx = (sigma_norm(eps, z + V2::new(h, 0.0))
                    - sigma_norm(eps, z - V2::new(h, 0.0)))
                    / (2.0 * h);
                let gy = (sigma_norm(eps, z + V2::new(0.0, h))
                    - sigma_norm(eps, z - V2::new(0.0, h)))
                    / (2.0 * h);
                let tol = 1e-7 * (1.0 + g.norm());
                assert!((g.x - gx).abs() < tol && (g.y - gy).abs() < tol, "{z:?}");
                // And the σ-norm is the paper's form.
                let s = z.norm2();
                let paper = ((1.0 + eps * s).sqrt() - 1.0) / eps;
                assert!((sigma_norm(eps, z) - paper).abs() < 1e-12 * (1.0 + paper));
            }
        }
    }

    #[test]
    fn the_beta_agent_sits_on_the_boundary_and_moves_along_it() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200 {
            let y = V2::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
            let radius: f64 = rng.random_range(0.2..3.0);
            let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let dist = radius + rng.random_range(0.01..10.0);
            let q = y + V2::new(angle.cos(), angle.sin()).scale(dist);
            let p = V2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let (q_hat, p_hat) = beta_agent(q, p, y, radius);
            let a = (q - y).scale(1.0 / (q - y).norm());
            assert!(((q_hat - y).norm() - radius).abs() < 1e-12 * (1.0 + radius));
            // On the segment from the centre to the UAV: the nearest boundary point.
            assert!((q_hat - y).dot(a.perp()).abs() < 1e-12 * (1.0 + dist));
            assert!(((q - q_hat).norm() - (dist - radius)).abs() < 1e-12 * (1.0 + dist));
            // The paper's form of the point.
            let mu = radius / dist;
            let paper = q.scale(mu) + y.scale(1.0 - mu);
            assert!((q_hat - paper).norm() < 1e-12 * (1.0 + q.norm() + y.norm()));
            // Tangent, and the tangential velocity scaled by μ.
            assert!(p_hat.dot(a).abs() < 1e-12 * (1.0 + p.norm()));
            assert!((p_hat.dot(a.perp()) - mu * p.dot(a.perp())).abs() < 1e-12 * (1.0 + p.norm()));
        }
    }

    #[test]
    fn phi_beta_only_repels_and_ends_at_the_obstacle_range() {
        let fp = params(&FlockingConfig::default());
        for k in 0..100 {
            let z = fp.d_beta * k as f64 / 100.0;
            assert!(
                phi_beta(&fp, z) < 0.0 && phi_beta(&fp, z) >= -2.0,
                "z = {z}"
            );
        }
        for z in [fp.d_beta, 1.5 * fp.d_beta] {
            assert_eq!(phi_beta(&fp, z), 0.0);
            assert_eq!(obstacle_adjacency(&fp, z), 0.0);
        }
        // A UAV approaching an obstacle is pushed away from it and its approach is damped.
        let x = [V2::new(2.0, 0.0)];
        let v = [V2::new(-1.0, 0.0)];
        let obstacle = (V2::new(0.0, 0.0), 1.0);
        let fp = FlockingParams::new(
            &FlockingConfig {
                c1_gamma: 0.0,
                c2_gamma: 0.0,
                ..FlockingConfig::default()
            },
            D,
        );
        let u = flocking_control(&fp, 0, &x, &v, std::iter::once(obstacle), x[0], v[0]);
        assert!(u.x > 0.0 && u.y == 0.0, "{u:?}");
    }

    /// Flies `n` UAVs from random positions in a square of side `side` (m), at rest, with
    /// semi-implicit Euler (`v += u dt; x += v dt`, dt = 0.01 s) for `steps` steps; the
    /// γ-agent is at `q0 + p_r t`. Returns the final state and the least clearance
    /// `||q_i - y|| - R` over every obstacle, UAV and step.
    #[allow(clippy::too_many_arguments)]
    fn fly(
        cfg: &FlockingConfig,
        d: f64,
        n: usize,
        seed: u64,
        side: f64,
        steps: usize,
        obstacles: &[(V2<f64>, f64)],
        q0: V2<f64>,
        p_r: V2<f64>,
    ) -> (Vec<V2<f64>>, Vec<V2<f64>>, f64) {
        let fp = FlockingParams::<f64>::new(cfg, d);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut x: Vec<V2<f64>> = (0..n)
            .map(|_| V2::new(rng.random_range(0.0..side), rng.random_range(0.0..side)))
            .collect();
        let mut v = vec![V2::zero(); n];
        let mut u = vec![V2::zero(); n];
        let dt = 0.01;
        let mut clearance = f64::INFINITY;
        for step in 0..steps {
            let q_r = q0 + p_r.scale(step as f64 * dt);
            for (i, ui) in u.iter_mut().enumerate() {
                *ui = flocking_control(&fp, i, &x, &v, obstacles.iter().copied(), q_r, p_r);
            }
            for i in 0..n {
                v[i] += u[i].scale(dt);
                x[i] += v[i].scale(dt);
                for &(y, radius) in obstacles {
                    clearance = clearance.min((x[i] - y).norm() - radius);
                }
            }
        }
        (x, v, clearance)
    }

    /// Mean `| ||q_j - q_i|| - d |` over the pairs closer than r, and the least distance.
    fn lattice_error(x: &[V2<f64>], d: f64, r: f64) -> (f64, f64, usize) {
        let (mut sum, mut pairs, mut least) = (0.0, 0, f64::INFINITY);
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let dist = (x[j] - x[i]).norm();
                least = least.min(dist);
                if dist < r {
                    sum += (dist - d).abs();
                    pairs += 1;
                }
            }
        }
        (sum / pairs as f64, least, pairs)
    }

    #[test]
    fn a_flock_settles_into_a_quasi_lattice_about_a_fixed_gamma_agent() {
        let cfg = FlockingConfig::default();
        for (d, n, seed) in [(D, 6, 1), (D, 7, 2), (D, 8, 3), (1.0, 7, 4), (1.0, 8, 5)] {
            // Starts in a square of about three spacings, at rest; the γ-agent in its middle.
            let side = 3.0 * d;
            let centre = V2::new(0.5 * side, 0.5 * side);
            let (x, v, _) = fly(&cfg, d, n, seed, side, 5000, &[], centre, V2::zero());
            let (err, least, pairs) = lattice_error(&x, d, cfg.ratio * d);
            eprintln!("d = {d}, n = {n}: mean |dist - d| = {err:.4} m, closest {least:.3} m, {pairs} pairs");
            assert!(
                pairs >= n - 1,
                "d = {d}, n = {n}: only {pairs} neighbour pairs"
            );
            assert!(err < 0.1 * d, "d = {d}, n = {n}: mean |dist - d| = {err}");
            assert!(least > 0.8 * d, "d = {d}, n = {n}: closest pair {least}");
            let speed = v.iter().map(|p| p.norm()).fold(0.0, f64::max);
            assert!(speed < 0.2, "d = {d}, n = {n}: still moving at {speed} m/s");
        }
    }

    #[test]
    fn a_flock_led_past_a_disc_obstacle_keeps_out_of_it() {
        let cfg = FlockingConfig::default();
        for (d, seed) in [(D, 4), (D, 5), (D, 6), (1.0, 7), (1.0, 8)] {
            // In units of d / 7 (the paper's scene at d = 7 m): seven UAVs start at rest in a
            // square of side 20, the γ-agent runs from (10, 10) along +x at 1 m/s, straight
            // through a disc of radius 4 centred on its path 40 ahead; it ends 80 past it.
            let unit = d / 7.0;
            let obstacle = (V2::new(50.0 * unit, 10.0 * unit), 4.0 * unit);
            let steps = (100.0 * (120.0 * unit)).round() as usize;
            let (x, _, clearance) = fly(
                &cfg,
                d,
                7,
                seed,
                20.0 * unit,
                steps,
                &[obstacle],
                V2::new(10.0 * unit, 10.0 * unit),
                V2::new(1.0, 0.0),
            );
            let behind = x.iter().filter(|q| q.x < obstacle.0.x).count();
            let (err, least, _) = lattice_error(&x, d, cfg.ratio * d);
            eprintln!(
                "d = {d}, seed {seed}: least clearance {clearance:.3} m, {behind} behind, \
                 then mean |dist - d| = {err:.4} m, closest {least:.3} m"
            );
            assert!(
                clearance > 0.0,
                "d = {d}, seed {seed}: entered the obstacle ({clearance} m)"
            );
            // The flock got past it and closed up into a lattice again.
            assert!(behind == 0, "d = {d}, seed {seed}: {behind} UAVs held up");
            assert!(
                err < 0.1 * d && least > 0.8 * d,
                "d = {d}, seed {seed}: no lattice after"
            );
        }
    }

    /// A point uniform in `[0, s)²`.
    fn point(rng: &mut ChaCha8Rng, s: f32) -> V2<f32> {
        V2::new(rng.random_range(0.0..s), rng.random_range(0.0..s))
    }

    /// Lane `l` of a packed vector.
    fn lane<const W: usize, K: Kernels>(p: V2<F32s<W, K>>, l: usize) -> V2<f32> {
        V2::new(p.x.0[l], p.y.0[l])
    }

    /// Packs one vector per lane.
    fn pack<const W: usize, K: Kernels>(f: impl Fn(usize) -> V2<f32>) -> V2<F32s<W, K>> {
        V2::new(
            F32s::new(std::array::from_fn(|l| f(l).x)),
            F32s::new(std::array::from_fn(|l| f(l).y)),
        )
    }

    /// `flocking_control` on `W` lanes of f32, each lane its own random flock, obstacles and
    /// γ-agent (some lanes crowded, some spread so far that no pair interacts, some trials with
    /// every lane spread), against the scalar f32 law on each lane, bit for bit.
    fn lanes_give_the_scalar_control<K: Kernels, const W: usize>() {
        let cfg = FlockingConfig {
            a: 3.0,
            b: 5.0,
            ..FlockingConfig::default()
        };
        let d = 2.0;
        let fpl = FlockingParams::<F32s<W, K>>::new(&cfg, d);
        let fps = FlockingParams::<f32>::new(&cfg, d);
        let mut rng = ChaCha8Rng::seed_from_u64(17 + W as u64);
        let (n, n_obs) = (6, 3);
        let mut interacting = 0;
        for trial in 0..300 {
            let spreads: [f32; 4] = [1.5, 4.0, 10.0, 400.0];
            let side: Vec<f32> = (0..W)
                .map(|_| {
                    if trial % 5 == 0 {
                        400.0
                    } else {
                        spreads[rng.random_range(0..4)]
                    }
                })
                .collect();
            let xs: Vec<Vec<V2<f32>>> = side
                .iter()
                .map(|&s| (0..n).map(|_| point(&mut rng, s)).collect())
                .collect();
            let vs: Vec<Vec<V2<f32>>> = (0..W)
                .map(|_| {
                    (0..n)
                        .map(|_| point(&mut rng, 4.0) - V2::new(2.0, 2.0))
                        .collect()
                })
                .collect();
            let obs: Vec<Vec<(V2<f32>, f32)>> = side
                .iter()
                .map(|&s| {
                    (0..n_obs)
                        .map(|_| (point(&mut rng, s), rng.random_range(0.1f32..1.5)))
                        .collect()
                })
                .collect();
            let qr: Vec<V2<f32>> = side.iter().map(|&s| point(&mut rng, s)).collect();
            let pr: Vec<V2<f32>> = (0..W).map(|_| point(&mut rng, 2.0)).collect();
            let x: Vec<V2<F32s<W, K>>> = (0..n).map(|j| pack(|l| xs[l][j])).collect();
            let v: Vec<V2<F32s<W, K>>> = (0..n).map(|j| pack(|l| vs[l][j])).collect();
            let ob: Vec<(V2<F32s<W, K>>, F32s<W, K>)> = (0..n_obs)
                .map(|k| {
                    (
                        pack(|l| obs[l][k].0),
                        F32s::new(std::array::from_fn(|l| obs[l][k].1)),
                    )
                })
                .collect();
            let (q_r, p_r) = (pack(|l| qr[l]), pack(|l| pr[l]));
            for i in 0..n {
                let packed = flocking_control(&fpl, i, &x, &v, ob.iter().copied(), q_r, p_r);
                for l in 0..W {
                    let scalar = flocking_control(
                        &fps,
                        i,
                        &xs[l],
                        &vs[l],
                        obs[l].iter().copied(),
                        qr[l],
                        pr[l],
                    );
                    let got = lane(packed, l);
                    assert!(
                        got.x.to_bits() == scalar.x.to_bits()
                            && got.y.to_bits() == scalar.y.to_bits(),
                        "W = {W}, trial {trial}, UAV {i}, lane {l}: {got:?} vs {scalar:?}"
                    );
                    assert!(scalar.x.is_finite() && scalar.y.is_finite());
                    let near =
                        (0..n).any(|j| j != i && (xs[l][j] - xs[l][i]).norm() < 1.2 * d as f32);
                    interacting += near as usize;
                }
            }
        }
        // The draws exercised the interacting branches, not only the skips.
        assert!(interacting > 1000, "{interacting}");
    }

    #[test]
    fn lanes_give_each_lane_the_scalar_f32_control() {
        lanes_give_the_scalar_control::<Portable, 4>();
        lanes_give_the_scalar_control::<Portable, 8>();
        lanes_give_the_scalar_control::<Portable, 16>();
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            use crate::real::lane::Avx2;
            lanes_give_the_scalar_control::<Avx2, 8>();
            lanes_give_the_scalar_control::<Avx2, 16>();
        }
    }

    #[test]
    fn the_settings_read_from_a_scenario_table_and_validate() {
        let cfg: FlockingConfig = toml::from_str("c1_alpha = 3.0\nh_beta = 0.8").unwrap();
        assert_eq!(cfg.c1_alpha, 3.0);
        assert_eq!(cfg.h_beta, 0.8);
        assert_eq!(cfg.epsilon, FlockingConfig::default().epsilon);
        assert!(toml::from_str::<FlockingConfig>("d = 7.0").is_err());
        let text = toml::to_string(&FlockingConfig::default()).unwrap();
        assert_eq!(
            toml::from_str::<FlockingConfig>(&text).unwrap(),
            FlockingConfig::default()
        );
        let d = FlockingConfig::default();
        assert!(d.validate().is_ok());
        assert!((d.c2_alpha - 2.0 * d.c1_alpha.sqrt()).abs() < 1e-12);
        assert!((d.c2_beta - 2.0 * d.c1_beta.sqrt()).abs() < 1e-12);
        assert!((d.c2_gamma - 2.0 * d.c1_gamma.sqrt()).abs() < 1e-12);
        let bad = [
            ("a", FlockingConfig { a: 6.0, ..d }),
            ("a", FlockingConfig { a: 0.0, ..d }),
            ("epsilon", FlockingConfig { epsilon: 0.0, ..d }),
            ("h_alpha", FlockingConfig { h_alpha: 1.0, ..d }),
            ("h_beta", FlockingConfig { h_beta: -0.1, ..d }),
            ("ratio", FlockingConfig { ratio: 1.0, ..d }),
            (
                "d_beta_ratio",
                FlockingConfig {
                    d_beta_ratio: 0.0,
                    ..d
                },
            ),
            (
                "c2_gamma",
                FlockingConfig {
                    c2_gamma: f64::NAN,
                    ..d
                },
            ),
            ("c1_beta", FlockingConfig { c1_beta: -1.0, ..d }),
            (
                "b",
                FlockingConfig {
                    a: 1.0,
                    b: 1e7,
                    ..d
                },
            ),
        ];
        for (key, cfg) in bad {
            assert_eq!(
                cfg.validate().unwrap_err().field,
                format!("flocking.{key}"),
                "{cfg:?}"
            );
        }
    }
}
