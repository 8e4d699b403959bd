//! A unidirectional path tracer with multiple importance sampling at every vertex (Veach 1997,
//! §9.2 and ch. 10; pbrt-v4's `PathIntegrator`).
//!
//! At each vertex x_k of a path the two techniques of direct lighting meet again: n_L light
//! samples (next-event estimation) and n_B BSDF samples, weighted by the same [`MisWeight`]
//! as [`crate::DirectLighting`]. The first BSDF sample both is the BSDF technique's sample and
//! continues the path, so the emission that a BSDF-sampled ray finds is counted exactly once,
//! MIS-weighted against next-event estimation at the vertex the ray left. With `n_B = 0` the
//! path continues with a BSDF sample of its own (dimensions of BSDF sample 0) whose emission is
//! not counted — next-event estimation alone accounts for every light, as in pure light
//! sampling. No lobe is ever treated as specular: the weights see the densities as they are.
//!
//! ## Russian roulette
//! From depth [`RussianRoulette::start_depth`] on, the path survives a vertex with probability
//! `q = min(q_max, max_c β_c)` (β: the path throughput) and its throughput is divided by `q`,
//! which keeps the estimator unbiased (Arvo & Kirk 1990). `q` divides the throughput only: it
//! never enters an MIS density. `q_max < 1` makes even an unbounded path in a white furnace end
//! with probability 1.

use crate::estimator::DirectEstimate;
use crate::scene::DirectScene;
use crate::shading::ShadingContext;
use crate::technique::{
    PerTechnique, Technique, bsdf_technique_sample_in, light_technique_draw_in,
};
use crate::weight::MisWeight;
use glam::{Vec2, Vec3};
use veach_lights::NodeMemo;
use veach_sampling::{Draw, Sampler, dims};

/// Russian-roulette settings of the path tracer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RussianRoulette {
    /// The first depth (number of path segments after the camera ray) at which a path may be
    /// terminated: 1 means right after the first bounce's lighting.
    pub start_depth: u32,
    /// The largest survival probability q_max ∈ (0, 1].
    pub max_survival: f32,
}

impl Default for RussianRoulette {
    /// From depth 3 on, survival `min(0.95, max β)`.
    fn default() -> Self {
        RussianRoulette {
            start_depth: 3,
            max_survival: 0.95,
        }
    }
}

/// A path tracer estimating all light reflected at a shading point (every bounce), with MIS
/// between next-event estimation and BSDF sampling at every vertex.
#[derive(Clone, Copy, Debug)]
pub struct PathTracer<W: MisWeight> {
    /// The MIS weighting function, used at every vertex.
    pub weight: W,
    /// n_L, light samples per vertex.
    pub light_samples: u32,
    /// n_B, BSDF samples per vertex (the first continues the path).
    pub bsdf_samples: u32,
    /// The most bounces of light a path may carry: 1 is direct lighting only, `None` unbounded
    /// (ended by Russian roulette or by escaping the scene).
    pub max_depth: Option<u32>,
    /// Russian roulette.
    pub roulette: RussianRoulette,
}

/// A [`Sampler`] whose draws are shifted to the dimensions of path vertex `depth`
/// (`depth · dims::PER_VERTEX` added to every dimension): every vertex gets its own.
struct VertexSampler<'a, R> {
    inner: &'a mut R,
    offset: u32,
}

impl<R: Sampler> Sampler for VertexSampler<'_, R> {
    #[inline]
    fn sample_1d(&mut self, draw: Draw) -> f32 {
        self.inner.sample_1d(Draw {
            dimension: draw.dimension + self.offset,
            ..draw
        })
    }

    #[inline]
    fn sample_2d(&mut self, draw: Draw) -> Vec2 {
        self.inner.sample_2d(Draw {
            dimension: draw.dimension + self.offset,
            ..draw
        })
    }
}

impl<W: MisWeight> PathTracer<W> {
    /// Estimates the radiance reflected toward `sc.wo` over all paths through `sc` (the
    /// emission of `sc` itself is the caller's, as for direct lighting). The per-technique
    /// layers hold the weighted and unweighted contributions of each technique summed over all
    /// vertices, each scaled by the path throughput: `weighted.light + weighted.bsdf =
    /// radiance`.
    pub fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        let n = PerTechnique::new(self.light_samples as f32, self.bsdf_samples as f32);
        let max_depth = self.max_depth.unwrap_or(u32::MAX);
        let q_max = self.roulette.max_survival.clamp(f32::MIN_POSITIVE, 1.0);
        let mut beta = Vec3::ONE;
        let mut sc = *sc;
        let mut depth = 0u32;
        while depth < max_depth {
            if !sc.sees_viewer() {
                break;
            }
            let mut vs = VertexSampler {
                inner: &mut *sampler,
                offset: depth * dims::PER_VERTEX,
            };
            // One shading point: where the selection walks the light BVH several times, the
            // walks share their nodes.
            let mut memo_store;
            let mut memo = if self.light_samples + self.bsdf_samples > 2 {
                memo_store = NodeMemo::default();
                Some(&mut memo_store)
            } else {
                None
            };
            for j in 0..self.light_samples {
                let drawn = light_technique_draw_in(
                    scene,
                    &sc,
                    &mut vs,
                    j,
                    self.light_samples,
                    memo.as_deref_mut(),
                );
                let Ok(s) = drawn else {
                    continue;
                };
                if s.value == Vec3::ZERO {
                    continue;
                }
                let w = self.weight.weight(Technique::Light, &s.densities, &n);
                out.weighted.light += beta * s.value * (w / n.light);
                out.unweighted.light += beta * s.value / n.light;
            }
            let mut next = None;
            for j in 0..self.bsdf_samples {
                let drawn = bsdf_technique_sample_in(
                    scene,
                    &sc,
                    &mut vs,
                    j,
                    self.bsdf_samples,
                    memo.as_deref_mut(),
                );
                let Some(s) = drawn else {
                    continue;
                };
                if j == 0 {
                    next = Some(s);
                }
                if s.value == Vec3::ZERO {
                    continue;
                }
                let w = self.weight.weight(Technique::Bsdf, &s.densities, &n);
                out.weighted.bsdf += beta * s.value * (w / n.bsdf);
                out.unweighted.bsdf += beta * s.value / n.bsdf;
            }
            depth += 1;
            if depth >= max_depth {
                break;
            }
            if self.bsdf_samples == 0 {
                next = bsdf_technique_sample_in(scene, &sc, &mut vs, 0, 1, memo);
            }
            let Some(s) = next else { break };
            let Some(hit) = s.hit else { break };
            beta *= s.weight;
            if depth >= self.roulette.start_depth {
                let q = beta.max_element().min(q_max);
                let u = vs.sample_1d(Draw::once(dims::ROULETTE));
                if !(u < q) {
                    break;
                }
                beta /= q;
            }
            if beta == Vec3::ZERO || !beta.is_finite() {
                break;
            }
            let material = scene.surface(&hit);
            sc = ShadingContext::new(&hit, -s.wi, material.bsdf, material.ns);
        }
        out.radiance = out.weighted.light + out.weighted.bsdf;
        out
    }
}
