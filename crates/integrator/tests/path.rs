//! The path tracer against closed forms: a closed furnace (L = Le / (1 − ρ) inside a diffuse
//! emitting sphere), an open one (a convex diffuse sphere under a uniform sky reflects exactly
//! ρ L_sky), every weight and the single techniques against both; Russian roulette with a
//! survival probability ≤ 0.5; and bitwise agreement with the direct estimator at depth 1.

mod common;

use common::{Shape, TestScene, lum};
use glam::Vec3;
use veach_bsdf::Lambert;
use veach_integrator::*;
use veach_lights::ConstantEnvironment;
use veach_sampling::Pcg32;
use veach_sampling::SamplerKind;
use veach_sampling::stats::z_threshold;

/// z-tests in this file (Šidák-corrected together).
const COMPARISONS: usize = 7 + 5 + 2;

fn path(weight: WeightKind, n_l: u32, n_b: u32, roulette: RussianRoulette) -> Strategy {
    Strategy::Path {
        weight,
        light_samples: n_l,
        bsdf_samples: n_b,
        max_depth: None,
        roulette,
    }
}

/// The single pixel looking from `eye` toward `target`: (mean, standard error) of luminance.
fn measure(
    scene: &TestScene,
    eye: Vec3,
    target: Vec3,
    s: Strategy,
    spp: u32,
    seed: u64,
) -> (f64, f64) {
    let camera = PinholeCamera::look_at(eye, target, Vec3::Z, 1e-5).unwrap();
    let settings = RenderSettings {
        sampler: SamplerKind::Independent,
        width: 1,
        height: 1,
        spp,
        seed,
        ..Default::default()
    };
    let film = render_strategy(scene, &camera, s, &settings, None, &|_| {});
    let p = film.pixel(0, 0);
    assert_eq!(p.nonfinite, 0);
    (lum(p.mean), lum(p.variance_of_mean()).sqrt())
}

fn check(name: &str, (mean, se): (f64, f64), exact: f64) {
    let z = z_threshold(0.01, COMPARISONS);
    // After an allowance for the f32 rounding of the accumulated mean (matters only where the
    // estimate is nearly deterministic, e.g. depth 1 in the furnace).
    let dev = ((mean - exact).abs() - 1e-5 * exact).max(0.0) / se;
    println!("{name}: {mean:.5} ± {se:.5} (exact {exact:.5}, {dev:.2} s.e.)");
    assert!(
        se > 0.0 && se < 0.05 * exact,
        "{name}: the test has no power (s.e. {se})"
    );
    assert!(
        dev < z,
        "{name}: {mean} ± {se} vs exact {exact}: {dev:.2} s.e. > {z:.2}"
    );
}

/// Inside a sphere of radius 1 whose inner surface is Lambertian (albedo ρ) and emits Le:
/// every point receives the same radiance L from every direction, L = Le + ρ L.
fn closed_furnace(rho: f32, le: f32) -> TestScene {
    let mut scene = TestScene::new(vec![Lambert::new(Vec3::splat(rho)).into()]);
    scene.add_sphere_light(Vec3::ZERO, 1.0, Vec3::splat(le));
    scene.finish()
}

#[test]
fn closed_furnace_every_weight_and_technique() {
    let (rho, le) = (0.6f32, 1.0f32);
    let scene = closed_furnace(rho, le);
    let exact = (le / (1.0 - rho)) as f64;
    let (eye, target) = (Vec3::new(0.1, 0.2, 0.0), Vec3::new(1.0, 0.3, 0.2));
    let rr = RussianRoulette::default();
    let cases = [
        ("balance 1+1", path(WeightKind::Balance, 1, 1, rr)),
        ("power 1+1", path(WeightKind::Power(2.0), 1, 1, rr)),
        ("max 1+1", path(WeightKind::Maximum, 1, 1, rr)),
        ("light only 1+0", path(WeightKind::Balance, 1, 0, rr)),
        ("bsdf only 0+1", path(WeightKind::Balance, 0, 1, rr)),
        ("balance 2+3", path(WeightKind::Balance, 2, 3, rr)),
    ];
    for (i, (name, s)) in cases.into_iter().enumerate() {
        check(
            name,
            measure(&scene, eye, target, s, 20_000, 10 + i as u64),
            exact,
        );
    }
}

/// The furnace identity holds for any enclosure whose surfaces all emit Le and reflect with
/// albedo ρ: here the sphere of radius 1 holds three small emitting spheres of the same
/// material, chosen by the light BVH (a tree of four lights, whose pmfs change from vertex to
/// vertex). With 2 + 3 samples per vertex the estimator shares the tree's node computations
/// among the walks at one vertex.
#[test]
fn closed_furnace_of_several_lights_under_the_light_bvh() {
    let (rho, le) = (0.5f32, 1.0f32);
    let mut scene = TestScene::new(vec![Lambert::new(Vec3::splat(rho)).into()]);
    scene.add_sphere_light(Vec3::ZERO, 1.0, Vec3::splat(le));
    for c in [
        Vec3::new(0.5, 0.0, 0.0),
        Vec3::new(-0.3, 0.5, 0.2),
        Vec3::new(0.0, -0.4, -0.5),
    ] {
        scene.add_sphere_light(c, 0.15, Vec3::splat(le));
    }
    let mut scene = scene.finish();
    scene.sampler = veach_lights::LightSampler::bvh(&scene.lights).unwrap();
    let exact = (le / (1.0 - rho)) as f64;
    let (eye, target) = (Vec3::new(0.1, 0.2, 0.0), Vec3::new(-1.0, 0.3, 0.2));
    let rr = RussianRoulette::default();
    for (i, (name, s)) in [
        ("bvh, balance 1+1", path(WeightKind::Balance, 1, 1, rr)),
        ("bvh, balance 2+3", path(WeightKind::Balance, 2, 3, rr)),
    ]
    .into_iter()
    .enumerate()
    {
        check(
            name,
            measure(&scene, eye, target, s, 20_000, 40 + i as u64),
            exact,
        );
    }
}

#[test]
fn russian_roulette_with_low_survival_is_unbiased() {
    // Survival ≤ 0.5 from the first bounce on: most paths end early, the survivors carry
    // 1/q; the mean must still be Le / (1 − ρ).
    let (rho, le) = (0.7f32, 0.5f32);
    let scene = closed_furnace(rho, le);
    let exact = (le / (1.0 - rho)) as f64;
    let rr = RussianRoulette {
        start_depth: 1,
        max_survival: 0.5,
    };
    let s = path(WeightKind::Balance, 1, 1, rr);
    check(
        "roulette q ≤ 0.5",
        measure(&scene, Vec3::ZERO, Vec3::X, s, 60_000, 3),
        exact,
    );
}

#[test]
fn open_furnace_convex_sphere_under_a_uniform_sky() {
    // A convex object sees only the sky: L = ρ L_sky at every point, exactly.
    let (rho, sky) = (0.8f32, 1.5f32);
    let mut scene = TestScene::new(vec![Lambert::new(Vec3::splat(rho)).into()]);
    scene.shapes.push(Shape::Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
        light: None,
        material: 0,
    });
    scene.add_light(ConstantEnvironment::new(Vec3::splat(sky), 10.0).into());
    let scene = scene.finish();
    let exact = (rho * sky) as f64;
    let eye = Vec3::new(3.0, 1.0, 2.0);
    let rr = RussianRoulette::default();
    for (i, (name, s)) in [
        ("open balance", path(WeightKind::Balance, 1, 1, rr)),
        ("open power", path(WeightKind::Power(2.0), 1, 1, rr)),
        ("open light only", path(WeightKind::Balance, 1, 0, rr)),
        ("open bsdf only", path(WeightKind::Balance, 0, 1, rr)),
    ]
    .into_iter()
    .enumerate()
    {
        check(
            name,
            measure(&scene, eye, Vec3::ZERO, s, 20_000, 40 + i as u64),
            exact,
        );
    }
    // The sky behind the sphere, seen directly.
    let direct = measure(
        &scene,
        eye,
        eye * 2.0,
        path(WeightKind::Balance, 1, 1, rr),
        64,
        1,
    );
    assert_eq!(direct.0, sky as f64, "the sky seen directly");
}

#[test]
fn depth_one_is_the_direct_estimator_bitwise() {
    let scene = closed_furnace(0.5, 2.0);
    let wo = Vec3::new(-1.0, 0.2, 0.1).normalize();
    let hit = scene.intersect(Vec3::ZERO, -wo).unwrap();
    let m = scene.surface(&hit);
    let sc = ShadingContext::new(&hit, wo, m.bsdf, m.ns);
    for (n_l, n_b) in [(1, 1), (2, 3), (0, 1), (1, 0)] {
        let direct = DirectLighting {
            weight: Power::default(),
            light_samples: n_l,
            bsdf_samples: n_b,
        };
        let path = PathTracer {
            weight: Power::default(),
            light_samples: n_l,
            bsdf_samples: n_b,
            max_depth: Some(1),
            roulette: RussianRoulette::default(),
        };
        for seed in 0..200 {
            let (mut a, mut b) = (Pcg32::new(seed, 9), Pcg32::new(seed, 9));
            assert_eq!(
                direct.estimate(&scene, &sc, &mut a),
                path.estimate(&scene, &sc, &mut b),
                "n {n_l}+{n_b} seed {seed}"
            );
        }
    }
}

#[test]
fn deeper_paths_add_light_in_the_closed_furnace() {
    // Depth k carries the first k bounces: L_k = Le (ρ + … + ρ^k) reflected, exactly.
    let (rho, le) = (0.5f32, 1.0f32);
    let scene = closed_furnace(rho, le);
    for (i, depth) in [1u32, 2].into_iter().enumerate() {
        let s = Strategy::Path {
            weight: WeightKind::Balance,
            light_samples: 1,
            bsdf_samples: 1,
            max_depth: Some(depth),
            roulette: RussianRoulette::default(),
        };
        let exact = le as f64
            * (0..=depth)
                .map(|k| (rho as f64).powi(k as i32))
                .sum::<f64>();
        check(
            &format!("depth {depth}"),
            measure(&scene, Vec3::ZERO, Vec3::Y, s, 20_000, 70 + i as u64),
            exact,
        );
    }
}
