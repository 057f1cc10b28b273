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
//!
//! The model in use usually stays for many samples, while the window moves
//! on by one sample each: [`AcceptanceWindow::prepare_in_use`] then shifts
//! what it prepared at the last sample and forms only the newest static
//! value and input part, the same numbers (the same products of the same
//! operands) a full preparation gives.

use ts_fuzzy::Membership;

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
/// candidate (or another trial model) and the model in use.
pub(crate) const SLOTS: usize = 2;

/// The slot of the model in use ([`AcceptanceWindow::prepare_in_use`]).
pub(crate) const IN_USE: usize = 1;

/// What the slot [`IN_USE`] was prepared for: the model (bit for bit) and
/// the sample of the data.
#[derive(Debug, Clone)]
struct Prepared {
    b: Vec<f64>,
    d: Vec<f64>,
    nd: usize,
    na: usize,
    /// The sample number of [`AcceptanceWindow::load`]; `None` before any
    /// preparation.
    sample: Option<u64>,
}

/// The measured data of the last `len` samples, as the simulations read
/// them; all buffers sized at construction.
#[derive(Debug, Clone)]
pub(crate) struct AcceptanceWindow {
    len: usize,
    /// `μ(u(k−1−m))`.
    mu: Vec<Membership>,
    /// `y(k−1−m)`.
    y: Vec<f64>,
    /// The sample number the data were loaded at.
    sample: u64,
    /// Per slot, the static map of its model at the inputs of `mu`.
    f: [Vec<f64>; SLOTS],
    /// What [`IN_USE`] holds.
    in_use: Prepared,
    /// Per slot, the input part `Σⱼ bⱼ f(u(t−nd−j))` of each simulated
    /// sample of the window, and the static outputs before it (the
    /// `Steady` start).
    input_part: [Vec<f64>; SLOTS],
    at_rest: [Vec<f64>; SLOTS],
    /// The simulated output: `na` values before the window, then `ŷ(t)`.
    y_sim: Vec<f64>,
}

impl AcceptanceWindow {
    /// For windows of `len` samples and models with `na` output and `nb`
    /// input taps, `n_sets` consequents and a dead time up to `nd_max`.
    pub(crate) fn new(
        len: usize,
        na: usize,
        nb: usize,
        n_sets: usize,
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
            sample: 0,
            f: [
                dense_kernels::try_filled(inputs, 0.0)?,
                dense_kernels::try_filled(inputs, 0.0)?,
            ],
            in_use: Prepared {
                b: dense_kernels::try_filled(nb, 0.0)?,
                d: dense_kernels::try_filled(n_sets, 0.0)?,
                nd: 0,
                na: 0,
                sample: None,
            },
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

    /// Reads the window from the memberships `mu_hist(0) = μ(u(k−1))` and
    /// `y_hist(0) = y(k−1)` at sample number `sample` (one more each
    /// sample: each pushes one input).
    pub(crate) fn load(&mut self, mu_hist: &Ring<Membership>, y_hist: &Ring, sample: u64) {
        mu_hist.newest_into(&mut self.mu);
        y_hist.newest_into(&mut self.y);
        self.sample = sample;
    }

    /// The input part of the model with input taps `b`, static map `d` and
    /// dead time `nd` and `na` output taps into `slot`, for
    /// [`AcceptanceWindow::sse`] from either start: per window sample
    /// `t = k − len + 1 + s`, `Σⱼ bⱼ f(u(t−nd−j))` (3.13) with `f` the
    /// static map (3.12), and `f(u(t₀ − 2 − q − nd))`, `q < na`, before the
    /// window (`t₀ = k − len + 1`).
    pub(crate) fn prepare(&mut self, slot: usize, b: &[f64], d: &[f64], nd: usize, na: usize) {
        let used = self.used(b, nd, na);
        for (f, mu) in self.f[slot][..used].iter_mut().zip(&self.mu) {
            *f = static_value(mu, d);
        }
        let (w, f) = (self.len, &self.f[slot][..used]);
        for (s, part) in self.input_part[slot].iter_mut().enumerate() {
            *part = input_part(b, f, w - 1 - s + nd);
        }
        self.prepare_rest(slot, nd, na);
    }

    /// [`AcceptanceWindow::prepare`] of the model in use into [`IN_USE`]:
    /// when that slot holds the same model (bit for bit) prepared at the
    /// last sample, the static values and input parts move by one sample
    /// and only the newest of each is formed.
    pub(crate) fn prepare_in_use(&mut self, b: &[f64], d: &[f64], nd: usize, na: usize) {
        let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(x, y)| x.to_bits() == y.to_bits());
        let kept = &self.in_use;
        let follows = kept.sample == Some(self.sample.wrapping_sub(1))
            && (kept.nd, kept.na) == (nd, na)
            && same(&kept.b, b)
            && same(&kept.d, d);
        if follows {
            // f[m] = f(u(k−1−m)) was f[m − 1] a sample ago; the window
            // sample s is the last one's s + 1.
            let (w, used) = (self.len, self.used(b, nd, na));
            let f = &mut self.f[IN_USE][..used];
            f.copy_within(..used - 1, 1);
            f[0] = static_value(&self.mu[0], d);
            let part = &mut self.input_part[IN_USE];
            part.copy_within(1.., 0);
            part[w - 1] = input_part(b, f, nd);
            self.prepare_rest(IN_USE, nd, na);
        } else {
            self.prepare(IN_USE, b, d, nd, na);
        }
        self.keep(b, d, nd, na);
    }

    /// Slot 0's model, prepared with this sample's data, is now the model
    /// in use (`b`, `d`, `nd`, `na` are that model): its preparation
    /// becomes [`IN_USE`]'s (swapped, not copied), which the next sample
    /// moves on instead of preparing the new model afresh.
    pub(crate) fn adopt_trial(&mut self, b: &[f64], d: &[f64], nd: usize, na: usize) {
        self.f.swap(0, IN_USE);
        self.input_part.swap(0, IN_USE);
        self.at_rest.swap(0, IN_USE);
        self.keep(b, d, nd, na);
    }

    /// Records that [`IN_USE`] holds the model `b`, `d`, `nd`, `na` at this
    /// sample's data.
    fn keep(&mut self, b: &[f64], d: &[f64], nd: usize, na: usize) {
        let kept = &mut self.in_use;
        kept.b.copy_from_slice(b);
        kept.d.copy_from_slice(d);
        (kept.nd, kept.na) = (nd, na);
        kept.sample = Some(self.sample);
    }

    /// The inputs a model with dead time `nd`, `b.len()` input and `na`
    /// output taps reads: the window's, its taps' and those of the start
    /// at rest.
    fn used(&self, b: &[f64], nd: usize, na: usize) -> usize {
        (self.len + nd + b.len().max(na + 1)).min(self.mu.len())
    }

    /// The `Steady` start's static outputs from the slot's static values.
    fn prepare_rest(&mut self, slot: usize, nd: usize, na: usize) {
        let (w, f) = (self.len, &self.f[slot]);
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
        // ŷ(t) into y_sim[na + s] from the `na` values before it, newest
        // (ŷ(t − 1)) first, against the measured y(t) (y[w − 2 − s], and
        // y_now for the last).
        let mut step = |s: usize, y: f64| {
            let past = y_sim[s..s + na].iter().rev();
            let ar = a.iter().zip(past).fold(0.0, |ar, (ai, yi)| ar + ai * yi);
            let y_hat = ar + input_part[s];
            y_sim[na + s] = y_hat;
            sse += (y - y_hat) * (y - y_hat);
        };
        for (s, &y) in self.y[..w - 1].iter().rev().enumerate() {
            step(s, y);
        }
        step(w - 1, y_now);
        sse
    }
}

/// `f(u) = Σ d_s μ_s(u)` (3.12) at the memberships `mu` of `u`.
fn static_value(mu: &Membership, d: &[f64]) -> f64 {
    let pair = &d[mu.index..mu.index + 2];
    mu.weights[0] * pair[0] + mu.weights[1] * pair[1]
}

/// `Σⱼ bⱼ f[lag + j]`, from `j = 0` up.
fn input_part(b: &[f64], f: &[f64], lag: usize) -> f64 {
    let taps = &f[lag..lag + b.len()];
    b.iter().zip(taps).fold(0.0, |br, (bj, fj)| br + bj * fj)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ts_fuzzy::Partition;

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
        let (mut mu_hist, mut y_hist) = (
            Ring::new(60, partition.membership(0.0)).unwrap(),
            Ring::new(60, 0.0).unwrap(),
        );
        for t in 0..k {
            mu_hist.push(partition.membership(u[t]));
            y_hist.push(y[t]);
        }
        let mut window = AcceptanceWindow::new(len, a.len(), b.len(), d.len(), 3).unwrap();
        window.load(&mu_hist, &y_hist, 0);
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

    /// The model in use prepared at consecutive samples, moved on by one,
    /// is bit for bit its full preparation; another model, or a sample
    /// skipped, prepares it afresh; an adopted trial model moves on from
    /// its own preparation.
    #[test]
    fn prepare_in_use_moves_on_to_the_full_preparation() {
        let partition = Partition::uniform(0.0, 1.0, 6).unwrap();
        let d = [0.0, 0.3, 0.5, 0.6, 0.8, 1.1];
        let other_d = [0.0, 0.2, 0.5, 0.6, 0.8, 1.1];
        let (a, b, nd, len) = ([0.7, 0.1], [0.15, 0.05], 2, 30);
        let mut mu_hist = Ring::new(60, partition.membership(0.0)).unwrap();
        let mut y_hist = Ring::new(60, 0.0).unwrap();
        let mut window = AcceptanceWindow::new(len, a.len(), b.len(), d.len(), 3).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for sample in 0..80u64 {
            let t = sample as f64;
            mu_hist.push(partition.membership(((sample * 37) % 11) as f64 / 10.0));
            y_hist.push((0.1 * t).sin());
            // sample 50 is not loaded; the map changes for samples 30..=31;
            // at 60 the trial map is adopted and stays
            if sample == 50 {
                continue;
            }
            let d_now = if (30..32).contains(&sample) || sample >= 60 {
                &other_d
            } else {
                &d
            };
            window.load(&mu_hist, &y_hist, sample);
            if sample == 60 {
                window.prepare(0, &b, d_now, nd, a.len());
                window.adopt_trial(&b, d_now, nd, a.len());
            } else {
                window.prepare_in_use(&b, d_now, nd, a.len());
            }
            window.prepare(0, &b, d_now, nd, a.len());
            assert_eq!(
                bits(&window.input_part[0]),
                bits(&window.input_part[IN_USE])
            );
            assert_eq!(bits(&window.at_rest[0]), bits(&window.at_rest[IN_USE]));
            for start in [SimulationStart::Measured, SimulationStart::Steady] {
                let (own, full) = (
                    window.sse(IN_USE, &a, 0.3, start),
                    window.sse(0, &a, 0.3, start),
                );
                assert_eq!(own.to_bits(), full.to_bits(), "sample {sample} {start:?}");
            }
        }
    }
}
