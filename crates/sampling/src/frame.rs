//! Orthonormal frames.

use glam::Vec3;

/// A right-handed orthonormal basis (s, t, n). Local coordinates have z along `n`: this is the
/// shading frame in which the BSDFs of veach are written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent, `n × s`.
    pub t: Vec3,
    /// The normal (local z).
    pub n: Vec3,
}

impl Frame {
    /// The frame around the unit vector `n`, by the branchless construction of Duff et al. 2017,
    /// "Building an Orthonormal Basis, Revisited" (JCGT 6(1)), continuous everywhere except
    /// across n.z = 0's sign flip and exact to rounding for every unit `n`.
    #[inline]
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }

    /// The frame with normal `n` whose first tangent is `s` made orthogonal to `n`
    /// (Gram–Schmidt); falls back to [`Frame::from_normal`] when `s` is parallel to `n`.
    #[inline]
    pub fn from_normal_tangent(n: Vec3, s: Vec3) -> Self {
        let s = s - n * n.dot(s);
        let len2 = s.length_squared();
        if !(len2 > 1e-12) {
            return Frame::from_normal(n);
        }
        let s = s / len2.sqrt();
        Frame {
            s,
            t: n.cross(s),
            n,
        }
    }

    /// World → local: the components of `v` along (s, t, n).
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local → world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;
    use crate::warp::sample_uniform_sphere;

    #[test]
    fn orthonormal_and_right_handed_for_random_and_axis_normals() {
        let mut rng = Pcg32::new(5, 6);
        let mut normals: Vec<Vec3> = (0..10_000)
            .map(|_| sample_uniform_sphere(rng.next_2d()))
            .collect();
        normals.extend([
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            -Vec3::Y,
            Vec3::new(0.0, -1e-8, -1.0).normalize(),
        ]);
        for n in normals {
            let f = Frame::from_normal(n);
            for v in [f.s, f.t, f.n] {
                assert!((v.length() - 1.0).abs() < 1e-5, "{n} {f:?}");
            }
            assert!(
                f.s.dot(f.t).abs() < 1e-5 && f.s.dot(f.n).abs() < 1e-5 && f.t.dot(f.n).abs() < 1e-5
            );
            assert!((f.s.cross(f.t) - f.n).length() < 1e-5);
            let v = Vec3::new(0.3, -0.5, 0.8);
            assert!((f.to_local(f.to_world(v)) - v).length() < 1e-5);
        }
    }
}
