//! A constant environment (a uniformly bright sphere at infinity), so that glTF models
//! without lights can be rendered.

use crate::{
    LightPdf, LightSample, ShadingPoint, far_point, luminance, sanitize_color, sanitize_radius,
};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use veach_sampling::PdfSolidAngle;
use veach_sampling::warp::{pdf_uniform_sphere, sample_uniform_sphere};

/// Radiance L arriving from every direction at infinity. Sampled uniformly over the sphere of
/// directions ([`sample_uniform_sphere`]), density `1/(4π)` sr⁻¹.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstantEnvironment {
    radiance: Vec3,
    scene_radius: f32,
}

impl ConstantEnvironment {
    /// The environment of radiance `radiance` (non-finite or negative components become 0).
    /// `scene_radius` (radius of the scene's bounding sphere; 1 if not positive and finite) is
    /// used for the power and for the stand-in sample position.
    pub fn new(radiance: Vec3, scene_radius: f32) -> Self {
        ConstantEnvironment {
            radiance: sanitize_color(radiance),
            scene_radius: sanitize_radius(scene_radius),
        }
    }

    /// The radiance L.
    #[inline]
    pub fn radiance(&self) -> Vec3 {
        self.radiance
    }

    /// A direction uniform on the sphere, `li = L`, density `1/(4π)`, infinite distance,
    /// `p = sp.p + 2R wi`. `None` only for a non-finite shading point.
    pub fn sample_li(&self, sp: &ShadingPoint, u: Vec2) -> Option<LightSample> {
        if !sp.p.is_finite() {
            return None;
        }
        let wi = sample_uniform_sphere(u);
        Some(LightSample {
            wi,
            distance: f32::INFINITY,
            p: far_point(sp.p, wi, self.scene_radius),
            n: Vec3::ZERO,
            li: self.radiance,
            pdf: LightPdf::SolidAngle(pdf_uniform_sphere()),
        })
    }

    /// `1/(4π)` for every direction (`p_light` is ignored).
    #[inline]
    pub fn pdf_li(&self, _sp: &ShadingPoint, _wi: Vec3, _p_light: Vec3) -> PdfSolidAngle {
        pdf_uniform_sphere()
    }

    /// L, the radiance arriving along `-w`, for every direction.
    #[inline]
    pub fn le(&self, _p_light: Vec3, _n_light: Vec3, _w: Vec3) -> Vec3 {
        self.radiance
    }

    /// Power through the scene's bounding sphere, `π L · 4π R² = 4π² R² L` (L
    /// luminance-weighted).
    #[inline]
    pub fn power(&self) -> f32 {
        4.0 * PI * PI * self.scene_radius * self.scene_radius * luminance(self.radiance)
    }
}
