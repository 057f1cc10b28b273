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

use miqp_actuator::{BacklashModes, ModeProblem};

#[path = "../tests/captured/mod.rs"]
mod captured;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args.next().expect("a capture file");
    let pick: Option<usize> = args.next().map(|s| s.parse().expect("a plan index"));
    let text = std::fs::read_to_string(path).expect("a readable capture file");
    for (index, c) in captured::plans(&text).iter().enumerate() {
        if pick.map_or(true, |p| p == index) {
            let v = c.v;
            let mut s = BacklashModes::new(c.hc, v[0], v[1], v[2], v[3]).expect("valid parameters");
            let p = ModeProblem::new(&c.h, &c.f, v[4], v[5]).with_output_rate(v[6]);
            let status = s.solve(&p, Some(&c.incumbent)).expect("valid data");
            println!(
                "plan {index}: {status:?}, leaves solved {} pruned {}, objective {:?}",
                s.leaves(),
                s.pruned(),
                s.objective()
            );
        }
    }
}
