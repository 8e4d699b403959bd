//! Choosing one light among many.

use crate::light_bvh::{GlossyLobe, LightBvh, NodeMemo};
use crate::{Light, ShadingPoint};
use std::fmt;
use std::str::FromStr;
use veach_sampling::AliasTable;

/// Which light-selection distribution a [`LightSampler`] is (`veach render --light-sampler`).
///
/// | name      | P(l)                                                   | knows the point |
/// |-----------|--------------------------------------------------------|-----------------|
/// | `uniform` | `1/n`                                                  | no              |
/// | `power`   | `Φ_l / Σ Φ` ([`Light::power`])                         | no              |
/// | `bvh`     | the light BVH's importance product ([`crate::light_bvh`]) | yes          |
/// | `bvh-bsdf` | the same, each importance times a bound of the BRDF's glossy lobe ([`GlossyLobe`]) | yes, and the BSDF |
///
/// The default is `bvh`, measured under the default estimator (MIS balance 1 + 1, Sobol, 64 spp,
/// 8 seeds; `cargo bench --bench variance -- --lights --rows='veach-mis 1+1,…'`): image-wide
/// relMSE 0.79× power selection's on `assets/veach-mis`, 0.51× on the tessellated lecture scene,
/// 0.28× on `assets/parking-lot`, where `bvh-bsdf` reaches 2.17×, 0.64× and 0.28×. The lobe
/// term pays for light-only sampling and on rough glossy receivers, but on sharp lobes it puts
/// the light samples on the light that BSDF sampling already covers, and starves the rest
/// (the two sharpest lecture plates: 2.1× and 2.7× power's relMSE). See the README.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightSelection {
    /// Every light with probability `1/n`.
    Uniform,
    /// Proportional to power.
    Power,
    /// The light BVH of Conty Estevez & Kulla 2018 (the default).
    #[default]
    Bvh,
    /// The light BVH with the BSDF-aware importance of [`GlossyLobe`].
    BvhBsdf,
}

impl LightSelection {
    /// Every selection, in the order of the table above.
    pub const ALL: [LightSelection; 4] = [
        LightSelection::Uniform,
        LightSelection::Power,
        LightSelection::Bvh,
        LightSelection::BvhBsdf,
    ];

    /// The name used on the command line and in reports.
    pub const fn name(self) -> &'static str {
        match self {
            LightSelection::Uniform => "uniform",
            LightSelection::Power => "power",
            LightSelection::Bvh => "bvh",
            LightSelection::BvhBsdf => "bvh-bsdf",
        }
    }
}

impl fmt::Display for LightSelection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A light-selection name that is none of [`LightSelection::ALL`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown light sampler `{0}` (expected one of: uniform, power, bvh, bvh-bsdf)")]
pub struct ParseLightSelectionError(pub String);

impl FromStr for LightSelection {
    type Err = ParseLightSelectionError;

    /// Parses a name of [`LightSelection::ALL`] (ASCII case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        LightSelection::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| ParseLightSelectionError(s.to_string()))
    }
}

/// A discrete distribution over the lights of a scene, from which a direct-lighting estimator
/// picks the one light it samples (and divides by the pmf).
///
/// * [`LightSampler::uniform`]: every light with probability `1/n`.
/// * [`LightSampler::power`]: probability proportional to [`Light::power`], by Walker's alias
///   method ([`AliasTable`]). Lights of zero (or non-finite) power are left out of the table
///   altogether, so they are never chosen and their pmf is exactly 0.
///
/// * [`LightSampler::bvh`]: the light BVH ([`LightBvh`], Conty Estevez & Kulla 2018), whose
///   pmf `P(l | x, n)` depends on the shading point: emitters that face away from it or lie
///   below its horizon get probability 0, nearer and brighter ones more.
///
/// An estimator asks [`LightSampler::sample_at`] and [`LightSampler::pmf_at`], which take the
/// shading point; for uniform and power selection they ignore it and return exactly what
/// [`LightSampler::sample`] and [`LightSampler::pmf`] return. The point-free
/// `sample`/`pmf` of a BVH sampler are power selection (a BVH sampler keeps a power table for
/// callers without a shading point).
///
/// [`LightSampler::pmf_at`] returns exactly the probability with which
/// [`LightSampler::sample_at`] chooses an index at that point (for the power table: its actual
/// probabilities, not the normalised weights), and it is the same f32, bit for bit, as the pmf
/// `sample_at` returns.
#[derive(Clone, Debug)]
pub struct LightSampler {
    kind: Kind,
}

#[derive(Clone, Debug)]
enum Kind {
    Uniform {
        count: usize,
        pmf: f32,
    },
    Power {
        table: AliasTable,
        /// Light index of each table entry.
        light_of_entry: Vec<usize>,
        /// pmf of each light (0 for lights left out of the table).
        pmf: Vec<f32>,
    },
    Bvh {
        bvh: LightBvh,
        /// Power selection, for the point-free `sample` and `pmf`.
        power: Box<LightSampler>,
        /// Whether the importance takes the [`GlossyLobe`] given to `sample_at_lobe`.
        bsdf_aware: bool,
    },
}

impl LightSampler {
    /// Uniform selection among `light_count` lights; `None` if there are none.
    pub fn uniform(light_count: usize) -> Option<Self> {
        if light_count == 0 {
            return None;
        }
        Some(LightSampler {
            kind: Kind::Uniform {
                count: light_count,
                pmf: 1.0 / light_count as f32,
            },
        })
    }

    /// Selection proportional to each light's [`Light::power`]; a light of zero (or non-finite)
    /// power gets pmf 0. `None` if there are no lights or none has positive power.
    pub fn power(lights: &[Light]) -> Option<Self> {
        let mut weights = Vec::with_capacity(lights.len());
        let mut light_of_entry = Vec::with_capacity(lights.len());
        for (i, l) in lights.iter().enumerate() {
            let w = l.power();
            if w > 0.0 && w.is_finite() {
                weights.push(w);
                light_of_entry.push(i);
            }
        }
        let table = AliasTable::new(&weights)?;
        let mut pmf = vec![0.0f32; lights.len()];
        for (entry, &light) in light_of_entry.iter().enumerate() {
            pmf[light] = table.pmf(entry);
        }
        Some(LightSampler {
            kind: Kind::Power {
                table,
                light_of_entry,
                pmf,
            },
        })
    }

    /// The light BVH over `lights` ([`LightBvh::new`]); `None` if no light has positive,
    /// finite power.
    pub fn bvh(lights: &[Light]) -> Option<Self> {
        Self::bvh_with(lights, false)
    }

    /// The light BVH over `lights` whose importance takes the BRDF's lobe into account where
    /// the estimator passes one ([`LightSampler::sample_at_lobe`], [`GlossyLobe`]); `None` as
    /// for [`LightSampler::bvh`].
    pub fn bvh_bsdf(lights: &[Light]) -> Option<Self> {
        Self::bvh_with(lights, true)
    }

    fn bvh_with(lights: &[Light], bsdf_aware: bool) -> Option<Self> {
        let bvh = LightBvh::new(lights)?;
        let power = Box::new(LightSampler::power(lights)?);
        Some(LightSampler {
            kind: Kind::Bvh {
                bvh,
                power,
                bsdf_aware,
            },
        })
    }

    /// The sampler of kind `selection` over `lights`; `None` if there are no lights (uniform)
    /// or none with positive, finite power (power, bvh).
    pub fn new(selection: LightSelection, lights: &[Light]) -> Option<Self> {
        match selection {
            LightSelection::Uniform => LightSampler::uniform(lights.len()),
            LightSelection::Power => LightSampler::power(lights),
            LightSelection::Bvh => LightSampler::bvh(lights),
            LightSelection::BvhBsdf => LightSampler::bvh_bsdf(lights),
        }
    }

    /// Which selection this is.
    pub fn selection(&self) -> LightSelection {
        match &self.kind {
            Kind::Uniform { .. } => LightSelection::Uniform,
            Kind::Power { .. } => LightSelection::Power,
            Kind::Bvh {
                bsdf_aware: false, ..
            } => LightSelection::Bvh,
            Kind::Bvh {
                bsdf_aware: true, ..
            } => LightSelection::BvhBsdf,
        }
    }

    /// The number of lights the sampler chooses among (including those of pmf 0).
    pub fn light_count(&self) -> usize {
        match &self.kind {
            Kind::Uniform { count, .. } => *count,
            Kind::Power { pmf, .. } => pmf.len(),
            Kind::Bvh { bvh, .. } => bvh.light_count(),
        }
    }

    /// Chooses a light for the shading point `sp` from one uniform `u` ∈ [0, 1) (clamped):
    /// `(index, P(index | sp))`. Uniform and power selection ignore `sp` (the result of
    /// [`LightSampler::sample`]); the BVH returns `None` also where no light can light `sp`
    /// (every emitter faces away or lies below the horizon of `sp.n`).
    #[inline]
    pub fn sample_at(&self, sp: &ShadingPoint, u: f32) -> Option<(usize, f32)> {
        self.sample_at_lobe(sp, None, u)
    }

    /// The probability that [`LightSampler::sample_at`] returns `index` at `sp` (0 out of
    /// range), bit for bit the pmf `sample_at` returns with it.
    #[inline]
    pub fn pmf_at(&self, sp: &ShadingPoint, index: usize) -> f32 {
        self.pmf_at_lobe(sp, None, index)
    }

    /// The light BVH and the lobe its importance takes (`lobe` for `bvh-bsdf`, `None` for
    /// `bvh`), or `None` for a selection without a tree.
    #[inline]
    fn tree<'a>(
        &'a self,
        lobe: Option<&'a GlossyLobe>,
    ) -> Option<(&'a LightBvh, Option<&'a GlossyLobe>)> {
        match &self.kind {
            Kind::Bvh {
                bvh, bsdf_aware, ..
            } => Some((bvh, if *bsdf_aware { lobe } else { None })),
            _ => None,
        }
    }

    /// [`LightSampler::sample_at`] for a receiver whose BRDF has the glossy `lobe` (the
    /// estimator's [`GlossyLobe`], `None` for a BRDF without one): only `bvh-bsdf` uses it
    /// ([`LightBvh::sample_lobe`]); every other selection returns exactly `sample_at`'s result.
    #[inline]
    pub fn sample_at_lobe(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
    ) -> Option<(usize, f32)> {
        match self.tree(lobe) {
            Some((bvh, lobe)) => bvh.sample_lobe(sp, lobe, u),
            None => self.sample(u),
        }
    }

    /// [`LightSampler::sample_at_lobe`] sharing the light BVH's node computations at `sp` and
    /// `lobe` through `memo` ([`NodeMemo`]); bit for bit the same result.
    #[inline]
    pub fn sample_at_lobe_memo(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
        memo: &mut NodeMemo,
    ) -> Option<(usize, f32)> {
        match self.tree(lobe) {
            Some((bvh, lobe)) => bvh.sample_lobe_memo(sp, lobe, u, memo),
            None => self.sample(u),
        }
    }

    /// The light group of light `index`, for a control variate per group of lights (optimal
    /// MIS): with the light BVH, its [cluster](crate::light_bvh#clusters) (`None` for lights at
    /// infinity and lights never chosen); with power and uniform selection, the light's index
    /// itself (lights in the order of the scene). A consumer with G groups keeps groups
    /// `0 … G − 2` and merges the rest, `None` included, into the last.
    #[inline]
    pub fn light_group(&self, index: usize) -> Option<u32> {
        match &self.kind {
            Kind::Bvh { bvh, .. } => bvh.cluster(index).map(|k| k as u32),
            _ => Some(index as u32),
        }
    }

    /// `out[g]` = the probability that the draw at `sp` (with `lobe`) falls in light group g
    /// ([`LightSampler::light_group`]), for `g < out.len()`: the light BVH's cluster masses
    /// ([`crate::LightBvh::cluster_masses_lobe`]), otherwise the lights' pmfs. What the draws
    /// of groups `≥ out.len()`, of no group and of no light add up to is `1 − Σ out`.
    #[inline]
    pub fn group_masses_at_lobe(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        out: &mut [f32],
        memo: &mut NodeMemo,
    ) {
        match self.tree(lobe) {
            Some((bvh, lobe)) => bvh.cluster_masses_lobe(sp, lobe, out, memo),
            None => {
                for (l, mass) in out.iter_mut().enumerate() {
                    *mass = self.pmf(l);
                }
            }
        }
    }

    /// The light group ([`LightSampler::light_group`]) that the draw of `u` at `sp` (with
    /// `lobe`) falls in, also where it chooses no light: the light BVH's draw stopped at a node
    /// whose children all have importance 0 belongs to the root lane it took
    /// ([`crate::LightBvh::cluster_of_draw_lobe`]). `None`: no group (a light at infinity, a draw
    /// stopped at the root, no light at all).
    #[inline]
    pub fn group_of_draw_at_lobe(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        u: f32,
        memo: &mut NodeMemo,
    ) -> Option<u32> {
        match self.tree(lobe) {
            Some((bvh, lobe)) => bvh
                .cluster_of_draw_lobe(sp, lobe, u, memo)
                .map(|k| k as u32),
            None => self.sample(u).map(|(l, _)| l as u32),
        }
    }

    /// The probability that [`LightSampler::sample_at_lobe`] returns `index` at `sp` with
    /// `lobe`, bit for bit the pmf it returns with it.
    #[inline]
    pub fn pmf_at_lobe(&self, sp: &ShadingPoint, lobe: Option<&GlossyLobe>, index: usize) -> f32 {
        match self.tree(lobe) {
            Some((bvh, lobe)) => bvh.pmf_lobe(sp, lobe, index),
            None => self.pmf(index),
        }
    }

    /// [`LightSampler::pmf_at_lobe`] sharing the light BVH's node computations at `sp` and
    /// `lobe` through `memo` ([`NodeMemo`]); bit for bit the same result.
    #[inline]
    pub fn pmf_at_lobe_memo(
        &self,
        sp: &ShadingPoint,
        lobe: Option<&GlossyLobe>,
        index: usize,
        memo: &mut NodeMemo,
    ) -> f32 {
        match self.tree(lobe) {
            Some((bvh, lobe)) => bvh.pmf_lobe_memo(sp, lobe, index, memo),
            None => self.pmf(index),
        }
    }

    /// Chooses a light from one uniform `u` ∈ [0, 1) (values outside are clamped), without a
    /// shading point: returns (index, pmf(index)). `None` only for a NaN `u`. A BVH sampler
    /// answers with power selection here; estimators call [`LightSampler::sample_at`].
    #[inline]
    pub fn sample(&self, u: f32) -> Option<(usize, f32)> {
        if u.is_nan() {
            return None;
        }
        let u = u.clamp(0.0, 1.0);
        match &self.kind {
            Kind::Uniform { count, pmf } => {
                let i = ((u as f64 * *count as f64) as usize).min(count - 1);
                Some((i, *pmf))
            }
            Kind::Power {
                table,
                light_of_entry,
                pmf,
            } => {
                let (entry, _) = table.sample(u);
                let light = light_of_entry[entry];
                Some((light, pmf[light]))
            }
            Kind::Bvh { power, .. } => power.sample(u),
        }
    }

    /// The probability that [`LightSampler::sample`] returns `index` (0 out of range); a BVH
    /// sampler's power-selection pmf. Estimators call [`LightSampler::pmf_at`].
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        match &self.kind {
            Kind::Uniform { count, pmf } => {
                if index < *count {
                    *pmf
                } else {
                    0.0
                }
            }
            Kind::Power { pmf, .. } => pmf.get(index).copied().unwrap_or(0.0),
            Kind::Bvh { power, .. } => power.pmf(index),
        }
    }
}
