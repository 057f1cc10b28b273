//! The mode-sequence solver of the backlash MIQP against the generic
//! branch-and-bound and against enumeration of every binary fixing (`4^hc`,
//! the δ↑ = δ↓ = 1 ones included) with the dense QP, on random instances:
//! random limits, dead band, rate limit comparable to it, actuator states
//! consistent with the backlash (and, some, arbitrary ones that can make
//! every sequence infeasible), signed slope K and a GPC-like cost.

// Index loops mirror the subscripts of the constraint rows.
#![allow(clippy::needless_range_loop)]

use miqp_actuator::{
    BacklashMld, BacklashModes, MiqpSettings, MiqpSolver, MiqpStatus, Mode, ModeProblem,
    ModeStatus, ModesError, QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart,
};
use proptest::prelude::*;

mod captured;
#[path = "../benches/common/fixings.rs"]
mod fixings;
mod support;
use fixings::min_over_fixings;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;
use support::{random_spd, Rng};

struct Instance {
    mld: BacklashMld,
    hc: usize,
    u: (f64, f64, f64, f64),
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    u_c_prev: f64,
    u_a_prev: f64,
}

impl Instance {
    fn problem(&self) -> QpProblem<'_> {
        QpProblem::new(&self.h, &self.f)
            .with_inequalities(&self.a, &self.b)
            .with_bounds(&self.lb, &self.ub)
    }
    fn modes(&self) -> BacklashModes {
        let (u_min, u_max, w, du) = self.u;
        BacklashModes::new(self.hc, u_min, u_max, w, du).unwrap()
    }
    fn mode_problem(&self) -> ModeProblem<'_> {
        ModeProblem::new(&self.h, &self.f, self.u_c_prev, self.u_a_prev)
    }
    /// A scale of the cost: `|f|·R + |H|·R²`.
    fn scale(&self) -> f64 {
        let r = self.u.1 - self.u.0;
        let hm = self.h.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let fm = self.f.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        fm * r + hm * r * r
    }
}

/// `rho = None`: the cost with ρ = 0 (`2·J(ρ=1) − J(ρ=2)`, the cost being
/// affine in ρ), only semidefinite.
fn instance(seed: u64, hc: usize, consistent: bool, rho: Option<f64>) -> Instance {
    let mut r = Rng(seed ^ 0x9e3779b97f4a7c15);
    let u_min = -1.0 + 2.0 * r.uniform();
    let range = 0.5 + 2.0 * r.uniform();
    let u_max = u_min + range;
    let w = range * (0.005 + 0.15 * r.uniform());
    let du = if r.uniform() < 0.1 {
        f64::INFINITY
    } else {
        w * (0.3 + 2.7 * r.uniform())
    };
    let half = 0.5 * w;
    let (u_a_prev, u_c_prev) = if consistent {
        let ua = u_min + half + (range - w) * r.uniform();
        // the command in the band, often at an edge
        let s = match (r.uniform() * 4.0) as usize {
            0 => 1.0,
            1 => -1.0,
            _ => 2.0 * r.uniform() - 1.0,
        };
        (ua, (ua + s * half).clamp(u_min, u_max))
    } else {
        (
            u_min + range * (4.0 * r.uniform() - 1.5),
            u_min + range * (4.0 * r.uniform() - 1.5),
        )
    };
    let mld = BacklashMld::new(hc, u_min, u_max, w, du).unwrap();
    let (n, m) = (mld.n(), mld.m());
    let h_g = random_spd(&mut r, hc, hc + 2, 0.2);
    let f_g: Vec<f64> = (0..hc).map(|_| 2.0 * r.normal()).collect();
    // K = 0 leaves the u_a block of H zero, which the generic QP refuses
    // (not positive definite); only the ρ = 0 instances (Clarabel) have it
    let k = if rho.is_none() && r.uniform() < 0.2 {
        0.0
    } else {
        (0.05 + 2.95 * r.uniform()) * if r.uniform() < 0.5 { -1.0 } else { 1.0 }
    };
    let eps = 1e-6;
    let (mut h, mut f) = (vec![0.0; n * n], vec![0.0; n]);
    match rho {
        Some(rho) => mld
            .cost_to(&h_g, &f_g, k, u_c_prev, u_a_prev, rho, eps, &mut h, &mut f)
            .unwrap(),
        None => {
            let (mut h2, mut f2) = (vec![0.0; n * n], vec![0.0; n]);
            mld.cost_to(&h_g, &f_g, k, u_c_prev, u_a_prev, 1.0, eps, &mut h, &mut f)
                .unwrap();
            mld.cost_to(
                &h_g, &f_g, k, u_c_prev, u_a_prev, 2.0, eps, &mut h2, &mut f2,
            )
            .unwrap();
            for (a, b) in h.iter_mut().zip(&h2).chain(f.iter_mut().zip(&f2)) {
                *a = 2.0 * *a - b;
            }
        }
    }
    let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
    mld.rows_to(u_c_prev, u_a_prev, &mut a, &mut b).unwrap();
    let (mut lb, mut ub) = (vec![0.0; n], vec![0.0; n]);
    mld.bounds_to(&mut lb, &mut ub).unwrap();
    Instance {
        mld,
        hc,
        u: (u_min, u_max, w, du),
        h,
        f,
        a,
        b,
        lb,
        ub,
        u_c_prev,
        u_a_prev,
    }
}

/// The minimum over all `4^hc` binary fixings of the MLD's QP, by `backend`.
fn enumerate(d: &Instance, backend: &mut dyn QpBackend) -> Option<f64> {
    let mut bins = vec![0; 2 * d.hc];
    d.mld.binaries_to(&mut bins);
    min_over_fixings(&d.h, &d.f, &d.a, &d.b, &d.lb, &d.ub, &bins, backend)
}

/// `x` meets the MLD rows and bounds, its binaries are 0/1 in the returned
/// modes, and the objective is `½xᵀHx + fᵀx`.
fn check_point(d: &Instance, s: &BacklashModes) {
    let x = s.x().unwrap();
    let p = d.problem();
    let viol = p.max_violation(x);
    assert!(viol <= 1e-12 * (1.0 + d.scale()), "violation {viol:e}");
    let o = s.objective().unwrap();
    assert!((o - p.objective(x)).abs() <= 1e-14 * (1.0 + d.scale()));
    for (i, m) in s.modes().unwrap().iter().enumerate() {
        let (up, down) = m.binaries();
        assert_eq!((x[d.mld.up(i)], x[d.mld.down(i)]), (up, down));
        assert_eq!(x[d.mld.command(i)], s.commands().unwrap()[i]);
        assert_eq!(x[d.mld.output(i)], s.outputs().unwrap()[i]);
    }
}

fn tight_miqp(n: usize, m: usize) -> MiqpSolver {
    let settings = MiqpSettings {
        gap_abs: 0.0,
        gap_rel: 1e-12,
        ..MiqpSettings::default()
    };
    MiqpSolver::new(n, m, settings).unwrap()
}

/// Agreement of the mode solver (with and without incumbent) with the
/// enumeration by Clarabel (interior point, to its tolerance on every row),
/// to 1e-9 of the cost's scale; with the generic branch-and-bound and the
/// enumeration by the dense QP to 1e-5 only: their points meet the big-M
/// rows to the dense QP's a-posteriori tolerance, 1e-6 of each row's scale,
/// which moves their objective either way. Violations of ~1e-8 were the
/// rule (so this was 1e-7), but a case replayed from proptest-explore's
/// seed 5839004361418692429 met a row to 9.4e-7 and moved the objective by
/// 9.2e-6; the mode search matched Clarabel there to 1e-9.
fn agree(d: &Instance, incumbent: &[Mode]) {
    let (n, m) = (d.mld.n(), d.mld.m());
    let mut modes = d.modes();
    let mut qp = QpSolver::new(n, m, QpSettings::default()).unwrap();
    let brute = enumerate(d, &mut qp);
    let clarabel = enumerate_clarabel(d, 0..1u32 << (2 * d.hc));
    let mut bins = vec![0; 2 * d.hc];
    d.mld.binaries_to(&mut bins);
    let mut bb = tight_miqp(n, m);
    let generic = bb.solve(&d.problem(), &bins, None).unwrap();
    let tol = 1e-9 * (1.0 + d.scale());
    for inc in [None, Some(incumbent)] {
        let status = modes.solve(&d.mode_problem(), inc).unwrap();
        match brute {
            None => {
                assert_eq!(status, ModeStatus::Infeasible);
                assert_eq!(generic, MiqpStatus::Infeasible);
                assert!(clarabel.is_none());
                assert!(modes.x().is_none() && modes.objective().is_none());
            }
            Some(best) => {
                assert_eq!(status, ModeStatus::Optimal);
                check_point(d, &modes);
                let o = modes.objective().unwrap();
                let c = clarabel.unwrap();
                assert!((o - c).abs() <= tol, "modes {o} Clarabel {c}");
                assert_eq!(generic, MiqpStatus::Optimal);
                let g = bb.objective().unwrap();
                for (what, r) in [("enumeration", best), ("generic", g)] {
                    assert!(
                        (o - r).abs() <= 1e-5 * (1.0 + d.scale()),
                        "modes {o} {what} {r}"
                    );
                }
                assert!(modes.leaves() + modes.pruned() == 3usize.pow(d.hc as u32));
            }
        }
    }
}

fn random_sequence(seed: u64, hc: usize) -> Vec<Mode> {
    let mut r = Rng(seed);
    (0..hc)
        .map(|_| Mode::ALL[(r.uniform() * 3.0) as usize % 3])
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases::cases(100)))]

    #[test]
    fn hc2_agrees_with_branch_and_bound_and_enumeration(seed in any::<u64>(), lr in -4.0f64..-1.0) {
        let d = instance(seed, 2, true, Some(10f64.powf(lr)));
        agree(&d, &random_sequence(seed, 2));
    }

    #[test]
    fn hc1_and_hc3_agree(seed in any::<u64>(), three in any::<bool>(), lr in -3.0f64..-1.0) {
        let hc = if three { 3 } else { 1 };
        let d = instance(seed, hc, true, Some(10f64.powf(lr)));
        agree(&d, &random_sequence(seed, hc));
    }

    #[test]
    fn arbitrary_states_agree_including_infeasible(seed in any::<u64>(), hc in 1usize..=3) {
        let d = instance(seed, hc, false, Some(1e-2));
        agree(&d, &random_sequence(seed, hc));
    }
}

/// Every mode sequence whose MLD QP (over all `4hc` variables, the
/// sequence's binaries fixed) the dense QP solves, with its objective and
/// the fixing as a mask over [`BacklashMld::binaries_to`]'s order: the brute
/// force that [`BacklashModes`]' depth-first search (feasibility of the
/// prefixes, reduced leaves) must reproduce.
fn enumerate_sequences(d: &Instance) -> Vec<(f64, u32)> {
    let (n, m, hc) = (d.mld.n(), d.mld.m(), d.hc);
    let mut bins = vec![0; 2 * hc];
    d.mld.binaries_to(&mut bins);
    let mut qp = QpSolver::new(n, m, QpSettings::default()).unwrap();
    let mut solved = Vec::new();
    for code in 0..3usize.pow(hc as u32) {
        let (mut lb, mut ub) = (d.lb.clone(), d.ub.clone());
        let mut c = code;
        for i in 0..hc {
            let (up, down) = Mode::ALL[c % 3].binaries();
            c /= 3;
            (lb[d.mld.up(i)], ub[d.mld.up(i)]) = (up, up);
            (lb[d.mld.down(i)], ub[d.mld.down(i)]) = (down, down);
        }
        let q = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&d.a, &d.b)
            .with_bounds(&lb, &ub);
        if qp.solve(&q, WarmStart::Cold).unwrap() == QpStatus::Optimal {
            let mask = (0..bins.len()).fold(0u32, |mk, t| mk | ((lb[bins[t]] as u32) << t));
            solved.push((qp.objective().unwrap(), mask));
        }
    }
    solved
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases::cases(24)))]

    /// Plans of 5 to 7 moves (the chapter 5 plan has 6): the optimum of the
    /// depth-first mode search equals the brute force over all `3^hc`
    /// sequences, consistent states and arbitrary ones (some infeasible),
    /// with and without an incumbent: to 1e-9 of the cost's scale against
    /// Clarabel (tight tolerances) on every sequence the dense QP puts
    /// within 1e-5 of its best, as in `agree`. The dense QP alone is not
    /// that exact: it meets the big-M rows to its a-posteriori tolerance,
    /// and on `seed = 7247070660658431047, hc = 6` (proptest-explore's seed
    /// 5839004361418692429) its best sequence, the mode search's, violated
    /// one by 9.4e-7, which put its objective 3.7e-6 below the exact one.
    #[test]
    fn long_plans_agree_with_the_enumeration_of_every_sequence(
        seed in any::<u64>(),
        hc in 5usize..=7,
        consistent in any::<bool>(),
        lr in -3.0f64..-1.0,
    ) {
        let d = instance(seed, hc, consistent, Some(10f64.powf(lr)));
        let solved = enumerate_sequences(&d);
        let best = solved.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
        let near = solved
            .iter()
            .filter(|s| s.0 <= best + 1e-5 * (1.0 + d.scale()))
            .map(|s| s.1);
        let brute = enumerate_clarabel(&d, near);
        prop_assert_eq!(brute.is_some(), !solved.is_empty());
        let mut modes = d.modes();
        let incumbent = random_sequence(seed, hc);
        for inc in [None, Some(&incumbent[..])] {
            let status = modes.solve(&d.mode_problem(), inc).unwrap();
            match brute {
                None => prop_assert_eq!(status, ModeStatus::Infeasible),
                Some(b) => {
                    prop_assert_eq!(status, ModeStatus::Optimal);
                    check_point(&d, &modes);
                    let o = modes.objective().unwrap();
                    prop_assert!((o - b).abs() <= 1e-9 * (1.0 + d.scale()), "modes {} Clarabel {}", o, b);
                    prop_assert_eq!(modes.leaves() + modes.pruned(), 3usize.pow(hc as u32));
                }
            }
        }
    }
}

#[test]
fn arbitrary_states_include_infeasible_ones() {
    // the property above sees both outcomes (so its Infeasible arm is exercised)
    let mut seen = (0, 0);
    for seed in 0..200 {
        let d = instance(seed, 2, false, Some(1e-2));
        match d.modes().solve(&d.mode_problem(), None).unwrap() {
            ModeStatus::Optimal => seen.0 += 1,
            ModeStatus::Infeasible => seen.1 += 1,
            other => panic!("{other:?}"),
        }
    }
    assert!(seen.0 > 20 && seen.1 > 20, "{seen:?}");
}

/// The minimum over the fixings `masks` (bit `t` the value of the `t`-th
/// binary of [`BacklashMld::binaries_to`]; all `4^hc` by default) by
/// Clarabel directly (the crate's Clarabel backend, like the dense QP,
/// refuses a semidefinite `H`).
fn enumerate_clarabel(d: &Instance, masks: impl IntoIterator<Item = u32>) -> Option<f64> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
    };
    let (n, m) = (d.mld.n(), d.mld.m());
    let mut bins = vec![0; 2 * d.hc];
    d.mld.binaries_to(&mut bins);
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for j in 0..n {
        for i in 0..=j {
            if d.h[i + j * n] != 0.0 {
                pi.push(i);
                pj.push(j);
                pv.push(d.h[i + j * n]);
            }
        }
    }
    let pm = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let mut best: Option<f64> = None;
    for mask in masks {
        // rows: the fixed binaries (zero cone), then A x <= b and the bounds
        let (mut ti, mut tj, mut tv, mut rhs) = (vec![], vec![], vec![], vec![]);
        for (t, &i) in bins.iter().enumerate() {
            ti.push(rhs.len());
            tj.push(i);
            tv.push(1.0);
            rhs.push((mask >> t & 1) as f64);
        }
        let me = rhs.len();
        for r in 0..m {
            for j in 0..n {
                if d.a[r + j * m] != 0.0 {
                    ti.push(rhs.len());
                    tj.push(j);
                    tv.push(d.a[r + j * m]);
                }
            }
            rhs.push(d.b[r]);
        }
        for i in 0..2 * d.hc {
            for (sign, v) in [(-1.0, -d.lb[i]), (1.0, d.ub[i])] {
                ti.push(rhs.len());
                tj.push(i);
                tv.push(sign);
                rhs.push(v);
            }
        }
        let rows = rhs.len();
        let a = CscMatrix::new_from_triplets(rows, n, ti, tj, tv);
        let cones = [ZeroConeT(me), NonnegativeConeT(rows - me)];
        // tighter than the defaults (1e-8), which leave the optimum ~1e-8 high
        let settings = DefaultSettings {
            verbose: false,
            tol_gap_abs: 1e-12,
            tol_gap_rel: 1e-12,
            tol_feas: 1e-11,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&pm, &d.f, &a, &rhs, &cones, settings).unwrap();
        solver.solve();
        if matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            let o = solver.solution.obj_val;
            best = Some(best.map_or(o, |b: f64| b.min(o)));
        }
    }
    best
}

#[test]
fn semidefinite_cost_agrees_with_clarabel_enumeration() {
    // ρ = 0: a "stay" move leaves its command out of the cost; the leaf is
    // only semidefinite (and with K = 0 so is every leaf)
    for seed in 0..40 {
        let d = instance(seed, 2, true, None);
        let best = enumerate_clarabel(&d, 0..1u32 << (2 * d.hc)).unwrap();
        let mut s = d.modes();
        assert_eq!(
            s.solve(&d.mode_problem(), None).unwrap(),
            ModeStatus::Optimal
        );
        check_point(&d, &s);
        let o = s.objective().unwrap();
        assert!(
            (o - best).abs() <= 1e-9 * (1.0 + d.scale()),
            "{seed}: {o} {best}"
        );
    }
}

#[test]
fn stay_stay_is_optimal_at_the_set_point() {
    // no gradient: the output should hold; the command does not move (ρ > 0)
    let mld = BacklashMld::new(2, 0.0, 1.0, 0.04, 0.05).unwrap();
    let (n, m) = (mld.n(), mld.m());
    let (u_c, u_a) = (0.52, 0.5);
    let (mut h, mut f) = (vec![0.0; n * n], vec![0.0; n]);
    mld.cost_to(
        &[2.0, 0.5, 0.5, 1.0],
        &[0.0, 0.0],
        1.0,
        u_c,
        u_a,
        1e-3,
        1e-6,
        &mut h,
        &mut f,
    )
    .unwrap();
    let mut s = BacklashModes::new(2, 0.0, 1.0, 0.04, 0.05).unwrap();
    let p = ModeProblem::new(&h, &f, u_c, u_a);
    assert_eq!(
        s.solve(&p, Some(&[Mode::Stay, Mode::Stay])).unwrap(),
        ModeStatus::Optimal
    );
    assert_eq!(s.modes().unwrap(), &[Mode::Stay, Mode::Stay]);
    assert!(s
        .commands()
        .unwrap()
        .iter()
        .all(|&c| (c - u_c).abs() < 1e-12));
    assert!(s.outputs().unwrap().iter().all(|&a| a == u_a));
    // the other eight leaves are bounded below by the incumbent (J = 0) or empty
    assert_eq!((s.leaves(), s.pruned()), (1, 8));
    let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
    mld.rows_to(u_c, u_a, &mut a, &mut b).unwrap();
    let (mut lb, mut ub) = (vec![0.0; n], vec![0.0; n]);
    mld.bounds_to(&mut lb, &mut ub).unwrap();
    let q = QpProblem::new(&h, &f)
        .with_inequalities(&a, &b)
        .with_bounds(&lb, &ub);
    assert!(q.max_violation(s.x().unwrap()) <= 1e-15);
}

#[test]
fn output_rate_limit_agrees_with_the_rows_added_to_the_mld() {
    // |u_a(i) − u_a(i−1)| <= du_a as two more rows per move of the MLD
    for seed in 0..60 {
        let d = instance(seed, 2, true, Some(1e-3));
        let du_a = d.u.2 * (0.2 + r01(seed));
        let (n, m) = (d.mld.n(), d.mld.m());
        let m2 = m + 4;
        let mut a = vec![0.0; m2 * n];
        let mut b = vec![0.0; m2];
        for j in 0..n {
            for i in 0..m {
                a[i + j * m2] = d.a[i + j * m];
            }
        }
        b[..m].copy_from_slice(&d.b);
        for i in 0..2 {
            let (r_up, r_dn) = (m + 2 * i, m + 2 * i + 1);
            a[r_up + d.mld.output(i) * m2] = 1.0;
            a[r_dn + d.mld.output(i) * m2] = -1.0;
            if i == 0 {
                b[r_up] = du_a + d.u_a_prev;
                b[r_dn] = du_a - d.u_a_prev;
            } else {
                a[r_up + d.mld.output(0) * m2] = -1.0;
                a[r_dn + d.mld.output(0) * m2] = 1.0;
                b[r_up] = du_a;
                b[r_dn] = du_a;
            }
        }
        let q = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&a, &b)
            .with_bounds(&d.lb, &d.ub);
        let mut bins = [0; 4];
        d.mld.binaries_to(&mut bins);
        let mut bb = tight_miqp(n, m2);
        let generic = bb.solve(&q, &bins, None).unwrap();
        let mut s = d.modes();
        let status = s
            .solve(&d.mode_problem().with_output_rate(du_a), None)
            .unwrap();
        assert_eq!(
            generic == MiqpStatus::Optimal,
            status == ModeStatus::Optimal
        );
        if status == ModeStatus::Optimal {
            assert!(q.max_violation(s.x().unwrap()) <= 1e-12);
            let (o, g) = (s.objective().unwrap(), bb.objective().unwrap());
            // the dense QP's primal tolerance (see `agree`)
            assert!((o - g).abs() <= 1e-7 * (1.0 + d.scale()), "{o} {g}");
        }
    }
}

fn r01(seed: u64) -> f64 {
    Rng(seed.wrapping_mul(31) + 7).uniform()
}

#[test]
fn an_indefinite_leaf_is_reported_not_convex() {
    let mld = BacklashMld::new(2, 0.0, 1.0, 0.04, 0.05).unwrap();
    let n = mld.n();
    let (mut h, f) = (vec![0.0; n * n], vec![0.0; n]);
    h[0] = -1.0; // H_{u_c(0), u_c(0)} < 0
    let mut s = BacklashModes::new(2, 0.0, 1.0, 0.04, 0.05).unwrap();
    let p = ModeProblem::new(&h, &f, 0.5, 0.5);
    assert_eq!(s.solve(&p, None).unwrap(), ModeStatus::NotConvex);
    assert!(s.x().is_none());
    let mut s3 = BacklashModes::new(3, 0.0, 1.0, 0.04, 0.05).unwrap();
    let (h3, f3) = (vec![0.0; 144], vec![0.0; 12]);
    // H = 0: semidefinite, which the hc >= 3 path (Cholesky, QP) refuses
    let p3 = ModeProblem::new(&h3, &f3, 0.5, 0.5);
    assert_eq!(s3.solve(&p3, None).unwrap(), ModeStatus::NotConvex);
}

#[test]
fn bad_input_is_an_error_before_any_work() {
    use ModesError::*;
    assert_eq!(
        BacklashModes::new(0, 0.0, 1.0, 0.1, 0.1).unwrap_err(),
        Horizon { hc: 0 }
    );
    assert_eq!(
        BacklashModes::new(9, 0.0, 1.0, 0.1, 0.1).unwrap_err(),
        Horizon { hc: 9 }
    );
    assert_eq!(
        BacklashModes::new(2, 1.0, 1.0, 0.1, 0.1).unwrap_err(),
        Limits
    );
    assert_eq!(
        BacklashModes::new(2, 0.0, f64::NAN, 0.1, 0.1).unwrap_err(),
        Limits
    );
    assert_eq!(
        BacklashModes::new(2, 0.0, 1.0, 1.0, 0.1).unwrap_err(),
        Parameter { what: "w" }
    );
    assert_eq!(
        BacklashModes::new(2, 0.0, 1.0, -0.1, 0.1).unwrap_err(),
        Parameter { what: "w" }
    );
    assert_eq!(
        BacklashModes::new(2, 0.0, 1.0, 0.1, 0.0).unwrap_err(),
        Parameter { what: "du_max" }
    );
    assert_eq!(
        BacklashModes::new(2, 0.0, 1.0, 0.1, f64::NAN).unwrap_err(),
        Parameter { what: "du_max" }
    );
    let mut s = BacklashModes::new(2, 0.0, 1.0, 0.04, 0.05).unwrap();
    let mut h = vec![0.0; 64];
    for i in 0..8 {
        h[i + 8 * i] = 1.0;
    }
    let f = vec![0.0; 8];
    assert_eq!(
        s.solve(&ModeProblem::new(&h, &f, 0.5, 0.5), None).unwrap(),
        ModeStatus::Optimal
    );
    let e = |s: &mut BacklashModes, p: ModeProblem<'_>, inc: Option<&[Mode]>| {
        s.solve(&p, inc).unwrap_err()
    };
    assert_eq!(
        e(&mut s, ModeProblem::new(&h[..63], &f, 0.5, 0.5), None),
        Dimension {
            what: "h",
            expected: 64,
            got: 63
        }
    );
    assert_eq!(
        e(&mut s, ModeProblem::new(&h, &f[..7], 0.5, 0.5), None),
        Dimension {
            what: "f",
            expected: 8,
            got: 7
        }
    );
    assert_eq!(
        e(
            &mut s,
            ModeProblem::new(&h, &f, 0.5, 0.5),
            Some(&[Mode::Up])
        ),
        Dimension {
            what: "incumbent",
            expected: 2,
            got: 1
        }
    );
    let mut hn = h.clone();
    hn[9] = f64::INFINITY;
    assert_eq!(
        e(&mut s, ModeProblem::new(&hn, &f, 0.5, 0.5), None),
        NonFinite { what: "h" }
    );
    let mut fnan = f.clone();
    fnan[3] = f64::NAN;
    assert_eq!(
        e(&mut s, ModeProblem::new(&h, &fnan, 0.5, 0.5), None),
        NonFinite { what: "f" }
    );
    assert_eq!(
        e(&mut s, ModeProblem::new(&h, &f, f64::NAN, 0.5), None),
        NonFinite { what: "u_prev" }
    );
    assert_eq!(
        e(&mut s, ModeProblem::new(&h, &f, 0.5, f64::INFINITY), None),
        NonFinite { what: "u_prev" }
    );
    for bad in [0.0, -1.0, f64::NAN] {
        assert_eq!(
            e(
                &mut s,
                ModeProblem::new(&h, &f, 0.5, 0.5).with_output_rate(bad),
                None
            ),
            Parameter { what: "du_a_max" }
        );
    }
    let mut ha = h.clone();
    ha[1] = 0.5; // H_10 without H_01
    assert_eq!(
        e(&mut s, ModeProblem::new(&ha, &f, 0.5, 0.5), None),
        NotSymmetric { row: 0, col: 1 }
    );
    // the solution of the last successful solve is untouched by the errors
    assert!(s.objective().is_some());
}

#[test]
fn incumbent_first_prunes_leaves() {
    // on consistent random instances, starting from the optimal sequence
    // solves no more leaves than the fixed order does
    let mut totals = (0, 0);
    for seed in 0..100 {
        let d = instance(seed, 2, true, Some(1e-3));
        let mut s = d.modes();
        assert_eq!(
            s.solve(&d.mode_problem(), None).unwrap(),
            ModeStatus::Optimal
        );
        let (o, leaves, seq) = (
            s.objective().unwrap(),
            s.leaves(),
            s.modes().unwrap().to_vec(),
        );
        assert_eq!(
            s.solve(&d.mode_problem(), Some(&seq)).unwrap(),
            ModeStatus::Optimal
        );
        assert_eq!(s.objective().unwrap(), o);
        assert!(s.leaves() <= leaves);
        totals.0 += leaves;
        totals.1 += s.leaves();
    }
    assert!(totals.1 < totals.0, "{totals:?}");
}

#[test]
fn solves_do_not_allocate() {
    assert!(
        alloc_count::allocations_in(|| {
            std::hint::black_box(vec![1u8; 10]);
        }) >= 1
    );
    for (hc, consistent) in [(2, true), (2, false), (3, true), (3, false), (1, true)] {
        let data: Vec<Instance> = (0..20)
            .map(|s| instance(s, hc, consistent, Some(1e-3)))
            .collect();
        let mut s = data[0].modes();
        let seq = vec![Mode::Up; hc];
        let mut statuses = Vec::with_capacity(2 * data.len());
        let count = alloc_count::allocations_in(|| {
            for d in &data {
                statuses.push(s.solve(&d.mode_problem(), None).unwrap());
                statuses.push(s.solve(&d.mode_problem(), Some(&seq)).unwrap());
                // an error, too
                let _ = s.solve(&d.mode_problem().with_output_rate(-1.0), None);
            }
        });
        assert_eq!(count, 0, "hc = {hc}");
        // the 3 leaves of hc = 3 that need the QP were among them
        assert!(statuses.contains(&ModeStatus::Optimal));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases::cases(200)))]

    /// Any finite data, however extreme (overflowing products, states far
    /// outside the limits, ±∞ rate limits): an `Ok` status, never a panic,
    /// and a solution only with `Optimal`, finite and within the bounds.
    #[test]
    fn extreme_data_never_panics(
        seed in any::<u64>(),
        hc in 1usize..=3,
        exp_h in -300i32..300,
        exp_u in -300i32..300,
        du_inf in any::<bool>(),
    ) {
        let mut r = Rng(seed);
        let n = 4 * hc;
        let mut h = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let v = r.normal() * 10f64.powi(exp_h);
                h[i + j * n] = v;
                h[j + i * n] = v;
            }
        }
        let f: Vec<f64> = (0..n).map(|_| r.normal() * 10f64.powi(exp_h)).collect();
        let du = if du_inf { f64::INFINITY } else { 0.05 };
        let mut s = BacklashModes::new(hc, 0.0, 1.0, 0.04, du).unwrap();
        let (uc, ua) = (r.normal() * 10f64.powi(exp_u), r.normal() * 10f64.powi(exp_u));
        let p = ModeProblem::new(&h, &f, uc, ua).with_output_rate(0.5 + r.uniform());
        let status = s.solve(&p, Some(&vec![Mode::Down; hc])).unwrap();
        prop_assert_eq!(status == ModeStatus::Optimal, s.x().is_some());
        if let Some(x) = s.x() {
            prop_assert!(x[..2 * hc].iter().all(|v| (-1e-12..=1.0 + 1e-12).contains(v)));
            prop_assert!(s.objective().unwrap().is_finite());
        }
    }
}

#[test]
fn infeasible_instance_found_by_a_fresh_seed_is_proven_infeasible() {
    // issue 17, (seed, hc) = (414501170912406235, 2): the dense QP hits its
    // iteration limit on the root relaxation (it cycles, multipliers near
    // 1e12), and the branch-and-bound stopped there with LimitNoSolution
    // although every fixing is infeasible (two more such cases, hc = 2 and 3,
    // are in the regressions file)
    let (seed, hc) = (414501170912406235, 2);
    let d = instance(seed, hc, false, Some(1e-2));
    agree(&d, &random_sequence(seed, hc));
}

/// Plans of the chapter 5 loop where nearly every feasible leaf ties with
/// the best (the output held, or moved down at the rate limit, by many
/// sequences with the same commands; `tests/data/backlash_plans.txt`):
/// at 53cccd7 the search solved 62 leaves on the first (and failed there),
/// every tie it could not bound off by a few ulps. Now at most 4 on each
/// (1 or 2), and the
/// optimum is the brute force's over all 729 sequences (Clarabel on the
/// near-best ones, as in the long plans above). The captured output rate
/// limit is far above the command's (the output moves at most as far as
/// the command), so the MLD rows without it are the same problem.
#[test]
fn captured_plans_with_ties_solve_few_leaves() {
    captured_plans_agree(include_str!("data/backlash_plans.txt"), 3, 4);
}

/// The plans of the chapter 5 loop with the most leaf QPs (40 to 52 ties
/// of the best each; `tests/data/backlash_worst_plans.txt`), where nearly
/// all the work is the difference QP of `backlash_modes/difference_qp.rs`:
/// the optimum is the brute force's over all 729 sequences.
#[test]
fn captured_worst_plans_agree_with_the_brute_force() {
    captured_plans_agree(include_str!("data/backlash_worst_plans.txt"), 6, 729);
}

/// Each plan of `text` (the format of `tests/data/backlash_plans.txt`),
/// solved with and without its incumbent: optimal, the brute force's
/// optimum, every leaf solved or pruned and at most `max_leaves` solved.
fn captured_plans_agree(text: &str, count: usize, max_leaves: usize) {
    let plans = captured::plans(text);
    assert_eq!(plans.len(), count);
    for captured::CapturedPlan {
        hc,
        v,
        incumbent,
        h,
        f,
    } in plans
    {
        let [u_min, u_max, w, du, u_c_prev, u_a_prev, du_a_max] = v;
        assert!(du_a_max > du);
        let mld = BacklashMld::new(hc, u_min, u_max, w, du).unwrap();
        let (n, m) = (mld.n(), mld.m());
        assert_eq!((h.len(), f.len()), (n * n, n));
        let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
        mld.rows_to(u_c_prev, u_a_prev, &mut a, &mut b).unwrap();
        let (mut lb, mut ub) = (vec![0.0; n], vec![0.0; n]);
        mld.bounds_to(&mut lb, &mut ub).unwrap();
        let d = Instance {
            mld,
            hc,
            u: (u_min, u_max, w, du),
            h,
            f,
            a,
            b,
            lb,
            ub,
            u_c_prev,
            u_a_prev,
        };
        let solved = enumerate_sequences(&d);
        let best = solved.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
        let near = solved
            .iter()
            .filter(|s| s.0 <= best + 1e-5 * (1.0 + d.scale()))
            .map(|s| s.1);
        let brute = enumerate_clarabel(&d, near).unwrap();
        let mut modes = d.modes();
        let p = d.mode_problem().with_output_rate(du_a_max);
        for inc in [Some(&incumbent[..]), None] {
            assert_eq!(modes.solve(&p, inc).unwrap(), ModeStatus::Optimal);
            check_point(&d, &modes);
            let o = modes.objective().unwrap();
            assert!((o - brute).abs() <= 1e-9 * (1.0 + d.scale()), "{o} {brute}");
            assert!(
                modes.leaves() <= max_leaves,
                "{} leaves solved",
                modes.leaves()
            );
            assert_eq!(modes.leaves() + modes.pruned(), 729);
        }
    }
}
