use super::disk::sample_concentric_disk;
use crate::measure::PdfSolidAngle;
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// Cosine-weighted directions on the hemisphere z ≥ 0, by Malley's method: a uniform point on
/// the disk ([`sample_concentric_disk`]) lifted to the hemisphere.
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Density of [`sample_cosine_hemisphere`] with respect to solid angle: cos θ / π for
/// cos θ > 0, else 0.
#[inline]
pub fn pdf_cosine_hemisphere(cos_theta: f32) -> PdfSolidAngle {
    if cos_theta > 0.0 {
        PdfSolidAngle(cos_theta * FRAC_1_PI)
    } else {
        PdfSolidAngle::ZERO
    }
}

/// Uniform directions on the hemisphere z ≥ 0 (cos θ = u₀, φ = 2π u₁).
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let z = u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (2.0 * PI * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`sample_uniform_hemisphere`] with respect to solid angle: 1/(2π) for
/// cos θ ≥ 0, else 0.
#[inline]
pub fn pdf_uniform_hemisphere(cos_theta: f32) -> PdfSolidAngle {
    if cos_theta >= 0.0 {
        PdfSolidAngle(0.5 * FRAC_1_PI)
    } else {
        PdfSolidAngle::ZERO
    }
}
