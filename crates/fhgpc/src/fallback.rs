//! The fallback ladder of the C contract: what the output is when the
//! optimiser gives no verified move (level 1: the previous plan shifted by
//! one sample; 2: hold; 3: as 1 or 2, and request MANUAL after
//! [`FALLBACK_MANUAL_AFTER`] fallback samples in a row).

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
    pub(crate) fn new(hc: usize) -> Self {
        Fallback {
            plan: vec![0.0; hc],
            age: usize::MAX,
            count: 0,
        }
    }

    /// The optimiser verified `plan`: the ladder starts again.
    pub(crate) fn planned(&mut self, plan: &[f64]) {
        self.plan.copy_from_slice(plan);
        self.age = 0;
        self.count = 0;
    }

    /// The GPC gave no verified move: the previous plan shifted by one
    /// sample if it still meets the hard limits (`|Δv| <= dv_max`,
    /// `v_prev + Δv` in `[v_min, v_max]`), else hold. Returns `(Δv, level)`.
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
        let (dv, level) = if self.age < self.plan.len()
            && shifted.abs() <= dv_max
            && (v_min..=v_max).contains(&v)
        {
            (shifted, 1)
        } else {
            (0.0, 2)
        };
        (dv, self.escalated(level))
    }

    /// The backlash plan failed after a verified GPC move, whose exact
    /// inverse is used: the level of that output.
    pub(crate) fn failed_plan(&mut self) -> u32 {
        self.count = self.count.saturating_add(1);
        self.escalated(1)
    }

    /// Outside AUTO nothing is planned: no plan to shift, no run.
    pub(crate) fn reset(&mut self) {
        self.age = usize::MAX;
        self.count = 0;
    }

    fn escalated(&self, level: u32) -> u32 {
        if self.count >= FALLBACK_MANUAL_AFTER {
            3
        } else {
            level
        }
    }

    pub(crate) fn save(&self, w: &mut Vec<f64>) {
        w.extend_from_slice(&self.plan);
        w.push(self.age.min(self.plan.len() + 1) as f64);
        w.push(f64::from(self.count));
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
