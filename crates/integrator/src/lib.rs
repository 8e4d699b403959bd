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

mod camera;
mod estimator;
mod film;
mod render;
mod scene;
mod shading;
mod technique;
mod weight;

pub use camera::PinholeCamera;
pub use estimator::{DirectEstimate, DirectLighting, OneSampleMis};
pub use film::{Film, PixelStats};
pub use render::{
    DirectEstimator, Progress, RenderSettings, SampleReplay, Strategy, WithEstimator, render,
    render_strategy, replay_sample, replay_strategy,
};
pub use scene::{DirectScene, SurfaceHit, SurfaceMaterial};
pub use shading::ShadingContext;
pub use technique::{
    BsdfTechniqueSample, Densities, LightTechniqueSample, PerTechnique, Technique,
    bsdf_technique_sample, light_technique_sample,
};
pub use weight::{ArithmeticMean, Balance, Cutoff, Maximum, MisWeight, Power, WeightKind};
