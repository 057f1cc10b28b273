//! Properties of the constrained step (3.24–3.29): structure after a
//! converged projection, agreement with an independent constrained least
//! squares fit (alternating least squares in data space), and convergence to
//! the truth on data from an exact FH model.

mod support;

use hammerstein_rls::{
    batch_fit, BatchSettings, CovarianceBound, FhIdentifier, IdentifierSettings,
    ProjectionSettings, Rank1Projection, RlsSettings, Structure,
};
use proptest::prelude::*;
use support::{multilevel, Rng};
use ts_fuzzy::Partition;

const P0: f64 = 1000.0;

fn exact_settings() -> IdentifierSettings {
    IdentifierSettings {
        rls: RlsSettings {
            lambda: 1.0,
            p0: P0,
            covariance_bound: CovarianceBound::Diagonal { p_max: P0 },
            variable_forgetting: None,
        },
        ..IdentifierSettings::default()
    }
}

/// Simulates `y(k) = Σ a_i y(k−i) + Σ b_j f(u(k−nd−j)) + noise`, with `f`
/// the given function.
fn simulate_fh(
    a: &[f64],
    b: &[f64],
    nd: usize,
    f: impl Fn(f64) -> f64,
    u: &[f64],
    noise: f64,
    rng: &mut Rng,
) -> Vec<f64> {
    let mut x = vec![0.0; u.len()];
    for k in 0..u.len() {
        let mut s = 0.0;
        for (i, ai) in a.iter().enumerate() {
            if k > i {
                s += ai * x[k - i - 1];
            }
        }
        for (j, bj) in b.iter().enumerate() {
            if k > nd + j {
                s += bj * f(u[k - nd - j - 1]);
            }
        }
        x[k] = s;
    }
    x.iter().map(|v| v + noise * rng.normal()).collect()
}

fn identify(p: &Partition, s: Structure, u: &[f64], y: &[f64]) -> FhIdentifier {
    let mut id = FhIdentifier::new(p.clone(), s, exact_settings()).unwrap();
    for k in 1..y.len() {
        id.update(u[k - 1], y[k]).unwrap();
    }
    id
}

/// The RLS's normal equations for `P(0) = p0·I`, `λ = 1`: `G = ΦᵀΦ + I/p0`
/// and `h = Φᵀy` over the identifier's regressions (the first at sample
/// `k = max(na + 1, nd + nb)`), summed directly over the record.
fn normal_equations(
    p: &Partition,
    s: Structure,
    u: &[f64],
    y: &[f64],
    p0: f64,
) -> (nalgebra::DMatrix<f64>, nalgebra::DVector<f64>) {
    use nalgebra::{DMatrix, DVector};
    let Structure { na, nb, nd } = s;
    let ns = p.len();
    let n = na + nb * ns;
    let k0 = (na + 1).max(nd + nb);
    let mut g = DMatrix::<f64>::identity(n, n) / p0;
    let mut h = DVector::<f64>::zeros(n);
    let mut phi = DVector::<f64>::zeros(n);
    for k in k0..y.len() {
        phi.fill(0.0);
        for i in 1..=na {
            phi[i - 1] = y[k - i];
        }
        for j in 1..=nb {
            let m = p.membership(u[k - nd - j]);
            phi[na + (j - 1) * ns + m.index] = m.weights[0];
            phi[na + (j - 1) * ns + m.index + 1] = m.weights[1];
        }
        g += &phi * phi.transpose();
        h += &phi * y[k];
    }
    (g, h)
}

/// The constrained least-squares fit of the data, independent of the RLS
/// and of the projection: minimise `Σ (y − φᵀθ(a, b, d))² + |θ|²/p0` (the
/// RLS prior) over the FH parameters by alternating least squares over
/// `(a, b)` with `d` fixed and `(a, d)` with `b` fixed. The data enter
/// through `G = ΦᵀΦ + I/p0` and `h = Φᵀy`, summed directly over the record.
/// Returns `θ(a, b, d)`.
fn als_fit(
    p: &Partition,
    s: Structure,
    u: &[f64],
    y: &[f64],
    start_d: &[f64],
    p0: f64,
) -> Vec<f64> {
    use nalgebra::{DMatrix, DVector};
    let Structure { na, nb, nd: _ } = s;
    let ns = p.len();
    let n = na + nb * ns;
    let (g, h) = normal_equations(p, s, u, y, p0);
    let solve = |t: &DMatrix<f64>| -> DVector<f64> {
        let lhs = t.transpose() * &g * t;
        let rhs = t.transpose() * &h;
        lhs.cholesky().unwrap().solve(&rhs)
    };
    let mut d = DVector::from_column_slice(start_d);
    let mut b = DVector::<f64>::zeros(nb);
    let mut a = DVector::<f64>::zeros(na);
    for _ in 0..200_000 {
        // θ = T_d [a; b] with d fixed.
        let mut t = DMatrix::<f64>::zeros(n, na + nb);
        for i in 0..na {
            t[(i, i)] = 1.0;
        }
        for j in 0..nb {
            for q in 0..ns {
                t[(na + j * ns + q, na + j)] = d[q];
            }
        }
        let x = solve(&t);
        a.copy_from(&x.rows(0, na));
        b.copy_from(&x.rows(na, nb));
        // θ = T_b [a; d] with b fixed.
        let mut t = DMatrix::<f64>::zeros(n, na + ns);
        for i in 0..na {
            t[(i, i)] = 1.0;
        }
        for j in 0..nb {
            for q in 0..ns {
                t[(na + j * ns + q, na + q)] = b[j];
            }
        }
        let x = solve(&t);
        let change = (x.rows(na, ns) - &d).amax();
        a.copy_from(&x.rows(0, na));
        d.copy_from(&x.rows(na, ns));
        if change < 1e-12 {
            break;
        }
    }
    let mut theta: Vec<f64> = a.iter().copied().collect();
    for bj in b.iter() {
        for ds in d.iter() {
            theta.push(bj * ds);
        }
    }
    theta
}

/// A mildly non-Hammerstein-exact plant (a smooth f between the cores) with
/// noise: the gFH estimate is not rank one, so the projection has work to do.
fn noisy_case(seed: u64, na: usize, nb: usize) -> (Partition, Structure, Vec<f64>, Vec<f64>) {
    let mut rng = Rng(seed);
    let p = Partition::uniform(0.0, 1.0, 5).unwrap();
    let s = Structure { na, nb, nd: 3 };
    let u = multilevel(1200, &mut rng);
    let (a, b): (Vec<f64>, Vec<f64>) = if na == 1 {
        (vec![0.9], vec![0.06, 0.04][..nb].to_vec())
    } else {
        (vec![1.2, -0.35], vec![0.09, 0.06][..nb].to_vec())
    };
    let y = simulate_fh(&a, &b, 3, |x| x * x + 0.5 * x, &u, 0.01, &mut rng);
    (p, s, u, y)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(6), ..ProptestConfig::default() })]

    #[test]
    fn converged_projection_is_rank_one_and_matches_constrained_least_squares(
        seed in 0u64..1000, na in 1usize..=2, nb in 1usize..=2,
    ) {
        let (p, s, u, y) = noisy_case(seed, na, nb);
        let mut id = FhIdentifier::new(p.clone(), s, exact_settings()).unwrap();
        let mut last = None;
        for k in 1..y.len() {
            last = Some(id.update(u[k - 1], y[k]).unwrap());
        }
        let report = last.unwrap();
        // The issue's property holds "when the projection reports
        // convergence"; a case where it stalls is rejected and replaced, and
        // proptest fails the test if too many are (so a projection that never
        // converges cannot pass). Seed 467 (na = nb = 1) stalls after one
        // Gauss-Newton step on noisy data.
        prop_assume!(report.projection.unwrap().is_converged());
        let (a, b, d) = (id.a(), id.b(), id.d());
        let theta = id.theta_constrained();
        let ns = p.len();
        // Rank-one structure (3.17/3.18) with the extracted b, d.
        for j in 0..nb {
            for q in 0..ns {
                prop_assert!((theta[na + j * ns + q] - b[j] * d[q]).abs() <= 1e-9);
            }
        }
        // (3.29): θ_{j,s} d_l − d_s θ_{j,l} = 0, and (3.28).
        let gain = 1.0 - a.iter().sum::<f64>();
        for j in 0..nb {
            for q in 0..ns {
                for l in 0..ns {
                    let r = theta[na + j * ns + q] * d[l] - d[q] * theta[na + j * ns + l];
                    prop_assert!(r.abs() <= 1e-9, "(3.29) residual {r}");
                }
            }
        }
        for q in 0..ns {
            let col: f64 = (0..nb).map(|j| theta[na + j * ns + q]).sum();
            prop_assert!((d[q] * gain - col).abs() <= 1e-9, "(3.28)");
        }
        // Independent constrained LS of the same data, started away from
        // the projection's answer (d = 1).
        let als = als_fit(&p, s, &u, &y, &vec![1.0; ns], P0);
        for (i, (x, z)) in theta.iter().zip(&als).enumerate() {
            prop_assert!((x - z).abs() <= 1e-6, "θ[{i}]: projection {x} vs ALS {z}");
        }
    }

    #[test]
    fn exact_fh_data_converges_to_the_truth(
        seed in 0u64..1000,
        na in 1usize..=2,
        nb in 1usize..=3,
        nd in 0usize..=6,
    ) {
        let c = exact_case(seed, na, nb, nd);
        // The truth is identifiable only where the input goes: a set no
        // level comes within half a segment of keeps its prior θ = 0 (a
        // fresh seed found 30 levels, the highest 0.7994, below the last
        // segment [0.8, 1]: d₆ stayed 0).
        prop_assume!(c.reach.iter().all(|&w| w >= 0.5), "sets not excited: {:?}", c.reach);
        check_exact_case(&c).map_err(TestCaseError::fail)?;
    }
}

/// One case of `exact_fh_data_converges_to_the_truth`: a random FH plant,
/// its noise-free record and the identifier run on it.
struct ExactCase {
    p: Partition,
    s: Structure,
    a: Vec<f64>,
    b: Vec<f64>,
    d: Vec<f64>,
    u: Vec<f64>,
    y: Vec<f64>,
    /// The largest membership each set reaches over the record.
    reach: [f64; 6],
}

const EXACT_P0: f64 = 1e8;

fn exact_case(seed: u64, na: usize, nb: usize, nd: usize) -> ExactCase {
    let mut rng = Rng(seed ^ 0xABCD);
    let ns = 6;
    let p = Partition::uniform(0.0, 1.0, ns).unwrap();
    // Random monotone d, stable random a (poles inside 0.5..0.95), b > 0
    // at unity gain.
    let mut d = vec![rng.uniform() - 0.5];
    for _ in 1..ns {
        let last = *d.last().unwrap();
        d.push(last + 0.05 + rng.uniform());
    }
    let a: Vec<f64> = if na == 1 {
        vec![0.5 + 0.45 * rng.uniform()]
    } else {
        let (p1, p2) = (0.5 + 0.45 * rng.uniform(), 0.2 + 0.5 * rng.uniform());
        vec![p1 + p2, -p1 * p2]
    };
    let raw: Vec<f64> = (0..nb).map(|_| 0.2 + rng.uniform()).collect();
    let gain = 1.0 - a.iter().sum::<f64>();
    let sr: f64 = raw.iter().sum();
    let b: Vec<f64> = raw.iter().map(|v| v * gain / sr).collect();
    let u = multilevel(2000, &mut rng);
    let mut reach = [0.0f64; 6];
    for &x in &u {
        let m = p.membership(x);
        reach[m.index] = reach[m.index].max(m.weights[0]);
        reach[m.index + 1] = reach[m.index + 1].max(m.weights[1]);
    }
    let f = |x: f64| {
        let m = p.membership(x);
        m.weights[0] * d[m.index] + m.weights[1] * d[m.index + 1]
    };
    let y = simulate_fh(&a, &b, nd, f, &u, 0.0, &mut rng);
    let s = Structure { na, nb, nd };
    ExactCase {
        p,
        s,
        a,
        b,
        d,
        u,
        y,
        reach,
    }
}

fn identify_exact(c: &ExactCase) -> FhIdentifier {
    let settings = IdentifierSettings {
        rls: RlsSettings {
            lambda: 1.0,
            p0: EXACT_P0,
            covariance_bound: CovarianceBound::Diagonal { p_max: EXACT_P0 },
            variable_forgetting: None,
        },
        ..IdentifierSettings::default()
    };
    let mut id = FhIdentifier::new(c.p.clone(), c.s, settings).unwrap();
    for k in 1..c.y.len() {
        id.update(c.u[k - 1], c.y[k]).unwrap();
    }
    id
}

/// The first-order bias of the prior on exact data, in closed form. With
/// `λ = 1` and `P(0) = p0·I` the RLS holds `θ̂ = G⁻¹Φᵀy` and `W = P⁻¹ = G`,
/// `G = ΦᵀΦ + I/p0`, so the projection minimises
/// `|θ − θ̂|²_G = |y − Φθ|² + |θ|²/p0 + const` over the FH parameters
/// `q = (a, b, d)`: the constrained least squares with a ridge prior. On
/// exact data (`y = Φθ*`) its stationarity condition `Jᵀ(G θ(q) − Φᵀy) = 0`,
/// `J = ∂θ/∂q` at the truth, linearised at `q*` gives
/// `(JᵀGJ) δq = −Jᵀθ*/p0`, with an error `O(|δq|²)`. `b₁` is held at the
/// truth (the scale `b → cb, d → d/c` leaves θ unchanged and is fixed by the
/// unity gain afterwards). Returns the truth moved by `δq` and put at unity
/// gain like the identifier's extraction, and the smallest eigenvalue of
/// `JᵀGJ` (the excitation of the FH parameters).
fn prior_bias(c: &ExactCase, p0: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
    use nalgebra::{DMatrix, DVector};
    let Structure { na, nb, .. } = c.s;
    let ns = c.p.len();
    let n = na + nb * ns;
    let m = na + (nb - 1) + ns;
    let (g, _) = normal_equations(&c.p, c.s, &c.u, &c.y, p0);
    let mut theta = DVector::<f64>::zeros(n);
    let mut jac = DMatrix::<f64>::zeros(n, m);
    for i in 0..na {
        theta[i] = c.a[i];
        jac[(i, i)] = 1.0;
    }
    for j in 0..nb {
        for q in 0..ns {
            let r = na + j * ns + q;
            theta[r] = c.b[j] * c.d[q];
            if j > 0 {
                jac[(r, na + j - 1)] = c.d[q];
            }
            jac[(r, na + nb - 1 + q)] = c.b[j];
        }
    }
    let jgj = jac.transpose() * &g * &jac;
    let lambda_min = jgj.clone().symmetric_eigen().eigenvalues.min();
    let dq = jgj
        .cholesky()
        .unwrap()
        .solve(&(-(jac.transpose() * &theta) / p0));
    let a: Vec<f64> = (0..na).map(|i| c.a[i] + dq[i]).collect();
    let mut b = c.b.clone();
    for j in 1..nb {
        b[j] += dq[na + j - 1];
    }
    let mut d: Vec<f64> = (0..ns).map(|q| c.d[q] + dq[na + nb - 1 + q]).collect();
    let t = (1.0 - a.iter().sum::<f64>()) / b.iter().sum::<f64>();
    b.iter_mut().for_each(|v| *v *= t);
    d.iter_mut().for_each(|v| *v /= t);
    (a, b, d, lambda_min)
}

/// The identifier on an exact case against the truth moved by the prior's
/// closed-form bias ([`prior_bias`]), to 1e-6 on `a` and `b` and 1e-5 on
/// `d`: what is left is the linearisation's `O(|δq|²)`, the projection's
/// stopping tolerance and rounding. (Against the bare truth these hold only
/// where the bias, of order `|θ*|/(p0·λ_min(JᵀGJ))`, is below them.)
fn check_exact_case(c: &ExactCase) -> Result<(), String> {
    let id = identify_exact(c);
    let err = |x: &[f64], z: &[f64]| {
        x.iter()
            .zip(z)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
    };
    let (a, b, d, lmin) = prior_bias(c, EXACT_P0);
    let note = format!(
        "(λ_min(JᵀGJ) {lmin:e}, truth a {:?} b {:?} d {:?}, prior bias a {:e} b {:e} d {:e})",
        c.a,
        c.b,
        c.d,
        err(&a, &c.a),
        err(&b, &c.b),
        err(&d, &c.d)
    );
    if err(id.a(), &a) >= 1e-6 {
        return Err(format!("a {:?} vs {a:?} {note}", id.a()));
    }
    if err(id.b(), &b) >= 1e-6 {
        return Err(format!("b {:?} vs {b:?} {note}", id.b()));
    }
    if err(id.d(), &d) >= 1e-5 {
        return Err(format!("d {:?} vs {d:?} {note}", id.d()));
    }
    Ok(())
}

/// The case `PROPTEST_RNG_SEED=5505426820684135998` (×10) and
/// `7770163732985599682` (×4) shrank to: every set excited (reach ≥ 0.84),
/// yet `a₁` is 1.35e-6 from the truth. Not a defect: the identifier is the
/// ridge-constrained least squares the prior makes it (ALS with the same
/// prior agrees to 4e-10). The record excites the FH parameters poorly,
/// `λ_min(JᵀGJ) = 3.7e-3` (`G`: two eigenvalues at 1/p0 = 1e-8, the
/// directions `c⊗1`, `Σc = 0`, that `Σ_s μ_s = 1` leaves unseen, then
/// 5.3e-3 … 2.2e3), and the closed-form bias −(JᵀGJ)⁻¹Jᵀθ*/p0 predicts
/// 1.3538e-6 on `a`, observed 1.3540e-6.
#[test]
fn exact_case_586_carries_the_prior_bias() {
    let c = exact_case(586, 2, 3, 0);
    assert!(c.reach.iter().all(|&w| w >= 0.5));
    let id = identify_exact(&c);
    let (a, _, _, lmin) = prior_bias(&c, EXACT_P0);
    let (truth, predicted) = ((id.a()[0] - c.a[0]).abs(), (a[0] - c.a[0]).abs());
    assert!(
        truth > 1e-6 && (truth - predicted).abs() < 1e-9,
        "{truth:e} vs {predicted:e}"
    );
    assert!((lmin - 3.697e-3).abs() < 1e-6, "{lmin:e}");
    let als = als_fit(&c.p, c.s, &c.u, &c.y, &[1.0; 6], EXACT_P0);
    assert!(
        (als[0] - id.a()[0]).abs() < 1e-8,
        "ALS {} vs {}",
        als[0],
        id.a()[0]
    );
    check_exact_case(&c).unwrap();
}

/// Batch least squares (QR) and the online RLS with λ = 1 and the same
/// prior solve the same problem: the same θ and the same projected model.
#[test]
fn batch_fit_matches_online_rls() {
    let (p, s, u, y) = noisy_case(7, 2, 2);
    let id = identify(&p, s, &u, &y);
    // The identifier regresses y(k) for k ≥ max(na + 1, nd + nb) = 5 with
    // update(u(k−1), y(k)); batch rows are k ≥ max(na, nd + nb) = 5: equal.
    let fit = batch_fit(
        &p,
        s,
        &u,
        &y,
        &BatchSettings {
            p0: P0,
            ..Default::default()
        },
    )
    .unwrap();
    for (x, z) in id.theta_gfh().iter().zip(&fit.theta) {
        assert!((x - z).abs() < 1e-8, "θ: online {x} vs batch {z}");
    }
    for (x, z) in id.theta_constrained().iter().zip(&fit.theta_constrained) {
        assert!((x - z).abs() < 1e-8);
    }
    for (x, z) in id.d().iter().zip(&fit.d) {
        assert!((x - z).abs() < 1e-7);
    }
    // Warm start: an identifier started from the fit continues like the online one.
    let mut warm = FhIdentifier::new(p.clone(), s, exact_settings()).unwrap();
    warm.warm_start(&fit).unwrap();
    assert_eq!(warm.d(), fit.d.as_slice());
}

/// A warm start sitting on a critical point that is not the best rank-one
/// fit stays there (W = I: the critical points are σ_i u_i v_iᵀ, and the
/// iterates never leave the span of the old singular pair); the periodic
/// cold start finds the Eckart–Young optimum within one interval.
#[test]
fn periodic_cold_start_leaves_a_poor_warm_start() {
    let (na, nb, ns) = (1, 2, 3);
    let n = na + nb * ns;
    let mut w = vec![0.0; n * n];
    for i in 0..n {
        w[i * n + i] = 1.0;
    }
    // θ = [a; B] with B = σ₁ e₁e₁ᵀ + σ₂ e₂e₂ᵀ (2 × 3, row-major).
    let theta = |s1: f64, s2: f64| [0.5, s1, 0.0, 0.0, 0.0, s2, 0.0];
    let cost = |p: &Rank1Projection, th: &[f64]| -> f64 {
        p.theta().iter().zip(th).map(|(x, y)| (x - y).powi(2)).sum()
    };
    let settings = ProjectionSettings::default();
    let interval = settings.cold_start_interval;
    let mut p = Rank1Projection::new(na, nb, ns).unwrap();
    // The first θ̂ is exactly 3 e₁e₁ᵀ, so the warm start has exact zeros
    // outside the span of e₁ (an approximate one would escape the saddle
    // by itself, slowly).
    assert!(p.project(&theta(3.0, 0.0), &w, &settings).is_converged());
    // Now e₂e₂ᵀ dominates: the best rank-one fit leaves 1² (Eckart–Young),
    // the warm start's critical point 1·e₁e₁ᵀ leaves 2².
    let target = theta(1.0, 2.0);
    let mut costs = Vec::new();
    for _ in 0..interval {
        assert!(p.project(&target, &w, &settings).is_converged());
        costs.push(cost(&p, &target));
    }
    assert!(
        (costs[0] - 4.0).abs() < 1e-9,
        "the warm start's critical point: {}",
        costs[0]
    );
    let last = *costs.last().unwrap();
    assert!(
        (last - 1.0).abs() < 1e-9,
        "cost after {interval} projections: {last}"
    );
    // Without the check the warm start never leaves.
    let never = ProjectionSettings {
        cold_start_interval: 0,
        ..settings
    };
    let mut q = Rank1Projection::new(na, nb, ns).unwrap();
    q.project(&theta(3.0, 0.0), &w, &never);
    for _ in 0..3 * interval {
        q.project(&target, &w, &never);
    }
    assert!((cost(&q, &target) - 4.0).abs() < 1e-9);
}

/// The projection that follows the RLS with its kept Newton matrix (updated
/// by each step's change of the metric, dropped at a covariance reset)
/// against projections from scratch (the cold start) of the same θ̂ in the
/// same `W` on every sample, with λ < 1 (the bound capping the unexcited
/// direction of the memberships every step) and across a reset: its cost is
/// never above theirs, and where both find the same minimum, θ agrees to
/// the 1e-6 of the property (the cost is flat to its resolution
/// along poorly excited directions, so two converged answers may differ by
/// 1e-8 there).
#[test]
fn kept_matrix_projection_agrees_with_fresh_projections() {
    let (p, s, u, y) = noisy_case(11, 1, 2);
    let settings = IdentifierSettings {
        rls: RlsSettings {
            lambda: 0.98,
            ..RlsSettings::default()
        },
        ..IdentifierSettings::default()
    };
    let mut id = FhIdentifier::new(p.clone(), s, settings).unwrap();
    let (ns, n) = (p.len(), s.n_params(p.len()));
    let cost = |th: &[f64], target: &[f64], w: &[f64]| -> f64 {
        let r: Vec<f64> = th.iter().zip(target).map(|(a, b)| a - b).collect();
        (0..n)
            .map(|i| r[i] * (0..n).map(|j| w[i * n + j] * r[j]).sum::<f64>())
            .sum()
    };
    let (mut checked, mut same) = (0, 0);
    for k in 1..y.len() {
        if k == 700 {
            id.reset_covariance(1000.0).unwrap();
        }
        let report = id.update(u[k - 1], y[k]).unwrap();
        if k < 300 || !report.projection.unwrap().is_converged() {
            continue;
        }
        let (target, w) = (id.theta_compensated(), id.rls().information());
        let mut fresh = Rank1Projection::new(s.na, s.nb, ns).unwrap();
        let status = fresh.project(target, w, &ProjectionSettings::default());
        assert!(status.is_converged(), "k {k}: {status:?}");
        let (kept_cost, fresh_cost) = (
            cost(id.theta_constrained(), target, w),
            cost(fresh.theta(), target, w),
        );
        assert!(
            kept_cost <= fresh_cost * (1.0 + 1e-9),
            "k {k}: cost kept {kept_cost} vs fresh {fresh_cost}"
        );
        if (kept_cost - fresh_cost).abs() <= 1e-9 * fresh_cost {
            for (i, (x, z)) in id.theta_constrained().iter().zip(fresh.theta()).enumerate() {
                assert!(
                    (x - z).abs() <= 1e-6,
                    "k {k}, θ[{i}]: kept {x} vs fresh {z}"
                );
            }
            same += 1;
        }
        checked += 1;
    }
    // 432 of 900 here: on the others the cold start stops at a worse
    // critical point than the kept one (the cost check above holds on all).
    assert!(checked > 800 && same > checked / 4, "{same} of {checked}");
}
