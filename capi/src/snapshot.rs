//! A copy of the controller's diagnostics that other threads read without a
//! lock (issue 17: HMI, OPC and historian readers). A sequence lock over
//! atomic words: the thread that steps the controller publishes into it
//! after its sample, and any number of threads read it at any time. The
//! publisher never waits; a reader retries while a publication is in
//! progress (each one copies ten words).
//!
//! The protocol (Boehm, "Can seqlocks get along with programming language
//! memory models?", 2012): the writer makes the sequence odd, fences
//! (release), stores the words and makes it even with a release store; a
//! reader loads the sequence (acquire), the words, fences (acquire) and
//! loads the sequence again. Equal even values mean no store of the words
//! fell between the two loads: any word the reader saw from a newer
//! publication would order that publication's odd sequence before its
//! second load.

use core::sync::atomic::{fence, AtomicU64, Ordering};

use crate::controller::FhgpcController;
use crate::ffi::{check_struct, size_u32};
use crate::panic::{construct, free, with_ref, Opaque};
use crate::status::{
    fail, try_status, FhgpcStatus, FHGPC_STATUS_BUSY, FHGPC_STATUS_INVALID_INPUT, FHGPC_STATUS_OK,
};
use crate::step::FhgpcDiagnostics;

/// Opaque handle of a diagnostics snapshot (`fhgpc_snapshot_new`/`_free`).
/// Unlike every other handle it may be used by several threads at once: one
/// publishing, any number reading.
pub struct FhgpcSnapshot {
    _private: [u8; 0],
}

/// Words of one publication: `steps`, the six doubles as bits, and the five
/// 32-bit fields packed in pairs.
const WORDS: usize = 10;

/// A reader gives up with `BUSY` after this many attempts, each overlapped
/// by a publication: a bound on its time (~1 ms) even against a publisher
/// that publishes without pause.
const READ_ATTEMPTS: u32 = 1 << 15;

pub(crate) struct Snapshot {
    /// Twice the publications made, plus one while one is in progress.
    sequence: AtomicU64,
    words: [AtomicU64; WORDS],
}

impl Opaque for FhgpcSnapshot {
    type Inner = Snapshot;
}

fn to_words(d: &FhgpcDiagnostics) -> [u64; WORDS] {
    let pair = |lo: u32, hi: u32| u64::from(lo) | (u64::from(hi) << 32);
    [
        d.steps,
        d.w.to_bits(),
        d.v.to_bits(),
        d.dv.to_bits(),
        d.u.to_bits(),
        d.y_pred.to_bits(),
        d.prediction_error.to_bits(),
        pair(d.nd_estimate, d.qp_iterations),
        pair(d.mip_nodes, d.flags),
        u64::from(d.oscillations),
    ]
}

fn from_words(w: &[u64; WORDS]) -> FhgpcDiagnostics {
    let (lo, hi) = (|x: u64| x as u32, |x: u64| (x >> 32) as u32);
    FhgpcDiagnostics {
        struct_size: size_u32::<FhgpcDiagnostics>(),
        steps: w[0],
        w: f64::from_bits(w[1]),
        v: f64::from_bits(w[2]),
        dv: f64::from_bits(w[3]),
        u: f64::from_bits(w[4]),
        y_pred: f64::from_bits(w[5]),
        prediction_error: f64::from_bits(w[6]),
        nd_estimate: lo(w[7]),
        qp_iterations: hi(w[7]),
        mip_nodes: lo(w[8]),
        flags: hi(w[8]),
        oscillations: lo(w[9]),
    }
}

impl Snapshot {
    /// Every word 0 (every field 0, finite) and no publication.
    pub(crate) fn new() -> Self {
        Snapshot {
            sequence: AtomicU64::new(0),
            words: core::array::from_fn(|_| AtomicU64::new(0)),
        }
    }

    /// Publishes `d`. One publisher per snapshot: the sequence's
    /// read-modify-write is not atomic across two publishers.
    pub(crate) fn publish(&self, d: &FhgpcDiagnostics) {
        let s = self.sequence.load(Ordering::Relaxed);
        self.sequence.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (slot, x) in self.words.iter().zip(to_words(d)) {
            slot.store(x, Ordering::Relaxed);
        }
        self.sequence.store(s.wrapping_add(2), Ordering::Release);
    }

    /// The last publication and the number of publications, or `None` when
    /// every one of [`READ_ATTEMPTS`] attempts overlapped a publication.
    pub(crate) fn read(&self) -> Option<(FhgpcDiagnostics, u64)> {
        for _ in 0..READ_ATTEMPTS {
            let before = self.sequence.load(Ordering::Acquire);
            if before & 1 == 0 {
                let words = core::array::from_fn(|i| self.words[i].load(Ordering::Relaxed));
                fence(Ordering::Acquire);
                if self.sequence.load(Ordering::Relaxed) == before {
                    return Some((from_words(&words), before / 2));
                }
            }
            core::hint::spin_loop();
        }
        None
    }
}

/// Creates a snapshot; every field reads 0 until the first publication. On
/// success `*out` is a new handle (free it with `fhgpc_snapshot_free` once
/// no thread uses it), on failure NULL.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER`; `OUT_OF_MEMORY`; `INTERNAL`.
///
/// Not real-time safe: allocates.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_snapshot_new(out: *mut *mut FhgpcSnapshot) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe { construct(out, || Ok(Snapshot::new())) }
}

/// Frees a snapshot; NULL is a no-op. No thread may use it during or after
/// the call.
///
/// Not real-time safe: frees memory.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_snapshot_free(snap: *mut FhgpcSnapshot) {
    // SAFETY: forwarded caller contract.
    unsafe { free(snap) }
}

/// Publishes the diagnostics of `ctrl`'s last sample (what
/// `fhgpc_controller_diagnostics` returns) into `snap`. Called by the
/// thread that steps `ctrl`, after its step; one publishing thread per
/// snapshot. Never waits for a reader.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`snap` or `ctrl`); `INTERNAL`.
///
/// Real-time safe: no allocation, constant time (ten atomic stores).
#[no_mangle]
pub unsafe extern "C" fn fhgpc_snapshot_publish(
    snap: *const FhgpcSnapshot,
    ctrl: *const FhgpcController,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(ctrl, |c| {
            let d = FhgpcDiagnostics::from(&c.diagnostics());
            with_ref(snap, |s| {
                s.publish(&d);
                FHGPC_STATUS_OK
            })
        })
    }
}

/// Reads the last publication of `snap` into `*out` (`out->struct_size`
/// must be `sizeof(FhgpcDiagnostics)`) and, if `publications` is not NULL,
/// the number of publications so far into `*publications` (0: nothing
/// published yet, every field of `*out` 0). Any thread, any number at once,
/// while another thread publishes: the copy is always one whole publication.
///
/// Returns `FHGPC_STATUS_OK`; `NULL_POINTER` (`snap` or `out`);
/// `INVALID_INPUT` (unknown struct size); `BUSY` (every one of 32768
/// attempts overlapped a publication, about 1 ms: nothing written, try
/// again); `INTERNAL`.
///
/// Real-time safe: no allocation; bounded time, it never waits for a lock.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_snapshot_read(
    snap: *const FhgpcSnapshot,
    out: *mut FhgpcDiagnostics,
    publications: *mut u64,
) -> FhgpcStatus {
    // SAFETY: forwarded caller contract.
    unsafe {
        with_ref(snap, |s| {
            try_status!(check_struct(
                out,
                FHGPC_STATUS_INVALID_INPUT,
                "snapshot_read: out is NULL",
                "snapshot_read: out->struct_size is not sizeof(FhgpcDiagnostics)",
            ));
            let Some((d, n)) = s.read() else {
                return fail(
                    FHGPC_STATUS_BUSY,
                    "snapshot_read: publications overlapped every attempt",
                );
            };
            // SAFETY: non-NULL and of the size this library knows.
            out.write(d);
            if !publications.is_null() {
                // SAFETY: a non-NULL caller pointer to a writable u64.
                publications.write(n);
            }
            FHGPC_STATUS_OK
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field a function of k, so that a copy mixing two publications
    /// is seen.
    fn diagnostics(k: u64) -> FhgpcDiagnostics {
        let x = k as f64;
        let n = k as u32;
        FhgpcDiagnostics {
            struct_size: size_u32::<FhgpcDiagnostics>(),
            steps: k,
            w: x,
            v: -x,
            dv: 2.0 * x,
            u: x + 0.5,
            y_pred: x * 3.0,
            prediction_error: -2.0 * x,
            nd_estimate: n,
            qp_iterations: n.wrapping_add(1),
            mip_nodes: n.wrapping_add(2),
            flags: n.wrapping_add(3),
            oscillations: n.wrapping_add(4),
        }
    }

    fn same(a: &FhgpcDiagnostics, b: &FhgpcDiagnostics) -> bool {
        to_words(a) == to_words(b) && a.struct_size == b.struct_size
    }

    #[test]
    fn words_round_trip_every_field() {
        let d = diagnostics(0xdead_beef_1234);
        assert!(same(&from_words(&to_words(&d)), &d));
        let s = Snapshot::new();
        let (zero, n) = s.read().unwrap();
        assert_eq!((n, zero.steps, zero.flags, zero.w), (0, 0, 0, 0.0));
        s.publish(&d);
        let (got, n) = s.read().unwrap();
        assert_eq!(n, 1);
        assert!(same(&got, &d));
    }

    /// One publisher, three readers: no reader ever sees a copy that mixes
    /// two publications, and the publication count never goes back.
    #[test]
    fn concurrent_readers_see_whole_publications() {
        let s = Snapshot::new();
        let done = core::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let readers: Vec<_> = (0..3)
                .map(|_| {
                    scope.spawn(|| {
                        let (mut reads, mut last) = (0u64, 0u64);
                        while !done.load(Ordering::Relaxed) || reads < 1000 {
                            if let Some((d, n)) = s.read() {
                                assert!(same(&d, &diagnostics(d.steps)), "torn: {d:?}");
                                assert!(n >= last, "publications went back");
                                assert!(n == 0 || d.steps == n, "{} vs {n}", d.steps);
                                last = n;
                                reads += 1;
                            }
                        }
                        reads
                    })
                })
                .collect();
            for k in 1..=2_000_000u64 {
                s.publish(&diagnostics(k));
            }
            done.store(true, Ordering::Relaxed);
            for r in readers {
                assert!(r.join().unwrap() >= 1000);
            }
        });
        assert_eq!(s.read().unwrap().1, 2_000_000);
    }
}
