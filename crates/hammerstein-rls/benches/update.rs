//! One full identifier update (RLS + bias-free projection + extraction) and
//! the dead-time bank, on a chapter 5-like record.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use hammerstein_rls::{
    DeadTimeBank, DeadTimeSettings, FhIdentifier, IdentifierSettings, Structure,
};
use ts_fuzzy::Partition;

mod record;
use record::record;

fn bench_update(c: &mut Criterion) {
    for (na, nb, ns) in [(1usize, 2usize, 6usize), (2, 3, 10)] {
        let (u, y) = record(4000, 10);
        let p = Partition::uniform(0.0, 1.0, ns).unwrap();
        let structure = Structure { na, nb, nd: 10 };
        let mut id = FhIdentifier::new(p, structure, IdentifierSettings::default()).unwrap();
        // Warm: the steady-state cost, not the first projections from scratch.
        for k in 1..3000 {
            id.update(u[k - 1], y[k]).unwrap();
        }
        let mut k = 3000;
        c.bench_function(&format!("update na={na} nb={nb} sets={ns}"), |bch| {
            bch.iter(|| {
                let r = id.update(black_box(u[k - 1]), black_box(y[k])).unwrap();
                k = if k + 1 < u.len() { k + 1 } else { 3000 };
                r
            })
        });
    }
}

fn bench_bank(c: &mut Criterion) {
    let (u, y) = record(4000, 10);
    let p = Partition::uniform(0.0, 1.0, 6).unwrap();
    let dt = DeadTimeSettings {
        nd_min: 0,
        nd_max: 15,
        ..DeadTimeSettings::default()
    };
    let mut bank = DeadTimeBank::new(p, 1, 2, IdentifierSettings::default(), dt).unwrap();
    for k in 1..3000 {
        bank.update(u[k - 1], y[k]).unwrap();
    }
    let mut k = 3000;
    c.bench_function("dead-time bank, 16 candidates (na=1 nb=2 sets=6)", |bch| {
        bch.iter(|| {
            let r = bank.update(black_box(u[k - 1]), black_box(y[k])).unwrap();
            k = if k + 1 < u.len() { k + 1 } else { 3000 };
            r
        })
    });
}

fn bench_construction(c: &mut Criterion) {
    // Set-up kept out of the timings above; reported for completeness.
    c.bench_function("construct na=1 nb=2 sets=6", |bch| {
        bch.iter_batched(
            || Partition::uniform(0.0, 1.0, 6).unwrap(),
            |p| {
                FhIdentifier::new(
                    p,
                    Structure {
                        na: 1,
                        nb: 2,
                        nd: 10,
                    },
                    IdentifierSettings::default(),
                )
            },
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, bench_update, bench_bank, bench_construction);
criterion_main!(benches);
