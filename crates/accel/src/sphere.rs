//! Ray–sphere intersection.

use glam::Vec3;

/// The smallest `t > 0` at which the ray `origin + t dir` (unit `dir`) meets the sphere of
/// `center` and `radius`, entering or (from inside) leaving it; `None` if it misses.
///
/// The quadratic is solved as in Haines et al., "Precision Improvements for Ray/Sphere
/// Intersection" (*Ray Tracing Gems*, ch. 7): the discriminant is `r² − |f + b d|²`, the squared
/// distance from the centre to the ray computed directly (no cancellation in `b² − c`), and the
/// two roots are `c / q` and `q` with `q = b + sign(b) √disc` (no cancellation in `−b ± √disc`).
#[inline]
pub fn intersect_sphere(center: Vec3, radius: f32, origin: Vec3, dir: Vec3) -> Option<f32> {
    let f = origin - center;
    let b = -f.dot(dir);
    let c = f.length_squared() - radius * radius;
    let l = f + b * dir;
    let disc = radius * radius - l.length_squared();
    if disc < 0.0 {
        return None;
    }
    let q = b + b.signum() * disc.sqrt();
    if q == 0.0 {
        return None;
    }
    let (t0, t1) = (c / q, q);
    let (t0, t1) = if t0 > t1 { (t1, t0) } else { (t0, t1) };
    if t0 > 0.0 {
        Some(t0)
    } else if t1 > 0.0 {
        Some(t1)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_from_outside_and_inside_and_misses() {
        let c = Vec3::new(0.0, 0.0, 5.0);
        assert_eq!(intersect_sphere(c, 1.0, Vec3::ZERO, Vec3::Z), Some(4.0));
        assert_eq!(intersect_sphere(c, 1.0, c, Vec3::Z), Some(1.0));
        assert_eq!(intersect_sphere(c, 1.0, Vec3::ZERO, -Vec3::Z), None);
        assert_eq!(
            intersect_sphere(c, 1.0, Vec3::new(1.5, 0.0, 0.0), Vec3::Z),
            None
        );
        // A far, small sphere: the Haines form keeps t accurate where b² − c cancels.
        let far = Vec3::new(0.0, 0.0, 1.0e4);
        let t = intersect_sphere(far, 1.0e-2, Vec3::ZERO, Vec3::Z).unwrap();
        assert!((t - (1.0e4 - 1.0e-2)).abs() < 1.0e-3, "{t}");
    }
}
