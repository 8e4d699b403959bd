//! Closed-form references (as Nori's `test-direct`): a 1 × 1-pixel camera with a tiny field of
//! view looks at a diffuse plane lit by one light; reflected radiance = ρ/π · E with E known
//! exactly. Every strategy must agree within its own standard error, at family-wise level 0.01
//! (Šidák over all comparisons of this file).

mod common;

use common::{TestScene, lum};
use glam::{DVec3, Vec3};
use veach_bsdf::Lambert;
use veach_integrator::{PinholeCamera, RenderSettings, Strategy, WeightKind, render_strategy};
use veach_lights::{PointLight, TriangleSampling};
use veach_sampling::SamplerKind;
use veach_sampling::stats::{z_threshold, z_two_sided};

const RHO: f32 = 0.5;
const COMPARISONS: usize = 10 + 2 * 10 + 9 + 9 + 2;
/// Relative rounding budget of an f32 running mean over ≤ 1e5 samples.
const F32_ROUNDING: f64 = 1e-5;

fn strategies(with_bsdf_only: bool) -> Vec<(String, Strategy)> {
    let mut s = vec![(
        "light only".to_string(),
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 1,
            bsdf_samples: 0,
        },
    )];
    if with_bsdf_only {
        s.push((
            "bsdf only".into(),
            Strategy::Multi {
                weight: WeightKind::Balance,
                light_samples: 0,
                bsdf_samples: 1,
            },
        ));
    }
    for w in [
        WeightKind::Mean,
        WeightKind::Balance,
        WeightKind::Power(2.0),
        WeightKind::Maximum,
        WeightKind::Cutoff(0.1),
    ] {
        s.push((
            format!("mis {w}"),
            Strategy::Multi {
                weight: w,
                light_samples: 1,
                bsdf_samples: 1,
            },
        ));
    }
    // Unequal counts above one: every one of the n_L and n_B samples must enter, each divided
    // by its own count.
    s.push((
        "mis balance 2+3".into(),
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 2,
            bsdf_samples: 3,
        },
    ));
    s.push((
        "one-sample balance".into(),
        Strategy::OneSample {
            weight: WeightKind::Balance,
            light_probability: 0.5,
        },
    ));
    s.push((
        "one-sample power".into(),
        Strategy::OneSample {
            weight: WeightKind::Power(2.0),
            light_probability: 0.5,
        },
    ));
    s
}

fn plane_scene() -> TestScene {
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(RHO)).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
    scene
}

/// Renders the single pixel looking at the origin from `eye`; returns (mean, standard error).
fn measure(scene: &TestScene, eye: Vec3, strategy: Strategy, spp: u32, seed: u64) -> (f64, f64) {
    let camera = PinholeCamera::look_at(eye, Vec3::ZERO, Vec3::Z, 1e-5).unwrap();
    let settings = RenderSettings {
        sampler: SamplerKind::Independent,
        width: 1,
        height: 1,
        spp,
        seed,
        ..Default::default()
    };
    let film = render_strategy(scene, &camera, strategy, &settings, None, &|_| {});
    let p = film.pixel(0, 0);
    assert_eq!(p.nonfinite, 0);
    (lum(p.mean), lum(p.variance_of_mean()).sqrt())
}

fn check_all(name: &str, scene: &TestScene, eye: Vec3, exact: f64, with_bsdf_only: bool) {
    let z = z_threshold(0.01, COMPARISONS);
    for (i, (label, strategy)) in strategies(with_bsdf_only).into_iter().enumerate() {
        let (mean, se) = measure(scene, eye, strategy, 40_000, 100 + i as u64);
        // Deviation in standard errors, after allowing f32 rounding (a few ulps of the
        // accumulated mean; matters only for the near-zero-variance delta-light cases).
        let dev = z_two_sided(mean - exact, se, F32_ROUNDING * exact);
        println!("{name} / {label}: {mean:.6} ± {se:.6} (exact {exact:.6}, {dev:.2} s.e.)");
        assert!(
            dev < z,
            "{name} / {label}: {mean} ± {se} vs exact {exact} ({dev:.2} s.e. > {z:.2})"
        );
    }
}

#[test]
fn sphere_light_over_a_diffuse_plane() {
    // E = π L sin²θmax at normal incidence under a sphere of radius r at height h.
    let (r, h, le) = (0.5f32, 2.0f32, 3.0f32);
    let mut scene = plane_scene();
    scene.add_sphere_light(Vec3::new(0.0, 0.0, h), r, Vec3::splat(le));
    let scene = scene.finish();
    let exact = (RHO * le * (r * r) / (h * h)) as f64;
    check_all("sphere", &scene, Vec3::new(3.0, 0.0, 3.0), exact, true);
}

/// Lambert's formula for the irradiance at the origin (normal +z) from a uniformly emitting
/// polygon: E = L/2 Σᵢ Θᵢ (n · γᵢ), Θᵢ the angle subtended by edge i, γᵢ the unit normal of the
/// plane through the origin and edge i (Arvo 1995, "Applications of Irradiance Tensors").
fn polygon_irradiance(vertices: &[Vec3], le: f64) -> f64 {
    let n = DVec3::Z;
    let mut sum = 0.0;
    for i in 0..vertices.len() {
        let a = vertices[i].as_dvec3().normalize();
        let b = vertices[(i + 1) % vertices.len()].as_dvec3().normalize();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * n.dot(a.cross(b).normalize());
    }
    (0.5 * le * sum).abs()
}

#[test]
fn quad_light_over_a_diffuse_plane_both_triangle_techniques() {
    let le = 2.0f32;
    let corner = Vec3::new(-0.4, -0.7, 1.5);
    let (e1, e2) = (Vec3::new(0.0, 1.2, 0.0), Vec3::new(1.0, 0.0, 0.3));
    assert!(e1.cross(e2).z < 0.0, "the quad must face the plane");
    let exact = RHO as f64 / std::f64::consts::PI
        * polygon_irradiance(
            &[corner, corner + e1, corner + e1 + e2, corner + e2],
            le as f64,
        );
    for (label, sampling) in [
        ("quad (area)", TriangleSampling::Area),
        ("quad (solid angle)", TriangleSampling::SolidAngle),
    ] {
        let mut scene = plane_scene();
        scene.add_quad_light(corner, e1, e2, Vec3::splat(le), sampling);
        let scene = scene.finish();
        check_all(label, &scene, Vec3::new(3.0, 1.0, 2.0), exact, true);
    }
}

#[test]
fn point_light_over_a_diffuse_plane() {
    // E = I cos θ / d². BSDF sampling cannot find a point light: it is left out here.
    let pos = Vec3::new(1.0, 0.5, 2.0);
    let intensity = 5.0f32;
    let mut scene = plane_scene();
    scene.add_light(PointLight::new(pos, Vec3::splat(intensity), None).into());
    let scene = scene.finish();
    let d = pos.as_dvec3().length();
    let exact = RHO as f64 / std::f64::consts::PI * intensity as f64 * (pos.z as f64 / d) / (d * d);
    check_all("point", &scene, Vec3::new(-3.0, 0.0, 3.0), exact, false);
}

#[test]
fn delta_light_mean_does_not_grow_with_light_samples() {
    // Mitsuba 3 #1861: a point light brightened as emitter_samples grew.
    let mut scene = plane_scene();
    scene.add_light(PointLight::new(Vec3::new(0.3, 0.0, 1.0), Vec3::splat(2.0), None).into());
    scene.add_sphere_light(Vec3::new(-1.0, 0.5, 1.5), 0.3, Vec3::splat(1.0));
    let scene = scene.finish();
    let eye = Vec3::new(2.0, 2.0, 2.0);
    let one = measure(
        &scene,
        eye,
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 1,
            bsdf_samples: 1,
        },
        40_000,
        7,
    );
    let ten = measure(
        &scene,
        eye,
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 10,
            bsdf_samples: 1,
        },
        8_000,
        8,
    );
    let z = z_two_sided(one.0 - ten.0, (one.1 * one.1 + ten.1 * ten.1).sqrt(), 0.0);
    println!(
        "light samples 1: {:.6} ± {:.6}, 10: {:.6} ± {:.6}",
        one.0, one.1, ten.0, ten.1
    );
    assert!(
        z < z_threshold(0.01, COMPARISONS),
        "means differ by {z:.2} s.e."
    );
    assert!(
        (ten.0 / one.0 - 1.0).abs() < 0.05,
        "a delta light changed brightness with n_L"
    );
}

#[test]
fn point_light_beside_a_sphere_light_exact_sum() {
    // Two lights, so the light-selection pmf of each is < 1: the point light's contribution
    // f I cos / d² must be divided by its pmf, and the sphere's by its own. The reference is
    // the sum of the two closed forms, E = I cos θ / d² + π L sin²α cos θc (a sphere wholly
    // above the horizon irradiates like a point at its centre, times π L sin²α). BSDF sampling
    // cannot find the point light: BSDF-only is left out.
    let pos = Vec3::new(0.3, 0.0, 1.0);
    let intensity = 2.0f32;
    let (c, r, le) = (Vec3::new(-1.0, 0.5, 1.5), 0.3f32, 4.0f32);
    let mut scene = plane_scene();
    scene.add_light(PointLight::new(pos, Vec3::splat(intensity), None).into());
    scene.add_sphere_light(c, r, Vec3::splat(le));
    let scene = scene.finish();
    let pmf_point = scene.sampler.pmf(0);
    assert!(
        (0.05..0.95).contains(&pmf_point),
        "both lights must be chosen with probability < 1 (pmf {pmf_point})"
    );
    let d = pos.as_dvec3().length();
    let e_point = intensity as f64 * (pos.z as f64 / d) / (d * d);
    let dc = c.as_dvec3().length();
    let sin2 = (r as f64 / dc).powi(2);
    let e_sphere = std::f64::consts::PI * le as f64 * sin2 * (c.z as f64 / dc);
    let exact = RHO as f64 / std::f64::consts::PI * (e_point + e_sphere);
    check_all(
        "point + sphere",
        &scene,
        Vec3::new(2.0, 2.0, 2.0),
        exact,
        false,
    );
}
