//! The Lambertian (ideal diffuse) BRDF.

use crate::{BsdfSample, above, clamp_color};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;
use veach_sampling::PdfSolidAngle;
use veach_sampling::warp::{pdf_cosine_hemisphere, sample_cosine_hemisphere};

/// Ideal diffuse reflection, f_r = ρ/π (Lambert 1760), with directional albedo exactly ρ for
/// every `wo`.
///
/// Sampling: the cosine-weighted hemisphere ([`sample_cosine_hemisphere`], Malley's method) with
/// density p(ωi) = cos θi / π ([`pdf_cosine_hemisphere`]), so the estimator weight
/// f cos θi / p = ρ is constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert {
    albedo: Vec3,
}

impl Lambert {
    /// A Lambertian reflector of albedo ρ = `albedo`; each channel is clamped to [0, 1]
    /// (energy conservation), NaN channels become 0.
    #[inline]
    pub fn new(albedo: Vec3) -> Self {
        Lambert {
            albedo: clamp_color(albedo, 0.0),
        }
    }

    /// The (clamped) albedo ρ.
    #[inline]
    pub fn albedo(&self) -> Vec3 {
        self.albedo
    }

    /// f_r = ρ/π for `wo`, `wi` both above the surface, else 0.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z > 0.0 && wi.z > 0.0 {
            self.albedo * FRAC_1_PI
        } else {
            Vec3::ZERO
        }
    }

    /// A cosine-distributed `wi` (`uc` is unused); its density is [`Lambert::pdf`].
    #[inline]
    pub fn sample(&self, wo: Vec3, _uc: f32, u: Vec2) -> Option<BsdfSample> {
        if !above(wo) {
            return None;
        }
        let wi = sample_cosine_hemisphere(u);
        BsdfSample::new(wi, self.eval(wo, wi), self.pdf(wo, wi))
    }

    /// p(ωi) = cos θi / π for `wo`, `wi` above the surface, else 0.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> PdfSolidAngle {
        if wo.z > 0.0 {
            pdf_cosine_hemisphere(wi.z)
        } else {
            PdfSolidAngle::ZERO
        }
    }

    /// ρ (exact for this model).
    #[inline]
    pub fn albedo_hint(&self) -> Vec3 {
        self.albedo
    }
}
