//! Small triangle sets without a tree: four triangles per SIMD test.
//!
//! A scene of a dozen triangles (the lecture's plates and walls) gains nothing from a BVH: a
//! CWBVH ray still pays for its node test, its stack and one scalar triangle test per hit leaf
//! triangle, about as much as testing every triangle. [`PackedTriangles`] stores the
//! triangles as structure-of-arrays groups of four and runs the watertight test
//! ([`WatertightRay`], Woop, Benthin & Wald 2013, with pbrt-v4's conservative `t` bound) on a
//! whole group at once in [`glam::Vec4`] lanes (SSE2 on x86-64, NEON on aarch64, scalar
//! elsewhere: all baseline, no run-time dispatch).
//!
//! **Bitwise the scalar test.** Every lane evaluates the operations of
//! `WatertightRay::intersect_kz` in the same order, less two that cannot change a result (see
//! `test_group`); IEEE-754 `+ − × ÷` are exact functions of their operands in any lane width
//! and nothing is fused, so a lane's `t` and barycentrics
//! are the scalar test's bits. The one branch of the scalar test that is not vectorised — an
//! edge function that is exactly `0`, recomputed in `f64` — sends that lane to the scalar test.
//! The closest hit is the smallest `t`, ties going to the lowest slot, which is what a
//! sequential loop with a shrinking `t_max` returns: results are those of the brute-force loop
//! over [`intersect_triangle`](crate::intersect_triangle) (tested in `tests/brute_force.rs`).

use glam::{BVec4A, Vec3A, Vec4};

use crate::triangle::{TriangleHit, WatertightRay, gamma};

/// Meshes with at most this many (valid) triangles are tested by [`PackedTriangles`] instead of
/// the BVH. Measured on the lecture's scene (12 triangles) and a Cornell box (32): the packed
/// test costs about a third of a CWBVH traversal there; the BVH wins from a few dozen groups.
pub const PACKED_MAX_TRIANGLES: usize = 64;

/// Four triangles as structure of arrays: `v[k][axis]` holds coordinate `axis` of vertex `k`
/// of each lane's triangle.
#[derive(Clone, Copy, Debug)]
struct Group {
    v: [[Vec4; 3]; 3],
}

/// Triangles in groups of four for the lane-parallel watertight test; the last group is
/// padded with copies of the last triangle (a copy never wins: ties go to the lower slot).
#[derive(Clone, Debug)]
pub struct PackedTriangles {
    groups: Vec<Group>,
    /// The same triangles, one per slot, for the lanes that need the scalar test.
    tris: Vec<[Vec3A; 3]>,
}

/// The lanes of one group's test: per lane `t`, the edge functions `e1`, `e2` and `1/det`,
/// `hit` (a valid hit before `t_max`) and `scalar` (an edge function was exactly 0: the lane
/// must be decided by the scalar test).
struct Lanes {
    t: Vec4,
    e1: Vec4,
    e2: Vec4,
    inv_det: Vec4,
    hit: u32,
    scalar: u32,
}

/// A [`WatertightRay`] spread over four lanes: its permuted origin, shear and scale.
struct PackedRay {
    axes: [usize; 3],
    ox: Vec4,
    oy: Vec4,
    oz: Vec4,
    shx: Vec4,
    shy: Vec4,
    sz: Vec4,
}

impl PackedRay {
    #[inline(always)]
    fn new(w: &WatertightRay) -> Self {
        let axes = AXES[w.kz];
        let o = [w.origin.x, w.origin.y, w.origin.z];
        PackedRay {
            axes,
            ox: Vec4::splat(o[axes[0]]),
            oy: Vec4::splat(o[axes[1]]),
            oz: Vec4::splat(o[axes[2]]),
            shx: Vec4::splat(w.shear_xy.x),
            shy: Vec4::splat(w.shear_xy.y),
            sz: Vec4::splat(w.scale.z),
        }
    }
}

/// Axis permutation of the watertight test for `kz`: `(x, y, z)` in ray space are the
/// world axes `AXES[kz]` (the scalar test's `yzx`, `zxy`, identity).
const AXES: [[usize; 3]; 3] = [[1, 2, 0], [2, 0, 1], [0, 1, 2]];

impl PackedTriangles {
    /// Packs `tris` (in slot order) into groups of four.
    pub fn new(tris: &[[Vec3A; 3]]) -> Self {
        let groups = tris
            .chunks(4)
            .map(|chunk| {
                let lane = |i: usize| chunk[i.min(chunk.len() - 1)];
                let coord = |k: usize, axis: usize| {
                    Vec4::new(
                        lane(0)[k][axis],
                        lane(1)[k][axis],
                        lane(2)[k][axis],
                        lane(3)[k][axis],
                    )
                };
                Group {
                    v: [0, 1, 2].map(|k| [0, 1, 2].map(|axis| coord(k, axis))),
                }
            })
            .collect();
        PackedTriangles {
            groups,
            tris: tris.to_vec(),
        }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// `true` if there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// The watertight test of `r` against the four triangles of `g`, lane by lane.
    #[inline(always)]
    fn test_group(r: &PackedRay, g: &Group, t_max: f32) -> Lanes {
        let [ax, ay, az] = r.axes;
        // `p * scale + shear_xy * p.z` of the scalar test, per vertex. Its `x · 1` and `+ 0 · z`
        // are left out: `x · 1 = x` exactly, and `+ 0 · z` can only change the sign of a zero
        // `z · s_z`, which enters `t` only through products summed into `t_scaled`, so that a
        // sign change there flips only a zero `t` (rejected either way).
        let transform = |v: &[Vec4; 3]| {
            let (px, py, pz) = (v[ax] - r.ox, v[ay] - r.oy, v[az] - r.oz);
            (px + r.shx * pz, py + r.shy * pz, pz * r.sz)
        };
        let (p0x, p0y, p0z) = transform(&g.v[0]);
        let (p1x, p1y, p1z) = transform(&g.v[1]);
        let (p2x, p2y, p2z) = transform(&g.v[2]);
        let e0 = p1x * p2y - p1y * p2x;
        let e1 = p2x * p0y - p2y * p0x;
        let e2 = p0x * p1y - p0y * p1x;
        let zero = Vec4::ZERO;
        let scalar = e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero);
        let some_neg = e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero);
        let some_pos = e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero);
        let inside = !(some_neg & some_pos);
        // Most groups miss: leave before the depth and error bound of lanes that cannot hit.
        let candidates = inside.bitmask() | scalar.bitmask();
        if candidates == 0 {
            return Lanes {
                t: zero,
                e1,
                e2,
                inv_det: zero,
                hit: 0,
                scalar: 0,
            };
        }
        let det = e0 + e1 + e2;
        let det_ok = det.abs().cmpgt(zero);
        let t_scaled = e0 * p0z + e1 * p1z + e2 * p2z;
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;
        let before = t.cmplt(Vec4::splat(t_max));

        let max_zt = p0z.abs().max(p1z.abs()).max(p2z.abs());
        let delta_z = Vec4::splat(gamma(3.0)) * max_zt;
        let max_xt = p0x.abs().max(p1x.abs()).max(p2x.abs());
        let max_yt = p0y.abs().max(p1y.abs()).max(p2y.abs());
        let delta_x = Vec4::splat(gamma(5.0)) * (max_xt + max_zt);
        let delta_y = Vec4::splat(gamma(5.0)) * (max_yt + max_zt);
        let delta_e = Vec4::splat(2.0)
            * (Vec4::splat(gamma(2.0)) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t = Vec4::splat(3.0)
            * (Vec4::splat(gamma(3.0)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e)
            * inv_det.abs();
        let beyond_error = t.cmpgt(delta_t);
        let hit: BVec4A = inside & det_ok & before & beyond_error & !scalar;
        Lanes {
            t,
            e1,
            e2,
            inv_det,
            hit: hit.bitmask(),
            scalar: scalar.bitmask(),
        }
    }

    /// The scalar watertight test of slot `slot`.
    #[inline]
    fn scalar_test(&self, w: &WatertightRay, slot: usize, t_max: f32) -> Option<TriangleHit> {
        w.intersect_dyn(&self.tris[slot], t_max)
    }

    /// Closest hit in `(0, t_max)`: `(slot, hit)` of the smallest `t`, the lowest slot among
    /// equal `t`.
    #[inline]
    pub fn closest(&self, w: &WatertightRay, t_max: f32) -> Option<(u32, TriangleHit)> {
        let mut best: Option<(u32, TriangleHit)> = None;
        let mut t_best = t_max;
        let last = self.tris.len();
        let r = PackedRay::new(w);
        for (gi, g) in self.groups.iter().enumerate() {
            let lanes = Self::test_group(&r, g, t_best);
            let mut todo = lanes.hit | lanes.scalar;
            while todo != 0 {
                let lane = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let slot = gi * 4 + lane;
                if slot >= last {
                    break;
                }
                let h = if lanes.scalar & (1 << lane) != 0 {
                    self.scalar_test(w, slot, t_best)
                } else {
                    let t = lanes.t.to_array()[lane];
                    // Strictly before the best so far: the lower slot keeps a tie.
                    (t < t_best).then(|| {
                        let inv_det = lanes.inv_det.to_array()[lane];
                        TriangleHit {
                            t,
                            b1: lanes.e1.to_array()[lane] * inv_det,
                            b2: lanes.e2.to_array()[lane] * inv_det,
                        }
                    })
                };
                if let Some(h) = h {
                    t_best = h.t;
                    best = Some((slot as u32, h));
                }
            }
        }
        best
    }

    /// `true` iff some triangle is hit in `(0, t_max)`.
    #[inline]
    pub fn occluded(&self, w: &WatertightRay, t_max: f32) -> bool {
        let last = self.tris.len();
        let r = PackedRay::new(w);
        for (gi, g) in self.groups.iter().enumerate() {
            let lanes = Self::test_group(&r, g, t_max);
            if lanes.hit != 0 {
                return true;
            }
            let mut todo = lanes.scalar;
            while todo != 0 {
                let slot = gi * 4 + todo.trailing_zeros() as usize;
                todo &= todo - 1;
                if slot < last && self.scalar_test(w, slot, t_max).is_some() {
                    return true;
                }
            }
        }
        false
    }
}
