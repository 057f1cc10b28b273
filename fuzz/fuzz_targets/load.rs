//! Controller::load from arbitrary bytes (mostly rejected by the header or
//! the checksum) and from a real state whose payload words the fuzzer
//! alters and the target re-seals (so the decoding of inconsistent words
//! is reached): an error, or a controller that runs within its limits.
#![no_main]

use fhgpc::{Config, Controller};
use fhgpc_fuzz::run_clean;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

/// The state format's frame (fhgpc's persist.rs): 20 header bytes, the
/// payload, a CRC-32 of everything before it.
const HEADER: usize = 20;

/// Written here, not taken from fhgpc: the target must not trust the code
/// under test to seal what it then checks.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A controller's state after some closed-loop samples, with backlash and
/// dead-time estimation so that every component has a part.
fn reference() -> &'static [u8] {
    static STATE: OnceLock<Vec<u8>> = OnceLock::new();
    STATE.get_or_init(|| {
        let cfg = Config {
            nd: 1,
            nd_max: 3,
            hp: 8,
            hc: 2,
            backlash: 0.05,
            dv_max: 0.2,
            ..Config::default()
        };
        let mut c = Controller::new(cfg).expect("valid");
        run_clean(&mut c, 120);
        let mut buf = vec![0u8; c.save_len()];
        let n = c.save_into(&mut buf).expect("fits");
        buf.truncate(n);
        buf
    })
}

fuzz_target!(|data: &[u8]| {
    let loaded = match data.first() {
        Some(&tag) if tag & 1 == 1 => {
            let mut buf = reference().to_vec();
            let end = buf.len() - 4;
            // (position, byte) pairs xor'ed into the payload
            for pair in data[1..].chunks_exact(3) {
                let pos = usize::from(u16::from_le_bytes([pair[0], pair[1]]));
                let i = HEADER + pos % (end - HEADER);
                buf[i] ^= pair[2];
            }
            let crc = crc32(&buf[..end]);
            buf[end..].copy_from_slice(&crc.to_le_bytes());
            Controller::load(&buf)
        }
        _ => Controller::load(data),
    };
    if let Ok(mut c) = loaded {
        run_clean(&mut c, 30);
    }
});
