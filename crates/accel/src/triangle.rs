//! The watertight ray/triangle test of Woop, Benthin & Wald, "Watertight Ray/Triangle
//! Intersection", JCGT 2(1), 2013, in the form pbrt-v4 uses (`Triangle::Intersect`, pbrt-v4
//! section 6.5.3), including its double-precision fallback and its conservative bound on `t`.
//!
//! The ray is mapped to a space where it starts at the origin and runs along +z:
//!
//! 1. translate the vertices by `-o`;
//! 2. permute the axes so that `z` is the axis of largest `|d|` (`kz`), `x = kz+1`, `y = kz+2`
//!    (mod 3);
//! 3. shear: `x' = x + S_x z`, `y' = y + S_y z`, `z' = S_z z`, with `S_x = -d_x/d_z`,
//!    `S_y = -d_y/d_z`, `S_z = 1/d_z`, which maps the direction to `(0, 0, 1)`.
//!
//! In that space the ray is the `+z` axis and the test is 2D: with the edge functions
//! `e_i = x'_j y'_k - y'_j x'_k` (`(i, j, k)` cyclic) the ray hits the triangle iff the three
//! `e_i` do not have strictly mixed signs and `det = e_0 + e_1 + e_2 != 0`; the barycentrics are
//! `b_i = e_i / det` and `t = (e_0 z'_0 + e_1 z'_1 + e_2 z'_2) / det`.
//!
//! **Why it is watertight.** Each transformed vertex depends only on the vertex and the ray, so
//! two triangles sharing an edge compute bit-identical transformed endpoints, and the edge
//! function of the shared edge is computed with its operands swapped, which in IEEE arithmetic
//! gives exactly the negated value: one of the two triangles always accepts the ray. When an edge
//! function rounds to exactly zero it is recomputed in `f64`, where the products of two `f32`
//! are exact, so its sign is the true sign for the transformed vertices.
//! Points exactly on an edge are accepted by both triangles (edges are closed).

use glam::{Vec3, Vec3A, Vec3Swizzles};

use crate::Ray;

/// A hit of a ray with one triangle, as returned by [`intersect_triangle`].
///
/// The hit point is `o + t d = (1 - b1 - b2) v0 + b1 v1 + b2 v2` (up to rounding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter of the hit, in units of the ray direction's length.
    pub t: f32,
    /// Barycentric weight of `v1`.
    pub b1: f32,
    /// Barycentric weight of `v2`.
    pub b2: f32,
}

/// `gamma(n) = n u / (1 - n u)` with the unit roundoff `u = 2^-24` (Higham; pbrt-v4 eq. 6.30).
#[inline(always)]
pub(crate) const fn gamma(n: f32) -> f32 {
    let u = f32::EPSILON * 0.5;
    n * u / (1.0 - n * u)
}

/// Index of the component of largest magnitude (ties resolved like pbrt-v4's
/// `MaxComponentIndex`).
#[inline(always)]
fn max_abs_axis(d: Vec3) -> usize {
    let a = d.abs();
    if a.x > a.y {
        if a.x > a.z { 0 } else { 2 }
    } else if a.y > a.z {
        1
    } else {
        2
    }
}

/// Per-ray state of the watertight test (Woop, Benthin & Wald 2013): origin, the axis
/// permutation `kz = argmax |d_i|` and the shear `(S_x, S_y, S_z)` (see the [module docs](self)).
///
/// Construction does the per-ray work once; [`WatertightRay::intersect`] then tests one triangle.
/// `intersect_triangle(ray, tri)` is `WatertightRay::new(ray.origin, ray.dir)?.intersect(tri,
/// ray.t_max)`: use this type to test many triangles against one ray.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    pub(crate) origin: Vec3A,
    /// Axis of largest `|d|`; selects the monomorphised permutation.
    pub(crate) kz: usize,
    /// `(S_x, S_y, 0)`.
    pub(crate) shear_xy: Vec3A,
    /// `(1, 1, S_z)`.
    pub(crate) scale: Vec3A,
}

/// Permutes `(x, y, z)` to `(v[kx], v[ky], v[kz])` with `kx = kz + 1`, `ky = kz + 2` (mod 3).
#[inline(always)]
fn permute<const KZ: usize>(v: Vec3A) -> Vec3A {
    match KZ {
        0 => v.yzx(),
        1 => v.zxy(),
        _ => v,
    }
}

impl WatertightRay {
    /// Precomputes the permutation and shear; `None` if the origin or direction is not finite or
    /// the direction is zero (such a ray hits nothing).
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3) -> Option<Self> {
        if !origin.is_finite() || !dir.is_finite() || dir == Vec3::ZERO {
            return None;
        }
        let kz = max_abs_axis(dir);
        let d = match kz {
            0 => permute::<0>(dir.into()),
            1 => permute::<1>(dir.into()),
            _ => permute::<2>(dir.into()),
        };
        let sz = 1.0 / d.z;
        Some(Self {
            origin: origin.into(),
            kz,
            shear_xy: Vec3A::new(-d.x * sz, -d.y * sz, 0.0),
            scale: Vec3A::new(1.0, 1.0, sz),
        })
    }

    /// Maps a vertex into the ray's space: translate, permute, shear (`z` already scaled by
    /// `S_z`).
    #[inline(always)]
    fn transform<const KZ: usize>(&self, v: Vec3A) -> Vec3A {
        let p = permute::<KZ>(v - self.origin);
        // (x + S_x z, y + S_y z, S_z z): exactly pbrt's per-component operations.
        p * self.scale + self.shear_xy * Vec3A::splat(p.z)
    }

    /// The watertight test against one triangle; a hit is reported iff
    /// `delta_t < t < t_max`, where `delta_t` is pbrt-v4's conservative rounding-error bound on
    /// `t` (so a hit can never lie behind, or at, the origin).
    ///
    /// `KZ` must equal `self.kz`.
    #[inline(always)]
    pub(crate) fn intersect_kz<const KZ: usize>(
        &self,
        tri: &[Vec3A; 3],
        t_max: f32,
    ) -> Option<TriangleHit> {
        debug_assert_eq!(KZ, self.kz);
        let p0 = self.transform::<KZ>(tri[0]);
        let p1 = self.transform::<KZ>(tri[1]);
        let p2 = self.transform::<KZ>(tri[2]);

        let mut e0 = p1.x * p2.y - p1.y * p2.x;
        let mut e1 = p2.x * p0.y - p2.y * p0.x;
        let mut e2 = p0.x * p1.y - p0.y * p1.x;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            // The products of two f32 are exact in f64; the difference is rounded once.
            let (x0, y0) = (p0.x as f64, p0.y as f64);
            let (x1, y1) = (p1.x as f64, p1.y as f64);
            let (x2, y2) = (p2.x as f64, p2.y as f64);
            e0 = (x1 * y2 - y1 * x2) as f32;
            e1 = (x2 * y0 - y2 * x0) as f32;
            e2 = (x0 * y1 - y0 * x1) as f32;
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        // Rejects det == 0 (ray in the triangle's plane or degenerate triangle) and NaN.
        if !(det.abs() > 0.0) {
            return None;
        }
        let t_scaled = e0 * p0.z + e1 * p1.z + e2 * p2.z;
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if !(t < t_max) {
            return None;
        }

        // Conservative bound on the rounding error of t (pbrt-v4 section 6.8.7).
        let max_zt = p0.z.abs().max(p1.z.abs()).max(p2.z.abs());
        let delta_z = gamma(3.0) * max_zt;
        let max_xt = p0.x.abs().max(p1.x.abs()).max(p2.x.abs());
        let max_yt = p0.y.abs().max(p1.y.abs()).max(p2.y.abs());
        let delta_x = gamma(5.0) * (max_xt + max_zt);
        let delta_y = gamma(5.0) * (max_yt + max_zt);
        let delta_e = 2.0 * (gamma(2.0) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t = 3.0
            * (gamma(3.0) * max_e * max_zt + delta_e * max_zt + delta_z * max_e)
            * inv_det.abs();
        if !(t > delta_t) {
            return None;
        }
        Some(TriangleHit {
            t,
            b1: e1 * inv_det,
            b2: e2 * inv_det,
        })
    }

    /// Runtime dispatch of [`WatertightRay::intersect_kz`] on `self.kz`.
    #[inline]
    pub(crate) fn intersect_dyn(&self, tri: &[Vec3A; 3], t_max: f32) -> Option<TriangleHit> {
        match self.kz {
            0 => self.intersect_kz::<0>(tri, t_max),
            1 => self.intersect_kz::<1>(tri, t_max),
            _ => self.intersect_kz::<2>(tri, t_max),
        }
    }

    /// The watertight test of this ray against `tri`, over `t` in `(0, t_max)`: exactly
    /// [`intersect_triangle`] (and what [`Bvh`](crate::Bvh) applies to each candidate).
    #[inline]
    pub fn intersect(&self, tri: &[Vec3; 3], t_max: f32) -> Option<TriangleHit> {
        self.intersect_dyn(&[tri[0].into(), tri[1].into(), tri[2].into()], t_max)
    }
}

/// Intersects `ray` with one triangle using the watertight test of Woop, Benthin & Wald
/// (JCGT 2013) as implemented in pbrt-v4 (see the [module docs](self) for the math).
///
/// Returns the hit iff `delta_t < t < ray.t_max`, where `delta_t` is pbrt-v4's conservative
/// bound on the rounding error of `t` (section 6.8.7), so no hit is reported at or behind the
/// origin. Edges and vertices are closed: a ray through a shared edge hits both triangles, and
/// for any ray through a point of a closed mesh at least one triangle reports a hit.
/// Degenerate (zero-area) triangles and rays with non-finite or zero direction never hit.
///
/// This is the exact function [`Bvh::intersect`](crate::Bvh::intersect) applies to each
/// candidate, so a brute-force loop over it gives bit-identical results.
pub fn intersect_triangle(ray: &Ray, tri: &[Vec3; 3]) -> Option<TriangleHit> {
    WatertightRay::new(ray.origin, ray.dir)?.intersect(tri, ray.t_max)
}

/// Unnormalised geometric normal `(v1 - v0) × (v2 - v0)` of a triangle (its length is twice the
/// area; it is zero for a degenerate triangle). The winding `v0 → v1 → v2` is counter-clockwise
/// seen from the side it points to.
#[inline]
pub fn triangle_normal(tri: &[Vec3; 3]) -> Vec3 {
    (tri[1] - tri[0]).cross(tri[2] - tri[0])
}
