//! The backlash MIQP instances of `backlash_miqp.rs` (its module doc gives
//! the construction), shared with `examples/miqp_kernel.rs`.

use super::load;
use miqp_actuator::BacklashMld;

const W: f64 = 0.04;
const DU_MAX: f64 = 0.05;
const RHO: f64 = 1e-3;
const EPS: f64 = 1e-6;

pub struct Instance {
    pub h: Vec<f64>,
    pub f: Vec<f64>,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
}

/// The MLD model, its bounds `lb`, `ub` and one instance per GPC instance.
pub fn build() -> (BacklashMld, Vec<f64>, Vec<f64>, Vec<Instance>) {
    let sizes = load();
    let s = sizes
        .iter()
        .find(|s| s.hp == 15 && s.hc == 2)
        .expect("Hp=15, Hc=2");
    let mld = BacklashMld::new(2, 0.0, 1.0, W, DU_MAX).unwrap();
    let (n, m) = (mld.n(), mld.m());
    let (mut lb, mut ub) = (vec![0.0; n], vec![0.0; n]);
    mld.bounds_to(&mut lb, &mut ub).unwrap();
    let inst = s
        .inst
        .iter()
        .map(|(fg, vprev, dprev)| {
            let ua = *vprev;
            let uc = (ua + dprev * 0.5 * W).clamp(0.0, 1.0);
            let k = 30.0 / (3.43 * (30.0 * ua + 1.0));
            let (mut h, mut f) = (vec![0.0; n * n], vec![0.0; n]);
            mld.cost_to(&s.h, fg, k, uc, ua, RHO, EPS, &mut h, &mut f)
                .unwrap();
            let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
            mld.rows_to(uc, ua, &mut a, &mut b).unwrap();
            Instance { h, f, a, b }
        })
        .collect();
    (mld, lb, ub, inst)
}
