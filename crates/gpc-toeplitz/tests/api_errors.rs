//! One bad argument at a time: each is a typed error and changes nothing.

use gpc_toeplitz::{
    DiophantinePredictor, Error, Gpc, GpcSettings, HessianStatus, Horizons, Limits, ModelDims,
    Past, Prediction, QpStatus, Reference, ReferenceFilter, UnconstrainedGain,
};

const DIMS: ModelDims = ModelDims {
    na: 2,
    nb: 2,
    nd_max: 3,
};

fn gpc() -> Gpc {
    let mut g = Gpc::new(
        DIMS,
        Horizons::after_dead_time(8, 3),
        GpcSettings::default(),
    )
    .unwrap();
    g.update_model_and_dead_time(&[1.2, -0.3], &[0.05, 0.05], 2)
        .unwrap();
    g
}

const DV: [f64; 4] = [0.0; 4];
const Y: [f64; 3] = [0.0; 3];

fn past() -> Past<'static> {
    Past {
        dv: &DV,
        y: &Y,
        v: 0.0,
    }
}

#[test]
fn bad_horizons() {
    let s = GpcSettings::default();
    let cases = [
        (Horizons::after_dead_time(5, 0), "hc = 0"),
        (Horizons::after_dead_time(5, 6), "hc > hp"),
        (Horizons::after_dead_time(0, 0), "hp = 0"),
        (
            Horizons::fixed(0, 4, 1),
            "N1 = 0 (y(k) is measured, not predicted)",
        ),
        (Horizons::fixed(4, 3, 1), "N2 < N1"),
        (Horizons::fixed(2, 4, 4), "hc > hp"),
    ];
    for (hz, what) in cases {
        let want = Err(Error::InvalidHorizon { what });
        assert_eq!(Gpc::new(DIMS, hz, s).map(|_| ()), want);
        assert_eq!(Prediction::new(DIMS, hz).map(|_| ()), want);
        assert_eq!(DiophantinePredictor::new(DIMS, hz).map(|_| ()), want);
    }
    let no_b = ModelDims { nb: 0, ..DIMS };
    assert!(matches!(
        Gpc::new(no_b, Horizons::after_dead_time(5, 1), s),
        Err(Error::DimensionMismatch { .. })
    ));
}

#[test]
fn bad_settings() {
    let hz = Horizons::after_dead_time(5, 2);
    let with = |f: fn(&mut GpcSettings)| {
        let mut s = GpcSettings::default();
        f(&mut s);
        Gpc::new(DIMS, hz, s).map(|_| ())
    };
    assert_eq!(
        with(|s| s.lambda = -1e-3),
        Err(Error::InvalidWeight { what: "lambda < 0" })
    );
    assert_eq!(
        with(|s| s.lambda = f64::NAN),
        Err(Error::NonFinite { what: "lambda" })
    );
    assert_eq!(
        with(|s| s.lambda = f64::INFINITY),
        Err(Error::NonFinite { what: "lambda" })
    );
    assert_eq!(
        with(|s| s.slack_quadratic = 0.0),
        Err(Error::InvalidWeight {
            what: "slack_quadratic"
        })
    );
    assert_eq!(
        with(|s| s.slack_linear = f64::NAN),
        Err(Error::NonFinite {
            what: "slack_linear"
        })
    );
    assert!(matches!(
        with(|s| s.qp.max_iter = 0),
        Err(Error::InvalidWeight { .. })
    ));
    assert_eq!(with(|s| s.lambda = 0.0), Ok(()));
}

#[test]
fn bad_model_changes_nothing() {
    let mut g = gpc();
    let before = g.clone();
    let nan = [f64::NAN, 0.0];
    let inf = [0.1, f64::INFINITY];
    assert_eq!(
        g.update_model(&nan, &[0.1, 0.1]),
        Err(Error::NonFinite { what: "a" })
    );
    assert_eq!(
        g.update_model(&[0.5, 0.1], &inf),
        Err(Error::NonFinite { what: "b" })
    );
    assert_eq!(
        g.update_model(&[0.5], &[0.1, 0.1]),
        Err(Error::DimensionMismatch {
            what: "a",
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        g.update_model(&[0.5, 0.1], &[0.1, 0.1, 0.1]),
        Err(Error::DimensionMismatch {
            what: "b",
            expected: 2,
            got: 3
        })
    );
    assert_eq!(
        g.update_model_and_dead_time(&[0.5, 0.1], &[0.1, 0.1], 4),
        Err(Error::DeadTimeTooLarge { nd: 4, nd_max: 3 })
    );
    assert_eq!(
        g.set_lambda(-1.0),
        Err(Error::InvalidWeight { what: "lambda < 0" })
    );
    assert_eq!(g.prediction().h(), before.prediction().h());
    assert_eq!(g.prediction().p(), before.prediction().p());
    assert_eq!(g.prediction().a(), before.prediction().a());
    assert_eq!(g.gain().row(), before.gain().row());
    assert_eq!(g.settings(), before.settings());
}

#[test]
fn unstable_models_are_accepted() {
    let mut g = gpc();
    assert_eq!(
        g.update_model(&[2.5, -0.2], &[0.1, 0.2]),
        Ok(HessianStatus::Ok)
    );
    let out = g
        .constrained_move(&past(), Reference::Constant(1.0), &Limits::NONE)
        .unwrap();
    assert_eq!(out.status, QpStatus::Optimal);
}

#[test]
fn singular_hessian_is_a_status_not_an_error() {
    let mut g = gpc();
    g.set_lambda(0.0).unwrap();
    assert_eq!(
        g.update_model(&[0.5, 0.1], &[0.0, 0.0]),
        Ok(HessianStatus::SingularHessian)
    );
    assert_eq!(
        g.unconstrained_move(&past(), Reference::Constant(1.0)),
        Ok(0.0)
    );
    let out = g
        .constrained_move(&past(), Reference::Constant(1.0), &Limits::NONE)
        .unwrap();
    assert_eq!(out.status, QpStatus::NotConvex);
}

#[test]
fn bad_limits() {
    let mut g = gpc();
    let r = Reference::Constant(1.0);
    let cases = [
        (
            Limits {
                y_min: 2.0,
                y_max: 1.0,
                ..Limits::NONE
            },
            Error::InvalidLimits {
                what: "y_min > y_max",
            },
        ),
        (
            Limits {
                v_min: 2.0,
                v_max: 1.0,
                ..Limits::NONE
            },
            Error::InvalidLimits {
                what: "v_min > v_max",
            },
        ),
        (
            Limits {
                v_min: f64::INFINITY,
                ..Limits::NONE
            },
            Error::InvalidLimits {
                what: "v_min > v_max",
            },
        ),
        (
            Limits {
                y_max: f64::NEG_INFINITY,
                ..Limits::NONE
            },
            Error::InvalidLimits {
                what: "y_min > y_max",
            },
        ),
        (
            Limits {
                y_min: f64::NAN,
                ..Limits::NONE
            },
            Error::NonFinite {
                what: "y_min > y_max",
            },
        ),
        (
            Limits {
                dv_max: 0.0,
                ..Limits::NONE
            },
            Error::InvalidLimits {
                what: "dv_max <= 0",
            },
        ),
        (
            Limits {
                dv_max: -1.0,
                ..Limits::NONE
            },
            Error::InvalidLimits {
                what: "dv_max <= 0",
            },
        ),
        (
            Limits {
                dv_max: f64::NAN,
                ..Limits::NONE
            },
            Error::NonFinite { what: "dv_max" },
        ),
    ];
    for (l, e) in cases {
        assert_eq!(g.constrained_move(&past(), r, &l), Err(e));
    }
    let equal = Limits {
        y_min: 1.0,
        y_max: 1.0,
        ..Limits::NONE
    };
    assert!(g.constrained_move(&past(), r, &equal).is_ok());
}

#[test]
fn bad_signals() {
    let mut g = gpc();
    let r = Reference::Constant(1.0);
    let l = Limits::NONE;
    let short = Past {
        dv: &DV[..3],
        ..past()
    };
    let want = Err(Error::DimensionMismatch {
        what: "past.dv",
        expected: 4,
        got: 3,
    });
    assert_eq!(g.constrained_move(&short, r, &l), want);
    assert_eq!(g.unconstrained_move(&short, r), want.map(|o| o.dv));
    let long_y = [0.0; 4];
    let bad_y = Past {
        y: &long_y,
        ..past()
    };
    assert!(matches!(
        g.unconstrained_move(&bad_y, r),
        Err(Error::DimensionMismatch { what: "past.y", .. })
    ));
    let nan_y = [0.0, f64::NAN, 0.0];
    let p = Past {
        y: &nan_y,
        ..past()
    };
    assert_eq!(
        g.unconstrained_move(&p, r),
        Err(Error::NonFinite { what: "past.y" })
    );
    let inf_dv = [0.0, 0.0, f64::INFINITY, 0.0];
    let p = Past {
        dv: &inf_dv,
        ..past()
    };
    assert_eq!(
        g.constrained_move(&p, r, &l),
        Err(Error::NonFinite { what: "past.dv" })
    );
    let p = Past {
        v: f64::NAN,
        ..past()
    };
    assert_eq!(
        g.constrained_move(&p, r, &l),
        Err(Error::NonFinite { what: "past.v" })
    );
    assert_eq!(
        g.unconstrained_move(&past(), Reference::Constant(f64::INFINITY)),
        Err(Error::NonFinite { what: "reference" })
    );
    let profile = [1.0; 7];
    assert_eq!(
        g.constrained_move(&past(), Reference::Profile(&profile), &l),
        Err(Error::DimensionMismatch {
            what: "reference profile",
            expected: 8,
            got: 7
        })
    );
    let mut nan_profile = [1.0; 8];
    nan_profile[5] = f64::NAN;
    assert_eq!(
        g.constrained_move(&past(), Reference::Profile(&nan_profile), &l),
        Err(Error::NonFinite { what: "reference" })
    );
    // A rejected call leaves the plan alone.
    let ok = g
        .constrained_move(&past(), r, &Limits { dv_max: 0.01, ..l })
        .unwrap();
    let plan = g.plan().to_vec();
    let _ = g.constrained_move(&short, r, &l);
    assert_eq!(g.plan(), &plan[..]);
    assert_eq!(ok.dv, plan[0]);
}

#[test]
fn bad_free_standing_calls() {
    let mut pred = Prediction::new(DIMS, Horizons::after_dead_time(4, 2)).unwrap();
    let mut out = [0.0; 3];
    assert!(matches!(
        pred.free_response_to(&DV, &Y, &mut out),
        Err(Error::DimensionMismatch { what: "out", .. })
    ));
    assert!(matches!(
        pred.predict_to(&[0.0], &DV, &Y, &mut [0.0; 4]),
        Err(Error::DimensionMismatch {
            what: "dv_future",
            ..
        })
    ));
    pred.update_model(&[0.5, 0.1], &[0.1, 0.1], 1).unwrap();
    let mut k = UnconstrainedGain::new(&pred).unwrap();
    assert_eq!(
        k.update(&pred, -1.0),
        Err(Error::InvalidWeight { what: "lambda < 0" })
    );
    assert_eq!(
        k.update(&pred, f64::NAN),
        Err(Error::NonFinite { what: "lambda" })
    );
    let other = Prediction::new(DIMS, Horizons::after_dead_time(5, 2)).unwrap();
    assert!(matches!(
        k.update(&other, 1.0),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(ReferenceFilter::new(1.0, 0.0).is_err());
    assert!(ReferenceFilter::new(-0.1, 0.0).is_err());
    assert!(ReferenceFilter::new(f64::NAN, 0.0).is_err());
    let mut f = ReferenceFilter::new(0.5, 0.0).unwrap();
    assert_eq!(
        f.step(f64::NAN),
        Err(Error::NonFinite { what: "set point" })
    );
    assert_eq!(f.value(), 0.0);
    assert!(f.reset(f64::INFINITY).is_err());
}
