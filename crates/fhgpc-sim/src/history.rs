//! The newest-first past a CARIMA GPC predicts from.

use gpc_toeplitz::Past;

/// `Δv_p = (Δv(k−1), Δv(k−2), …)`, `y_p = (y(k), …, y(k−na))` and `v(k−1)`,
/// kept in place (all storage allocated at construction).
#[derive(Clone, Debug)]
pub(crate) struct GpcHistory {
    dv: Vec<f64>,
    y: Vec<f64>,
    last_input: f64,
    measured: bool,
}

impl GpcHistory {
    /// At rest: no past increments, input `input0`; the outputs take the
    /// first measurement.
    pub(crate) fn new(n_dv: usize, n_y: usize, input0: f64) -> Self {
        Self {
            dv: vec![0.0; n_dv],
            y: vec![0.0; n_y],
            last_input: input0,
            measured: false,
        }
    }

    /// Records `y(k)`; before the first one the plant is taken to have been at
    /// rest at it.
    pub(crate) fn measure(&mut self, y: f64) {
        if self.measured {
            self.y.rotate_right(1);
            self.y[0] = y;
        } else {
            self.y.fill(y);
            self.measured = true;
        }
    }

    /// Records the input actually applied at `k`.
    pub(crate) fn applied(&mut self, input: f64) {
        if let Some(last) = self.dv.len().checked_sub(1) {
            self.dv.copy_within(0..last, 1);
            self.dv[0] = input - self.last_input;
        }
        self.last_input = input;
    }

    /// `y(k−i)`, `i ≤ na`.
    pub(crate) fn y(&self, i: usize) -> f64 {
        self.y[i]
    }

    /// The last applied input.
    pub(crate) fn last_input(&self) -> f64 {
        self.last_input
    }

    /// The view the GPC takes.
    pub(crate) fn past(&self) -> Past<'_> {
        Past {
            dv: &self.dv,
            y: &self.y,
            v: self.last_input,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_newest_first() {
        let mut h = GpcHistory::new(3, 2, 0.5);
        h.measure(1.0);
        assert_eq!(h.past().y, &[1.0, 1.0]);
        h.applied(0.7);
        h.measure(2.0);
        h.applied(0.6);
        assert_eq!(h.past().y, &[2.0, 1.0]);
        let dv = h.past().dv;
        assert!((dv[0] + 0.1).abs() < 1e-15 && (dv[1] - 0.2).abs() < 1e-15 && dv[2] == 0.0);
        assert_eq!(h.last_input(), 0.6);
    }
}
