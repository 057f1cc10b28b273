//! What the fuzz targets share: reading values out of libFuzzer's bytes,
//! and the invariants every controller output must meet.

use fhgpc::{Config, Controller, StepOutput};

/// Values that break numerical code more often than random bits do.
const SPECIAL: [f64; 16] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    1e12,
    -1e12,
];

/// A cursor over the fuzzer's bytes; reads past the end give zeros, so
/// every input decodes to something.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }

    pub fn is_empty(&self) -> bool {
        self.pos >= self.data.len()
    }

    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }

    /// An integer in `lo..=hi`.
    pub fn range(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.u32() as usize % (hi - lo + 1)
    }

    /// A double: a special value, a moderate one (`[-4, 4]` in 1/64 steps)
    /// or raw bits, chosen by a tag byte.
    pub fn f64(&mut self) -> f64 {
        match self.u8() % 4 {
            0 => SPECIAL[usize::from(self.u8()) % SPECIAL.len()],
            1 => {
                let mut b = [0u8; 8];
                b.iter_mut().for_each(|v| *v = self.u8());
                f64::from_bits(u64::from_le_bytes(b))
            }
            _ => f64::from(self.u8() as i8) / 32.0,
        }
    }

    /// A double in `[lo, hi]` (a fraction of the interval from one byte).
    pub fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * f64::from(self.u8()) / 255.0
    }
}

/// The contract of every returned `u`: a number within the actuator range.
pub fn check_output(cfg: &Config, out: &StepOutput) {
    assert!(
        out.u >= cfg.u_min && out.u <= cfg.u_max,
        "u = {} outside [{}, {}]",
        out.u,
        cfg.u_min,
        cfg.u_max
    );
    assert!(
        out.fallback_level <= 3,
        "fallback level {}",
        out.fallback_level
    );
}

/// Runs `n` samples of a first-order plant around the controller (no
/// faults), checking every output: what a state that came out of a fuzzed
/// path must still be able to do.
pub fn run_clean(c: &mut Controller, n: usize) {
    let cfg = *c.config();
    let mut y = 0.0;
    for k in 0..n {
        let r = if k < n / 2 { 0.3 } else { 0.7 };
        let r = cfg.u_min + r * (cfg.u_max - cfg.u_min);
        match c.step(r, y) {
            Ok(out) => {
                check_output(&cfg, &out);
                y = 0.9 * y + 0.1 * out.u;
            }
            Err(e) => check_output(&cfg, &e.held),
        }
    }
}

/// A small QP's data (column-major, as [`miqp_actuator::QpProblem`]).
#[derive(Debug)]
pub struct Problem {
    pub n: usize,
    pub m: usize,
    pub m_eq: usize,
    h: Vec<f64>,
    f: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    a_eq: Vec<f64>,
    b_eq: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
}

/// A problem of up to 5 variables, 5 rows and 2 equalities. `H` is
/// `LᵀL + δI` from fuzzed `L` most of the time (convex), else fuzzed
/// symmetric entries (indefinite or singular ones included).
pub fn problem(b: &mut Bytes) -> Problem {
    let n = b.range(1, 5);
    let m = b.range(0, 5);
    let m_eq = b.range(0, 2);
    let mut h = vec![0.0; n * n];
    if b.u8() % 4 != 0 {
        let l: Vec<f64> = (0..n * n).map(|_| b.f64()).collect();
        let delta = b.within(0.0, 1.0);
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..n).map(|t| l[t + i * n] * l[t + j * n]).sum();
                h[i + j * n] = s + if i == j { delta } else { 0.0 };
            }
        }
    } else {
        for j in 0..n {
            for i in 0..=j {
                let v = b.f64();
                h[i + j * n] = v;
                h[j + i * n] = v;
            }
        }
    }
    let mut vec = |len: usize| -> Vec<f64> { (0..len).map(|_| b.f64()).collect() };
    let f = vec(n);
    let a = vec(m * n);
    let bb = vec(m);
    let a_eq = vec(m_eq * n);
    let b_eq = vec(m_eq);
    let mut lb = vec(n);
    let mut ub = vec(n);
    // half the time plain boxes, so that solvable problems are common
    for i in 0..n {
        if b.u8() % 2 == 0 {
            lb[i] = -1.0 - b.within(0.0, 4.0);
            ub[i] = 1.0 + b.within(0.0, 4.0);
        }
    }
    Problem {
        n,
        m,
        m_eq,
        h,
        f,
        a,
        b: bb,
        a_eq,
        b_eq,
        lb,
        ub,
    }
}

impl Problem {
    pub fn lb(&self) -> &[f64] {
        &self.lb
    }

    pub fn ub(&self) -> &[f64] {
        &self.ub
    }

    pub fn problem(&self) -> miqp_actuator::QpProblem<'_> {
        miqp_actuator::QpProblem::new(&self.h, &self.f)
            .with_inequalities(&self.a, &self.b)
            .with_equalities(&self.a_eq, &self.b_eq)
            .with_bounds(&self.lb, &self.ub)
    }

    /// A problem of the two open defects of the dense QP (issue 17, the
    /// ignored tests of `miqp-actuator/tests/fuzz_regressions.rs`): a
    /// tiny diagonal of `H` (below 1e-150: a subnormal one's reciprocal
    /// overflows, Optimal with a NaN `x`; at 2.2e-308 the bounds are ignored,
    /// x = -7.8e33 for a box [-1, 1]), or finite entries so large (beyond ~1e150) that products
    /// overflow inside (a row whose norm overflows is taken for a zero row
    /// and dropped; `f = MAX` gives a NaN `x`). Skipped by the targets so that they find other defects;
    /// remove with the fix.
    pub fn has_open_defect(&self) -> bool {
        let n = self.n;
        let subnormal = (0..n).any(|i| {
            let d = self.h[i + i * n];
            d != 0.0 && d.abs() < 1e-150
        });
        let huge = |v: &[f64]| v.iter().any(|e| e.abs() > 1e150);
        subnormal
            || [&self.a, &self.a_eq, &self.b, &self.b_eq, &self.f, &self.h]
                .iter()
                .any(|v| huge(v))
    }

    /// `x` is finite and meets every row and bound to the solver's accuracy:
    /// `1e-6` of the data's scale, plus the rounding of the least-distance
    /// form, which meets a row only to `ε` times the row's norm times the
    /// unconstrained minimiser's size `|H⁻¹f|`: with `f = -1e12` and `H ≈ 1` a bound at 1 is met
    /// to ~1e-4 (fuzz finding of issue 17: the accuracy of the dual method,
    /// which `QpSettings` does not state yet); a violation beyond it is a
    /// defect.
    /// `max_i |(H⁻¹f)_i|` by Gaussian elimination with partial pivoting
    /// (n <= 5); infinite when `H` is singular to working precision.
    fn unconstrained_size(&self) -> f64 {
        let n = self.n;
        let mut m = self.h.clone();
        let mut r = self.f.clone();
        for c in 0..n {
            let p = (c..n)
                .max_by(|&i, &j| m[i + c * n].abs().total_cmp(&m[j + c * n].abs()))
                .unwrap_or(c);
            if m[p + c * n] == 0.0 {
                return f64::INFINITY;
            }
            for k in 0..n {
                m.swap(c + k * n, p + k * n);
            }
            r.swap(c, p);
            for i in c + 1..n {
                let l = m[i + c * n] / m[c + c * n];
                for k in c..n {
                    m[i + k * n] -= l * m[c + k * n];
                }
                r[i] -= l * r[c];
            }
        }
        for c in (0..n).rev() {
            let s: f64 = (c + 1..n).map(|k| m[c + k * n] * r[k]).sum();
            r[c] = (r[c] - s) / m[c + c * n];
        }
        r.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    }

    pub fn check_feasible(&self, x: &[f64]) {
        assert!(x.iter().all(|v| v.is_finite()), "x = {x:?} for {self:?}");
        let finite_max = |v: &[f64]| {
            v.iter()
                .filter(|e| e.is_finite())
                .fold(0.0f64, |s, e| s.max(e.abs()))
        };
        let n = self.n;
        let x_unc = self.unconstrained_size();
        let xm = finite_max(x);
        let rows = finite_max(&self.a) + finite_max(&self.a_eq) + 1.0;
        let scale = 1.0 + finite_max(&self.b) + finite_max(&self.b_eq) + rows * xm;
        // QpSettings::primal_tol (1e-9) acts on normalised rows: a row of
        // norm 1e12 is met to ~1e3 in its own units
        let tol = 1e-6 * scale + 1e-8 * rows + 8.0 * f64::EPSILON * rows * x_unc;
        let viol = self.problem().max_violation(x);
        assert!(
            viol <= tol,
            "violation {viol:e} beyond {tol:e}, x = {x:?} for {self:?}"
        );
    }
}
