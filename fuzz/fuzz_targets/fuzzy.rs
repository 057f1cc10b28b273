//! The singleton fuzzy model (ts-fuzzy): partitions from arbitrary cores,
//! evaluation, slope and memberships at arbitrary points, the monotone
//! projection: typed errors, never a panic; finite data give finite values.
#![no_main]

use fhgpc_fuzz::Bytes;
use libfuzzer_sys::fuzz_target;
use ts_fuzzy::{monotone_projection, Direction, Partition, SingletonModel};

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let n = b.range(0, 10);
    let cores: Vec<f64> = if b.u8() % 2 == 0 {
        (0..n).map(|_| b.f64()).collect()
    } else {
        let (lo, hi) = (b.f64(), b.f64());
        match Partition::uniform(lo, hi, n) {
            Ok(p) => p.cores().to_vec(),
            Err(_) => return,
        }
    };
    let Ok(p) = Partition::new(cores) else {
        return;
    };
    let d: Vec<f64> = (0..p.len()).map(|_| b.f64()).collect();
    let finite = d.iter().all(|v| v.is_finite() && v.abs() <= 1e12);
    // the slope Δd/h of finite data is itself a double only while that ratio
    // is: cores 1e-307 apart (accepted, 1/h is finite) overflow it to ±inf,
    // the IEEE result (fuzz finding of issue 17, RELIABILITY.md)
    let cores = p.cores();
    let slope_max = d
        .windows(2)
        .zip(cores.windows(2))
        .fold(0.0f64, |m, (dd, cc)| {
            m.max((dd[1] - dd[0]).abs() / (cc[1] - cc[0]))
        });
    let representable = slope_max.is_finite();
    let Ok(mut f) = SingletonModel::new(p.clone(), d.clone()) else {
        return;
    };
    let mut mu = vec![0.0; p.len()];
    while !b.is_empty() {
        let x = b.f64();
        let (v, s) = (f.eval(x), f.slope(x));
        let _ = p.memberships_into(x, &mut mu);
        if x.is_finite() && finite {
            assert!(
                v.is_finite() && (s.is_finite() || !representable),
                "f({x:e}) = {v}, slope {s}; cores {:?}, d {d:?}",
                p.cores()
            );
            let sum: f64 = mu.iter().sum();
            assert!((sum - 1.0).abs() <= 1e-9, "memberships sum to {sum}");
        }
        if x.is_nan() {
            assert!(f.try_eval(x).is_err() && f.try_slope(x).is_err());
        }
        if b.u8() < 32 {
            let w: Vec<f64> = (0..d.len()).map(|_| b.f64()).collect();
            if let Ok(m) = monotone_projection(&d, Some(&w), Direction::Increasing) {
                if finite {
                    assert!(m.windows(2).all(|p| p[0] <= p[1]), "{m:?}");
                }
                let _ = f.set_consequents(&m);
            }
        }
    }
});
