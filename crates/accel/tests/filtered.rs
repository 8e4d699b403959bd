//! The filtered queries (`intersect_filtered`, `occluded_filtered`) against brute force: the
//! closest *accepted* hit of all triangles, and whether any accepted hit exists, for a filter
//! that depends on the triangle and on where it is hit (like an alpha texture).

mod common;

use common::*;
use glam::Vec3;
use veach_accel::{Bvh, Ray, WatertightRay};

/// Cuts out a checkerboard in barycentric space, plus every third triangle entirely.
fn accept(prim: u32, b1: f32, b2: f32) -> bool {
    !prim.is_multiple_of(3) && ((b1 * 4.0) as i32 + (b2 * 4.0) as i32) % 2 == 0
}

fn brute(tris: &[[Vec3; 3]], ray: &Ray) -> Option<(u32, f32)> {
    let w = WatertightRay::new(ray.origin, ray.dir)?;
    let mut best: Option<(u32, f32)> = None;
    for (i, t) in tris.iter().enumerate() {
        if let Some(h) = w.intersect(t, ray.t_max) {
            if accept(i as u32, h.b1, h.b2) && best.is_none_or(|(_, bt)| h.t < bt) {
                best = Some((i as u32, h.t));
            }
        }
    }
    best
}

#[test]
fn filtered_queries_match_brute_force_over_the_accepted_hits() {
    let mut rng = SplitMix64(11);
    let tris = soup(&mut rng, 2000, 0.3);
    let bvh = Bvh::build(&tris);
    let (mut hits, mut skipped_closer, mut mismatches) = (0, 0, 0);
    for _ in 0..6000 {
        let o = rng.in_box(Vec3::splat(-1.5), Vec3::splat(1.5));
        let d = rng.dir();
        let ray = Ray::infinite(o, d);
        let want = brute(&tris, &ray);
        let got = bvh.intersect_filtered(&ray, &accept);
        match (want, got) {
            (None, None) => {}
            (Some((_, t)), Some(h)) if h.t == t => {
                hits += 1;
                assert!(accept(h.prim, h.b1, h.b2));
                // The unfiltered closest hit is nearer whenever it was rejected.
                let plain = bvh.intersect(&ray).unwrap();
                assert!(plain.t <= h.t);
                if plain.t < h.t {
                    skipped_closer += 1;
                }
            }
            _ => mismatches += 1,
        }
        // Shadow rays over a random part of the ray.
        let t_max = rng.range(0.0, 3.0);
        let seg = Ray::new(o, d, t_max);
        let want_occ = brute(&tris, &seg).is_some();
        assert_eq!(
            bvh.occluded_filtered(o, d, t_max, &accept),
            want_occ,
            "occluded o {o} d {d} t_max {t_max}"
        );
    }
    // Exactly tied hits on shared edges could pick different triangles; a soup has none.
    assert_eq!(mismatches, 0);
    println!("{hits} hits, {skipped_closer} behind a cut-out");
    assert!(
        hits > 600 && skipped_closer > 150,
        "{hits} hits, {skipped_closer} behind a cut-out"
    );
}

#[test]
fn accepting_everything_is_the_unfiltered_query() {
    let mut rng = SplitMix64(12);
    let tris = soup(&mut rng, 2000, 0.3);
    let bvh = Bvh::build(&tris);
    let all = |_: u32, _: f32, _: f32| true;
    let none = |_: u32, _: f32, _: f32| false;
    for _ in 0..5000 {
        let o = rng.in_box(Vec3::splat(-1.5), Vec3::splat(1.5));
        let d = rng.dir();
        let ray = Ray::infinite(o, d);
        assert_eq!(bvh.intersect_filtered(&ray, &all), bvh.intersect(&ray));
        assert_eq!(bvh.intersect_filtered(&ray, &none), None);
        assert_eq!(
            bvh.occluded_filtered(o, d, 1.0, &all),
            bvh.occluded(o, d, 1.0)
        );
        assert!(!bvh.occluded_filtered(o, d, 1.0, &none));
    }
}
