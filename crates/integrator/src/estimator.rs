//! The direct-lighting estimators: the multi-sample MIS combination of light sampling and
//! BSDF sampling (Veach & Guibas 1995, §3) and the one-sample model (§4).

use crate::scene::{DirectScene, SurfaceHit};
use crate::weight::MisWeight;
use glam::Vec3;
use veach_accel::{offset_ray_origin, spawn_ray_to};
use veach_bsdf::Bsdf;
use veach_lights::{LightPdf, ShadingPoint};
use veach_sampling::{Frame, Pcg32};

/// Index of the light-sampling technique in weights and per-technique layers.
pub const LIGHT: usize = 0;
/// Index of the BSDF-sampling technique.
pub const BSDF: usize = 1;

/// A surface point ready to be lit: position, normals oriented toward the viewer, BSDF.
#[derive(Clone, Copy, Debug)]
pub struct ShadingContext {
    /// The point.
    pub p: Vec3,
    /// Geometric normal, flipped to the side of `wo`.
    pub ng: Vec3,
    /// Shading frame; `frame.n` is on the same side as `ng`.
    pub frame: Frame,
    /// Direction toward the viewer (world space, unit).
    pub wo: Vec3,
    /// The BSDF, in `frame`'s local coordinates.
    pub bsdf: Bsdf,
}

impl ShadingContext {
    /// The context for a ray hit seen along `-wo`. Surfaces reflect on both sides: the normals
    /// are flipped toward the viewer, so a plate lit from behind is dark only because its
    /// lights are behind it.
    #[inline]
    pub fn new(hit: &SurfaceHit, wo: Vec3, bsdf: Bsdf, ns: Vec3) -> Self {
        let ng = if hit.ng.dot(wo) < 0.0 {
            -hit.ng
        } else {
            hit.ng
        };
        let ns = if ns.dot(ng) < 0.0 { -ns } else { ns };
        ShadingContext {
            p: hit.p,
            ng,
            frame: Frame::from_normal(ns),
            wo,
            bsdf,
        }
    }

    /// `f(wo, wi) |cos θi|` for a world-space `wi`, zero unless `wi` leaves on the viewer's
    /// side of both the geometric and the shading surface (no light leaks through shading
    /// normals). Returns it with `wi` in local coordinates.
    #[inline]
    fn f_cos(&self, wi: Vec3) -> (Vec3, Vec3) {
        let wi_local = self.frame.to_local(wi);
        if wi.dot(self.ng) <= 0.0 {
            return (Vec3::ZERO, wi_local);
        }
        let wo_local = self.frame.to_local(self.wo);
        (
            self.bsdf.eval(wo_local, wi_local) * wi_local.z.max(0.0),
            wi_local,
        )
    }

    fn shading_point(&self) -> ShadingPoint {
        ShadingPoint {
            p: self.p,
            n: self.ng,
        }
    }
}

/// One estimate of the reflected direct radiance at a shading point, split by technique.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DirectEstimate {
    /// The combined estimate `F = Σᵢ 1/nᵢ Σⱼ wᵢ f/pᵢ`.
    pub radiance: Vec3,
    /// Each technique's weighted share `1/nᵢ Σⱼ wᵢ f/pᵢ` ([`LIGHT`], [`BSDF`]): the lecture's
    /// "w₁ × BRDF sampling, w₂ × light sampling" images. They sum to `radiance`.
    pub weighted: [Vec3; 2],
    /// Each technique's own unweighted estimate `1/nᵢ Σⱼ f/pᵢ` from the same samples: an
    /// estimate of the whole integral by that technique alone (the BSDF technique misses delta
    /// lights, which it cannot sample).
    pub unweighted: [Vec3; 2],
}

/// The multi-sample MIS estimator of direct illumination with `light_samples` light samples
/// and `bsdf_samples` BSDF samples per shading point, combined by the weight `W`
/// (monomorphised: no dynamic dispatch in the loop).
///
/// Light technique: choose a light with the sampler's pmf, draw `wi` with `Light::sample_li`
/// (density `p_L = pmf · p_li` in solid angle), trace a shadow ray. BSDF technique: draw `wi`
/// with `Bsdf::sample` (density `p_B`), trace a ray; if it reaches an emitter (or escapes to the
/// environment), its density under the light technique is `pmf · Light::pdf_li`. Each sample
/// is weighted by `W::weight(i, [n_L p_L, n_B p_B], [n_L, n_B])`. A delta light's sample has no
/// density and no other technique can produce it: its weight is exactly 1, so its contribution
/// is `f L cos / (pmf n_L)` summed over the light samples — right for every `n_L` (unlike
/// Mitsuba 3 issue #1861, where a point light brightened with `emitter_samples`).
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

/// The radiance that a BSDF-sampled ray from `sc` toward `wi` (world) receives from an emitter,
/// and the solid-angle density with which the light technique would have sampled it
/// (light-selection pmf included). (0, 0) when the ray hits a non-emitter.
#[inline]
fn emitter_along<S: DirectScene>(scene: &S, sc: &ShadingContext, wi: Vec3) -> (Vec3, f32) {
    let origin = offset_ray_origin(sc.p, sc.ng, wi);
    let sp = sc.shading_point();
    let lights = scene.lights();
    let sampler = scene.light_sampler();
    match scene.intersect(origin, wi) {
        Some(hit) => match hit.light {
            Some(l) => {
                let light = &lights[l as usize];
                let le = light.le(hit.p, hit.ng, -wi);
                if le == Vec3::ZERO {
                    return (Vec3::ZERO, 0.0);
                }
                let pdf = light.pdf_li(&sp, wi, hit.p).value() * sampler.pmf(l as usize);
                (le, pdf)
            }
            None => (Vec3::ZERO, 0.0),
        },
        None => match scene.environment() {
            Some(e) => {
                let light = &lights[e as usize];
                let le = light.le(sc.p + wi, Vec3::ZERO, -wi);
                let pdf = light.pdf_li(&sp, wi, sc.p + wi).value() * sampler.pmf(e as usize);
                (le, pdf)
            }
            None => (Vec3::ZERO, 0.0),
        },
    }
}

/// One light-technique sample: `(f cos L / p_L, p_L in solid angle (∞ for delta), wi)`, or
/// `None` when the sample carries no light (no light chosen, back face, occluded, f = 0).
#[inline]
fn light_sample<S: DirectScene>(
    scene: &S,
    sc: &ShadingContext,
    rng: &mut Pcg32,
) -> Option<(Vec3, f32, Vec3)> {
    let (index, pmf) = scene.light_sampler().sample(rng.next_f32())?;
    let u = rng.next_2d();
    let light = &scene.lights()[index];
    let ls = light.sample_li(&sc.shading_point(), u)?;
    let (f_cos, _) = sc.f_cos(ls.wi);
    if f_cos == Vec3::ZERO || ls.li == Vec3::ZERO {
        return None;
    }
    let occluded = if ls.distance.is_finite() {
        let ng_light = (ls.n != Vec3::ZERO).then_some(ls.n);
        let (o, d, t_max) = spawn_ray_to(sc.p, sc.ng, ls.p, ng_light);
        scene.occluded(o, d, t_max)
    } else {
        scene.occluded(offset_ray_origin(sc.p, sc.ng, ls.wi), ls.wi, f32::INFINITY)
    };
    if occluded {
        return None;
    }
    match ls.pdf {
        LightPdf::Delta => Some((f_cos * ls.li / pmf, f32::INFINITY, ls.wi)),
        LightPdf::SolidAngle(p) => {
            let p_l = p.value() * pmf;
            Some((f_cos * ls.li / p_l, p_l, ls.wi))
        }
    }
}

/// One BSDF-technique sample: `(f cos Le / p_B, p_L, p_B)` with p_L the light technique's
/// density for the same direction, or `None` when the ray finds no emission.
#[inline]
fn bsdf_sample<S: DirectScene>(
    scene: &S,
    sc: &ShadingContext,
    wo_local: Vec3,
    rng: &mut Pcg32,
) -> Option<(Vec3, f32, f32)> {
    let uc = rng.next_f32();
    let u = rng.next_2d();
    let bs = sc.bsdf.sample(wo_local, uc, u)?;
    let wi = sc.frame.to_world(bs.wi);
    if wi.dot(sc.ng) <= 0.0 {
        return None;
    }
    let (le, p_l) = emitter_along(scene, sc, wi);
    if le == Vec3::ZERO {
        return None;
    }
    Some((bs.weight * le, p_l, bs.pdf.value()))
}

/// The light technique's MIS weight for a light sample of density `p_l` (∞ for a delta light:
/// weight 1, no other technique can produce it), with `n` the counts or probabilities.
#[inline]
fn light_weight<W: MisWeight>(
    weight: &W,
    sc: &ShadingContext,
    wo_local: Vec3,
    wi: Vec3,
    p_l: f32,
    n: &[f32; 2],
) -> f32 {
    if p_l.is_infinite() {
        return 1.0;
    }
    let p_b = sc.bsdf.pdf(wo_local, sc.frame.to_local(wi)).value();
    weight.weight(LIGHT, &[n[0] * p_l, n[1] * p_b], n)
}

impl<W: MisWeight> DirectLighting<W> {
    /// Estimates the direct radiance reflected toward `sc.wo`, drawing its random numbers from
    /// `rng` (3 per light sample, 3 per BSDF sample).
    pub fn estimate<S: DirectScene>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        rng: &mut Pcg32,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        let n = [self.light_samples as f32, self.bsdf_samples as f32];
        let wo_local = sc.frame.to_local(sc.wo);
        if wo_local.z <= 0.0 || sc.wo.dot(sc.ng) <= 0.0 {
            return out;
        }

        for _ in 0..self.light_samples {
            let Some((value, p_l, wi)) = light_sample(scene, sc, rng) else {
                continue;
            };
            let w = light_weight(&self.weight, sc, wo_local, wi, p_l, &n);
            out.weighted[LIGHT] += value * (w / n[0]);
            out.unweighted[LIGHT] += value / n[0];
        }

        for _ in 0..self.bsdf_samples {
            let Some((value, p_l, p_b)) = bsdf_sample(scene, sc, wo_local, rng) else {
                continue;
            };
            let w = self.weight.weight(BSDF, &[n[0] * p_l, n[1] * p_b], &n);
            out.weighted[BSDF] += value * (w / n[1]);
            out.unweighted[BSDF] += value / n[1];
        }
        out.radiance = out.weighted[LIGHT] + out.weighted[BSDF];
        out
    }
}

/// The one-sample MIS estimator (Veach & Guibas 1995, §4): choose the light technique with
/// probability `c_L = light_probability` and the BSDF technique otherwise, draw one sample x,
/// and return `wᵢ(x) f(x) / (cᵢ pᵢ(x))` with `W::weight(i, [c_L p_L, c_B p_B], [c_L, c_B])`.
/// With the balance heuristic this is `f / (c_L p_L + c_B p_B)`: sampling the mixture density.
#[derive(Clone, Copy, Debug)]
pub struct OneSampleMis<W: MisWeight> {
    /// The MIS weighting function.
    pub weight: W,
    /// c_L ∈ [0, 1], the probability of choosing light sampling.
    pub light_probability: f32,
}

impl<W: MisWeight> OneSampleMis<W> {
    /// One estimate of the direct radiance reflected toward `sc.wo` (4 random numbers).
    pub fn estimate<S: DirectScene>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        rng: &mut Pcg32,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        let c = [
            self.light_probability.clamp(0.0, 1.0),
            1.0 - self.light_probability.clamp(0.0, 1.0),
        ];
        let wo_local = sc.frame.to_local(sc.wo);
        if wo_local.z <= 0.0 || sc.wo.dot(sc.ng) <= 0.0 {
            return out;
        }
        let choose_light = rng.next_f32() < c[0];
        if choose_light {
            if let Some((value, p_l, wi)) = light_sample(scene, sc, rng) {
                let w = light_weight(&self.weight, sc, wo_local, wi, p_l, &c);
                out.weighted[LIGHT] = value * (w / c[0]);
                out.unweighted[LIGHT] = value / c[0];
            }
        } else if let Some((value, p_l, p_b)) = bsdf_sample(scene, sc, wo_local, rng) {
            let w = self.weight.weight(BSDF, &[c[0] * p_l, c[1] * p_b], &c);
            out.weighted[BSDF] = value * (w / c[1]);
            out.unweighted[BSDF] = value / c[1];
        }
        out.radiance = out.weighted[LIGHT] + out.weighted[BSDF];
        out
    }
}
