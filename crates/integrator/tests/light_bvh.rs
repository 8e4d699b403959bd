//! The light BVH (`LightSampler::bvh`, Conty Estevez & Kulla 2018) in the estimator: a
//! light-only and a balance-heuristic render with BVH selection converge to the same image as
//! power selection (an independent code path: an alias table that ignores the shading point),
//! per-4×4-block z-tests at family-wise level 0.01 (Šidák over blocks and strategies), and
//! light-only BVH selection has less than half the variance of power selection there.

mod common;

use common::{TestScene, lum};
use glam::Vec3;
use veach_bsdf::{Lambert, Ward};
use veach_integrator::*;
use veach_lights::{LightSampler, PointLight, TriangleSampling};
use veach_sampling::SamplerKind;
use veach_sampling::stats::z_threshold;

const W: u32 = 24;
const H: u32 = 16;
const BLOCK: u32 = 4;
const STRATEGIES: usize = 5;

/// A diffuse floor, a glossy Ward plate and a diffuse plate, lit by a 6 × 6 grid of small
/// down-facing quad lamps at two heights (72 emissive triangles), two up-facing quads (which
/// light nothing: every surface is below them), a sphere light and a point light.
fn scene() -> TestScene {
    let mut s = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(0.5)).into(),
        Ward::new(Vec3::splat(0.05), Vec3::splat(0.8), 0.1, 0.1).into(),
        Lambert::new(Vec3::new(0.7, 0.6, 0.5)).into(),
    ]);
    s.add_rect(Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, 1);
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
    for i in 0..6 {
        for j in 0..6 {
            let corner = Vec3::new(
                -4.0 + 1.6 * i as f32,
                -3.0 + 1.6 * j as f32,
                2.0 + 0.7 * ((i + j) % 2) as f32,
            );
            // e1 × e2 = Y × X = −Z: facing down.
            s.add_quad_light(
                corner,
                Vec3::Y * 0.4,
                Vec3::X * 0.4,
                Vec3::splat(6.0 + (i * j) as f32 * 0.5),
                TriangleSampling::SolidAngle,
            );
        }
    }
    for x in [-1.5, 1.5] {
        // Facing up, above everything.
        s.add_quad_light(
            Vec3::new(x, 0.0, 3.5),
            Vec3::X * 0.5,
            Vec3::Y * 0.5,
            Vec3::splat(20.0),
            TriangleSampling::SolidAngle,
        );
    }
    s.add_sphere_light(Vec3::new(-1.5, 2.5, 2.5), 0.3, Vec3::splat(12.0));
    s.add_light(PointLight::new(Vec3::new(0.5, -1.0, 1.8), Vec3::splat(3.0), None).into());
    s.finish()
}

fn camera() -> PinholeCamera {
    PinholeCamera::look_at(
        Vec3::new(0.0, -5.0, 2.5),
        Vec3::new(0.0, 0.0, 0.6),
        Vec3::Z,
        0.7,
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

fn multi(light_samples: u32, bsdf_samples: u32) -> DirectLighting<Balance> {
    DirectLighting {
        weight: Balance,
        light_samples,
        bsdf_samples,
    }
}

/// The mean over the image of the per-pixel variance of the mean (luminance).
fn mean_variance(f: &Film) -> f64 {
    let mut v = 0.0;
    for y in 0..H {
        for x in 0..W {
            v += lum(f.pixel(x, y).variance_of_mean());
        }
    }
    v / (W * H) as f64
}

#[test]
fn bvh_selection_converges_to_power_selection() {
    let power = scene();
    let mut bvh = scene();
    bvh.sampler = LightSampler::bvh(&bvh.lights).unwrap();
    let mut bvh_bsdf = scene();
    bvh_bsdf.sampler = LightSampler::bvh_bsdf(&bvh_bsdf.lights).unwrap();
    let blocks_n = ((W / BLOCK) * (H / BLOCK)) as usize;
    let z = z_threshold(0.01, STRATEGIES * blocks_n);
    // The reference: power selection, balance heuristic, 2 + 2 samples.
    let reference = film(&power, &multi(2, 2), 1024, 1);
    let light_only = film(&bvh, &multi(1, 0), 256, 10);
    let results = [
        ("bvh light only", worst_block_z(&light_only, &reference)),
        (
            "bvh balance",
            worst_block_z(&film(&bvh, &multi(1, 1), 256, 11), &reference),
        ),
        (
            "bvh balance 2+2",
            worst_block_z(&film(&bvh, &multi(2, 2), 256, 12), &reference),
        ),
        (
            "bvh-bsdf light only",
            worst_block_z(&film(&bvh_bsdf, &multi(1, 0), 256, 13), &reference),
        ),
        (
            "bvh-bsdf balance",
            worst_block_z(&film(&bvh_bsdf, &multi(1, 1), 256, 14), &reference),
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
    // And it is the better light sampler here: less variance at equal spp, light only.
    let power_light_only = film(&power, &multi(1, 0), 256, 10);
    let (vb, vp) = (mean_variance(&light_only), mean_variance(&power_light_only));
    println!("light-only mean variance: bvh {vb:.3e}, power {vp:.3e}");
    assert!(vb < 0.5 * vp, "bvh {vb:.3e} vs power {vp:.3e}");
}

/// The BSDF technique's p_L for a BSDF ray that hits a light, divided by that light's
/// `pdf_li`, is the selection pmf of the light at the shading point; it must be the pmf with
/// which the light technique's `sample_at` returns that light there (found by scanning u).
/// A pmf evaluated from anything but the same traversal (e.g. without the horizon factor)
/// breaks the balance heuristic's partition of unity, and this test.
#[test]
fn bsdf_technique_pmf_is_the_light_techniques() {
    bsdf_technique_pmf_matches(false);
}

/// The same for `bvh-bsdf`: the BSDF technique must evaluate the pmf with the lobe that the
/// light technique sampled with (`ShadingContext::light_lobe`).
#[test]
fn bsdf_technique_pmf_is_the_light_techniques_bvh_bsdf() {
    bsdf_technique_pmf_matches(true);
}

fn bsdf_technique_pmf_matches(bsdf_aware: bool) {
    let mut s = scene();
    s.sampler = if bsdf_aware {
        LightSampler::bvh_bsdf(&s.lights).unwrap()
    } else {
        LightSampler::bvh(&s.lights).unwrap()
    };
    let eye = Vec3::new(0.0, -5.0, 2.5);
    let mut rng = veach_sampling::Pcg32::new(7, 7);
    let (mut checked, mut skipped) = (0, 0);
    for _ in 0..12000 {
        let target = Vec3::new(
            rng.next_f32() * 6.0 - 3.0,
            rng.next_f32() * 4.0 - 2.0,
            rng.next_f32() * 0.8,
        );
        let dir = (target - eye).normalize();
        let Some(hit) = s.intersect(eye, dir) else {
            continue;
        };
        if hit.light.is_some() {
            continue;
        }
        let m = s.surface(&hit);
        let sc = ShadingContext::new(&hit, -dir, m.bsdf, m.ns);
        let Some(b) = bsdf_technique_sample(&s, &sc, &mut rng, 0, 1) else {
            continue;
        };
        let Some(l) = b.hit.and_then(|h| h.light) else {
            continue;
        };
        if b.value == Vec3::ZERO {
            continue;
        }
        let sp = sc.shading_point();
        let light = &s.lights[l as usize];
        let pdf_li = light.pdf_li(&sp, b.wi, b.hit.unwrap().p).value();
        let veach_lights::LightPdf::SolidAngle(p_l) = b.densities.light else {
            panic!("delta density for a BSDF sample");
        };
        let pmf_reported = p_l.value() / pdf_li;
        let n = 1 << 16;
        let found = (0..n).map(|k| (k as f32 + 0.5) / n as f32).find_map(|u| {
            s.sampler
                .sample_at_lobe(&sp, sc.light_lobe().as_ref(), u)
                .filter(|&(i, _)| i == l as usize)
        });
        match found {
            Some((_, pmf)) => {
                assert!(
                    (pmf_reported - pmf).abs() <= 1e-5 * pmf,
                    "light {l}: BSDF technique's pmf {pmf_reported} vs sampled {pmf}"
                );
                checked += 1;
            }
            None => {
                assert!(
                    pmf_reported < 4.0 / n as f32,
                    "light {l} never sampled, pmf {pmf_reported}"
                );
                skipped += 1;
            }
        }
    }
    println!("checked {checked}, skipped {skipped} (pmf < 2^-14)");
    assert!(checked > 300, "only {checked} BSDF samples hit a light");
}

/// [`common::worst_z`] with this file's blocks.
fn worst_block_z(test: &Film, reference: &Film) -> (f64, usize) {
    common::worst_z(test, reference, BLOCK)
}
