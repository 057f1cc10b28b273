//! Solves the backlash plans of a capture file once each (the format of
//! `tests/data/backlash_plans.txt`), for the instruction count of one plan:
//!
//! ```text
//! cargo build --release -p miqp-actuator --example captured_plans
//! valgrind --tool=callgrind --toggle-collect='miqp_actuator::backlash_modes::BacklashModes::solve' \
//!     target/release/examples/captured_plans crates/miqp-actuator/tests/data/backlash_worst_plans.txt INDEX
//! ```
//!
//! (`INDEX` the plan's position in the file, all plans without it). Prints
//! each plan's status, leaves solved and pruned, and objective.

use miqp_actuator::{BacklashModes, Mode, ModeProblem};

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a capture file");
    let pick: Option<usize> = args.next().map(|s| s.parse().expect("a plan index"));
    let text = std::fs::read_to_string(path).expect("a readable capture file");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let values = |l: &str, tag: &str| -> Vec<f64> {
        l.strip_prefix(tag)
            .expect("a tagged line")
            .split_whitespace()
            .map(|v| v.parse().expect("a number"))
            .collect()
    };
    let mut index = 0;
    while let Some(head) = lines.next() {
        let t: Vec<&str> = head.split_whitespace().collect();
        let hc: usize = t[1].parse().expect("hc");
        let v: Vec<f64> = t[2..9]
            .iter()
            .map(|x| x.parse().expect("a number"))
            .collect();
        let incumbent: Vec<Mode> = t[9]
            .chars()
            .map(|c| match c {
                's' => Mode::Stay,
                'u' => Mode::Up,
                _ => Mode::Down,
            })
            .collect();
        let h = values(lines.next().expect("H"), "H ");
        let f = values(lines.next().expect("F"), "F ");
        if pick.map_or(true, |p| p == index) {
            let mut s = BacklashModes::new(hc, v[0], v[1], v[2], v[3]).expect("valid parameters");
            let p = ModeProblem::new(&h, &f, v[4], v[5]).with_output_rate(v[6]);
            let status = s.solve(&p, Some(&incumbent)).expect("valid data");
            println!(
                "plan {index}: {status:?}, leaves solved {} pruned {}, objective {:?}",
                s.leaves(),
                s.pruned(),
                s.objective()
            );
        }
        index += 1;
    }
}
