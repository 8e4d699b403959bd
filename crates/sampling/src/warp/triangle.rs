use crate::measure::PdfArea;
use glam::{Vec2, Vec3};

/// Barycentrics (b₀, b₁, b₂) of a point uniform in area on any triangle, by the low-distortion
/// square-to-triangle map of Heitz 2019 ("A Low-Distortion Map Between Triangle and Square"),
/// as pbrt-v4's `SampleUniformTriangle`. The point is b₀ v₀ + b₁ v₁ + b₂ v₂.
#[inline]
pub fn sample_uniform_triangle(u: Vec2) -> [f32; 3] {
    let (b0, b1);
    if u.x < u.y {
        b0 = u.x / 2.0;
        b1 = u.y - b0;
    } else {
        b1 = u.y / 2.0;
        b0 = u.x - b1;
    }
    [b0, b1, 1.0 - b0 - b1]
}

/// Area of the triangle (v₀, v₁, v₂): |(v₁ − v₀) × (v₂ − v₀)| / 2.
#[inline]
pub fn triangle_area(v: &[Vec3; 3]) -> f32 {
    0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length()
}

/// Density of [`sample_uniform_triangle`] with respect to area on the triangle: 1 / area
/// (0 for a degenerate triangle).
#[inline]
pub fn pdf_uniform_triangle(v: &[Vec3; 3]) -> PdfArea {
    let a = triangle_area(v);
    if a > 0.0 && a.is_finite() {
        PdfArea(1.0 / a)
    } else {
        PdfArea::ZERO
    }
}
