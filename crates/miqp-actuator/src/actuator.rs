//! Actuator simulators (state: the actuator output `u_a`) and the linear
//! constraints of saturation and rate limits over a control horizon.

use std::fmt;

/// Invalid actuator parameters or buffers.
///
/// ```
/// use miqp_actuator::{ActuatorError, Saturation};
/// assert_eq!(Saturation::new(1.0, 0.0).unwrap_err(), ActuatorError::Limits);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ActuatorError {
    /// `u_min < u_max` must hold, both finite.
    Limits,
    /// A rate limit or dead band must be finite and positive (dead band:
    /// non-negative and below `u_max − u_min`).
    Parameter {
        /// Which parameter.
        what: &'static str,
    },
    /// A buffer or state has the wrong length or a non-finite value.
    Buffer {
        /// Which argument.
        what: &'static str,
    },
}

impl fmt::Display for ActuatorError {
    fn fmt(&self, fm: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ActuatorError::Limits => write!(fm, "need finite u_min < u_max"),
            ActuatorError::Parameter { what } => write!(fm, "invalid actuator parameter `{what}`"),
            ActuatorError::Buffer { what } => write!(fm, "`{what}` has a wrong length or a NaN"),
        }
    }
}

impl std::error::Error for ActuatorError {}

/// A simulated actuator: command in, output out, state = the output.
pub trait Actuator {
    /// Applies command `u` for one sample and returns the output `u_a(k)`.
    /// A non-finite command holds the output.
    fn step(&mut self, u: f64) -> f64;
    /// The current output `u_a`.
    fn output(&self) -> f64;
    /// Sets the output state (clipped to the limits).
    fn reset(&mut self, u_a: f64);
}

fn check_limits(u_min: f64, u_max: f64) -> Result<(), ActuatorError> {
    if u_min.is_finite() && u_max.is_finite() && u_min < u_max {
        Ok(())
    } else {
        Err(ActuatorError::Limits)
    }
}

/// The state every simulator shares: the output `u_a`, kept in
/// `[u_min, u_max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ClippedOutput {
    u_min: f64,
    u_max: f64,
    u_a: f64,
}

impl ClippedOutput {
    /// Limits `[u_min, u_max]` (finite, `u_min < u_max`); output at `u_min`.
    fn new(u_min: f64, u_max: f64) -> Result<Self, ActuatorError> {
        check_limits(u_min, u_max)?;
        Ok(Self {
            u_min,
            u_max,
            u_a: u_min,
        })
    }

    /// Sets the output to `u` clipped to the limits; a non-finite `u` holds it.
    fn set(&mut self, u: f64) -> f64 {
        if u.is_finite() {
            self.u_a = u.clamp(self.u_min, self.u_max);
        }
        self.u_a
    }
}

/// Saturation `u_a = clip(u, u_min, u_max)`.
///
/// ```
/// use miqp_actuator::{Actuator, Saturation};
/// let mut s = Saturation::new(0.0, 1.0).unwrap();
/// assert_eq!(s.step(1.5), 1.0);
/// assert_eq!(s.step(-0.2), 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation {
    out: ClippedOutput,
}

impl Saturation {
    /// Limits `[u_min, u_max]`; output starts at `u_min`.
    pub fn new(u_min: f64, u_max: f64) -> Result<Self, ActuatorError> {
        Ok(Self {
            out: ClippedOutput::new(u_min, u_max)?,
        })
    }
}

impl Actuator for Saturation {
    fn step(&mut self, u: f64) -> f64 {
        self.out.set(u)
    }
    fn output(&self) -> f64 {
        self.out.u_a
    }
    fn reset(&mut self, u_a: f64) {
        self.out.set(u_a);
    }
}

/// Rate limit then saturation:
/// `u_a(k) = clip(u_a(k−1) + clip(u − u_a(k−1), ±du_max), u_min, u_max)`.
///
/// ```
/// use miqp_actuator::{Actuator, RateLimit};
/// let mut r = RateLimit::new(0.0, 1.0, 0.1).unwrap();
/// assert_eq!(r.step(1.0), 0.1);
/// assert!((r.step(1.0) - 0.2).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateLimit {
    out: ClippedOutput,
    du_max: f64,
}

impl RateLimit {
    /// Limits `[u_min, u_max]`, `|Δu_a| <= du_max`; output starts at `u_min`.
    pub fn new(u_min: f64, u_max: f64, du_max: f64) -> Result<Self, ActuatorError> {
        let out = ClippedOutput::new(u_min, u_max)?;
        if !(du_max.is_finite() && du_max > 0.0) {
            return Err(ActuatorError::Parameter { what: "du_max" });
        }
        Ok(Self { out, du_max })
    }
}

impl Actuator for RateLimit {
    fn step(&mut self, u: f64) -> f64 {
        let u_a = self.out.u_a;
        if !u.is_finite() {
            return u_a;
        }
        self.out
            .set(u_a + (u - u_a).clamp(-self.du_max, self.du_max))
    }
    fn output(&self) -> f64 {
        self.out.u_a
    }
    fn reset(&mut self, u_a: f64) {
        self.out.set(u_a);
    }
}

/// Backlash (dead band `w`) then saturation, the model of
/// `scenarios/chapter5.toml`:
///
/// ```text
/// u_a(k) = u(k) − w/2   if u(k) − w/2 > u_a(k−1)
/// u_a(k) = u(k) + w/2   if u(k) + w/2 < u_a(k−1)
/// u_a(k) = u_a(k−1)     otherwise,   then clipped to [u_min, u_max]
/// ```
///
/// ```
/// use miqp_actuator::{Actuator, Backlash};
/// let mut b = Backlash::new(0.0, 1.0, 0.04).unwrap();
/// b.reset(0.5);
/// assert_eq!(b.step(0.51), 0.5); // inside the dead band
/// assert!((b.step(0.6) - 0.58).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backlash {
    out: ClippedOutput,
    w: f64,
}

impl Backlash {
    /// Limits `[u_min, u_max]`, dead band `0 <= w < u_max − u_min`; output
    /// starts at `u_min`.
    pub fn new(u_min: f64, u_max: f64, w: f64) -> Result<Self, ActuatorError> {
        let out = ClippedOutput::new(u_min, u_max)?;
        if !(w.is_finite() && w >= 0.0 && w < u_max - u_min) {
            return Err(ActuatorError::Parameter { what: "w" });
        }
        Ok(Self { out, w })
    }

    /// Dead-band width.
    pub fn width(&self) -> f64 {
        self.w
    }

    /// Limits `(u_min, u_max)`.
    pub fn limits(&self) -> (f64, f64) {
        (self.out.u_min, self.out.u_max)
    }
}

impl Actuator for Backlash {
    fn step(&mut self, u: f64) -> f64 {
        let (h, u_a) = (0.5 * self.w, self.out.u_a);
        // a non-finite command gives a non-finite `next` (NaN: the held
        // output), which `set` ignores
        let next = if u - h > u_a {
            u - h
        } else if u + h < u_a {
            u + h
        } else {
            u_a
        };
        self.out.set(next)
    }
    fn output(&self) -> f64 {
        self.out.u_a
    }
    fn reset(&mut self, u_a: f64) {
        self.out.set(u_a);
    }
}

/// Rows `A u <= b` of amplitude and rate limits over a horizon of `hc`
/// absolute commands `u(0..hc)`, given the last applied `u(−1)`:
/// `u(i) <= u_max`, `−u(i) <= −u_min`, `u(i) − u(i−1) <= du_max`,
/// `u(i−1) − u(i) <= du_max` (4·hc rows, column-major `a` of `4hc × hc`).
///
/// ```
/// use miqp_actuator::amplitude_rate_rows_to;
/// let (mut a, mut b) = (vec![0.0; 4], vec![0.0; 4]);
/// amplitude_rate_rows_to(1, 0.0, 1.0, 0.25, 0.5, &mut a, &mut b).unwrap();
/// assert_eq!(b, [1.0, 0.0, 0.75, -0.25]);
/// ```
pub fn amplitude_rate_rows_to(
    hc: usize,
    u_min: f64,
    u_max: f64,
    du_max: f64,
    u_prev: f64,
    a: &mut [f64],
    b: &mut [f64],
) -> Result<(), ActuatorError> {
    check_limits(u_min, u_max)?;
    if !(du_max.is_finite() && du_max > 0.0) {
        return Err(ActuatorError::Parameter { what: "du_max" });
    }
    let m = 4 * hc;
    if a.len() != m * hc || b.len() != m {
        return Err(ActuatorError::Buffer { what: "a/b" });
    }
    if !u_prev.is_finite() {
        return Err(ActuatorError::Buffer { what: "u_prev" });
    }
    a.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..hc {
        let r = 4 * i;
        a[r + i * m] = 1.0;
        b[r] = u_max;
        a[r + 1 + i * m] = -1.0;
        b[r + 1] = -u_min;
        a[r + 2 + i * m] = 1.0;
        a[r + 3 + i * m] = -1.0;
        if i == 0 {
            b[r + 2] = du_max + u_prev;
            b[r + 3] = du_max - u_prev;
        } else {
            a[r + 2 + (i - 1) * m] = -1.0;
            a[r + 3 + (i - 1) * m] = 1.0;
            b[r + 2] = du_max;
            b[r + 3] = du_max;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_finite_command_holds_every_actuator() {
        let mut acts: [Box<dyn Actuator>; 3] = [
            Box::new(Saturation::new(0.0, 1.0).unwrap()),
            Box::new(RateLimit::new(0.0, 1.0, 0.1).unwrap()),
            Box::new(Backlash::new(0.0, 1.0, 0.04).unwrap()),
        ];
        for a in acts.iter_mut() {
            a.reset(0.5);
            for u in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                assert_eq!(a.step(u), 0.5);
                assert_eq!(a.output(), 0.5);
            }
            a.reset(f64::NAN);
            assert_eq!(a.output(), 0.5);
            a.reset(7.0);
            assert_eq!(a.output(), 1.0);
        }
    }

    #[test]
    fn rate_limit_rows_match_the_simulator_on_feasible_sequences() {
        // a command sequence the rate limiter passes unchanged satisfies the rows
        let hc = 5;
        let (mut a, mut b) = (vec![0.0; 4 * hc * hc], vec![0.0; 4 * hc]);
        amplitude_rate_rows_to(hc, 0.0, 1.0, 0.1, 0.3, &mut a, &mut b).unwrap();
        let mut sim = RateLimit::new(0.0, 1.0, 0.1).unwrap();
        sim.reset(0.3);
        let u = [0.35, 0.45, 0.5, 0.41, 0.6];
        let passed: Vec<f64> = u.iter().map(|&v| sim.step(v)).collect();
        let m = 4 * hc;
        let viol = |x: &[f64]| {
            (0..m)
                .map(|r| (0..hc).map(|j| a[r + j * m] * x[j]).sum::<f64>() - b[r])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        assert!(viol(&passed) <= 1e-12);
        // the raw sequence jumps 0.41 -> 0.6 > 0.1: a row is violated
        assert!(viol(&u) > 0.08);
    }
}
