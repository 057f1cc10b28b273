//! The closed loop: any controller against any scenario's plant.

use super::{HammersteinPlant, Scenario, SimError};

/// What a controller returns for one sample.
///
/// ```
/// let s = fhgpc_sim::Sample { u: 0.3, v: f64::NAN };
/// assert!(s.v.is_nan()); // a controller without a virtual input
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The command `u(k)` to the actuator.
    pub u: f64,
    /// The virtual input `v(k)` the controller planned (NaN if it has none).
    pub v: f64,
}

/// A controller's identified model, for logging (borrowed, so logging
/// allocates nothing in the controller).
///
/// ```
/// let id = fhgpc_sim::Identified { a: &[0.99], b: &[0.01, 0.0], cores: &[], d: &[], nd: 10 };
/// assert_eq!(id.b.len(), 2);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Identified<'a> {
    /// `a₁ … a_na` of `y(k) = Σ aᵢ y(k−i) + Σ bⱼ v(k−nd−j)`.
    pub a: &'a [f64],
    /// `b₁ … b_nb`.
    pub b: &'a [f64],
    /// Cores `c_j` of the fuzzy sets (empty for a linear model).
    pub cores: &'a [f64],
    /// Consequents `d_j`, the model's `f(c_j)` (empty for a linear model).
    pub d: &'a [f64],
    /// The dead time in use (estimated where the controller estimates it).
    pub nd: usize,
}

/// A controller the runner can drive: one call per sample, set point and
/// measurement in, command out.
///
/// ```
/// use fhgpc_sim::{LoopController, Sample};
/// /// Open loop: u = the set point.
/// struct Feedforward;
/// impl LoopController for Feedforward {
///     fn step(&mut self, r: f64, _y: f64) -> Sample {
///         Sample { u: r, v: f64::NAN }
///     }
/// }
/// let set = fhgpc_sim::chapter5().unwrap();
/// let trace = fhgpc_sim::run(set.get("system_c").unwrap(), &mut Feedforward).unwrap();
/// assert_eq!(trace.u[0], 0.1);
/// ```
pub trait LoopController {
    /// One sample: the set point `r(k)` and the measurement `y(k)` give the
    /// command `u(k)`.
    fn step(&mut self, r: f64, y: f64) -> Sample;

    /// The identified model after the last `step`, if the controller has one.
    fn identified(&self) -> Option<Identified<'_>> {
        None
    }
}

/// Builds a controller for a scenario.
///
/// ```
/// use fhgpc_sim::{Build, Pi};
/// let build: Build = Box::new(|s| Ok(Box::new(Pi::new(s))));
/// let set = fhgpc_sim::chapter5().unwrap();
/// assert!(build(set.get("system_b").unwrap()).is_ok());
/// ```
pub type Build = Box<dyn Fn(&Scenario) -> Result<Box<dyn LoopController>, SimError>>;

/// A named controller factory: the main job runs every registered entry on
/// every scenario.
///
/// ```
/// use fhgpc_sim::{ControllerEntry, Pi};
/// let entry = ControllerEntry::new("PI", |s| Ok(Box::new(Pi::new(s))));
/// let set = fhgpc_sim::chapter5().unwrap();
/// assert!((entry.build)(set.get("system_a").unwrap()).is_ok());
/// ```
pub struct ControllerEntry {
    /// Name in tables, file names and plots.
    pub name: String,
    /// The factory.
    pub build: Build,
}

impl ControllerEntry {
    /// An entry from a name and a factory.
    pub fn new(
        name: &str,
        build: impl Fn(&Scenario) -> Result<Box<dyn LoopController>, SimError> + 'static,
    ) -> Self {
        Self {
            name: name.to_owned(),
            build: Box::new(build),
        }
    }
}

/// The identified models of a run, one row per sample (NaN rows where the
/// controller gave none or a model of another shape than its first).
///
/// ```
/// let log = fhgpc_sim::ModelLog::default();
/// assert_eq!(log.samples(), 0);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelLog {
    /// `na`, `nb`, `n_sets` of the model (from its first appearance).
    pub shape: (usize, usize, usize),
    /// The cores at the end of the run.
    pub cores: Vec<f64>,
    /// `a(k)` rows of length `na`.
    pub a: Vec<f64>,
    /// `b(k)` rows of length `nb`.
    pub b: Vec<f64>,
    /// `d(k)` rows of length `n_sets`.
    pub d: Vec<f64>,
    /// The dead time in use at each sample (NaN without a model).
    pub nd: Vec<f64>,
}

impl ModelLog {
    /// Number of samples logged.
    pub fn samples(&self) -> usize {
        self.nd.len()
    }

    /// `a` at sample `k`.
    pub fn a_at(&self, k: usize) -> &[f64] {
        &self.a[k * self.shape.0..(k + 1) * self.shape.0]
    }

    /// `b` at sample `k`.
    pub fn b_at(&self, k: usize) -> &[f64] {
        &self.b[k * self.shape.1..(k + 1) * self.shape.1]
    }

    /// `d` at sample `k`.
    pub fn d_at(&self, k: usize) -> &[f64] {
        &self.d[k * self.shape.2..(k + 1) * self.shape.2]
    }

    fn push(&mut self, id: Option<Identified<'_>>) {
        let (na, nb, ns) = self.shape;
        match id {
            Some(id) if (id.a.len(), id.b.len(), id.d.len()) == self.shape => {
                self.a.extend_from_slice(id.a);
                self.b.extend_from_slice(id.b);
                self.d.extend_from_slice(id.d);
                self.nd.push(id.nd as f64);
                self.cores.clear();
                self.cores.extend_from_slice(id.cores);
            }
            _ => {
                self.a.resize(self.a.len() + na, f64::NAN);
                self.b.resize(self.b.len() + nb, f64::NAN);
                self.d.resize(self.d.len() + ns, f64::NAN);
                self.nd.push(f64::NAN);
            }
        }
    }
}

/// Everything a run records, per sample `k = 0 … N−1`.
///
/// ```
/// use fhgpc_sim::{chapter5, run, Pi};
/// let set = chapter5().unwrap();
/// let s = set.get("system_b").unwrap();
/// let trace = run(s, &mut Pi::new(s)).unwrap();
/// assert_eq!(trace.y.len(), s.samples);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Time `k Ts` (s).
    pub t: Vec<f64>,
    /// Set point `r(k)`.
    pub r: Vec<f64>,
    /// Measurement `y(k)`.
    pub y: Vec<f64>,
    /// Command `u(k)`.
    pub u: Vec<f64>,
    /// The controller's virtual input `v(k)` (NaN if it has none).
    pub v: Vec<f64>,
    /// `Δv(k) = v(k) − v(k−1)`, `v(−1) = f(u_init)`.
    pub dv: Vec<f64>,
    /// Actuator output `u_a(k)`.
    pub u_a: Vec<f64>,
    /// The plant's true virtual input `f(u_a(k))`.
    pub v_true: Vec<f64>,
    /// The identified models, if the controller reports them.
    pub model: Option<ModelLog>,
}

impl Trace {
    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.y.len()
    }
}

/// Runs `controller` on the scenario's plant for its `N` samples: at each `k`
/// the controller gets `r(k)` and `y(k)`, the plant takes `u(k)`.
///
/// # Errors
/// [`SimError::NonFiniteCommand`] if the controller returns a NaN or infinite `u`.
pub fn run(scenario: &Scenario, controller: &mut dyn LoopController) -> Result<Trace, SimError> {
    let n = scenario.samples;
    let column = || Vec::with_capacity(n);
    let mut trace = Trace {
        t: column(),
        r: column(),
        y: column(),
        u: column(),
        v: column(),
        dv: column(),
        u_a: column(),
        v_true: column(),
        model: None,
    };
    let mut plant = HammersteinPlant::new(&scenario.plant);
    let mut v_prev = scenario.plant.nonlinearity.eval(scenario.plant.u_init);
    for k in 0..n {
        let t = scenario.time(k);
        let r = scenario.reference.at(t);
        let y = plant.y();
        let sample = controller.step(r, y);
        if !sample.u.is_finite() {
            return Err(SimError::NonFiniteCommand { sample: k });
        }
        let applied = plant.apply(sample.u);
        trace.t.push(t);
        trace.r.push(r);
        trace.y.push(y);
        trace.u.push(sample.u);
        trace.v.push(sample.v);
        trace.dv.push(sample.v - v_prev);
        trace.u_a.push(applied.u_a);
        trace.v_true.push(applied.v);
        v_prev = sample.v;
        let id = controller.identified();
        if trace.model.is_none() {
            if let Some(first) = id {
                let mut log = ModelLog {
                    shape: (first.a.len(), first.b.len(), first.d.len()),
                    ..ModelLog::default()
                };
                for _ in 0..k {
                    log.push(None);
                }
                trace.model = Some(log);
            }
        }
        if let Some(log) = trace.model.as_mut() {
            log.push(id);
        }
    }
    Ok(trace)
}

/// The reference controllers, in table order: ORACLE, LINEAR (default
/// settings) and PI.
///
/// ```
/// let names: Vec<String> = fhgpc_sim::reference_controllers().into_iter().map(|e| e.name).collect();
/// assert_eq!(names, ["ORACLE", "LINEAR", "PI"]);
/// ```
pub fn reference_controllers() -> Vec<ControllerEntry> {
    use super::{Linear, LinearSettings, Oracle, Pi};
    vec![
        ControllerEntry::new("ORACLE", |s| Ok(Box::new(Oracle::new(s)?))),
        ControllerEntry::new("LINEAR", |s| {
            Ok(Box::new(Linear::new(s, LinearSettings::default())?))
        }),
        ControllerEntry::new("PI", |s| Ok(Box::new(Pi::new(s)))),
    ]
}
