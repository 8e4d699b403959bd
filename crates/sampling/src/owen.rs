//! Hash-based Owen scrambling of 32-bit fixed-point values (Burley 2020, "Practical Hash-based
//! Owen Scrambling", JCGT 9(4)).
//!
//! ## Owen's nested uniform scramble
//! Write a point of [0, 1) as its binary digits `x = 0.d₁d₂d₃…`. Owen's nested uniform scramble
//! (Owen 1995, "Randomly permuted (t,m,s)-nets and (t,s)-sequences") flips digit `dₖ` by a
//! random bit that depends on the digits above it, `d₁ … dₖ₋₁`:
//!
//! ```text
//!     d'ₖ = dₖ ⊕ πₖ(d₁ … dₖ₋₁)
//! ```
//!
//! so the first `k` output digits depend only on the first `k` input digits. The map is a
//! bijection of the 2ᵏ dyadic intervals of length 2⁻ᵏ for every `k` (it permutes the intervals
//! of each level and, inside each, the two halves), hence it maps every elementary interval onto
//! an elementary interval of the same shape and preserves the (t, m, s)-net property of any point
//! set, while making each single point uniformly distributed over [0, 1).
//!
//! ## The hash
//! Laine & Karras (2011, "Stratified sampling for stochastic transparency") observed that in the
//! *bit-reversed* domain (digit `d₁` in the lowest bit) a nested scramble is any map whose output
//! bit `k` depends on input bits `0 … k` only, and that integer addition, multiplication by an odd
//! constant, and `x ^= x · (even constant)` all have that property (carries only travel upwards)
//! and are bijections. Burley (2020) built his scramble from such a hash; we use the
//! better-avalanching hash of the same family published by Vegdahl (2021, "Building a better LK
//! hash", psychopath.io), as Blender Cycles does. It is not a *uniformly random* nested scramble
//! (a hash of 32 bits of seed cannot be), but it has the exact nested structure, which is what
//! preserves stratification; the statistical tests in `tests/sobol*.rs` check the rest.

/// The nested scramble in the bit-reversed domain (Laine & Karras 2011, with Vegdahl's 2021
/// constants): output bit `k` depends only on input bits `0 … k` and on `seed`, and for every
/// `k` the low `k + 1` bits of the output are a bijection of the low `k + 1` bits of the input.
#[inline]
pub fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20_adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x0552_6c56);
    x ^= x.wrapping_mul(0x53a2_2864);
    x
}

/// Owen's nested uniform scramble of a 32-bit fixed-point value `x` (digit `d₁` in the most
/// significant bit): `reverse(laine_karras_permutation(reverse(x), seed))`. The top `k` bits of
/// the result depend only on the top `k` bits of `x`, and the map is a bijection of `u32`.
#[inline]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    laine_karras_permutation(x.reverse_bits(), seed).reverse_bits()
}

/// A uniform `f32` in [0, 1) from a 32-bit fixed-point value: its top 24 bits times 2⁻²⁴, so
/// every value is exactly representable and 1 is never returned (the same conversion as
/// [`crate::Pcg32::next_f32`]).
#[inline]
pub fn fixed_to_f32(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / 16_777_216.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pcg32;

    /// Flipping input bit `c` (counted from the top) must leave output bits above it unchanged
    /// and flip output bit `c`: that is exactly `d'ₖ = dₖ ⊕ πₖ(d₁ … dₖ₋₁)` for every `k`, the
    /// structure of a nested scramble, which is invertible digit by digit from the top.
    #[test]
    fn owen_scramble_has_nested_structure() {
        let mut rng = Pcg32::new(11, 12);
        for _ in 0..20_000 {
            let x = rng.next_u32();
            let seed = rng.next_u32();
            let y = owen_scramble(x, seed);
            for c in 0..32 {
                let bit = 1u32 << (31 - c);
                let diff = y ^ owen_scramble(x ^ bit, seed);
                // Bits above `bit` unchanged, `bit` itself flipped.
                assert_eq!(
                    diff & !(bit - 1) & !bit,
                    0,
                    "x={x:#x} seed={seed:#x} bit {c}"
                );
                assert_ne!(diff & bit, 0, "x={x:#x} seed={seed:#x} bit {c}");
            }
        }
    }

    /// For every prefix length `k ≤ 12`, the top `k` output bits are a function of the top `k`
    /// input bits (checked with random low bits) and that function is a permutation of 2ᵏ values.
    #[test]
    fn owen_scramble_permutes_every_prefix_level() {
        let mut rng = Pcg32::new(3, 4);
        for seed in [0u32, 1, 0xdead_beef, 0x8000_0000, u32::MAX] {
            for k in 1..=12u32 {
                let mut seen = vec![false; 1 << k];
                for prefix in 0..(1u32 << k) {
                    let shift = 32 - k;
                    let top = owen_scramble(prefix << shift, seed) >> shift;
                    for _ in 0..4 {
                        let low = rng.next_u32() >> k;
                        assert_eq!(owen_scramble((prefix << shift) | low, seed) >> shift, top);
                    }
                    assert!(!seen[top as usize], "level {k} not a permutation");
                    seen[top as usize] = true;
                }
            }
        }
    }

    /// The scramble randomises: over seeds, the leading digit of a fixed input is flipped about
    /// half the time, and different seeds give different permutations.
    #[test]
    fn owen_scramble_depends_on_seed() {
        let n = 4096u32;
        let flips = (0..n)
            .filter(|&s| owen_scramble(0, crate::rng::mix64(s as u64) as u32) >> 31 == 1)
            .count() as f64;
        // Binomial(4096, 1/2): sd 32; 5 sd.
        assert!((flips - n as f64 / 2.0).abs() < 160.0, "{flips}");
    }

    #[test]
    fn fixed_to_f32_stays_below_one() {
        assert_eq!(fixed_to_f32(0), 0.0);
        assert!(fixed_to_f32(u32::MAX) < 1.0);
        assert_eq!(fixed_to_f32(1 << 31), 0.5);
    }
}
