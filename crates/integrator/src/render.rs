//! The tile renderer: rayon over tiles, one random stream per (pixel, sample).

use crate::camera::PinholeCamera;
use crate::estimator::{DirectEstimate, DirectLighting, OneSampleMis, ShadingContext};
use crate::film::{Film, PixelStats};
use crate::scene::DirectScene;
use crate::weight::{ArithmeticMean, Balance, Cutoff, Maximum, MisWeight, Power, WeightKind};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use veach_sampling::Pcg32;

/// Something that estimates direct lighting at a shading point: [`DirectLighting`] or
/// [`OneSampleMis`], each monomorphised over its weight.
pub trait DirectEstimator: Sync {
    /// One estimate at `sc`, drawing random numbers from `rng`.
    fn estimate<S: DirectScene>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        rng: &mut Pcg32,
    ) -> DirectEstimate;
}

impl<W: MisWeight> DirectEstimator for DirectLighting<W> {
    #[inline]
    fn estimate<S: DirectScene>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        rng: &mut Pcg32,
    ) -> DirectEstimate {
        DirectLighting::estimate(self, scene, sc, rng)
    }
}

impl<W: MisWeight> DirectEstimator for OneSampleMis<W> {
    #[inline]
    fn estimate<S: DirectScene>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        rng: &mut Pcg32,
    ) -> DirectEstimate {
        OneSampleMis::estimate(self, scene, sc, rng)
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
    /// [`OneSampleMis`], light technique chosen with probability `light_probability`.
    OneSample {
        /// The MIS weight.
        weight: WeightKind,
        /// c_L.
        light_probability: f32,
    },
}

const TILE: u32 = 16;

struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    pixels: Vec<PixelStats>,
}

/// One pixel sample: camera ray, emitted radiance seen directly, direct lighting at the hit.
#[inline]
fn pixel_sample<S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    s: u32,
) -> (Vec3, DirectEstimate) {
    let pixel = y as u64 * settings.width as u64 + x as u64;
    let mut rng = Pcg32::for_sample(settings.seed, pixel, s as u64);
    let jitter = rng.next_2d();
    let dir = camera.direction(
        x as f32 + jitter.x,
        y as f32 + jitter.y,
        settings.width,
        settings.height,
    );
    let origin = camera.origin();
    let lights = scene.lights();
    let Some(hit) = scene.intersect(origin, dir) else {
        let le = match scene.environment() {
            Some(e) => lights[e as usize].le(origin + dir, Vec3::ZERO, -dir),
            None => Vec3::ZERO,
        };
        return (le, DirectEstimate::default());
    };
    let emitted = match hit.light {
        Some(l) => lights[l as usize].le(hit.p, hit.ng, -dir),
        None => Vec3::ZERO,
    };
    let material = scene.surface(&hit);
    let sc = ShadingContext::new(&hit, -dir, material.bsdf, material.ns);
    (emitted, estimator.estimate(scene, &sc, &mut rng))
}

/// Renders `scene` through `camera` with `estimator`. The image is a pure function of the
/// scene, camera, estimator and settings (seed, size, spp): every (pixel, sample) has its own
/// random stream ([`Pcg32::for_sample`]) and every pixel accumulates its samples in sample
/// order, so any thread count, tile order or pass size gives bitwise the same film.
///
/// Stops early after a whole pass if `settings.time_limit` has passed or `cancel` is set; the
/// film's `spp` says how many samples every pixel received.
pub fn render<S: DirectScene, E: DirectEstimator>(
    scene: &S,
    camera: &PinholeCamera,
    estimator: &E,
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Film {
    let start = Instant::now();
    let (w, h) = (settings.width.max(1), settings.height.max(1));
    let settings = RenderSettings {
        width: w,
        height: h,
        ..*settings
    };
    let mut tiles: Vec<Tile> = Vec::new();
    for y0 in (0..h).step_by(TILE as usize) {
        for x0 in (0..w).step_by(TILE as usize) {
            let (tw, th) = (TILE.min(w - x0), TILE.min(h - y0));
            tiles.push(Tile {
                x0,
                y0,
                w: tw,
                h: th,
                pixels: vec![PixelStats::default(); (tw * th) as usize],
            });
        }
    }
    let total = settings.spp as u64 * w as u64 * h as u64;
    let done = AtomicU64::new(0);
    let pass = settings.pass_spp.max(1);
    let mut spp_done = 0u32;
    while spp_done < settings.spp {
        let s1 = (spp_done + pass).min(settings.spp);
        tiles.par_iter_mut().for_each(|tile| {
            for j in 0..tile.h {
                for i in 0..tile.w {
                    let stats = &mut tile.pixels[(j * tile.w + i) as usize];
                    for s in spp_done..s1 {
                        let (e, d) = pixel_sample(
                            scene,
                            camera,
                            estimator,
                            &settings,
                            tile.x0 + i,
                            tile.y0 + j,
                            s,
                        );
                        stats.add(e, &d);
                    }
                }
            }
            let n = (s1 - spp_done) as u64 * (tile.w * tile.h) as u64;
            let samples_done = done.fetch_add(n, Ordering::Relaxed) + n;
            progress(Progress {
                samples_done,
                samples_total: total,
                elapsed: start.elapsed(),
            });
        });
        spp_done = s1;
        let out_of_time = settings.time_limit.is_some_and(|t| start.elapsed() >= t);
        let cancelled = cancel.is_some_and(|c| c.load(Ordering::Relaxed));
        if out_of_time || cancelled {
            break;
        }
    }
    let mut pixels = vec![PixelStats::default(); (w * h) as usize];
    for tile in &tiles {
        for j in 0..tile.h {
            let row = ((tile.y0 + j) * w + tile.x0) as usize;
            let src = (j * tile.w) as usize;
            pixels[row..row + tile.w as usize]
                .copy_from_slice(&tile.pixels[src..src + tile.w as usize]);
        }
    }
    Film {
        width: w,
        height: h,
        spp: spp_done,
        pixels,
    }
}

/// [`render`] with a [`Strategy`] chosen at run time: dispatches once, by `match`, to the
/// estimator monomorphised for the chosen weight.
pub fn render_strategy<S: DirectScene>(
    scene: &S,
    camera: &PinholeCamera,
    strategy: Strategy,
    settings: &RenderSettings,
    cancel: Option<&AtomicBool>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Film {
    fn with_weight<S: DirectScene, W: MisWeight>(
        scene: &S,
        camera: &PinholeCamera,
        weight: W,
        strategy: Strategy,
        settings: &RenderSettings,
        cancel: Option<&AtomicBool>,
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Film {
        match strategy {
            Strategy::Multi {
                light_samples,
                bsdf_samples,
                ..
            } => {
                let e = DirectLighting {
                    weight,
                    light_samples,
                    bsdf_samples,
                };
                render(scene, camera, &e, settings, cancel, progress)
            }
            Strategy::OneSample {
                light_probability, ..
            } => {
                let e = OneSampleMis {
                    weight,
                    light_probability,
                };
                render(scene, camera, &e, settings, cancel, progress)
            }
        }
    }
    let kind = match strategy {
        Strategy::Multi { weight, .. } | Strategy::OneSample { weight, .. } => weight,
    };
    match kind {
        WeightKind::Mean => with_weight(
            scene,
            camera,
            ArithmeticMean,
            strategy,
            settings,
            cancel,
            progress,
        ),
        WeightKind::Balance => {
            with_weight(scene, camera, Balance, strategy, settings, cancel, progress)
        }
        WeightKind::Power(beta) => with_weight(
            scene,
            camera,
            Power { beta },
            strategy,
            settings,
            cancel,
            progress,
        ),
        WeightKind::Maximum => {
            with_weight(scene, camera, Maximum, strategy, settings, cancel, progress)
        }
        WeightKind::Cutoff(alpha) => with_weight(
            scene,
            camera,
            Cutoff { alpha },
            strategy,
            settings,
            cancel,
            progress,
        ),
    }
}
