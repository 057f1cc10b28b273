//! The soak of `examples/soak.rs` (10⁷ samples, by hand) shortened to
//! 2·10⁵ samples for the test command: the same checks, with the first and
//! the last 10⁵ samples as the stretches compared for drift.

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

#[test]
fn two_hundred_thousand_samples_keep_every_check() {
    // the allocation check can fail only where the counter counts
    assert!(alloc_count::allocations_in(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
    let report = fhgpc_sim::soak(200_000);
    println!("{report}");
    assert!(report.passed(), "{report}");
    assert_eq!(
        report.held, 0,
        "a false outlier alarm on a plant without outliers"
    );
}
