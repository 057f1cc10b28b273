//! The loop's signal histories: what the plant got, the GPC's `v`, and the
//! measured output, newest first.

use crate::persist::Words;
use crate::ring::Ring;
use crate::LoadError;
use dense_kernels::AllocError;
use ts_fuzzy::{Membership, Partition};

/// `u(k−1), u(k−2), …` (plant side: the actuator's output), `v(k−1), …`
/// and `y(k−1), …`; all storage allocated at construction.
#[derive(Debug, Clone)]
pub(crate) struct Signals {
    /// Plant-side input (actuator output) `u(k−1), u(k−2), …`.
    pub(crate) u: Ring,
    /// Their memberships `μ(u(k−1)), μ(u(k−2)), …` (3.10), `mu.get(i) =
    /// μ(u.get(i))` always: each input's are computed once, when it is
    /// recorded, instead of by every prediction and acceptance window that
    /// reads it (they are derived, not saved).
    pub(crate) mu: Ring<Membership>,
    /// Virtual input `v(k−1), v(k−2), …`.
    pub(crate) v: Ring,
    /// Output `y(k−1), y(k−2), …` (before the push of the current sample).
    pub(crate) y: Ring,
    /// Whether a good measurement has been seen (the histories start at it).
    started: bool,
}

impl Signals {
    /// `n_io` inputs and outputs (the acceptance window reaches that far
    /// back), `n_v` values of `v`; at rest at `u_init`, `v0 = f(u_init)`;
    /// the inputs' memberships in `partition`.
    pub(crate) fn new(
        n_io: usize,
        n_v: usize,
        u_init: f64,
        v0: f64,
        partition: &Partition,
    ) -> Result<Self, AllocError> {
        Ok(Signals {
            u: Ring::new(n_io, u_init)?,
            mu: Ring::new(n_io, partition.membership(u_init))?,
            v: Ring::new(n_v, v0)?,
            y: Ring::new(n_io, 0.0)?,
            started: false,
        })
    }

    /// The plant-side input of the last sample, `u(k−1)`; `v_of_u` is its
    /// `v` when the plant did not get what the GPC planned (an override, or
    /// outside AUTO): the GPC's history is rebuilt from what the plant got.
    pub(crate) fn record_input(
        &mut self,
        u_plant: f64,
        v_of_u: Option<f64>,
        partition: &Partition,
    ) {
        self.u.push(u_plant);
        self.mu.push(partition.membership(u_plant));
        if let Some(v) = v_of_u {
            self.v.set_newest(v);
        }
    }

    /// The first good measurement: the plant is taken to be at rest there,
    /// so the output history starts at it, not at 0 (a jump from 0 would
    /// pass the excitation test and enter the model's predictions; the
    /// identifier waits for real history). True at that sample only.
    pub(crate) fn start_at(&mut self, y: f64) -> bool {
        if self.started {
            return false;
        }
        self.started = true;
        self.y.restore(std::iter::repeat(y));
        true
    }

    /// `y(k)` joins the history once the sample's identification is done.
    pub(crate) fn push_output(&mut self, y: f64) {
        self.y.push(y);
    }

    /// The sample's `v`, what the GPC's history continues from.
    pub(crate) fn push_v(&mut self, v: f64) {
        self.v.push(v);
    }

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        for h in [&self.u, &self.v, &self.y] {
            w.extend(h.iter());
        }
        w.extend([if self.started { 1.0 } else { 0.0 }]);
    }

    /// Restores what [`Signals::save`] wrote, the memberships recomputed
    /// in `partition` (the one they were computed in: a retune keeps it).
    pub(crate) fn load(
        &mut self,
        r: &mut Words<'_>,
        partition: &Partition,
    ) -> Result<(), LoadError> {
        for h in [&mut self.u, &mut self.v, &mut self.y] {
            h.load(r)?;
        }
        let u = &self.u;
        self.mu.restore(u.iter().map(|x| partition.membership(x)));
        self.started = r.flag()?;
        Ok(())
    }
}
