//! The direct-lighting estimators: the multi-sample MIS combination of light sampling and
//! BSDF sampling (Veach & Guibas 1995, §3) and the one-sample model (§4).

use crate::optimal::MisMoments;
use crate::scene::DirectScene;
use crate::shading::ShadingContext;
use crate::technique::{
    Densities, PerTechnique, Technique, atom_group, bsdf_technique_sample,
    bsdf_technique_sample_in, light_group_masses_in, light_technique_draw_in,
    light_technique_sample,
};
use crate::weight::MisWeight;
use glam::Vec3;
use veach_lights::{LightPdf, NodeMemo};
use veach_sampling::PdfSolidAngle;
use veach_sampling::{Draw, Sampler, dims};

/// One estimate of the reflected direct radiance at a shading point, split by technique.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DirectEstimate {
    /// The combined estimate `F = Σᵢ 1/nᵢ Σⱼ wᵢ f/pᵢ`.
    pub radiance: Vec3,
    /// Each technique's weighted share `1/nᵢ Σⱼ wᵢ f/pᵢ`: the lecture's "w₁ × BRDF sampling,
    /// w₂ × light sampling" images. They sum to `radiance`.
    pub weighted: PerTechnique<Vec3>,
    /// Each technique's own unweighted estimate `1/nᵢ Σⱼ f/pᵢ` from the same samples: an
    /// estimate of the whole integral by that technique alone (the BSDF technique misses delta
    /// lights, which it cannot sample).
    pub unweighted: PerTechnique<Vec3>,
    /// The sample's moments of the optimal-MIS system (zero unless the weight asks for every
    /// sample, [`MisWeight::NEEDS_ZERO_SAMPLES`]): what [`crate::render_optimal`] estimates α
    /// from.
    pub moments: MisMoments,
}

/// The multi-sample MIS estimator of direct illumination with `light_samples` light samples
/// and `bsdf_samples` BSDF samples per shading point, combined by the weight `W`
/// (monomorphised: no dynamic dispatch in the loop).
///
/// Light technique ([`light_technique_sample`]): choose a light with the sampler's pmf, draw
/// `wi` with `Light::sample_li` (density `p_L = pmf · p_li` in solid angle), trace a shadow
/// ray. BSDF technique ([`bsdf_technique_sample`]): draw `wi` with `Bsdf::sample` (density
/// `p_B`), trace a ray; if it reaches an emitter (or escapes to the environment), its density
/// under the light technique is `pmf · Light::pdf_li`. Each sample is weighted by
/// `W::weight(i, densities, [n_L, n_B])`. A delta light's sample has no density and no other
/// technique can produce it: its weight is exactly 1, so its contribution is `f L cos / (pmf
/// n_L)` summed over the light samples — right for every `n_L` (unlike Mitsuba 3 issue #1861,
/// where a point light brightened with `emitter_samples`).
///
/// `light_samples = 0` is pure BSDF sampling and `bsdf_samples = 0` pure light sampling,
/// through the same code (the absent technique has `q = 0`, so the other gets weight 1).
#[derive(Clone, Copy, Debug)]
pub struct DirectLighting<W: MisWeight> {
    /// The MIS weighting function.
    pub weight: W,
    /// n_L, light-sampling samples per shading point.
    pub light_samples: u32,
    /// n_B, BSDF-sampling samples per shading point.
    pub bsdf_samples: u32,
}

impl<W: MisWeight> DirectLighting<W> {
    /// Estimates the direct radiance reflected toward `sc.wo`, drawing its sample points from
    /// `sampler` (per light sample j: [`dims::LIGHT_SELECT`] and [`dims::LIGHT_POINT`]; per BSDF
    /// sample j: [`dims::BSDF_LOBE`] and [`dims::BSDF_DIRECTION`]).
    pub fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        let n = PerTechnique::new(self.light_samples as f32, self.bsdf_samples as f32);
        if !sc.sees_viewer() {
            // f = 0 over the whole domain: the estimate is exactly 0, control variate or not.
            return out;
        }
        let groups = self.weight.light_groups();
        // One shading point: where the selection walks the light BVH several times, the walks
        // share their nodes.
        let mut memo_store;
        let mut memo = if W::NEEDS_ZERO_SAMPLES || self.light_samples + self.bsdf_samples > 2 {
            memo_store = NodeMemo::default();
            Some(&mut memo_store)
        } else {
            None
        };
        if W::NEEDS_ZERO_SAMPLES && self.light_samples > 0 {
            let memo = memo.as_deref_mut().expect("kept for the optimal weight");
            let masses = light_group_masses_in(scene, sc, groups, memo);
            out.weighted.light += self.weight.constant_term(&masses, &n);
            out.moments.add_constant(&masses, groups, &n);
        }

        for j in 0..self.light_samples {
            let s = match light_technique_draw_in(
                scene,
                sc,
                sampler,
                j,
                self.light_samples,
                memo.as_deref_mut(),
            ) {
                Ok(s) => s,
                Err(drawn) => {
                    if W::NEEDS_ZERO_SAMPLES {
                        // An atom of the light technique (density only under it, f = 0), in
                        // the light group of its draw.
                        let memo = memo.as_deref_mut().expect("kept for the optimal weight");
                        let group = atom_group(scene, sc, drawn, memo);
                        let atom = Densities {
                            light: LightPdf::Delta,
                            bsdf: PdfSolidAngle(0.0),
                        };
                        let (t, z) = (Technique::Light, Vec3::ZERO);
                        out.weighted.light += self.weight.contribution_from(t, group, z, &atom, &n);
                        out.moments.add_sample(t, group, z, &atom, &n, groups);
                    }
                    continue;
                }
            };
            if s.value == Vec3::ZERO && !W::NEEDS_ZERO_SAMPLES {
                continue;
            }
            // Equal to `s.densities` wherever `value` ≠ 0.
            let d = s.shared_domain_densities();
            // Only a control variate over light groups needs the sample's group.
            let group = if W::NEEDS_ZERO_SAMPLES {
                scene.light_sampler().light_group(s.light)
            } else {
                None
            };
            out.weighted.light +=
                self.weight
                    .contribution_from(Technique::Light, group, s.value, &d, &n);
            out.unweighted.light += s.value / n.light;
            if W::NEEDS_ZERO_SAMPLES {
                out.moments
                    .add_sample(Technique::Light, group, s.value, &d, &n, groups);
            }
        }

        for j in 0..self.bsdf_samples {
            let Some(s) = bsdf_technique_sample_in(
                scene,
                sc,
                sampler,
                j,
                self.bsdf_samples,
                memo.as_deref_mut(),
            ) else {
                if W::NEEDS_ZERO_SAMPLES {
                    // Its contribution `α_B/n_B − α_B r_B` is 0; A_BB still counts it.
                    out.moments.add_empty_bsdf(1, &n);
                }
                continue;
            };
            if s.value == Vec3::ZERO && !W::NEEDS_ZERO_SAMPLES {
                continue;
            }
            let d = s.densities;
            let group = if W::NEEDS_ZERO_SAMPLES {
                let sampler = scene.light_sampler();
                s.emitter.and_then(|l| sampler.light_group(l as usize))
            } else {
                None
            };
            out.weighted.bsdf +=
                self.weight
                    .contribution_from(Technique::Bsdf, group, s.value, &d, &n);
            out.unweighted.bsdf += s.value / n.bsdf;
            if W::NEEDS_ZERO_SAMPLES {
                out.moments
                    .add_sample(Technique::Bsdf, group, s.value, &d, &n, groups);
            }
        }
        out.radiance = out.weighted.light + out.weighted.bsdf;
        out
    }
}

/// The one-sample MIS estimator (Veach & Guibas 1995, §4): choose the light technique with
/// probability `c_L = light_probability` and the BSDF technique otherwise, draw one sample x,
/// and return `wᵢ(x) f(x) / (cᵢ pᵢ(x))` with `W::weight(i, densities, [c_L, c_B])`. With the
/// balance heuristic this is `f / (c_L p_L + c_B p_B)`: sampling the mixture density.
#[derive(Clone, Copy, Debug)]
pub struct OneSampleMis<W: MisWeight> {
    /// The MIS weighting function.
    pub weight: W,
    /// c_L ∈ [0, 1], the probability of choosing light sampling.
    pub light_probability: f32,
}

impl<W: MisWeight> OneSampleMis<W> {
    /// One estimate of the direct radiance reflected toward `sc.wo` (the technique choice is
    /// [`dims::TECHNIQUE_CHOICE`], then one technique sample).
    pub fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        let c_l = self.light_probability.clamp(0.0, 1.0);
        let c = PerTechnique::new(c_l, 1.0 - c_l);
        if !sc.sees_viewer() {
            return out;
        }
        let choose_light = sampler.sample_1d(Draw::once(dims::TECHNIQUE_CHOICE)) < c.light;
        if choose_light {
            if let Some(s) = light_technique_sample(scene, sc, sampler, 0, 1) {
                if s.value != Vec3::ZERO {
                    let w = self.weight.weight(Technique::Light, &s.densities, &c);
                    out.weighted.light = s.value * (w / c.light);
                    out.unweighted.light = s.value / c.light;
                }
            }
        } else if let Some(s) = bsdf_technique_sample(scene, sc, sampler, 0, 1) {
            if s.value != Vec3::ZERO {
                let w = self.weight.weight(Technique::Bsdf, &s.densities, &c);
                out.weighted.bsdf = s.value * (w / c.bsdf);
                out.unweighted.bsdf = s.value / c.bsdf;
            }
        }
        out.radiance = out.weighted.light + out.weighted.bsdf;
        out
    }
}
