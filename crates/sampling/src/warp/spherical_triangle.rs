use crate::measure::PdfSolidAngle;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// A direction drawn uniformly in the solid angle that a triangle subtends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalTriangleSample {
    /// Unit direction from the reference point toward the triangle.
    pub wi: Vec3,
    /// Barycentrics (b₀, b₁, b₂) of the point where `wi` meets the planar triangle.
    pub barycentrics: [f32; 3],
    /// Density with respect to solid angle: 1/Ω.
    pub pdf: PdfSolidAngle,
}

/// Solid angle Ω subtended at `p` by the triangle `v`, by Van Oosterom & Strackee 1983 ("The
/// Solid Angle of a Plane Triangle"): with unit vectors a, b, c from p to the vertices,
/// `tan(Ω/2) = |a · (b × c)| / (1 + a·b + b·c + c·a)`, evaluated with `atan2` so it stays
/// accurate for tiny and for hemisphere-sized triangles alike. Ω ∈ [0, 2π].
#[inline]
pub fn spherical_triangle_solid_angle(p: Vec3, v: &[Vec3; 3]) -> f32 {
    let a = (v[0] - p).normalize_or_zero();
    let b = (v[1] - p).normalize_or_zero();
    let c = (v[2] - p).normalize_or_zero();
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    let omega = 2.0 * num.atan2(den);
    if omega.is_finite() { omega.max(0.0) } else { 0.0 }
}

/// Density of [`sample_spherical_triangle`] with respect to solid angle: 1/Ω for directions
/// that hit the triangle (the caller knows whether its ray did), 0 for a degenerate one.
#[inline]
pub fn pdf_spherical_triangle(p: Vec3, v: &[Vec3; 3]) -> PdfSolidAngle {
    let omega = spherical_triangle_solid_angle(p, v);
    if omega > 0.0 {
        PdfSolidAngle(1.0 / omega)
    } else {
        PdfSolidAngle::ZERO
    }
}

/// The angle between unit vectors, accurate near 0 and π (pbrt-v4's `AngleBetween`).
#[inline]
fn angle_between(a: Vec3, b: Vec3) -> f32 {
    if a.dot(b) < 0.0 {
        PI - 2.0 * ((a + b).length() / 2.0).min(1.0).asin()
    } else {
        2.0 * ((b - a).length() / 2.0).min(1.0).asin()
    }
}

/// The component of `v` orthogonal to the unit vector `w`, normalised.
#[inline]
fn orthonormal_part(v: Vec3, w: Vec3) -> Vec3 {
    (v - w * w.dot(v)).normalize_or_zero()
}

/// Arvo's area-preserving map (1995, "Stratified Sampling of Spherical Triangles") from
/// [0, 1)² onto the spherical triangle that `v` subtends at `p`; the direction is uniform in
/// solid angle with pdf 1/Ω, Ω from [`spherical_triangle_solid_angle`].
///
/// u₀ chooses the sub-triangle of area u₀ Ω (which fixes the third vertex C′ on arc AC), u₁ the
/// point on arc B C′. Follows pbrt-v4's numerically careful formulation. Returns `None` for a
/// triangle that is degenerate as seen from `p` (Ω = 0 or collinear vertices); callers fall
/// back to area sampling there.
pub fn sample_spherical_triangle(p: Vec3, v: &[Vec3; 3], u: Vec2) -> Option<SphericalTriangleSample> {
    let a = (v[0] - p).normalize_or_zero();
    let b = (v[1] - p).normalize_or_zero();
    let c = (v[2] - p).normalize_or_zero();
    let omega = spherical_triangle_solid_angle(p, v);
    if !(omega > 0.0) {
        return None;
    }
    // Normals of the great circles through each edge.
    let n_ab = a.cross(b);
    let n_bc = b.cross(c);
    let n_ca = c.cross(a);
    if n_ab.length_squared() == 0.0 || n_bc.length_squared() == 0.0 || n_ca.length_squared() == 0.0 {
        return None;
    }
    let (n_ab, n_ca) = (n_ab.normalize(), n_ca.normalize());
    // Interior angle at A.
    let alpha = angle_between(n_ab, -n_ca);

    // Area of the sub-triangle A B C′, plus π (its angle sum).
    let a_pi = u.x * omega + PI;
    let (sin_ap, cos_ap) = a_pi.sin_cos();
    let (sin_alpha, cos_alpha) = alpha.sin_cos();
    let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
    let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
    let k1 = cos_phi + cos_alpha;
    let k2 = sin_phi - sin_alpha * a.dot(b);
    let den = (k2 * sin_phi + k1 * cos_phi) * sin_alpha;
    let mut cos_bp = (k2 + (k2 * cos_phi - k1 * sin_phi)) * cos_alpha / den;
    if !cos_bp.is_finite() {
        cos_bp = 1.0;
    }
    let cos_bp = cos_bp.clamp(-1.0, 1.0);
    let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
    // C′ on the arc from A toward C.
    let c_p = cos_bp * a + sin_bp * orthonormal_part(c, a);

    // The direction on arc B C′ at a uniformly chosen cos.
    let cos_theta = 1.0 - u.y * (1.0 - c_p.dot(b));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let wi = (cos_theta * b + sin_theta * orthonormal_part(c_p, b)).normalize_or_zero();
    if wi == Vec3::ZERO {
        return None;
    }

    // Where wi meets the planar triangle (Möller–Trumbore barycentrics), clamped inside.
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let s1 = wi.cross(e2);
    let divisor = s1.dot(e1);
    let inv = 1.0 / divisor;
    let s = p - v[0];
    let mut b1 = (s.dot(s1) * inv).clamp(0.0, 1.0);
    let mut b2 = (wi.dot(s.cross(e1)) * inv).clamp(0.0, 1.0);
    if !(b1.is_finite() && b2.is_finite()) {
        return None;
    }
    let sum = b1 + b2;
    if sum > 1.0 {
        b1 /= sum;
        b2 /= sum;
    }
    Some(SphericalTriangleSample {
        wi,
        barycentrics: [1.0 - b1 - b2, b1, b2],
        pdf: PdfSolidAngle(1.0 / omega),
    })
}
