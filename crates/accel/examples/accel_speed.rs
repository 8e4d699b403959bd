//! Build time and single-threaded ray throughput of `veach_accel::Bvh` on a procedurally
//! tessellated sphere of about one million triangles, with random origins inside it and random
//! directions (incoherent rays, every ray hits).
//!
//! `cargo run -p veach-accel --release --example accel_speed [-- N_LAT]`

use std::time::Instant;

use glam::Vec3;
use veach_accel::{Bvh, Ray};

/// splitmix64.
struct Rng(u64);
impl Rng {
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

fn uv_sphere(nlat: usize, nlon: usize) -> Vec<[Vec3; 3]> {
    let vert = |i: usize, j: usize| -> Vec3 {
        if i == 0 {
            return Vec3::Z;
        }
        if i == nlat {
            return Vec3::NEG_Z;
        }
        let theta = std::f32::consts::PI * i as f32 / nlat as f32;
        let phi = std::f32::consts::TAU * (j % nlon) as f32 / nlon as f32;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    };
    let mut tris = Vec::with_capacity(2 * nlat * nlon);
    for i in 0..nlat {
        for j in 0..nlon {
            let (a, b, c, d) = (
                vert(i, j),
                vert(i + 1, j),
                vert(i + 1, j + 1),
                vert(i, j + 1),
            );
            if i != nlat - 1 {
                tris.push([a, b, c]);
            }
            if i != 0 {
                tris.push([a, c, d]);
            }
        }
    }
    tris
}

fn main() {
    let nlat: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(708);
    let tris = uv_sphere(nlat, nlat);
    println!("sphere: {} triangles", tris.len());

    // Build: default rayon pool (all cores), then a 1-thread pool.
    let threads = rayon::current_num_threads();
    let t0 = Instant::now();
    let bvh = Bvh::build(&tris);
    println!(
        "build ({threads} threads): {:.3} s (depth {})",
        t0.elapsed().as_secs_f64(),
        bvh.depth()
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("thread pool");
    let t0 = Instant::now();
    let bvh1 = pool.install(|| Bvh::build(&tris));
    println!("build (1 thread):  {:.3} s", t0.elapsed().as_secs_f64());
    drop(bvh1);

    let n = 1_000_000;
    let mut rng = Rng(42);
    let rays: Vec<Ray> = (0..n)
        .map(|_| {
            let o = loop {
                let p = Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 1.8 - 0.9;
                if p.length_squared() < 0.81 {
                    break p;
                }
            };
            Ray::infinite(o, rng.dir())
        })
        .collect();

    // Each measurement is repeated; the best of the runs is reported (the machine may be
    // shared), with all runs listed.
    let runs = 3;
    let measure = |name: &str, f: &mut dyn FnMut() -> usize| {
        let mut rates = Vec::new();
        let mut count = 0;
        for _ in 0..runs {
            let t0 = Instant::now();
            count = f();
            rates.push(n as f64 / t0.elapsed().as_secs_f64() / 1e6);
        }
        let best = rates.iter().cloned().fold(0.0, f64::max);
        let all: Vec<String> = rates.iter().map(|r| format!("{r:.2}")).collect();
        println!(
            "{name}: {best:.2} Mrays/s (runs: {}) [{count}/{n}]",
            all.join(", ")
        );
    };

    let t_hit: Vec<f32> = rays
        .iter()
        .map(|r| bvh.intersect(r).map_or(f32::INFINITY, |h| h.t))
        .collect();
    let mut sink = 0.0f64;
    measure("closest hit", &mut || {
        let mut hits = 0;
        for r in &rays {
            if let Some(h) = bvh.intersect(r) {
                hits += 1;
                sink += h.t as f64;
            }
        }
        hits
    });
    // Unbounded segments: every ray is occluded, traversal stops at the first hit found.
    measure("occluded, t_max = inf (all occluded)", &mut || {
        rays.iter()
            .filter(|r| bvh.occluded(r.origin, r.dir, f32::INFINITY))
            .count()
    });
    // Segments ending at 99% of the hit distance: nothing is occluded and the whole segment is
    // traversed (the shadow ray of a visible light).
    measure("occluded, t_max = 0.99 t_hit (none occluded)", &mut || {
        rays.iter()
            .zip(&t_hit)
            .filter(|(r, t)| bvh.occluded(r.origin, r.dir, 0.99 * **t))
            .count()
    });
    std::hint::black_box(sink);
}
