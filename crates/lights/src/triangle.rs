//! Emissive triangles.
//!
//! Two sampling techniques, selectable per light:
//!
//! * **Uniform area sampling** (the lecture's technique; pbrt-v4 `Triangle::Sample(u)`): a
//!   point y uniform on the triangle (Heitz 2019's square-to-triangle map,
//!   [`sample_uniform_triangle`]) with area density `p_A = 1/A`, converted to solid angle at the
//!   shading point x by [`area_to_solid_angle`]:
//!   `p_ω(wi) = |x − y|² / (A |cos θ_y|)`, θ_y the angle between the triangle's normal and wi.
//! * **Spherical-triangle sampling** (Arvo 1995, "Stratified Sampling of Spherical Triangles";
//!   pbrt-v4 `Triangle::Sample(ctx, u)`): a direction uniform in the solid angle Ω the
//!   triangle subtends at x ([`sample_spherical_triangle`]), `p_ω = 1/Ω`, Ω by Van Oosterom &
//!   Strackee 1983 ([`spherical_triangle_solid_angle`]). Its variance does not grow as the
//!   shading point approaches the emitter, where area sampling's `d²/cos θ_y` factor does.
//!
//! Arvo's map loses accuracy for triangles that subtend very little (in f32 its sub-area
//! `u₀ Ω + π` is resolved to only ~1e-7 of π; veach-sampling evaluates it in f64, which holds
//! far below the threshold), brings no variance reduction there (a tiny far triangle is nearly
//! a point, and area sampling's density is nearly constant over it), and the Van
//! Oosterom–Strackee denominator degenerates for triangles that cover almost a hemisphere.
//! As pbrt-v4 does, the
//! spherical technique therefore falls back to area sampling outside
//! `[TRIANGLE_MIN_SOLID_ANGLE, TRIANGLE_MAX_SOLID_ANGLE]` (pbrt-v4's `MinSphericalSampleArea`
//! = 3e-4 sr and `MaxSphericalSampleArea` = 6.22 sr). The choice is a deterministic function
//! of the shading point and the triangle ([`TriangleLight::technique_at`]), made identically
//! by `sample_li` and `pdf_li`, so the density reported is always the one the sample was drawn
//! from.

use crate::{LightPdf, LightSample, ShadingPoint, is_valid_emission, luminance};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use veach_sampling::warp::{
    SPHERICAL_TRIANGLE_MAX_SOLID_ANGLE, SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE,
    sample_spherical_triangle, sample_uniform_triangle, spherical_triangle_solid_angle,
    triangle_area,
};
use veach_sampling::{PdfArea, PdfSolidAngle, area_to_solid_angle};

/// Below this solid angle (sr) spherical-triangle sampling falls back to area sampling
/// (pbrt-v4's `MinSphericalSampleArea`, 3e-4 sr, veach-sampling's
/// [`SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE`]): there f32 Arvo sampling would be inaccurate, and the
/// two techniques have nearly the same density anyway (the triangle is small and far).
pub const TRIANGLE_MIN_SOLID_ANGLE: f32 = SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE;

/// Above this solid angle (sr) spherical-triangle sampling falls back to area sampling
/// (pbrt-v4's `MaxSphericalSampleArea`, 6.22 sr = 2π − 0.063, veach-sampling's
/// [`SPHERICAL_TRIANGLE_MAX_SOLID_ANGLE`]): near 2π the triangle covers almost the
/// whole hemisphere and Arvo's map and the Van Oosterom–Strackee formula degenerate.
pub const TRIANGLE_MAX_SOLID_ANGLE: f32 = SPHERICAL_TRIANGLE_MAX_SOLID_ANGLE;

/// How a [`TriangleLight`] samples directions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TriangleSampling {
    /// Uniform in area, density `|x − y|² / (A |cos θ_y|)` in solid angle.
    Area,
    /// Uniform in the subtended solid angle (Arvo 1995), density `1/Ω`, with the area fallback
    /// described in the module documentation.
    SolidAngle,
}

/// A triangle emitting constant radiance `L` from its front face (the side of its geometric
/// normal `(v1 − v0) × (v2 − v0)`, i.e. counter-clockwise vertices seen from the front, as for
/// glTF and OBJ emitters), or from both faces if `two_sided`.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleLight {
    v: [Vec3; 3],
    n: Vec3,
    area: f32,
    inv_area: f32,
    radiance: Vec3,
    two_sided: bool,
    sampling: TriangleSampling,
}

impl TriangleLight {
    /// The emitter with vertices `v`, radiance `radiance` (W m⁻² sr⁻¹ per channel), sampled with
    /// `sampling`. `None` if a vertex or the radiance is not finite, the radiance is negative or
    /// black, or the triangle has no area.
    pub fn new(
        v: [Vec3; 3],
        radiance: Vec3,
        two_sided: bool,
        sampling: TriangleSampling,
    ) -> Option<Self> {
        if !v.iter().all(|p| p.is_finite()) || !is_valid_emission(radiance) {
            return None;
        }
        let area = triangle_area(&v);
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
        let inv_area = 1.0 / area;
        if !(area > 0.0 && area.is_finite() && inv_area.is_finite()) || n == Vec3::ZERO {
            return None;
        }
        Some(TriangleLight {
            v,
            n,
            area,
            inv_area,
            radiance,
            two_sided,
            sampling,
        })
    }

    /// The vertices.
    #[inline]
    pub fn vertices(&self) -> &[Vec3; 3] {
        &self.v
    }

    /// The unit geometric normal `(v1 − v0) × (v2 − v0)` normalised (the front side).
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.n
    }

    /// The area A.
    #[inline]
    pub fn area(&self) -> f32 {
        self.area
    }

    /// The emitted radiance L.
    #[inline]
    pub fn radiance(&self) -> Vec3 {
        self.radiance
    }

    /// True if both faces emit.
    #[inline]
    pub fn two_sided(&self) -> bool {
        self.two_sided
    }

    /// The technique asked for at construction.
    #[inline]
    pub fn sampling(&self) -> TriangleSampling {
        self.sampling
    }

    /// True where the point `p` can receive light from the emitter: `p` is not in the
    /// triangle's plane (to within the rounding error of the plane distance, 4 ε |p − v0|) and,
    /// for a one-sided emitter, lies on its front side. Every point of a planar emitter is seen
    /// from the same side, so this decides for all samples at once.
    #[inline]
    pub fn is_lit_from(&self, p: Vec3) -> bool {
        let d = p - self.v[0];
        let h = self.n.dot(d);
        let tolerance = 4.0 * f32::EPSILON * d.length();
        if h.is_nan() || h.abs() <= tolerance {
            return false;
        }
        self.two_sided || h > 0.0
    }

    /// The technique `sample_li` and `pdf_li` actually use at `p`: `Area` for area lights;
    /// for `SolidAngle` lights, `SolidAngle` where `Ω(p)` lies in
    /// [[`TRIANGLE_MIN_SOLID_ANGLE`], [`TRIANGLE_MAX_SOLID_ANGLE`]] and `Area` elsewhere.
    #[inline]
    pub fn technique_at(&self, p: Vec3) -> TriangleSampling {
        match self.spherical_solid_angle(p) {
            Some(_) => TriangleSampling::SolidAngle,
            None => TriangleSampling::Area,
        }
    }

    /// `Some(Ω(p))` where [`TriangleLight::technique_at`] is `SolidAngle`, `None` where it is
    /// `Area`: the decision and the solid angle it rests on, computed once.
    #[inline]
    fn spherical_solid_angle(&self, p: Vec3) -> Option<f32> {
        match self.sampling {
            TriangleSampling::Area => None,
            TriangleSampling::SolidAngle => {
                let omega = spherical_triangle_solid_angle(p, &self.v);
                (TRIANGLE_MIN_SOLID_ANGLE..=TRIANGLE_MAX_SOLID_ANGLE)
                    .contains(&omega)
                    .then_some(omega)
            }
        }
    }

    /// The solid angle Ω the triangle subtends at `p` (Van Oosterom & Strackee 1983), in
    /// [0, 2π].
    #[inline]
    pub fn solid_angle(&self, p: Vec3) -> f32 {
        spherical_triangle_solid_angle(p, &self.v)
    }

    #[inline]
    fn point(&self, b: [f32; 3]) -> Vec3 {
        b[0] * self.v[0] + b[1] * self.v[1] + b[2] * self.v[2]
    }

    /// Samples a direction toward the triangle with the technique of
    /// [`TriangleLight::technique_at`]; `None` if `sp` is in the plane or behind a one-sided
    /// emitter, or the sample is degenerate.
    pub fn sample_li(&self, sp: &ShadingPoint, u: Vec2) -> Option<LightSample> {
        if !self.is_lit_from(sp.p) {
            return None;
        }
        match self.technique_at(sp.p) {
            TriangleSampling::SolidAngle => {
                let s = sample_spherical_triangle(sp.p, &self.v, u)?;
                let p = self.point(s.barycentrics);
                let distance = (p - sp.p).length();
                if !(distance > 0.0 && distance.is_finite() && s.pdf.is_positive()) {
                    return None;
                }
                Some(LightSample {
                    wi: s.wi,
                    distance,
                    p,
                    n: self.n,
                    li: self.radiance,
                    pdf: LightPdf::SolidAngle(s.pdf),
                })
            }
            TriangleSampling::Area => {
                let p = self.point(sample_uniform_triangle(u));
                let d = p - sp.p;
                let dist2 = d.length_squared();
                if !(dist2 > 0.0 && dist2.is_finite()) {
                    return None;
                }
                let distance = dist2.sqrt();
                let wi = d / distance;
                let pdf = area_to_solid_angle(PdfArea(self.inv_area), dist2, self.n.dot(wi));
                if !pdf.is_positive() {
                    return None;
                }
                Some(LightSample {
                    wi,
                    distance,
                    p,
                    n: self.n,
                    li: self.radiance,
                    pdf: LightPdf::SolidAngle(pdf),
                })
            }
        }
    }

    /// Solid-angle density of [`TriangleLight::sample_li`] for the direction `wi` that hits the
    /// triangle at `p_light`: 0 where `sample_li` gives `None`; `1/Ω(sp)` where the spherical
    /// technique is used; `|p_light − sp|² / (A |n · wi|)` where area sampling is.
    pub fn pdf_li(&self, sp: &ShadingPoint, wi: Vec3, p_light: Vec3) -> PdfSolidAngle {
        if !self.is_lit_from(sp.p) {
            return PdfSolidAngle::ZERO;
        }
        // The same value as `pdf_spherical_triangle` (1 / Ω in f32), without computing Ω twice.
        if let Some(omega) = self.spherical_solid_angle(sp.p) {
            return PdfSolidAngle(1.0 / omega);
        }
        let dist2 = (p_light - sp.p).length_squared();
        if !(dist2 > 0.0 && dist2.is_finite()) {
            return PdfSolidAngle::ZERO;
        }
        area_to_solid_angle(PdfArea(self.inv_area), dist2, self.n.dot(wi))
    }

    /// Radiance leaving the triangle toward `w`: L on the emitting side(s), 0 behind a
    /// one-sided emitter. The side is decided by the triangle's own geometric normal;
    /// `n_light` (which a caller may have flipped) is not used.
    #[inline]
    pub fn le(&self, _p_light: Vec3, _n_light: Vec3, w: Vec3) -> Vec3 {
        if self.two_sided || self.n.dot(w) > 0.0 {
            self.radiance
        } else {
            Vec3::ZERO
        }
    }

    /// Emitted power π L A (Lambertian emitter), doubled if two-sided; L luminance-weighted.
    #[inline]
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        sides * PI * luminance(self.radiance) * self.area
    }
}
