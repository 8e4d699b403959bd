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
//! Sections: `build`, `rays_sphere`, `rays_camera`, `bsdf`, `lights`, `render`. With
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

use std::fmt::Write as _;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use criterion::{BenchmarkGroup, Criterion, SamplingMode, Throughput, measurement::WallTime};
use glam::{Vec2, Vec3};
use std::hint::black_box;
use veach::TracedScene;
use veach::accel::{Bvh, Ray, offset_ray_origin, spawn_ray_to, triangle_normal};
use veach::bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};
use veach::integrator::render;
use veach::integrator::{Balance, DirectLighting, DirectScene, PinholeCamera, RenderSettings};
use veach::lights::{
    ConstantEnvironment, Light, PointLight, ShadingPoint, SphereLight, SpotLight, TriangleLight,
    TriangleSampling,
};
use veach::sampling::SamplerKind;
use veach::sampling::warp::{sample_cosine_hemisphere, sample_uniform_hemisphere};
use veach::sampling::{Frame, Pcg32};
use veach::scene::{LoadOptions, load};

/// Latitude bands (and longitude segments) of the UV sphere: 2·708² − 2·708 = 1,001,112
/// triangles.
const SPHERE_N: usize = 708;
/// Rays of workload (a).
const SPHERE_RAYS: usize = 1_000_000;
/// Image size of workload (b) and of the render.
const WIDTH: u32 = 320;
const HEIGHT: u32 = 180;
/// Samples per pixel of one end-to-end render.
const RENDER_SPP: u32 = 8;
/// Inputs per BSDF / light micro-benchmark.
const MICRO_N: usize = 4096;
/// Runs of each explicit measurement (the best is reported).
const RUNS: usize = 3;

// ------------------------------------------------------------------------------------------
// Random numbers and geometry
// ------------------------------------------------------------------------------------------

/// splitmix64 (see the module docs).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn f32(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn dir(&mut self) -> Vec3 {
        let z = 2.0 * self.f32() - 1.0;
        let phi = std::f32::consts::TAU * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// The UV sphere of the module docs.
fn uv_sphere(n: usize) -> Vec<[Vec3; 3]> {
    let vert = |i: usize, j: usize| -> Vec3 {
        if i == 0 {
            return Vec3::Z;
        }
        if i == n {
            return Vec3::NEG_Z;
        }
        let theta = std::f32::consts::PI * i as f32 / n as f32;
        let phi = std::f32::consts::TAU * (j % n) as f32 / n as f32;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    };
    let mut tris = Vec::with_capacity(2 * n * n);
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (
                vert(i, j),
                vert(i + 1, j),
                vert(i + 1, j + 1),
                vert(i, j + 1),
            );
            if i != n - 1 {
                tris.push([a, b, c]);
            }
            if i != 0 {
                tris.push([a, c, d]);
            }
        }
    }
    tris
}

/// The rays of workload (a).
fn sphere_rays(n: usize) -> Vec<Ray> {
    let mut rng = SplitMix64(42);
    (0..n)
        .map(|_| {
            let o = loop {
                let p = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 1.8 - 0.9;
                if p.length_squared() < 0.81 {
                    break p;
                }
            };
            Ray::infinite(o, rng.dir())
        })
        .collect()
}

/// The bounce rays of workload (a) from the closest hits `hits` of `rays`.
fn bounce_rays(tris: &[[Vec3; 3]], rays: &[Ray], hits: &[Option<veach::accel::Hit>]) -> Vec<Ray> {
    let mut rng = SplitMix64(43);
    rays.iter()
        .zip(hits)
        .filter_map(|(r, h)| {
            let h = (*h)?;
            let tri = &tris[h.prim as usize];
            let x = h.point(tri);
            let n = triangle_normal(tri).normalize();
            let n_in = if n.dot(r.dir) > 0.0 { -n } else { n };
            let (u, v) = (rng.f32(), rng.f32());
            let (s, c) = (std::f32::consts::TAU * v).sin_cos();
            let local = Vec3::new(u.sqrt() * c, u.sqrt() * s, (1.0 - u).max(0.0).sqrt());
            let d = Frame::from_normal(n_in).to_world(local);
            Some(Ray::infinite(offset_ray_origin(x, n, d), d))
        })
        .collect()
}

// ------------------------------------------------------------------------------------------
// Measurement and reporting
// ------------------------------------------------------------------------------------------

fn loadavg() -> String {
    fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "n/a".into())
}

/// Explicit results: printed lines and `key value` pairs.
struct Report {
    lines: Vec<String>,
    values: Vec<(String, f64)>,
    explicit: bool,
}

impl Report {
    fn line(&mut self, s: String) {
        println!("{s}");
        self.lines.push(s);
    }

    fn value(&mut self, key: &str, v: f64) {
        self.values.push((key.to_string(), v));
    }

    /// Runs `f` `RUNS` times (after one untimed warm-up run when `warm`); returns the best
    /// wall time, the best on-CPU time of this thread, all wall times and the last result.
    fn time<R>(&mut self, warm: bool, mut f: impl FnMut() -> R) -> Timing<R> {
        if warm {
            black_box(f());
        }
        let mut walls = Vec::new();
        let (mut best_cpu, mut best_proc) = (f64::INFINITY, f64::INFINITY);
        let mut out = None;
        let secs = |a: Option<u64>, b: Option<u64>| match (a, b) {
            (Some(a), Some(b)) => b.saturating_sub(a) as f64 * 1e-9,
            _ => f64::INFINITY,
        };
        for _ in 0..RUNS {
            let (c0, p0) = (cpu_ns(THREAD_CPU), cpu_ns(PROCESS_CPU));
            let t0 = Instant::now();
            let r = f();
            walls.push(t0.elapsed().as_secs_f64());
            best_proc = best_proc.min(secs(p0, cpu_ns(PROCESS_CPU)));
            best_cpu = best_cpu.min(secs(c0, cpu_ns(THREAD_CPU)));
            out = Some(black_box(r));
        }
        Timing {
            wall: walls.iter().cloned().fold(f64::INFINITY, f64::min),
            cpu: best_cpu,
            proc_cpu: best_proc,
            walls,
            out: out.expect("RUNS > 0"),
        }
    }

    /// Explicit Mrays/s of `f` (which returns a count shown as `[count/n]`) over `n` rays.
    fn rays(&mut self, key: &str, n: usize, mut f: impl FnMut() -> usize) -> f64 {
        if !self.explicit {
            return 0.0;
        }
        let load = loadavg();
        let t = self.time(false, &mut f);
        let rate = n as f64 / t.wall / 1e6;
        let cpu_rate = n as f64 / t.cpu / 1e6;
        let all: Vec<String> = t
            .walls
            .iter()
            .map(|w| format!("{:.3}", n as f64 / w / 1e6))
            .collect();
        self.line(format!(
            "{key}: {rate:.3} Mrays/s ({:.0} ns/ray), on-CPU {cpu_rate:.3} Mrays/s (runs: {}) \
             [{}/{n}] (loadavg {load})",
            1e3 / rate,
            all.join(", "),
            t.out
        ));
        self.value(&format!("{key}_mrays"), rate);
        self.value(&format!("{key}_cpu_mrays"), cpu_rate);
        rate
    }

    /// Explicit ns per call of `f`, which makes `calls` calls per run: `(wall, on-CPU)`.
    fn ns_per_call(&mut self, key: &str, calls: usize, mut f: impl FnMut() -> f32) -> (f64, f64) {
        if !self.explicit {
            return (0.0, 0.0);
        }
        let t = self.time(true, &mut f);
        let (ns, cpu) = (t.wall * 1e9 / calls as f64, t.cpu * 1e9 / calls as f64);
        self.value(&format!("{key}_ns"), ns);
        self.value(&format!("{key}_cpu_ns"), cpu);
        (ns, cpu)
    }
}

/// The result of [`Report::time`].
struct Timing<R> {
    /// Best wall time (s).
    wall: f64,
    /// Best on-CPU time of the calling thread (s; infinite if unknown).
    cpu: f64,
    /// Best CPU time of the whole process, all threads (s; infinite if unknown).
    proc_cpu: f64,
    /// All wall times (s).
    walls: Vec<f64>,
    /// The last run's result.
    out: R,
}

/// `CLOCK_THREAD_CPUTIME_ID`: CPU time of the calling thread.
const THREAD_CPU: i32 = 3;
/// `CLOCK_PROCESS_CPUTIME_ID`: CPU time of all threads of the process.
const PROCESS_CPU: i32 = 2;

/// CPU time in ns of `clock` (Linux `clock_gettime`). Unlike wall time it does not count the
/// time spent waiting for a core while other processes run, so it is the steadier figure on a
/// shared machine (it still includes their effect on the shared caches and memory).
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
fn cpu_ns(clock: i32) -> Option<u64> {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid `struct timespec` (two 64-bit fields on 64-bit Linux).
    let rc = unsafe { clock_gettime(clock, &mut ts) };
    (rc == 0).then(|| ts.sec as u64 * 1_000_000_000 + ts.nsec as u64)
}

#[cfg(not(all(target_os = "linux", target_pointer_width = "64")))]
fn cpu_ns(_clock: i32) -> Option<u64> {
    None
}

fn out_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target")
        .join("veach-bench")
}

fn write_rays(path: &Path, rays: &[Ray]) -> std::io::Result<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    for r in rays {
        for x in [
            r.origin.x, r.origin.y, r.origin.z, r.dir.x, r.dir.y, r.dir.z, r.t_max,
        ] {
            w.write_all(&x.to_le_bytes())?;
        }
    }
    w.flush()
}

fn write_hits(path: &Path, hits: &[Option<veach::accel::Hit>]) -> std::io::Result<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    for h in hits {
        let (t, prim) = h.map_or((f32::INFINITY, -1), |h| (h.t, h.prim as i32));
        w.write_all(&t.to_le_bytes())?;
        w.write_all(&prim.to_le_bytes())?;
    }
    w.flush()
}

fn write_triangles(path: &Path, tris: &[[Vec3; 3]]) -> std::io::Result<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    for t in tris {
        for v in t {
            for x in [v.x, v.y, v.z] {
                w.write_all(&x.to_le_bytes())?;
            }
        }
    }
    w.flush()
}

/// A criterion group for one long routine per iteration (≈ `secs` / 10 seconds): 10 flat
/// samples.
fn slow_group<'a>(c: &'a mut Criterion, name: &str, secs: u64) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(secs));
    g
}

/// A criterion group for short routines (≈ 10 µs – 10 ms per iteration).
fn fast_group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    g
}

fn load_scene(rel: &str) -> veach::scene::Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

// ------------------------------------------------------------------------------------------
// Sections
// ------------------------------------------------------------------------------------------

fn bench_build(c: &mut Criterion, rep: &mut Report, tris: &[[Vec3; 3]]) {
    let threads = rayon::current_num_threads();
    let pool1 = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("1-thread pool");
    let cornell = load_scene("assets/cornell-box/scene.toml");
    if rep.explicit {
        for (key, label, one) in [
            (
                "build_sphere_global",
                format!("global pool, {threads} threads"),
                false,
            ),
            ("build_sphere_1thread", "1 thread".to_string(), true),
        ] {
            let load = loadavg();
            let t = rep.time(false, || {
                if one {
                    pool1.install(|| Bvh::build(tris))
                } else {
                    Bvh::build(tris)
                }
            });
            let (best, times, bvh) = (t.wall, t.walls, t.out);
            rep.line(format!(
                "build sphere ({} tris, {label}): {:.3} s (runs: {}; depth {}) (loadavg {load})",
                tris.len(),
                best,
                times
                    .iter()
                    .map(|t| format!("{t:.3}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                bvh.depth()
            ));
            rep.value(&format!("{key}_s"), best);
        }
        for (key, label, one) in [
            (
                "build_cornell_global",
                format!("global pool, {threads} threads"),
                false,
            ),
            ("build_cornell_1thread", "1 thread".to_string(), true),
        ] {
            let load = loadavg();
            let reps = 200;
            let best = rep
                .time(true, || {
                    for _ in 0..reps {
                        black_box(if one {
                            pool1.install(|| Bvh::build(&cornell.triangles))
                        } else {
                            Bvh::build(&cornell.triangles)
                        });
                    }
                })
                .wall;
            rep.line(format!(
                "build cornell box ({} tris, {label}): {:.1} µs (loadavg {load})",
                cornell.triangles.len(),
                best / reps as f64 * 1e6
            ));
            rep.value(&format!("{key}_us"), best / reps as f64 * 1e6);
        }
    }
    let mut g = slow_group(c, "build", 20);
    g.throughput(Throughput::Elements(tris.len() as u64));
    g.bench_function("sphere_1m/global_pool", |b| b.iter(|| Bvh::build(tris)));
    g.bench_function("sphere_1m/1thread", |b| {
        b.iter(|| pool1.install(|| Bvh::build(tris)))
    });
    g.finish();
    let mut g = fast_group(c, "build");
    g.throughput(Throughput::Elements(cornell.triangles.len() as u64));
    g.bench_function("cornell_box/global_pool", |b| {
        b.iter(|| Bvh::build(&cornell.triangles))
    });
    g.bench_function("cornell_box/1thread", |b| {
        b.iter(|| pool1.install(|| Bvh::build(&cornell.triangles)))
    });
    g.finish();
}

fn bench_rays_sphere(c: &mut Criterion, rep: &mut Report, tris: &[[Vec3; 3]]) {
    let bvh = Bvh::build(tris);
    let rays = sphere_rays(SPHERE_RAYS);
    let hits: Vec<_> = rays.iter().map(|r| bvh.intersect(r)).collect();
    let shadow: Vec<Ray> = rays
        .iter()
        .zip(&hits)
        .map(|(r, h)| Ray::new(r.origin, r.dir, 0.99 * h.map_or(f32::INFINITY, |h| h.t)))
        .collect();
    let bounce = bounce_rays(tris, &rays, &hits);
    let bounce_hits: Vec<_> = bounce.iter().map(|r| bvh.intersect(r)).collect();
    let shadow_occ: Vec<bool> = shadow
        .iter()
        .map(|r| bvh.occluded(r.origin, r.dir, r.t_max))
        .collect();
    let n_hit = hits.iter().flatten().count();
    let mean_t = hits.iter().flatten().map(|h| h.t as f64).sum::<f64>() / n_hit.max(1) as f64;
    let n_bhit = bounce_hits.iter().flatten().count();
    let mean_bt = bounce_hits
        .iter()
        .flatten()
        .map(|h| h.t as f64)
        .sum::<f64>()
        / n_bhit.max(1) as f64;
    let n_occ = shadow_occ.iter().filter(|&&o| o).count();

    if rep.explicit {
        rep.line(format!(
            "sphere: {} triangles, BVH depth {}; {} rays: {n_hit} hit (mean t {mean_t:.6}), \
             {} bounce rays: {n_bhit} hit (mean t {mean_bt:.6}), shadow 0.99 t_hit: {n_occ} occluded",
            tris.len(),
            bvh.depth(),
            rays.len(),
            bounce.len()
        ));
        rep.value("sphere_closest_hits", n_hit as f64);
        rep.value("sphere_closest_mean_t", mean_t);
        rep.value("sphere_bounce_hits", n_bhit as f64);
        rep.value("sphere_bounce_mean_t", mean_bt);
        rep.value("sphere_shadow_occluded", n_occ as f64);
        let dir = out_dir();
        let written = fs::create_dir_all(&dir)
            .and_then(|_| write_triangles(&dir.join("sphere_triangles.f32"), tris))
            .and_then(|_| write_rays(&dir.join("rays_closest.f32"), &rays))
            .and_then(|_| write_rays(&dir.join("rays_shadow.f32"), &shadow))
            .and_then(|_| write_rays(&dir.join("rays_bounce.f32"), &bounce))
            .and_then(|_| write_hits(&dir.join("veach_closest.hit"), &hits))
            .and_then(|_| write_hits(&dir.join("veach_bounce.hit"), &bounce_hits))
            .and_then(|_| {
                let bytes: Vec<u8> = shadow_occ.iter().map(|&o| o as u8).collect();
                fs::write(dir.join("veach_shadow.u8"), bytes)
            });
        match written {
            Ok(()) => rep.line(format!("wrote workload (a) to {}", dir.display())),
            Err(e) => rep.line(format!("cannot write {}: {e}", dir.display())),
        }

        rep.rays("sphere_closest", rays.len(), || {
            rays.iter().filter(|r| bvh.intersect(r).is_some()).count()
        });
        rep.rays("sphere_shadow", shadow.len(), || {
            shadow
                .iter()
                .filter(|r| bvh.occluded(r.origin, r.dir, r.t_max))
                .count()
        });
        rep.rays("sphere_occluded_inf", rays.len(), || {
            rays.iter()
                .filter(|r| bvh.occluded(r.origin, r.dir, f32::INFINITY))
                .count()
        });
        rep.rays("sphere_bounce", bounce.len(), || {
            bounce.iter().filter(|r| bvh.intersect(r).is_some()).count()
        });
    }

    let mut g = slow_group(c, "rays_sphere", 25);
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function("closest", |b| {
        b.iter(|| rays.iter().filter(|r| bvh.intersect(r).is_some()).count())
    });
    g.bench_function("shadow_0.99", |b| {
        b.iter(|| {
            shadow
                .iter()
                .filter(|r| bvh.occluded(r.origin, r.dir, r.t_max))
                .count()
        })
    });
    g.bench_function("occluded_inf", |b| {
        b.iter(|| {
            rays.iter()
                .filter(|r| bvh.occluded(r.origin, r.dir, f32::INFINITY))
                .count()
        })
    });
    g.throughput(Throughput::Elements(bounce.len() as u64));
    g.bench_function("bounce", |b| {
        b.iter(|| bounce.iter().filter(|r| bvh.intersect(r).is_some()).count())
    });
    g.finish();
}

/// veach-mis's scene, camera and render settings.
fn veach_mis() -> (TracedScene, PinholeCamera) {
    let scene = load_scene("assets/veach-mis/scene.toml");
    let cam = scene.cameras[0].clone();
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov).expect("camera");
    (TracedScene::new(scene).expect("lights"), camera)
}

fn bench_rays_camera(c: &mut Criterion, rep: &mut Report) {
    let (scene, camera) = veach_mis();
    let origin = camera.origin();
    let dirs: Vec<Vec3> = (0..HEIGHT)
        .flat_map(|y| (0..WIDTH).map(move |x| (x, y)))
        .map(|(x, y)| camera.direction(x as f32 + 0.5, y as f32 + 0.5, WIDTH, HEIGHT))
        .collect();
    let mut shadow: Vec<Ray> = Vec::new();
    let mut n_hit = 0;
    for (pixel, &d) in dirs.iter().enumerate() {
        let Some(hit) = scene.intersect(origin, d) else {
            continue;
        };
        n_hit += 1;
        if hit.light.is_some() {
            continue;
        }
        let n = if hit.ng.dot(d) > 0.0 { -hit.ng } else { hit.ng };
        let mut rng = Pcg32::for_sample(1, pixel as u64, 0);
        let Some((i, _)) = scene.light_sampler().sample(rng.next_f32()) else {
            continue;
        };
        let sp = ShadingPoint { p: hit.p, n };
        if let Some(ls) = scene.lights()[i].sample_li(&sp, rng.next_2d()) {
            let ng_light = (ls.n != Vec3::ZERO).then_some(ls.n);
            let (o, d, t_max) = spawn_ray_to(hit.p, n, ls.p, ng_light);
            shadow.push(Ray::new(o, d, t_max));
        }
    }
    let n_occ = shadow
        .iter()
        .filter(|r| scene.occluded(r.origin, r.dir, r.t_max))
        .count();
    if rep.explicit {
        rep.line(format!(
            "veach-mis {WIDTH}x{HEIGHT}: {} camera rays, {n_hit} hit; {} shadow rays, {n_occ} occluded",
            dirs.len(),
            shadow.len()
        ));
        let dir = out_dir();
        let cam_rays: Vec<Ray> = dirs.iter().map(|&d| Ray::infinite(origin, d)).collect();
        if let Err(e) = fs::create_dir_all(&dir)
            .and_then(|_| write_rays(&dir.join("camera_rays.f32"), &cam_rays))
            .and_then(|_| write_rays(&dir.join("camera_shadow_rays.f32"), &shadow))
        {
            rep.line(format!("cannot write {}: {e}", dir.display()));
        }
        // Many passes per run: one pass is only a few milliseconds.
        let passes = 20;
        rep.rays("camera_closest", dirs.len() * passes, || {
            let mut n = 0;
            for _ in 0..passes {
                n += dirs
                    .iter()
                    .filter(|&&d| scene.intersect(origin, d).is_some())
                    .count();
            }
            n
        });
        rep.rays("camera_shadow", shadow.len() * passes, || {
            let mut n = 0;
            for _ in 0..passes {
                n += shadow
                    .iter()
                    .filter(|r| scene.occluded(r.origin, r.dir, r.t_max))
                    .count();
            }
            n
        });
    }
    let mut g = slow_group(c, "rays_camera", 2);
    g.throughput(Throughput::Elements(dirs.len() as u64));
    g.bench_function("closest", |b| {
        b.iter(|| {
            dirs.iter()
                .filter(|&&d| scene.intersect(origin, d).is_some())
                .count()
        })
    });
    g.throughput(Throughput::Elements(shadow.len() as u64));
    g.bench_function("shadow", |b| {
        b.iter(|| {
            shadow
                .iter()
                .filter(|r| scene.occluded(r.origin, r.dir, r.t_max))
                .count()
        })
    });
    g.finish();
}

/// One BSDF input: `wo`, `wi`, `uc`, `u`.
type BsdfInput = (Vec3, Vec3, f32, Vec2);

fn bench_bsdf(c: &mut Criterion, rep: &mut Report) {
    let mut rng = Pcg32::new(7, 11);
    let inputs: Vec<BsdfInput> = (0..MICRO_N)
        .map(|_| {
            let wo = sample_cosine_hemisphere(rng.next_2d());
            let wi = sample_uniform_hemisphere(rng.next_2d());
            let uc = rng.next_f32();
            (wo, wi, uc, rng.next_2d())
        })
        .collect();
    let bsdfs: [(&str, Bsdf); 4] = [
        ("lambert", Lambert::new(Vec3::splat(0.5)).into()),
        (
            "ward_iso_0.05",
            Ward::isotropic(Vec3::splat(0.05), Vec3::splat(0.8), 0.05).into(),
        ),
        (
            "ward_aniso_0.05x0.2",
            Ward::new(Vec3::splat(0.05), Vec3::splat(0.8), 0.05, 0.2).into(),
        ),
        (
            "ggx_m0.5_r0.5",
            GgxMetalRough::new(Vec3::new(0.9, 0.6, 0.3), 0.5, 0.5).into(),
        ),
    ];
    let sample = |b: &Bsdf| -> f32 {
        let mut acc = 0.0;
        for &(wo, _, uc, u) in &inputs {
            if let Some(s) = b.sample(black_box(wo), uc, u) {
                acc += s.pdf.value();
            }
        }
        acc
    };
    let eval = |b: &Bsdf| -> f32 {
        let mut acc = 0.0;
        for &(wo, wi, _, _) in &inputs {
            acc += b.eval(black_box(wo), wi).x;
        }
        acc
    };
    let pdf = |b: &Bsdf| -> f32 {
        let mut acc = 0.0;
        for &(wo, wi, _, _) in &inputs {
            acc += b.pdf(black_box(wo), wi).value();
        }
        acc
    };
    if rep.explicit {
        let load = loadavg();
        let reps = 400;
        let mut table = String::new();
        for (name, b) in &bsdfs {
            let mut cells = Vec::new();
            for (op, f) in [
                ("sample", &sample as &dyn Fn(&Bsdf) -> f32),
                ("eval", &eval),
                ("pdf", &pdf),
            ] {
                let (ns, cpu) =
                    rep.ns_per_call(&format!("bsdf_{name}_{op}"), MICRO_N * reps, || {
                        (0..reps).map(|_| f(black_box(b))).sum()
                    });
                cells.push(format!("{ns:7.1} /{cpu:7.1}"));
            }
            let _ = writeln!(table, "  {name:<22} {}", cells.join("  "));
        }
        rep.line(format!(
            "BSDF ns/call, wall / on-CPU (loadavg {load}):\n  {:<22} {:>16}  {:>16}  {:>16}\n{}",
            "bsdf",
            "sample",
            "eval",
            "pdf",
            table.trim_end()
        ));
    }
    let mut g = fast_group(c, "bsdf");
    g.throughput(Throughput::Elements(MICRO_N as u64));
    for (name, b) in &bsdfs {
        g.bench_function(format!("{name}/sample"), |bn| bn.iter(|| sample(b)));
        g.bench_function(format!("{name}/eval"), |bn| bn.iter(|| eval(b)));
        g.bench_function(format!("{name}/pdf"), |bn| bn.iter(|| pdf(b)));
    }
    g.finish();
}

/// A light and its shading points with their samples, for `pdf_li`.
struct LightCase {
    name: &'static str,
    light: Light,
    points: Vec<(ShadingPoint, Vec2)>,
    /// `(sp, wi, p_light)` of the points whose sample succeeded.
    pdf_inputs: Vec<(ShadingPoint, Vec3, Vec3)>,
}

fn light_case(name: &'static str, light: Light, inside: bool) -> LightCase {
    let mut rng = Pcg32::new(9, 13);
    let points: Vec<(ShadingPoint, Vec2)> = (0..MICRO_N)
        .map(|_| {
            let p = if inside {
                loop {
                    let p = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0)
                        * 0.9;
                    if p.length_squared() < 0.81 {
                        break p;
                    }
                }
            } else {
                let (a, b, c) = (rng.next_f32(), rng.next_f32(), rng.next_f32());
                Vec3::new(2.0 * a - 1.0, 2.0 * b - 1.0, c)
            };
            (ShadingPoint { p, n: Vec3::Z }, rng.next_2d())
        })
        .collect();
    let pdf_inputs = points
        .iter()
        .filter_map(|(sp, u)| light.sample_li(sp, *u).map(|s| (*sp, s.wi, s.p)))
        .collect();
    LightCase {
        name,
        light,
        points,
        pdf_inputs,
    }
}

fn bench_lights(c: &mut Criterion, rep: &mut Report) {
    let tri = [
        Vec3::new(-0.5, -0.5, 2.0),
        Vec3::new(0.5, -0.5, 2.0),
        Vec3::new(0.0, 0.5, 2.0),
    ];
    let tri_light = |s| -> Light {
        TriangleLight::new(tri, Vec3::ONE, true, s)
            .expect("triangle light")
            .into()
    };
    let cases = [
        light_case("triangle_area", tri_light(TriangleSampling::Area), false),
        light_case(
            "triangle_solid_angle",
            tri_light(TriangleSampling::SolidAngle),
            false,
        ),
        light_case(
            "sphere_outside",
            SphereLight::new(Vec3::new(0.0, 0.0, 3.0), 0.5, Vec3::ONE)
                .expect("sphere")
                .into(),
            false,
        ),
        light_case(
            "sphere_inside",
            SphereLight::new(Vec3::ZERO, 1.0, Vec3::ONE)
                .expect("sphere")
                .into(),
            true,
        ),
        light_case(
            "point",
            PointLight::new(Vec3::new(0.0, 0.0, 3.0), Vec3::splat(10.0), None).into(),
            false,
        ),
        light_case(
            "spot",
            SpotLight::new(
                Vec3::new(0.0, 0.0, 3.0),
                Vec3::NEG_Z,
                Vec3::splat(10.0),
                20f32.to_radians(),
                30f32.to_radians(),
                None,
            )
            .into(),
            false,
        ),
        light_case(
            "environment",
            ConstantEnvironment::new(Vec3::ONE, 10.0).into(),
            false,
        ),
    ];
    if let Light::Triangle(t) = &cases[1].light {
        let solid = cases[1]
            .points
            .iter()
            .filter(|(sp, _)| t.technique_at(sp.p) == TriangleSampling::SolidAngle)
            .count();
        assert_eq!(solid, MICRO_N, "every point must use spherical sampling");
    }
    let sample = |lc: &LightCase| -> f32 {
        let mut acc = 0.0;
        for (sp, u) in &lc.points {
            if let Some(s) = lc.light.sample_li(black_box(sp), *u) {
                acc += s.distance;
            }
        }
        acc
    };
    let pdf = |lc: &LightCase| -> f32 {
        let mut acc = 0.0;
        for (sp, wi, p) in &lc.pdf_inputs {
            acc += lc.light.pdf_li(black_box(sp), *wi, *p).value();
        }
        acc
    };
    if rep.explicit {
        let load = loadavg();
        let reps = 400;
        let mut table = String::new();
        for lc in &cases {
            let (ns_s, cpu_s) = rep.ns_per_call(
                &format!("light_{}_sample_li", lc.name),
                MICRO_N * reps,
                || (0..reps).map(|_| sample(black_box(lc))).sum(),
            );
            let (ns_p, cpu_p) = rep.ns_per_call(
                &format!("light_{}_pdf_li", lc.name),
                lc.pdf_inputs.len() * reps,
                || (0..reps).map(|_| pdf(black_box(lc))).sum(),
            );
            let _ = writeln!(
                table,
                "  {:<22} {ns_s:7.1} /{cpu_s:7.1}  {ns_p:7.1} /{cpu_p:7.1}   ({}/{MICRO_N} samples valid)",
                lc.name,
                lc.pdf_inputs.len()
            );
        }
        rep.line(format!(
            "light ns/call, wall / on-CPU (loadavg {load}):\n  {:<22} {:>16}  {:>16}\n{}",
            "light",
            "sample_li",
            "pdf_li",
            table.trim_end()
        ));
    }
    let mut g = fast_group(c, "lights");
    for lc in &cases {
        g.throughput(Throughput::Elements(lc.points.len() as u64));
        g.bench_function(format!("{}/sample_li", lc.name), |b| b.iter(|| sample(lc)));
        g.throughput(Throughput::Elements(lc.pdf_inputs.len().max(1) as u64));
        g.bench_function(format!("{}/pdf_li", lc.name), |b| b.iter(|| pdf(lc)));
    }
    g.finish();
}

fn bench_render(c: &mut Criterion, rep: &mut Report) {
    let (scene, camera) = veach_mis();
    let estimator = DirectLighting {
        weight: Balance,
        light_samples: 1,
        bsdf_samples: 1,
    };
    let settings = RenderSettings {
        sampler: SamplerKind::Independent,
        width: WIDTH,
        height: HEIGHT,
        spp: RENDER_SPP,
        time_limit: None,
        seed: 0,
        pass_spp: 1,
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

/// Runs `benches/embree/embree_rays.py` on the exported files, if Python and embreex are there.
fn run_embree(rep: &mut Report) {
    if std::env::var_os("VEACH_BENCH_NO_EMBREE").is_some() {
        rep.line("embree: skipped (VEACH_BENCH_NO_EMBREE is set)".into());
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/embree/embree_rays.py");
    let dir = out_dir();
    match Command::new("python3").arg(&script).arg(&dir).output() {
        Err(e) => rep.line(format!("embree: skipped (cannot run python3: {e})")),
        Ok(out) => {
            let stdout = String::from_utf8_lossy(&out.stdout);
            let stderr = String::from_utf8_lossy(&out.stderr);
            match out.status.code() {
                Some(0) => rep.line(format!(
                    "embree (python3 {}):\n{}",
                    script.display(),
                    stdout.trim_end()
                )),
                Some(3) => rep.line(format!("embree: skipped: {}", stdout.trim_end())),
                code => rep.line(format!(
                    "embree: the script failed (exit {code:?}):\n{}\n{}",
                    stdout.trim_end(),
                    stderr.trim_end()
                )),
            }
        }
    }
}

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
