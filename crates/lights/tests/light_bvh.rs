//! The light BVH (Conty Estevez & Kulla 2018): its pmf `P(l | x, n)` is the probability with
//! which it samples, at shading points with real normals.
//!
//! * Over light indices: χ² of the sampled indices against `pmf_at` (plus one cell for "no
//!   light", expected `1 − Σ pmf`: the descent can end at a node whose children both have
//!   importance 0, as in pbrt-v4), the pmf returned with a sample bit for bit equal to
//!   `pmf_at`, Σ pmf ≤ 1, and every light of pmf 0 unable to light the point (faces away or
//!   lies below the horizon) — the importance bound is conservative.
//! * Over directions: χ² of "choose a light with the BVH, then `sample_li`" against the mixture
//!   density `Σ_l P(l | x, n) · pdf_li_l(ω)` that a BSDF-sampling estimator evaluates.
//! * A point that sees only back faces (and one that has every light below its horizon): every
//!   pmf is 0 and `sample_at` returns `None` for every u, without NaN.
//! * Negative cases: the χ² over indices against power selection's pmf, and against the BVH's
//!   pmf without the horizon factor (computed by hand here), must fail.
//!
//! Positive cases run at family-wise significance 0.01, Šidák-corrected over [`CASES`].

mod common;

use common::pdf_of;
use glam::Vec3;
use veach_lights::{
    ConstantEnvironment, DirectionalLight, GlossyLobe, Light, LightBounds, LightBvh, LightSampler,
    LightSelection, NodeMemo, PointLight, ShadingPoint, SphereLight, SpotLight, TriangleLight,
    TriangleSampling,
};
use veach_sampling::Pcg32;
use veach_sampling::chi2::{SphericalGrid, chi2_from_counts, chi2_test};
use veach_sampling::stats::sidak;

/// Positive χ² cases in this file.
const CASES: usize = 11;
const DRAWS: usize = 1_000_000;

fn significance() -> f64 {
    sidak(0.01, CASES)
}

fn tri(v: [Vec3; 3], l: f32) -> Light {
    TriangleLight::new(v, Vec3::splat(l), false, TriangleSampling::SolidAngle)
        .unwrap()
        .into()
}

/// A one-sided quad `corner + s e1 + t e2` emitting toward e1 × e2, as two triangles.
fn quad(out: &mut Vec<Light>, corner: Vec3, e1: Vec3, e2: Vec3, l: f32) {
    out.push(tri([corner, corner + e1, corner + e1 + e2], l));
    out.push(tri([corner, corner + e1 + e2, corner + e2], l));
}

/// An axis-aligned cube of 12 outward-facing one-sided triangles (a closed emitter: from any
/// outside point about half of them face away).
fn cube(out: &mut Vec<Light>, center: Vec3, h: f32, l: f32) {
    let c = center - Vec3::splat(h);
    let s = 2.0 * h;
    let (x, y, z) = (Vec3::X * s, Vec3::Y * s, Vec3::Z * s);
    quad(out, c, y, x, l); // bottom, −z
    quad(out, c + z, x, y, l); // top, +z
    quad(out, c, x, z, l); // −y
    quad(out, c + y, z, x, l); // +y
    quad(out, c, z, y, l); // −x
    quad(out, c + x, y, z, l); // +x
}

/// Many kinds of light: a closed cube, a grid of down-facing quads at two heights, spheres,
/// delta lights, and the two lights at infinity.
fn many_lights() -> Vec<Light> {
    let mut l = Vec::new();
    cube(&mut l, Vec3::new(0.0, 0.0, 3.0), 0.5, 4.0);
    for i in 0..6 {
        for j in 0..6 {
            let corner = Vec3::new(
                -5.0 + 2.0 * i as f32,
                -5.0 + 2.0 * j as f32,
                2.0 + (i % 2) as f32,
            );
            // Facing down (e1 × e2 = −z).
            quad(&mut l, corner, Vec3::Y * 0.3, Vec3::X * 0.3, 8.0 + i as f32);
        }
    }
    l.push(
        SphereLight::new(Vec3::new(4.0, 4.0, 1.0), 0.3, Vec3::splat(5.0))
            .unwrap()
            .into(),
    );
    l.push(
        SphereLight::new(Vec3::new(-30.0, 2.0, 5.0), 2.0, Vec3::splat(1.0))
            .unwrap()
            .into(),
    );
    l.push(PointLight::new(Vec3::new(1.0, -2.0, 1.5), Vec3::splat(3.0), None).into());
    l.push(
        SpotLight::new(
            Vec3::new(-2.0, 0.0, 4.0),
            -Vec3::Z,
            Vec3::splat(30.0),
            0.2,
            0.4,
            None,
        )
        .into(),
    );
    // Zero power: never chosen.
    l.push(PointLight::new(Vec3::ONE, Vec3::ZERO, None).into());
    l.push(DirectionalLight::new(Vec3::new(0.3, 0.2, -1.0), Vec3::splat(0.5), 50.0).into());
    l.push(ConstantEnvironment::new(Vec3::splat(0.05), 50.0).into());
    l
}

/// Shading points on surfaces: a floor point, a tilted wall, a point above the down-facing
/// grid looking up (it sees the grid's backs but the cube's top and the spheres), a point
/// under the cube looking sideways, and points between the grid's two heights, level with
/// the centres of nodes that hold lamps of both heights (only the upper lamps light them: a
/// bound that forgot the spread θ_b of a node's box would cull them with the lower ones).
fn points() -> Vec<(&'static str, ShadingPoint)> {
    vec![
        (
            "floor",
            ShadingPoint {
                p: Vec3::new(0.5, -0.3, 0.0),
                n: Vec3::Z,
            },
        ),
        (
            "wall",
            ShadingPoint {
                p: Vec3::new(3.0, 1.0, 0.5),
                n: Vec3::new(-1.0, 0.0, 0.3).normalize(),
            },
        ),
        (
            "roof",
            ShadingPoint {
                p: Vec3::new(1.0, 1.0, 4.5),
                n: Vec3::Z,
            },
        ),
        (
            "side",
            ShadingPoint {
                p: Vec3::new(0.2, 0.1, 1.0),
                n: Vec3::X,
            },
        ),
        (
            "between heights",
            ShadingPoint {
                p: Vec3::new(-7.0, 1.3, 2.5),
                n: Vec3::Z,
            },
        ),
        (
            "between heights, far",
            ShadingPoint {
                p: Vec3::new(14.0, -12.0, 2.6),
                n: Vec3::new(0.0, 0.3, 1.0).normalize(),
            },
        ),
    ]
}

/// Whether `light` can deliver any light to `sp` through a reflecting surface of normal
/// `sp.n`: some of 256 of its samples is on its emitting side and above the horizon.
fn can_light(light: &Light, sp: &ShadingPoint) -> bool {
    let mut rng = Pcg32::new(99, 1);
    (0..256).any(|_| {
        light
            .sample_li(sp, rng.next_2d())
            .is_some_and(|s| s.li.max_element() > 0.0 && s.wi.dot(sp.n) > 0.0)
    })
}

/// Draws DRAWS light indices at `sp`, checks the pmf bookkeeping, and returns the counts, with
/// the draws that returned no light in an extra last cell.
fn draw_indices(
    name: &str,
    sampler: &LightSampler,
    sp: &ShadingPoint,
    n: usize,
    seed: u64,
) -> Vec<f64> {
    let mut rng = Pcg32::new(seed, 7);
    let mut counts = vec![0f64; n + 1];
    for _ in 0..DRAWS {
        let Some((i, pmf)) = sampler.sample_at(sp, rng.next_f32()) else {
            counts[n] += 1.0;
            continue;
        };
        assert_eq!(
            pmf.to_bits(),
            sampler.pmf_at(sp, i).to_bits(),
            "{name}: light {i}"
        );
        assert!(
            pmf > 0.0 && pmf.is_finite(),
            "{name}: light {i} drawn with pmf {pmf}"
        );
        counts[i] += 1.0;
    }
    counts
}

#[test]
fn bvh_pmf_is_its_sampling_frequency() {
    let lights = many_lights();
    let sampler = LightSampler::bvh(&lights).unwrap();
    let n = lights.len();
    for (k, (name, sp)) in points().into_iter().enumerate() {
        let pmf: Vec<f64> = (0..n).map(|i| sampler.pmf_at(&sp, i) as f64).collect();
        let sum: f64 = pmf.iter().sum();
        assert!(sum <= 1.0 + 1e-5 && sum > 0.5, "{name}: pmf sums to {sum}");
        let zero = pmf.iter().filter(|&&p| p == 0.0).count();
        println!("{name}: {zero} of {n} lights have pmf 0; Σ pmf = {sum:.6}");
        for (i, &p) in pmf.iter().enumerate() {
            if p == 0.0 && lights[i].power() > 0.0 && !lights[i].is_delta() {
                assert!(
                    !can_light(&lights[i], &sp),
                    "{name}: light {i} has pmf 0 but lights the point"
                );
            }
        }
        // Culling works: the closed cube and the down-facing grid are partly invisible.
        assert!(zero > 1, "{name}: only {zero} lights culled");
        let counts = draw_indices(name, &sampler, &sp, n, 10 + k as u64);
        let mut expected: Vec<f64> = pmf.iter().map(|p| p * DRAWS as f64).collect();
        expected.push((1.0 - sum).max(0.0) * DRAWS as f64);
        let o = chi2_from_counts(&counts, &expected, 5.0, DRAWS as f64);
        println!("chi2 bvh indices {name}: {o}");
        assert!(o.passes(significance()), "{name}: {o}");
    }
}

#[test]
fn bvh_prefers_near_lights_and_culls_back_faces() {
    let lights = many_lights();
    let sampler = LightSampler::bvh(&lights).unwrap();
    let sp = points()[0].1;
    // The cube's bottom faces the floor point, its top faces away.
    let bottom = sampler.pmf_at(&sp, 0) + sampler.pmf_at(&sp, 1);
    let top = sampler.pmf_at(&sp, 2) + sampler.pmf_at(&sp, 3);
    assert!(bottom > 0.0 && top == 0.0, "bottom {bottom}, top {top}");
    // A grid quad right above outweighs the same quad far away (its power is lower).
    let near = sampler.pmf_at(&sp, 12 + 2 * (2 * 6 + 2)); // corner (−1, −1, 2), power ∝ 10
    let far = sampler.pmf_at(&sp, 12 + 2 * (5 * 6 + 5)); // corner (5, 5, 3), power ∝ 13
    assert!(near > 4.0 * far, "near {near}, far {far}");
}

#[test]
fn bvh_negative_cases_fail() {
    let lights = many_lights();
    let sampler = LightSampler::bvh(&lights).unwrap();
    let power = LightSampler::power(&lights).unwrap();
    let n = lights.len();
    let (name, sp) = points()[0];
    let counts = draw_indices(name, &sampler, &sp, n, 3);
    // Each wrong pmf is rescaled to the BVH's total Σ pmf, with the BVH's "no light" cell,
    // so that only the distribution over the lights differs.
    let total: f64 = (0..n).map(|i| sampler.pmf_at(&sp, i) as f64).sum();
    let rescaled = |pmf: &dyn Fn(usize) -> f64| -> Vec<f64> {
        let sum: f64 = (0..n).map(pmf).sum();
        let mut e: Vec<f64> = (0..n)
            .map(|i| pmf(i) / sum * total * DRAWS as f64)
            .collect();
        e.push((1.0 - total).max(0.0) * DRAWS as f64);
        e
    };
    // Against power selection's pmf (ignores the point).
    let expected = rescaled(&|i| power.pmf(i) as f64);
    let o = chi2_from_counts(&counts, &expected, 5.0, DRAWS as f64);
    println!("negative, power pmf: {o}");
    assert!(!o.passes(significance()), "power pmf passed: {o}");
    // Against the BVH's pmf at the same point without a normal (no horizon factor).
    let no_n = ShadingPoint {
        p: sp.p,
        n: Vec3::ZERO,
    };
    let expected = rescaled(&|i| sampler.pmf_at(&no_n, i) as f64);
    let o = chi2_from_counts(&counts, &expected, 5.0, DRAWS as f64);
    println!("negative, pmf without the horizon factor: {o}");
    assert!(!o.passes(significance()), "pmf without horizon passed: {o}");
}

/// Lights whose mixture density the quadrature of the χ² harness resolves: a closed cube of
/// side 1.6, four down-facing quads, a sphere and the constant environment.
fn direction_lights() -> Vec<Light> {
    let mut l = Vec::new();
    cube(&mut l, Vec3::new(0.0, 0.0, 2.5), 0.8, 4.0);
    for (x, y, z) in [
        (-3.0, -1.0, 2.0),
        (1.5, -2.5, 3.0),
        (2.0, 1.5, 1.5),
        (-2.0, 2.0, 4.0),
    ] {
        quad(
            &mut l,
            Vec3::new(x, y, z),
            Vec3::Y * 1.2,
            Vec3::X * 1.0,
            6.0,
        );
    }
    l.push(
        SphereLight::new(Vec3::new(-1.5, -2.0, 1.2), 0.5, Vec3::splat(5.0))
            .unwrap()
            .into(),
    );
    l.push(ConstantEnvironment::new(Vec3::splat(0.05), 20.0).into());
    l
}

#[test]
fn chi2_bvh_light_technique_directions() {
    let lights = direction_lights();
    let sampler = LightSampler::bvh(&lights).unwrap();
    let cases = [
        (
            "floor",
            ShadingPoint {
                p: Vec3::new(0.3, -0.4, 0.0),
                n: Vec3::Z,
            },
        ),
        (
            "tilted",
            ShadingPoint {
                p: Vec3::new(1.2, 0.5, 0.8),
                n: Vec3::new(-0.6, 0.2, 0.5).normalize(),
            },
        ),
        (
            "beside the cube",
            ShadingPoint {
                p: Vec3::new(1.5, 0.2, 2.4),
                n: Vec3::new(0.2, 0.0, -1.0).normalize(),
            },
        ),
    ];
    for (k, (name, sp)) in cases.into_iter().enumerate() {
        let zero = (0..lights.len())
            .filter(|&i| sampler.pmf_at(&sp, i) == 0.0)
            .count();
        let grid = SphericalGrid::sphere(24);
        let o = chi2_test(
            &grid,
            DRAWS,
            20 + k as u64,
            |r| {
                let (l, _) = sampler.sample_at(&sp, r.next_f32())?;
                lights[l].sample_li(&sp, r.next_2d()).map(|s| s.wi)
            },
            |w| {
                lights
                    .iter()
                    .enumerate()
                    .map(|(i, l)| sampler.pmf_at(&sp, i) as f64 * pdf_of(l, &sp, w))
                    .sum()
            },
        );
        println!("chi2 bvh directions {name} ({zero} lights of pmf 0): {o}");
        assert!(zero > 0, "{name}: nothing culled");
        assert!(o.passes(significance()), "{name}: {o}");
    }
}

/// The BSDF-aware importance (`bvh-bsdf`, [`GlossyLobe`]) at a glossy floor point and a tilted
/// point: χ² of "choose a light with the lobe, then `sample_li`" against
/// `Σ_l P(l | x, n, lobe) · pdf_li_l(ω)`, the pmf returned with a sample bit for bit
/// `pmf_at_lobe`, every light that can light the point still of positive pmf (the lobe's
/// factor is floored, never 0), and the selection concentrated on the lights near the mirror
/// direction: the light around it gets several times the probability plain `bvh` gives it.
#[test]
fn chi2_bvh_bsdf_light_technique_directions() {
    let lights = direction_lights();
    let plain = LightSampler::bvh(&lights).unwrap();
    let sampler = LightSampler::bvh_bsdf(&lights).unwrap();
    let cases = [
        (
            "glossy floor",
            ShadingPoint {
                p: Vec3::new(0.3, -0.4, 0.0),
                n: Vec3::Z,
            },
            Vec3::new(-0.5, 0.4, 0.6).normalize(),
            0.05,
        ),
        (
            "glossy tilted",
            ShadingPoint {
                p: Vec3::new(1.2, 0.5, 0.8),
                n: Vec3::new(-0.6, 0.2, 0.5).normalize(),
            },
            // Its mirror direction passes near lights (the pmf gain below is 4.3; at
            // (−0.2, 0.9, 0.4), the case's earlier ωo, it is 1.6 under the four-wide tree).
            Vec3::new(0.5, 0.5, 0.7).normalize(),
            0.2,
        ),
    ];
    for (k, (name, sp, wo, alpha)) in cases.into_iter().enumerate() {
        let lobe = GlossyLobe::ward(
            wo,
            sp.n,
            Vec3::splat(0.05),
            Vec3::splat(0.8),
            glam::Vec2::splat(alpha),
        )
        .unwrap();
        let lobe = Some(&lobe);
        for (i, l) in lights.iter().enumerate() {
            let p = sampler.pmf_at_lobe(&sp, lobe, i);
            if plain.pmf_at(&sp, i) > 0.0 {
                assert!(
                    p > 0.0,
                    "{name}: light {i} lost its probability to the lobe"
                );
            }
            if p == 0.0 && l.power() > 0.0 && !l.is_delta() {
                assert!(
                    !can_light(l, &sp),
                    "{name}: light {i} has pmf 0 but lights the point"
                );
            }
        }
        // The lobe makes a difference: the light whose pmf grows most grows severalfold.
        let gain = (0..lights.len())
            .filter(|&i| plain.pmf_at(&sp, i) > 0.0)
            .map(|i| sampler.pmf_at_lobe(&sp, lobe, i) / plain.pmf_at(&sp, i))
            .fold(0.0f32, f32::max);
        assert!(gain > 2.0, "{name}: largest pmf gain {gain}");
        let grid = SphericalGrid::sphere(24);
        let o = chi2_test(
            &grid,
            DRAWS,
            40 + k as u64,
            |r| {
                let (l, pmf) = sampler.sample_at_lobe(&sp, lobe, r.next_f32())?;
                assert_eq!(pmf.to_bits(), sampler.pmf_at_lobe(&sp, lobe, l).to_bits());
                lights[l].sample_li(&sp, r.next_2d()).map(|s| s.wi)
            },
            |w| {
                lights
                    .iter()
                    .enumerate()
                    .map(|(i, l)| sampler.pmf_at_lobe(&sp, lobe, i) as f64 * pdf_of(l, &sp, w))
                    .sum()
            },
        );
        println!("chi2 bvh-bsdf directions {name} (largest pmf gain {gain:.1}): {o}");
        assert!(o.passes(significance()), "{name}: {o}");
    }
}

#[test]
fn only_back_faces_or_below_the_horizon_means_no_sample() {
    let mut lights = Vec::new();
    for i in 0..8 {
        for j in 0..8 {
            let c = Vec3::new(i as f32 - 4.0, j as f32 - 4.0, 2.0);
            quad(&mut lights, c, Vec3::Y * 0.5, Vec3::X * 0.5, 3.0); // facing −z
        }
    }
    let sampler = LightSampler::bvh(&lights).unwrap();
    let cases = [
        // Above the grid: only the backs of the quads.
        ShadingPoint {
            p: Vec3::new(0.1, 0.2, 3.0),
            n: -Vec3::Z,
        },
        ShadingPoint {
            p: Vec3::new(0.1, 0.2, 3.0),
            n: Vec3::Z,
        },
        // Below the grid, facing down: every emitter lies below the horizon.
        ShadingPoint {
            p: Vec3::new(0.1, 0.2, 0.0),
            n: -Vec3::Z,
        },
        // In the grid's plane, beside it.
        ShadingPoint {
            p: Vec3::new(10.0, 0.0, 2.0),
            n: Vec3::X,
        },
    ];
    let mut rng = Pcg32::new(5, 5);
    for sp in cases {
        for (i, light) in lights.iter().enumerate() {
            assert_eq!(sampler.pmf_at(&sp, i), 0.0, "{sp:?}: light {i}");
            assert!(
                !can_light(light, &sp),
                "{sp:?}: light {i} does light the point"
            );
        }
        for _ in 0..10_000 {
            assert_eq!(sampler.sample_at(&sp, rng.next_f32()), None, "{sp:?}");
        }
        for u in [0.0, 0.5, 1.0, -1.0, f32::NAN] {
            assert_eq!(sampler.sample_at(&sp, u), None);
        }
    }
    // The same point below the grid facing up sees them all, with a finite pmf summing to 1.
    let sp = ShadingPoint {
        p: Vec3::new(0.1, 0.2, 0.0),
        n: Vec3::Z,
    };
    let sum: f64 = (0..lights.len())
        .map(|i| sampler.pmf_at(&sp, i) as f64)
        .sum();
    assert!((sum - 1.0).abs() < 1e-5, "{sum}");
    assert!((0..lights.len()).all(|i| sampler.pmf_at(&sp, i) > 0.0));
}

#[test]
fn importance_is_finite_and_conservative_at_odd_points() {
    let lights = many_lights();
    let sampler = LightSampler::bvh(&lights).unwrap();
    let odd = [
        ShadingPoint::at(Vec3::new(0.0, 0.0, 3.0)), // the cube's centre
        ShadingPoint {
            p: Vec3::new(0.0, 0.0, 2.5),
            n: Vec3::Z,
        }, // on its bottom face
        ShadingPoint {
            p: Vec3::new(1.0, -2.0, 1.5),
            n: Vec3::Z,
        }, // on the point light
        ShadingPoint::at(Vec3::splat(f32::NAN)),
        ShadingPoint::at(Vec3::splat(1e30)),
    ];
    for sp in odd {
        for i in 0..lights.len() {
            let p = sampler.pmf_at(&sp, i);
            assert!(
                p.is_finite() && (0.0..=1.0).contains(&p),
                "{sp:?}: light {i}: {p}"
            );
        }
        for k in 0..1000 {
            if let Some((_, pmf)) = sampler.sample_at(&sp, k as f32 / 1000.0) {
                assert!(pmf.is_finite() && pmf > 0.0);
            }
        }
    }
    // Bounds of a light at infinity, or of no power: none.
    assert!(LightBounds::of(&lights[lights.len() - 1]).is_none());
    assert!(LightBounds::of(&lights[lights.len() - 3]).is_none());
}

#[test]
fn uniform_and_power_ignore_the_point() {
    let lights = many_lights();
    let sp = points()[1].1;
    for s in [
        LightSampler::power(&lights).unwrap(),
        LightSampler::uniform(lights.len()).unwrap(),
    ] {
        for k in 0..1000 {
            let u = k as f32 / 1000.0;
            assert_eq!(s.sample_at(&sp, u), s.sample(u));
        }
        for i in 0..lights.len() {
            assert_eq!(s.pmf_at(&sp, i).to_bits(), s.pmf(i).to_bits());
        }
    }
    assert_eq!("bvh".parse(), Ok(veach_lights::LightSelection::Bvh));
    assert!("nearest".parse::<veach_lights::LightSelection>().is_err());
}

/// A glossy Ward lobe at `sp` (α = 0.1, viewed off the normal), for the lobe-aware selection.
fn test_lobe(sp: &ShadingPoint) -> Option<GlossyLobe> {
    let wo = (sp.n + Vec3::new(0.3, -0.2, 0.1)).normalize();
    GlossyLobe::ward(
        wo,
        sp.n,
        Vec3::splat(0.05),
        Vec3::splat(0.8),
        glam::Vec2::splat(0.1),
    )
}

/// A [`NodeMemo`] shared by light draws and pmfs at one point (what the estimators do), or by
/// all points and lobes, changes no draw and no pmf, bit for bit, with and without a lobe, for
/// every selection kind; and without a tree the light groups' masses are the lights' pmfs, 0
/// beyond the last light.
#[test]
fn a_node_memo_changes_no_draw_and_no_pmf() {
    let lights = many_lights();
    let n = lights.len();
    for sampler in [
        LightSampler::bvh(&lights).unwrap(),
        LightSampler::bvh_bsdf(&lights).unwrap(),
        LightSampler::power(&lights).unwrap(),
        LightSampler::uniform(n).unwrap(),
    ] {
        // One memo shared by every point and lobe of the loop, which must start over at each,
        // beside a fresh one per (point, lobe).
        let mut across = NodeMemo::default();
        for (name, sp) in points() {
            let ward = test_lobe(&sp);
            for lobe in [None, ward.as_ref()] {
                let mut memo = NodeMemo::default();
                let mut r = Pcg32::new(7, 11);
                for _ in 0..16 {
                    let u = r.next_f32();
                    let shared = sampler.sample_at_lobe_memo(&sp, lobe, u, &mut memo);
                    let alone = sampler.sample_at_lobe(&sp, lobe, u);
                    let bits = |s: Option<(usize, f32)>| s.map(|(l, p)| (l, p.to_bits()));
                    assert_eq!(bits(shared), bits(alone), "{name}: draw at u = {u}");
                    let reused = sampler.sample_at_lobe_memo(&sp, lobe, u, &mut across);
                    assert_eq!(
                        bits(reused),
                        bits(alone),
                        "{name}: draw at u = {u}, old memo"
                    );
                }
                let mut all = vec![f32::NAN; n + 3];
                let tree = matches!(
                    sampler.selection(),
                    LightSelection::Bvh | LightSelection::BvhBsdf
                );
                sampler.group_masses_at_lobe(&sp, lobe, &mut all, &mut memo);
                for (i, p) in all.iter().enumerate() {
                    let one = if i < n {
                        let alone = sampler.pmf_at_lobe(&sp, lobe, i);
                        let shared = sampler.pmf_at_lobe_memo(&sp, lobe, i, &mut memo);
                        assert_eq!(shared.to_bits(), alone.to_bits(), "{name}: light {i}");
                        let reused = sampler.pmf_at_lobe_memo(&sp, lobe, i, &mut across);
                        assert_eq!(reused.to_bits(), alone.to_bits(), "{name}: light {i}, old");
                        alone
                    } else {
                        0.0
                    };
                    if !tree {
                        assert_eq!(
                            p.to_bits(),
                            one.to_bits(),
                            "{name}: light {i}: {p} vs {one}"
                        );
                    }
                }
                assert!(all.iter().any(|&p| p > 0.0), "{name}: every mass 0");
            }
        }
    }
}

/// Four bright spheres around a dim pair of small one-sided triangles above the origin that face
/// away from it (their normals 100° from the direction toward the origin, 90° apart in
/// azimuth) but whose union cone does not: at the origin, with normal +z, the pair's node has
/// importance > 0 and both its children 0, so a draw that reaches the node stops there.
fn dead_end_lights() -> Vec<Light> {
    let mut l: Vec<Light> = [(-3.0, -3.0), (3.0, -3.0), (-3.0, 3.0), (3.0, 3.0)]
        .into_iter()
        .map(|(x, y)| {
            SphereLight::new(Vec3::new(x, y, 2.0), 0.2, Vec3::splat(20.0))
                .unwrap()
                .into()
        })
        .collect();
    let (s, c) = 100f32.to_radians().sin_cos();
    for (k, azimuth) in [0f32, 90.0].into_iter().enumerate() {
        let (sa, ca) = azimuth.to_radians().sin_cos();
        // The angle to −z is 100°, so n·(−z) = cos 100°.
        let n = Vec3::new(s * ca, s * sa, -c);
        let a = n.any_orthonormal_vector();
        let b = n.cross(a);
        let v0 = Vec3::new(0.3 * k as f32, 0.0, 3.0);
        // (v1 − v0) × (v2 − v0) = 0.01 a × b = 0.01 n: emitting along n.
        l.push(tri([v0, v0 + 0.1 * a, v0 + 0.1 * b], 2.0));
    }
    l
}

/// The clusters partition the draws: over a fine grid of u, the draws that fall in cluster k
/// (its lights', and those stopped below its root lane at children all of importance 0) are a
/// fraction `P_k` (`cluster_masses_lobe`) of [0, 1) — the set of u that reaches a node is an
/// interval, so the grid's counts are exact up to a few grid steps; a drawn light's cluster is
/// the draw's; the lights' pmfs in k add up to at most `P_k`. The dead-end scene must stop some
/// draws inside a cluster (else the case that needs `cluster_of_draw_lobe` is not tested).
#[test]
fn clusters_partition_the_draws_and_their_masses_are_the_draws_fractions() {
    const N: usize = 1 << 18;
    let origin = ShadingPoint {
        p: Vec3::ZERO,
        n: Vec3::Z,
    };
    let mut stopped_in_a_cluster = 0;
    for (scene, lights) in [("dead end", dead_end_lights()), ("many", many_lights())] {
        let bvh = LightBvh::new(&lights).unwrap();
        assert_eq!(bvh.cluster_count(), LightBvh::CLUSTERS, "{scene}");
        for (i, light) in lights.iter().enumerate() {
            let in_tree = light.power() > 0.0 && !light.is_infinite();
            assert_eq!(bvh.cluster(i).is_some(), in_tree, "{scene}: light {i}");
        }
        let mut points = points();
        points.push(("origin", origin));
        for (name, sp) in points {
            let ward = test_lobe(&sp);
            for lobe in [None, ward.as_ref()] {
                let mut memo = NodeMemo::default();
                let mut masses = [f32::NAN; LightBvh::CLUSTERS + 1];
                bvh.cluster_masses_lobe(&sp, lobe, &mut masses, &mut memo);
                assert_eq!(masses[LightBvh::CLUSTERS], 0.0, "{scene}/{name}");
                let mut counts = [0usize; LightBvh::CLUSTERS + 1];
                let mut stopped = [0usize; LightBvh::CLUSTERS];
                for i in 0..N {
                    let u = (i as f32 + 0.5) / N as f32;
                    let group = bvh.cluster_of_draw_lobe(&sp, lobe, u, &mut memo);
                    match bvh.sample_lobe(&sp, lobe, u) {
                        Some((l, _)) => assert_eq!(group, bvh.cluster(l), "{scene}/{name} u={u}"),
                        None => {
                            if let Some(k) = group {
                                stopped[k] += 1;
                            }
                        }
                    }
                    counts[group.unwrap_or(LightBvh::CLUSTERS)] += 1;
                }
                for k in 0..LightBvh::CLUSTERS {
                    let fraction = counts[k] as f64 / N as f64;
                    let tolerance = 64.0 / N as f64 + 1e-6;
                    assert!(
                        (fraction - masses[k] as f64).abs() <= tolerance,
                        "{scene}/{name}: cluster {k}: draws {fraction} vs mass {}",
                        masses[k]
                    );
                    let pmfs: f64 = (0..lights.len())
                        .filter(|&l| bvh.cluster(l) == Some(k))
                        .map(|l| bvh.pmf_lobe(&sp, lobe, l) as f64)
                        .sum();
                    assert!(
                        pmfs <= masses[k] as f64 * (1.0 + 1e-5) + 1e-7,
                        "{scene}/{name}: cluster {k}: pmfs {pmfs} > mass {}",
                        masses[k]
                    );
                    let stopped_fraction = stopped[k] as f64 / N as f64;
                    assert!(
                        (masses[k] as f64 - pmfs - stopped_fraction).abs() <= tolerance,
                        "{scene}/{name}: cluster {k}: mass {} − pmfs {pmfs} vs stopped {stopped_fraction}",
                        masses[k]
                    );
                }
                stopped_in_a_cluster += stopped.iter().sum::<usize>();
            }
        }
    }
    assert!(stopped_in_a_cluster > 0, "no draw stopped inside a cluster");
}

/// A tree of a single light is one cluster, the root leaf: where the light faces away from the
/// point its importance is 0, its mass 0, and every draw is a draw of no light in no cluster;
/// where it faces the point, mass 1 and every draw its own.
#[test]
fn a_single_light_is_one_cluster_of_its_own_pmf() {
    // Facing down (−z): it lights the floor point below it, not the roof point above.
    let lights = vec![tri(
        [
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::new(0.0, 1.0, 3.0),
            Vec3::new(1.0, 0.0, 3.0),
        ],
        5.0,
    )];
    let bvh = LightBvh::new(&lights).unwrap();
    assert_eq!(bvh.cluster_count(), 1);
    assert_eq!(bvh.cluster(0), Some(0));
    for (name, sp, lit) in [
        (
            "below",
            ShadingPoint {
                p: Vec3::new(0.3, 0.3, 0.0),
                n: Vec3::Z,
            },
            true,
        ),
        (
            "above",
            ShadingPoint {
                p: Vec3::new(0.3, 0.3, 4.0),
                n: Vec3::Z,
            },
            false,
        ),
    ] {
        let mut memo = NodeMemo::default();
        let mut mass = [f32::NAN; 2];
        bvh.cluster_masses_lobe(&sp, None, &mut mass, &mut memo);
        let expected = if lit { 1.0 } else { 0.0 };
        assert_eq!(mass, [expected, 0.0], "{name}");
        assert_eq!(bvh.pmf(&sp, 0), expected, "{name}");
        for u in [0.0, 0.25, 0.5, 0.999] {
            let group = bvh.cluster_of_draw_lobe(&sp, None, u, &mut memo);
            let drawn = bvh.sample(&sp, u);
            if lit {
                assert_eq!((group, drawn), (Some(0), Some((0, 1.0))), "{name} u={u}");
            } else {
                assert_eq!((group, drawn), (None, None), "{name} u={u}");
            }
        }
    }
}

/// A memo filled at a point is not reused at the same point with another normal: every draw
/// and every pmf there is the one computed without a memo, bit for bit.
#[test]
fn a_node_memo_starts_over_at_the_same_point_with_another_normal() {
    let lights = many_lights();
    let bvh = LightBvh::new(&lights).unwrap();
    let bits = |s: Option<(usize, f32)>| s.map(|(l, p)| (l, p.to_bits()));
    for (name, sp) in points() {
        let mut memo = NodeMemo::default();
        for n in [sp.n, -sp.n, Vec3::ZERO, sp.n] {
            let sp = ShadingPoint { p: sp.p, n };
            for k in 0..64 {
                let u = (k as f32 + 0.5) / 64.0;
                let shared = bvh.sample_lobe_memo(&sp, None, u, &mut memo);
                assert_eq!(bits(shared), bits(bvh.sample(&sp, u)), "{name} n={n} u={u}");
            }
            for l in 0..lights.len() {
                let shared = bvh.pmf_lobe_memo(&sp, None, l, &mut memo);
                assert_eq!(
                    shared.to_bits(),
                    bvh.pmf(&sp, l).to_bits(),
                    "{name} n={n} light {l}"
                );
            }
        }
    }
}

/// The root's cut is by power: four far-apart groups of small triangles, of slightly unequal
/// powers (every pair of groups outweighs every single group), are the four clusters, one each.
#[test]
fn four_far_apart_groups_of_lights_are_the_four_clusters() {
    let mut lights = Vec::new();
    let mut group = Vec::new();
    let corners = [
        (-50.0, -50.0, 1.0),
        (50.0, -50.0, 1.1),
        (-50.0, 50.0, 1.2),
        (50.0, 50.0, 1.3),
    ];
    for (g, (x, y, l)) in corners.into_iter().enumerate() {
        for i in 0..4 {
            for j in 0..4 {
                let corner = Vec3::new(x + 0.5 * i as f32, y + 0.5 * j as f32, 10.0);
                quad(&mut lights, corner, 0.5 * Vec3::Y, 0.5 * Vec3::X, l);
            }
        }
        group.resize(lights.len(), g);
    }
    let bvh = LightBvh::new(&lights).unwrap();
    assert_eq!(bvh.cluster_count(), LightBvh::CLUSTERS);
    let first = |g: usize| group.iter().position(|&x| x == g).unwrap();
    let cluster_of_group: Vec<usize> = (0..4).map(|g| bvh.cluster(first(g)).unwrap()).collect();
    for (i, &g) in group.iter().enumerate() {
        assert_eq!(
            bvh.cluster(i),
            Some(cluster_of_group[g]),
            "light {i} of group {g}"
        );
    }
    let mut distinct = cluster_of_group.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(
        distinct.len(),
        4,
        "clusters of the groups: {cluster_of_group:?}"
    );
}

/// A spot light with a hard edge (inner = outer cone angle, so θ_e = 0) lights the point
/// straight below it, so the BVH must be able to choose it there (an importance test of
/// `θ' ≥ θ_e` gave it probability 0 everywhere); outside its cone it is never chosen.
#[test]
fn a_hard_edged_spot_light_is_chosen_inside_its_cone() {
    let lights: Vec<Light> = vec![
        SpotLight::new(
            Vec3::new(0.0, 0.0, 3.0),
            -Vec3::Z,
            Vec3::splat(5.0),
            0.4,
            0.4,
            None,
        )
        .into(),
    ];
    let bvh = LightBvh::new(&lights).unwrap();
    let below = ShadingPoint {
        p: Vec3::ZERO,
        n: Vec3::Z,
    };
    assert_eq!(bvh.pmf(&below, 0), 1.0, "inside the cone");
    assert_eq!(bvh.sample(&below, 0.5), Some((0, 1.0)));
    // 60° off the axis, far outside the 0.4 rad cone.
    let aside = ShadingPoint {
        p: Vec3::new(3.0 * 3f32.sqrt(), 0.0, 0.0),
        n: Vec3::Z,
    };
    assert_eq!(bvh.pmf(&aside, 0), 0.0, "outside the cone");
    assert_eq!(bvh.sample(&aside, 0.5), None);
}
