//! The fuzzy Hammerstein identifier (hammerstein-rls): arbitrary structure
//! and (u, y) sequences: typed errors, never a panic; the model stays finite.
#![no_main]

use fhgpc_fuzz::Bytes;
use hammerstein_rls::{FhIdentifier, IdentifierSettings, RlsSettings, Structure};
use libfuzzer_sys::fuzz_target;
use ts_fuzzy::Partition;

fuzz_target!(|data: &[u8]| {
    let mut b = Bytes::new(data);
    let structure = Structure {
        na: b.range(0, 4),
        nb: b.range(0, 4),
        nd: b.range(0, 6),
    };
    let Ok(p) = Partition::uniform(0.0, 1.0, b.range(2, 8)) else {
        return;
    };
    let settings = IdentifierSettings {
        rls: RlsSettings {
            lambda: if b.u8() % 2 == 0 { 0.998 } else { b.f64() },
            p0: if b.u8() % 2 == 0 { 1000.0 } else { b.f64() },
            ..RlsSettings::default()
        },
        ..IdentifierSettings::default()
    };
    let Ok(mut id) = FhIdentifier::new(p, structure, settings) else {
        return;
    };
    let (mut u, mut y) = (0.5, 0.0);
    while !b.is_empty() {
        // a plant y = 0.8 y + 0.2 u², with fuzzed samples in between
        let op = b.u8();
        let (uu, yy) = if op & 1 == 0 {
            (u, y)
        } else {
            (b.f64(), b.f64())
        };
        let ok = id.update(uu, yy).is_ok();
        let _ = id.predict_next(b.f64());
        if ok {
            for v in id.a().iter().chain(id.b()).chain(id.d()) {
                assert!(
                    v.is_finite(),
                    "model {:?} {:?} {:?}",
                    id.a(),
                    id.b(),
                    id.d()
                );
            }
        }
        u = f64::from(op >> 1) / 127.0;
        y = 0.8 * y + 0.2 * u * u;
    }
});
