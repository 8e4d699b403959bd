//! Exact fixed-point sums: every sample value is converted to an integer multiple of
//! 2^−[`FRACTION_BITS`], and a pixel's sums are integers, so that adding samples in any order,
//! on any machine, or in parts that are merged later gives bitwise the same sum.
//!
//! ## The format
//! A finite `f32` value `v` with `|v| <` [`LIMIT`] `= 2^47` becomes the integer
//! `q = round(v · 2^48)` (round half to even; exact — no rounding at all — for `|v| ≥ 2^−24`,
//! and an absolute error of at most 2^−49 ≈ 1.8·10⁻¹⁵ below that). `|q| < 2^95`, so the sum of
//! up to 2^32 such integers (a pixel's sample count is a `u32`) fits in an `i128` exactly, and
//! the sum of their squares (`q² < 2^190`, sum `< 2^222`) fits in the 256-bit [`U256`]. A value
//! at or beyond the limit cannot be represented: the film discards that sample and counts it
//! (see `PixelCounts::out_of_range`), as it does a NaN or an infinity.

/// Fractional bits of the fixed-point format: a value is a multiple of 2^−48.
pub const FRACTION_BITS: u32 = 48;

/// The representable range: `|v| < 2^RANGE_BITS`.
pub const RANGE_BITS: u32 = 47;

/// 2^47 ≈ 1.4·10¹⁴: values of this magnitude or more (and NaN, infinities) are not representable.
pub const LIMIT: f32 = (1u64 << RANGE_BITS) as f32;

/// 2^−48, exact in `f64`.
const INV_SCALE: f64 = 1.0 / (1u64 << FRACTION_BITS) as f64;

/// Whether `v` is representable: finite and `|v| <` [`LIMIT`] (false for NaN).
#[inline]
pub fn representable(v: f32) -> bool {
    v.abs() < LIMIT
}

/// `round(v · 2^48)`, rounding half to even, from the bits of `v` (integer arithmetic only, so
/// the same on every CPU). `v` must be [`representable`]; the result is then `|q| < 2^95`.
#[inline]
pub fn to_fixed(v: f32) -> i128 {
    debug_assert!(representable(v));
    let bits = v.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32;
    let fraction = bits & 0x7f_ffff;
    // |v| = m · 2^(e − 150), with e = 1 for subnormals; q = m · 2^(e − 150 + 48).
    let (m, e) = if exponent == 0 {
        (fraction, 1)
    } else {
        (fraction | 0x80_0000, exponent)
    };
    let shift = e - 150 + FRACTION_BITS as i32;
    let magnitude: i128 = if shift >= 0 {
        (m as i128) << shift
    } else {
        let r = (-shift) as u32;
        if r > 24 {
            0 // m < 2^24 ≤ half of 2^r: rounds to zero
        } else {
            let q = m >> r;
            let rem = m & ((1u32 << r) - 1);
            let half = 1u32 << (r - 1);
            let up = rem > half || (rem == half && q & 1 == 1);
            (q + up as u32) as i128
        }
    };
    if bits >> 31 == 1 {
        -magnitude
    } else {
        magnitude
    }
}

/// The mean `sum · 2^−48 / count` of `count` fixed-point values, rounded to `f32` (through
/// `f64`: relative error below 2^−52 before the final rounding). 0 for no samples.
#[inline]
pub fn fixed_mean(sum: i128, count: u32) -> f32 {
    if count == 0 {
        0.0
    } else {
        (sum as f64 * INV_SCALE / count as f64) as f32
    }
}

/// An unsigned 256-bit integer `hi · 2^128 + lo`: the exact sum of squares of fixed-point
/// values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct U256 {
    /// The low 128 bits.
    pub lo: u128,
    /// The high 128 bits.
    pub hi: u128,
}

impl U256 {
    /// Zero.
    pub const ZERO: U256 = U256 { lo: 0, hi: 0 };

    /// The full product `a · b`.
    #[inline]
    pub fn mul_u128(a: u128, b: u128) -> U256 {
        const M: u128 = u64::MAX as u128;
        let (a0, a1, b0, b1) = (a & M, a >> 64, b & M, b >> 64);
        let p00 = a0 * b0;
        let p01 = a0 * b1;
        let p10 = a1 * b0;
        let p11 = a1 * b1;
        // middle = p01 + p10 + (p00 >> 64), kept as a 129-bit value (carry, low 128 bits).
        let (mid, c1) = p01.overflowing_add(p10);
        let (mid, c2) = mid.overflowing_add(p00 >> 64);
        let carry = (c1 as u128 + c2 as u128) << 64;
        U256 {
            lo: (mid << 64) | (p00 & M),
            hi: p11 + (mid >> 64) + carry,
        }
    }

    /// `q²` for a fixed-point value (`|q| < 2^127`).
    #[inline]
    pub fn square(q: i128) -> U256 {
        let a = q.unsigned_abs();
        U256::mul_u128(a, a)
    }

    /// `self + other`, wrapping modulo 2^256 (sums of squares of at most 2^32 fixed-point
    /// values stay below 2^222 and never wrap).
    #[inline]
    pub fn wrapping_add(self, other: U256) -> U256 {
        let (lo, carry) = self.lo.overflowing_add(other.lo);
        U256 {
            lo,
            hi: self.hi.wrapping_add(other.hi).wrapping_add(carry as u128),
        }
    }

    /// `self − other`, or `None` if `other > self`.
    #[inline]
    pub fn checked_sub(self, other: U256) -> Option<U256> {
        let (lo, borrow) = self.lo.overflowing_sub(other.lo);
        let hi = self.hi.checked_sub(other.hi)?.checked_sub(borrow as u128)?;
        Some(U256 { lo, hi })
    }

    /// `self · n`, or `None` on overflow past 2^256.
    #[inline]
    pub fn checked_mul_u32(self, n: u32) -> Option<U256> {
        let lo = U256::mul_u128(self.lo, n as u128);
        let hi = self.hi.checked_mul(n as u128)?;
        Some(U256 {
            lo: lo.lo,
            hi: lo.hi.checked_add(hi)?,
        })
    }

    /// The value as an `f64` (`hi · 2^128 + lo`, each half rounded: within 2 ulp; the same on
    /// every machine).
    #[inline]
    pub fn to_f64(self) -> f64 {
        self.hi as f64 * 2f64.powi(128) + self.lo as f64
    }

    /// The eight little-endian 32-bit words, lowest first (the partial-render file layout).
    pub fn to_words(self) -> [u32; 8] {
        let mut w = [0u32; 8];
        for (i, word) in w.iter_mut().enumerate() {
            let half = if i < 4 { self.lo } else { self.hi };
            *word = (half >> (32 * (i % 4))) as u32;
        }
        w
    }

    /// The inverse of [`U256::to_words`].
    pub fn from_words(w: [u32; 8]) -> U256 {
        let half = |ws: &[u32]| {
            ws.iter()
                .enumerate()
                .fold(0u128, |acc, (i, &x)| acc | (x as u128) << (32 * i))
        };
        U256 {
            lo: half(&w[..4]),
            hi: half(&w[4..]),
        }
    }
}

/// The unbiased sample variance of `count` fixed-point values from their exact sum `s` and sum
/// of squares `q`: `(n·Q − S²) / (n (n − 1)) · 2^−96`, with `n·Q − S²` computed exactly in
/// integers (it is ≥ 0 by Cauchy–Schwarz), so there is no cancellation error: the result is the
/// variance of the quantised samples to within the final roundings. 0 below two samples, and
/// 0 for inconsistent sums (impossible for sums of actual samples).
pub fn fixed_variance(s: i128, q: U256, count: u32) -> f64 {
    if count < 2 {
        return 0.0;
    }
    let Some(nq) = q.checked_mul_u32(count) else {
        return 0.0;
    };
    let Some(d) = nq.checked_sub(U256::square(s)) else {
        return 0.0;
    };
    let n = count as f64;
    d.to_f64() * (INV_SCALE * INV_SCALE) / (n * (n - 1.0))
}

/// The four little-endian 32-bit words of an `i128` (two's complement), lowest first.
pub fn i128_to_words(x: i128) -> [u32; 4] {
    let u = x as u128;
    [
        u as u32,
        (u >> 32) as u32,
        (u >> 64) as u32,
        (u >> 96) as u32,
    ]
}

/// The inverse of [`i128_to_words`].
pub fn i128_from_words(w: [u32; 4]) -> i128 {
    (w[0] as u128 | (w[1] as u128) << 32 | (w[2] as u128) << 64 | (w[3] as u128) << 96) as i128
}

#[cfg(test)]
mod tests {
    use super::*;
    use veach_sampling::Pcg32;

    /// The reference conversion: f64 arithmetic (exact scaling, IEEE round-half-even).
    fn reference(v: f32) -> i128 {
        (v as f64 * (1u64 << FRACTION_BITS) as f64).round_ties_even() as i128
    }

    #[test]
    fn to_fixed_matches_round_half_even_of_the_scaled_value() {
        let mut rng = Pcg32::new(3, 4);
        let specials = [
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
            // exact halves of the quantum: ties round to even
            2f32.powi(-49),
            3.0 * 2f32.powi(-49),
            -3.0 * 2f32.powi(-49),
            5.0 * 2f32.powi(-50),
            2f32.powi(-24),
            2f32.powi(-25) * 1.5,
            LIMIT * (1.0 - f32::EPSILON),
            -LIMIT * (1.0 - f32::EPSILON),
        ];
        for &v in &specials {
            assert_eq!(to_fixed(v), reference(v), "{v:e}");
        }
        for _ in 0..200_000 {
            // random bit patterns over the whole representable range
            let v = f32::from_bits(rng.next_u32());
            if representable(v) {
                assert_eq!(to_fixed(v), reference(v), "{v:e} ({:#x})", v.to_bits());
            }
        }
        // the quantum is 2^-48 exactly, and ties go to even
        assert_eq!(to_fixed(2f32.powi(-48)), 1);
        assert_eq!(to_fixed(2f32.powi(-49)), 0);
        assert_eq!(to_fixed(3.0 * 2f32.powi(-49)), 2);
        assert!(!representable(LIMIT));
        assert!(!representable(f32::NAN));
        assert!(!representable(f32::INFINITY));
    }

    #[test]
    fn wide_arithmetic_matches_small_cases_and_identities() {
        let mut rng = Pcg32::new(8, 1);
        for _ in 0..10_000 {
            let a = (rng.next_u32() as u128) << 40 | rng.next_u32() as u128;
            let b = (rng.next_u32() as u128) << 20 | rng.next_u32() as u128;
            // products below 2^128 agree with u128 multiplication
            let p = U256::mul_u128(a, b);
            assert_eq!((p.lo, p.hi), (a * b, 0));
            // (2^64 a + 1)² = 2^128 a² + 2^65 a + 1
            let x = (a & 0xffff_ffff) << 64 | 1;
            let sq = U256::square(x as i128);
            let a2 = (a & 0xffff_ffff) * (a & 0xffff_ffff);
            let expect = U256 { lo: 1, hi: a2 }.wrapping_add(U256 {
                lo: (a & 0xffff_ffff) << 65,
                hi: (a & 0xffff_ffff) >> 63,
            });
            assert_eq!(sq, expect);
            let w = U256 { lo: a, hi: b };
            assert_eq!(U256::from_words(w.to_words()), w);
            let s = (a as i128) - (b as i128) * 3;
            assert_eq!(i128_from_words(i128_to_words(s)), s);
            assert_eq!(w.wrapping_add(p).checked_sub(p), Some(w));
        }
        // the largest square: (2^127 − 1)² = 2^254 − 2^128 + 1
        let m = U256::square(i128::MAX);
        assert_eq!(
            m,
            U256 {
                lo: 1,
                hi: (1u128 << 126) - 1
            }
        );
        assert_eq!(
            U256 { lo: 5, hi: 7 }.checked_mul_u32(3),
            Some(U256 { lo: 15, hi: 21 })
        );
        assert_eq!(U256::ZERO.checked_sub(U256 { lo: 1, hi: 0 }), None);
    }

    #[test]
    fn variance_of_one_two_three_four_is_five_thirds() {
        let xs = [1.0f32, 2.0, 3.0, 4.0];
        let s: i128 = xs.iter().map(|&x| to_fixed(x)).sum();
        let q = xs.iter().fold(U256::ZERO, |acc, &x| {
            acc.wrapping_add(U256::square(to_fixed(x)))
        });
        assert_eq!(fixed_mean(s, 4), 2.5);
        assert_eq!(fixed_variance(s, q, 4), 5.0 / 3.0);
        assert_eq!(fixed_variance(s, q, 1), 0.0);
    }
}
