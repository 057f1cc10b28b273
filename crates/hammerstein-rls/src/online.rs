//! The interface the controller uses to learn the model online, served by a
//! single identifier of known dead time ([`FhIdentifier`]) and by a bank
//! that estimates the dead time ([`DeadTimeBank`]).

use crate::{DeadTimeBank, Error, FhIdentifier, Structure, UpdateReport};

/// An online identifier of the fuzzy Hammerstein model
/// `y(k) = Σ a_i y(k−i) + Σ b_j v(k−nd−j)`, `v = Σ_s d_s μ_s(u)` (3.15),
/// seen through the model it currently holds.
///
/// For a [`DeadTimeBank`] that model is the chosen candidate's; the operations
/// that change state apply to every candidate. Every method allocates nothing
/// except [`Identifier::save_state`] (it appends) and
/// [`Identifier::load_state`] (it validates on a copy).
///
/// ```
/// use hammerstein_rls::{DeadTimeBank, DeadTimeSettings, FhIdentifier, Identifier,
///     IdentifierSettings, Structure};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let s = IdentifierSettings::default();
/// let dt = DeadTimeSettings { nd_min: 0, nd_max: 2, ..Default::default() };
/// let ids: Vec<Box<dyn Identifier>> = vec![
///     Box::new(FhIdentifier::new(p.clone(), Structure { na: 1, nb: 1, nd: 0 }, s).unwrap()),
///     Box::new(DeadTimeBank::new(p, 1, 1, s, dt).unwrap()),
/// ];
/// for mut id in ids {
///     assert!(!id.is_identified());
///     for k in 0..10 {
///         id.update(k as f64 / 10.0, 0.1).unwrap();
///     }
///     assert!(id.is_identified());
///     assert_eq!(id.a().len(), 1);
/// }
/// ```
pub trait Identifier {
    /// One sample, `u = u(k−1)`, `y = y(k)`: the report of the model in use.
    /// NaN/inf or an overflowing step is rejected and changes nothing.
    fn update(&mut self, u: f64, y: f64) -> Result<UpdateReport, Error>;

    /// Advances the regressor history without learning (a frozen estimator
    /// must still see time pass). NaN/inf is rejected.
    fn observe(&mut self, u: f64, y: f64) -> Result<(), Error>;

    /// `P ← p I`, the estimate kept.
    fn reset_covariance(&mut self, p: f64) -> Result<(), Error>;

    /// Starts from a prior model `a`, `b`, `d`; on error nothing changes.
    fn set_prior(&mut self, a: &[f64], b: &[f64], d: &[f64]) -> Result<(), Error>;

    /// Appends everything learned to `out`; [`Identifier::load_state`] on an
    /// identifier built alike restores it bit for bit.
    fn save_state(&self, out: &mut Vec<f64>);

    /// Restores what [`Identifier::save_state`] wrote; on error nothing changes.
    fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error>;

    /// The identifier whose model is in use.
    fn current(&self) -> &FhIdentifier;

    /// Output coefficients `a_1 … a_na` of the model in use.
    fn a(&self) -> &[f64] {
        self.current().a()
    }

    /// Input coefficients `b_1 … b_nb` of the model in use, `Σb = 1 − Σa` (3.15).
    fn b(&self) -> &[f64] {
        self.current().b()
    }

    /// Consequents `d_1 … d_N` of the model in use (3.27).
    fn d(&self) -> &[f64] {
        self.current().d()
    }

    /// Orders and dead time of the model in use.
    fn structure(&self) -> Structure {
        self.current().structure()
    }

    /// Whether the model in use has taken a regression step.
    fn is_identified(&self) -> bool {
        self.current().is_identified()
    }
}

// Each impl forwards to the inherent method of the same name (inherent
// methods take precedence over trait methods in `self.method()` calls).

impl Identifier for FhIdentifier {
    fn update(&mut self, u: f64, y: f64) -> Result<UpdateReport, Error> {
        FhIdentifier::update(self, u, y)
    }
    fn observe(&mut self, u: f64, y: f64) -> Result<(), Error> {
        FhIdentifier::observe(self, u, y)
    }
    fn reset_covariance(&mut self, p: f64) -> Result<(), Error> {
        FhIdentifier::reset_covariance(self, p)
    }
    fn set_prior(&mut self, a: &[f64], b: &[f64], d: &[f64]) -> Result<(), Error> {
        FhIdentifier::set_prior(self, a, b, d)
    }
    fn save_state(&self, out: &mut Vec<f64>) {
        FhIdentifier::save_state(self, out)
    }
    fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        FhIdentifier::load_state(self, words)
    }
    fn current(&self) -> &FhIdentifier {
        self
    }
}

impl Identifier for DeadTimeBank {
    fn update(&mut self, u: f64, y: f64) -> Result<UpdateReport, Error> {
        DeadTimeBank::update(self, u, y).map(|r| r.chosen)
    }
    fn observe(&mut self, u: f64, y: f64) -> Result<(), Error> {
        DeadTimeBank::observe(self, u, y)
    }
    fn reset_covariance(&mut self, p: f64) -> Result<(), Error> {
        DeadTimeBank::reset_covariance(self, p)
    }
    fn set_prior(&mut self, a: &[f64], b: &[f64], d: &[f64]) -> Result<(), Error> {
        DeadTimeBank::set_prior(self, a, b, d)
    }
    fn save_state(&self, out: &mut Vec<f64>) {
        DeadTimeBank::save_state(self, out)
    }
    fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        DeadTimeBank::load_state(self, words)
    }
    fn current(&self) -> &FhIdentifier {
        self.chosen()
    }
}
