//! The tile renderer: rayon over tiles, one random stream per (pixel, sample).

use crate::camera::PinholeCamera;
use crate::estimator::{DirectEstimate, DirectLighting, OneSampleMis};
use crate::film::{Film, FilmLayers, FilmSample};
use crate::optimal::{LIGHT_GROUPS, MisMoments, OptimalWeight, solve_alpha};
use crate::path::{PathTracer, RussianRoulette};
use crate::scene::{DirectScene, SurfaceHit};
use crate::shading::ShadingContext;
use crate::splat::{EmitterSplats, SplatPlan};
use crate::weight::{ArithmeticMean, Balance, Cutoff, Maximum, MisWeight, Power, WeightKind};
use glam::Vec3;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use veach_sampling::{
    Draw, IndependentSampler, PixelSampler, SampleKey, Sampler, SamplerKind, SobolSampler, dims,
};

/// Something that estimates direct lighting at a shading point: [`DirectLighting`] or
/// [`OneSampleMis`], each monomorphised over its weight.
pub trait DirectEstimator: Sync {
    /// One estimate at `sc`, drawing its sample points from `sampler`.
    fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate;
}

impl<W: MisWeight> DirectEstimator for DirectLighting<W> {
    #[inline]
    fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        DirectLighting::estimate(self, scene, sc, sampler)
    }
}

impl<W: MisWeight> DirectEstimator for PathTracer<W> {
    #[inline]
    fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        PathTracer::estimate(self, scene, sc, sampler)
    }
}

impl<W: MisWeight> DirectEstimator for OneSampleMis<W> {
    #[inline]
    fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        OneSampleMis::estimate(self, scene, sc, sampler)
    }
}

/// Part `index` of `count` of a render split by sample index: for every pixel, the samples
/// `index·spp/count .. (index+1)·spp/count` (integer division) of the whole render's `spp`.
/// The parts of one render are disjoint and cover `0..spp`; each sample keeps its own random
/// stream, so merging the parts' films ([`Film::merge`]) gives bitwise the whole render.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Part {
    /// Which part, `0 ≤ index < count`.
    pub index: u32,
    /// How many parts the render is split into (≥ 1).
    pub count: u32,
}

impl Part {
    /// The whole render: part 0 of 1.
    pub const WHOLE: Part = Part { index: 0, count: 1 };

    /// Part `index` of `count`, or `None` unless `index < count`.
    pub fn new(index: u32, count: u32) -> Option<Part> {
        (index < count).then_some(Part { index, count })
    }

    /// The sample indices of this part of an `spp`-sample render.
    pub fn samples(&self, spp: u32) -> Range<u32> {
        let n = self.count.max(1) as u64;
        let at = |k: u64| (k * spp as u64 / n) as u32;
        at(self.index as u64)..at(self.index as u64 + 1)
    }
}

/// How many samples, how large, and with which seed.
#[derive(Clone, Copy, Debug)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel (the most that is rendered).
    pub spp: u32,
    /// Stop after the first whole pass that ends past this wall time.
    pub time_limit: Option<Duration>,
    /// The seed of every random stream.
    pub seed: u64,
    /// Samples per pixel in one pass (progress, time limit and cancellation are checked between
    /// passes). The image does not depend on it.
    pub pass_spp: u32,
    /// Where the sample points come from. Tests whose statistics assume independent samples
    /// (a variance estimated from the spread within a pixel) pin [`SamplerKind::Independent`].
    pub sampler: SamplerKind,
    /// Which part of the `spp` samples to render ([`Part::WHOLE`] for all).
    pub part: Part,
    /// Which layers the film accumulates besides the image (the default: the variance).
    pub layers: FilmLayers,
    /// How many points on emitters are connected to the camera per sample index, to be
    /// combined by MIS with the camera rays that see emitters directly ([`crate::splat`]).
    pub emitter_splats: EmitterSplats,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 320,
            height: 240,
            spp: 64,
            time_limit: None,
            seed: 0,
            pass_spp: 4,
            sampler: SamplerKind::default(),
            part: Part::WHOLE,
            layers: FilmLayers {
                variance: true,
                ..FilmLayers::IMAGE
            },
            emitter_splats: EmitterSplats::default(),
        }
    }
}

/// Progress of a render, reported after every tile of every pass.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Pixel samples finished.
    pub samples_done: u64,
    /// Pixel samples the render will take if it is not stopped early.
    pub samples_total: u64,
    /// Wall time since the render started.
    pub elapsed: Duration,
}

/// Which estimator, chosen at run time (e.g. from the command line).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Strategy {
    /// [`DirectLighting`] with `light_samples` + `bsdf_samples` per shading point.
    Multi {
        /// The MIS weight.
        weight: WeightKind,
        /// n_L.
        light_samples: u32,
        /// n_B.
        bsdf_samples: u32,
    },
    /// [`PathTracer`] with `light_samples` + `bsdf_samples` per vertex.
    Path {
        /// The MIS weight at every vertex.
        weight: WeightKind,
        /// n_L per vertex.
        light_samples: u32,
        /// n_B per vertex.
        bsdf_samples: u32,
        /// Most bounces (1: direct lighting only); `None` unbounded.
        max_depth: Option<u32>,
        /// Russian roulette.
        roulette: RussianRoulette,
    },
    /// [`DirectLighting`] with optimal MIS weights ([`OptimalWeight`], Kondapaneni et al.
    /// 2019) over [`crate::LIGHT_GROUPS`] light groups: per pixel, α is cross-fitted over folds of
    /// the pixel's samples ([`render_optimal`]). Drawn from the independent sampler whatever
    /// [`RenderSettings::sampler`] says (see [`crate::optimal`] on why).
    Optimal {
        /// n_L.
        light_samples: u32,
        /// n_B.
        bsdf_samples: u32,
    },
    /// [`OneSampleMis`], light technique chosen with probability `light_probability`.
    OneSample {
        /// The MIS weight.
        weight: WeightKind,
        /// c_L.
        light_probability: f32,
    },
}

const TILE: u32 = 16;

struct Tile<T> {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    film: Film,
    /// One value per pixel that persists across passes (optimal MIS's moments; `()` otherwise).
    state: Vec<T>,
}

/// Everything one pixel sample computed: the camera ray, what it hit, the emitted radiance seen
/// directly and the direct-lighting estimate at the hit. Returned by [`replay_sample`].
#[derive(Clone, Copy, Debug)]
pub struct SampleReplay {
    /// Camera ray origin.
    pub origin: Vec3,
    /// Camera ray direction (unit).
    pub dir: Vec3,
    /// The surface the camera ray hit, if any.
    pub hit: Option<SurfaceHit>,
    /// Le seen along the camera ray (an emitter, or the environment on a miss), times the
    /// camera ray's MIS weight against the emitter splats ([`crate::splat`]).
    pub emitted: Vec3,
    /// What the emitter splats of this sample index add to this pixel: their sum, in the
    /// order of their draws (zero without splats). Filled in by [`replay_sample`] and
    /// [`replay_strategy`]; the film adds it to the sample's emission.
    pub splatted: Vec3,
    /// The direct-lighting estimate at the hit (zero on a miss).
    pub direct: DirectEstimate,
    /// The BSDF's albedo estimate at the hit (`Bsdf::albedo_hint`; zero on a miss).
    pub albedo: Vec3,
    /// The world-space shading normal at the hit, facing the camera (zero on a miss).
    pub normal: Vec3,
}

impl SampleReplay {
    /// The sample's value as the film accumulates it: `(emitted + splatted) + direct`.
    #[inline]
    pub fn film_value(&self) -> Vec3 {
        let f = self.film_sample();
        f.emission + f.direct
    }

    /// What the film accumulates of this sample.
    #[inline]
    pub fn film_sample(&self) -> FilmSample {
        FilmSample {
            emission: self.emitted + self.splatted,
            direct: self.direct.radiance,
            weighted: [self.direct.weighted.light, self.direct.weighted.bsdf],
            unweighted: [self.direct.unweighted.light, self.direct.unweighted.bsdf],
            albedo: self.albedo,
            normal: self.normal,
            hit: self.hit.is_some(),
        }
    }
}

/// One pixel sample: camera ray, emitted radiance seen directly, direct lighting at the hit.
#[inline]
fn pixel_sample<P: PixelSampler, S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    plan: &SplatPlan,
    (x, y, s): (u32, u32, u32),
) -> SampleReplay {
    let mut sampler = P::for_sample(&SampleKey {
        seed: settings.seed,
        x,
        y,
        width: settings.width,
        height: settings.height,
        index: s,
    });
    let jitter = sampler.sample_2d(Draw::once(dims::CAMERA));
    let dir = camera.direction(
        x as f32 + jitter.x,
        y as f32 + jitter.y,
        settings.width,
        settings.height,
    );
    let origin = camera.origin();
    let lights = scene.lights();
    let mut out = SampleReplay {
        origin,
        dir,
        hit: None,
        emitted: Vec3::ZERO,
        splatted: Vec3::ZERO,
        direct: DirectEstimate::default(),
        albedo: Vec3::ZERO,
        normal: Vec3::ZERO,
    };
    let Some(hit) = scene.intersect(origin, dir) else {
        if let Some(e) = scene.environment() {
            out.emitted = lights[e as usize].le(origin + dir, Vec3::ZERO, -dir);
        }
        return out;
    };
    out.hit = Some(hit);
    if let Some(l) = hit.light {
        let light = &lights[l as usize];
        let le = light.le(hit.p, hit.ng, -dir);
        if le != Vec3::ZERO {
            out.emitted = le * plan.camera_weight(l, light, camera, settings.height, dir, hit.p);
        }
    }
    let material = scene.surface(&hit);
    let sc = ShadingContext::new(&hit, -dir, material.bsdf, material.ns);
    (out.albedo, out.normal) = (material.bsdf.albedo_hint(), sc.frame.n);
    out.direct = estimator.estimate(scene, &sc, &mut sampler);
    out
}

/// Recomputes pixel sample `sample` of pixel (`x`, `y`) exactly as [`render`] computes it
/// (same sample points), for debugging a bad pixel in isolation — under a debugger, or by
/// printing the replay — as pbrt-v4's `--debugstart` does.
pub fn replay_sample<S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    sample: u32,
) -> SampleReplay {
    let plan = SplatPlan::new(scene.lights(), camera, settings);
    let at = (x, y, sample);
    match settings.sampler {
        SamplerKind::Independent => {
            replay_with::<IndependentSampler, _, _>(scene, camera, estimator, settings, &plan, at)
        }
        SamplerKind::Sobol => {
            replay_with::<SobolSampler, _, _>(scene, camera, estimator, settings, &plan, at)
        }
    }
}

/// [`replay_sample`] with the sampler type given statically: the pixel sample and the splats of
/// `plan` for its sample index that land in its pixel.
fn replay_with<P: PixelSampler, S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    plan: &SplatPlan,
    (x, y, s): (u32, u32, u32),
) -> SampleReplay {
    let mut r = pixel_sample::<P, _, _>(scene, camera, estimator, settings, plan, (x, y, s));
    let pixel = y * settings.width.max(1) + x;
    for k in 0..plan.count() {
        if let Some((p, v)) = plan.splat::<P, _>(scene, camera, settings, s, k) {
            if p == pixel {
                r.splatted += v;
            }
        }
    }
    r
}

/// Renders `scene` through `camera` with `estimator`. The image is a pure function of the
/// scene, camera, estimator and settings (seed, size, spp): every (pixel, sample) has its own
/// sampler ([`PixelSampler::for_sample`]) and the film's sums are exact integers, so any
/// thread count, tile order, pass size or split into parts ([`RenderSettings::part`], merged
/// with [`Film::merge`]) gives bitwise the same film.
///
/// Renders the samples `settings.part.samples(settings.spp)` of every pixel. Stops early
/// after a whole pass if `settings.time_limit` has passed or `cancel` is set; the film's
/// `first_sample` and `spp` say which samples every pixel received.
pub fn render<S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Film {
    match settings.sampler {
        SamplerKind::Independent => render_with::<IndependentSampler, _, _>(
            scene, camera, estimator, settings, cancel, progress,
        ),
        SamplerKind::Sobol => {
            render_with::<SobolSampler, _, _>(scene, camera, estimator, settings, cancel, progress)
        }
    }
}

/// [`render`] with the sampler type `P` given statically (`settings.sampler` is ignored): for
/// renderers and tests that bring a [`PixelSampler`] of their own.
pub fn render_with<P: PixelSampler, S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Film {
    let plan = SplatPlan::new(scene.lights(), camera, settings);
    render_tiles(
        settings,
        cancel,
        progress,
        |settings, _: &mut (), x, y, s| {
            pixel_sample::<P, _, _>(scene, camera, estimator, settings, &plan, (x, y, s))
                .film_sample()
        },
        (plan.count(), |settings: &RenderSettings, s, k| {
            plan.splat::<P, _>(scene, camera, settings, s, k)
        }),
    )
}

/// The tile loop of every renderer: rayon over 16 × 16 tiles, passes of `pass_spp` samples, each
/// pixel's samples taken in increasing order (so per-pixel `state`, kept across passes, sees
/// them in the same order whatever the pass size or thread count), the time limit and
/// cancellation checked between passes. `sample(settings, state, x, y, s)` computes sample `s`
/// of pixel (x, y). `splats = (K, splat)`: before each pass, `splat(settings, s, k)` for every
/// sample index s of the pass and k < K gives the emitter splats, each naming the pixel it lands
/// in (row-major); the splats of index s that land in a pixel are summed in the order of k and
/// added to the emission of the pixel's sample s, so that the film's variance is that of the
/// whole estimate of a sample index (camera ray and splats).
fn render_tiles<T: Default + Clone + Send>(
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
    sample: impl Fn(&RenderSettings, &mut T, u32, u32, u32) -> FilmSample + Sync,
    splats: (
        u32,
        impl Fn(&RenderSettings, u32, u32) -> Option<(u32, Vec3)> + Sync,
    ),
) -> Film {
    render_tiles_then(settings, cancel, progress, sample, splats, |_| {})
}

/// [`render_tiles`], then `finish` with every tile (its film and its pixels' states) once the
/// last pass is done, before the tiles become one film.
fn render_tiles_then<T: Default + Clone + Send>(
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
    sample: impl Fn(&RenderSettings, &mut T, u32, u32, u32) -> FilmSample + Sync,
    (splat_count, splat): (
        u32,
        impl Fn(&RenderSettings, u32, u32) -> Option<(u32, Vec3)> + Sync,
    ),
    finish: impl FnOnce(&mut [Tile<T>]),
) -> Film {
    let start = Instant::now();
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let settings = RenderSettings {
        width: w,
        height: h,
        ..*settings
    };
    let mut tiles: Vec<Tile<T>> = Vec::new();
    for y0 in (0..h).step_by(TILE as usize) {
        for x0 in (0..w).step_by(TILE as usize) {
            let (tw, th) = (TILE.min(w - x0), TILE.min(h - y0));
            tiles.push(Tile {
                x0,
                y0,
                w: tw,
                h: th,
                film: Film::new(tw, th, 0, settings.layers),
                state: vec![T::default(); (tw * th) as usize],
            });
        }
    }
    let range = settings.part.samples(settings.spp);
    let total = range.len() as u64 * w as u64 * h as u64;
    let done = AtomicU64::new(0);
    let pass = settings.pass_spp.max(1);
    let mut next = range.start;
    let tiles_x = w.div_ceil(TILE);
    // Per tile, the pass's splats as (pixel in the tile, sample index, value), sorted by pixel
    // then sample index, each (pixel, index)'s splats in the order of their draws.
    let mut pending: Vec<Vec<(u32, u32, Vec3)>> = vec![Vec::new(); tiles.len()];
    while next < range.end {
        let s1 = next.saturating_add(pass).min(range.end);
        if splat_count > 0 {
            pending.iter_mut().for_each(Vec::clear);
            let k = splat_count as u64;
            let splats: Vec<(u32, u32, Vec3)> = (0..(s1 - next) as u64 * k)
                .into_par_iter()
                .filter_map(|i| {
                    let s = next + (i / k) as u32;
                    splat(&settings, s, (i % k) as u32).map(|(pixel, v)| (pixel, s, v))
                })
                .collect();
            for (pixel, s, v) in splats {
                let (x, y) = (pixel % w, pixel / w);
                let t = ((y / TILE) * tiles_x + x / TILE) as usize;
                let tile = &tiles[t];
                pending[t].push(((y - tile.y0) * tile.w + x - tile.x0, s, v));
            }
            pending
                .par_iter_mut()
                .for_each(|p| p.sort_by_key(|&(index, s, _)| (index, s)));
        }
        tiles
            .par_iter_mut()
            .zip(&pending)
            .for_each(|(tile, splats)| {
                let mut splats = splats.iter().peekable();
                for j in 0..tile.h {
                    for i in 0..tile.w {
                        let index = j * tile.w + i;
                        for s in next..s1 {
                            let mut r = sample(
                                &settings,
                                &mut tile.state[index as usize],
                                tile.x0 + i,
                                tile.y0 + j,
                                s,
                            );
                            let mut splatted = Vec3::ZERO;
                            while let Some((_, _, v)) =
                                splats.next_if(|&&(p, t, _)| (p, t) == (index, s))
                            {
                                splatted += *v;
                            }
                            r.emission += splatted;
                            tile.film.accumulate(index as usize, &r);
                        }
                    }
                }
                let n = (s1 - next) as u64 * (tile.w * tile.h) as u64;
                let samples_done = done.fetch_add(n, Ordering::Relaxed) + n;
                progress(Progress {
                    samples_done,
                    samples_total: total,
                    elapsed: start.elapsed(),
                });
            });
        next = s1;
        let out_of_time = settings.time_limit.is_some_and(|t| start.elapsed() >= t);
        let cancelled = cancel.is_some_and(|c| c.load(Ordering::Relaxed));
        if out_of_time || cancelled {
            break;
        }
    }
    finish(&mut tiles);
    let mut film = Film::new(w, h, range.start, settings.layers);
    for tile in &tiles {
        film.blit(&tile.film, tile.x0, tile.y0);
    }
    film.spp = next - range.start;
    film
}

/// A computation to run with the estimator a [`Strategy`] names: [`Strategy::dispatch`]
/// monomorphises `run` for the concrete estimator and weight, once, outside any loop.
pub trait WithEstimator {
    /// What the computation returns.
    type Output;
    /// Runs with the concrete estimator.
    fn run<E: DirectEstimator>(self, estimator: &E) -> Self::Output;
}

impl Strategy {
    /// Calls `f.run` with the estimator this strategy names, dispatching by `match` on the
    /// technique model and the weight (sixteen monomorphised instances in all). For
    /// [`Strategy::Optimal`] that is `DirectLighting<OptimalWeight>` with α = 0 (the balance
    /// heuristic, with every sample evaluated): the per-pixel cross-fitted α is
    /// [`render_optimal`]'s, which [`render_strategy`] and [`replay_strategy`] call instead.
    pub fn dispatch<F: WithEstimator>(self, f: F) -> F::Output {
        fn with_weight<F: WithEstimator, W: MisWeight>(
            strategy: Strategy,
            weight: W,
            f: F,
        ) -> F::Output {
            match strategy {
                Strategy::Multi {
                    light_samples,
                    bsdf_samples,
                    ..
                } => f.run(&DirectLighting {
                    weight,
                    light_samples,
                    bsdf_samples,
                }),
                Strategy::Path {
                    light_samples,
                    bsdf_samples,
                    max_depth,
                    roulette,
                    ..
                } => f.run(&PathTracer {
                    weight,
                    light_samples,
                    bsdf_samples,
                    max_depth,
                    roulette,
                }),
                Strategy::OneSample {
                    light_probability, ..
                } => f.run(&OneSampleMis {
                    weight,
                    light_probability,
                }),
                Strategy::Optimal { .. } => unreachable!("dispatched without a weight kind"),
            }
        }
        if let Strategy::Optimal {
            light_samples,
            bsdf_samples,
        } = self
        {
            return f.run(&DirectLighting {
                weight: OptimalWeight::with_light_groups(LIGHT_GROUPS as u32),
                light_samples,
                bsdf_samples,
            });
        }
        let (Strategy::Multi { weight, .. }
        | Strategy::Path { weight, .. }
        | Strategy::OneSample { weight, .. }) = self
        else {
            unreachable!("handled above")
        };
        match weight {
            WeightKind::Mean => with_weight(self, ArithmeticMean, f),
            WeightKind::Balance => with_weight(self, Balance, f),
            WeightKind::Power(beta) => with_weight(self, Power { beta }, f),
            WeightKind::Maximum => with_weight(self, Maximum, f),
            WeightKind::Cutoff(alpha) => with_weight(self, Cutoff { alpha }, f),
        }
    }
}

/// [`render`] with a [`Strategy`] chosen at run time (see [`Strategy::dispatch`]).
pub fn render_strategy<S: DirectScene>(
    scene: &S,
    camera: &PinholeCamera,
    strategy: Strategy,
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Film {
    if let Strategy::Optimal {
        light_samples,
        bsdf_samples,
    } = strategy
    {
        let estimator = DirectLighting {
            weight: OptimalWeight::with_light_groups(LIGHT_GROUPS as u32),
            light_samples,
            bsdf_samples,
        };
        return render_optimal(scene, camera, &estimator, settings, None, cancel, progress);
    }
    struct Render<'a, S> {
        scene: &'a S,
        camera: &'a PinholeCamera,
        settings: &'a RenderSettings,
        cancel: Option<&'a AtomicBool>,
        progress: &'a (dyn Fn(Progress) + Sync),
    }
    impl<S: DirectScene> WithEstimator for Render<'_, S> {
        type Output = Film;
        fn run<E: DirectEstimator>(self, e: &E) -> Film {
            render(
                self.scene,
                self.camera,
                e,
                self.settings,
                self.cancel,
                self.progress,
            )
        }
    }
    strategy.dispatch(Render {
        scene,
        camera,
        settings,
        cancel,
        progress,
    })
}

/// [`replay_sample`] with a [`Strategy`] chosen at run time.
pub fn replay_strategy<S: DirectScene>(
    scene: &S,
    camera: &PinholeCamera,
    strategy: Strategy,
    settings: &RenderSettings,
    (x, y, sample): (u32, u32, u32),
) -> SampleReplay {
    if let Strategy::Optimal {
        light_samples,
        bsdf_samples,
    } = strategy
    {
        let estimator = DirectLighting {
            weight: OptimalWeight::with_light_groups(LIGHT_GROUPS as u32),
            light_samples,
            bsdf_samples,
        };
        let settings = RenderSettings {
            sampler: SamplerKind::Independent,
            ..*settings
        };
        // The α of sample s is cross-fitted from the pixel's samples of the other folds.
        let range = settings.part.samples(settings.spp);
        let first = range.start;
        let groups = estimator.weight.light_groups;
        let mut folds = vec![MisMoments::default(); OPTIMAL_FOLDS as usize];
        let plan = SplatPlan::new(scene.lights(), camera, &settings);
        for s in range {
            let r = pixel_sample::<IndependentSampler, _, _>(
                scene,
                camera,
                &estimator,
                &settings,
                &plan,
                (x, y, s),
            );
            add_replay_moments(&mut folds[((s - first) % OPTIMAL_FOLDS) as usize], &r);
        }
        let fold = (sample.saturating_sub(first) % OPTIMAL_FOLDS) as usize;
        let weight = cross_fitted_alpha(&folds, fold, groups);
        let e = DirectLighting {
            weight,
            ..estimator
        };
        return replay_with::<IndependentSampler, _, _>(
            scene,
            camera,
            &e,
            &settings,
            &plan,
            (x, y, sample),
        );
    }
    struct Replay<'a, S> {
        scene: &'a S,
        camera: &'a PinholeCamera,
        settings: &'a RenderSettings,
        at: (u32, u32, u32),
    }
    impl<S: DirectScene> WithEstimator for Replay<'_, S> {
        type Output = SampleReplay;
        fn run<E: DirectEstimator>(self, e: &E) -> SampleReplay {
            let (x, y, s) = self.at;
            replay_sample(self.scene, self.camera, e, self.settings, x, y, s)
        }
    }
    strategy.dispatch(Replay {
        scene,
        camera,
        settings,
        at: (x, y, sample),
    })
}

/// The folds of [`render_optimal`]'s cross-fitting: pixel sample s belongs to fold
/// `(s − first) mod OPTIMAL_FOLDS`, and its α is solved from the other folds' samples.
pub const OPTIMAL_FOLDS: u32 = 4;

/// Per-pixel α: fixed (e.g. from a converged pilot, the "oracle" α) or, with `None` in
/// [`render_optimal`], cross-fitted from the pixel's own samples.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaMap {
    /// Width of the image in pixels.
    pub width: u32,
    /// One weight per pixel, row-major.
    pub weights: Vec<OptimalWeight>,
}

/// The fewest pixel samples (camera rays that reached a surface) the other folds must hold
/// for [`render_optimal`] to weight a fold by their α; with fewer, the fold keeps α = 0
/// (balance). Per-light α from 16 samples of another seed made some renders of the lecture's
/// scene 3 – 15× worse than balance, from 64 it was within 1 % of a 1024-sample α.
pub const OPTIMAL_MIN_SAMPLES: u32 = 32;

/// Adds one pixel sample's moments, if the film keeps the sample (a camera ray that hit
/// nothing has none: its estimate is exactly 0, whatever α).
#[inline]
fn add_replay_moments(moments: &mut MisMoments, r: &SampleReplay) {
    if r.hit.is_some() && r.film_sample().accepted() {
        moments.merge(&r.direct.moments);
        moments.pixel_samples += 1;
    }
}

/// The α of fold `fold` from the moments of the other folds (α = 0 if they hold fewer than
/// [`OPTIMAL_MIN_SAMPLES`] pixel samples).
fn cross_fitted_alpha(folds: &[MisMoments], fold: usize, groups: u32) -> OptimalWeight {
    let mut others = MisMoments::default();
    for (k, m) in folds.iter().enumerate() {
        if k != fold {
            others.merge(m);
        }
    }
    if others.pixel_samples < OPTIMAL_MIN_SAMPLES {
        return OptimalWeight::with_light_groups(groups);
    }
    solve_alpha(&others, groups)
}

/// Renders with optimal MIS weights ([`OptimalWeight`]; Kondapaneni et al. 2019). With a map,
/// every sample of a pixel uses the map's α. With `alpha = None`, α is *cross-fitted* from the
/// pixel's own samples: they are split into [`OPTIMAL_FOLDS`] folds by index, every sample is
/// rendered at α = 0 (the balance heuristic) while its moments and the slopes of its estimate in
/// α are summed per fold, and once all samples are in, fold i's estimates become those with the
/// α solved ([`solve_alpha`]) from the other folds' moments — exactly, since every estimate is
/// linear in α ([`MisMoments::correction`]). A fold's α is independent of the samples it weights
/// (the samples come from the independent sampler, `settings.sampler` is ignored), so each
/// fold's estimate is unbiased given its α and the image is unbiased; every sample is weighted
/// by an α estimated from three quarters of the pixel's samples (α = 0 where those are fewer
/// than [`OPTIMAL_MIN_SAMPLES`]), none by an α of a pixel's first few. The image is
/// a pure function of the settings as for [`render`], except that a split into parts
/// ([`RenderSettings::part`]) fits α within each part. The variance layer is that of the α = 0
/// estimates.
pub fn render_optimal<S: DirectScene>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &DirectLighting<OptimalWeight>,
    settings: &RenderSettings,
    alpha: Option<&AlphaMap>,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Film {
    let settings = RenderSettings {
        sampler: SamplerKind::Independent,
        ..*settings
    };
    let groups = estimator.weight.light_groups;
    let zero = DirectLighting {
        weight: OptimalWeight::with_light_groups(groups),
        ..*estimator
    };
    let plan = SplatPlan::new(scene.lights(), camera, &settings);
    let splats = (plan.count(), |settings: &RenderSettings, s, k| {
        plan.splat::<IndependentSampler, _>(scene, camera, settings, s, k)
    });
    if let Some(map) = alpha {
        return render_tiles(
            &settings,
            cancel,
            progress,
            |settings, _: &mut (), x, y, s| {
                let weight = map
                    .weights
                    .get(y as usize * map.width as usize + x as usize)
                    .copied()
                    .unwrap_or(zero.weight);
                let e = DirectLighting { weight, ..zero };
                pixel_sample::<IndependentSampler, _, _>(
                    scene,
                    camera,
                    &e,
                    settings,
                    &plan,
                    (x, y, s),
                )
                .film_sample()
            },
            splats,
        );
    }
    let first = settings.part.samples(settings.spp).start;
    let folds = OPTIMAL_FOLDS as usize;
    render_tiles_then(
        &settings,
        cancel,
        progress,
        |settings, pixel: &mut Vec<MisMoments>, x, y, s| {
            let r = pixel_sample::<IndependentSampler, _, _>(
                scene,
                camera,
                &zero,
                settings,
                &plan,
                (x, y, s),
            );
            if r.hit.is_some() {
                pixel.resize(folds, MisMoments::default());
                add_replay_moments(&mut pixel[((s - first) % OPTIMAL_FOLDS) as usize], &r);
            }
            r.film_sample()
        },
        splats,
        |tiles| {
            tiles.par_iter_mut().for_each(|t| {
                for (index, pixel) in t.state.iter().enumerate() {
                    let mut shares = [Vec3::ZERO; 2];
                    for (fold, m) in pixel.iter().enumerate() {
                        let [l, b] = m.correction(&cross_fitted_alpha(pixel, fold, groups));
                        shares[0] += l;
                        shares[1] += b;
                    }
                    t.film.add_to_sums(index, shares[0] + shares[1], shares);
                }
            });
        },
    )
}

/// Estimates each pixel's α from `settings.spp` samples of `estimator` (its moments only; the
/// image is not kept): the pilot (or, with many samples, the "oracle") α for
/// [`render_optimal`]. Use a different seed from the render's, so that the α map is
/// independent of the samples it will weight.
pub fn estimate_alpha<S: DirectScene>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &DirectLighting<OptimalWeight>,
    settings: &RenderSettings,
) -> AlphaMap {
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let settings = RenderSettings {
        width: w,
        height: h,
        sampler: SamplerKind::Independent,
        ..*settings
    };
    let groups = estimator.weight.light_groups;
    let base = DirectLighting {
        weight: OptimalWeight::with_light_groups(groups),
        ..*estimator
    };
    let weights = (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (x, y) = (k % w, k / w);
            let mut m = MisMoments::default();
            for s in 0..settings.spp {
                // Moments of the direct lighting only: the emission seen directly adds none.
                let r = pixel_sample::<IndependentSampler, _, _>(
                    scene,
                    camera,
                    &base,
                    &settings,
                    &SplatPlan::OFF,
                    (x, y, s),
                );
                add_replay_moments(&mut m, &r);
            }
            solve_alpha(&m, groups)
        })
        .collect();
    AlphaMap { width: w, weights }
}
