use super::disk::sample_concentric_polar;
use crate::measure::PdfSolidAngle;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// The cone of directions within θmax of the +z axis, sampled uniformly in solid angle.
///
/// The cone stores `1 − cos θmax` computed without cancellation: from sin²θmax (what a sphere
/// light knows exactly, r²/d²) as `sin²θmax / (1 + cos θmax)`. This is the exact form of which
/// pbrt-v4's small-angle Taylor expansion `1 − cos θmax ≈ sin²θmax / 2` is the first term, so a
/// sphere light with r/d = 1e-3 (1 − cos θmax = 5e-7, below f32's spacing near 1) keeps a
/// correct solid angle and pdf.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformCone {
    cos_theta_max: f32,
    one_minus_cos_theta_max: f32,
}

impl UniformCone {
    /// The cone with half-angle θmax given by sin²θmax ∈ [0, 1] (θmax ≤ π/2).
    #[inline]
    pub fn from_sin2_theta_max(sin2_theta_max: f32) -> Self {
        let s2 = sin2_theta_max.clamp(0.0, 1.0);
        let cos_theta_max = (1.0 - s2).sqrt();
        UniformCone {
            cos_theta_max,
            one_minus_cos_theta_max: s2 / (1.0 + cos_theta_max),
        }
    }

    /// The cone with half-angle θmax given by cos θmax ∈ [−1, 1] (any θmax up to π).
    #[inline]
    pub fn from_cos_theta_max(cos_theta_max: f32) -> Self {
        let c = cos_theta_max.clamp(-1.0, 1.0);
        UniformCone {
            cos_theta_max: c,
            one_minus_cos_theta_max: 1.0 - c,
        }
    }

    /// cos θmax.
    #[inline]
    pub fn cos_theta_max(&self) -> f32 {
        self.cos_theta_max
    }

    /// 1 − cos θmax, accurate for tiny cones.
    #[inline]
    pub fn one_minus_cos_theta_max(&self) -> f32 {
        self.one_minus_cos_theta_max
    }

    /// The cone's solid angle 2π (1 − cos θmax).
    #[inline]
    pub fn solid_angle(&self) -> f32 {
        2.0 * PI * self.one_minus_cos_theta_max
    }

    /// A direction uniform in the cone around +z: with (r, φ) the concentric map's polar form
    /// of u ([`sample_concentric_polar`]; r² and φ are uniform and independent),
    /// `1 − cos θ = r² (1 − cos θmax)` and azimuth φ. sin θ is computed as
    /// √((1 − cos θ)(1 + cos θ)), without cancellation for tiny cones.
    ///
    /// The density is that of the polar form `1 − cos θ = u₀ (1 − cos θmax), φ = 2π u₁`
    /// (pbrt-v4's `SampleUniformCone`), but for the narrow cones of lights (tested up to
    /// θmax = 30°; a cone wider than a hemisphere stretches its rim cells) a cell of the square
    /// lands on a compact patch of the cone instead of a thin wedge or arc, so low-discrepancy
    /// points stay stratified on it:
    /// a small light's highlight under a sharp lobe is such a patch. On `assets/veach-mis` at
    /// 64 spp this lowered Sobol's relMSE by 5 % (24 seeds, light BVH and emitter splats) and
    /// by 17 % with uniform light selection and no splats (8 seeds; README, "Low-distortion
    /// warps, and the same plates in Mitsuba").
    #[inline]
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let (r, dir) = sample_concentric_polar(u);
        let one_minus_cos = r * r * self.one_minus_cos_theta_max;
        let cos_theta = 1.0 - one_minus_cos;
        let sin_theta = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
        Vec3::new(sin_theta * dir.x, sin_theta * dir.y, cos_theta)
    }

    /// Density of [`UniformCone::sample`] with respect to solid angle: 1 / (2π (1 − cos θmax))
    /// inside the cone, 0 outside. The caller decides "inside" (for a sphere light, by whether
    /// the ray hits the sphere), because near the rim cos θ is not resolvable in f32.
    #[inline]
    pub fn pdf(&self) -> PdfSolidAngle {
        let omega = self.solid_angle();
        if omega > 0.0 {
            PdfSolidAngle(1.0 / omega)
        } else {
            PdfSolidAngle::ZERO
        }
    }
}
