//! Scenario files: plants, references and the controller's knowledge, in TOML.
//!
//! A file has an optional `[defaults]` table and `[[scenario]]` tables with
//! the same keys (plus `name`); a scenario's own value wins over the default.
//! `scenarios/chapter5.toml` documents every key; [`chapter5`] embeds it.

use serde::Deserialize;

use super::{Nonlinearity, SimError};

/// The project's chapter 5 scenario file, embedded at build time.
pub const CHAPTER5_TOML: &str = include_str!("../scenarios/chapter5.toml");

/// The chapter 5 scenarios of the seed, with the variants of issue 8
/// (`system_a_backlash_rate`, `system_c_deadtime`).
///
/// ```
/// let set = fhgpc_sim::chapter5().unwrap();
/// assert_eq!(set.get("system_a").unwrap().samples, 8000);
/// ```
pub fn chapter5() -> Result<ScenarioSet, SimError> {
    ScenarioSet::parse(CHAPTER5_TOML)
}

/// The seed's tuning of one system: `λ`, `Hc`, `Hp` and the inverse's error
/// gain `ξ`.
///
/// ```
/// let t = fhgpc_sim::Tuning { lambda: 0.1, hc: 1, hp: 5, xi: 0.7 };
/// assert!(t.hc <= t.hp);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tuning {
    /// Weight `λ` of `Σ Δv²` in the GPC cost.
    pub lambda: f64,
    /// Control horizon `Hc`: the moves `Δv(k) … Δv(k+Hc−1)`.
    pub hc: usize,
    /// Prediction horizon `Hp`: the predictions `ŷ(k+nd+1) … ŷ(k+nd+Hp)`.
    pub hp: usize,
    /// Feedback error gain `ξ` of the adaptive inverse (seed 4.6.1.3).
    pub xi: f64,
}

/// A change of the plant during a run.
///
/// ```
/// let c = fhgpc_sim::Change { at: 100.0, tau: Some(20.0), nonlinearity: None };
/// assert!(c.tau.is_some());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Change {
    /// Time (s) from which the change holds: sample `k` has it when `k Ts ≥ at`.
    pub at: f64,
    /// New time constant of the lag.
    pub tau: Option<f64>,
    /// New static nonlinearity.
    pub nonlinearity: Option<Nonlinearity>,
}

/// The set point.
///
/// ```
/// use fhgpc_sim::Reference;
/// let r = Reference::Pulse { low: 0.1, high: 0.7, half_period: 600.0 };
/// assert_eq!(r.at(599.0), 0.1);
/// assert_eq!(r.at(600.0), 0.7);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Reference {
    /// A pulse train starting at `low`, each level held for `half_period` s.
    Pulse {
        /// The first level.
        low: f64,
        /// The other level.
        high: f64,
        /// Seconds each level lasts.
        half_period: f64,
    },
}

impl Reference {
    /// `r(t)`.
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            Self::Pulse {
                low,
                high,
                half_period,
            } => {
                if (t / half_period).floor() as u64 % 2 == 0 {
                    low
                } else {
                    high
                }
            }
        }
    }
}

/// The identified values the seed prints for a system (chapter 5), the
/// figure to beat.
///
/// ```
/// let set = fhgpc_sim::chapter5().unwrap();
/// let seed = set.get("system_a").unwrap().seed_identified.as_ref().unwrap();
/// assert_eq!(seed.a, vec![0.992]);
/// ```
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedIdentified {
    /// Denominator `a₁ … a_na`.
    pub a: Vec<f64>,
    /// Numerator `b₁ … b_nb`.
    pub b: Vec<f64>,
    /// Consequents `d₁ … d_nsets` at the cores.
    pub d: Vec<f64>,
}

/// The true plant of a scenario (what only the simulator and the ORACLE know).
///
/// ```
/// let set = fhgpc_sim::chapter5().unwrap();
/// let p = &set.get("varying").unwrap().plant;
/// assert_eq!(p.tau_at(0), 120.0);
/// assert_eq!(p.tau_at(5535), 60.0);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PlantSpec {
    /// Sample time `Ts` (s).
    pub sample_time: f64,
    /// The nonlinearity at `t = 0`.
    pub nonlinearity: Nonlinearity,
    /// The lag's time constant at `t = 0` (s).
    pub tau: f64,
    /// Dead time in samples: `x(k+1)` takes `v(k − delay)`.
    pub delay: usize,
    /// Lower actuator limit.
    pub u_min: f64,
    /// Upper actuator limit.
    pub u_max: f64,
    /// Command and actuator output before `k = 0`.
    pub u_init: f64,
    /// Dead-band width `w` of the backlash (0: none).
    pub backlash: f64,
    /// Command rate limit per sample (`None`: unlimited).
    pub du_max: Option<f64>,
    /// Standard deviation of the measurement noise.
    pub noise_std: f64,
    /// Seed of the noise generator.
    pub noise_seed: u64,
    /// Changes in increasing time order.
    pub changes: Vec<Change>,
}

impl PlantSpec {
    fn changes_until(&self, k: usize) -> impl Iterator<Item = &Change> {
        let t = k as f64 * self.sample_time;
        self.changes.iter().take_while(move |c| c.at <= t)
    }

    /// The time constant in force at sample `k`.
    pub fn tau_at(&self, k: usize) -> f64 {
        self.changes_until(k)
            .filter_map(|c| c.tau)
            .last()
            .unwrap_or(self.tau)
    }

    /// The pole `a = exp(−Ts/τ)` in force at sample `k`.
    pub fn pole_at(&self, k: usize) -> f64 {
        (-self.sample_time / self.tau_at(k)).exp()
    }

    /// The nonlinearity in force at sample `k`.
    pub fn nonlinearity_at(&self, k: usize) -> Nonlinearity {
        self.changes_until(k)
            .filter_map(|c| c.nonlinearity)
            .last()
            .unwrap_or(self.nonlinearity)
    }

    /// Every nonlinearity the plant has during a run.
    pub fn nonlinearities(&self) -> impl Iterator<Item = Nonlinearity> + '_ {
        std::iter::once(self.nonlinearity).chain(self.changes.iter().filter_map(|c| c.nonlinearity))
    }
}

/// What a controller is told about the plant (chapter5.toml's header).
///
/// ```
/// let set = fhgpc_sim::chapter5().unwrap();
/// let c = &set.get("system_c_deadtime").unwrap().control;
/// assert_eq!((c.nd, c.nd_max), (5, 20));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlSpec {
    /// Sample time `Ts` (s).
    pub sample_time: f64,
    /// Lower actuator limit.
    pub u_min: f64,
    /// Upper actuator limit.
    pub u_max: f64,
    /// The command before `k = 0`.
    pub u_init: f64,
    /// Command rate limit per sample, if the actuator has one.
    pub du_max: Option<f64>,
    /// Backlash width of the actuator.
    pub backlash: f64,
    /// Number of fuzzy sets, cores evenly spaced over `[u_min, u_max]`.
    pub n_sets: usize,
    /// Order of the denominator.
    pub na: usize,
    /// Order of the numerator.
    pub nb: usize,
    /// The dead time the controller assumes (samples).
    pub nd: usize,
    /// The largest dead time it may estimate (`nd_max > nd` enables it).
    pub nd_max: usize,
    /// Bound on `|Δv|` per sample (`INFINITY` in an actuator-limited
    /// variant).
    pub dv_max: f64,
    /// The seed's tuning.
    pub tuning: Tuning,
    /// The move penalty `λ` weighs the actuator's `Δu²` for every
    /// controller, not `Δv²` ([`Scenario::actuator_limited`]); false in the
    /// file's scenarios, which follow the seed.
    pub penalise_actuator: bool,
}

/// One fully resolved scenario.
///
/// ```
/// let set = fhgpc_sim::chapter5().unwrap();
/// let s = set.get("system_b").unwrap();
/// assert_eq!(s.reference.at(0.0), 0.1);
/// assert_eq!(s.control.tuning.hp, 5);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Unique name.
    pub name: String,
    /// Number of samples `N = duration / Ts`.
    pub samples: usize,
    /// The true plant.
    pub plant: PlantSpec,
    /// The set point.
    pub reference: Reference,
    /// What the controller is told.
    pub control: ControlSpec,
    /// The seed's identified values, where it prints them.
    pub seed_identified: Option<SeedIdentified>,
}

impl Scenario {
    /// Time of sample `k` (s).
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.plant.sample_time
    }

    /// The variant with the limits on the actuator (issue 16): the command
    /// rate limit `|u(k) − u(k−1)| <= du_max` (or the scenario's own, if
    /// tighter) on the plant and told to every controller, no bound on
    /// `Δv`, and the move penalty on `Δu²`
    /// ([`ControlSpec::penalise_actuator`]). Named `<name>_u`.
    ///
    /// ```
    /// let set = fhgpc_sim::chapter5().unwrap();
    /// let s = set.get("system_b").unwrap().actuator_limited(0.1);
    /// assert_eq!((s.plant.du_max, s.control.du_max), (Some(0.1), Some(0.1)));
    /// assert!(s.control.dv_max.is_infinite() && s.control.penalise_actuator);
    /// ```
    pub fn actuator_limited(&self, du_max: f64) -> Scenario {
        let du = Some(self.plant.du_max.map_or(du_max, |d| d.min(du_max)));
        let mut s = self.clone();
        s.name = format!("{}_u", self.name);
        s.plant.du_max = du;
        s.control.du_max = du;
        s.control.dv_max = f64::INFINITY;
        s.control.penalise_actuator = true;
        s
    }

    /// The same scenario with the horizons `hp`, `hc` in place of the
    /// seed's, for every controller (issue 16: whether a miss is the model's
    /// or the horizon's). Named `<name> hp<hp> hc<hc>`.
    ///
    /// ```
    /// let set = fhgpc_sim::chapter5().unwrap();
    /// let s = set.get("system_c").unwrap().with_horizons(15, 3);
    /// assert_eq!((s.control.tuning.hp, s.control.tuning.hc), (15, 3));
    /// assert_eq!(s.control.tuning.lambda, 0.1);
    /// ```
    pub fn with_horizons(&self, hp: usize, hc: usize) -> Scenario {
        let mut s = self.clone();
        s.name = format!("{} hp{hp} hc{hc}", self.name);
        s.control.tuning.hp = hp;
        s.control.tuning.hc = hc;
        s
    }
}

/// The scenarios of one file, in file order.
///
/// ```
/// let set = fhgpc_sim::ScenarioSet::parse(r#"
///     [defaults]
///     sample_time = 1.0
///     delay = 3
///     u_min = 0.0
///     u_max = 1.0
///     u_init = 0.0
///     n_sets = 4
///     dv_max = 0.1
///     na = 1
///     nb = 2
///     reference = { kind = "pulse", low = 0.2, high = 0.4, half_period = 50.0 }
///     [[scenario]]
///     name = "tiny"
///     nonlinearity = "cubic"
///     tau = 10.0
///     duration = 200.0
///     tuning = { lambda = 0.1, hc = 1, hp = 3, xi = 0.5 }
/// "#).unwrap();
/// assert_eq!(set.scenarios().len(), 1);
/// assert_eq!(set.get("tiny").unwrap().control.nd, 3);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioSet {
    scenarios: Vec<Scenario>,
}

impl ScenarioSet {
    /// Parses and validates a scenario file.
    pub fn parse(text: &str) -> Result<Self, SimError> {
        let raw: RawFile = toml::from_str(text).map_err(|e| SimError::Parse(e.to_string()))?;
        let defaults = raw.defaults.unwrap_or_default();
        if defaults.name.is_some() {
            return Err(SimError::Parse(
                "`name` belongs to a [[scenario]], not to [defaults]".into(),
            ));
        }
        let mut scenarios: Vec<Scenario> = Vec::with_capacity(raw.scenario.len());
        for fields in raw.scenario {
            let scenario = resolve(fields, &defaults)?;
            if scenarios.iter().any(|s| s.name == scenario.name) {
                return Err(SimError::DuplicateScenario(scenario.name));
            }
            scenarios.push(scenario);
        }
        Ok(Self { scenarios })
    }

    /// All scenarios in file order.
    pub fn scenarios(&self) -> &[Scenario] {
        &self.scenarios
    }

    /// The scenario called `name`.
    pub fn get(&self, name: &str) -> Result<&Scenario, SimError> {
        self.scenarios
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| SimError::UnknownScenario(name.to_owned()))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    defaults: Option<RawFields>,
    #[serde(default)]
    scenario: Vec<RawFields>,
}

#[derive(Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFields {
    name: Option<String>,
    sample_time: Option<f64>,
    duration: Option<f64>,
    delay: Option<usize>,
    nonlinearity: Option<Nonlinearity>,
    tau: Option<f64>,
    u_min: Option<f64>,
    u_max: Option<f64>,
    u_init: Option<f64>,
    backlash: Option<f64>,
    du_max: Option<f64>,
    noise_std: Option<f64>,
    noise_seed: Option<u64>,
    changes: Option<Vec<Change>>,
    reference: Option<Reference>,
    n_sets: Option<usize>,
    na: Option<usize>,
    nb: Option<usize>,
    nd: Option<usize>,
    nd_max: Option<usize>,
    dv_max: Option<f64>,
    tuning: Option<Tuning>,
    seed_identified: Option<SeedIdentified>,
}

/// Checks one condition of a field.
struct Checker<'a> {
    scenario: &'a str,
}

impl Checker<'_> {
    fn require(&self, ok: bool, field: &'static str, reason: &'static str) -> Result<(), SimError> {
        if ok {
            Ok(())
        } else {
            Err(SimError::InvalidScenario {
                scenario: self.scenario.to_owned(),
                field,
                reason,
            })
        }
    }
}

fn resolve(own: RawFields, defaults: &RawFields) -> Result<Scenario, SimError> {
    let name = own
        .name
        .clone()
        .ok_or_else(|| SimError::Parse("a [[scenario]] has no `name`".into()))?;
    macro_rules! field {
        ($f:ident) => {
            own.$f.clone().or_else(|| defaults.$f.clone())
        };
    }
    macro_rules! required {
        ($f:ident) => {
            field!($f).ok_or_else(|| SimError::MissingField {
                scenario: name.clone(),
                field: stringify!($f),
            })?
        };
    }
    let check = Checker { scenario: &name };
    let finite_pos = |x: f64| x.is_finite() && x > 0.0;

    let sample_time: f64 = required!(sample_time);
    check.require(
        finite_pos(sample_time),
        "sample_time",
        "must be finite and > 0",
    )?;
    let duration: f64 = required!(duration);
    let steps = duration / sample_time;
    check.require(
        steps.is_finite() && steps >= 2.0 && (steps - steps.round()).abs() < 1e-9 * steps,
        "duration",
        "must be a whole number (>= 2) of sample times",
    )?;
    let samples = steps.round() as usize;

    let nonlinearity: Nonlinearity = required!(nonlinearity);
    let tau: f64 = required!(tau);
    check.require(finite_pos(tau), "tau", "must be finite and > 0")?;
    let delay: usize = required!(delay);
    let u_min: f64 = required!(u_min);
    let u_max: f64 = required!(u_max);
    check.require(
        u_min.is_finite() && u_max.is_finite() && u_min < u_max,
        "u_max",
        "must be finite and above a finite u_min",
    )?;
    let u_init: f64 = required!(u_init);
    check.require(
        (u_min..=u_max).contains(&u_init),
        "u_init",
        "must lie in [u_min, u_max]",
    )?;
    let backlash: f64 = field!(backlash).unwrap_or(0.0);
    check.require(
        backlash >= 0.0 && backlash < u_max - u_min,
        "backlash",
        "must lie in [0, u_max - u_min)",
    )?;
    let du_max: Option<f64> = field!(du_max);
    check.require(
        du_max.map_or(true, finite_pos),
        "du_max",
        "must be finite and > 0",
    )?;
    let noise_std: f64 = field!(noise_std).unwrap_or(0.0);
    check.require(
        noise_std.is_finite() && noise_std >= 0.0,
        "noise_std",
        "must be finite and >= 0",
    )?;
    let noise_seed: u64 = field!(noise_seed).unwrap_or(1);
    let changes: Vec<Change> = field!(changes).unwrap_or_default();
    for (i, c) in changes.iter().enumerate() {
        check.require(
            c.at.is_finite() && c.at >= 0.0,
            "changes",
            "must happen at finite times >= 0",
        )?;
        check.require(
            i == 0 || changes[i - 1].at < c.at,
            "changes",
            "must be in strictly increasing time order",
        )?;
        check.require(
            c.tau.is_some() || c.nonlinearity.is_some(),
            "changes",
            "must each change tau or the nonlinearity",
        )?;
        check.require(
            c.tau.map_or(true, finite_pos),
            "changes",
            "tau must be finite and > 0",
        )?;
    }
    let plant = PlantSpec {
        sample_time,
        nonlinearity,
        tau,
        delay,
        u_min,
        u_max,
        u_init,
        backlash,
        du_max,
        noise_std,
        noise_seed,
        changes,
    };
    check.require(
        plant.nonlinearities().all(|f| u_min > f.increasing_above()),
        "u_min",
        "must lie where every nonlinearity of the plant is increasing",
    )?;

    let reference: Reference = required!(reference);
    let Reference::Pulse {
        low,
        high,
        half_period,
    } = reference;
    check.require(
        low.is_finite() && high.is_finite() && finite_pos(half_period),
        "reference",
        "needs finite levels and a finite half_period > 0",
    )?;

    let n_sets: usize = required!(n_sets);
    check.require(n_sets >= 2, "n_sets", "must be at least 2")?;
    let na: usize = required!(na);
    let nb: usize = required!(nb);
    check.require(nb >= 1, "nb", "must be at least 1")?;
    let nd: usize = field!(nd).unwrap_or(delay);
    let nd_max: usize = field!(nd_max).unwrap_or(nd);
    check.require(nd <= nd_max, "nd_max", "must be at least nd")?;
    let dv_max: f64 = required!(dv_max);
    check.require(finite_pos(dv_max), "dv_max", "must be finite and > 0")?;
    let tuning: Tuning = required!(tuning);
    check.require(
        tuning.lambda.is_finite() && tuning.lambda >= 0.0,
        "tuning",
        "lambda must be finite and >= 0",
    )?;
    check.require(
        tuning.hp >= 1 && (1..=tuning.hp).contains(&tuning.hc),
        "tuning",
        "needs 1 <= hc <= hp",
    )?;
    check.require(
        tuning.xi.is_finite() && tuning.xi >= 0.0,
        "tuning",
        "xi must be finite and >= 0",
    )?;
    let seed_identified: Option<SeedIdentified> = field!(seed_identified);
    if let Some(seed) = &seed_identified {
        check.require(
            seed.a.len() == na && seed.b.len() == nb && seed.d.len() == n_sets,
            "seed_identified",
            "must have na, nb and n_sets values",
        )?;
    }
    let control = ControlSpec {
        sample_time,
        u_min,
        u_max,
        u_init,
        du_max,
        backlash,
        n_sets,
        na,
        nb,
        nd,
        nd_max,
        dv_max,
        tuning,
        penalise_actuator: false,
    };
    Ok(Scenario {
        name,
        samples,
        plant,
        reference,
        control,
        seed_identified,
    })
}
