//! Output-error simulation of a model over the supervisor's acceptance
//! window (rule 3).
//!
//! One-step prediction cannot judge a model for a predictive controller: on
//! noisy data least squares drifts towards `Σa → 1` with a vanishing input
//! gain (`y(k) ≈ y(k−1)` predicts one step well), whose static map, at unity
//! gain, explodes. Simulated over a window, driven by the measured inputs
//! alone, such a model cannot follow the response to the input and loses.
//!
//! Every sample simulates several models (candidate and model in use, from
//! two starts) on the same data, so [`AcceptanceWindow::load`] takes the memberships
//! of the window's inputs and its outputs out of the histories once,
//! [`AcceptanceWindow::prepare`] forms a model's input part once for both
//! starts (one static value per input (3.12), `nb` products per simulated
//! sample), and [`AcceptanceWindow::sse`] runs one start's output
//! recursion (`na` products per simulated sample).

use ts_fuzzy::{Membership, Partition};

use crate::ring::Ring;

/// Where a simulation over the window starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum SimulationStart {
    /// From the measured outputs before the window.
    Measured,
    /// At rest: the model's own static output for the inputs before the
    /// window.
    Steady,
}

/// Models prepared at once ([`AcceptanceWindow::prepare`]'s `slot`): the
/// candidate and the model in use.
pub(crate) const SLOTS: usize = 2;

/// The measured data of the last `len` samples, as the simulations read
/// them; all buffers sized at construction.
#[derive(Debug, Clone)]
pub(crate) struct AcceptanceWindow {
    len: usize,
    /// `μ(u(k−1−m))`.
    mu: Vec<Membership>,
    /// `y(k−1−m)`.
    y: Vec<f64>,
    /// The static map of the model being prepared at the inputs of `mu`.
    f: Vec<f64>,
    /// Per slot, the input part `Σⱼ bⱼ f(u(t−nd−j))` of each simulated
    /// sample of the window, and the static outputs before it (the
    /// `Steady` start).
    input_part: [Vec<f64>; SLOTS],
    at_rest: [Vec<f64>; SLOTS],
    /// The simulated output: `na` values before the window, then `ŷ(t)`.
    y_sim: Vec<f64>,
}

impl AcceptanceWindow {
    /// For windows of `len` samples and models with up to `na` output and
    /// `nb` input taps and a dead time up to `nd_max`.
    pub(crate) fn new(
        len: usize,
        na: usize,
        nb: usize,
        nd_max: usize,
    ) -> Result<Self, dense_kernels::AllocError> {
        let inputs = len + nd_max + nb.max(na + 1);
        Ok(AcceptanceWindow {
            len,
            mu: dense_kernels::try_filled(
                inputs,
                Membership {
                    index: 0,
                    weights: [1.0, 0.0],
                },
            )?,
            y: dense_kernels::try_filled(len + na, 0.0)?,
            f: dense_kernels::try_filled(inputs, 0.0)?,
            input_part: [
                dense_kernels::try_filled(len, 0.0)?,
                dense_kernels::try_filled(len, 0.0)?,
            ],
            at_rest: [
                dense_kernels::try_filled(na, 0.0)?,
                dense_kernels::try_filled(na, 0.0)?,
            ],
            y_sim: dense_kernels::try_filled(na + len, 0.0)?,
        })
    }

    /// Reads the window from `u_hist(0) = u(k−1)` and `y_hist(0) = y(k−1)`.
    pub(crate) fn load(&mut self, partition: &Partition, u_hist: &Ring, y_hist: &Ring) {
        for (m, mu) in self.mu.iter_mut().enumerate() {
            *mu = partition.membership(u_hist.get(m));
        }
        for (i, y) in self.y.iter_mut().enumerate() {
            *y = y_hist.get(i);
        }
    }

    /// The input part of the model with input taps `b`, static map `d` and
    /// dead time `nd` and `na` output taps into `slot`, for
    /// [`AcceptanceWindow::sse`] from either start: per window sample
    /// `t = k − len + 1 + s`, `Σⱼ bⱼ f(u(t−nd−j))` (3.13) with `f` the
    /// static map (3.12), and `f(u(t₀ − 2 − q − nd))`, `q < na`, before the
    /// window (`t₀ = k − len + 1`).
    pub(crate) fn prepare(&mut self, slot: usize, b: &[f64], d: &[f64], nd: usize, na: usize) {
        let w = self.len;
        let used = (w + nd + b.len().max(na + 1)).min(self.f.len());
        for (f, mu) in self.f[..used].iter_mut().zip(&self.mu) {
            *f = mu.weights[0] * d[mu.index] + mu.weights[1] * d[mu.index + 1];
        }
        // f[m] = f(u(k−1−m))
        let f = &self.f[..used];
        for (s, part) in self.input_part[slot].iter_mut().enumerate() {
            let lag = w - 1 - s;
            let mut br = 0.0;
            for (j, bj) in b.iter().enumerate() {
                br += bj * f[lag + nd + j];
            }
            *part = br;
        }
        for (q, rest) in self.at_rest[slot][..na].iter_mut().enumerate() {
            *rest = f[w + q + nd];
        }
    }

    /// Output-error sum of squares over the window ending with
    /// `y_now = y(k)` of the model prepared in `slot` with output taps `a`:
    /// `ŷ(t) = Σᵢ aᵢ ŷ(t−i) + Σⱼ bⱼ f(u(t−nd−j))` (3.13) for the `len`
    /// samples `t = k − len + 1 … k`, with `ŷ` before the window taken as
    /// [`SimulationStart`] says, against the measured `y(t)`.
    pub(crate) fn sse(
        &mut self,
        slot: usize,
        a: &[f64],
        y_now: f64,
        start: SimulationStart,
    ) -> f64 {
        let w = self.len;
        // y_sim[na + s] = ŷ(t), t = k − w + 1 + s; before the window
        // y_sim[na − 1 − q] = y(t₀ − 1 − q), measured or at rest.
        let na = a.len();
        let y_sim = &mut self.y_sim[..na + w];
        for q in 0..na {
            y_sim[na - 1 - q] = match start {
                SimulationStart::Measured => self.y[w - 1 + q],
                SimulationStart::Steady => self.at_rest[slot][q],
            };
        }
        let input_part = &self.input_part[slot][..w];
        let mut sse = 0.0;
        for s in 0..w {
            let lag = w - 1 - s;
            let mut ar = 0.0;
            for (i, ai) in a.iter().enumerate() {
                ar += ai * y_sim[na + s - 1 - i];
            }
            let y_hat = ar + input_part[s];
            y_sim[na + s] = y_hat;
            let y = if s + 1 == w { y_now } else { self.y[lag - 1] };
            sse += (y - y_hat) * (y - y_hat);
        }
        sse
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against a plain simulation over absolute time, from both starts.
    #[test]
    fn sse_is_the_output_error_over_the_window() {
        let partition = Partition::uniform(0.0, 1.0, 6).unwrap();
        let d = [0.0, 0.3, 0.5, 0.6, 0.8, 1.1];
        let f = |u: f64| {
            let m = partition.membership(u);
            m.weights[0] * d[m.index] + m.weights[1] * d[m.index + 1]
        };
        // Data: any inputs and outputs (here a second-order plant the model
        // does not match, plus a deterministic wobble).
        let n = 120;
        let u: Vec<f64> = (0..n).map(|t| ((t * 37) % 11) as f64 / 10.0).collect();
        let mut y = vec![0.0; n];
        for t in 2..n {
            y[t] = 1.2 * y[t - 1] - 0.3 * y[t - 2]
                + 0.1 * (u[t - 2] * u[t - 2])
                + 0.01 * (t as f64).sin();
        }
        let (a, b, nd) = ([0.7, 0.1], [0.15, 0.05], 1);
        let (len, k) = (40, n - 1);
        let (mut u_hist, mut y_hist) = (Ring::new(60, 0.0).unwrap(), Ring::new(60, 0.0).unwrap());
        for t in 0..k {
            u_hist.push(u[t]);
            y_hist.push(y[t]);
        }
        let mut window = AcceptanceWindow::new(len, a.len(), b.len(), 3).unwrap();
        window.load(&partition, &u_hist, &y_hist);
        window.prepare(1, &b, &d, nd, a.len());
        for start in [SimulationStart::Measured, SimulationStart::Steady] {
            let got = window.sse(1, &a, y[k], start);
            // Independent: ŷ(t) = a1 Y(t−1) + a2 Y(t−2) + b0 f(u(t−2)) +
            // b1 f(u(t−3)), Y = simulated inside the window; before it the
            // measurement, or the static output f(u(τ − nd − 1)).
            let first = k + 1 - len;
            let mut yy = y.clone();
            if start == SimulationStart::Steady {
                for tau in first - 2..first {
                    yy[tau] = f(u[tau - nd - 1]);
                }
            }
            let mut want = 0.0;
            for t in first..=k {
                let y_hat = a[0] * yy[t - 1]
                    + a[1] * yy[t - 2]
                    + b[0] * f(u[t - 1 - nd])
                    + b[1] * f(u[t - 2 - nd]);
                want += (y[t] - y_hat).powi(2);
                yy[t] = y_hat;
            }
            assert!(
                (got - want).abs() <= 1e-12 * want.max(1.0),
                "{start:?}: {got} vs {want}"
            );
            assert!(want > 1e-3, "the check must not be trivially zero");
        }
    }
}
