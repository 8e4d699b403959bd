//! The CWBVH over a triangle soup and its traversal.
//!
//! **Build.** Triangles with a non-finite (or absurdly large, `|x| > 1e30`) coordinate or with
//! zero area (exact `f64` cross product is zero) are dropped. The rest go to obvhs: PLOC
//! (Meister & Bittner, "Parallel Locally-Ordered Clustering for Bounding Volume Hierarchy
//! Construction", TVCG 2018) over the triangle AABBs, parallel reinsertion (Meister & Bittner,
//! "Parallel Reinsertion for Bounding Volume Hierarchy Optimization", EG 2018), then collapse
//! to a compressed 8-wide BVH (Ylitie, Karras & Laine, HPG 2017) with at most 3 triangles per
//! leaf. The triangles are then copied once into BVH leaf order, so traversal reads them with no
//! indirection; only the final closest hit is mapped back to the caller's index.
//!
//! **Traversal** uses obvhs's [`traverse!`](obvhs::traverse) macro (its CWBVH traversal order,
//! nearest child first by ray octant) with our own node test, the watertight triangle test
//! monomorphised per permutation axis `kz`, and a software prefetch of the hit children. The
//! stack holds at most one entry per tree level: BVHs deeper than 31 levels (it happens, e.g.
//! geometry spread over many orders of magnitude) get a heap stack of the right size, because
//! obvhs's fixed 32-entry `StackStack` saturates silently and would drop subtrees.
//!
//! **Conservative node test.** A CWBVH child box is `p + q e` per axis (`p` the node origin,
//! `e = 2^k` the node's grid step, `q` in `0..=255` quantised outward). The slab distances are
//! evaluated as `t = q E + P` with `E = e / d`, `P = (p - o) / d`; when the origin is near a slab
//! plane the two terms nearly cancel, so the rounding error is absolute, of order
//! `u (|q E| + |P|)`, not relative to `t` (unlike pbrt's `(b - o) / d`, where scaling `t_max` by
//! `1 + 2 gamma(3)` suffices). Each node widens every slab by
//!
//! `delta_axis = 16 ε (255 |E_axis| + |P_axis|) + 64 ε max_axis(|p - o| + 255 e) / |d|_inf`
//!
//! (`ε = 2^-23`). The first term bounds the rounding of `q E + P` and the one-ulp outward
//! quantisation shortfall of obvhs's `floor`/`ceil` of rounded offsets. The second covers the
//! watertight test itself: its `t` carries an absolute error proportional to the triangle's
//! vertex coordinates in ray space (not to `t`), so a hit close to the origin on a large
//! triangle can come out slightly outside the exact slab interval. With it the BVH returns
//! exactly what a brute-force loop over [`intersect_triangle`](crate::intersect_triangle)
//! returns on every tested ray (residual risk: rays grazing a triangle at a tiny `det`, whose
//! `t` error the bound does not cover). Zero direction components are replaced by `±1e-30`
//! (sign kept) so `1/d` stays finite: the slabs of that axis still cull, and with scene
//! coordinates below ~1e8 no product overflows (beyond, an overflow gives NaN, which the
//! min/max order turns into "no constraint", never into a cull).
//!
//! **Small meshes** (at most [`PACKED_MAX_TRIANGLES`] valid triangles) are not traversed: the
//! unfiltered queries test every triangle, four or eight per SIMD test ([`PackedTriangles`]),
//! which is cheaper than a tree walk at that size and returns the same hits bit for bit (the
//! lowest slot wins exact ties, where the tree's first-found order may pick the other triangle
//! of a shared edge at the same `t`).
//!
//! **Filtered queries.** [`Bvh::intersect_filtered`] and [`Bvh::occluded_filtered`] run the same
//! traversal but count a triangle hit only if a [`HitFilter`] accepts it (alpha-tested
//! cut-outs): a rejected hit does not shorten the ray, so the traversal goes on to the hits
//! behind it. They are separate, monomorphised functions (the filter is a generic parameter,
//! not a trait object), so [`Bvh::intersect`] and [`Bvh::occluded`] are unchanged.
//!
//! obvhs's own `CwBvhNode::intersect_ray` is not used: it clamps `1/d` to `±1/ε` when
//! `|d| <= ε`, which can cull boxes the ray passes through, and it replaces `tmin` by a fixed
//! `1e-4`, culling boxes that end before `t = 1e-4`.

use glam::{UVec2, Vec3, Vec3A, Vec4, uvec2};
use obvhs::{
    BvhBuildParams,
    aabb::Aabb,
    bvh2::reinsertion::ReinsertionOptimizer,
    cwbvh::{
        CwBvh,
        bvh2_to_cwbvh::bvh2_to_cwbvh,
        node::{CwBvhNode, extract_byte64},
    },
    faststack::{FastStack, HeapStack, StackStack},
    ploc::PlocBuilder,
    traverse,
};

use crate::hugepage::{copy_to_huge_pages, with_capacity_on_huge_pages};
use crate::packed::{PACKED_MAX_TRIANGLES, PackedTriangles};
use crate::{Hit, Ray, TriangleHit, WatertightRay};

/// Coordinates beyond this magnitude make a triangle invalid (dropped at build).
const MAX_COORD: f32 = 1e30;
/// Direction components are clamped to at least this magnitude in the node test.
const MIN_DIR: f32 = 1e-30;
/// Relative slab widening of the node test for the slab arithmetic (see the module docs).
const NODE_SLACK: f32 = 16.0 * f32::EPSILON;
/// Allowance for the watertight test's rounding of `t`, relative to the largest vertex
/// coordinate in ray space (see the module docs).
const TRI_SLACK: f32 = 64.0 * f32::EPSILON;
/// Traversal stack size for BVHs no deeper than this (+1); deeper ones use a heap stack.
const STACK_SIZE: usize = 32;

/// A bounding volume hierarchy over a triangle soup, answering closest-hit and occlusion
/// queries with the watertight ray/triangle test.
///
/// Built once by [`Bvh::build`]; queries take `&self` and are safe to run from many threads.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// The obvhs CWBVH (its `primitive_indices` are cleared: see `prim_ids`).
    cwbvh: CwBvh,
    /// Triangles in BVH leaf order: slot `i` is the triangle obvhs calls primitive `i`.
    tris: Vec<[Vec3A; 3]>,
    /// Caller's index of the triangle in each slot of `tris`.
    prim_ids: Vec<u32>,
    /// Length of the caller's slice.
    len: usize,
    /// Bounds of the valid triangles.
    bounds: (Vec3, Vec3),
    /// Number of node levels (0 when empty).
    depth: usize,
    /// The same triangles packed for the tree-less test, when there are few of them
    /// ([`PACKED_MAX_TRIANGLES`]); the unfiltered queries then use it instead of the tree.
    packed: Option<PackedTriangles>,
}

/// Traversal state in the shape obvhs's `traverse!` macro expects, generic over the stack.
struct State<S> {
    stack: S,
    current_group: UVec2,
    primitive_group: UVec2,
    oct_inv4: u32,
    primitive_id: u32,
    hitmask: u32,
}

/// Per-ray data of the conservative node test.
struct NodeRay {
    origin: Vec3A,
    inv_dir: Vec3A,
    /// Per axis: the (clamped) direction component is negative (`-0.0` counts as negative).
    neg: [bool; 3],
    /// obvhs's octant code: for each axis with non-negative direction a bit in every byte.
    oct_inv4: u32,
    /// `TRI_SLACK / |d|_inf`: scales a node's extent seen from the origin into the triangle
    /// test's `t` error allowance.
    tri_slack: f32,
    /// The CPU has AVX2: the node test takes all eight children in one pass of eight lanes
    /// ([`NodeRay::intersect_node_avx2`], the same arithmetic per lane).
    #[cfg(target_arch = "x86_64")]
    avx2: bool,
}

impl NodeRay {
    #[inline(always)]
    fn new(origin: Vec3, dir: Vec3) -> Self {
        let d = dir.abs().max(Vec3::splat(MIN_DIR)).copysign(dir);
        let neg = [
            d.x.is_sign_negative(),
            d.y.is_sign_negative(),
            d.z.is_sign_negative(),
        ];
        let oct_inv4 = (if neg[0] { 0 } else { 0x0404_0404 })
            | (if neg[1] { 0 } else { 0x0202_0202 })
            | (if neg[2] { 0 } else { 0x0101_0101 });
        Self {
            origin: origin.into(),
            inv_dir: Vec3A::ONE / Vec3A::from(d),
            neg,
            oct_inv4,
            tri_slack: TRI_SLACK / dir.abs().max_element(),
            #[cfg(target_arch = "x86_64")]
            avx2: std::arch::is_x86_feature_detected!("avx2"),
        }
    }

    /// Conservative slab test of the 8 children of `node` against `(0, t_max]`; returns the
    /// hit mask in obvhs's encoding (internal children in the high byte by traversal priority,
    /// leaf triangles in the low 24 bits).
    #[inline(always)]
    fn intersect_node(&self, node: &CwBvhNode, t_max: f32, oct_inv4: u32) -> u32 {
        #[cfg(target_arch = "x86_64")]
        if self.avx2 {
            // SAFETY: `avx2` is set only where the CPU has AVX2.
            return unsafe { self.intersect_node_avx2(node, t_max, oct_inv4) };
        }
        self.intersect_node_4(node, t_max, oct_inv4)
    }

    /// The node's grid in this ray's slab terms: the scale `e` of a quantised coordinate and the
    /// widened offsets `p_lo`, `p_hi` (see the module docs), shared by both node tests.
    #[inline(always)]
    fn node_slabs(&self, node: &CwBvhNode) -> (Vec3A, Vec3A, Vec3A) {
        let ext = node.compute_extent();
        let e = ext * self.inv_dir;
        let po = Vec3A::from(node.p) - self.origin;
        let p = po * self.inv_dir;
        // Slab rounding (per axis) + the triangle test's own t error (shared by all axes).
        let reach = (po.abs() + ext * 255.0).max_element() * self.tri_slack;
        let slack = (e.abs() * 255.0 + p.abs()) * NODE_SLACK + Vec3A::splat(reach);
        (e, p - slack, p + slack)
    }

    /// [`NodeRay::intersect_node`] in eight AVX2 lanes: per lane exactly the four-lane test's
    /// operations (u8 → f32, one multiply and one add per slab end, the same max/min order and
    /// NaN rule, an ordered ≤), so the hit mask is the same bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn intersect_node_avx2(&self, node: &CwBvhNode, t_max: f32, oct_inv4: u32) -> u32 {
        use core::arch::x86_64::*;
        let (e, p_lo, p_hi) = self.node_slabs(node);
        let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);
        // SAFETY: AVX2 is enabled for this function; the load reads exactly the 8 bytes of one
        // array.
        let q = |v: &[u8; 8]| unsafe {
            _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(
                v.as_ptr() as *const __m128i
            )))
        };
        let slab = |lo: __m256, hi: __m256, neg: bool, e: f32, p_lo: f32, p_hi: f32| {
            let (near, far) = if neg { (hi, lo) } else { (lo, hi) };
            let e = _mm256_set1_ps(e);
            (
                _mm256_add_ps(_mm256_mul_ps(near, e), _mm256_set1_ps(p_lo)),
                _mm256_add_ps(_mm256_mul_ps(far, e), _mm256_set1_ps(p_hi)),
            )
        };
        let (tx0, tx1) = slab(
            q(&node.child_min_x),
            q(&node.child_max_x),
            self.neg[0],
            e.x,
            p_lo.x,
            p_hi.x,
        );
        let (ty0, ty1) = slab(
            q(&node.child_min_y),
            q(&node.child_max_y),
            self.neg[1],
            e.y,
            p_lo.y,
            p_hi.y,
        );
        let (tz0, tz1) = slab(
            q(&node.child_min_z),
            q(&node.child_max_z),
            self.neg[2],
            e.z,
            p_lo.z,
            p_hi.z,
        );
        // maxps/minps return the second operand where either is NaN, as glam's Vec4 max/min.
        let t0 = _mm256_max_ps(
            _mm256_max_ps(tx0, ty0),
            _mm256_max_ps(tz0, _mm256_setzero_ps()),
        );
        let t1 = _mm256_min_ps(
            _mm256_min_ps(tx1, ty1),
            _mm256_min_ps(tz1, _mm256_set1_ps(t_max)),
        );
        let mut mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32;
        let mut hit_mask = 0u32;
        while mask != 0 {
            let child = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            hit_mask |= extract_byte64(child_bits8, child) << extract_byte64(bit_index8, child);
        }
        hit_mask
    }

    /// [`NodeRay::intersect_node`] in two passes of four SSE lanes (any x86-64, and elsewhere
    /// glam's `Vec4`).
    #[inline(always)]
    fn intersect_node_4(&self, node: &CwBvhNode, t_max: f32, oct_inv4: u32) -> u32 {
        let (e, p_lo, p_hi) = self.node_slabs(node);
        let (child_bits8, bit_index8) = node.get_child_and_index_bits(oct_inv4);

        #[inline(always)]
        fn q4(v: &[u8; 8], i: usize) -> Vec4 {
            Vec4::new(
                v[4 * i] as f32,
                v[4 * i + 1] as f32,
                v[4 * i + 2] as f32,
                v[4 * i + 3] as f32,
            )
        }
        #[inline(always)]
        fn slab(lo: Vec4, hi: Vec4, neg: bool, e: f32, p_lo: f32, p_hi: f32) -> (Vec4, Vec4) {
            let (near, far) = if neg { (hi, lo) } else { (lo, hi) };
            let e = Vec4::splat(e);
            (near * e + Vec4::splat(p_lo), far * e + Vec4::splat(p_hi))
        }

        let mut hit_mask = 0u32;
        for i in 0..2 {
            let (tx0, tx1) = slab(
                q4(&node.child_min_x, i),
                q4(&node.child_max_x, i),
                self.neg[0],
                e.x,
                p_lo.x,
                p_hi.x,
            );
            let (ty0, ty1) = slab(
                q4(&node.child_min_y, i),
                q4(&node.child_max_y, i),
                self.neg[1],
                e.y,
                p_lo.y,
                p_hi.y,
            );
            let (tz0, tz1) = slab(
                q4(&node.child_min_z, i),
                q4(&node.child_max_z, i),
                self.neg[2],
                e.z,
                p_lo.z,
                p_hi.z,
            );
            // The last operand of each max/min is never NaN, so a NaN slab (only possible on
            // overflow) drops out instead of culling.
            let t0 = tx0.max(ty0).max(tz0.max(Vec4::ZERO));
            let t1 = tx1.min(ty1).min(tz1.min(Vec4::splat(t_max)));
            let mut mask = t0.cmple(t1).bitmask();
            while mask != 0 {
                let child = i * 4 + mask.trailing_zeros() as usize;
                mask &= mask - 1;
                hit_mask |= extract_byte64(child_bits8, child) << extract_byte64(bit_index8, child);
            }
        }
        hit_mask
    }
}

/// A triangle is kept iff its coordinates are finite (and not absurdly large) and its exact
/// cross product is non-zero.
fn is_valid(tri: &[Vec3; 3]) -> bool {
    if !tri
        .iter()
        .all(|v| v.is_finite() && v.abs().max_element() <= MAX_COORD)
    {
        return false;
    }
    let a = (tri[1] - tri[0]).as_dvec3();
    let b = (tri[2] - tri[0]).as_dvec3();
    a.cross(b) != glam::DVec3::ZERO
}

/// Decides whether a candidate triangle hit counts, for [`Bvh::intersect_filtered`] and
/// [`Bvh::occluded_filtered`] (e.g. an alpha test: `false` where the surface is cut out).
///
/// It is called with the caller's triangle index and the hit's barycentric weights `(b1, b2)`
/// of vertices 1 and 2, for hits inside the ray's current `(0, t_max)`, possibly in any order
/// and more than once per triangle. Implemented for every `Fn(u32, f32, f32) -> bool`.
pub trait HitFilter {
    /// `true` if the hit on triangle `prim` at barycentrics `(b1, b2)` counts.
    fn accept(&self, prim: u32, b1: f32, b2: f32) -> bool;
}

impl<F: Fn(u32, f32, f32) -> bool> HitFilter for F {
    #[inline(always)]
    fn accept(&self, prim: u32, b1: f32, b2: f32) -> bool {
        self(prim, b1, b2)
    }
}

impl Bvh {
    /// Builds the BVH with obvhs's `medium_build` preset (PLOC, search distance 14 in the upper
    /// levels, 5% reinsertion). An empty slice gives an empty BVH on which every query misses;
    /// degenerate or non-finite triangles are kept out of the BVH and never hit (see the
    /// [module docs](self)).
    pub fn build(triangles: &[[Vec3; 3]]) -> Bvh {
        Self::build_with_params(triangles, &BvhBuildParams::medium_build())
    }

    /// Builds with explicit obvhs parameters (`pre_split` is ignored: spatial splits are not
    /// used; `max_prims_per_leaf` is clamped to `1..=3` by the CWBVH encoding).
    pub fn build_with_params(triangles: &[[Vec3; 3]], params: &BvhBuildParams) -> Bvh {
        assert!(
            triangles.len() < u32::MAX as usize,
            "veach-accel: too many triangles for u32 indices"
        );
        let valid: Vec<u32> = (0..triangles.len() as u32)
            .filter(|&i| is_valid(&triangles[i as usize]))
            .collect();
        if valid.is_empty() {
            return Bvh {
                cwbvh: CwBvh::default(),
                tris: Vec::new(),
                prim_ids: Vec::new(),
                len: triangles.len(),
                bounds: (Vec3::ZERO, Vec3::ZERO),
                depth: 0,
                packed: None,
            };
        }
        let aabbs: Vec<Aabb> = valid
            .iter()
            .map(|&i| {
                let [a, b, c] = triangles[i as usize];
                Aabb::new(a.min(b).min(c).into(), a.max(b).max(c).into())
            })
            .collect();

        let mut bvh2 = PlocBuilder::with_capacity(aabbs.len()).build(
            params.ploc_search_distance,
            &aabbs,
            (0..aabbs.len() as u32).collect(),
            params.sort_precision,
            params.search_depth_threshold,
        );
        ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
        let mut cwbvh = bvh2_to_cwbvh(&bvh2, params.max_prims_per_leaf.clamp(1, 3), true, false);
        drop(bvh2);

        // Reorder once into leaf order.
        let prim_ids: Vec<u32> = cwbvh
            .primitive_indices
            .iter()
            .map(|&k| valid[k as usize])
            .collect();
        // What traversal reads at random, on huge pages where the system allows (TLB reach).
        let mut tris = with_capacity_on_huge_pages(prim_ids.len());
        tris.extend(
            prim_ids
                .iter()
                .map(|&i| triangles[i as usize].map(Vec3A::from)),
        );
        cwbvh.nodes = copy_to_huge_pages(&cwbvh.nodes);
        cwbvh.primitive_indices = Vec::new();
        let bounds = (cwbvh.total_aabb.min.into(), cwbvh.total_aabb.max.into());
        let depth = max_depth(&cwbvh);
        let packed = (tris.len() <= PACKED_MAX_TRIANGLES).then(|| PackedTriangles::new(&tris));
        Bvh {
            cwbvh,
            tris,
            prim_ids,
            len: triangles.len(),
            bounds,
            depth,
            packed,
        }
    }

    /// Number of triangles in the slice the BVH was built from (including dropped degenerate
    /// ones).
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` iff the BVH was built from an empty slice.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Number of triangles actually in the BVH (valid ones).
    pub fn valid_len(&self) -> usize {
        self.tris.len()
    }

    /// Axis-aligned bounds `(min, max)` of the valid triangles; `(0, 0)` if there are none.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// Depth (number of node levels) of the CWBVH; 0 when empty.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Closest hit of `ray` in `(0, ray.t_max)`: the smallest `t` over all triangles of
    /// [`intersect_triangle`](crate::intersect_triangle) (watertight, Woop et al. 2013), with
    /// `prim` the caller's index. Among hits with bit-identical `t` the first found in traversal
    /// order wins. `None` for a miss, an empty BVH, or an invalid ray (non-finite origin, zero
    /// or non-finite direction, `t_max` NaN or `<= 0`).
    pub fn intersect(&self, ray: &Ray) -> Option<Hit> {
        if self.tris.is_empty() || !(ray.t_max > 0.0) {
            return None;
        }
        let w = WatertightRay::new(ray.origin, ray.dir)?;
        let (slot, h) = if let Some(packed) = &self.packed {
            packed.closest(&w, ray.t_max)
        } else if self.depth < STACK_SIZE {
            let nr = NodeRay::new(ray.origin, ray.dir);
            let stack = StackStack::<UVec2, STACK_SIZE>::default();
            match w.kz {
                0 => self.closest::<0, _>(stack, &w, &nr, ray.t_max),
                1 => self.closest::<1, _>(stack, &w, &nr, ray.t_max),
                _ => self.closest::<2, _>(stack, &w, &nr, ray.t_max),
            }
        } else {
            let nr = NodeRay::new(ray.origin, ray.dir);
            let stack = HeapStack::<UVec2>::new_with_capacity(self.depth + 1);
            self.closest::<3, _>(stack, &w, &nr, ray.t_max)
        }?;
        Some(Hit {
            t: h.t,
            prim: self.prim_ids[slot as usize],
            b1: h.b1,
            b2: h.b2,
        })
    }

    /// `true` iff some triangle is hit at `t` in `(0, t_max)` along `origin + t dir`: the
    /// same predicate as `intersect(&Ray::new(origin, dir, t_max)).is_some()`, but traversal
    /// stops at the first hit found (any-hit with early exit, as obvhs's `ray_traverse_miss`).
    /// Build shadow rays with [`spawn_ray_to`](crate::spawn_ray_to). Invalid rays (as for
    /// [`Bvh::intersect`]) are never occluded.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        if self.tris.is_empty() || !(t_max > 0.0) {
            return false;
        }
        let Some(w) = WatertightRay::new(origin, dir) else {
            return false;
        };
        if let Some(packed) = &self.packed {
            return packed.occluded(&w, t_max);
        }
        let nr = NodeRay::new(origin, dir);
        if self.depth < STACK_SIZE {
            let stack = StackStack::<UVec2, STACK_SIZE>::default();
            match w.kz {
                0 => self.any::<0, _>(stack, &w, &nr, t_max),
                1 => self.any::<1, _>(stack, &w, &nr, t_max),
                _ => self.any::<2, _>(stack, &w, &nr, t_max),
            }
        } else {
            let stack = HeapStack::<UVec2>::new_with_capacity(self.depth + 1);
            self.any::<3, _>(stack, &w, &nr, t_max)
        }
    }

    /// [`Bvh::intersect`] counting only the hits that `filter` accepts: the closest hit in
    /// `(0, ray.t_max)` among accepted ones. With a filter that accepts everything it returns
    /// what [`Bvh::intersect`] returns.
    pub fn intersect_filtered<F: HitFilter>(&self, ray: &Ray, filter: &F) -> Option<Hit> {
        if self.tris.is_empty() || !(ray.t_max > 0.0) {
            return None;
        }
        let w = WatertightRay::new(ray.origin, ray.dir)?;
        let nr = NodeRay::new(ray.origin, ray.dir);
        let (slot, h) = if self.depth < STACK_SIZE {
            let stack = StackStack::<UVec2, STACK_SIZE>::default();
            match w.kz {
                0 => self.closest_filtered::<0, _, F>(stack, &w, &nr, ray.t_max, filter),
                1 => self.closest_filtered::<1, _, F>(stack, &w, &nr, ray.t_max, filter),
                _ => self.closest_filtered::<2, _, F>(stack, &w, &nr, ray.t_max, filter),
            }
        } else {
            let stack = HeapStack::<UVec2>::new_with_capacity(self.depth + 1);
            self.closest_filtered::<3, _, F>(stack, &w, &nr, ray.t_max, filter)
        }?;
        Some(Hit {
            t: h.t,
            prim: self.prim_ids[slot as usize],
            b1: h.b1,
            b2: h.b2,
        })
    }

    /// [`Bvh::occluded`] counting only the hits that `filter` accepts: `true` iff some
    /// accepted hit lies in `(0, t_max)`; stops at the first one.
    pub fn occluded_filtered<F: HitFilter>(
        &self,
        origin: Vec3,
        dir: Vec3,
        t_max: f32,
        filter: &F,
    ) -> bool {
        if self.tris.is_empty() || !(t_max > 0.0) {
            return false;
        }
        let Some(w) = WatertightRay::new(origin, dir) else {
            return false;
        };
        let nr = NodeRay::new(origin, dir);
        if self.depth < STACK_SIZE {
            let stack = StackStack::<UVec2, STACK_SIZE>::default();
            match w.kz {
                0 => self.any_filtered::<0, _, F>(stack, &w, &nr, t_max, filter),
                1 => self.any_filtered::<1, _, F>(stack, &w, &nr, t_max, filter),
                _ => self.any_filtered::<2, _, F>(stack, &w, &nr, t_max, filter),
            }
        } else {
            let stack = HeapStack::<UVec2>::new_with_capacity(self.depth + 1);
            self.any_filtered::<3, _, F>(stack, &w, &nr, t_max, filter)
        }
    }

    /// Software prefetch of what the traversal touches next: the triangles of the hit leaves
    /// and the hit internal children of `node`. Incoherent rays on large scenes are bound by
    /// memory latency; issuing these loads together overlaps their misses.
    #[inline(always)]
    fn prefetch(&self, node: &CwBvhNode, hitmask: u32, oct_inv4: u32) {
        #[cfg(all(target_arch = "x86_64", target_feature = "sse"))]
        {
            use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let mut leaves = hitmask & 0x00ff_ffff;
            while leaves != 0 {
                let slot = node.primitive_base_idx as usize + leaves.trailing_zeros() as usize;
                leaves &= leaves - 1;
                let ptr = self.tris.as_ptr().wrapping_add(slot) as *const i8;
                // SAFETY: prefetching is a hint; it never faults, whatever the address.
                unsafe {
                    _mm_prefetch::<_MM_HINT_T0>(ptr);
                    _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(size_of::<[Vec3A; 3]>() - 1));
                }
            }
            let mut inner = hitmask >> 24;
            while inner != 0 {
                let slot_index = inner.trailing_zeros() ^ (oct_inv4 & 0xff);
                inner &= inner - 1;
                let rel = (node.imask as u32 & !(u32::MAX << slot_index)).count_ones();
                let child = (node.child_base_idx + rel) as usize;
                let ptr = self.cwbvh.nodes.as_ptr().wrapping_add(child) as *const i8;
                // SAFETY: as above.
                unsafe {
                    _mm_prefetch::<_MM_HINT_T0>(ptr);
                    _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(size_of::<CwBvhNode>() - 1));
                }
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "sse")))]
        let _ = (node, hitmask, oct_inv4);
    }

    /// Triangle test for slot `slot`; `KZ == 3` means "dispatch at runtime" (deep-BVH path).
    #[inline(always)]
    fn test<const KZ: usize>(
        &self,
        w: &WatertightRay,
        slot: u32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        let tri = &self.tris[slot as usize];
        match KZ {
            0 => w.intersect_kz::<0>(tri, t_max),
            1 => w.intersect_kz::<1>(tri, t_max),
            2 => w.intersect_kz::<2>(tri, t_max),
            _ => w.intersect_dyn(tri, t_max),
        }
    }

    #[inline(always)]
    fn closest<const KZ: usize, S: FastStack<UVec2>>(
        &self,
        stack: S,
        w: &WatertightRay,
        nr: &NodeRay,
        t_max: f32,
    ) -> Option<(u32, TriangleHit)> {
        let mut state = State {
            stack,
            current_group: uvec2(0, 0x8000_0000),
            primitive_group: UVec2::ZERO,
            oct_inv4: nr.oct_inv4,
            primitive_id: 0,
            hitmask: 0,
        };
        let mut t_max = t_max;
        let mut best = None;
        let mut node: &CwBvhNode;
        traverse!(
            self.cwbvh,
            node,
            state,
            {
                let mask = nr.intersect_node(node, t_max, state.oct_inv4);
                self.prefetch(node, mask, state.oct_inv4);
                mask
            },
            {
                if let Some(h) = self.test::<KZ>(w, state.primitive_id, t_max) {
                    t_max = h.t;
                    best = Some((state.primitive_id, h));
                }
            }
        );
        best
    }

    #[inline(always)]
    fn any<const KZ: usize, S: FastStack<UVec2>>(
        &self,
        stack: S,
        w: &WatertightRay,
        nr: &NodeRay,
        t_max: f32,
    ) -> bool {
        let mut state = State {
            stack,
            current_group: uvec2(0, 0x8000_0000),
            primitive_group: UVec2::ZERO,
            oct_inv4: nr.oct_inv4,
            primitive_id: 0,
            hitmask: 0,
        };
        let mut node: &CwBvhNode;
        let mut hit = false;
        // The primitive block runs inside an inner `while` of the macro: a plain `break` would
        // only leave that loop, hence the labelled block.
        'traversal: {
            traverse!(
                self.cwbvh,
                node,
                state,
                {
                    let mask = nr.intersect_node(node, t_max, state.oct_inv4);
                    self.prefetch(node, mask, state.oct_inv4);
                    mask
                },
                {
                    if self.test::<KZ>(w, state.primitive_id, t_max).is_some() {
                        hit = true;
                        break 'traversal;
                    }
                }
            );
        }
        hit
    }

    /// [`Bvh::closest`] with a hit filter: a rejected hit neither ends nor shortens the ray.
    #[inline(always)]
    fn closest_filtered<const KZ: usize, S: FastStack<UVec2>, F: HitFilter>(
        &self,
        stack: S,
        w: &WatertightRay,
        nr: &NodeRay,
        t_max: f32,
        filter: &F,
    ) -> Option<(u32, TriangleHit)> {
        let mut state = State {
            stack,
            current_group: uvec2(0, 0x8000_0000),
            primitive_group: UVec2::ZERO,
            oct_inv4: nr.oct_inv4,
            primitive_id: 0,
            hitmask: 0,
        };
        let mut t_max = t_max;
        let mut best = None;
        let mut node: &CwBvhNode;
        traverse!(
            self.cwbvh,
            node,
            state,
            {
                let mask = nr.intersect_node(node, t_max, state.oct_inv4);
                self.prefetch(node, mask, state.oct_inv4);
                mask
            },
            {
                if let Some(h) = self.test::<KZ>(w, state.primitive_id, t_max) {
                    let prim = self.prim_ids[state.primitive_id as usize];
                    if filter.accept(prim, h.b1, h.b2) {
                        t_max = h.t;
                        best = Some((state.primitive_id, h));
                    }
                }
            }
        );
        best
    }

    /// [`Bvh::any`] with a hit filter.
    #[inline(always)]
    fn any_filtered<const KZ: usize, S: FastStack<UVec2>, F: HitFilter>(
        &self,
        stack: S,
        w: &WatertightRay,
        nr: &NodeRay,
        t_max: f32,
        filter: &F,
    ) -> bool {
        let mut state = State {
            stack,
            current_group: uvec2(0, 0x8000_0000),
            primitive_group: UVec2::ZERO,
            oct_inv4: nr.oct_inv4,
            primitive_id: 0,
            hitmask: 0,
        };
        let mut node: &CwBvhNode;
        let mut hit = false;
        'traversal: {
            traverse!(
                self.cwbvh,
                node,
                state,
                {
                    let mask = nr.intersect_node(node, t_max, state.oct_inv4);
                    self.prefetch(node, mask, state.oct_inv4);
                    mask
                },
                {
                    if let Some(h) = self.test::<KZ>(w, state.primitive_id, t_max) {
                        let prim = self.prim_ids[state.primitive_id as usize];
                        if filter.accept(prim, h.b1, h.b2) {
                            hit = true;
                            break 'traversal;
                        }
                    }
                }
            );
        }
        hit
    }
}

/// Number of node levels of a CWBVH (0 if it has no nodes).
fn max_depth(bvh: &CwBvh) -> usize {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut max = 0;
    let mut todo = vec![(0u32, 1usize)];
    while let Some((i, d)) = todo.pop() {
        max = max.max(d);
        let node = &bvh.nodes[i as usize];
        for child in 0..8 {
            if !node.is_leaf(child) {
                todo.push((node.child_node_index(child), d + 1));
            }
        }
    }
    max
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform f32 in [0, 1) from SplitMix64.
    fn uniform(state: &mut u64) -> f32 {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u32 << 24) as f32
    }

    /// The eight-lane AVX2 node test returns the four-lane test's hit mask, bit for bit, on every
    /// node of a real tree (a noisy soup and a fine grid), for rays from inside and outside it
    /// in every octant, axis-parallel directions (clamped components), t_max from 0 to
    /// infinite; and it is the one the traversal uses where the CPU has AVX2. (NaN slabs, which
    /// the two tests' operand order also treats alike, need a non-finite origin, which no query
    /// lets through to the node test.)
    #[test]
    fn eight_lane_node_test_is_the_four_lane_test_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        {
            if !std::arch::is_x86_feature_detected!("avx2") {
                eprintln!("no AVX2 on this CPU: only the four-lane node test exists here");
                return;
            }
            let mut state = 17u64;
            let mut soup = Vec::new();
            for _ in 0..3000 {
                let c = Vec3::new(
                    uniform(&mut state),
                    uniform(&mut state),
                    uniform(&mut state),
                ) * 4.0
                    - 2.0;
                let mut v = || {
                    c + Vec3::new(
                        uniform(&mut state),
                        uniform(&mut state),
                        uniform(&mut state),
                    ) * 0.2
                };
                soup.push([v(), v(), v()]);
            }
            let mut grid = Vec::new();
            for i in 0..60 {
                for j in 0..60 {
                    let p = |a: usize, b: usize| Vec3::new(a as f32 * 0.1, b as f32 * 0.1, 1.0);
                    grid.push([p(i, j), p(i + 1, j), p(i, j + 1)]);
                    grid.push([p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
                }
            }
            let (mut compared, mut hits) = (0usize, 0usize);
            for tris in [soup, grid] {
                let bvh = Bvh::build(&tris);
                assert!(bvh.packed.is_none() && bvh.cwbvh.nodes.len() > 10);
                for k in 0..4000 {
                    let o = Vec3::new(
                        uniform(&mut state),
                        uniform(&mut state),
                        uniform(&mut state),
                    ) * 8.0
                        - 4.0;
                    // Aimed near a random triangle, so that the nodes above it are hit.
                    let tri = &tris[(uniform(&mut state) * tris.len() as f32) as usize];
                    let target = (tri[0] + tri[1] + tri[2]) / 3.0
                        + Vec3::new(
                            uniform(&mut state),
                            uniform(&mut state),
                            uniform(&mut state),
                        ) * 0.02;
                    let mut d = target - o;
                    match k % 7 {
                        0 => d.x = 0.0,
                        1 => (d.y, d.z) = (-0.0, 0.0),
                        _ => {}
                    }
                    if d == Vec3::ZERO {
                        d = Vec3::Z;
                    }
                    // t_max = 0 hits exactly the boxes around the origin (t0 = t1 = 0: the
                    // test is ≤, not <).
                    let t_max = [f32::INFINITY, 1e-3, 0.0, uniform(&mut state) * 6.0][k % 4];
                    let nr = NodeRay::new(o, d);
                    assert!(nr.avx2, "the traversal must take the eight-lane test here");
                    for node in &bvh.cwbvh.nodes {
                        let four = nr.intersect_node_4(node, t_max, nr.oct_inv4);
                        // SAFETY: AVX2 was detected above.
                        let eight = unsafe { nr.intersect_node_avx2(node, t_max, nr.oct_inv4) };
                        assert_eq!(four, eight, "ray {k} o={o} d={d} t_max={t_max}");
                        compared += 1;
                        hits += usize::from(four != 0);
                    }
                }
            }
            // Both outcomes occur often: the comparison is not of empty masks.
            assert!(hits > 20_000 && hits < compared, "{hits} of {compared}");
        }
    }
}
