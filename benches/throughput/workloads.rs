//! The inputs of the throughput bench: the splitmix64 stream, the 1M-triangle UV sphere and
//! its rays (workload a), and the scenes loaded from `assets/` (see the bench's documentation).

use glam::Vec3;
use std::path::Path;
use veach::TracedScene;
use veach::accel::{Hit, Ray, offset_ray_origin, triangle_normal};
use veach::integrator::PinholeCamera;
use veach::sampling::Frame;
use veach::scene::{LoadOptions, Scene, load};

/// splitmix64 (see the module docs).
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    pub(crate) fn f32(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    pub(crate) fn dir(&mut self) -> Vec3 {
        let z = 2.0 * self.f32() - 1.0;
        let phi = std::f32::consts::TAU * self.f32();
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// The UV sphere of the module docs.
pub(crate) fn uv_sphere(n: usize) -> Vec<[Vec3; 3]> {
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
pub(crate) fn sphere_rays(n: usize) -> Vec<Ray> {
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
pub(crate) fn bounce_rays(tris: &[[Vec3; 3]], rays: &[Ray], hits: &[Option<Hit>]) -> Vec<Ray> {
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

pub(crate) fn load_scene(rel: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    load(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// veach-mis's scene, camera and render settings.
pub(crate) fn veach_mis() -> (TracedScene, PinholeCamera) {
    let scene = load_scene("assets/veach-mis/scene.toml");
    let cam = scene.cameras[0].clone();
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov).expect("camera");
    (TracedScene::new(scene).expect("lights"), camera)
}
