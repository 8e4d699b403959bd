//! # veach-integrator
//!
//! The heart of veach: the direct-lighting estimators of Veach & Guibas 1995 ("Optimally
//! Combining Sampling Techniques for Monte Carlo Rendering"), generic over the MIS weighting
//! function, and a deterministic multithreaded tile renderer.
//!
//! Direct illumination at a point x is `L(x, ωo) = ∫ Le(y → x) f(x, ωi, ωo) |cos θi| dωi`.
//! Light sampling draws ωi toward a point on an emitter, BSDF sampling draws it from the BSDF;
//! [`DirectLighting`] combines n_L samples of the first and n_B of the second with any
//! [`MisWeight`] ([`Balance`], [`Power`], [`Maximum`], [`Cutoff`], [`ArithmeticMean`]), and
//! [`OneSampleMis`] chooses one technique per sample.
//!
//! The estimators see the scene through the [`DirectScene`] trait, so another renderer can use
//! them on its own geometry.

//! ## Using the estimators on your own geometry
//!
//! A diffuse plane under a sphere light, checked against the closed form
//! `E = π L sin²θmax`:
//!
//! ```
//! use glam::{Vec2, Vec3};
//! use veach_bsdf::Lambert;
//! use veach_integrator::*;
//! use veach_lights::{Light, LightSampler, SphereLight};
//! use veach_sampling::Pcg32;
//!
//! /// The plane z = 0 (diffuse, albedo 0.5) under a sphere light of radius 0.5 at height 2.
//! struct PlaneUnderSphere {
//!     lights: Vec<Light>,
//!     sampler: LightSampler,
//! }
//!
//! impl DirectScene for PlaneUnderSphere {
//!     fn intersect(&self, o: Vec3, d: Vec3) -> Option<SurfaceHit> {
//!         let c = Vec3::new(0.0, 0.0, 2.0);
//!         let (b, cc) = ((o - c).dot(d), (o - c).length_squared() - 0.25);
//!         let disc = b * b - cc;
//!         if disc >= 0.0 && -b - disc.sqrt() > 0.0 {
//!             let t = -b - disc.sqrt();
//!             let p = o + t * d;
//!             return Some(SurfaceHit { t, p, ng: (p - c).normalize(), light: Some(0), primitive: 1, uv: Vec2::ZERO });
//!         }
//!         let t = -o.z / d.z;
//!         (t > 0.0).then(|| SurfaceHit { t, p: o + t * d, ng: Vec3::Z, light: None, primitive: 0, uv: Vec2::ZERO })
//!     }
//!     fn occluded(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
//!         self.intersect(o, d).is_some_and(|h| h.t < t_max)
//!     }
//!     fn lights(&self) -> &[Light] { &self.lights }
//!     fn light_sampler(&self) -> &LightSampler { &self.sampler }
//!     fn environment(&self) -> Option<u32> { None }
//!     fn surface(&self, hit: &SurfaceHit) -> SurfaceMaterial {
//!         SurfaceMaterial { bsdf: Lambert::new(Vec3::splat(0.5)).into(), ns: hit.ng }
//!     }
//! }
//!
//! let scene = PlaneUnderSphere {
//!     lights: vec![SphereLight::new(Vec3::new(0.0, 0.0, 2.0), 0.5, Vec3::ONE).unwrap().into()],
//!     sampler: LightSampler::uniform(1).unwrap(),
//! };
//! let hit = scene.intersect(Vec3::new(1.0, 0.0, 1.0), Vec3::new(-1.0, 0.0, -1.0).normalize()).unwrap();
//! let material = scene.surface(&hit);
//! let sc = ShadingContext::new(&hit, Vec3::new(1.0, 0.0, 1.0).normalize(), material.bsdf, material.ns);
//! let estimator = DirectLighting { weight: Balance, light_samples: 1, bsdf_samples: 1 };
//! let mut rng = Pcg32::new(1, 2);
//! let n = 20_000;
//! let mean: f32 = (0..n).map(|_| estimator.estimate(&scene, &sc, &mut rng).radiance.x).sum::<f32>() / n as f32;
//! let exact = 0.5 * 0.25 / 4.0; // ρ/π · π L sin²θmax
//! assert!((mean / exact - 1.0).abs() < 0.02, "{mean} vs {exact}");
//! ```

mod camera;
mod estimator;
mod film;
pub mod optimal;
mod path;
mod render;
mod scene;
mod shading;
pub mod splat;
mod technique;
mod weight;

pub use camera::PinholeCamera;
pub use estimator::{DirectEstimate, DirectLighting, OneSampleMis};
pub use film::{Film, FilmError, FilmLayers, FilmSample, Layer, PixelCounts, PixelStats, fixed};
pub use optimal::{BASIS, LIGHT_GROUPS, MisMoments, OptimalWeight, light_group, solve_alpha};
pub use path::{PathTracer, RussianRoulette};
pub use render::{
    AlphaMap, DirectEstimator, OPTIMAL_FOLDS, OPTIMAL_MIN_SAMPLES, Part, Progress, RenderSettings,
    SampleReplay, Strategy, WithEstimator, estimate_alpha, render, render_optimal, render_strategy,
    render_with, replay_sample, replay_strategy,
};
pub use scene::{DirectScene, SurfaceHit, SurfaceMaterial};
pub use shading::ShadingContext;
pub use splat::EmitterSplats;
pub use technique::{
    BsdfTechniqueSample, Densities, LightTechniqueSample, PerTechnique, Technique,
    bsdf_technique_sample, light_group_masses, light_technique_draw, light_technique_sample,
};
pub use weight::{
    ArithmeticMean, Balance, Cutoff, MAXIMUM_TIE_TOLERANCE, Maximum, MisWeight, Power, WeightKind,
};
