//! The figures of merit of a run (chapter5.toml's header).

use super::{Scenario, Trace};

/// Samples at the end of each set-point level over which
/// [`LevelError::mean_abs_error`] averages (issue 8).
pub const LEVEL_TAIL: usize = 100;

/// Tolerance on `|Δv| ≤ dv_max` when counting violations (issue 8).
pub const DV_TOLERANCE: f64 = 1e-12;

/// The tracking error at the end of one set-point level.
///
/// ```
/// let l = fhgpc_sim::LevelError { start: 0, end: 600, setpoint: 0.1, mean_abs_error: 0.0 };
/// assert_eq!(l.end - l.start, 600);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelError {
    /// First sample of the level.
    pub start: usize,
    /// One past its last sample.
    pub end: usize,
    /// The set point.
    pub setpoint: f64,
    /// Mean `|e|` over the level's last [`LEVEL_TAIL`] samples (all of it if shorter).
    pub mean_abs_error: f64,
}

/// How well the levels after one plant change settle (issue 8, `varying`).
///
/// ```
/// let s = fhgpc_sim::SettledLevels { change: 0, from_level: 3, checked: 5, worst: 0.004 };
/// assert!(s.worst < 0.012);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettledLevels {
    /// Index of the change in the scenario's `changes`.
    pub change: usize,
    /// The first level checked, counting from 1 the levels that start at or
    /// after the change.
    pub from_level: usize,
    /// Number of levels checked: from `from_level` to the last level that
    /// ends before the next change (or the run).
    pub checked: usize,
    /// The largest [`LevelError::mean_abs_error`] among them (NaN if none).
    pub worst: f64,
}

/// The metrics of one run. Over samples `k = 0 … N−1`, `e = r − y`:
///
/// ```text
/// iae         = Σ |e(k)| Ts
/// iae_late    = Σ_{k ≥ N/2} |e(k)| Ts
/// max_abs_dv  = max |Δv(k)|          (NaN for a controller without v)
/// Δv_p(k)     = f_k(u_a(k)) − f_k(u_a(k−1)), u_a(−1) = u_init
/// max_abs_dv_plant      = max |Δv_p(k)|, and over k ≥ N/2 (…_late)
/// max_abs_du  = max |u(k) − u(k−1)|, u(−1) = u_init, and over k ≥ N/2 (…_late)
/// u_violation = max max(u − u_max, u_min − u, 0)
/// dv_violations = #{k : |Δv(k)| > dv_max + 1e-12}
/// dv_violations_plant = #{k : |Δv_p(k)| > dv_max + 1e-12}
/// d_error     = max_j |d_j − f(c_j)| at the end, f the final true nonlinearity
/// cost_u_late = Σ_{k ≥ N/2} e(k)² + λ (u(k) − u(k−1))²
/// ```
///
/// ```
/// use fhgpc_sim::{chapter5, run, Metrics, Pi};
/// let set = chapter5().unwrap();
/// let s = set.get("system_c").unwrap();
/// let m = Metrics::of(&run(s, &mut Pi::new(s)).unwrap(), s);
/// assert_eq!(m.u_violation, 0.0);
/// assert!(m.iae_late < m.iae);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// Integral of the absolute error.
    pub iae: f64,
    /// The same over the second half.
    pub iae_late: f64,
    /// Largest `|Δv|` of the controller's reported `v`.
    pub max_abs_dv: f64,
    /// Largest plant-side `|Δv_p|`: the actuator's move through the plant's
    /// true map `f_k` of that sample (a change of `f` itself is no move).
    /// The limit the seed states, `|Δv| ≤ dv_max`, is a limit on this.
    pub max_abs_dv_plant: f64,
    /// The same over the second half.
    pub max_abs_dv_plant_late: f64,
    /// Largest `|Δu|` of the command.
    pub max_abs_du: f64,
    /// The same over the second half.
    pub max_abs_du_late: f64,
    /// Largest excursion of `u` outside `[u_min, u_max]`.
    pub u_violation: f64,
    /// Samples with `|Δv| > dv_max + 1e-12` (the controller's own `v`).
    pub dv_violations: usize,
    /// Samples with `|Δv_p| > dv_max + 1e-12` (the plant's true `v`).
    pub dv_violations_plant: usize,
    /// Consequent error at the end (NaN without a fuzzy model).
    pub d_error: f64,
    /// The GPC cost with the move penalty on the actuator, `Σ e² + λ Σ Δu²`
    /// over the second half, evaluated on the closed-loop run (`λ` the
    /// scenario's): what every controller of an actuator-limited variant is
    /// asked to keep small, so a lower iae bought by larger moves shows here.
    pub cost_u_late: f64,
    /// Per set-point level, the error at its end.
    pub levels: Vec<LevelError>,
}

/// Maximum over the non-NaN values, NaN if there are none.
fn max_finite(values: impl Iterator<Item = f64>) -> f64 {
    values.filter(|x| !x.is_nan()).fold(f64::NAN, f64::max)
}

impl Metrics {
    /// Per change of `scenario`, the worst level error from level
    /// `from_after_tau` (a change of τ) or `from_after_f` (a change of the
    /// nonlinearity, or of both) on; see [`SettledLevels`].
    pub fn settled_after_changes(
        &self,
        scenario: &Scenario,
        from_after_tau: usize,
        from_after_f: usize,
    ) -> Vec<SettledLevels> {
        let changes = &scenario.plant.changes;
        let sample_of = |at: f64| (at / scenario.plant.sample_time).ceil() as usize;
        changes
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let from_level = if c.nonlinearity.is_some() {
                    from_after_f
                } else {
                    from_after_tau
                };
                let start = sample_of(c.at);
                let stop = changes.get(i + 1).map_or(usize::MAX, |n| sample_of(n.at));
                let after: Vec<&LevelError> = self
                    .levels
                    .iter()
                    .filter(|l| l.start >= start && l.end <= stop)
                    .skip(from_level.saturating_sub(1))
                    .collect();
                SettledLevels {
                    change: i,
                    from_level,
                    checked: after.len(),
                    worst: after
                        .iter()
                        .map(|l| l.mean_abs_error)
                        .fold(f64::NAN, f64::max),
                }
            })
            .collect()
    }

    /// The metrics of `trace`, a run of `scenario`.
    pub fn of(trace: &Trace, scenario: &Scenario) -> Self {
        let n = trace.samples();
        let ts = scenario.plant.sample_time;
        let c = &scenario.control;
        let abs_e = |k: usize| (trace.r[k] - trace.y[k]).abs();
        let iae = (0..n).map(abs_e).sum::<f64>() * ts;
        let iae_late = (n / 2..n).map(abs_e).sum::<f64>() * ts;
        let max_abs_dv = max_finite(trace.dv.iter().map(|d| d.abs()));
        let previous = |x: &[f64], k: usize| if k == 0 { c.u_init } else { x[k - 1] };
        let du = |k: usize| (trace.u[k] - previous(&trace.u, k)).abs();
        let dv_plant = |k: usize| {
            let f = scenario.plant.nonlinearity_at(k);
            (f.eval(trace.u_a[k]) - f.eval(previous(&trace.u_a, k))).abs()
        };
        let max_abs_du = max_finite((0..n).map(du));
        let cost_u_late = (n / 2..n)
            .map(|k| abs_e(k).powi(2) + c.tuning.lambda * du(k).powi(2))
            .sum::<f64>();
        let max_abs_du_late = max_finite((n / 2..n).map(du));
        let max_abs_dv_plant = max_finite((0..n).map(dv_plant));
        let max_abs_dv_plant_late = max_finite((n / 2..n).map(dv_plant));
        let dv_violations_plant = (0..n)
            .filter(|&k| dv_plant(k) > c.dv_max + DV_TOLERANCE)
            .count();
        let u_violation = trace
            .u
            .iter()
            .map(|&u| (u - c.u_max).max(c.u_min - u).max(0.0))
            .fold(0.0, f64::max);
        let dv_violations = trace
            .dv
            .iter()
            .filter(|d| d.abs() > c.dv_max + DV_TOLERANCE)
            .count();
        let f_end = scenario.plant.nonlinearity_at(n.saturating_sub(1));
        let d_error = trace.model.as_ref().map_or(f64::NAN, |log| {
            if log.samples() == 0 || log.shape.2 == 0 || log.cores.len() != log.shape.2 {
                return f64::NAN;
            }
            let d = log.d_at(log.samples() - 1);
            // A NaN consequent is a finding, not a value to skip.
            log.cores
                .iter()
                .zip(d)
                .map(|(&c, &d)| (d - f_end.eval(c)).abs())
                .fold(0.0, |m, e| if e.is_nan() { e } else { m.max(e) })
        });
        let mut levels = Vec::new();
        let mut start = 0;
        for k in 1..=n {
            if k == n || trace.r[k] != trace.r[start] {
                let from = k.saturating_sub(LEVEL_TAIL).max(start);
                let mean_abs_error = (from..k).map(abs_e).sum::<f64>() / (k - from) as f64;
                levels.push(LevelError {
                    start,
                    end: k,
                    setpoint: trace.r[start],
                    mean_abs_error,
                });
                start = k;
            }
        }
        Self {
            iae,
            iae_late,
            max_abs_dv,
            max_abs_dv_plant,
            max_abs_dv_plant_late,
            max_abs_du,
            max_abs_du_late,
            u_violation,
            dv_violations,
            dv_violations_plant,
            d_error,
            cost_u_late,
            levels,
        }
    }
}
