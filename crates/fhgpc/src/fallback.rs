//! The fallback ladder of the C contract: what the output is when the
//! optimiser gives no verified move (level 1: the previous plan shifted by
//! one sample; 2: hold; 3: after [`FALLBACK_MANUAL_AFTER`] fallback samples
//! in a row, the level-2 output (hold) with the request to go to MANUAL).
//! A failed backlash plan after a verified GPC move is no step of the
//! ladder (level 0, the exact inverse of that move, flag
//! `BACKLASH_UNPLANNED`), but it counts towards level 3.

use crate::persist::Words;
use crate::LoadError;

/// Consecutive fallback samples after which the output requests MANUAL
/// (`FHGPC_FALLBACK_MANUAL_AFTER`).
pub const FALLBACK_MANUAL_AFTER: u32 = 10;

/// The last verified plan, its age and the run of fallback samples.
#[derive(Debug, Clone)]
pub(crate) struct Fallback {
    /// The previous plan `Δv(k−1+i)` for the level-1 fallback.
    plan: Vec<f64>,
    /// Samples since it was made (`usize::MAX`: none).
    age: usize,
    count: u32,
}

impl Fallback {
    pub(crate) fn new(hc: usize) -> Result<Self, dense_kernels::AllocError> {
        Ok(Fallback {
            plan: dense_kernels::try_filled(hc, 0.0)?,
            age: usize::MAX,
            count: 0,
        })
    }

    /// The GPC verified `plan`: what a later level 1 shifts.
    pub(crate) fn planned(&mut self, plan: &[f64]) {
        self.plan.copy_from_slice(plan);
        self.age = 0;
    }

    /// The sample's output came from verified moves alone: the run of
    /// fallback samples ends.
    pub(crate) fn solved(&mut self) {
        self.count = 0;
    }

    /// The GPC gave no verified move: the previous plan shifted by one
    /// sample if it still meets the hard limits (`|Δv| <= dv_max`,
    /// `v_prev + Δv` in `[v_min, v_max]`), else hold; after
    /// [`FALLBACK_MANUAL_AFTER`] such samples in a row, hold with level 3.
    /// Returns `(Δv, level)`.
    pub(crate) fn failed_move(
        &mut self,
        v_prev: f64,
        dv_max: f64,
        v_min: f64,
        v_max: f64,
    ) -> (f64, u32) {
        self.count = self.count.saturating_add(1);
        self.age = self.age.saturating_add(1);
        let shifted = self.plan.get(self.age).copied().unwrap_or(0.0);
        let v = v_prev + shifted;
        if self.escalated() {
            (0.0, 3)
        } else if self.age < self.plan.len()
            && shifted.abs() <= dv_max
            && (v_min..=v_max).contains(&v)
        {
            (shifted, 1)
        } else {
            (0.0, 2)
        }
    }

    /// The backlash plan failed after a verified GPC move: level 0 (the
    /// move's exact inverse is used), or 3 once the run of fallback samples
    /// is long enough (the caller then holds, as level 2 would).
    pub(crate) fn failed_plan(&mut self) -> u32 {
        self.count = self.count.saturating_add(1);
        if self.escalated() {
            3
        } else {
            0
        }
    }

    /// Outside AUTO nothing is planned: no plan to shift, no run.
    pub(crate) fn reset(&mut self) {
        self.age = usize::MAX;
        self.count = 0;
    }

    fn escalated(&self) -> bool {
        self.count >= FALLBACK_MANUAL_AFTER
    }

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        w.extend(self.plan.iter().copied());
        w.extend([self.age.min(self.plan.len() + 1) as f64]);
        w.extend([f64::from(self.count)]);
    }

    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        for p in self.plan.iter_mut() {
            *p = r.finite()?;
        }
        let age = r.size(self.plan.len() + 1)?;
        self.age = if age > self.plan.len() {
            usize::MAX
        } else {
            age
        };
        self.count = r.count(u64::from(u32::MAX))? as u32;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Level 1 while the shifted plan is admissible, level 2 once it is
    /// used up, and level 3 holds (`Δv = 0`, the level-2 output) even while
    /// a shifted plan would still be admissible.
    #[test]
    fn the_ladder_labels_the_output_it_gives() {
        let mut f = Fallback::new(20).unwrap();
        let plan: Vec<f64> = (0..20).map(|i| 0.01 * (i + 1) as f64).collect();
        f.planned(&plan);
        for k in 1..FALLBACK_MANUAL_AFTER {
            assert_eq!(f.failed_move(0.0, 1.0, -1.0, 1.0), (plan[k as usize], 1));
        }
        assert_eq!(f.failed_move(0.0, 1.0, -1.0, 1.0), (0.0, 3));
        f.solved();
        f.planned(&plan);
        assert_eq!(f.failed_move(0.0, 0.001, -1.0, 1.0), (0.0, 2));
    }

    /// A failed backlash plan is level 0 (its output is the exact inverse of
    /// a verified move), counts towards level 3, and a solved sample ends
    /// the run.
    #[test]
    fn a_failed_backlash_plan_is_not_level_one() {
        let mut f = Fallback::new(2).unwrap();
        for _ in 1..FALLBACK_MANUAL_AFTER {
            assert_eq!(f.failed_plan(), 0);
        }
        assert_eq!(f.failed_plan(), 3);
        f.solved();
        assert_eq!(f.failed_plan(), 0);
    }
}
