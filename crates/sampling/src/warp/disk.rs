use crate::measure::PdfArea;
use glam::Vec2;
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

/// Shirley & Chiu's concentric map (1997, "A Low Distortion Map Between Disk and Square") from
/// [0, 1)² onto the unit disk; uniform in area, continuous, and area-preserving up to a constant.
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    let (s, c) = theta.sin_cos();
    r * Vec2::new(c, s)
}

/// Density of [`sample_concentric_disk`] with respect to area on the unit disk: 1/π inside,
/// 0 outside.
#[inline]
pub fn pdf_concentric_disk(p: Vec2) -> PdfArea {
    if p.length_squared() <= 1.0 {
        PdfArea(std::f32::consts::FRAC_1_PI)
    } else {
        PdfArea::ZERO
    }
}
