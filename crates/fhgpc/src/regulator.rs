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
}

impl Regulator {
    pub(crate) fn new(cfg: &Config, tuning: &Tuning, model: &Model) -> Result<Self, ConfigError> {
        let gpc_settings = GpcSettings {
            lambda: if cfg.lambda < 1e-300 { 0.0 } else { cfg.lambda },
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
            dv_past: vec![0.0; dims.n_dv_past()],
            y_past: vec![0.0; dims.n_y_past()],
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
        for (i, dv) in self.dv_past.iter_mut().enumerate() {
            *dv = signals.v.get(i) - signals.v.get(i + 1);
        }
        for (i, y) in self.y_past.iter_mut().enumerate() {
            *y = signals.y.get(i);
        }
        let past = Past {
            dv: &self.dv_past,
            y: &self.y_past,
            v: signals.v.get(0),
        };
        self.gpc
            .constrained_move(&past, Reference::Constant(w_gpc), limits)
    }

    /// This sample's deadline for the GPC's QP.
    pub(crate) fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.gpc.set_deadline(deadline);
    }

    pub(crate) fn gpc(&self) -> &Gpc {
        &self.gpc
    }

    pub(crate) fn save(&self, w: &mut Vec<f64>) {
        w.push(self.filter.value());
        w.push(self.settled_for as f64);
    }

    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        let corrupt = |_| LoadError::Corrupt("saved learned state is invalid");
        self.filter.reset(r.finite()?).map_err(corrupt)?;
        self.settled_for = r.count(1 << 53)?;
        Ok(())
    }
}
