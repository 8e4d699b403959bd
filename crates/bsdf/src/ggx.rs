//! The glTF 2.0 metallic-roughness BRDF, with `KHR_materials_specular`.

use crate::microfacet::TrowbridgeReitz;
use crate::{
    BsdfSample, above, both_above, clamp_color, clamp_or, finite_or_zero, luminance, positive,
    reflect,
};
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;
use veach_sampling::PdfSolidAngle;
use veach_sampling::warp::{pdf_cosine_hemisphere, sample_cosine_hemisphere};

/// The dielectric reflectance at normal incidence of glTF 2.0: ((1 − ior)/(1 + ior))² at
/// ior = 1.5.
const DIELECTRIC_F0: f32 = 0.04;

/// The smallest probability given to each non-zero lobe by the lobe selection of
/// [`GgxMetalRough::sample`].
const MIN_LOBE_PROBABILITY: f32 = 0.1;

/// The glTF 2.0 metallic-roughness BRDF, exactly as the glTF 2.0 specification defines it
/// (Appendix B, "BRDF Implementation"), with the `KHR_materials_specular` extension.
///
/// With α = roughness², `D` the Trowbridge-Reitz (GGX) distribution, `V = G2/(4 cos θo cos θi)`
/// with the height-correlated Smith `G2 = 1/(1 + Λ(ωo) + Λ(ωi))` (see [`TrowbridgeReitz`]),
/// ĥ = normalize(ωo + ωi), and Schlick's Fresnel `F(f0, f90) = f0 + (f90 − f0)(1 − |ωo·ĥ|)⁵`:
///
/// ```text
/// specular_brdf   = D(ĥ) · V(ωo, ωi)
/// metal_brdf      = F(baseColor, 1) · specular_brdf
/// fr              = F(min(0.04 · specularColor, 1), 1)                  (vector)
/// dielectric_brdf = (1 − specularFactor · max(fr)) · baseColor/π + specularFactor · fr · specular_brdf
/// f               = mix(dielectric_brdf, metal_brdf, metallic)
/// ```
///
/// `specularFactor · fr` is the Schlick Fresnel with the extension's
/// `dielectric_f0 = min(0.04 · specularColor, 1) · specularFactor` and
/// `dielectric_f90 = specularFactor`. Without the extension (specularFactor = 1,
/// specularColor = 1) the dielectric is the core spec's `fresnel_mix(ior = 1.5)`:
/// `mix(diffuse, specular, F)` with `F = Schlick(0.04)`, i.e. the diffuse term weighted by
/// `1 − F`, and `mix(dielectric, metal, metallic)` blends the two *BRDFs* (not the spec's
/// simplified "f0 = mix(0.04, baseColor, metallic)" shader form, which weights the diffuse by
/// the blended Fresnel; the two agree for metallic ∈ {0, 1}). The metallic lobe's Fresnel is
/// `F0 = baseColor`, so the blended specular Fresnel is `F(mix(0.04, baseColor, metallic))`.
/// specularFactor = 0 gives a pure Lambertian non-metal.
///
/// **Energy.** The metal lobe loses energy (single scattering, albedo ≤ 1). The dielectric,
/// as glTF defines it, does *not* conserve energy at grazing incidence for smooth surfaces:
/// the diffuse term is weighted by `1 − F(ωo·ĥ)` per direction rather than by the specular
/// lobe's directional albedo, so near ωo·n → 0 the sum of a white diffuse (≈ 0.9) and the
/// strongly Fresnel-boosted specular lobe exceeds 1 (measured for baseColor = 1: albedo 1.54 at
/// roughness 0.1 and cos θo = 0.1, 1.11 at roughness 0.5, 0.99 at roughness 1; ≤ 1.0004 at
/// normal incidence). Each of the two dielectric terms alone is bounded by 1.
///
/// ## Sampling
/// The specular lobe is sampled through visible normals ([`TrowbridgeReitz::sample_visible`],
/// Heitz 2018 / Dupuy & Benyoub 2023) and reflected: `p_s(ωi) = G1(ωo) D(ĥ) / (4 cos θo)`;
/// the diffuse lobe by the cosine-weighted hemisphere, `p_d(ωi) = cos θi/π`. The lobe is
/// chosen with probability `P_s(ωo)`, computed from the lobes' weights with the Fresnel
/// factor evaluated at `ωo·n` (Schlick at cos θo, `s5 = (1 − cos θo)⁵`):
///
/// ```text
/// w_spec = (1 − metallic) · specularFactor · lum(fr(cos θo)) + metallic · lum(F(baseColor, 1)(cos θo))
/// w_diff = (1 − metallic) · (1 − specularFactor · max(fr(cos θo))) · lum(baseColor)
/// P_s    = clamp(w_spec / (w_spec + w_diff), 0.1, 0.9)   if both lobes are non-zero,
///          1 if only the specular lobe is, 0 otherwise,
/// ```
///
/// so each non-zero lobe is sampled with probability ≥ 0.1 (the estimate ignores roughness
/// and shadowing, and at normal incidence it would give 0 to the specular lobe of a dielectric
/// with specularColor = 0, whose f90 = specularFactor is still positive).
/// [`GgxMetalRough::pdf`] is the mixture `P_s p_s + (1 − P_s) p_d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GgxMetalRough {
    base_color: Vec3,
    metallic: f32,
    roughness: f32,
    dist: TrowbridgeReitz,
    specular_factor: f32,
    specular_color: Vec3,
    /// `min(0.04 · specularColor, 1)`.
    f0_dielectric: Vec3,
}

impl GgxMetalRough {
    /// The smallest roughness accepted: α = roughness² ≥ [`TrowbridgeReitz::MIN_ALPHA`] = 10⁻⁴
    /// (an effectively mirror-like but still finite and sampleable lobe).
    pub const MIN_ROUGHNESS: f32 = 0.01;

    /// The material with glTF `baseColorFactor` (RGB, linear) `base_color`, `metallicFactor`
    /// `metallic` and `roughnessFactor` `roughness`, without `KHR_materials_specular`.
    ///
    /// Clamping: base colour channels to [0, 1] (NaN → 0), metallic to [0, 1] (NaN → 0),
    /// roughness to [[`GgxMetalRough::MIN_ROUGHNESS`], 1] (NaN → 1, the glTF default).
    pub fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        let roughness = clamp_or(roughness, Self::MIN_ROUGHNESS, 1.0, 1.0);
        GgxMetalRough {
            base_color: clamp_color(base_color, 0.0),
            metallic: clamp_or(metallic, 0.0, 1.0, 0.0),
            roughness,
            dist: TrowbridgeReitz::new(roughness * roughness),
            specular_factor: 1.0,
            specular_color: Vec3::ONE,
            f0_dielectric: Vec3::splat(DIELECTRIC_F0),
        }
    }

    /// Adds `KHR_materials_specular`: `specularFactor` (clamped to [0, 1], NaN → 1, the default)
    /// and `specularColorFactor` (channels clamped to [0, 25], beyond which
    /// `min(0.04 · specularColor, 1)` saturates; NaN → 1, the default).
    pub fn with_specular(mut self, specular_factor: f32, specular_color: Vec3) -> Self {
        self.specular_factor = clamp_or(specular_factor, 0.0, 1.0, 1.0);
        let c = |x: f32| clamp_or(x, 0.0, 1.0 / DIELECTRIC_F0, 1.0);
        self.specular_color = Vec3::new(
            c(specular_color.x),
            c(specular_color.y),
            c(specular_color.z),
        );
        self.f0_dielectric = (DIELECTRIC_F0 * self.specular_color).min(Vec3::ONE);
        self
    }

    /// The (clamped) base colour.
    #[inline]
    pub fn base_color(&self) -> Vec3 {
        self.base_color
    }

    /// The (clamped) metallic factor.
    #[inline]
    pub fn metallic(&self) -> f32 {
        self.metallic
    }

    /// The (clamped) perceptual roughness; α = roughness².
    #[inline]
    pub fn roughness(&self) -> f32 {
        self.roughness
    }

    /// The microfacet distribution (α = roughness²).
    #[inline]
    pub fn distribution(&self) -> TrowbridgeReitz {
        self.dist
    }

    /// The (clamped) `KHR_materials_specular` factor and colour.
    #[inline]
    pub fn specular(&self) -> (f32, Vec3) {
        (self.specular_factor, self.specular_color)
    }

    /// Whether the specular lobe can be non-zero: a metal, or a dielectric with a specular
    /// factor (its f90 = specularFactor > 0).
    #[inline]
    fn has_specular(&self) -> bool {
        self.metallic > 0.0 || self.specular_factor > 0.0
    }

    /// Whether the diffuse lobe can be non-zero: some dielectric part, a non-black base colour,
    /// and a diffuse weight `1 − specularFactor · max(fr)` that is positive at ωo·ĥ = 1.
    #[inline]
    fn has_diffuse(&self) -> bool {
        self.metallic < 1.0
            && luminance(self.base_color) > 0.0
            && self.specular_factor * self.f0_dielectric.max_element() < 1.0
    }

    /// The probability `P_s(ωo)` with which [`GgxMetalRough::sample`] picks the specular lobe
    /// (see the type docs).
    #[inline]
    pub fn specular_probability(&self, wo: Vec3) -> f32 {
        match (self.has_specular(), self.has_diffuse()) {
            (true, true) => {
                let s5 = schlick_weight(wo.z);
                let fr = self.f0_dielectric + (Vec3::ONE - self.f0_dielectric) * s5;
                let f_metal = self.base_color + (Vec3::ONE - self.base_color) * s5;
                let m = self.metallic;
                let w_spec =
                    (1.0 - m) * self.specular_factor * luminance(fr) + m * luminance(f_metal);
                let w_diff = (1.0 - m)
                    * (1.0 - self.specular_factor * fr.max_element())
                    * luminance(self.base_color);
                let p = w_spec / (w_spec + w_diff);
                if p.is_nan() {
                    0.5
                } else {
                    p.clamp(MIN_LOBE_PROBABILITY, 1.0 - MIN_LOBE_PROBABILITY)
                }
            }
            (true, false) => 1.0,
            (false, _) => 0.0,
        }
    }

    /// The BRDF of the type docs for both directions above the surface, else 0.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if !both_above(wo, wi) {
            return Vec3::ZERO;
        }
        let h = wo + wi;
        let len = h.length();
        if !positive(len) {
            return Vec3::ZERO;
        }
        // ωo·ĥ = ωi·ĥ = |ωo + ωi|/2 for unit vectors: symmetric, hence exactly reciprocal.
        let s5 = schlick_weight(0.5 * len);
        let dv = self.dist.d(h / len) * self.dist.visibility(wo, wi);
        let m = self.metallic;
        let fr = self.f0_dielectric + (Vec3::ONE - self.f0_dielectric) * s5;
        let sf = self.specular_factor;
        let dielectric = (1.0 - sf * fr.max_element()) * FRAC_1_PI * self.base_color + sf * dv * fr;
        let metal = dv * (self.base_color + (Vec3::ONE - self.base_color) * s5);
        finite_or_zero((1.0 - m) * dielectric + m * metal)
    }

    /// `uc < P_s(ωo)` picks the specular lobe (a visible normal reflected), else the diffuse one
    /// (cosine-weighted); the returned pdf is the mixture [`GgxMetalRough::pdf`].
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<BsdfSample> {
        if !above(wo) {
            return None;
        }
        let ps = self.specular_probability(wo);
        let wi = if uc < ps {
            let h = self.dist.sample_visible(wo, u)?;
            reflect(wo, h).normalize_or_zero()
        } else {
            sample_cosine_hemisphere(u)
        };
        if !above(wi) {
            return None;
        }
        BsdfSample::new(wi, self.eval(wo, wi), self.mixture_pdf(wo, wi, ps))
    }

    /// The mixture density `P_s(ωo) · G1(ωo) D(ĥ)/(4 cos θo) + (1 − P_s(ωo)) · cos θi/π`
    /// (0 unless both directions are above the surface).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> PdfSolidAngle {
        if !both_above(wo, wi) {
            return PdfSolidAngle::ZERO;
        }
        self.mixture_pdf(wo, wi, self.specular_probability(wo))
    }

    /// The mixture density for both directions above the surface and `ps = P_s(ωo)`.
    #[inline]
    fn mixture_pdf(&self, wo: Vec3, wi: Vec3, ps: f32) -> PdfSolidAngle {
        let diffuse = pdf_cosine_hemisphere(wi.z) * (1.0 - ps);
        if ps > 0.0 {
            diffuse + PdfSolidAngle(self.dist.pdf_reflect(wo, wi) * ps)
        } else {
            diffuse
        }
    }

    /// The normal-incidence estimate
    /// `(1 − metallic) · ((1 − specularFactor · max(f0)) · baseColor + specularFactor · f0)`
    /// `+ metallic · baseColor` with `f0 = min(0.04 · specularColor, 1)`. Approximate: it
    /// ignores roughness, shadowing and the Fresnel rise at grazing incidence (where the glTF
    /// dielectric's true albedo can exceed 1; see the type docs).
    #[inline]
    pub fn albedo_hint(&self) -> Vec3 {
        let sf = self.specular_factor;
        let f0 = self.f0_dielectric;
        let dielectric = (1.0 - sf * f0.max_element()) * self.base_color + sf * f0;
        (1.0 - self.metallic) * dielectric + self.metallic * self.base_color
    }
}

/// Schlick's weight `(1 − c)⁵` for c clamped to [0, 1].
#[inline]
fn schlick_weight(c: f32) -> f32 {
    let x = 1.0 - c.clamp(0.0, 1.0);
    let x2 = x * x;
    x2 * x2 * x
}
