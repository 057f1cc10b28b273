//! The Toeplitz/Hankel predictor against the Diophantine recursion and a
//! brute-force forward simulation of the plant, over random models; its
//! free response (a recursion past the head rows) against the products
//! with P and Q.

mod support;

use gpc_toeplitz::{DiophantinePredictor, Horizons, ModelDims, Prediction};
use proptest::prelude::*;
use support::{a_from_poles, Record};

fn model() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, usize)> {
    (
        prop::collection::vec(-0.99f64..1.03, 0..=4),
        prop::collection::vec(-1.0f64..1.0, 1..=4),
        0usize..=20,
    )
        .prop_map(|(poles, b, nd)| (a_from_poles(&poles), b, nd))
}

fn horizons() -> impl Strategy<Value = (usize, usize, bool, usize)> {
    (1usize..=100, 1usize..=100, any::<bool>(), 0usize..=5)
        .prop_map(|(hp, hc, clarke, n1)| (hp, hc.min(hp), clarke, n1 + 1))
}

/// `γ_n = n·u / (1 − n·u)`, the rounding bound of a chain of `n`
/// floating-point operations (Higham, *Accuracy and Stability*, §3.1).
fn gamma(n: usize) -> f64 {
    let nu = n as f64 * f64::EPSILON / 2.0;
    nu / (1.0 - nu)
}

/// Impulse response `1/(1 − Σ cᵢ q⁻ⁱ)` to `len` terms.
fn impulse(c: &[f64], len: usize) -> Vec<f64> {
    let mut h = vec![0.0; len];
    for n in 0..len {
        h[n] = if n == 0 { 1.0 } else { 0.0 };
        for (i, &ci) in c.iter().enumerate().take(n) {
            h[n] += ci * h[n - 1 - i];
        }
    }
    h
}

/// `Σ_c |M(r, c) x_c|` for every row `r`: the magnitudes a product sums.
fn abs_terms(m: &nalgebra::DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|r| (0..m.ncols()).map(|c| (m[(r, c)] * x[c]).abs()).sum())
        .collect()
}

/// `c` with `Ã = (1 − Σ aᵢ q⁻ⁱ)(1 − q⁻¹) = 1 − Σ_{t≥1} c_t q⁻ᵗ`: the
/// recursion `f_r = Σ c_t f_{r−t}` that every column of `H`, `P`, `Q`
/// obeys down its rows.
fn a_tilde_recursion(a: &[f64]) -> Vec<f64> {
    let alpha = |j: usize| {
        if j == 0 {
            1.0
        } else {
            a.get(j - 1).map_or(0.0, |x| -x)
        }
    };
    (0..=a.len()).map(|i| alpha(i) - alpha(i + 1)).collect()
}

/// First-order bound, divided by `γ_n`, on the rounding of a product
/// `M x` whose rows `0 … N2 − 1` (`t_full`, the stack of (4.47) from row
/// 0, by rows: `T_i = Σ_c |M(i, c) x_c|`) are built by the recursion of
/// `Ã` (series division by `Ã` in the Toeplitz form, (4.30–4.32) in the
/// Diophantine one): each row's entries take a local error of at most
/// `γ_n (T_i + Σ_t |c_t| T_{i−t})` against `x`, which `1/Ã` (impulse
/// response `s`) carries on to the rows below:
/// `E_i = Σ_{j≤i} |s_{i−j}| (T_j + Σ_t |c_t| T_{j−t})`.
fn product_bound(c: &[f64], s: &[f64], t_full: &[f64]) -> Vec<f64> {
    let local: Vec<f64> = (0..t_full.len())
        .map(|j| {
            t_full[j]
                + c.iter()
                    .enumerate()
                    .filter(|(t, _)| *t < j)
                    .map(|(t, ct)| ct.abs() * t_full[j - 1 - t])
                    .sum::<f64>()
        })
        .collect();
    (0..t_full.len())
        .map(|i| (0..=i).map(|j| s[i - j].abs() * local[j]).sum())
        .collect()
}

/// First-order bound, divided by `γ_n`, on the rounding of the Toeplitz
/// free response `f` (`free`, as computed) in the window. The first
/// `head = max(na + 1, nd + nb − N1)` rows are products, in error by at
/// most `γ_n e_r` (`e`: [`product_bound`] of `P Δv_p + Q y_p` on the
/// window rows). The rest follow `f_r = Σ c_t f_{r−t}`, which carries the
/// head's errors by its sensitivity `W(r, m) = ∂f_r/∂f_m` and adds a local
/// error `γ_n Σ_t |c_t f_{r−t}|` per row that `1/Ã` carries on:
/// `|δf_r| ≤ γ_n (Σ_{m<head} |W(r, m)| e_m + Σ_{k=head}^{r} |s_{r−k}| Σ_t |c_t f_{k−t}|)`.
/// With nearly repeated slow poles `W` is large (the saved case: about
/// 7000), which is why the recursion parts from the products by more
/// than the products' own error.
fn free_response_bound(c: &[f64], s: &[f64], head: usize, e: &[f64], free: &[f64]) -> Vec<f64> {
    let hp = free.len();
    let mut bound: Vec<f64> = e[..head].to_vec();
    bound.resize(hp, 0.0);
    let mut w = vec![0.0; hp];
    for (m, &em) in e.iter().enumerate().take(head) {
        w.fill(0.0);
        w[m] = 1.0;
        for r in head..hp {
            w[r] = c.iter().enumerate().map(|(t, ct)| ct * w[r - 1 - t]).sum();
            bound[r] += w[r].abs() * em;
        }
    }
    for k in head..hp {
        let local: f64 = c
            .iter()
            .enumerate()
            .map(|(t, ct)| (ct * free[k - 1 - t]).abs())
            .sum();
        for r in k..hp {
            bound[r] += s[r - k].abs() * local;
        }
    }
    bound
}

/// First-order bound on the rounding error of the simulated outputs
/// `y(k+N1) … y(k+N2)` against the exact CARIMA continuation of the
/// record up to `k`, divided by `γ_n`. The record is `y_i = ARX_i + δ_i`
/// with `|δ_i| ≤ γ_n D_i`, `D_i = |d| + Σ|aⱼ y_{i−j}| + Σ|bⱼ v_{i−nd−j}|`;
/// differencing, `A Δe_i = δ_i − δ_{i−1}` for `i > k` with `e = 0` up to
/// `k`, so `e_r = Σ_{i=k+1}^{r} h_{r−i} δ_i − S_{r−k−1} δ_k` with `h` the
/// impulse response of `1/A` and `S` its running sum.
fn simulation_bound(
    rec: &Record,
    (a, b, nd, d): (&[f64], &[f64], usize, f64),
    k: usize,
    (n1, n2): (usize, usize),
) -> Vec<f64> {
    let h = impulse(a, n2 + 1);
    let mut s = h.clone();
    for i in 1..s.len() {
        s[i] += s[i - 1];
    }
    let local = |i: usize| -> f64 {
        let ay: f64 = a
            .iter()
            .enumerate()
            .map(|(j, aj)| (aj * rec.y[i - 1 - j]).abs())
            .sum();
        let bv: f64 = b
            .iter()
            .enumerate()
            .map(|(j, bj)| (bj * rec.v[i - nd - 1 - j]).abs())
            .sum();
        d.abs() + ay + bv
    };
    (n1..=n2)
        .map(|r| {
            (1..=r).map(|j| h[r - j].abs() * local(k + j)).sum::<f64>() + s[r - 1].abs() * local(k)
        })
        .collect()
}

/// `x + y`, element by element.
fn add(x: &[f64], y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(a, b)| a + b).collect()
}

/// `|x_r − y_r| ≤ bound_r` for every row.
fn within(x: &[f64], y: &[f64], bound: &[f64]) -> bool {
    x.len() == y.len()
        && x.iter()
            .zip(y)
            .zip(bound)
            .all(|((a, b), e)| (a - b).abs() <= *e)
}

/// The Toeplitz predictor, the Diophantine one and a simulation of the
/// plant agree on one model, record and horizons to the rounding each
/// computation can make (first order, [`free_response_bound`],
/// [`simulation_bound`]); `γ_n` counts the longest chain of operations
/// behind one prediction: the series `s`, `g` to `N1 + hp + max(np, ny)`
/// terms, the `na + 2` coefficients of `Ã` and a product over
/// `hc + np + ny` terms.
fn check_case(
    (a, b, nd): (Vec<f64>, Vec<f64>, usize),
    (hp, hc, clarke, n1): (usize, usize, bool, usize),
    extra_nd: usize,
    seed: u64,
    d: f64,
) -> Result<(), TestCaseError> {
    let dims = ModelDims {
        na: a.len(),
        nb: b.len(),
        nd_max: nd + extra_nd,
    };
    let hz = if clarke {
        Horizons::after_dead_time(hp, hc)
    } else {
        Horizons::fixed(n1, n1 + hp - 1, hc)
    };
    let mut t = Prediction::new(dims, hz).unwrap();
    let mut dio = DiophantinePredictor::new(dims, hz).unwrap();
    t.update_model(&a, &b, nd).unwrap();
    dio.update_model(&a, &b, nd).unwrap();
    let scale = |m: &nalgebra::DMatrix<f64>| m.amax().max(1.0);
    prop_assert!((t.h() - dio.h()).amax() <= 1e-10 * scale(dio.h()));
    prop_assert!((t.p() - dio.p()).amax() <= 1e-10 * scale(dio.p()));
    prop_assert!((t.q() - dio.q()).amax() <= 1e-10 * scale(dio.q()));

    // A record with a constant disturbance d (which CARIMA's integrator
    // absorbs exactly), random past inputs and future moves that stop
    // after hc samples.
    let (n1, n2) = t.window();
    let np = dims.n_dv_past();
    let ny = dims.n_y_past();
    let k = np + ny + nd + b.len() + 2;
    let mut s = seed | 1;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let len = k + n2 + 1;
    let mut rec = Record {
        y: vec![0.0; len],
        v: vec![0.0; len],
    };
    for i in 0..k {
        rec.v[i] = rnd();
    }
    for i in 0..hc {
        rec.v[k + i] = rec.v[k + i - 1] + rnd();
    }
    for i in k + hc..len {
        rec.v[i] = rec.v[i - 1];
    }
    let start = a.len().max(nd + b.len());
    for i in 0..start {
        rec.y[i] = rnd();
    }
    for i in start..len {
        rec.y[i] = rec.arx(&a, &b, nd, d, i);
    }

    let dv_f: Vec<f64> = (0..hc).map(|i| rec.v[k + i] - rec.v[k + i - 1]).collect();
    let dv_p = rec.dv_past(k, np);
    let y_p = rec.y_past(k, ny);
    let y_true: Vec<f64> = (n1..=n2).map(|j| rec.y[k + j]).collect();
    let g = gamma(n1 + hp + np.max(ny) + a.len() + 2 + hc + np + ny);
    let sim = simulation_bound(&rec, (&a, &b, nd, d), k, (n1, n2));
    let c = a_tilde_recursion(&a);
    let s_imp = impulse(&c, n2);
    // The stack's rows from 0, for the magnitudes the recursions that
    // built the window's rows went through.
    let mut stack = Prediction::new(dims, Horizons::fixed(1, n2, hc)).unwrap();
    stack.update_model(&a, &b, nd).unwrap();
    let window = |e: Vec<f64>| e[n1 - 1..n2].to_vec();
    let e_pq = window(product_bound(
        &c,
        &s_imp,
        &add(&abs_terms(stack.p(), &dv_p), &abs_terms(stack.q(), &y_p)),
    ));
    let e_h = window(product_bound(&c, &s_imp, &abs_terms(stack.h(), &dv_f)));

    let mut free = vec![0.0; hp];
    t.free_response_to(&dv_p, &y_p, &mut free).unwrap();
    let head = (a.len() + 1).max((nd + b.len()).saturating_sub(n1)).min(hp);
    let e_free = free_response_bound(&c, &s_imp, head, &e_pq, &free);

    let mut yhat = vec![0.0; hp];
    t.predict_to(&dv_f, &dv_p, &y_p, &mut yhat).unwrap();
    let bound: Vec<f64> = add(&add(&e_free, &e_h), &sim)
        .iter()
        .map(|e| g * e)
        .collect();
    prop_assert!(
        within(&yhat, &y_true, &bound),
        "Toeplitz {:?} vs simulation {:?}, bound {:?}",
        yhat,
        y_true,
        bound
    );

    // The free response by the model's recursion equals the products
    // with the Toeplitz/Hankel matrices P and Q.
    let dense = t.p() * nalgebra::DVector::from_column_slice(&dv_p)
        + t.q() * nalgebra::DVector::from_column_slice(&y_p);
    let bound: Vec<f64> = add(&e_free, &e_pq).iter().map(|e| g * e).collect();
    prop_assert!(
        within(&free, dense.as_slice(), &bound),
        "recursion {:?} vs P, Q {:?}, bound {:?}",
        free,
        dense,
        bound
    );

    let mut ydio = nalgebra::DVector::zeros(hp);
    ydio += dio.h() * nalgebra::DVector::from_column_slice(&dv_f);
    ydio += dio.p() * nalgebra::DVector::from_column_slice(&dv_p);
    ydio += dio.q() * nalgebra::DVector::from_column_slice(&y_p);
    let bound: Vec<f64> = add(&add(&e_pq, &e_h), &sim).iter().map(|e| g * e).collect();
    prop_assert!(
        within(ydio.as_slice(), &y_true, &bound),
        "Diophantine {:?} vs simulation {:?}, bound {:?}",
        ydio,
        y_true,
        bound
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(96), ..ProptestConfig::default() })]

    #[test]
    fn toeplitz_equals_diophantine_and_simulation(
        model in model(),
        horizons in horizons(),
        extra_nd in 0usize..3,
        seed in any::<u64>(),
        d in -1.0f64..1.0,
    ) {
        check_case(model, horizons, extra_nd, seed, d)?;
    }
}

/// Found by a fresh seed (RELIABILITY.md): four poles near 0.85, static
/// gain about 7000, hp 34. The recursion of the free response carries the
/// rounding of its first rows about 7000-fold (1.1e-9 of the outputs'
/// scale), beyond the fixed relative tolerance this test had.
#[test]
fn nearly_integrating_model_found_by_a_fresh_seed() {
    let a = vec![
        3.4056338174412475,
        -4.334322841553744,
        2.443050630167054,
        -0.5145280698620338,
    ];
    check_case(
        (a, vec![0.0, 0.41232327787523954], 12),
        (34, 34, true, 1),
        0,
        2389507988103534556,
        0.5388686157770901,
    )
    .unwrap();
}

#[test]
fn rebuild_in_place_equals_fresh_build() {
    let dims = ModelDims {
        na: 2,
        nb: 2,
        nd_max: 6,
    };
    let hz = Horizons::after_dead_time(20, 4);
    let mut reused = Prediction::new(dims, hz).unwrap();
    reused.update_model(&[1.5, -0.56], &[0.3, -0.1], 6).unwrap();
    reused.update_model(&[0.2, 0.1], &[1.0, 0.5], 2).unwrap();
    let mut fresh = Prediction::new(dims, hz).unwrap();
    fresh.update_model(&[0.2, 0.1], &[1.0, 0.5], 2).unwrap();
    assert_eq!(reused.h(), fresh.h());
    assert_eq!(reused.p(), fresh.p());
    assert_eq!(reused.q(), fresh.q());
    assert_eq!(reused.window(), (3, 22));
    // The columns of Δv_p past nd + nb − 1 = 3 carry no weight.
    assert!(reused.p().columns(3, 4).iter().all(|&x| x == 0.0));
}

#[test]
fn step_response_of_first_order_lag_with_dead_time() {
    // y(k) = a y(k−1) + (1−a) v(k−3): g_j = 0 for j ≤ 2, 1 − a^{j−2} after.
    let a = 0.8;
    let dims = ModelDims {
        na: 1,
        nb: 1,
        nd_max: 2,
    };
    let mut t = Prediction::new(dims, Horizons::fixed(1, 10, 1)).unwrap();
    t.update_model(&[a], &[1.0 - a], 2).unwrap();
    for (j, &g) in t.step_response().iter().enumerate() {
        let j = j as i32 + 1;
        let want = if j <= 2 { 0.0 } else { 1.0 - a.powi(j - 2) };
        assert!((g - want).abs() < 1e-14, "g_{j} = {g}, want {want}");
    }
}
