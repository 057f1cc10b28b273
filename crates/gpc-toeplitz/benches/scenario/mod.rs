//! The chapter-5 structure (na = 1, nb = 2, nd = 10) and a recorded closed
//! loop, shared by `benches/gpc.rs` and `examples/move_loop.rs`.

use gpc_toeplitz::{Gpc, GpcSettings, Horizons, Limits, ModelDims, Past, QpStatus, Reference};

pub const DIMS: ModelDims = ModelDims {
    na: 1,
    nb: 2,
    nd_max: 10,
};
pub const MODEL_A: ([f64; 1], [f64; 2]) = ([0.992], [0.004, 0.004]);
pub const MODEL_B: ([f64; 1], [f64; 2]) = ([0.99], [0.006, 0.004]);
pub const LIMITS: Limits = Limits {
    v_min: 0.0,
    v_max: 1.2,
    dv_max: 0.02,
    y_min: -0.05,
    y_max: 1.02,
};

/// Past vectors of a closed loop through two set-point steps, so that the
/// rate and output limits bind in part of the record and the warm start
/// sees consecutive states.
pub struct Record {
    pub dv: Vec<[f64; 11]>,
    pub y: Vec<[f64; 2]>,
    pub v: Vec<f64>,
}

impl Record {
    pub fn new(hz: Horizons) -> Record {
        let mut gpc = Gpc::new(DIMS, hz, GpcSettings::default()).unwrap();
        gpc.update_model_and_dead_time(&MODEL_A.0, &MODEL_A.1, 10)
            .unwrap();
        let n = 400;
        let (mut v, mut y) = (vec![0.0; n + 13], vec![0.0; n + 13]);
        let mut rec = Record {
            dv: Vec::new(),
            y: Vec::new(),
            v: Vec::new(),
        };
        for k in 13..n + 13 {
            y[k] = 0.992 * y[k - 1] + 0.004 * (v[k - 11] + v[k - 12]);
            let mut dv = [0.0; 11];
            for (p, d) in dv.iter_mut().enumerate() {
                *d = v[k - 1 - p] - v[k - 2 - p];
            }
            let yp = [y[k], y[k - 1]];
            let past = Past {
                dv: &dv,
                y: &yp,
                v: v[k - 1],
            };
            let out = gpc
                .constrained_move(
                    &past,
                    Reference::Constant(Record::set_point(k - 13)),
                    &LIMITS,
                )
                .unwrap();
            assert_eq!(out.status, QpStatus::Optimal);
            v[k] = out.v;
            rec.dv.push(dv);
            rec.y.push(yp);
            rec.v.push(v[k - 1]);
        }
        rec
    }

    /// The set point at record sample `i`.
    pub fn set_point(i: usize) -> f64 {
        if i < 187 {
            1.0
        } else {
            0.2
        }
    }

    pub fn len(&self) -> usize {
        self.v.len()
    }

    /// The past of record sample `i`.
    pub fn past(&self, i: usize) -> Past<'_> {
        Past {
            dv: &self.dv[i],
            y: &self.y[i],
            v: self.v[i],
        }
    }
}
