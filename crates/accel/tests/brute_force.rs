//! The BVH must return exactly what a brute-force loop over `intersect_triangle` returns.

mod common;

use common::*;
use glam::Vec3;
use veach_accel::{Bvh, Hit, Ray, WatertightRay, intersect_triangle};

/// `f32::next_up` / `next_down` (kept from when the MSRV, 1.85, lacked them), for positive
/// finite values.
trait NextFloat {
    fn next_up_(self) -> Self;
    fn next_down_(self) -> Self;
}
impl NextFloat for f32 {
    fn next_up_(self) -> f32 {
        assert!(self > 0.0 && self.is_finite());
        f32::from_bits(self.to_bits() + 1)
    }
    fn next_down_(self) -> f32 {
        assert!(self > 0.0 && self.is_finite());
        f32::from_bits(self.to_bits() - 1)
    }
}

/// Closest hit by brute force: the first strictly smallest `t` in slice order.
fn brute_closest(tris: &[[Vec3; 3]], ray: &Ray) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let w = WatertightRay::new(ray.origin, ray.dir)?;
    let mut t_max = ray.t_max;
    for (i, t) in tris.iter().enumerate() {
        if let Some(h) = w.intersect(t, t_max) {
            t_max = h.t;
            best = Some(Hit {
                t: h.t,
                prim: i as u32,
                b1: h.b1,
                b2: h.b2,
            });
        }
    }
    best
}

fn brute_occluded(tris: &[[Vec3; 3]], o: Vec3, d: Vec3, t_max: f32) -> bool {
    let r = Ray::new(o, d, t_max);
    tris.iter().any(|t| intersect_triangle(&r, t).is_some())
}

/// Random direction, with one or two components zeroed for 10% of the rays (axis-aligned
/// and axis-plane rays exercise the zero-direction path of the node test).
fn ray_dir(rng: &mut SplitMix64) -> Vec3 {
    let mut d = rng.dir();
    match rng.below(20) {
        0 => d.x = 0.0,
        1 => d.y = -0.0,
        2 => {
            d.x = 0.0;
            d.z = 0.0;
        }
        3 => {
            d.y = 0.0;
            d.z = -0.0;
        }
        _ => {}
    }
    if d == Vec3::ZERO {
        Vec3::Z
    } else {
        d.normalize()
    }
}

fn compare(
    name: &str,
    tris: &[[Vec3; 3]],
    origin_lo: Vec3,
    origin_hi: Vec3,
    n_rays: usize,
    seed: u64,
) {
    let bvh = Bvh::build(tris);
    assert_eq!(bvh.len(), tris.len());
    let mut rng = SplitMix64(seed);
    let (mut hits, mut ties, mut occl_checks) = (0usize, 0usize, 0usize);
    for k in 0..n_rays {
        let o = rng.in_box(origin_lo, origin_hi);
        let d = ray_dir(&mut rng);
        let ray = Ray::infinite(o, d);
        let bf = brute_closest(tris, &ray);
        let got = bvh.intersect(&ray);
        match (bf, got) {
            (None, None) => {}
            (Some(b), Some(g)) => {
                hits += 1;
                assert_eq!(
                    b.t.to_bits(),
                    g.t.to_bits(),
                    "{name} ray {k}: t {} vs {}",
                    b.t,
                    g.t
                );
                if b.prim != g.prim {
                    // Only an exact tie may pick a different triangle.
                    let own = intersect_triangle(&ray, &tris[g.prim as usize]).unwrap();
                    assert_eq!(
                        own.t.to_bits(),
                        b.t.to_bits(),
                        "{name} ray {k}: prim {} vs {}",
                        b.prim,
                        g.prim
                    );
                    ties += 1;
                } else {
                    assert_eq!((b.b1, b.b2), (g.b1, g.b2), "{name} ray {k}");
                }
            }
            _ => panic!("{name} ray {k} o={o:?} d={d:?}: brute {bf:?} vs bvh {got:?}"),
        }
        // Occlusion at several t_max, checked against a direct brute-force any-hit loop.
        let t_hit = bf.map(|h| h.t);
        let mut t_maxes = vec![f32::INFINITY, rng.range(0.0, 4.0)];
        if let Some(t) = t_hit {
            t_maxes.extend([t, t.next_up_(), t * rng.f32(), t * rng.range(1.0, 2.0)]);
        }
        for t_max in t_maxes {
            // Brute-force occlusion is `closest hit before t_max` (the triangle test's `t` does
            // not depend on `t_max`); a direct any-hit loop checks that on every 16th ray.
            let expect = t_hit.is_some_and(|t| t < t_max);
            if k % 16 == 0 {
                assert_eq!(brute_occluded(tris, o, d, t_max), expect, "{name} ray {k}");
            }
            assert_eq!(
                bvh.occluded(o, d, t_max),
                expect,
                "{name} ray {k} o={o:?} d={d:?} t_max {t_max:?} hit {bf:?}"
            );
            occl_checks += 1;
        }
    }
    println!(
        "{name}: {} tris, depth {}, {n_rays} rays, {hits} hits, {ties} exact ties, {occl_checks} occlusion checks",
        tris.len(),
        bvh.depth()
    );
    assert!(
        hits > n_rays / 10,
        "{name}: too few hits to be a meaningful test"
    );
}

#[test]
fn sphere_matches_brute_force() {
    let tris = uv_sphere(1.0, 100, 100); // 19 800 triangles
    compare(
        "sphere",
        &tris,
        Vec3::splat(-1.5),
        Vec3::splat(1.5),
        100_000,
        1,
    );
}

#[test]
fn soup_matches_brute_force() {
    let mut rng = SplitMix64(7);
    let tris = soup(&mut rng, 10_000, 0.15);
    compare(
        "soup",
        &tris,
        Vec3::splat(-1.5),
        Vec3::splat(1.5),
        100_000,
        2,
    );
}

#[test]
fn quad_grid_matches_brute_force() {
    let tris = quad_grid(100); // 20 000 triangles
    compare(
        "grid",
        &tris,
        Vec3::new(-10.0, -10.0, -20.0),
        Vec3::new(110.0, 110.0, 20.0),
        100_000,
        3,
    );
}

/// Rays with non-unit directions: t is in units of |dir|.
#[test]
fn non_unit_directions_match_brute_force() {
    let tris = uv_sphere(1.0, 40, 40);
    let bvh = Bvh::build(&tris);
    let mut rng = SplitMix64(11);
    for _ in 0..10_000 {
        let o = rng.in_box(Vec3::splat(-2.0), Vec3::splat(2.0));
        let d = rng.dir() * rng.range(1e-3, 1e3);
        let ray = Ray::infinite(o, d);
        let b = brute_closest(&tris, &ray);
        let g = bvh.intersect(&ray);
        assert_eq!(b.map(|h| h.t.to_bits()), g.map(|h| h.t.to_bits()));
    }
}

/// Regression: a segment ending one ulp past a hit close to the origin on a large flat
/// triangle. The watertight `t` has an absolute error proportional to the triangle's size in ray
/// space, not to `t`, so the node test must allow for it (it once culled this leaf).
#[test]
fn short_segment_past_a_large_triangle() {
    let tris = quad_grid(100);
    let bvh = Bvh::build(&tris);
    let o = Vec3::new(25.097355, 7.4720173, -0.0021152496);
    let d = Vec3::new(-0.24517532, 0.78189945, 0.5731688);
    let bf = brute_closest(&tris, &Ray::infinite(o, d)).unwrap();
    assert_eq!(bvh.intersect(&Ray::infinite(o, d)), Some(bf));
    for t_max in [bf.t, bf.t.next_up_(), bf.t.next_down_(), bf.t * 1.001] {
        assert_eq!(
            bvh.occluded(o, d, t_max),
            brute_occluded(&tris, o, d, t_max),
            "{t_max}"
        );
    }
    assert!(bvh.occluded(o, d, bf.t.next_up_()));
}

/// Meshes of at most `veach_accel::packed::PACKED_MAX_TRIANGLES` triangles take the packed
/// four-lane test instead of the tree: the same exact agreement with the brute-force loop, for
/// every group fill (1 … 4 lanes of the last group), shared edges (exact ties) and
/// axis-aligned rays.
#[test]
fn small_meshes_match_brute_force() {
    use veach_accel::packed::PACKED_MAX_TRIANGLES;
    let mut rng = SplitMix64(17);
    for n in [1, 2, 3, 4, 5, 7, 12, 31, 32, PACKED_MAX_TRIANGLES] {
        // Few triangles must be large for a tenth of the rays to hit them.
        let tris = if n < 8 {
            big_triangles(&mut rng, n)
        } else {
            soup(&mut rng, n, 1.5)
        };
        compare(
            &format!("soup{n}"),
            &tris,
            Vec3::splat(-0.5),
            Vec3::splat(0.5),
            20_000,
            100 + n as u64,
        );
    }
    // A closed box of 12 triangles seen from inside and outside: every hit is on a shared
    // edge's neighbourhood of a closed surface; rays through edges and corners tie exactly.
    let boxed = unit_box();
    compare(
        "box",
        &boxed,
        Vec3::splat(-0.9),
        Vec3::splat(0.9),
        20_000,
        5,
    );
    compare(
        "box outside",
        &boxed,
        Vec3::splat(-3.0),
        Vec3::splat(3.0),
        20_000,
        6,
    );
    // Just above the threshold the tree is used again.
    let tris = soup(&mut rng, PACKED_MAX_TRIANGLES + 1, 1.5);
    compare(
        "soup above",
        &tris,
        Vec3::splat(-1.5),
        Vec3::splat(1.5),
        20_000,
        7,
    );
}

/// `n` equilateral triangles of circumradius 5 in random planes through points near the
/// origin, at random rotations: each covers a large part of the view from `[-0.5, 0.5]³`.
fn big_triangles(rng: &mut SplitMix64, n: usize) -> Vec<[Vec3; 3]> {
    (0..n)
        .map(|_| {
            let c = rng.in_box(Vec3::splat(-0.3), Vec3::splat(0.3));
            let (u, v) = rng.dir().any_orthonormal_pair();
            let phi = rng.range(0.0, std::f32::consts::TAU);
            [0.0f32, 1.0, 2.0].map(|k| {
                let a = phi + k * std::f32::consts::TAU / 3.0;
                c + 5.0 * (a.cos() * u + a.sin() * v)
            })
        })
        .collect()
}

/// The 12 triangles of the cube `[-1, 1]³`, wound outward.
fn unit_box() -> Vec<[Vec3; 3]> {
    let mut tris = Vec::new();
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let n = Vec3::AXES[axis] * side;
            let u = Vec3::AXES[(axis + 1) % 3];
            let v = Vec3::AXES[(axis + 2) % 3];
            let c = [n - u - v, n + u - v, n + u + v, n - u + v];
            tris.push([c[0], c[1], c[2]]);
            tris.push([c[0], c[2], c[3]]);
        }
    }
    tris
}

/// Rays exactly through the vertices, edges and diagonals of an integer quad grid (32
/// triangles: the packed test) make edge functions exactly 0, the lanes that the packed test
/// hands to the scalar test and its `f64` recomputation: hits and misses, `t` bit for bit, as the
/// brute-force loop.
#[test]
fn small_mesh_rays_through_edges_and_vertices() {
    let tris = quad_grid(4);
    assert!(tris.len() <= veach_accel::packed::PACKED_MAX_TRIANGLES);
    let bvh = Bvh::build(&tris);
    let (mut hits, mut ties) = (0, 0);
    for i in 0..=8 {
        for j in 0..=8 {
            let target = Vec3::new(i as f32 * 0.5, j as f32 * 0.5, 0.0);
            for d in [
                Vec3::NEG_Z,
                Vec3::new(0.0, 0.25, -1.0),
                Vec3::new(-0.25, 0.0, -1.0),
            ] {
                let o = target - d * 2.0;
                let ray = Ray::infinite(o, d);
                let (bf, got) = (brute_closest(&tris, &ray), bvh.intersect(&ray));
                assert_eq!(
                    bf.map(|h| h.t.to_bits()),
                    got.map(|h| h.t.to_bits()),
                    "through {target:?} along {d:?}"
                );
                assert_eq!(bvh.occluded(o, d, f32::INFINITY), bf.is_some());
                if let (Some(b), Some(g)) = (bf, got) {
                    hits += 1;
                    ties += (b.prim != g.prim) as u32;
                }
            }
        }
    }
    // Every ray aims at the grid; rays through the outer boundary may miss by the rule
    // that a point on an edge belongs to the triangles on one side only.
    assert!(hits > 150, "{hits} hits");
    println!("{hits} hits, {ties} ties resolved to another triangle");
}

/// The four- and eight-lane packed tests (the latter where the CPU has AVX) return the
/// brute-force loop's closest hit — slot, `t` and barycentrics bit for bit, the lower slot on
/// ties — and its occlusion, for every group fill and for rays through edges and vertices.
#[test]
fn packed_widths_agree_with_the_scalar_loop() {
    use glam::Vec3A;
    use veach_accel::packed::PackedTriangles;
    let mut rng = SplitMix64(23);
    let mut meshes: Vec<Vec<[Vec3; 3]>> = (1..=17).map(|n| big_triangles(&mut rng, n)).collect();
    meshes.push(quad_grid(4));
    meshes.push(unit_box());
    let mut checked = 0;
    for tris in &meshes {
        let a: Vec<[Vec3A; 3]> = tris.iter().map(|t| t.map(Vec3A::from)).collect();
        let narrow = PackedTriangles::with_width(&a, false);
        let wide = PackedTriangles::with_width(&a, true);
        assert_eq!(narrow.width(), 4);
        for k in 0..3000 {
            let (o, d) = if k % 3 == 0 {
                // Through a vertex or an edge midpoint of some triangle.
                let t = tris[rng.below(tris.len())];
                let target = if k % 2 == 0 {
                    t[0]
                } else {
                    (t[0] + t[1]) * 0.5
                };
                let d = ray_dir(&mut rng);
                (target - d * 3.0, d)
            } else {
                (
                    rng.in_box(Vec3::splat(-0.5), Vec3::splat(0.5)),
                    ray_dir(&mut rng),
                )
            };
            let w = WatertightRay::new(o, d).unwrap();
            let want = brute_closest(tris, &Ray::infinite(o, d))
                .map(|h| (h.prim, h.t.to_bits(), h.b1.to_bits(), h.b2.to_bits()));
            for p in [&narrow, &wide] {
                let got = p
                    .closest(&w, f32::INFINITY)
                    .map(|(s, h)| (s, h.t.to_bits(), h.b1.to_bits(), h.b2.to_bits()));
                assert_eq!(
                    got,
                    want,
                    "{} lanes, {} tris, ray {k}",
                    p.width(),
                    tris.len()
                );
                for t_max in [0.5, 2.0, f32::INFINITY] {
                    assert_eq!(
                        p.occluded(&w, t_max),
                        brute_occluded(tris, o, d, t_max),
                        "{} lanes, ray {k}",
                        p.width()
                    );
                }
            }
            checked += want.is_some() as u32;
        }
    }
    assert!(checked > 20_000, "{checked} hits");
    println!(
        "{checked} hits checked; wide test {} lanes",
        PackedTriangles::new(&[]).width()
    );
}
