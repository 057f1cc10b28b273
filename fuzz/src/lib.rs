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

    /// `x` is finite and meets every row and bound to the solvers'
    /// a-posteriori tolerance, `1e-6` of the constraint's scale `1 + |b_j| +
    /// Σ_i |a_ji x_i|` (`QpStatus::NumericalFailure` in miqp-actuator),
    /// bounded here by the data's largest entries: `1e-6 · (1 + max|b| +
    /// n · max|a| · max|x|)`, with `max|a|` over both kinds of rows and the
    /// bounds' unit entries, plus this check's own rounding.
    pub fn check_feasible(&self, x: &[f64]) {
        assert!(x.iter().all(|v| v.is_finite()), "x = {x:?} for {self:?}");
        let finite_max = |v: &[f64]| {
            v.iter()
                .filter(|e| e.is_finite())
                .fold(0.0f64, |s, e| s.max(e.abs()))
        };
        let xm = finite_max(x);
        let rows = finite_max(&self.a).max(finite_max(&self.a_eq)).max(1.0);
        let rhs = finite_max(&self.b)
            .max(finite_max(&self.b_eq))
            .max(finite_max(&self.lb))
            .max(finite_max(&self.ub));
        let mag = self.n as f64 * rows * xm;
        let tol = 1e-6 * (1.0 + rhs + mag) + 4.0 * f64::EPSILON * (rhs + mag);
        let viol = self.problem().max_violation(x);
        assert!(
            viol <= tol,
            "violation {viol:e} beyond {tol:e}, x = {x:?} for {self:?}"
        );
    }
}
