//! Batch least squares of the gFH model from a recorded data set, followed
//! by the same projection and extraction as the online identifier, so that a
//! controller can start warm from historian data.

use nalgebra::{DMatrix, DVector};
use ts_fuzzy::Partition;

use crate::identifier::{unity_gain, Structure, UnityGain};
use crate::projection::{ProjectionSettings, ProjectionStatus, Rank1Projection};
use crate::Error;

/// Settings of [`batch_fit`].
///
/// ```
/// use hammerstein_rls::BatchSettings;
/// assert_eq!(BatchSettings::default().p0, 1000.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchSettings {
    /// Prior covariance `p0 I` of θ around 0, i.e. the ridge term `|θ|² / p0`
    /// (> 0): the same prior as the online RLS, which keeps the parameters of
    /// never-visited fuzzy sets at 0 instead of making the problem singular.
    /// Default 1000.
    pub p0: f64,
    /// The projection. Default [`ProjectionSettings::default`] with 200 iterations.
    pub projection: ProjectionSettings,
    /// As [`crate::IdentifierSettings::gain_tolerance`]. Default 1e-6.
    pub gain_tolerance: f64,
}

impl Default for BatchSettings {
    fn default() -> Self {
        BatchSettings {
            p0: 1000.0,
            projection: ProjectionSettings {
                max_iterations: 200,
                ..ProjectionSettings::default()
            },
            gain_tolerance: 1e-6,
        }
    }
}

/// The result of [`batch_fit`].
///
/// ```
/// use hammerstein_rls::{batch_fit, BatchSettings, Structure};
/// use ts_fuzzy::Partition;
/// let p = Partition::uniform(0.0, 1.0, 3).unwrap();
/// let s = Structure { na: 1, nb: 1, nd: 0 };
/// let u: Vec<f64> = (0..300).map(|k| ((k / 7) % 5) as f64 / 4.0).collect();
/// let mut y = vec![0.0; 300];
/// // f piecewise linear through the cores: (0, 0), (0.5, 0.25), (1, 1).
/// let f = |u: f64| if u < 0.5 { 0.5 * u } else { 1.5 * u - 0.5 };
/// for k in 1..300 { y[k] = 0.8 * y[k - 1] + 0.2 * f(u[k - 1]); }
/// let settings = BatchSettings { p0: 1e8, ..Default::default() };
/// let fit = batch_fit(&p, s, &u, &y, &settings).unwrap();
/// assert!((fit.a[0] - 0.8).abs() < 1e-6 && (fit.b[0] - 0.2).abs() < 1e-6);
/// assert!((fit.d[2] - 1.0).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BatchFit {
    /// Model orders and dead time fitted.
    pub structure: Structure,
    /// The cores of the fuzzy sets used.
    pub cores: Vec<f64>,
    /// The unconstrained gFH least-squares estimate (3.20).
    pub theta: Vec<f64>,
    /// `P = (ΦᵀΦ + I/p0)⁻¹`, row-major.
    pub covariance: Vec<f64>,
    /// Residual sum of squares `Σ (y − φᵀθ)²` of the gFH fit.
    pub loss: f64,
    /// Number of regression rows.
    pub samples: usize,
    /// The projected estimate `[a; b ⊗ d]`.
    pub theta_constrained: Vec<f64>,
    /// Output coefficients `a_1 … a_na`.
    pub a: Vec<f64>,
    /// Input coefficients `b_1 … b_nb`, `Σb = 1 − Σa` (3.15).
    pub b: Vec<f64>,
    /// Consequents `d_1 … d_N` at the cores (3.27).
    pub d: Vec<f64>,
    /// How the projection onto the FH structure ended.
    pub projection: ProjectionStatus,
    /// Whether the unity gain could be imposed.
    pub gain: UnityGain,
}

/// Fits the gFH model to the record `u[k]`, `y[k]` (same sample `k`; `y(k)`
/// depends on `u(k−nd−1)` and earlier) by least squares with a
/// Householder QR of the stacked `[Φ; I/√p0]`, then projects in the metric
/// `RᵀR = ΦᵀΦ + I/p0` and extracts `a, b, d` at unity gain. Rows are
/// `k = max(na, nd + nb) … N−1`.
pub fn batch_fit(
    partition: &Partition,
    structure: Structure,
    u: &[f64],
    y: &[f64],
    settings: &BatchSettings,
) -> Result<BatchFit, Error> {
    structure.validate()?;
    settings.projection.validate()?;
    if !(settings.p0 > 0.0 && settings.p0.is_finite()) {
        return Err(Error::NonPositiveP0 { p0: settings.p0 });
    }
    if !(settings.gain_tolerance > 0.0 && settings.gain_tolerance.is_finite()) {
        return Err(Error::InvalidSetting {
            name: "gain_tolerance",
        });
    }
    if u.len() != y.len() {
        return Err(Error::LengthMismatch {
            name: "u",
            expected: y.len(),
            found: u.len(),
        });
    }
    if let Some(index) = u.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite { name: "u", index });
    }
    if let Some(index) = y.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite { name: "y", index });
    }
    let Structure { na, nb, nd } = structure;
    let ns = partition.len();
    let n = structure.n_params(ns);
    let k0 = na.max(nd + nb);
    if y.len() < k0 + 1 {
        return Err(Error::NotEnoughData {
            needed: k0 + 1,
            found: y.len(),
        });
    }
    let rows = y.len() - k0;
    let mut a_mat = DMatrix::<f64>::zeros(rows + n, n);
    let mut rhs = DVector::<f64>::zeros(rows + n);
    for (r, k) in (k0..y.len()).enumerate() {
        for i in 1..=na {
            a_mat[(r, i - 1)] = y[k - i];
        }
        for j in 1..=nb {
            let m = partition.membership(u[k - nd - j]);
            let c = na + (j - 1) * ns + m.index;
            a_mat[(r, c)] = m.weights[0];
            a_mat[(r, c + 1)] = m.weights[1];
        }
        rhs[r] = y[k];
    }
    let ridge = (1.0 / settings.p0).sqrt();
    for i in 0..n {
        a_mat[(rows + i, i)] = ridge;
    }
    let phi = a_mat.rows(0, rows).into_owned();
    let qr = a_mat.qr();
    let r_mat = qr.r();
    let mut qtb = rhs.clone();
    qr.q_tr_mul(&mut qtb);
    let top = qtb.rows(0, n).into_owned();
    let theta = r_mat
        .solve_upper_triangular(&top)
        .ok_or(Error::InvalidSetting {
            name: "record (singular regression)",
        })?;
    let r_inv = r_mat
        .solve_upper_triangular(&DMatrix::identity(n, n))
        .ok_or(Error::InvalidSetting {
            name: "record (singular regression)",
        })?;
    let p = &r_inv * r_inv.transpose();
    let w = r_mat.transpose() * &r_mat;
    let resid = &phi * &theta - rhs.rows(0, rows);
    let loss = resid.norm_squared();

    let theta_v: Vec<f64> = theta.iter().copied().collect();
    let mut w_v = vec![0.0; n * n];
    let mut p_v = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            w_v[r * n + c] = w[(r, c)];
            p_v[r * n + c] = p[(r, c)];
        }
    }
    let mut proj = Rank1Projection::new(na, nb, ns)?;
    let status = proj.project(&theta_v, &w_v, &settings.projection);
    let mut a = vec![0.0; na];
    let mut b = vec![0.0; nb];
    b[0] = 1.0;
    let mut d = vec![0.0; ns];
    let gain = unity_gain(
        proj.factors(),
        settings.gain_tolerance,
        (&mut a, &mut b, &mut d),
    );
    Ok(BatchFit {
        structure,
        cores: partition.cores().to_vec(),
        theta: theta_v,
        covariance: p_v,
        loss,
        samples: rows,
        theta_constrained: proj.theta().to_vec(),
        a,
        b,
        d,
        projection: status,
        gain,
    })
}
