//! Small triangle sets without a tree: four triangles per SIMD test.
//!
//! A scene of a dozen triangles (the lecture's plates and walls) gains nothing from a BVH: a
//! CWBVH ray still pays for its node test, its stack and one scalar triangle test per hit leaf
//! triangle, about as much as testing every triangle. [`PackedTriangles`] stores the
//! triangles as structure-of-arrays groups and runs the watertight test ([`WatertightRay`],
//! Woop, Benthin & Wald 2013, with pbrt-v4's conservative `t` bound) on a whole group at once:
//! eight lanes of AVX on x86-64 CPUs that have it (detected at run time, so the binary stays
//! portable), else four lanes of [`glam::Vec4`] (SSE2 on x86-64, NEON on aarch64, scalar
//! elsewhere). Both run the same source (generic over a lane type) and give the same bits.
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
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

use crate::triangle::{TriangleHit, WatertightRay, gamma};

/// Meshes with at most this many (valid) triangles are tested by [`PackedTriangles`] instead of
/// the BVH: about where the two cost the same. Callgrind instructions of whole renders (64 × 48
/// or 80 × 60, 16 spp, AVX lanes), packed against the CWBVH: 12 triangles (the lecture's
/// scene) −19 %, 36 (the Cornell box) −12 %, 40 (five boxes on a floor) +3 %, 52 +14 %, 64 +19 %.
pub const PACKED_MAX_TRIANGLES: usize = 40;

/// A SIMD vector of `f32` lanes with the operations the watertight test needs: IEEE-754
/// element-wise arithmetic (never fused), comparisons into a [`Mask`], `abs` and `max`.
pub(crate) trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Number of lanes.
    const N: usize;
    /// The comparison mask.
    type Mask: Mask;
    /// Every lane `x`.
    fn splat(x: f32) -> Self;
    /// Lane `i` of each of the `N` values of `get(i)`.
    fn gather(get: impl Fn(usize) -> f32) -> Self;
    /// `|x|` per lane.
    fn abs(self) -> Self;
    /// Per lane the larger, as SSE's `maxps` (the second operand where one is NaN).
    fn max(self, o: Self) -> Self;
    /// `self == o` per lane (ordered).
    fn cmpeq(self, o: Self) -> Self::Mask;
    /// `self < o` per lane (ordered).
    fn cmplt(self, o: Self) -> Self::Mask;
    /// `self > o` per lane (ordered).
    fn cmpgt(self, o: Self) -> Self::Mask;
    /// Lane `i`.
    fn lane(self, i: usize) -> f32;
}

/// A lane mask of [`Lanes`].
pub(crate) trait Mask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// Bit `i` set iff lane `i` is true.
    fn bitmask(self) -> u32;
}

impl Lanes for Vec4 {
    const N: usize = 4;
    type Mask = BVec4A;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Vec4::splat(x)
    }
    #[inline(always)]
    fn gather(get: impl Fn(usize) -> f32) -> Self {
        Vec4::new(get(0), get(1), get(2), get(3))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Vec4::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Vec4::max(self, o)
    }
    #[inline(always)]
    fn cmpeq(self, o: Self) -> BVec4A {
        Vec4::cmpeq(self, o)
    }
    #[inline(always)]
    fn cmplt(self, o: Self) -> BVec4A {
        Vec4::cmplt(self, o)
    }
    #[inline(always)]
    fn cmpgt(self, o: Self) -> BVec4A {
        Vec4::cmpgt(self, o)
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f32 {
        self.to_array()[i]
    }
}

impl Mask for BVec4A {
    #[inline(always)]
    fn bitmask(self) -> u32 {
        BVec4A::bitmask(self)
    }
}

/// Eight AVX lanes (x86-64).
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::{Lanes, Mask};
    use core::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

    /// Eight `f32` lanes. Its operations may only run on a CPU with AVX: they are reached only
    /// from `#[target_feature(enable = "avx")]` functions that `PackedTriangles` calls after
    /// `is_x86_feature_detected!("avx")`.
    #[derive(Clone, Copy, Debug)]
    pub struct F8(__m256);

    /// The comparison mask of [`F8`].
    #[derive(Clone, Copy, Debug)]
    pub struct M8(__m256);

    // SAFETY (every `unsafe` block below): AVX intrinsics on register values; the CPU has AVX
    // (see `F8`).
    macro_rules! binop {
        ($t:ident, $tr:ident, $f:ident, $intr:ident) => {
            impl $tr for $t {
                type Output = $t;
                #[inline(always)]
                fn $f(self, o: $t) -> $t {
                    unsafe { $t($intr(self.0, o.0)) }
                }
            }
        };
    }
    binop!(F8, Add, add, _mm256_add_ps);
    binop!(F8, Sub, sub, _mm256_sub_ps);
    binop!(F8, Mul, mul, _mm256_mul_ps);
    binop!(F8, Div, div, _mm256_div_ps);
    binop!(M8, BitAnd, bitand, _mm256_and_ps);
    binop!(M8, BitOr, bitor, _mm256_or_ps);

    impl Not for M8 {
        type Output = M8;
        #[inline(always)]
        fn not(self) -> M8 {
            unsafe {
                M8(_mm256_xor_ps(
                    self.0,
                    _mm256_castsi256_ps(_mm256_set1_epi32(-1)),
                ))
            }
        }
    }

    impl Mask for M8 {
        #[inline(always)]
        fn bitmask(self) -> u32 {
            unsafe { _mm256_movemask_ps(self.0) as u32 }
        }
    }

    impl Lanes for F8 {
        const N: usize = 8;
        type Mask = M8;
        #[inline(always)]
        fn splat(x: f32) -> Self {
            unsafe { F8(_mm256_set1_ps(x)) }
        }
        #[inline(always)]
        fn gather(get: impl Fn(usize) -> f32) -> Self {
            let a: [f32; 8] = std::array::from_fn(get);
            unsafe { F8(_mm256_loadu_ps(a.as_ptr())) }
        }
        #[inline(always)]
        fn abs(self) -> Self {
            unsafe { F8(_mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0)) }
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            unsafe { F8(_mm256_max_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn cmpeq(self, o: Self) -> M8 {
            unsafe { M8(_mm256_cmp_ps::<_CMP_EQ_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn cmplt(self, o: Self) -> M8 {
            unsafe { M8(_mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn cmpgt(self, o: Self) -> M8 {
            unsafe { M8(_mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            let mut a = [0.0f32; 8];
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a[i]
        }
    }
}

/// `V::N` triangles as structure of arrays: `v[k][axis]` holds coordinate `axis` of vertex `k`
/// of each lane's triangle.
#[derive(Clone, Copy, Debug)]
struct Group<V> {
    v: [[V; 3]; 3],
}

/// Triangles in groups of lanes for the lane-parallel watertight test (the last group is padded
/// with copies of the last triangle; a copy never wins, ties going to the lower slot).
///
/// Cost on the lecture's scene (12 triangles, 4 spheres, 3 rays per pixel sample; callgrind
/// instructions of a whole 80 × 60, 16-spp render, independent sampler): 587 M with the CWBVH,
/// 547 M with four-lane groups, 473 M with eight-lane AVX groups (after the spheres' own
/// packing: 517 M → 473 M); the tree is used again above [`PACKED_MAX_TRIANGLES`].
#[derive(Clone, Debug)]
pub struct PackedTriangles {
    groups: Groups,
    /// The same triangles, one per slot, for the lanes that need the scalar test.
    tris: Vec<[Vec3A; 3]>,
}

/// The groups of one lane width: eight wide only where the CPU has AVX.
#[derive(Clone, Debug)]
enum Groups {
    Narrow(Vec<Group<Vec4>>),
    #[cfg(target_arch = "x86_64")]
    Wide(Vec<Group<avx::F8>>),
}

/// One group's test: per lane `t`, the edge functions `e1`, `e2` and `1/det`, `hit` (a valid
/// hit before `t_max`) and `scalar` (an edge function was exactly 0: the lane must be decided
/// by the scalar test).
struct GroupHits<V> {
    t: V,
    e1: V,
    e2: V,
    inv_det: V,
    hit: u32,
    scalar: u32,
}

/// A [`WatertightRay`] spread over lanes: its permuted origin, shear and scale.
struct PackedRay<V> {
    axes: [usize; 3],
    ox: V,
    oy: V,
    oz: V,
    shx: V,
    shy: V,
    sz: V,
}

impl<V: Lanes> PackedRay<V> {
    #[inline(always)]
    fn new(w: &WatertightRay) -> Self {
        let axes = AXES[w.kz];
        let o = [w.origin.x, w.origin.y, w.origin.z];
        PackedRay {
            axes,
            ox: V::splat(o[axes[0]]),
            oy: V::splat(o[axes[1]]),
            oz: V::splat(o[axes[2]]),
            shx: V::splat(w.shear_xy.x),
            shy: V::splat(w.shear_xy.y),
            sz: V::splat(w.scale.z),
        }
    }
}

/// Axis permutation of the watertight test for `kz`: `(x, y, z)` in ray space are the
/// world axes `AXES[kz]` (the scalar test's `yzx`, `zxy`, identity).
const AXES: [[usize; 3]; 3] = [[1, 2, 0], [2, 0, 1], [0, 1, 2]];

/// Packs `tris` into groups of `V::N` lanes.
fn pack<V: Lanes>(tris: &[[Vec3A; 3]]) -> Vec<Group<V>> {
    tris.chunks(V::N)
        .map(|chunk| {
            let coord =
                |k: usize, axis: usize| V::gather(|i| chunk[i.min(chunk.len() - 1)][k][axis]);
            Group {
                v: [0, 1, 2].map(|k| [0, 1, 2].map(|axis| coord(k, axis))),
            }
        })
        .collect()
}

/// The watertight test of `r` against the triangles of `g`, lane by lane.
#[inline(always)]
fn test_group<V: Lanes>(r: &PackedRay<V>, g: &Group<V>, t_max: f32) -> GroupHits<V> {
    let [ax, ay, az] = r.axes;
    // `p * scale + shear_xy * p.z` of the scalar test, per vertex. Its `x · 1` and `+ 0 · z`
    // are left out: `x · 1 = x` exactly, and `+ 0 · z` can only change the sign of a zero
    // `z · s_z`, which enters `t` only through products summed into `t_scaled`, so that a
    // sign change there flips only a zero `t` (rejected either way).
    // (A function, not a closure: closures are not `inline(always)`, and an out-of-line one
    // would not inherit the caller's AVX code generation.)
    #[inline(always)]
    fn transform<V: Lanes>(r: &PackedRay<V>, v: &[V; 3], [ax, ay, az]: [usize; 3]) -> (V, V, V) {
        let (px, py, pz) = (v[ax] - r.ox, v[ay] - r.oy, v[az] - r.oz);
        (px + r.shx * pz, py + r.shy * pz, pz * r.sz)
    }
    let (p0x, p0y, p0z) = transform(r, &g.v[0], [ax, ay, az]);
    let (p1x, p1y, p1z) = transform(r, &g.v[1], [ax, ay, az]);
    let (p2x, p2y, p2z) = transform(r, &g.v[2], [ax, ay, az]);
    let e0 = p1x * p2y - p1y * p2x;
    let e1 = p2x * p0y - p2y * p0x;
    let e2 = p0x * p1y - p0y * p1x;
    let zero = V::splat(0.0);
    let scalar = e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero);
    let some_neg = e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero);
    let some_pos = e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero);
    let inside = !(some_neg & some_pos);
    // Most groups miss: leave before the depth and error bound of lanes that cannot hit.
    if (inside | scalar).bitmask() == 0 {
        return GroupHits {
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
    let inv_det = V::splat(1.0) / det;
    let t = t_scaled * inv_det;
    let before = t.cmplt(V::splat(t_max));

    let max_zt = p0z.abs().max(p1z.abs()).max(p2z.abs());
    let delta_z = V::splat(gamma(3.0)) * max_zt;
    let max_xt = p0x.abs().max(p1x.abs()).max(p2x.abs());
    let max_yt = p0y.abs().max(p1y.abs()).max(p2y.abs());
    let delta_x = V::splat(gamma(5.0)) * (max_xt + max_zt);
    let delta_y = V::splat(gamma(5.0)) * (max_yt + max_zt);
    let delta_e = V::splat(2.0)
        * (V::splat(gamma(2.0)) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = e0.abs().max(e1.abs()).max(e2.abs());
    let delta_t = V::splat(3.0)
        * (V::splat(gamma(3.0)) * max_e * max_zt + delta_e * max_zt + delta_z * max_e)
        * inv_det.abs();
    let beyond_error = t.cmpgt(delta_t);
    let hit = inside & det_ok & before & beyond_error & !scalar;
    GroupHits {
        t,
        e1,
        e2,
        inv_det,
        hit: hit.bitmask(),
        scalar: scalar.bitmask(),
    }
}

impl PackedTriangles {
    /// Packs `tris` (in slot order), eight wide if the CPU has AVX.
    pub fn new(tris: &[[Vec3A; 3]]) -> Self {
        #[cfg(target_arch = "x86_64")]
        let wide = std::arch::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let wide = false;
        Self::with_width(tris, wide)
    }

    /// Packs `tris`, four wide, or eight wide if `wide` (honoured only on x86-64, and only if
    /// the CPU has AVX): for tests that compare the two.
    pub fn with_width(tris: &[[Vec3A; 3]], wide: bool) -> Self {
        #[cfg(target_arch = "x86_64")]
        let groups = if wide && std::arch::is_x86_feature_detected!("avx") {
            Groups::Wide(pack(tris))
        } else {
            Groups::Narrow(pack(tris))
        };
        #[cfg(not(target_arch = "x86_64"))]
        let groups = {
            let _ = wide;
            Groups::Narrow(pack(tris))
        };
        PackedTriangles {
            groups,
            tris: tris.to_vec(),
        }
    }

    /// Lanes per group of the test in use (4 or 8).
    pub fn width(&self) -> usize {
        match &self.groups {
            Groups::Narrow(_) => 4,
            #[cfg(target_arch = "x86_64")]
            Groups::Wide(_) => 8,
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

    /// The scalar watertight test of slot `slot`.
    #[inline]
    fn scalar_test(&self, w: &WatertightRay, slot: usize, t_max: f32) -> Option<TriangleHit> {
        w.intersect_dyn(&self.tris[slot], t_max)
    }

    /// Closest hit in `(0, t_max)`: `(slot, hit)` of the smallest `t`, the lowest slot among
    /// equal `t`.
    #[inline]
    pub fn closest(&self, w: &WatertightRay, t_max: f32) -> Option<(u32, TriangleHit)> {
        match &self.groups {
            Groups::Narrow(g) => self.closest_in(g, w, t_max),
            // SAFETY: `Wide` groups exist only if the CPU has AVX.
            #[cfg(target_arch = "x86_64")]
            Groups::Wide(g) => unsafe { self.closest_avx(g, w, t_max) },
        }
    }

    /// `true` iff some triangle is hit in `(0, t_max)`.
    #[inline]
    pub fn occluded(&self, w: &WatertightRay, t_max: f32) -> bool {
        match &self.groups {
            Groups::Narrow(g) => self.occluded_in(g, w, t_max),
            // SAFETY: `Wide` groups exist only if the CPU has AVX.
            #[cfg(target_arch = "x86_64")]
            Groups::Wide(g) => unsafe { self.occluded_avx(g, w, t_max) },
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn closest_avx(
        &self,
        groups: &[Group<avx::F8>],
        w: &WatertightRay,
        t_max: f32,
    ) -> Option<(u32, TriangleHit)> {
        self.closest_in(groups, w, t_max)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn occluded_avx(
        &self,
        groups: &[Group<avx::F8>],
        w: &WatertightRay,
        t_max: f32,
    ) -> bool {
        self.occluded_in(groups, w, t_max)
    }

    #[inline(always)]
    fn closest_in<V: Lanes>(
        &self,
        groups: &[Group<V>],
        w: &WatertightRay,
        t_max: f32,
    ) -> Option<(u32, TriangleHit)> {
        let mut best: Option<(u32, TriangleHit)> = None;
        let mut t_best = t_max;
        let last = self.tris.len();
        let r = PackedRay::<V>::new(w);
        for (gi, g) in groups.iter().enumerate() {
            let lanes = test_group(&r, g, t_best);
            let mut todo = lanes.hit | lanes.scalar;
            while todo != 0 {
                let lane = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let slot = gi * V::N + lane;
                if slot >= last {
                    break;
                }
                let h = if lanes.scalar & (1 << lane) != 0 {
                    self.scalar_test(w, slot, t_best)
                } else {
                    let t = lanes.t.lane(lane);
                    // Strictly before the best so far: the lower slot keeps a tie.
                    (t < t_best).then(|| {
                        let inv_det = lanes.inv_det.lane(lane);
                        TriangleHit {
                            t,
                            b1: lanes.e1.lane(lane) * inv_det,
                            b2: lanes.e2.lane(lane) * inv_det,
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

    #[inline(always)]
    fn occluded_in<V: Lanes>(&self, groups: &[Group<V>], w: &WatertightRay, t_max: f32) -> bool {
        let last = self.tris.len();
        let r = PackedRay::<V>::new(w);
        for (gi, g) in groups.iter().enumerate() {
            let lanes = test_group(&r, g, t_max);
            if lanes.hit != 0 {
                return true;
            }
            let mut todo = lanes.scalar;
            while todo != 0 {
                let slot = gi * V::N + todo.trailing_zeros() as usize;
                todo &= todo - 1;
                if slot < last && self.scalar_test(w, slot, t_max).is_some() {
                    return true;
                }
            }
        }
        false
    }
}
