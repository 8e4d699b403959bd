//! # Throughput of veach: BVH build, rays, BSDFs, lights, and the renderer end to end
//!
//! ```text
//! CARGO_TARGET_DIR=/work/target-thr cargo bench --bench throughput            # everything
//! cargo bench --bench throughput -- rays_sphere                                # one section
//! VEACH_BENCH_NO_EMBREE=1 cargo bench --bench throughput                      # no Python
//! python3 benches/embree/embree_rays.py target/veach-bench                     # Embree alone
//! ```
//!
//! Every workload is measured twice: by criterion (its usual report, with
//! `Throughput::Elements` so that "thrpt" is Mrays/s, or calls/s), and by an explicit
//! best-of-3 timing printed as Mrays/s, ns/call or samples/s together with `/proc/loadavg`.
//! The explicit timings give both wall-clock rates and **on-CPU** rates (`clock_gettime`
//! `CLOCK_THREAD_CPUTIME_ID`, or `CLOCK_PROCESS_CPUTIME_ID` for the multi-threaded render):
//! on a shared machine the wall-clock rate also counts the time the thread waited for a core,
//! the on-CPU rate does not (both still feel the other processes in the shared caches and
//! memory); at low load the two agree. The explicit numbers are also written to
//! `target/veach-bench/throughput-summary.txt` and, as `key value` lines, to
//! `target/veach-bench/veach_results.txt`.
//!
//! A positional filter (criterion's) also selects the sections that run: a section runs if its
//! name starts with the filter or the filter starts with its name (`rays` runs both ray
//! sections, `bsdf/ward` runs the BSDF section, whose criterion benchmarks are then filtered).
//! Sections: `build`, `rays_sphere`, `rays_camera`, `bsdf`, `lights`, `render`,
//! `render_path`. With
//! `--test` (criterion's smoke test) the explicit timings, the file export and Embree are
//! skipped.
//!
//! All ray queries run on the calling thread (one thread); only the BVH builds marked
//! "global pool" and the 2-thread render use more.
//!
//! ## Random numbers
//! `SplitMix64(seed)` is Steele, Lea & Flood's splitmix64: `state += 0x9E3779B97F4A7C15;
//! z = state; z = (z ^ z>>30) * 0xBF58476D1CE4E5B9; z = (z ^ z>>27) * 0x94D049BB133111EB;
//! return z ^ z>>31` (wrapping u64 arithmetic), and a uniform `f32` in [0, 1) is
//! `(next() >> 40) as f32 / 2^24`. `Pcg32` is veach-sampling's PCG32 (`Pcg32::new(state,
//! stream)`, `Pcg32::for_sample(seed, pixel, sample)`); `next_f32` is the top 24 bits of a draw
//! over 2^24, `next_2d` two consecutive draws.
//!
//! ## `build`: BVH construction
//! * **UV sphere, 1,001,112 triangles**: the unit sphere centred at the origin, `N = 708`
//!   latitude bands and 708 longitude segments. Vertex `v(i, j)` for `i` in `0..=N`, `j` in
//!   `0..=N` is `+Z` for `i = 0`, `−Z` for `i = N`, otherwise
//!   `(sin θ cos φ, sin θ sin φ, cos θ)` with `θ = π i / N`, `φ = 2π (j mod N) / N` (f32,
//!   Rust's `sin`/`cos`). For `i` in `0..N`, `j` in `0..N` (i outer), in this order, the
//!   triangles `[v(i,j), v(i+1,j), v(i+1,j+1)]` unless `i = N−1`, then
//!   `[v(i,j), v(i+1,j+1), v(i,j+1)]` unless `i = 0`: `2N² − 2N` triangles. The exact f32 triangles are exported (below).
//!   Timed: `Bvh::build` (obvhs PLOC, `medium_build`, then the CWBVH collapse and leaf
//!   reordering) on rayon's global pool (all cores) and in a 1-thread pool.
//! * **Cornell box**: `assets/cornell-box/scene.toml` loaded by `veach::scene::load` with
//!   `LoadOptions::default()` (load time not counted), then `Bvh::build(&scene.triangles)`.
//!
//! ## `rays_sphere`: incoherent rays in the 1M-triangle sphere (workload a)
//! 1,000,000 rays from `SplitMix64(42)`: per ray, an origin by rejection in the cube,
//! `p = 1.8 (u0, u1, u2) − 0.9` until `|p|² < 0.81` (three draws per try), then a direction
//! `z = 2 u3 − 1`, `φ = 2π u4`, `d = (√(1−z²) cos φ, √(1−z²) sin φ, z)` (uniform on the
//! sphere, unit length up to rounding). Every ray starts inside the closed sphere, so every ray
//! hits. Workloads, each over all rays:
//! * `closest`: `Bvh::intersect(&Ray::infinite(o, d))`.
//! * `shadow_0.99`: `Bvh::occluded(o, d, 0.99 t_hit)` with `t_hit` the closest hit of the same
//!   ray: the segment stops short of the hit, so nothing is occluded and the whole segment is
//!   traversed (a shadow ray toward a visible light).
//! * `occluded_inf`: `Bvh::occluded(o, d, ∞)`: everything is occluded, traversal stops at the
//!   first hit found.
//! * `bounce`: secondary rays from the closest hits: hit point `x` from the barycentrics
//!   (`Hit::point`), geometric normal `n = normalize((v1−v0)×(v2−v0))` turned toward the ray's
//!   origin (`n_in = −n` if `n·d > 0`), direction cosine-distributed about `n_in` from
//!   `SplitMix64(43)` (two draws `u, v` per ray, in ray order): local
//!   `(√u cos 2πv, √u sin 2πv, √(1−u))` mapped by `Frame::from_normal(n_in)` (Duff et al. 2017:
//!   `s = sign(n.z)`, `a = −1/(s+n.z)`, `b = n.x n.y a`, `t1 = (1 + s n.x² a, s b, −s n.x)`,
//!   `t2 = (b, s + n.y² a, −n.y)`, `d' = t1 x + t2 y + n_in z`), origin
//!   `offset_ray_origin(x, n, d')` (Wächter & Binder, *Ray Tracing Gems* ch. 6); closest hit.
//!
//! ## Export for Embree (and any other renderer)
//! Written to `target/veach-bench/` (little-endian, no header; counts follow from file sizes):
//! * `sphere_triangles.f32`: per triangle 9 f32, `v0.xyz v1.xyz v2.xyz`, in the order above.
//! * `rays_closest.f32`, `rays_shadow.f32`, `rays_bounce.f32`: per ray 7 f32,
//!   `origin.xyz dir.xyz t_max` (`t_max = +inf` for closest-hit rays, `0.99 t_hit` for the
//!   shadow rays).
//! * `veach_closest.hit`, `veach_bounce.hit`: veach's answer per ray, 8 bytes: `t` (f32,
//!   `+inf` on a miss) then the triangle index (i32, index into `sphere_triangles.f32`, −1 on
//!   a miss). `veach_shadow.u8`: 1 byte per shadow ray, 1 if occluded.
//! * `camera_rays.f32`, `camera_shadow_rays.f32`: the rays of workload (b) in the same 7-f32
//!   layout (camera rays with `t_max = +inf`).
//! * `veach_results.txt`: the explicit numbers as `key value` lines.
//!
//! `benches/embree/embree_rays.py` (run by this bench when `python3` and the `embreex` wheel
//! are available) times Embree 4 on the same triangles and rays on one thread, checks that it
//! agrees with veach (hit counts, mean t, same triangle), and prints the veach/Embree ratios.
//!
//! ## `rays_camera`: camera rays of veach-mis (workload b)
//! `assets/veach-mis/scene.toml` (12 triangles in the BVH, 4 analytic sphere lights) through
//! `TracedScene`'s `DirectScene` methods. Camera: the scene's, as `PinholeCamera::new(position,
//! forward, up, yfov)`; 320 × 180 pixels, one ray per pixel through the pixel centre
//! `(x + 0.5, y + 0.5)`, row 0 at the top: `d = normalize(f + sx r + sy u)` with
//! `sx = (2 (x+0.5)/320 − 1) tan(yfov/2) (320/180)`, `sy = (1 − 2 (y+0.5)/180) tan(yfov/2)`,
//! `r = normalize(f × up)`, `u = r × f` (57,600 rays, row-major).
//! * `closest`: `DirectScene::intersect(origin, d)`.
//! * `shadow`: one shadow ray per camera hit on a non-emitter: with
//!   `rng = Pcg32::for_sample(1, y·320 + x, 0)`, light `i` from
//!   `light_sampler().sample(rng.next_f32())`, `lights()[i].sample_li(&ShadingPoint { p, n },
//!   rng.next_2d())` (`n` the geometric normal turned toward the camera), then
//!   `spawn_ray_to(p, n, sample.p, Some(sample.n))` and `DirectScene::occluded(o, d, t_max)`.
//!
//! ## `bsdf`: ns per call
//! 4096 inputs from `Pcg32::new(7, 11)`, per input in this order: `wo` cosine-distributed
//! (`sample_cosine_hemisphere(next_2d)`), `wi` uniform on the upper hemisphere
//! (`sample_uniform_hemisphere(next_2d)`), `uc = next_f32`, `u = next_2d`. Timed through the
//! `Bsdf` enum as the integrator calls it: `sample(wo, uc, u)`, `eval(wo, wi)`, `pdf(wo, wi)`.
//! BSDFs: `Lambert(0.5)`; `Ward::isotropic(ρd 0.05, ρs 0.8, α 0.05)` (a veach-mis plate);
//! `Ward::new(ρd 0.05, ρs 0.8, αx 0.05, αy 0.2)` (anisotropic);
//! `GgxMetalRough::new((0.9, 0.6, 0.3), metallic 0.5, roughness 0.5)`.
//!
//! ## `lights`: ns per call
//! 4096 shading points from `Pcg32::new(9, 13)`, uniform in the box `[−1, 1]² × [0, 1]`
//! (`p = (2a−1, 2b−1, c)`, then `u = next_2d` for `sample_li`), except for the inside-sphere
//! case (below). `sample_li(&ShadingPoint { p, n: +Z }, u)`; `pdf_li(sp, wi, p_light)` with
//! the `(wi, p_light)` of that point's own sample (points whose sample is `None` are dropped).
//! Lights: triangle `(−0.5, −0.5, 2), (0.5, −0.5, 2), (0, 0.5, 2)`, radiance 1, two-sided,
//! `TriangleSampling::Area` and `::SolidAngle` (Arvo; every point here sees it within the
//! solid-angle technique's range); `SphereLight` centre `(0, 0, 3)`, r = 0.5 (outside: cone
//! sampling); `SphereLight` centre 0, r = 1 with points uniform in the ball of radius 0.9 by
//! rejection from `[−0.9, 0.9]³` (inside: area sampling); `PointLight` at `(0, 0, 3)`;
//! `SpotLight` at `(0, 0, 3)` along −Z, cone 20°/30°; `ConstantEnvironment(1, radius 10)`.
//!
//! ## `render`: samples/s end to end
//! `veach::integrator::render` of veach-mis, 320 × 180, `DirectLighting { Balance, 1 light and
//! 1 BSDF sample }`, seed 0, `pass_spp = 1`, `RENDER_SPP` spp, run inside
//! `rayon::ThreadPoolBuilder::new().num_threads(n).build()?.install(..)` for n = 1 and 2.
//! Reported as pixel samples/s (camera ray + one direct-lighting estimate of 1+1 samples) and
//! as direct-lighting samples/s (twice that, the count `examples/lecture_figure.rs` uses), and
//! the 2-thread / 1-thread ratio.
//!
//! ## `render_path`: paths/s and path vertices/s of the path tracer
//! `veach::integrator::render` of `assets/cornell-box/scene.toml` (McGuire's
//! `CornellBox-Original.obj`, its camera), `PATH_SIZE`² pixels, `PATH_SPP` spp, `PathTracer
//! { Balance, 1 light and 1 BSDF sample per vertex, max_depth None (unbounded),
//! RussianRoulette::default() (from depth 3, survival min(0.95, max β)) }`, the independent
//! sampler, seed 0, `pass_spp = 1`, on 1 and 2 threads as for `render`. Counted, not estimated:
//! the same render is run once (untimed) through a `DirectScene` wrapper that counts
//! `intersect` calls, those that hit, and `occluded` calls; every pixel sample has its own
//! random stream, so the timed renders trace exactly these paths. A **path** is one pixel
//! sample (its camera ray and everything after it); a **vertex** is a surface point a path
//! reaches — a closest-hit ray (the camera ray or a BSDF-sampled continuation) that hits;
//! rays that escape the box and shadow rays are not vertices. At each vertex but the last the
//! path tracer does next-event estimation (at most one shadow ray: none when the light sample
//! carries nothing, e.g. the light is behind the surface) and one BSDF sample (one closest-hit
//! ray, which is also the next segment); the last vertex is the one whose emission was found
//! before Russian roulette ended the path (or whose BSDF ray escaped). Reported:
//! vertices per path, and paths/s, vertices/s and rays/s (closest-hit + shadow) per wall
//! second and per CPU-second.

use criterion::Criterion;
use measure::{Report, loadavg, out_dir};
use std::fmt::Write as _;
use std::fs;

/// Latitude bands (and longitude segments) of the UV sphere: 2·708² − 2·708 = 1,001,112
/// triangles.
pub(crate) const SPHERE_N: usize = 708;
/// Rays of workload (a).
pub(crate) const SPHERE_RAYS: usize = 1_000_000;
/// Image size of workload (b) and of the render.
pub(crate) const WIDTH: u32 = 320;
pub(crate) const HEIGHT: u32 = 180;
/// Samples per pixel of one end-to-end render.
pub(crate) const RENDER_SPP: u32 = 8;
/// Image side (square) and samples per pixel of the path-traced Cornell box render.
pub(crate) const PATH_SIZE: u32 = 128;
pub(crate) const PATH_SPP: u32 = 4;
/// Inputs per BSDF / light micro-benchmark.
pub(crate) const MICRO_N: usize = 4096;
/// Runs of each explicit measurement (the best is reported).
pub(crate) const RUNS: usize = 3;

#[path = "throughput/bvh.rs"]
mod bvh;
#[path = "throughput/calls.rs"]
mod calls;
#[path = "throughput/embree.rs"]
mod embree;
#[path = "throughput/measure.rs"]
mod measure;
#[path = "throughput/renderer.rs"]
mod renderer;
#[path = "throughput/workloads.rs"]
mod workloads;

use bvh::{bench_build, bench_rays_camera, bench_rays_sphere};
use calls::{bench_bsdf, bench_lights};
use embree::run_embree;
use renderer::{bench_render, bench_render_path};
use workloads::uv_sphere;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let smoke = args.iter().any(|a| a == "--test" || a == "--list");
    // criterion's positional filter (flags and `--bench` excluded).
    let filter = args
        .iter()
        .find(|a| !a.starts_with('-'))
        .map(String::as_str);
    let runs =
        |section: &str| filter.is_none_or(|f| section.starts_with(f) || f.starts_with(section));
    let mut c = Criterion::default().configure_from_args();
    let mut rep = Report {
        lines: Vec::new(),
        values: Vec::new(),
        explicit: !smoke,
    };
    rep.line(format!(
        "veach throughput bench: {} rayon threads, loadavg {}",
        rayon::current_num_threads(),
        loadavg()
    ));

    let sphere = (runs("build") || runs("rays_sphere")).then(|| uv_sphere(SPHERE_N));
    if let Some(tris) = &sphere {
        if runs("build") {
            bench_build(&mut c, &mut rep, tris);
        }
        if runs("rays_sphere") {
            bench_rays_sphere(&mut c, &mut rep, tris);
        }
    }
    if runs("rays_camera") {
        bench_rays_camera(&mut c, &mut rep);
    }
    if runs("bsdf") {
        bench_bsdf(&mut c, &mut rep);
    }
    if runs("lights") {
        bench_lights(&mut c, &mut rep);
    }
    if runs("render") {
        bench_render(&mut c, &mut rep);
    }
    if runs("render_path") {
        bench_render_path(&mut c, &mut rep);
    }
    if rep.explicit {
        let dir = out_dir();
        let mut kv = String::new();
        for (k, v) in &rep.values {
            let _ = writeln!(kv, "{k} {v}");
        }
        let written =
            fs::create_dir_all(&dir).and_then(|_| fs::write(dir.join("veach_results.txt"), kv));
        if let Err(e) = written {
            rep.line(format!("cannot write {}: {e}", dir.display()));
        }
        if runs("rays_sphere") {
            run_embree(&mut rep);
        }
        let mut summary = rep.lines.join("\n");
        summary.push('\n');
        if let Err(e) = fs::write(dir.join("throughput-summary.txt"), summary) {
            eprintln!("cannot write the summary: {e}");
        }
    }
    c.final_summary();
}
