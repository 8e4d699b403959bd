//! The `render` and `render_path` sections of the throughput bench: samples/s of the whole
//! renderer on veach-mis, and paths/s and path vertices/s of the path tracer on the Cornell
//! box, each on 1 and 2 threads.

use crate::measure::{Report, loadavg, slow_group};
use crate::workloads::{load_scene, veach_mis};
use crate::{HEIGHT, PATH_SIZE, PATH_SPP, RENDER_SPP, WIDTH};
use criterion::{Criterion, Throughput};
use glam::Vec3;
use std::sync::atomic::{AtomicU64, Ordering};
use veach::TracedScene;
use veach::integrator::{
    Balance, DirectLighting, DirectScene, PathTracer, PinholeCamera, RenderSettings,
    RussianRoulette, SurfaceHit, SurfaceMaterial, render,
};
use veach::lights::{Light, LightSampler};

pub(crate) fn bench_render(c: &mut Criterion, rep: &mut Report) {
    let (scene, camera) = veach_mis();
    let estimator = DirectLighting {
        weight: Balance,
        light_samples: 1,
        bsdf_samples: 1,
    };
    let settings = RenderSettings {
        sampler: veach::sampling::SamplerKind::Independent,
        // what `veach render` accumulates by default: the image only
        layers: veach::integrator::FilmLayers::IMAGE,
        part: veach::integrator::Part::WHOLE,
        width: WIDTH,
        height: HEIGHT,
        spp: RENDER_SPP,
        time_limit: None,
        seed: 0,
        pass_spp: 1,
        // what `veach render` does by default
        emitter_splats: Default::default(),
    };
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(|n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("thread pool");
            (n, pool)
        })
        .collect();
    let pixel_samples = WIDTH as u64 * HEIGHT as u64 * RENDER_SPP as u64;
    let run = |pool: &rayon::ThreadPool| {
        pool.install(|| render(&scene, &camera, &estimator, &settings, None, &|_| {}))
    };
    if rep.explicit {
        let mut rates = Vec::new();
        let mut cpu_rates = Vec::new();
        for (n, pool) in &pools {
            let load = loadavg();
            let t = rep.time(true, || run(pool));
            assert_eq!(t.out.spp, RENDER_SPP);
            let rate = pixel_samples as f64 / t.wall;
            let cpu_rate = pixel_samples as f64 / t.proc_cpu;
            rep.line(format!(
                "render veach-mis {WIDTH}x{HEIGHT} {RENDER_SPP} spp balance 1+1, {n} thread(s): \
                 {:.3} s, {:.3} M pixel samples/s = {:.3} M direct-lighting samples/s; \
                 {:.3} M pixel samples per CPU-second (all threads), {:.2} cores busy \
                 (runs: {}) (loadavg {load})",
                t.wall,
                rate / 1e6,
                2.0 * rate / 1e6,
                cpu_rate / 1e6,
                t.proc_cpu / t.wall,
                t.walls
                    .iter()
                    .map(|w| format!("{w:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            rep.value(&format!("render_{n}thread_msamples"), rate / 1e6);
            rep.value(&format!("render_{n}thread_cpu_msamples"), cpu_rate / 1e6);
            rates.push(rate);
            cpu_rates.push(cpu_rate);
        }
        let ratio = rates[1] / rates[0];
        // Work per sample at 2 threads vs 1: the scaling two idle cores would give.
        let ideal = 2.0 * cpu_rates[1] / cpu_rates[0];
        rep.line(format!(
            "render scaling 2 threads / 1 thread: {ratio:.3} by wall time; {ideal:.3} from CPU \
             time per sample (what two otherwise idle cores would give)"
        ));
        rep.value("render_scaling", ratio);
        rep.value("render_scaling_cpu", ideal);
    }
    let mut g = slow_group(c, "render", 10);
    g.throughput(Throughput::Elements(pixel_samples));
    for (n, pool) in &pools {
        g.bench_function(format!("veach_mis_{WIDTH}x{HEIGHT}/{n}threads"), |b| {
            b.iter(|| run(pool))
        });
    }
    g.finish();
}

/// A [`DirectScene`] that counts what the integrator asks of the scene: closest-hit rays
/// (camera and BSDF-sampled rays; each that hits a surface is one path vertex) and shadow rays.
/// It only wraps the counted run, which is not timed.
struct Counting<'a, S> {
    inner: &'a S,
    intersect: AtomicU64,
    hits: AtomicU64,
    occluded: AtomicU64,
}

impl<S: DirectScene> DirectScene for Counting<'_, S> {
    fn intersect(&self, origin: Vec3, dir: Vec3) -> Option<SurfaceHit> {
        self.intersect.fetch_add(1, Ordering::Relaxed);
        let h = self.inner.intersect(origin, dir);
        if h.is_some() {
            self.hits.fetch_add(1, Ordering::Relaxed);
        }
        h
    }
    fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        self.occluded.fetch_add(1, Ordering::Relaxed);
        self.inner.occluded(origin, dir, t_max)
    }
    fn lights(&self) -> &[Light] {
        self.inner.lights()
    }
    fn light_sampler(&self) -> &LightSampler {
        self.inner.light_sampler()
    }
    fn environment(&self) -> Option<u32> {
        self.inner.environment()
    }
    fn surface(&self, hit: &SurfaceHit) -> SurfaceMaterial {
        self.inner.surface(hit)
    }
}

/// The `render_path` section: the path tracer on the Cornell box, paths/s and path vertices/s
/// on 1 and 2 threads (see the bench's documentation for what a vertex is).
pub(crate) fn bench_render_path(c: &mut Criterion, rep: &mut Report) {
    let scene = load_scene("assets/cornell-box/scene.toml");
    let cam = scene.cameras[0].clone();
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov).expect("camera");
    let scene = TracedScene::new(scene).expect("lights");
    let estimator = PathTracer {
        weight: Balance,
        light_samples: 1,
        bsdf_samples: 1,
        max_depth: None,
        roulette: RussianRoulette::default(),
    };
    let (w, h, spp) = (PATH_SIZE, PATH_SIZE, PATH_SPP);
    let settings = RenderSettings {
        sampler: veach::sampling::SamplerKind::Independent,
        layers: veach::integrator::FilmLayers::IMAGE,
        part: veach::integrator::Part::WHOLE,
        width: w,
        height: h,
        spp,
        time_limit: None,
        seed: 0,
        pass_spp: 1,
        // what `veach render` does by default
        emitter_splats: Default::default(),
    };
    let paths = w as u64 * h as u64 * spp as u64;
    // The counted run: the same render (same seed, so the same paths: every pixel sample has
    // its own random stream) through the counting scene, once, untimed.
    let counting = Counting {
        inner: &scene,
        intersect: AtomicU64::new(0),
        hits: AtomicU64::new(0),
        occluded: AtomicU64::new(0),
    };
    render(&counting, &camera, &estimator, &settings, None, &|_| {});
    let vertices = counting.hits.load(Ordering::Relaxed);
    let closest = counting.intersect.load(Ordering::Relaxed);
    let shadow = counting.occluded.load(Ordering::Relaxed);
    let rays = closest + shadow;
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(|n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("thread pool");
            (n, pool)
        })
        .collect();
    let run = |pool: &rayon::ThreadPool| {
        pool.install(|| render(&scene, &camera, &estimator, &settings, None, &|_| {}))
    };
    if rep.explicit {
        rep.line(format!(
            "render_path cornell-box {w}x{h} {spp} spp path tracer balance 1+1, unbounded, \
             roulette from depth 3: {paths} paths, {vertices} surface vertices ({:.3} per \
             path), {closest} closest-hit rays ({} escaped), {shadow} shadow rays",
            vertices as f64 / paths as f64,
            closest - vertices
        ));
        rep.value(
            "render_path_vertices_per_path",
            vertices as f64 / paths as f64,
        );
        for (n, pool) in &pools {
            let load = loadavg();
            let t = rep.time(true, || run(pool));
            assert_eq!(t.out.spp, spp);
            rep.line(format!(
                "render_path cornell-box, {n} thread(s): {:.3} s, {:.3} M paths/s, {:.3} M \
                 vertices/s, {:.3} M rays/s; per CPU-second (all threads): {:.3} M paths, \
                 {:.3} M vertices, {:.3} M rays; {:.2} cores busy (runs: {}) (loadavg {load})",
                t.wall,
                paths as f64 / t.wall / 1e6,
                vertices as f64 / t.wall / 1e6,
                rays as f64 / t.wall / 1e6,
                paths as f64 / t.proc_cpu / 1e6,
                vertices as f64 / t.proc_cpu / 1e6,
                rays as f64 / t.proc_cpu / 1e6,
                t.proc_cpu / t.wall,
                t.walls
                    .iter()
                    .map(|w| format!("{w:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            rep.value(
                &format!("render_path_{n}thread_mpaths"),
                paths as f64 / t.wall / 1e6,
            );
            rep.value(
                &format!("render_path_{n}thread_mvertices"),
                vertices as f64 / t.wall / 1e6,
            );
            rep.value(
                &format!("render_path_{n}thread_cpu_mvertices"),
                vertices as f64 / t.proc_cpu / 1e6,
            );
        }
    }
    let mut g = slow_group(c, "render_path", 10);
    g.throughput(Throughput::Elements(vertices));
    for (n, pool) in &pools {
        g.bench_function(format!("cornell_{w}x{h}_vertices/{n}threads"), |b| {
            b.iter(|| run(pool))
        });
    }
    g.finish();
}
