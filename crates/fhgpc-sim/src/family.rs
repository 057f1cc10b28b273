//! The randomised plant family of the robustness run: each seed draws a
//! new Hammerstein plant with faults the controller is not told about, and
//! a reference that visits the range.

use fhgpc::{Config, Controller, OscillationDetector, Quality, StepInput, Tuning};
use gpc_toeplitz::Limits;

use super::{invert_increasing, ExactGpc, GaussianNoise};

/// The tuning of the old robustness table, `(hc, λ, dv_max)`; the
/// prediction horizon is [`FamilyPlant::horizon`].
pub const FAMILY_TUNING: (usize, f64, f64) = (2, 0.1, 0.1);

/// Samples over which the end-of-run oscillation is judged (two levels).
pub const OSCILLATION_WINDOW: usize = 800;

/// The static maps of the family, each on `u ∈ [0, 1]` with its parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Map {
    /// `√u`.
    Sqrt,
    /// A logistic of steepness `s ∈ [4, 10]` centred at 0.5, scaled to
    /// `[0, 1]`.
    Sigmoid(f64),
    /// `(e^{cu} − 1)/(e^c − 1)`, `c ∈ [1, 4]`.
    Exponential(f64),
    /// `ln(1 + cu)/ln(1 + c)`, `c ∈ [5, 50]`.
    Logarithmic(f64),
    /// `max(0, (u − z)/(1 − z))`, `z ∈ [0.05, 0.25]`.
    DeadZone(f64),
    /// `1 − u^p`, `p ∈ [1, 2]` (reverse acting).
    Decreasing(f64),
    /// `u + c u (1 − u)`, `c ∈ [−0.2, 0.2]`.
    NearlyLinear(f64),
}

impl Map {
    /// `f(u)`.
    pub fn eval(self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self {
            Map::Sqrt => u.sqrt(),
            Map::Sigmoid(s) => {
                let g = |x: f64| 1.0 / (1.0 + (-s * (x - 0.5)).exp());
                (g(u) - g(0.0)) / (g(1.0) - g(0.0))
            }
            Map::Exponential(c) => (c * u).exp_m1() / c.exp_m1(),
            Map::Logarithmic(c) => (c * u).ln_1p() / c.ln_1p(),
            Map::DeadZone(z) => ((u - z) / (1.0 - z)).max(0.0),
            Map::Decreasing(p) => 1.0 - u.powf(p),
            Map::NearlyLinear(c) => u + c * u * (1.0 - u),
        }
    }

    /// The family's name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Map::Sqrt => "square root",
            Map::Sigmoid(_) => "sigmoid",
            Map::Exponential(_) => "exponential",
            Map::Logarithmic(_) => "logarithmic",
            Map::DeadZone(_) => "dead zone",
            Map::Decreasing(_) => "decreasing",
            Map::NearlyLinear(_) => "nearly linear",
        }
    }

    /// Whether `f` decreases.
    pub fn decreasing(self) -> bool {
        matches!(self, Map::Decreasing(_))
    }
}

/// The linear part's family.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dynamics {
    /// One lag, `τ ∈ [5, 40]` samples.
    First,
    /// Two real lags, `τ₁ ∈ [5, 30]`, `τ₂ ∈ [2, 10]` samples.
    Second,
    /// Complex poles, damping `ζ ∈ [0.3, 0.8]`, `ωₙ ∈ [0.05, 0.25]` rad per
    /// sample.
    Underdamped,
    /// Two real lags and a right-half-plane zero: `B = g (−ρ, 1 + ρ)`, the
    /// undershoot ratio `ρ` log-uniform in `[0.2, 20]`.
    Inverse,
}

impl Dynamics {
    /// The family's name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Dynamics::First => "first order",
            Dynamics::Second => "second order",
            Dynamics::Underdamped => "underdamped",
            Dynamics::Inverse => "inverse response",
        }
    }
}

/// The actuator between the command and the map, which the controller is
/// not told about.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Actuator {
    /// The command itself.
    Ideal,
    /// `|Δu_a| ≤ r` per sample, `r ∈ [0.005, 0.03]`.
    RateLimit(f64),
    /// A first-order lag of `τ ∈ [2, 10]` samples.
    Lag(f64),
}

/// Largest undershoot ratio of the family, the physical limit the
/// controller's plausibility rule assumes: `Σ|bⱼ|/|Σbⱼ| = 1 + 2ρ ≤ 41`.
pub const MAX_UNDERSHOOT: f64 = fhgpc::MAX_UNDERSHOOT_RATIO;

/// One plant of the family, drawn from a seed:
///
/// ```text
/// u_a = actuator(u),  v(k) = f(0) + g(k) (f(u_a(k)) − f(0)),  g(k) = 1 + δ k/N,
/// x(k) = Σ aᵢ x(k−i) + Σ bⱼ v(k−1−delay−j+1),   Σb = 1 − Σa,
/// y(k) = x(k) + output steps + noise, lost (NaN) with probability p,
/// ```
///
/// and a reference of [`FamilyPlant::LEVELS`] levels in `[0.1, 0.9]` of the
/// range reachable at the lowest gain of the run.
#[derive(Clone, Debug, PartialEq)]
pub struct FamilyPlant {
    pub seed: u64,
    pub map: Map,
    pub dynamics: Dynamics,
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    /// The undershoot ratio `ρ` of an inverse response (0 otherwise).
    pub undershoot: f64,
    pub delay: usize,
    /// Whether the controller is told the dead time (else `nd = nd_max = 0`).
    pub delay_told: bool,
    pub actuator: Actuator,
    /// Relative change of the map's gain over the run, in `[−0.5, 0.5]`.
    pub drift: f64,
    /// Noise standard deviation relative to the range, log-uniform in
    /// `[0.0005, 0.02]`.
    pub noise: f64,
    /// Probability per sample that the measurement is lost.
    pub dropout: f64,
    /// Output steps `(sample, size relative to the range)`.
    pub steps: Vec<(usize, f64)>,
    /// The set-point levels, relative to the reachable range.
    pub levels: Vec<f64>,
}

impl FamilyPlant {
    /// Levels per run.
    pub const LEVELS: usize = 10;
    /// Samples per level.
    pub const LEVEL_SAMPLES: usize = 400;

    /// The plant of `seed`.
    ///
    /// ```
    /// let p = fhgpc_sim::FamilyPlant::draw(3);
    /// assert_eq!(p, fhgpc_sim::FamilyPlant::draw(3));
    /// assert_eq!(p.levels.len(), fhgpc_sim::FamilyPlant::LEVELS);
    /// let gain = p.b.iter().sum::<f64>() / (1.0 - p.a.iter().sum::<f64>());
    /// assert!((gain - 1.0).abs() < 1e-12);
    /// ```
    pub fn draw(seed: u64) -> Self {
        let mut rng = GaussianNoise::new(1.0, seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ 0xF00D);
        let mut uni = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
        let map = match (uni(0.0, 7.0)) as usize {
            0 => Map::Sqrt,
            1 => Map::Sigmoid(uni(4.0, 10.0)),
            2 => Map::Exponential(uni(1.0, 4.0)),
            3 => Map::Logarithmic(uni(5.0, 50.0)),
            4 => Map::DeadZone(uni(0.05, 0.25)),
            5 => Map::Decreasing(uni(1.0, 2.0)),
            _ => Map::NearlyLinear(uni(-0.2, 0.2)),
        };
        let lag = |tau: f64| (-1.0 / tau).exp();
        let (dynamics, a, shape, undershoot) = match (uni(0.0, 4.0)) as usize {
            0 => (Dynamics::First, vec![lag(uni(5.0, 40.0))], vec![1.0], 0.0),
            1 | 3 => {
                let (p1, p2) = (lag(uni(5.0, 30.0)), lag(uni(2.0, 10.0)));
                let a = vec![p1 + p2, -p1 * p2];
                if uni(0.0, 1.0) < 0.5 {
                    (Dynamics::Second, a, vec![1.0, 0.5], 0.0)
                } else {
                    let rho = (uni(0.2f64.ln(), MAX_UNDERSHOOT.ln())).exp();
                    (Dynamics::Inverse, a, vec![-rho, 1.0 + rho], rho)
                }
            }
            _ => {
                let (zeta, wn) = (uni(0.3, 0.8), uni(0.05, 0.25));
                let r = (-zeta * wn).exp();
                let theta = wn * (1.0 - zeta * zeta).sqrt();
                (
                    Dynamics::Underdamped,
                    vec![2.0 * r * theta.cos(), -r * r],
                    vec![1.0, 1.0],
                    0.0,
                )
            }
        };
        let gain = (1.0 - a.iter().sum::<f64>()) / shape.iter().sum::<f64>();
        let b = shape.iter().map(|s| s * gain).collect();
        let delay = (uni(0.0, 21.0) as usize).min(20);
        let delay_told = uni(0.0, 1.0) < 0.5;
        let actuator = match uni(0.0, 3.0) as usize {
            0 => Actuator::Ideal,
            1 => Actuator::RateLimit(uni(0.005, 0.03)),
            _ => Actuator::Lag(uni(2.0, 10.0)),
        };
        let drift = if uni(0.0, 1.0) < 0.5 {
            uni(-0.5, 0.5)
        } else {
            0.0
        };
        // Log-uniform: sensors differ by orders of magnitude.
        let noise = uni(0.0005f64.ln(), 0.02f64.ln()).exp();
        let dropout = if uni(0.0, 1.0) < 1.0 / 3.0 {
            uni(0.01, 0.05)
        } else {
            0.0
        };
        let steps = if uni(0.0, 1.0) < 1.0 / 3.0 {
            (0..2)
                .map(|_| {
                    let level = uni(1.0, Self::LEVELS as f64) as usize;
                    let at = level * Self::LEVEL_SAMPLES + uni(50.0, 200.0) as usize;
                    let size = uni(0.03, 0.1) * if uni(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
                    (at, size)
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut levels = Vec::with_capacity(Self::LEVELS);
        let mut last = 0.0;
        while levels.len() < Self::LEVELS {
            let l = uni(0.1, 0.9);
            // Each level a real move from the last.
            if (l - last).abs() >= 0.15 {
                levels.push(l);
                last = l;
            }
        }
        FamilyPlant {
            seed,
            map,
            dynamics,
            a,
            b,
            undershoot,
            delay,
            delay_told,
            actuator,
            drift,
            noise,
            dropout,
            steps,
            levels,
        }
    }

    /// Samples per run.
    pub fn samples(&self) -> usize {
        Self::LEVELS * Self::LEVEL_SAMPLES
    }

    /// `f(0)` and `f(1)` at gain 1.
    fn ends(&self) -> (f64, f64) {
        (self.map.eval(0.0), self.map.eval(1.0))
    }

    /// The nominal range `|f(1) − f(0)|` of the output.
    pub fn span(&self) -> f64 {
        let (v0, v1) = self.ends();
        (v1 - v0).abs()
    }

    /// The gain of the map at sample `k`.
    pub fn gain_at(&self, k: usize) -> f64 {
        1.0 + self.drift * k as f64 / self.samples() as f64
    }

    /// The map in force at sample `k`.
    pub fn v_at(&self, k: usize, u_a: f64) -> f64 {
        let v0 = self.ends().0;
        v0 + self.gain_at(k) * (self.map.eval(u_a) - v0)
    }

    /// The `u_a ∈ [0, 1]` that gives `v` at sample `k` (the nearest end when
    /// `v` is out of reach).
    pub fn inverse_at(&self, k: usize, v: f64) -> f64 {
        if self.map.decreasing() {
            invert_increasing(|u| -self.v_at(k, u), -v, 0.0, 1.0)
        } else {
            invert_increasing(|u| self.v_at(k, u), v, 0.0, 1.0)
        }
    }

    /// The set point at sample `k`: the level, in the range every gain of
    /// the run reaches.
    pub fn setpoint(&self, k: usize) -> f64 {
        let (v0, v1) = self.ends();
        let reach = self.gain_at(0).min(self.gain_at(self.samples()));
        v0 + (v1 - v0) * reach * self.levels[(k / Self::LEVEL_SAMPLES).min(Self::LEVELS - 1)]
    }

    /// The dominant time constant in samples, `−1/ln|p|` of the slowest
    /// pole `p`: what a step test shows a user.
    pub fn time_constant(&self) -> f64 {
        let (a1, a2) = (self.a[0], self.a.get(1).copied().unwrap_or(0.0));
        // z² − a₁ z − a₂: real roots or a complex pair of modulus √(−a₂).
        let disc = a1 * a1 + 4.0 * a2;
        let slowest = if disc >= 0.0 {
            (a1.abs() + disc.sqrt()) / 2.0
        } else {
            (-a2).sqrt()
        };
        -1.0 / slowest.ln()
    }

    /// The prediction horizon a user sets from a step test: one and a half
    /// dominant time constants, at least 15 (the old robustness table's)
    /// and at most 60 samples.
    pub fn horizon(&self) -> usize {
        (1.5 * self.time_constant()).round().clamp(15.0, 60.0) as usize
    }

    /// The orders `(na, nb, nd, nd_max)` a user states: the structure of the
    /// linear part (`nb` one tap longer than the plant's, as chapter 5's),
    /// and the dead time where it is told; where it is not, `nd = 0` and
    /// `nd_max` the bound the user states (none: 0, the library's default).
    pub fn told(&self, nd_bound: Option<usize>) -> (usize, usize, usize, usize) {
        let (nd, nd_max) = if self.delay_told {
            (self.delay, self.delay)
        } else {
            (0, nd_bound.unwrap_or(0))
        };
        (self.a.len(), self.b.len() + 1, nd, nd_max)
    }

    /// The family's name in tables, e.g. `"inverse response"`.
    pub fn family(&self) -> &'static str {
        self.dynamics.name()
    }

    /// One line describing the plant.
    pub fn describe(&self) -> String {
        format!(
            "seed {}: {} map, {} (a {:.4?}, b {:.4?}), dead time {} {}, actuator {:?}, drift {:+.2}, noise {:.4}, dropout {:.3}, steps {:?}",
            self.seed,
            self.map.name(),
            self.dynamics.name(),
            self.a,
            self.b,
            self.delay,
            if self.delay_told { "told" } else { "not told" },
            self.actuator,
            self.drift,
            self.noise,
            self.dropout,
            self.steps
        )
    }
}

/// The simulation of a [`FamilyPlant`]: actuator, map, linear part, output
/// steps, noise and dropouts; all storage allocated at construction.
#[derive(Clone, Debug)]
pub struct FamilySimulation {
    plant: FamilyPlant,
    u_a: f64,
    /// `v(k−1), v(k−2), …` (length `delay + nb`).
    v_past: Vec<f64>,
    /// `x(k−1), …, x(k−na)`.
    x_past: Vec<f64>,
    x: f64,
    offset: f64,
    noise: GaussianNoise,
    coin: GaussianNoise,
    k: usize,
}

impl FamilySimulation {
    /// At rest at `u = 0`.
    pub fn new(plant: &FamilyPlant) -> Self {
        let v0 = plant.map.eval(0.0);
        FamilySimulation {
            u_a: 0.0,
            v_past: vec![v0; plant.delay + plant.b.len()],
            x_past: vec![v0; plant.a.len()],
            x: v0,
            offset: 0.0,
            noise: GaussianNoise::new(plant.noise * plant.span(), plant.seed ^ 0xABCD),
            coin: GaussianNoise::new(1.0, plant.seed ^ 0x5EED),
            plant: plant.clone(),
            k: 0,
        }
    }

    /// The noise-free output `x(k)` plus the output steps so far.
    pub fn output(&self) -> f64 {
        self.x + self.offset
    }

    /// The measurement of sample `k`: NaN when lost.
    pub fn measure(&mut self) -> f64 {
        let y = self.output() + self.noise.sample();
        if self.plant.dropout > 0.0 && self.coin.uniform() < self.plant.dropout {
            f64::NAN
        } else {
            y
        }
    }

    /// The actuator's output `u_a(k−1)`.
    pub fn actuator_output(&self) -> f64 {
        self.u_a
    }

    /// Applies `u(k)`; returns the `v(k)` the plant got.
    pub fn apply(&mut self, u: f64) -> f64 {
        let p = &self.plant;
        let u = u.clamp(0.0, 1.0);
        self.u_a = match p.actuator {
            Actuator::Ideal => u,
            Actuator::RateLimit(r) => self.u_a + (u - self.u_a).clamp(-r, r),
            Actuator::Lag(tau) => self.u_a + (1.0 - (-1.0 / tau).exp()) * (u - self.u_a),
        };
        let v = p.v_at(self.k, self.u_a);
        self.v_past.rotate_right(1);
        self.v_past[0] = v;
        let x =
            p.a.iter()
                .zip(&self.x_past)
                .map(|(a, x)| a * x)
                .sum::<f64>()
                + p.b
                    .iter()
                    .enumerate()
                    .map(|(j, b)| b * self.v_past[p.delay + j])
                    .sum::<f64>();
        self.x_past.rotate_right(1);
        self.x_past[0] = x;
        self.x = x;
        self.k += 1;
        for &(at, size) in &p.steps {
            if at == self.k {
                self.offset += size * p.span();
            }
        }
        v
    }
}

/// The ORACLE of a family plant: [`ExactGpc`] on the true linear part and
/// dead time, with the map (and its drift) inverted exactly. It is not told
/// about the actuator either, but predicts from the `v` the plant got.
#[derive(Clone, Debug)]
pub struct FamilyOracle {
    plant: FamilyPlant,
    exact: ExactGpc,
    k: usize,
}

impl FamilyOracle {
    /// The ORACLE with the GPC's `(hp, hc, λ)` and rate bound `dv_max`.
    ///
    /// # Errors
    /// The GPC's, for a tuning it rejects.
    pub fn new(
        plant: &FamilyPlant,
        tuning: (usize, usize, f64),
        dv_max: f64,
    ) -> Result<Self, gpc_toeplitz::Error> {
        let (v0, v1) = plant.ends();
        let limits = Limits {
            v_min: v0.min(v1),
            v_max: v0.max(v1),
            dv_max,
            ..Limits::NONE
        };
        Ok(FamilyOracle {
            exact: ExactGpc::new(&plant.a, &plant.b, plant.delay, tuning, limits, v0)?,
            plant: plant.clone(),
            k: 0,
        })
    }

    /// The command `u(k)` for the set point `r` and measurement `y` (NaN:
    /// lost).
    pub fn step(&mut self, r: f64, y: f64) -> f64 {
        let p = &self.plant;
        let (lo, hi) = (p.v_at(self.k, 0.0), p.v_at(self.k, 1.0));
        self.exact.set_v_limits(lo.min(hi), lo.max(hi));
        let v = self.exact.plan(r, y);
        let u = p.inverse_at(self.k, v);
        self.k += 1;
        u
    }

    /// Records the `v(k)` the plant got.
    pub fn applied(&mut self, v: f64) {
        self.exact.applied(v);
    }
}

impl FamilyPlant {
    /// What a user tells the controller about this plant: the orders
    /// ([`FamilyPlant::told`]), the horizon from a step test and
    /// [`FAMILY_TUNING`]; the rest is the library's default.
    pub fn config(&self, nd_bound: Option<usize>) -> Config {
        let (na, nb, nd, nd_max) = self.told(nd_bound);
        Config {
            na,
            nb,
            nd,
            nd_max,
            hp: self.horizon(),
            hc: FAMILY_TUNING.0,
            lambda: FAMILY_TUNING.1,
            dv_max: FAMILY_TUNING.2,
            ..Config::default()
        }
    }

    /// The ORACLE with the tuning the controller gets.
    pub fn oracle(&self) -> FamilyOracle {
        let (hc, lambda, dv_max) = FAMILY_TUNING;
        FamilyOracle::new(self, (self.horizon(), hc, lambda), dv_max)
            .expect("the family's tuning is valid for every plant")
    }
}

/// A controller on a family plant: set point and measurement (NaN: lost)
/// in, `u` out; then the `v` the plant got.
pub trait FamilyLoop {
    /// `u(k)`.
    fn step(&mut self, r: f64, y: f64) -> f64;
    /// What the plant got, for a controller that predicts from it.
    fn applied(&mut self, _v: f64) {}
}

impl FamilyLoop for FamilyOracle {
    fn step(&mut self, r: f64, y: f64) -> f64 {
        FamilyOracle::step(self, r, y)
    }
    fn applied(&mut self, v: f64) {
        FamilyOracle::applied(self, v);
    }
}

/// The controller through `step_ex`: a lost measurement is BAD.
impl FamilyLoop for Controller {
    fn step(&mut self, r: f64, y: f64) -> f64 {
        let input = StepInput {
            setpoint: r,
            y,
            quality: if y.is_finite() {
                Quality::Good
            } else {
                Quality::Bad
            },
            ..StepInput::default()
        };
        match self.step_ex(&input) {
            Ok(out) => out.u,
            Err(e) => e.held.u,
        }
    }
}

/// The controller for a family plant with `tuning` (and the bound on an
/// untold dead time, if the user states one).
pub fn family_controller(
    plant: &FamilyPlant,
    tuning: Tuning,
    nd_bound: Option<usize>,
) -> Controller {
    Controller::with_tuning(plant.config(nd_bound), tuning)
        .expect("the family's configuration is valid for every plant")
}

/// One controller's run on one plant, over the second half of the run
/// (after learning).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FamilyOutcome {
    /// Per level of the second half: the mean `|r − x|` over its last 100
    /// samples (`x` noise-free) is below 2 % of the range.
    pub settled: Vec<bool>,
    /// The oscillation detector of the loop monitor on `r − y` (limit
    /// `max(3σ, 0.5 %)` of the range, window [`OSCILLATION_WINDOW`]) is up
    /// at the last sample.
    pub oscillating: bool,
    /// `Σ |r − x|` over the second half.
    pub iae_late: f64,
}

/// Runs `controller` on `plant`; `watch` sees every sample
/// `(k, r, y, u)`.
pub fn run_family(
    plant: &FamilyPlant,
    controller: &mut dyn FamilyLoop,
    watch: &mut dyn FnMut(usize, f64, f64, f64),
) -> FamilyOutcome {
    let mut sim = FamilySimulation::new(plant);
    let span = plant.span();
    let n = plant.samples();
    let level_len = FamilyPlant::LEVEL_SAMPLES;
    let mut detector = OscillationDetector::new(OSCILLATION_WINDOW);
    let limit = (3.0 * plant.noise * span).max(0.005 * span);
    let mut out = FamilyOutcome::default();
    let mut level_e = 0.0;
    for k in 0..n {
        let r = plant.setpoint(k);
        let x = sim.output();
        let y = sim.measure();
        let u = controller.step(r, y);
        watch(k, r, y, u);
        detector.push(r - y, limit);
        let v = sim.apply(if u.is_finite() { u } else { 0.0 });
        controller.applied(v);
        let e = (r - x).abs();
        let in_level = k % level_len;
        if in_level >= level_len - 100 {
            level_e += e;
        }
        if k >= n / 2 {
            out.iae_late += e;
            if in_level == level_len - 1 {
                out.settled.push(level_e / 100.0 < 0.02 * span);
            }
        }
        if in_level == level_len - 1 {
            level_e = 0.0;
        }
    }
    out.oscillating = detector.oscillating();
    out
}
