//! Bias compensation of the least-squares estimate for output noise.
//!
//! With `y(k) = x(k) + e(k)`, `e` white of variance σ², the equation error of
//! the ARX form is `e(k) − Σ a_i e(k−i)`, correlated with the regressor
//! entries `y(k−i)`: `E[φ w] = −σ² D θ`, `D = diag(1 … 1 (na), 0 … 0)`. The
//! least-squares estimate therefore solves `R̄ θ_LS = R̄ θ − σ² D θ`
//! (`R̄` the normalised information matrix), which pulls the poles toward
//! zero (time constants too short). The bias-compensated estimate
//! (Sagara & Wada 1977; Zheng 1998) inverts that relation,
//!
//! `θ_BC = θ_LS + σ² N P D θ_BC`,   `N P = R̄⁻¹`,
//!
//! with σ² from the least-squares loss, `V/N = σ² (1 + θ_LS,aᵀ a)`
//! (`E[ε_LS y] = E[ε_LS w]`), both solved by a joint fixed-point iteration.

use crate::rls::Rls;

/// Which estimate the projection starts from.
///
/// ```
/// use hammerstein_rls::BiasCompensation;
/// assert_eq!(BiasCompensation::default(), BiasCompensation::Off);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BiasCompensation {
    /// Plain (equation-error) least squares.
    #[default]
    Off,
    /// Bias-compensated least squares, σ² estimated from the residuals.
    EstimatedNoise,
    /// Bias-compensated least squares with a known noise standard deviation.
    KnownNoise {
        /// The noise standard deviation σ.
        std: f64,
    },
}

/// Outcome of the compensation in one update.
///
/// ```
/// use hammerstein_rls::BiasStatus;
/// assert_ne!(BiasStatus::Off, BiasStatus::Fallback);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum BiasStatus {
    /// Compensation is switched off.
    Off,
    /// Too few samples (weighted count below `4 n` to estimate σ², or
    /// samples below `50 n` to start the instrumental variables); θ_LS used.
    Waiting,
    /// Compensated; `noise_variance` is the σ² used.
    Compensated {
        /// σ².
        noise_variance: f64,
    },
    /// The fixed point did not converge (σ² N P_aa not contracting), or the
    /// instrumental-variable step was singular and restarted from θ_LS; θ_LS used.
    Fallback,
    /// The instrumental-variable estimate θ_IV used ([`crate::Estimator`]).
    Instrumental,
}

const MAX_ITERATIONS: usize = 100;

/// `θ_BC` into `out` from the state of `rls`; `pa` (length `n · na`) holds
/// the first `na` columns of `P`. Allocates nothing.
pub(crate) fn compensate(
    mode: BiasCompensation,
    rls: &Rls,
    na: usize,
    pa: &mut [f64],
    a_bc: &mut [f64],
    out: &mut [f64],
) -> BiasStatus {
    let theta = rls.theta();
    out.copy_from_slice(theta);
    let known = match mode {
        BiasCompensation::Off => return BiasStatus::Off,
        BiasCompensation::EstimatedNoise => None,
        BiasCompensation::KnownNoise { std } => Some(std * std),
    };
    let n = theta.len();
    let (loss, n_eff) = rls.loss();
    if n_eff < 4.0 * n as f64 {
        return BiasStatus::Waiting;
    }
    for i in 0..na {
        // Cannot fail: sizes are fixed at construction.
        if rls
            .covariance_column_into(i, &mut pa[i * n..(i + 1) * n])
            .is_err()
        {
            return BiasStatus::Fallback;
        }
    }
    let a_ls = &theta[..na];
    a_bc.copy_from_slice(a_ls);
    let mut sigma2 = 0.0;
    let mut converged = false;
    for _ in 0..MAX_ITERATIONS {
        sigma2 = match known {
            Some(v) => v,
            None => {
                let den = 1.0
                    + a_ls
                        .iter()
                        .zip(a_bc.iter())
                        .map(|(x, y)| x * y)
                        .sum::<f64>();
                if den <= 0.0 {
                    return BiasStatus::Fallback;
                }
                (loss / n_eff / den).max(0.0)
            }
        };
        let s = sigma2 * n_eff;
        let mut change = 0.0f64;
        let mut size = 0.0f64;
        for i in 0..na {
            // a_i ← a_LS,i + s Σ_l P_il a_l (P symmetric: P_il = column l, row i).
            let corr: f64 = (0..na).map(|l| pa[l * n + i] * a_bc[l]).sum();
            let new = a_ls[i] + s * corr;
            change = change.max((new - a_bc[i]).abs());
            size = size.max(new.abs());
            a_bc[i] = new;
        }
        if !change.is_finite() {
            return BiasStatus::Fallback;
        }
        if change <= 1e-14 * (1.0 + size) {
            converged = true;
            break;
        }
    }
    if !converged {
        out.copy_from_slice(theta);
        return BiasStatus::Fallback;
    }
    let s = sigma2 * n_eff;
    for (r, o) in out.iter_mut().enumerate() {
        *o += s * (0..na).map(|l| pa[l * n + r] * a_bc[l]).sum::<f64>();
    }
    BiasStatus::Compensated {
        noise_variance: sigma2,
    }
}
