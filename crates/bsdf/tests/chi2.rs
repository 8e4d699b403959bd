//! χ² goodness of fit of every sampler against its own `pdf` (pbrt-v4 `bsdfs_test.cpp`,
//! Mitsuba `chi2.py`), with a Šidák correction over all cases, and the negative tests that show
//! the harness rejects a wrong pdf.

mod common;

use common::{CHI2_SAMPLES, Case, case_significance, chi2_cases, draw, mirror, pdf_at};
use glam::Vec3;
use veach_bsdf::{Bsdf, Ward};
use veach_sampling::chi2::{SphericalGrid, chi2_test};
use veach_sampling::warp::pdf_uniform_hemisphere;

fn run_family(family: &str) {
    let sig = case_significance();
    let cases: Vec<Case> = chi2_cases()
        .into_iter()
        .filter(|c| c.family == family)
        .collect();
    assert!(!cases.is_empty());
    let mut failures = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let (bsdf, wo) = (case.bsdf, case.wo);
        let outcome = chi2_test(
            &case.grid,
            CHI2_SAMPLES,
            0x5EED_0000 + i as u64,
            |rng| draw(&bsdf, wo, rng),
            |wi| pdf_at(&bsdf, wo, wi),
        );
        println!("chi2: {:<55} {outcome}", case.name);
        if !outcome.passes(sig) {
            failures.push(format!("{}: {outcome}", case.name));
        }
    }
    assert!(
        failures.is_empty(),
        "χ² failures at per-case significance {sig:.3e}:\n{}",
        failures.join("\n")
    );
}

#[test]
fn chi2_lambert() {
    run_family("lambert");
}

#[test]
fn chi2_ward_rough_and_anisotropic() {
    run_family("ward-rough");
}

#[test]
fn chi2_ward_alpha_0_05() {
    run_family("ward-0.05");
}

#[test]
fn chi2_ward_alpha_0_01() {
    run_family("ward-0.01");
}

#[test]
fn chi2_ggx_smooth() {
    run_family("ggx-smooth");
}

#[test]
fn chi2_ggx_rough() {
    run_family("ggx-rough");
}

/// A Ward sampler tested against the pdf of a Ward lobe 10 % wider must be rejected.
#[test]
fn chi2_rejects_ward_with_wrong_alpha() {
    let sig = case_significance();
    let wo = common::direction(0.5, 0.7);
    for alpha in [0.2f32, 0.05] {
        let bsdf: Bsdf = Ward::isotropic(Vec3::ZERO, Vec3::splat(0.8), alpha).into();
        let wrong: Bsdf = Ward::isotropic(Vec3::ZERO, Vec3::splat(0.8), alpha * 1.1).into();
        let grid = SphericalGrid::cap(mirror(wo), (8.0 * alpha as f64).min(1.2), 20, 40);
        let outcome = chi2_test(
            &grid,
            CHI2_SAMPLES,
            99,
            |rng| draw(&bsdf, wo, rng),
            |wi| pdf_at(&wrong, wo, wi),
        );
        println!("chi2 (negative, must fail): ward alpha={alpha} vs pdf of alpha*1.1: {outcome}");
        assert!(
            !outcome.passes(sig),
            "the harness accepted a wrong Ward pdf: {outcome}"
        );
    }
}

/// Cosine-weighted (Lambert) samples tested against the uniform-hemisphere pdf must be rejected.
#[test]
fn chi2_rejects_cosine_samples_against_uniform_pdf() {
    let sig = case_significance();
    let bsdf: Bsdf = veach_bsdf::Lambert::new(Vec3::ONE).into();
    let wo = common::direction(0.5, 0.7);
    let outcome = chi2_test(
        &SphericalGrid::sphere(32),
        CHI2_SAMPLES,
        98,
        |rng| draw(&bsdf, wo, rng),
        |wi| pdf_uniform_hemisphere(wi.z).value() as f64,
    );
    println!("chi2 (negative, must fail): cosine samples vs uniform pdf: {outcome}");
    assert!(
        !outcome.passes(sig),
        "the harness accepted the uniform pdf for cosine samples: {outcome}"
    );
}
