//! Optimal MIS weights (Kondapaneni, Vévoda, Grittmann, Šik, Slusallek & Křivánek 2019,
//! "Optimal Multiple Importance Sampling", ACM TOG 38(4)): balance plus a control variate.
//!
//! With techniques i (here light and BSDF), nᵢ samples Xᵢⱼ ~ pᵢ each and any coefficients αᵢ,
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
//! ## Per sample
//! Each sample contributes `αₜ/nₜ + g − Σₖ αₖ rₖ` ([`OptimalWeight::contribution`]) with
//! `rₖ = pₖ / Σⱼ nⱼ pⱼ` and `g = f / Σⱼ nⱼ pⱼ` (for a delta light's sample, an atom that only
//! the light technique draws: `r_L = 1/n_L`, `r_B = 0`, `g = value / n_L`, so it contributes
//! `value / n_L` whatever α is). The estimates of A and b are sums of `rᵢ rₖ` and `g rᵢ` over
//! the samples ([`MisMoments`]): ∫ h ≈ Σᵢⱼ h(Xᵢⱼ) / Σₖ nₖ pₖ(Xᵢⱼ) is the balance estimator
//! of ∫ h.
//!
//! ## The domain, and the samples that are not dropped
//! The techniques share one domain: the pairs (light, point on it) that the light technique
//! draws, plus the surfaces (or the sky) that BSDF rays reach first, plus one "no sample"
//! point per technique (the light technique drew nothing, the BSDF absorbed, the shading point
//! cannot reflect toward the viewer). Densities are taken in that domain: a light sample that
//! is occluded or below the geometric horizon has p_B = 0 there
//! ([`crate::LightTechniqueSample::shared_domain_densities`]), a BSDF ray that reaches no
//! emitter has p_L = 0. Then every pᵢ integrates to 1 and the estimator is unbiased for any α.
//! Samples with f = 0 still contribute `αₜ/nₜ − Σₖ αₖ rₖ`, which is 0 exactly when the other
//! technique's density is 0 there (the "no sample" points, occluded light samples, rays that
//! miss): those may be skipped, the others may not ([`crate::MisWeight::NEEDS_ZERO_SAMPLES`]).
//! Skipping the f = 0 samples that do contribute biases F by `Σₖ αₖ (1 − ∫ pₖ)` over what is
//! left; `crates/integrator/tests/optimal.rs` shows that.
//!
//! ## α per pixel, from earlier samples only
//! [`crate::render_optimal`] estimates A and b per pixel (the domain of a pixel is its footprint
//! × directions; α is constant over it, so F stays unbiased) and solves α for pixel sample s
//! from the moments of that pixel's samples before s ([`solve_alpha`]). The samples s is made of
//! are independent of the earlier ones — the optimal renderer draws from the independent
//! sampler — so α is independent of the sample it weights and each sample's estimate is
//! unbiased given α (hence unconditionally). Under Owen-scrambled Sobol points the later points
//! of a pixel depend on the earlier ones, and that argument fails: it is not offered.

use crate::technique::{Densities, PerTechnique, Technique};
use crate::weight::{Balance, MisWeight};
use glam::{DVec3, Vec3};
use veach_lights::LightPdf;

/// The ratios `r_L = p_L/s`, `r_B = p_B/s` and `g = f/s`, `s = n_L p_L + n_B p_B`, of one sample
/// drawn by `t` with unweighted value `value` (f / p_t, or f / pmf for a delta light), in the
/// shared domain. `None` if `s` is not positive and finite.
#[inline]
fn ratios(
    t: Technique,
    value: Vec3,
    d: &Densities,
    n: &PerTechnique<f32>,
) -> Option<(f32, f32, Vec3)> {
    match d.light {
        LightPdf::Delta => {
            // An atom of the light technique (the BSDF technique cannot draw it).
            (t == Technique::Light && n.light > 0.0).then(|| (1.0 / n.light, 0.0, value / n.light))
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
            Some((p_l / s, p_b / s, value * (p_t / s)))
        }
    }
}

/// The optimal-MIS weight of one pixel: the control-variate coefficients α (one per technique
/// and colour channel). `α = 0` is the balance heuristic, bit for bit in its contributions up to
/// rounding.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OptimalWeight {
    /// α_L and α_B, per RGB channel.
    pub alpha: PerTechnique<Vec3>,
}

impl MisWeight for OptimalWeight {
    const NEEDS_ZERO_SAMPLES: bool = true;

    /// The balance heuristic's weight: the optimal weights depend on f(x) and are per channel,
    /// so the estimators use [`OptimalWeight::contribution`], not this.
    #[inline]
    fn weight(&self, technique: Technique, densities: &Densities, n: &PerTechnique<f32>) -> f32 {
        Balance.weight(technique, densities, n)
    }

    /// `αₜ/nₜ + g − α_L r_L − α_B r_B` (module docs); 0 for a sample of no density.
    #[inline]
    fn contribution(
        &self,
        technique: Technique,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
    ) -> Vec3 {
        let Some((r_l, r_b, g)) = ratios(technique, value, densities, n) else {
            return Vec3::ZERO;
        };
        self.alpha[technique] / n[technique] + g - self.alpha.light * r_l - self.alpha.bsdf * r_b
    }
}

/// Sums, over technique samples, of the integrands of the optimal-MIS system `A α = b`
/// (module docs): `a_ll = Σ r_L²`, `a_lb = Σ r_L r_B`, `a_bb = Σ r_B²`, `b_l = Σ g r_L`,
/// `b_b = Σ g r_B`. One pixel sample's moments estimate A and b without bias; a pixel's sum over
/// its samples, divided by their count, is the estimate that [`solve_alpha`] uses (the count
/// cancels).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MisMoments {
    /// Σ r_L².
    pub a_ll: f64,
    /// Σ r_L r_B.
    pub a_lb: f64,
    /// Σ r_B².
    pub a_bb: f64,
    /// Σ g r_L.
    pub b_l: DVec3,
    /// Σ g r_B.
    pub b_b: DVec3,
}

impl MisMoments {
    /// Adds one sample drawn by `t` (value, shared-domain densities, counts `n`).
    #[inline]
    pub fn add_sample(
        &mut self,
        t: Technique,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
    ) {
        if let Some((r_l, r_b, g)) = ratios(t, value, densities, n) {
            let (r_l, r_b, g) = (r_l as f64, r_b as f64, g.as_dvec3());
            self.a_ll += r_l * r_l;
            self.a_lb += r_l * r_b;
            self.a_bb += r_b * r_b;
            self.b_l += g * r_l;
            self.b_b += g * r_b;
        }
    }

    /// Adds `count` samples of technique `t` that drew nothing (the technique's "no sample"
    /// point: density only under `t`, f = 0): each adds `1/nₜ²` to `Aₜₜ`.
    #[inline]
    pub fn add_empty(&mut self, t: Technique, count: u32, n: &PerTechnique<f32>) {
        if count == 0 || !(n[t] > 0.0) {
            return;
        }
        let r = 1.0 / n[t] as f64;
        match t {
            Technique::Light => self.a_ll += count as f64 * r * r,
            Technique::Bsdf => self.a_bb += count as f64 * r * r,
        }
    }

    /// Element-wise sum.
    #[inline]
    pub fn merge(&mut self, o: &MisMoments) {
        self.a_ll += o.a_ll;
        self.a_lb += o.a_lb;
        self.a_bb += o.a_bb;
        self.b_l += o.b_l;
        self.b_b += o.b_b;
    }
}

/// Relative ridge added to A's diagonal before solving: A is singular where the two techniques'
/// densities are proportional over the whole pixel (then only α_L + α_B is determined, and the
/// ridge picks the smallest such α). Any α keeps F unbiased.
pub const ALPHA_RIDGE: f64 = 1e-6;

/// α = A⁻¹ b from summed moments (2 × 2, one right-hand side per channel), with the ridge
/// [`ALPHA_RIDGE`] · trace(A); α = 0 (balance) when A has no positive diagonal or the solution
/// is not finite.
pub fn solve_alpha(m: &MisMoments) -> OptimalWeight {
    let trace = m.a_ll + m.a_bb;
    if !(trace > 0.0 && trace.is_finite()) {
        return OptimalWeight::default();
    }
    let eps = ALPHA_RIDGE * trace;
    let (a, c, d) = (m.a_ll + eps, m.a_lb, m.a_bb + eps);
    let det = a * d - c * c;
    if !(det > 0.0 && det.is_finite()) {
        return OptimalWeight::default();
    }
    let alpha_l = (m.b_l * d - m.b_b * c) / det;
    let alpha_b = (m.b_b * a - m.b_l * c) / det;
    if !(alpha_l.is_finite() && alpha_b.is_finite()) {
        return OptimalWeight::default();
    }
    OptimalWeight {
        alpha: PerTechnique::new(alpha_l.as_vec3(), alpha_b.as_vec3()),
    }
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
            let c = OptimalWeight::default().contribution(t, v, &d, &n);
            let b = Balance.contribution(t, v, &d, &n);
            assert!(
                (c - b).abs().max_element() < 1e-6 * b.abs().max_element(),
                "{c} {b}"
            );
        }
    }

    #[test]
    fn samples_that_only_their_own_technique_draws_contribute_their_value_share() {
        // p_other = 0: the α terms cancel, so such an f = 0 sample may be skipped.
        let n = PerTechnique::new(1.0, 2.0);
        let w = OptimalWeight {
            alpha: PerTechnique::new(Vec3::splat(0.3), Vec3::splat(-0.8)),
        };
        let c = w.contribution(Technique::Light, Vec3::ZERO, &dens(0.5, 0.0), &n);
        assert!(c.abs().max_element() < 1e-7, "{c}");
        let c = w.contribution(Technique::Bsdf, Vec3::ZERO, &dens(0.0, 0.5), &n);
        assert!(c.abs().max_element() < 1e-7, "{c}");
        // With both densities positive it does contribute.
        let c = w.contribution(Technique::Light, Vec3::ZERO, &dens(0.5, 0.5), &n);
        assert!(c.abs().max_element() > 0.01, "{c}");
        // A delta light's sample: value / n_L whatever α.
        let d = Densities {
            light: LightPdf::Delta,
            bsdf: PdfSolidAngle(0.0),
        };
        let c = w.contribution(Technique::Light, Vec3::splat(4.0), &d, &n);
        assert!((c - Vec3::splat(4.0)).abs().max_element() < 1e-6, "{c}");
    }

    #[test]
    fn solve_alpha_inverts_a_known_system() {
        // A = [[2, 1], [1, 3]], b = A (0.5, -1) = (0, -2.5).
        let m = MisMoments {
            a_ll: 2.0,
            a_lb: 1.0,
            a_bb: 3.0,
            b_l: DVec3::splat(0.0),
            b_b: DVec3::splat(-2.5),
        };
        let w = solve_alpha(&m);
        assert!((w.alpha.light - Vec3::splat(0.5)).abs().max_element() < 1e-5);
        assert!((w.alpha.bsdf - Vec3::splat(-1.0)).abs().max_element() < 1e-5);
        assert_eq!(
            solve_alpha(&MisMoments::default()),
            OptimalWeight::default()
        );
    }
}
