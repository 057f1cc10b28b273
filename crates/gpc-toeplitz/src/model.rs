//! Model structure, horizons, and the CARIMA polynomials built from them.

use crate::Error;

/// Structure of the model `y(k) = Σᵢ aᵢ y(k−i) + Σⱼ bⱼ v(k−nd−j)`
/// (i = 1..na, j = 1..nb), fixed at construction. The dead time `nd` may
/// change later (up to `nd_max`) without reallocation.
///
/// The past-increment vector `Δv_p = (Δv(k−1), Δv(k−2), …)` always has
/// [`ModelDims::n_dv_past`] `= nd_max + nb − 1` entries, newest first; with a
/// smaller current dead time the oldest entries simply carry zero weight.
/// The past-output vector `y_p = (y(k), …, y(k−na))` has `na + 1` entries.
///
/// ```
/// use gpc_toeplitz::ModelDims;
/// let d = ModelDims { na: 1, nb: 2, nd_max: 10 };
/// assert_eq!((d.n_dv_past(), d.n_y_past()), (11, 2));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelDims {
    /// Number of `a` coefficients (may be 0: a finite impulse response).
    pub na: usize,
    /// Number of `b` coefficients, at least 1.
    pub nb: usize,
    /// Largest dead time the object must hold.
    pub nd_max: usize,
}

impl ModelDims {
    /// Length of `Δv_p`: `nd_max + nb − 1`.
    pub fn n_dv_past(&self) -> usize {
        self.nd_max + self.nb - 1
    }

    /// Length of `y_p`: `na + 1` (the integrator of CARIMA adds one).
    pub fn n_y_past(&self) -> usize {
        self.na + 1
    }

    pub(crate) fn validate(&self) -> Result<(), Error> {
        if self.nb == 0 {
            return Err(Error::DimensionMismatch {
                what: "nb (at least one b coefficient)",
                expected: 1,
                got: 0,
            });
        }
        Ok(())
    }
}

/// Which predictions `ŷ(k+N1) … ŷ(k+N2)` the cost covers.
///
/// ```
/// use gpc_toeplitz::Window;
/// assert_eq!(Window::AfterDeadTime { hp: 5 }.range(10), (11, 15));
/// assert_eq!(Window::Fixed { n1: 2, n2: 6 }.range(10), (2, 6));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Window {
    /// Clarke's count, the controller's choice: `N1 = nd + 1`,
    /// `N2 = nd + hp`, following the dead time when it changes.
    AfterDeadTime {
        /// Number of predictions in the cost (the seed's Hp).
        hp: usize,
    },
    /// A fixed window `N1 … N2`, whatever the dead time.
    Fixed {
        /// First predicted sample, at least 1.
        n1: usize,
        /// Last predicted sample, at least `n1`.
        n2: usize,
    },
}

impl Window {
    /// `(N1, N2)` for dead time `nd`.
    pub fn range(&self, nd: usize) -> (usize, usize) {
        match *self {
            Window::AfterDeadTime { hp } => (nd + 1, nd + hp),
            Window::Fixed { n1, n2 } => (n1, n2),
        }
    }

    /// Number of predictions `N2 − N1 + 1` (the seed's Hp).
    pub fn len(&self) -> usize {
        match *self {
            Window::AfterDeadTime { hp } => hp,
            Window::Fixed { n1, n2 } => (n2 + 1).saturating_sub(n1),
        }
    }

    /// Whether the window holds no prediction (always rejected by
    /// constructors).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Prediction window and control horizon: moves `Δv(k) … Δv(k+hc−1)`,
/// `Δv = 0` after (4.51, 4.58).
///
/// ```
/// use gpc_toeplitz::Horizons;
/// let h = Horizons::after_dead_time(15, 2);
/// assert_eq!((h.hp(), h.hc), (15, 2));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Horizons {
    /// The predictions in the cost.
    pub window: Window,
    /// Number of free moves, `1 ≤ hc ≤ hp`.
    pub hc: usize,
}

impl Horizons {
    /// `N1 = nd + 1`, `N2 = nd + hp` (DESIGN.md, "Dead time and horizons").
    pub fn after_dead_time(hp: usize, hc: usize) -> Self {
        Horizons {
            window: Window::AfterDeadTime { hp },
            hc,
        }
    }

    /// A fixed window `N1 … N2`.
    pub fn fixed(n1: usize, n2: usize, hc: usize) -> Self {
        Horizons {
            window: Window::Fixed { n1, n2 },
            hc,
        }
    }

    /// Number of predictions in the cost.
    pub fn hp(&self) -> usize {
        self.window.len()
    }

    /// Largest `N2` over dead times `0 ..= nd_max`.
    pub(crate) fn n2_max(&self, nd_max: usize) -> usize {
        self.window.range(nd_max).1
    }

    pub(crate) fn validate(&self) -> Result<(), Error> {
        if let Window::Fixed { n1, n2 } = self.window {
            if n1 == 0 {
                return Err(Error::InvalidHorizon {
                    what: "N1 = 0 (y(k) is measured, not predicted)",
                });
            }
            if n2 < n1 {
                return Err(Error::InvalidHorizon { what: "N2 < N1" });
            }
        }
        if self.hp() == 0 {
            return Err(Error::InvalidHorizon { what: "hp = 0" });
        }
        if self.hc == 0 {
            return Err(Error::InvalidHorizon { what: "hc = 0" });
        }
        if self.hc > self.hp() {
            return Err(Error::InvalidHorizon { what: "hc > hp" });
        }
        Ok(())
    }
}

/// Checks `a`, `b` and `nd` against `dims` without touching any state.
pub(crate) fn validate_model(
    dims: &ModelDims,
    a: &[f64],
    b: &[f64],
    nd: usize,
) -> Result<(), Error> {
    if a.len() != dims.na {
        return Err(Error::DimensionMismatch {
            what: "a",
            expected: dims.na,
            got: a.len(),
        });
    }
    if b.len() != dims.nb {
        return Err(Error::DimensionMismatch {
            what: "b",
            expected: dims.nb,
            got: b.len(),
        });
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFinite { what: "a" });
    }
    if b.iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFinite { what: "b" });
    }
    if nd > dims.nd_max {
        return Err(Error::DeadTimeTooLarge {
            nd,
            nd_max: dims.nd_max,
        });
    }
    Ok(())
}

/// `Ã = A·Δ = (1 − Σ aᵢ q⁻ⁱ)(1 − q⁻¹)` into `out` (length `na + 2`), the
/// integrating denominator of CARIMA (4.42–4.43).
pub(crate) fn a_tilde_to(a: &[f64], out: &mut [f64]) {
    debug_assert_eq!(out.len(), a.len() + 2);
    let alpha = |i: usize| -> f64 {
        match i {
            0 => 1.0,
            i if i <= a.len() => -a[i - 1],
            _ => 0.0,
        }
    };
    out[0] = 1.0;
    for (i, o) in out.iter_mut().enumerate().skip(1) {
        *o = alpha(i) - alpha(i - 1);
    }
}

/// `q·B̄` with the dead time as leading zeros (4.43, DESIGN.md):
/// `out[m]` is the weight of `Δv(k−1−m)` in `y(k)`, i.e. `b_{m+1−nd}`.
/// `out` has length `nd_max + nb`; entries past `nd + nb` are zero.
pub(crate) fn q_b_to(b: &[f64], nd: usize, out: &mut [f64]) {
    out.fill(0.0);
    out[nd..nd + b.len()].copy_from_slice(b);
}
