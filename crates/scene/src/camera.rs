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

    /// The camera veach makes up for a file that has none (OBJ, or glTF without cameras), with
    /// a vertical field of view of 40°: [`Camera::frame_bounds_fov`].
    pub fn frame_bounds(bounds: (Vec3, Vec3), aspect: f32) -> Camera {
        Self::frame_bounds_fov(bounds, aspect, 40f32.to_radians())
    }

    /// A three-quarter view of the box `bounds` from above its front, the whole box in view.
    ///
    /// The camera looks at the box's centre from the direction of azimuth
    /// [`AUTO_AZIMUTH_DEG`] (from the front, +Z, toward +X) and elevation [`AUTO_ELEVATION_DEG`]
    /// above the horizontal plane, +Y up (glTF 2.0 §3.4: +Y is up and +Z the front of an asset).
    /// Its distance is the smallest at which all eight corners of the box project inside the
    /// central [`AUTO_FILL`] of the image in both directions, for an image of aspect `aspect`
    /// (width / height) and vertical field of view `yfov` (radians; 40° if not in (0, π)):
    /// with `d` a corner's offset from the centre in the camera frame (right `x`, up `y`,
    /// forward `z`) and `t = tan(yfov / 2) · AUTO_FILL`, the distance is
    /// `max over corners of max(|x| / (t · aspect), |y| / t) − z`. Since the projection of a
    /// convex box is the convex hull of its corners' projections, the whole box is in view.
    pub fn frame_bounds_fov(bounds: (Vec3, Vec3), aspect: f32, yfov: f32) -> Camera {
        let yfov = if yfov > 0.0 && yfov < std::f32::consts::PI {
            yfov
        } else {
            40f32.to_radians()
        };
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
        // Flat boxes get a thickness of 1/1000 of their size, points a size of 1e-3.
        let half = 0.5 * (hi - lo);
        let m = half.max_element();
        let half = if m > 0.0 {
            half.max(Vec3::splat(1e-3 * m))
        } else {
            Vec3::splat(1e-3)
        };
        let (az, el) = (
            AUTO_AZIMUTH_DEG.to_radians(),
            AUTO_ELEVATION_DEG.to_radians(),
        );
        // From the centre toward the eye.
        let toward_eye = Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
        let forward = -toward_eye;
        let right = forward.cross(Vec3::Y).normalize();
        let up = right.cross(forward);
        let ty = (0.5 * yfov).tan() * AUTO_FILL;
        let tx = ty * aspect;
        let mut distance = 0.0f32;
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { -half.x } else { half.x },
                if k & 2 == 0 { -half.y } else { half.y },
                if k & 4 == 0 { -half.z } else { half.z },
            );
            let (x, y, z) = (corner.dot(right), corner.dot(up), corner.dot(forward));
            distance = distance.max((x.abs() / tx).max(y.abs() / ty) - z);
        }
        Camera {
            name: AUTO_FRAMED.to_owned(),
            position: center + toward_eye * distance,
            forward,
            up,
            yfov,
            aspect: None,
        }
    }

    /// The camera veach makes up for `triangles` (bounded by `bounds`): the three-quarter view
    /// of [`Camera::frame_bounds_fov`] for an object, the front view of
    /// [`Camera::frame_interior_fov`] for an interior — a room whose surfaces face inward, such
    /// as a Cornell box, which a view from outside would show from behind its walls. A scene
    /// is an interior when more than [`INTERIOR_AREA_FRACTION`] of its triangle area faces the
    /// centre of the bounds ([`inward_area_fraction`]); a closed object with outward normals
    /// has almost none.
    pub fn frame_scene(
        triangles: &[[Vec3; 3]],
        bounds: (Vec3, Vec3),
        aspect: f32,
        yfov: f32,
    ) -> Camera {
        let center = 0.5 * (bounds.0 + bounds.1);
        if inward_area_fraction(triangles, center) > INTERIOR_AREA_FRACTION {
            Self::frame_interior_fov(bounds, aspect, yfov)
        } else {
            Self::frame_bounds_fov(bounds, aspect, yfov)
        }
    }

    /// A view of the box `bounds` from its front (+Z), at the height of its centre, looking
    /// along −Z, +Y up: the camera stands in front of the box's front face (z = max z), at the
    /// smallest distance at which that face fills the central [`AUTO_FILL`] of the image
    /// (`max(half_x / (t · aspect), half_y / t)` with `t = tan(yfov / 2) · AUTO_FILL`). For a
    /// Cornell box this is the classic camera.
    pub fn frame_interior_fov(bounds: (Vec3, Vec3), aspect: f32, yfov: f32) -> Camera {
        let mut c = Self::frame_bounds_fov(bounds, aspect, yfov);
        let (lo, hi) = bounds;
        let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
            (lo, hi)
        } else {
            (Vec3::splat(-1.0), Vec3::splat(1.0))
        };
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let center = 0.5 * (lo + hi);
        let half = (0.5 * (hi - lo)).max(Vec3::splat(1e-3 * (hi - lo).max_element().max(1e-3)));
        let ty = (0.5 * c.yfov).tan() * AUTO_FILL;
        let distance = (half.x / (ty * aspect)).max(half.y / ty);
        c.position = Vec3::new(center.x, center.y, hi.z + distance);
        c.forward = -Vec3::Z;
        c.up = Vec3::Y;
        c
    }

    /// Whether this is the camera veach made up ([`Camera::frame_bounds`]) because the file has
    /// none.
    pub fn is_auto_framed(&self) -> bool {
        self.name == AUTO_FRAMED
    }
}

/// The fraction of the triangle area above which [`Camera::frame_scene`] treats a scene as
/// an interior.
pub const INTERIOR_AREA_FRACTION: f32 = 0.6;

/// The fraction of the total area of `triangles` whose geometric normal (by winding, `(b − a) ×
/// (c − a)`) points toward `center` from the triangle's centroid. 0 for no area.
pub fn inward_area_fraction(triangles: &[[Vec3; 3]], center: Vec3) -> f32 {
    let (mut inward, mut total) = (0.0f64, 0.0f64);
    for [a, b, c] in triangles {
        let n = (*b - *a).cross(*c - *a);
        let area = 0.5 * n.length() as f64;
        if !area.is_finite() || area <= 0.0 {
            continue;
        }
        total += area;
        let centroid = (*a + *b + *c) / 3.0;
        if n.dot(center - centroid) > 0.0 {
            inward += area;
        }
    }
    if total > 0.0 {
        (inward / total) as f32
    } else {
        0.0
    }
}

/// The name of the camera that [`Camera::frame_bounds`] makes.
pub const AUTO_FRAMED: &str = "auto-framed";

/// Azimuth of the automatic camera, degrees from the front (+Z) toward +X.
pub const AUTO_AZIMUTH_DEG: f32 = 35.0;

/// Elevation of the automatic camera above the horizontal (XZ) plane, degrees.
pub const AUTO_ELEVATION_DEG: f32 = 25.0;

/// Fraction of the image (in each direction, about its centre) that the automatic camera
/// fills with the box's corners.
pub const AUTO_FILL: f32 = 0.9;

#[cfg(test)]
mod tests {
    use super::*;

    /// Raster position in [0, 1]² (y down) of `p` seen by `c` for an image of aspect `a`, by
    /// the pinhole model: the tangents of the angles to the optical axis over those of the
    /// half fields of view.
    fn project(c: &Camera, a: f32, p: Vec3) -> Option<(f32, f32)> {
        let d = p - c.position;
        let z = d.dot(c.forward);
        if z <= 0.0 {
            return None;
        }
        let t = (0.5 * c.yfov).tan();
        let sx = d.dot(c.right()) / z / (t * a);
        let sy = d.dot(c.up) / z / t;
        Some((0.5 + 0.5 * sx, 0.5 - 0.5 * sy))
    }

    fn corners((lo, hi): (Vec3, Vec3)) -> impl Iterator<Item = Vec3> {
        (0..8).map(move |k| {
            Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            )
        })
    }

    #[test]
    fn every_corner_of_the_box_is_in_view_and_one_touches_the_margin() {
        let boxes = [
            (Vec3::splat(-0.5), Vec3::splat(0.5)),
            (Vec3::new(-10.0, 0.0, -0.1), Vec3::new(10.0, 0.2, 0.1)),
            (Vec3::new(0.0, -3.0, 0.0), Vec3::new(0.1, 3.0, 0.1)),
            (Vec3::new(100.0, 5.0, -40.0), Vec3::new(101.0, 9.0, 30.0)),
            (Vec3::ZERO, Vec3::ZERO),
        ];
        for b in boxes {
            for aspect in [0.5, 1.0, 4.0 / 3.0, 3.0] {
                for fov in [20.0f32, 40.0, 90.0] {
                    let c = Camera::frame_bounds_fov(b, aspect, fov.to_radians());
                    let mut extent = 0.0f32;
                    for p in corners(b) {
                        let (x, y) = project(&c, aspect, p).expect("corner behind the camera");
                        assert!(
                            (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y),
                            "{b:?} aspect {aspect} fov {fov}: corner {p} at ({x}, {y})"
                        );
                        extent = extent.max((x - 0.5).abs()).max((y - 0.5).abs());
                    }
                    // Not too far either: some corner reaches the 90 % frame.
                    assert!(
                        b.0 == b.1 || (extent - 0.45).abs() < 1e-3,
                        "{b:?} aspect {aspect} fov {fov}: extent {extent}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_automatic_view_is_from_above_the_front_and_to_the_right() {
        let b = (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(1.0, 2.0, 0.0));
        let c = Camera::frame_bounds(b, 4.0 / 3.0);
        let center = Vec3::new(0.0, 1.0, -1.0);
        let v = c.position - center;
        assert!(v.y > 0.0 && v.z > 0.0 && v.x > 0.0, "{v}");
        // It looks at the centre, upright.
        assert!(v.normalize().dot(-c.forward) > 0.9999);
        assert!(c.up.y > 0.0 && c.right().y.abs() < 1e-6);
        let el = (v.y / v.length()).asin().to_degrees();
        let az = v.x.atan2(v.z).to_degrees();
        assert!((el - AUTO_ELEVATION_DEG).abs() < 1e-3 && (az - AUTO_AZIMUTH_DEG).abs() < 1e-3);
        assert!(c.is_auto_framed() && c.aspect.is_none());
    }
}
