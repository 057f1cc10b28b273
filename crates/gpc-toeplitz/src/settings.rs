//! Tuning of the controller and the per-sample inputs it takes.

use miqp_actuator::QpSettings;

use crate::Error;

/// Tuning of [`crate::Gpc`]; each default is given beside its field.
///
/// The cost (4.81–4.83 in the v-domain of the Hammerstein model) is
/// `J = ‖w − ŷ‖² + λ‖Δv_f‖² + ρ_q s² + ρ_l s`, `s ≥ 0` the slack of the soft
/// output limits (4.66); `s` exists only when an output limit is finite.
///
/// ```
/// use gpc_toeplitz::GpcSettings;
/// let s = GpcSettings { lambda: 0.5, ..GpcSettings::default() };
/// assert_eq!(s.slack_linear, 1e4);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpcSettings {
    /// Move weight λ on `Δv` (the seed's λ', 4.83), `≥ 0`. Default `1.0`.
    pub lambda: f64,
    /// Quadratic slack penalty ρ_q, `> 0`: keeps the QP strictly convex in
    /// the slack. The exactness comes from ρ_l; a very large ρ_q only
    /// stretches the QP's scaling (at ρ_q = 1e4 with a slack near 170 the
    /// active-set solver was seen to stop at its refactor limit, reported as
    /// `IterationLimit`). Default `1e2`.
    pub slack_quadratic: f64,
    /// Linear slack penalty ρ_l, `> 0`: with ρ_l above twice the output
    /// constraint's multiplier the soft limit is met exactly whenever the
    /// hard limits allow (an exact penalty), so the limits are violated only
    /// when there is no other choice. Large relative to the tracking cost in
    /// output units². Default `1e4`.
    pub slack_linear: f64,
    /// The QP solver's settings. Default: [`QpSettings::default`] with
    /// `max_iter = 100` (a GPC QP has at most `hc + 1` active constraints;
    /// 100 add/drop steps bound the work per sample).
    pub qp: QpSettings,
}

impl Default for GpcSettings {
    fn default() -> Self {
        GpcSettings {
            lambda: 1.0,
            slack_quadratic: 1e2,
            slack_linear: 1e4,
            qp: QpSettings {
                max_iter: 100,
                ..QpSettings::default()
            },
        }
    }
}

impl GpcSettings {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        if !self.lambda.is_finite() {
            return Err(Error::NonFinite { what: "lambda" });
        }
        if self.lambda < 0.0 {
            return Err(Error::InvalidWeight { what: "lambda < 0" });
        }
        for (v, what) in [
            (self.slack_quadratic, "slack_quadratic"),
            (self.slack_linear, "slack_linear"),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite { what });
            }
            if v <= 0.0 {
                return Err(Error::InvalidWeight { what });
            }
        }
        self.qp.validate().map_err(|_| Error::InvalidWeight {
            what: "qp settings (see QpSettings::validate)",
        })
    }
}

/// The measured past at sample `k`, newest first.
///
/// ```
/// use gpc_toeplitz::Past;
/// // na = 1, nb = 1, nd_max = 2: Δv_p has 2 entries, y_p has 2.
/// let past = Past { dv: &[0.1, 0.0], y: &[1.0, 0.9], v: 0.5 };
/// assert_eq!(past.dv.len(), 2);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Past<'a> {
    /// `Δv_p = (Δv(k−1), Δv(k−2), …)`, length `nd_max + nb − 1`.
    pub dv: &'a [f64],
    /// `y_p = (y(k), y(k−1), …, y(k−na))`, length `na + 1`.
    pub y: &'a [f64],
    /// `v(k−1)`, the last applied virtual input (for the amplitude limits,
    /// 4.62).
    pub v: f64,
}

/// Limits of one sample, in the v-domain (4.84–4.86): the controller maps
/// the actuator's `[u_min, u_max]` to `[f(u_min), f(u_max)]` and its rate
/// `du_max` through the local slope `f'(u)`. Infinite means absent.
///
/// Hard: `|Δv(k+i)| ≤ dv_max` and `v_min ≤ v(k+i) ≤ v_max` for
/// `i < hc` (4.60–4.65; `v` stays at `v(k+hc−1)` after). Soft, through one
/// slack `s ≥ 0`: `y_min − s ≤ ŷ(k+j) ≤ y_max + s` over the window (4.66).
///
/// ```
/// use gpc_toeplitz::Limits;
/// let l = Limits { v_min: 0.0, v_max: 1.0, dv_max: 0.1, ..Limits::NONE };
/// assert!(l.validate().is_ok());
/// assert!(Limits { y_min: 1.0, y_max: 0.0, ..Limits::NONE }.validate().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower amplitude limit on `v`.
    pub v_min: f64,
    /// Upper amplitude limit on `v`.
    pub v_max: f64,
    /// Rate limit on `|Δv|`, `> 0` (or `INFINITY`).
    pub dv_max: f64,
    /// Soft lower limit on the predicted output.
    pub y_min: f64,
    /// Soft upper limit on the predicted output.
    pub y_max: f64,
}

impl Limits {
    /// No limit at all.
    pub const NONE: Limits = Limits {
        v_min: f64::NEG_INFINITY,
        v_max: f64::INFINITY,
        dv_max: f64::INFINITY,
        y_min: f64::NEG_INFINITY,
        y_max: f64::INFINITY,
    };

    /// Rejects NaN, `v_min > v_max`, `y_min > y_max`, `dv_max ≤ 0`, and an
    /// amplitude or output interval that is a single infinity.
    pub fn validate(&self) -> Result<(), Error> {
        let pair = |lo: f64, hi: f64, what| {
            if lo.is_nan() || hi.is_nan() {
                Err(Error::NonFinite { what })
            } else if lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
                Err(Error::InvalidLimits { what })
            } else {
                Ok(())
            }
        };
        pair(self.v_min, self.v_max, "v_min > v_max")?;
        pair(self.y_min, self.y_max, "y_min > y_max")?;
        if self.dv_max.is_nan() {
            return Err(Error::NonFinite { what: "dv_max" });
        }
        if self.dv_max <= 0.0 {
            return Err(Error::InvalidLimits {
                what: "dv_max <= 0",
            });
        }
        Ok(())
    }

    /// Whether an output limit is finite (the QP then carries the slack).
    pub fn has_output_limits(&self) -> bool {
        self.y_min.is_finite() || self.y_max.is_finite()
    }
}

impl Default for Limits {
    /// [`Limits::NONE`].
    fn default() -> Self {
        Limits::NONE
    }
}
