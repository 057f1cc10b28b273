//! The versioned, checksummed binary encoding of a controller's state.
//!
//! Layout: magic `b"FHGPCST\0"`, format version (u32 LE), payload length
//! (u64 LE), payload, CRC-32 (IEEE, u32 LE) of everything before it. The
//! payload is a sequence of little-endian `f64` words in one fixed order:
//! the configuration and tuning, then each component's own part, read back
//! through [`Words`]; a reader that runs out of words, or finds words left
//! over, reports a corrupt buffer.

use core::fmt;

use crate::config::BlockError;
use crate::supervisor::probe::DirectionProbe;
use crate::{BacklashCompensation, Config, ConfigError, Controller, StepStatus, Tuning};

const MAGIC: &[u8; 8] = b"FHGPCST\0";
/// Bumped whenever the payload's order or meaning changes. Version 6 adds
/// the outlier test's episode to the supervisor's part (a state saved right
/// after a held sample continues exactly); version 7 the GPC's weight in
/// use, the monitor's detuning and the GPC's plan, row blocks and warm
/// start to the regulator's part (a state saved at any sample continues bit
/// for bit). Version 8 also records the GPC's row blocks after the model
/// changed (version 7 wrote 0 and lost their shape, which bounds the next
/// warm start: a restored controller could keep one warm slot fewer and
/// part by ulps two samples on); same length. Version 9 has version 8's
/// words; a dead-time bank's candidate whose information matrix the choice
/// did not read writes that matrix as zeros (it is rebuilt from the U-D
/// factors when read), so a version-8 library, which would take the zeros
/// for a metric, refuses it instead of loading it. A version-8 state has
/// no zero matrix and loads as every matrix kept.
pub(crate) const FORMAT_VERSION: u32 = 9;
/// The oldest version still loaded: version 5 lacks the outlier episode,
/// which it loads as "nothing held" (what a v5 controller did), and
/// versions 5 and 6 the regulator's weight, detuning and moves, which load
/// as the configured weight, no detuning and a cold first QP (what those
/// versions did after a load).
/// Version 4 lacks tuning fields no default could stand in for honestly.
pub(crate) const OLDEST_LOADABLE: u32 = 5;
const HEADER: usize = 8 + 4 + 8;
const TRAILER: usize = 4;

/// Why a saved state could not be loaded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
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
    /// The controller the state describes, or a buffer its words are
    /// checked in, could not be allocated.
    OutOfMemory,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Truncated => f.write_str("saved state is truncated"),
            LoadError::BadMagic => f.write_str("not a saved fhgpc controller state"),
            LoadError::UnsupportedVersion(v) => write!(f, "unsupported state format version {v}"),
            LoadError::Checksum => f.write_str("saved state checksum mismatch (corrupted)"),
            LoadError::Corrupt(what) => write!(f, "saved state is inconsistent: {what}"),
            LoadError::OutOfMemory => f.write_str("the controller could not be allocated"),
        }
    }
}

impl std::error::Error for LoadError {}

/// The `map_err` of a building block's `load_state`: its refusal means the
/// state is corrupt (`what`), except a refused allocation, which is
/// [`LoadError::OutOfMemory`] whatever the words.
pub(crate) fn refused_state<E: Into<BlockError>>(
    what: &'static str,
) -> impl FnOnce(E) -> LoadError {
    move |e| {
        if e.into().is_out_of_memory() {
            LoadError::OutOfMemory
        } else {
            LoadError::Corrupt(what)
        }
    }
}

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

fn zero_if_nan(x: f64) -> f64 {
    if crate::measurement::is_nan_bits(x) {
        0.0
    } else {
        x
    }
}

/// Counts the words a state (or a part of one) has, writing nothing: how a
/// buffer for them is sized before it is allocated.
#[derive(Default)]
pub(crate) struct WordCount(pub(crate) usize);

impl Extend<f64> for WordCount {
    fn extend<I: IntoIterator<Item = f64>>(&mut self, words: I) {
        self.0 += words.into_iter().count();
    }
}

/// Writes words as little-endian bytes straight into the caller's buffer
/// (sized beforehand by [`WordCount`]), so a save allocates nothing.
struct ByteSink<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Extend<f64> for ByteSink<'_> {
    fn extend<I: IntoIterator<Item = f64>>(&mut self, words: I) {
        for w in words {
            if let Some(chunk) = self.buf.get_mut(self.at..self.at + 8) {
                chunk.copy_from_slice(&w.to_bits().to_le_bytes());
            }
            self.at += 8;
        }
    }
}

/// Encodes the `n` words `write` produces as header, payload and checksum
/// into `buf`; returns the bytes needed, writing nothing when `buf` is
/// shorter than that. Allocates nothing.
fn encode_with(
    n: usize,
    buf: &mut [u8],
    write: impl FnOnce(&mut ByteSink<'_>),
) -> Result<usize, usize> {
    let total = encoded_len(n);
    if buf.len() < total {
        return Err(total);
    }
    let payload = n * 8;
    buf[..8].copy_from_slice(MAGIC);
    buf[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    buf[12..20].copy_from_slice(&(payload as u64).to_le_bytes());
    let end = HEADER + payload;
    let mut sink = ByteSink {
        buf: &mut buf[HEADER..end],
        at: 0,
    };
    write(&mut sink);
    debug_assert_eq!(sink.at, payload, "the word count and the words agree");
    let crc = crc32(&buf[..end]);
    buf[end..total].copy_from_slice(&crc.to_le_bytes());
    Ok(total)
}

/// [`encode_with`] for words in hand.
#[cfg(test)]
pub(crate) fn encode(words: &[f64], buf: &mut [u8]) -> Result<usize, usize> {
    encode_with(words.len(), buf, |w| w.extend(words.iter().copied()))
}

/// Bytes [`encode_with`] needs for `n` words.
pub(crate) fn encoded_len(n: usize) -> usize {
    HEADER + 8 * n + TRAILER
}

/// Checks header, length and checksum and returns the format version and
/// the payload's words.
pub(crate) fn decode(buf: &[u8]) -> Result<(u32, Vec<f64>), LoadError> {
    if buf.len() < HEADER + TRAILER {
        return Err(LoadError::Truncated);
    }
    if &buf[..8] != MAGIC {
        return Err(LoadError::BadMagic);
    }
    let version = u32::from_le_bytes(buf[8..12].try_into().expect("4 bytes"));
    if !(OLDEST_LOADABLE..=FORMAT_VERSION).contains(&version) {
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
    let mut words = dense_kernels::try_with_capacity(payload as usize / 8)
        .map_err(|_| LoadError::OutOfMemory)?;
    words.extend(
        buf[HEADER..end]
            .chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes")))),
    );
    Ok((version, words))
}

/// Reads the words of a decoded state in order, checking each.
#[derive(Clone)]
pub(crate) struct Words<'a> {
    it: std::iter::Copied<std::slice::Iter<'a, f64>>,
    version: u32,
}

impl<'a> Words<'a> {
    /// Words in this version's layout.
    pub(crate) fn new(words: &'a [f64]) -> Self {
        Words::of_version(words, FORMAT_VERSION)
    }

    /// Words written by format `version`: a component whose part grew
    /// since then reads only what that version wrote.
    pub(crate) fn of_version(words: &'a [f64], version: u32) -> Self {
        Words {
            it: words.iter().copied(),
            version,
        }
    }

    /// The format version the words were written by.
    pub(crate) fn version(&self) -> u32 {
        self.version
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
        // x <= max, so the cast back to usize is exact.
        self.count(max as u64).map(|x| x as usize)
    }

    /// A whole number in `0 ..= max` of up to 53 bits (a sample counter),
    /// whatever the width of `usize`.
    pub(crate) fn count(&mut self, max: u64) -> Result<u64, LoadError> {
        let x = self.finite()?;
        if x >= 0.0 && x <= max as f64 && x.fract() == 0.0 {
            Ok(x as u64)
        } else {
            Err(LoadError::Corrupt("count out of range in saved state"))
        }
    }

    /// A flag saved as 0 or 1.
    pub(crate) fn flag(&mut self) -> Result<bool, LoadError> {
        Ok(self.size(1)? == 1)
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

/// The controller's state, in the order of its components: configuration
/// and tuning first (so a loader can rebuild the structure), then the
/// learned state, the histories, the supervisor and the actuator.
impl Controller {
    fn write_state(&self, w: &mut impl Extend<f64>) {
        let c = &self.cfg;
        let t = &self.tuning;
        w.extend([
            c.sample_time,
            c.n_sets as f64,
            c.u_min,
            c.u_max,
            c.du_max,
            c.na as f64,
            c.nb as f64,
            c.nd as f64,
            c.nd_max as f64,
            c.forgetting,
            c.p0,
            c.hp as f64,
            c.hc as f64,
            c.lambda,
            c.dv_max,
            c.y_min,
            c.y_max,
            c.xi,
            c.ref_filter_pole,
            c.backlash,
            c.u_init,
            t.output_penalty,
            t.qp_max_iter as f64,
            t.mip_max_nodes as f64,
            t.prior_time_constant,
            t.covariance_max,
            t.forgetting_max,
            t.noise_std,
            t.excitation_threshold,
            t.accept_window as f64,
            t.dither_amplitude,
            t.probe_amplitude,
            f64::from(u8::from(t.oscillation_monitor)),
            f64::from(u8::from(t.actuator_move_penalty)),
            f64::from(t.backlash_compensation.code()),
            f64::from(t.time_budget_us),
        ]);
        self.identification.save(w);
        for m in [&self.models.active, &self.models.previous] {
            w.extend(m.a.iter().copied());
            w.extend(m.b.iter().copied());
            w.extend(m.d.iter().copied());
            w.extend([m.nd as f64]);
        }
        self.inverse.save_state(w);
        self.regulator.save(w);
        self.signals.save(w);
        self.supervisor.save(w);
        w.extend(self.probe.words());
        self.fallback.save(w);
        self.actuation.save(w);
        self.monitor.save(w);
        let status = match self.last.status {
            StepStatus::Ok => 0.0,
            StepStatus::TimeLimit => 1.0,
            StepStatus::Numerical => 2.0,
            StepStatus::Infeasible => 3.0,
        };
        let d = &self.diag;
        w.extend([
            self.last.u,
            f64::from(self.last.fallback_level),
            f64::from(self.last.flags),
            status,
            self.y_pred_next,
            d.steps as f64,
            d.w,
            d.v,
            d.dv,
            d.u,
            d.y_pred,
            d.prediction_error,
            d.nd_estimate as f64,
            f64::from(d.qp_iterations),
            f64::from(d.mip_nodes),
            f64::from(d.flags),
            f64::from(d.oscillations),
        ]);
    }

    /// Words of the state; fixed by the configuration and tuning alone (no
    /// component's part grows while it runs).
    fn state_word_count(&self) -> usize {
        let mut n = WordCount::default();
        self.write_state(&mut n);
        n.0
    }

    /// Bytes [`Controller::save_into`] writes: the same before the first
    /// sample as after any number of them (see [`Controller::state_size`]).
    pub fn save_len(&self) -> usize {
        encoded_len(self.state_word_count())
    }

    /// The bytes a saved state of a controller built from `config` and
    /// `tuning` takes, known before the first sample: the size of a static
    /// retain area. Builds (and drops) a controller to count, so it
    /// allocates; call it at configuration time.
    pub fn state_size(config: Config, tuning: Tuning) -> Result<usize, ConfigError> {
        Controller::with_tuning(config, tuning).map(|c| c.save_len())
    }

    /// Writes the versioned, checksummed state into `buf` and returns the
    /// bytes written; `Err(needed)` writes nothing when `buf` is too short.
    /// Allocates nothing: the words go straight into `buf`.
    pub fn save_into(&self, buf: &mut [u8]) -> Result<usize, usize> {
        encode_with(self.state_word_count(), buf, |w| self.write_state(w))
    }

    /// Rebuilds a controller from [`Controller::save_into`]'s bytes. A
    /// truncated, altered or foreign buffer is an error, never a panic.
    /// Every allocation it makes is fallible: a refused one is
    /// [`LoadError::OutOfMemory`], never an abort, and nothing is created
    /// (the controller is built afresh and returned only when complete).
    pub fn load(buf: &[u8]) -> Result<Controller, LoadError> {
        let (version, words) = decode(buf)?;
        let mut r = Words::of_version(&words, version);
        let bad = |e: ConfigError| {
            if e.is_out_of_memory() {
                LoadError::OutOfMemory
            } else {
                LoadError::Corrupt("saved configuration is invalid")
            }
        };
        let cfg = Config {
            sample_time: r.finite()?,
            n_sets: r.size(64)?,
            u_min: r.finite()?,
            u_max: r.finite()?,
            du_max: r.any()?,
            na: r.size(8)?,
            nb: r.size(8)?,
            nd: r.size(255)?,
            nd_max: r.size(255)?,
            forgetting: r.finite()?,
            p0: r.finite()?,
            hp: r.size(1000)?,
            hc: r.size(100)?,
            lambda: r.finite()?,
            dv_max: r.any()?,
            y_min: r.any()?,
            y_max: r.any()?,
            xi: r.finite()?,
            ref_filter_pole: r.finite()?,
            backlash: r.finite()?,
            u_init: r.finite()?,
        };
        let tuning = Tuning {
            output_penalty: r.finite()?,
            qp_max_iter: r.size(10_000)?,
            mip_max_nodes: r.size(4096)?,
            prior_time_constant: r.finite()?,
            covariance_max: r.finite()?,
            forgetting_max: r.finite()?,
            noise_std: r.finite()?,
            excitation_threshold: r.finite()?,
            accept_window: r.size(10_000)?,
            dither_amplitude: r.finite()?,
            probe_amplitude: r.finite()?,
            oscillation_monitor: r.flag()?,
            actuator_move_penalty: r.count(1)? == 1,
            backlash_compensation: BacklashCompensation::from_code(r.count(2)? as u32)
                .ok_or(LoadError::Corrupt("count out of range in saved state"))?,
            time_budget_us: r.count(u64::from(u32::MAX))? as u32,
        };
        let mut c = Controller::with_tuning(cfg, tuning).map_err(bad)?;
        c.identification.load(&mut r)?;
        let nd_max = cfg.nd_max.max(cfg.nd);
        for m in [&mut c.models.active, &mut c.models.previous] {
            for x in m.a.iter_mut().chain(m.b.iter_mut()).chain(m.d.iter_mut()) {
                *x = r.finite()?;
            }
            m.nd = r.size(nd_max)?;
            if m.nd < cfg.nd {
                return Err(LoadError::Corrupt("saved dead time below the minimum"));
            }
        }
        c.inverse
            .load_state(r.rest())
            .map_err(refused_state("saved learned state is invalid"))?;
        let moves = c.regulator.load(&mut r)?;
        c.signals.load(&mut r, &c.partition)?;
        c.supervisor.load(&mut r, nd_max + cfg.na + cfg.nb + 1)?;
        let mut probe = [0.0; 7];
        for x in probe.iter_mut() {
            *x = r.any()?;
        }
        c.probe = DirectionProbe::from_words(probe, &c.probe_plan)
            .ok_or(LoadError::Corrupt("saved direction probe is invalid"))?;
        c.fallback.load(&mut r)?;
        c.actuation.load(&mut r)?;
        c.monitor.load(&mut r)?;
        c.last.u = r.finite()?;
        c.last.fallback_level = r.size(3)? as u32;
        c.last.flags = r.count(u64::from(u32::MAX))? as u32;
        c.last.status = match r.size(3)? {
            0 => StepStatus::Ok,
            1 => StepStatus::TimeLimit,
            2 => StepStatus::Numerical,
            _ => StepStatus::Infeasible,
        };
        c.y_pred_next = r.any()?;
        c.diag.steps = r.count(1 << 53)?;
        c.diag.w = r.any()?;
        c.diag.v = r.any()?;
        c.diag.dv = r.any()?;
        c.diag.u = r.any()?;
        // A state saved before the first sample by an earlier version holds
        // NaN here; every diagnostic is finite now (0 before a prediction).
        c.diag.y_pred = zero_if_nan(r.any()?);
        c.diag.prediction_error = zero_if_nan(r.any()?);
        c.diag.nd_estimate = r.size(nd_max)?;
        c.diag.qp_iterations = r.count(u64::from(u32::MAX))? as u32;
        c.diag.mip_nodes = r.count(u64::from(u32::MAX))? as u32;
        c.diag.flags = r.count(u64::from(u32::MAX))? as u32;
        c.diag.oscillations = r.count(u64::from(u32::MAX))? as u32;
        r.end()?;
        if !(cfg.u_min..=cfg.u_max).contains(&c.last.u) {
            return Err(LoadError::Corrupt("saved input outside [u_min, u_max]"));
        }
        c.refresh_model();
        if let Some(moves) = moves {
            c.regulator.load_moves(moves)?;
        }
        Ok(c)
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
        let (version, back) = decode(&buf).unwrap();
        assert_eq!(version, FORMAT_VERSION);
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
