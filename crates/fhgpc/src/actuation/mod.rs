//! From the GPC's `v` to the command, and back to what the plant gets: the
//! actuator limits mapped into the v-domain (4.84–4.86 with the local
//! slope, as DESIGN.md corrects), the inverse `u = f⁻¹(v)` (4.10–4.13), the
//! backlash inverse or its mixed-integer plan, and the clipping to the
//! amplitude and rate limits.

mod backlash_plan;

use fuzzy_inverse::{AdaptiveInverse, Inversion};
use gpc_toeplitz::{Gpc, Limits};
use miqp_actuator::{Actuator, Backlash};

use self::backlash_plan::{BacklashPlan, PlanOutcome};
use crate::config::refused;
use crate::fallback::Fallback;
use crate::persist::Words;
use crate::{flags, BacklashCompensation, Config, ConfigError, LoadError, StepStatus, Tuning};

/// The two ends of the reachable range, `(u, f(u))` at the bottom and at
/// the top of the model's `v`.
pub(crate) type Ends = [(f64, f64); 2];

/// The GPC's limits of this sample and what they came from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct VLimits {
    pub limits: Limits,
    /// See [`Actuation::reachable_ends`].
    pub ends: Option<Ends>,
    /// The signed slope of the model in use over the actuator's reach in
    /// one sample from `u(k−1)` ([`Actuation::reach_slope`]).
    pub slope: f64,
}

/// A move of the GPC to turn into a command.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Move {
    /// `v(k)` and `v(k−1)`.
    pub v: f64,
    pub v_prev: f64,
    /// The reference the GPC tracked.
    pub w_gpc: f64,
    pub limits: VLimits,
    /// The fallback level of the move (0: verified).
    pub level: u32,
    pub status: StepStatus,
    pub flags: u32,
}

/// The command of one sample, and what the plant will get.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Command {
    pub u: f64,
    /// The actuator's output for `u`.
    pub u_plant: f64,
    /// The `v` the GPC's history continues from.
    pub v: f64,
    /// `f(u_plant)` of the model in use (what the inverse learns from).
    pub v_plant: f64,
    pub level: u32,
    pub status: StepStatus,
    pub flags: u32,
    /// Branch-and-bound nodes of the backlash plan.
    pub nodes: u32,
}

/// The actuator as the controller drives it: limits, the backlash model and
/// its plan, the last command.
#[derive(Debug, Clone)]
pub(crate) struct Actuation {
    u_min: f64,
    u_max: f64,
    du_max: f64,
    dv_max: f64,
    /// Backlash dead band `w` (0: none).
    width: f64,
    /// Samples the GPC must ask for an end of the range before the input
    /// goes there (`hp + nd_max`, [`Actuation::reach_end`]).
    end_window: i64,
    backlash: Option<Backlash>,
    /// The backlash MIQP (backlash with a finite command rate limit).
    plan: Option<BacklashPlan>,
    /// Last command, and the plant-side input it aimed at.
    u_cmd: f64,
    u_target: f64,
    /// Consecutive samples the GPC's move has sat at one end of the
    /// reachable range (+ top, − bottom), for [`Actuation::reach_end`].
    at_end_for: i64,
}

impl Actuation {
    pub(crate) fn new(cfg: &Config, tuning: &Tuning) -> Result<Self, ConfigError> {
        // Compensation off: the controller plans as if there were no band.
        let compensation = tuning.backlash_compensation;
        let width = if compensation == BacklashCompensation::Off {
            0.0
        } else {
            cfg.backlash
        };
        let backlash = (width > 0.0)
            .then(|| {
                Backlash::new(cfg.u_min, cfg.u_max, cfg.backlash).map(|mut b| {
                    b.reset(cfg.u_init);
                    b
                })
            })
            .transpose()
            .map_err(refused("backlash", "in [0, u_max - u_min)"))?;
        Ok(Actuation {
            u_min: cfg.u_min,
            u_max: cfg.u_max,
            du_max: cfg.du_max,
            dv_max: cfg.dv_max,
            width,
            end_window: (cfg.hp + cfg.nd_max.max(cfg.nd)) as i64,
            backlash,
            plan: if compensation == BacklashCompensation::Plan {
                BacklashPlan::new(cfg, tuning)?
            } else {
                None
            },
            u_cmd: cfg.u_init,
            u_target: cfg.u_init,
            at_end_for: 0,
        })
    }

    /// The last command.
    pub(crate) fn command(&self) -> f64 {
        self.u_cmd
    }

    /// The plant-side input the last command aimed at.
    pub(crate) fn target(&self) -> f64 {
        self.u_target
    }

    /// The input actually applied since the last sample (bumpless
    /// transfer): the next move starts from it.
    pub(crate) fn set_command(&mut self, u: f64) {
        self.u_cmd = u;
    }

    /// What the plant got over the last sample for the command `u_cmd`
    /// (moves the backlash model); true as second value when that differs
    /// from what the controller aimed at (an override, a clipped command).
    pub(crate) fn apply(&mut self, u_cmd: f64) -> (f64, bool) {
        let u_plant = match &mut self.backlash {
            Some(b) => b.step(u_cmd),
            None => u_cmd,
        };
        let overridden = (u_plant - self.u_target).abs() > 1e-12 * (self.u_max - self.u_min);
        (u_plant, overridden)
    }

    /// This sample's deadline for the backlash plan's search.
    pub(crate) fn set_deadline(&mut self, deadline: Option<std::time::Instant>) {
        if let Some(plan) = self.plan.as_mut() {
            plan.set_deadline(deadline);
        }
    }

    /// The last command at (within 1 % of the range of) `u_min`
    /// (`Some(false)`) or `u_max` (`Some(true)`): the inverse of a map
    /// learned at rest (rule 1's bias) may hold the input just inside.
    pub(crate) fn at_limit(&self) -> Option<bool> {
        let edge = 0.01 * (self.u_max - self.u_min);
        if self.u_cmd <= self.u_min + edge {
            Some(false)
        } else if self.u_cmd >= self.u_max - edge {
            Some(true)
        } else {
            None
        }
    }

    /// The actuator's limits in the v-domain for the move from `v_prev`,
    /// with the plant at `u_prev`: `v ∈ [f(u_min), f(u_max)]` (the reachable
    /// ends, 4.84, 4.86) and `|Δv| <= min(dv_max, |s| du_max)` (the rate
    /// limit through the slope `s` over one sample's reach, 4.85).
    pub(crate) fn v_limits(
        &self,
        inverse: &AdaptiveInverse,
        u_prev: f64,
        v_prev: f64,
        y_min: f64,
        y_max: f64,
    ) -> VLimits {
        let ends = self.reachable_ends(inverse);
        let (mut v_min, mut v_max) =
            ends.map_or((f64::NEG_INFINITY, f64::INFINITY), |[b, t]| (b.1, t.1));
        let slope = self.reach_slope(inverse, u_prev);
        let dv_max = self.dv_max.min(slope.abs() * self.du_max);
        // A model change may leave v(k−1) outside the new range; keep the
        // hard limits consistent so the move returns towards it at the rate
        // limit instead of the QP reporting infeasible.
        v_min = v_min.min(v_prev + dv_max);
        v_max = v_max.max(v_prev - dv_max);
        VLimits {
            limits: Limits {
                v_min,
                v_max,
                dv_max,
                y_min,
                y_max,
            },
            ends,
            slope,
        }
    }

    /// The slope of the model in use for the move from `u_prev`: its secant
    /// over the actuator's reach in one sample, `[u_prev − du_max, u_prev +
    /// du_max]` within `[u_min, u_max]` (the local slope averaged there,
    /// with its floor, `ExactInverse::mean_gain`); the local slope
    /// `f'(u_prev)` when the rate is unlimited. The rate bound and the actuator's move weight
    /// linearise `f` for moves of up to `du_max`, and the fuzzy model is
    /// piecewise linear: its local slope is that of one piece, jumps at
    /// every core and vanishes on a band the monotone projection pooled.
    /// On system_a with the limits on the actuator the operating point of
    /// the upper level lay in such a band (`f̂'` at its floor, 0.009,
    /// against the true 0.79):
    /// the weight swung between 0.036 and 4.5e3 within a cycle of the
    /// input from `u_min` to `u_max` and back, a limit cycle the loop
    /// monitor caught twice. The secant is the slope the actuator meets
    /// over the move it can make.
    pub(crate) fn reach_slope(&self, inverse: &AdaptiveInverse, u_prev: f64) -> f64 {
        let f = inverse.forward_model();
        let reach = if self.du_max.is_finite() {
            f.mean_gain(
                (u_prev - self.du_max).max(self.u_min),
                (u_prev + self.du_max).min(self.u_max),
            )
        } else {
            f.local_gain(u_prev)
        };
        reach.unwrap_or(1.0)
    }

    /// The two ends of the reachable range, `(u, f(u))` at the bottom and
    /// at the top of the model's `v` (the v-limits of the GPC, and where
    /// [`Actuation::reach_end`] sends the input). With backlash the
    /// actuator output cannot leave `[u_min + w/2, u_max − w/2]` once it has
    /// moved; the ends follow. `None` if the map is not finite there.
    pub(crate) fn reachable_ends(&self, inverse: &AdaptiveInverse) -> Option<Ends> {
        let f = inverse.forward_model();
        let half = self.width / 2.0;
        let (u_lo, u_hi) = (self.u_min + half, self.u_max - half);
        let (v_lo, v_hi) = (f.forward(u_lo).ok()?, f.forward(u_hi).ok()?);
        Some(if v_hi >= v_lo {
            [(u_lo, v_lo), (u_hi, v_hi)]
        } else {
            [(u_hi, v_hi), (u_lo, v_lo)]
        })
    }

    /// The input for the GPC's `v`, given the inverse's `u`, when `v` has
    /// sat at one end of the reachable range for `hp + nd_max` samples.
    /// Where the model's map is flat up to that end (a non-monotone end
    /// pooled by the projection, typically a set seldom visited), every
    /// input of the flat segment gives that `v`, and the inverse returns the
    /// one nearest the interior. A loop held there learns nothing and keeps
    /// its offset if the flat end is an identification error. Once the GPC
    /// has asked for the end for a whole window (a persistent demand, not a
    /// transient), the end of the input range is the better choice: the
    /// model says it costs nothing, it is the ORACLE's `u = f⁻¹(v)` at the
    /// bound, and it is the only input that shows the truth. Not at once:
    /// a transient at the bound with a wrong flat end (an unknown dead
    /// time, say) would jump the input across the whole segment.
    /// `ends` as [`Actuation::reachable_ends`] gives them.
    pub(crate) fn reach_end(&mut self, v: f64, u: f64, ends: Option<Ends>) -> f64 {
        let Some([(u_bottom, v_bottom), (u_top, v_top)]) = ends else {
            self.at_end_for = 0;
            return u;
        };
        let tol = 1e-9 * (v_top - v_bottom).max(f64::MIN_POSITIVE);
        let (side, u_end) = if v >= v_top - tol {
            (1, u_top)
        } else if v <= v_bottom + tol {
            (-1, u_bottom)
        } else {
            (0, u)
        };
        self.at_end_for = if side == 0 || self.at_end_for.signum() != side {
            side
        } else {
            (self.at_end_for + side).clamp(-(1 << 53), 1 << 53)
        };
        if self.at_end_for.abs() >= self.end_window {
            u_end
        } else {
            u
        }
    }

    /// The command for the GPC's move: `u = f⁻¹(v)` by the adaptive inverse
    /// (the only inversion of the sample), the flat-end rule, the backlash
    /// inverse, the clipping; with a rate-limited backlash the MIQP plans
    /// the command instead (the exact inverse is then its fallback and
    /// incumbent); when it fails the output is that exact inverse (level 0,
    /// flags FALLBACK and BACKLASH_UNPLANNED), or at level 3 the last
    /// command held.
    pub(crate) fn command_for(
        &mut self,
        m: &Move,
        inverse: &AdaptiveInverse,
        gpc: &Gpc,
        fallback: &mut Fallback,
    ) -> Command {
        let (mut out_flags, mut status, mut level) = (m.flags, m.status, m.level);
        let inv = inverse.invert(m.v).unwrap_or(Inversion {
            u: self.u_target,
            clipped: true,
        });
        // The exact inverse; with a rate-limited backlash only the fallback
        // (and the incumbent) of the MIQP, whose flags replace these.
        let mut simple_flags = out_flags;
        if inv.clipped {
            simple_flags |= flags::INVERSE_CLIPPED;
        }
        let u_target = self
            .reach_end(m.v, inv.u, m.limits.ends)
            .clamp(self.u_min, self.u_max);
        let u_cmd = match &self.backlash {
            Some(b) => backlash_command(b, u_target, self.u_cmd),
            None => u_target,
        };
        let mut u = self.clip(u_cmd, &mut simple_flags);
        let u_aim = u_cmd.clamp(self.u_min, self.u_max);
        let mut v = m.v;
        let mut planned = false;
        let mut nodes = 0;
        match (&mut self.plan, &self.backlash) {
            (Some(plan), Some(b)) if level == 0 => {
                match plan.solve(gpc, m.w_gpc, m.limits.slope, self.u_cmd, b.output(), u_aim) {
                    PlanOutcome::Planned {
                        u_c,
                        proven,
                        nodes: n,
                    } => {
                        nodes = n as u32;
                        if !proven {
                            status = StepStatus::TimeLimit;
                        }
                        planned = true;
                        u = u_c;
                    }
                    PlanOutcome::Failed { nodes: n } => {
                        nodes = n as u32;
                        status = StepStatus::Numerical;
                        level = fallback.failed_plan();
                        if level == 3 {
                            // Level 3 carries the level-2 output: the last
                            // command held, the GPC's v with it.
                            u = self.u_cmd;
                            v = m.v_prev;
                            simple_flags = out_flags | flags::FALLBACK;
                        } else {
                            // The exact inverse of the GPC's verified move.
                            simple_flags |= flags::FALLBACK | flags::BACKLASH_UNPLANNED;
                        }
                    }
                }
            }
            (Some(plan), _) => plan.forget(),
            _ => {}
        }
        if planned {
            u = self.clip(u, &mut out_flags);
            if (u - self.u_cmd).abs() >= self.du_max * (1.0 - 1e-9) {
                out_flags |= flags::RATE_LIMITED;
            }
        } else {
            out_flags = simple_flags;
        }
        // What the plant will really get, for the inverse's learning and
        // the history (differs from the target when the command was clipped).
        let u_plant = self.plant_input(u);
        let v_plant = inverse.forward_model().forward(u_plant).unwrap_or(v);
        if planned {
            // The MIQP chose the actuator output; the GPC's history gets the
            // model's v of it, within dv_max of the last (a model change
            // moves f(u) itself; the inverse's feedback absorbs the rest).
            v = m.v_prev + (v_plant - m.v_prev).clamp(-self.dv_max, self.dv_max);
        }
        Command {
            u,
            u_plant,
            v,
            v_plant,
            level,
            status,
            flags: out_flags,
            nodes,
        }
    }

    /// The sample's command `u` and the actuator output it gives.
    pub(crate) fn commit(&mut self, u: f64, u_plant: f64) {
        self.u_cmd = u;
        self.u_target = u_plant;
    }

    /// Nothing is planned this sample (MANUAL/TRACK): the next plan has no
    /// previous modes to shift.
    pub(crate) fn forget_plan(&mut self) {
        if let Some(p) = &mut self.plan {
            p.forget();
        }
    }

    /// Clips a command to the amplitude and rate limits, flagging which bit.
    pub(crate) fn clip(&self, u: f64, out_flags: &mut u32) -> f64 {
        let mut u = u;
        if self.du_max.is_finite() {
            let lo = self.u_cmd - self.du_max;
            let hi = self.u_cmd + self.du_max;
            if u <= lo || u >= hi {
                *out_flags |= flags::RATE_LIMITED;
            }
            u = u.clamp(lo, hi);
        }
        self.clamp(u, out_flags)
    }

    /// Clamps `u` to `[u_min, u_max]`, flagging SATURATED at either end.
    pub(crate) fn clamp(&self, u: f64, out_flags: &mut u32) -> f64 {
        let u = u.clamp(self.u_min, self.u_max);
        if u <= self.u_min || u >= self.u_max {
            *out_flags |= flags::SATURATED;
        }
        u
    }

    /// What the plant's actuator output will be for the command `u`.
    pub(crate) fn plant_input(&self, u: f64) -> f64 {
        match &self.backlash {
            Some(b) => backlash_output_for(b, u),
            None => u,
        }
    }

    /// A retune keeps the actuator where it is (the backlash state, the
    /// last command, the end-of-range count); the backlash plan starts
    /// afresh, as it was made for the old horizons and limits.
    pub(crate) fn carry_over(&mut self, old: &Actuation) {
        self.backlash = old.backlash;
        self.u_cmd = old.u_cmd;
        self.u_target = old.u_target;
        self.at_end_for = old.at_end_for;
    }

    pub(crate) fn save(&self, w: &mut impl Extend<f64>) {
        w.extend([self.backlash.as_ref().map_or(0.0, |b| b.output())]);
        w.extend([self.u_cmd]);
        w.extend([self.u_target]);
        w.extend([self.at_end_for as f64]);
        if let Some(p) = &self.plan {
            p.save(w);
        }
    }

    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        let ua = r.finite()?;
        if let Some(b) = &mut self.backlash {
            b.reset(ua);
        }
        self.u_cmd = r.finite()?;
        self.u_target = r.finite()?;
        self.at_end_for = r.signed(1 << 53)?;
        if let Some(p) = &mut self.plan {
            if !p.load(r.rest()) {
                return Err(LoadError::Corrupt("saved learned state is invalid"));
            }
        }
        if !(self.u_min..=self.u_max).contains(&self.u_cmd) {
            return Err(LoadError::Corrupt("saved input outside [u_min, u_max]"));
        }
        Ok(())
    }
}

/// The exact inverse of the backlash (dead band `w`) for an unlimited
/// command rate: to move the actuator output to `target`, command
/// `target ± w/2` in the direction of motion; to keep it, keep the command
/// inside the band around it (DESIGN.md).
fn backlash_command(b: &Backlash, target: f64, last_command: f64) -> f64 {
    let (out, half) = (b.output(), 0.5 * b.width());
    if target > out {
        target + half
    } else if target < out {
        target - half
    } else {
        last_command.clamp(out - half, out + half)
    }
}

/// The actuator output `b` would give for command `u`, without moving it.
fn backlash_output_for(b: &Backlash, u: f64) -> f64 {
    let mut probe = *b;
    probe.step(u)
}

#[cfg(test)]
mod tests {
    use crate::{BacklashCompensation, Config, Controller, Tuning};

    /// Drives `c` on a first-order plant behind a backlash of width 0.04
    /// and a rate limit 0.01 (square-pulse set point), returning the commands
    /// and the largest MIQP node count.
    fn backlash_loop(c: &mut Controller) -> (Vec<f64>, u32) {
        let (mut x, mut ua, a) = (0.0f64, 0.0f64, (-1.0f64 / 30.0).exp());
        let mut line = [0.0f64; 3];
        let mut nodes = 0;
        let us = (0..800)
            .map(|k| {
                let r = if (k / 200) % 2 == 0 { 0.3 } else { 0.6 };
                let u = c.step(r, x).unwrap().u;
                nodes = nodes.max(c.diagnostics().mip_nodes);
                if u - 0.02 > ua {
                    ua = u - 0.02;
                } else if u + 0.02 < ua {
                    ua = u + 0.02;
                }
                line.rotate_right(1);
                line[0] = ua;
                x = a * x + (1.0 - a) * line[2];
                u
            })
            .collect();
        (us, nodes)
    }

    /// Off is the controller told no backlash, command for command; the
    /// inverse never plans; the plan does (the MIQP's nodes).
    #[test]
    fn backlash_compensation_switch_chooses_the_law() {
        let cfg = Config {
            nd: 2,
            hp: 12,
            dv_max: 0.1,
            du_max: 0.01,
            backlash: 0.04,
            ..Config::default()
        };
        let with = |compensation, backlash| {
            let tuning = Tuning {
                backlash_compensation: compensation,
                ..Tuning::default()
            };
            let mut c = Controller::with_tuning(Config { backlash, ..cfg }, tuning).unwrap();
            backlash_loop(&mut c)
        };
        let (off, off_nodes) = with(BacklashCompensation::Off, 0.04);
        let (blind, _) = with(BacklashCompensation::Plan, 0.0);
        assert_eq!(off, blind);
        assert_eq!(off_nodes, 0);
        let (inverse, inverse_nodes) = with(BacklashCompensation::Inverse, 0.04);
        assert_eq!(inverse_nodes, 0);
        assert_ne!(inverse, off);
        let (plan, plan_nodes) = with(BacklashCompensation::Plan, 0.04);
        assert!(plan_nodes > 0);
        assert_ne!(plan, inverse);
    }

    /// The rate bound through the secant over the actuator's reach in one
    /// sample, by hand on a map with a flat band (`[0.4, 0.6]`, where the
    /// local slope is its floor, 1 % of the mean slope 1): `|Δv| <= s
    /// du_max` with `s` the mean local slope over `u(k−1) ± du_max` within
    /// `[0, 1]`.
    #[test]
    fn the_rate_bound_takes_the_slope_over_the_reach() {
        let cfg = Config {
            n_sets: 6,
            nd: 2,
            du_max: 0.1,
            dv_max: f64::INFINITY,
            ..Config::default()
        };
        let mut c = Controller::new(cfg).unwrap();
        c.models
            .active
            .d
            .copy_from_slice(&[0.0, 0.6, 0.7, 0.7, 0.9, 1.0]);
        c.refresh_model();
        // (u(k−1), the reach's ends, f there by hand, the secant times du_max).
        for (u_prev, want) in [
            (0.45, (0.05 * 0.5 + 0.15 * 0.01) / 0.2 * 0.1),
            (0.19, (0.645 - 0.27) / 0.2 * 0.1),
            (0.02, (0.36 - 0.0) / 0.12 * 0.1),
            (0.95, (1.0 - 0.925) / 0.15 * 0.1),
        ] {
            let l = c.actuation.v_limits(&c.inverse, u_prev, 0.5, -1.0, 2.0);
            assert!(
                (l.limits.dv_max - want).abs() < 1e-12,
                "u(k-1) {u_prev}: {} vs {want}",
                l.limits.dv_max
            );
            assert!((l.slope * 0.1 - want).abs() < 1e-12);
        }
    }

    /// A flat end of the map (the last two consequents out of order, as
    /// identified on a set seldom visited, pooled by the monotone
    /// projection; the same at the bottom): the inverse's input until the
    /// GPC has asked for that end for `hp + nd_max` samples in a row, then
    /// the end of the input range; any other `v` restarts the count.
    #[test]
    fn reach_end_goes_to_the_range_end_after_a_window_at_a_flat_end() {
        let cfg = Config {
            nd: 2,
            hp: 12,
            ..Config::default()
        };
        let mut c = Controller::new(cfg).unwrap();
        let n = cfg.n_sets;
        let mut d: Vec<f64> = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
        d[n - 1] = d[n - 2] - 0.02;
        d[0] = d[1] + 0.02;
        c.models.active.d.copy_from_slice(&d);
        c.refresh_model();
        let window = cfg.hp + cfg.nd_max.max(cfg.nd);
        let range = c.actuation.reachable_ends(&c.inverse);
        let [(_, v_lo), (_, v_hi)] = range.unwrap();
        let a = &mut c.actuation;
        // The QP's v at an active bound, within rounding: the inverse is
        // discontinuous there (the exact end maps to the range end, a hair
        // inside to the flat segment's start).
        for (v_end, u_range_end) in [(v_hi - 1e-12, cfg.u_max), (v_lo + 1e-12, cfg.u_min)] {
            let u_inv = c.inverse.invert(v_end).unwrap().u;
            // The inverse stays off the range end on a flat end.
            assert!((u_inv - u_range_end).abs() > 0.1, "{u_inv}");
            for _ in 1..window {
                assert_eq!(a.reach_end(v_end, u_inv, range), u_inv);
            }
            assert_eq!(a.reach_end(v_end, u_inv, range), u_range_end);
            assert_eq!(a.reach_end(v_end, u_inv, range), u_range_end);
            assert_eq!(a.reach_end(0.5, 0.37, range), 0.37);
            assert_eq!(a.reach_end(v_end, u_inv, range), u_inv);
        }
    }
}
