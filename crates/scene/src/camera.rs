//! Pinhole cameras.

use glam::Vec3;

/// A pinhole camera, given by its camera-to-world frame.
///
/// The camera looks along `forward` with `up` as the image's up direction (both unit and
/// orthogonal; right = forward × up). This is the glTF 2.0 camera convention (§3.10: the
/// camera looks down its node's local −Z, +Y up, +X right) expressed in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// A name for diagnostics.
    pub name: String,
    /// Eye position (world space).
    pub position: Vec3,
    /// Unit viewing direction.
    pub forward: Vec3,
    /// Unit up direction, orthogonal to `forward`.
    pub up: Vec3,
    /// Vertical field of view, radians, in (0, π).
    pub yfov: f32,
    /// Width / height, if the file gives one (glTF `aspectRatio`); otherwise the renderer's
    /// image decides ([`Camera::aspect_or`]).
    pub aspect: Option<f32>,
}

impl Camera {
    /// A camera at `eye` looking at `target`, `up` a hint that need not be orthogonal to the
    /// viewing direction. `None` if the directions are degenerate (eye at target, up parallel
    /// to the view) or not finite, or `yfov` is not in (0, π).
    pub fn look_at(
        name: impl Into<String>,
        eye: Vec3,
        target: Vec3,
        up: Vec3,
        yfov: f32,
        aspect: Option<f32>,
    ) -> Option<Self> {
        Self::from_frame(name, eye, target - eye, up, yfov, aspect)
    }

    /// A camera at `position` looking along `forward` (any length), with `up` a hint.
    /// Same failure cases as [`Camera::look_at`].
    pub fn from_frame(
        name: impl Into<String>,
        position: Vec3,
        forward: Vec3,
        up: Vec3,
        yfov: f32,
        aspect: Option<f32>,
    ) -> Option<Self> {
        if !(position.is_finite() && yfov > 0.0 && yfov < std::f32::consts::PI) {
            return None;
        }
        let f = forward.try_normalize()?;
        let right = f.cross(up).try_normalize()?;
        let up = right.cross(f).try_normalize()?;
        let aspect = aspect.filter(|a| a.is_finite() && *a > 0.0);
        Some(Camera {
            name: name.into(),
            position,
            forward: f,
            up,
            yfov,
            aspect,
        })
    }

    /// Unit right direction, `forward × up`.
    #[inline]
    pub fn right(&self) -> Vec3 {
        self.forward.cross(self.up)
    }

    /// The aspect ratio (width / height): the file's, else `default`.
    #[inline]
    pub fn aspect_or(&self, default: f32) -> f32 {
        self.aspect.unwrap_or(default)
    }

    /// The camera veach makes up for a file that has none (OBJ, or glTF without cameras): it
    /// looks down −Z, +Y up, from in front of the box (on the +Z side), centred on it, with a
    /// vertical field of view of 40°, at the distance where the box's front face (its +Z face)
    /// fills the image in both directions for an image of aspect `aspect`, plus 5 %. Every
    /// point of the box then projects into the image, since the rest of the box lies behind
    /// that face.
    pub fn frame_bounds(bounds: (Vec3, Vec3), aspect: f32) -> Camera {
        let yfov = 40f32.to_radians();
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let (lo, hi) = bounds;
        let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
            (lo, hi)
        } else {
            (Vec3::splat(-1.0), Vec3::splat(1.0))
        };
        let center = 0.5 * (lo + hi);
        let half = (0.5 * (hi - lo)).max(Vec3::splat(1e-3));
        let t = (0.5 * yfov).tan();
        let distance = (half.y / t).max(half.x / (t * aspect)) * 1.05;
        Camera {
            name: "auto-framed".to_owned(),
            position: Vec3::new(center.x, center.y, hi.z + distance),
            forward: Vec3::NEG_Z,
            up: Vec3::Y,
            yfov,
            aspect: None,
        }
    }
}
