//! The isotropic Trowbridge-Reitz (GGX) microfacet distribution: D, Smith Λ / G1 / G2, and
//! visible-normal sampling.

use crate::{above, both_above, finite_or_zero_f32, positive};
use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// The isotropic Trowbridge-Reitz distribution of microfacet normals (Trowbridge & Reitz 1975;
/// "GGX" of Walter et al. 2007, "Microfacet Models for Refraction through Rough Surfaces"),
/// with roughness α, in the local frame (z = macro-normal). All directions are unit vectors.
///
/// * `D(ĥ) = α² / (π ((n·ĥ)² (α² − 1) + 1)²)`, evaluated as
///   `α² / (π (ĥx² + ĥy² + α² ĥz²)²)` (no cancellation near ĥ = n);
/// * `Λ(ω) = (√(1 + α² tan²θ) − 1)/2`, `G1(ω) = 1/(1 + Λ(ω))`, and the height-correlated
///   masking-shadowing `G2(ωo, ωi) = 1/(1 + Λ(ωo) + Λ(ωi))` (Heitz 2014, "Understanding the
///   Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2));
/// * visible normals `D_ωo(ĥ) = G1(ωo) max(0, ωo·ĥ) D(ĥ) / (ωo·n)` (Heitz 2018, "Sampling the
///   GGX Distribution of Visible Normals", JCGT 7(4)), sampled by the spherical-cap method of
///   Dupuy & Benyoub 2023 ("Sampling Visible GGX Normals with Spherical Caps", HPG).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrowbridgeReitz {
    alpha: f32,
}

impl TrowbridgeReitz {
    /// The smallest α accepted: α⁴ = 10⁻¹⁶ is still a normal `f32` and D ≤ 1/(π α²) ≈ 3.2·10⁷.
    pub const MIN_ALPHA: f32 = 1e-4;

    /// The distribution of roughness α, clamped to [[`TrowbridgeReitz::MIN_ALPHA`], 1]
    /// (NaN → 1).
    #[inline]
    pub fn new(alpha: f32) -> Self {
        TrowbridgeReitz {
            alpha: crate::clamp_or(alpha, Self::MIN_ALPHA, 1.0, 1.0),
        }
    }

    /// The (clamped) roughness α.
    #[inline]
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// The normal distribution D(ĥ) (a density of microfacet area over solid angle, normalised
    /// so that ∫ D(ĥ) (n·ĥ) dĥ = 1); 0 for ĥ below the surface.
    #[inline]
    pub fn d(&self, h: Vec3) -> f32 {
        if !above(h) {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        let t = h.x * h.x + h.y * h.y + a2 * h.z * h.z;
        finite_or_zero_f32(a2 * FRAC_1_PI / (t * t))
    }

    /// `√(cos²θ + α² sin²θ)` for a direction ω with z = cos θ: the quantity shared by Λ, G1 and
    /// the visibility term.
    #[inline]
    fn root(&self, w: Vec3) -> f32 {
        let a2 = self.alpha * self.alpha;
        (w.z * w.z + a2 * (w.x * w.x + w.y * w.y)).sqrt()
    }

    /// Smith's Λ(ω) = (√(1 + α² tan²θ) − 1)/2, evaluated as `α² sin²θ / (2 cos θ (root + cos θ))`
    /// (no cancellation for small α tan θ); infinite for ω on or below the horizon.
    #[inline]
    pub fn lambda(&self, w: Vec3) -> f32 {
        if !above(w) {
            return f32::INFINITY;
        }
        let a2 = self.alpha * self.alpha;
        a2 * (w.x * w.x + w.y * w.y) / (2.0 * w.z * (self.root(w) + w.z))
    }

    /// The masking function G1(ω) = 1/(1 + Λ(ω)) = 2 cos θ / (cos θ + root); 0 below the
    /// horizon.
    #[inline]
    pub fn g1(&self, w: Vec3) -> f32 {
        if !above(w) {
            return 0.0;
        }
        finite_or_zero_f32(2.0 * w.z / (w.z + self.root(w)))
    }

    /// The height-correlated masking-shadowing function G2 = 1/(1 + Λ(ωo) + Λ(ωi)).
    #[inline]
    pub fn g2(&self, wo: Vec3, wi: Vec3) -> f32 {
        if !both_above(wo, wi) {
            return 0.0;
        }
        finite_or_zero_f32(1.0 / (1.0 + self.lambda(wo) + self.lambda(wi)))
    }

    /// The visibility term `V = G2 / (4 cos θo cos θi)`, in glTF 2.0's form
    /// `0.5 / (cos θi √(cos²θo + α² sin²θo) + cos θo √(cos²θi + α² sin²θi))`, which is symmetric
    /// in its arguments and stays finite down to tiny cosines.
    #[inline]
    pub fn visibility(&self, wo: Vec3, wi: Vec3) -> f32 {
        if !both_above(wo, wi) {
            return 0.0;
        }
        finite_or_zero_f32(0.5 / (wi.z * self.root(wo) + wo.z * self.root(wi)))
    }

    /// Draws a visible normal ĥ from `D_ωo` (Dupuy & Benyoub 2023): ωo is stretched to the
    /// configuration α = 1, a point `c` is drawn uniformly on the spherical cap
    /// `z ∈ [−ωo_std.z, 1]`, and `c + ωo_std` is unstretched and normalised. `None` only in
    /// the measure-zero case where that sum vanishes, or if `wo` is not above the surface.
    #[inline]
    pub fn sample_visible(&self, wo: Vec3, u: Vec2) -> Option<Vec3> {
        if !above(wo) {
            return None;
        }
        let wo_std = Vec3::new(self.alpha * wo.x, self.alpha * wo.y, wo.z).normalize_or_zero();
        if wo_std == Vec3::ZERO {
            return None;
        }
        let phi = 2.0 * PI * u.x;
        // z uniform in [−wo_std.z, 1]; u.y = 0 gives z = 1.
        let z = (1.0 - u.y) * (1.0 + wo_std.z) - wo_std.z;
        let sin_t = ((1.0 - z) * (1.0 + z)).max(0.0).sqrt();
        let (sp, cp) = phi.sin_cos();
        let h_std = Vec3::new(sin_t * cp, sin_t * sp, z) + wo_std;
        let h = Vec3::new(self.alpha * h_std.x, self.alpha * h_std.y, h_std.z.max(0.0))
            .normalize_or_zero();
        if h.z > 0.0 { Some(h) } else { None }
    }

    /// The visible-normal density `D_ωo(ĥ) = G1(ωo) max(0, ωo·ĥ) D(ĥ) / cos θo` (solid angle).
    #[inline]
    pub fn pdf_visible(&self, wo: Vec3, h: Vec3) -> f32 {
        if !above(wo) {
            return 0.0;
        }
        let wo_h = wo.dot(h).max(0.0);
        finite_or_zero_f32(self.g1_over_cos(wo) * wo_h * self.d(h))
    }

    /// The density of `ωi = reflect(ωo, ĥ)` for ĥ drawn by [`TrowbridgeReitz::sample_visible`]:
    /// `D_ωo(ĥ) / (4 ωo·ĥ) = G1(ωo) D(ĥ) / (4 cos θo)`, with ĥ = normalize(ωo + ωi); 0 unless
    /// both directions are above the surface.
    #[inline]
    pub fn pdf_reflect(&self, wo: Vec3, wi: Vec3) -> f32 {
        if !both_above(wo, wi) {
            return 0.0;
        }
        let h = (wo + wi).normalize_or_zero();
        if !positive(wo.dot(h)) {
            return 0.0;
        }
        finite_or_zero_f32(0.25 * self.g1_over_cos(wo) * self.d(h))
    }

    /// `G1(ω) / cos θ = 2 / (cos θ + root)`, finite (≤ 2/(α sin θ)) even at grazing ω.
    #[inline]
    fn g1_over_cos(&self, w: Vec3) -> f32 {
        finite_or_zero_f32(2.0 / (w.z + self.root(w)))
    }
}
