//! Reader for `data/gpc_qp_instances.txt` (format in
//! `data/gen_gpc_qp_instances.py`) and the QP each instance stands for.

// Shared by both bench binaries; each uses a part of it.
#![allow(dead_code)]

pub mod backlash;
pub mod fixings;

use std::time::Instant;

/// One size block of the instance file.
pub struct Size {
    pub hp: usize,
    pub hc: usize,
    pub vmin: f64,
    pub vmax: f64,
    /// `H`, column-major (the file's row-major `H` is symmetric).
    pub h: Vec<f64>,
    /// Per instance: `f`, `vprev`, `dprev`.
    pub inst: Vec<(Vec<f64>, f64, f64)>,
    /// Amplitude rows `[L; −L]`, column-major `2hc × hc`.
    pub a: Vec<f64>,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
}

impl Size {
    /// `b = [vmax − vprev; vprev − vmin]` of instance `k` into `b`.
    pub fn rhs_to(&self, k: usize, b: &mut [f64]) {
        let vprev = self.inst[k].1;
        for i in 0..self.hc {
            b[i] = self.vmax - vprev;
            b[self.hc + i] = vprev - self.vmin;
        }
    }
}

pub fn load() -> Vec<Size> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/data/gpc_qp_instances.txt"
    );
    let text = std::fs::read_to_string(path).expect("benches/data/gpc_qp_instances.txt");
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("GPCQP 1"));
    let nsizes: usize = lines.next().unwrap()[7..].trim().parse().unwrap();
    let num = |s: &str| s.parse::<f64>().unwrap();
    (0..nsizes)
        .map(|_| {
            let head: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
            assert_eq!(head[0], "size");
            let hp: usize = head[1].parse().unwrap();
            let hc: usize = head[2].parse().unwrap();
            let count: usize = head[4].parse().unwrap();
            let (dvmax, vmin, vmax) = (num(head[7]), num(head[8]), num(head[9]));
            let hrow: Vec<f64> = lines
                .next()
                .unwrap()
                .split_whitespace()
                .skip(1)
                .map(num)
                .collect();
            assert_eq!(hrow.len(), hc * hc);
            let mut h = vec![0.0; hc * hc];
            for i in 0..hc {
                for j in 0..hc {
                    h[i + j * hc] = hrow[i * hc + j];
                }
            }
            let inst = (0..count)
                .map(|_| {
                    let v: Vec<f64> = lines.next().unwrap().split_whitespace().map(num).collect();
                    (v[..hc].to_vec(), v[hc], v[hc + 1])
                })
                .collect();
            let m = 2 * hc;
            let mut a = vec![0.0; m * hc];
            for i in 0..hc {
                for j in 0..=i {
                    a[i + j * m] = 1.0;
                    a[hc + i + j * m] = -1.0;
                }
            }
            Size {
                hp,
                hc,
                vmin,
                vmax,
                h,
                inst,
                a,
                lb: vec![-dvmax; hc],
                ub: vec![dvmax; hc],
            }
        })
        .collect()
}

/// Median and 99th percentile of `t` (sorted in place).
pub fn median_p99(t: &mut [f64]) -> (f64, f64) {
    t.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let q = |p: f64| t[((t.len() - 1) as f64 * p).round() as usize];
    (q(0.5), q(0.99))
}

/// Seconds per call of `f`, averaged over `reps` calls.
pub fn time_per_call(reps: usize, mut f: impl FnMut()) -> f64 {
    let t0 = Instant::now();
    for _ in 0..reps {
        f();
    }
    t0.elapsed().as_secs_f64() / reps as f64
}
