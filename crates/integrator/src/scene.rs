//! What the estimator asks of a scene.

use glam::{Vec2, Vec3};
use veach_bsdf::Bsdf;
use veach_lights::{Light, LightSampler};

/// The closest surface a ray hits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Distance along the (unit) ray direction.
    pub t: f32,
    /// The hit point.
    pub p: Vec3,
    /// Unit geometric normal (either orientation; the estimator flips it toward the viewer).
    pub ng: Vec3,
    /// Index into [`DirectScene::lights`] if the surface is an emitter.
    pub light: Option<u32>,
    /// The scene's own primitive index (for [`DirectScene::surface`]).
    pub primitive: u32,
    /// The scene's own surface coordinates of the hit (e.g. triangle barycentrics b₁, b₂).
    pub uv: Vec2,
}

/// The material at a hit: its BSDF and its shading normal (unit, either orientation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceMaterial {
    /// The BSDF in the local shading frame.
    pub bsdf: Bsdf,
    /// The shading normal (interpolated vertex normal or the geometric one).
    pub ns: Vec3,
}

/// A scene as the direct-lighting estimator and the renderer see it. Implemented by veach for
/// a `veach-scene` scene with an obvhs BVH (`veach::TracedScene`, in the facade), and by any renderer that wants to use veach's
/// estimators on its own geometry (see the crate documentation for an example). All methods
/// are called from many threads.
pub trait DirectScene: Sync {
    /// The closest hit of the ray `origin + t dir`, t > 0 (dir has unit length).
    fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<SurfaceHit>;
    /// Whether anything blocks the open segment `origin + t dir`, 0 < t < `t_max`.
    fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool;
    /// The lights, indexed by [`SurfaceHit::light`] and by the light sampler.
    fn lights(&self) -> &[Light];
    /// The light-selection distribution.
    fn light_sampler(&self) -> &LightSampler;
    /// The index of the environment light that rays escaping the scene see, if any.
    fn environment(&self) -> Option<u32>;
    /// The material at a hit.
    fn surface(&self, hit: &SurfaceHit) -> SurfaceMaterial;
}
