//! The versioned, checksummed binary encoding of a controller's state.
//!
//! Layout: magic `b"FHGPCST\0"`, format version (u32 LE), payload length
//! (u64 LE), payload, CRC-32 (IEEE, u32 LE) of everything before it. The
//! payload is a sequence of little-endian `u64`/`f64` words written and read
//! in one fixed order by [`Writer`] and [`Reader`]; a reader that runs out of
//! words, or finds words left over, reports a corrupt buffer.

use core::fmt;

const MAGIC: &[u8; 8] = b"FHGPCST\0";
/// Bumped whenever the payload's order or meaning changes.
pub(crate) const FORMAT_VERSION: u32 = 3;
const HEADER: usize = 8 + 4 + 8;
const TRAILER: usize = 4;

/// Why a saved state could not be loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadError {
    /// Shorter than its header says, or than any state can be.
    Truncated,
    /// Not a state written by this library.
    BadMagic,
    /// Written by another format version.
    UnsupportedVersion(u32),
    /// The checksum does not match: the buffer was altered.
    Checksum,
    /// Well formed but inconsistent (wrong sizes, values out of range).
    Corrupt(&'static str),
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Truncated => f.write_str("saved state is truncated"),
            LoadError::BadMagic => f.write_str("not a saved fhgpc controller state"),
            LoadError::UnsupportedVersion(v) => write!(f, "unsupported state format version {v}"),
            LoadError::Checksum => f.write_str("saved state checksum mismatch (corrupted)"),
            LoadError::Corrupt(what) => write!(f, "saved state is inconsistent: {what}"),
        }
    }
}

impl std::error::Error for LoadError {}

/// CRC-32 (IEEE 802.3, reflected, as zlib), bitwise: the state is small and
/// saved rarely, so a table buys nothing.
pub(crate) fn crc32(bytes: &[u8]) -> u32 {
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

/// Encodes `words` as header, payload and checksum into `buf`; returns the
/// bytes needed, writing nothing when `buf` is shorter than that.
pub(crate) fn encode(words: &[f64], buf: &mut [u8]) -> Result<usize, usize> {
    let total = encoded_len(words.len());
    if buf.len() < total {
        return Err(total);
    }
    let payload = words.len() * 8;
    buf[..8].copy_from_slice(MAGIC);
    buf[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    buf[12..20].copy_from_slice(&(payload as u64).to_le_bytes());
    for (chunk, w) in buf[HEADER..HEADER + payload].chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&w.to_bits().to_le_bytes());
    }
    let end = HEADER + payload;
    let crc = crc32(&buf[..end]);
    buf[end..total].copy_from_slice(&crc.to_le_bytes());
    Ok(total)
}

/// Bytes [`encode`] needs for `n` words.
pub(crate) fn encoded_len(n: usize) -> usize {
    HEADER + 8 * n + TRAILER
}

/// Checks header, length and checksum and returns the payload's words.
pub(crate) fn decode(buf: &[u8]) -> Result<Vec<f64>, LoadError> {
    if buf.len() < HEADER + TRAILER {
        return Err(LoadError::Truncated);
    }
    if &buf[..8] != MAGIC {
        return Err(LoadError::BadMagic);
    }
    let version = u32::from_le_bytes(buf[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(LoadError::UnsupportedVersion(version));
    }
    let payload = u64::from_le_bytes(buf[12..20].try_into().expect("8 bytes"));
    let available = (buf.len() - HEADER - TRAILER) as u64;
    if payload > available {
        return Err(LoadError::Truncated);
    }
    if payload < available || payload % 8 != 0 {
        return Err(LoadError::Corrupt("length field does not match the buffer"));
    }
    let end = HEADER + payload as usize;
    let crc = u32::from_le_bytes(buf[end..].try_into().expect("4 bytes"));
    if crc != crc32(&buf[..end]) {
        return Err(LoadError::Checksum);
    }
    Ok(buf[HEADER..end]
        .chunks_exact(8)
        .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
        .collect())
}

/// Reads the words of a decoded state in order, checking each.
pub(crate) struct Words<'a> {
    it: std::iter::Copied<std::slice::Iter<'a, f64>>,
}

impl<'a> Words<'a> {
    pub(crate) fn new(words: &'a [f64]) -> Self {
        Words {
            it: words.iter().copied(),
        }
    }

    /// Any value (NaN included).
    pub(crate) fn any(&mut self) -> Result<f64, LoadError> {
        self.it.next().ok_or(LoadError::Corrupt("state ends early"))
    }

    /// A finite value.
    pub(crate) fn finite(&mut self) -> Result<f64, LoadError> {
        let x = self.any()?;
        if crate::measurement::is_finite_bits(x) {
            Ok(x)
        } else {
            Err(LoadError::Corrupt("non-finite value in saved state"))
        }
    }

    /// A whole number in `0 ..= max`.
    pub(crate) fn size(&mut self, max: usize) -> Result<usize, LoadError> {
        let x = self.finite()?;
        if x >= 0.0 && x <= max as f64 && x.fract() == 0.0 {
            Ok(x as usize)
        } else {
            Err(LoadError::Corrupt("count out of range in saved state"))
        }
    }

    /// A whole number in `-max ..= max`.
    pub(crate) fn signed(&mut self, max: i64) -> Result<i64, LoadError> {
        let x = self.finite()?;
        if x.abs() <= max as f64 && x.fract() == 0.0 {
            Ok(x as i64)
        } else {
            Err(LoadError::Corrupt("count out of range in saved state"))
        }
    }

    /// The remaining words, for a building block's own `load_state`.
    pub(crate) fn rest(&mut self) -> &mut dyn Iterator<Item = f64> {
        &mut self.it
    }

    /// Fails unless every word was read.
    pub(crate) fn end(mut self) -> Result<(), LoadError> {
        match self.it.next() {
            None => Ok(()),
            Some(_) => Err(LoadError::Corrupt("trailing data in saved state")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        // The CRC-32/ISO-HDLC check value of "123456789".
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn round_trip_and_every_corruption_is_detected() {
        let words = [7.0, 1.5, -2.0, f64::NAN];
        let n = encoded_len(words.len());
        assert_eq!(encode(&words, &mut [0u8; 10]), Err(n));
        let mut buf = vec![0u8; n];
        assert_eq!(encode(&words, &mut buf), Ok(n));
        let back = decode(&buf).unwrap();
        assert_eq!(back.len(), 4);
        assert!(back[..3] == words[..3] && back[3].is_nan());

        for len in 0..n {
            assert!(decode(&buf[..len]).is_err(), "truncated to {len}");
        }
        for byte in 0..n {
            for bit in 0..8 {
                let mut bad = buf.clone();
                bad[byte] ^= 1 << bit;
                assert!(decode(&bad).is_err(), "flip byte {byte} bit {bit}");
            }
        }
        let mut longer = buf.clone();
        longer.push(0);
        assert!(decode(&longer).is_err());
    }

    #[test]
    fn words_are_checked_as_read() {
        let w = [1.0, f64::INFINITY, 2.5, 3.0];
        let mut r = Words::new(&w);
        assert_eq!(r.size(5), Ok(1));
        assert!(r.finite().is_err());
        assert!(r.size(5).is_err()); // 2.5 is not a count
        assert_eq!(r.any(), Ok(3.0));
        assert!(r.any().is_err());
    }
}
