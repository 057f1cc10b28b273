//! The per-sample calls allocate nothing: a counting global allocator (this
//! binary only) checks every call that the controller makes per sample.

use ts_fuzzy::{
    monotone_projection_into, monotone_projection_mut, Direction, GridModel, MonotoneWorkspace,
    Partition, SingletonModel,
};

use alloc_count::allocations_in;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn the_counter_sees_an_allocation() {
    // Guards the test below against a counter that never counts.
    let n = allocations_in(|| {
        std::hint::black_box(vec![1.0f64; 8]);
    });
    assert_eq!(n, 1);
}

#[test]
fn per_sample_calls_do_not_allocate() {
    let uniform = Partition::uniform(0.0, 5.0, 6).unwrap();
    let general = Partition::new(vec![0.0, 0.3, 1.0, 2.2, 3.0, 5.0]).unwrap();
    let d = [0.0, 2.0, 1.0, 3.0, 2.5, 6.0];
    let mut models: Vec<SingletonModel> = [uniform, general]
        .into_iter()
        .map(|p| SingletonModel::new(p, d.to_vec()).unwrap())
        .collect();
    let grid = GridModel::affine(
        vec![
            Partition::uniform(0.0, 1.0, 3).unwrap(),
            Partition::new(vec![0.0, 0.5, 2.0]).unwrap(),
        ],
        (0..27).map(f64::from).collect(),
    )
    .unwrap();
    let weights = [1.0, 2.0, 1.0, 0.5, 1.0, 1.0];
    let mut work = MonotoneWorkspace::new(6).unwrap();
    let mut out = [0.0; 6];
    let mut dense = [0.0; 6];
    let mut beta = [0.0; 9];
    let mut values = d;
    let points = [-1.0, 0.0, 0.3, 1.0, 2.9, 5.0, 7.0, f64::NAN];
    let mut sink = 0.0;
    let n = allocations_in(|| {
        for m in &mut models {
            for &u in &points {
                sink += m.eval(u) + m.slope(u);
                sink += m.try_eval(u).unwrap_or(0.0) + m.try_slope(u).unwrap_or(0.0);
                let mu = m.partition().membership(u);
                sink += mu.weights[0] + mu.index as f64;
                sink += m
                    .partition()
                    .try_membership(u)
                    .map_or(0.0, |mu| mu.weights[1]);
                sink += m.partition().segment(u) as f64;
                m.partition().memberships_into(u, &mut dense).unwrap();
                sink += dense[0] + m.range().0;
            }
            sink += m.is_monotone(Direction::Increasing, true) as u8 as f64;
            m.project_monotone_mut(Some(&weights), Direction::Increasing, &mut work)
                .unwrap();
            m.set_consequents(&d).unwrap();
        }
        monotone_projection_into(&d, None, Direction::Decreasing, &mut out, &mut work).unwrap();
        monotone_projection_mut(
            &mut values,
            Some(&weights),
            Direction::Increasing,
            &mut work,
        )
        .unwrap();
        for &u in &points {
            sink += grid.eval(&[u, 0.7]).unwrap() + grid.try_eval(&[0.2, u]).unwrap_or(0.0);
            grid.rule_weights_into(&[u, 0.7], &mut beta).unwrap();
            sink += beta[4];
        }
    });
    std::hint::black_box(sink);
    assert_eq!(n, 0);
}
