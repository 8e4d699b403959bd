//! Analytic sphere lights (the emitters of Veach & Guibas 1995's MIS scene).
//!
//! The sphere emits constant radiance L from **both faces** of its surface: from outside it
//! looks like a uniformly bright disc, and a shading point inside sees L in every direction.
//! (Only the outward emission leaves the sphere, which is what [`SphereLight::power`] counts.)
//!
//! Sampling (pbrt-v4 `Sphere::Sample(ctx, u)`):
//!
//! * **From outside** (`d > r (1 + SPHERE_INSIDE_TOLERANCE)`, d the distance to the centre):
//!   a direction uniform in the cone of half-angle θmax, `sin²θmax = r²/d²`, that the sphere
//!   subtends ([`UniformCone::from_sin2_theta_max`], which keeps `1 − cos θmax` accurate for
//!   tiny spheres). The density is `p_ω = 1 / (2π (1 − cos θmax))` for every direction that
//!   hits the sphere. The point on the sphere is not found by intersecting the ray (which loses
//!   all precision when r/d is small) but from the angle α at the centre between the axis and
//!   the sampled point: by the law of sines in the triangle (x, centre, y),
//!   `cos α = sin²θ / sin θmax + cos θ √(1 − sin²θ / sin²θmax)` (pbrt-v4) and
//!   `sin α = sin θ (cos θ / sin θmax − √(1 − sin²θ / sin²θmax))`, both free of cancellation.
//! * **From inside or on the surface**: a point uniform on the sphere
//!   ([`sample_uniform_sphere`], `p_A = 1/(4π r²)`), converted to solid angle by
//!   [`area_to_solid_angle`]: `p_ω = |x − y|² / (4π r² |cos θ_y|)`. This is the density of the
//!   *point* y; from a point just outside the surface a direction can hit the sphere twice, and
//!   [`SphereLight::pdf_li`] reports the density of the hit point it is given, which is what
//!   MIS over surface points needs (the far hit is occluded by the near one).

use crate::{LightPdf, LightSample, ShadingPoint, is_valid_emission, luminance, robust_length};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use veach_sampling::warp::{UniformCone, sample_uniform_sphere};
use veach_sampling::{Frame, PdfArea, PdfSolidAngle, area_to_solid_angle};

/// A shading point closer to the centre than `r (1 + SPHERE_INSIDE_TOLERANCE)` is treated as
/// inside (area sampling): there the cone covers almost a hemisphere and `cos θmax` is not
/// resolvable.
pub const SPHERE_INSIDE_TOLERANCE: f32 = 1e-4;

/// A sphere emitting radiance L uniformly from both faces of its surface.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereLight {
    center: Vec3,
    radius: f32,
    inv_area: f32,
    radiance: Vec3,
}

/// How a shading point sees the sphere.
enum View {
    /// Outside: the cone about `axis` (unit, toward the centre) at distance `d`.
    Outside {
        axis: Vec3,
        sin_theta_max: f32,
        cone: UniformCone,
    },
    /// Inside or on the surface.
    Inside,
}

impl SphereLight {
    /// The sphere of centre `center` and radius `radius` emitting `radiance`. `None` if the
    /// centre, radius or radiance is not finite, the radius is not positive (or so small or
    /// large that the area 4πr² or its inverse is not a normal f32), or the radiance is negative
    /// or black.
    pub fn new(center: Vec3, radius: f32, radiance: Vec3) -> Option<Self> {
        if !center.is_finite() || !radius.is_finite() || radius <= 0.0 {
            return None;
        }
        if !is_valid_emission(radiance) {
            return None;
        }
        let area = 4.0 * PI * radius * radius;
        let inv_area = 1.0 / area;
        if !(area.is_normal() && inv_area.is_normal()) {
            return None;
        }
        Some(SphereLight {
            center,
            radius,
            inv_area,
            radiance,
        })
    }

    /// The centre.
    #[inline]
    pub fn center(&self) -> Vec3 {
        self.center
    }

    /// The radius.
    #[inline]
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// The emitted radiance L.
    #[inline]
    pub fn radiance(&self) -> Vec3 {
        self.radiance
    }

    /// True where `p` is treated as inside (or on) the sphere, so that area sampling is used:
    /// `|p − c| ≤ r (1 + SPHERE_INSIDE_TOLERANCE)`.
    #[inline]
    pub fn is_inside(&self, p: Vec3) -> bool {
        matches!(self.view(p), Some(View::Inside))
    }

    /// The solid angle the sphere covers as seen from `p`: `2π (1 − cos θmax)` from outside,
    /// 4π from inside or on the surface (where every direction reaches it).
    pub fn solid_angle(&self, p: Vec3) -> f32 {
        match self.view(p) {
            Some(View::Outside { cone, .. }) => cone.solid_angle(),
            Some(View::Inside) => 4.0 * PI,
            None => 0.0,
        }
    }

    /// The decision shared by `sample_li` and `pdf_li`; `None` for a non-finite point or one
    /// so far away that the sphere's solid angle underflows.
    fn view(&self, p: Vec3) -> Option<View> {
        if !p.is_finite() {
            return None;
        }
        let dc = self.center - p;
        let d = robust_length(dc);
        if !d.is_finite() {
            return None;
        }
        if d <= self.radius * (1.0 + SPHERE_INSIDE_TOLERANCE) {
            return Some(View::Inside);
        }
        let sin_theta_max = self.radius / d;
        let cone = UniformCone::from_sin2_theta_max(sin_theta_max * sin_theta_max);
        if !cone.pdf().is_positive() {
            return None;
        }
        Some(View::Outside {
            axis: dc / d,
            sin_theta_max,
            cone,
        })
    }

    /// Samples a direction toward the sphere (cone sampling from outside, area sampling from
    /// inside; see the module documentation).
    pub fn sample_li(&self, sp: &ShadingPoint, u: Vec2) -> Option<LightSample> {
        let (p, n, pdf) = match self.view(sp.p)? {
            View::Outside {
                axis,
                sin_theta_max,
                cone,
            } => {
                let local = cone.sample(u);
                let sin2_theta = local.x * local.x + local.y * local.y;
                let sin_theta = sin2_theta.sqrt();
                let cos_theta = local.z;
                // sin²θ / sin²θmax ∈ [0, 1] up to rounding.
                let ratio = (sin2_theta / (sin_theta_max * sin_theta_max)).min(1.0);
                let root = (1.0 - ratio).max(0.0).sqrt();
                let cos_alpha = (sin2_theta / sin_theta_max + cos_theta * root).clamp(-1.0, 1.0);
                let sin_alpha = (sin_theta * (cos_theta / sin_theta_max - root)).clamp(0.0, 1.0);
                let (cos_phi, sin_phi) = if sin_theta > 0.0 {
                    (local.x / sin_theta, local.y / sin_theta)
                } else {
                    (1.0, 0.0)
                };
                let frame = Frame::from_normal(axis);
                // The normal at y leans back toward x (−axis) by α, in the azimuth of wi.
                let n = frame
                    .to_world(Vec3::new(
                        sin_alpha * cos_phi,
                        sin_alpha * sin_phi,
                        -cos_alpha,
                    ))
                    .normalize_or_zero();
                if n == Vec3::ZERO {
                    return None;
                }
                (self.center + self.radius * n, n, cone.pdf())
            }
            View::Inside => {
                let n = sample_uniform_sphere(u);
                let p = self.center + self.radius * n;
                let d = p - sp.p;
                let dist2 = d.length_squared();
                if !(dist2 > 0.0 && dist2.is_finite()) {
                    return None;
                }
                let wi = d / dist2.sqrt();
                let pdf = area_to_solid_angle(PdfArea(self.inv_area), dist2, n.dot(wi));
                (p, n, pdf)
            }
        };
        let d = p - sp.p;
        let distance = robust_length(d);
        if !(distance > 0.0 && distance.is_finite() && pdf.is_positive()) {
            return None;
        }
        Some(LightSample {
            wi: d / distance,
            distance,
            p,
            n,
            li: self.radiance,
            pdf: LightPdf::SolidAngle(pdf),
        })
    }

    /// Solid-angle density of [`SphereLight::sample_li`] for the direction `wi` that hits the
    /// sphere at `p_light`: `1/(2π(1 − cos θmax))` from outside, `|p_light − x|² / (4π r²
    /// |cos θ_y|)` from inside (θ_y between the sphere's normal at `p_light` and `wi`).
    pub fn pdf_li(&self, sp: &ShadingPoint, wi: Vec3, p_light: Vec3) -> PdfSolidAngle {
        match self.view(sp.p) {
            None => PdfSolidAngle::ZERO,
            Some(View::Outside { cone, .. }) => cone.pdf(),
            Some(View::Inside) => {
                let dist2 = (p_light - sp.p).length_squared();
                if !(dist2 > 0.0 && dist2.is_finite()) {
                    return PdfSolidAngle::ZERO;
                }
                let n = (p_light - self.center).normalize_or_zero();
                area_to_solid_angle(PdfArea(self.inv_area), dist2, n.dot(wi))
            }
        }
    }

    /// Radiance leaving the sphere: L in every direction from either face.
    #[inline]
    pub fn le(&self, _p_light: Vec3, _n_light: Vec3, _w: Vec3) -> Vec3 {
        self.radiance
    }

    /// Emitted power of the outward face, `π L · 4π r² = 4π² r² L` (inner emission cannot
    /// escape); L luminance-weighted.
    #[inline]
    pub fn power(&self) -> f32 {
        4.0 * PI * PI * self.radius * self.radius * luminance(self.radiance)
    }
}
