//! Shared helpers for the veach-accel integration tests: a tiny PRNG and procedural meshes.
#![allow(dead_code)]

use glam::Vec3;

/// splitmix64 (Steele, Lea & Flood 2014): tiny, seedable, good enough for test inputs.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Uniform on the unit sphere.
    pub fn dir(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
    /// Uniform in the box [lo, hi].
    pub fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        Vec3::new(
            self.range(lo.x, hi.x),
            self.range(lo.y, hi.y),
            self.range(lo.z, hi.z),
        )
    }
    /// Uniform in the ball of radius r.
    pub fn in_ball(&mut self, r: f32) -> Vec3 {
        loop {
            let p = self.in_box(Vec3::splat(-1.0), Vec3::splat(1.0));
            if p.length_squared() <= 1.0 {
                return p * r;
            }
        }
    }
}

/// A closed UV sphere of radius `r` (shared vertices, outward winding), about
/// `2 * nlat * nlon` triangles. Poles are exact `(0, 0, ±r)`.
pub fn uv_sphere(r: f32, nlat: usize, nlon: usize) -> Vec<[Vec3; 3]> {
    let vert = |i: usize, j: usize| -> Vec3 {
        if i == 0 {
            return Vec3::new(0.0, 0.0, r);
        }
        if i == nlat {
            return Vec3::new(0.0, 0.0, -r);
        }
        let theta = std::f32::consts::PI * i as f32 / nlat as f32;
        let phi = std::f32::consts::TAU * (j % nlon) as f32 / nlon as f32;
        r * Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        )
    };
    let mut tris = Vec::with_capacity(2 * nlat * nlon);
    for i in 0..nlat {
        for j in 0..nlon {
            let a = vert(i, j);
            let b = vert(i + 1, j);
            let c = vert(i + 1, j + 1);
            let d = vert(i, j + 1);
            if i != nlat - 1 {
                tris.push([a, b, c]);
            }
            if i != 0 {
                tris.push([a, c, d]);
            }
        }
    }
    // Outward winding.
    for t in &mut tris {
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        if n.dot(t[0] + t[1] + t[2]) < 0.0 {
            t.swap(1, 2);
        }
    }
    tris
}

/// `n` random triangles in the box [-1, 1]^3 with edge lengths up to `size`.
pub fn soup(rng: &mut SplitMix64, n: usize, size: f32) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|_| {
            let c = rng.in_box(Vec3::splat(-1.0), Vec3::splat(1.0));
            [
                c + rng.dir() * rng.range(0.0, size),
                c + rng.dir() * rng.range(0.0, size),
                c + rng.dir() * rng.range(0.0, size),
            ]
        })
        .collect()
}

/// An `n x n` grid of unit quads (two triangles each) in the plane z = 0 over [0, n]^2,
/// diagonals alternating, vertices on exact integer coordinates.
pub fn quad_grid(n: usize) -> Vec<[Vec3; 3]> {
    let v = |i: usize, j: usize| Vec3::new(i as f32, j as f32, 0.0);
    let mut tris = Vec::with_capacity(2 * n * n);
    for i in 0..n {
        for j in 0..n {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            if (i + j) % 2 == 0 {
                tris.push([a, b, c]);
                tris.push([a, c, d]);
            } else {
                tris.push([a, b, d]);
                tris.push([b, c, d]);
            }
        }
    }
    tris
}

/// Unit geometric normal of a triangle.
pub fn unit_normal(t: &[Vec3; 3]) -> Vec3 {
    (t[1] - t[0]).cross(t[2] - t[0]).normalize()
}

/// A point on triangle `t` at barycentrics drawn uniformly, computed in f32.
pub fn point_on(rng: &mut SplitMix64, t: &[Vec3; 3]) -> Vec3 {
    let (mut u, mut v) = (rng.f32(), rng.f32());
    if u + v > 1.0 {
        u = 1.0 - u;
        v = 1.0 - v;
    }
    (1.0 - u - v) * t[0] + u * t[1] + v * t[2]
}
