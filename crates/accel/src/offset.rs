//! Spawning rays from surfaces without self-intersection: Wächter & Binder, "A Fast and Robust
//! Method for Avoiding Self-Intersection", *Ray Tracing Gems* (2019), chapter 6.

use glam::Vec3;

/// Below this magnitude a coordinate is offset by a fixed amount instead of in ulps
/// (`origin()` in Wächter & Binder, listing 6-1).
const ORIGIN: f32 = 1.0 / 32.0;
/// Fixed offset scale used near the origin (`float_scale()`).
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// Offset in ulps per unit of normal component (`int_scale()`).
const INT_SCALE: f32 = 256.0;

/// Relative amount by which [`spawn_ray_to`] shortens a shadow segment: `32 ε` with
/// `ε = f32::EPSILON = 2^-23`, i.e. 64 units of the unit roundoff `u = 2^-24` (≈ 3.8e-6).
///
/// It covers the rounding of `|d|` and `d / |d|` (a few `u`) and the rounding error of the
/// watertight test's `t` (pbrt-v4 bounds it by a small multiple of `gamma(3)`-`gamma(7)`
/// relative to the vertex coordinates in ray space, ≈ `|q - p|` for a surface at the far end),
/// with a wide margin; an occluder nearer than `q` by more than `SHADOW_EPSILON |q - p|` is
/// still found.
pub const SHADOW_EPSILON: f32 = 32.0 * f32::EPSILON;

/// Offsets one coordinate by `INT_SCALE * n` ulps (or `FLOAT_SCALE * n` near zero).
#[inline(always)]
fn offset_coord(p: f32, n: f32) -> f32 {
    if p.abs() < ORIGIN {
        p + FLOAT_SCALE * n
    } else {
        // Truncation toward zero as in the paper's `int(int_scale() * n)`.
        let of_i = (INT_SCALE * n) as i32;
        let of_i = if p < 0.0 { -of_i } else { of_i };
        f32::from_bits((p.to_bits() as i32).wrapping_add(of_i) as u32)
    }
}

/// Offsets a surface point `p` off its surface, to the side of the ray direction `dir`
/// (Wächter & Binder, *Ray Tracing Gems* ch. 6, listing 6-1).
///
/// `ng` is the geometric normal (any length; it is normalised here, and flipped when
/// `ng · dir < 0` so that the offset goes to the side the ray leaves to). Each coordinate is
/// moved along `n` by an amount proportional to its own magnitude: `p_i` is reinterpreted as an
/// integer and `trunc(256 n_i)` ulps are added (toward `sign(n_i)`), so the offset scales with
/// the float spacing at `p` and so with the rounding error of a computed hit point, at any scene
/// scale. Coordinates with `|p_i| < 1/32`, where ulps become tiny, get the fixed offset
/// `n_i / 65536` instead.
///
/// The returned origin lies strictly on the `dir` side of the surface's tangent plane for any
/// `p` computed to within a few hundred ulps (e.g. from barycentrics or `o + t d`), so a ray
/// from it cannot re-hit the surface it starts on, while the offset stays small enough (about
/// `2^-15 |p|`) not to skip nearby geometry. A zero or non-finite `ng` returns `p` unchanged.
#[inline]
pub fn offset_ray_origin(p: Vec3, ng: Vec3, dir: Vec3) -> Vec3 {
    let n = ng.normalize_or_zero();
    let n = if n.dot(dir) < 0.0 { -n } else { n };
    Vec3::new(
        offset_coord(p.x, n.x),
        offset_coord(p.y, n.y),
        offset_coord(p.z, n.z),
    )
}

/// A shadow ray from the surface point `p` (geometric normal `ng_p`) toward the point `q`:
/// returns `(origin, dir, t_max)` with `dir` unit length, for
/// [`Bvh::occluded`](crate::Bvh::occluded)`(origin, dir, t_max)`.
///
/// * `origin = offset_ray_origin(p, ng_p, q - p)` (Wächter & Binder).
/// * If `q` lies on a surface with geometric normal `ng_q`, the far end is offset as well, to
///   the side facing the origin: `q' = offset_ray_origin(q, ng_q, origin - q)`; otherwise
///   `q' = q` (e.g. a point light).
/// * `dir = (q' - origin) / |q' - origin|` and `t_max = |q' - origin| (1 - SHADOW_EPSILON)`
///   (see [`SHADOW_EPSILON`]), so the segment stops just short of `q'` and the surface at `q`
///   does not occlude its own sample.
///
/// If `q'` coincides with the origin (or the inputs are not finite) the result has `t_max = 0`
/// (never occluded) and `dir` is an arbitrary unit vector.
pub fn spawn_ray_to(p: Vec3, ng_p: Vec3, q: Vec3, ng_q: Option<Vec3>) -> (Vec3, Vec3, f32) {
    let origin = offset_ray_origin(p, ng_p, q - p);
    let target = match ng_q {
        Some(n) => offset_ray_origin(q, n, origin - q),
        None => q,
    };
    let d = target - origin;
    let len = d.length();
    if !(len > 0.0 && len.is_finite()) {
        return (origin, Vec3::Z, 0.0);
    }
    (origin, d / len, len * (1.0 - SHADOW_EPSILON))
}
