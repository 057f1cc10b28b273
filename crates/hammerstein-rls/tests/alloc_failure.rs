//! Restoring a saved state and setting a prior under a refused allocation:
//! with the `n`-th allocation of the call refused, for every `n` the call
//! makes (`alloc_count::failing_at`; this binary's global allocator is the
//! counting one), [`Identifier::load_state`] and [`Identifier::set_prior`]
//! return [`Error::OutOfMemory`], the process does not abort, and nothing
//! changed: the state saved afterwards is bit for bit the one from before.
//! For an identifier (least squares and instrumental variables) and a
//! dead-time bank, whose prior used to be applied candidate by candidate.

use alloc_count::{allocations_in, failing_at};
use hammerstein_rls::{
    DeadTimeBank, DeadTimeSettings, Error, Estimator, FhIdentifier, Identifier, IdentifierSettings,
    Structure,
};
use ts_fuzzy::Partition;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

/// `y(k) = 0.9 y(k−1) + 0.1 u(k−3)²` under a multi-level input: `(u, y)`.
fn data(n: usize) -> (Vec<f64>, Vec<f64>) {
    let u: Vec<f64> = (0..n).map(|k| ((k * 7919) % 23) as f64 / 22.0).collect();
    let mut y = vec![0.0; n];
    for k in 3..n {
        y[k] = 0.9 * y[k - 1] + 0.1 * u[k - 3] * u[k - 3];
    }
    (u, y)
}

/// The three estimators, each learned from `samples` samples.
fn learned(samples: usize) -> Vec<Box<dyn Identifier>> {
    let p = || Partition::uniform(0.0, 1.0, 5).unwrap();
    let s = Structure {
        na: 1,
        nb: 2,
        nd: 2,
    };
    let iv = IdentifierSettings {
        estimator: Estimator::InstrumentalVariables,
        ..IdentifierSettings::default()
    };
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 3,
        ..DeadTimeSettings::default()
    };
    let mut all: Vec<Box<dyn Identifier>> = vec![
        Box::new(FhIdentifier::new(p(), s, IdentifierSettings::default()).unwrap()),
        Box::new(FhIdentifier::new(p(), s, iv).unwrap()),
        Box::new(DeadTimeBank::new(p(), 1, 2, IdentifierSettings::default(), dt).unwrap()),
    ];
    let (u, y) = data(samples);
    for id in &mut all {
        for k in 1..samples {
            id.update(u[k - 1], y[k]).unwrap();
        }
    }
    all
}

fn saved(id: &dyn Identifier) -> Vec<u64> {
    let mut w = Vec::new();
    id.save_state(&mut w);
    w.iter().map(|x| x.to_bits()).collect()
}

/// Refuses the `n`-th allocation of `op` on `id` for n = 1, 2, … until it
/// succeeds: every refusal must be [`Error::OutOfMemory`] with `id`
/// unchanged. Returns how many allocations the success made.
fn refuse_each(
    what: &str,
    id: &mut dyn Identifier,
    op: impl Fn(&mut dyn Identifier) -> Result<(), Error>,
) -> usize {
    let before = saved(id);
    for n in 1..10_000 {
        match failing_at(n, || op(id)) {
            Ok(()) => return n - 1,
            Err(e) => {
                assert_eq!(e, Error::OutOfMemory, "{what}: allocation {n} refused");
                assert!(
                    saved(id) == before,
                    "{what}: allocation {n} refused, yet changed"
                );
            }
        }
    }
    panic!("{what}: still failing after 10 000 refusals");
}

const WHAT: [&str; 3] = ["least squares", "instrumental variables", "dead-time bank"];

#[test]
fn a_refused_allocation_of_a_load_changes_nothing() {
    // past the start of the IV recursion (50 n = 550 samples)
    let states: Vec<Vec<f64>> = learned(700)
        .iter()
        .map(|id| {
            let mut w = Vec::new();
            id.save_state(&mut w);
            w
        })
        .collect();
    for ((what, mut id), words) in WHAT.into_iter().zip(learned(300)).zip(&states) {
        let load = |id: &mut dyn Identifier| id.load_state(&mut words.iter().copied());
        let total = refuse_each(what, id.as_mut(), load);
        assert!(total >= 3, "{what}: {total} allocations");
        let want: Vec<u64> = words.iter().map(|x| x.to_bits()).collect();
        assert!(saved(id.as_ref()) == want, "{what}: loaded");
    }
}

/// A prior is all or nothing. Before, this failed twice over: the
/// identifier's `Rls::set_state` installed `U` and `D` before allocating
/// `W` (refusing allocation 5 changed the identifier), and the bank set the
/// prior candidate by candidate (refusing allocation 8, the second
/// candidate's first, left the first candidate with the prior).
#[test]
fn a_refused_allocation_of_a_prior_changes_nothing() {
    let (a, b, d) = ([0.8], [0.2, 0.1], [0.0, 0.25, 0.5, 0.75, 1.0]);
    let prior = |id: &mut dyn Identifier| id.set_prior(&a, &b, &d);
    let pairs = learned(300).into_iter().zip(learned(300));
    for (what, (mut id, mut twin)) in WHAT.into_iter().zip(pairs) {
        let total = allocations_in(|| prior(twin.as_mut()).unwrap());
        assert_eq!(refuse_each(what, id.as_mut(), prior), total, "{what}");
        assert!(saved(id.as_ref()) == saved(twin.as_ref()), "{what}: set");
    }
}
