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
    /// window (`t₀ = k − len + 1`). The static values of the `nd` newest
    /// inputs, which no output of the window depends on, are left out
    /// ([`AcceptanceWindow::prepare_recent`]).
    pub(crate) fn prepare(&mut self, slot: usize, b: &[f64], d: &[f64], nd: usize, na: usize) {
        let used = self.used(b, nd, na);
        for (f, mu) in self.f[slot][nd..used].iter_mut().zip(&self.mu[nd..]) {
            *f = static_value(mu, d);
        }
        // Window sample s reads f[w − 1 − s + nd ..][..nb]: the windows of
        // f[nd ..], last first.
        let (w, nb) = (self.len, b.len());
        let f = &self.f[slot][nd..nd + w - 1 + nb];
        let parts = &mut self.input_part[slot][..w];
        match nb {
            1 => input_parts(&b[..1], f, parts),
            2 => input_parts(&b[..2], f, parts),
            3 => input_parts(&b[..3], f, parts),
            4 => input_parts(&b[..4], f, parts),
            _ => input_parts(b, f, parts),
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
            // The same model is kept already: only its sample moves on.
            self.in_use.sample = Some(self.sample);
        } else {
            self.prepare(IN_USE, b, d, nd, na);
            self.prepare_recent(IN_USE, d, nd);
            self.keep(b, d, nd, na);
        }
    }

    /// Slot 0's model, prepared with this sample's data, is now the model
    /// in use (`b`, `d`, `nd`, `na` are that model): its preparation
    /// becomes [`IN_USE`]'s (swapped, not copied), which the next sample
    /// moves on instead of preparing the new model afresh.
    pub(crate) fn adopt_trial(&mut self, b: &[f64], d: &[f64], nd: usize, na: usize) {
        self.prepare_recent(0, d, nd);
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

    /// The static values of the `nd` newest inputs with the map `d` into
    /// `slot`: the model in use's moves them into the window over the next
    /// samples ([`AcceptanceWindow::prepare_in_use`]).
    fn prepare_recent(&mut self, slot: usize, d: &[f64], nd: usize) {
        for (f, mu) in self.f[slot][..nd].iter_mut().zip(&self.mu) {
            *f = static_value(mu, d);
        }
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
        let (w, na) = (self.len, a.len());
        // ŷ(t₀ − 1 − q), q < na, measured or at rest (t₀ = k − w + 1).
        let before = match start {
            SimulationStart::Measured => &self.y[w - 1..w - 1 + na],
            SimulationStart::Steady => &self.at_rest[slot][..na],
        };
        let mut past = [0.0; MAX_NA];
        past[..na].copy_from_slice(before);
        // The measured y(t) of the window, oldest first: y[w − 2 − s], then
        // y_now.
        let (input_part, y) = (&self.input_part[slot][..w], &self.y[..w - 1]);
        match na {
            1 => output_error(&a[..1], past, input_part, y, y_now),
            2 => output_error(&a[..2], past, input_part, y, y_now),
            3 => output_error(&a[..3], past, input_part, y, y_now),
            4 => output_error(&a[..4], past, input_part, y, y_now),
            _ => output_error(a, past, input_part, y, y_now),
        }
    }
}

/// The most output taps a model has (`Config::na`).
const MAX_NA: usize = 8;

/// `Σₛ (y(t) − ŷ(t))²` over the window, `ŷ(t) = Σᵢ aᵢ ŷ(t−i) +
/// input_part[s]` (3.13), from `past[i] = ŷ(t₀ − 1 − i)`, against the
/// measured `y(t)`: `y_back` newest first (`y(t)` is `y_back[w − 2 − s]`)
/// and `y_now` for the last. Inlined into [`AcceptanceWindow::sse`]'s match
/// on `a.len()`, so that the usual orders keep `past` in registers and
/// their tap loop unrolled.
#[inline(always)]
fn output_error(
    a: &[f64],
    mut past: [f64; MAX_NA],
    input_part: &[f64],
    y_back: &[f64],
    y_now: f64,
) -> f64 {
    let na = a.len();
    let mut sse = 0.0;
    let mut step = |part: f64, y: f64| {
        let ar = dot(a, &past[..na]);
        let y_hat = ar + part;
        past.copy_within(..na - 1, 1);
        past[0] = y_hat;
        sse += (y - y_hat) * (y - y_hat);
    };
    let (last, parts) = input_part
        .split_last()
        .map_or((0.0, input_part), |(l, p)| (*l, p));
    for (&part, &y) in parts.iter().zip(y_back.iter().rev()) {
        step(part, y);
    }
    step(last, y_now);
    sse
}

/// `f(u) = Σ d_s μ_s(u)` (3.12) at the memberships `mu` of `u`.
fn static_value(mu: &Membership, d: &[f64]) -> f64 {
    let pair = &d[mu.index..mu.index + 2];
    mu.weights[0] * pair[0] + mu.weights[1] * pair[1]
}

/// [`input_part`] of each window of `b.len()` values of `f`, the last
/// into `parts[0]`. Inlined into [`AcceptanceWindow::prepare`]'s match on
/// `b.len()`, so that the usual orders get their tap loop unrolled.
#[inline(always)]
fn input_parts(b: &[f64], f: &[f64], parts: &mut [f64]) {
    for (part, taps) in parts.iter_mut().zip(f.windows(b.len()).rev()) {
        *part = input_part(b, taps, 0);
    }
}

/// `Σⱼ bⱼ f[lag + j]`, from `j = 0` up.
fn input_part(b: &[f64], f: &[f64], lag: usize) -> f64 {
    dot(b, &f[lag..lag + b.len()])
}

/// `Σᵢ xᵢ yᵢ` of two non-empty slices of one length, from `i = 0` up,
/// started from the first product: the same number as the sum from `0.0`
/// but for the sign of a zero (`0.0 + −0.0 = 0.0`), which changes no
/// simulated output but a zero one, and no squared error.
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let rest = x[1..].iter().zip(&y[1..]);
    rest.fold(x[0] * y[0], |sum, (xi, yi)| sum + xi * yi)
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
        let nd = 1;
        let (len, k) = (40, n - 1);
        let (mut mu_hist, mut y_hist) = (
            Ring::new(60, partition.membership(0.0)).unwrap(),
            Ring::new(60, 0.0).unwrap(),
        );
        for t in 0..k {
            mu_hist.push(partition.membership(u[t]));
            y_hist.push(y[t]);
        }
        // Orders with their own unrolled loops (1, 2) and the general ones
        // (5).
        let orders: [(&[f64], &[f64]); 3] = [
            (&[0.8], &[0.15, 0.05]),
            (&[0.7, 0.1], &[0.2]),
            (
                &[0.5, 0.2, 0.1, -0.05, 0.03],
                &[0.1, 0.05, 0.03, -0.02, 0.01],
            ),
        ];
        for (a, b) in orders {
            let na = a.len();
            let mut window = AcceptanceWindow::new(len, na, b.len(), d.len(), 3).unwrap();
            window.load(&mu_hist, &y_hist, 0);
            window.prepare(1, b, &d, nd, na);
            for start in [SimulationStart::Measured, SimulationStart::Steady] {
                let got = window.sse(1, a, y[k], start);
                // Independent: ŷ(t) = Σᵢ aᵢ Y(t−1−i) + Σⱼ bⱼ f(u(t−1−nd−j)),
                // Y = simulated inside the window; before it the
                // measurement, or the static output f(u(τ − nd − 1)).
                let first = k + 1 - len;
                let mut yy = y.clone();
                if start == SimulationStart::Steady {
                    for tau in first - na..first {
                        yy[tau] = f(u[tau - nd - 1]);
                    }
                }
                let mut want = 0.0;
                for t in first..=k {
                    let y_hat = (0..na).map(|i| a[i] * yy[t - 1 - i]).sum::<f64>()
                        + (0..b.len())
                            .map(|j| b[j] * f(u[t - 1 - nd - j]))
                            .sum::<f64>();
                    want += (y[t] - y_hat).powi(2);
                    yy[t] = y_hat;
                }
                assert!(
                    (got - want).abs() <= 1e-12 * want.max(1.0),
                    "na {na} {start:?}: {got} vs {want}"
                );
                assert!(want > 1e-3, "the check must not be trivially zero");
            }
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
