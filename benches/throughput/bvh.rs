//! The ray sections of the throughput bench: `build` (BVH construction), `rays_sphere`
//! (incoherent rays in the 1M-triangle sphere, workload a) and `rays_camera` (camera and shadow
//! rays of veach-mis, workload b).

use crate::embree::{write_hits, write_rays, write_triangles};
use crate::measure::{Report, fast_group, loadavg, out_dir, slow_group};
use crate::workloads::{bounce_rays, load_scene, sphere_rays, veach_mis};
use crate::{HEIGHT, SPHERE_RAYS, WIDTH};
use criterion::{Criterion, Throughput};
use glam::Vec3;
use std::fs;
use std::hint::black_box;
use veach::accel::{Bvh, Ray, spawn_ray_to};
use veach::integrator::DirectScene;
use veach::lights::ShadingPoint;
use veach::sampling::Pcg32;

pub(crate) fn bench_build(c: &mut Criterion, rep: &mut Report, tris: &[[Vec3; 3]]) {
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

pub(crate) fn bench_rays_sphere(c: &mut Criterion, rep: &mut Report, tris: &[[Vec3; 3]]) {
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

pub(crate) fn bench_rays_camera(c: &mut Criterion, rep: &mut Report) {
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
