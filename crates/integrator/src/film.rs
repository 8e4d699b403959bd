//! The film: per-pixel running statistics of the samples.

use crate::estimator::DirectEstimate;
use crate::technique::{PerTechnique, Technique};
use glam::Vec3;

/// Running statistics of one pixel's samples: Welford's mean and sum of squared deviations of
/// the radiance (Welford 1962), and the running means of the per-technique layers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Finite samples accumulated.
    pub count: u32,
    /// Mean radiance.
    pub mean: Vec3,
    /// Σ (x − mean)² per channel.
    pub m2: Vec3,
    /// Mean of each technique's weighted contribution.
    pub weighted: PerTechnique<Vec3>,
    /// Mean of each technique's unweighted estimate.
    pub unweighted: PerTechnique<Vec3>,
    /// Samples discarded because some value was NaN or infinite.
    pub nonfinite: u32,
}

impl PixelStats {
    /// Adds one sample: the radiance `emitted + direct.radiance` and the layers. A sample with
    /// any non-finite value is counted in `nonfinite` and otherwise discarded, so that no NaN or
    /// infinity ever reaches an image.
    #[inline]
    pub fn add(&mut self, emitted: Vec3, direct: &DirectEstimate) {
        let x = emitted + direct.radiance;
        let finite = x.is_finite()
            && Technique::ALL
                .iter()
                .all(|&t| direct.weighted[t].is_finite() && direct.unweighted[t].is_finite());
        if !finite {
            self.nonfinite += 1;
            return;
        }
        self.count += 1;
        let inv = 1.0 / self.count as f32;
        let delta = x - self.mean;
        self.mean += delta * inv;
        self.m2 += delta * (x - self.mean);
        for t in Technique::ALL {
            let (w, u) = (self.weighted[t], self.unweighted[t]);
            self.weighted[t] = w + (direct.weighted[t] - w) * inv;
            self.unweighted[t] = u + (direct.unweighted[t] - u) * inv;
        }
    }

    /// The unbiased sample variance of one sample, per channel (0 below two samples).
    #[inline]
    pub fn variance(&self) -> Vec3 {
        if self.count < 2 {
            Vec3::ZERO
        } else {
            self.m2 / (self.count - 1) as f32
        }
    }

    /// The variance of the pixel's mean, `variance / count`.
    #[inline]
    pub fn variance_of_mean(&self) -> Vec3 {
        if self.count < 2 {
            Vec3::ZERO
        } else {
            self.variance() / self.count as f32
        }
    }
}

/// A rendered image: `width × height` pixels in row-major order, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel actually rendered (whole passes).
    pub spp: u32,
    /// The pixels.
    pub pixels: Vec<PixelStats>,
}

impl Film {
    /// The pixel at column `x`, row `y`.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> &PixelStats {
        &self.pixels[(y * self.width + x) as usize]
    }

    /// The mean radiance image.
    pub fn mean(&self) -> Vec<Vec3> {
        self.pixels.iter().map(|p| p.mean).collect()
    }

    /// The per-pixel variance-of-the-mean image.
    pub fn variance_of_mean(&self) -> Vec<Vec3> {
        self.pixels.iter().map(|p| p.variance_of_mean()).collect()
    }

    /// A technique layer: `weighted` selects wᵢ f/pᵢ, else the unweighted f/pᵢ.
    pub fn technique(&self, technique: Technique, weighted: bool) -> Vec<Vec3> {
        self.pixels
            .iter()
            .map(|p| {
                if weighted {
                    p.weighted[technique]
                } else {
                    p.unweighted[technique]
                }
            })
            .collect()
    }

    /// Total samples discarded as non-finite.
    pub fn nonfinite(&self) -> u64 {
        self.pixels.iter().map(|p| p.nonfinite as u64).sum()
    }
}
