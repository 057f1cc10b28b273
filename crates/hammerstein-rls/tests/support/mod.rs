//! Test support: the Hammerstein plants of chapter 5 (copied from
//! `scenarios/chapter5.toml`, not read at run time), a seeded random source
//! and the multi-level excitation.
#![allow(dead_code)] // each test binary uses a different part

/// SplitMix64: small, seeded, reproducible.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^ (z >> 31)
    }
    /// Uniform on [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform integer in [lo, hi].
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The static nonlinearities of chapter 5 (u is the actuator output).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Nonlinearity {
    LogA,
    ExpB,
    SquareC,
    Cubic,
}

impl Nonlinearity {
    pub fn eval(self, u: f64) -> f64 {
        match self {
            Nonlinearity::LogA => (30.0 * u + 1.0).ln() / 3.43,
            Nonlinearity::ExpB => u * (0.9 * u).exp(),
            Nonlinearity::SquareC => u * u + 0.5 * u,
            Nonlinearity::Cubic => u * u * u + 0.5 * u,
        }
    }
}

/// A chapter 5 plant with the seed's identified values, as in chapter5.toml.
pub struct Scenario {
    pub name: &'static str,
    pub nonlinearity: Nonlinearity,
    pub tau: f64,
    pub seed_a: [f64; 1],
    pub seed_b: [f64; 2],
    pub seed_d: [f64; 6],
}

pub const SAMPLE_TIME: f64 = 1.0;
pub const DELAY: usize = 10;

pub const SCENARIOS: [Scenario; 3] = [
    Scenario {
        name: "system_a",
        nonlinearity: Nonlinearity::LogA,
        tau: 120.0,
        seed_a: [0.992],
        seed_b: [0.0040, 0.0040],
        seed_d: [0.358, 0.7050, 0.7003, 1.3024, 1.0936, 1.2436],
    },
    Scenario {
        name: "system_b",
        nonlinearity: Nonlinearity::ExpB,
        tau: 50.0,
        seed_a: [0.9803],
        seed_b: [0.0099, 0.0099],
        seed_d: [0.0014, 0.3922, 0.7717, 0.5076, 0.3576, 0.5076],
    },
    Scenario {
        name: "system_c",
        nonlinearity: Nonlinearity::SquareC,
        tau: 60.0,
        seed_a: [0.9835],
        seed_b: [0.0083, 0.0083],
        seed_d: [0.0022, 0.2433, 0.4914, 0.8299, 0.4551, 0.6051],
    },
];

/// Multi-level random input: levels uniform on [0, 1], each held for a
/// uniform random 20–100 samples.
pub fn multilevel(n: usize, rng: &mut Rng) -> Vec<f64> {
    let mut u = Vec::with_capacity(n);
    while u.len() < n {
        let level = rng.uniform();
        let hold = rng.int(20, 100);
        for _ in 0..hold.min(n - u.len()) {
            u.push(level);
        }
    }
    u
}

/// Simulates the chapter 5 timing for the input record `u[k] = u(k)`:
/// `x(k+1) = a x(k) + (1 − a) f(u(k − delay))`, `y(k) = x(k) + noise`,
/// `x(0) = 0`, `u(k) = 0` for `k < 0`. Returns `y[k] = y(k)`.
pub fn simulate(f: Nonlinearity, tau: f64, u: &[f64], noise_std: f64, rng: &mut Rng) -> Vec<f64> {
    let a = (-SAMPLE_TIME / tau).exp();
    let mut x = 0.0;
    let mut y = Vec::with_capacity(u.len());
    for k in 0..u.len() {
        y.push(x + noise_std * rng.normal());
        let ud = if k >= DELAY { u[k - DELAY] } else { 0.0 };
        x = a * x + (1.0 - a) * f.eval(ud);
    }
    y
}

/// The least-squares consequents of `f` over the samples `u` on the
/// uniform partition of [0, 1] with `n_sets` sets: what the model class allows.
pub fn best_fit(f: Nonlinearity, u: &[f64], n_sets: usize) -> Vec<f64> {
    let p = ts_fuzzy::Partition::uniform(0.0, 1.0, n_sets).unwrap();
    let mut ata = nalgebra::DMatrix::<f64>::zeros(n_sets, n_sets);
    let mut atb = nalgebra::DVector::<f64>::zeros(n_sets);
    for &x in u {
        let m = p.membership(x);
        let fx = f.eval(x);
        for (i, wi) in [(m.index, m.weights[0]), (m.index + 1, m.weights[1])] {
            atb[i] += wi * fx;
            for (j, wj) in [(m.index, m.weights[0]), (m.index + 1, m.weights[1])] {
                ata[(i, j)] += wi * wj;
            }
        }
    }
    ata.cholesky()
        .unwrap()
        .solve(&atb)
        .iter()
        .copied()
        .collect()
}
