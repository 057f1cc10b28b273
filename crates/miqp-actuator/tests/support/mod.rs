//! Random problem data shared by the integration tests: a seeded generator
//! and random strictly convex Hessians.

/// Deterministic pseudo-random numbers (64-bit LCG; Box–Muller normals).
pub struct Rng(pub u64);

impl Rng {
    /// Uniform on `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// `H = GᵀG/rows + shift·I` (column-major `n×n`) for a random normal
/// `rows×n` matrix `G`: symmetric, eigenvalues at least `shift`.
pub fn random_spd(r: &mut Rng, n: usize, rows: usize, shift: f64) -> Vec<f64> {
    let g: Vec<f64> = (0..rows * n).map(|_| r.normal()).collect();
    let mut h = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (0..rows).map(|t| g[t + i * rows] * g[t + j * rows]).sum();
            h[i + j * n] = s / rows as f64 + if i == j { shift } else { 0.0 };
        }
    }
    h
}
