//! Random number streams.
//!
//! [`Pcg32`] is O'Neill's PCG-XSH-RR generator (O'Neill 2014, "PCG: A Family of Simple Fast
//! Space-Efficient Statistically Good Algorithms for Random Number Generation"): 64 bits of
//! state, a 63-bit stream selector, 32-bit output, and O(log n) jump-ahead.
//!
//! ## Streams for rendering
//! A render must be a pure function of (seed, pixel, sample index, dimension), so that any
//! thread count and any tile order give the same image. [`Pcg32::for_sample`] derives the
//! generator of one pixel sample: its *stream selector* is a hash of (seed, pixel) and its
//! *initial state* a hash of (seed, pixel, sample index), so two pixels never share a PCG
//! sequence, and the draws of one pixel's samples start at unrelated points of it. Dimension `d`
//! of a pixel sample is its `d`-th draw; [`Pcg32::for_dimension`] jumps straight to it with
//! [`Pcg32::advance`], so a consumer that needs "dimension 7" does not depend on how many draws
//! an earlier stage happened to make.

use glam::Vec2;

const MULTIPLIER: u64 = 6_364_136_223_846_793_005;

/// The PCG32 (XSH-RR) generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix with full
/// avalanche, used to turn structured keys (seed, pixel, sample) into well-spread PCG seeds.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Pcg32 {
    /// The generator with initial state `init_state` on stream `stream` (PCG's `pcg32_srandom`).
    /// Different streams are different sequences, not shifts of one sequence.
    #[inline]
    pub fn new(init_state: u64, stream: u64) -> Self {
        let mut rng = Pcg32 {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.step();
        rng.state = rng.state.wrapping_add(init_state);
        rng.step();
        rng
    }

    /// The generator of pixel sample `sample_index` of pixel `pixel` under `seed`, positioned at
    /// dimension 0 (see the module documentation for how streams are derived).
    #[inline]
    pub fn for_sample(seed: u64, pixel: u64, sample_index: u64) -> Self {
        let stream = mix64(seed ^ mix64(pixel));
        let state = mix64(stream ^ mix64(sample_index.wrapping_add(0x632B_E59B_D9B4_E019)));
        Pcg32::new(state, stream)
    }

    /// [`Pcg32::for_sample`] advanced to dimension `dimension` (its `dimension`-th 32-bit draw).
    #[inline]
    pub fn for_dimension(seed: u64, pixel: u64, sample_index: u64, dimension: u64) -> Self {
        let mut rng = Pcg32::for_sample(seed, pixel, sample_index);
        rng.advance(dimension);
        rng
    }

    #[inline]
    fn step(&mut self) {
        self.state = self.state.wrapping_mul(MULTIPLIER).wrapping_add(self.inc);
    }

    /// The next 32 uniformly distributed bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.step();
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform `f32` in [0, 1): the top 24 bits scaled by 2⁻²⁴, so every value is exactly
    /// representable and 1 is never returned.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// A uniform `f64` in [0, 1) from two draws (53 bits).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        let hi = (self.next_u32() as u64) << 21;
        let lo = (self.next_u32() >> 11) as u64;
        (hi | lo) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// A point uniform in [0, 1)², from two consecutive draws.
    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_f32();
        Vec2::new(x, self.next_f32())
    }

    /// Jumps `delta` draws ahead in O(log delta) (Brown 1994, "Random number generation with
    /// arbitrary strides", as in PCG's `pcg32_advance`).
    pub fn advance(&mut self, mut delta: u64) {
        let mut cur_mult = MULTIPLIER;
        let mut cur_plus = self.inc;
        let mut acc_mult: u64 = 1;
        let mut acc_plus: u64 = 0;
        while delta > 0 {
            if delta & 1 == 1 {
                acc_mult = acc_mult.wrapping_mul(cur_mult);
                acc_plus = acc_plus.wrapping_mul(cur_mult).wrapping_add(cur_plus);
            }
            cur_plus = cur_mult.wrapping_add(1).wrapping_mul(cur_plus);
            cur_mult = cur_mult.wrapping_mul(cur_mult);
            delta >>= 1;
        }
        self.state = acc_mult.wrapping_mul(self.state).wrapping_add(acc_plus);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_pcg32_reference_output() {
        // pcg32-demo with seed 42, stream 54 (the PCG reference output).
        let mut rng = Pcg32::new(42, 54);
        let expected = [
            0xa15c02b7u32,
            0x7b47f409,
            0xba1d3330,
            0x83d2f293,
            0xbfa4784b,
            0xcbed606e,
        ];
        for e in expected {
            assert_eq!(rng.next_u32(), e);
        }
    }

    #[test]
    fn advance_equals_repeated_draws() {
        let mut a = Pcg32::for_sample(7, 1234, 5);
        let mut b = a;
        for _ in 0..1000 {
            a.next_u32();
        }
        b.advance(1000);
        assert_eq!(a, b);
        let mut c = Pcg32::for_dimension(7, 1234, 5, 1000);
        assert_eq!(c.next_u32(), b.next_u32());
    }

    #[test]
    fn floats_in_unit_interval() {
        let mut rng = Pcg32::new(1, 2);
        for _ in 0..100_000 {
            let x = rng.next_f32();
            assert!((0.0..1.0).contains(&x));
            let y = rng.next_f64();
            assert!((0.0..1.0).contains(&y));
        }
    }

    #[test]
    fn neighbouring_pixels_and_samples_are_uncorrelated() {
        // Pearson correlation of the first draws of adjacent keys: |r| < 4/sqrt(n) (4 sigma).
        let n = 20_000;
        for (dp, ds) in [(1u64, 0u64), (0, 1)] {
            let (mut sx, mut sy, mut sxx, mut syy, mut sxy) = (0f64, 0f64, 0f64, 0f64, 0f64);
            for i in 0..n {
                let x = Pcg32::for_sample(3, i, 9).next_f64();
                let y = Pcg32::for_sample(3, i + dp, 9 + ds).next_f64();
                sx += x;
                sy += y;
                sxx += x * x;
                syy += y * y;
                sxy += x * y;
            }
            let n = n as f64;
            let cov = sxy / n - sx * sy / n / n;
            let r = cov / ((sxx / n - (sx / n).powi(2)) * (syy / n - (sy / n).powi(2))).sqrt();
            assert!(r.abs() < 4.0 / n.sqrt(), "correlation {r}");
        }
    }
}
