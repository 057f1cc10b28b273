//! The Hammerstein plant of a scenario.

use super::{Actuator, GaussianNoise, PlantSpec};

/// What the plant did with one command.
///
/// ```
/// let s = fhgpc_sim::Applied { u_a: 0.5, v: 0.5 };
/// assert_eq!(s.u_a, s.v);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    /// Actuator output `u_a(k)`.
    pub u_a: f64,
    /// The true virtual input `v(k) = f(u_a(k))`.
    pub v: f64,
}

/// A Hammerstein plant, simulated exactly as `scenarios/chapter5.toml` says:
///
/// ```text
/// u_a(k) = actuator(u(k)),  v(k) = f(u_a(k)),
/// x(k+1) = a x(k) + (1 − a) v(k − delay),  a = exp(−Ts/τ),
/// y(k)   = x(k) + noise(k),  x(0) = 0,  u(k) = u_init for k < 0,
/// ```
///
/// with `τ` and `f` of the changes in force at sample `k`.
///
/// ```
/// use fhgpc_sim::{chapter5, HammersteinPlant};
/// let set = chapter5().unwrap();
/// let mut plant = HammersteinPlant::new(&set.get("system_c").unwrap().plant);
/// assert_eq!(plant.y(), 0.0);
/// for _ in 0..10 {
///     plant.apply(1.0);
/// }
/// assert_eq!(plant.y(), 0.0); // y(10) still has v(−1): ten samples of dead time
/// plant.apply(1.0);
/// let a = (-1.0f64 / 60.0).exp();
/// assert!((plant.y() - (1.0 - a) * 1.5).abs() < 1e-15); // y(11) = (1 − a) f(1)
/// ```
#[derive(Clone, Debug)]
pub struct HammersteinPlant {
    spec: PlantSpec,
    actuator: Actuator,
    noise: GaussianNoise,
    /// `v(k − delay) … v(k − 1)` as a ring, oldest at `head`.
    delay_line: Vec<f64>,
    head: usize,
    x: f64,
    y: f64,
    k: usize,
}

impl HammersteinPlant {
    /// The plant at rest at `k = 0` (`spec` as validated by the scenario parser).
    pub fn new(spec: &PlantSpec) -> Self {
        let mut noise = GaussianNoise::new(spec.noise_std, spec.noise_seed);
        let y = noise.sample();
        let v_init = spec.nonlinearity.eval(spec.u_init);
        Self {
            spec: spec.clone(),
            actuator: Actuator::new(
                spec.u_min,
                spec.u_max,
                spec.du_max,
                spec.backlash,
                spec.u_init,
            ),
            noise,
            delay_line: vec![v_init; spec.delay],
            head: 0,
            x: 0.0,
            y,
            k: 0,
        }
    }

    /// The measurement `y(k)` of the current sample.
    pub fn y(&self) -> f64 {
        self.y
    }

    /// The noise-free output `x(k)`.
    pub fn x(&self) -> f64 {
        self.x
    }

    /// The current sample index `k`.
    pub fn sample(&self) -> usize {
        self.k
    }

    /// The actuator, for its last output and command.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// Applies `u(k)` over one sample and moves to `k + 1`.
    pub fn apply(&mut self, u: f64) -> Applied {
        let f = self.spec.nonlinearity_at(self.k);
        let a = self.spec.pole_at(self.k);
        let u_a = self.actuator.apply(u);
        let v = f.eval(u_a);
        let delayed = if self.delay_line.is_empty() {
            v
        } else {
            let oldest = std::mem::replace(&mut self.delay_line[self.head], v);
            self.head = (self.head + 1) % self.delay_line.len();
            oldest
        };
        self.x = a * self.x + (1.0 - a) * delayed;
        self.k += 1;
        self.y = self.x + self.noise.sample();
        Applied { u_a, v }
    }
}
