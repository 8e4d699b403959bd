//! The pinhole camera.

use glam::{Vec2, Vec3};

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

    /// The raster position that the direction `dir` (unit, from the camera's origin) passes
    /// through: the inverse of [`PinholeCamera::direction`]. `None` if `dir` points at or behind
    /// the image plane, or outside the `width` × `height` image (x ∉ [0, W) or y ∉ [0, H)).
    #[inline]
    pub fn raster(&self, dir: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let r = self.project(dir, width, height)?;
        let inside = r.x >= 0.0 && r.x < width as f32 && r.y >= 0.0 && r.y < height as f32;
        inside.then_some(r)
    }

    /// The raster position of the direction `d` (any length), inside the image or not; `None`
    /// if it points at or behind the image plane.
    #[inline]
    pub fn project(&self, d: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let z = d.dot(self.forward);
        if !(z > 0.0) {
            return None;
        }
        let aspect = width as f32 / height as f32;
        let (sx, sy) = (d.dot(self.right) / z, d.dot(self.up) / z);
        Some(Vec2::new(
            (sx / (self.tan_half_yfov * aspect) + 1.0) * 0.5 * width as f32,
            (1.0 - sy / self.tan_half_yfov) * 0.5 * height as f32,
        ))
    }

    /// The solid angle per unit raster area (one pixel has area 1) at the direction `dir`
    /// (unit), `dω/dA_raster = cos³θ · (2 tan(yfov/2) / H)²`, θ the angle between `dir` and the
    /// view direction: the image plane at distance 1 has `dω = cos³θ dA`, and a pixel is a
    /// square of side `2 tan(yfov/2) / H` on it. A density over raster area is a density over
    /// solid angle times this. 0 for directions at or behind the image plane.
    #[inline]
    pub fn solid_angle_per_raster_area(&self, dir: Vec3, height: u32) -> f32 {
        let cos = dir.dot(self.forward).max(0.0);
        let side = 2.0 * self.tan_half_yfov / height as f32;
        cos * cos * cos * side * side
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `raster` inverts `direction`, and `solid_angle_per_raster_area` is the Jacobian of the
    /// map from raster position to direction, checked by finite differences (the solid angle
    /// of a small raster square, from the cross product of its edge directions).
    #[test]
    fn raster_inverts_direction_and_the_jacobian_is_the_solid_angle_of_a_pixel() {
        let cam = PinholeCamera::look_at(
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-0.5, 0.2, -1.0),
            Vec3::Y,
            0.9,
        )
        .unwrap();
        let (w, h) = (160, 90);
        for &(x, y) in &[(0.25, 0.5), (80.0, 45.0), (159.5, 89.75), (12.3, 70.1)] {
            let d = cam.direction(x, y, w, h);
            let r = cam.raster(d, w, h).unwrap();
            assert!(
                (r.x - x).abs() < 2e-3 && (r.y - y).abs() < 2e-3,
                "{r} vs ({x}, {y})"
            );
            let e = 1e-2;
            let dx = cam.direction(x + e, y, w, h) - d;
            let dy = cam.direction(x, y + e, w, h) - d;
            let omega = dx.cross(dy).length() / (e * e);
            let j = cam.solid_angle_per_raster_area(d, h);
            assert!(
                (omega / j - 1.0).abs() < 1e-2,
                "{omega} vs {j} at ({x}, {y})"
            );
        }
        assert_eq!(cam.raster(-cam.forward, w, h), None);
        assert_eq!(cam.raster(cam.direction(-0.5, 4.0, w, h), w, h), None);
        assert_eq!(cam.raster(cam.direction(4.0, 90.5, w, h), w, h), None);
    }
}
