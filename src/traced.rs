//! Where a loaded scene meets the accelerator: a `veach-scene` [`Scene`] with its obvhs BVH and
//! its analytic spheres, as the [`DirectScene`] that the estimators of `veach-integrator` and
//! `veach render` trace. The integrator itself knows no loader and no format.
//!
//! Materials with [`AlphaMode::Mask`] cut holes in their triangles for every ray — camera,
//! BSDF-sampled and shadow rays — through the BVH's filtered queries
//! ([`Bvh::intersect_filtered`], [`Bvh::occluded_filtered`]); scenes without such a material use
//! the unfiltered queries. Normal maps tilt the shading normal ([`veach_scene::Material::mapped_normal`]).
//! Analytic spheres have no texture coordinates: their materials are opaque and unmapped.

use glam::{Vec2, Vec3};
use std::time::{Duration, Instant};
use veach_accel::{Bvh, Ray, Spheres};
use veach_integrator::{DirectScene, SurfaceHit, SurfaceMaterial};
use veach_lights::{Light, LightSampler, LightSelection};
use veach_scene::{AlphaMode, Scene};

/// A loaded scene, its triangles in an obvhs CWBVH, its analytic spheres tested one by one
/// (scenes have a handful), and its light selection ([`LightSelection`]: power-proportional
/// by [`TracedScene::new`], any by [`TracedScene::with_light_selection`]).
pub struct TracedScene {
    /// The scene.
    pub scene: Scene,
    /// The BVH over `scene.triangles` (hit indices are in the scene's order).
    pub bvh: Bvh,
    sampler: LightSampler,
    environment: Option<u32>,
    /// Some material is [`AlphaMode::Mask`]: rays use the filtered BVH queries.
    masked: bool,
    /// The analytic spheres (`scene.spheres`, same order), four per SIMD test.
    spheres: Spheres,
    /// Wall time of the BVH build.
    pub build_time: Duration,
}

/// Why a scene cannot be traced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoLightError;

impl std::fmt::Display for NoLightError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the scene has no light with positive power")
    }
}

impl std::error::Error for NoLightError {}

impl TracedScene {
    /// Builds the BVH and a power-proportional light sampler. Fails only if no light has
    /// positive power.
    pub fn new(scene: Scene) -> Result<Self, NoLightError> {
        Self::with_light_selection(scene, LightSelection::Power)
    }

    /// Builds the BVH and the light sampler of kind `selection` ([`LightSampler::new`]).
    /// Fails only if no light has positive power.
    pub fn with_light_selection(
        scene: Scene,
        selection: LightSelection,
    ) -> Result<Self, NoLightError> {
        let start = Instant::now();
        let bvh = Bvh::build(&scene.triangles);
        let build_time = start.elapsed();
        // Every selection needs a light of positive power (uniform selection too: a scene
        // without one renders black).
        LightSampler::power(&scene.lights).ok_or(NoLightError)?;
        let sampler = LightSampler::new(selection, &scene.lights).ok_or(NoLightError)?;
        let environment = scene
            .lights
            .iter()
            .position(|l| l.is_environment())
            .map(|i| i as u32);
        let masked = scene
            .materials
            .iter()
            .any(|m| matches!(m.alpha_mode, AlphaMode::Mask { .. }));
        let spheres = Spheres::new(
            &scene
                .spheres
                .iter()
                .map(|s| (s.center, s.radius))
                .collect::<Vec<_>>(),
        );
        Ok(TracedScene {
            spheres,
            scene,
            bvh,
            sampler,
            environment,
            masked,
            build_time,
        })
    }

    fn triangle_count(&self) -> u32 {
        self.scene.triangles.len() as u32
    }

    /// Whether some material cuts out holes ([`AlphaMode::Mask`]), so that rays take the
    /// filtered BVH queries.
    pub fn has_cut_outs(&self) -> bool {
        self.masked
    }

    /// The alpha test of a hit on triangle `prim` at barycentrics `(b1, b2)`: `false` where its
    /// material is cut out.
    #[inline]
    fn solid(&self, prim: u32, b1: f32, b2: f32) -> bool {
        let Some(info) = self.scene.triangle_info.get(prim as usize) else {
            return true;
        };
        match self.scene.materials.get(info.material as usize) {
            Some(m) => !m.is_cut_out(&self.scene.textures, info.uvs_at(Vec2::new(b1, b2))),
            None => true,
        }
    }

    /// The closest triangle hit, alpha-tested when the scene has cut-outs.
    #[inline]
    fn triangle_hit(&self, ray: &Ray) -> Option<veach_accel::Hit> {
        if self.masked {
            self.bvh
                .intersect_filtered(ray, &|p, b1, b2| self.solid(p, b1, b2))
        } else {
            self.bvh.intersect(ray)
        }
    }
}

impl DirectScene for TracedScene {
    fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        let mut best = self.triangle_hit(&Ray::infinite(origin, dir)).map(|h| {
            let tri = &self.scene.triangles[h.prim as usize];
            let b = Vec2::new(h.b1, h.b2);
            SurfaceHit {
                t: h.t,
                p: h.point(tri),
                ng: (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize_or_zero(),
                light: self.scene.triangle_info[h.prim as usize].light,
                primitive: h.prim,
                uv: b,
            }
        });
        let t_best = best.map_or(f32::INFINITY, |b| b.t);
        if let Some((i, t)) = self.spheres.closest(origin, dir, t_best) {
            let s = &self.scene.spheres[i as usize];
            let n = (origin + t * dir - s.center).normalize_or_zero();
            best = Some(SurfaceHit {
                t,
                p: s.center + n * s.radius,
                ng: n,
                light: s.light,
                primitive: self.triangle_count() + i,
                uv: Vec2::ZERO,
            });
        }
        best
    }

    fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        self.spheres.occluded(origin, dir, t_max)
            || if self.masked {
                self.bvh
                    .occluded_filtered(origin, dir, t_max, &|p, b1, b2| self.solid(p, b1, b2))
            } else {
                self.bvh.occluded(origin, dir, t_max)
            }
    }

    fn lights(&self) -> &[Light] {
        &self.scene.lights
    }

    fn light_sampler(&self) -> &LightSampler {
        &self.sampler
    }

    fn environment(&self) -> Option<u32> {
        self.environment
    }

    fn surface(&self, hit: &SurfaceHit) -> SurfaceMaterial {
        let n_tri = self.triangle_count();
        if hit.primitive < n_tri {
            let i = hit.primitive as usize;
            let info = &self.scene.triangle_info[i];
            let ns = info.normal_at(hit.uv);
            let ns = match self.scene.materials.get(info.material as usize) {
                Some(m) if m.normal_texture.is_some() => m.mapped_normal(
                    &self.scene.textures,
                    &self.scene.triangles[i],
                    &info.uvs,
                    hit.uv,
                    ns,
                ),
                _ => ns,
            };
            SurfaceMaterial {
                bsdf: self.scene.triangle_bsdf(i, hit.uv),
                ns,
            }
        } else {
            let s = &self.scene.spheres[(hit.primitive - n_tri) as usize];
            let bsdf = match self.scene.materials.get(s.material as usize) {
                Some(m) => m.bsdf_at(&self.scene.textures, [Vec2::ZERO; 2]),
                None => veach_bsdf::Lambert::new(Vec3::splat(0.5)).into(),
            };
            SurfaceMaterial { bsdf, ns: hit.ng }
        }
    }
}
