//! Spot lights (glTF `KHR_lights_punctual` "spot").

use crate::point::{delta_sample_toward, range_window, sanitize_range};
use crate::{LightSample, ShadingPoint, luminance, sanitize_color};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// A spot light: a point light of intensity `I` restricted to a cone about `direction`, with
/// the smooth angular falloff of the `KHR_lights_punctual` reference implementation and its
/// optional range window.
///
/// With θ the angle between `direction` and the direction from the light to the receiver, the
/// falloff is `t²` with `t = clamp((cos θ − cos θouter) / (cos θinner − cos θouter), 0, 1)`:
/// exactly 1 inside the inner cone, exactly 0 outside the outer one. (The reference shader
/// writes the scale as `1 / max(0.001, cos θinner − cos θouter)` only to avoid a division by
/// zero; here equal cone angles give a hard edge instead, so "full inside the inner cone" holds
/// for every pair of angles.)
#[derive(Clone, Debug, PartialEq)]
pub struct SpotLight {
    position: Vec3,
    direction: Vec3,
    intensity: Vec3,
    cos_inner: f32,
    cos_outer: f32,
    range: Option<f32>,
}

impl SpotLight {
    /// The spot at `position` shining along `direction` (normalised; glTF's −z of the light's
    /// node), of intensity `intensity` (W/sr on the axis; non-finite or negative components
    /// become 0), with cone half-angles in radians clamped as glTF requires to
    /// `0 ≤ inner ≤ outer ≤ π/2` (a NaN inner angle becomes glTF's default 0, a NaN outer one
    /// its default π/4), and an optional range.
    pub fn new(
        position: Vec3,
        direction: Vec3,
        intensity: Vec3,
        inner_cone_angle: f32,
        outer_cone_angle: f32,
        range: Option<f32>,
    ) -> Self {
        let outer = if outer_cone_angle.is_nan() {
            FRAC_PI_4
        } else {
            outer_cone_angle.clamp(0.0, FRAC_PI_2)
        };
        let inner = if inner_cone_angle.is_nan() {
            0.0
        } else {
            inner_cone_angle.clamp(0.0, outer)
        };
        SpotLight {
            position,
            direction: direction.normalize_or_zero(),
            intensity: sanitize_color(intensity),
            cos_inner: inner.cos(),
            cos_outer: outer.cos(),
            range: sanitize_range(range),
        }
    }

    /// The position.
    #[inline]
    pub fn position(&self) -> Vec3 {
        self.position
    }

    /// The unit direction the spot shines along (zero if it was given a zero direction, in
    /// which case it emits nothing).
    #[inline]
    pub fn direction(&self) -> Vec3 {
        self.direction
    }

    /// The on-axis intensity I.
    #[inline]
    pub fn intensity(&self) -> Vec3 {
        self.intensity
    }

    /// cos θinner and cos θouter.
    #[inline]
    pub fn cos_cone_angles(&self) -> (f32, f32) {
        (self.cos_inner, self.cos_outer)
    }

    /// The angular falloff for `cos θ` (the cosine between the spot direction and the
    /// direction from the light toward the receiver), in [0, 1].
    #[inline]
    pub fn falloff(&self, cos_theta: f32) -> f32 {
        if cos_theta.is_nan() || cos_theta <= self.cos_outer {
            0.0
        } else if cos_theta >= self.cos_inner {
            1.0
        } else {
            let t =
                ((cos_theta - self.cos_outer) / (self.cos_inner - self.cos_outer)).clamp(0.0, 1.0);
            t * t
        }
    }

    /// The deterministic sample toward the light: `li = I · falloff(cos θ) · window(d) / d²`;
    /// `None` where that is 0 (outside the outer cone, beyond the range) or the shading point
    /// is at the light.
    pub fn sample_li(&self, sp: &ShadingPoint, _u: Vec2) -> Option<LightSample> {
        if self.direction == Vec3::ZERO {
            return None;
        }
        delta_sample_toward(self.position, sp.p, |wi, d| {
            self.intensity * (self.falloff(self.direction.dot(-wi)) * range_window(d, self.range))
        })
    }

    /// pbrt-v4's estimate of the power, `2π I (1 − (cos θinner + cos θouter)/2)`: full
    /// intensity over the inner cone and half of it over the falloff band (I
    /// luminance-weighted; the range window is ignored). 0 for a spot without direction.
    #[inline]
    pub fn power(&self) -> f32 {
        if self.direction == Vec3::ZERO {
            return 0.0;
        }
        2.0 * PI * luminance(self.intensity) * (1.0 - 0.5 * (self.cos_inner + self.cos_outer))
    }
}
