//! Random strictly convex QPs: the dual active-set solver against Clarabel
//! (status, objective), against the KKT conditions (4.74) directly, warm vs
//! cold, and Farkas certificates on problems infeasible by construction.

// Index loops mirror the subscripts of the KKT conditions.
#![allow(clippy::needless_range_loop)]

use miqp_actuator::{
    ClarabelQp, ClarabelSettings, QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart,
};
use proptest::prelude::*;

mod support;
use support::{random_spd, Rng};

/// Owned data of one random problem.
struct Data {
    n: usize,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    a_eq: Vec<f64>,
    b_eq: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    bounds: bool,
}

impl Data {
    fn problem(&self) -> QpProblem<'_> {
        let p = QpProblem::new(&self.h, &self.f)
            .with_inequalities(&self.a, &self.b)
            .with_equalities(&self.a_eq, &self.b_eq);
        if self.bounds {
            p.with_bounds(&self.lb, &self.ub)
        } else {
            p
        }
    }
}

/// `kind`: 0 plain rows, 1 rows + bounds, 2 rows + bounds + equalities,
/// 3 infeasible rows (a nonnegative combination contradicts), 4 infeasible
/// bounds against a row.
fn random_qp(seed: u64, n: usize, m: usize, kind: u32) -> Data {
    let mut r = Rng(seed ^ 0x9e3779b97f4a7c15);
    let h = random_spd(&mut r, n, n + 2, 0.1);
    let f: Vec<f64> = (0..n).map(|_| 3.0 * r.normal()).collect();
    let x0: Vec<f64> = (0..n).map(|_| r.normal()).collect();
    let mut a: Vec<f64> = (0..m * n).map(|_| r.normal()).collect();
    let mut b: Vec<f64> = (0..m)
        .map(|i| {
            let ax: f64 = (0..n).map(|j| a[i + j * m] * x0[j]).sum();
            // a third of the rows pass through x0 (degenerate vertices)
            ax + if r.uniform() < 0.33 { 0.0 } else { r.uniform() }
        })
        .collect();
    let (mut a_eq, mut b_eq) = (Vec::new(), Vec::new());
    let bounds = kind >= 1;
    let mut lb: Vec<f64> = x0.iter().map(|x| x - 0.5 - r.uniform()).collect();
    let mut ub: Vec<f64> = x0.iter().map(|x| x + 0.5 + r.uniform()).collect();
    if bounds {
        for i in 0..n {
            if r.uniform() < 0.2 {
                lb[i] = f64::NEG_INFINITY;
            }
            if r.uniform() < 0.2 {
                ub[i] = f64::INFINITY;
            }
        }
    }
    if kind == 2 {
        let me = (n / 3).min(3);
        for _column in 0..n {
            for _ in 0..me {
                a_eq.push(r.normal());
            }
        }
        b_eq = (0..me)
            .map(|i| (0..n).map(|j| a_eq[i + j * me] * x0[j]).sum())
            .collect();
    }
    if kind == 3 && m >= 2 {
        // last row := −Σ y_i a_i with rhs below −Σ y_i b_i
        let y: Vec<f64> = (0..m - 1).map(|_| r.uniform()).collect();
        for j in 0..n {
            a[m - 1 + j * m] = -(0..m - 1).map(|i| y[i] * a[i + j * m]).sum::<f64>();
        }
        b[m - 1] = -(0..m - 1).map(|i| y[i] * b[i]).sum::<f64>() - 0.1 - r.uniform();
    }
    if kind == 4 && m >= 1 {
        // row 0 demands Σ x_j >= s + 1 while the bounds cap Σ x_j at s
        for j in 0..n {
            a[j * m] = -1.0;
        }
        let s: f64 = ub
            .iter()
            .map(|u| if u.is_finite() { *u } else { 1.0 })
            .sum();
        for u in ub.iter_mut() {
            if !u.is_finite() {
                *u = 1.0;
            }
        }
        b[0] = -(s + 1.0);
    }
    Data {
        n,
        h,
        f,
        a,
        b,
        a_eq,
        b_eq,
        lb,
        ub,
        bounds,
    }
}

/// Column `j` of the stacked constraint matrix in index numbering, times `y`:
/// returns `A_eqᵀy_eq + Aᵀy_A − y_lb + y_ub`, and the right-hand side `rhsᵀy`.
fn transpose_times(d: &Data, y: &[f64]) -> (Vec<f64>, f64) {
    let n = d.n;
    let (m, me) = (d.b.len(), d.b_eq.len());
    let mut g = vec![0.0; n];
    let mut rhs = 0.0;
    for i in 0..me {
        for j in 0..n {
            g[j] += d.a_eq[i + j * me] * y[i];
        }
        rhs += d.b_eq[i] * y[i];
    }
    for i in 0..m {
        for j in 0..n {
            g[j] += d.a[i + j * m] * y[me + i];
        }
        if y[me + i] != 0.0 {
            rhs += d.b[i] * y[me + i];
        }
    }
    for i in 0..n {
        let (yl, yu) = (y[me + m + i], y[me + m + n + i]);
        g[i] += yu - yl;
        if yl != 0.0 {
            rhs -= d.lb[i] * yl;
        }
        if yu != 0.0 {
            rhs += d.ub[i] * yu;
        }
    }
    (g, rhs)
}

/// KKT residuals (4.74) at `(x, y)`; returns the worst of stationarity
/// (relative to the terms it balances), primal feasibility and dual
/// feasibility (absolute), and complementarity `|y_i s_i|` relative to
/// `max(1, ‖y‖∞)` (degenerate vertices of these random problems carry
/// multipliers in the thousands).
fn kkt_residual(d: &Data, x: &[f64], y: &[f64]) -> f64 {
    let n = d.n;
    let (m, me) = (d.b.len(), d.b_eq.len());
    let p = d.problem();
    let (aty, _) = transpose_times(d, y);
    let mut worst = 0.0f64;
    for i in 0..n {
        let hx: f64 = (0..n).map(|j| d.h[i + j * n] * x[j]).sum();
        let scale = 1.0 + d.f[i].abs() + hx.abs() + aty[i].abs();
        worst = worst.max((hx + d.f[i] + aty[i]).abs() / scale);
    }
    worst = worst.max(p.max_violation(x));
    for (k, &yk) in y.iter().enumerate() {
        if k >= me {
            worst = worst.max(-yk);
        }
    }
    let ys = y.iter().fold(1.0f64, |s, v| s.max(v.abs()));
    for i in 0..m {
        let ax: f64 = (0..n).map(|j| d.a[i + j * m] * x[j]).sum();
        if d.b[i].is_finite() {
            worst = worst.max((y[me + i] * (ax - d.b[i])).abs() / ys);
        }
    }
    if d.bounds {
        for i in 0..n {
            if d.lb[i].is_finite() {
                worst = worst.max((y[me + m + i] * (d.lb[i] - x[i])).abs() / ys);
            }
            if d.ub[i].is_finite() {
                worst = worst.max((y[me + m + n + i] * (x[i] - d.ub[i])).abs() / ys);
            }
        }
    }
    worst
}

/// How far below the optimum `J*` a point `x` that misses the constraints
/// may lie: `Σ yₖ gₖ(x)⁺` over inequality rows and bounds plus `Σ |yₖ gₖ(x)|`
/// over equalities, `y` the optimal multipliers (weak duality:
/// `J(x) + yᵀ g(x) >= J*`). An interior-point reference meets the rows only
/// to its tolerance; with multipliers in the thousands that moves its
/// objective by more than 1e-8.
fn duality_allowance(d: &Data, x: &[f64], y: &[f64]) -> f64 {
    let n = d.n;
    let (m, me) = (d.b.len(), d.b_eq.len());
    let mut total = 0.0;
    for i in 0..me {
        let g: f64 = (0..n).map(|j| d.a_eq[i + j * me] * x[j]).sum::<f64>() - d.b_eq[i];
        total += (y[i] * g).abs();
    }
    for i in 0..m {
        if d.b[i].is_finite() {
            let g: f64 = (0..n).map(|j| d.a[i + j * m] * x[j]).sum::<f64>() - d.b[i];
            total += y[me + i].max(0.0) * g.max(0.0);
        }
    }
    if d.bounds {
        for i in 0..n {
            if d.lb[i].is_finite() {
                total += y[me + m + i].max(0.0) * (d.lb[i] - x[i]).max(0.0);
            }
            if d.ub[i].is_finite() {
                total += y[me + m + n + i].max(0.0) * (x[i] - d.ub[i]).max(0.0);
            }
        }
    }
    total
}

/// Farkas certificate check: `y >= 0` on inequalities, `Aᵀy = 0` relative to
/// `|A|ᵀ|y|`, and `rhsᵀy < 0` clearly.
fn check_certificate(d: &Data, y: &[f64]) -> Result<(), String> {
    let me = d.b_eq.len();
    let ymax = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
    if ymax == 0.0 {
        return Err("zero certificate".into());
    }
    for (k, &yk) in y.iter().enumerate() {
        if k >= me && yk < -1e-12 * ymax {
            return Err(format!("negative y[{k}] = {yk}"));
        }
    }
    let (aty, rhs) = transpose_times(d, y);
    let abs_y: Vec<f64> = y.iter().map(|v| v.abs()).collect();
    let abs_d = Data {
        a: d.a.iter().map(|v| v.abs()).collect(),
        a_eq: d.a_eq.iter().map(|v| v.abs()).collect(),
        b: d.b.iter().map(|v| v.abs()).collect(),
        b_eq: d.b_eq.iter().map(|v| v.abs()).collect(),
        lb: d.lb.iter().map(|v| v.abs()).collect(),
        ub: d.ub.iter().map(|v| v.abs()).collect(),
        h: Vec::new(),
        f: Vec::new(),
        ..*d
    };
    let (scale, rhs_scale) = transpose_times(&abs_d, &abs_y);
    for (g, s) in aty.iter().zip(&scale) {
        if g.abs() > 1e-9 * (s + 1e-300) && g.abs() > 1e-12 {
            return Err(format!("A^T y = {g} (scale {s})"));
        }
    }
    if rhs >= -1e-9 * rhs_scale.max(1e-300) {
        return Err(format!("b^T y = {rhs} not negative (scale {rhs_scale})"));
    }
    Ok(())
}

impl Data {
    fn copy_of(&self) -> Self {
        Data {
            h: self.h.clone(),
            f: self.f.clone(),
            a: self.a.clone(),
            b: self.b.clone(),
            a_eq: self.a_eq.clone(),
            b_eq: self.b_eq.clone(),
            lb: self.lb.clone(),
            ub: self.ub.clone(),
            ..*self
        }
    }
}

fn check(seed: u64, n: usize, m: usize, kind: u32) -> Result<(), TestCaseError> {
    let d = random_qp(seed, n, m, kind);
    let p = d.problem();
    let mut das = QpSolver::new(20, 83, QpSettings::default()).unwrap();
    let mut cla = ClarabelQp::new(ClarabelSettings::default());
    let s1 = das.solve(&p, WarmStart::Cold).unwrap();
    let s2 = cla.solve(&p, WarmStart::Cold).unwrap();
    prop_assert_eq!(s1, s2, "status vs Clarabel ({:?})", cla.clarabel_status());
    if kind >= 3 && m >= 2 - (kind == 4) as usize {
        prop_assert_eq!(s1, QpStatus::PrimalInfeasible);
    }
    match s1 {
        QpStatus::Optimal => {
            let (o1, o2) = (das.objective().unwrap(), cla.objective().unwrap());
            // Ours may exceed Clarabel's by what Clarabel's own misses of
            // the rows allow, priced at our multipliers; nothing else.
            let allowance =
                duality_allowance(&d, cla.solution().unwrap(), das.multipliers().unwrap());
            // And ours may lie below Clarabel's by what our own misses allow
            // (weak duality again: J(x) + yᵀg(x) >= J*). Our rows hold to
            // `primal_tol · ‖R⁻ᵀa‖`, not exactly: seed 18002321245988238697
            // (n 8, m 72) has an active row missed by 1.06e-11 with
            // multipliers up to 1.43e3, which prices at 2.10e-8 and puts our
            // objective 1.66e-8 below Clarabel's (whose rows hold to 5.8e-14).
            let own = duality_allowance(&d, das.solution().unwrap(), das.multipliers().unwrap());
            prop_assert!(
                o1 - o2 <= 1e-8 * o2.abs().max(1.0) + allowance
                    && o2 - o1 <= 1e-8 * o2.abs().max(1.0) + own,
                "objective {} vs Clarabel {} (allowance {:e}, own {:e})",
                o1,
                o2,
                allowance,
                own
            );
            let x = das.solution().unwrap().to_vec();
            let kkt = kkt_residual(&d, &x, das.multipliers().unwrap());
            prop_assert!(kkt <= 1e-8, "KKT residual {}", kkt);
            // warm starts: from the optimal set, from the previous, from a partial set
            let act = das.active_set().to_vec();
            let half: Vec<usize> = act.iter().copied().step_by(2).collect();
            for warm in [
                WarmStart::ActiveSet(&act),
                WarmStart::Previous,
                WarmStart::ActiveSet(&half),
            ] {
                prop_assert_eq!(das.solve(&p, warm).unwrap(), QpStatus::Optimal);
                let xw = das.solution().unwrap();
                for (a, b) in xw.iter().zip(&x) {
                    prop_assert!(
                        (a - b).abs() <= 1e-8 * (1.0 + b.abs()),
                        "warm {} vs cold {}",
                        a,
                        b
                    );
                }
            }
        }
        QpStatus::PrimalInfeasible => {
            let y = das.farkas_certificate().unwrap().to_vec();
            check_certificate(&d, &y).map_err(TestCaseError::fail)?;
            // a warm start from a random set finds infeasibility too
            let some: Vec<usize> = (0..n).map(|i| d.b_eq.len() + m + i).collect();
            prop_assert_eq!(
                das.solve(&p, WarmStart::ActiveSet(&some)).unwrap(),
                QpStatus::PrimalInfeasible
            );
            check_certificate(&d, das.farkas_certificate().unwrap())
                .map_err(TestCaseError::fail)?;
        }
        other => prop_assert!(false, "unexpected status {:?}", other),
    }
    // a fresh solver (no cache) gives the same status and point
    let d2 = d.copy_of();
    let mut fresh = QpSolver::new(20, 83, QpSettings::default()).unwrap();
    prop_assert_eq!(fresh.solve(&d2.problem(), WarmStart::Cold).unwrap(), s1);
    // the set-up/update split gives the very same result as `solve`
    let mut split = QpSolver::new(20, 83, QpSettings::default()).unwrap();
    split.setup(&d2.problem()).unwrap();
    prop_assert!(split.solution().is_none());
    let v = d2.problem().vectors();
    prop_assert_eq!(split.solve_vectors(&v, WarmStart::Cold).unwrap(), s1);
    prop_assert_eq!(split.solution(), fresh.solution());
    prop_assert_eq!(split.multipliers(), fresh.multipliers());
    prop_assert_eq!(split.farkas_certificate(), fresh.farkas_certificate());
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(300), ..ProptestConfig::default() })]
    #[test]
    fn dual_active_set_agrees_with_clarabel_and_kkt(
        seed in any::<u64>(), n in 1usize..=20, m in 0usize..=80, kind in 0u32..5
    ) {
        check(seed, n, m, kind)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(40), ..ProptestConfig::default() })]
    /// A solver too large for the Gram cache (m_max + 2 n_max > 512) forms
    /// every product from the rows: same statuses and points.
    #[test]
    fn solver_without_gram_cache_agrees(
        seed in any::<u64>(), n in 1usize..=20, m in 0usize..=80, kind in 0u32..5
    ) {
        let d = random_qp(seed, n, m, kind);
        let p = d.problem();
        let mut cached = QpSolver::new(20, 83, QpSettings::default()).unwrap();
        let mut rows = QpSolver::new(20, 480, QpSettings::default()).unwrap();
        let s1 = cached.solve(&p, WarmStart::Cold).unwrap();
        prop_assert_eq!(rows.solve(&p, WarmStart::Cold).unwrap(), s1);
        if s1 == QpStatus::Optimal {
            let (x1, x2) = (cached.solution().unwrap(), rows.solution().unwrap());
            for (a, b) in x1.iter().zip(x2) {
                prop_assert!((a - b).abs() <= 1e-8 * (1.0 + b.abs()), "{} vs {}", a, b);
            }
            let kkt = kkt_residual(&d, x2, rows.multipliers().unwrap());
            prop_assert!(kkt <= 1e-8, "KKT residual {}", kkt);
        }
    }
}

#[test]
fn error_per_bad_argument() {
    use miqp_actuator::QpError;
    let h = [1.0, 0.0, 0.0, 1.0];
    let f = [0.0, 0.0];
    let a = [1.0, 1.0];
    let b = [1.0];
    let mut s = QpSolver::new(2, 1, QpSettings::default()).unwrap();
    let bad = |r: Result<QpStatus, QpError>| r.unwrap_err();
    let e = bad(s.solve(&QpProblem::new(&h[..3], &f), WarmStart::Cold));
    assert!(matches!(e, QpError::Dimension { what: "h", .. }));
    let e = bad(s.solve(
        &QpProblem::new(&h, &f).with_inequalities(&a[..1], &b),
        WarmStart::Cold,
    ));
    assert!(matches!(e, QpError::Dimension { what: "a", .. }));
    let e = bad(s.solve(
        &QpProblem::new(&h, &f).with_bounds(&[0.0], &[1.0, 1.0]),
        WarmStart::Cold,
    ));
    assert!(matches!(e, QpError::Dimension { what: "lb", .. }));
    let hn = [1.0, f64::NAN, f64::NAN, 1.0];
    assert_eq!(
        bad(s.solve(&QpProblem::new(&hn, &f), WarmStart::Cold)),
        QpError::NonFinite { what: "h" }
    );
    let hs = [1.0, 0.5, 0.0, 1.0];
    assert!(matches!(
        bad(s.solve(&QpProblem::new(&hs, &f), WarmStart::Cold)),
        QpError::NotSymmetric { .. }
    ));
    let an = [f64::INFINITY, 1.0];
    assert_eq!(
        bad(s.solve(
            &QpProblem::new(&h, &f).with_inequalities(&an, &b),
            WarmStart::Cold
        )),
        QpError::NonFinite { what: "a" }
    );
    assert_eq!(
        bad(s.solve(
            &QpProblem::new(&h, &f).with_inequalities(&a, &[f64::NEG_INFINITY]),
            WarmStart::Cold
        )),
        QpError::NonFinite { what: "b" }
    );
    let (a2, b2) = ([1.0, 1.0, 1.0, 1.0], [1.0, 1.0]);
    assert!(matches!(
        bad(s.solve(
            &QpProblem::new(&h, &f).with_inequalities(&a2, &b2),
            WarmStart::Cold
        )),
        QpError::Capacity { what: "m", .. }
    ));
    assert!(matches!(
        bad(s.solve(&QpProblem::new(&h, &f), WarmStart::ActiveSet(&[4]))),
        QpError::WarmStartIndex { index: 4, total: 4 }
    ));
    assert!(matches!(
        QpSolver::new(
            2,
            1,
            QpSettings {
                primal_tol: -1.0,
                ..QpSettings::default()
            }
        ),
        Err(QpError::InvalidSettings { what: "primal_tol" })
    ));
    // the set-up/update split: nothing set up, then vectors of the wrong length
    use miqp_actuator::QpVectors;
    let mut t = QpSolver::new(2, 1, QpSettings::default()).unwrap();
    let v = QpVectors {
        f: &f,
        b: &b,
        b_eq: &[],
        lb: None,
        ub: None,
    };
    assert_eq!(bad(t.solve_vectors(&v, WarmStart::Cold)), QpError::Empty);
    t.setup(&QpProblem::new(&h, &f).with_inequalities(&a, &b))
        .unwrap();
    let short = QpVectors { f: &f[..1], ..v };
    assert!(matches!(
        bad(t.solve_vectors(&short, WarmStart::Cold)),
        QpError::Dimension { what: "f", .. }
    ));
    let no_row = QpVectors { b: &[], ..v };
    assert!(matches!(
        bad(t.solve_vectors(&no_row, WarmStart::Cold)),
        QpError::Dimension { what: "b", .. }
    ));
    let nan_f = [f64::NAN, 0.0];
    assert_eq!(
        bad(t.solve_vectors(&QpVectors { f: &nan_f, ..v }, WarmStart::Cold)),
        QpError::NonFinite { what: "f" }
    );
    assert!(matches!(
        bad(t.solve_vectors(&v, WarmStart::ActiveSet(&[5]))),
        QpError::WarmStartIndex { index: 5, total: 5 }
    ));
    assert_eq!(
        t.solve_vectors(&v, WarmStart::Cold).unwrap(),
        QpStatus::Optimal
    );
    // an error leaves the previous result in place
    let ok = QpProblem::new(&h, &[-1.0, 0.0]);
    assert_eq!(s.solve(&ok, WarmStart::Cold).unwrap(), QpStatus::Optimal);
    let _ = s.solve(&QpProblem::new(&hn, &f), WarmStart::Cold);
    assert_eq!(s.solution().unwrap(), &[1.0, 0.0]);
}

#[test]
fn iteration_limit_is_reported_not_a_point() {
    let d = random_qp(11, 10, 40, 1);
    let mut s = QpSolver::new(
        10,
        40,
        QpSettings {
            max_iter: 1,
            ..QpSettings::default()
        },
    )
    .unwrap();
    let st = s.solve(&d.problem(), WarmStart::Cold).unwrap();
    assert_eq!(st, QpStatus::IterationLimit);
    assert!(s.solution().is_none() && s.multipliers().is_none());
}

/// A fresh-seed finding: our objective 1.66e-8 below Clarabel's, within what
/// our point's 1.06e-11 miss of an active row allows at multipliers of 1.43e3
/// (see `check`); failed before the own-miss allowance.
#[test]
fn own_row_miss_priced_case_18002321245988238697() {
    check(18002321245988238697, 8, 72, 0).unwrap();
}

/// A fresh-seed finding (`scripts/proptest-explore 10`, seed
/// 6595378375827443593): degenerate vertices, IterationLimit where Clarabel
/// solves it.
#[test]
fn degenerate_vertex_case_3576849788407879106() {
    check(3576849788407879106, 12, 79, 2).unwrap();
}
