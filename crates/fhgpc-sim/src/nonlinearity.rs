//! The static nonlinearities `v = f(u)` of the chapter 5 plants.

use serde::Deserialize;

/// Iteration cap of [`Nonlinearity::inverse`]: bisection halves the bracket
/// each step, so 200 steps reach the spacing of `f64` on any finite interval.
const MAX_INVERSE_ITERATIONS: usize = 200;

/// A static nonlinearity of chapter 5 of the seed (`u` is the actuator output).
///
/// Each is strictly increasing on the domain [`Nonlinearity::increasing_above`]
/// gives, which the scenario's actuator range must lie in.
///
/// ```
/// use fhgpc_sim::Nonlinearity;
/// let f = Nonlinearity::SquareC;
/// assert!((f.eval(0.5) - 0.5).abs() < 1e-15);
/// let u = f.inverse(0.5, 0.0, 1.0);
/// assert!((u - 0.5).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Nonlinearity {
    /// System A: `ln(30 u + 1) / 3.43`.
    LogA,
    /// System B: `u · exp(0.9 u)` (the seed prints `u * e(0.9u)`).
    ExpB,
    /// System C: `u² + 0.5 u`.
    SquareC,
    /// The nonlinearity the `varying` scenario switches to: `u³ + 0.5 u`.
    Cubic,
}

impl Nonlinearity {
    /// The scenario file's name of the nonlinearity.
    pub fn name(self) -> &'static str {
        match self {
            Self::LogA => "log_a",
            Self::ExpB => "exp_b",
            Self::SquareC => "square_c",
            Self::Cubic => "cubic",
        }
    }

    /// `f(u)`.
    pub fn eval(self, u: f64) -> f64 {
        match self {
            Self::LogA => (30.0 * u).ln_1p() / 3.43,
            Self::ExpB => u * (0.9 * u).exp(),
            Self::SquareC => u * u + 0.5 * u,
            Self::Cubic => u * u * u + 0.5 * u,
        }
    }

    /// `f'(u)`, the local gain used to linearise the plant.
    pub fn slope(self, u: f64) -> f64 {
        match self {
            Self::LogA => 30.0 / (3.43 * (30.0 * u + 1.0)),
            Self::ExpB => (0.9 * u).exp() * (1.0 + 0.9 * u),
            Self::SquareC => 2.0 * u + 0.5,
            Self::Cubic => 3.0 * u * u + 0.5,
        }
    }

    /// The infimum of the domain on which `f` is defined and strictly
    /// increasing (`f' > 0` strictly above it).
    pub fn increasing_above(self) -> f64 {
        match self {
            Self::LogA => -1.0 / 30.0,
            Self::ExpB => -1.0 / 0.9,
            Self::SquareC => -0.25,
            Self::Cubic => f64::NEG_INFINITY,
        }
    }

    /// `f⁻¹(v)` restricted to `[lo, hi]`: `lo` below `f(lo)`, `hi` above
    /// `f(hi)`, otherwise the unique `u` with `f(u) = v` to the last bit, by
    /// bisection (at most 200 steps). `[lo, hi]` must lie in the increasing
    /// domain; a NaN `v` gives NaN.
    pub fn inverse(self, v: f64, lo: f64, hi: f64) -> f64 {
        invert_increasing(|u| self.eval(u), v, lo, hi)
    }
}

/// `g⁻¹(v)` of a nondecreasing `g` restricted to `[lo, hi]`: `lo` below
/// `g(lo)`, `hi` above `g(hi)`, otherwise a `u` with `g(u) = v` to the last
/// bit, by bisection (at most 200 steps); a NaN `v` gives NaN. On a flat
/// stretch at `v` it returns a point of it.
///
/// ```
/// let u = fhgpc_sim::invert_increasing(|u| u * u, 0.25, 0.0, 1.0);
/// assert!((u - 0.5).abs() < 1e-12);
/// ```
pub fn invert_increasing(g: impl Fn(f64) -> f64, v: f64, lo: f64, hi: f64) -> f64 {
    if v.is_nan() {
        return f64::NAN;
    }
    if v <= g(lo) {
        return lo;
    }
    if v >= g(hi) {
        return hi;
    }
    let (mut lo, mut hi) = (lo, hi);
    for _ in 0..MAX_INVERSE_ITERATIONS {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) < v {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Nonlinearity; 4] = [
        Nonlinearity::LogA,
        Nonlinearity::ExpB,
        Nonlinearity::SquareC,
        Nonlinearity::Cubic,
    ];

    /// The inverse against the closed forms that exist (log, quadratic,
    /// Cardano) and, for `exp_b`, against `f` itself.
    #[test]
    fn inverse_matches_closed_forms() {
        for i in 0..=100 {
            let u = f64::from(i) / 100.0;
            for f in ALL {
                let v = f.eval(u);
                let closed = match f {
                    Nonlinearity::LogA => (3.43 * v).exp_m1() / 30.0,
                    Nonlinearity::SquareC => (-0.5 + (0.25 + 4.0 * v).sqrt()) / 2.0,
                    Nonlinearity::Cubic => {
                        // u³ + p u − v = 0 with p = 0.5 > 0: one real root.
                        let (p, q) = (0.5_f64, -v);
                        let s = (q * q / 4.0 + p * p * p / 27.0).sqrt();
                        (-q / 2.0 + s).cbrt() + (-q / 2.0 - s).cbrt()
                    }
                    Nonlinearity::ExpB => u,
                };
                let inv = f.inverse(v, 0.0, 1.0);
                assert!(
                    (inv - closed).abs() < 1e-12,
                    "{f:?} at {u}: {inv} vs {closed}"
                );
                assert!((f.eval(inv) - v).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn inverse_clips_to_the_range() {
        for f in ALL {
            assert_eq!(f.inverse(-1.0, 0.0, 1.0), 0.0);
            assert_eq!(f.inverse(100.0, 0.0, 1.0), 1.0);
            assert!(f.inverse(f64::NAN, 0.0, 1.0).is_nan());
        }
    }

    /// The analytic slope against a central difference.
    #[test]
    fn slope_matches_central_difference() {
        let h = 1e-6;
        for i in 0..=20 {
            let u = f64::from(i) / 20.0;
            for f in ALL {
                let fd = (f.eval(u + h) - f.eval(u - h)) / (2.0 * h);
                assert!((f.slope(u) - fd).abs() < 1e-7, "{f:?} at {u}");
            }
        }
    }

    #[test]
    fn slope_vanishes_at_the_domain_edge() {
        for f in [Nonlinearity::ExpB, Nonlinearity::SquareC] {
            assert!(f.slope(f.increasing_above()).abs() < 1e-15);
        }
        assert!(Nonlinearity::LogA.slope(-1.0 / 30.0 + 1e-9) > 1e6);
    }
}
