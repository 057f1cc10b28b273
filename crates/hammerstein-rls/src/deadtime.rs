//! Dead-time estimation by a bank of identifiers (the seed assumes `nd`
//! known; this estimates it).
//!
//! One [`FhIdentifier`] per candidate `nd ∈ [nd_min, nd_max]` runs on the same
//! data. Each is scored by the exponentially weighted mean square of the
//! a-priori error of its unconstrained gFH estimate (3.21),
//! `e_nd(k) = y(k) − φ_ndᵀ(k) θ̂_nd(k−1)`: `J_nd(k) = S_nd(k) / W(k)` with
//! `S_nd(k) = ρ S_nd(k−1) + e_nd(k)²`, `W(k) = ρ W(k−1) + 1`,
//! `ρ = 1 − 1/window` (the normalisation by `W` makes early scores true
//! averages instead of being biased toward their zero start).
//!
//! The gFH error needs no projection, so only the candidates the choice
//! reads are projected onto the FH structure (3.24–3.29) in a sample: the
//! chosen one, the pending target and the candidate the choice read from
//! the previous scores, plus any other candidate the choice reads in this
//! sample (the projection is about two thirds of an identifier update's
//! instructions). Their information matrices `W = P⁻¹`, the projection's
//! metric, are likewise propagated only while they are read; a candidate
//! read again has its `W` rebuilt from the U-D factors
//! (`W = U⁻ᵀ D⁻¹ U⁻¹`), which agrees with the propagated one to rounding
//! (the propagation was ~0.5k instructions of each candidate's update).
//! The scores compare the candidates on
//! equal terms: the gFH model of every candidate holds its FH model
//! (`θ_{j,s} = b_j d_s`, 3.17), so for the true dead time (and, with
//! `nb ≥ 2`, for `nd − 1` with `b_1 = 0`) its estimate converges to the same
//! rank-one θ whose projection is the identity, while a candidate whose
//! regressor misses the delayed input cannot explain the data with the
//! extra freedom either.
//!
//! With `nb ≥ 2` the candidate `nd − 1` reproduces a plant of dead time `nd`
//! exactly (with `b_1 = 0`), so the scores of neighbouring candidates tie;
//! the dead time is the *largest* delay that explains the data. A candidate
//! is acceptable when `J_nd ≤ J_min / hysteresis`: with `w = window`, an
//! exponentially weighted mean of `n_eff = (1 + ρ)/(1 − ρ) = 2w − 1`
//! squared white errors has relative deviation `√(2 / n_eff)` (0.07 at the
//! default), so the default 0.7 (`ln(1/0.7) = 0.36`) is about five such
//! deviations of one score, or three after the minimum of the bank's
//! scores is drawn down by its own noise: a candidate within it is not
//! told apart from the minimum even by white errors, and closed-loop
//! errors, coloured, have fewer effective samples still. So a choice once
//! made stands while it is acceptable: when the input stops exciting
//! the plant (u held at a set point or at a bound) every candidate's error
//! falls to the noise floor and the data no longer tell the candidates
//! apart. When the choice is not acceptable (and at the first choice) the
//! target is the largest acceptable candidate among the structural ties of
//! the minimum `m`, `[m, m + nb − 1]` (the candidates that reproduce a
//! plant exactly are `nd − j` with `b_1 … b_j = 0`, `j ≤ nb − 1`); with
//! `nb = 1` there is no tie and the target is the minimum. The target is
//! moved up by the number of its leading input coefficients
//! that are negligible (`|b_j| ≤ lead_tolerance · max |b|`): while the
//! nonlinearity is not yet fitted, the extra freedom of `nd − 1` can lower
//! its error below that of `nd` by more than the hysteresis. The choice
//! moves to a new target only after that target has persisted for
//! `confirm` consecutive samples, so that neither candidates of nearly
//! equal error nor a short burst of error (a step into a fuzzy set not yet
//! learned) make it chatter.

use ts_fuzzy::Partition;

use crate::identifier::check_sample;
use crate::identifier::{FhIdentifier, IdentifierSettings, Structure, UpdateReport};
use crate::rls::Prepared;
use crate::Error;

/// Settings of [`DeadTimeBank`].
///
/// ```
/// use hammerstein_rls::DeadTimeSettings;
/// let s = DeadTimeSettings { nd_min: 0, nd_max: 30, ..DeadTimeSettings::default() };
/// assert!(s.validate().is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadTimeSettings {
    /// Smallest candidate dead time (samples). Default 0.
    pub nd_min: usize,
    /// Largest candidate dead time (samples, ≥ `nd_min`). Default 15.
    pub nd_max: usize,
    /// Length (samples, ≥ 1) of the error average. Default 200.
    pub window: f64,
    /// A candidate is acceptable when `J_nd ≤ J_min / hysteresis`, in (0, 1]. Default 0.7.
    pub hysteresis: f64,
    /// Leading `b_j` with `|b_j| ≤ lead_tolerance · max |b|` count as dead
    /// time, in [0, 1). Default 0.05.
    pub lead_tolerance: f64,
    /// Consecutive samples a new target must persist before it is chosen. Default 50.
    pub confirm: usize,
    /// Samples (after every candidate regresses) before the first choice. Default 200.
    pub warmup: usize,
}

impl Default for DeadTimeSettings {
    fn default() -> Self {
        DeadTimeSettings {
            nd_min: 0,
            nd_max: 15,
            window: 200.0,
            hysteresis: 0.7,
            lead_tolerance: 0.05,
            confirm: 50,
            warmup: 200,
        }
    }
}

impl DeadTimeSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        if self.nd_min > self.nd_max {
            return Err(Error::EmptyDeadTimeRange {
                nd_min: self.nd_min,
                nd_max: self.nd_max,
            });
        }
        if !(self.window >= 1.0 && self.window.is_finite()) {
            return Err(Error::InvalidSetting { name: "window" });
        }
        if !(self.hysteresis > 0.0 && self.hysteresis <= 1.0) {
            return Err(Error::InvalidSetting { name: "hysteresis" });
        }
        if !(0.0..1.0).contains(&self.lead_tolerance) {
            return Err(Error::InvalidSetting {
                name: "lead_tolerance",
            });
        }
        Ok(())
    }
}

/// What one [`DeadTimeBank::update`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BankReport {
    /// The chosen dead time after this update.
    pub nd: usize,
    /// Whether the choice changed in this update.
    pub switched: bool,
    /// The report of the chosen identifier.
    pub chosen: UpdateReport,
}

/// A bank of identifiers over a range of dead times with a hysteretic choice.
/// Allocates only in [`DeadTimeBank::new`].
///
/// ```
/// use hammerstein_rls::{DeadTimeBank, DeadTimeSettings, IdentifierSettings};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let dt = DeadTimeSettings { nd_min: 0, nd_max: 4, ..Default::default() };
/// let mut bank = DeadTimeBank::new(p, 1, 1, IdentifierSettings::default(), dt).unwrap();
/// // y(k+1) = 0.7 y(k) + 0.3 u(k−3)², i.e. y(k) depends on u(k−nd−1) with nd = 3.
/// let mut u_hist = [0.0f64; 3];
/// let mut y = 0.0;
/// for k in 0..1500 {
///     bank.update(u_hist[0], y).unwrap();
///     let u = ((k * 7919) % 13) as f64 / 12.0;
///     y = 0.7 * y + 0.3 * u_hist[2] * u_hist[2];
///     u_hist = [u, u_hist[0], u_hist[1]];
/// }
/// assert_eq!(bank.nd(), 3);
/// ```
#[derive(Debug, Clone)]
pub struct DeadTimeBank {
    settings: DeadTimeSettings,
    ids: Vec<FhIdentifier>,
    sums: Vec<f64>,
    weight: f64,
    cost: Vec<f64>,
    reports: Vec<UpdateReport>,
    /// Workspace: the checked step of every candidate.
    steps: Vec<Option<Prepared>>,
    /// Workspace: whether a candidate's FH model is that of this sample's step.
    fitted: Vec<bool>,
    chosen: usize,
    /// The pending target and for how many consecutive samples it has held.
    pending: (usize, usize),
    scored: usize,
}

impl DeadTimeBank {
    /// One identifier of orders `na`, `nb` per candidate dead time.
    pub fn new(
        partition: Partition,
        na: usize,
        nb: usize,
        settings: IdentifierSettings,
        dead_time: DeadTimeSettings,
    ) -> Result<Self, Error> {
        dead_time.validate()?;
        let mut ids = dense_kernels::try_with_capacity(
            (dead_time.nd_max - dead_time.nd_min).saturating_add(1),
        )?;
        for nd in dead_time.nd_min..=dead_time.nd_max {
            let structure = Structure { na, nb, nd };
            ids.push(FhIdentifier::new(
                partition.try_clone()?,
                structure,
                settings,
            )?);
        }
        let count = ids.len();
        Ok(DeadTimeBank {
            settings: dead_time,
            ids,
            sums: dense_kernels::try_filled(count, 0.0)?,
            weight: 0.0,
            cost: dense_kernels::try_filled(count, 0.0)?,
            reports: dense_kernels::try_filled(count, UpdateReport::WAITING)?,
            steps: dense_kernels::try_filled(count, None)?,
            fitted: dense_kernels::try_filled(count, false)?,
            chosen: 0,
            pending: (0, 0),
            scored: 0,
        })
    }

    /// Updates every candidate with `u = u(k−1)`, `y = y(k)` and revises the
    /// choice. NaN/inf, or a sample on which any candidate's RLS step would
    /// overflow, is rejected before any candidate is touched. Allocates nothing.
    pub fn update(&mut self, u: f64, y: f64) -> Result<BankReport, Error> {
        check_sample(u, y)?;
        // All or nothing: every candidate's step is checked before any is taken.
        for (id, step) in self.ids.iter_mut().zip(self.steps.iter_mut()) {
            *step = id.prepare(u, y)?;
        }
        let rho = 1.0 - 1.0 / self.settings.window;
        let mut all_scored = true;
        // What the choice below will read, from the persisted state alone (a
        // restored bank projects the same candidates).
        let acceptable = if self.scored >= self.settings.warmup {
            self.acceptable(true)
        } else {
            self.chosen
        };
        for (i, (id, step)) in self.ids.iter_mut().zip(&self.steps).enumerate() {
            let model = i == self.chosen || i == self.pending.0 || i == acceptable;
            self.reports[i] = id.commit(u, y, *step, model);
            self.fitted[i] = model;
            match step {
                Some(s) => self.sums[i] = rho * self.sums[i] + s.prior_error() * s.prior_error(),
                None => all_scored = false,
            }
        }
        let mut switched = false;
        if all_scored {
            self.weight = rho * self.weight + 1.0;
            for (c, s) in self.cost.iter_mut().zip(&self.sums) {
                *c = s / self.weight;
            }
            self.scored = self.scored.saturating_add(1);
            if self.scored >= self.settings.warmup {
                let target = self.target();
                let first = self.scored == self.settings.warmup;
                self.pending = if target == self.pending.0 {
                    (target, self.pending.1.saturating_add(1))
                } else {
                    (target, 1)
                };
                if target != self.chosen && (first || self.pending.1 >= self.settings.confirm) {
                    self.chosen = target;
                    self.fit(target);
                    switched = true;
                }
            }
        }
        Ok(BankReport {
            nd: self.nd(),
            switched,
            chosen: self.reports[self.chosen],
        })
    }

    /// The candidate the choice reads. A candidate is acceptable when
    /// `J ≤ J_min / hysteresis`: its error is not distinguishable from the
    /// minimum's. Once a choice is made it stands while it is acceptable
    /// (data that do not tell the candidates apart do not move it);
    /// otherwise, and for the first choice, the largest acceptable
    /// candidate in `[m, m + nb − 1]`, `m` the minimum's: the candidates
    /// that reproduce a plant of dead time `nd` exactly are `nd − j` with
    /// `b_1 … b_j = 0`, `j ≤ nb − 1`, so the true dead time lies in that
    /// range of any of them; beyond it a tie is no structural one.
    fn acceptable(&self, decided: bool) -> usize {
        let j_min = self.cost.iter().fold(f64::INFINITY, |m, &c| m.min(c));
        let limit = j_min / self.settings.hysteresis;
        if decided && self.cost[self.chosen] <= limit {
            return self.chosen;
        }
        let m = self
            .cost
            .iter()
            .position(|&c| c == j_min)
            .unwrap_or(self.chosen);
        let nb = self.ids[m].b().len();
        (m..(m + nb).min(self.cost.len()))
            .rev()
            .find(|&i| self.cost[i] <= limit)
            .unwrap_or(m)
    }

    /// Projects candidate `i` if this sample's update left its FH model behind.
    fn fit(&mut self, i: usize) {
        if !self.fitted[i] {
            self.ids[i].fit_model_late(&mut self.reports[i]);
            self.fitted[i] = true;
        }
    }

    /// The candidate the choice reads moved past its negligible leading `b_j`.
    fn target(&mut self) -> usize {
        let t = self.acceptable(self.scored > self.settings.warmup);
        self.fit(t);
        let b = self.ids[t].b();
        let b_max = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let lead = b
            .iter()
            .take_while(|v| v.abs() <= self.settings.lead_tolerance * b_max)
            .count();
        (t + lead).min(self.cost.len() - 1)
    }

    /// [`FhIdentifier::set_prior`] for every candidate, all or nothing: on
    /// any error (also [`Error::OutOfMemory`]) no candidate has changed.
    pub fn set_prior(&mut self, a: &[f64], b: &[f64], d: &[f64]) -> Result<(), Error> {
        // The candidates differ only in the dead time, which the prior does
        // not read: prepared (checked, factored, allocated) once on the
        // first, it is installed in each without anything left to fail.
        let prior = self.ids[0].prepare_prior(a, b, d)?;
        for id in &mut self.ids {
            id.apply_prior(&prior);
        }
        Ok(())
    }

    /// [`FhIdentifier::reset_covariance`] for every candidate.
    pub fn reset_covariance(&mut self, p: f64) -> Result<(), Error> {
        for id in &mut self.ids {
            id.reset_covariance(p)?;
        }
        Ok(())
    }

    /// [`FhIdentifier::observe`] for every candidate.
    pub fn observe(&mut self, u: f64, y: f64) -> Result<(), Error> {
        check_sample(u, y)?;
        for id in &mut self.ids {
            id.observe(u, y)?;
        }
        Ok(())
    }

    /// Appends every candidate's state and the choice (see
    /// [`FhIdentifier::save_state`]).
    pub fn save_state(&self, out: &mut impl Extend<f64>) {
        for id in &self.ids {
            id.save_state(out);
        }
        out.extend(self.sums.iter().copied());
        out.extend(self.cost.iter().copied());
        out.extend([
            self.weight,
            self.chosen as f64,
            self.pending.0 as f64,
            (self.pending.1 as u64).min(1 << 52) as f64,
            (self.scored as u64).min(1 << 52) as f64,
        ]);
    }

    /// Restores what [`DeadTimeBank::save_state`] wrote. On error the bank is
    /// unchanged: every candidate's part and the choice are read and
    /// checked before anything is installed, and the staging buffers, its
    /// only allocations, are fallible ([`Error::OutOfMemory`]).
    pub fn load_state(&mut self, words: &mut dyn Iterator<Item = f64>) -> Result<(), Error> {
        let mut saved = dense_kernels::try_with_capacity(self.ids.len())?;
        for id in &self.ids {
            saved.push(id.read_state(words)?);
        }
        let want = self.sums.len() + self.cost.len() + 5;
        let got = dense_kernels::try_take(words, want)?;
        if got.len() != want || got.iter().any(|x| !x.is_finite() || *x < 0.0) {
            return Err(Error::InvalidSetting {
                name: "saved dead-time bank",
            });
        }
        let (sums, rest) = got.split_at(self.sums.len());
        let (cost, rest) = rest.split_at(self.cost.len());
        if rest[1] as usize >= self.ids.len() || rest[2] as usize >= self.ids.len() {
            return Err(Error::InvalidSetting {
                name: "saved dead-time bank (choice)",
            });
        }
        for (id, s) in self.ids.iter_mut().zip(&saved) {
            id.apply_state(s);
        }
        self.sums.copy_from_slice(sums);
        self.cost.copy_from_slice(cost);
        self.weight = rest[0];
        self.chosen = rest[1] as usize;
        self.pending = (rest[2] as usize, rest[3] as usize);
        self.scored = rest[4] as usize;
        Ok(())
    }

    /// The chosen dead time.
    pub fn nd(&self) -> usize {
        self.settings.nd_min + self.chosen
    }

    /// The identifier of the chosen dead time.
    pub fn chosen(&self) -> &FhIdentifier {
        &self.ids[self.chosen]
    }

    /// All candidates, in order of `nd` from `nd_min`. The RLS estimate of
    /// each is current; the FH model (projection, `a`, `b`, `d`) and the
    /// information matrix ([`Rls::information`](crate::Rls::information))
    /// only for the candidates the choice read (see the module documentation).
    pub fn identifiers(&self) -> &[FhIdentifier] {
        &self.ids
    }

    /// The scores `J_nd`, in order of `nd` from `nd_min`.
    pub fn costs(&self) -> &[f64] {
        &self.cost
    }
}
