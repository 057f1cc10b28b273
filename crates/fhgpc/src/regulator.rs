//! The predictive regulator: the reference filter, the optional dither, and
//! the constrained GPC on `Δv` (4.59–4.66) over the model in use.

use gpc_toeplitz::{
    Error as GpcError, Gpc, GpcSettings, Horizons, Limits, ModelDims, MoveOutcome, Past,
    QpSettings, Reference, ReferenceFilter,
};

use std::time::Instant;

use crate::config::refused;
use crate::model::Model;
use crate::persist::Words;
use crate::signals::Signals;
use crate::{Config, ConfigError, LoadError, Tuning};

/// The weight on `Δv²` that weighs the actuator's move by `lambda_u`
/// (`Tuning::actuator_move_penalty`), for a map of signed slope `slope`
/// for the move from `u(k−1)` (the controller passes the secant over the
/// actuator's reach in one sample) and mean slope `mean_slope` over the
/// reachable range:
///
/// ```text
/// λ_v = λ_u / max(|f'|, 0.01 |mean slope|)²,   so λ_v Δv² ≈ λ_u Δu² (Δv ≈ f' Δu)
/// ```
///
/// `Some(λ_v)` when it differs from the weight in use `current` by more than
/// 2 % of it (the per-sample path is then a comparison, and a new weight a
/// refactoring of the Hessian); `None` to keep `current`, also when the
/// slopes give no weight (not finite, a flat range).
///
/// ```
/// // f(u) = u² at u = 0.5 (slope 1), mean slope 1 over [0, 1]: λ_v = λ_u.
/// assert_eq!(fhgpc::actuator_move_weight(0.1, 1.0, 1.0, 0.4), Some(0.1));
/// // Twice as steep: a quarter of the weight; within 2 % of it: no change.
/// assert_eq!(fhgpc::actuator_move_weight(0.1, 2.0, 1.0, 0.4), Some(0.025));
/// assert_eq!(fhgpc::actuator_move_weight(0.1, 2.0, 1.0, 0.0251), None);
/// ```
pub fn actuator_move_weight(
    lambda_u: f64,
    slope: f64,
    mean_slope: f64,
    current: f64,
) -> Option<f64> {
    let floor = SLOPE_FLOOR_REL * mean_slope.abs();
    if !(slope.is_finite() && floor.is_finite() && floor > 0.0) {
        return None;
    }
    let s = slope.abs().max(floor);
    let lambda_v = lambda_u / (s * s);
    (lambda_v.is_finite()
        && lambda_v >= 0.0
        && (lambda_v - current).abs() > LAMBDA_REL_TOL * current)
        .then_some(lambda_v)
}

/// The GPC, its reference filter and the past it predicts from.
#[derive(Debug, Clone)]
pub(crate) struct Regulator {
    gpc: Gpc,
    filter: ReferenceFilter,
    hp: usize,
    dither_amplitude: f64,
    /// Samples the loop has been settled, the dither's clock.
    settled_for: u64,
    dv_past: Vec<f64>,
    y_past: Vec<f64>,
    /// `λ` on `Δu²` when `Tuning::actuator_move_penalty` is set (the GPC's
    /// own weight then follows the slope, [`Regulator::weigh_actuator_move`]).
    lambda_u: Option<f64>,
    /// The configured weight and the loop monitor's factor on it: the GPC
    /// uses `detune · λ` (or `detune · λ_u / f̂'²`).
    lambda: f64,
    detune: f64,
}

/// Relative change of `λ_v` below which the GPC keeps its weight: each new
/// weight refactors the Hessian, and 2 % of the weight moves the plan by
/// less than the identification error of the slope it comes from.
const LAMBDA_REL_TOL: f64 = 0.02;

/// Floor of `|f̂'|`, relative to the mean slope of the reachable range: a
/// flat stretch of the model would otherwise freeze the move (`λ_v → ∞`).
const SLOPE_FLOOR_REL: f64 = 0.01;

impl Regulator {
    pub(crate) fn new(cfg: &Config, tuning: &Tuning, model: &Model) -> Result<Self, ConfigError> {
        let lambda = if cfg.lambda < 1e-300 { 0.0 } else { cfg.lambda };
        let gpc_settings = GpcSettings {
            lambda,
            // The quadratic part keeps the QP well conditioned; the linear
            // (exact) penalty makes the limit hold whenever it can.
            slack_linear: tuning.output_penalty,
            qp: QpSettings {
                max_iter: tuning.qp_max_iter,
                ..QpSettings::default()
            },
            ..GpcSettings::default()
        };
        let dims = ModelDims {
            na: cfg.na,
            nb: cfg.nb,
            nd_max: cfg.nd_max.max(cfg.nd),
        };
        let mut gpc = Gpc::new(
            dims,
            Horizons::after_dead_time(cfg.hp, cfg.hc),
            gpc_settings,
        )
        .map_err(refused("hp", "consistent with hc and the model"))?;
        gpc.update_model_and_dead_time(&model.a, &model.b, model.nd)
            .map_err(refused("prior_time_constant", "a valid prior"))?;
        let filter = ReferenceFilter::new(cfg.ref_filter_pole, 0.0)
            .map_err(refused("ref_filter_pole", "in [0, 1)"))?;
        Ok(Regulator {
            gpc,
            filter,
            hp: cfg.hp,
            dither_amplitude: tuning.dither_amplitude,
            settled_for: 0,
            dv_past: dense_kernels::try_filled(dims.n_dv_past(), 0.0)?,
            y_past: dense_kernels::try_filled(dims.n_y_past(), 0.0)?,
            lambda_u: tuning.actuator_move_penalty.then_some(lambda),
            lambda,
            detune: 1.0,
        })
    }

    /// Predictions from the model in use.
    pub(crate) fn set_model(&mut self, m: &Model) -> Result<(), GpcError> {
        self.gpc
            .update_model_and_dead_time(&m.a, &m.b, m.nd)
            .map(|_| ())
    }

    /// The filtered set point `w` and the reference the GPC tracks, `w`
    /// plus the optional exciting dither: while the loop is settled (the
    /// excitation test fails), `w ± dither_amplitude`, a square wave whose
    /// half period `2·(nd + hp)` lets each half show through the dead time
    /// and the window. Off (0) by default.
    pub(crate) fn reference(&mut self, setpoint: f64, excited: bool, nd: usize) -> (f64, f64) {
        let w = self.filter.step(setpoint).unwrap_or(setpoint);
        self.settled_for = if excited { 0 } else { self.settled_for + 1 };
        let half = 2 * (nd + self.hp) as u64;
        let dither = if self.dither_amplitude > 0.0 && self.settled_for > half {
            if (self.settled_for / half) % 2 == 0 {
                self.dither_amplitude
            } else {
                -self.dither_amplitude
            }
        } else {
            0.0
        };
        (w, w + dither)
    }

    /// With `Tuning::actuator_move_penalty`, the GPC's weight for the move
    /// from `u(k−1)`, by [`actuator_move_weight`]; without it nothing
    /// changes.
    pub(crate) fn weigh_actuator_move(&mut self, slope: f64, mean_slope: f64) {
        let Some(lambda_u) = self.lambda_u else {
            return;
        };
        let current = self.gpc.settings().lambda;
        let lambda_u = self.detune * lambda_u;
        if let Some(lambda_v) = actuator_move_weight(lambda_u, slope, mean_slope, current) {
            // Finite and >= 0 by construction; a refusal keeps the weight in use.
            let _ = self.gpc.set_lambda(lambda_v);
        }
    }

    /// Outside AUTO the filter follows the plant (bumpless return).
    pub(crate) fn track(&mut self, y: f64) {
        let _ = self.filter.reset(y);
    }

    /// The constrained move for the reference `w_gpc` under `limits`, from
    /// the past in `signals` (its newest `y` is `y(k)`).
    pub(crate) fn constrained_move(
        &mut self,
        signals: &Signals,
        w_gpc: f64,
        limits: &Limits,
    ) -> Result<MoveOutcome, GpcError> {
        // Δv(k−1−i) = v(k−1−i) − v(k−2−i): the newest values in two slice
        // copies, then the differences in place (ascending, so v(i+1) is
        // read before it is overwritten).
        signals.v.newest_into(&mut self.dv_past);
        let n = self.dv_past.len();
        for i in 1..n {
            self.dv_past[i - 1] -= self.dv_past[i];
        }
        if let Some(last) = self.dv_past.last_mut() {
            *last -= signals.v.get(n);
        }
        signals.y.newest_into(&mut self.y_past);
        let past = Past {
            dv: &self.dv_past,
            y: &self.y_past,
            v: signals.v.get(0),
        };
        self.gpc
            .constrained_move(&past, Reference::Constant(w_gpc), limits)
    }

    /// The loop monitor's detuning: the move penalty becomes `factor`
    /// times the configured one. With the penalty on the actuator the next
    /// [`Regulator::weigh_actuator_move`] applies it (a factor beyond its
    /// 2 % tolerance always moves the weight).
    pub(crate) fn detune(&mut self, factor: f64) -> Result<(), GpcError> {
        self.detune = factor;
        if self.lambda_u.is_some() {
            return Ok(());
        }
        self.gpc.set_lambda(factor * self.lambda).map(|_| ())
    }

    /// This sample's deadline for the GPC's QP.
    pub(crate) fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.gpc.set_deadline(deadline);
    }

    pub(crate) fn gpc(&self) -> &Gpc {
        &self.gpc
    }

    /// The filter, the settling count, the GPC's weight in use and the
    /// monitor's detuning (both change while the model stays: the weight
    /// follows the actuator's slope within a tolerance), and the GPC's
    /// plan, row blocks and warm start (format 7), so that a restored
    /// controller moves bit for bit as the saved one.
    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        self.save_reference(w);
        w.extend([self.gpc.settings().lambda, self.detune]);
        self.gpc.save_moves(w);
    }

    /// The reference filter and the settling count: what a retune carries
    /// over (its new settings give the weight, the moves start afresh).
    pub(crate) fn save_reference(&self, w: &mut impl Extend<f64>) {
        w.extend([self.filter.value()]);
        w.extend([self.settled_for as f64]);
    }

    /// Restores what [`Regulator::save_reference`] wrote.
    pub(crate) fn load_reference(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        let corrupt = |_| LoadError::Corrupt("saved learned state is invalid");
        self.filter.reset(r.finite()?).map_err(corrupt)?;
        self.settled_for = r.count(1 << 53)?;
        Ok(())
    }

    /// Restores what [`Regulator::save`] wrote, except the GPC's moves:
    /// those need the model in use set first, so the reader positioned at
    /// them is returned (`None` for a format before 7) for
    /// [`Regulator::load_moves`] once it is.
    pub(crate) fn load<'a>(&mut self, r: &mut Words<'a>) -> Result<Option<Words<'a>>, LoadError> {
        let corrupt = |_| LoadError::Corrupt("saved learned state is invalid");
        self.load_reference(r)?;
        if r.version() < 7 {
            return Ok(None);
        }
        let (lambda, detune) = (r.finite()?, r.finite()?);
        if detune <= 0.0 {
            return Err(LoadError::Corrupt("saved detuning is not positive"));
        }
        self.gpc.set_lambda(lambda).map_err(corrupt)?;
        self.detune = detune;
        let moves = r.clone();
        for _ in 0..self.gpc.saved_moves_len() {
            r.any()?;
        }
        Ok(Some(moves))
    }

    /// The GPC's plan, row blocks and warm start from the reader
    /// [`Regulator::load`] returned, after the model in use is set.
    pub(crate) fn load_moves(&mut self, mut moves: Words<'_>) -> Result<(), LoadError> {
        self.gpc
            .load_moves(moves.rest())
            .map_err(|_| LoadError::Corrupt("saved GPC moves are invalid"))
    }
}

#[cfg(test)]
mod tests {
    use crate::{Config, Controller, Tuning};

    /// With the move penalty on the actuator the GPC's weight is `λ / s²`,
    /// `s` the secant of the model in use over `u(k−1) ± du_max` within
    /// `[0, 1]`, within the 2 % it may lag; without it, the configured λ.
    #[test]
    fn the_weight_follows_the_slope_only_with_the_option() {
        let cfg = Config {
            nd: 2,
            hp: 10,
            lambda: 0.3,
            du_max: 0.1,
            ..Config::default()
        };
        for on in [false, true] {
            let tuning = Tuning {
                actuator_move_penalty: on,
                ..Tuning::default()
            };
            let mut c = Controller::with_tuning(cfg, tuning).unwrap();
            // A convex model in use, slope 0.5 at u = 0 rising to 2.5.
            let n = cfg.n_sets;
            let d: Vec<f64> = (0..n)
                .map(|j| {
                    let u = j as f64 / (n - 1) as f64;
                    u * u + 0.5 * u
                })
                .collect();
            c.models.active.d.copy_from_slice(&d);
            c.refresh_model();
            // The slope over the reach by hand: the mean, by the midpoint
            // rule, of the slope of the map in use (identification may
            // replace it), linear between its monotone consequents at the
            // cores j / (n − 1), floored at 1 % of its mean slope.
            let reach_slope = |c: &Controller, lo: f64, hi: f64| {
                let p = c.inverse.forward_model().inverted_consequents();
                let (p_lo, p_hi) = p
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                        (a.min(x), b.max(x))
                    });
                let floor = 0.01 * (p_hi - p_lo);
                let m = 4000;
                let h = (hi - lo) / m as f64;
                (0..m)
                    .map(|k| {
                        let u = lo + (k as f64 + 0.5) * h;
                        let j = ((u * (n - 1) as f64).floor() as usize).min(n - 2);
                        ((p[j + 1] - p[j]) * (n - 1) as f64).max(floor)
                    })
                    .sum::<f64>()
                    / m as f64
            };
            let (mut x, mut line) = (0.0f64, [0.0f64; 3]);
            for k in 0..300 {
                let out = c.step(if k < 150 { 0.3 } else { 0.9 }, x).unwrap();
                line.rotate_right(1);
                line[0] = out.u;
                x = 0.9 * x + 0.1 * (line[2] * line[2] + 0.5 * line[2]);
                let u_prev = c.signals.u.get(0);
                let (lo, hi) = ((u_prev - 0.1).max(0.0), (u_prev + 0.1).min(1.0));
                let slope = reach_slope(&c, lo, hi);
                let lambda = c.regulator.gpc().settings().lambda;
                if on {
                    let want = cfg.lambda / (slope * slope);
                    assert!(
                        (lambda - want).abs() <= 0.0201 * lambda,
                        "k={k}: {lambda} vs {want} (slope {slope})"
                    );
                } else {
                    assert_eq!(lambda, cfg.lambda);
                }
            }
        }
    }
}
