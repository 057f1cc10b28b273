//! A workspace that cannot be allocated is an error, not an abort or a
//! panic: the sizes below overflow `isize` bytes, so the allocator refuses
//! without touching memory (the address-space-limited case is
//! cpp-tests/src/test_alloc_failure.cpp).

use miqp_actuator::{MiqpError, MiqpSettings, MiqpSolver, QpError, QpSettings, QpSolver};

#[test]
fn an_unallocatable_workspace_is_an_error() {
    for (n, m) in [(1 << 31, 0), (16, usize::MAX / 4), (usize::MAX / 2, 1)] {
        assert_eq!(
            QpSolver::new(n, m, QpSettings::default()).err(),
            Some(QpError::OutOfMemory),
            "n = {n}, m = {m}"
        );
        assert_eq!(
            MiqpSolver::new(n, m, MiqpSettings::default()).err(),
            Some(MiqpError::Qp(QpError::OutOfMemory))
        );
    }
    assert!(QpSolver::new(8, 8, QpSettings::default()).is_ok());
}
