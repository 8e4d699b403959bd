//! The pinhole camera.

use glam::Vec3;

/// A pinhole perspective camera. Pixel (i, j) of a W × H image spans [i, i+1) × [j, j+1) in
/// raster coordinates, row 0 at the top; the vertical field of view is `yfov` and the horizontal
/// one follows from the image aspect W/H (glTF 2.0's `perspective.yfov` convention).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PinholeCamera {
    origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half_yfov: f32,
}

impl PinholeCamera {
    /// A camera at `origin` looking along `forward`, with `up` giving the image's vertical
    /// (made orthogonal to `forward`) and vertical field of view `yfov` (radians). Returns `None`
    /// for a zero or non-finite direction, `up` parallel to `forward`, or yfov outside (0, π).
    pub fn new(origin: Vec3, forward: Vec3, up: Vec3, yfov: f32) -> Option<Self> {
        let forward = forward.normalize_or_zero();
        let right = forward.cross(up).normalize_or_zero();
        if forward == Vec3::ZERO
            || right == Vec3::ZERO
            || !origin.is_finite()
            || !(yfov > 0.0 && yfov < std::f32::consts::PI)
        {
            return None;
        }
        let up = right.cross(forward);
        Some(PinholeCamera {
            origin,
            forward,
            right,
            up,
            tan_half_yfov: (0.5 * yfov).tan(),
        })
    }

    /// A camera at `eye` looking at `target`.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, yfov: f32) -> Option<Self> {
        PinholeCamera::new(eye, target - eye, up, yfov)
    }

    /// The camera's position.
    pub fn origin(&self) -> Vec3 {
        self.origin
    }

    /// The unit direction through raster position (x, y) of a `width` × `height` image.
    #[inline]
    pub fn direction(&self, x: f32, y: f32, width: u32, height: u32) -> Vec3 {
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * x / width as f32 - 1.0) * self.tan_half_yfov * aspect;
        let sy = (1.0 - 2.0 * y / height as f32) * self.tan_half_yfov;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }
}
