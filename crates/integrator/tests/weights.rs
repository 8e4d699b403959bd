//! The weights the estimators apply, checked exactly against the formulas written out here by
//! hand: unequal sample counts nᵢ (a balance heuristic that ignored them would still sum to 1,
//! and so pass every unbiasedness test) and power exponents β ≠ 2.

mod common;

use common::TestScene;
use glam::Vec3;
use veach_bsdf::{Lambert, Ward};
use veach_integrator::*;
use veach_lights::LightPdf;
use veach_sampling::{Pcg32, PdfSolidAngle};

fn densities(p_l: f32, p_b: f32) -> Densities {
    Densities {
        light: LightPdf::SolidAngle(PdfSolidAngle(p_l)),
        bsdf: PdfSolidAngle(p_b),
    }
}

#[test]
fn weights_with_unequal_counts_and_exponents() {
    let d = densities(1.0, 2.0);
    let n = PerTechnique::new(3.0, 1.0);
    // q = (3, 2).
    let close = |a: f32, b: f32| assert!((a - b).abs() < 1e-6, "{a} vs {b}");
    close(Balance.weight(Technique::Light, &d, &n), 3.0 / 5.0);
    close(Balance.weight(Technique::Bsdf, &d, &n), 2.0 / 5.0);
    close(
        Power::default().weight(Technique::Light, &d, &n),
        9.0 / 13.0,
    );
    close(
        Power { beta: 3.0 }.weight(Technique::Light, &d, &n),
        27.0 / 35.0,
    );
    close(
        Power { beta: 0.5 }.weight(Technique::Bsdf, &d, &n),
        2f32.sqrt() / (3f32.sqrt() + 2f32.sqrt()),
    );
    close(ArithmeticMean.weight(Technique::Light, &d, &n), 0.75);
    close(Maximum.weight(Technique::Light, &d, &n), 1.0);
    close(Maximum.weight(Technique::Bsdf, &d, &n), 0.0);
    // Cutoff α = 0.7: 2 < 0.7 · 3 is cut, so the light technique takes all.
    close(Cutoff { alpha: 0.7 }.weight(Technique::Light, &d, &n), 1.0);
    close(
        Cutoff { alpha: 0.6 }.weight(Technique::Light, &d, &n),
        3.0 / 5.0,
    );
    // A delta light's own sample takes the whole weight.
    let delta = Densities {
        light: LightPdf::Delta,
        bsdf: PdfSolidAngle(5.0),
    };
    close(Balance.weight(Technique::Light, &delta, &n), 1.0);
    close(Power::default().weight(Technique::Bsdf, &delta, &n), 0.0);
}

/// Replays the estimator's draws with the public technique functions on the same stream and
/// recomputes every weight by hand: the estimator's per-technique layers must match.
fn check_replay<W: MisWeight>(weight: W, hand: impl Fn(f32, f32) -> f32, n_l: u32, n_b: u32) {
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Ward::new(Vec3::splat(0.2), Vec3::splat(0.7), 0.15, 0.15).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 10.0, Vec3::Y * 10.0, 1);
    scene.add_sphere_light(Vec3::new(0.4, 0.2, 1.0), 0.5, Vec3::splat(3.0));
    scene.add_sphere_light(Vec3::new(-1.0, 0.0, 2.0), 0.1, Vec3::splat(40.0));
    let scene = scene.finish();
    let wo = Vec3::new(-0.6, 0.1, 0.8).normalize();
    let hit = scene.intersect_shape(0, wo, -wo).unwrap();
    let m = scene.surface(&hit);
    let sc = ShadingContext::new(&hit, wo, m.bsdf, m.ns);
    let est = DirectLighting {
        weight,
        light_samples: n_l,
        bsdf_samples: n_b,
    };
    let (mut checked_l, mut checked_b) = (0, 0);
    for seed in 0..400u64 {
        let mut rng = Pcg32::new(seed, 3);
        let mut replay = rng;
        let e = est.estimate(&scene, &sc, &mut rng);
        let mut want = PerTechnique::<Vec3>::default();
        for j in 0..n_l {
            if let Some(s) = light_technique_sample(&scene, &sc, &mut replay, j, n_l) {
                let LightPdf::SolidAngle(p_l) = s.densities.light else {
                    panic!("no delta light here")
                };
                let (ql, qb) = (
                    n_l as f32 * p_l.value(),
                    n_b as f32 * s.densities.bsdf.value(),
                );
                if s.value != Vec3::ZERO {
                    want.light += s.value * hand(ql, qb) / n_l as f32;
                    checked_l += 1;
                }
            }
        }
        for j in 0..n_b {
            if let Some(s) = bsdf_technique_sample(&scene, &sc, &mut replay, j, n_b) {
                let LightPdf::SolidAngle(p_l) = s.densities.light else {
                    panic!("a BSDF sample has no delta density")
                };
                let (ql, qb) = (
                    n_l as f32 * p_l.value(),
                    n_b as f32 * s.densities.bsdf.value(),
                );
                if s.value != Vec3::ZERO {
                    want.bsdf += s.value * hand(qb, ql) / n_b as f32;
                    checked_b += 1;
                }
            }
        }
        for t in Technique::ALL {
            let (a, b) = (e.weighted[t], want[t]);
            assert!(
                (a - b).abs().max_element() <= 1e-5 * b.abs().max_element().max(1e-3),
                "seed {seed} {t:?}: estimator {a} vs hand formula {b}"
            );
        }
    }
    assert!(
        checked_l > 100 && checked_b > 100,
        "too few non-zero samples: {checked_l} {checked_b}"
    );
}

#[test]
fn estimator_applies_balance_with_unequal_counts() {
    // w_i = n_i p_i / Σ n_k p_k (first argument: the sample's own technique).
    check_replay(Balance, |own, other| own / (own + other), 3, 2);
    check_replay(Balance, |own, other| own / (own + other), 1, 4);
}

#[test]
fn estimator_applies_power_with_unequal_counts_and_beta() {
    check_replay(
        Power { beta: 3.0 },
        |own, other| own.powi(3) / (own.powi(3) + other.powi(3)),
        2,
        3,
    );
    check_replay(
        Power::default(),
        |own, other| own * own / (own * own + other * other),
        3,
        1,
    );
}
