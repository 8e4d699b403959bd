//! Point lights (glTF `KHR_lights_punctual` "point").

use crate::{LightPdf, LightSample, ShadingPoint, luminance, sanitize_color};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// The range window of `KHR_lights_punctual`'s recommended implementation,
/// `clamp(1 − (d / range)⁴, 0, 1)`, by which the inverse-square falloff is multiplied so that
/// the light reaches exactly 0 at `range`. 1 without a range.
#[inline]
pub(crate) fn range_window(distance: f32, range: Option<f32>) -> f32 {
    match range {
        None => 1.0,
        Some(r) => {
            let x = distance / r;
            let x2 = x * x;
            (1.0 - x2 * x2).clamp(0.0, 1.0)
        }
    }
}

/// A range as glTF defines it: a positive finite value; anything else (including glTF's
/// "range 0 means no cutoff") is no range.
#[inline]
pub(crate) fn sanitize_range(range: Option<f32>) -> Option<f32> {
    range.filter(|r| r.is_finite() && *r > 0.0)
}

/// An isotropic point light of radiant intensity `I` (W/sr per channel), with the optional
/// glTF range window. A delta light: `sample_li` gives `li = I · window(d) / d²` and
/// [`LightPdf::Delta`].
#[derive(Clone, Debug, PartialEq)]
pub struct PointLight {
    position: Vec3,
    intensity: Vec3,
    range: Option<f32>,
}

impl PointLight {
    /// The light at `position` with intensity `intensity` (non-finite or negative components
    /// become 0) and an optional `range` beyond which it contributes nothing (ignored unless
    /// positive and finite).
    pub fn new(position: Vec3, intensity: Vec3, range: Option<f32>) -> Self {
        PointLight {
            position,
            intensity: sanitize_color(intensity),
            range: sanitize_range(range),
        }
    }

    /// The position.
    #[inline]
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// The radiant intensity I.
    #[inline]
    pub fn intensity(&self) -> Vec3 {
        self.intensity
    }

    /// The range, if any.
    #[inline]
    pub fn range(&self) -> Option<f32> {
        self.range
    }

    /// The deterministic sample toward the light: `li = I · window(d) / d²`; `None` where that
    /// is 0 (beyond the range, black light) or the shading point is at the light.
    pub fn sample_li(&self, sp: &ShadingPoint, _u: Vec2) -> Option<LightSample> {
        delta_sample_toward(self.position, sp.p, |_, d| {
            self.intensity * range_window(d, self.range)
        })
    }

    /// Power 4π I (I luminance-weighted; the range window is ignored).
    #[inline]
    pub fn power(&self) -> f32 {
        4.0 * PI * luminance(self.intensity)
    }
}

/// The delta sample from `x` toward a light at `position`, whose intensity toward `x` is
/// `intensity(wi, d)`: `li = intensity / d²`, `None` if that is 0 or not finite.
#[inline]
pub(crate) fn delta_sample_toward(
    position: Vec3,
    x: Vec3,
    intensity: impl FnOnce(Vec3, f32) -> Vec3,
) -> Option<LightSample> {
    let d = position - x;
    let dist2 = d.length_squared();
    if !(dist2 > 0.0 && dist2.is_finite()) {
        return None;
    }
    let distance = dist2.sqrt();
    let wi = d / distance;
    let li = intensity(wi, distance) / dist2;
    if !(li.is_finite() && li.max_element() > 0.0 && wi.is_finite()) {
        return None;
    }
    Some(LightSample {
        wi,
        distance,
        p: position,
        n: Vec3::ZERO,
        li,
        pdf: LightPdf::Delta,
    })
}
