//! Emitters seen directly, with and without emitter splats (`veach_integrator::splat`): the sum
//! of an image of an emitter in front of a black background is `Le ×` the raster area its
//! silhouette covers, a closed form for a sphere (its projection is an ellipse) and for a quad
//! parallel to the image plane (a rectangle). Each test estimates the image sum and its standard
//! error from the spread over independent renders (seeds), not from the film's variance layer,
//! which holds the camera samples' spread only.

mod common;

use common::{TestScene, lum};
use glam::Vec3;
use veach_integrator::{
    Balance, DirectLighting, EmitterSplats, PinholeCamera, RenderSettings, render, replay_sample,
};
use veach_lights::TriangleSampling;
use veach_sampling::SamplerKind;
use veach_sampling::stats::z_two_sided;

const W: u32 = 32;
const H: u32 = 32;
const YFOV_DEG: f32 = 60.0;
const LE: f32 = 3.0;
/// |z| beyond which a comparison fails: about 1e-4 two-sided per comparison, for the ~30
/// comparisons of this file.
const Z_FAIL: f64 = 3.9;

/// Looks down −Z from the origin, +Y up.
fn camera() -> PinholeCamera {
    PinholeCamera::look_at(Vec3::ZERO, -Vec3::Z, Vec3::Y, YFOV_DEG.to_radians()).unwrap()
}

/// The estimator of every render here (the emission seen directly does not depend on it).
const ESTIMATOR: DirectLighting<Balance> = DirectLighting {
    weight: Balance,
    light_samples: 1,
    bsdf_samples: 1,
};

/// A lamp a third of a pixel wide (radius 0.1 at distance 10) centred on raster position
/// (20, 11), a pixel corner, so that it straddles the pixels (19 … 20, 10 … 11).
fn corner_lamp() -> TestScene {
    let dir = camera().direction(20.0, 11.0, W, H);
    let mut scene = TestScene::new(vec![]);
    scene.add_sphere_light(dir * 10.0, 0.1, Vec3::splat(LE));
    scene.finish()
}

/// The side of a pixel on the image plane at distance 1.
fn pixel_side() -> f64 {
    2.0 * (YFOV_DEG as f64 / 2.0).to_radians().tan() / H as f64
}

/// A unit direction `phi` radians to the right of the view axis.
fn off_axis(phi: f64) -> Vec3 {
    Vec3::new(phi.sin() as f32, 0.0, -phi.cos() as f32)
}

/// The raster area (pixels) of a sphere of radius `r` at distance `d` along a direction `phi`
/// off the view axis: its silhouette is a cone of half-angle θ = asin(r/d), which cuts the image
/// plane z = 1 in an ellipse of semi-axes a = sin θ cos θ / (cos²φ − sin²θ) and
/// b = sin θ / √(cos²φ − sin²θ).
fn sphere_raster_area(r: f64, d: f64, phi: f64) -> f64 {
    let s = (r / d).asin().sin();
    let c = (r / d).asin().cos();
    let k = phi.cos().powi(2) - s * s;
    let (a, b) = (s * c / k, s / k.sqrt());
    std::f64::consts::PI * a * b / pixel_side().powi(2)
}

fn settings(seed: u64, spp: u32, sampler: SamplerKind, splats: EmitterSplats) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        spp,
        seed,
        sampler,
        emitter_splats: splats,
        ..Default::default()
    }
}

/// Mean and standard error over `seeds` renders of the image's luminance sum, and their
/// relative standard deviation per render.
fn image_sum(
    scene: &TestScene,
    spp: u32,
    seeds: u64,
    sampler: SamplerKind,
    splats: EmitterSplats,
) -> (f64, f64) {
    let sums: Vec<f64> = (0..seeds)
        .map(|seed| {
            let film = render(
                scene,
                &camera(),
                &ESTIMATOR,
                &settings(1000 + seed, spp, sampler, splats),
                None,
                &|_| {},
            );
            assert_eq!(film.nonfinite(), 0);
            film.mean().iter().map(|&c| lum(c)).sum()
        })
        .collect();
    let n = seeds as f64;
    let mean = sums.iter().sum::<f64>() / n;
    let var = sums.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// A sphere light of radius `r` at distance 10 along `phi`, nothing else.
fn sphere_scene(r: f32, phi: f64) -> TestScene {
    let mut s = TestScene::new(vec![]);
    s.add_sphere_light(off_axis(phi) * 10.0, r, Vec3::splat(LE));
    s.finish()
}

fn check(name: &str, (mean, se): (f64, f64), exact: f64) {
    let z = z_two_sided(mean - exact, se, 1e-9 * exact);
    assert!(
        z < Z_FAIL,
        "{name}: image sum {mean:.5} ± {se:.5}, exact {exact:.5} (|z| = {z:.2})"
    );
    // An empty estimate (no splat or camera ray ever reaching the emitter) is a failure.
    assert!(mean > 0.0 && se > 0.0, "{name}: {mean} ± {se}");
}

/// Spheres from a third of a pixel to ~60 pixels, 15° off the axis (where cos³ of the
/// camera's Jacobian is 0.9), with both samplers, with and without splats: every estimate
/// matches the ellipse's area.
#[test]
fn a_sphere_seen_directly_sums_to_the_area_of_its_ellipse() {
    let phi = 15f64.to_radians();
    for r in [0.12f32, 0.5, 1.5] {
        let scene = sphere_scene(r, phi);
        let exact = LE as f64 * sphere_raster_area(r as f64, 10.0, phi);
        for sampler in [SamplerKind::Independent, SamplerKind::Sobol] {
            for splats in [
                EmitterSplats::Auto,
                EmitterSplats::Off,
                EmitterSplats::PerSample(3),
            ] {
                let est = image_sum(&scene, 4, 48, sampler, splats);
                check(&format!("r {r}, {sampler:?}, {splats:?}"), est, exact);
            }
        }
    }
}

/// Far off the axis (35° diagonally, cos³θ ≈ 0.55), where a splat's density per raster area
/// differs most from its density per solid angle.
#[test]
fn a_sphere_near_the_image_corner_sums_to_the_area_of_its_ellipse() {
    let dir = Vec3::new(0.38, 0.38, -0.77).normalize();
    let phi = (dir.dot(-Vec3::Z) as f64).acos();
    let mut scene = TestScene::new(vec![]);
    scene.add_sphere_light(dir * 10.0, 0.2, Vec3::splat(LE));
    let scene = scene.finish();
    let exact = LE as f64 * sphere_raster_area(0.2, 10.0, phi);
    for splats in [EmitterSplats::Auto, EmitterSplats::Off] {
        let est = image_sum(&scene, 8, 48, SamplerKind::Independent, splats);
        check(&format!("corner, {splats:?}"), est, exact);
    }
}

/// A quad light parallel to the image plane projects to a rectangle: `(e₁/d)(e₂/d)` on the
/// plane at distance 1. Both triangle sampling techniques; facing away, it is black.
#[test]
fn a_quad_light_seen_directly_sums_to_the_area_of_its_rectangle() {
    let d = 8.0f32;
    for (side, sampling) in [
        (0.1f32, TriangleSampling::SolidAngle),
        (0.1, TriangleSampling::Area),
        (1.0, TriangleSampling::SolidAngle),
    ] {
        for facing in [true, false] {
            let mut scene = TestScene::new(vec![]);
            let corner = Vec3::new(1.5, -0.7, -d);
            let (e1, e2) = (Vec3::X * side, Vec3::Y * side * 0.7);
            if facing {
                // Emits toward e1 × e2 = +Z, toward the camera.
                scene.add_quad_light(corner, e1, e2, Vec3::splat(LE), sampling);
            } else {
                scene.add_quad_light(corner, e2, e1, Vec3::splat(LE), sampling);
            }
            let scene = scene.finish();
            let area = (side as f64 / d as f64) * (0.7 * side as f64 / d as f64);
            let exact = LE as f64 * area / pixel_side().powi(2);
            for splats in [EmitterSplats::Auto, EmitterSplats::Off] {
                let est = image_sum(&scene, 4, 48, SamplerKind::Independent, splats);
                let name = format!("side {side}, {sampling:?}, facing {facing}, {splats:?}");
                if facing {
                    check(&name, est, exact);
                } else {
                    assert_eq!(est, (0.0, 0.0), "{name}: a back face emits nothing");
                }
            }
        }
    }
}

/// A sphere light behind an opaque plane is not seen: no splat may pass the plane. Half behind
/// an opaque edge, the splats and the camera rays agree on the visible part.
#[test]
fn splats_respect_occluders() {
    let phi = 10f64.to_radians();
    let mut hidden = TestScene::new(vec![]);
    hidden.add_sphere_light(off_axis(phi) * 10.0, 0.3, Vec3::splat(LE));
    hidden.add_rect(Vec3::new(0.0, 0.0, -5.0), Vec3::X * 5.0, Vec3::Y * 5.0, 0);
    let hidden = hidden.finish();
    let (mean, _) = image_sum(&hidden, 4, 4, SamplerKind::Independent, EmitterSplats::Auto);
    assert_eq!(mean, 0.0, "the light is behind a black plane");

    // A black plane whose edge, x = 0 at z = −5, splits the sphere's silhouette (at x ≈ 0 in
    // the plane z = −5 seen from the origin): only the right half is visible.
    let mut half = TestScene::new(vec![]);
    half.add_sphere_light(Vec3::new(0.0, 0.0, -10.0), 0.3, Vec3::splat(LE));
    half.add_rect(Vec3::new(-2.5, 0.0, -5.0), Vec3::X * 2.5, Vec3::Y * 2.5, 0);
    let half = half.finish();
    let exact = LE as f64 * sphere_raster_area(0.3, 10.0, 0.0) / 2.0;
    for splats in [EmitterSplats::Auto, EmitterSplats::Off] {
        let est = image_sum(&half, 8, 48, SamplerKind::Independent, splats);
        check(&format!("half-hidden, {splats:?}"), est, exact);
    }
}

/// What the splats are for: a lamp a third of a pixel wide. The camera rays find it with
/// probability ~1/3 per sample (relative variance ~2 per sample); with splats its pixels are
/// lit by points drawn on it, and the error of the image sum falls by more than 4× at equal spp.
#[test]
fn splats_cut_the_error_of_a_lamp_smaller_than_a_pixel() {
    let phi = 15f64.to_radians();
    let scene = sphere_scene(0.12, phi);
    let exact = LE as f64 * sphere_raster_area(0.12, 10.0, phi);
    assert!(
        exact < LE as f64 * 0.5,
        "the lamp covers {} pixels",
        exact / LE as f64
    );
    let (_, off) = image_sum(&scene, 4, 64, SamplerKind::Independent, EmitterSplats::Off);
    let (_, auto) = image_sum(&scene, 4, 64, SamplerKind::Independent, EmitterSplats::Auto);
    assert!(
        auto < 0.25 * off,
        "standard error with splats {auto:.5}, without {off:.5}"
    );
}

/// The pixel a splat lands in, per pixel: a lamp smaller than a pixel near a pixel corner.
/// With splats, the four pixels around it agree with the camera rays' high-spp estimate
/// (per-pixel z from the spread over seeds).
#[test]
fn splats_land_in_the_pixels_the_lamp_covers() {
    let (cam, scene) = (camera(), corner_lamp());
    // Per pixel: the mean over seeds and its standard error from their spread.
    let per_pixel = |splats: EmitterSplats, spp: u32, seeds: u64| -> Vec<(f64, f64)> {
        let films: Vec<Vec<f64>> = (0..seeds)
            .map(|seed| {
                let s = settings(7 + seed, spp, SamplerKind::Independent, splats);
                let film = render(&scene, &cam, &ESTIMATOR, &s, None, &|_| {});
                film.mean().iter().map(|&c| lum(c)).collect()
            })
            .collect();
        let n = seeds as f64;
        (0..(W * H) as usize)
            .map(|i| {
                let m = films.iter().map(|f| f[i]).sum::<f64>() / n;
                let v = films.iter().map(|f| (f[i] - m).powi(2)).sum::<f64>() / (n - 1.0);
                (m, (v / n).sqrt())
            })
            .collect()
    };
    let auto = per_pixel(EmitterSplats::Auto, 4, 32);
    let off = per_pixel(EmitterSplats::Off, 64, 32);
    let mut lit = 0;
    for i in 0..(W * H) as usize {
        let ((ma, sa), (mo, so)) = (auto[i], off[i]);
        let (x, y) = (i as u32 % W, i as u32 / W);
        let z = z_two_sided(ma - mo, (sa * sa + so * so).sqrt(), 1e-9);
        assert!(
            z < Z_FAIL,
            "pixel ({x}, {y}): splats {ma:.4} ± {sa:.4}, camera rays {mo:.4} ± {so:.4}"
        );
        lit += (mo > 0.0) as u32;
        if !(19..=20).contains(&x) || !(10..=11).contains(&y) {
            assert_eq!(ma, 0.0, "pixel ({x}, {y}) is away from the lamp");
        }
    }
    assert_eq!(lit, 4, "the lamp straddles four pixels");
}

/// Replaying a sample gives its splats too: over a pixel's samples, the replays' values sum to
/// the pixel as rendered, bitwise for one sample.
#[test]
fn replay_includes_the_splats_of_its_sample_index() {
    let scene = sphere_scene(0.12, 15f64.to_radians());
    let s = settings(3, 1, SamplerKind::Sobol, EmitterSplats::Auto);
    let film = render(&scene, &camera(), &ESTIMATOR, &s, None, &|_| {});
    let mut splatted = 0;
    for y in 0..H {
        for x in 0..W {
            let r = replay_sample(&scene, &camera(), &ESTIMATOR, &s, x, y, 0);
            assert_eq!(
                r.film_value().to_array().map(f32::to_bits),
                film.pixel(x, y).mean.to_array().map(f32::to_bits),
                "pixel ({x}, {y})"
            );
            splatted += (r.splatted != Vec3::ZERO) as u32;
        }
    }
    assert!(
        (1..=4).contains(&splatted),
        "{splatted} pixels got splats of a lamp a third of a pixel wide"
    );
}

/// The film's variance layer holds the splats too: a sample index's splats are part of each
/// pixel's sample, so the film's variance of the mean matches the spread over seeds in the
/// pixels around a lamp smaller than a pixel (256 seeds: the spread of this skewed estimate is
/// known to about ±20 %).
#[test]
fn the_variance_layer_includes_the_splats() {
    let (cam, scene) = (camera(), corner_lamp());
    let pixels = [(19, 10), (20, 10), (19, 11), (20, 11)];
    let seeds = 256u64;
    let (mut m, mut m2, mut film_var) = ([0.0; 4], [0.0; 4], [0.0; 4]);
    for seed in 0..seeds {
        let s = settings(7 + seed, 4, SamplerKind::Independent, EmitterSplats::Auto);
        let film = render(&scene, &cam, &ESTIMATOR, &s, None, &|_| {});
        for (j, &(x, y)) in pixels.iter().enumerate() {
            let p = film.pixel(x, y);
            m[j] += lum(p.mean);
            m2[j] += lum(p.mean).powi(2);
            film_var[j] += lum(p.variance_of_mean());
        }
    }
    let n = seeds as f64;
    for (j, &(x, y)) in pixels.iter().enumerate() {
        let spread = (m2[j] - m[j] * m[j] / n) / (n - 1.0);
        let film = film_var[j] / n;
        assert!(
            spread > 0.0 && (0.65..1.55).contains(&(film / spread)),
            "pixel ({x}, {y}): film variance of the mean {film:.3e}, over seeds {spread:.3e}"
        );
    }
}
