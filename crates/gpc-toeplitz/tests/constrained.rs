//! Constrained GPC over random models, states and limits: hard limits never
//! violated, infeasibility exactly when the limits conflict, soft output
//! limits never infeasible, agreement with Clarabel on an independently
//! written QP, with the unconstrained law when nothing binds, and warm start
//! equal to cold start.

mod support;

use gpc_toeplitz::{
    Gpc, GpcSettings, Horizons, Limits, ModelDims, MoveOutcome, Past, QpStatus, Reference,
};
use miqp_actuator::{ClarabelQp, ClarabelSettings, QpBackend, QpProblem, WarmStart};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use support::a_from_poles;

#[derive(Debug, Clone)]
struct Case {
    a: Vec<f64>,
    b: Vec<f64>,
    nd: usize,
    hp: usize,
    hc: usize,
    lambda: f64,
    dv_p: Vec<f64>,
    y_p: Vec<f64>,
    v_prev: f64,
    w: Vec<f64>,
    constant_w: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::collection::vec(-0.9f64..0.99, 1..=2),
        prop::collection::vec(0.05f64..1.0, 1..=2),
        0usize..=5,
        1usize..=30,
        1usize..=5,
        0.01f64..2.0,
        any::<bool>(),
    )
        .prop_flat_map(|(poles, b, nd, hp, hc, lambda, constant_w)| {
            let a = a_from_poles(&poles);
            let (np, ny) = (nd + b.len() - 1, a.len() + 1);
            (
                Just((a, b, nd, hp, hc.min(hp), lambda, constant_w)),
                prop::collection::vec(-0.5f64..0.5, np),
                prop::collection::vec(-2.0f64..2.0, ny),
                -2.0f64..2.0,
                prop::collection::vec(-2.0f64..2.0, hp),
            )
        })
        .prop_map(
            |((a, b, nd, hp, hc, lambda, constant_w), dv_p, y_p, v_prev, w)| Case {
                a,
                b,
                nd,
                hp,
                hc,
                lambda,
                dv_p,
                y_p,
                v_prev,
                w,
                constant_w,
            },
        )
}

fn limits() -> impl Strategy<Value = Limits> {
    (
        (any::<bool>(), -3.0f64..0.0, 0.1f64..4.0),
        (any::<bool>(), 0.05f64..1.0),
        (0u8..4, -3.0f64..1.0, 0.0f64..3.0),
    )
        .prop_map(
            |((amp, v_lo, v_span), (rate, dv), (out, y_lo, y_span))| Limits {
                v_min: if amp { v_lo } else { f64::NEG_INFINITY },
                v_max: if amp { v_lo + v_span } else { f64::INFINITY },
                dv_max: if rate { dv } else { f64::INFINITY },
                y_min: if out & 1 == 1 {
                    y_lo
                } else {
                    f64::NEG_INFINITY
                },
                y_max: if out & 2 == 2 {
                    y_lo + y_span
                } else {
                    f64::INFINITY
                },
            },
        )
}

impl Case {
    fn gpc(&self) -> Gpc {
        let dims = ModelDims {
            na: self.a.len(),
            nb: self.b.len(),
            nd_max: self.nd,
        };
        let settings = GpcSettings {
            lambda: self.lambda,
            ..GpcSettings::default()
        };
        let mut g = Gpc::new(dims, Horizons::after_dead_time(self.hp, self.hc), settings).unwrap();
        g.update_model(&self.a, &self.b).unwrap();
        g
    }

    fn past(&self) -> Past<'_> {
        Past {
            dv: &self.dv_p,
            y: &self.y_p,
            v: self.v_prev,
        }
    }

    fn reference(&self) -> Reference<'_> {
        if self.constant_w {
            Reference::Constant(self.w[0])
        } else {
            Reference::Profile(&self.w)
        }
    }

    fn w_vec(&self) -> DVector<f64> {
        DVector::from_fn(self.hp, |i, _| {
            if self.constant_w {
                self.w[0]
            } else {
                self.w[i]
            }
        })
    }

    /// The free response from the public prediction matrices.
    fn free(&self, g: &Gpc) -> DVector<f64> {
        let p = g.prediction();
        p.p() * DVector::from_column_slice(&self.dv_p)
            + p.q() * DVector::from_column_slice(&self.y_p)
    }
}

/// The hard limits hold for the plan, up to the rounding of the sums.
fn check_hard(plan: &[f64], v_prev: f64, l: &Limits) -> Result<(), TestCaseError> {
    let tol = 1e-12 * (1.0 + v_prev.abs());
    let mut v = v_prev;
    for &dv in plan {
        prop_assert!(dv.abs() <= l.dv_max + tol, "rate: |{dv}| > {}", l.dv_max);
        v += dv;
        prop_assert!(
            v >= l.v_min - tol && v <= l.v_max + tol,
            "amplitude: {v} outside [{}, {}]",
            l.v_min,
            l.v_max
        );
    }
    Ok(())
}

/// `J` as a function of `(Δv_f, s)`.
type Cost = Box<dyn Fn(&[f64]) -> f64>;

/// The same problem, written independently as `min J` over `(Δv_f, s)`
/// with every limit a general row `aᵢᵀx ≤ bᵢ` (`J` un-halved), solved by
/// Clarabel.
struct Independent {
    /// Clarabel's `(Δv_f, s)`.
    x: Vec<f64>,
    /// `J` as a function of `(Δv_f, s)`.
    cost: Cost,
    /// What the mathematics guarantees of an answer `x`, see [`Independent::bounds`].
    rows: Vec<(Vec<f64>, f64)>,
    multipliers: Vec<f64>,
    /// The smallest eigenvalue and the condition number of `J`'s Hessian.
    mu: f64,
    kappa: f64,
}

impl Independent {
    /// `(J tolerance, x tolerance)` of a QP answer `x` (plan and slack).
    /// With `x* `, `λ*` the solution and Clarabel's multipliers and
    /// `δ = x − x*`, the Lagrangian `L = J + λ*ᵀ(Ax − b)` is minimal at `x*`
    /// with `L(x*) = J*`, so `J(x) − J* = −λ*ᵀ(Ax − b) + ½δᵀ∇²Jδ` and
    /// `(μ/2)‖δ‖² ≤ J(x) − J* + λ*ᵀ(Ax − b)`. An `x` optimal on its own
    /// working set (a QP's answer) has `J(x) ≤ J*` up to the residual of
    /// those rows, which sit where `λ* > 0`. Hence, with
    /// `B = Σᵢ λ*ᵢ |aᵢᵀx − bᵢ|` (what the QP's primal tolerance and rounding
    /// leave on the rows that bind), `|J(x) − J*| ≤ B` and
    /// `‖δ‖ ≤ √(4B/μ)` (both terms of the second inequality at most `B`):
    /// nearly parallel binding rows (an output settling on its limit) turn
    /// a violation within tolerance into a distance in `x` far above it.
    /// The floor is the rounding of a solve, `ε_r = (n + m)·ε·κ` relative to
    /// `x*`, and in `J` the gradient `‖Σλ*ᵢaᵢ‖` times it plus `ε_r |J*|` of
    /// evaluating `J`.
    fn bounds(&self, x: &[f64]) -> (f64, f64) {
        let b: f64 = self
            .rows
            .iter()
            .zip(&self.multipliers)
            .map(|((a, bi), lam)| {
                lam.max(0.0) * (a.iter().zip(x).map(|(ai, xi)| ai * xi).sum::<f64>() - bi).abs()
            })
            .sum();
        let n = self.x.len();
        let floor_x = (n + self.rows.len()) as f64
            * f64::EPSILON
            * self.kappa
            * self.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let grad: f64 = (0..n)
            .map(|j| {
                self.rows
                    .iter()
                    .zip(&self.multipliers)
                    .map(|((a, _), lam)| lam.max(0.0) * a[j])
                    .sum::<f64>()
                    .powi(2)
            })
            .sum::<f64>()
            .sqrt();
        let j_star = (self.cost)(&self.x).abs().max(1.0);
        (
            b + grad * floor_x + floor_x * j_star,
            (4.0 * b / self.mu).sqrt() + floor_x,
        )
    }
}

/// Both answers `(plan, slack)` of one problem are within what
/// [`Independent::bounds`] guarantees of each other, in `J` and in `x`.
fn same_solution(ind: &Independent, a: &[f64], b: &[f64]) -> Result<(), TestCaseError> {
    let ((ja_tol, xa_tol), (jb_tol, xb_tol)) = (ind.bounds(a), ind.bounds(b));
    let (ja, jb) = ((ind.cost)(a), (ind.cost)(b));
    prop_assert!(
        (ja - jb).abs() <= ja_tol + jb_tol,
        "J {ja} vs {jb} (tolerance {})",
        ja_tol + jb_tol
    );
    for (x, y) in a.iter().zip(b) {
        prop_assert!(
            (x - y).abs() <= xa_tol + xb_tol,
            "{a:?} vs {b:?} (tolerance {})",
            xa_tol + xb_tol
        );
    }
    Ok(())
}

/// `None` when Clarabel does not reach its tolerance (on some problems
/// along a drifting sequence it stops at its iteration limit).
fn clarabel_plan(case: &Case, g: &Gpc, l: &Limits) -> Option<Independent> {
    let (hp, hc) = (case.hp, case.hc);
    let st = g.settings();
    let h = g.prediction().h().clone();
    let e = case.w_vec() - case.free(g);
    let n = hc + 1;
    let mut hess = DMatrix::zeros(n, n);
    hess.view_mut((0, 0), (hc, hc))
        .copy_from(&((h.transpose() * &h + DMatrix::identity(hc, hc) * case.lambda) * 2.0));
    let slack = l.has_output_limits();
    // Without output limits the slack is pinned to 0 by its rows below.
    hess[(hc, hc)] = 2.0 * st.slack_quadratic;
    let mut lin = DVector::zeros(n);
    lin.rows_mut(0, hc).copy_from(&(-2.0 * h.transpose() * &e));
    lin[hc] = st.slack_linear;
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for i in 0..hc {
        let mut up = vec![0.0; n];
        up[i] = 1.0;
        rows.push((up.clone(), l.dv_max));
        rows.push((up.iter().map(|x| -x).collect(), l.dv_max));
        let cum: Vec<f64> = (0..n).map(|j| if j <= i { 1.0 } else { 0.0 }).collect();
        rows.push((cum.clone(), l.v_max - case.v_prev));
        rows.push((cum.iter().map(|x| -x).collect(), case.v_prev - l.v_min));
    }
    let free = case.free(g);
    for r in 0..hp {
        let mut up: Vec<f64> = (0..hc).map(|j| h[(r, j)]).collect();
        up.push(-1.0);
        let mut lo: Vec<f64> = (0..hc).map(|j| -h[(r, j)]).collect();
        lo.push(-1.0);
        rows.push((up, l.y_max - free[r]));
        rows.push((lo, free[r] - l.y_min));
    }
    let mut s_row = vec![0.0; n];
    s_row[hc] = -1.0;
    rows.push((s_row.clone(), 0.0));
    if !slack {
        s_row[hc] = 1.0;
        rows.push((s_row, 0.0));
    }
    rows.retain(|(_, b)| b.is_finite());
    let m = rows.len();
    let a = DMatrix::from_fn(m, n, |i, j| rows[i].0[j]);
    let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
    // Clarabel can stall on the slack's scale (weight 1e4 against a
    // Hessian of order 1: MaxIterations at 200 and 1000 iterations on
    // proptest-explore's case 7e43e32a…): the same QP in s = σ·s' (a change
    // of variable, the rows' multipliers unchanged) is tried for a few σ
    // before giving up.
    let mut solver = ClarabelQp::new(ClarabelSettings::default());
    let mut solved = None;
    for sigma in [1.0, 1e-2, 10.0, 1e-4, 100.0] {
        let scale = |j: usize| if j == hc { sigma } else { 1.0 };
        let hess_s = DMatrix::from_fn(n, n, |i, j| hess[(i, j)] * scale(i) * scale(j));
        let lin_s = DVector::from_fn(n, |i, _| lin[i] * scale(i));
        let a_s = DMatrix::from_fn(m, n, |i, j| a[(i, j)] * scale(j));
        let p = QpProblem::new(hess_s.as_slice(), lin_s.as_slice())
            .with_inequalities(a_s.as_slice(), &b);
        if solver.solve(&p, WarmStart::Cold).unwrap() == QpStatus::Optimal {
            solved = Some((sigma, p.index()));
            break;
        }
    }
    let (sigma, index) = solved?;
    let mut x = solver.solution().unwrap().to_vec();
    x[hc] *= sigma;
    // s ≥ 0 holds in Clarabel's answer only to its tolerance, and ρ_l = 1e4
    // turns an s of −1e-11 into −1e-7 of cost: compare at the feasible s.
    x[hc] = x[hc].max(0.0);
    let multipliers: Vec<f64> = (0..m)
        .map(|i| solver.multipliers().unwrap()[index.row(i)])
        .collect();
    let eig = hess.clone().symmetric_eigen().eigenvalues;
    let (mu, top) = (eig.min(), eig.max());
    let cost = move |x: &[f64]| {
        let x = DVector::from_column_slice(x);
        0.5 * x.dot(&(&hess * &x)) + lin.dot(&x) + e.dot(&e)
    };
    Some(Independent {
        x,
        cost: Box::new(cost),
        rows,
        multipliers,
        mu,
        kappa: top / mu,
    })
}

fn conflicting(l: &Limits, v_prev: f64) -> bool {
    v_prev - l.dv_max > l.v_max || v_prev + l.dv_max < l.v_min
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(500), ..ProptestConfig::default() })]

    #[test]
    fn hard_limits_hold_and_match_clarabel(case in case(), l in limits()) {
        let mut g = case.gpc();
        let out: MoveOutcome = g.constrained_move(&case.past(), case.reference(), &l).unwrap();
        prop_assert_ne!(out.status, QpStatus::IterationLimit);
        prop_assert_eq!(out.status == QpStatus::PrimalInfeasible, conflicting(&l, case.v_prev));
        if out.status == QpStatus::Optimal {
            check_hard(g.plan(), case.v_prev, &l)?;
            prop_assert!((out.dv - g.plan()[0]).abs() == 0.0);
            prop_assert!((out.v - (case.v_prev + out.dv)).abs() < 1e-15);
            // Optimal against an independent solver: no worse a cost than
            // Clarabel's (to its tolerance), and near its plan when the slack
            // is off. The plan comparison is looser than the cost's: in flat
            // directions of J (slow plants, small λ) an interior point's
            // 1e-10 gap leaves ~1e-5 in x; with the slack on, the plan can
            // sit at a kink of the largest violation.
            let Independent { x: want, cost, .. } = clarabel_plan(&case, &g, &l).expect("Clarabel solves it");
            let mut ours = g.plan().to_vec();
            ours.push(out.slack);
            let (j_ours, j_theirs) = (cost(&ours), cost(&want));
            prop_assert!(j_ours <= j_theirs + 1e-7 * j_theirs.abs().max(1.0), "J {j_ours} > Clarabel's {j_theirs}");
            prop_assert!(j_theirs <= j_ours + 1e-6 * j_ours.abs().max(1.0), "J {j_ours} << Clarabel's {j_theirs}");
            if !out.slack_active() {
                let scale = want.iter().fold(1.0f64, |s, x| s.max(x.abs()));
                for (x, y) in g.plan().iter().zip(&want) {
                    prop_assert!((x - y).abs() < 1e-4 * scale, "plan {:?} vs Clarabel {:?}", g.plan(), want);
                }
            }
            // The slack covers the largest predicted violation of the soft limits.
            let yhat = g.prediction().h() * DVector::from_column_slice(g.plan()) + case.free(&g);
            let viol = yhat.iter().fold(0.0f64, |s, &y| s.max(l.y_min - y).max(y - l.y_max));
            prop_assert!(viol <= out.slack + 1e-7, "violation {viol} > slack {}", out.slack);
            prop_assert_eq!(out.slack_active(), out.slack > 0.0);
        }
    }

    #[test]
    fn output_limits_alone_are_never_infeasible(case in case(), y0 in -50.0f64..50.0, span in 0.0f64..1.0) {
        let mut g = case.gpc();
        let l = Limits { y_min: y0, y_max: y0 + span, ..Limits::NONE };
        let out = g.constrained_move(&case.past(), case.reference(), &l).unwrap();
        prop_assert_eq!(out.status, QpStatus::Optimal);
        let one_sided = Limits { y_max: y0, ..Limits::NONE };
        let out = g.constrained_move(&case.past(), case.reference(), &one_sided).unwrap();
        prop_assert_eq!(out.status, QpStatus::Optimal);
    }

    #[test]
    fn inactive_limits_give_the_unconstrained_law(case in case(), margin in 0.01f64..1.0) {
        let mut g = case.gpc();
        let free_move = g.unconstrained_move(&case.past(), case.reference()).unwrap();
        // The full unconstrained plan and its predictions, by nalgebra.
        let h = g.prediction().h().clone();
        let s = h.transpose() * &h + DMatrix::identity(case.hc, case.hc) * case.lambda;
        let plan = s.lu().solve(&(h.transpose() * (case.w_vec() - case.free(&g)))).unwrap();
        prop_assert!((plan[0] - free_move).abs() < 1e-9 * plan[0].abs().max(1.0));
        let yhat = &h * &plan + case.free(&g);
        let mut v = case.v_prev;
        let (mut v_lo, mut v_hi) = (v, v);
        for &dv in plan.iter() {
            v += dv;
            v_lo = v_lo.min(v);
            v_hi = v_hi.max(v);
        }
        let l = Limits {
            v_min: v_lo - margin,
            v_max: v_hi + margin,
            dv_max: plan.amax() + margin,
            y_min: yhat.min() - margin,
            y_max: yhat.max() + margin,
        };
        let out = g.constrained_move(&case.past(), case.reference(), &l).unwrap();
        prop_assert_eq!(out.status, QpStatus::Optimal);
        prop_assert_eq!(out.slack, 0.0);
        for (x, y) in g.plan().iter().zip(plan.iter()) {
            prop_assert!((x - y).abs() < 1e-9 * plan.amax().max(1.0), "{:?} vs {}", g.plan(), plan);
        }
    }

    #[test]
    fn warm_start_gives_the_cold_solution(case in case(), l in limits(), nudge in prop::collection::vec(-0.2f64..0.2, 3)) {
        let mut warm = case.gpc();
        warm.constrained_move(&case.past(), case.reference(), &l).unwrap();
        let mut next = case.clone();
        next.y_p[0] += nudge[0];
        next.v_prev += nudge[1];
        if let Some(d) = next.dv_p.first_mut() { *d += nudge[2]; }
        let a = warm.constrained_move(&next.past(), next.reference(), &l).unwrap();
        let mut cold = case.gpc();
        let b = cold.constrained_move(&next.past(), next.reference(), &l).unwrap();
        prop_assert_eq!(a.status, b.status);
        if a.status == QpStatus::Optimal {
            // One solution (J is strictly convex), which both meet to the
            // QP's tolerance.
            let mut xa = warm.plan().to_vec();
            xa.push(a.slack);
            let mut xb = cold.plan().to_vec();
            xb.push(b.slack);
            same_solution(&clarabel_plan(&next, &cold, &l).expect("Clarabel solves it"), &xa, &xb)?;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(48), ..ProptestConfig::default() })]

    /// One controller through a sequence of samples whose model and limits
    /// change now and then (so the QP's rows are kept, grown and rebuilt,
    /// and warm starts cross those changes): every move has a fresh
    /// controller's plan (its cost, with the slack on) and meets the hard
    /// limits. (The fresh solve is checked against Clarabel above; along a
    /// drifting sequence Clarabel itself can stop at its iteration limit.)
    #[test]
    fn a_sequence_with_changing_models_and_limits_matches_fresh_solves(
        case in case(),
        steps in prop::collection::vec(
            (any::<bool>(), -0.05f64..0.05, limits(), any::<bool>(), -0.3f64..0.3),
            12,
        ),
    ) {
        let mut g = case.gpc();
        let mut cur = case.clone();
        let mut l = Limits::NONE;
        for (change_model, da, new_limits, change_limits, dy) in steps {
            if change_model {
                // A new gain, the poles kept within those of `case()`.
                cur.b[0] = (cur.b[0] * (1.0 + 4.0 * da)).max(0.05);
                g.update_model(&cur.a, &cur.b).unwrap();
            }
            if change_limits {
                l = new_limits;
            }
            let out = g.constrained_move(&cur.past(), cur.reference(), &l).unwrap();
            let mut fresh = cur.gpc();
            let cold = fresh.constrained_move(&cur.past(), cur.reference(), &l).unwrap();
            prop_assert_eq!(out.status, cold.status);
            prop_assert_ne!(out.status, QpStatus::IterationLimit);
            if out.status == QpStatus::Optimal {
                check_hard(g.plan(), cur.v_prev, &l)?;
                // The same solution as a fresh solve, to the QP's tolerance.
                let mut xa = g.plan().to_vec();
                xa.push(out.slack);
                let mut xb = fresh.plan().to_vec();
                xb.push(cold.slack);
                if let Some(ind) = clarabel_plan(&cur, &fresh, &l) {
                    same_solution(&ind, &xa, &xb)?;
                }
            }
            // The next sample: the move applied, the output nudged.
            let dv = if out.status == QpStatus::Optimal { out.dv } else { 0.0 };
            if !cur.dv_p.is_empty() {
                cur.dv_p.rotate_right(1);
                cur.dv_p[0] = dv;
            }
            cur.y_p.rotate_right(1);
            cur.y_p[0] = cur.y_p[1] + dy;
            cur.v_prev += dv;
        }
    }
}

#[test]
fn failed_qp_falls_back_to_the_shifted_plan() {
    let case = Case {
        a: vec![0.8],
        b: vec![0.2],
        nd: 1,
        hp: 8,
        hc: 3,
        lambda: 0.1,
        dv_p: vec![0.0],
        y_p: vec![0.0, 0.0],
        v_prev: 0.0,
        w: vec![1.0; 8],
        constant_w: true,
    };
    let mut g = case.gpc();
    let ok = g
        .constrained_move(
            &case.past(),
            case.reference(),
            &Limits {
                dv_max: 0.3,
                ..Limits::NONE
            },
        )
        .unwrap();
    assert_eq!(ok.status, QpStatus::Optimal);
    let plan = g.plan().to_vec();
    // v(k−1) = 10 with v ≤ 1 and |Δv| ≤ 0.3: no move can satisfy both.
    let stuck = Past {
        v: 10.0,
        ..case.past()
    };
    let l = Limits {
        v_max: 1.0,
        dv_max: 0.3,
        ..Limits::NONE
    };
    let out = g.constrained_move(&stuck, case.reference(), &l).unwrap();
    assert_eq!(out.status, QpStatus::PrimalInfeasible);
    assert_eq!(g.plan(), &[plan[1], plan[2], 0.0]);
    assert_eq!(out.dv, plan[1]);
}
