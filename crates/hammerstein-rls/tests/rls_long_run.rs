//! Why the UD form: 10^6 updates at λ = 0.98 on poorly exciting data (a
//! nearly constant operating point, so most directions are never excited):
//! P stays symmetric positive definite and bounded by the safeguard.

use hammerstein_rls::{CovarianceBound, Rls, RlsSettings};
use nalgebra::{DMatrix, SymmetricEigen};

#[test]
fn rls_ud_million_updates_keeps_p_spd_and_bounded() {
    // The gFH regressor of na = 1, nb = 2, 6 sets around a fixed input:
    // y ≈ 0.5 with a 1e-4 dither, u ≈ 0.3 (sets 1 and 2 only).
    let n = 13;
    let p_max = 1000.0;
    let settings = RlsSettings {
        lambda: 0.98,
        p0: 1000.0,
        covariance_bound: CovarianceBound::Diagonal { p_max },
        variable_forgetting: None,
    };
    let mut rls = Rls::new(n, settings).unwrap();
    let mut state = 1u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut phi = vec![0.0; n];
    let mut p = vec![0.0; n * n];
    let mut min_eig = f64::INFINITY;
    let mut max_eig = 0.0f64;
    for k in 1..=1_000_000u32 {
        let y_prev = 0.5 + 1e-4 * rnd();
        let t1 = 0.5 + 1e-3 * rnd();
        let t2 = 0.5 + 1e-3 * rnd();
        phi.fill(0.0);
        phi[0] = y_prev;
        phi[1 + 1] = t1;
        phi[1 + 2] = 1.0 - t1;
        phi[7 + 1] = t2;
        phi[7 + 2] = 1.0 - t2;
        let y = 0.98 * y_prev + 0.02 * (0.4 * t1 + 0.6 * (1.0 - t1)) + 1e-5 * rnd();
        rls.update(&phi, y).unwrap();
        if k % 50_000 == 0 {
            rls.covariance_into(&mut p).unwrap();
            let m = DMatrix::from_row_slice(n, n, &p);
            let asym = (&m - m.transpose()).abs().max();
            assert_eq!(asym, 0.0, "P symmetric by construction");
            assert!(
                m.clone().cholesky().is_some(),
                "P not positive definite at {k}"
            );
            let eig = SymmetricEigen::new(m).eigenvalues;
            min_eig = min_eig.min(eig.min());
            max_eig = max_eig.max(eig.max());
            for i in 0..n {
                assert!(
                    p[i * n + i] <= p_max * (1.0 + 1e-12),
                    "P[{i},{i}] = {}",
                    p[i * n + i]
                );
            }
            assert!(rls.theta().iter().all(|t| t.is_finite()));
        }
    }
    println!("eigenvalues of P over the run: [{min_eig:.3e}, {max_eig:.3e}]");
    assert!(min_eig > 0.0);
    assert!(max_eig <= n as f64 * p_max);
    let (_, d) = rls.ud();
    assert!(d.iter().all(|&v| v > 0.0 && v.is_finite()));
}
