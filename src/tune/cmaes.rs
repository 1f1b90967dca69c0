//! The standard (mu/mu_w, lambda)-CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial",
//! 2016, default strategy parameters of its Table 1), in ask/tell form so that a whole
//! generation is evaluated by one call of the tuner's evaluator. It only needs the generation's
//! ranking (best first), not fitness values, so the sweep's ranking rule (success rate, then
//! mean Reward) drives it directly.
//!
//! Deterministic: the normal draws come from a ChaCha stream of the seed (Box-Muller), the
//! eigen-decomposition from nalgebra, both the same on every run of one build.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// CMA-ES state.
#[derive(Debug, Clone)]
pub struct Cmaes {
    n: usize,
    lambda: usize,
    mu: usize,
    /// Recombination weights of the mu best (positive, sum 1).
    w: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    pub mean: DVector<f64>,
    pub sigma: f64,
    pc: DVector<f64>,
    ps: DVector<f64>,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    /// Generations told.
    pub generation: u64,
    rng: ChaCha8Rng,
    /// The standard-normal vectors of the last `ask`.
    z: Vec<DVector<f64>>,
}

/// The default population size 4 + floor(3 ln n).
pub fn default_lambda(n: usize) -> usize {
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

impl Cmaes {
    /// Search in `n` dimensions from `mean` with step size `sigma`, `lambda` >= 2 offspring
    /// per generation, normal draws from `rng`.
    pub fn new(mean: &[f64], sigma: f64, lambda: usize, rng: ChaCha8Rng) -> Self {
        let n = mean.len();
        let lambda = lambda.max(2);
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let w: Vec<f64> = raw.iter().map(|x| x / sum).collect();
        let mueff = 1.0 / w.iter().map(|x| x * x).sum::<f64>();
        let nf = n as f64;
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Self {
            n,
            lambda,
            mu,
            w,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            mean: DVector::from_column_slice(mean),
            sigma,
            pc: DVector::zeros(n),
            ps: DVector::zeros(n),
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            generation: 0,
            rng,
            z: Vec::new(),
        }
    }

    pub fn lambda(&self) -> usize {
        self.lambda
    }

    fn normal(&mut self) -> f64 {
        // Box-Muller; 1 - u keeps the logarithm finite.
        let u: f64 = 1.0 - self.rng.random::<f64>();
        let v: f64 = self.rng.random::<f64>();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// The next generation: `lambda` points `m + sigma B D z`.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        self.z = (0..self.lambda)
            .map(|_| DVector::from_iterator(self.n, (0..self.n).map(|_| self.normal())))
            .collect();
        self.z
            .iter()
            .map(|z| {
                let y = &self.b * z.component_mul(&self.d);
                (&self.mean + y * self.sigma).iter().copied().collect()
            })
            .collect()
    }

    /// Updates from the points `xs` the caller evaluated for the last `ask` (possibly repaired
    /// into the box) and their order, best first (`order[0]` is the index of the best).
    pub fn tell(&mut self, xs: &[Vec<f64>], order: &[usize]) {
        let n = self.n;
        let old = self.mean.clone();
        let ys: Vec<DVector<f64>> = order[..self.mu]
            .iter()
            .map(|&k| (DVector::from_column_slice(&xs[k]) - &old) / self.sigma)
            .collect();
        let mut yw = DVector::zeros(n);
        for (wi, y) in self.w.iter().zip(&ys) {
            yw += y * *wi;
        }
        self.mean = &old + &yw * self.sigma;
        // C^(-1/2) = B D^-1 B^T.
        let dinv = DMatrix::from_diagonal(&self.d.map(|x| 1.0 / x));
        let c_inv_sqrt = &self.b * dinv * self.b.transpose();
        self.ps = &self.ps * (1.0 - self.cs)
            + &c_inv_sqrt * &yw * (self.cs * (2.0 - self.cs) * self.mueff).sqrt();
        let gen = (self.generation + 1) as f64;
        let ps_norm = self.ps.norm();
        let hsig = ps_norm / (1.0 - (1.0 - self.cs).powf(2.0 * gen)).sqrt() / self.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        let hs = if hsig { 1.0 } else { 0.0 };
        self.pc = &self.pc * (1.0 - self.cc)
            + &yw * (hs * (self.cc * (2.0 - self.cc) * self.mueff).sqrt());
        let mut rank_mu = DMatrix::zeros(n, n);
        for (wi, y) in self.w.iter().zip(&ys) {
            rank_mu += y * y.transpose() * *wi;
        }
        let delta = (1.0 - hs) * self.cc * (2.0 - self.cc);
        self.c = &self.c * (1.0 - self.c1 - self.cmu + self.c1 * delta)
            + &self.pc * self.pc.transpose() * self.c1
            + rank_mu * self.cmu;
        self.sigma *= ((self.cs / self.damps) * (ps_norm / self.chi_n - 1.0)).exp();
        // Keep C symmetric against rounding, then refresh B and D.
        let c = (&self.c + self.c.transpose()) * 0.5;
        self.c = c;
        let eig = SymmetricEigen::new(self.c.clone());
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(|x| x.max(1e-300).sqrt());
        self.generation += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn run(seed: u64) -> (Vec<f64>, f64) {
        // A rotated, ill-conditioned quadratic with its optimum at (0.3, 0.7, 0.2).
        let opt = [0.3, 0.7, 0.2];
        let f = |x: &[f64]| {
            let d: Vec<f64> = x.iter().zip(&opt).map(|(a, b)| a - b).collect();
            (d[0] + d[1]).powi(2) + 30.0 * (d[0] - d[1]).powi(2) + 5.0 * d[2].powi(2)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(9);
        let mut es = Cmaes::new(&[0.5, 0.5, 0.5], 0.3, default_lambda(3), rng);
        for _ in 0..150 {
            let xs = es.ask();
            let fx: Vec<f64> = xs.iter().map(|x| f(x)).collect();
            let mut order: Vec<usize> = (0..xs.len()).collect();
            order.sort_by(|&a, &b| fx[a].total_cmp(&fx[b]));
            es.tell(&xs, &order);
        }
        (es.mean.iter().copied().collect(), es.sigma)
    }

    #[test]
    fn converges_on_a_quadratic_and_repeats_by_seed() {
        let (m, sigma) = run(1);
        for (a, b) in m.iter().zip([0.3, 0.7, 0.2]) {
            assert!((a - b).abs() < 1e-4, "{m:?}");
        }
        assert!(sigma < 1e-3);
        assert_eq!(run(1).0, m);
        assert_ne!(run(2).0, m);
    }
}
