//! The exported reader of the thread's last error message. It runs inside the
//! panic boundary, which itself records messages in `status.rs`, so it lives
//! apart from both and the imports go one way: here → panic → status.

use crate::panic::guard_value;
use crate::status::copy_last_error;

/// Copies the calling thread's last error message into `buf` (at most `len`
/// bytes including the terminating NUL; truncated to fit) and returns the
/// full message length in bytes, without the NUL. With `buf == NULL` or
/// `len == 0` nothing is written and the length is still returned, so a caller
/// can size its buffer. The message is that of the latest call on this thread
/// that returned a status other than `FHGPC_STATUS_OK` (every such call
/// records one; calls returning OK leave it alone); an empty message means
/// none has been recorded on this thread.
///
/// Real-time safe: no allocation.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_last_error_message(buf: *mut libc::c_char, len: usize) -> usize {
    // SAFETY: forwarded caller contract.
    guard_value(0, || unsafe { copy_last_error(buf, len) })
}
