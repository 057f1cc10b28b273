//! The reference over the window and the input filter of section 4.4.1.

use crate::Error;

/// The reference `w(k+N1) … w(k+N2)` the predictions should follow.
///
/// ```
/// use gpc_toeplitz::Reference;
/// let future = [1.0, 1.0, 2.0];
/// let _constant = Reference::Constant(1.0);
/// let _known_profile = Reference::Profile(&future); // length hp
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference<'a> {
    /// The same value over the whole window (the seed's assumption, 4.50).
    Constant(f64),
    /// A known future profile, one value per prediction (length hp).
    Profile(&'a [f64]),
}

impl Reference<'_> {
    pub(crate) fn validate(&self, hp: usize) -> Result<(), Error> {
        match self {
            Reference::Constant(w) if !w.is_finite() => Err(Error::NonFinite { what: "reference" }),
            Reference::Profile(w) if w.len() != hp => Err(Error::DimensionMismatch {
                what: "reference profile",
                expected: hp,
                got: w.len(),
            }),
            Reference::Profile(w) if w.iter().any(|x| !x.is_finite()) => {
                Err(Error::NonFinite { what: "reference" })
            }
            _ => Ok(()),
        }
    }
}

/// First-order input filter (reference model) of section 4.4.1:
/// `w(k) = p w(k−1) + (1 − p) r(k)`, `0 ≤ p < 1` (`p = 0`: no filter).
/// Unity static gain, so the filtered set point settles at `r`.
///
/// ```
/// use gpc_toeplitz::ReferenceFilter;
/// let mut f = ReferenceFilter::new(0.5, 0.0).unwrap();
/// assert_eq!(f.step(1.0).unwrap(), 0.5);
/// assert_eq!(f.step(1.0).unwrap(), 0.75);
/// let mut w = [0.0; 2];
/// f.trajectory_to(1.0, 1, &mut w).unwrap(); // w(k+1), w(k+2) for r held
/// assert_eq!(w, [0.875, 0.9375]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceFilter {
    p: f64,
    w: f64,
}

impl ReferenceFilter {
    /// Filter pole `p ∈ [0, 1)` and initial state `w0` (usually the current
    /// output, for a bumpless start).
    pub fn new(p: f64, w0: f64) -> Result<Self, Error> {
        if !p.is_finite() || !w0.is_finite() {
            return Err(Error::NonFinite {
                what: "reference filter p or w0",
            });
        }
        if !(0.0..1.0).contains(&p) {
            return Err(Error::InvalidWeight {
                what: "reference filter pole p outside [0, 1)",
            });
        }
        Ok(ReferenceFilter { p, w: w0 })
    }

    /// Advances one sample with set point `r(k)` and returns `w(k)`; a
    /// non-finite `r` is rejected and the state kept.
    pub fn step(&mut self, r: f64) -> Result<f64, Error> {
        if !r.is_finite() {
            return Err(Error::NonFinite { what: "set point" });
        }
        self.w = self.p * self.w + (1.0 - self.p) * r;
        Ok(self.w)
    }

    /// The filter's future `w(k+n1), w(k+n1+1), …` into `out` if `r` is held
    /// from `k+1` on: `w(k+j) = pʲ w(k) + (1 − pʲ) r` (Clarke's reference
    /// trajectory). Does not change the state.
    pub fn trajectory_to(&self, r: f64, n1: usize, out: &mut [f64]) -> Result<(), Error> {
        if !r.is_finite() {
            return Err(Error::NonFinite { what: "set point" });
        }
        let mut pj = self.p.powi(n1 as i32);
        for o in out.iter_mut() {
            *o = pj * self.w + (1.0 - pj) * r;
            pj *= self.p;
        }
        Ok(())
    }

    /// Sets the state (e.g. to `y(k)` on a return to automatic mode).
    pub fn reset(&mut self, w: f64) -> Result<(), Error> {
        if !w.is_finite() {
            return Err(Error::NonFinite {
                what: "reference filter state",
            });
        }
        self.w = w;
        Ok(())
    }

    /// `w(k)`.
    pub fn value(&self) -> f64 {
        self.w
    }

    /// The pole `p`.
    pub fn pole(&self) -> f64 {
        self.p
    }
}
