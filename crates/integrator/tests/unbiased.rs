//! Every strategy converges to the same image: per-4×4-block z-tests of each strategy against a
//! high-spp balance-heuristic reference, at family-wise level 0.01 with a Šidák correction over
//! all blocks and strategies; a deliberately wrong estimator (weights summing to 1.2) fails.
//! Also: the image is bitwise identical for any thread count and pass size.

mod common;

use common::TestScene;
use glam::Vec3;
use veach_bsdf::{Lambert, Ward};
use veach_integrator::*;
use veach_lights::PointLight;
use veach_sampling::SamplerKind;
use veach_sampling::stats::z_threshold;

const W: u32 = 24;
const H: u32 = 16;
const BLOCK: u32 = 4;

/// A glossy Ward α = 0.05 plate and a diffuse plate over a dark floor, lit by a small and a
/// large sphere light and (optionally) a point light.
///
/// The small light is r = 0.25, not the lecture's 0.03: a z-test needs the central limit
/// theorem to hold for *every* strategy, and BSDF sampling hits a light of solid angle Ω about
/// Ω/π of the time — with r = 0.05 a 4 × 4 block at 1024 spp expects ~2 hits, its sample
/// variance is meaningless, and the test would measure luck, not bias. The tiny-light regime
/// is covered by the stability tests instead.
fn scene(with_point_light: bool) -> TestScene {
    let mut s = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(0.1)).into(),
        Ward::new(Vec3::splat(0.05), Vec3::splat(0.8), 0.05, 0.05).into(),
        Lambert::new(Vec3::new(0.7, 0.6, 0.5)).into(),
    ]);
    s.add_rect(Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, 1);
    // The glossy plate tilted toward the camera and lights, the diffuse plate beside it.
    s.add_rect(
        Vec3::new(-1.1, 0.0, 0.6),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 0.8, 0.45),
        2,
    );
    s.add_rect(
        Vec3::new(1.1, 0.0, 0.6),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 0.8, 0.45),
        3,
    );
    s.add_sphere_light(Vec3::new(-1.5, 2.5, 2.5), 0.25, Vec3::splat(16.0));
    s.add_sphere_light(Vec3::new(1.5, 2.5, 3.0), 1.0, Vec3::splat(1.0));
    if with_point_light {
        s.add_light(PointLight::new(Vec3::new(0.0, -1.0, 3.0), Vec3::splat(4.0), None).into());
    }
    s.finish()
}

fn camera() -> PinholeCamera {
    PinholeCamera::look_at(
        Vec3::new(0.0, -5.0, 2.5),
        Vec3::new(0.0, 0.0, 0.6),
        Vec3::Z,
        0.6,
    )
    .unwrap()
}

fn film<E: DirectEstimator>(scene: &TestScene, e: &E, spp: u32, seed: u64) -> Film {
    let settings = RenderSettings {
        sampler: SamplerKind::Independent,
        width: W,
        height: H,
        spp,
        seed,
        ..Default::default()
    };
    render(scene, &camera(), e, &settings, None, &|_| {})
}

/// Balance weights scaled by 1.2: Σ wᵢ = 1.2, a biased estimator the test must catch.
#[derive(Clone, Copy)]
struct Inflated;
impl MisWeight for Inflated {
    fn weight(&self, t: Technique, d: &Densities, n: &PerTechnique<f32>) -> f32 {
        1.2 * Balance.weight(t, d, n)
    }
}

const STRATEGIES: usize = 9;

fn multi<W: MisWeight>(weight: W, light_samples: u32, bsdf_samples: u32) -> DirectLighting<W> {
    DirectLighting {
        weight,
        light_samples,
        bsdf_samples,
    }
}

#[test]
fn every_strategy_converges_to_the_reference() {
    let blocks_n = ((W / BLOCK) * (H / BLOCK)) as usize;
    let z = z_threshold(0.01, STRATEGIES * blocks_n);
    let with_point = scene(true);
    let without_point = scene(false);
    let reference = film(&with_point, &multi(Balance, 2, 2), 1024, 1);
    let reference_no_point = film(&without_point, &multi(Balance, 2, 2), 1024, 2);

    let one_balance = OneSampleMis {
        weight: Balance,
        light_probability: 0.5,
    };
    let one_power = OneSampleMis {
        weight: Power::default(),
        light_probability: 0.3,
    };
    let results = vec![
        (
            "light only",
            worst_block_z(
                &film(&with_point, &multi(Balance, 1, 0), 256, 10),
                &reference,
            ),
        ),
        // BSDF sampling cannot see the point light: it is compared on the scene without it.
        (
            "bsdf only",
            worst_block_z(
                &film(&without_point, &multi(Balance, 0, 1), 2048, 11),
                &reference_no_point,
            ),
        ),
        // The arithmetic mean keeps half of BSDF sampling's heavy tail: it needs as many samples.
        (
            "mean",
            worst_block_z(
                &film(&with_point, &multi(ArithmeticMean, 1, 1), 2048, 12),
                &reference,
            ),
        ),
        (
            "balance",
            worst_block_z(
                &film(&with_point, &multi(Balance, 1, 1), 256, 13),
                &reference,
            ),
        ),
        (
            "power",
            worst_block_z(
                &film(&with_point, &multi(Power::default(), 1, 1), 256, 14),
                &reference,
            ),
        ),
        (
            "max",
            worst_block_z(
                &film(&with_point, &multi(Maximum, 1, 1), 256, 15),
                &reference,
            ),
        ),
        (
            "cutoff",
            worst_block_z(
                &film(&with_point, &multi(Cutoff::default(), 1, 1), 256, 16),
                &reference,
            ),
        ),
        (
            "one-sample balance",
            worst_block_z(&film(&with_point, &one_balance, 512, 17), &reference),
        ),
        (
            "one-sample power",
            worst_block_z(&film(&with_point, &one_power, 512, 18), &reference),
        ),
    ];
    assert_eq!(results.len(), STRATEGIES);
    for (name, (worst, block)) in &results {
        println!("{name}: worst block |z| = {worst:.2} (block {block}), threshold {z:.2}");
    }
    for (name, (worst, block)) in results {
        assert!(
            worst < z,
            "{name}: block {block} is {worst:.2} standard errors from the reference"
        );
    }
}

#[test]
fn weights_that_sum_to_more_than_one_are_caught() {
    let blocks_n = ((W / BLOCK) * (H / BLOCK)) as usize;
    let z = z_threshold(0.01, STRATEGIES * blocks_n);
    let s = scene(true);
    let reference = film(
        &s,
        &DirectLighting {
            weight: Balance,
            light_samples: 2,
            bsdf_samples: 2,
        },
        1024,
        1,
    );
    let wrong = film(
        &s,
        &DirectLighting {
            weight: Inflated,
            light_samples: 1,
            bsdf_samples: 1,
        },
        256,
        20,
    );
    let (worst, _) = worst_block_z(&wrong, &reference);
    assert!(worst > z, "a biased estimator passed ({worst:.2} < {z:.2})");
}

#[test]
fn image_is_bitwise_identical_for_any_thread_count_and_pass_size() {
    let s = scene(true);
    let e = DirectLighting {
        weight: Power::default(),
        light_samples: 1,
        bsdf_samples: 1,
    };
    let run = |threads: usize, pass_spp: u32| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let settings = RenderSettings {
                sampler: SamplerKind::Independent,
                width: W,
                height: H,
                spp: 16,
                seed: 5,
                pass_spp,
                ..Default::default()
            };
            render(&s, &camera(), &e, &settings, None, &|_| {})
        })
    };
    let bits = |f: &Film| -> Vec<u32> {
        (0..W * H)
            .map(|i| f.pixel(i % W, i / W))
            .flat_map(|p| p.mean.to_array().into_iter().chain(p.variance().to_array()))
            .map(f32::to_bits)
            .collect()
    };
    let a = run(1, 4);
    let b = run(2, 4);
    let c = run(2, 3);
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(bits(&a), bits(&c));
    assert_eq!(a, b);
    assert_eq!(a.nonfinite(), 0);
}

#[test]
fn replaying_a_sample_reproduces_the_render_bitwise() {
    let s = scene(true);
    let settings = RenderSettings {
        sampler: SamplerKind::Independent,
        width: W,
        height: H,
        spp: 1,
        seed: 9,
        ..Default::default()
    };
    let strategy = Strategy::Multi {
        weight: WeightKind::Power(2.0),
        light_samples: 1,
        bsdf_samples: 1,
    };
    let film = render_strategy(&s, &camera(), strategy, &settings, None, &|_| {});
    for (x, y) in [(0, 0), (5, 7), (W - 1, H - 1), (12, 8)] {
        let r = replay_strategy(&s, &camera(), strategy, &settings, (x, y, 0));
        let value = r.film_value();
        assert_eq!(
            value.to_array().map(f32::to_bits),
            film.pixel(x, y).mean.to_array().map(f32::to_bits)
        );
    }
}

/// [`common::worst_z`] with this file's blocks.
fn worst_block_z(test: &Film, reference: &Film) -> (f64, usize) {
    common::worst_z(test, reference, BLOCK)
}
