//! [`BacklashModes`] on the backlash MIQP instances of `backlash_miqp.rs`
//! (hc = 2, 4 binaries; its module doc gives the construction), beside the
//! generic [`MiqpSolver`] on the very same instances in the same run.
//!
//! Each instance's actuator state `u_c(−1)`, `u_a(−1)` and the MLD's `w`,
//! `du_max` are read back from its rows (`rows_to`'s right-hand sides at
//! move 0) and checked by rebuilding the rows from them. Prints, per solve,
//! the median and p99 time and the leaves solved, without an incumbent and
//! with the previous instance's optimal sequence shifted by one move (as a
//! controller would pass it), the generic solver's time, and the largest
//! objective difference to the generic solver and to the enumeration of all
//! 16 binary fixings, and the largest MLD row violation of the returned `x`.
//! Then criterion over the sweep. Run:
//! `cargo bench -p miqp-actuator --bench backlash_modes -- --warm-up-time 1 --measurement-time 3`
//!
//! Instruction counts (repeatable under load): with `BACKLASH_MODES_KERNEL=r`
//! (or `r:none`, `r:shifted` for one variant) the binary only runs `r`
//! sweeps of both `BacklashModes` variants and exits; per solve = the
//! difference of the `Ir` of `r = 3` and `r = 1` over the solves it prints
//! (the two runs' difference):
//! `BACKLASH_MODES_KERNEL=1:none valgrind --tool=callgrind --callgrind-out-file=/tmp/m1.out <bench binary>`.

// Instance k, its state and its incumbent go together by index.
#![allow(clippy::needless_range_loop)]

mod common;

use common::backlash::build;
use common::fixings::min_over_fixings;
use common::{median_p99, time_per_call};
use criterion::{black_box, Criterion};
use miqp_actuator::{
    BacklashMld, BacklashModes, MiqpSettings, MiqpSolver, MiqpStatus, Mode, ModeProblem,
    ModeStatus, QpProblem, QpSettings, QpSolver,
};

/// One instance's actuator state, read back from its rows.
struct State {
    u_c_prev: f64,
    u_a_prev: f64,
}

fn main() {
    let (mld, lb, ub, inst) = build();
    let (n, m) = (mld.n(), mld.m());
    let (u_min, u_max) = (lb[0], ub[0]);
    // rows_to at move 0: b[3] = R − u_a(−1), b[6] = R + u_a(−1),
    // b[9] = w/2 + u_a(−1), b[10] = w/2 − u_a(−1), b[11] = du + u_c(−1), b[12] = du − u_c(−1)
    let b0 = &inst[0].b;
    let w = b0[9] + b0[10];
    let du_max = 0.5 * (b0[11] + b0[12]);
    let states: Vec<State> = inst
        .iter()
        .map(|d| State {
            u_c_prev: 0.5 * (d.b[11] - d.b[12]),
            u_a_prev: 0.5 * (d.b[6] - d.b[3]),
        })
        .collect();
    let check = BacklashMld::new(2, u_min, u_max, w, du_max).unwrap();
    let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
    for (d, s) in inst.iter().zip(&states) {
        check
            .rows_to(s.u_c_prev, s.u_a_prev, &mut a, &mut b)
            .unwrap();
        let db = b
            .iter()
            .zip(&d.b)
            .fold(0.0f64, |e, (x, y)| e.max((x - y).abs()));
        let da = a
            .iter()
            .zip(&d.a)
            .fold(0.0f64, |e, (x, y)| e.max((x - y).abs()));
        assert!(db < 1e-14 && da < 1e-14, "state read back: {db:e} {da:e}");
    }
    let mut modes = BacklashModes::new(2, u_min, u_max, w, du_max).unwrap();
    let mode_problem = |k: usize| {
        ModeProblem::new(
            &inst[k].h,
            &inst[k].f,
            states[k].u_c_prev,
            states[k].u_a_prev,
        )
    };
    // the previous instance's optimum shifted by one move, the last "stay"
    let mut shifted = vec![[Mode::Stay; 2]; inst.len()];
    for k in 1..inst.len() {
        assert_eq!(
            modes.solve(&mode_problem(k - 1), None).unwrap(),
            ModeStatus::Optimal
        );
        shifted[k] = [modes.modes().unwrap()[1], Mode::Stay];
    }

    if let Ok(arg) = std::env::var("BACKLASH_MODES_KERNEL") {
        let (reps, which) = arg.split_once(':').unwrap_or((&arg, "both"));
        let reps: usize = reps
            .parse()
            .expect("BACKLASH_MODES_KERNEL=<sweeps>[:none|:shifted]");
        let (mut optimal, mut solves) = (0, 0);
        for _ in 0..reps {
            for k in 0..inst.len() {
                let p = mode_problem(k);
                for inc in [None, Some(&shifted[k][..])] {
                    if which == "both" || (which == "none") == inc.is_none() {
                        solves += 1;
                        if modes.solve(black_box(&p), inc).unwrap() == ModeStatus::Optimal {
                            optimal += 1;
                        }
                    }
                }
            }
        }
        println!("{optimal} of {solves} optimal");
        return;
    }

    let mut bins = [0usize; 4];
    mld.binaries_to(&mut bins);
    let mut generic = MiqpSolver::new(n, m, MiqpSettings::default()).unwrap();
    let mut qp = QpSolver::new(n, m, QpSettings::default()).unwrap();
    let (mut t_none, mut t_inc, mut t_gen) = (vec![], vec![], vec![]);
    let (mut l_none, mut l_inc) = (vec![], vec![]);
    let (mut worst_gen, mut worst_enum, mut worst_viol) = (0.0f64, 0.0f64, 0.0f64);
    let (mut worst_abs, mut gen_viol) = (0.0f64, 0.0f64);
    let (mut same_modes, mut same_point, mut j_abs) = (0, 0, vec![]);
    for (k, d) in inst.iter().enumerate() {
        let p = mode_problem(k);
        let full = QpProblem::new(&d.h, &d.f)
            .with_inequalities(&d.a, &d.b)
            .with_bounds(&lb, &ub);
        t_gen.push(time_per_call(5, || {
            black_box(generic.solve(black_box(&full), &bins, None).unwrap());
        }));
        assert_eq!(
            generic.solve(&full, &bins, None).unwrap(),
            MiqpStatus::Optimal
        );
        let g = generic.objective().unwrap();
        // enumeration of the 16 fixings
        let best = min_over_fixings(&d.h, &d.f, &d.a, &d.b, &lb, &ub, &bins, &mut qp)
            .unwrap_or(f64::INFINITY);
        for (inc, times, leaves) in [
            (None, &mut t_none, &mut l_none),
            (Some(&shifted[k][..]), &mut t_inc, &mut l_inc),
        ] {
            times.push(time_per_call(50, || {
                black_box(modes.solve(black_box(&p), inc).unwrap());
            }));
            assert_eq!(modes.solve(&p, inc).unwrap(), ModeStatus::Optimal);
            leaves.push(modes.leaves() as f64);
            let o = modes.objective().unwrap();
            worst_gen = worst_gen.max((o - g).abs() / g.abs().max(1e-12));
            worst_enum = worst_enum.max((o - best).abs() / best.abs().max(1e-12));
            worst_abs = worst_abs.max((o - g).abs()).max((o - best).abs());
            worst_viol = worst_viol.max(full.max_violation(modes.x().unwrap()));
        }
        let gx = generic.solution().unwrap();
        gen_viol = gen_viol.max(full.max_violation(gx));
        let same = modes
            .modes()
            .unwrap()
            .iter()
            .enumerate()
            .all(|(i, md)| Mode::from_binaries(gx[mld.up(i)], gx[mld.down(i)]) == Some(*md));
        same_modes += usize::from(same);
        let dx = gx[..4]
            .iter()
            .zip(modes.x().unwrap())
            .fold(0.0f64, |e, (p, q)| e.max((p - q).abs()));
        same_point += usize::from(!same && dx <= 1e-7);
        j_abs.push(g.abs());
    }
    let (nm, n99) = median_p99(&mut t_none);
    let (im, i99) = median_p99(&mut t_inc);
    let (gm, g99) = median_p99(&mut t_gen);
    let (lnm, ln99) = median_p99(&mut l_none);
    let (lim, li99) = median_p99(&mut l_inc);
    let (j_med, _) = median_p99(&mut j_abs);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "backlash MIQP hc=2 by mode sequences, {} instances: no incumbent median {:.3} us, p99 {:.3} us, leaves solved median {} p99 {} mean {:.2}; previous sequence shifted as incumbent median {:.3} us, p99 {:.3} us, leaves median {} p99 {} mean {:.2}",
        inst.len(),
        nm * 1e6,
        n99 * 1e6,
        lnm,
        ln99,
        mean(&l_none),
        im * 1e6,
        i99 * 1e6,
        lim,
        li99,
        mean(&l_inc),
    );
    println!(
        "same run, generic MiqpSolver (matrices factored by an earlier solve): median {:.2} us, p99 {:.2} us; ratio of medians {:.1}x (no incumbent), {:.1}x (incumbent)",
        gm * 1e6,
        g99 * 1e6,
        gm / nm,
        gm / im
    );
    println!(
        "max rel. objective difference to MiqpSolver {worst_gen:.1e}, to the 16-fixing enumeration {worst_enum:.1e} (absolute {worst_abs:.1e}; median |J*| {j_med:.1e}, and MiqpSolver's x violates the MLD rows by up to {gen_viol:.1e}, its QP's primal tolerance); max MLD row violation of BacklashModes' x {worst_viol:.1e}; same modes as MiqpSolver on {same_modes} of {}, other modes but the same (u_c, u_a) to 1e-7 on {same_point}",
        inst.len()
    );
    let mut c = Criterion::default().configure_from_args();
    c.bench_function("backlash_modes_hc2_sweep_no_incumbent", |bench| {
        bench.iter(|| {
            for k in 0..inst.len() {
                black_box(modes.solve(&mode_problem(k), None).unwrap());
            }
        })
    });
    c.bench_function("backlash_modes_hc2_sweep_shifted_incumbent", |bench| {
        bench.iter(|| {
            for k in 0..inst.len() {
                black_box(modes.solve(&mode_problem(k), Some(&shifted[k])).unwrap());
            }
        })
    });
    c.final_summary();
}
