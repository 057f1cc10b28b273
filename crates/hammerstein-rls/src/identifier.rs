//! The online fuzzy Hammerstein identifier (Algorithm 3.1).
//!
//! Model (the project's convention, also that of the C ABI):
//!
//! `y(k) = Σ_{i=1..na} a_i y(k−i) + Σ_{j=1..nb} b_j v(k−nd−j)`,
//! `v = f(u) = Σ_s d_s μ_s(u)`, unity gain `Σ b = 1 − Σ a` (3.15).
//!
//! Each update: build the gFH regressor (3.19) from the sparse memberships,
//! one RLS step (3.21–3.22), optional bias compensation, the projection onto
//! the FH structure (3.24–3.29), and the extraction of `a`, `b` at unity gain
//! and `d` by (3.27).

use ts_fuzzy::Partition;

use crate::bias::{compensate, BiasCompensation, BiasStatus};
use crate::iv::{Estimator, Instruments};
use crate::projection::{ProjectionSettings, ProjectionStatus, Rank1Projection};
use crate::rls::{Prepared, Rls, RlsSettings};
use crate::Error;
use dense_kernels::dot;

/// Samples per gFH parameter before the instrumental variables start from
/// the LS state, which their auxiliary model and prefilter follow at first.
/// Both 4 and 50 pass the closed-loop test (`tests/iv_closed_loop.rs`); in
/// the controller (an option, not its default) 50 did better on the
/// robustness family's tuning half (198 of 600 levels settled against 178).
const IV_START: u64 = 50;

/// Model orders and dead time.
///
/// ```
/// use hammerstein_rls::Structure;
/// let s = Structure { na: 1, nb: 2, nd: 10 };
/// assert_eq!(s.n_params(6), 13);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Structure {
    /// Output lags (≥ 1).
    pub na: usize,
    /// Input lags (≥ 1).
    pub nb: usize,
    /// Dead time in samples: `u(k−nd−1)` is the most recent input in `y(k)`.
    pub nd: usize,
}

impl Structure {
    /// Length `na + nb · n_sets` of the gFH parameter vector (3.20).
    pub fn n_params(&self, n_sets: usize) -> usize {
        self.na + self.nb * n_sets
    }

    pub(crate) fn validate(&self) -> Result<(), Error> {
        if self.na == 0 {
            return Err(Error::ZeroOrder { name: "na" });
        }
        if self.nb == 0 {
            return Err(Error::ZeroOrder { name: "nb" });
        }
        Ok(())
    }
}

/// Settings of [`FhIdentifier`].
///
/// ```
/// use hammerstein_rls::{BiasCompensation, IdentifierSettings};
/// let s = IdentifierSettings { bias_compensation: BiasCompensation::EstimatedNoise, ..IdentifierSettings::default() };
/// assert!(s.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifierSettings {
    /// The RLS step. Default [`RlsSettings::default`].
    pub rls: RlsSettings,
    /// The projection. Default [`ProjectionSettings::default`].
    pub projection: ProjectionSettings,
    /// Compensation of output-noise bias. Default `Off`.
    pub bias_compensation: BiasCompensation,
    /// The estimate projected onto the FH structure: least squares or
    /// instrumental variables ([`Estimator`]). Default `LeastSquares`.
    pub estimator: Estimator,
    /// Unity gain (3.15) is imposed only when `|1 − Σa|` and `|Σb|` (relative to
    /// `Σ|b|`) exceed this; otherwise the previous `a, b, d` are kept. Default 1e-6.
    pub gain_tolerance: f64,
}

impl Default for IdentifierSettings {
    fn default() -> Self {
        IdentifierSettings {
            rls: RlsSettings::default(),
            projection: ProjectionSettings::default(),
            bias_compensation: BiasCompensation::Off,
            estimator: Estimator::LeastSquares,
            gain_tolerance: 1e-6,
        }
    }
}

impl IdentifierSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        self.rls.validate()?;
        self.projection.validate()?;
        if let BiasCompensation::KnownNoise { std } = self.bias_compensation {
            if !(std >= 0.0 && std.is_finite()) {
                return Err(Error::InvalidSetting {
                    name: "bias_compensation.std",
                });
            }
        }
        if self.estimator == Estimator::InstrumentalVariables
            && self.bias_compensation != BiasCompensation::Off
        {
            return Err(Error::InvalidSetting {
                name: "bias_compensation (excluded by instrumental variables)",
            });
        }
        if !(self.gain_tolerance > 0.0 && self.gain_tolerance.is_finite()) {
            return Err(Error::InvalidSetting {
                name: "gain_tolerance",
            });
        }
        Ok(())
    }
}

/// Whether the last update could impose unity gain (3.15).
///
/// ```
/// use hammerstein_rls::UnityGain;
/// assert_ne!(UnityGain::Normalised, UnityGain::Held);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum UnityGain {
    /// `a, b, d` were extracted at unity gain from this update.
    Normalised,
    /// `1 − Σa ≈ 0` (integrating or not yet identified) or `Σb ≈ 0`: the
    /// previous `a, b, d` are kept (initially `a = 0`, `b = e₁`, `d = 0`).
    Held,
}

/// What one [`FhIdentifier::update`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateReport {
    /// False while the history is still filling (no regression yet).
    pub regressed: bool,
    /// A-priori error `y(k) − ŷ(k)` of the projected FH model of the previous
    /// update (the model the controller used); `None` before the first regression.
    pub prior_error: Option<f64>,
    /// The forgetting factor used.
    pub lambda: f64,
    /// How the projection onto the FH structure ended; `None` without a
    /// regression.
    pub projection: Option<ProjectionStatus>,
    /// What the bias compensation did.
    pub bias: BiasStatus,
    /// Whether the unity gain could be imposed.
    pub gain: UnityGain,
}

impl UpdateReport {
    /// The report of an update that did not regress (history still filling).
    pub const WAITING: UpdateReport = UpdateReport {
        regressed: false,
        prior_error: None,
        lambda: f64::NAN,
        projection: None,
        bias: BiasStatus::Waiting,
        gain: UnityGain::Held,
    };
}

/// The online fuzzy Hammerstein identifier: gFH RLS, projection, extraction,
/// prediction. All workspace is allocated by [`FhIdentifier::new`];
/// [`FhIdentifier::update`] and the predictions allocate nothing.
///
/// Timing: call `update(u, y)` once per sample `k` with `y = y(k)` and
/// `u = u(k−1)`, the input applied over the interval that ended at `k`.
///
/// ```
/// use hammerstein_rls::{CovarianceBound, FhIdentifier, RlsSettings, IdentifierSettings, Structure};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let s = Structure { na: 1, nb: 1, nd: 0 };
/// // A vague prior, so that its bias is below the 1e-6 checked here.
/// let bound = CovarianceBound::Diagonal { p_max: 1e6 };
/// let rls = RlsSettings { p0: 1e6, covariance_bound: bound, ..RlsSettings::default() };
/// let mut id = FhIdentifier::new(p, s, IdentifierSettings { rls, ..IdentifierSettings::default() }).unwrap();
/// // Plant y(k) = 0.8 y(k−1) + 0.2 f(u(k−1)), f piecewise linear through
/// // (0, 0), (0.5, 0.25), (1, 1): exactly representable by the model.
/// let f = |u: f64| if u < 0.5 { 0.5 * u } else { 1.5 * u - 0.5 };
/// let (mut y, mut u_prev) = (0.0f64, 0.0f64);
/// for k in 0..400 {
///     id.update(u_prev, y).unwrap();
///     let u = ((k / 7) % 5) as f64 / 4.0;
///     y = 0.8 * y + 0.2 * f(u);
///     u_prev = u;
/// }
/// assert!((id.a()[0] - 0.8).abs() < 1e-6, "a = {:?}", id.a());
/// assert!((id.b()[0] - 0.2).abs() < 1e-6);
/// for (d, want) in id.d().iter().zip([0.0, 0.25, 1.0]) {
///     assert!((d - want).abs() < 1e-5, "d = {:?}", id.d());
/// }
/// // The last update saw y(399); u_prev = u(399) and y = y(400) now.
/// let y_next = id.predict_next(u_prev).unwrap();
/// assert!((y_next - y).abs() < 1e-5);
/// ```
#[derive(Debug, Clone)]
pub struct FhIdentifier {
    partition: Partition,
    structure: Structure,
    settings: IdentifierSettings,
    rls: Rls,
    projection: Rank1Projection,
    phi: Vec<f64>,
    theta_bc: Vec<f64>,
    pa: Vec<f64>,
    a_bc: Vec<f64>,
    /// The instrumental-variable estimator, with [`Estimator::InstrumentalVariables`].
    iv: Option<Instruments>,
    /// `y(k−1) … y(k−na)` before the update, `y(k) …` after.
    y_hist: Vec<f64>,
    /// `u(k−1) … u(k−nd−nb)` after the update.
    u_hist: Vec<f64>,
    /// Samples seen, saturating; a `u64` so that a 32-bit target counts as
    /// far as a 64-bit one (2^32 samples are 50 days at 1 kHz).
    filled: u64,
    a: Vec<f64>,
    b: Vec<f64>,
    d: Vec<f64>,
    projected: bool,
}

/// A prior checked and factored by [`FhIdentifier::prepare_prior`], to be
/// installed by [`FhIdentifier::apply_prior`].
#[derive(Debug)]
pub(crate) struct Prior<'a> {
    rls: crate::rls::Factored,
    a: &'a [f64],
    b: &'a [f64],
    d: &'a [f64],
}

/// A saved identifier's words, read and checked by
/// [`FhIdentifier::read_state`], to be installed by
/// [`FhIdentifier::apply_state`]: each component's part as its own
/// `read_state` returned it.
#[derive(Debug)]
pub(crate) struct SavedIdentifier {
    rls: Vec<f64>,
    projection: Vec<f64>,
    /// The histories, `a`, `b`, `d`, the sample count and the projected flag.
    tail: Vec<f64>,
    /// With [`Estimator::InstrumentalVariables`].
    iv: Option<Vec<f64>>,
}

impl FhIdentifier {
    /// Builds the identifier for the fuzzy sets of `partition`.
    pub fn new(
        partition: Partition,
        structure: Structure,
        settings: IdentifierSettings,
    ) -> Result<Self, Error> {
        structure.validate()?;
        settings.validate()?;
        let ns = partition.len();
        let Structure { na, nb, nd } = structure;
        let n = structure.n_params(ns);
        let mut b = dense_kernels::try_filled(nb, 0.0)?;
        b[0] = 1.0;
        Ok(FhIdentifier {
            rls: Rls::new(n, settings.rls)?,
            projection: Rank1Projection::new(na, nb, ns)?,
            phi: dense_kernels::try_filled(n, 0.0)?,
            theta_bc: dense_kernels::try_filled(n, 0.0)?,
            pa: dense_kernels::try_filled(dense_kernels::try_size(n, na)?, 0.0)?,
            a_bc: dense_kernels::try_filled(na, 0.0)?,
            iv: match settings.estimator {
                Estimator::LeastSquares => None,
                Estimator::InstrumentalVariables => Some(Instruments::new(na, nb, nd, ns)?),
            },
            y_hist: dense_kernels::try_filled(na, 0.0)?,
            u_hist: dense_kernels::try_filled(nd + nb, 0.0)?,
            filled: 0,
            a: dense_kernels::try_filled(na, 0.0)?,
            b,
            d: dense_kernels::try_filled(ns, 0.0)?,
            projected: false,
            partition,
            structure,
            settings,
        })
    }

    /// Builds the identifier from the cores of the fuzzy sets (strictly increasing).
    pub fn with_cores(
        cores: &[f64],
        structure: Structure,
        settings: IdentifierSettings,
    ) -> Result<Self, Error> {
        let partition = Partition::new(dense_kernels::try_copy(cores)?)?;
        FhIdentifier::new(partition, structure, settings)
    }

    /// The fuzzy partition of the input.
    pub fn partition(&self) -> &Partition {
        &self.partition
    }

    /// Model orders and dead time.
    pub fn structure(&self) -> Structure {
        self.structure
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &IdentifierSettings {
        &self.settings
    }

    /// Output coefficients `a_1 … a_na`.
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// Input coefficients `b_1 … b_nb`, `Σb = 1 − Σa` (3.15).
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// Consequents `d_1 … d_N` at the cores (3.27).
    pub fn d(&self) -> &[f64] {
        &self.d
    }

    /// The unconstrained gFH estimate θ (3.20) of the RLS.
    pub fn theta_gfh(&self) -> &[f64] {
        self.rls.theta()
    }

    /// The estimate handed to the projection: θ_BC with bias compensation, else θ.
    pub fn theta_compensated(&self) -> &[f64] {
        &self.theta_bc
    }

    /// The projected estimate `θ^c = [a; b ⊗ d]` (rank one, 3.28–3.29).
    pub fn theta_constrained(&self) -> &[f64] {
        self.projection.theta()
    }

    /// [`Rls::reset_covariance`]: `P ← p I`, the estimate kept (the model in
    /// use does not change until the next update).
    pub fn reset_covariance(&mut self, p: f64) -> Result<(), Error> {
        self.rls.reset_covariance(p)?;
        if let Some(iv) = self.iv.as_mut() {
            iv.reset_covariance(p);
        }
        // The projection's kept Newton matrix belongs to the old metric.
        self.projection.drop_matrix();
        Ok(())
    }

    /// The RLS state (covariance, loss).
    pub fn rls(&self) -> &Rls {
        &self.rls
    }

    /// Whether at least one regression step has been taken.
    pub fn is_identified(&self) -> bool {
        self.projected
    }

    /// The identified static map `f(u) = Σ_s d_s μ_s(u)` (3.12).
    pub fn f(&self, u: f64) -> f64 {
        let m = self.partition.membership(u);
        m.weights[0] * self.d[m.index] + m.weights[1] * self.d[m.index + 1]
    }

    /// One sample: `u = u(k−1)`, `y = y(k)`. NaN/inf is rejected with an error
    /// and leaves the identifier unchanged, and so does a sample on which the
    /// RLS step would overflow. Allocates nothing.
    pub fn update(&mut self, u: f64, y: f64) -> Result<UpdateReport, Error> {
        let step = self.prepare(u, y)?;
        Ok(self.commit(u, y, step, true))
    }

    /// The fallible half of [`FhIdentifier::update`]: checks the sample,
    /// builds the gFH regressor (3.19) and checks the RLS step
    /// ([`Rls::prepare`]), changing only workspace. `None`: the history is
    /// still filling. Must be followed by [`FhIdentifier::commit`] with the
    /// same sample before anything else touches the identifier.
    pub(crate) fn prepare(&mut self, u: f64, y: f64) -> Result<Option<Prepared>, Error> {
        check_sample(u, y)?;
        let Structure { na, nb, nd } = self.structure;
        if !(self.filled >= na as u64 && self.filled.saturating_add(1) >= (nd + nb) as u64) {
            return Ok(None);
        }
        let ns = self.partition.len();
        // History including u(k−1) = u: u(k−1−i) is u for i = 0, else u_hist[i−1].
        self.phi.fill(0.0);
        self.phi[..na].copy_from_slice(&self.y_hist);
        for j in 1..=nb {
            let lag = nd + j - 1;
            let uj = if lag == 0 { u } else { self.u_hist[lag - 1] };
            let m = self.partition.membership(uj);
            let base = na + (j - 1) * ns + m.index;
            self.phi[base] = m.weights[0];
            self.phi[base + 1] = m.weights[1];
        }
        self.rls.prepare(&self.phi, y).map(Some)
    }

    /// The infallible half of [`FhIdentifier::update`]: the RLS step and the
    /// history, and with `model` the FH model of the step
    /// ([`FhIdentifier::fit_model`]). Without it the projection and `a, b, d`
    /// stay those of an earlier step, and the report has no
    /// [`UpdateReport::prior_error`], until [`FhIdentifier::fit_model_late`]
    /// is called (the dead-time bank fits only the candidates it reads).
    pub(crate) fn commit(
        &mut self,
        u: f64,
        y: f64,
        step: Option<Prepared>,
        model: bool,
    ) -> UpdateReport {
        let mut report = UpdateReport {
            lambda: self.rls.lambda(),
            ..UpdateReport::WAITING
        };
        self.push_instruments(u, y);
        if let Some(step) = step {
            if model {
                report.prior_error = self.prior_error(y);
            }
            let rls = self.rls.commit(&self.phi, step, model);
            if let Some(iv) = self.iv.as_mut() {
                if iv.is_active() {
                    let bound = self.settings.rls.covariance_bound;
                    iv.step(rls.lambda, bound, &self.rls);
                } else if self.filled >= IV_START * self.phi.len() as u64 {
                    iv.start(&self.rls);
                }
            }
            report.regressed = true;
            report.lambda = rls.lambda;
            if model {
                let scaling = rls.capped.then(|| self.rls.bound_scaling());
                self.projection
                    .follow_information(&self.phi, rls.lambda, scaling);
                self.fit_model(&mut report);
            } else {
                // The kept Newton matrix would miss this step's change of W.
                self.projection.drop_matrix();
            }
        }
        self.push_history(u, y);
        report
    }

    /// The a-priori error `y(k) − φᵀ(k) θ^c` of the projected model in hand
    /// (that of the last [`FhIdentifier::fit_model`]); `None` before the first.
    fn prior_error(&self, y: f64) -> Option<f64> {
        self.projected
            .then(|| y - dot(&self.phi, self.projection.theta()))
    }

    /// [`FhIdentifier::fit_model`] after a [`FhIdentifier::commit`] without
    /// the model, before the next sample: also the report's
    /// [`UpdateReport::prior_error`], which that commit left out (the
    /// regressor, the measurement `y(k) = y_hist[0]` and the model it reads
    /// are still those of the commit).
    pub(crate) fn fit_model_late(&mut self, report: &mut UpdateReport) {
        if report.regressed {
            report.prior_error = self.prior_error(self.y_hist[0]);
        }
        self.fit_model(report);
    }

    /// The FH model of the current RLS estimate into `report`: bias
    /// compensation, the projection onto the FH structure (3.24–3.29) and
    /// the extraction of `a`, `b` at unity gain and `d` (3.15, 3.27).
    pub(crate) fn fit_model(&mut self, report: &mut UpdateReport) {
        report.bias = match &self.iv {
            Some(iv) if iv.is_active() => {
                self.theta_bc.copy_from_slice(iv.theta());
                if iv.fell_back() {
                    BiasStatus::Fallback
                } else {
                    BiasStatus::Instrumental
                }
            }
            Some(_) => {
                self.theta_bc.copy_from_slice(self.rls.theta());
                BiasStatus::Waiting
            }
            None => compensate(
                self.settings.bias_compensation,
                &self.rls,
                self.structure.na,
                &mut self.pa,
                &mut self.a_bc,
                &mut self.theta_bc,
            ),
        };
        report.projection = Some(self.project());
        report.gain = self.extract();
    }

    fn project(&mut self) -> ProjectionStatus {
        let status = self.projection.project(
            &self.theta_bc,
            self.rls.refresh_information(),
            &self.settings.projection,
        );
        self.projected = true;
        status
    }

    fn extract(&mut self) -> UnityGain {
        let (a, b, d) = self.projection.factors();
        unity_gain(
            (a, b, d),
            self.settings.gain_tolerance,
            (&mut self.a, &mut self.b, &mut self.d),
        )
    }

    /// The instrumental variables' filtered and simulated histories (sample
    /// `k`: `u = u(k−1)`, `y = y(k)`), driven by the model identified up to `k − 1`.
    fn push_instruments(&mut self, u: f64, y: f64) {
        if let Some(iv) = self.iv.as_mut() {
            iv.push(u, y, (&self.a, &self.b, &self.d), &self.partition);
        }
    }

    fn push_history(&mut self, u: f64, y: f64) {
        let lu = self.u_hist.len();
        self.u_hist.copy_within(0..lu - 1, 1);
        self.u_hist[0] = u;
        let ly = self.y_hist.len();
        self.y_hist.copy_within(0..ly - 1, 1);
        self.y_hist[0] = y;
        self.filled = self.filled.saturating_add(1);
    }

    /// One-step prediction `ŷ(k+1)` after the update at sample `k`, given the
    /// input `u_now = u(k)` (used only when `nd = 0`).
    pub fn predict_next(&self, u_now: f64) -> Result<f64, Error> {
        let mut out = [0.0];
        self.predict_into(&[u_now], &mut out)?;
        Ok(out[0])
    }

    /// Multi-step prediction `y_out[h] = ŷ(k+1+h)` from the identified FH
    /// model, the measured history and the future inputs `u_future[h] = u(k+h)`.
    /// Needs `u_future.len() ≥ y_out.len() − nd` (the inputs beyond the dead
    /// time do not reach the window). Allocates nothing.
    pub fn predict_into(&self, u_future: &[f64], y_out: &mut [f64]) -> Result<(), Error> {
        let Structure { na, nb, nd } = self.structure;
        let horizon = y_out.len();
        let needed = horizon.saturating_sub(nd);
        if u_future.len() < needed {
            return Err(Error::LengthMismatch {
                name: "u_future",
                expected: needed,
                found: u_future.len(),
            });
        }
        if let Some(index) = u_future.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                name: "u_future",
                index,
            });
        }
        for h in 0..horizon {
            let mut s = 0.0;
            for i in 1..=na {
                s += self.a[i - 1]
                    * if h >= i {
                        y_out[h - i]
                    } else {
                        self.y_hist[i - h - 1]
                    };
            }
            for j in 1..=nb {
                // t = k + 1 + h − nd − j relative to k.
                let rel = h as isize + 1 - nd as isize - j as isize;
                let u = if rel >= 0 {
                    u_future[rel as usize]
                } else {
                    self.u_hist[(-rel - 1) as usize]
                };
                s += self.b[j - 1] * self.f(u);
            }
            y_out[h] = s;
        }
        Ok(())
    }

    /// Starts from a prior model instead of `θ = 0`: `θ = [a; b ⊗ d]` (3.18)
    /// with `P = p0 · I`, and the prior's `a`, `b`, `d` in use until the
    /// first regression. The controller's documented start-up prior comes in
    /// here. Fails on wrong lengths or non-finite values, changing nothing;
    /// allocates its temporaries fallibly ([`Error::OutOfMemory`], also
    /// changing nothing).
    pub fn set_prior(&mut self, a: &[f64], b: &[f64], d: &[f64]) -> Result<(), Error> {
        let prior = self.prepare_prior(a, b, d)?;
        self.apply_prior(&prior);
        Ok(())
    }

    /// The fallible half of [`FhIdentifier::set_prior`]: every check and
    /// allocation, nothing changed. It reads the orders `na`, `nb`, the
    /// number of fuzzy sets and `p0`, not the dead time, so the result
    /// fits every identifier that shares those (a dead-time bank's
    /// candidates).
    pub(crate) fn prepare_prior<'a>(
        &self,
        a: &'a [f64],
        b: &'a [f64],
        d: &'a [f64],
    ) -> Result<Prior<'a>, Error> {
        let Structure { na, nb, .. } = self.structure;
        let ns = self.partition.len();
        crate::rls::check_len("a", a, na)?;
        crate::rls::check_len("b", b, nb)?;
        crate::rls::check_len("d", d, ns)?;
        for (name, v) in [("a", a), ("b", b), ("d", d)] {
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite { name, index });
            }
        }
        let n = self.structure.n_params(ns);
        let mut theta = dense_kernels::try_filled(n, 0.0)?;
        theta[..na].copy_from_slice(a);
        for (j, bj) in b.iter().enumerate() {
            for (s, ds) in d.iter().enumerate() {
                theta[na + j * ns + s] = bj * ds;
            }
        }
        let mut p = dense_kernels::try_filled(dense_kernels::try_size(n, n)?, 0.0)?;
        for i in 0..n {
            p[i * n + i] = self.settings.rls.p0;
        }
        Ok(Prior {
            rls: self.rls.factor_state(&theta, &p)?,
            a,
            b,
            d,
        })
    }

    /// The infallible half of [`FhIdentifier::set_prior`]: installs what
    /// [`FhIdentifier::prepare_prior`] returned.
    pub(crate) fn apply_prior(&mut self, prior: &Prior<'_>) {
        self.rls.install_state(&prior.rls);
        self.restart_instruments();
        self.theta_bc.copy_from_slice(prior.rls.theta());
        self.projection.reset();
        self.project();
        self.a.copy_from_slice(prior.a);
        self.b.copy_from_slice(prior.b);
        self.d.copy_from_slice(prior.d);
    }

    /// Advances the regressor history by one sample without learning from it:
    /// a frozen estimator must still see time pass, or its regressor would
    /// pair the wrong samples once learning resumes. NaN/inf is rejected.
    /// Allocates nothing.
    pub fn observe(&mut self, u: f64, y: f64) -> Result<(), Error> {
        check_sample(u, y)?;
        self.push_instruments(u, y);
        self.push_history(u, y);
        Ok(())
    }

    /// Appends everything learned and the regressor history to `out`, for
    /// persisting a controller: restored by [`FhIdentifier::load_state`] on an
    /// identifier of the same structure, it continues bit for bit.
    pub fn save_state(&self, out: &mut impl Extend<f64>) {
        self.rls.save_state(out);
        self.projection.save_state(out);
        out.extend(self.y_hist.iter().copied());
        out.extend(self.u_hist.iter().copied());
        out.extend(self.a.iter().copied());
        out.extend(self.b.iter().copied());
        out.extend(self.d.iter().copied());
        out.extend([self.filled.min(1 << 52) as f64]);
        out.extend([if self.projected { 1.0 } else { 0.0 }]);
        if let Some(iv) = &self.iv {
            iv.save_state(out);
        }
    }

    /// Restores what [`FhIdentifier::save_state`] wrote. On error the
    /// identifier is unchanged: everything is read and checked before
    /// anything is installed, and the staging buffers, its only
    /// allocations, are fallible ([`Error::OutOfMemory`]).
    pub fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        let saved = self.read_state(words)?;
        self.apply_state(&saved);
        Ok(())
    }

    /// The fallible half of [`FhIdentifier::load_state`]: this identifier's
    /// saved words, taken from `words` and checked, nothing changed.
    pub(crate) fn read_state(
        &self,
        words: &mut dyn Iterator<Item = f64>,
    ) -> Result<SavedIdentifier, Error> {
        let rls = self.rls.read_state(words)?;
        let projection = self.projection.read_state(words)?;
        let tail =
            self.y_hist.len() + self.u_hist.len() + self.a.len() + self.b.len() + self.d.len() + 2;
        let tail = crate::rls::take_words("saved identifier", words, tail)?;
        // the saver caps the count at 2^52 (exact in an f64); anything else
        // is not a count it wrote
        let filled = tail[tail.len() - 2];
        if !(0.0..=(1u64 << 52) as f64).contains(&filled) || filled.fract() != 0.0 {
            return Err(Error::InvalidSetting {
                name: "saved identifier (sample count)",
            });
        }
        let iv = match &self.iv {
            Some(iv) => Some(iv.read_state(words)?),
            None => None,
        };
        Ok(SavedIdentifier {
            rls,
            projection,
            tail,
            iv,
        })
    }

    /// The infallible half: installs what [`FhIdentifier::read_state`]
    /// returned (for this identifier or one of the same structure).
    pub(crate) fn apply_state(&mut self, saved: &SavedIdentifier) {
        self.rls.apply_state(&saved.rls);
        self.projection.apply_state(&saved.projection);
        let mut rest = &saved.tail[..];
        for v in [
            &mut self.y_hist,
            &mut self.u_hist,
            &mut self.a,
            &mut self.b,
            &mut self.d,
        ] {
            let (head, tail) = rest.split_at(v.len());
            v.copy_from_slice(head);
            rest = tail;
        }
        self.filled = rest[0] as u64;
        self.projected = rest[1] != 0.0;
        if let (Some(iv), Some(words)) = (self.iv.as_mut(), &saved.iv) {
            iv.apply_state(words);
        }
    }

    /// A new LS state replaces the IV recursion too: it restarts from it
    /// (at the next regression, once enough samples were seen).
    fn restart_instruments(&mut self) {
        if let Some(iv) = self.iv.as_mut() {
            iv.stop();
        }
    }

    /// Starts warm from a batch fit of the same structure and fuzzy sets: θ,
    /// `P` and the projected model are taken over; the history is not.
    pub fn warm_start(&mut self, fit: &crate::BatchFit) -> Result<(), Error> {
        if fit.structure != self.structure {
            return Err(Error::InvalidSetting {
                name: "structure (differs from the batch fit)",
            });
        }
        if fit.cores.as_slice() != self.partition.cores() {
            return Err(Error::InconsistentCores);
        }
        self.rls.set_state(&fit.theta, &fit.covariance)?;
        self.rls.set_loss(fit.loss, fit.samples as f64);
        self.restart_instruments();
        self.theta_bc.copy_from_slice(&fit.theta);
        self.projection.reset();
        self.project();
        // Keep the fit's unity-gain extraction (identical up to the projection tolerance).
        self.a.copy_from_slice(&fit.a);
        self.b.copy_from_slice(&fit.b);
        self.d.copy_from_slice(&fit.d);
        Ok(())
    }
}

/// (3.15) and (3.27): rescales the factors `(a, b, d)` of a rank-one θ so
/// that `Σb = 1 − Σa`; then `d_s = Σ_j θ_{j,s} / (1 − Σa)` exactly. Writes
/// the outputs only when the gain is defined (see [`UnityGain::Held`]).
pub(crate) fn unity_gain(
    (a, b, d): (&[f64], &[f64], &[f64]),
    tol: f64,
    (a_out, b_out, d_out): (&mut [f64], &mut [f64], &mut [f64]),
) -> UnityGain {
    let gain = 1.0 - a.iter().sum::<f64>();
    let sb: f64 = b.iter().sum();
    let sb_abs: f64 = b.iter().map(|v| v.abs()).sum();
    if !(gain.abs() > tol && sb.abs() > tol * sb_abs && sb_abs > 0.0 && gain.is_finite()) {
        return UnityGain::Held;
    }
    let t = gain / sb;
    a_out.copy_from_slice(a);
    for (o, v) in b_out.iter_mut().zip(b) {
        *o = v * t;
    }
    for (o, v) in d_out.iter_mut().zip(d) {
        *o = v / t;
    }
    UnityGain::Normalised
}

/// Rejects a NaN or infinite sample before anything is touched.
pub(crate) fn check_sample(u: f64, y: f64) -> Result<(), Error> {
    if !u.is_finite() {
        return Err(Error::NonFinite {
            name: "u",
            index: 0,
        });
    }
    if !y.is_finite() {
        return Err(Error::NonFinite {
            name: "y",
            index: 0,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A commit without the model followed by [`FhIdentifier::fit_model_late`]
    /// reports the a-priori error a commit with the model reports (the
    /// dead-time bank's path for a candidate it fits after its update), and
    /// that error is `y − φᵀθ^c` of the model before the update.
    #[test]
    fn late_fit_reports_as_a_fit_in_the_update() {
        let p = Partition::uniform(0.0, 1.0, 4).unwrap();
        let s = Structure {
            na: 1,
            nb: 2,
            nd: 1,
        };
        let mut id = FhIdentifier::new(p, s, IdentifierSettings::default()).unwrap();
        let mut y = 0.0f64;
        let u = |k: usize| ((k * 7919) % 13) as f64 / 12.0;
        for k in 2..200 {
            id.update(u(k - 1), y).unwrap();
            y = 0.8 * y + 0.2 * u(k - 2) * u(k - 2);
        }
        let (uk, yk) = (u(199), y);
        let theta_before = id.theta_constrained().to_vec();
        let mut late = id.clone();
        let step = id.prepare(uk, yk).unwrap();
        let phi = id.phi.clone();
        let eager = id.commit(uk, yk, step, true);
        let step = late.prepare(uk, yk).unwrap();
        let mut report = late.commit(uk, yk, step, false);
        assert_eq!(report.prior_error, None);
        late.fit_model_late(&mut report);
        assert_eq!(report.prior_error, eager.prior_error);
        assert_eq!(
            (report.regressed, report.gain),
            (eager.regressed, eager.gain)
        );
        // Without the model the kept Newton matrix was dropped, so the
        // projection took other steps to the same point.
        for (a, b) in late.theta_constrained().iter().zip(id.theta_constrained()) {
            assert!((a - b).abs() <= 1e-9, "{a} against {b}");
        }
        let want = yk
            - phi
                .iter()
                .zip(&theta_before)
                .map(|(a, b)| a * b)
                .sum::<f64>();
        let got = report.prior_error.unwrap();
        assert!((got - want).abs() <= 1e-12, "{got} against {want}");
    }
}
