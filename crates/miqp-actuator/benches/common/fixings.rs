//! The independent check of both backlash MIQP solvers: the minimum of a
//! QP over every fixing of its binaries, by plain enumeration. Shared by the
//! backlash benches and `tests/backlash_modes.rs`.

use miqp_actuator::{QpBackend, QpProblem, QpStatus, WarmStart};

/// `min ½xᵀHx + fᵀx` s.t. `A x <= b`, `lb <= x <= ub` with the variables
/// `binaries` fixed to each of their `2^len` 0/1 patterns, by `backend`;
/// `None` when no fixing is feasible.
#[allow(clippy::too_many_arguments)]
pub fn min_over_fixings(
    h: &[f64],
    f: &[f64],
    a: &[f64],
    b: &[f64],
    lb: &[f64],
    ub: &[f64],
    binaries: &[usize],
    backend: &mut dyn QpBackend,
) -> Option<f64> {
    let mut best: Option<f64> = None;
    for mask in 0..1u32 << binaries.len() {
        let (mut l, mut u) = (lb.to_vec(), ub.to_vec());
        for (t, &i) in binaries.iter().enumerate() {
            l[i] = (mask >> t & 1) as f64;
            u[i] = l[i];
        }
        let q = QpProblem::new(h, f)
            .with_inequalities(a, b)
            .with_bounds(&l, &u);
        if backend.solve(&q, WarmStart::Cold).unwrap() == QpStatus::Optimal {
            let o = backend.objective().unwrap();
            best = Some(best.map_or(o, |b: f64| b.min(o)));
        }
    }
    best
}
