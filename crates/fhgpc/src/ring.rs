//! A fixed-capacity ring of past samples, newest first, allocated once.

use dense_kernels::AllocError;

use crate::persist::Words;
use crate::LoadError;

/// `get(0)` is the newest value, `get(i)` the one pushed `i` pushes earlier.
/// Before enough pushes, the missing past reads as the initial value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ring {
    buf: Vec<f64>,
    /// Index of the newest value.
    head: usize,
}

impl Ring {
    /// A history of `capacity >= 1` values, all `init`.
    pub(crate) fn new(capacity: usize, init: f64) -> Result<Self, AllocError> {
        Ok(Ring {
            buf: dense_kernels::try_filled(capacity.max(1), init)?,
            head: 0,
        })
    }

    pub(crate) fn capacity(&self) -> usize {
        self.buf.len()
    }

    #[inline]
    pub(crate) fn push(&mut self, x: f64) {
        self.head = if self.head == 0 {
            self.buf.len() - 1
        } else {
            self.head - 1
        };
        self.buf[self.head] = x;
    }

    /// Replaces the newest value.
    #[inline]
    pub(crate) fn set_newest(&mut self, x: f64) {
        self.buf[self.head] = x;
    }

    /// The value `lag` pushes ago (`lag < capacity`; larger lags read the
    /// oldest value kept).
    #[inline]
    pub(crate) fn get(&self, lag: usize) -> f64 {
        let lag = lag.min(self.buf.len() - 1);
        self.buf[(self.head + lag) % self.buf.len()]
    }

    /// Copies `other` (same capacity) without allocating.
    pub(crate) fn copy_from(&mut self, other: &Ring) {
        self.buf.copy_from_slice(&other.buf);
        self.head = other.head;
    }

    /// Values newest first, for persistence.
    pub(crate) fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.buf.len()).map(move |i| self.get(i))
    }

    /// Restores from values newest first (as [`Ring::iter`] gave them).
    pub(crate) fn restore(&mut self, newest_first: impl Iterator<Item = f64>) {
        self.head = 0;
        for (slot, x) in self.buf.iter_mut().zip(newest_first) {
            *slot = x;
        }
    }

    /// Restores from saved words, newest first (as [`Ring::iter`] gave
    /// them), each finite.
    pub(crate) fn load(&mut self, r: &mut Words<'_>) -> Result<(), LoadError> {
        self.head = 0;
        for slot in self.buf.iter_mut() {
            *slot = r.finite()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::Ring;

    #[test]
    fn newest_first_with_initial_past() {
        let mut h = Ring::new(3, -1.0).unwrap();
        assert_eq!(h.get(0), -1.0);
        h.push(1.0);
        h.push(2.0);
        assert_eq!((h.get(0), h.get(1), h.get(2)), (2.0, 1.0, -1.0));
        h.push(3.0);
        h.push(4.0);
        assert_eq!(
            (h.get(0), h.get(1), h.get(2), h.get(9)),
            (4.0, 3.0, 2.0, 2.0)
        );
        let saved: Vec<f64> = h.iter().collect();
        let mut r = Ring::new(3, 0.0).unwrap();
        r.restore(saved.iter().copied());
        assert_eq!(r.iter().collect::<Vec<_>>(), saved);
        r.push(5.0);
        assert_eq!((r.get(0), r.get(1)), (5.0, 4.0));
    }
}
