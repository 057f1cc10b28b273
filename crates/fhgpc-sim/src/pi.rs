//! The PI reference controller.

use super::{LoopController, Sample, Scenario};

/// PI gains from Skogestad's SIMC rules (2003) for a first-order plus dead
/// time model `K e^{−θs} / (τ s + 1)` with the tight closed-loop time
/// constant `τc = θ`:
///
/// ```text
/// Kc = τ / (K (τc + θ)),   τI = min(τ, 4 (τc + θ))
/// ```
///
/// ```
/// let g = fhgpc_sim::PiGains::simc(2.0, 100.0, 10.0);
/// assert!((g.kc - 2.5).abs() < 1e-12);
/// assert!((g.ti - 80.0).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiGains {
    /// Proportional gain.
    pub kc: f64,
    /// Integral time (s).
    pub ti: f64,
}

impl PiGains {
    /// SIMC gains for gain `k`, time constant `tau` and dead time `theta`.
    pub fn simc(k: f64, tau: f64, theta: f64) -> Self {
        let tau_c = theta;
        Self {
            kc: tau / (k * (tau_c + theta)),
            ti: tau.min(4.0 * (tau_c + theta)),
        }
    }
}

/// PI control in velocity form, which is its own anti-windup: the integral
/// lives in `u(k−1)`, and `u` is clamped to `[u_min, u_max]` (and to the rate
/// limit, if the actuator has one) before it is remembered:
///
/// ```text
/// u(k) = clamp(u(k−1) + Kc [e(k) − e(k−1) + (Ts/τI) e(k)]),   e(−1) = 0, u(−1) = u_init
/// ```
///
/// A non-finite error (bad measurement) holds the last output.
///
/// Tuned by SIMC on the true plant linearised mid-range: `K = f'((u_min +
/// u_max)/2)` (the lag has unit gain), `τ` the initial time constant, and
/// `θ = delay·Ts + Ts/2` (the sample-and-hold adds half a sample).
///
/// ```
/// use fhgpc_sim::{chapter5, LoopController, Pi};
/// let set = chapter5().unwrap();
/// let mut pi = Pi::new(set.get("system_a").unwrap());
/// assert!((pi.gains().ti - 84.0).abs() < 1e-12);
/// let s = pi.step(0.1, 0.0);
/// assert!(s.u > 0.0 && s.v.is_nan());
/// ```
#[derive(Clone, Debug)]
pub struct Pi {
    gains: PiGains,
    sample_time: f64,
    u_min: f64,
    u_max: f64,
    du_max: f64,
    u_prev: f64,
    e_prev: f64,
}

impl Pi {
    /// The SIMC-tuned PI for a scenario.
    pub fn new(scenario: &Scenario) -> Self {
        let p = &scenario.plant;
        let k = p.nonlinearity.slope(0.5 * (p.u_min + p.u_max));
        let theta = (p.delay as f64 + 0.5) * p.sample_time;
        Self {
            gains: PiGains::simc(k, p.tau, theta),
            sample_time: p.sample_time,
            u_min: p.u_min,
            u_max: p.u_max,
            du_max: scenario.control.du_max.unwrap_or(f64::INFINITY),
            u_prev: p.u_init,
            e_prev: 0.0,
        }
    }

    /// The gains in use.
    pub fn gains(&self) -> PiGains {
        self.gains
    }
}

impl LoopController for Pi {
    fn step(&mut self, r: f64, y: f64) -> Sample {
        let e = r - y;
        if !e.is_finite() {
            // A bad measurement: hold the output, keep the state.
            return Sample {
                u: self.u_prev,
                v: f64::NAN,
            };
        }
        let g = self.gains;
        let du = g.kc * (e - self.e_prev + self.sample_time / g.ti * e);
        let u = (self.u_prev + du.clamp(-self.du_max, self.du_max)).clamp(self.u_min, self.u_max);
        self.u_prev = u;
        self.e_prev = e;
        Sample { u, v: f64::NAN }
    }
}
