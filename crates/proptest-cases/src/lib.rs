//! The number of cases a property test runs: its own count (what CI runs,
//! from the fixed seed of `scripts/test`) times `FHGPC_PROPTEST_MULTIPLIER`
//! when set (an integer >= 1; `scripts/proptest-explore` sets it, with a
//! fresh seed, to search new cases). proptest's own `PROPTEST_CASES` cannot
//! do this: a test that names its count overrides it.
//!
//! ```
//! // without the variable, the test's own count
//! if std::env::var_os("FHGPC_PROPTEST_MULTIPLIER").is_none() {
//!     assert_eq!(proptest_cases::cases(300), 300);
//! }
//! ```

/// `base` times the multiplier; an unset, unreadable or zero multiplier
/// counts as 1 (a typo must not silently run fewer cases than CI).
pub fn cases(base: u32) -> u32 {
    let k = std::env::var("FHGPC_PROPTEST_MULTIPLIER")
        .ok()
        .and_then(|v| v.trim().parse::<u32>().ok())
        .unwrap_or(1)
        .max(1);
    base.saturating_mul(k)
}
