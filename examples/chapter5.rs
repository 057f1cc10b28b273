//! The main job: every chapter 5 scenario for every registered controller.
//!
//! ```text
//! cargo run --release -p fhgpc-sim --example chapter5 [OUT_DIR]
//! ```
//!
//! Prints the comparison tables and writes, per scenario, `<name>.csv` (every
//! signal of every controller) and SVG plots into `OUT_DIR` (default
//! `out/chapter5`): `<name>_output.svg` (set point and outputs),
//! `<name>_inputs.svg` (u, v with its bounds, Δv with ±dv_max),
//! `<name>_model.svg` (identified consequents against the true f over time,
//! the pole, the dead-time estimate).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use fhgpc::{BacklashCompensation, Tuning};
use fhgpc_sim::plot::{colour, figure, Panel, RGBColor, Series, Stroke};
use fhgpc_sim::{
    chapter5, config_for, reference_controllers, run, ControllerEntry, FhgpcLoop, Linear,
    LinearSettings, Metrics, Oracle, Scenario, Trace,
};

/// The controllers of the comparison, in table order. The fuzzy Hammerstein
/// GPC joins with one `entries.insert(0, ControllerEntry::new(...))`.
fn controllers() -> Vec<ControllerEntry> {
    let mut entries = reference_controllers();
    entries.insert(
        0,
        ControllerEntry::new("FHGPC", |s| Ok(Box::new(FhgpcLoop::new(s)?))),
    );
    entries
}

/// The actuator-limited variants' command rate limit (issue 16; the seed's
/// dv_max, now on u).
const ACTUATOR_DU_MAX: f64 = 0.1;

/// Colour of set points and true values, and of limits.
const TRUTH: RGBColor = RGBColor(0, 0, 0);
const BOUND: RGBColor = RGBColor(0x88, 0x88, 0x88);

/// One controller's model over a run, as plot columns.
struct ModelHistory<'a> {
    colour: RGBColor,
    outcome: &'a Outcome,
    /// `d[j][k]`: consequent j at sample k.
    d: Vec<Vec<f64>>,
    /// `a₁(k)` (empty without an `a`).
    a1: Vec<f64>,
}

struct Outcome {
    controller: String,
    trace: Trace,
    metrics: Metrics,
    seconds: f64,
}

fn main() {
    if let Err(e) = main_job() {
        eprintln!("chapter5: {e}");
        std::process::exit(1);
    }
}

fn main_job() -> Result<(), Box<dyn std::error::Error>> {
    let out_dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/chapter5".into()),
    );
    std::fs::create_dir_all(&out_dir)?;
    let set = chapter5()?;
    let entries = controllers();
    let started = Instant::now();
    let seed: Vec<Scenario> = set.scenarios().to_vec();
    let limited: Vec<Scenario> = seed
        .iter()
        .map(|s| s.actuator_limited(ACTUATOR_DU_MAX))
        .collect();
    let total = (seed.len() + limited.len()) * entries.len();
    let mut done = 0;
    let results = run_all(&seed, &entries, &out_dir, &mut done, total)?;
    let limited_results = run_all(&limited, &entries, &out_dir, &mut done, total)?;
    print_performance(
        "Seed's limits (|dv| <= dv_max on the GPC's v, lambda on dv^2)",
        &results,
    );
    print_performance(
        &format!(
            "Actuator-limited variants (|du| <= {ACTUATOR_DU_MAX} for every controller, no dv bound, \
             lambda on du^2: FHGPC with Tuning::actuator_move_penalty)"
        ),
        &limited_results,
    );
    print_side_by_side(&results, &limited_results);
    print_horizon_check(&limited)?;
    print_backlash_comparison(&results)?;
    print_identification(&results);
    print_settling(&results);
    println!(
        "\n{} runs in {:.1} s; CSV and SVG files in {}",
        total,
        started.elapsed().as_secs_f64(),
        out_dir.display()
    );
    Ok(())
}

/// One scenario and every controller's run on it.
type Results = (Scenario, Vec<Outcome>);

/// Every controller on every scenario of `scenarios`, with CSV and plots.
fn run_all(
    scenarios: &[Scenario],
    entries: &[ControllerEntry],
    out_dir: &Path,
    done: &mut usize,
    total: usize,
) -> Result<Vec<Results>, Box<dyn std::error::Error>> {
    let mut results = Vec::new();
    for scenario in scenarios {
        let mut outcomes = Vec::new();
        for entry in entries {
            *done += 1;
            eprint!(
                "[{done:>2}/{total}] {:<28} {:<10} ",
                scenario.name, entry.name
            );
            let t0 = Instant::now();
            let mut controller = (entry.build)(scenario)?;
            match run(scenario, controller.as_mut()) {
                Ok(trace) => {
                    let seconds = t0.elapsed().as_secs_f64();
                    eprintln!("{seconds:6.2} s");
                    outcomes.push(Outcome {
                        controller: entry.name.clone(),
                        metrics: Metrics::of(&trace, scenario),
                        trace,
                        seconds,
                    });
                }
                Err(e) => eprintln!("failed: {e}"),
            }
        }
        write_csv(out_dir, scenario, &outcomes)?;
        write_plots(out_dir, scenario, &outcomes)?;
        results.push((scenario.clone(), outcomes));
    }
    Ok(results)
}

fn iae_late_of(outcomes: &[Outcome], controller: &str) -> f64 {
    outcomes
        .iter()
        .find(|o| o.controller == controller)
        .map_or(f64::NAN, |o| o.metrics.iae_late)
}

/// iae_late under the seed's limits and under the actuator's, each with its
/// ratio to LINEAR's on the same limits.
fn print_side_by_side(seed: &[Results], limited: &[Results]) {
    println!("\niae_late side by side: seed's limits | actuator-limited (ratio to LINEAR on the same limits)");
    println!(
        "{:<24} {:<10} {:>9} {:>7} {:>9} {:>7}",
        "scenario", "controller", "seed", "/LIN", "actuator", "/LIN"
    );
    for ((s, a), (_, b)) in seed.iter().zip(limited) {
        let (lin_a, lin_b) = (iae_late_of(a, "LINEAR"), iae_late_of(b, "LINEAR"));
        for o in a {
            let late_b = iae_late_of(b, &o.controller);
            println!(
                "{:<24} {:<10} {:>9.2} {:>7.3} {:>9.2} {:>7.3}",
                s.name,
                o.controller,
                o.metrics.iae_late,
                o.metrics.iae_late / lin_a,
                late_b,
                late_b / lin_b
            );
        }
    }
}

/// Where FHGPC misses issue 16's targets with the limits on the actuator,
/// whether the model or the horizon is the cause: FHGPC, the ORACLE (the
/// exact model) and LINEAR at the seed's horizons and at longer ones, same
/// λ and limits; iae_late and the realised cost J_u.
fn print_horizon_check(limited: &[Scenario]) -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "\nHorizons (actuator-limited, same lambda and limits for all): iae_late (J_u late); \
         ratios to LINEAR"
    );
    println!(
        "{:<34} {:>17} {:>17} {:>17} {:>7} {:>7}",
        "scenario", "FHGPC", "ORACLE", "LINEAR", "FH/LIN", "OR/LIN"
    );
    let names = [
        "system_b_u",
        "system_c_u",
        "system_c_noise_u",
        "system_c_deadtime_u",
    ];
    for base in limited.iter().filter(|s| names.contains(&s.name.as_str())) {
        let seed = (base.control.tuning.hp, base.control.tuning.hc);
        for (hp, hc) in [seed, (15, 1), (15, 3), (30, 3)] {
            let s = base.with_horizons(hp, hc);
            let metrics =
                |c: &mut dyn fhgpc_sim::LoopController| -> Result<Metrics, fhgpc_sim::SimError> {
                    Ok(Metrics::of(&run(&s, c)?, &s))
                };
            let f = metrics(&mut FhgpcLoop::new(&s)?)?;
            let o = metrics(&mut Oracle::new(&s)?)?;
            let l = metrics(&mut Linear::new(&s, LinearSettings::default())?)?;
            let cell = |m: &Metrics| format!("{:.2} ({:.3})", m.iae_late, m.cost_u_late);
            println!(
                "{:<34} {:>17} {:>17} {:>17} {:>7.3} {:>7.3}",
                s.name,
                cell(&f),
                cell(&o),
                cell(&l),
                f.iae_late / l.iae_late,
                o.iae_late / l.iae_late
            );
        }
    }
    Ok(())
}

/// Tuning::backlash_compensation as a command: on every scenario with a
/// backlash and a command rate limit, FHGPC with the compensation off, the
/// exact inverse and the MIQP plan (the default, the main table's FHGPC),
/// beside the references.
fn print_backlash_comparison(results: &[Results]) -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "\nBacklash compensation (Tuning::backlash_compensation), iae_late; \
         plan/inverse - 1 is the MIQP's gain over the simple inverse"
    );
    println!(
        "{:<28} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "scenario", "off", "inverse", "plan", "ORACLE", "LINEAR", "PI", "plan/OR", "pl/inv-1"
    );
    for (s, outcomes) in results
        .iter()
        .filter(|(s, _)| s.control.backlash > 0.0 && s.control.du_max.is_some())
    {
        let late = |compensation| -> Result<f64, Box<dyn std::error::Error>> {
            let tuning = Tuning {
                backlash_compensation: compensation,
                ..Tuning::default()
            };
            let mut c = FhgpcLoop::with_config(s, config_for(s), tuning)?;
            Ok(Metrics::of(&run(s, &mut c)?, s).iae_late)
        };
        let off = late(BacklashCompensation::Off)?;
        let inverse = late(BacklashCompensation::Inverse)?;
        let plan = iae_late_of(outcomes, "FHGPC");
        let oracle = iae_late_of(outcomes, "ORACLE");
        println!(
            "{:<28} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {:>8.3} {:>+8.3}",
            s.name,
            off,
            inverse,
            plan,
            oracle,
            iae_late_of(outcomes, "LINEAR"),
            iae_late_of(outcomes, "PI"),
            plan / oracle,
            plan / inverse - 1.0
        );
    }
    Ok(())
}

fn fmt_or_dash(x: f64, decimals: usize) -> String {
    if x.is_nan() {
        "-".into()
    } else {
        format!("{x:.decimals$}")
    }
}

/// A short coefficient list; long ones (a numerator spanning an uncertain
/// dead time) as their count, largest tap and sum.
fn fmt_list(xs: &[f64]) -> String {
    if xs.len() > 3 {
        let (arg, max) =
            xs.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |m, (j, &x)| if x > m.1 { (j, x) } else { m },
            );
        return format!(
            "{} taps, max b{}={:.4}, sum {:.4}",
            xs.len(),
            arg + 1,
            max,
            xs.iter().sum::<f64>()
        );
    }
    let inner: Vec<String> = xs.iter().map(|x| fmt_or_dash(*x, 4)).collect();
    format!("[{}]", inner.join(", "))
}

fn print_performance(title: &str, results: &[Results]) {
    println!(
        "\n{title}\nPerformance (iae_late over the second half; ratio to ORACLE's). |dv|: the \
         controller's own v (ctrl) and the plant's true v = f(u_a) (plant, whole run and \
         second half); dv>c / dv>p count samples above dv_max on either side; J_u: \
         sum of e^2 + lambda du^2 over the second half (the actuator-limited variants' cost)"
    );
    println!(
        "{:<28} {:<10} {:>9} {:>9} {:>7} {:>8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>5} {:>5} {:>6}",
        "scenario",
        "controller",
        "iae",
        "iae_late",
        "/ORACLE",
        "J_u late",
        "dv ctrl",
        "dv plnt",
        "late",
        "max|du|",
        "late",
        "u_viol",
        "dv>c",
        "dv>p",
        "time s"
    );
    for (scenario, outcomes) in results {
        let oracle = outcomes
            .iter()
            .find(|o| o.controller == "ORACLE")
            .map_or(f64::NAN, |o| o.metrics.iae_late);
        for o in outcomes {
            let m = &o.metrics;
            println!(
                "{:<28} {:<10} {:>9.2} {:>9.2} {:>7.3} {:>8.3} {:>7} {:>7.4} {:>7.4} {:>7.4} {:>7.4} {:>7} {:>5} {:>5} {:>6.2}",
                scenario.name,
                o.controller,
                m.iae,
                m.iae_late,
                m.iae_late / oracle,
                m.cost_u_late,
                fmt_or_dash(m.max_abs_dv, 4),
                m.max_abs_dv_plant,
                m.max_abs_dv_plant_late,
                m.max_abs_du,
                m.max_abs_du_late,
                if m.u_violation == 0.0 {
                    "0".to_owned()
                } else {
                    format!("{:.1e}", m.u_violation)
                },
                m.dv_violations,
                if scenario.control.dv_max.is_finite() {
                    m.dv_violations_plant.to_string()
                } else {
                    "-".to_owned()
                },
                o.seconds
            );
        }
    }
}

fn print_identification(results: &[Results]) {
    println!(
        "\nIdentification at the end of the run (truth: the final plant; seed: its printed values)"
    );
    println!(
        "{:<24} {:<10} {:>8} {:>8} {:>8} {:<20} {:<18} {:<18} {:>7} {:>8} {:>7}",
        "scenario",
        "controller",
        "a",
        "a true",
        "a seed",
        "b",
        "b true",
        "b seed",
        "d_err",
        "seed d_e",
        "nd/true"
    );
    for (scenario, outcomes) in results {
        let p = &scenario.plant;
        let last = scenario.samples - 1;
        let a_true = p.pole_at(last);
        let f = p.nonlinearity_at(last);
        let n_sets = scenario.control.n_sets;
        let seed = scenario.seed_identified.as_ref();
        let seed_d_error = seed.map_or(f64::NAN, |s| {
            s.d.iter()
                .enumerate()
                .map(|(j, d)| {
                    let c = p.u_min + (p.u_max - p.u_min) * j as f64 / (n_sets - 1) as f64;
                    (d - f.eval(c)).abs()
                })
                .fold(0.0, f64::max)
        });
        for o in outcomes {
            let Some(log) = o.trace.model.as_ref().filter(|l| l.samples() > 0) else {
                println!("{:<24} {:<10} (no model)", scenario.name, o.controller);
                continue;
            };
            let k = log.samples() - 1;
            println!(
                "{:<24} {:<10} {:>8} {:>8.4} {:>8} {:<20} {:<18} {:<18} {:>7} {:>8} {:>3}/{:<3}",
                scenario.name,
                o.controller,
                fmt_list(log.a_at(k)),
                a_true,
                seed.map_or("-".into(), |s| fmt_list(&s.a)),
                fmt_list(log.b_at(k)),
                fmt_list(&[1.0 - a_true, 0.0]),
                seed.map_or("-".into(), |s| fmt_list(&s.b)),
                fmt_or_dash(o.metrics.d_error, 4),
                fmt_or_dash(seed_d_error, 4),
                fmt_or_dash(log.nd[k], 0),
                p.delay
            );
        }
    }
}

/// Issue 8's `varying` criterion: from the third level after each change of
/// τ and the fifth after the change of f, every level's mean |e| over its
/// last 100 samples below 0.012.
fn print_settling(results: &[Results]) {
    const LIMIT: f64 = 0.012;
    println!(
        "\nSettling after plant changes (worst level mean |e|, last 100 samples; limit {LIMIT})"
    );
    for (scenario, outcomes) in results.iter().filter(|(s, _)| !s.plant.changes.is_empty()) {
        for o in outcomes {
            let cells: Vec<String> = o
                .metrics
                .settled_after_changes(scenario, 3, 5)
                .iter()
                .map(|s| {
                    let at = scenario.plant.changes[s.change].at;
                    let verdict = if s.worst < LIMIT { "ok" } else { "NO" };
                    format!(
                        "t={at:.0}: {:.4} over {} levels from #{} {verdict}",
                        s.worst, s.checked, s.from_level
                    )
                })
                .collect();
            println!(
                "{:<24} {:<10} {}",
                scenario.name,
                o.controller,
                cells.join(" | ")
            );
        }
    }
}

fn write_csv(dir: &Path, scenario: &Scenario, outcomes: &[Outcome]) -> std::io::Result<()> {
    let mut header = String::from("t,r");
    for o in outcomes {
        let c = &o.controller;
        let _ = write!(header, ",y_{c},u_{c},v_{c},dv_{c},u_a_{c},v_true_{c}");
        if let Some(log) = &o.trace.model {
            let (na, nb, ns) = log.shape;
            for i in 1..=na {
                let _ = write!(header, ",a{i}_{c}");
            }
            for j in 1..=nb {
                let _ = write!(header, ",b{j}_{c}");
            }
            for j in 1..=ns {
                let _ = write!(header, ",d{j}_{c}");
            }
            let _ = write!(header, ",nd_{c}");
        }
    }
    let mut text = header;
    text.push('\n');
    for k in 0..scenario.samples {
        let _ = write!(
            text,
            "{},{}",
            outcomes.first().map_or(0.0, |o| o.trace.t[k]),
            scenario.reference.at(scenario.time(k))
        );
        for o in outcomes {
            let t = &o.trace;
            let _ = write!(
                text,
                ",{},{},{},{},{},{}",
                t.y[k], t.u[k], t.v[k], t.dv[k], t.u_a[k], t.v_true[k]
            );
            if let Some(log) = &t.model {
                for x in log.a_at(k).iter().chain(log.b_at(k)).chain(log.d_at(k)) {
                    let _ = write!(text, ",{x}");
                }
                let _ = write!(text, ",{}", log.nd[k]);
            }
        }
        text.push('\n');
    }
    std::fs::write(dir.join(format!("{}.csv", scenario.name)), text)
}

fn write_plots(dir: &Path, scenario: &Scenario, outcomes: &[Outcome]) -> std::io::Result<()> {
    let Some(first) = outcomes.first() else {
        return Ok(());
    };
    let t = &first.trace.t;
    let name = &scenario.name;
    let p = &scenario.plant;
    let c = &scenario.control;

    let mut output = Panel::new("set point and output", "t (s)", "y");
    output
        .series
        .push(Series::new("set point", t, &first.trace.r, Stroke::Dashed).coloured(TRUTH));
    let errors: Vec<Vec<f64>> = outcomes
        .iter()
        .map(|o| {
            o.trace
                .r
                .iter()
                .zip(&o.trace.y)
                .map(|(r, y)| r - y)
                .collect()
        })
        .collect();
    let mut error = Panel::new("tracking error e = r - y", "t (s)", "e");
    for (i, (o, e)) in outcomes.iter().zip(&errors).enumerate() {
        output
            .series
            .push(Series::new(&o.controller, t, &o.trace.y, Stroke::Solid).coloured(colour(i)));
        error
            .series
            .push(Series::new(&o.controller, t, e, Stroke::Solid).coloured(colour(i)));
    }
    std::fs::write(
        dir.join(format!("{name}_output.svg")),
        figure(&format!("{name}: output"), &[output, error]).map_err(std::io::Error::other)?,
    )?;

    let mut u = Panel::new("command u", "t (s)", "u");
    u.hlines.push((c.u_min, "u_min".into()));
    u.hlines.push((c.u_max, "u_max".into()));
    let mut v = Panel::new("virtual input v (controllers that have one)", "t (s)", "v");
    let v_min: Vec<f64> = (0..scenario.samples)
        .map(|k| p.nonlinearity_at(k).eval(c.u_min))
        .collect();
    let v_max: Vec<f64> = (0..scenario.samples)
        .map(|k| p.nonlinearity_at(k).eval(c.u_max))
        .collect();
    v.series
        .push(Series::new("f(u_min)", t, &v_min, Stroke::Dashed).coloured(BOUND));
    v.series
        .push(Series::new("f(u_max)", t, &v_max, Stroke::Dashed).coloured(BOUND));
    let mut dv = Panel::new("move dv = v(k) - v(k-1)", "t (s)", "dv");
    dv.hlines.push((c.dv_max, "+dv_max".into()));
    dv.hlines.push((-c.dv_max, "-dv_max".into()));
    for (i, o) in outcomes.iter().enumerate() {
        u.series
            .push(Series::new(&o.controller, t, &o.trace.u, Stroke::Solid).coloured(colour(i)));
        if o.trace.v.iter().any(|x| !x.is_nan()) {
            v.series
                .push(Series::new(&o.controller, t, &o.trace.v, Stroke::Solid).coloured(colour(i)));
            dv.series.push(
                Series::new(&o.controller, t, &o.trace.dv, Stroke::Solid).coloured(colour(i)),
            );
        }
    }
    std::fs::write(
        dir.join(format!("{name}_inputs.svg")),
        figure(&format!("{name}: inputs"), &[u, v, dv]).map_err(std::io::Error::other)?,
    )?;

    // The true f at the cores over time (the ORACLE's consequents are the truth).
    let cores: Vec<f64> = (0..c.n_sets)
        .map(|j| c.u_min + (c.u_max - c.u_min) * j as f64 / (c.n_sets - 1) as f64)
        .collect();
    let truth: Vec<Vec<f64>> = cores
        .iter()
        .map(|&cj| {
            (0..scenario.samples)
                .map(|k| p.nonlinearity_at(k).eval(cj))
                .collect()
        })
        .collect();
    let pole_true: Vec<f64> = (0..scenario.samples).map(|k| p.pole_at(k)).collect();
    let delay_true = vec![p.delay as f64; scenario.samples];
    let mut panels = Vec::new();
    let mut pole = Panel::new("pole a1: identified vs true", "t (s)", "a1");
    pole.series
        .push(Series::new("true", t, &pole_true, Stroke::Dashed).coloured(TRUTH));
    let mut dead = Panel::new("dead time: in use vs true", "t (s)", "nd (samples)");
    dead.series
        .push(Series::new("true", t, &delay_true, Stroke::Dashed).coloured(TRUTH));
    // Per controller with a model: its consequent and pole histories.
    let histories: Vec<ModelHistory> = outcomes
        .iter()
        .enumerate()
        .filter_map(|(i, o)| {
            let log = o.trace.model.as_ref()?;
            let (na, _, ns) = log.shape;
            let d = (0..ns)
                .map(|j| (0..log.samples()).map(|k| log.d_at(k)[j]).collect())
                .collect();
            let a1 = if na > 0 {
                (0..log.samples()).map(|k| log.a_at(k)[0]).collect()
            } else {
                Vec::new()
            };
            Some(ModelHistory {
                colour: colour(i),
                outcome: o,
                d,
                a1,
            })
        })
        .collect();
    for ModelHistory {
        colour: tint,
        outcome: o,
        d,
        a1,
    } in &histories
    {
        if !a1.is_empty() {
            pole.series
                .push(Series::new(&o.controller, t, a1, Stroke::Solid).coloured(*tint));
        }
        if let Some(log) = &o.trace.model {
            dead.series
                .push(Series::new(&o.controller, t, &log.nd, Stroke::Solid).coloured(*tint));
        }
        if o.controller == "ORACLE" || d.is_empty() {
            continue;
        }
        let mut panel = Panel::new(
            &format!(
                "{}: consequents d_j (solid) vs true f(c_j) (dashed)",
                o.controller
            ),
            "t (s)",
            "v",
        );
        for (j, (dj, fj)) in d.iter().zip(&truth).enumerate() {
            panel.series.push(
                Series::new(&format!("d{}", j + 1), t, dj, Stroke::Solid).coloured(colour(j)),
            );
            panel.series.push(
                Series::new(&format!("f(c{})", j + 1), t, fj, Stroke::Dashed).coloured(colour(j)),
            );
        }
        panels.push(panel);
    }
    if panels.is_empty() {
        let mut panel = Panel::new("true f(c_j) (no fuzzy model registered)", "t (s)", "v");
        for (j, fj) in truth.iter().enumerate() {
            panel.series.push(Series::new(
                &format!("f(c{})", j + 1),
                t,
                fj,
                Stroke::Dashed,
            ));
        }
        panels.push(panel);
    }
    panels.push(pole);
    panels.push(dead);
    std::fs::write(
        dir.join(format!("{name}_model.svg")),
        figure(&format!("{name}: identified model"), &panels).map_err(std::io::Error::other)?,
    )
}
