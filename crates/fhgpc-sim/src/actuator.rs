//! The actuator between the command `u` and the nonlinearity's input `u_a`.

/// Saturation, an optional rate limit and backlash, in that order (the model
/// at the end of `scenarios/chapter5.toml`):
///
/// ```text
/// u_s(k) = clamp(u(k), u_min, u_max)
/// u_c(k) = u_c(k-1) + clamp(u_s(k) - u_c(k-1), -du_max, du_max)   (rate limit, if any)
/// u_a(k) = u_c(k) - w/2   if u_c(k) - w/2 > u_a(k-1)
///          u_c(k) + w/2   if u_c(k) + w/2 < u_a(k-1)
///          u_a(k-1)       otherwise,  then clamped to [u_min, u_max]
/// ```
///
/// with `u_c(-1) = u_a(-1) = u_init`.
///
/// ```
/// use fhgpc_sim::Actuator;
/// let mut act = Actuator::new(0.0, 1.0, None, 0.04, 0.0);
/// assert_eq!(act.apply(0.01), 0.0);      // inside the dead band
/// assert!((act.apply(0.5) - 0.48).abs() < 1e-15);
/// assert!((act.apply(0.49) - 0.48).abs() < 1e-15); // reversal: the band again
/// ```
#[derive(Clone, Debug)]
pub struct Actuator {
    u_min: f64,
    u_max: f64,
    du_max: Option<f64>,
    half_width: f64,
    command: f64,
    output: f64,
}

impl Actuator {
    /// An actuator at rest at `u_init`. The arguments are those of a
    /// validated [`crate::PlantSpec`] (`u_min < u_max`, `du_max > 0`,
    /// `0 ≤ backlash`, `u_init` in range).
    pub fn new(u_min: f64, u_max: f64, du_max: Option<f64>, backlash: f64, u_init: f64) -> Self {
        Self {
            u_min,
            u_max,
            du_max,
            half_width: 0.5 * backlash,
            command: u_init,
            output: u_init,
        }
    }

    /// Applies the command `u(k)` and returns the output `u_a(k)`.
    pub fn apply(&mut self, u: f64) -> f64 {
        let mut command = u.clamp(self.u_min, self.u_max);
        if let Some(du) = self.du_max {
            command = self.command + (command - self.command).clamp(-du, du);
        }
        self.command = command;
        if command - self.half_width > self.output {
            self.output = command - self.half_width;
        } else if command + self.half_width < self.output {
            self.output = command + self.half_width;
        }
        self.output = self.output.clamp(self.u_min, self.u_max);
        self.output
    }

    /// The last output `u_a(k-1)`.
    pub fn output(&self) -> f64 {
        self.output
    }

    /// The last command after saturation and rate limit, `u_c(k-1)`.
    pub fn command(&self) -> f64 {
        self.command
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_alone_is_a_clamp() {
        let mut act = Actuator::new(0.0, 1.0, None, 0.0, 0.0);
        for (u, ua) in [(-0.5, 0.0), (0.3, 0.3), (1.7, 1.0), (0.9, 0.9)] {
            assert_eq!(act.apply(u), ua);
        }
    }

    #[test]
    fn rate_limit_ramps_the_command() {
        let mut act = Actuator::new(0.0, 1.0, Some(0.1), 0.0, 0.0);
        let outs: Vec<f64> = (0..5).map(|_| act.apply(1.0)).collect();
        for (k, ua) in outs.iter().enumerate() {
            assert!((ua - 0.1 * (k + 1) as f64).abs() < 1e-12);
        }
        assert!((act.apply(0.0) - 0.4).abs() < 1e-12);
    }

    /// A triangle command through a dead band of width 0.2: the output lags by
    /// 0.1 while moving and stays put for 0.2 of command after each reversal.
    #[test]
    fn backlash_follows_the_dead_band_model() {
        let mut act = Actuator::new(0.0, 1.0, None, 0.2, 0.5);
        let up = [0.55, 0.6, 0.7, 0.8];
        let expected_up = [0.5, 0.5, 0.6, 0.7];
        for (u, e) in up.iter().zip(expected_up) {
            assert!((act.apply(*u) - e).abs() < 1e-12);
        }
        let down = [0.75, 0.65, 0.55, 0.45];
        let expected_down = [0.7, 0.7, 0.65, 0.55];
        for (u, e) in down.iter().zip(expected_down) {
            assert!((act.apply(*u) - e).abs() < 1e-12);
        }
    }

    /// The saturated command cannot move the output closer than w/2 to the
    /// limit it approaches from inside.
    #[test]
    fn backlash_output_stops_half_a_band_from_the_limit() {
        let mut act = Actuator::new(0.0, 1.0, None, 0.04, 0.0);
        act.apply(0.5);
        assert!((act.apply(-1.0) - 0.02).abs() < 1e-15);
        assert!((act.apply(2.0) - 0.98).abs() < 1e-15);
        assert_eq!(act.command(), 1.0);
    }
}
