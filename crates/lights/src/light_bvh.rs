//! A bounding volume hierarchy over the lights, for choosing a light with a probability that
//! depends on the shading point (Conty Estevez & Kulla 2018, "Importance Sampling of Many
//! Lights with Adaptive Tree Splitting", Proc. ACM CGIT 1(2); the bounds and the traversal of
//! pbrt-v4's `BVHLightSampler`, Pharr, Jakob & Humphreys 2023, §12.6.3).
//!
//! ## Bounds
//! Every finite light with positive [`Light::power`] gets a [`LightBounds`]: an axis-aligned
//! box holding all its emitting points, its power Φ, and an orientation cone — an axis `w`
//! and two angles θ_o (every emitting normal lies within θ_o of `w`) and θ_e (every point
//! emits only within θ_e of its normal). An interior node holds the union of its children's.
//!
//! ## Importance
//! The importance of bounds B at a shading point x with (geometric, unit) normal n is an upper
//! bound, up to the constant 1/π, of the irradiance the lights in B can deliver to x:
//!
//! `I(x, n) = Φ · cos θ' / d² · cos θ'_i`,
//!
//! with d the distance from x to the centre of B, clamped below by the radius r of B's
//! bounding sphere; θ_b the half-angle of the cone of directions from x that hits that sphere
//! (`sin θ_b = r/d`, π where x lies inside it); θ_w the angle between `w` and the direction
//! from the centre to x; `θ' = max(0, θ_w − θ_o − θ_b)`, and I = 0 if `θ' > θ_e` (no emitter in
//! B faces x; the emission cone is closed, so a spot light with a hard edge, θ_e = 0, still
//! lights the points inside its cone, where θ' = 0); θ_i the angle between n and the direction from x to the centre, and
//! `cos θ'_i = cos max(0, θ_i − θ_b)`, with I = 0 if `θ'_i ≥ π/2` (B lies entirely below x's
//! horizon). For n = 0 the last factor is 1. Unlike pbrt-v4, which takes |cos θ_i| (its
//! surfaces may transmit), the horizon is one-sided: every BSDF of veach reflects only, on the
//! side of the geometric normal that the shading context has flipped toward the viewer, so a
//! light entirely below that horizon contributes nothing and is never chosen. The bound is
//! conservative: every emitting point y of B satisfies `∠(n_y, x − y) ≤ θ_o + θ_w + θ_b`, and
//! every direction from x to B lies within θ_b of the direction to the centre, so I = 0 only
//! where no light in B can contribute.
//!
//! ## The tree
//! The build splits the lights into a binary tree by pbrt-v4's surface-area-orientation
//! heuristic, then collapses it into nodes of up to four children: a node's children are the
//! *cut* of its binary subtree — starting from its two children, the interior node of greatest
//! power in the cut (the first of equals) is replaced by its two children until the cut holds
//! four nodes or only leaves. A node stores its children's bounds in four SIMD lanes, so that
//! one pass of four-lane arithmetic gives all their importances (bit for bit the importance
//! above, lane by lane), and a descent visits half the levels of the binary tree. (Measured
//! against the binary tree on the lecture's scene with GGX plates, one thread: 8 % less
//! render time; 5120 triangle emitters: 19 %.)
//!
//! ## Sampling and pmf
//! pbrt-v4's treatment of lights at infinity is kept: the n_∞ infinite lights with positive
//! power (environment, environment map, directional) are chosen uniformly with total
//! probability `p_∞ = n_∞ / (n_∞ + 1)` (`n_∞ / n_∞ = 1` if there is no finite light), each
//! with pmf `p_∞ / n_∞`; otherwise the tree is descended from the root with the remainder
//! `1 − p_∞`. At a node with children importances I₀ … I₃ (an empty lane has I = 0) the
//! child k is chosen with probability `P_k = I_k / Σ_j I_j` (None if all are 0), by the
//! interval of [0, 1) that the uniform number falls in, and the number is remapped to [0, 1)
//! within the chosen child's interval. The probability of light l is therefore
//!
//! `P(l | x, n) = (1 − p_∞) · Π_{nodes on the root-to-leaf path of l} P_{child taken}`,
//!
//! and [`LightBvh::pmf`] evaluates exactly that product, in the same order and precision as
//! [`LightBvh::sample`] accumulates it, walking up from the light's node to the root and back
//! down: the two agree bit for bit, which the BSDF technique's MIS weight relies on. A single
//! light is the one lane of the root, chosen only where its importance is positive.
//!
//! ## Clusters
//! The root's children — the cut of the whole binary tree into at most
//! [`LightBvh::CLUSTERS`] = 4 subtrees — are the *clusters*. Every light in the tree lies in
//! exactly one cluster ([`LightBvh::cluster`]). The probability that a draw takes the root's
//! lane c is `P_c(x) = (1 − p_∞) · P_c` ([`LightBvh::cluster_masses_lobe`]); it is the sum of
//! the pmfs of c's lights plus the probability of the draws that end below c at a node whose
//! children all have importance 0, which [`LightBvh::cluster_of_draw_lobe`] assigns to c. A
//! control variate per cluster (optimal MIS) needs exactly that: a partition of the draws with
//! known masses. On four sphere emitters tessellated into 5120 triangles the four clusters are
//! the spheres.

use crate::{Light, ShadingPoint};
use glam::{BVec4A, Vec3, Vec4};
use std::f32::consts::PI;

/// The uniform number after remapping never reaches 1.
const ONE_MINUS_EPSILON: f64 = 1.0 - f64::EPSILON / 2.0;

/// Padding (radians) added to the half-angle of a merged orientation cone, so that rounding in
/// the union never makes a cone narrower than the normals it must hold.
const CONE_PADDING: f32 = 1e-4;

/// The bounds of one light or of a set of lights: box, power, orientation cone (see the
/// [module documentation](self)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightBounds {
    /// The box's lower corner.
    pub min: Vec3,
    /// The box's upper corner.
    pub max: Vec3,
    /// The total power Φ ([`Light::power`]) of the lights inside.
    pub power: f32,
    /// The axis `w` of the cone of emitting normals (unit).
    pub w: Vec3,
    /// cos θ_o: every emitting normal lies within θ_o of `w` (−1: any direction).
    pub cos_theta_o: f32,
    /// cos θ_e: every point emits only within θ_e of its normal (0: a Lambertian surface).
    pub cos_theta_e: f32,
    /// Whether the emitters emit on both sides of their normals (then `w` and `−w` are
    /// equivalent).
    pub two_sided: bool,
}

#[inline]
fn safe_sqrt(x: f32) -> f32 {
    x.max(0.0).sqrt()
}

/// `cos max(0, θ_a − θ_b)` from the sines and cosines of θ_a, θ_b ∈ [0, π].
#[inline]
fn cos_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        1.0
    } else {
        cos_a * cos_b + sin_a * sin_b
    }
}

/// `sin max(0, θ_a − θ_b)` from the sines and cosines of θ_a, θ_b ∈ [0, π].
#[inline]
fn sin_sub_clamped(sin_a: f32, cos_a: f32, sin_b: f32, cos_b: f32) -> f32 {
    if cos_a > cos_b {
        0.0
    } else {
        sin_a * cos_b - cos_a * sin_b
    }
}

impl LightBounds {
    /// The bounds of `light`: `None` for lights at infinity and lights without positive,
    /// finite power. Triangle: its vertices' box, `w` its normal, θ_o = 0, θ_e = π/2; sphere:
    /// its box, θ_o = π (normals in every direction), θ_e = π/2; point light: a degenerate box,
    /// θ_o = π, θ_e = π/2 (pbrt-v4's choice); spot light: `w` its direction, θ_o the inner
    /// angle, θ_e = outer − inner.
    pub fn of(light: &Light) -> Option<LightBounds> {
        let power = light.power();
        if !(power > 0.0 && power.is_finite()) {
            return None;
        }
        let b = match light {
            Light::Triangle(t) => {
                let v = t.vertices();
                LightBounds {
                    min: v[0].min(v[1]).min(v[2]),
                    max: v[0].max(v[1]).max(v[2]),
                    power,
                    w: t.normal(),
                    cos_theta_o: 1.0,
                    cos_theta_e: 0.0,
                    two_sided: t.two_sided(),
                }
            }
            Light::Sphere(s) => LightBounds {
                min: s.center() - Vec3::splat(s.radius()),
                max: s.center() + Vec3::splat(s.radius()),
                power,
                w: Vec3::Z,
                cos_theta_o: -1.0,
                cos_theta_e: 0.0,
                two_sided: false,
            },
            Light::Point(p) => LightBounds {
                min: p.position(),
                max: p.position(),
                power,
                w: Vec3::Z,
                cos_theta_o: -1.0,
                cos_theta_e: 0.0,
                two_sided: false,
            },
            Light::Spot(s) => {
                let (cos_inner, cos_outer) = s.cos_cone_angles();
                let theta_i = cos_inner.clamp(-1.0, 1.0).acos();
                let theta_o = cos_outer.clamp(-1.0, 1.0).acos();
                LightBounds {
                    min: s.position(),
                    max: s.position(),
                    power,
                    w: s.direction(),
                    cos_theta_o: cos_inner,
                    cos_theta_e: (theta_o - theta_i).max(0.0).cos(),
                    two_sided: false,
                }
            }
            Light::Directional(_) | Light::Environment(_) | Light::EnvironmentMap(_) => {
                return None;
            }
        };
        (b.min.is_finite() && b.max.is_finite() && b.w.is_finite()).then_some(b)
    }

    /// The centre of the box.
    #[inline]
    pub fn centroid(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// The union: the box around both, the sum of the powers, a cone holding both cones
    /// (the smallest such cone, as pbrt-v4's `Union(DirectionCone, DirectionCone)`, widened by
    /// 10⁻⁴ rad against rounding), the larger θ_e, two-sided if either is.
    pub fn union(&self, o: &LightBounds) -> LightBounds {
        let (w, cos_theta_o) = cone_union(self.w, self.cos_theta_o, o.w, o.cos_theta_o);
        LightBounds {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
            power: self.power + o.power,
            w,
            cos_theta_o,
            cos_theta_e: self.cos_theta_e.min(o.cos_theta_e),
            two_sided: self.two_sided || o.two_sided,
        }
    }

    /// The importance `I(x, n)` of the [module documentation](self) at `sp` (`sp.n` unit, or
    /// 0 for no horizon); 0 where no light in the bounds can light `sp`, finite and ≥ 0
    /// everywhere (0 for a non-finite `sp`). The same f32, bit for bit, as the sampler's nodes
    /// compute from their precomputed form.
    pub fn importance(&self, sp: &ShadingPoint) -> f32 {
        NodeBounds::new(self).importance(sp, None)
    }
}

/// A bound on how much a glossy BRDF reflects light arriving from a cone of directions, for the
/// BSDF-aware importance of [`LightBvh::sample_lobe`] (selection `bvh-bsdf`): the importance of
/// bounds B becomes `I(x, n) · F(B)` with
///
/// `F(B) = ρ̄d/π + ρ̄s / (4π αx αy cos θo) · exp(−tan²(θ_r/2) / α²)`,
///
/// ρ̄ the luminances of the Ward BRDF's albedos, α = max(αx, αy), cos θo = ωo · n_s, and θ_r =
/// max(0, ∠(r, c) − θ_b) the least angle between the mirror direction r = 2 (ωo·n_s) n_s − ωo
/// and the directions from x into B's bounding sphere (c toward its centre, θ_b its half-angle,
/// as in the importance; θ_r = 0 for x inside it). Why it bounds f·cos θi over B: reflecting ωo
/// about the half vector ĥ instead of n_s is a rotation by at most 2∠(ĥ, n_s) = 2θh, so every
/// ωi from B has `tan²θh ≥ tan²(θ_r/2)`, and Ward's exponent is `≥ tan²θh / α²`; the prefactor
/// is the specular lobe's at the mirror direction, `ρs cos θi / (4π αx αy cos²θo)` (exact at
/// the peak; the `1/((ωo·ĥ)² cos⁴θh)` of the bounded-albedo normalisation grows a little away
/// from it, so F bounds the lobe's shape, not strictly its tails at grazing angles); the
/// diffuse term is `ρd cos θi / π ≤ ρd/π`. F is floored at 10⁻⁶ of the peak, so no light that
/// the BRDF's tail could reach gets probability 0 through it (only the importance's own cone
/// and horizon tests give 0). The pmf stays computable from (x, n, the lobe): the BSDF
/// technique evaluates it with the same lobe. A BSDF-aware bound in the traversal is Conty
/// Estevez & Kulla's idea (2018, §5); this bound is veach's. (F is a bound of the maximum over
/// B; capping its glossy term by the lobe's albedo over B's solid angle, ρ̄s/Ω_B, a bound of
/// the average, measured worse on `veach-mis-tess`: image median 1.005× power against 0.589×.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlossyLobe {
    /// The mirror direction r of ωo about the shading normal (unit, world space).
    pub axis: Vec3,
    /// `max(ρ̄d/π, 10⁻⁶ · peak)`.
    pub diffuse: f32,
    /// `ρ̄s / (4π αx αy cos θo)`.
    pub peak: f32,
    /// `1/α²`, α = max(αx, αy).
    pub inv_alpha2: f32,
}

impl GlossyLobe {
    /// The lobe of a Ward BRDF (albedos `rho_d`, `rho_s`, roughnesses `alpha`) seen from `wo`
    /// (unit, world space) at a point with shading normal `ns` (unit, on `wo`'s side); `None`
    /// if `wo` is not above the shading surface, the BRDF has no specular part, or a parameter
    /// is not finite.
    pub fn ward(wo: Vec3, ns: Vec3, rho_d: Vec3, rho_s: Vec3, alpha: glam::Vec2) -> Option<Self> {
        let cos_o = wo.dot(ns);
        let ls = veach_sampling::luminance(rho_s);
        let ld = veach_sampling::luminance(rho_d).max(0.0);
        if !(cos_o > 0.0 && ls > 0.0 && alpha.min_element() > 0.0) {
            return None;
        }
        let peak = ls / (4.0 * PI * alpha.x * alpha.y * cos_o);
        let a = alpha.max_element();
        let lobe = GlossyLobe {
            axis: (2.0 * cos_o * ns - wo).normalize_or_zero(),
            diffuse: (ld / PI).max(1e-6 * peak),
            peak,
            inv_alpha2: 1.0 / (a * a),
        };
        (lobe.axis != Vec3::ZERO && peak.is_finite() && lobe.inv_alpha2.is_finite()).then_some(lobe)
    }

    /// F for the directions within θ_b (`sin_b`, `cos_b`) of the unit direction `dir`.
    #[inline]
    fn factor(&self, dir: Vec3, sin_b: f32, cos_b: f32) -> f32 {
        let cos_a = self.axis.dot(dir).clamp(-1.0, 1.0);
        let sin_a = safe_sqrt(1.0 - cos_a * cos_a);
        let c = cos_sub_clamped(sin_a, cos_a, sin_b, cos_b);
        // tan²(θ/2) = (1 − cos θ) / (1 + cos θ).
        let t2 = (1.0 - c) / (1.0 + c).max(f32::MIN_POSITIVE);
        self.diffuse + self.peak * (-t2 * self.inv_alpha2).exp()
    }
}

/// The part of [`LightBounds`] that the importance reads, with what depends only on the bounds
/// precomputed (centre, squared radius of the bounding sphere, sin θ_o): the tree's node
/// format. [`NodeBounds::importance`] is the importance of the [module documentation](self).
#[derive(Clone, Copy, Debug)]
struct NodeBounds {
    /// The box's centre.
    center: Vec3,
    /// r²: the squared half-diagonal of the box.
    r2: f32,
    /// The cone axis.
    w: Vec3,
    /// Φ.
    power: f32,
    cos_theta_o: f32,
    sin_theta_o: f32,
    cos_theta_e: f32,
    two_sided: bool,
}

impl NodeBounds {
    #[inline]
    fn new(b: &LightBounds) -> NodeBounds {
        NodeBounds {
            center: b.centroid(),
            r2: (0.5 * (b.max - b.min)).length_squared(),
            w: b.w,
            power: b.power,
            cos_theta_o: b.cos_theta_o,
            sin_theta_o: safe_sqrt(1.0 - b.cos_theta_o * b.cos_theta_o),
            cos_theta_e: b.cos_theta_e,
            two_sided: b.two_sided,
        }
    }

    /// The importance at `sp`, times the lobe's factor F where `lobe` is given.
    #[inline]
    fn importance(&self, sp: &ShadingPoint, lobe: Option<&GlossyLobe>) -> f32 {
        let to_x = sp.p - self.center;
        let d2_center = to_x.length_squared();
        let r2 = self.r2;
        let d2 = d2_center.max(r2).max(f32::MIN_POSITIVE);
        if !(d2_center < f32::INFINITY && d2 < f32::INFINITY) {
            return 0.0;
        }
        let mut importance = self.power / d2;
        if d2_center > r2 {
            // x outside the bounding sphere: the angular bounds.
            let wi = to_x / d2_center.sqrt();
            let mut cos_w = self.w.dot(wi);
            if self.two_sided {
                cos_w = cos_w.abs();
            }
            let sin_w = safe_sqrt(1.0 - cos_w * cos_w);
            let sin2_b = r2 / d2_center;
            let sin_b = sin2_b.sqrt();
            let cos_b = safe_sqrt(1.0 - sin2_b);
            let sin_o = self.sin_theta_o;
            let cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, self.cos_theta_o);
            let sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, self.cos_theta_o);
            let cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
            if cos_p < self.cos_theta_e {
                return 0.0;
            }
            importance *= cos_p;
            if sp.n != Vec3::ZERO {
                let cos_i = -sp.n.dot(wi);
                let sin_i = safe_sqrt(1.0 - cos_i * cos_i);
                let cos_pi = cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
                if cos_pi <= 0.0 {
                    return 0.0;
                }
                importance *= cos_pi;
            }
            if let Some(lobe) = lobe {
                importance *= lobe.factor(-wi, sin_b, cos_b);
            }
        } else if let Some(lobe) = lobe {
            importance *= lobe.diffuse + lobe.peak;
        }
        if importance > 0.0 {
            importance.min(f32::MAX)
        } else {
            0.0
        }
    }
}

/// Lanes per interior node: the children of one node, whose importances are computed together.
const WIDTH: usize = 4;

/// The [`NodeBounds`] of up to [`WIDTH`] children in SoA lanes, so that one pass of four-lane
/// arithmetic gives all their importances ([`Bounds4::importance`]). An empty lane has power 0
/// and so importance 0.
#[derive(Clone, Copy, Debug)]
struct Bounds4 {
    cx: Vec4,
    cy: Vec4,
    cz: Vec4,
    r2: Vec4,
    wx: Vec4,
    wy: Vec4,
    wz: Vec4,
    power: Vec4,
    cos_theta_o: Vec4,
    sin_theta_o: Vec4,
    cos_theta_e: Vec4,
    two_sided: BVec4A,
}

/// Square roots of four lanes (correctly rounded, as `f32::sqrt`).
#[inline(always)]
fn sqrt4(v: Vec4) -> Vec4 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe { std::arch::x86_64::_mm_sqrt_ps(v.into()).into() }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        v.sqrt()
    }
}

#[inline(always)]
fn safe_sqrt4(v: Vec4) -> Vec4 {
    sqrt4(v.max(Vec4::ZERO))
}

/// [`cos_sub_clamped`] per lane.
#[inline(always)]
fn cos_sub_clamped4(sin_a: Vec4, cos_a: Vec4, sin_b: Vec4, cos_b: Vec4) -> Vec4 {
    Vec4::select(cos_a.cmpgt(cos_b), Vec4::ONE, cos_a * cos_b + sin_a * sin_b)
}

/// [`sin_sub_clamped`] per lane.
#[inline(always)]
fn sin_sub_clamped4(sin_a: Vec4, cos_a: Vec4, sin_b: Vec4, cos_b: Vec4) -> Vec4 {
    Vec4::select(
        cos_a.cmpgt(cos_b),
        Vec4::ZERO,
        sin_a * cos_b - cos_a * sin_b,
    )
}

impl Bounds4 {
    /// The lanes of `children` (at most [`WIDTH`]); the rest empty.
    fn new(children: &[NodeBounds]) -> Bounds4 {
        debug_assert!(!children.is_empty() && children.len() <= WIDTH);
        let lane = |f: &dyn Fn(&NodeBounds) -> f32, empty: f32| {
            let mut a = [empty; WIDTH];
            for (x, c) in a.iter_mut().zip(children) {
                *x = f(c);
            }
            Vec4::from_array(a)
        };
        let mut two_sided = [false; WIDTH];
        for (x, c) in two_sided.iter_mut().zip(children) {
            *x = c.two_sided;
        }
        Bounds4 {
            cx: lane(&|c| c.center.x, 0.0),
            cy: lane(&|c| c.center.y, 0.0),
            cz: lane(&|c| c.center.z, 0.0),
            r2: lane(&|c| c.r2, 0.0),
            wx: lane(&|c| c.w.x, 0.0),
            wy: lane(&|c| c.w.y, 0.0),
            wz: lane(&|c| c.w.z, 1.0),
            power: lane(&|c| c.power, 0.0),
            cos_theta_o: lane(&|c| c.cos_theta_o, 1.0),
            sin_theta_o: lane(&|c| c.sin_theta_o, 0.0),
            cos_theta_e: lane(&|c| c.cos_theta_e, 0.0),
            two_sided: BVec4A::from_array(two_sided),
        }
    }

    /// [`NodeBounds::importance`] of every lane, bit for bit: the same operations in the same
    /// order, each branch a lane mask (an empty lane gives 0).
    #[inline]
    fn importance(&self, sp: &ShadingPoint, lobe: Option<&GlossyLobe>) -> Vec4 {
        let tx = Vec4::splat(sp.p.x) - self.cx;
        let ty = Vec4::splat(sp.p.y) - self.cy;
        let tz = Vec4::splat(sp.p.z) - self.cz;
        let d2_center = tx * tx + ty * ty + tz * tz;
        let r2 = self.r2;
        let d2 = d2_center.max(r2).max(Vec4::splat(f32::MIN_POSITIVE));
        let finite = d2_center.cmplt(Vec4::INFINITY) & d2.cmplt(Vec4::INFINITY);
        let importance = self.power / d2;
        let outside = d2_center.cmpgt(r2);
        // The angular bounds, for the lanes where x lies outside the bounding sphere.
        let d = sqrt4(d2_center);
        let (wix, wiy, wiz) = (tx / d, ty / d, tz / d);
        let mut cos_w = self.wx * wix + self.wy * wiy + self.wz * wiz;
        cos_w = Vec4::select(self.two_sided, cos_w.abs(), cos_w);
        let sin_w = safe_sqrt4(Vec4::ONE - cos_w * cos_w);
        let sin2_b = r2 / d2_center;
        let sin_b = sqrt4(sin2_b);
        let cos_b = safe_sqrt4(Vec4::ONE - sin2_b);
        let (sin_o, cos_o) = (self.sin_theta_o, self.cos_theta_o);
        let cos_x = cos_sub_clamped4(sin_w, cos_w, sin_o, cos_o);
        let sin_x = sin_sub_clamped4(sin_w, cos_w, sin_o, cos_o);
        let cos_p = cos_sub_clamped4(sin_x, cos_x, sin_b, cos_b);
        let mut zero = outside & cos_p.cmplt(self.cos_theta_e);
        let mut angular = importance * cos_p;
        if sp.n != Vec3::ZERO {
            let n = sp.n;
            let cos_i = -(Vec4::splat(n.x) * wix + Vec4::splat(n.y) * wiy + Vec4::splat(n.z) * wiz);
            let sin_i = safe_sqrt4(Vec4::ONE - cos_i * cos_i);
            let cos_pi = cos_sub_clamped4(sin_i, cos_i, sin_b, cos_b);
            zero |= outside & cos_pi.cmple(Vec4::ZERO);
            angular *= cos_pi;
        }
        let inside = match lobe {
            Some(lobe) => {
                // GlossyLobe::factor(−wi, sin_b, cos_b).
                let a = lobe.axis;
                let cos_a =
                    (Vec4::splat(a.x) * -wix + Vec4::splat(a.y) * -wiy + Vec4::splat(a.z) * -wiz)
                        .max(Vec4::NEG_ONE)
                        .min(Vec4::ONE);
                let sin_a = safe_sqrt4(Vec4::ONE - cos_a * cos_a);
                let c = cos_sub_clamped4(sin_a, cos_a, sin_b, cos_b);
                let t2 = (Vec4::ONE - c) / (Vec4::ONE + c).max(Vec4::splat(f32::MIN_POSITIVE));
                let e = (-t2 * lobe.inv_alpha2).to_array().map(f32::exp);
                angular *= Vec4::splat(lobe.diffuse) + lobe.peak * Vec4::from_array(e);
                importance * (lobe.diffuse + lobe.peak)
            }
            None => importance,
        };
        let value = Vec4::select(outside, angular, inside);
        let value = Vec4::select(zero | !finite, Vec4::ZERO, value);
        Vec4::select(value.cmpgt(Vec4::ZERO), value.min(Vec4::MAX), Vec4::ZERO)
    }
}

/// The smallest cone holding the cones (a, cos θ_a) and (b, cos θ_b), widened by
/// [`CONE_PADDING`]; pbrt-v4 `Union(DirectionCone, DirectionCone)`.
fn cone_union(a: Vec3, cos_a: f32, b: Vec3, cos_b: f32) -> (Vec3, f32) {
    let theta_a = cos_a.clamp(-1.0, 1.0).acos();
    let theta_b = cos_b.clamp(-1.0, 1.0).acos();
    let theta_d = a.dot(b).clamp(-1.0, 1.0).acos();
    if (theta_d + theta_b).min(PI) <= theta_a {
        return (a, cos_a);
    }
    if (theta_d + theta_a).min(PI) <= theta_b {
        return (b, cos_b);
    }
    let theta_o = 0.5 * (theta_a + theta_d + theta_b) + CONE_PADDING;
    if theta_o >= PI {
        return (Vec3::Z, -1.0);
    }
    let theta_r = theta_o - theta_a;
    let k = a.cross(b);
    if k.length_squared() == 0.0 {
        return (Vec3::Z, -1.0);
    }
    let k = k.normalize();
    // Rodrigues' rotation of a about k (k ⟂ a) by θ_r.
    let w = (a * theta_r.cos() + k.cross(a) * theta_r.sin()).normalize_or_zero();
    if w == Vec3::ZERO {
        return (Vec3::Z, -1.0);
    }
    (w, theta_o.cos())
}

/// The cost of a set of lights with bounds `b` inside a node whose box has diagonal `diag`,
/// split along `axis` (pbrt-v4 `BVHLightSampler::EvaluateCost`): `Φ · M_Ω · K_r · area`, with
/// M_Ω the cone's orientation measure `2π(1 − cos θ_o) + π/2 (2 θ_w sin θ_o − cos(θ_o − 2θ_w)
/// − 2 θ_o sin θ_o + cos θ_o)`, θ_w = min(θ_o + θ_e, π), and K_r = max diag / diag[axis].
fn split_cost(b: &LightBounds, diag: Vec3, axis: usize) -> f64 {
    let theta_o = b.cos_theta_o.clamp(-1.0, 1.0).acos() as f64;
    let theta_e = b.cos_theta_e.clamp(-1.0, 1.0).acos() as f64;
    let theta_w = (theta_o + theta_e).min(std::f64::consts::PI);
    let sin_o = theta_o.sin();
    let cos_o = theta_o.cos();
    let m_omega = 2.0 * std::f64::consts::PI * (1.0 - cos_o)
        + std::f64::consts::FRAC_PI_2
            * (2.0 * theta_w * sin_o - (theta_o - 2.0 * theta_w).cos() - 2.0 * theta_o * sin_o
                + cos_o);
    let kr = diag.max_element() as f64 / diag[axis] as f64;
    let d = (b.max - b.min).as_dvec3();
    let area = 2.0 * (d.x * d.y + d.y * d.z + d.z * d.x);
    b.power as f64 * m_omega * kr * area
}

/// A node of the binary tree that the build splits first (then collapsed into [`Node`]s).
#[derive(Clone, Copy, Debug)]
struct BinaryNode {
    bounds: NodeBounds,
    /// Leaf: the light's index; interior: the index of the second child (the first is the
    /// next node).
    index: u32,
    leaf: bool,
}

/// The binary tree of the build: pbrt-v4's split of `items`, in depth-first order.
fn build_binary(items: &mut [(u32, LightBounds)], depth: u32, out: &mut Vec<BinaryNode>) -> usize {
    let index = out.len();
    if items.len() == 1 {
        let (light, bounds) = items[0];
        out.push(BinaryNode {
            bounds: NodeBounds::new(&bounds),
            index: light,
            leaf: true,
        });
        return index;
    }
    let bounds = items[1..]
        .iter()
        .fold(items[0].1, |acc, (_, b)| acc.union(b));
    let (cmin, cmax) = items.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), (_, b)| (lo.min(b.centroid()), hi.max(b.centroid())),
    );
    let mid = sah_split(items, &bounds, cmin, cmax, depth).unwrap_or_else(|| {
        // Median along the widest centroid extent (also for coincident centroids).
        let axis = (cmax - cmin).max_position();
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| {
            a.1.centroid()[axis].total_cmp(&b.1.centroid()[axis])
        });
        mid
    });
    out.push(BinaryNode {
        bounds: NodeBounds::new(&bounds),
        index: 0,
        leaf: false,
    });
    let (first, second) = items.split_at_mut(mid);
    build_binary(first, depth + 1, out);
    let child = build_binary(second, depth + 1, out);
    out[index].index = child as u32;
    index
}

/// The cut of the binary subtree at `node` into at most [`WIDTH`] subtrees: starting from its
/// two children (itself, if it is a leaf), the interior node of greatest power in the cut (the
/// first of equals) is replaced by its two children, in place, until the cut holds `WIDTH`
/// nodes or only leaves.
fn cut(binary: &[BinaryNode], node: usize) -> Vec<usize> {
    let b = &binary[node];
    let mut cut = if b.leaf {
        vec![node]
    } else {
        vec![node + 1, b.index as usize]
    };
    while cut.len() < WIDTH {
        let power = |c: usize| binary[c].bounds.power;
        let widest = cut
            .iter()
            .enumerate()
            .filter(|(_, c)| !binary[**c].leaf)
            .max_by(|(i, a), (j, b)| power(**a).total_cmp(&power(**b)).then(j.cmp(i)));
        let Some((k, &c)) = widest else { break };
        cut[k] = c + 1;
        cut.insert(k + 1, binary[c].index as usize);
    }
    cut
}

/// An interior node of the tree: up to [`WIDTH`] children, lights or nodes.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Bounds4,
    /// Per lane: the light's index (a light lane) or the child node's.
    child: [u32; WIDTH],
    /// Bit k set: lane k is a light.
    lights: u8,
    /// The node that holds this one (`u32::MAX` for the root), and in which lane.
    parent: u32,
    lane: u8,
}

/// Where a descent of the tree ends.
enum Walk {
    /// At a light, with its pmf.
    Light(usize, f32),
    /// In lane k of the root: cluster k (a descent asked to stop there).
    Cluster(usize),
    /// Nowhere: a node whose children all have importance 0.
    Dead,
}

/// Where a light is found by the sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Place {
    /// Never chosen (zero power, or not boundable).
    None,
    /// The `k`-th infinite light.
    Infinite,
    /// Lane `lane` of tree node `node`.
    Tree { node: u32, lane: u8 },
}

/// The deepest a tree can be: the binary build splits by the heuristic down to
/// [`MAX_SAH_DEPTH`] and then at the median (at most 32 more levels for `u32` lights), and
/// collapsing it never adds a level.
const MAX_DEPTH: usize = MAX_SAH_DEPTH as usize + 33;

/// The child probabilities of the light-BVH nodes visited at one shading point (and lobe), so
/// that the estimators' several walks there — the light sample's descent, the pmfs of the lights
/// that BSDF rays reach, a control variate's group masses — compute each node once. Holds the
/// first [`NodeMemo::CAPACITY`] nodes visited (the top of the tree, which every walk shares);
/// the values are bit for bit what the walks would compute. It remembers the (point, normal,
/// lobe) it was filled at, and a walk at any other starts it over: a memo shared too widely
/// costs recomputation, never a value of another point or lobe.
#[derive(Clone, Copy, Debug)]
pub struct NodeMemo {
    len: usize,
    key: Option<(Vec3, Vec3, Option<GlossyLobe>)>,
    nodes: [u32; NodeMemo::CAPACITY],
    /// The nodes' child probabilities (`None`: every child of importance 0).
    values: [Option<[f32; WIDTH]>; NodeMemo::CAPACITY],
}

impl Default for NodeMemo {
    fn default() -> Self {
        NodeMemo {
            len: 0,
            key: None,
            nodes: [u32::MAX; NodeMemo::CAPACITY],
            values: [None; NodeMemo::CAPACITY],
        }
    }
}

impl NodeMemo {
    /// How many nodes it remembers.
    pub const CAPACITY: usize = 8;

    /// Starts a walk at `sp` with `lobe`: forgets everything if the memo was filled elsewhere.
    #[inline]
    fn bind(&mut self, sp: &ShadingPoint, lobe: Option<&GlossyLobe>) {
        let key = Some((sp.p, sp.n, lobe.copied()));
        if self.key != key {
            self.key = key;
            self.len = 0;
        }
    }

    #[inline]
    fn get(&self, node: usize) -> Option<Option<[f32; WIDTH]>> {
        let k = self.nodes[..self.len]
            .iter()
            .position(|&n| n as usize == node)?;
        Some(self.values[k])
    }

    #[inline]
    fn put(&mut self, node: usize, value: Option<[f32; WIDTH]>) {
        if self.len < Self::CAPACITY {
            self.nodes[self.len] = node as u32;
            self.values[self.len] = value;
            self.len += 1;
        }
    }
}

/// The light BVH of the [module documentation](self): the lights' bounds in a tree of up to four
/// children per node, one light per leaf lane, and the lights at infinity beside it.
#[derive(Clone, Debug)]
pub struct LightBvh {
    nodes: Vec<Node>,
    infinite: Vec<u32>,
    place: Vec<Place>,
    /// Per light, its cluster: the root lane above it (`u8::MAX`: none, for lights at infinity
    /// and lights never chosen).
    light_cluster: Vec<u8>,
    /// p_∞, and 1 − p_∞, in f32 as every pmf is built from them.
    p_infinite: f32,
    p_tree: f32,
}

/// Buckets per axis of the split search (pbrt-v4 uses 12).
const BUCKETS: usize = 12;
/// Deeper than this, nodes are split at the median.
const MAX_SAH_DEPTH: u32 = 64;

/// The choice among a node's children with probabilities `p` (not all 0) for the uniform
/// `u` ∈ [0, 1): the lane k whose interval `[Σ_{j<k} p_j, Σ_{j≤k} p_j)` (in f64) holds `u` —
/// the last lane of positive probability takes what rounding leaves above the sum — and `u`
/// remapped to [0, 1) within it.
#[inline]
fn choose(p: &[f32; WIDTH], u: f64) -> (usize, f64) {
    let last = p.iter().rposition(|&x| x > 0.0).unwrap_or(0);
    let mut lo = 0.0f64;
    for (k, &pk) in p.iter().enumerate().take(last) {
        let pk = pk as f64;
        if pk > 0.0 {
            let hi = lo + pk;
            if u < hi {
                return (k, ((u - lo) / pk).clamp(0.0, ONE_MINUS_EPSILON));
            }
            lo = hi;
        }
    }
    (
        last,
        ((u - lo) / p[last] as f64).clamp(0.0, ONE_MINUS_EPSILON),
    )
}

/// Partitions `items` at the cheapest bucket boundary and returns the split point, or
/// `None` where no boundary leaves both sides non-empty (or below [`MAX_SAH_DEPTH`]).
fn sah_split(
    items: &mut [(u32, LightBounds)],
    bounds: &LightBounds,
    cmin: Vec3,
    cmax: Vec3,
    depth: u32,
) -> Option<usize> {
    if depth >= MAX_SAH_DEPTH {
        return None;
    }
    let diag = (bounds.max - bounds.min).max(Vec3::splat(f32::MIN_POSITIVE));
    let extent = cmax - cmin;
    let bucket_of = |c: Vec3, axis: usize| -> usize {
        let t = (c[axis] - cmin[axis]) / extent[axis];
        ((BUCKETS as f32 * t) as usize).min(BUCKETS - 1)
    };
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        if !(extent[axis] > 0.0) {
            continue;
        }
        let mut buckets: [Option<LightBounds>; BUCKETS] = [None; BUCKETS];
        for (_, b) in items.iter() {
            let k = bucket_of(b.centroid(), axis);
            buckets[k] = Some(match buckets[k] {
                Some(acc) => acc.union(b),
                None => *b,
            });
        }
        for split in 0..BUCKETS - 1 {
            let side = |r: std::ops::Range<usize>| {
                buckets[r]
                    .iter()
                    .flatten()
                    .fold(None, |acc: Option<LightBounds>, b| {
                        Some(acc.map_or(*b, |a| a.union(b)))
                    })
            };
            let (Some(b0), Some(b1)) = (side(0..split + 1), side(split + 1..BUCKETS)) else {
                continue;
            };
            let cost = split_cost(&b0, diag, axis) + split_cost(&b1, diag, axis);
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, split));
            }
        }
    }
    let (_, axis, split) = best?;
    // Stable, deterministic partition: bucket ≤ split first.
    let (mut lo, hi): (Vec<_>, Vec<_>) = items
        .iter()
        .partition(|(_, b)| bucket_of(b.centroid(), axis) <= split);
    let mid = lo.len();
    if mid == 0 || mid == items.len() {
        return None;
    }
    lo.extend(hi);
    items.copy_from_slice(&lo);
    Some(mid)
}

impl LightBvh {
    /// The hierarchy over `lights`; `None` if no light has positive, finite power. Lights at
    /// infinity (directional, environment) go beside the tree; every other light with bounds
    /// ([`LightBounds::of`]) into it: a binary tree split by pbrt-v4's
    /// surface-area-orientation heuristic over 12 buckets per axis, collapsed into nodes of up
    /// to four children (each node's children are the [cut](self#the-tree) of its binary
    /// subtree).
    pub fn new(lights: &[Light]) -> Option<LightBvh> {
        let mut place = vec![Place::None; lights.len()];
        let mut infinite = Vec::new();
        let mut items = Vec::new();
        for (i, l) in lights.iter().enumerate() {
            let p = l.power();
            if !(p > 0.0 && p.is_finite()) {
                continue;
            }
            if l.is_infinite() {
                infinite.push(i as u32);
                place[i] = Place::Infinite;
            } else if let Some(b) = LightBounds::of(l) {
                items.push((i as u32, b));
            }
        }
        if infinite.is_empty() && items.is_empty() {
            return None;
        }
        let tree = usize::from(!items.is_empty());
        let p_infinite = infinite.len() as f32 / (infinite.len() + tree) as f32;
        let mut bvh = LightBvh {
            nodes: Vec::with_capacity(items.len() / 2 + 1),
            infinite,
            place,
            light_cluster: Vec::new(),
            p_infinite,
            p_tree: 1.0 - p_infinite,
        };
        if !items.is_empty() {
            let mut binary = Vec::with_capacity(2 * items.len());
            build_binary(&mut items, 0, &mut binary);
            bvh.collapse(&binary, 0, u32::MAX, 0);
        }
        bvh.light_cluster = (0..bvh.place.len())
            .map(|i| match bvh.place[i] {
                Place::Tree { node, lane } => {
                    let (mut node, mut lane) = (node, lane);
                    while node != 0 {
                        let n = &bvh.nodes[node as usize];
                        (node, lane) = (n.parent, n.lane);
                    }
                    lane
                }
                _ => u8::MAX,
            })
            .collect();
        Some(bvh)
    }

    /// Appends the node of the binary subtree at `node` (held in lane `lane` of `parent`) and,
    /// depth first, the nodes below it; returns its index.
    fn collapse(&mut self, binary: &[BinaryNode], node: usize, parent: u32, lane: u8) -> u32 {
        let index = self.nodes.len() as u32;
        let lanes = cut(binary, node);
        let bounds: Vec<NodeBounds> = lanes.iter().map(|&c| binary[c].bounds).collect();
        self.nodes.push(Node {
            bounds: Bounds4::new(&bounds),
            child: [u32::MAX; WIDTH],
            lights: 0,
            parent,
            lane,
        });
        for (k, &c) in lanes.iter().enumerate() {
            let child = if binary[c].leaf {
                let light = binary[c].index;
                self.nodes[index as usize].lights |= 1 << k;
                self.place[light as usize] = Place::Tree {
                    node: index,
                    lane: k as u8,
                };
                light
            } else {
                self.collapse(binary, c, index, k as u8)
            };
            self.nodes[index as usize].child[k] = child;
        }
        index
    }

    /// How many clusters the top of the tree is cut into, at most: the root's lanes.
    pub const CLUSTERS: usize = WIDTH;

    /// The number of [clusters](self#clusters) (0 without a tree: only lights at infinity).
    pub fn cluster_count(&self) -> usize {
        self.nodes.first().map_or(0, |root| {
            root.child.iter().filter(|&&c| c != u32::MAX).count()
        })
    }

    /// The [cluster](self#clusters) of light `index`; `None` for a light at infinity, a light
    /// never chosen, and out of range.
    pub fn cluster(&self, index: usize) -> Option<usize> {
        match self.light_cluster.get(index) {
            Some(&k) if k != u8::MAX => Some(k as usize),
            _ => None,
        }
    }

    /// The number of lights the sampler was built over (including those never chosen).
    pub fn light_count(&self) -> usize {
        self.place.len()
    }

    /// The number of tree nodes (each of up to four children).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// [`LightBvh::child_probabilities`] through `memo`: computed once per node at one (shading
    /// point, lobe), bit for bit the same. `searching` starts true for each root-to-leaf walk:
    /// walks go down from the root and the memo forgets nothing, so once a walk reaches a node
    /// the memo lacks, it holds none of that node's descendants either, and the rest of the walk
    /// only adds to it.
    #[inline(always)]
    fn child_probabilities_memo(
        &self,
        node: usize,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        memo: Option<&mut NodeMemo>,
        searching: &mut bool,
    ) -> Option<[f32; WIDTH]> {
        let Some(memo) = memo else {
            return self.child_probabilities(node, sp, lobe);
        };
        if *searching {
            if let Some(known) = memo.get(node) {
                return known;
            }
            *searching = false;
        }
        let p = self.child_probabilities(node, sp, lobe);
        memo.put(node, p);
        p
    }

    /// The probabilities `P_k = I_k / Σ_j I_j` of the children of node `node` at `sp` (None if
    /// every importance is 0; an empty lane has P = 0), the sum and the quotients in f64.
    #[inline]
    fn child_probabilities(
        &self,
        node: usize,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
    ) -> Option<[f32; WIDTH]> {
        let i = self.nodes[node].bounds.importance(sp, lobe).to_array();
        let sum = ((i[0] as f64 + i[1] as f64) + i[2] as f64) + i[3] as f64;
        if !(sum > 0.0) {
            return None;
        }
        Some(i.map(|x| (x as f64 / sum) as f32))
    }

    /// Chooses a light for the shading point `sp` from one uniform `u` ∈ [0, 1) (clamped):
    /// `(index, P(index | sp))`. `None` for a NaN `u`, or where no light can light `sp` (every
    /// importance on the way is 0: all emitters face away or lie below the horizon).
    pub fn sample(&self, sp: &ShadingPoint, u: f32) -> Option<(usize, f32)> {
        self.sample_lobe(sp, None, u)
    }

    /// [`LightBvh::sample`] with every importance multiplied by the factor F of `lobe`
    /// ([`GlossyLobe`]; `None`: the plain importance, bit for bit what `sample` does).
    pub fn sample_lobe(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
    ) -> Option<(usize, f32)> {
        self.sample_lobe_in(sp, lobe, u, None)
    }

    /// [`LightBvh::sample_lobe`] with the child probabilities of the nodes it visits taken from
    /// (and left in) `memo` (a memo of another point or lobe starts over).
    pub fn sample_lobe_memo(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
        memo: &mut NodeMemo,
    ) -> Option<(usize, f32)> {
        self.sample_lobe_in(sp, lobe, u, Some(memo))
    }

    #[inline]
    fn sample_lobe_in(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
        memo: Option<&mut NodeMemo>,
    ) -> Option<(usize, f32)> {
        match self.descend(sp, lobe, u, memo, false) {
            Walk::Light(index, pmf) => Some((index, pmf)),
            Walk::Cluster(_) | Walk::Dead => None,
        }
    }

    /// The [cluster](self#clusters) that the draw of `u` at `sp` with `lobe` falls in: the root
    /// lane it takes — the cluster of the light [`LightBvh::sample_lobe`] returns, or, for a draw
    /// that returns no light, of the node where children all of importance 0 stopped it. `None`
    /// for a light at infinity, a draw stopped at the root, and a NaN `u`. The child
    /// probabilities come from (and stay in) `memo` (a memo of another point or lobe starts
    /// over).
    pub fn cluster_of_draw_lobe(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
        memo: &mut NodeMemo,
    ) -> Option<usize> {
        match self.descend(sp, lobe, u, Some(memo), true) {
            Walk::Cluster(k) => Some(k),
            Walk::Light(..) | Walk::Dead => None,
        }
    }

    /// The descent of the [module documentation](self) for `u`; with `to_cluster`, it stops
    /// after the root's choice.
    #[inline(always)]
    fn descend(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
        mut memo: Option<&mut NodeMemo>,
        to_cluster: bool,
    ) -> Walk {
        if u.is_nan() {
            return Walk::Dead;
        }
        let mut u = (u as f64).clamp(0.0, ONE_MINUS_EPSILON);
        let p_inf = self.p_infinite as f64;
        if u < p_inf {
            let n = self.infinite.len();
            let k = ((u / p_inf * n as f64) as usize).min(n - 1);
            return Walk::Light(self.infinite[k] as usize, self.p_infinite / n as f32);
        }
        if self.nodes.is_empty() {
            return Walk::Dead;
        }
        u = ((u - p_inf) / (1.0 - p_inf)).min(ONE_MINUS_EPSILON);
        if let Some(memo) = memo.as_deref_mut() {
            memo.bind(sp, lobe);
        }
        let mut pmf = self.p_tree;
        let mut node = 0;
        let mut searching = true;
        loop {
            let memo = memo.as_deref_mut();
            let Some(p) = self.child_probabilities_memo(node, sp, lobe, memo, &mut searching)
            else {
                return Walk::Dead;
            };
            let (k, remapped) = choose(&p, u);
            if to_cluster && node == 0 {
                return Walk::Cluster(k);
            }
            u = remapped;
            pmf *= p[k];
            let n = &self.nodes[node];
            if n.lights & (1 << k) != 0 {
                return Walk::Light(n.child[k] as usize, pmf);
            }
            node = n.child[k] as usize;
        }
    }

    /// The probability `P(index | sp)` that [`LightBvh::sample`] returns `index` at `sp` (the
    /// product of the [module documentation](self)), bit for bit the pmf `sample` returns with
    /// it; 0 for a light that is never chosen there, and out of range.
    pub fn pmf(&self, sp: &ShadingPoint, index: usize) -> f32 {
        self.pmf_lobe(sp, None, index)
    }

    /// The probability that [`LightBvh::sample_lobe`] returns `index` at `sp` with `lobe`, bit
    /// for bit the pmf it returns with it.
    pub fn pmf_lobe(&self, sp: &ShadingPoint, lobe: Option<&GlossyLobe>, index: usize) -> f32 {
        self.pmf_lobe_in(sp, lobe, index, None)
    }

    /// [`LightBvh::pmf_lobe`] with the child probabilities of the nodes on the way taken from
    /// (and left in) `memo` (a memo of another point or lobe starts over).
    pub fn pmf_lobe_memo(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        index: usize,
        memo: &mut NodeMemo,
    ) -> f32 {
        self.pmf_lobe_in(sp, lobe, index, Some(memo))
    }

    #[inline]
    fn pmf_lobe_in(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        index: usize,
        mut memo: Option<&mut NodeMemo>,
    ) -> f32 {
        let (node, lane) = match self.place.get(index) {
            None | Some(Place::None) => return 0.0,
            Some(Place::Infinite) => return self.p_infinite / self.infinite.len() as f32,
            Some(&Place::Tree { node, lane }) => (node, lane),
        };
        // The nodes from the light's up to the root, then walked down as the descent does.
        let mut path = [0u32; MAX_DEPTH];
        let mut depth = 0;
        let mut n = node;
        loop {
            path[depth] = n;
            depth += 1;
            if n == 0 {
                break;
            }
            n = self.nodes[n as usize].parent;
        }
        if let Some(memo) = memo.as_deref_mut() {
            memo.bind(sp, lobe);
        }
        let mut pmf = self.p_tree;
        let mut searching = true;
        for level in (0..depth).rev() {
            let node = path[level] as usize;
            let memo = memo.as_deref_mut();
            let Some(p) = self.child_probabilities_memo(node, sp, lobe, memo, &mut searching)
            else {
                return 0.0;
            };
            let k = if level == 0 {
                lane
            } else {
                self.nodes[path[level - 1] as usize].lane
            };
            pmf *= p[k as usize];
        }
        pmf
    }

    /// `out[k] = P_k(x)`, the probability that the descent at `sp` with `lobe` takes lane k of
    /// the root, i.e. falls in [cluster](self#clusters) k, for `k < out.len()` (0 beyond the
    /// last cluster). A cluster that is a single light has its light's pmf
    /// ([`LightBvh::pmf_lobe`]). The child probabilities come from (and stay in) `memo` (a memo
    /// of another point or lobe starts over).
    pub fn cluster_masses_lobe(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        out: &mut [f32],
        memo: &mut NodeMemo,
    ) {
        out.fill(0.0);
        if self.nodes.is_empty() {
            return;
        }
        memo.bind(sp, lobe);
        let mut searching = true;
        let root = self.child_probabilities_memo(0, sp, lobe, Some(memo), &mut searching);
        if let Some(p) = root {
            for (mass, &p) in out.iter_mut().zip(&p).take(self.cluster_count()) {
                *mass = self.p_tree * p;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use veach_sampling::Pcg32;

    /// Random bounds: boxes of every size (points too), cones from a direction to the whole
    /// sphere, θ_e from 0 to π/2, one- and two-sided.
    fn random_bounds(r: &mut Pcg32) -> NodeBounds {
        let c = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 8.0 - 4.0;
        let h = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32())
            * [0.0, 0.05, 1.0, 3.0][(r.next_u32() % 4) as usize];
        let w = Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 2.0 - 1.0;
        let cos_theta_o =
            [1.0, 0.9, 0.0, -1.0, 2.0 * r.next_f32() - 1.0][(r.next_u32() % 5) as usize];
        NodeBounds::new(&LightBounds {
            min: c - h,
            max: c + h,
            power: 0.1 + 10.0 * r.next_f32(),
            w: w.normalize_or(Vec3::Z),
            cos_theta_o,
            cos_theta_e: [0.0, 0.5, r.next_f32()][(r.next_u32() % 3) as usize],
            two_sided: r.next_u32().is_multiple_of(3),
        })
    }

    /// Four-lane importances are the scalar importance, bit for bit, lane by lane: at random
    /// points (inside and outside the bounds' spheres, on a bounds' centre) with random normals
    /// and none, with and without a glossy lobe; empty lanes are 0; a non-finite point gives 0.
    #[test]
    fn four_lane_importance_is_the_scalar_importance_bit_for_bit() {
        let mut r = Pcg32::new(7, 11);
        let mut positive = 0;
        for case in 0..20_000 {
            let len = 1 + case % WIDTH;
            let bounds: Vec<NodeBounds> = (0..len).map(|_| random_bounds(&mut r)).collect();
            let b4 = Bounds4::new(&bounds);
            let p = if case % 7 == 0 {
                bounds[0].center
            } else {
                Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 12.0 - 6.0
            };
            let n = if case % 5 == 0 {
                Vec3::ZERO
            } else {
                (Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 2.0 - 1.0)
                    .normalize_or(Vec3::Z)
            };
            let sp = ShadingPoint { p, n };
            let wo = (Vec3::new(r.next_f32(), r.next_f32(), r.next_f32()) * 2.0 - 1.0 + n)
                .normalize_or(Vec3::Z);
            let ward = GlossyLobe::ward(
                wo,
                n,
                Vec3::splat(0.3),
                Vec3::splat(0.6),
                glam::Vec2::new(0.02 + r.next_f32(), 0.02 + r.next_f32()),
            );
            for lobe in [None, ward.as_ref()] {
                let lanes = b4.importance(&sp, lobe).to_array();
                for (k, lane) in lanes.iter().enumerate() {
                    let scalar = bounds.get(k).map_or(0.0, |b| b.importance(&sp, lobe));
                    assert_eq!(
                        lane.to_bits(),
                        scalar.to_bits(),
                        "case {case} lane {k}: {lane} vs {scalar}"
                    );
                    positive += usize::from(scalar > 0.0);
                }
            }
        }
        // Both outcomes occur often: the comparison is not of zeros.
        assert!(positive > 20_000, "{positive} positive importances");
        let b4 = Bounds4::new(&[random_bounds(&mut r)]);
        for p in [Vec3::NAN, Vec3::INFINITY, Vec3::new(f32::MAX, 0.0, 0.0)] {
            let sp = ShadingPoint { p, n: Vec3::Z };
            assert_eq!(b4.importance(&sp, None), Vec4::ZERO, "{p}");
        }
    }

    /// The choice among lanes: each lane's interval is its probability, zero lanes are never
    /// taken, and the remapped number stays in [0, 1).
    #[test]
    fn choose_takes_each_lane_for_its_probability() {
        let p = [0.25f32, 0.0, 0.5, 0.25];
        let n = 1 << 16;
        let mut counts = [0usize; WIDTH];
        for i in 0..n {
            let u = (i as f64 + 0.5) / n as f64;
            let (k, v) = choose(&p, u);
            assert!((0.0..1.0).contains(&v), "u {u}: remapped {v}");
            counts[k] += 1;
        }
        assert_eq!(counts, [n / 4, 0, n / 2, n / 4]);
        assert_eq!(choose(&p, ONE_MINUS_EPSILON).0, 3);
        assert_eq!(choose(&[0.0, 1.0, 0.0, 0.0], 0.0), (1, 0.0));
    }

    /// The rounding gap above the f64 sum of the probabilities goes to the last lane of positive
    /// probability, remapped to the top of its interval (never to an empty lane, never wrapped
    /// to the bottom of the lane), and the intervals are half-open: a `u` on a boundary starts
    /// the next lane of positive probability, remapped to 0.
    #[test]
    fn choose_gives_the_rounding_gap_to_the_last_positive_lane_and_boundaries_to_the_next() {
        let below_half = f32::from_bits(0.5f32.to_bits() - 1);
        let p = [0.5, below_half, 0.0, 0.0];
        assert!(
            0.5 + below_half as f64 <= ONE_MINUS_EPSILON,
            "no rounding gap to test"
        );
        assert_eq!(choose(&p, ONE_MINUS_EPSILON), (1, ONE_MINUS_EPSILON));
        let p = [0.25, 0.0, 0.5, 0.25];
        assert_eq!(choose(&p, 0.25), (2, 0.0));
        assert_eq!(choose(&p, 0.75), (3, 0.0));
    }
}
