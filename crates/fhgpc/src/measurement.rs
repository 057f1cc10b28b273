//! Classification of incoming numbers by their bits, before any arithmetic:
//! some PLC runtimes trap on floating-point exceptions, and comparing a
//! signalling NaN raises FE_INVALID.

const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
const SIGN: u64 = 0x8000_0000_0000_0000;

/// `x` is finite (not NaN, not ±∞), decided from its bits alone.
#[inline]
pub(crate) fn is_finite_bits(x: f64) -> bool {
    x.to_bits() & EXPONENT != EXPONENT
}

/// `x` is NaN (quiet or signalling), decided from its bits alone.
#[inline]
pub(crate) fn is_nan_bits(x: f64) -> bool {
    let b = x.to_bits() & !SIGN;
    b > EXPONENT
}

/// `x` is finite and `|x| <= limit` (`limit` finite, non-negative); no
/// floating-point exception is raised whatever `x` holds.
#[inline]
pub(crate) fn is_within(x: f64, limit: f64) -> bool {
    // Comparing two finite numbers raises nothing.
    is_finite_bits(x) && f64::from_bits(x.to_bits() & !SIGN) <= limit
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classifies_every_kind_of_number() {
        let snan = f64::from_bits(0x7ff0_0000_0000_0001);
        let neg_qnan = f64::from_bits(0xfff8_0000_0000_0000);
        for x in [f64::NAN, snan, neg_qnan] {
            assert!(is_nan_bits(x) && !is_finite_bits(x) && !is_within(x, 1e12));
        }
        for x in [f64::INFINITY, f64::NEG_INFINITY] {
            assert!(!is_nan_bits(x) && !is_finite_bits(x) && !is_within(x, 1e12));
        }
        let sub = f64::from_bits(1);
        for x in [0.0, -0.0, sub, -sub, 1.0, -1e12, 1e12, f64::MAX] {
            assert!(!is_nan_bits(x) && is_finite_bits(x));
        }
        assert!(is_within(-1e12, 1e12) && is_within(sub, 1e12));
        assert!(!is_within(1.000_000_1e12, 1e12) && !is_within(f64::MAX, 1e12));
    }
}
