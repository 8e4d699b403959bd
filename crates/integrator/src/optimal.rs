//! Optimal MIS weights (Kondapaneni, Vévoda, Grittmann, Šik, Slusallek & Křivánek 2019,
//! "Optimal Multiple Importance Sampling", ACM TOG 38(4)): balance plus a control variate.
//!
//! With techniques i (light and BSDF), nᵢ samples Xᵢⱼ ~ pᵢ each and any coefficients αᵢ,
//!
//! ```text
//! F = Σᵢ αᵢ + Σᵢ Σⱼ (f − Σₖ αₖ pₖ)(Xᵢⱼ) / Σₖ nₖ pₖ(Xᵢⱼ)
//! ```
//!
//! is unbiased for `∫ f` provided every pᵢ integrates to 1 over the domain where the residual is
//! evaluated (the Σₖ αₖ pₖ term then integrates to Σₖ αₖ); α = 0 is the balance heuristic. The
//! variance is least for `α = A⁻¹ b` with
//!
//! ```text
//! A_ik = ∫ pᵢ pₖ / Σⱼ nⱼ pⱼ,    bᵢ = ∫ f pᵢ / Σⱼ nⱼ pⱼ,
//! ```
//!
//! and it is then never above the balance heuristic's (the paper's theorem; balance is the
//! member α = 0 of the family being minimised over). The equivalent weights
//! `wᵢ = αᵢ pᵢ / f + (nᵢ pᵢ / Σ nₖ pₖ)(1 − Σₖ αₖ pₖ / f)` sum to 1 but may be negative, so
//! Veach's bound (theorem 9.2), which is for non-negative weights, says nothing about them.
//!
//! ## Light groups: a control variate per light, or per cluster of lights
//! The light technique's density is a mixture over lights, `p_L = Σₗ P(l | x) pₗ` (selection pmf
//! times the density of the point on light l), and the basis of the control variate need not be
//! the techniques' densities: any functions `g_G` with known integrals over the domain where
//! `Σ nₖ pₖ > 0` keep `F = Σ_G α_G ∫g_G + Σᵢ Σⱼ (f − Σ_G α_G g_G)(Xᵢⱼ) / Σₖ nₖ pₖ(Xᵢⱼ)` unbiased,
//! and the normal equations above, with `g` for p, give its least-variance α. veach splits
//! p_L into [`LIGHT_GROUPS`] groups: `g_G = p_L · 1[the sample's draw is in G]`, groups
//! `0 … G − 2` the light sampler's groups ([`veach_lights::LightSampler::light_group`]) and the
//! last group everything else (the other groups, lights of no group, and the light technique's
//! "no light" draw). With the light BVH the groups are its top
//! [clusters](veach_lights::light_bvh#clusters), subtrees cut by power (on the lecture's scene
//! the four lights, on its tessellated twin the four spheres of 1280 triangles each); with power and
//! uniform selection they are lights `0 … G − 2`. `∫ g_G = P_G(x)`, the probability that the
//! draw falls in G, is evaluated at each shading point ([`crate::light_group_masses`]). The
//! reason is the integrand: on the lecture's plates f is one light's cone times the BSDF lobe,
//! which `α_L p_L` (all lights at once, in the ratio of their selection pmfs) cannot follow but
//! `α_l P(l) p_l` per light can. One group
//! ([`OptimalWeight::two_techniques`]) is the paper's form. The densities p_L of the techniques
//! are sums of basis functions, so at the optimum the residual has zero mean under each
//! technique and α = A⁻¹ b is still the least-variance choice.
//!
//! ## Per sample
//! A shading point's estimate is `Σ_G α_G P_G(x) + Σⱼ c(X_Lj) + Σⱼ c(X_Bj)`
//! ([`MisWeight::constant_term`]) with, per sample ([`OptimalWeight::contribution_from`]),
//! `c = g − α_G r_G − α_B r_B` for a light sample and `α_B/n_B + g − α_G r_G − α_B r_B` for a
//! BSDF sample (its α carried by its own samples: Σⱼ α_B/n_B = α_B), where G is the group of
//! the light whose density term the sample has, `r_G = g_G / s`, `r_B = p_B / s`,
//! `g = f / s`, `s = Σⱼ nⱼ pⱼ`. An atom of the light technique — a delta light's sample, or a
//! draw that chose light l and got no point from it, or chose no light (in the group of the
//! draw: the light BVH's cluster whose node it passed) — has `r_G = 1/n_L`,
//! `r_B = 0`, `g = value/n_L`: it contributes `value/n_L − α_G/n_L`. The estimates of A and b are
//! sums of `r r` and `g r` over the samples ([`MisMoments`]): ∫ h ≈ Σᵢⱼ h(Xᵢⱼ) / Σₖ nₖ pₖ(Xᵢⱼ)
//! is the balance estimator of ∫ h. A shading point that cannot reflect toward the viewer, and
//! a camera ray that hits nothing, have f = 0 over their whole domain: their estimate is 0
//! exactly, and they add no moments.
//!
//! ## The domain, and the samples that are not dropped
//! The techniques share one domain: the pairs (light, point on it) that the light technique
//! draws, plus the surfaces (or the sky) that BSDF rays reach first, plus the "no sample"
//! atoms (the light technique drew nothing, the BSDF absorbed). Densities are taken in that
//! domain: a light sample that is occluded or below the geometric horizon has p_B = 0 there
//! ([`crate::LightTechniqueSample::shared_domain_densities`]), a BSDF ray that reaches no
//! emitter has p_L = 0. Then every g_G integrates to P_G(x), p_B to 1, and the estimator is
//! unbiased for any α. Samples with f = 0 still contribute (`−α_G r_G − α_B r_B`), except a BSDF
//! sample where p_L = 0 (`α_B/n_B − α_B r_B = 0`), which may be skipped
//! ([`crate::MisWeight::NEEDS_ZERO_SAMPLES`]). Skipping the others biases F by
//! `Σₖ αₖ (∫ gₖ − ∫ₖₑₚₜ gₖ)`; `crates/integrator/tests/optimal.rs` shows that.
//!
//! ## α per pixel, cross-fitted
//! [`crate::render_optimal`] estimates A and b per pixel (the domain of a pixel is its footprint
//! × directions; α is constant over it, so F stays unbiased). α must not depend on the samples
//! it weights, or F is biased (a control variate whose coefficient is fitted to the same
//! samples). The pixel's samples are split into [`crate::OPTIMAL_FOLDS`] folds by index; each
//! fold is weighted by the α solved from the other folds' moments. The samples come from the
//! independent sampler, so the folds are independent and each fold's estimate is unbiased given
//! its α (hence unconditionally). Because every estimate is linear in α, the samples are
//! rendered once at α = 0 and corrected by `Σₖ αₖ slopeₖ` once all are in
//! ([`MisMoments::correction`]). A fold whose other folds hold fewer than
//! [`crate::OPTIMAL_MIN_SAMPLES`] pixel samples keeps α = 0. Compared with solving α for sample s
//! from the samples before s, no sample is weighted by an α of a handful of samples: on the
//! lecture's plates the per-light α of 4 or 8 samples is so far off that it made the image 5.6×
//! *worse* than balance, where with the cross-fitted α the image's relMSE is within 3 % of its
//! relMSE with α from a 1024-spp pilot. Under Owen-scrambled Sobol points the folds would depend
//! on one another, and the argument fails: it is not offered.
//!
//! α is one per pixel while the shading point moves with the camera sample, so `(E A)⁻¹ E b`
//! minimises the variance of the pixel's estimate only to the extent that the techniques'
//! residual means vanish at every shading point, not only on average over the pixel: the
//! per-point optimality above is what the theorem gives.

use crate::technique::{Densities, PerTechnique, Technique};
use crate::weight::{Balance, MisWeight};
use glam::{DVec3, Vec3};
use veach_lights::LightPdf;

/// The most light groups a control variate splits the light technique's density into: the
/// light sampler's groups `0 … G − 2` ([`veach_lights::LightSampler::light_group`]: the light
/// BVH's clusters, else lights `0 … G − 2`), and the last group everything else (the other
/// groups, lights in no group, draws of no light outside every cluster).
pub const LIGHT_GROUPS: usize = 4;
/// Basis functions of the control variate: the light groups, then the BSDF technique's density.
pub const BASIS: usize = LIGHT_GROUPS + 1;
/// The BSDF technique's slot in the basis.
const BSDF: usize = LIGHT_GROUPS;
/// Where a sample whose light-technique draw fell in the light sampler's group `group` goes
/// among `groups` groups: the group of its light
/// ([`veach_lights::LightSampler::light_group`]), or for a draw that chose no light
/// [`veach_lights::LightSampler::group_of_draw_at_lobe`]. Groups `0 … groups − 2` stay; the
/// rest and `None` (no group) go to the last.
#[inline]
pub fn light_group(group: Option<u32>, groups: u32) -> usize {
    let last = (groups.clamp(1, LIGHT_GROUPS as u32) - 1) as usize;
    group.map_or(last, |g| (g as usize).min(last))
}

/// One sample in the basis: its light group, `r_G = g_G / s` (its light group's density over
/// the mixture `s = n_L p_L + n_B p_B`), `r_B = p_B / s` and `g = f / s`, in the shared domain,
/// for a sample drawn by `t` with unweighted value `value` (f / p_t, or f / pmf for an atom of
/// the light technique: a delta light's sample, or a draw that returned no point, of value 0).
/// `None` if `s` is not positive and finite.
#[inline]
fn ratios(
    t: Technique,
    group: Option<u32>,
    value: Vec3,
    d: &Densities,
    n: &PerTechnique<f32>,
    groups: u32,
) -> Option<(usize, f32, f32, Vec3)> {
    let group = light_group(group, groups);
    match d.light {
        LightPdf::Delta => {
            // An atom of the light technique (the BSDF technique cannot draw it): g_G = s/n_L.
            (t == Technique::Light && n.light > 0.0)
                .then(|| (group, 1.0 / n.light, 0.0, value / n.light))
        }
        LightPdf::SolidAngle(p_l) => {
            let (p_l, p_b) = (p_l.value(), d.bsdf.value());
            let s = n.light * p_l + n.bsdf * p_b;
            if !(s > 0.0 && s.is_finite()) {
                return None;
            }
            let p_t = match t {
                Technique::Light => p_l,
                Technique::Bsdf => p_b,
            };
            // A technique with no samples has no basis function: its α term would have no
            // samples to carry it (the BSDF's α_B/n_B) or no constant term (the light groups').
            let r_g = if n.light > 0.0 { p_l / s } else { 0.0 };
            let r_b = if n.bsdf > 0.0 { p_b / s } else { 0.0 };
            Some((group, r_g, r_b, value * (p_t / s)))
        }
    }
}

/// The optimal-MIS weight of one pixel: the control-variate coefficients α, one per basis
/// function and colour channel (module docs, "Light groups"). All α = 0 is the balance
/// heuristic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OptimalWeight {
    /// α of light groups `0 … light_groups − 1` (the others unused), per RGB channel.
    pub light: [Vec3; LIGHT_GROUPS],
    /// α of the BSDF technique's density.
    pub bsdf: Vec3,
    /// How many light groups the light technique's density is split into, 1 ..=
    /// [`LIGHT_GROUPS`]: 1 is the two-technique form of the paper (α_L p_L + α_B p_B).
    pub light_groups: u32,
}

impl Default for OptimalWeight {
    /// α = 0 with one light group (the two-technique form).
    fn default() -> Self {
        OptimalWeight::two_techniques(Vec3::ZERO, Vec3::ZERO)
    }
}

impl OptimalWeight {
    /// The two-technique form `α_L p_L + α_B p_B` (one light group).
    pub const fn two_techniques(alpha_light: Vec3, alpha_bsdf: Vec3) -> Self {
        let mut light = [Vec3::ZERO; LIGHT_GROUPS];
        light[0] = alpha_light;
        OptimalWeight {
            light,
            bsdf: alpha_bsdf,
            light_groups: 1,
        }
    }

    /// α = 0 with `groups` light groups (clamped to 1 ..= [`LIGHT_GROUPS`]).
    pub fn with_light_groups(groups: u32) -> Self {
        OptimalWeight {
            light_groups: groups.clamp(1, LIGHT_GROUPS as u32),
            ..OptimalWeight::default()
        }
    }
}

impl MisWeight for OptimalWeight {
    const NEEDS_ZERO_SAMPLES: bool = true;

    /// The balance heuristic's weight: the optimal weights depend on f(x) and are per channel,
    /// so the estimators use [`OptimalWeight::contribution`], not this.
    #[inline]
    fn weight(&self, technique: Technique, densities: &Densities, n: &PerTechnique<f32>) -> f32 {
        Balance.weight(technique, densities, n)
    }

    /// [`MisWeight::contribution_from`] of a sample whose light is not known (the last light
    /// group's).
    #[inline]
    fn contribution(
        &self,
        technique: Technique,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
    ) -> Vec3 {
        self.contribution_from(technique, None, value, densities, n)
    }

    #[inline]
    fn light_groups(&self) -> u32 {
        self.light_groups.clamp(1, LIGHT_GROUPS as u32)
    }

    /// `g − α_G r_G − α_B r_B`, plus `α_B / n_B` for a BSDF sample (module docs); 0 for a
    /// sample of no density.
    #[inline]
    fn contribution_from(
        &self,
        technique: Technique,
        group: Option<u32>,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
    ) -> Vec3 {
        let Some((group, r_g, r_b, g)) =
            ratios(technique, group, value, densities, n, self.light_groups)
        else {
            return Vec3::ZERO;
        };
        let own = match technique {
            Technique::Light => Vec3::ZERO,
            Technique::Bsdf => self.bsdf / n.bsdf,
        };
        own + g - self.light[group] * r_g - self.bsdf * r_b
    }

    /// `Σ_G α_G P_G(x)`, P_G the probability that the light technique's draw falls in group G.
    #[inline]
    fn constant_term(&self, masses: &[f32; LIGHT_GROUPS], n: &PerTechnique<f32>) -> Vec3 {
        if !(n.light > 0.0) {
            return Vec3::ZERO;
        }
        let groups = self.light_groups() as usize;
        (0..groups).map(|k| self.light[k] * masses[k]).sum()
    }
}

/// Sums, over technique samples, of the integrands of the optimal-MIS system `A α = b`
/// (module docs), `A_ik = Σ rᵢ rₖ` and `bᵢ = Σ g rᵢ`, and of the estimates' slopes in α, over
/// the basis (light groups `0 … LIGHT_GROUPS − 1`, then the BSDF density). One pixel sample's
/// moments estimate A and b without bias; a pixel's sum over its samples, divided by their count, is the estimate that
/// [`solve_alpha`] uses (the count cancels).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MisMoments {
    /// `A_GG` of the light groups. A is an arrow matrix: a sample's light-group densities are
    /// all 0 but its own group's, so `A_GH = 0` for groups G ≠ H.
    pub a_group: [f64; LIGHT_GROUPS],
    /// `A_GB`, light group G against the BSDF technique.
    pub a_group_bsdf: [f64; LIGHT_GROUPS],
    /// `A_BB`.
    pub a_bsdf: f64,
    /// b, per basis function and channel.
    pub b: [DVec3; BASIS],
    /// `Σ ∂c/∂α_k` of the light technique's share of the estimates (the constant terms and the
    /// light samples): an estimate made with α = 0 becomes the estimate with α by adding
    /// `Σₖ αₖ slope_light[k]` here (the contributions are linear in α, with slopes that do not
    /// depend on the colour channel).
    pub slope_light: [f64; BASIS],
    /// `Σ ∂c/∂α_k` of the BSDF technique's share (its samples).
    pub slope_bsdf: [f64; BASIS],
    /// How many pixel samples (camera rays that reached a surface) these moments sum.
    pub pixel_samples: u32,
}

impl MisMoments {
    /// `A_ik` (either order; basis slots as in [`MisMoments::b`]: the light groups, then the
    /// BSDF at [`LIGHT_GROUPS`]).
    #[inline]
    pub fn a(&self, i: usize, k: usize) -> f64 {
        match (i.min(k), i.max(k)) {
            (BSDF, BSDF) => self.a_bsdf,
            (g, BSDF) => self.a_group_bsdf[g],
            (g, h) if g == h => self.a_group[g],
            _ => 0.0,
        }
    }

    /// Adds one sample drawn by `t` (the light sampler's group of the light whose density term
    /// p_L is, value, shared-domain densities, counts `n`) with `groups` light groups.
    #[inline]
    pub fn add_sample(
        &mut self,
        t: Technique,
        group: Option<u32>,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
        groups: u32,
    ) {
        if let Some((group, r_g, r_b, g)) = ratios(t, group, value, densities, n, groups) {
            let (r_g, r_b, g) = (r_g as f64, r_b as f64, g.as_dvec3());
            self.a_group[group] += r_g * r_g;
            self.a_group_bsdf[group] += r_g * r_b;
            self.a_bsdf += r_b * r_b;
            self.b[group] += g * r_g;
            self.b[BSDF] += g * r_b;
            let slope = match t {
                Technique::Light => &mut self.slope_light,
                Technique::Bsdf => {
                    self.slope_bsdf[BSDF] += 1.0 / n.bsdf as f64;
                    &mut self.slope_bsdf
                }
            };
            slope[group] -= r_g;
            slope[BSDF] -= r_b;
        }
    }

    /// Adds a shading point's constant term `Σ_G α_G P_G(x)` to the slopes (`masses[G] =
    /// P_G(x)`, [`MisWeight::constant_term`]).
    #[inline]
    pub fn add_constant(
        &mut self,
        masses: &[f32; LIGHT_GROUPS],
        groups: u32,
        n: &PerTechnique<f32>,
    ) {
        if !(n.light > 0.0) {
            return;
        }
        let groups = groups.clamp(1, LIGHT_GROUPS as u32) as usize;
        for (s, m) in self.slope_light.iter_mut().zip(masses).take(groups) {
            *s += *m as f64;
        }
    }

    /// What the samples these are the moments of gain, per technique share (light, BSDF), when
    /// their α = 0 estimates are made with `w`: `Σₖ αₖ slopeₖ`.
    #[inline]
    pub fn correction(&self, w: &OptimalWeight) -> [Vec3; 2] {
        let mut alpha = [DVec3::ZERO; BASIS];
        for (a, l) in alpha
            .iter_mut()
            .zip(&w.light)
            .take(w.light_groups() as usize)
        {
            *a = l.as_dvec3();
        }
        alpha[BSDF] = w.bsdf.as_dvec3();
        let apply = |slope: &[f64; BASIS]| {
            alpha
                .iter()
                .zip(slope)
                .map(|(a, s)| *a * *s)
                .sum::<DVec3>()
                .as_vec3()
        };
        [apply(&self.slope_light), apply(&self.slope_bsdf)]
    }

    /// Adds `count` BSDF samples that drew no direction (the technique's "no sample" point:
    /// density only under the BSDF technique, f = 0): each adds `1/n_B²` to `A_BB`.
    #[inline]
    pub fn add_empty_bsdf(&mut self, count: u32, n: &PerTechnique<f32>) {
        if count == 0 || !(n.bsdf > 0.0) {
            return;
        }
        let r = 1.0 / n.bsdf as f64;
        self.a_bsdf += count as f64 * r * r;
    }

    /// Element-wise sum.
    #[inline]
    pub fn merge(&mut self, o: &MisMoments) {
        for (a, b) in self.a_group.iter_mut().zip(&o.a_group) {
            *a += b;
        }
        for (a, b) in self.a_group_bsdf.iter_mut().zip(&o.a_group_bsdf) {
            *a += b;
        }
        self.a_bsdf += o.a_bsdf;
        self.pixel_samples += o.pixel_samples;
        for (a, b) in self.b.iter_mut().zip(&o.b) {
            *a += *b;
        }
        for (a, b) in self.slope_light.iter_mut().zip(&o.slope_light) {
            *a += b;
        }
        for (a, b) in self.slope_bsdf.iter_mut().zip(&o.slope_bsdf) {
            *a += b;
        }
    }
}

/// Relative ridge added to A's diagonal before solving: A is singular where two basis
/// functions are proportional over the whole pixel, or where one is never non-zero (a light
/// group with no light, a technique with no samples); the ridge then picks the smallest α
/// (0 for an unused basis function). Any α keeps F unbiased.
pub const ALPHA_RIDGE: f64 = 1e-6;

/// α = A⁻¹ b from summed moments (Cholesky of the `BASIS × BASIS` system with the ridge
/// [`ALPHA_RIDGE`] · trace(A), one right-hand side per channel), for `groups` light groups;
/// α = 0 (balance) when A has no positive diagonal or the solution is not finite.
pub fn solve_alpha(m: &MisMoments, groups: u32) -> OptimalWeight {
    let zero = OptimalWeight::with_light_groups(groups);
    let trace: f64 = (0..BASIS).map(|i| m.a(i, i)).sum();
    if !(trace > 0.0 && trace.is_finite()) {
        return zero;
    }
    let eps = ALPHA_RIDGE * trace;
    // Cholesky A + εI = L Lᵀ.
    let mut l = [[0.0f64; BASIS]; BASIS];
    for i in 0..BASIS {
        for k in 0..=i {
            let mut v = m.a(i, k) + if i == k { eps } else { 0.0 };
            v -= (0..k).map(|j| l[i][j] * l[k][j]).sum::<f64>();
            if i == k {
                if !(v > 0.0 && v.is_finite()) {
                    return zero;
                }
                l[i][i] = v.sqrt();
            } else {
                l[i][k] = v / l[k][k];
            }
        }
    }
    // L y = b, then Lᵀ α = y.
    let mut y = [DVec3::ZERO; BASIS];
    for i in 0..BASIS {
        let mut v = m.b[i];
        for j in 0..i {
            v -= y[j] * l[i][j];
        }
        y[i] = v / l[i][i];
    }
    let mut alpha = [DVec3::ZERO; BASIS];
    for i in (0..BASIS).rev() {
        let mut v = y[i];
        for j in i + 1..BASIS {
            v -= alpha[j] * l[j][i];
        }
        alpha[i] = v / l[i][i];
    }
    let mut w = zero;
    let groups = w.light_groups() as usize;
    for (l, a) in w.light.iter_mut().zip(&alpha).take(groups) {
        *l = a.as_vec3();
    }
    w.bsdf = alpha[BSDF].as_vec3();
    // Finite in f32 too (the film adds α · slopes in f32).
    if !(w.light.iter().all(|a| a.is_finite()) && w.bsdf.is_finite()) {
        return zero;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use veach_sampling::PdfSolidAngle;

    fn dens(p_l: f32, p_b: f32) -> Densities {
        Densities {
            light: LightPdf::SolidAngle(PdfSolidAngle(p_l)),
            bsdf: PdfSolidAngle(p_b),
        }
    }

    #[test]
    fn alpha_zero_is_the_balance_heuristic() {
        let n = PerTechnique::new(2.0, 3.0);
        let d = dens(0.7, 0.2);
        let v = Vec3::new(1.0, 2.0, 3.0);
        for t in Technique::ALL {
            for groups in 1..=LIGHT_GROUPS as u32 {
                let w = OptimalWeight::with_light_groups(groups);
                let c = w.contribution_from(t, Some(1), v, &d, &n);
                let b = Balance.contribution(t, v, &d, &n);
                assert!(
                    (c - b).abs().max_element() < 1e-6 * b.abs().max_element(),
                    "{c} {b}"
                );
            }
        }
    }

    #[test]
    fn light_groups_take_lights_in_order_and_the_rest_last() {
        assert_eq!(light_group(Some(0), 1), 0);
        assert_eq!(light_group(Some(7), 1), 0);
        assert_eq!(light_group(None, 1), 0);
        assert_eq!(light_group(Some(2), 4), 2);
        assert_eq!(light_group(Some(3), 4), 3);
        assert_eq!(light_group(Some(9), 4), 3);
        assert_eq!(light_group(None, 4), 3);
        // Out-of-range counts are clamped, never an out-of-bounds slot.
        assert_eq!(light_group(Some(9), 0), 0);
        assert_eq!(light_group(Some(9), 99), LIGHT_GROUPS - 1);
    }

    #[test]
    fn a_sample_is_weighted_by_its_own_light_group_only() {
        let n = PerTechnique::new(1.0, 1.0);
        let mut w = OptimalWeight::with_light_groups(3);
        w.light = [
            Vec3::splat(1.0),
            Vec3::splat(2.0),
            Vec3::splat(4.0),
            Vec3::ZERO,
        ];
        let d = dens(0.5, 0.5);
        // s = 1, r_G = r_B = 0.5, g = value · 0.5.
        let v = Vec3::splat(2.0);
        for (light, alpha) in [
            (Some(0), 1.0),
            (Some(1), 2.0),
            (Some(2), 4.0),
            (Some(5), 4.0),
        ] {
            let c = w.contribution_from(Technique::Light, light, v, &d, &n);
            assert!(
                (c - Vec3::splat(1.0 - 0.5 * alpha)).abs().max_element() < 1e-6,
                "{c}"
            );
        }
        // Σ_G α_G P_G over the groups in use only.
        let masses = [0.25, 0.5, 0.125, 0.125];
        let c = w.constant_term(&masses, &n);
        assert!((c - Vec3::splat(0.25 + 1.0 + 0.5)).abs().max_element() < 1e-6);
        assert_eq!(
            w.constant_term(&masses, &PerTechnique::new(0.0, 1.0)),
            Vec3::ZERO
        );
    }

    #[test]
    fn atoms_of_the_light_technique_carry_minus_their_groups_alpha() {
        let n = PerTechnique::new(2.0, 1.0);
        let mut w = OptimalWeight::with_light_groups(2);
        w.light = [Vec3::splat(0.3), Vec3::splat(-0.8), Vec3::ZERO, Vec3::ZERO];
        w.bsdf = Vec3::splat(5.0);
        let atom = Densities {
            light: LightPdf::Delta,
            bsdf: PdfSolidAngle(0.0),
        };
        let c = w.contribution_from(Technique::Light, Some(0), Vec3::ZERO, &atom, &n);
        assert!((c - Vec3::splat(-0.15)).abs().max_element() < 1e-7, "{c}");
        let c = w.contribution_from(Technique::Light, None, Vec3::ZERO, &atom, &n);
        assert!((c - Vec3::splat(0.4)).abs().max_element() < 1e-7, "{c}");
        // A delta light's sample: value / n_L − α_G / n_L.
        let c = w.contribution_from(Technique::Light, Some(0), Vec3::splat(4.0), &atom, &n);
        assert!(
            (c - Vec3::splat(2.0 - 0.15)).abs().max_element() < 1e-6,
            "{c}"
        );
        // A BSDF sample where p_L = 0: α_B/n_B − α_B r_B = 0.
        let c = w.contribution_from(Technique::Bsdf, None, Vec3::ZERO, &dens(0.0, 0.5), &n);
        assert!(c.abs().max_element() < 1e-6, "{c}");
    }

    #[test]
    fn solve_alpha_inverts_a_known_system() {
        // Groups 0 and 1 and the BSDF: A = [[2, 0, 1], [0, 4, 0], [1, 0, 3]],
        // b = A (0.5, 0.25, -1) = (0, 1, -2.5).
        let mut m = MisMoments::default();
        m.a_group[0] = 2.0;
        m.a_group_bsdf[0] = 1.0;
        m.a_group[1] = 4.0;
        m.a_bsdf = 3.0;
        assert_eq!(
            (m.a(0, BSDF), m.a(BSDF, 0), m.a(0, 1), m.a(1, 1)),
            (1.0, 1.0, 0.0, 4.0)
        );
        m.b[1] = DVec3::splat(1.0);
        m.b[BSDF] = DVec3::splat(-2.5);
        let w = solve_alpha(&m, 2);
        assert!((w.light[0] - Vec3::splat(0.5)).abs().max_element() < 1e-5);
        assert!((w.light[1] - Vec3::splat(0.25)).abs().max_element() < 1e-5);
        assert!((w.bsdf - Vec3::splat(-1.0)).abs().max_element() < 1e-5);
        assert_eq!(w.light_groups, 2);
        assert_eq!(w.light[2], Vec3::ZERO);
        assert_eq!(
            solve_alpha(&MisMoments::default(), 4),
            OptimalWeight::with_light_groups(4)
        );
    }
}
