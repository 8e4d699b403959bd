//! Owen-scrambled Sobol points, padded per use (Burley 2020, "Practical Hash-based Owen
//! Scrambling", JCGT 9(4); the scheme of pbrt-v4's `PaddedSobolSampler` with Burley's
//! index shuffle in place of pbrt's spp-sized permutation), except for the camera and the
//! first shading point's single draws, which are one 8-D Sobol point (below).
//!
//! ## The point set of one use
//! Every use of [`crate::dims`] (but a selection, and the single draws of the first shading
//! point, below) draws from the first two Sobol
//! dimensions, which form a (0, 2)-sequence in base 2: every block of 2ᵐ consecutive points starting at a multiple of 2ᵐ
//! is a (0, m, 2)-net — each of the 2ᵐ elementary intervals `[a/2ⁱ, (a+1)/2ⁱ) × [b/2ʲ,
//! (b+1)/2ʲ)` with `i + j = m` holds exactly one point. In pixel sample `s`, the `j`-th of the
//! `count` draws of a use takes point number
//!
//! ```text
//!     n = s · count + j
//! ```
//!
//! so the `count` draws of a use over a pixel's samples are one prefix of the sequence (the
//! lecture's 300 light samples per pixel sample, over 64 pixel samples, are the first 19 200
//! points of one stratified sequence). Before the point is generated, its number is shuffled by an
//! Owen scramble of its bits, `n' = owen(n, seed₀)`: the top bits of `n'` depend only on the
//! top bits of `n`, so every aligned block of 2ᵐ numbers maps onto an aligned block of 2ᵐ
//! numbers and stays a net, while different uses (with different `seed₀`) visit the sequence in
//! unrelated orders: that *padding* decorrelates the uses from each other (Burley's shuffling). Each
//! coordinate of the point is then Owen-scrambled with its own seed (Burley's hash-based scramble, [`crate::owen`]),
//! which keeps every net a net and makes each point uniform on [0, 1)² over the seeds — the
//! estimate is unbiased over the scramble.
//!
//! The three 32-bit seeds of a use are a hash of (render seed, pixel, first dimension of the use,
//! `n >> 32`), so each pixel and each use has its own independent-looking randomisation, and a
//! sample is a pure function of ([`crate::SampleKey`], [`crate::Draw`]).
//!
//! ## Any sample count
//! Nothing depends on the number of samples per pixel: a render of unknown length (`--time`,
//! where the renderer passes `spp = u32::MAX`) and a sample count that is not a power of two get
//! the first `N · count` points of the same sequence. A prefix of `N` points of a (0, 2)-sequence
//! is the union of the aligned nets of the binary digits of `N` (`N = 2^{m₁} + 2^{m₂} + …`, each
//! block starting at a multiple of its size), so every elementary interval of area 2⁻ᵐ holds
//! `⌊N/2ᵐ⌋` points plus at most one from each block smaller than 2ᵐ: between `⌊N/2ᵐ⌋` and
//! `⌊N/2ᵐ⌋ + popcount(N mod 2ᵐ)` (tested exactly in `tests/sobol.rs`; the first shading
//! point's single draws, whose blocks are (t, m, 2)-nets with t ≤ 2, get the looser bounds those
//! nets imply, tested there too). Past 2³² points of one
//! use in one pixel the next 2³² get a fresh scramble (the seeds hash `n >> 32`).
//!
//! ## Why not ZSobol
//! pbrt-v4's `ZSobolSampler` (after Ahmed & Wonka 2020, "Screen-space blue-noise diffusion of
//! Monte Carlo sampling error via hierarchical ordering of pixels") numbers the points of the
//! whole image along a Morton curve, `n = morton(pixel) · spp + s` (with per-dimension base-4
//! digit permutations of the Morton index), so that neighbouring pixels
//! take consecutive blocks of one sequence and their errors become blue noise. That needs the
//! sample count up front and a power of two (the block of a pixel is `spp` points), which a
//! `--time` render (`spp = u32::MAX`) and a sample count such as 100 do not have, and
//! [`crate::SampleKey`] does not carry it. This sampler numbers points per pixel instead (the
//! pixel only enters the seeds), so it needs neither; its per-pixel errors are independent (white)
//! across pixels, which `tests/sobol_stats.rs` checks.
//!
//! ## A selection and what it selects: one 3-D point
//! A light selection and the point on the chosen light (a lobe choice and the direction in the
//! chosen lobe) are one decision in three dimensions: the estimate for one light depends on the
//! points that selected it. So a selection ([`crate::dims::selected_use`]) is not padded as a
//! use of its own. Past the first shading point's single draws (which the next-but-one section
//! makes coordinates of the camera's point instead, Sobol dimensions 2, 3, 5 and 4, 6, 7, with
//! t ≤ 3), it takes Sobol dimension 2 of the *same* shuffled point number `n'` as the 2-D
//! use it selects for (which takes dimensions 0 and 1), Owen-scrambled with its own seed.
//! Dimensions 0, 1 and 2 of Sobol's sequence are a (1, 3)-sequence in base 2 (Sobol 1967: `t`
//! is the sum of the primitive polynomials' degrees less one each, 0 + 0 + 1): every aligned
//! block of 2ᵐ points is a (1, m, 3)-net, every elementary box of volume 2¹⁻ᵐ holding exactly two
//! points, and Owen scrambling keeps it one (Owen 1995). The points that select a light of
//! probability 2⁻ᵏ (a slab of dimension 2) are then a (1, m − k, 2)-net on that light's square,
//! where padding gave a random subset of a net; the 2-D use itself stays a (0, m, 2)-net.
//! Mitsuba 3 and pbrt-v4 get a similar joint stratification by re-using the remainder of the
//! selection coordinate as a coordinate of the point (pbrt-v4's `SampleDiscrete(…, &uRemapped)`);
//! a third coordinate instead keeps the estimators' dimension layout, and every draw of the
//! independent sampler, unchanged. t = 1 is the best any base-2 construction can do here: three
//! generator matrices that were pairwise (0, 2)-sequences would need, at m = 2, three first rows
//! whose first two entries are pairwise linearly independent in GF(2)² with a leading 1 each —
//! `(1,0)` and `(1,1)` are the only two such vectors.
//!
//! ## The camera and the first shading point: one 8-D point
//! A pixel's value depends on the camera jitter *and* on the technique points together: where
//! the reflection of a small lamp in a near-mirror plate falls inside the pixel moves with the
//! jitter, so which BSDF directions (and which points on the lamp) reach it depends on where the
//! camera ray went. Padding pairs the jitter and the technique points at random, and that
//! interaction term then converges only as 1/N. So the *single* draws (`count` 1) of the camera
//! and of the first shading point — what the default 1 + 1 estimator, the one-sample model's
//! techniques and a path's first bounce draw — are not padded: they are coordinates of one
//! Owen-scrambled Sobol point, the camera's shuffled number `n' = owen(s, seeds(CAMERA).shuffle)`,
//! each coordinate with its own use's scramble seed ([`first_vertex_sobol_dimensions`]):
//!
//! | use | Sobol dimensions |
//! |---|---|
//! | camera jitter | 0, 1 |
//! | point on the light, light selection | 2, 3; 5 |
//! | BSDF direction, lobe choice | 4, 6; 7 |
//!
//! The direction numbers are Joe & Kuo's ([`SOBOL_DIRECTIONS`]). Every aligned block of 2ᵐ
//! points is then a (t, m, 8)-net with t ≤ 4 for m ≤ 8; the camera with the point on the light
//! (dimensions 0 – 3) and with the BSDF direction (0, 1, 4, 6) are (t, m, 4)-nets with t ≤ 3,
//! each technique's point a (t, m, 2)-net with t ≤ 2 (where padding keeps t = 0), and each
//! selection with its point a (t, m, 3)-net with t ≤ 3 (padding: 1), all for m ≤ 10 (exactly,
//! in `tests/sobol.rs`). The assignment was measured, not derived: on `assets/veach-mis` (1 + 1,
//! balance, 64 spp, 16 seeds), relMSE of Sobol over independent fell from 0.46 to 0.30 at
//! 160 × 90 and from 0.34 to 0.29 at 320 × 180; the BSDF on dimensions 2, 3 (lobe 4) and the light
//! padded gave 0.36 at 160 × 90, the light on 2, 3 (selection 4) alone 0.46, and the light on
//! dimensions 4, 6, 7 with the BSDF on 2, 3, 5 0.52 — the point on the light needs a good 3-D
//! projection with its selection more than the BSDF does. Draws of `count` > 1 (the lecture's
//! 300 + 300), where one jitter serves many technique points, and the uses of later path
//! vertices stay padded.
//!
//! ## Across other uses
//! Two different uses that are not a selection and its point and not both single draws of the
//! camera and the first shading point (the point on the light and the BSDF direction for
//! `count` > 1, the technique choice, Russian roulette, the uses of another path vertex) are
//! *not* jointly stratified: their points are paired by independent index shuffles, so their
//! 2-D projection is a Latin hypercube (each of the 2ᵐ rows and columns holds one point, since
//! both 1-D projections are stratified) randomly paired, not a net.

use crate::owen::{fixed_to_f32, laine_karras_permutation};
use crate::rng::mix64;
use crate::sampler::{Draw, PixelSampler, SampleKey, Sampler, dims};
use glam::Vec2;

/// The direction numbers `v₁ … v₃₂` of a Sobol dimension as 32-bit fixed point (`vₖ = mₖ / 2ᵏ`),
/// from its primitive polynomial `xˢ + a₁xˢ⁻¹ + … + aₛ₋₁x + 1` (`a` holds a₁ … aₛ₋₁, a₁ the most
/// significant of its `s − 1` bits) and its initial `m₁ … mₛ` (Joe & Kuo 2008, "Constructing
/// Sobol sequences with better two-dimensional projections", file `new-joe-kuo-6.21201`), by
/// Bratley & Fox's recurrence (1988) `vₖ = a₁vₖ₋₁ ⊕ … ⊕ aₛ₋₁vₖ₋ₛ₊₁ ⊕ vₖ₋ₛ ⊕ (vₖ₋ₛ / 2ˢ)`.
/// Degree 0 is dimension 0, the identity (van der Corput): `vₖ = 2⁻ᵏ`.
const fn joe_kuo_directions(s: usize, a: u32, m: &[u32]) -> [u32; 32] {
    let mut v = [0u32; 32];
    if s == 0 {
        let mut k = 0;
        while k < 32 {
            v[k] = 1 << (31 - k);
            k += 1;
        }
        return v;
    }
    let mut k = 0;
    while k < s {
        v[k] = m[k] << (31 - k);
        k += 1;
    }
    while k < 32 {
        let mut x = v[k - s] ^ (v[k - s] >> s);
        let mut i = 1;
        while i < s {
            if (a >> (s - 1 - i)) & 1 == 1 {
                x ^= v[k - i];
            }
            i += 1;
        }
        v[k] = x;
        k += 1;
    }
    v
}

/// How many Sobol dimensions the sampler has: 0 … 7.
pub const SOBOL_DIMENSIONS: usize = 8;

/// The direction numbers of Sobol dimensions 0 … 7 (Joe & Kuo's `d` = 1 … 8): dimension 0 the
/// identity; 1: `x + 1`, m = 1 (Pascal's triangle mod 2); 2: `x² + x + 1`, m = 1, 3; 3: `x³ + x + 1`,
/// m = 1, 3, 1; 4: `x³ + x² + 1`, m = 1, 1, 1; 5: `x⁴ + x + 1`, m = 1, 1, 3, 3; 6: `x⁴ + x³ + 1`,
/// m = 1, 3, 5, 13; 7: `x⁵ + x² + 1`, m = 1, 1, 5, 5, 17.
pub const SOBOL_DIRECTIONS: [[u32; 32]; SOBOL_DIMENSIONS] = [
    joe_kuo_directions(0, 0, &[]),
    joe_kuo_directions(1, 0, &[1]),
    joe_kuo_directions(2, 1, &[1, 3]),
    joe_kuo_directions(3, 1, &[1, 3, 1]),
    joe_kuo_directions(3, 2, &[1, 1, 1]),
    joe_kuo_directions(4, 1, &[1, 1, 3, 3]),
    joe_kuo_directions(4, 4, &[1, 3, 5, 13]),
    joe_kuo_directions(5, 2, &[1, 1, 5, 5, 17]),
];

/// Byte-wise tables of a Sobol dimension in the bit-reversed domain: entry `[b][v]` is the XOR of
/// `reverse(directions[8b + t])` over the set bits `t` of byte value `v`, so a point is four
/// table look-ups instead of one XOR per set bit of its index.
const fn reversed_byte_tables(v: [u32; 32]) -> [[u32; 256]; 4] {
    let mut t = [[0u32; 256]; 4];
    let mut b = 0;
    while b < 4 {
        let mut value = 0;
        while value < 256 {
            let mut acc = 0u32;
            let mut bit = 0;
            while bit < 8 {
                if value & (1 << bit) != 0 {
                    acc ^= v[8 * b + bit].reverse_bits();
                }
                bit += 1;
            }
            t[b][value] = acc;
            value += 1;
        }
        b += 1;
    }
    t
}

/// [`reversed_byte_tables`] of every dimension but 0 (whose reversed value is the index itself).
static SOBOL_REVERSED: [[[u32; 256]; 4]; SOBOL_DIMENSIONS - 1] = {
    let mut t = [[[0u32; 256]; 4]; SOBOL_DIMENSIONS - 1];
    let mut d = 1;
    while d < SOBOL_DIMENSIONS {
        t[d - 1] = reversed_byte_tables(SOBOL_DIRECTIONS[d]);
        d += 1;
    }
    t
};

/// A Sobol dimension of point `index` from its byte tables, bit-reversed (digit d₁ in the lowest
/// bit).
#[inline]
fn sobol_reversed(t: &[[u32; 256]; 4], index: u32) -> u32 {
    t[0][(index & 0xff) as usize]
        ^ t[1][((index >> 8) & 0xff) as usize]
        ^ t[2][((index >> 16) & 0xff) as usize]
        ^ t[3][(index >> 24) as usize]
}

/// Sobol dimension `d` of point `index`, bit-reversed (digit d₁ in the lowest bit).
#[inline]
fn sobol_dimension_reversed(d: usize, index: u32) -> u32 {
    if d == 0 {
        index
    } else {
        sobol_reversed(&SOBOL_REVERSED[d - 1], index)
    }
}

/// The unscrambled Sobol point `index` in dimension `d < SOBOL_DIMENSIONS`, as 32-bit fixed
/// point: `⊕ₖ indexₖ · vₖ₊₁` over the set bits of `index` (bit 0 first), with `v` =
/// [`SOBOL_DIRECTIONS`]`[d]`.
#[inline]
pub fn sobol_dimension(d: usize, index: u32) -> u32 {
    sobol_dimension_reversed(d, index).reverse_bits()
}

/// The unscrambled Sobol point `index` in dimensions 0 and 1, as 32-bit fixed point: dimension 0
/// is the van der Corput radical inverse `reverse(index)`, dimension 1 is `⊕ₖ indexₖ · vₖ₊₁`
/// over the set bits of `index` (bit 0 first), with `v` = [`SOBOL_DIRECTIONS`]`[1]`.
#[inline]
pub fn sobol_2d(index: u32) -> [u32; 2] {
    [
        index.reverse_bits(),
        sobol_dimension_reversed(1, index).reverse_bits(),
    ]
}

/// The unscrambled Sobol point `index` in dimensions 0, 1 and 2 (32-bit fixed point): the first
/// [`sobol_2d`], the third [`sobol_dimension`]`(2, index)`. Every aligned
/// block of 2ᵐ points is a (1, m, 3)-net (every elementary box of volume 2¹⁻ᵐ holds exactly two
/// points), and its projection on dimensions 0 and 2 or 1 and 2 a (1, m, 2)-net; dimensions 0
/// and 1 stay a (0, m, 2)-net.
#[inline]
pub fn sobol_3d(index: u32) -> [u32; 3] {
    let [x, y] = sobol_2d(index);
    [x, y, sobol_dimension(2, index)]
}

/// The three scramble seeds of one use in one pixel: the index shuffle and the two coordinates'
/// Owen scrambles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UseSeeds {
    /// Seed of the Owen scramble applied to the point number (the padding shuffle).
    pub shuffle: u32,
    /// Seed of the Owen scramble of the first coordinate.
    pub x: u32,
    /// Seed of the Owen scramble of the second coordinate.
    pub y: u32,
}

impl UseSeeds {
    /// The seeds of the use starting at `dimension`, in the pixel of [`pixel_hash`], for the
    /// `epoch`-th run of 2³² points (`n >> 32`; 0 for every render of fewer than 2³² points per
    /// use and pixel). `h = mix64(pixel_hash ⊕ k·φ)` with `k = dimension + 2³²·epoch` and φ the
    /// odd 64-bit golden-ratio constant (SplitMix64's finaliser of a key that `pixel_hash`, a
    /// uniform 64-bit hash, makes different in every pixel); the shuffle and x seeds are its two
    /// halves, the y seed the high half of one more xorshift-multiply round of it.
    #[inline]
    pub fn derive(pixel_hash: u64, dimension: u32, epoch: u32) -> Self {
        let k = dimension as u64 | (epoch as u64) << 32;
        let h = mix64(pixel_hash ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        UseSeeds {
            shuffle: h as u32,
            x: (h >> 32) as u32,
            y: ((h ^ (h >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9) >> 32) as u32,
        }
    }
}

/// The hash of (render seed, pixel) that every use's seeds in that pixel derive from.
#[inline]
pub fn pixel_hash(seed: u64, pixel: u64) -> u64 {
    // The salt keeps the hash unrelated to `Pcg32::for_sample`'s stream of the same key.
    mix64(mix64(seed ^ 0x5bd1_e995_0b5a_d4ec) ^ mix64(pixel))
}

/// The first coordinate of the shuffled, Owen-scrambled Sobol point `index` of a use (32-bit
/// fixed point). Equal to `owen_sobol_2d(index, seeds)[0]`.
#[inline]
pub fn owen_sobol_1d(index: u32, seeds: &UseSeeds) -> u32 {
    owen_sobol_1d_reversed(index.reverse_bits(), seeds)
}

/// The shuffled, Owen-scrambled Sobol point `index` of a use (32-bit fixed point):
/// `n' = owen(index, shuffle)`, then `(owen(sobol₀(n'), x), owen(sobol₁(n'), y))`.
#[inline]
pub fn owen_sobol_2d(index: u32, seeds: &UseSeeds) -> [u32; 2] {
    owen_sobol_2d_reversed(index.reverse_bits(), seeds)
}

/// [`owen_sobol_1d`] of the point whose number, bit-reversed, is `reversed_index`.
#[inline]
fn owen_sobol_1d_reversed(reversed_index: u32, seeds: &UseSeeds) -> u32 {
    // n' = owen(n) = reverse(lk(reverse(n))); dimension 0 of n' is reverse(n'), so in the
    // reversed domain, where its Owen scramble is lk, it is n' itself.
    let shuffled = laine_karras_permutation(reversed_index, seeds.shuffle).reverse_bits();
    laine_karras_permutation(shuffled, seeds.x).reverse_bits()
}

/// [`owen_sobol_2d`] of the point whose number, bit-reversed, is `reversed_index`.
#[inline]
fn owen_sobol_2d_reversed(reversed_index: u32, seeds: &UseSeeds) -> [u32; 2] {
    let shuffled = laine_karras_permutation(reversed_index, seeds.shuffle).reverse_bits();
    shuffled_2d(shuffled, seeds)
}

/// [`owen_sobol_2d`] from the shuffled number `n'` itself.
#[inline]
fn shuffled_2d(shuffled: u32, seeds: &UseSeeds) -> [u32; 2] {
    let x = laine_karras_permutation(shuffled, seeds.x);
    let y = laine_karras_permutation(sobol_dimension_reversed(1, shuffled), seeds.y);
    // Both reversals at once: reversing the 64 bits y:x gives reverse(x):reverse(y).
    let both = ((y as u64) << 32 | x as u64).reverse_bits();
    [(both >> 32) as u32, both as u32]
}

/// The selection coordinate of the shuffled, Owen-scrambled Sobol point `index` of the use
/// whose seeds are `seeds` (32-bit fixed point): Sobol dimension 2 of the same shuffled number
/// `n' = owen(index, seeds.shuffle)` as [`owen_sobol_2d`]'s two coordinates, Owen-scrambled with
/// its own seed `z_seed`. Together they are the point `owen(sobol₀₁₂(n'))` of an Owen-scrambled
/// (1, 3)-sequence.
#[inline]
pub fn owen_sobol_selection(index: u32, seeds: &UseSeeds, z_seed: u32) -> u32 {
    owen_sobol_selection_reversed(index.reverse_bits(), seeds.shuffle, z_seed)
}

/// [`owen_sobol_selection`] of the point whose number, bit-reversed, is `reversed_index`.
#[inline]
fn owen_sobol_selection_reversed(reversed_index: u32, shuffle: u32, z_seed: u32) -> u32 {
    let shuffled = laine_karras_permutation(reversed_index, shuffle).reverse_bits();
    selection_of_shuffled(shuffled, z_seed)
}

/// [`owen_sobol_selection`] from the shuffled number `n'` itself: Sobol dimension 2 of `n'`,
/// Owen-scrambled with `z_seed`.
#[inline]
fn selection_of_shuffled(shuffled: u32, z_seed: u32) -> u32 {
    owen_sobol_coordinate(shuffled, 2, z_seed)
}

/// Coordinate `d` (a Sobol dimension, `d < SOBOL_DIMENSIONS`) of the shuffled point number
/// `shuffled`, Owen-scrambled with `seed` (32-bit fixed point): `owen(sobol_d(n'), seed)`.
#[inline]
pub fn owen_sobol_coordinate(shuffled: u32, d: usize, seed: u32) -> u32 {
    laine_karras_permutation(sobol_dimension_reversed(d, shuffled), seed).reverse_bits()
}

/// The Sobol dimensions that the single draws of the camera and of the first shading point
/// take from the camera's shuffled point number (see "The camera and the first shading point"
/// in the module documentation), or `None` for a use that is padded: `[x, y]` of a 2-D use,
/// `[z, z]` of a selection.
#[inline]
pub const fn first_vertex_sobol_dimensions(dimension: u32) -> Option<[usize; 2]> {
    let mut k = 0;
    while k < FIRST_USES.len() {
        if FIRST_USES[k] == dimension {
            return Some(FIRST_SOBOL[k]);
        }
        k += 1;
    }
    None
}

/// The Sobol dimensions of [`FIRST_USES`], in its order (see [`first_vertex_sobol_dimensions`]).
const FIRST_SOBOL: [[usize; 2]; 5] = [[0, 1], [5, 5], [2, 3], [7, 7], [4, 6]];

/// Owen-scrambled Sobol points (see the module documentation): the sampler of one
/// pixel sample, for any number of samples per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SobolSampler {
    pixel_hash: u64,
    index: u32,
    /// `index.reverse_bits()`: the reversed point number of every single-draw use.
    reversed_index: u32,
    /// What the last selection computed of the use it selects for, which the estimators draw
    /// right after it: a cache only (every draw is still the same function of key and draw).
    selected: Option<Selected>,
    /// The single draws of the first shading point, computed when the sampler is made.
    first: FirstVertex,
    /// The seeds of those five uses (epoch 0), which their draws of any `count` reuse.
    first_seeds: [UseSeeds; 5],
}

/// The uses whose seeds [`SobolSampler`] keeps, in the order of its `first_seeds`.
const FIRST_USES: [u32; 5] = [
    dims::CAMERA,
    dims::LIGHT_SELECT,
    dims::LIGHT_POINT,
    dims::BSDF_LOBE,
    dims::BSDF_DIRECTION,
];

/// The single draws (`count` 1) of the camera and the first shading point's light and BSDF
/// uses, 32-bit fixed point: computed together when the sampler is made, as five independent
/// chains of multiplies the CPU overlaps, instead of one after another as the estimator asks
/// for them. These are the only draws that are coordinates of the camera's point (the module's
/// "The camera and the first shading point"), so every such draw is served from here; the unit
/// tests check each against that documented function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct FirstVertex {
    camera: [u32; 2],
    light_select: u32,
    light_point: [u32; 2],
    bsdf_lobe: u32,
    bsdf_direction: [u32; 2],
}

impl FirstVertex {
    /// The draws of pixel sample `sample_index` (bit-reversed: `reversed`), from the seeds of
    /// [`FIRST_USES`] (epoch 0) in its pixel: every coordinate is
    /// [`owen_sobol_coordinate`]`(n', d, seed)` of the camera's shuffled number
    /// `n' = owen(sample_index, camera.shuffle)`, with `d` from
    /// [`first_vertex_sobol_dimensions`] and the use's own coordinate seed.
    #[inline]
    fn new(seeds: &[UseSeeds; 5], reversed: u32) -> Self {
        let [camera, light_select, light, bsdf_lobe, bsdf] = *seeds;
        let n = laine_karras_permutation(reversed, camera.shuffle).reverse_bits();
        let c =
            |k: usize, axis: usize, seed: u32| owen_sobol_coordinate(n, FIRST_SOBOL[k][axis], seed);
        FirstVertex {
            camera: shuffled_2d(n, &camera),
            light_select: c(1, 0, light_select.x),
            light_point: [c(2, 0, light.x), c(2, 1, light.y)],
            bsdf_lobe: c(3, 0, bsdf_lobe.x),
            bsdf_direction: [c(4, 0, bsdf.x), c(4, 1, bsdf.y)],
        }
    }
}

/// The seeds and shuffled point number of a selected use's draw, as a selection computed them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Selected {
    dimension: u32,
    reversed: u32,
    epoch: u32,
    seeds: UseSeeds,
    /// `n' = owen(n, seeds.shuffle)`.
    shuffled: u32,
}

impl SobolSampler {
    /// The sampler of pixel sample `sample_index` of pixel `pixel` (row-major linear index) under
    /// `seed`.
    #[inline]
    pub fn new(seed: u64, pixel: u64, sample_index: u32) -> Self {
        let pixel_hash = pixel_hash(seed, pixel);
        let reversed_index = sample_index.reverse_bits();
        let first_seeds = FIRST_USES.map(|d| UseSeeds::derive(pixel_hash, d, 0));
        SobolSampler {
            pixel_hash,
            index: sample_index,
            reversed_index,
            selected: None,
            first: FirstVertex::new(&first_seeds, reversed_index),
            first_seeds,
        }
    }

    /// `UseSeeds::derive(pixel_hash, dimension, epoch)`, the kept copy for [`FIRST_USES`].
    #[inline]
    fn seeds(&self, dimension: u32, epoch: u32) -> UseSeeds {
        if epoch == 0 {
            if let Some(k) = FIRST_USES.iter().position(|&d| d == dimension) {
                return self.first_seeds[k];
            }
        }
        UseSeeds::derive(self.pixel_hash, dimension, epoch)
    }

    /// The point number `n = sample_index · count + index` of a draw: its low 32 bits,
    /// bit-reversed, and its epoch `n >> 32`.
    #[inline]
    fn point(&self, draw: Draw) -> (u32, u32) {
        debug_assert!(
            draw.index < draw.count.max(1),
            "draw {} of {}",
            draw.index,
            draw.count
        );
        if draw.count == 1 && draw.index == 0 {
            // The common single draw: n = sample_index.
            return (self.reversed_index, 0);
        }
        let n = self.index as u64 * draw.count as u64 + draw.index as u64;
        ((n as u32).reverse_bits(), (n >> 32) as u32)
    }
}

impl Sampler for SobolSampler {
    /// A single draw of the first shading point's selections is a coordinate of the camera's
    /// point ([`first_vertex_sobol_dimensions`]), and a 1-D draw of a 2-D use the first
    /// coordinate of its 2-D draw. Otherwise a selection use ([`dims::selected_use`]) is the
    /// third coordinate of the point of the use it selects for ([`owen_sobol_selection`], with
    /// the selected use's index shuffle and its own coordinate scramble), and every other 1-D
    /// use is the first coordinate of its own point.
    #[inline]
    fn sample_1d(&mut self, draw: Draw) -> f32 {
        if draw.count == 1 && draw.index == 0 {
            let first = match draw.dimension {
                dims::LIGHT_SELECT => Some(self.first.light_select),
                dims::BSDF_LOBE => Some(self.first.bsdf_lobe),
                // A 1-D draw of a 2-D use is its first coordinate, as everywhere.
                dims::CAMERA => Some(self.first.camera[0]),
                dims::LIGHT_POINT => Some(self.first.light_point[0]),
                dims::BSDF_DIRECTION => Some(self.first.bsdf_direction[0]),
                _ => None,
            };
            if let Some(v) = first {
                return fixed_to_f32(v);
            }
        }
        let (reversed, epoch) = self.point(draw);
        let own = self.seeds(draw.dimension, epoch);
        let v = match dims::selected_use(draw.dimension) {
            Some(dimension) => {
                // owen_sobol_selection_reversed, keeping n' and the seeds for the point's draw.
                let seeds = self.seeds(dimension, epoch);
                let shuffled = laine_karras_permutation(reversed, seeds.shuffle).reverse_bits();
                self.selected = Some(Selected {
                    dimension,
                    reversed,
                    epoch,
                    seeds,
                    shuffled,
                });
                selection_of_shuffled(shuffled, own.x)
            }
            None => owen_sobol_1d_reversed(reversed, &own),
        };
        fixed_to_f32(v)
    }

    #[inline]
    fn sample_2d(&mut self, draw: Draw) -> Vec2 {
        if draw.count == 1 && draw.index == 0 {
            let first = match draw.dimension {
                dims::CAMERA => Some(self.first.camera),
                dims::LIGHT_POINT => Some(self.first.light_point),
                dims::BSDF_DIRECTION => Some(self.first.bsdf_direction),
                _ => None,
            };
            if let Some([x, y]) = first {
                return Vec2::new(fixed_to_f32(x), fixed_to_f32(y));
            }
        }
        let (reversed, epoch) = self.point(draw);
        let [x, y] = match self.selected {
            Some(m) if (m.dimension, m.reversed, m.epoch) == (draw.dimension, reversed, epoch) => {
                shuffled_2d(m.shuffled, &m.seeds)
            }
            _ => owen_sobol_2d_reversed(reversed, &self.seeds(draw.dimension, epoch)),
        };
        Vec2::new(fixed_to_f32(x), fixed_to_f32(y))
    }
}

impl PixelSampler for SobolSampler {
    #[inline]
    fn for_sample(key: &SampleKey) -> Self {
        SobolSampler::new(key.seed, key.pixel(), key.index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dims;
    use crate::owen::owen_scramble;

    /// The first points of Sobol dimension 1 (index order, not Gray-code order): v₁ = .1,
    /// v₂ = .11, v₃ = .101 in binary, so points 0…7 are 0, 1/2, 3/4, 1/4, 5/8, 1/8, 3/8, 7/8.
    #[test]
    fn sobol_dimension_1_first_points() {
        let expect = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, e) in expect.iter().enumerate() {
            let [x, y] = sobol_2d(i as u32);
            assert_eq!(y as f64 / 4_294_967_296.0, *e, "point {i}");
            assert_eq!(x, (i as u32).reverse_bits());
        }
        // m₄ = 15, m₅ = 17 (x + 1: mₖ = 2mₖ₋₁ ⊕ mₖ₋₁).
        assert_eq!(SOBOL_DIRECTIONS[1][3], 15 << 28);
        assert_eq!(SOBOL_DIRECTIONS[1][4], 17 << 27);
    }

    /// The byte tables of every dimension agree with the definition: XOR of the direction
    /// numbers of the set bits.
    #[test]
    fn byte_tables_match_the_bitwise_definition() {
        let mut rng = crate::Pcg32::new(5, 6);
        for _ in 0..10_000 {
            let i = rng.next_u32();
            for (d, directions) in SOBOL_DIRECTIONS.iter().enumerate() {
                let mut x = 0u32;
                for (k, v) in directions.iter().enumerate() {
                    if i & (1 << k) != 0 {
                        x ^= v;
                    }
                }
                assert_eq!(sobol_dimension(d, i), x, "dimension {d}, point {i}");
            }
            assert_eq!(sobol_2d(i)[1], sobol_dimension(1, i));
        }
    }

    /// Unscrambled, every aligned block of 2ᵐ points is a (0, m, 2)-net (m ≤ 12, exhaustively
    /// for the first block and for blocks at a few offsets).
    #[test]
    fn unscrambled_blocks_are_nets() {
        for m in 0..=12u32 {
            for block in [0u32, 1, 7, 12345] {
                let start = block.wrapping_mul(1 << m);
                let pts: Vec<[u32; 2]> = (0..1u32 << m).map(|i| sobol_2d(start + i)).collect();
                for a in 0..=m {
                    let b = m - a;
                    let mut seen = vec![false; 1 << m];
                    for p in &pts {
                        let cx = if a == 0 { 0 } else { p[0] >> (32 - a) };
                        let cy = if b == 0 { 0 } else { p[1] >> (32 - b) };
                        let cell = ((cx << b) | cy) as usize;
                        assert!(!seen[cell], "m={m} block={block} shape {a}x{b}");
                        seen[cell] = true;
                    }
                }
            }
        }
    }

    /// The documented point of draw `j` of `count` of the 2-D use `d` in pixel sample `s` of
    /// the pixel hashed `h`: a single draw of a first-vertex use is
    /// `owen_sobol_coordinate(owen(s, camera.shuffle), first_vertex_sobol_dimensions(d), own
    /// seeds)`; every other draw `owen_sobol_2d(s · count + j, own seeds)`, padded.
    fn documented_2d(h: u64, d: u32, s: u32, j: u32, count: u32) -> Vec2 {
        let n = s as u64 * count as u64 + j as u64;
        let own = UseSeeds::derive(h, d, (n >> 32) as u32);
        let [x, y] = match first_vertex_sobol_dimensions(d) {
            Some([dx, dy]) if count == 1 => {
                let shuffled = owen_scramble(s, UseSeeds::derive(h, dims::CAMERA, 0).shuffle);
                [
                    owen_sobol_coordinate(shuffled, dx, own.x),
                    owen_sobol_coordinate(shuffled, dy, own.y),
                ]
            }
            _ => owen_sobol_2d(n as u32, &own),
        };
        Vec2::new(fixed_to_f32(x), fixed_to_f32(y))
    }

    /// The documented value of draw `j` of `count` of the selection `sel`: a single draw at the
    /// first vertex as in [`documented_2d`], every other draw `owen_sobol_selection` with the
    /// selected use's seeds and its own coordinate seed.
    fn documented_selection(h: u64, sel: u32, s: u32, j: u32, count: u32) -> f32 {
        let n = s as u64 * count as u64 + j as u64;
        let own = UseSeeds::derive(h, sel, (n >> 32) as u32);
        let z = match first_vertex_sobol_dimensions(sel) {
            Some([dz, _]) if count == 1 => {
                let shuffled = owen_scramble(s, UseSeeds::derive(h, dims::CAMERA, 0).shuffle);
                owen_sobol_coordinate(shuffled, dz, own.x)
            }
            _ => {
                let point = UseSeeds::derive(h, sel + 1, (n >> 32) as u32);
                owen_sobol_selection(n as u32, &point, own.x)
            }
        };
        fixed_to_f32(z)
    }

    /// The sampler is the documented function of (key, draw), with `n = s · count + j`, on the
    /// single-draw fast path, the general path, and past 2³² points (the next epoch's seeds).
    #[test]
    fn sampler_is_the_documented_function_of_key_and_draw() {
        let h = pixel_hash(11, 4242);
        for (s, j, count) in [
            (0u32, 0u32, 1u32),
            (77, 0, 1),
            (77, 2, 3),
            (u32::MAX, 299, 300),
        ] {
            let n = s as u64 * count as u64 + j as u64;
            let mut smp = SobolSampler::new(11, 4242, s);
            let p = smp.sample_2d(Draw::new(dims::LIGHT_POINT, j, count));
            assert_eq!(
                p,
                documented_2d(h, dims::LIGHT_POINT, s, j, count),
                "s={s} j={j}"
            );
            assert_eq!(smp.sample_1d(Draw::new(dims::LIGHT_POINT, j, count)), p.x);
            if count > 1 {
                let seeds = UseSeeds::derive(h, dims::LIGHT_POINT, (n >> 32) as u32);
                assert_eq!(fixed_to_f32(owen_sobol_1d(n as u32, &seeds)), p.x);
            }
            assert_eq!(
                smp.sample_1d(Draw::new(dims::LIGHT_SELECT, j, count)),
                documented_selection(h, dims::LIGHT_SELECT, s, j, count),
                "selection s={s} j={j}"
            );
            // A use that is padded at count 1 too (the second vertex's point on the light).
            let deep = dims::LIGHT_POINT + dims::PER_VERTEX;
            let seeds = UseSeeds::derive(h, deep, (n >> 32) as u32);
            let [x, y] = owen_sobol_2d(n as u32, &seeds);
            assert_eq!(
                smp.sample_2d(Draw::new(deep, j, count)),
                Vec2::new(fixed_to_f32(x), fixed_to_f32(y))
            );
        }
        // Past 2³² points the scramble changes: the same low 32 bits, another epoch.
        let a = UseSeeds::derive(h, dims::LIGHT_POINT, 0);
        let b = UseSeeds::derive(h, dims::LIGHT_POINT, 1);
        assert_ne!(a, b);
    }

    /// The first points of Sobol dimension 2: `m = 1, 3, 3, 9, 29, 23` (Joe & Kuo's initial
    /// numbers 1, 3 and the recurrence of `x² + x + 1`), so points 1, 2, 4 are v₁ = .1, v₂ = .11,
    /// v₃ = .011 and point 3 is v₁ ⊕ v₂ = .01.
    #[test]
    fn sobol_dimension_2_first_points() {
        let m: Vec<u32> = (0..6).map(|k| SOBOL_DIRECTIONS[2][k] >> (31 - k)).collect();
        assert_eq!(m, [1, 3, 3, 9, 29, 23]);
        let z = |i: u32| sobol_3d(i)[2] as f64 / 4_294_967_296.0;
        assert_eq!(
            [z(0), z(1), z(2), z(3), z(4)],
            [0.0, 0.5, 0.75, 0.25, 0.375]
        );
        for i in [0u32, 1, 77, 123_456, u32::MAX] {
            assert_eq!(sobol_3d(i)[..2], sobol_2d(i));
        }
    }

    /// Unscrambled, every aligned block of 2ᵐ points of dimensions 0, 1, 2 is a (1, m, 3)-net:
    /// every elementary box 2⁻ᵃ × 2⁻ᵇ × 2⁻ᶜ of volume 2¹⁻ᵐ holds exactly two points (m ≤ 10, for
    /// blocks at a few offsets). Not a (0, m, 3)-net from m = 2 on (none exists in base 2).
    #[test]
    fn unscrambled_blocks_of_three_dimensions_are_1_nets() {
        for m in 1..=10u32 {
            for block in [0u32, 1, 7, 12345] {
                let start = block.wrapping_mul(1 << m);
                let pts: Vec<[u32; 3]> = (0..1u32 << m).map(|i| sobol_3d(start + i)).collect();
                let q = m - 1;
                for a in 0..=q {
                    for b in 0..=q - a {
                        let c = q - a - b;
                        let mut count = vec![0u8; 1 << q];
                        for p in &pts {
                            let cx = if a == 0 { 0 } else { p[0] >> (32 - a) };
                            let cy = if b == 0 { 0 } else { p[1] >> (32 - b) };
                            let cz = if c == 0 { 0 } else { p[2] >> (32 - c) };
                            count[((cx << (b + c)) | (cy << c) | cz) as usize] += 1;
                        }
                        assert!(
                            count.iter().all(|&k| k == 2),
                            "m={m} block={block} box 2^-{a} x 2^-{b} x 2^-{c}"
                        );
                    }
                }
            }
        }
    }

    /// Selections are the uses right before the 2-D use they select for, at every depth.
    #[test]
    fn selections_select_for_the_next_use() {
        assert_eq!(
            dims::selected_use(dims::LIGHT_SELECT),
            Some(dims::LIGHT_POINT)
        );
        assert_eq!(
            dims::selected_use(dims::BSDF_LOBE),
            Some(dims::BSDF_DIRECTION)
        );
        for d in 0..4 {
            let o = d * dims::PER_VERTEX;
            assert_eq!(
                dims::selected_use(dims::LIGHT_SELECT + o),
                Some(dims::LIGHT_POINT + o)
            );
            assert_eq!(
                dims::selected_use(dims::BSDF_LOBE + o),
                Some(dims::BSDF_DIRECTION + o)
            );
            for u in [
                dims::TECHNIQUE_CHOICE,
                dims::LIGHT_POINT,
                dims::LIGHT_POINT + 1,
                dims::BSDF_DIRECTION,
                dims::BSDF_DIRECTION + 1,
                dims::ROULETTE,
            ] {
                assert_eq!(dims::selected_use(u + o), None, "dimension {}", u + o);
            }
        }
        assert_eq!(dims::selected_use(dims::CAMERA), None);
        assert_eq!(dims::selected_use(dims::CAMERA + 1), None);
    }

    /// (seed, pixel, sample index) of the cache tests: the zero key, small and large pixels, the
    /// last sample index.
    const SAMPLE_KEYS: [(u64, u64, u32); 4] =
        [(0, 0, 0), (3, 17, 5), (9, 123_456, 77), (1, 2, u32::MAX)];

    /// The point a selection selects for is the same whether the selection was drawn first
    /// (the cached seeds and shuffled number) or not, and a cache of another draw is not used.
    #[test]
    fn selected_point_after_its_selection_is_the_same_point() {
        for (seed, pixel, s) in SAMPLE_KEYS {
            for (sel, count) in [
                (dims::LIGHT_SELECT, 1u32),
                (dims::BSDF_LOBE, 3),
                (dims::LIGHT_SELECT + dims::PER_VERTEX, 300),
            ] {
                for j in [0, count / 2, count - 1] {
                    let point = Draw::new(sel + 1, j, count);
                    let fresh = SobolSampler::new(seed, pixel, s).sample_2d(point);
                    let mut after = SobolSampler::new(seed, pixel, s);
                    let z = after.sample_1d(Draw::new(sel, j, count));
                    assert_eq!(
                        after.sample_2d(point),
                        fresh,
                        "seed {seed} pixel {pixel} s {s} j {j}"
                    );
                    assert_eq!(after.sample_1d(Draw::new(sel, j, count)), z);
                    // Another draw of the same use, and another use, after the selection.
                    let mut other = SobolSampler::new(seed, pixel, s);
                    other.sample_1d(Draw::new(sel, j, count));
                    let k = (j + 1) % count;
                    let next = Draw::new(sel + 1, k, count);
                    if k != j {
                        assert_eq!(
                            other.sample_2d(next),
                            SobolSampler::new(seed, pixel, s).sample_2d(next)
                        );
                    }
                    let cam = Draw::once(dims::CAMERA);
                    assert_eq!(
                        other.sample_2d(cam),
                        SobolSampler::new(seed, pixel, s).sample_2d(cam)
                    );
                }
            }
        }
    }

    /// The five single draws that [`FirstVertex`] computes up front are, each, the documented
    /// function of key and draw ([`documented_2d`], [`documented_selection`]), and so is a
    /// 1-D draw of each 2-D use (its first coordinate). Draws of the same uses that are not
    /// single draws (`count` > 1, or the second vertex) do not come from the cache.
    #[test]
    fn first_vertex_cache_is_the_documented_function() {
        for (seed, pixel, s) in SAMPLE_KEYS {
            let h = pixel_hash(seed, pixel);
            let mut smp = SobolSampler::new(seed, pixel, s);
            for d in [dims::CAMERA, dims::LIGHT_POINT, dims::BSDF_DIRECTION] {
                let p = documented_2d(h, d, s, 0, 1);
                assert_eq!(smp.sample_2d(Draw::once(d)), p, "2-D use {d}, s {s}");
                assert_eq!(smp.sample_1d(Draw::once(d)), p.x, "1-D draw of {d}, s {s}");
            }
            // The camera is the plain padded point of its own seeds.
            let [x, y] = owen_sobol_2d(s, &UseSeeds::derive(h, dims::CAMERA, 0));
            assert_eq!(
                smp.sample_2d(Draw::once(dims::CAMERA)),
                Vec2::new(fixed_to_f32(x), fixed_to_f32(y))
            );
            for d in [dims::LIGHT_SELECT, dims::BSDF_LOBE] {
                assert_eq!(
                    smp.sample_1d(Draw::once(d)),
                    documented_selection(h, d, s, 0, 1),
                    "selection {d}, s {s}"
                );
            }
            // Not single draws: the next vertex's dimensions, and point number 2s + 1.
            for d in [dims::LIGHT_POINT, dims::BSDF_DIRECTION] {
                let v = d + dims::PER_VERTEX;
                assert_eq!(
                    smp.sample_2d(Draw::once(v)),
                    documented_2d(h, v, s, 0, 1),
                    "use {v}"
                );
            }
            for (sel, d) in [
                (dims::LIGHT_SELECT, dims::LIGHT_POINT),
                (dims::BSDF_LOBE, dims::BSDF_DIRECTION),
            ] {
                let z = smp.sample_1d(Draw::new(sel, 1, 2));
                assert_eq!(
                    z,
                    documented_selection(h, sel, s, 1, 2),
                    "use {sel}, 1 of 2"
                );
                let p = smp.sample_2d(Draw::new(d, 1, 2));
                assert_eq!(p, documented_2d(h, d, s, 1, 2), "use {d}, 1 of 2");
            }
        }
    }

    /// The direction numbers are Joe & Kuo's: the initial m of each dimension and the next
    /// ones from the integer form of the recurrence, `mₖ = 2a₁mₖ₋₁ ⊕ 2²a₂mₖ₋₂ ⊕ … ⊕
    /// 2ˢmₖ₋ₛ ⊕ mₖ₋ₛ`, worked out separately (a short script, not this code) for the first eight
    /// of each.
    #[test]
    fn direction_numbers_are_joe_and_kuo() {
        let expect: [[u32; 8]; SOBOL_DIMENSIONS] = [
            [1; 8],
            [1, 3, 5, 15, 17, 51, 85, 255],
            [1, 3, 3, 9, 29, 23, 71, 197],
            [1, 3, 1, 5, 31, 29, 81, 147],
            [1, 1, 1, 11, 31, 55, 61, 157],
            [1, 1, 3, 3, 25, 9, 43, 251],
            [1, 3, 5, 13, 11, 37, 31, 227],
            [1, 1, 5, 5, 17, 9, 9, 45],
        ];
        for (d, e) in expect.iter().enumerate() {
            let m: Vec<u32> = (0..8).map(|k| SOBOL_DIRECTIONS[d][k] >> (31 - k)).collect();
            assert_eq!(m, e, "dimension {d}");
        }
    }

    #[test]
    fn one_d_is_the_first_coordinate_of_two_d() {
        let s = SobolSampler::new(3, 17, 5);
        for d in [0u32, 2, 4, 9, 100] {
            let draw = Draw::new(d, 2, 3);
            let mut a = s;
            let mut b = s;
            assert_eq!(a.sample_1d(draw), b.sample_2d(draw).x);
        }
    }
}
