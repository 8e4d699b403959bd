use crate::measure::PdfSolidAngle;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Uniform directions on the unit sphere (z = 1 − 2u₀, φ = 2π u₁; Archimedes' hat-box).
#[inline]
pub fn sample_uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (2.0 * PI * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Density of [`sample_uniform_sphere`] with respect to solid angle: 1/(4π).
#[inline]
pub fn pdf_uniform_sphere() -> PdfSolidAngle {
    PdfSolidAngle(0.25 / PI)
}
