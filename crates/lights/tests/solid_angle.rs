//! E[1/pdf] over the samples of `sample_li` equals the solid angle the light subtends (a trial
//! without a sample scores 0): an end-to-end check of each technique's normalisation, against
//! Van Oosterom–Strackee for triangles and `2π (1 − cos θmax)` for spheres, both in f64.
//!
//! The estimate must lie within 3 standard errors (estimated from the same samples) of the
//! exact value. Techniques whose 1/pdf is constant (spherical-triangle and cone sampling) have
//! a standard error of (nearly) 0, so the bound has a floor of 1e-5 relative for f32
//! rounding.

mod common;

use common::{sphere_solid_angle_f64, triangle_solid_angle_f64};
use glam::Vec3;
use veach_lights::{Light, ShadingPoint, SphereLight, TriangleLight, TriangleSampling};
use veach_sampling::Pcg32;

const SAMPLES: usize = 1_000_000;

/// (mean, standard error) of 1/pdf over `SAMPLES` trials.
fn estimate(light: &Light, sp: &ShadingPoint, seed: u64) -> (f64, f64) {
    let mut rng = Pcg32::new(seed, 7);
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for _ in 0..SAMPLES {
        if let Some(s) = light.sample_li(sp, rng.next_2d()) {
            let p = s.pdf.solid_angle().expect("area light").value() as f64;
            let x = 1.0 / p;
            sum += x;
            sum2 += x * x;
        }
    }
    let n = SAMPLES as f64;
    let mean = sum / n;
    let var = (sum2 / n - mean * mean).max(0.0) * n / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn check(name: &str, light: &Light, sp: ShadingPoint, exact: f64, seed: u64) {
    let (mean, se) = estimate(light, &sp, seed);
    let tolerance = 3.0 * se + 1e-5 * exact;
    let deviation = if se > 0.0 {
        format!(
            "{:+.2} s.e., rel {:+.1e}",
            (mean - exact) / se,
            (mean - exact) / exact
        )
    } else {
        format!("rel {:+.1e}", (mean - exact) / exact)
    };
    println!(
        "solid angle {name}: estimate {mean:.7e} ± {se:.2e} vs exact {exact:.7e} ({deviation})"
    );
    assert!(
        (mean - exact).abs() <= tolerance,
        "{name}: {mean} ± {se} vs {exact}"
    );
}

fn triangle_cases() -> Vec<(&'static str, [Vec3; 3], Vec3)> {
    let normal = [
        Vec3::new(-1.0, -0.5, 0.0),
        Vec3::new(1.0, -0.7, 0.0),
        Vec3::new(0.2, 1.0, 0.0),
    ];
    let large = [
        Vec3::new(-20.0, -15.0, 0.0),
        Vec3::new(25.0, -10.0, 0.0),
        Vec3::new(0.0, 30.0, 0.0),
    ];
    let tiny = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.01, 0.002, 0.0),
        Vec3::new(0.003, 0.012, 0.0),
    ];
    vec![
        ("normal", normal, Vec3::new(1.5, 0.8, 1.5)),
        ("large close", large, Vec3::new(0.5, 1.0, 2.0)),
        ("tiny far", tiny, Vec3::new(1.0, -0.5, 3.5)),
        ("grazing", normal, Vec3::new(3.0, 0.2, 0.08)),
    ]
}

#[test]
fn triangle_inverse_pdf_estimates_solid_angle() {
    for (i, (name, v, p)) in triangle_cases().into_iter().enumerate() {
        let exact = triangle_solid_angle_f64(p, &v);
        for (j, sampling) in [TriangleSampling::Area, TriangleSampling::SolidAngle]
            .into_iter()
            .enumerate()
        {
            let t = TriangleLight::new(v, Vec3::ONE, false, sampling).unwrap();
            let used = t.technique_at(p);
            check(
                &format!("triangle {name} [{sampling:?} → {used:?}]"),
                &Light::Triangle(t),
                ShadingPoint::at(p),
                exact,
                100 + 2 * i as u64 + j as u64,
            );
        }
    }
}

#[test]
fn sphere_inverse_pdf_estimates_solid_angle() {
    let center = Vec3::new(0.2, -0.1, 0.3);
    let dir = Vec3::new(0.3, -0.7, 0.5).normalize();
    for (k, (name, radius, r_over_d)) in [
        ("tiny", 5e-3f32, 1e-3f32),
        ("moderate", 1.0, 1.0 / 3.0),
        ("huge", 1.0, 0.99),
    ]
    .into_iter()
    .enumerate()
    {
        let p = center + dir * (radius / r_over_d);
        let light = Light::Sphere(SphereLight::new(center, radius, Vec3::ONE).unwrap());
        let exact = sphere_solid_angle_f64(p, center, radius);
        check(
            &format!("sphere outside {name} (r/d = {r_over_d})"),
            &light,
            ShadingPoint::at(p),
            exact,
            200 + k as u64,
        );
    }
    // From inside every direction reaches the sphere: E[1/pdf] = 4π.
    let light = Light::Sphere(SphereLight::new(center, 1.0, Vec3::ONE).unwrap());
    check(
        "sphere inside (area sampling)",
        &light,
        ShadingPoint::at(center + Vec3::new(0.3, -0.2, 0.4)),
        4.0 * std::f64::consts::PI,
        210,
    );
}
