//! The film: exact per-pixel sums of the samples, in fixed point.
//!
//! Every sample value is converted to an integer multiple of 2^−48 ([`fixed`]) and added to
//! per-pixel `i128` sums, so a pixel's sums do not depend on the order in which its samples
//! are added. A render split by sample index over several machines ([`Film::merge`]) therefore
//! gives bitwise the image of the single-machine render, and the image is a pure function of
//! the samples. The mean is computed once, at output, as `sum / count`.
//!
//! Compared with the running `f32` means this film replaced (Welford 1962), the mean is more
//! accurate: the sum is exact (the only rounding is the quantisation of values below 2^−24 to a
//! multiple of 2^−48, an absolute error of at most 2^−49 per sample) and is rounded once when
//! divided, whereas a running `f32` mean rounds at every sample (a relative error growing like
//! n·2^−24). The variance is exact as well: the sum of squares is an exact 256-bit integer and
//! `n·Σq² − (Σq)²` is computed in integers, with no cancellation.

pub mod fixed;

use fixed::{LIMIT, U256, fixed_mean, fixed_variance, to_fixed};
use glam::Vec3;
use std::ops::Range;

/// One layer of per-pixel means that a film can accumulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layer {
    /// The image: `emission + direct` per sample.
    Image,
    /// The light technique's weighted contribution w_L f/p_L (`Technique::Light`).
    Light,
    /// The BSDF technique's weighted contribution w_B f/p_B (`Technique::Bsdf`).
    Bsdf,
    /// The light technique's unweighted estimate f/p_L.
    LightUnweighted,
    /// The BSDF technique's unweighted estimate f/p_B.
    BsdfUnweighted,
    /// The emitted radiance seen directly: the camera ray's (an emitter, MIS-weighted against
    /// the emitter splats, or the environment on a miss) plus the splats that land in the pixel
    /// ([`crate::splat`]). For the direct integrator, `light + bsdf + emission = image` (up to
    /// the `f32` rounding of each sample's sum).
    Emission,
    /// The BSDF's albedo estimate at the camera ray's first hit (`Bsdf::albedo_hint`; 0 on a
    /// miss): a denoiser's albedo feature.
    Albedo,
    /// The world-space shading normal at the first hit, facing the camera (0 on a miss): a
    /// denoiser's normal feature. The mean of unit normals, so shorter than 1 on silhouettes.
    Normal,
}

impl Layer {
    /// Every layer, in the order a film stores them.
    pub const ALL: [Layer; 8] = [
        Layer::Image,
        Layer::Light,
        Layer::Bsdf,
        Layer::LightUnweighted,
        Layer::BsdfUnweighted,
        Layer::Emission,
        Layer::Albedo,
        Layer::Normal,
    ];

    /// The layer's name in EXR files (`image` is written as the plain R, G, B channels).
    pub const fn name(self) -> &'static str {
        match self {
            Layer::Image => "image",
            Layer::Light => "light",
            Layer::Bsdf => "bsdf",
            Layer::LightUnweighted => "light_unweighted",
            Layer::BsdfUnweighted => "bsdf_unweighted",
            Layer::Emission => "emission",
            Layer::Albedo => "albedo",
            Layer::Normal => "normal",
        }
    }

    /// The layer of a [`Layer::name`].
    pub fn from_name(name: &str) -> Option<Layer> {
        Layer::ALL.into_iter().find(|l| l.name() == name)
    }
}

/// Which layers a film accumulates besides the image, the sample counts and the coverage
/// (always kept). Each layer costs three `i128` sums per pixel and work per sample, so only
/// what an output needs should be asked for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FilmLayers {
    /// The four technique layers: [`Layer::Light`], [`Layer::Bsdf`],
    /// [`Layer::LightUnweighted`], [`Layer::BsdfUnweighted`].
    pub techniques: bool,
    /// [`Layer::Emission`].
    pub emission: bool,
    /// [`Layer::Albedo`].
    pub albedo: bool,
    /// [`Layer::Normal`].
    pub normal: bool,
    /// The exact sum of squares of the image, for [`PixelStats::variance`] (two 128-bit words
    /// per channel).
    pub variance: bool,
}

impl FilmLayers {
    /// The image only.
    pub const IMAGE: FilmLayers = FilmLayers {
        techniques: false,
        emission: false,
        albedo: false,
        normal: false,
        variance: false,
    };

    /// Every layer and the variance.
    pub const ALL: FilmLayers = FilmLayers {
        techniques: true,
        emission: true,
        albedo: true,
        normal: true,
        variance: true,
    };

    /// Whether `layer` is accumulated.
    pub fn contains(&self, layer: Layer) -> bool {
        match layer {
            Layer::Image => true,
            Layer::Light | Layer::Bsdf | Layer::LightUnweighted | Layer::BsdfUnweighted => {
                self.techniques
            }
            Layer::Emission => self.emission,
            Layer::Albedo => self.albedo,
            Layer::Normal => self.normal,
        }
    }

    /// The accumulated layers in storage order (the image first).
    pub fn layers(&self) -> Vec<Layer> {
        Layer::ALL
            .into_iter()
            .filter(|&l| self.contains(l))
            .collect()
    }

    /// The position of `layer` among [`FilmLayers::layers`].
    fn slot(&self, layer: Layer) -> Option<usize> {
        self.layers().iter().position(|&l| l == layer)
    }
}

/// Everything the film receives from one pixel sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilmSample {
    /// Le seen directly along the camera ray.
    pub emission: Vec3,
    /// The direct-lighting estimate at the hit (zero on a miss); the sample's value is
    /// `emission + direct`.
    pub direct: Vec3,
    /// Each technique's weighted share of `direct` (light first, then BSDF).
    pub weighted: [Vec3; 2],
    /// Each technique's unweighted estimate.
    pub unweighted: [Vec3; 2],
    /// The BSDF's albedo estimate at the first hit (zero on a miss).
    pub albedo: Vec3,
    /// The shading normal at the first hit (zero on a miss).
    pub normal: Vec3,
    /// Whether the camera ray hit geometry (for the coverage, i.e. alpha).
    pub hit: bool,
}

impl FilmSample {
    /// Whether [`Film::accumulate`] keeps this sample: every radiance value — `emission`,
    /// `direct`, their sum and the technique values — finite and within the fixed-point range.
    #[inline]
    pub fn accepted(&self) -> bool {
        in_range(self.emission + self.direct)
            && in_range(self.emission)
            && in_range(self.direct)
            && in_range(self.weighted[0])
            && in_range(self.weighted[1])
            && in_range(self.unweighted[0])
            && in_range(self.unweighted[1])
    }
}

/// A pixel's sample counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct PixelCounts {
    /// Samples accumulated.
    pub count: u32,
    /// Samples discarded because some value was NaN or infinite.
    pub nonfinite: u32,
    /// Samples discarded because some value was finite but not representable in the
    /// fixed-point format (`|v| ≥ 2^47`, see [`fixed::LIMIT`]).
    pub out_of_range: u32,
    /// Accumulated samples whose camera ray hit geometry.
    pub hits: u32,
}

impl PixelCounts {
    /// Every sample this pixel received, kept or discarded.
    pub fn received(&self) -> u64 {
        self.count as u64 + self.nonfinite as u64 + self.out_of_range as u64
    }
}

/// A pixel's statistics, computed from the film's exact sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Samples accumulated.
    pub count: u32,
    /// Samples discarded as NaN or infinite.
    pub nonfinite: u32,
    /// Samples discarded as beyond the fixed-point range.
    pub out_of_range: u32,
    /// Accumulated samples whose camera ray hit geometry.
    pub hits: u32,
    /// Mean radiance.
    pub mean: Vec3,
    /// The unbiased sample variance of one sample per channel (0 below two samples, and 0 if
    /// the film did not accumulate [`FilmLayers::variance`]).
    pub sample_variance: Vec3,
}

impl PixelStats {
    /// The unbiased sample variance of one sample, `Σ (x − x̄)² / (n − 1)`, per channel.
    #[inline]
    pub fn variance(&self) -> Vec3 {
        self.sample_variance
    }

    /// The variance of the pixel's mean, `variance / n`.
    #[inline]
    pub fn variance_of_mean(&self) -> Vec3 {
        if self.count < 2 {
            Vec3::ZERO
        } else {
            self.sample_variance / self.count as f32
        }
    }

    /// The coverage: the fraction of the accumulated samples whose camera ray hit geometry.
    #[inline]
    pub fn alpha(&self) -> f32 {
        if self.count == 0 {
            0.0
        } else {
            (self.hits as f64 / self.count as f64) as f32
        }
    }
}

/// Why films cannot be merged or assembled.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FilmError {
    /// The films differ in size.
    #[error("films differ in size: {0}x{1} vs {2}x{3}")]
    Size(u32, u32, u32, u32),
    /// The films accumulated different layers.
    #[error("films accumulated different layers: {0:?} vs {1:?}")]
    Layers(FilmLayers, FilmLayers),
    /// The sample ranges are not adjacent.
    #[error("sample ranges {0:?} and {1:?} are not adjacent")]
    NotAdjacent(Range<u32>, Range<u32>),
    /// A pixel's counts overflow or disagree with the sample range.
    #[error("pixel ({x}, {y}): {reason}")]
    Counts {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// What is wrong.
        reason: String,
    },
    /// Raw data of the wrong length.
    #[error("{what}: {found} values, expected {expected}")]
    Length {
        /// Which array.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The expected length.
        expected: usize,
    },
}

/// A rendered image: per-pixel exact sums of samples `first_sample .. first_sample + spp`,
/// `width × height` pixels in row-major order, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel rendered (every pixel received samples `first_sample ..
    /// first_sample + spp`).
    pub spp: u32,
    /// The index of the first sample rendered (0 unless this is a part of a render).
    pub first_sample: u32,
    layers: FilmLayers,
    /// 3 × the number of accumulated layers: `i128` sums per pixel.
    stride: usize,
    counts: Vec<PixelCounts>,
    sums: Vec<i128>,
    squares: Vec<U256>,
}

/// A vector of three values with `|v| <` [`LIMIT`] per channel (false for NaN and infinities).
#[inline]
fn in_range(v: Vec3) -> bool {
    v.abs().cmplt(Vec3::splat(LIMIT)).all()
}

/// `v` with any unrepresentable channel replaced by 0 (for the bounded feature layers).
#[inline]
fn sanitise(v: Vec3) -> Vec3 {
    Vec3::select(v.abs().cmplt(Vec3::splat(LIMIT)), v, Vec3::ZERO)
}

#[inline]
fn add3(sums: &mut [i128], v: Vec3) {
    sums[0] += to_fixed(v.x);
    sums[1] += to_fixed(v.y);
    sums[2] += to_fixed(v.z);
}

impl Film {
    /// An empty film (no samples) whose first sample will be `first_sample`.
    pub fn new(width: u32, height: u32, first_sample: u32, layers: FilmLayers) -> Film {
        let n = width as usize * height as usize;
        let stride = 3 * layers.layers().len();
        Film {
            width,
            height,
            spp: 0,
            first_sample,
            layers,
            stride,
            counts: vec![PixelCounts::default(); n],
            sums: vec![0; n * stride],
            squares: if layers.variance {
                vec![U256::ZERO; 3 * n]
            } else {
                Vec::new()
            },
        }
    }

    /// The layers this film accumulates.
    pub fn layers(&self) -> FilmLayers {
        self.layers
    }

    /// The sample indices every pixel received.
    pub fn samples(&self) -> Range<u32> {
        self.first_sample..self.first_sample + self.spp
    }

    /// Adds one sample to the pixel with row-major index `index`. The sample is discarded,
    /// and counted, if any of its radiance values — `emission`, `direct`, their sum, and the
    /// technique values, whether or not the technique layers are accumulated (so the image
    /// does not depend on which layers are) — is NaN or infinite (`nonfinite`) or beyond the
    /// fixed-point range (`out_of_range`). The bounded albedo and normal are sanitised (an
    /// unrepresentable channel counts as 0) instead. Does not change `spp`: the renderer sets
    /// it once every pixel has received its samples.
    #[inline]
    pub fn accumulate(&mut self, index: usize, s: &FilmSample) {
        let value = s.emission + s.direct;
        let counts = &mut self.counts[index];
        if !s.accepted() {
            let finite = value.is_finite()
                && s.emission.is_finite()
                && s.direct.is_finite()
                && s.weighted
                    .iter()
                    .chain(&s.unweighted)
                    .all(|v| v.is_finite());
            if finite {
                counts.out_of_range += 1;
            } else {
                counts.nonfinite += 1;
            }
            return;
        }
        counts.count += 1;
        counts.hits += s.hit as u32;
        let sums = &mut self.sums[index * self.stride..(index + 1) * self.stride];
        let q = [to_fixed(value.x), to_fixed(value.y), to_fixed(value.z)];
        sums[0] += q[0];
        sums[1] += q[1];
        sums[2] += q[2];
        let mut k = 3;
        if self.layers.techniques {
            for v in [
                s.weighted[0],
                s.weighted[1],
                s.unweighted[0],
                s.unweighted[1],
            ] {
                add3(&mut sums[k..k + 3], v);
                k += 3;
            }
        }
        if self.layers.emission {
            add3(&mut sums[k..k + 3], s.emission);
            k += 3;
        }
        if self.layers.albedo {
            add3(&mut sums[k..k + 3], sanitise(s.albedo));
            k += 3;
        }
        if self.layers.normal {
            add3(&mut sums[k..k + 3], sanitise(s.normal));
        }
        if self.layers.variance {
            let sq = &mut self.squares[3 * index..3 * index + 3];
            for c in 0..3 {
                sq[c] = sq[c].wrapping_add(U256::square(q[c]));
            }
        }
    }

    /// Adds `value` to the pixel's radiance sum and `weighted` to its technique shares (when
    /// accumulated), without counting a sample: a correction that belongs to samples already
    /// accumulated (optimal MIS's α, applied once it is known). The variance layer is not
    /// changed. Values beyond the fixed-point range are not added.
    pub(crate) fn add_to_sums(&mut self, index: usize, value: Vec3, weighted: [Vec3; 2]) {
        if !(in_range(value) && in_range(weighted[0]) && in_range(weighted[1])) {
            return;
        }
        let sums = &mut self.sums[index * self.stride..(index + 1) * self.stride];
        add3(&mut sums[0..3], value);
        if self.layers.techniques {
            add3(&mut sums[3..6], weighted[0]);
            add3(&mut sums[6..9], weighted[1]);
        }
    }

    /// Copies the pixels of `tile` (a film of the same layers) into this film at (`x0`, `y0`).
    pub(crate) fn blit(&mut self, tile: &Film, x0: u32, y0: u32) {
        debug_assert_eq!(self.layers, tile.layers);
        let (w, tw) = (self.width as usize, tile.width as usize);
        for j in 0..tile.height as usize {
            let dst = (y0 as usize + j) * w + x0 as usize;
            let src = j * tw;
            self.counts[dst..dst + tw].copy_from_slice(&tile.counts[src..src + tw]);
            let s = self.stride;
            self.sums[dst * s..(dst + tw) * s].copy_from_slice(&tile.sums[src * s..(src + tw) * s]);
            if self.layers.variance {
                self.squares[3 * dst..3 * (dst + tw)]
                    .copy_from_slice(&tile.squares[3 * src..3 * (src + tw)]);
            }
        }
    }

    /// The statistics of the pixel at column `x`, row `y`.
    pub fn pixel(&self, x: u32, y: u32) -> PixelStats {
        self.stats((y * self.width + x) as usize)
    }

    fn stats(&self, i: usize) -> PixelStats {
        let c = self.counts[i];
        let s = &self.sums[i * self.stride..i * self.stride + 3];
        let mean = Vec3::new(
            fixed_mean(s[0], c.count),
            fixed_mean(s[1], c.count),
            fixed_mean(s[2], c.count),
        );
        let sample_variance = if self.layers.variance {
            let q = &self.squares[3 * i..3 * i + 3];
            Vec3::new(
                fixed_variance(s[0], q[0], c.count) as f32,
                fixed_variance(s[1], q[1], c.count) as f32,
                fixed_variance(s[2], q[2], c.count) as f32,
            )
        } else {
            Vec3::ZERO
        };
        PixelStats {
            count: c.count,
            nonfinite: c.nonfinite,
            out_of_range: c.out_of_range,
            hits: c.hits,
            mean,
            sample_variance,
        }
    }

    /// The mean radiance image.
    pub fn mean(&self) -> Vec<Vec3> {
        self.layer(Layer::Image).unwrap_or_default()
    }

    /// The per-pixel mean of `layer`, or `None` if the film did not accumulate it.
    pub fn layer(&self, layer: Layer) -> Option<Vec<Vec3>> {
        let k = 3 * self.layers.slot(layer)?;
        Some(
            self.counts
                .iter()
                .zip(self.sums.chunks_exact(self.stride.max(1)))
                .map(|(c, s)| {
                    Vec3::new(
                        fixed_mean(s[k], c.count),
                        fixed_mean(s[k + 1], c.count),
                        fixed_mean(s[k + 2], c.count),
                    )
                })
                .collect(),
        )
    }

    /// A technique layer: `weighted` selects wᵢ f/pᵢ, else the unweighted f/pᵢ.
    ///
    /// # Panics
    /// If the film did not accumulate the technique layers ([`FilmLayers::techniques`]).
    pub fn technique(&self, technique: crate::Technique, weighted: bool) -> Vec<Vec3> {
        let layer = match (technique, weighted) {
            (crate::Technique::Light, true) => Layer::Light,
            (crate::Technique::Light, false) => Layer::LightUnweighted,
            (crate::Technique::Bsdf, true) => Layer::Bsdf,
            (crate::Technique::Bsdf, false) => Layer::BsdfUnweighted,
        };
        self.layer(layer)
            .expect("the render did not accumulate the technique layers (FilmLayers::techniques)")
    }

    /// The per-pixel variance of the mean, or `None` without [`FilmLayers::variance`].
    pub fn variance_of_mean(&self) -> Option<Vec<Vec3>> {
        self.layers.variance.then(|| {
            (0..self.counts.len())
                .map(|i| self.stats(i).variance_of_mean())
                .collect()
        })
    }

    /// The per-pixel coverage (alpha): the fraction of samples whose camera ray hit geometry.
    pub fn alpha(&self) -> Vec<f32> {
        self.counts
            .iter()
            .map(|c| {
                PixelStats {
                    count: c.count,
                    hits: c.hits,
                    ..Default::default()
                }
                .alpha()
            })
            .collect()
    }

    /// Total samples discarded as non-finite.
    pub fn nonfinite(&self) -> u64 {
        self.counts.iter().map(|c| c.nonfinite as u64).sum()
    }

    /// Total samples discarded as beyond the fixed-point range.
    pub fn out_of_range(&self) -> u64 {
        self.counts.iter().map(|c| c.out_of_range as u64).sum()
    }

    /// The per-pixel counts (row-major).
    pub fn counts(&self) -> &[PixelCounts] {
        &self.counts
    }

    /// The per-pixel fixed-point sums (row-major; per pixel, for each of
    /// [`FilmLayers::layers`], the R, G, B sums of `round(v · 2^48)`).
    pub fn sums(&self) -> &[i128] {
        &self.sums
    }

    /// The per-pixel exact sums of squares of the image's fixed-point values (R, G, B per
    /// pixel), empty without [`FilmLayers::variance`].
    pub fn squares(&self) -> &[U256] {
        &self.squares
    }

    /// A film from its raw data (as [`Film::counts`], [`Film::sums`] and [`Film::squares`]
    /// return it), checked for consistency: the lengths, and that every pixel received exactly
    /// `spp` samples and has no more hits than samples.
    pub fn from_raw(
        width: u32,
        height: u32,
        samples: Range<u32>,
        layers: FilmLayers,
        counts: Vec<PixelCounts>,
        sums: Vec<i128>,
        squares: Vec<U256>,
    ) -> Result<Film, FilmError> {
        let mut film = Film::new(0, 0, samples.start, layers);
        let n = width as usize * height as usize;
        let check = |what, found, expected| {
            if found == expected {
                Ok(())
            } else {
                Err(FilmError::Length {
                    what,
                    found,
                    expected,
                })
            }
        };
        check("counts", counts.len(), n)?;
        check("sums", sums.len(), n * film.stride)?;
        check(
            "squares",
            squares.len(),
            if layers.variance { 3 * n } else { 0 },
        )?;
        let spp = samples.end.saturating_sub(samples.start);
        for (i, c) in counts.iter().enumerate() {
            let (x, y) = ((i % width as usize) as u32, (i / width as usize) as u32);
            if c.received() != spp as u64 {
                return Err(FilmError::Counts {
                    x,
                    y,
                    reason: format!(
                        "received {} samples, the range {samples:?} has {spp}",
                        c.received()
                    ),
                });
            }
            if c.hits > c.count {
                return Err(FilmError::Counts {
                    x,
                    y,
                    reason: format!("{} hits of {} samples", c.hits, c.count),
                });
            }
        }
        film.width = width;
        film.height = height;
        film.spp = spp;
        film.counts = counts;
        film.sums = sums;
        film.squares = squares;
        Ok(film)
    }

    /// Adds the samples of `other`, a film of the same size and layers whose sample range is
    /// adjacent to this one's (before or after it). Integer sums: the result does not depend
    /// on the order of merging, and equals the film of one render of the joint range.
    pub fn merge(&mut self, other: &Film) -> Result<(), FilmError> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(FilmError::Size(
                self.width,
                self.height,
                other.width,
                other.height,
            ));
        }
        if self.layers != other.layers {
            return Err(FilmError::Layers(self.layers, other.layers));
        }
        let (a, b) = (self.samples(), other.samples());
        let first = if a.end == b.start {
            a.start
        } else if b.end == a.start {
            b.start
        } else {
            return Err(FilmError::NotAdjacent(a, b));
        };
        let spp = self
            .spp
            .checked_add(other.spp)
            .ok_or_else(|| FilmError::NotAdjacent(a.clone(), b.clone()))?;
        for (i, (c, d)) in self.counts.iter_mut().zip(&other.counts).enumerate() {
            let sum = |x: u32, y: u32| x.checked_add(y);
            let merged = (|| {
                Some(PixelCounts {
                    count: sum(c.count, d.count)?,
                    nonfinite: sum(c.nonfinite, d.nonfinite)?,
                    out_of_range: sum(c.out_of_range, d.out_of_range)?,
                    hits: sum(c.hits, d.hits)?,
                })
            })();
            *c = merged.ok_or_else(|| FilmError::Counts {
                x: (i % self.width as usize) as u32,
                y: (i / self.width as usize) as u32,
                reason: "sample counts overflow".into(),
            })?;
        }
        // |sum| < 2^127 for at most 2^32 − 1 samples of |q| < 2^95, and the merged count fits.
        for (s, t) in self.sums.iter_mut().zip(&other.sums) {
            *s = s.wrapping_add(*t);
        }
        for (s, t) in self.squares.iter_mut().zip(&other.squares) {
            *s = s.wrapping_add(*t);
        }
        self.first_sample = first;
        self.spp = spp;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(v: f32) -> FilmSample {
        FilmSample {
            direct: Vec3::splat(v),
            weighted: [Vec3::splat(v), Vec3::ZERO],
            ..Default::default()
        }
    }

    #[test]
    fn known_variance_of_one_two_three_four() {
        let mut film = Film::new(1, 1, 0, FilmLayers::ALL);
        for v in [1.0, 2.0, 3.0, 4.0] {
            film.accumulate(0, &sample(v));
        }
        film.spp = 4;
        let p = film.pixel(0, 0);
        assert_eq!(p.count, 4);
        assert_eq!(p.mean, Vec3::splat(2.5));
        // Σ (x − 2.5)² = 5, sample variance 5/3, variance of the mean 5/12.
        assert_eq!(p.variance(), Vec3::splat(5.0 / 3.0));
        assert_eq!(p.variance_of_mean(), Vec3::splat(5.0 / 12.0));
        assert_eq!(
            film.variance_of_mean().unwrap(),
            vec![Vec3::splat(5.0 / 12.0)]
        );
    }

    #[test]
    fn variance_needs_the_variance_layer() {
        let mut film = Film::new(1, 1, 0, FilmLayers::IMAGE);
        film.accumulate(0, &sample(1.0));
        film.accumulate(0, &sample(3.0));
        assert_eq!(film.variance_of_mean(), None);
        assert_eq!(film.layer(Layer::Light), None);
        assert_eq!(film.mean(), vec![Vec3::splat(2.0)]);
    }

    #[test]
    fn non_finite_and_out_of_range_samples_are_discarded_and_counted() {
        let mut film = Film::new(1, 1, 0, FilmLayers::ALL);
        film.accumulate(0, &sample(1.0));
        film.accumulate(0, &sample(f32::NAN));
        film.accumulate(0, &sample(f32::INFINITY));
        film.accumulate(0, &sample(1e15));
        film.accumulate(0, &sample(-1e15));
        // a non-finite unweighted estimate discards the sample even without technique layers
        let mut s = sample(2.0);
        s.unweighted[1] = Vec3::new(0.0, f32::NAN, 0.0);
        film.accumulate(0, &s);
        film.accumulate(0, &sample(3.0));
        let p = film.pixel(0, 0);
        assert_eq!((p.count, p.nonfinite, p.out_of_range), (2, 3, 2));
        assert_eq!(p.mean, Vec3::splat(2.0));
        assert!(film.layer(Layer::Bsdf).unwrap()[0] == Vec3::ZERO);
        assert_eq!(film.nonfinite(), 3);
        assert_eq!(film.out_of_range(), 2);
    }

    #[test]
    fn merging_in_any_order_equals_one_film() {
        let mut rng = veach_sampling::Pcg32::new(11, 0);
        let values: Vec<FilmSample> = (0..40)
            .map(|i| {
                // fireflies over many exponents: f32 or f64 sums would depend on the order
                let v = (rng.next_f32() * 60.0 - 30.0).exp2();
                FilmSample {
                    emission: Vec3::new(v, 0.0, 1e-30),
                    direct: Vec3::new(0.1, v * 1e-3, v),
                    weighted: [Vec3::new(0.1, v * 1e-3, v), Vec3::ZERO],
                    unweighted: [Vec3::ONE, Vec3::splat(2.0)],
                    albedo: Vec3::splat(0.5),
                    normal: Vec3::Z,
                    hit: i % 3 != 0,
                }
            })
            .collect();
        let film_of = |r: Range<usize>| {
            let mut f = Film::new(1, 1, r.start as u32, FilmLayers::ALL);
            for s in &values[r.clone()] {
                f.accumulate(0, s);
            }
            f.spp = r.len() as u32;
            f
        };
        let whole = film_of(0..40);
        let (a, b, c) = (film_of(0..7), film_of(7..23), film_of(23..40));
        let mut m1 = c.clone();
        m1.merge(&b).unwrap();
        m1.merge(&a).unwrap();
        assert_eq!(m1, whole);
        let mut m2 = a.clone();
        m2.merge(&b).unwrap();
        m2.merge(&c).unwrap();
        assert_eq!(m2, whole);
        assert_eq!(whole.alpha(), vec![26.0 / 40.0]);
        // ranges must tile
        let mut bad = a.clone();
        assert!(matches!(bad.merge(&c), Err(FilmError::NotAdjacent(..))));
        let other = Film::new(1, 1, 7, FilmLayers::IMAGE);
        assert!(matches!(bad.merge(&other), Err(FilmError::Layers(..))));
        // raw round trip, and its consistency check
        let raw = Film::from_raw(
            1,
            1,
            whole.samples(),
            whole.layers(),
            whole.counts().to_vec(),
            whole.sums().to_vec(),
            whole.squares().to_vec(),
        )
        .unwrap();
        assert_eq!(raw, whole);
        let short = Film::from_raw(
            1,
            1,
            0..41,
            whole.layers(),
            whole.counts().to_vec(),
            whole.sums().to_vec(),
            whole.squares().to_vec(),
        );
        assert!(matches!(short, Err(FilmError::Counts { .. })));
    }
}
