//! The Toeplitz/Hankel predictor against the Diophantine recursion and a
//! brute-force forward simulation of the plant, over random models; its
//! free response (a recursion past the head rows) against the products
//! with P and Q.

mod support;

use gpc_toeplitz::{DiophantinePredictor, Horizons, ModelDims, Prediction};
use proptest::prelude::*;
use support::{a_from_poles, close, Record};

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

proptest! {
    #![proptest_config(ProptestConfig { cases: proptest_cases::cases(96), ..ProptestConfig::default() })]

    #[test]
    fn toeplitz_equals_diophantine_and_simulation(
        (a, b, nd) in model(),
        (hp, hc, clarke, n1) in horizons(),
        extra_nd in 0usize..3,
        seed in any::<u64>(),
        d in -1.0f64..1.0,
    ) {
        let dims = ModelDims { na: a.len(), nb: b.len(), nd_max: nd + extra_nd };
        let hz = if clarke { Horizons::after_dead_time(hp, hc) } else { Horizons::fixed(n1, n1 + hp - 1, hc) };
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
        let mut rnd = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5 };
        let len = k + n2 + 1;
        let mut rec = Record { y: vec![0.0; len], v: vec![0.0; len] };
        for i in 0..k { rec.v[i] = rnd(); }
        for i in 0..hc { rec.v[k + i] = rec.v[k + i - 1] + rnd(); }
        for i in k + hc..len { rec.v[i] = rec.v[i - 1]; }
        let start = a.len().max(nd + b.len());
        for i in 0..start { rec.y[i] = rnd(); }
        for i in start..len { rec.y[i] = rec.arx(&a, &b, nd, d, i); }

        let dv_f: Vec<f64> = (0..hc).map(|i| rec.v[k + i] - rec.v[k + i - 1]).collect();
        let dv_p = rec.dv_past(k, np);
        let y_p = rec.y_past(k, ny);
        let mut yhat = vec![0.0; hp];
        t.predict_to(&dv_f, &dv_p, &y_p, &mut yhat).unwrap();
        let y_true: Vec<f64> = (n1..=n2).map(|j| rec.y[k + j]).collect();
        prop_assert!(close(&yhat, &y_true, 1e-9), "Toeplitz {:?} vs simulation {:?}", yhat, y_true);

        // The free response by the model's recursion equals the products
        // with the Toeplitz/Hankel matrices P and Q, to the tolerance of the
        // other predictions here: the recursion carries its rounding through
        // the poles for hp steps, and the products sum large terms of both
        // signs (the saved case: three poles at 0.85–0.94, outputs near
        // 1000, hp 32; they part by 1.0e-10 of the scale at the end).
        let mut free = vec![0.0; hp];
        t.free_response_to(&dv_p, &y_p, &mut free).unwrap();
        let dense = t.p() * nalgebra::DVector::from_column_slice(&dv_p)
            + t.q() * nalgebra::DVector::from_column_slice(&y_p);
        prop_assert!(close(&free, dense.as_slice(), 1e-9), "recursion {:?} vs P, Q {:?}", free, dense);

        let mut ydio = nalgebra::DVector::zeros(hp);
        ydio += dio.h() * nalgebra::DVector::from_column_slice(&dv_f);
        ydio += dio.p() * nalgebra::DVector::from_column_slice(&dv_p);
        ydio += dio.q() * nalgebra::DVector::from_column_slice(&y_p);
        prop_assert!(close(ydio.as_slice(), &y_true, 1e-9));
    }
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
