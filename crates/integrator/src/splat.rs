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
//! * **splats.** Per sample index, the renderer draws K points on the emitters that a camera
//!   ray can hit (triangles and spheres), each with the light's own technique as seen from the
//!   camera's origin ([`Light::sample_li`], density `p_ω` over solid angle at the camera). The
//!   K draws are shared equally, c = K/n each in expectation (stratified), among the n emitters
//!   that face the camera and whose projection overlaps the image; the others get none and are
//!   the camera rays' alone, which is unbiased for any emitter. (Shares `∝ min(1, 1/A)`, A the
//!   emitter's raster area, were measured worse on `assets/parking-lot`: relMSE 6.8·10⁻⁴ against
//!   3.0·10⁻⁴ in its emitter pixels at K = 8192, 256 spp, 3 seeds.) A point that is visible
//!   from the camera and projects into the image adds to the pixel it projects to. Its density
//!   per unit raster area is `q(y) = c · p_ω(y) · dω/dA_raster`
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
//! Every splat is a pure function of (seed, sample index, draw k), and the splats of sample
//! index s are part of every pixel's sample s: the renderer sums those that land in a pixel in
//! the order of k and adds them to the emission of the pixel's sample s before the film rounds
//! it. So any thread count or pass size gives bitwise the same image, a part of a render
//! ([`crate::Part`]) renders the splats of its own sample indices, and the film's variance is
//! that of a sample index's whole estimate, camera ray and splats (the samples of one pixel stay
//! independent; those of neighbouring pixels share the splats of their index).

use crate::camera::PinholeCamera;
use crate::render::RenderSettings;
use crate::scene::DirectScene;
use glam::{Vec2, Vec3};
use veach_accel::spawn_ray_to;
use veach_lights::{Light, ShadingPoint};
use veach_sampling::{Draw, PixelSampler, SampleKey, dims};

/// The light selection of an emitter splat's sampler: vertex 1's.
const SPLAT_SELECT: u32 = dims::LIGHT_SELECT + dims::PER_VERTEX;
/// The point on the light of an emitter splat's sampler: vertex 1's.
const SPLAT_POINT: u32 = dims::LIGHT_POINT + dims::PER_VERTEX;

/// How many points on emitters a render connects to the camera per sample index
/// ([`RenderSettings::emitter_splats`]; see the [module documentation](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EmitterSplats {
    /// None: every emitter seen directly is the camera rays' alone.
    Off,
    /// [`AUTO_PER_EMITTER`] per emitter in view, at most one per [`AUTO_PIXELS_PER_SPLAT`]
    /// pixels of the image.
    #[default]
    Auto,
    /// This many per sample index (0 is [`EmitterSplats::Off`]), shared equally among the
    /// emitters in view: triangle and sphere lights in front of the camera that face it and
    /// whose projection overlaps the image.
    PerSample(u32),
}

/// [`EmitterSplats::Auto`]: draws per sample index and emitter in view (fewer if the image's
/// pixels cap them).
pub const AUTO_PER_EMITTER: u32 = 16;

/// [`EmitterSplats::Auto`]: the image's pixels per draw, at most (a draw costs about one
/// shadow ray, a pixel sample several rays).
pub const AUTO_PIXELS_PER_SPLAT: u32 = 4;

/// The emitters a render splats and how many draws each sample index makes.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SplatPlan {
    /// Indices into the scene's lights of the emitters in view, which get the draws.
    lights: Vec<u32>,
    /// Per light of the scene: whether it is among `lights`.
    in_view: Vec<bool>,
    /// c = K / n, the draws each emitter in view gets per sample index in expectation.
    expected: f32,
    /// K, the draws per sample index (0: no splats).
    count: u32,
}

impl SplatPlan {
    /// No splats: camera rays keep all of the emission they see.
    pub(crate) const OFF: SplatPlan = SplatPlan {
        lights: Vec::new(),
        in_view: Vec::new(),
        expected: 0.0,
        count: 0,
    };

    /// The plan for `lights` seen through `camera` in a `settings.width × settings.height`
    /// image.
    pub(crate) fn new(
        lights: &[Light],
        camera: &PinholeCamera,
        settings: &RenderSettings,
    ) -> SplatPlan {
        if settings.emitter_splats == EmitterSplats::Off {
            return SplatPlan::OFF;
        }
        let (w, h) = (settings.width.max(1), settings.height.max(1));
        let chosen: Vec<u32> = (0..lights.len() as u32)
            .filter(|&i| in_view(&lights[i as usize], camera, w, h))
            .collect();
        let n = chosen.len() as u64;
        let pixels = w as u64 * h as u64;
        let count = match settings.emitter_splats {
            _ if n == 0 => 0,
            EmitterSplats::Off => 0,
            EmitterSplats::Auto => {
                let most = (pixels / AUTO_PIXELS_PER_SPLAT as u64).max(1);
                (AUTO_PER_EMITTER as u64 * n).min(most).min(u32::MAX as u64) as u32
            }
            EmitterSplats::PerSample(k) => k,
        };
        if count == 0 {
            return SplatPlan::OFF;
        }
        let mut in_view = vec![false; lights.len()];
        for &i in &chosen {
            in_view[i as usize] = true;
        }
        SplatPlan {
            lights: chosen,
            in_view,
            expected: (count as f64 / n as f64) as f32,
            count,
        }
    }

    /// K, the draws per sample index.
    #[inline]
    pub(crate) fn count(&self) -> u32 {
        self.count
    }

    /// The power heuristic's weight `1 / (1 + q²)` of a camera ray from `origin` along `dir`
    /// that hits light number `index` at `p` first: 1 without splats or for a light without
    /// draws.
    #[inline]
    pub(crate) fn camera_weight(
        &self,
        index: u32,
        light: &Light,
        camera: &PinholeCamera,
        height: u32,
        dir: Vec3,
        p: Vec3,
    ) -> f32 {
        if !self.in_view.get(index as usize).copied().unwrap_or(false) {
            return 1.0;
        }
        let c = self.expected;
        let pdf = light
            .pdf_li(&ShadingPoint::at(camera.origin()), dir, p)
            .value();
        let q = c * pdf * camera.solid_angle_per_raster_area(dir, height);
        if q.is_finite() {
            1.0 / (1.0 + q * q)
        } else {
            0.0
        }
    }

    /// Draw `k` of sample index `s`: the pixel it lands in (row-major index) and what it adds
    /// there, `Le · q / (1 + q²)`; `None` if it lands outside the image, is occluded, or carries
    /// nothing. Its sampler is the pixel sampler of the pseudo-pixel `W·H + k` (beyond every real
    /// pixel), sample index `s`: the light selection and the point on the light are the uses
    /// [`dims::LIGHT_SELECT`] and [`dims::LIGHT_POINT`] of path vertex 1 (offset by
    /// [`dims::PER_VERTEX`]), so under Sobol the points one draw puts on its lights over a
    /// pixel's samples are one stratified set, the selection and the point a (1, m, 3)-net.
    /// (Vertex 0's single draws would be coordinates of the camera's point, which a splat has
    /// no jitter to stratify against: `veach_sampling::sobol`.)
    pub(crate) fn splat<P: PixelSampler, S: DirectScene>(
        &self,
        scene: &S,
        camera: &PinholeCamera,
        settings: &RenderSettings,
        s: u32,
        k: u32,
    ) -> Option<(u32, Vec3)> {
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
        // Draw k takes the emitters [k n/K, (k+1) n/K) of the list: each gets c = K/n draws in
        // expectation.
        let n = self.lights.len() as f64;
        let u = sampler.sample_1d(Draw::once(SPLAT_SELECT)) as f64;
        let slot = (((k as f64 + u) * n / self.count as f64) as usize).min(self.lights.len() - 1);
        let index = self.lights[slot];
        let light = &scene.lights()[index as usize];
        let origin = camera.origin();
        let u = sampler.sample_2d(Draw::once(SPLAT_POINT));
        let ls = light.sample_li(&ShadingPoint::at(origin), u)?;
        let pdf = ls.pdf.solid_angle()?.value();
        if !(ls.li.max_element() > 0.0) {
            return None;
        }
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

/// Whether `light` gets draws: a triangle or sphere light in front of the camera, facing it (a
/// one-sided triangle), whose projection overlaps the image (a triangle's projection is the
/// triangle of its projected vertices; a sphere's is bounded by a square of twice the radius of
/// the disc of its raster area). Any other light is the camera rays' alone.
fn in_view(light: &Light, camera: &PinholeCamera, w: u32, h: u32) -> bool {
    let origin = camera.origin();
    let bounds = match light {
        Light::Triangle(t) => {
            if !t.is_lit_from(origin) {
                return false;
            }
            let [a, b, c] = t.vertices().map(|v| camera.project(v - origin, w, h));
            let (Some(a), Some(b), Some(c)) = (a, b, c) else {
                return false;
            };
            (a.min(b).min(c), a.max(b).max(c))
        }
        Light::Sphere(sp) => {
            if sp.is_inside(origin) {
                return false;
            }
            let to = sp.center() - origin;
            let Some(centre) = camera.project(to, w, h) else {
                return false;
            };
            let jacobian = camera.solid_angle_per_raster_area(to.normalize(), h);
            let area = sp.solid_angle(origin) / jacobian;
            let r = Vec2::splat(2.0 * (area / std::f32::consts::PI).sqrt());
            (centre - r, centre + r)
        }
        _ => return false,
    };
    let (lo, hi) = bounds;
    hi.x >= 0.0 && hi.y >= 0.0 && lo.x <= w as f32 && lo.y <= h as f32
}
