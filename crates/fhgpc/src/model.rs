//! The identified model the controller uses, the one it replaced, and the
//! start-up prior; one-step predictions from them (3.12, 3.13).

use dense_kernels::AllocError;
use ts_fuzzy::{Membership, Partition};

use crate::ring::Ring;
use crate::{Config, Tuning};

/// One identified model: `a`, `b` at unity gain, the consequents `d` and
/// the dead time.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Model {
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) d: Vec<f64>,
    pub(crate) nd: usize,
}

impl Model {
    /// Copies without allocating (a derived `clone_from` would allocate).
    pub(crate) fn assign(&mut self, other: &Model) {
        self.copy_from(&other.a, &other.b, &other.d, other.nd);
    }

    pub(crate) fn copy_from(&mut self, a: &[f64], b: &[f64], d: &[f64], nd: usize) {
        self.a.copy_from_slice(a);
        self.b.copy_from_slice(b);
        self.d.copy_from_slice(d);
        self.nd = nd;
    }

    /// `ŷ(k)` from the memberships `mu_hist(0) = μ(u(k−1))` and
    /// `y_hist(0) = y(k−1)`.
    pub(crate) fn predict(&self, mu_hist: &Ring<Membership>, y_hist: &Ring) -> f64 {
        predict(&self.a, &self.b, &self.d, self.nd, mu_hist, y_hist)
    }

    /// `ŷ(k+1|k)` once `y(k)` is in `y_hist` and `u(k) = u_now` is decided
    /// (but not yet in `mu_hist`).
    pub(crate) fn predict_ahead(
        &self,
        partition: &Partition,
        mu_hist: &Ring<Membership>,
        y_hist: &Ring,
        u_now: f64,
    ) -> f64 {
        let mu = |m: usize| {
            if m == 0 {
                partition.membership(u_now)
            } else {
                mu_hist.get(m - 1)
            }
        };
        predict_with(&self.a, &self.b, &self.d, self.nd, mu, |i| y_hist.get(i))
    }

    /// The sign of the static gain, `+1` or `−1` (of `f(u_max) − f(u_min)`).
    pub(crate) fn gain_sign(&self) -> f64 {
        let d = &self.d;
        if d[d.len() - 1] >= d[0] {
            1.0
        } else {
            -1.0
        }
    }
}

/// The model in use and the one it replaced (the fallback model).
#[derive(Debug, Clone)]
pub(crate) struct Models {
    pub(crate) active: Model,
    pub(crate) previous: Model,
}

impl Models {
    /// Both the prior.
    pub(crate) fn new(prior: &Prior, nd: usize) -> Result<Self, AllocError> {
        let model = || -> Result<Model, AllocError> {
            Ok(Model {
                a: dense_kernels::try_copy(&prior.a)?,
                b: dense_kernels::try_copy(&prior.b)?,
                d: dense_kernels::try_copy(&prior.d)?,
                nd,
            })
        };
        Ok(Models {
            active: model()?,
            previous: model()?,
        })
    }

    /// The candidate replaces the model in use, which becomes the fallback.
    pub(crate) fn replace(&mut self, a: &[f64], b: &[f64], d: &[f64], nd: usize) {
        self.previous.assign(&self.active);
        self.active.copy_from(a, b, d, nd);
    }

    /// Back to the fallback model.
    pub(crate) fn revert(&mut self) {
        self.active.assign(&self.previous);
    }
}

/// The documented start-up prior: a first-order lag with the time constant
/// `prior_time_constant`, unity gain on the first input tap, and the static
/// map `f(u) = u` (a ramp over the actuator range): safe from the first
/// sample, since it has the right sign for any increasing plant, and
/// forgotten as data arrive.
pub(crate) struct Prior {
    pub(crate) a: Vec<f64>,
    pub(crate) b: Vec<f64>,
    pub(crate) d: Vec<f64>,
}

impl Prior {
    pub(crate) fn new(
        cfg: &Config,
        tuning: &Tuning,
        partition: &Partition,
    ) -> Result<Self, AllocError> {
        let pole = (-cfg.sample_time / tuning.prior_time_constant).exp();
        let mut a = dense_kernels::try_filled(cfg.na, 0.0)?;
        a[0] = pole;
        let mut b = dense_kernels::try_filled(cfg.nb, 0.0)?;
        b[0] = 1.0 - pole;
        Ok(Prior {
            a,
            b,
            d: dense_kernels::try_copy(partition.cores())?,
        })
    }
}

/// `ŷ(k)` of the model `(a, b, d, nd)` from `u_hist(0) = u(k−1)` and
/// `y_hist(0) = y(k−1)`.
pub(crate) fn predict(
    a: &[f64],
    b: &[f64],
    d: &[f64],
    nd: usize,
    mu_hist: &Ring<Membership>,
    y_hist: &Ring,
) -> f64 {
    predict_with(a, b, d, nd, |m| mu_hist.get(m), |i| y_hist.get(i))
}

/// `ŷ(t) = Σᵢ aᵢ y(t−i) + Σⱼ bⱼ f(u(t−nd−j))`, `f(u) = Σ d_s μ_s(u)` (3.12,
/// 3.13), with `y_lag(i) = y(t−1−i)` and `mu_lag(m) = μ(u(t−1−m))`.
fn predict_with(
    a: &[f64],
    b: &[f64],
    d: &[f64],
    nd: usize,
    mu_lag: impl Fn(usize) -> Membership,
    y_lag: impl Fn(usize) -> f64,
) -> f64 {
    let ar: f64 = a.iter().enumerate().map(|(i, a)| a * y_lag(i)).sum();
    let br: f64 = b
        .iter()
        .enumerate()
        .map(|(j, b)| {
            let m = mu_lag(nd + j);
            b * (m.weights[0] * d[m.index] + m.weights[1] * d[m.index + 1])
        })
        .sum();
    ar + br
}
