//! Where an estimator's random numbers come from.
//!
//! An estimator never draws from a concrete generator: it asks a [`Sampler`] for the point of a
//! named *use* ([`Draw`]). A use is a fixed block of dimensions — the camera jitter, the light
//! selection, the point on the light, the BSDF lobe choice, the BSDF direction, the one-sample
//! model's technique choice — and a draw says which of the `count` draws of that use in this
//! pixel sample it is. The independent sampler ignores all of that and hands out its stream in
//! order; a low-discrepancy sampler uses it to give each use its own dimensions and to keep the
//! `count` draws of one use, over all of a pixel's samples, one stratified point set.
//!
//! The dimension blocks are listed once, in [`dims`], and are the same for every estimator.

use crate::rng::Pcg32;
use glam::Vec2;

/// One use of random numbers inside a pixel sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Draw {
    /// The first dimension of the use (see [`dims`]); a 2-D draw uses `dimension` and
    /// `dimension + 1`.
    pub dimension: u32,
    /// Which draw of this use within the pixel sample, `0 ≤ index < count` (e.g. the `j`-th of
    /// n_L light samples).
    pub index: u32,
    /// How many draws of this use every pixel sample makes (n_L, n_B, or 1).
    pub count: u32,
}

impl Draw {
    /// The `index`-th of `count` draws of the use starting at `dimension`.
    #[inline]
    pub const fn new(dimension: u32, index: u32, count: u32) -> Self {
        Draw {
            dimension,
            index,
            count,
        }
    }

    /// The single draw of a use that every pixel sample makes once.
    #[inline]
    pub const fn once(dimension: u32) -> Self {
        Draw::new(dimension, 0, 1)
    }
}

/// The dimension blocks, allocated once for every estimator. Each constant is the first
/// dimension of a use; 2-D uses take two. Dimensions of the direct-lighting estimators at one
/// shading point; a path tracer adds [`dims::PER_VERTEX`] per bounce to every vertex use.
pub mod dims {
    /// Camera jitter inside the pixel (2-D).
    pub const CAMERA: u32 = 0;
    /// The one-sample model's choice of technique (1-D).
    pub const TECHNIQUE_CHOICE: u32 = 2;
    /// Light selection (1-D).
    pub const LIGHT_SELECT: u32 = 3;
    /// The point on the chosen light (2-D).
    pub const LIGHT_POINT: u32 = 4;
    /// The BSDF's lobe choice (1-D).
    pub const BSDF_LOBE: u32 = 6;
    /// The BSDF's direction (2-D).
    pub const BSDF_DIRECTION: u32 = 7;
    /// The path tracer's Russian-roulette decision at a vertex (1-D).
    pub const ROULETTE: u32 = 9;
    /// Dimensions of one shading point's uses (technique choice to Russian roulette, 2 … 9); a
    /// path vertex at depth `d` offsets them by `d · PER_VERTEX`.
    pub const PER_VERTEX: u32 = 8;

    /// The 2-D use that the 1-D use starting at `dimension` is a *selection* for, if it is one:
    /// the light selection ([`LIGHT_SELECT`]) chooses the light that the point on the light
    /// ([`LIGHT_POINT`]) samples, the lobe choice ([`BSDF_LOBE`]) the lobe that the BSDF
    /// direction ([`BSDF_DIRECTION`]) samples, at every path vertex. A low-discrepancy sampler
    /// draws such a pair as one 3-D point (see `veach_sampling::sobol`), so that the points that
    /// select one light (or lobe) are themselves well stratified on it; all other uses are
    /// independent of each other.
    #[inline]
    pub const fn selected_use(dimension: u32) -> Option<u32> {
        if dimension < TECHNIQUE_CHOICE {
            return None;
        }
        let role = (dimension - TECHNIQUE_CHOICE) % PER_VERTEX + TECHNIQUE_CHOICE;
        if role == LIGHT_SELECT || role == BSDF_LOBE {
            Some(dimension + 1)
        } else {
            None
        }
    }
}

/// A source of sample points for one pixel sample. Implementations are created for (seed,
/// pixel, sample index) and are a pure function of it and of the draws asked for.
pub trait Sampler {
    /// A point of [0, 1) for a 1-D use.
    fn sample_1d(&mut self, draw: Draw) -> f32;
    /// A point of [0, 1)² for a 2-D use (dimensions `draw.dimension` and `+ 1`).
    fn sample_2d(&mut self, draw: Draw) -> Vec2;
}

/// Independent uniform numbers: a PCG32 stream per pixel sample ([`Pcg32::for_sample`]), drawn
/// in the order they are asked for. [`Draw`] is ignored, so the numbers a use gets depend on the
/// draws before it — harmless for independent numbers, and exactly what every render before the
/// sampler abstraction did (the images are bitwise the same).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IndependentSampler {
    rng: Pcg32,
}

impl IndependentSampler {
    /// The sampler of pixel sample `sample_index` of pixel `pixel` under `seed`.
    #[inline]
    pub fn new(seed: u64, pixel: u64, sample_index: u64) -> Self {
        IndependentSampler {
            rng: Pcg32::for_sample(seed, pixel, sample_index),
        }
    }

    /// A sampler on an existing stream (tests, and renderers with their own streams).
    #[inline]
    pub fn from_rng(rng: Pcg32) -> Self {
        IndependentSampler { rng }
    }
}

impl Sampler for IndependentSampler {
    #[inline]
    fn sample_1d(&mut self, _draw: Draw) -> f32 {
        self.rng.next_f32()
    }

    #[inline]
    fn sample_2d(&mut self, _draw: Draw) -> Vec2 {
        self.rng.next_2d()
    }
}

/// A bare stream is an independent sampler too (tests and simple callers).
impl Sampler for Pcg32 {
    #[inline]
    fn sample_1d(&mut self, _draw: Draw) -> f32 {
        self.next_f32()
    }

    #[inline]
    fn sample_2d(&mut self, _draw: Draw) -> Vec2 {
        self.next_2d()
    }
}

/// Which pixel sample a sampler serves: its random numbers are a pure function of this key and
/// of the draws asked for, whatever thread or tile computes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleKey {
    /// The render's seed.
    pub seed: u64,
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// Image width (the pixel's linear index is `y · width + x`).
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// The sample's index within its pixel.
    pub index: u32,
}

impl SampleKey {
    /// The pixel's row-major linear index `y · width + x`.
    #[inline]
    pub fn pixel(&self) -> u64 {
        self.y as u64 * self.width as u64 + self.x as u64
    }
}

/// A sampler that a renderer creates afresh for every pixel sample.
pub trait PixelSampler: Sampler + Sized {
    /// The sampler of one pixel sample.
    fn for_sample(key: &SampleKey) -> Self;
}

impl PixelSampler for IndependentSampler {
    #[inline]
    fn for_sample(key: &SampleKey) -> Self {
        IndependentSampler::new(key.seed, key.pixel(), key.index as u64)
    }
}
