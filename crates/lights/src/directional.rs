//! Directional lights (glTF `KHR_lights_punctual` "directional").

use crate::{
    LightPdf, LightSample, ShadingPoint, far_point, luminance, sanitize_color, sanitize_radius,
};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// Light arriving from a single direction at infinity with irradiance `E` (W/m² on a surface
/// perpendicular to it). A delta light: `sample_li` gives `wi = −direction_of_travel`,
/// `li = E` and [`LightPdf::Delta`], so that the contribution is `f · E · |cos θ|`.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionalLight {
    wi: Vec3,
    irradiance: Vec3,
    scene_radius: f32,
}

impl DirectionalLight {
    /// The light travelling along `direction_of_travel` (normalised; glTF's −z of the light's
    /// node) with perpendicular irradiance `irradiance` (non-finite or negative components
    /// become 0). `scene_radius` (the radius of the scene's bounding sphere; 1 if not positive
    /// and finite) is used for the power and for the stand-in sample position.
    pub fn new(direction_of_travel: Vec3, irradiance: Vec3, scene_radius: f32) -> Self {
        DirectionalLight {
            wi: -direction_of_travel.normalize_or_zero(),
            irradiance: sanitize_color(irradiance),
            scene_radius: sanitize_radius(scene_radius),
        }
    }

    /// The unit direction toward the light, `−direction_of_travel` (zero if the light was
    /// given no direction, in which case it emits nothing).
    #[inline]
    pub fn wi(&self) -> Vec3 {
        self.wi
    }

    /// The perpendicular irradiance E.
    #[inline]
    pub fn irradiance(&self) -> Vec3 {
        self.irradiance
    }

    /// The deterministic sample: `wi`, `li = E`, infinite distance, `p = sp.p + 2R wi`.
    /// `None` for a black light, one without direction, or a non-finite shading point.
    pub fn sample_li(&self, sp: &ShadingPoint, _u: Vec2) -> Option<LightSample> {
        if self.wi == Vec3::ZERO || self.irradiance.max_element() <= 0.0 || !sp.p.is_finite() {
            return None;
        }
        Some(LightSample {
            wi: self.wi,
            distance: f32::INFINITY,
            p: far_point(sp.p, self.wi, self.scene_radius),
            n: Vec3::ZERO,
            li: self.irradiance,
            pdf: LightPdf::Delta,
        })
    }

    /// Power through the scene's cross-section, `π R² E` (E luminance-weighted).
    #[inline]
    pub fn power(&self) -> f32 {
        if self.wi == Vec3::ZERO {
            return 0.0;
        }
        PI * self.scene_radius * self.scene_radius * luminance(self.irradiance)
    }
}
