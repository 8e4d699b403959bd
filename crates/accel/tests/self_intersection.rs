//! Rays spawned with `offset_ray_origin` / `spawn_ray_to` (Wächter & Binder, RTG ch. 6) must
//! not re-hit the surface they start on.

mod common;

use common::*;
use glam::Vec3;
use veach_accel::{Bvh, Ray, offset_ray_origin, spawn_ray_to};

/// A direction in the hemisphere around `n`, biased toward grazing: `cos` down to 1e-4.
fn hemisphere_dir(rng: &mut SplitMix64, n: Vec3) -> Vec3 {
    let d = rng.dir();
    let d = d - d.dot(n) * n; // tangent
    let t = d.normalize_or(n.any_orthonormal_vector());
    let cos = match rng.below(3) {
        0 => rng.range(1e-4, 1e-2),
        1 => rng.range(1e-2, 0.2),
        _ => rng.range(0.2, 1.0),
    };
    (cos * n + (1.0 - cos * cos).sqrt() * t).normalize()
}

/// On a convex closed mesh, a ray leaving a surface point outward can hit nothing at all; one
/// going inward must hit another triangle, never its own.
#[test]
fn sphere_outward_and_inward_rays_do_not_self_intersect() {
    for (r, nlat) in [(1.0f32, 100usize), (1000.0, 100), (1e-3, 60), (1.0, 700)] {
        let mut tris = uv_sphere(r, nlat, nlat);
        // Move the sphere off the origin as well for the large one (big coordinates).
        if r == 1000.0 {
            for t in &mut tris {
                for v in t.iter_mut() {
                    *v += Vec3::new(5000.0, -3000.0, 100.0);
                }
            }
        }
        let bvh = Bvh::build(&tris);
        let mut rng = SplitMix64(500 + nlat as u64);
        let (mut out_hits, mut in_self) = (0, 0);
        let n_rays = 50_000;
        for _ in 0..n_rays {
            let prim = rng.below(tris.len());
            let t = &tris[prim];
            let p = point_on(&mut rng, t);
            let ng = unit_normal(t); // outward
            let d = hemisphere_dir(&mut rng, ng);
            let o = offset_ray_origin(p, ng, d);
            if bvh.intersect(&Ray::infinite(o, d)).is_some() {
                out_hits += 1;
            }
            assert_eq!(
                bvh.occluded(o, d, f32::INFINITY),
                bvh.intersect(&Ray::infinite(o, d)).is_some()
            );
            // Inward.
            let d_in = -hemisphere_dir(&mut rng, ng);
            let o_in = offset_ray_origin(p, ng, d_in);
            match bvh.intersect(&Ray::infinite(o_in, d_in)) {
                Some(h) if h.prim as usize == prim => in_self += 1,
                Some(_) => {}
                None => panic!("r={r}: inward ray from the surface escaped a closed mesh"),
            }
        }
        println!(
            "sphere r={r} ({} tris): {n_rays} outward rays, {out_hits} hits; inward self-hits {in_self}",
            tris.len()
        );
        assert_eq!(out_hits, 0, "r={r}");
        assert_eq!(in_self, 0, "r={r}");
    }
}

/// Shadow rays between mutually visible points: across a floor toward an overhanging light
/// panel, and between two points of the same (tilted, tessellated) plane, which is the grazing
/// worst case.
#[test]
fn spawn_ray_to_between_visible_points_is_not_occluded() {
    let mut rng = SplitMix64(600);
    for scale in [1e-3f32, 1.0, 1e3] {
        // Floor: a tessellated grid, tilted and moved so no coordinate is special.
        let n_ax = Vec3::new(0.3, -0.2, 1.0).normalize();
        let (u, v) = {
            let u = n_ax.any_orthonormal_vector();
            (u, n_ax.cross(u))
        };
        let c = Vec3::new(1.7, -2.3, 0.9) * scale;
        let grid = quad_grid(40); // [0,40]^2 in z = 0
        let map = |p: Vec3| c + scale * ((p.x - 20.0) * 0.1 * u + (p.y - 20.0) * 0.1 * v);
        let floor: Vec<[Vec3; 3]> = grid.iter().map(|t| t.map(map)).collect();
        // Light panel above the floor (two triangles), facing down.
        let h = 1.5 * scale;
        let l = |x: f32, y: f32| c + scale * (x * u + y * v) + h * n_ax;
        let panel = [
            [l(-1.0, -1.0), l(-1.0, 1.0), l(1.0, 1.0)],
            [l(-1.0, -1.0), l(1.0, 1.0), l(1.0, -1.0)],
        ];
        let mut tris = floor.clone();
        tris.extend(panel);
        let bvh = Bvh::build(&tris);

        let (mut blocked_light, mut blocked_plane) = (0, 0);
        for _ in 0..20_000 {
            let tp = &floor[rng.below(floor.len())];
            let p = point_on(&mut rng, tp);
            let ng_p = unit_normal(tp);
            let ng_p = if ng_p.dot(n_ax) < 0.0 { -ng_p } else { ng_p };
            // To the light panel (its normal faces the floor).
            let tl = &panel[rng.below(2)];
            let q = point_on(&mut rng, tl);
            let (o, d, t_max) = spawn_ray_to(p, ng_p, q, Some(-n_ax));
            assert!((d.length() - 1.0).abs() < 1e-5 && t_max > 0.0);
            if bvh.occluded(o, d, t_max) {
                blocked_light += 1;
            }
            // Also with no normal at q (as for a point light at q).
            let (o2, d2, t2) = spawn_ray_to(p, ng_p, q, None);
            if bvh.occluded(o2, d2, t2) {
                blocked_light += 1;
            }
            // Two points on the floor itself.
            let tq = &floor[rng.below(floor.len())];
            let q = point_on(&mut rng, tq);
            let ng_q = unit_normal(tq);
            let (o, d, t_max) = spawn_ray_to(p, ng_p, q, Some(ng_q));
            if bvh.occluded(o, d, t_max) {
                blocked_plane += 1;
            }
        }
        println!(
            "scale {scale}: blocked to light {blocked_light}, blocked along plane {blocked_plane}"
        );
        assert_eq!(blocked_light, 0, "scale {scale}");
        assert_eq!(blocked_plane, 0, "scale {scale}");
    }
}

/// The offset is tiny (a few hundred ulps) and on the requested side.
#[test]
fn offset_is_small_and_on_the_right_side() {
    let mut rng = SplitMix64(700);
    for _ in 0..100_000 {
        let p = rng.in_box(Vec3::splat(-1.0), Vec3::splat(1.0)) * 10f32.powf(rng.range(-6.0, 6.0));
        let n = rng.dir();
        let d = rng.dir();
        let o = offset_ray_origin(p, n, d);
        let side = (o - p).dot(n) * d.dot(n).signum();
        assert!(
            side > 0.0 || d.dot(n) == 0.0,
            "p {p:?} n {n:?} d {d:?} o {o:?}"
        );
        let bound = (p.abs().max_element() * 512.0 * f32::EPSILON).max(2.0 / 65536.0);
        assert!((o - p).abs().max_element() <= bound, "{:?}", o - p);
    }
    // Zero normal: unchanged.
    assert_eq!(offset_ray_origin(Vec3::ONE, Vec3::ZERO, Vec3::X), Vec3::ONE);
    // Degenerate segment: t_max = 0, never occluded.
    let (_, d, t) = spawn_ray_to(Vec3::ONE, Vec3::Z, Vec3::ONE, None);
    assert!(t == 0.0 || t < 1e-3);
    assert!((d.length() - 1.0).abs() < 1e-5);
}
