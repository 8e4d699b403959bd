use crate::measure::PdfArea;
use glam::Vec2;
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};

/// Shirley & Chiu's concentric map (1997, "A Low Distortion Map Between Disk and Square") from
/// [0, 1)² onto the unit disk; uniform in area, continuous, and area-preserving up to a constant.
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let (r, dir) = sample_concentric_polar(u);
    r * dir
}

/// [`sample_concentric_disk`] in polar form: the radius r ∈ [0, 1] (1 on the edges u₀ = 0 and
/// u₁ = 0) and the unit direction (cos φ, sin φ) of the same disk point (+x at the centre).
///
/// Because the map is area-preserving onto the disk, r² and φ are uniform on [0, 1] and
/// [0, 2π) and independent: the pair (r², φ/2π) has the distribution of a uniform point of the
/// square, so any warp written in polar form — a radial quantity from u₀, an azimuth 2πu₁ —
/// keeps its density when it takes r² for u₀ and φ for 2πu₁ instead. What changes is only
/// which point of the square lands where: the polar form sends the whole edge u₀ = 0 to one
/// point and stretches the cells of the square along the azimuth into thin wedges and arcs,
/// while the concentric map sends each cell to a compact region of nearly the same shape.
/// Stratified and low-discrepancy points keep their stratification in the warped domain only as
/// far as the warp keeps cells compact (Shirley & Chiu 1997, §1), which is why the cone and
/// Ward's half-vector sampler go through this map.
#[inline]
pub fn sample_concentric_polar(u: Vec2) -> (f32, Vec2) {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return (0.0, Vec2::X);
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
    };
    let (s, c) = theta.sin_cos();
    // A negative r is the opposite side: r (c, s) = |r| (−c, −s), exactly.
    if r < 0.0 {
        (-r, Vec2::new(-c, -s))
    } else {
        (r, Vec2::new(c, s))
    }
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
