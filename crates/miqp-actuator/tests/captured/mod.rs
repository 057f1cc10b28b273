//! The capture files of backlash plans (`tests/data/backlash_plans.txt`,
//! `tests/data/backlash_worst_plans.txt`), read by the tests and by
//! `examples/captured_plans.rs`: one parser for both.
//!
//! A plan is three lines, `plan hc u_min u_max w du u_c_prev u_a_prev
//! du_a_max MODES` (MODES one of `s`, `u`, `d` per move: the incumbent),
//! `H …` (row-major) and `F …`; lines starting with `#` are comments.

use miqp_actuator::Mode;

/// One captured plan.
pub struct CapturedPlan {
    pub hc: usize,
    /// `u_min, u_max, w, du, u_c_prev, u_a_prev, du_a_max`.
    pub v: [f64; 7],
    pub incumbent: Vec<Mode>,
    pub h: Vec<f64>,
    pub f: Vec<f64>,
}

/// The plans of a capture file, in order; panics on a malformed one (the
/// files are the project's own).
pub fn plans(text: &str) -> Vec<CapturedPlan> {
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let values = |l: Option<&str>, tag: &str| -> Vec<f64> {
        l.and_then(|l| l.strip_prefix(tag))
            .expect("a tagged line")
            .split_whitespace()
            .map(|x| x.parse().expect("a number"))
            .collect()
    };
    let mut plans = Vec::new();
    while let Some(head) = lines.next() {
        let t: Vec<&str> = head.split_whitespace().collect();
        assert_eq!(t[0], "plan", "a plan line");
        let mut v = [0.0; 7];
        for (x, s) in v.iter_mut().zip(&t[2..9]) {
            *x = s.parse().expect("a number");
        }
        plans.push(CapturedPlan {
            hc: t[1].parse().expect("hc"),
            v,
            incumbent: t[9]
                .chars()
                .map(|c| match c {
                    's' => Mode::Stay,
                    'u' => Mode::Up,
                    _ => Mode::Down,
                })
                .collect(),
            h: values(lines.next(), "H "),
            f: values(lines.next(), "F "),
        });
    }
    plans
}
