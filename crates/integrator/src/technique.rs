//! The two sampling techniques of direct lighting, one sample at a time.
//!
//! Every estimator of veach — multi-sample and one-sample MIS, and the tests that check them —
//! draws its samples with [`light_technique_sample`] and [`bsdf_technique_sample`], and gets
//! back a named struct that carries the sample's value and its density under *both*
//! techniques, each in its own type: the light technique's as a [`LightPdf`] (a delta light's
//! sample has no density, and says so with [`LightPdf::Delta`]), the BSDF technique's as a
//! [`PdfSolidAngle`]. The MIS weight receives exactly those ([`Densities`]), so a density in the
//! wrong measure does not compile anywhere between the light and the weight.

use crate::optimal::{LIGHT_GROUPS, light_group};
use crate::scene::{DirectScene, SurfaceHit};
use crate::shading::ShadingContext;
use glam::Vec3;
use std::ops::{Index, IndexMut};
use veach_accel::{offset_ray_origin, spawn_ray_to};
use veach_lights::{GlossyLobe, LightPdf, LightSelection, NodeMemo};
use veach_sampling::{Draw, PdfSolidAngle, Sampler, dims};

/// A sampling technique of direct lighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Technique {
    /// Light sampling: choose a light, then a direction toward a point on it.
    Light,
    /// BSDF sampling: a direction from the BSDF, traced to whatever emitter it reaches.
    Bsdf,
}

impl Technique {
    /// Both techniques, light first.
    pub const ALL: [Technique; 2] = [Technique::Light, Technique::Bsdf];
}

/// One value per technique (sample counts, per-technique images), indexed by [`Technique`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PerTechnique<T> {
    /// The light technique's.
    pub light: T,
    /// The BSDF technique's.
    pub bsdf: T,
}

impl<T> PerTechnique<T> {
    /// `light` and `bsdf`.
    #[inline]
    pub const fn new(light: T, bsdf: T) -> Self {
        PerTechnique { light, bsdf }
    }
}

impl<T> Index<Technique> for PerTechnique<T> {
    type Output = T;
    #[inline]
    fn index(&self, t: Technique) -> &T {
        match t {
            Technique::Light => &self.light,
            Technique::Bsdf => &self.bsdf,
        }
    }
}

impl<T> IndexMut<Technique> for PerTechnique<T> {
    #[inline]
    fn index_mut(&mut self, t: Technique) -> &mut T {
        match t {
            Technique::Light => &mut self.light,
            Technique::Bsdf => &mut self.bsdf,
        }
    }
}

/// The densities of one direction `wi` under both techniques, each in solid angle at the
/// shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Densities {
    /// p_L(wi): the light technique's density, light-selection pmf included. For a delta
    /// light's own sample, [`LightPdf::Delta`]. Here (unlike in a light's own sample) a
    /// `SolidAngle` density may be 0: the light technique cannot produce `wi` (it hits no
    /// emitter, or an emitter's back).
    pub light: LightPdf,
    /// p_B(wi): the BSDF technique's density (0 where the BSDF cannot produce `wi`).
    pub bsdf: PdfSolidAngle,
}

impl Densities {
    /// The effective densities `q = [n_L p_L, n_B p_B]` of the weighting functions (Veach 1997,
    /// §9.2), with a delta density as `+∞` (it takes the whole weight, Veach 1997, §9.2.1).
    /// `n` holds the sample counts (multi-sample model) or the technique probabilities c_k
    /// (one-sample model).
    #[inline]
    pub fn effective(&self, n: &PerTechnique<f32>) -> [f32; 2] {
        let p_l = match self.light {
            LightPdf::SolidAngle(p) => n.light * p.value(),
            LightPdf::Delta => f32::INFINITY,
        };
        [p_l, n.bsdf * self.bsdf.value()]
    }
}

/// One sample of the light technique.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTechniqueSample {
    /// The sampled direction toward the light (world space, unit).
    pub wi: Vec3,
    /// The index of the chosen light.
    pub light: usize,
    /// The unweighted estimate `f(wo, wi) |cos θi| Li V / p_L` (a delta light: `… / pmf`):
    /// zero when the point on the light is occluded, behind the surface, or f = 0.
    pub value: Vec3,
    /// The densities of `wi` under both techniques (p_B is computed even when `value` is 0).
    pub densities: Densities,
    /// Whether the BSDF technique can produce this sample: `wi` leaves above the geometric
    /// horizon (the BSDF technique traces no ray below it) and the point on the light is
    /// unoccluded, so that a BSDF ray along `wi` reaches this very point. Computed whenever
    /// `value` ≠ 0 or p_B(wi) > 0 (a shadow ray is traced for it even when f = 0).
    pub bsdf_reaches: bool,
}

impl LightTechniqueSample {
    /// The densities of this sample as a point of the domain the two techniques share: pairs
    /// (light, point on it) that the light technique draws, and the first surfaces that BSDF
    /// rays reach. At an occluded point, or one below the geometric horizon, the BSDF technique's
    /// density is 0 (its ray would end elsewhere). For the weights of Veach's family this
    /// changes nothing (such samples have f = 0); for optimal MIS, whose control variate needs
    /// every pᵢ to integrate to 1 over that domain, it is the density to use.
    #[inline]
    pub fn shared_domain_densities(&self) -> Densities {
        Densities {
            light: self.densities.light,
            bsdf: if self.bsdf_reaches {
                self.densities.bsdf
            } else {
                PdfSolidAngle(0.0)
            },
        }
    }
}

/// One sample of the BSDF technique.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfTechniqueSample {
    /// The sampled direction (world space, unit).
    pub wi: Vec3,
    /// `f(wo, wi) |cos θi| / p_B`, the path throughput factor of the sample.
    pub weight: Vec3,
    /// The unweighted estimate `f |cos θi| Le / p_B`: the emitted radiance the ray finds
    /// (an emitter's front, or the environment), zero if it finds none.
    pub value: Vec3,
    /// The densities of `wi` under both techniques. p_L is 0 where the ray reaches no
    /// emitter; below the geometric horizon the ray is not traced and p_L is reported 0.
    pub densities: Densities,
    /// What the ray hit (`None`: it escaped, or it was not traced because `wi` lies below the
    /// geometric horizon). A path tracer continues from here.
    pub hit: Option<SurfaceHit>,
    /// The light whose emission the ray reaches (the environment's index if it escapes to
    /// one), of which p_L is the term `P(l) pₗ`; `None` where p_L is 0.
    pub emitter: Option<u32>,
}

/// Draws the `j`-th of `n` light-technique samples at `sc`: a light from the scene's light
/// sampler (pmf P(l | x, n) at the shading point `sc.shading_point()`, [`dims::LIGHT_SELECT`];
/// it depends on the point only for the light BVH), a direction with `Light::sample_li`
/// (density `p_li` in solid angle, [`dims::LIGHT_POINT`]), a shadow ray. The light technique's
/// density is `p_L = P(l | x, n) · p_li`.
///
/// `None` when no direction was drawn: no light could be chosen (for the light BVH: no light
/// can light the point), or the chosen light cannot
/// be sampled from `sc` (`sample_li` returned `None`, e.g. the back of a one-sided emitter).
/// The point on the light is drawn only after a light was chosen, so that the independent
/// sampler's stream is consumed exactly as it always was.
#[inline]
pub fn light_technique_sample<S: DirectScene, R: Sampler>(
    scene: &S,
    sc: &ShadingContext,
    sampler: &mut R,
    j: u32,
    n: u32,
) -> Option<LightTechniqueSample> {
    light_technique_draw(scene, sc, sampler, j, n).ok()
}

/// [`light_technique_sample`], saying of a draw that gave no sample which light it chose:
/// `Err(None)` when no light was chosen, `Err(Some(l))` when light l was chosen but could not
/// be sampled from `sc`. Those are the light technique's atoms, which a control variate over
/// light groups assigns to the group of the light chosen ([`crate::optimal`]). Under the light
/// BVH a draw that chose no light belongs to the cluster its descent passed, which depends on
/// the uniform number this function drew and does not return: the crate's estimators keep it,
/// a caller building its own control variate cannot.
#[inline]
pub fn light_technique_draw<S: DirectScene, R: Sampler>(
    scene: &S,
    sc: &ShadingContext,
    sampler: &mut R,
    j: u32,
    n: u32,
) -> Result<LightTechniqueSample, Option<u32>> {
    light_technique_draw_in(scene, sc, sampler, j, n, None).map_err(|atom| atom.light)
}

/// A light-technique draw that gave no sample: the light it chose (`None`: none), and the
/// uniform number that chose it, from which the light sampler tells the draw's light group.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightAtom {
    pub light: Option<u32>,
    pub u_select: f32,
}

/// The light group ([`veach_lights::LightSampler::light_group`]) of a light-technique atom
/// drawn at `sc`, with the light sampler's node computations shared through `memo`.
#[inline]
pub(crate) fn atom_group<S: DirectScene>(
    scene: &S,
    sc: &ShadingContext,
    atom: LightAtom,
    memo: &mut NodeMemo,
) -> Option<u32> {
    let sampler = scene.light_sampler();
    match atom.light {
        Some(l) => sampler.light_group(l as usize),
        None => {
            let lobe = selection_lobe(scene, sc);
            sampler.group_of_draw_at_lobe(&sc.shading_point(), lobe.as_ref(), atom.u_select, memo)
        }
    }
}

/// [`light_technique_draw`], the light BVH's node computations at `sc` shared through `memo`
/// if given (a memo of another point starts over): bit for bit the same sample. A memo costs
/// ~100 instructions per shading point to keep, so it pays only where several walks of the
/// tree share a point (the optimal weight's group masses, n_L + n_B > 2).
#[inline]
pub(crate) fn light_technique_draw_in<S: DirectScene, R: Sampler>(
    scene: &S,
    sc: &ShadingContext,
    sampler: &mut R,
    j: u32,
    n: u32,
    memo: Option<&mut NodeMemo>,
) -> Result<LightTechniqueSample, LightAtom> {
    let u_select = sampler.sample_1d(Draw::new(dims::LIGHT_SELECT, j, n));
    let atom = |light| LightAtom { light, u_select };
    let sp = sc.shading_point();
    let lobe = selection_lobe(scene, sc);
    let selection = scene.light_sampler();
    let (index, pmf) = match memo {
        Some(memo) => selection.sample_at_lobe_memo(&sp, lobe.as_ref(), u_select, memo),
        None => selection.sample_at_lobe(&sp, lobe.as_ref(), u_select),
    }
    .ok_or(atom(None))?;
    let u = sampler.sample_2d(Draw::new(dims::LIGHT_POINT, j, n));
    let light = &scene.lights()[index];
    let ls = light.sample_li(&sp, u).ok_or(atom(Some(index as u32)))?;
    let (f_cos, wi_local) = sc.f_cos(ls.wi);
    let p_b = sc.bsdf.pdf(sc.wo_local(), wi_local);
    let light_pdf = match ls.pdf {
        LightPdf::Delta => LightPdf::Delta,
        LightPdf::SolidAngle(p) => LightPdf::SolidAngle(p * pmf),
    };
    let densities = Densities {
        light: light_pdf,
        bsdf: p_b,
    };
    let mut out = LightTechniqueSample {
        wi: ls.wi,
        light: index,
        value: Vec3::ZERO,
        densities,
        bsdf_reaches: false,
    };
    // f_cos ≠ 0 implies wi above the geometric horizon.
    let contributes = f_cos != Vec3::ZERO && ls.li != Vec3::ZERO;
    let bsdf_could_reach = ls.wi.dot(sc.ng) > 0.0 && p_b.value() > 0.0;
    if !(contributes || bsdf_could_reach) {
        return Ok(out);
    }
    let occluded = if ls.distance.is_finite() {
        let ng_light = (ls.n != Vec3::ZERO).then_some(ls.n);
        let (o, d, t_max) = spawn_ray_to(sc.p, sc.ng, ls.p, ng_light);
        scene.occluded(o, d, t_max)
    } else {
        scene.occluded(offset_ray_origin(sc.p, sc.ng, ls.wi), ls.wi, f32::INFINITY)
    };
    out.bsdf_reaches = !occluded && ls.wi.dot(sc.ng) > 0.0;
    if contributes && !occluded {
        out.value = match light_pdf {
            LightPdf::Delta => f_cos * ls.li / pmf,
            LightPdf::SolidAngle(p_l) => f_cos * ls.li / p_l.value(),
        };
    }
    Ok(out)
}

/// The receiver's glossy lobe where the light selection uses it (`bvh-bsdf`), else `None`
/// without computing it: both techniques pass the selection this same lobe at a shading point,
/// so the BSDF technique's pmf is the light technique's.
#[inline]
fn selection_lobe<S: DirectScene>(scene: &S, sc: &ShadingContext) -> Option<GlossyLobe> {
    if scene.light_sampler().selection() == LightSelection::BvhBsdf {
        sc.light_lobe()
    } else {
        None
    }
}

/// `P_G(x)` for the light groups of a control variate ([`crate::optimal::light_group`]): the
/// probability that the light technique's draw at `sc` falls in group G, for `groups` groups.
/// Groups `0 … groups − 2` are the light sampler's ([`veach_lights::LightSampler::light_group`]:
/// the light BVH's clusters, else lights `0 … groups − 2`), whose masses at `sc` this evaluates;
/// the last group takes what the others leave (its lights, the lights of no group and the
/// draws of no light), so the masses sum to 1.
#[inline]
pub fn light_group_masses<S: DirectScene>(
    scene: &S,
    sc: &ShadingContext,
    groups: u32,
) -> [f32; LIGHT_GROUPS] {
    light_group_masses_in(scene, sc, groups, &mut NodeMemo::default())
}

/// [`light_group_masses`] with the light BVH's node computations at `sc` shared through
/// `memo` (a memo of another point starts over): bit for bit the same masses.
#[inline]
pub(crate) fn light_group_masses_in<S: DirectScene>(
    scene: &S,
    sc: &ShadingContext,
    groups: u32,
    memo: &mut NodeMemo,
) -> [f32; LIGHT_GROUPS] {
    let mut masses = [0.0; LIGHT_GROUPS];
    let last = light_group(None, groups);
    if last > 0 {
        let lobe = selection_lobe(scene, sc);
        scene.light_sampler().group_masses_at_lobe(
            &sc.shading_point(),
            lobe.as_ref(),
            &mut masses[..last],
            memo,
        );
    }
    masses[last] = masses[..last].iter().fold(1.0, |rest, m| rest - m);
    masses
}

/// The radiance that a ray from `sc` toward `wi` receives from an emitter it hits first (or
/// from the environment if it escapes), the light technique's density for that direction
/// (selection pmf included; 0 where no emitter is reached) and the hit.
#[inline]
fn emitter_along<S: DirectScene>(
    scene: &S,
    sc: &ShadingContext,
    wi: Vec3,
    mut memo: Option<&mut NodeMemo>,
) -> (Vec3, PdfSolidAngle, Option<SurfaceHit>) {
    let origin = offset_ray_origin(sc.p, sc.ng, wi);
    let sp = sc.shading_point();
    let lights = scene.lights();
    let sampler = scene.light_sampler();
    // The selection pmf, asked for only where an emitter is reached.
    let mut pmf = |l: u32| {
        let lobe = selection_lobe(scene, sc);
        match memo.as_deref_mut() {
            Some(memo) => sampler.pmf_at_lobe_memo(&sp, lobe.as_ref(), l as usize, memo),
            None => sampler.pmf_at_lobe(&sp, lobe.as_ref(), l as usize),
        }
    };
    let hit = scene.intersect(origin, wi);
    let (le, pdf) = match hit {
        Some(hit) => match hit.light {
            Some(l) => {
                let light = &lights[l as usize];
                let le = light.le(hit.p, hit.ng, -wi);
                if le == Vec3::ZERO {
                    (Vec3::ZERO, PdfSolidAngle(0.0))
                } else {
                    (
                        le,
                        PdfSolidAngle(light.pdf_li(&sp, wi, hit.p).value() * pmf(l)),
                    )
                }
            }
            None => (Vec3::ZERO, PdfSolidAngle(0.0)),
        },
        None => match scene.environment() {
            Some(e) => {
                let light = &lights[e as usize];
                let le = light.le(sc.p + wi, Vec3::ZERO, -wi);
                let pdf = light.pdf_li(&sp, wi, sc.p + wi).value() * pmf(e);
                (le, PdfSolidAngle(pdf))
            }
            None => (Vec3::ZERO, PdfSolidAngle(0.0)),
        },
    };
    (le, pdf, hit)
}

/// Draws the `j`-th of `n` BSDF-technique samples at `sc`: a lobe and a direction with
/// `Bsdf::sample` (density p_B in solid angle, [`dims::BSDF_LOBE`], [`dims::BSDF_DIRECTION`]),
/// then a ray; if it reaches an emitter (or escapes to the environment), the light technique's
/// density of the same direction is `P(l | x, n) · Light::pdf_li`, the selection pmf evaluated
/// at the same shading point ([`veach_lights::LightSampler::pmf_at`]).
///
/// `None` when the BSDF drew no direction (absorbed, or `wo` below its surface).
#[inline]
pub fn bsdf_technique_sample<S: DirectScene, R: Sampler>(
    scene: &S,
    sc: &ShadingContext,
    sampler: &mut R,
    j: u32,
    n: u32,
) -> Option<BsdfTechniqueSample> {
    bsdf_technique_sample_in(scene, sc, sampler, j, n, None)
}

/// [`bsdf_technique_sample`], the light BVH's node computations at `sc` shared through `memo`
/// if given ([`light_technique_draw_in`]): bit for bit the same sample.
#[inline]
pub(crate) fn bsdf_technique_sample_in<S: DirectScene, R: Sampler>(
    scene: &S,
    sc: &ShadingContext,
    sampler: &mut R,
    j: u32,
    n: u32,
    memo: Option<&mut NodeMemo>,
) -> Option<BsdfTechniqueSample> {
    let uc = sampler.sample_1d(Draw::new(dims::BSDF_LOBE, j, n));
    let u = sampler.sample_2d(Draw::new(dims::BSDF_DIRECTION, j, n));
    let bs = sc.bsdf.sample(sc.wo_local(), uc, u)?;
    let wi = sc.frame.to_world(bs.wi);
    let mut out = BsdfTechniqueSample {
        wi,
        weight: bs.weight,
        value: Vec3::ZERO,
        densities: Densities {
            light: LightPdf::SolidAngle(PdfSolidAngle(0.0)),
            bsdf: bs.pdf,
        },
        hit: None,
        emitter: None,
    };
    if wi.dot(sc.ng) <= 0.0 {
        out.weight = Vec3::ZERO;
        return Some(out);
    }
    let (le, p_l, hit) = emitter_along(scene, sc, wi, memo);
    out.hit = hit;
    out.densities.light = LightPdf::SolidAngle(p_l);
    if p_l.value() > 0.0 {
        out.emitter = match hit {
            Some(h) => h.light,
            None => scene.environment(),
        };
    }
    if le != Vec3::ZERO {
        out.value = bs.weight * le;
    }
    Some(out)
}
