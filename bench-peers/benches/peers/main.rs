//! The project's dual active-set QP solver against DAQP, OSQP and Clarabel
//! on the GPC QPs of `crates/miqp-actuator/benches/data/gpc_qp_instances.txt`
//! (issue 6). Run through `scripts/bench-peers`, which fetches the C sources
//! DAQP and OSQP are built from; `--quick` takes 100 instances per size.
//!
//! Every solver solves the same QP per instance: min ½xᵀHx + fᵀx subject to
//! `lb <= x <= ub` and `vmin − vprev <= L x <= vmax − vprev`, each in its
//! own native form (the project's solver, as in `benches/gpc_qp.rs`: `2 Hc`
//! one-sided rows `[L; −L]` and bounds; DAQP: `Hc` two-sided rows and bounds;
//! OSQP: two-sided rows `[L; I]`; Clarabel: `4 Hc` one-sided rows). Each
//! solver is set up once per size (`H` and the rows are fixed there; each
//! factorises `H` once); a timed solve takes the instance's `f` and bounds
//! from the solver's input buffers, so DAQP's, OSQP's and Clarabel's data
//! updates are timed, as the project's solver's handling of `f` and `b` is.
//!
//! - project: `QpSolver::setup` once per size, then per instance
//!   `solve_vectors` with `WarmStart::Cold` (empty working set).
//! - project warm: as project, with `WarmStart::ActiveSet` of the previous
//!   instance's optimal active set (factorised afresh, as DAQP warm does).
//! - DAQP cold: working set cleared, then `f` and the bounds updated.
//! - DAQP warm: the previous instance's optimal working set is restored (and
//!   factorised by DAQP) before each solve.
//! - OSQP: warm-started from the previous instance's `(x, y)` before each
//!   solve (restored each time, so that repeats do not start at the answer).
//! - Clarabel: default tolerances, no warm start (interior point); and
//!   "Clarabel 1e-10" at the project's reference tolerance (`ClarabelQp`'s
//!   default), an independent check of DAQP's answers.
//!
//! Per instance the time is the mean of `K` repeated identical solves (`K`
//! per solver and size from a pilot on the first instances, so that one
//! timing covers about 5 µs); the report gives per solver and size the
//! median and p99 over the instances, the ratio of medians to DAQP cold and
//! the largest `|x − x_DAQP|` (DAQP cold's `x`). Exits non-zero if the
//! project's answers differ from DAQP's by more than 1e-8 or any solve fails.
//!
//! `--only HP/HC` runs one size (instruction counts per size under
//! callgrind: the inclusive counts of `project_cold`, `project_warm`,
//! `Daqp::solve_cold` and `Daqp::solve_warm`).

// The shared reader and timers of the project's own QP benchmark.
#[path = "../../../crates/miqp-actuator/benches/common/mod.rs"]
mod common;

mod clarabel_peer;
mod daqp;
mod osqp_peer;

use clarabel_peer::Clarabel;
use common::{load, median_p99, time_per_call, Size};
use daqp::{Daqp, EXIT_OPTIMAL};
use miqp_actuator::{
    QpBackend, QpError, QpProblem, QpSettings, QpSolver, QpStatus, QpVectors, WarmStart,
};
use osqp_peer::Osqp;
use std::hint::black_box;

/// DAQP's `primal_tol` (its default, 1e-6).
const DAQP_PRIMAL_TOL: f64 = 1e-6;
/// OSQP's `eps_abs` and `eps_rel` (with polishing): answers to ~1e-6.
const OSQP_EPS: f64 = 1e-6;
/// The answers of the project's solver must equal DAQP's to this.
const AGREE_TOL: f64 = 1e-8;
/// One timing covers about this many seconds of repeated solves.
const TIMING_SPAN: f64 = 5e-6;
/// Instances of the pilot that chooses `K`.
const PILOT: usize = 20;

/// Tolerances of the second Clarabel (as `miqp_actuator::ClarabelSettings`).
const CLARABEL_REF_TOL: f64 = 1e-10;

const NAMES: [&str; 7] = [
    "project",
    "project warm",
    "DAQP cold",
    "DAQP warm",
    "OSQP",
    "Clarabel",
    "Clarabel 1e-10",
];
const PROJECT: usize = 0;
const PROJECT_WARM: usize = 1;
const DAQP_COLD: usize = 2;
const DAQP_WARM: usize = 3;
const OSQP: usize = 4;
const CLARABEL: usize = 5;
const CLARABEL_REF: usize = 6;

/// One solver's figures on one size.
struct Series {
    reps: usize,
    times: Vec<f64>,
    max_dx: f64,
    failures: usize,
}

impl Series {
    fn record(&mut self, time: f64, ok: bool, x: &[f64], x_ref: &[f64]) {
        self.times.push(time);
        if ok {
            for (a, b) in x.iter().zip(x_ref) {
                self.max_dx = self.max_dx.max((a - b).abs());
            }
        } else {
            self.failures += 1;
        }
    }
}

/// The project's cold solve (out of line: its own callgrind entry).
#[inline(never)]
fn project_cold(qp: &mut QpSolver, v: &QpVectors<'_>) -> Result<QpStatus, QpError> {
    qp.solve_vectors(black_box(v), WarmStart::Cold)
}

/// The project's solve warm-started from the active set `warm`.
#[inline(never)]
fn project_warm(qp: &mut QpSolver, v: &QpVectors<'_>, warm: &[usize]) -> Result<QpStatus, QpError> {
    qp.solve_vectors(black_box(v), WarmStart::ActiveSet(black_box(warm)))
}

/// Solves the first `count` instances of `s` with every solver, `reps[i]`
/// repeated solves per timing for solver `i`.
fn sweep(s: &Size, count: usize, reps: [usize; 7]) -> Vec<Series> {
    let n = s.hc;
    let mut project = QpSolver::new(n, 2 * n, QpSettings::default()).expect("QpSolver");
    let mut dq = Daqp::new(s, DAQP_PRIMAL_TOL);
    let mut os = Osqp::new(s, OSQP_EPS);
    let mut cl = Clarabel::new(s, None);
    let mut ct = Clarabel::new(s, Some(CLARABEL_REF_TOL));
    let mut b = vec![0.0; 2 * n];
    s.rhs_to(0, &mut b);
    let rows = QpProblem::new(&s.h, &s.inst[0].0)
        .with_inequalities(&s.a, &b)
        .with_bounds(&s.lb, &s.ub);
    project.setup(&rows).expect("QpSolver::setup");
    let mut x_ref = vec![0.0; n];
    // the previous instance's optimal active set (empty before the first)
    let mut warm_set: Vec<usize> = Vec::with_capacity(n);
    let mut out: Vec<Series> = reps
        .iter()
        .map(|&k| Series {
            reps: k,
            times: Vec::with_capacity(count),
            max_dx: 0.0,
            failures: 0,
        })
        .collect();
    for k in 0..count {
        dq.set_instance(s, k);
        let mut flag = 0;
        let t = time_per_call(reps[DAQP_COLD], || flag = black_box(dq.solve_cold()));
        x_ref.copy_from_slice(dq.x());
        out[DAQP_COLD].record(t, flag == EXIT_OPTIMAL, dq.x(), &x_ref);

        let t = time_per_call(reps[DAQP_WARM], || flag = black_box(dq.solve_warm()));
        out[DAQP_WARM].record(t, flag == EXIT_OPTIMAL, dq.x(), &x_ref);
        dq.save_working_set();

        s.rhs_to(k, &mut b);
        let v = QpVectors {
            f: &s.inst[k].0,
            b: &b,
            b_eq: &[],
            lb: Some(&s.lb),
            ub: Some(&s.ub),
        };
        let mut status = Ok(QpStatus::IterationLimit);
        let t = time_per_call(reps[PROJECT_WARM], || {
            status = black_box(project_warm(&mut project, &v, &warm_set))
        });
        let ok = status == Ok(QpStatus::Optimal);
        let x = if ok { project.solution().unwrap() } else { &[] };
        out[PROJECT_WARM].record(t, ok, x, &x_ref);

        let t = time_per_call(reps[PROJECT], || {
            status = black_box(project_cold(&mut project, &v))
        });
        let ok = status == Ok(QpStatus::Optimal);
        let x = if ok { project.solution().unwrap() } else { &[] };
        out[PROJECT].record(t, ok, x, &x_ref);
        warm_set.clear();
        warm_set.extend_from_slice(project.active_set());

        os.set_instance(s, k);
        let mut ok = false;
        let t = time_per_call(reps[OSQP], || ok = black_box(os.solve()));
        out[OSQP].record(t, ok, os.x(), &x_ref);
        os.keep_solution();

        cl.set_instance(s, k);
        let t = time_per_call(reps[CLARABEL], || ok = black_box(cl.solve()));
        out[CLARABEL].record(t, ok, cl.x(), &x_ref);

        ct.set_instance(s, k);
        let t = time_per_call(reps[CLARABEL_REF], || ok = black_box(ct.solve()));
        out[CLARABEL_REF].record(t, ok, ct.x(), &x_ref);
    }
    out
}

fn fmt_time(t: f64) -> String {
    if t < 1e-6 {
        format!("{:.0} ns", t * 1e9)
    } else if t < 1e-3 {
        format!("{:.2} µs", t * 1e6)
    } else {
        format!("{:.2} ms", t * 1e3)
    }
}

/// `ratio` against a target bound: `≤` for "no slower than", `≥` for "faster by".
fn verdict(ratio: f64, le: Option<f64>, ge: Option<f64>) -> String {
    match (le, ge) {
        (Some(b), _) => format!(
            "{ratio:.2} (≤ {b}: {})",
            if ratio <= b { "met" } else { "NOT met" }
        ),
        (_, Some(b)) => format!(
            "{ratio:.0} (≥ {b}: {})",
            if ratio >= b { "met" } else { "NOT met" }
        ),
        _ => format!("{ratio:.2}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let only = args
        .iter()
        .position(|a| a == "--only")
        .map(|i| args.get(i + 1).expect("--only HP/HC").clone());
    let mut sizes = load();
    if let Some(only) = only {
        sizes.retain(|s| format!("{}/{}", s.hp, s.hc) == only);
        assert!(!sizes.is_empty(), "--only {only}: no such size");
    }
    let mut summary = Vec::new();
    let mut failed = false;
    println!("| Hp | Hc | solver | K | median | p99 | median / DAQP cold | max \\|x − x_DAQP\\| | failed |");
    println!("|---:|---:|---|---:|---:|---:|---:|---:|---:|");
    for s in &sizes {
        let count = if quick {
            s.inst.len().min(100)
        } else {
            s.inst.len()
        };
        let pilot = sweep(s, PILOT.min(count), [1; 7]);
        let reps = std::array::from_fn(|i| {
            let (med, _) = median_p99(&mut pilot[i].times.clone());
            ((TIMING_SPAN / med).ceil() as usize).clamp(1, 100_000)
        });
        let mut series = sweep(s, count, reps);
        let medians: Vec<(f64, f64)> = series
            .iter_mut()
            .map(|r| median_p99(&mut r.times))
            .collect();
        let anchor = medians[DAQP_COLD].0;
        for (i, r) in series.iter().enumerate() {
            println!(
                "| {} | {} | {} | {} | {} | {} | {:.2} | {:.1e} | {} |",
                s.hp,
                s.hc,
                NAMES[i],
                r.reps,
                fmt_time(medians[i].0),
                fmt_time(medians[i].1),
                medians[i].0 / anchor,
                r.max_dx,
                r.failures
            );
            failed |= r.failures > 0;
        }
        let dx = series[PROJECT].max_dx.max(series[PROJECT_WARM].max_dx);
        failed |= dx > AGREE_TOL;
        summary.push((s.hp, s.hc, medians, dx));
    }
    println!();
    println!("| Hp | Hc | project / DAQP cold | project / DAQP warm | project warm / DAQP warm | OSQP / project | Clarabel / project | max \\|x − x_DAQP\\| (project, both) |");
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (hp, hc, med, dx) in &summary {
        let p = med[PROJECT].0;
        let (le, ge20, ge100) = match hc {
            ..=5 => (Some(1.0), Some(20.0), Some(100.0)),
            20 => (Some(1.5), None, None),
            _ => (None, None, None),
        };
        println!(
            "| {hp} | {hc} | {} | {:.2} | {:.2} | {} | {} | {dx:.1e} (≤ {AGREE_TOL:.0e}: {}) |",
            verdict(p / med[DAQP_COLD].0, le, None),
            p / med[DAQP_WARM].0,
            med[PROJECT_WARM].0 / med[DAQP_WARM].0,
            verdict(med[OSQP].0 / p, None, ge20),
            verdict(med[CLARABEL].0 / p, None, ge100),
            if *dx <= AGREE_TOL { "met" } else { "NOT met" }
        );
    }
    println!();
    println!(
        "DAQP primal_tol {DAQP_PRIMAL_TOL:.0e}; OSQP eps_abs = eps_rel = {OSQP_EPS:.0e}, polishing; \
         Clarabel default tolerances (1e-8) and {CLARABEL_REF_TOL:.0e}; {} instances per size.",
        if quick { "100" } else { "1000" }
    );
    if failed {
        eprintln!("FAILED: a solve failed or the project's answers differ from DAQP's by more than {AGREE_TOL:.0e}");
        std::process::exit(1);
    }
}
