//! Shared helpers of the integration tests (included with `mod support;`).
#![allow(dead_code)]

/// Polynomial coefficients `a` of `A = Π (1 − pᵢ q⁻¹) = 1 − Σ aᵢ q⁻ⁱ`.
pub fn a_from_poles(poles: &[f64]) -> Vec<f64> {
    let mut c = vec![1.0];
    for &p in poles {
        let mut next = vec![0.0; c.len() + 1];
        for (i, &ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= p * ci;
        }
        c = next;
    }
    c[1..].iter().map(|x| -x).collect()
}

/// A record of the plant `y(t) = Σ aᵢ y(t−i) + Σ bⱼ v(t−nd−j) + d`.
pub struct Record {
    pub y: Vec<f64>,
    pub v: Vec<f64>,
}

impl Record {
    /// Simulates sample `t` from the samples before it.
    pub fn arx(&self, a: &[f64], b: &[f64], nd: usize, d: f64, t: usize) -> f64 {
        let mut y = d;
        for (i, &ai) in a.iter().enumerate() {
            y += ai * self.y[t - 1 - i];
        }
        for (j, &bj) in b.iter().enumerate() {
            y += bj * self.v[t - nd - 1 - j];
        }
        y
    }

    /// `Δv_p = (Δv(t−1), …)` of length `n`.
    pub fn dv_past(&self, t: usize, n: usize) -> Vec<f64> {
        (0..n)
            .map(|p| self.v[t - 1 - p] - self.v[t - 2 - p])
            .collect()
    }

    /// `y_p = (y(t), …)` of length `n`.
    pub fn y_past(&self, t: usize, n: usize) -> Vec<f64> {
        (0..n).map(|i| self.y[t - i]).collect()
    }
}
