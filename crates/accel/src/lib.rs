//! # veach-accel
//!
//! Ray/triangle queries for veach: a compressed 8-wide BVH (CWBVH, Ylitie, Karras & Laine,
//! "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG 2017) built by
//! [`obvhs`] with PLOC (Meister & Bittner, "Parallel Locally-Ordered Clustering for Bounding
//! Volume Hierarchy Construction", TVCG 2018) and parallel reinsertion, traversed on the CPU.
//!
//! * [`Bvh`]: build over a triangle soup, closest hit ([`Bvh::intersect`]) and shadow queries
//!   ([`Bvh::occluded`], stopping at the first hit).
//! * [`intersect_triangle`] / [`WatertightRay`]: the watertight ray/triangle test of Woop,
//!   Benthin & Wald (JCGT 2013) used for every triangle candidate, with pbrt-v4's conservative
//!   `t` bound.
//! * [`intersect_sphere`]: ray–sphere, for analytic spheres beside the triangles.
//! * [`offset_ray_origin`] / [`spawn_ray_to`]: self-intersection-free ray origins (Wächter &
//!   Binder, *Ray Tracing Gems* ch. 6).
//!
//! Robustness: degenerate or non-finite triangles are dropped at build time and never hit; the
//! node test is conservative, including an allowance for the triangle test's own rounding (see
//! [`bvh`]), so the BVH returns what a brute-force loop over [`intersect_triangle`] returns, up
//! to the choice between exactly tied hits; rays through shared edges and vertices never slip
//! through a closed mesh.

pub mod bvh;
mod hugepage;
pub mod offset;
pub mod packed;
pub mod sphere;
pub mod triangle;

use glam::Vec3;

pub use bvh::Bvh;
/// Build parameters of obvhs, for [`Bvh::build_with_params`].
pub use obvhs::BvhBuildParams;
pub use offset::{SHADOW_EPSILON, offset_ray_origin, spawn_ray_to};
pub use sphere::{Spheres, intersect_sphere};
pub use triangle::{TriangleHit, WatertightRay, intersect_triangle, triangle_normal};

/// A ray `x(t) = origin + t dir` for `t` in the open interval `(0, t_max)`.
///
/// `dir` need not be normalised: `t` is measured in units of `|dir|` (the renderer passes unit
/// directions, so `t` is then a distance). The lower end is `0` in exact arithmetic; hits are
/// accepted only if `t` exceeds its own conservative rounding-error bound (pbrt-v4 section
/// 6.8.7), so a ray never reports a hit at or behind its origin. Offset origins that leave a
/// surface with [`offset_ray_origin`] rather than relying on a `t_min` epsilon.
/// A ray with a non-finite origin or a zero / non-finite direction hits nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin `o`.
    pub origin: Vec3,
    /// Direction `d` (any non-zero length).
    pub dir: Vec3,
    /// Exclusive upper end of the parametric range; `f32::INFINITY` for an unbounded ray.
    pub t_max: f32,
}

impl Ray {
    /// A ray over `(0, t_max)`.
    #[inline]
    pub fn new(origin: Vec3, dir: Vec3, t_max: f32) -> Self {
        Self { origin, dir, t_max }
    }

    /// An unbounded ray, `t_max = f32::INFINITY`.
    #[inline]
    pub fn infinite(origin: Vec3, dir: Vec3) -> Self {
        Self::new(origin, dir, f32::INFINITY)
    }

    /// The point `origin + t dir`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// The closest hit of a ray, as returned by [`Bvh::intersect`].
///
/// `prim` indexes the triangle slice given to [`Bvh::build`]; with that triangle
/// `[v0, v1, v2]` the hit point is `(1 - b1 - b2) v0 + b1 v1 + b2 v2` (see [`Hit::point`]),
/// which equals `origin + t dir` up to rounding and is the more accurate of the two.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit, `0 < t < ray.t_max`.
    pub t: f32,
    /// Index of the hit triangle in the caller's slice.
    pub prim: u32,
    /// Barycentric weight of `v1`.
    pub b1: f32,
    /// Barycentric weight of `v2`.
    pub b2: f32,
}

impl Hit {
    /// The hit point from the barycentrics, `(1 - b1 - b2) v0 + b1 v1 + b2 v2`, given the hit
    /// triangle `tri = triangles[hit.prim]`.
    #[inline]
    pub fn point(&self, tri: &[Vec3; 3]) -> Vec3 {
        (1.0 - self.b1 - self.b2) * tri[0] + self.b1 * tri[1] + self.b2 * tri[2]
    }
}
