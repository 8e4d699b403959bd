//! # veach-lights
//!
//! The light sources of veach and the techniques that sample them for direct illumination, each
//! next to the density it samples with, so that an integrator can combine light sampling with
//! BSDF sampling by multiple importance sampling (Veach & Guibas 1995, "Optimally Combining
//! Sampling Techniques for Monte Carlo Rendering").
//!
//! ## Conventions
//! * Radiometric quantities are linear RGB [`Vec3`]s.
//! * `wi` always points *away* from the shading point, toward the light.
//! * Every density an integrator sees is a density with respect to **solid angle** as seen from
//!   the shading point ([`PdfSolidAngle`]). Techniques that sample area convert with
//!   [`veach_sampling::area_to_solid_angle`], the one place in veach where an area density
//!   becomes a solid-angle density.
//! * Delta lights (point, spot, directional) have no density: their samples carry
//!   [`LightPdf::Delta`], so that an integrator is forced by the compiler to treat them apart
//!   (no MIS weight, no division by a pdf). For them [`Light::pdf_li`] is 0, since BSDF sampling
//!   can never find them, and [`Light::le`] is 0.
//!
//! ## The estimator
//! For a sample `s` of [`Light::sample_li`] at a shading point with BSDF `f` and (shading)
//! normal `n`, the direct-lighting contribution is
//! * `f(wo, s.wi) · s.li · |n · s.wi| / p` with `p = pdf.value()` for [`LightPdf::SolidAngle`],
//! * `f(wo, s.wi) · s.li · |n · s.wi|` for [`LightPdf::Delta`] (there `li` already holds the
//!   delta-scaled quantity: `I / d²` for point and spot lights, the irradiance `E` for a
//!   directional light),
//!
//! times the visibility of `s.p` from the shading point, divided by the light-selection pmf of
//! [`LightSampler`]:
//!
//! ```
//! use glam::{Vec2, Vec3};
//! use veach_lights::{Light, LightPdf, LightSampler, ShadingPoint, SphereLight};
//!
//! let lights: Vec<Light> =
//!     vec![SphereLight::new(Vec3::new(0.0, 0.0, 5.0), 1.0, Vec3::splat(10.0)).unwrap().into()];
//! let sampler = LightSampler::power(&lights).unwrap();
//! let sp = ShadingPoint { p: Vec3::ZERO, n: Vec3::Z };
//! let f = Vec3::splat(std::f32::consts::FRAC_1_PI); // a white Lambertian BSDF
//! let (i, pmf) = sampler.sample(0.3).unwrap();
//! if let Some(s) = lights[i].sample_li(&sp, Vec2::new(0.2, 0.7)) {
//!     let cos = sp.n.dot(s.wi).abs();
//!     let contribution = match s.pdf {
//!         LightPdf::SolidAngle(pdf) => f * s.li * cos / (pdf.value() * pmf),
//!         LightPdf::Delta => f * s.li * cos / pmf,
//!     };
//!     assert!(contribution.is_finite() && contribution.x > 0.0);
//! }
//! ```
//!
//! ## Light types
//! | type | sampling technique | density |
//! |---|---|---|
//! | [`TriangleLight`] | uniform area, or spherical triangle (Arvo 1995) | `d² / (A cos θ_y)` or `1/Ω` |
//! | [`SphereLight`] | uniform cone (outside), uniform area (inside) | `1 / (2π (1 − cos θmax))` or `d² / (4π r² cos θ_y)` |
//!
//! (θ_y: the angle between the light's normal at the sampled point y and the direction to the
//! shading point, cos θ_y taken in absolute value; d: the distance to y.)
//! | [`PointLight`], [`SpotLight`], [`DirectionalLight`] | deterministic | delta |
//! | [`ConstantEnvironment`] | uniform sphere | `1/(4π)` |
//! | [`EnvironmentMap`] | piecewise-constant over lat-long texels ∝ luminance × solid angle | `p(u, v) / (2π² sin θ)` |

mod directional;
mod environment;
mod environment_map;
pub mod light_bvh;
mod point;
mod sampler;
mod sphere;
mod spot;
mod triangle;

pub use directional::DirectionalLight;
pub use environment::ConstantEnvironment;
pub use environment_map::{EnvironmentMap, EnvironmentMapError};
pub use light_bvh::{GlossyLobe, LightBounds, LightBvh, NodeMemo};
pub use point::PointLight;
pub use sampler::{LightSampler, LightSelection, ParseLightSelectionError};
pub use sphere::{SPHERE_INSIDE_TOLERANCE, SphereLight};
pub use spot::SpotLight;
pub use triangle::{
    TRIANGLE_MAX_SOLID_ANGLE, TRIANGLE_MIN_SOLID_ANGLE, TriangleLight, TriangleSampling,
};

use glam::{Vec2, Vec3};
pub use veach_sampling::PdfSolidAngle;
/// Relative luminance of linear Rec. 709 RGB (the one definition, in `veach-sampling`).
pub use veach_sampling::luminance;

/// The point being lit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingPoint {
    /// Position of the receiver.
    pub p: Vec3,
    /// Geometric normal of the receiver (unit), flipped to the side it reflects on; may be
    /// [`Vec3::ZERO`] (no horizon). The light techniques do not use it; the light BVH
    /// ([`LightSampler::bvh`]) gives probability 0 to lights entirely below its horizon.
    pub n: Vec3,
}

impl ShadingPoint {
    /// A shading point without a normal (`n = 0`), e.g. a point in a medium or a test probe.
    #[inline]
    pub fn at(p: Vec3) -> Self {
        ShadingPoint { p, n: Vec3::ZERO }
    }
}

/// The density a light sample was drawn with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightPdf {
    /// A density with respect to solid angle at the shading point (sr⁻¹), positive and finite.
    SolidAngle(PdfSolidAngle),
    /// The sample came from a delta distribution (point, spot or directional light): it has no
    /// density, and its `li` is already the delta-scaled quantity.
    Delta,
}

impl LightPdf {
    /// The solid-angle density, or `None` for a delta sample.
    #[inline]
    pub fn solid_angle(self) -> Option<PdfSolidAngle> {
        match self {
            LightPdf::SolidAngle(p) => Some(p),
            LightPdf::Delta => None,
        }
    }

    /// True for a sample of a delta light.
    #[inline]
    pub fn is_delta(self) -> bool {
        matches!(self, LightPdf::Delta)
    }
}

/// One sample of incident illumination at a shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit direction from the shading point toward the light.
    pub wi: Vec3,
    /// Distance from the shading point to `p` along `wi`; [`f32::INFINITY`] for directional and
    /// environment lights.
    pub distance: f32,
    /// The sampled point on the light. For directional and environment lights, which have no
    /// position, it is `sp.p + 2 R wi` with R the scene radius given to the light: a point beyond
    /// the scene's bounding sphere for any shading point inside it (use `distance`, which is
    /// infinite, for shadow rays).
    pub p: Vec3,
    /// The light's surface normal at `p` ([`Vec3::ZERO`] for point, spot, directional and
    /// environment lights). For triangles, the geometric normal `(v1 − v0) × (v2 − v0)`
    /// normalised; for spheres, the outward normal.
    pub n: Vec3,
    /// Incident radiance along `-wi` at the shading point for area lights and the environment;
    /// for delta lights the delta-scaled quantity (`I/d²` times the spot and range falloffs for
    /// point and spot lights, the irradiance `E` for a directional light).
    pub li: Vec3,
    /// The density `wi` was drawn with.
    pub pdf: LightPdf,
}

/// A light source.
#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// An emissive triangle.
    Triangle(TriangleLight),
    /// An analytic emissive sphere.
    Sphere(SphereLight),
    /// A point light (delta in position).
    Point(PointLight),
    /// A spot light (delta in position).
    Spot(SpotLight),
    /// A directional light (delta in direction).
    Directional(DirectionalLight),
    /// A constant environment at infinity.
    Environment(ConstantEnvironment),
    /// An image-based (equirectangular) environment at infinity.
    EnvironmentMap(EnvironmentMap),
}

/// Dispatches to the light types that can be hit (area lights and the environment); the delta
/// lights (point, spot, directional), which no ray can find, give `$delta`. The one place where
/// a delta light's `pdf_li` and `le` are 0.
macro_rules! dispatch_hittable {
    ($self:expr, $l:ident => $e:expr, delta => $delta:expr) => {
        match $self {
            Light::Triangle($l) => $e,
            Light::Sphere($l) => $e,
            Light::Environment($l) => $e,
            Light::EnvironmentMap($l) => $e,
            Light::Point(_) | Light::Spot(_) | Light::Directional(_) => $delta,
        }
    };
}

macro_rules! dispatch {
    ($self:expr, $l:ident => $e:expr) => {
        match $self {
            Light::Triangle($l) => $e,
            Light::Sphere($l) => $e,
            Light::Point($l) => $e,
            Light::Spot($l) => $e,
            Light::Directional($l) => $e,
            Light::Environment($l) => $e,
            Light::EnvironmentMap($l) => $e,
        }
    };
}

impl Light {
    /// Samples a direction toward the light from `sp` with the light's technique, from a uniform
    /// point `u` ∈ [0, 1)². `None` where the sample carries no light (back of a one-sided
    /// emitter, shading point in the emitter's plane, outside a spot cone or a range, degenerate
    /// geometry); never a sample with a non-finite field or a zero density.
    #[inline]
    pub fn sample_li(&self, sp: &ShadingPoint, u: Vec2) -> Option<LightSample> {
        dispatch!(self, l => l.sample_li(sp, u))
    }

    /// Density (solid angle, as seen from `sp`) with which [`Light::sample_li`] would have
    /// produced the direction `wi` that hits the light at `p_light` (for the environment:
    /// `p_light` ignored). 0 for delta lights, and 0 wherever `sample_li` would have returned
    /// `None`. The caller guarantees that the ray `sp.p + t wi` does hit the light at `p_light`
    /// (it found `p_light` by intersecting it); for techniques whose density is constant over
    /// the light's solid angle that is not re-checked.
    #[inline]
    pub fn pdf_li(&self, sp: &ShadingPoint, wi: Vec3, p_light: Vec3) -> PdfSolidAngle {
        // A delta light is never found by BSDF sampling: its light technique has no density at
        // any direction a BSDF sample can take.
        dispatch_hittable!(self, l => l.pdf_li(sp, wi, p_light), delta => PdfSolidAngle::ZERO)
    }

    /// Emitted radiance leaving `p_light` (normal `n_light`) in direction `w` (toward the
    /// viewer). 0 for delta lights. For the environment: the radiance arriving along `-w`.
    #[inline]
    pub fn le(&self, p_light: Vec3, n_light: Vec3, w: Vec3) -> Vec3 {
        // A delta light cannot be hit: it emits nothing along any ray.
        dispatch_hittable!(self, l => l.le(p_light, n_light, w), delta => Vec3::ZERO)
    }

    /// Total emitted power (luminance-weighted, Rec. 709, in W for unit-luminance RGB), for
    /// power-proportional light selection. See each light type for its formula.
    #[inline]
    pub fn power(&self) -> f32 {
        dispatch!(self, l => l.power())
    }

    /// True for lights described by a delta distribution (point, spot, directional).
    #[inline]
    pub fn is_delta(&self) -> bool {
        dispatch_hittable!(self, _l => false, delta => true)
    }

    /// True for lights at infinity (directional, environment), which no ray can hit at a finite
    /// distance: an integrator adds the environment's [`Light::le`] to rays that escape.
    #[inline]
    pub fn is_infinite(&self) -> bool {
        matches!(
            self,
            Light::Directional(_) | Light::Environment(_) | Light::EnvironmentMap(_)
        )
    }

    /// True for the lights that rays escaping the scene see ([`Light::Environment`],
    /// [`Light::EnvironmentMap`]): an integrator adds their [`Light::le`] to escaping rays and
    /// weighs it against their [`Light::pdf_li`].
    #[inline]
    pub fn is_environment(&self) -> bool {
        matches!(self, Light::Environment(_) | Light::EnvironmentMap(_))
    }
}

macro_rules! from_light {
    ($t:ident, $v:ident) => {
        impl From<$t> for Light {
            #[inline]
            fn from(l: $t) -> Light {
                Light::$v(l)
            }
        }
    };
}

from_light!(TriangleLight, Triangle);
from_light!(SphereLight, Sphere);
from_light!(PointLight, Point);
from_light!(SpotLight, Spot);
from_light!(DirectionalLight, Directional);
from_light!(ConstantEnvironment, Environment);
from_light!(EnvironmentMap, EnvironmentMap);

/// A colour with every non-finite or negative component replaced by 0.
#[inline]
pub(crate) fn sanitize_color(c: Vec3) -> Vec3 {
    let f = |x: f32| if x.is_finite() && x > 0.0 { x } else { 0.0 };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// True for a colour that is finite, non-negative and not black.
#[inline]
pub(crate) fn is_valid_emission(c: Vec3) -> bool {
    c.is_finite() && c.min_element() >= 0.0 && c.max_element() > 0.0
}

/// The scene radius a light at infinity uses: `r` if positive and finite, else 1.
#[inline]
pub(crate) fn sanitize_radius(r: f32) -> f32 {
    if r.is_finite() && r > 0.0 { r } else { 1.0 }
}

/// The stand-in position of a sample of a light at infinity: `p + 2R wi`, outside the scene's
/// bounding sphere for any `p` inside it (clamped to finite coordinates).
#[inline]
pub(crate) fn far_point(p: Vec3, wi: Vec3, scene_radius: f32) -> Vec3 {
    let q = p + wi * (2.0 * scene_radius);
    if q.is_finite() { q } else { p }
}

/// |v| without overflow or underflow for any finite `v` (scales by the largest component).
#[inline]
pub(crate) fn robust_length(v: Vec3) -> f32 {
    let m = v.abs().max_element();
    if m.is_nan() || m == 0.0 || m.is_infinite() {
        return m;
    }
    let l2 = v.length_squared();
    if l2.is_normal() && l2.is_finite() {
        l2.sqrt()
    } else {
        m * (v / m).length()
    }
}
