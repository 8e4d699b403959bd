//! Empty scenes, a single triangle, degenerate input and invalid rays.

mod common;

use common::*;
use glam::Vec3;
use veach_accel::{Bvh, Ray, intersect_triangle};

#[test]
fn empty_scene_misses_everything() {
    let bvh = Bvh::build(&[]);
    assert_eq!(bvh.len(), 0);
    assert!(bvh.is_empty());
    assert_eq!(bvh.valid_len(), 0);
    assert_eq!(bvh.bounds(), (Vec3::ZERO, Vec3::ZERO));
    let mut rng = SplitMix64(5);
    for _ in 0..10_000 {
        let o = rng.in_box(Vec3::splat(-10.0), Vec3::splat(10.0));
        let d = rng.dir();
        assert!(bvh.intersect(&Ray::infinite(o, d)).is_none());
        assert!(!bvh.occluded(o, d, f32::INFINITY));
        assert!(!bvh.occluded(o, d, 1.0));
    }
}

#[test]
fn single_triangle() {
    let tri = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let bvh = Bvh::build(&[tri]);
    assert_eq!(bvh.len(), 1);
    assert!(!bvh.is_empty());
    assert_eq!(bvh.bounds(), (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)));

    // Straight down onto (0.25, 0.5): t = 2, b1 = 0.25, b2 = 0.5, from both sides.
    for (oz, dz) in [(2.0, -1.0), (-2.0, 1.0)] {
        let ray = Ray::infinite(Vec3::new(0.25, 0.5, oz), Vec3::new(0.0, 0.0, dz));
        let h = bvh.intersect(&ray).expect("hit");
        assert_eq!(h.prim, 0);
        assert!((h.t - 2.0).abs() < 1e-6, "{h:?}");
        assert!(
            (h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.5).abs() < 1e-6,
            "{h:?}"
        );
        assert!((h.point(&tri) - Vec3::new(0.25, 0.5, 0.0)).length() < 1e-6);
        assert!(bvh.occluded(ray.origin, ray.dir, 2.5));
        assert!(
            !bvh.occluded(ray.origin, ray.dir, h.t),
            "t_max is exclusive"
        );
        assert!(!bvh.occluded(ray.origin, ray.dir, 1.5));
        // t is in units of |dir|.
        let h2 = bvh
            .intersect(&Ray::infinite(ray.origin, ray.dir * 4.0))
            .unwrap();
        assert!((h2.t - 0.5).abs() < 1e-6, "{h2:?}");
    }
    // Misses: outside, pointing away, t_max too short.
    let miss = [
        Ray::infinite(Vec3::new(0.75, 0.75, 1.0), Vec3::NEG_Z),
        Ray::infinite(Vec3::new(0.25, 0.25, 1.0), Vec3::Z),
        Ray::new(Vec3::new(0.25, 0.25, 1.0), Vec3::NEG_Z, 0.5),
        Ray::infinite(Vec3::new(-0.5, 0.25, 0.0), Vec3::X), // in the plane
    ];
    for r in miss {
        assert!(bvh.intersect(&r).is_none(), "{r:?}");
        assert!(!bvh.occluded(r.origin, r.dir, r.t_max), "{r:?}");
    }
    // Oblique rays agree with the single-triangle test.
    let mut rng = SplitMix64(9);
    for _ in 0..10_000 {
        let ray = Ray::infinite(rng.in_box(Vec3::splat(-2.0), Vec3::splat(2.0)), rng.dir());
        let a = bvh.intersect(&ray).map(|h| (h.t, h.b1, h.b2));
        let b = intersect_triangle(&ray, &tri).map(|h| (h.t, h.b1, h.b2));
        assert_eq!(a, b);
    }
}

#[test]
fn degenerate_triangles_never_hit_and_never_panic() {
    let n = f32::NAN;
    let inf = f32::INFINITY;
    let good = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let degenerate = [
        [Vec3::ZERO, Vec3::ZERO, Vec3::ZERO],             // a point
        [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],             // collinear
        [Vec3::ZERO, Vec3::Y, Vec3::Y],                   // repeated vertex
        [Vec3::new(n, 0.0, 0.0), Vec3::X, Vec3::Y],       // NaN
        [Vec3::splat(n), Vec3::splat(n), Vec3::splat(n)], // all NaN
        [Vec3::new(inf, 0.0, 0.0), Vec3::X, Vec3::Y],     // infinite
        [
            Vec3::new(0.2, 0.2, -1.0),
            Vec3::new(0.2, 0.2, 1.0),
            Vec3::new(0.2, 0.2, 3.0),
        ], // line along the rays
        [
            Vec3::new(1e-30, 0.0, 0.0),
            Vec3::ZERO,
            Vec3::new(2e-30, 0.0, 0.0),
        ],
    ];
    let mut tris = degenerate.to_vec();
    tris.push(good);
    tris.extend(degenerate);
    let good_index = degenerate.len() as u32;

    // Only degenerate input: everything misses.
    let only_bad = Bvh::build(&degenerate);
    assert_eq!(only_bad.len(), degenerate.len());
    assert_eq!(only_bad.valid_len(), 0);

    let bvh = Bvh::build(&tris);
    assert_eq!(bvh.valid_len(), 1);
    let mut rng = SplitMix64(13);
    for _ in 0..20_000 {
        let o = rng.in_box(Vec3::splat(-2.0), Vec3::splat(2.0));
        let d = rng.dir();
        let ray = Ray::infinite(o, d);
        assert!(only_bad.intersect(&ray).is_none());
        assert!(!only_bad.occluded(o, d, f32::INFINITY));
        if let Some(h) = bvh.intersect(&ray) {
            assert_eq!(h.prim, good_index);
        }
        for t in &degenerate {
            assert!(intersect_triangle(&ray, t).is_none());
        }
    }
    // Straight through the degenerate "line" triangle and the good one.
    let h = bvh
        .intersect(&Ray::infinite(Vec3::new(0.2, 0.2, 5.0), Vec3::NEG_Z))
        .unwrap();
    assert_eq!(h.prim, good_index);
    assert!((h.t - 5.0).abs() < 1e-5, "{h:?}");
}

#[test]
fn invalid_rays_hit_nothing() {
    let tris = uv_sphere(1.0, 20, 20);
    let bvh = Bvh::build(&tris);
    let n = f32::NAN;
    let rays = [
        Ray::infinite(Vec3::ZERO, Vec3::ZERO),
        Ray::infinite(Vec3::ZERO, Vec3::new(n, 0.0, 1.0)),
        Ray::infinite(Vec3::new(n, 0.0, 0.0), Vec3::Z),
        Ray::infinite(Vec3::ZERO, Vec3::new(f32::INFINITY, 0.0, 0.0)),
        Ray::new(Vec3::ZERO, Vec3::Z, n),
        Ray::new(Vec3::ZERO, Vec3::Z, 0.0),
        Ray::new(Vec3::ZERO, Vec3::Z, -1.0),
    ];
    for r in rays {
        assert!(bvh.intersect(&r).is_none(), "{r:?}");
        assert!(!bvh.occluded(r.origin, r.dir, r.t_max), "{r:?}");
    }
    // Sanity: a valid ray from the centre hits.
    assert!(bvh.intersect(&Ray::infinite(Vec3::ZERO, Vec3::Z)).is_some());
}

/// Many identical and coincident triangles: ties, and a build that must not choke.
#[test]
fn coincident_triangles() {
    let tri = [
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
    ];
    let tris = vec![tri; 1000];
    let bvh = Bvh::build(&tris);
    let h = bvh
        .intersect(&Ray::infinite(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z))
        .unwrap();
    assert!(h.prim < 1000 && h.t == 1.0);
    assert!(bvh.occluded(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z, 1.5));
}

/// Geometry spread over many orders of magnitude (exponentially spaced triangles) gives a deep,
/// lopsided tree; results must still match brute force.
#[test]
fn exponentially_spaced_geometry() {
    let mut tris = Vec::new();
    for k in 0..2000 {
        let s = (2.0f32).powf(-(k as f32) * 0.05);
        let c = Vec3::new(s, 0.0, 0.0);
        tris.push([c, c + Vec3::new(0.0, s, 0.0), c + Vec3::new(0.0, 0.0, s)]);
    }
    let bvh = Bvh::build(&tris);
    println!("depth {}", bvh.depth());
    assert!(
        bvh.depth() >= 32,
        "meant to exercise the deep-tree (heap stack) path"
    );
    let mut rng = SplitMix64(21);
    for _ in 0..20_000 {
        let o = Vec3::new(
            rng.range(-1.0, 2.0),
            rng.range(-0.01, 1.0),
            rng.range(-0.01, 1.0),
        ) * rng.range(0.0, 1.0).powi(4);
        let ray = Ray::infinite(o, rng.dir());
        let mut best: Option<(f32, u32)> = None;
        let mut r = ray;
        for (i, t) in tris.iter().enumerate() {
            if let Some(h) = intersect_triangle(&r, t) {
                r.t_max = h.t;
                best = Some((h.t, i as u32));
            }
        }
        assert_eq!(bvh.intersect(&ray).map(|h| (h.t, h.prim)), best);
    }
}
