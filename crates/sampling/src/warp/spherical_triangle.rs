use crate::measure::PdfSolidAngle;
use glam::{DVec3, Vec2, Vec3};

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
/// Evaluated in f64 (the triple product of nearly parallel unit vectors cancels badly in f32).
#[inline]
pub fn spherical_triangle_solid_angle(p: Vec3, v: &[Vec3; 3]) -> f32 {
    let p = p.as_dvec3();
    let a = (v[0].as_dvec3() - p).normalize_or_zero();
    let b = (v[1].as_dvec3() - p).normalize_or_zero();
    let c = (v[2].as_dvec3() - p).normalize_or_zero();
    solid_angle_f64(a, b, c) as f32
}

/// The smallest solid angle (sr) for which veach's lights use [`sample_spherical_triangle`]
/// rather than area sampling: pbrt-v4's `MinSphericalSampleArea`. Below it the spherical map
/// brings no variance reduction (the triangle is nearly a point) and costs more.
pub const SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE: f32 = 3e-4;

/// The largest solid angle (sr) for which veach's lights use [`sample_spherical_triangle`]:
/// pbrt-v4's `MaxSphericalSampleArea` (6.22 sr, just under 2π), beyond which the triangle
/// wraps around the point and the map degenerates.
pub const SPHERICAL_TRIANGLE_MAX_SOLID_ANGLE: f32 = 6.22;

#[inline]
fn solid_angle_f64(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let num = a.dot(b.cross(c)).abs();
    let den = 1.0 + a.dot(b) + b.dot(c) + c.dot(a);
    let omega = 2.0 * num.atan2(den);
    if omega.is_finite() {
        omega.max(0.0)
    } else {
        0.0
    }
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
fn angle_between(a: DVec3, b: DVec3) -> f64 {
    if a.dot(b) < 0.0 {
        std::f64::consts::PI - 2.0 * ((a + b).length() / 2.0).min(1.0).asin()
    } else {
        2.0 * ((b - a).length() / 2.0).min(1.0).asin()
    }
}

/// The component of `v` orthogonal to the unit vector `w`, normalised.
#[inline]
fn orthonormal_part(v: DVec3, w: DVec3) -> DVec3 {
    (v - w * w.dot(v)).normalize_or_zero()
}

/// Arvo's area-preserving map (1995, "Stratified Sampling of Spherical Triangles") from
/// [0, 1)² onto the spherical triangle that `v` subtends at `p`; the direction is uniform in
/// solid angle with pdf 1/Ω, Ω from [`spherical_triangle_solid_angle`].
///
/// u₀ chooses the sub-triangle of area u₀ Ω (which fixes the third vertex C′ on arc AC), u₁ the
/// point on arc B C′. Follows pbrt-v4's formulation, evaluated in f64: in f32 the map leaks
/// samples outside triangles below Ω ≈ 1e-3 sr, in f64 it holds far below the
/// [`SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE`] at which lights switch to area sampling anyway.
/// Returns `None` for a triangle that is degenerate as seen from `p` (Ω = 0 or collinear
/// vertices); callers fall back to area sampling there.
pub fn sample_spherical_triangle(
    p: Vec3,
    v: &[Vec3; 3],
    u: Vec2,
) -> Option<SphericalTriangleSample> {
    let pd = p.as_dvec3();
    let (v0, v1, v2) = (v[0].as_dvec3(), v[1].as_dvec3(), v[2].as_dvec3());
    let a = (v0 - pd).normalize_or_zero();
    let b = (v1 - pd).normalize_or_zero();
    let c = (v2 - pd).normalize_or_zero();
    let omega = solid_angle_f64(a, b, c);
    if !(omega > 0.0) {
        return None;
    }
    // Normals of the great circles through the edges AB and CA.
    let n_ab = a.cross(b);
    let n_ca = c.cross(a);
    if n_ab.length_squared() == 0.0
        || n_ca.length_squared() == 0.0
        || b.cross(c).length_squared() == 0.0
    {
        return None;
    }
    let (n_ab, n_ca) = (n_ab.normalize(), n_ca.normalize());
    // Interior angle at A.
    let alpha = angle_between(n_ab, -n_ca);

    // Area of the sub-triangle A B C′ is u₀ Ω; its angle sum is that plus π.
    let a_pi = u.x as f64 * omega + std::f64::consts::PI;
    let (sin_ap, cos_ap) = a_pi.sin_cos();
    let (sin_alpha, cos_alpha) = alpha.sin_cos();
    let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
    let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
    let k1 = cos_phi + cos_alpha;
    let k2 = sin_phi - sin_alpha * a.dot(b);
    let den = (k2 * sin_phi + k1 * cos_phi) * sin_alpha;
    let mut cos_bp = (k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha) / den;
    if !cos_bp.is_finite() {
        cos_bp = 1.0;
    }
    let cos_bp = cos_bp.clamp(-1.0, 1.0);
    let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
    // C′ on the arc from A toward C.
    let c_p = cos_bp * a + sin_bp * orthonormal_part(c, a);

    // The direction on arc B C′ at a uniformly chosen cos.
    let cos_theta = 1.0 - u.y as f64 * (1.0 - c_p.dot(b));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let wi = (cos_theta * b + sin_theta * orthonormal_part(c_p, b)).normalize_or_zero();
    if wi == DVec3::ZERO {
        return None;
    }

    // Where wi meets the planar triangle (Möller–Trumbore barycentrics), clamped inside.
    let e1 = v1 - v0;
    let e2 = v2 - v0;
    let s1 = wi.cross(e2);
    let inv = 1.0 / s1.dot(e1);
    let s = pd - v0;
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
        wi: wi.as_vec3(),
        barycentrics: [(1.0 - b1 - b2) as f32, b1 as f32, b2 as f32],
        pdf: PdfSolidAngle((1.0 / omega) as f32),
    })
}
