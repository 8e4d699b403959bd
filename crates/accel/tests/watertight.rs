//! Watertightness (Woop, Benthin & Wald 2013): rays through shared edges and vertices, with the
//! aim point computed in f32 as a lerp of the vertices, must never slip between triangles.

mod common;

use common::*;
use glam::Vec3;
use veach_accel::{Bvh, Ray, intersect_triangle};

/// Orthonormal frame (u, v) of the plane with unit normal n (Duff et al. 2017).
fn frame(n: Vec3) -> (Vec3, Vec3) {
    let s = 1.0f32.copysign(n.z);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x),
        Vec3::new(b, s + n.y * n.y * a, -n.y),
    )
}

/// A random origin at distance 1..4 from `target`, not grazing the plane with normal `n`.
fn origin_toward(rng: &mut SplitMix64, target: Vec3, n: Vec3) -> Vec3 {
    loop {
        let d = rng.dir();
        if d.dot(n).abs() > 0.05 {
            return target + d * rng.range(1.0, 4.0);
        }
    }
}

/// Checks one aimed ray against the BVH and the direct test on `tris`; returns 1 on a leak.
fn leak(bvh: &Bvh, tris: &[[Vec3; 3]], o: Vec3, target: Vec3) -> usize {
    let ray = Ray::infinite(o, target - o);
    let direct = tris.iter().any(|t| intersect_triangle(&ray, t).is_some());
    let through_bvh = bvh.intersect(&ray).is_some();
    let occluded = bvh.occluded(ray.origin, ray.dir, f32::INFINITY);
    assert_eq!(through_bvh, direct);
    assert_eq!(occluded, direct);
    usize::from(!direct)
}

#[test]
fn quad_shared_edge_never_leaks() {
    let mut rng = SplitMix64(100);
    let mut leaks = 0;
    let mut rays = 0;
    for _ in 0..100 {
        let n = rng.dir();
        let (u, v) = frame(n);
        let c = rng.in_box(Vec3::splat(-100.0), Vec3::splat(100.0));
        let s = rng.range(0.01, 10.0);
        // A convex planar quad a b c d (random corners in the four quadrants).
        let corner = |rng: &mut SplitMix64, sx: f32, sy: f32| {
            c + s * (sx * rng.range(0.2, 1.0) * u + sy * rng.range(0.2, 1.0) * v)
        };
        let (a, b, cc, d) = (
            corner(&mut rng, -1.0, -1.0),
            corner(&mut rng, 1.0, -1.0),
            corner(&mut rng, 1.0, 1.0),
            corner(&mut rng, -1.0, 1.0),
        );
        let tris = [[a, b, cc], [a, cc, d]]; // shared edge a-cc
        let bvh = Bvh::build(&tris);
        for _ in 0..1000 {
            let t = rng.range(0.001, 0.999);
            let target = a + t * (cc - a); // f32 lerp: within rounding of the edge
            let o = origin_toward(&mut rng, target, n);
            leaks += leak(&bvh, &tris, o, target);
            rays += 1;
        }
    }
    println!("quad edge: {rays} rays, {leaks} leaks");
    assert_eq!(leaks, 0);
}

#[test]
fn fan_shared_vertex_never_leaks() {
    let mut rng = SplitMix64(200);
    let mut leaks = 0;
    let mut rays = 0;
    for _ in 0..100 {
        let n = rng.dir();
        let (u, v) = frame(n);
        let c = rng.in_box(Vec3::splat(-100.0), Vec3::splat(100.0));
        let s = rng.range(0.01, 10.0);
        // A closed planar fan of k triangles around c, irregular spokes (every angular gap is
        // below 1.8 * 360 / k < 180 degrees, so the fan covers a neighbourhood of c).
        let k = 4 + rng.below(9);
        let mut angles: Vec<f32> = (0..k)
            .map(|i| (i as f32 + rng.range(0.1, 0.9)) * std::f32::consts::TAU / k as f32)
            .collect();
        angles.sort_by(f32::total_cmp);
        let rim: Vec<Vec3> = angles
            .iter()
            .map(|&a| c + s * rng.range(0.3, 1.0) * (a.cos() * u + a.sin() * v))
            .collect();
        let tris: Vec<[Vec3; 3]> = (0..k).map(|i| [c, rim[i], rim[(i + 1) % k]]).collect();
        let bvh = Bvh::build(&tris);
        for j in 0..1000 {
            // Half the rays at the shared vertex itself, half at points on the spokes.
            let target = if j % 2 == 0 {
                c
            } else {
                let r = rim[rng.below(k)];
                c + rng.range(0.0, 0.999) * (r - c)
            };
            let o = origin_toward(&mut rng, target, n);
            leaks += leak(&bvh, &tris, o, target);
            rays += 1;
        }
    }
    println!("fan vertex: {rays} rays, {leaks} leaks");
    assert_eq!(leaks, 0);
}

/// From inside a closed mesh every ray must hit, in particular rays aimed at its vertices and
/// edges.
#[test]
fn closed_sphere_from_inside_never_leaks() {
    let tris = uv_sphere(1.0, 60, 60);
    let bvh = Bvh::build(&tris);
    let mut rng = SplitMix64(300);
    let mut leaks = 0;
    let n = 100_000;
    for j in 0..n {
        let t = &tris[rng.below(tris.len())];
        let target = match j % 3 {
            0 => t[rng.below(3)],
            1 => {
                let (a, b) = (t[0], t[1]);
                a + rng.f32() * (b - a)
            }
            _ => {
                let (a, b) = (t[1], t[2]);
                a + rng.f32() * (b - a)
            }
        };
        let o = rng.in_ball(0.9);
        let ray = Ray::infinite(o, target - o);
        if bvh.intersect(&ray).is_none() {
            leaks += 1;
        }
        assert_eq!(
            bvh.occluded(ray.origin, ray.dir, f32::INFINITY),
            bvh.intersect(&ray).is_some()
        );
    }
    println!("closed sphere: {n} rays, {leaks} leaks");
    assert_eq!(leaks, 0);
}

/// Axis-aligned and oblique rays onto the vertices and edges of a flat grid whose vertices
/// (and box faces) are on exact integer coordinates.
#[test]
fn grid_vertices_and_edges_never_leak() {
    let tris = quad_grid(32);
    let bvh = Bvh::build(&tris);
    let mut rng = SplitMix64(400);
    let mut leaks = 0;
    let n = 100_000;
    for j in 0..n {
        let (i, k) = (1 + rng.below(31), 1 + rng.below(31));
        let p = Vec3::new(i as f32, k as f32, 0.0);
        let target = match j % 4 {
            0 => p,
            1 => p + Vec3::new(rng.f32(), 0.0, 0.0),
            2 => p + Vec3::new(0.0, rng.f32(), 0.0),
            _ => {
                let f = rng.f32();
                p + Vec3::new(f, f, 0.0) // a diagonal
            }
        };
        let o = match rng.below(3) {
            0 => target + Vec3::new(0.0, 0.0, rng.range(0.5, 10.0)), // straight down, d = (0,0,-1)
            1 => target - Vec3::new(0.0, 0.0, rng.range(0.5, 10.0)), // straight up
            _ => origin_toward(&mut rng, target, Vec3::Z),
        };
        let ray = Ray::infinite(o, target - o);
        if bvh.intersect(&ray).is_none() {
            leaks += 1;
        }
    }
    println!("grid: {n} rays, {leaks} leaks");
    assert_eq!(leaks, 0);
}
