//! The controller, with its defaults, on a randomised family of plants
//! nobody tuned for, against the same GPC with the exact plant model.
//!
//! ```text
//! cargo run --release -p fhgpc-sim --example robustness [PLANTS]
//! ROBUSTNESS_CASE="inverse" cargo run --release -p fhgpc-sim --example robustness
//! ROBUSTNESS_SEED=17 ROBUSTNESS_TRACE=1 cargo run --release -p fhgpc-sim --example robustness
//! ```
//!
//! Each seed `0 … PLANTS−1` (default 240) draws a new plant
//! ([`fhgpc_sim::FamilyPlant`]): one of seven static maps, a first-order,
//! second-order, underdamped (ζ ≥ 0.3) or inverse-response (undershoot
//! ratio up to 20) linear part, a dead time of 0–20 samples told or not,
//! an actuator rate limit or lag nobody tells the controller about, a drift
//! of the map's gain up to ±50 %, noise up to 2 % of the range, dropouts and
//! output steps, and ten set-point levels over the range. The controller is
//! told what a user states: the orders of the linear part, the dead time
//! where known, the actuator range, the tuning of the old robustness table
//! (hc 2, λ 0.1, dv_max 0.1) and a prediction horizon from a step test
//! (1.5 dominant time constants, 15–60 samples). The ORACLE (the same GPC with
//! the exact linear part, dead time and map, [`fhgpc_sim::FamilyOracle`])
//! runs the same plant with the same noise.
//!
//! Figures, over the second half of each run (after learning): a level
//! settles when the mean |r − x| over its last 100 samples (x the noise-free
//! output) is below 2 % of the range; a run ends in a sustained oscillation
//! when the loop monitor's detector ([`fhgpc::OscillationDetector`], ten
//! lobes of the error `r − y` of mean |e| above max(3σ, 0.5 % of the range)
//! within the last 800 samples) is up at its last sample; the iae ratio is
//! the controller's iae over the ORACLE's.
//!
//! **Split**: even seeds are the tuning half, odd seeds the held-out half;
//! decisions about the controller are taken on even-seed figures only.
//! `ROBUSTNESS_CASE` keeps the plants whose description contains it,
//! `ROBUSTNESS_SEED` one plant (with `ROBUSTNESS_TRACE=1`, every 25th
//! sample), `ROBUSTNESS_LIST=1` prints one line per plant,
//! `ROBUSTNESS_MONITOR=off` switches the loop monitor off.
//!
//! Where the dead time is not told, the user says so: `nd = 0`, `nd_max =`
//! [`fhgpc::ND_UNKNOWN`], which the controller resolves to the prediction
//! horizon (the dead-time bank over `0..=hp`; a dead time beyond the
//! horizon leaves no predicted output that a move reaches;
//! `ROBUSTNESS_ND_BOUND=hp` is the same). `ROBUSTNESS_ND_BOUND=20` has the
//! user state a bound instead (`nd_max = 20`), `ROBUSTNESS_ND_BOUND=0` none
//! (`nd_max = 0`: a dead time of zero, as a user who leaves the default
//! tells it).

use fhgpc::{Tuning, ND_UNKNOWN};
use fhgpc_sim::{
    family_controller, run_family, Dynamics, FamilyActuator as Actuator, FamilyOutcome as Outcome,
    FamilyPlant,
};

fn main() {
    let plants: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(240);
    let only = std::env::var("ROBUSTNESS_CASE").ok();
    let one: Option<u64> = std::env::var("ROBUSTNESS_SEED")
        .ok()
        .and_then(|s| s.parse().ok());
    let trace = std::env::var("ROBUSTNESS_TRACE").is_ok_and(|t| t == "1");
    let nd_bound = std::env::var("ROBUSTNESS_ND_BOUND").ok();
    let nd_bound = Some(match nd_bound.as_deref() {
        None | Some("hp") => ND_UNKNOWN,
        Some(n) => n
            .parse()
            .expect("ROBUSTNESS_ND_BOUND is a number of samples or hp"),
    });
    let list = std::env::var("ROBUSTNESS_LIST").is_ok_and(|t| t == "1");
    let monitor = std::env::var("ROBUSTNESS_MONITOR").map_or(true, |m| m != "off");
    let start = std::time::Instant::now();
    let mut rows = Vec::new();
    for seed in one.map_or(0..plants, |s| s..s + 1) {
        let plant = FamilyPlant::draw(seed);
        let text = plant.describe();
        if only.as_deref().is_some_and(|o| !text.contains(o)) {
            continue;
        }
        if one.is_some() {
            println!("{text}");
        }
        let tuning = Tuning {
            oscillation_monitor: monitor,
            ..Tuning::default()
        };
        let mut c = family_controller(&plant, tuning, nd_bound);
        let traced = trace && one.is_some();
        let mine = run_family(&plant, &mut c, &mut |k, r, y, u| {
            if traced && k % 25 == 0 {
                eprintln!("{k} r {r:.3} y {y:.3} u {u:.3}");
            }
        });
        let best = run_family(&plant, &mut plant.oracle(), &mut |_, _, _, _| {});
        if one.is_some() || list {
            println!(
                "{seed} {} | FHGPC settled {:?} oscillating {} iae_late {:.2}; ORACLE settled {:?} oscillating {} iae_late {:.2}",
                plant.family(), mine.settled, mine.oscillating, mine.iae_late, best.settled, best.oscillating, best.iae_late
            );
        }
        rows.push((plant, mine, best));
    }
    for (half, name) in [
        (0, "tuning half (even seeds)"),
        (1, "held-out half (odd seeds)"),
    ] {
        let part: Vec<_> = rows.iter().filter(|r| r.0.seed % 2 == half).collect();
        if part.is_empty() {
            continue;
        }
        println!("\n### {name}: {} plants\n", part.len());
        table(&part);
    }
    eprintln!(
        "{} plants in {:.1} s",
        rows.len(),
        start.elapsed().as_secs_f64()
    );
}

type Row = (FamilyPlant, Outcome, Outcome);

/// The groups of the table: each linear family, each map, each fault.
/// A row of the table: its name and which plants it holds.
type Group = (&'static str, Box<dyn Fn(&FamilyPlant) -> bool>);

fn groups() -> Vec<Group> {
    let mut g: Vec<Group> = Vec::new();
    for d in [
        Dynamics::First,
        Dynamics::Second,
        Dynamics::Underdamped,
        Dynamics::Inverse,
    ] {
        g.push((d.name(), Box::new(move |p: &FamilyPlant| p.dynamics == d)));
    }
    for m in [
        "square root",
        "sigmoid",
        "exponential",
        "logarithmic",
        "dead zone",
        "decreasing",
        "nearly linear",
    ] {
        g.push((m, Box::new(move |p: &FamilyPlant| p.map.name() == m)));
    }
    g.push((
        "dead time told",
        Box::new(|p: &FamilyPlant| p.delay_told && p.delay > 0),
    ));
    g.push((
        "dead time not told",
        Box::new(|p: &FamilyPlant| !p.delay_told && p.delay > 0),
    ));
    g.push((
        "actuator rate limit",
        Box::new(|p: &FamilyPlant| matches!(p.actuator, Actuator::RateLimit(_))),
    ));
    g.push((
        "actuator lag",
        Box::new(|p: &FamilyPlant| matches!(p.actuator, Actuator::Lag(_))),
    ));
    g.push((
        "gain drift > 25 %",
        Box::new(|p: &FamilyPlant| p.drift.abs() > 0.25),
    ));
    g.push(("noise > 1 %", Box::new(|p: &FamilyPlant| p.noise > 0.01)));
    g.push(("dropouts", Box::new(|p: &FamilyPlant| p.dropout > 0.0)));
    g.push((
        "output steps",
        Box::new(|p: &FamilyPlant| !p.steps.is_empty()),
    ));
    g.push(("all", Box::new(|_| true)));
    g
}

fn table(rows: &[&Row]) {
    println!(
        "| plants | n | levels settled | where ORACLE settles | ORACLE settled | oscillating at the end (ORACLE) | only FHGPC oscillates | iae ratio median | p90 |\n|---|---|---|---|---|---|---|---|---|"
    );
    for (name, pick) in groups() {
        let sel: Vec<&&Row> = rows.iter().filter(|r| pick(&r.0)).collect();
        if sel.is_empty() {
            continue;
        }
        let (mut mine, mut best, mut both, mut best_n, mut total) = (0, 0, 0, 0, 0);
        let (mut osc, mut osc_best, mut osc_only) = (0, 0, 0);
        let mut ratios = Vec::new();
        for (_, m, b) in &sel {
            for (sm, sb) in m.settled.iter().zip(&b.settled) {
                total += 1;
                mine += usize::from(*sm);
                best += usize::from(*sb);
                if *sb {
                    best_n += 1;
                    both += usize::from(*sm);
                }
            }
            osc += usize::from(m.oscillating);
            osc_best += usize::from(b.oscillating);
            osc_only += usize::from(m.oscillating && !b.oscillating);
            ratios.push(m.iae_late / b.iae_late.max(1e-12));
        }
        ratios.sort_by(f64::total_cmp);
        let q = |p: f64| ratios[((ratios.len() - 1) as f64 * p).round() as usize];
        println!(
            "| {name} | {} | {mine}/{total} ({:.1} %) | {both}/{best_n} ({:.1} %) | {best}/{total} | {osc} ({osc_best}) | {osc_only} | {:.2} | {:.2} |",
            sel.len(),
            100.0 * mine as f64 / total as f64,
            100.0 * both as f64 / best_n.max(1) as f64,
            q(0.5),
            q(0.9),
        );
    }
}
