//! Emitters seen directly: camera rays and points on the emitters connected to the camera,
//! combined by multiple importance sampling.
//!
//! What a pixel sees of an emitter directly is `I = ∫_pixel Le(x) dx` over the pixel's raster
//! area (a pixel has area 1), where `Le(x)` is the radiance the camera ray through raster
//! position x finds on the emitter it hits first. Two techniques sample it — for a path of one
//! segment, the strategies (s = 0, t = 2) and (s = 1, t = 1) of bidirectional path tracing
//! (Veach 1997, *Robust Monte Carlo Methods for Light Transport Simulation*, §10.2):
//!
//! * **camera rays.** A pixel sample's ray is uniform over the pixel, density 1 per unit raster
//!   area, and the point y it finds on an emitter carries `Le(y)`.
//! * **splats.** Per sample index, [`SplatPlan`] draws K points on the emitters that a camera ray
//!   can hit (triangles and spheres), each with the light's own technique as seen from the
//!   camera's origin ([`Light::sample_li`], density `p_ω` over solid angle at the camera): the
//!   K draws are spread over the n emitters so that each gets c = K/n of them in expectation
//!   (one each when K = n, stratified over the list of emitters otherwise). A point that is
//!   visible from the camera and projects into the image adds to the pixel it projects to. Its
//!   density per unit raster area is `q(y) = c · p_ω(y) · dω/dA_raster`
//!   ([`PinholeCamera::solid_angle_per_raster_area`]).
//!
//! Per sample index a pixel then has one camera sample of density 1 and splats of density q,
//! combined by the power heuristic (β = 2; Veach & Guibas 1995): the camera ray's emission is
//! weighted by `w_c = 1 / (1 + q²)`, and a splat adds `w_s Le / q = Le · q / (1 + q²)` with
//! `w_s = q² / (1 + q²)`. The weights sum to 1 at every point of every emitter, so the estimate
//! is unbiased; the pixel's mean over its N samples divides both by N.
//!
//! A lamp a tenth of a pixel wide is found by a camera ray with probability 0.1: its pixel's
//! value is `Le` times a Bernoulli draw, a relative variance of 9 per sample. Its splats have
//! q ≈ 10 c per pixel of raster area it covers, so its pixel is lit by the splats, whose error
//! is only how their points fall within it. A large emitter (q ≪ 1) stays the camera rays':
//! the power heuristic makes a rare splat into it add almost nothing.
//!
//! Every splat is a pure function of (seed, sample index, draw k): the splats of sample index
//! s go with the pixels' samples s (a part of a render, [`crate::Part`], renders the splats of
//! its own sample indices), and the film adds them in fixed point, so any thread count gives
//! bitwise the same image. The film's variance layer holds the camera samples' spread only.

use crate::camera::PinholeCamera;
use crate::render::RenderSettings;
use crate::scene::DirectScene;
use glam::Vec3;
use veach_accel::spawn_ray_to;
use veach_lights::{Light, ShadingPoint};
use veach_sampling::{Draw, PixelSampler, SampleKey, dims};

/// How many points on emitters a render connects to the camera per sample index
/// ([`RenderSettings::emitter_splats`]; see the [module documentation](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EmitterSplats {
    /// None: every emitter seen directly is the camera rays' alone.
    Off,
    /// One per emitter that a camera ray can hit (triangle and sphere lights), at most one per
    /// 16 pixels of the image.
    #[default]
    Auto,
    /// This many per sample index (0 is [`EmitterSplats::Off`]).
    PerSample(u32),
}

/// The emitters a render splats and how many draws each sample index makes.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SplatPlan {
    /// Indices into the scene's lights of the emitters a camera ray can hit.
    lights: Vec<u32>,
    /// K, the draws per sample index (0: no splats).
    count: u32,
    /// c = K / n, the draws each emitter gets per sample index in expectation.
    expected: f32,
}

impl SplatPlan {
    /// No splats: camera rays keep all of the emission they see.
    pub(crate) const OFF: SplatPlan = SplatPlan {
        lights: Vec::new(),
        count: 0,
        expected: 0.0,
    };

    /// The plan for `lights` in a `settings.width × settings.height` image.
    pub(crate) fn new(lights: &[Light], settings: &RenderSettings) -> SplatPlan {
        let seen: Vec<u32> = (0..lights.len() as u32)
            .filter(|&i| seeable(&lights[i as usize]))
            .collect();
        let n = seen.len() as u32;
        let pixels = settings.width.max(1) as u64 * settings.height.max(1) as u64;
        let count = match settings.emitter_splats {
            _ if n == 0 => 0,
            EmitterSplats::Off => 0,
            EmitterSplats::Auto => n.min((pixels / 16).clamp(1, u32::MAX as u64) as u32),
            EmitterSplats::PerSample(k) => k,
        };
        if count == 0 {
            return SplatPlan::OFF;
        }
        SplatPlan {
            expected: (count as f64 / n as f64) as f32,
            lights: seen,
            count,
        }
    }

    /// K, the draws per sample index.
    #[inline]
    pub(crate) fn count(&self) -> u32 {
        self.count
    }

    /// The power heuristic's weight `1 / (1 + q²)` of a camera ray from `origin` along `dir`
    /// that hits `light` at `p` first: 1 without splats or for a light that is not splatted.
    #[inline]
    pub(crate) fn camera_weight(
        &self,
        light: &Light,
        camera: &PinholeCamera,
        height: u32,
        dir: Vec3,
        p: Vec3,
    ) -> f32 {
        if self.count == 0 || !seeable(light) {
            return 1.0;
        }
        let pdf = light
            .pdf_li(&ShadingPoint::at(camera.origin()), dir, p)
            .value();
        let q = self.expected * pdf * camera.solid_angle_per_raster_area(dir, height);
        if q.is_finite() {
            1.0 / (1.0 + q * q)
        } else {
            0.0
        }
    }

    /// Draw `k` of sample index `s`: the pixel it lands in (row-major index) and what it adds
    /// there, `Le · q / (1 + q²)`; `None` if it lands outside the image, is occluded, or carries
    /// nothing. Its sampler is the pixel sampler of the pseudo-pixel `W·H + k` (beyond every real
    /// pixel), sample index `s`: the light selection (when K ≠ n) and the point on the light are
    /// its uses [`dims::LIGHT_SELECT`] and [`dims::LIGHT_POINT`], so under Sobol the points one
    /// draw puts on its light over a pixel's samples are one stratified set.
    pub(crate) fn splat<P: PixelSampler, S: DirectScene>(
        &self,
        scene: &S,
        camera: &PinholeCamera,
        settings: &RenderSettings,
        s: u32,
        k: u32,
    ) -> Option<(u32, Vec3)> {
        let n = self.lights.len() as u32;
        let (w, h) = (settings.width.max(1), settings.height.max(1));
        // Pseudo-pixel W·H + k: its linear index is beyond every real pixel's.
        let mut sampler = P::for_sample(&SampleKey {
            seed: settings.seed,
            x: k % w,
            y: h + k / w,
            width: w,
            height: h + self.count.div_ceil(w),
            index: s,
        });
        let slot = if self.count == n {
            k
        } else {
            // Draw k covers the slots [k n/K, (k+1) n/K): every emitter gets K/n in expectation.
            let u = sampler.sample_1d(Draw::once(dims::LIGHT_SELECT)) as f64;
            (((k as f64 + u) * n as f64 / self.count as f64) as u32).min(n - 1)
        };
        let light = &scene.lights()[self.lights[slot as usize] as usize];
        let origin = camera.origin();
        let u = sampler.sample_2d(Draw::once(dims::LIGHT_POINT));
        let ls = light.sample_li(&ShadingPoint::at(origin), u)?;
        let pdf = ls.pdf.solid_angle()?.value();
        let raster = camera.raster(ls.wi, w, h)?;
        let q = self.expected * pdf * camera.solid_angle_per_raster_area(ls.wi, h);
        if !(q > 0.0 && q.is_finite() && ls.distance.is_finite()) {
            return None;
        }
        let (o, d, t_max) = spawn_ray_to(origin, Vec3::ZERO, ls.p, Some(ls.n));
        if scene.occluded(o, d, t_max) {
            return None;
        }
        let value = ls.li * (q / (1.0 + q * q));
        let pixel = (raster.y as u32).min(h - 1) * w + (raster.x as u32).min(w - 1);
        (value.is_finite() && value.max_element() > 0.0).then_some((pixel, value))
    }
}

/// Whether a camera ray can hit `light` at a finite distance (and so the light is splatted).
#[inline]
fn seeable(light: &Light) -> bool {
    matches!(light, Light::Triangle(_) | Light::Sphere(_))
}
