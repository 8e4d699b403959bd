//! Ray–sphere intersection.

use glam::{Vec3, Vec4};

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

/// A handful of spheres tested four at a time: [`intersect_sphere`] in [`glam::Vec4`] lanes
/// (SSE2 on x86-64, NEON on aarch64), structure of arrays.
///
/// Every lane evaluates exactly the operations of [`intersect_sphere`] in the same order
/// (IEEE-754 `+ − × ÷ √` are exact functions of their operands in any lane width), so each `t`
/// is the scalar function's bits, and [`Spheres::closest`] returns what a loop over the spheres
/// in order with a strict `t < best` returns (ties to the lower index).
#[derive(Clone, Debug, Default)]
pub struct Spheres {
    /// Per group of four: centre x, y, z and radius; the last group is padded with copies of
    /// the last sphere.
    groups: Vec<[Vec4; 4]>,
    len: usize,
}

impl Spheres {
    /// The spheres `(centre, radius)`, in order.
    pub fn new(spheres: &[(Vec3, f32)]) -> Self {
        let groups = spheres
            .chunks(4)
            .map(|chunk| {
                let lane = |i: usize| {
                    let (c, r) = chunk[i.min(chunk.len() - 1)];
                    Vec4::new(c.x, c.y, c.z, r)
                };
                // Lanes as rows, then transposed: x, y, z, r of the four spheres.
                glam::Mat4::from_cols(lane(0), lane(1), lane(2), lane(3))
                    .transpose()
                    .to_cols_array_2d()
                    .map(Vec4::from_array)
            })
            .collect();
        Spheres {
            groups,
            len: spheres.len(),
        }
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` if there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// [`intersect_sphere`] of the ray on the four spheres of group `g`: the lanes' `t`, and a
    /// bit mask of the lanes that hit.
    #[inline(always)]
    fn test_group(g: &[Vec4; 4], origin: Vec3, dir: Vec3) -> (Vec4, u32) {
        let [cx, cy, cz, r] = *g;
        let (dx, dy, dz) = (Vec4::splat(dir.x), Vec4::splat(dir.y), Vec4::splat(dir.z));
        let fx = Vec4::splat(origin.x) - cx;
        let fy = Vec4::splat(origin.y) - cy;
        let fz = Vec4::splat(origin.z) - cz;
        let b = -(fx * dx + fy * dy + fz * dz);
        let r2 = r * r;
        let c = (fx * fx + fy * fy + fz * fz) - r2;
        let (lx, ly, lz) = (fx + b * dx, fy + b * dy, fz + b * dz);
        let disc = r2 - (lx * lx + ly * ly + lz * lz);
        let zero = Vec4::ZERO;
        let reach = !disc.cmplt(zero);
        if reach.bitmask() == 0 {
            return (zero, 0);
        }
        // `f32::signum` is `1.0.copysign(b)` for every non-NaN `b`, `-0.0` included.
        let q = b + Vec4::ONE.copysign(b) * disc.sqrt();
        let ok = reach & !q.cmpeq(zero);
        let t0 = c / q;
        let swap = t0.cmpgt(q);
        let lo = Vec4::select(swap, q, t0);
        let hi = Vec4::select(swap, t0, q);
        let lo_ok = lo.cmpgt(zero);
        let t = Vec4::select(lo_ok, lo, hi);
        let hit = ok & (lo_ok | hi.cmpgt(zero));
        (t, hit.bitmask())
    }

    /// The first hit in `(0, t_max)` over all spheres: `(index, t)` of the smallest `t`, the
    /// lower index among equal `t`.
    #[inline]
    pub fn closest(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<(u32, f32)> {
        let mut best = None;
        let mut t_best = t_max;
        for (gi, g) in self.groups.iter().enumerate() {
            let (t, mut hit) = Self::test_group(g, origin, dir);
            let t = t.to_array();
            while hit != 0 {
                let lane = hit.trailing_zeros() as usize;
                hit &= hit - 1;
                let i = gi * 4 + lane;
                if i >= self.len {
                    break;
                }
                if t[lane] < t_best {
                    t_best = t[lane];
                    best = Some((i as u32, t_best));
                }
            }
        }
        best
    }

    /// `true` iff some sphere is hit at `t` in `(0, t_max)` (the `t` of [`intersect_sphere`]).
    #[inline]
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        // Padding lanes repeat a real sphere, so they may count.
        self.groups.iter().any(|g| {
            let (t, hit) = Self::test_group(g, origin, dir);
            hit & t.cmplt(Vec4::splat(t_max)).bitmask() != 0
        })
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

    /// Spheres in four-wide lanes return bit for bit what the scalar loop returns: every group
    /// fill, rays from inside and outside, tangent rays, ties between equal spheres.
    #[test]
    fn packed_spheres_are_the_scalar_loop() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 40) as f32) / (1u64 << 24) as f32
        };
        let mut hits = 0;
        for n in 1..=9 {
            let mut spheres: Vec<(Vec3, f32)> = (0..n)
                .map(|_| {
                    let c = Vec3::new(next(), next(), next()) * 4.0 - 2.0;
                    (c, 0.05 + next())
                })
                .collect();
            if n > 2 {
                spheres[n - 1] = spheres[0]; // an exact duplicate: a tie
            }
            let set = Spheres::new(&spheres);
            for k in 0..4000 {
                let o = Vec3::new(next(), next(), next()) * 6.0 - 3.0;
                let mut d = Vec3::new(next(), next(), next()) * 2.0 - 1.0;
                if k % 7 == 0 {
                    // Aim at a centre, or tangent to the sphere's silhouette.
                    let (c, r) = spheres[k % n];
                    let to = c - o;
                    d = if k % 2 == 0 {
                        to
                    } else {
                        to + to.any_orthonormal_vector() * r
                    };
                }
                let Some(d) = d.try_normalize() else { continue };
                let mut want = None;
                for (i, s) in spheres.iter().enumerate() {
                    if let Some(t) = intersect_sphere(s.0, s.1, o, d) {
                        if want.is_none_or(|(_, b): (u32, f32)| t < b) {
                            want = Some((i as u32, t));
                        }
                    }
                }
                let got = set.closest(o, d, f32::INFINITY);
                assert_eq!(
                    want.map(|(i, t)| (i, t.to_bits())),
                    got.map(|(i, t)| (i, t.to_bits())),
                    "{n} spheres, ray {k}"
                );
                hits += want.is_some() as u32;
                for t_max in [0.5, 2.0, f32::INFINITY] {
                    let scalar = spheres
                        .iter()
                        .any(|s| intersect_sphere(s.0, s.1, o, d).is_some_and(|t| t < t_max));
                    assert_eq!(set.occluded(o, d, t_max), scalar, "{n} spheres, ray {k}");
                }
            }
        }
        assert!(hits > 5000, "{hits}");
    }
}
