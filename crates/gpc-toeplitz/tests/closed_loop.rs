//! Closed loops of the unconstrained and constrained law on first-order
//! plants with dead time: offset-free tracking, and closed-loop poles
//! against an independent computation.

use gpc_toeplitz::{Gpc, GpcSettings, Horizons, Limits, ModelDims, Past, QpStatus, Reference};
use nalgebra::DMatrix;

/// `y(k+1) = a_p y(k) + b_p (v(k−nd) + load(k))` under the GPC with model
/// `(a_m, b_m, nd)`, set point `r = 1`; returns the output record.
fn run_loop(
    (a_p, b_p): (f64, f64),
    (a_m, b_m): (f64, f64),
    nd: usize,
    constrained: bool,
    steps: usize,
    load: impl Fn(usize) -> f64,
) -> Vec<f64> {
    let dims = ModelDims {
        na: 1,
        nb: 1,
        nd_max: nd,
    };
    let settings = GpcSettings {
        lambda: 0.1,
        ..GpcSettings::default()
    };
    let mut gpc = Gpc::new(dims, Horizons::after_dead_time(10, 2), settings).unwrap();
    gpc.update_model_and_dead_time(&[a_m], &[b_m], nd).unwrap();
    let np = dims.n_dv_past();
    let pad = nd + 2;
    let mut y = vec![0.0; steps + pad + 1];
    let mut v = vec![0.0; steps + pad + 1];
    // Rate and amplitude limits that bind during the first transient.
    let limits = Limits {
        v_min: -5.0,
        v_max: 5.0,
        dv_max: 0.4,
        y_max: 1.05,
        ..Limits::NONE
    };
    for k in pad..pad + steps {
        y[k] = a_p * y[k - 1] + b_p * (v[k - 1 - nd] + load(k - 1 - nd));
        let dv_p: Vec<f64> = (0..np).map(|p| v[k - 1 - p] - v[k - 2 - p]).collect();
        let past = Past {
            dv: &dv_p,
            y: &[y[k], y[k - 1]],
            v: v[k - 1],
        };
        let dv = if constrained {
            let out = gpc
                .constrained_move(&past, Reference::Constant(1.0), &limits)
                .unwrap();
            assert_eq!(out.status, QpStatus::Optimal);
            assert!(out.dv.abs() <= 0.4 + 1e-9);
            out.dv
        } else {
            gpc.unconstrained_move(&past, Reference::Constant(1.0))
                .unwrap()
        };
        v[k] = v[k - 1] + dv;
    }
    y[pad..pad + steps].to_vec()
}

#[test]
fn reaches_set_point_without_offset_despite_load_and_mismatch() {
    let load = |k: usize| if k >= 150 { 0.3 } else { 0.0 };
    for constrained in [false, true] {
        // Exact model, and a plant 30 % faster with 20 % more gain.
        for (a_p, b_p) in [(0.9, 0.1), (0.87, 0.12)] {
            let y = run_loop((a_p, b_p), (0.9, 0.1), 5, constrained, 400, load);
            for &k in &[145, 399] {
                assert!(
                    (y[k] - 1.0).abs() < 1e-6,
                    "constrained = {constrained}, plant ({a_p}, {b_p}): y({k}) = {}",
                    y[k]
                );
            }
            // The load did disturb the output before the integrator removed it.
            assert!(y[150..200].iter().any(|&v| (v - 1.0).abs() > 1e-3));
        }
    }
}

/// The closed-loop map `z(k+1) = M z(k)` (with `w = 0`) of the state
/// `z = (y(k), y(k−1), Δv(k−1), …, Δv(k−nd))` for the plant `y(k+1) = a y(k) + b v(k−nd)`
/// and the controller object itself, found column by column by probing.
fn probed_closed_loop(gpc: &Gpc, a: f64, b: f64, nd: usize) -> DMatrix<f64> {
    let n = 2 + nd;
    DMatrix::from_fn(n, n, |row, col| {
        let mut z = vec![0.0; n];
        z[col] = 1.0;
        let (y0, y1, dv_p) = (z[0], z[1], &z[2..]);
        let dv = gpc
            .unconstrained_move(
                &Past {
                    dv: dv_p,
                    y: &[y0, y1],
                    v: 0.0,
                },
                Reference::Constant(0.0),
            )
            .unwrap();
        // y(k+1) − y(k) = a (y(k) − y(k−1)) + b Δv(k−nd)
        let dv_k_nd = if nd == 0 { dv } else { dv_p[nd - 1] };
        let y_next = y0 + a * (y0 - y1) + b * dv_k_nd;
        let mut next = vec![y_next, y0, dv];
        next.extend_from_slice(&dv_p[..nd.saturating_sub(1)]);
        next[row]
    })
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    v.sort_by(|p, q| p.partial_cmp(q).unwrap());
    v
}

#[test]
fn closed_loop_poles_match_an_independent_computation() {
    let (a, b, nd, hp, hc, lambda) = (0.9, 0.1, 1usize, 10usize, 2usize, 0.5);
    let dims = ModelDims {
        na: 1,
        nb: 1,
        nd_max: nd,
    };
    let settings = GpcSettings {
        lambda,
        ..GpcSettings::default()
    };
    let mut gpc = Gpc::new(dims, Horizons::after_dead_time(hp, hc), settings).unwrap();
    gpc.update_model_and_dead_time(&[a], &[b], nd).unwrap();
    let m = probed_closed_loop(&gpc, a, b, nd);
    let ours: Vec<(f64, f64)> = m
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();

    // Independent: predictions of y(k+j), j = nd+1 … nd+hp, by simulating
    // the incremental model from each unit element of (Δv_f, Δv(k−1), y(k), y(k−1));
    // the least-squares gain by an LU solve; the characteristic polynomial
    // φ = ÃR + q^{−nd−1} b S of the controller RΔv = −S y; its roots from
    // the companion matrix.
    let n_in = hc + 3;
    let mut pred = DMatrix::zeros(hp, n_in);
    for e in 0..n_in {
        let mut x = vec![0.0; n_in];
        x[e] = 1.0;
        let dv_at = |t: i64| -> f64 {
            match t {
                t if t >= 0 && (t as usize) < hc => x[t as usize],
                -1 => x[hc],
                _ => 0.0,
            }
        };
        let (mut y_prev, mut y_now) = (x[hc + 2], x[hc + 1]);
        for j in 1..=(nd + hp) as i64 {
            let y_next = y_now + a * (y_now - y_prev) + b * dv_at(j - 1 - nd as i64);
            y_prev = y_now;
            y_now = y_next;
            if j as usize > nd {
                pred[(j as usize - nd - 1, e)] = y_now;
            }
        }
    }
    let h = pred.columns(0, hc).into_owned();
    let s = h.transpose() * &h + DMatrix::identity(hc, hc) * lambda;
    let k_row = s.lu().solve(&h.transpose()).unwrap().row(0).into_owned();
    let past = k_row * pred.columns(hc, 3);
    let r_poly = [1.0, past[0]];
    let s_poly = [past[1], past[2]];
    let a_tilde = [1.0, -1.0 - a, a];
    let mut phi = poly_mul(&a_tilde, &r_poly);
    let bs = poly_mul(&[0.0, 0.0, b], &s_poly);
    phi.resize(phi.len().max(bs.len()), 0.0);
    for (p, q) in phi.iter_mut().zip(&bs) {
        *p += q;
    }
    // deg φ = 3 = dim z; its last coefficient a·r₁ + b·s₁ may vanish
    // (a pole at the origin), so it is kept, not trimmed.
    let deg = phi.len() - 1;
    let companion = DMatrix::from_fn(deg, deg, |i, j| {
        if i == 0 {
            -phi[j + 1]
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    let theirs: Vec<(f64, f64)> = companion
        .complex_eigenvalues()
        .iter()
        .map(|c| (c.re, c.im))
        .collect();
    assert_eq!(deg, 3);
    let (ours, theirs) = (sorted(ours), sorted(theirs));
    for (p, q) in ours.iter().zip(&theirs) {
        assert!(
            (p.0 - q.0).abs() < 1e-8 && (p.1 - q.1).abs() < 1e-8,
            "{ours:?} vs {theirs:?}"
        );
    }
    // Stable, and not trivially the open-loop poles {1, a, 0}.
    assert!(ours.iter().all(|p| (p.0 * p.0 + p.1 * p.1).sqrt() < 1.0));
    assert!(ours
        .iter()
        .all(|p| (p.0 - a).abs() > 1e-3 || p.1.abs() > 1e-3));
}

#[test]
fn one_step_window_without_move_weight_is_deadbeat() {
    // hp = hc = 1, λ = 0, N1 = nd + 1: ŷ(k+nd+1) = w exactly, so the loop
    // comes to rest in finitely many samples: M is nilpotent.
    let (a, b, nd) = (0.7, 0.4, 3);
    let dims = ModelDims {
        na: 1,
        nb: 1,
        nd_max: nd,
    };
    let settings = GpcSettings {
        lambda: 0.0,
        ..GpcSettings::default()
    };
    let mut gpc = Gpc::new(dims, Horizons::after_dead_time(1, 1), settings).unwrap();
    gpc.update_model_and_dead_time(&[a], &[b], nd).unwrap();
    let m = probed_closed_loop(&gpc, a, b, nd);
    let n = m.nrows();
    assert!(m.amax() > 0.1);
    let mut power = DMatrix::identity(n, n);
    for _ in 0..n {
        power = &power * &m;
    }
    assert!(power.amax() < 1e-12, "M^{n} = {power}");
}
