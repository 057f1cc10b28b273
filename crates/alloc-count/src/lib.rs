//! Test support shared by the workspace's no-allocation tests: a global
//! allocator that counts the allocations made on the calling thread while a
//! closure runs, and refuses the `n`-th of them on request (the
//! allocation-failure tests of the constructors, [`failing_at`]).
//!
//! Counting is per thread and only inside [`allocations_in`]: the test
//! harness allocates on its own threads at any time, and a global counter
//! turned that into spurious failures under load.
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: alloc_count::Counting = alloc_count::Counting;
//!
//! assert_eq!(alloc_count::allocations_in(|| per_sample_call()), 0);
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
    /// The count at which an allocation is refused; 0 = none.
    static FAIL_AT: Cell<usize> = const { Cell::new(0) };
}

/// Counts an allocation; whether it is to be refused.
fn count() -> bool {
    // `try_with`: the allocator may run while the thread's locals are torn down.
    COUNTING
        .try_with(|on| {
            on.get()
                && COUNT
                    .try_with(|n| {
                        n.set(n.get() + 1);
                        FAIL_AT.try_with(|f| f.get() == n.get()).unwrap_or(false)
                    })
                    .unwrap_or(false)
        })
        .unwrap_or(false)
}

/// The system allocator, counting allocations and reallocations of the
/// thread that is inside [`allocations_in`] or [`failing_at`].
pub struct Counting;

// SAFETY: every call is forwarded unchanged to the system allocator, or
// refused with a null pointer, which `GlobalAlloc` allows.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if count() {
            return std::ptr::null_mut();
        }
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if count() {
            return std::ptr::null_mut();
        }
        System.alloc_zeroed(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if count() {
            return std::ptr::null_mut();
        }
        System.realloc(ptr, layout, new_size)
    }
}

/// Runs `f` and returns how many allocations it made on this thread (only
/// meaningful in a binary whose `#[global_allocator]` is [`Counting`]).
pub fn allocations_in(f: impl FnOnce()) -> usize {
    let before = COUNT.with(Cell::get);
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    COUNT.with(Cell::get) - before
}

/// Runs `f` with the `n`-th allocation (or reallocation) it makes on this
/// thread refused (`n ≥ 1`), and returns what `f` returned: code that
/// allocates fallibly gets its error, code that does not aborts the
/// process (only meaningful with [`Counting`] as the global allocator).
pub fn failing_at<R>(n: usize, f: impl FnOnce() -> R) -> R {
    FAIL_AT.with(|at| at.set(COUNT.with(Cell::get) + n));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    FAIL_AT.with(|at| at.set(0));
    r
}
