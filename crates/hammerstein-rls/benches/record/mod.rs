//! The record the update benchmark and `examples/profile_update` run on.

/// A deterministic multi-level record of a first-order Hammerstein plant.
pub fn record(n: usize, nd: usize) -> (Vec<f64>, Vec<f64>) {
    let mut state = 12345u64;
    let mut level = 0.5;
    let mut u = Vec::with_capacity(n);
    for k in 0..n {
        if k % 37 == 0 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            level = (state >> 11) as f64 / (1u64 << 53) as f64;
        }
        u.push(level);
    }
    let a: f64 = (-1.0f64 / 60.0).exp();
    let mut y = vec![0.0; n];
    for k in 1..n {
        let ud = if k > nd { u[k - 1 - nd] } else { 0.0 };
        y[k] = a * y[k - 1] + (1.0 - a) * (ud * ud + 0.5 * ud);
    }
    (u, y)
}
