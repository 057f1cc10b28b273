//! Online identification (seed section 3.4–3.5): the fuzzy Hammerstein
//! identifier with a fixed or an estimated dead time, and its twin started
//! from the mirrored prior for a reverse-acting plant (supervisor rule 5).

use hammerstein_rls::{
    CovarianceBound, DeadTimeBank, DeadTimeSettings, FhIdentifier, Identifier, IdentifierSettings,
    RlsSettings, Structure, VariableForgetting,
};
use ts_fuzzy::Partition;

use crate::config::refused;
use crate::model::Prior;
use crate::persist::{refused_state, Words};
use crate::{Config, ConfigError, LoadError, Tuning};

/// One identifier: a fixed dead time, or a bank over `nd ..= nd_max`;
/// used through [`Identifier`], what both are.
#[derive(Debug, Clone)]
// Not boxed: `Box::new` cannot report a failed allocation, and the one
// estimator per controller makes the enum's size immaterial.
#[allow(clippy::large_enum_variant)]
enum Estimator {
    Fixed(FhIdentifier),
    Bank(DeadTimeBank),
}

impl Estimator {
    /// Built afresh, not cloned: a clone keeps the lengths of the
    /// identifier's workspace but not their capacity.
    fn new(
        cfg: &Config,
        partition: &Partition,
        settings: IdentifierSettings,
    ) -> Result<Self, ConfigError> {
        let partition = partition
            .try_clone()
            .map_err(refused("n_sets", "allocated"))?;
        Ok(if cfg.estimates_dead_time() {
            let dt = DeadTimeSettings {
                nd_min: cfg.nd,
                nd_max: cfg.nd_max,
                ..DeadTimeSettings::default()
            };
            Estimator::Bank(
                DeadTimeBank::new(partition, cfg.na, cfg.nb, settings, dt)
                    .map_err(refused("nd_max", "a valid dead-time range"))?,
            )
        } else {
            Estimator::Fixed(
                FhIdentifier::new(
                    partition,
                    Structure {
                        na: cfg.na,
                        nb: cfg.nb,
                        nd: cfg.nd,
                    },
                    settings,
                )
                .map_err(refused("forgetting", "accepted by the identifier"))?,
            )
        })
    }

    fn get(&self) -> &dyn Identifier {
        match self {
            Estimator::Fixed(id) => id,
            Estimator::Bank(bank) => bank,
        }
    }

    fn get_mut(&mut self) -> &mut dyn Identifier {
        match self {
            Estimator::Fixed(id) => id,
            Estimator::Bank(bank) => bank,
        }
    }

    fn with_prior(mut self, prior: &Prior, d: &[f64]) -> Result<Self, ConfigError> {
        self.get_mut()
            .set_prior(&prior.a, &prior.b, d)
            .map_err(refused("prior_time_constant", "a valid prior"))?;
        Ok(self)
    }
}

/// The identifier in use and, with the direction probe on, the one started
/// from the mirrored (decreasing) prior, swapped in when the probe finds a
/// reverse-acting plant.
#[derive(Debug, Clone)]
pub(crate) struct Identification {
    id: Estimator,
    mirrored: Option<Estimator>,
}

impl Identification {
    pub(crate) fn new(
        cfg: &Config,
        tuning: &Tuning,
        partition: &Partition,
        prior: &Prior,
    ) -> Result<Self, ConfigError> {
        let rls = RlsSettings {
            lambda: cfg.forgetting,
            p0: cfg.p0,
            covariance_bound: CovarianceBound::Diagonal {
                p_max: tuning.covariance_max.max(cfg.p0),
            },
            variable_forgetting: (tuning.forgetting_max > cfg.forgetting).then_some(
                VariableForgetting {
                    lambda_max: tuning.forgetting_max,
                    noise_std: tuning.noise_std,
                    window: tuning.accept_window as f64,
                },
            ),
        };
        let settings = IdentifierSettings {
            rls,
            ..IdentifierSettings::default()
        };
        let id = Estimator::new(cfg, partition, settings)?;
        let mirrored = if tuning.probe_amplitude > 0.0 {
            Some(Estimator::new(cfg, partition, settings)?)
        } else {
            None
        };
        let id = id.with_prior(prior, &prior.d)?;
        let mut mirror_d = dense_kernels::try_with_capacity(prior.d.len())?;
        mirror_d.extend(prior.d.iter().rev());
        let mirrored = mirrored
            .map(|m| m.with_prior(prior, &mirror_d))
            .transpose()?;
        Ok(Identification { id, mirrored })
    }

    /// The current estimate (the bank's chosen dead time).
    pub(crate) fn current(&self) -> &FhIdentifier {
        self.id.get().current()
    }

    /// Learns from `(u(k−1), y(k))`; `plant_changed` first resets the
    /// covariance to `p` (supervisor rule 4; the estimate is kept).
    pub(crate) fn learn(&mut self, u: f64, y: f64, plant_changed: bool, p: f64) {
        // Data reaching here are finite (validated by their bits); a step
        // the identifier still refuses leaves its estimate as it was, which
        // is what the supervisor then judges.
        let id = self.id.get_mut();
        if plant_changed {
            let _ = id.reset_covariance(p);
        }
        let _ = id.update(u, y);
    }

    /// Advances the regressor without learning.
    pub(crate) fn observe(&mut self, u: f64, y: f64) {
        let _ = self.id.get_mut().observe(u, y);
    }

    /// Rule 5's verdict "reverse acting": identification continues from the
    /// mirrored prior. False (nothing done) with the probe off.
    pub(crate) fn reverse(&mut self) -> bool {
        match self.mirrored.as_mut() {
            Some(m) => {
                std::mem::swap(&mut self.id, m);
                true
            }
            None => false,
        }
    }

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        // The inherent save_state, generic over the sink (the caller's
        // buffer, no allocation); the trait's takes a Vec to stay object
        // safe.
        match &self.id {
            Estimator::Fixed(id) => id.save_state(w),
            Estimator::Bank(bank) => bank.save_state(w),
        }
    }

    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        self.id
            .get_mut()
            .load_state(r.rest())
            .map_err(refused_state("saved learned state is invalid"))
    }
}

impl crate::Controller {
    /// The largest diagonal element of the identifier's covariance `P` (the
    /// chosen dead time's, when it is estimated). The covariance bound keeps
    /// it at most `max(Tuning::covariance_max, Config::p0)`: a reliability
    /// figure (no wind-up under constant data); allocates, not a per-sample
    /// call.
    pub fn covariance_peak(&self) -> f64 {
        let rls = self.identification.current().rls();
        let n = rls.len();
        let mut p = vec![0.0; n * n];
        match rls.covariance_into(&mut p) {
            Ok(()) => (0..n).map(|i| p[i * n + i]).fold(0.0, f64::max),
            Err(_) => f64::NAN,
        }
    }
}
