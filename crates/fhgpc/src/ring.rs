//! A fixed-capacity ring of past samples, newest first, allocated once.

use dense_kernels::AllocError;

use crate::persist::Words;
use crate::LoadError;

/// `get(0)` is the newest value, `get(i)` the one pushed `i` pushes earlier.
/// Before enough pushes, the missing past reads as the initial value.
/// Samples by default; any `Copy` value a history keeps beside them (the
/// memberships of the inputs, [`crate::signals::Signals`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ring<T = f64> {
    buf: Vec<T>,
    /// Index of the newest value.
    head: usize,
}

impl<T: Copy> Ring<T> {
    /// A history of `capacity >= 1` values, all `init`.
    pub(crate) fn new(capacity: usize, init: T) -> Result<Self, AllocError> {
        Ok(Ring {
            buf: dense_kernels::try_filled(capacity.max(1), init)?,
            head: 0,
        })
    }

    pub(crate) fn capacity(&self) -> usize {
        self.buf.len()
    }

    #[inline]
    pub(crate) fn push(&mut self, x: T) {
        self.head = if self.head == 0 {
            self.buf.len() - 1
        } else {
            self.head - 1
        };
        self.buf[self.head] = x;
    }

    /// Replaces the newest value.
    #[inline]
    pub(crate) fn set_newest(&mut self, x: T) {
        self.buf[self.head] = x;
    }

    /// The value `lag` pushes ago (`lag < capacity`; larger lags read the
    /// oldest value kept).
    #[inline]
    pub(crate) fn get(&self, lag: usize) -> T {
        let lag = lag.min(self.buf.len() - 1);
        self.buf[(self.head + lag) % self.buf.len()]
    }

    /// `out[i] = get(i)` for every `i`: the newest `out.len()` values in
    /// two slice copies instead of a wrapped index each.
    pub(crate) fn newest_into(&self, out: &mut [T]) {
        let (older, newer) = self.buf.split_at(self.head);
        let (a, rest) = out.split_at_mut(newer.len().min(out.len()));
        a.copy_from_slice(&newer[..a.len()]);
        let (b, beyond) = rest.split_at_mut(older.len().min(rest.len()));
        b.copy_from_slice(&older[..b.len()]);
        // Lags past the capacity read the oldest value, as `get` does.
        beyond.fill(self.get(self.buf.len() - 1));
    }

    /// Every value kept, in storage order (not newest first): for
    /// reductions that do not depend on the order, without a wrapped index
    /// per value.
    pub(crate) fn unordered(&self) -> &[T] {
        &self.buf
    }

    /// Copies `other` (same capacity) without allocating.
    pub(crate) fn copy_from(&mut self, other: &Ring<T>) {
        self.buf.copy_from_slice(&other.buf);
        self.head = other.head;
    }

    /// Values newest first, for persistence.
    pub(crate) fn iter(&self) -> impl Iterator<Item = T> + '_ {
        (0..self.buf.len()).map(move |i| self.get(i))
    }

    /// Restores from values newest first (as [`Ring::iter`] gave them).
    pub(crate) fn restore(&mut self, newest_first: impl Iterator<Item = T>) {
        self.head = 0;
        for (slot, x) in self.buf.iter_mut().zip(newest_first) {
            *slot = x;
        }
    }
}

impl Ring {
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

    /// `newest_into` reads what `get` reads, at every head position and for
    /// lengths short of, equal to and beyond the capacity.
    #[test]
    fn newest_into_is_get_in_order() {
        let mut h = Ring::new(4, 0.0).unwrap();
        for x in 1..=9 {
            h.push(f64::from(x));
            for len in 0..=6 {
                let mut out = vec![f64::NAN; len];
                h.newest_into(&mut out);
                let want: Vec<f64> = (0..len).map(|i| h.get(i)).collect();
                assert_eq!(out, want, "after {x} pushes, {len} values");
            }
        }
    }
}
