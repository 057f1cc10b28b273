//! The stable C ABI of the fuzzy Hammerstein GPC library (`libfhgpc`).
//!
//! A thin layer: null and size checks, conversions, status codes, a
//! thread-local last-error message and a panic boundary at every exported
//! function. The numerics live in the `fhgpc` crate and its building blocks;
//! nothing here computes. The contract is docs/ABI.md; `include/fhgpc.h` is
//! generated from this crate by cbindgen.
#![allow(clippy::missing_safety_doc)] // the safety contract is in each function's C doc

#[cfg(test)]
mod alloc_failure;
mod config;
mod controller;
mod ffi;
mod fuzzy;
mod gpc;
mod identifier;
mod inverse;
mod layout;
mod panic;
mod qp;
mod retune;
mod snapshot;
mod status;
mod status_message;
mod step;

// The constructors' allocation-failure test refuses allocations one by one.
#[cfg(test)]
#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

pub use config::*;
pub use controller::*;
pub use fuzzy::*;
pub use gpc::*;
pub use identifier::*;
pub use inverse::*;
pub use qp::*;
pub use retune::*;
pub use status::*;
pub use status_message::*;
pub use step::*;

/// The ABI version of this header and library.
pub const FHGPC_ABI_VERSION: u32 = 1u32;

static VERSION: &[u8] = concat!(env!("CARGO_PKG_VERSION"), "\0").as_bytes();

/// Returns `FHGPC_ABI_VERSION` of the library actually linked, so a program can
/// check it against the header it was built with.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub extern "C" fn fhgpc_abi_version() -> u32 {
    panic::guard_value(0, || FHGPC_ABI_VERSION)
}

/// The library's version (semantic version of the crate) as a static,
/// NUL-terminated string. Never NULL; the caller must not free it.
///
/// Real-time safe: no allocation, constant time.
#[no_mangle]
pub extern "C" fn fhgpc_version() -> *const libc::c_char {
    VERSION.as_ptr().cast()
}
