//! The estimators under the low-discrepancy sampler: every number they use comes from the
//! sampler (none from a hidden PCG32 stream), and on a smooth closed form the error converges
//! faster than N⁻¹ with Sobol points and at N⁻¹ with independent ones.

mod common;

use common::{TestScene, lum};
use glam::{Vec2, Vec3};
use veach_bsdf::Lambert;
use veach_integrator::*;
use veach_lights::TriangleSampling;
use veach_sampling::{Draw, PixelSampler, SampleKey, Sampler, SamplerKind, SobolSampler, dims};

/// Sobol points that ignore the render's seed: a render through it can depend on the seed only
/// if some code draws numbers from elsewhere (e.g. a `Pcg32` seeded by it).
struct SeedBlind(SobolSampler);

impl Sampler for SeedBlind {
    fn sample_1d(&mut self, d: Draw) -> f32 {
        self.0.sample_1d(d)
    }
    fn sample_2d(&mut self, d: Draw) -> Vec2 {
        self.0.sample_2d(d)
    }
}

impl PixelSampler for SeedBlind {
    fn for_sample(key: &SampleKey) -> Self {
        SeedBlind(SobolSampler::for_sample(&SampleKey { seed: 7, ..*key }))
    }
}

fn lit_plane() -> TestScene {
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(0.5)).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
    scene.add_quad_light(
        Vec3::new(-0.4, -0.7, 1.5),
        Vec3::new(0.0, 1.2, 0.0),
        Vec3::new(1.0, 0.0, 0.3),
        Vec3::splat(2.0),
        TriangleSampling::Area,
    );
    scene.add_sphere_light(Vec3::new(1.0, 1.0, 1.0), 0.3, Vec3::splat(3.0));
    scene.finish()
}

#[test]
fn no_estimator_draws_outside_the_sampler() {
    let scene = lit_plane();
    let camera =
        PinholeCamera::look_at(Vec3::new(2.0, 1.0, 3.0), Vec3::ZERO, Vec3::Z, 0.8).unwrap();
    let strategies = [
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 2,
            bsdf_samples: 3,
        },
        Strategy::OneSample {
            weight: WeightKind::Power(2.0),
            light_probability: 0.5,
        },
        Strategy::Path {
            weight: WeightKind::Balance,
            light_samples: 1,
            bsdf_samples: 1,
            max_depth: None,
            roulette: RussianRoulette {
                start_depth: 1,
                max_survival: 0.5,
            },
        },
    ];
    for s in strategies {
        struct Run<'a>(&'a TestScene, &'a PinholeCamera, u64);
        impl WithEstimator for Run<'_> {
            type Output = Film;
            fn run<E: DirectEstimator>(self, e: &E) -> Film {
                let settings = RenderSettings {
                    width: 12,
                    height: 8,
                    spp: 8,
                    seed: self.2,
                    ..Default::default()
                };
                render_with::<SeedBlind, _, _>(self.0, self.1, e, &settings, None, &|_| {})
            }
        }
        let a = s.dispatch(Run(&scene, &camera, 1));
        let b = s.dispatch(Run(&scene, &camera, 2));
        assert!(
            a.mean().iter().any(|c| c.max_element() > 0.0),
            "{s:?}: black image"
        );
        assert_eq!(
            a.mean(),
            b.mean(),
            "{s:?}: the image depends on the seed outside the sampler"
        );
        // The control: the real Sobol sampler does depend on the seed.
        let settings = |seed| RenderSettings {
            width: 12,
            height: 8,
            spp: 8,
            seed,
            ..Default::default()
        };
        let c = render_strategy(&scene, &camera, s, &settings(1), None, &|_| {});
        let d = render_strategy(&scene, &camera, s, &settings(2), None, &|_| {});
        assert_ne!(c.mean(), d.mean(), "{s:?}: the seed has no effect");
    }
}

/// The least-squares slope of log relMSE over log N.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

#[test]
fn convergence_rate_quad_light_over_a_lambert_plane() {
    // Light sampling of one triangle light by area: a smooth integrand over the light's two
    // dimensions only (one light, so the selection is trivial; two triangles below).
    // The reference is Lambert's polygon formula, as in closed_forms.rs.
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(0.5)).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
    let (corner, e1, e2) = (
        Vec3::new(-0.4, -0.7, 1.5),
        Vec3::new(0.0, 1.2, 0.0),
        Vec3::new(1.0, 0.0, 0.3),
    );
    let verts = [corner, corner + e1, corner + e1 + e2];
    let l = scene.lights.len() as u32;
    scene.lights.push(
        veach_lights::TriangleLight::new(verts, Vec3::splat(2.0), false, TriangleSampling::Area)
            .unwrap()
            .into(),
    );
    scene.shapes.push(common::Shape::Triangle {
        v: verts,
        light: Some(l),
        material: 0,
    });
    let scene = scene.finish();
    let mut sum = 0.0;
    for i in 0..3 {
        let a = verts[i].as_dvec3().normalize();
        let b = verts[(i + 1) % 3].as_dvec3().normalize();
        sum += a.dot(b).clamp(-1.0, 1.0).acos() * glam::DVec3::Z.dot(a.cross(b).normalize());
    }
    let exact = 0.5 / std::f64::consts::PI * (0.5 * 2.0 * sum).abs();
    let camera =
        PinholeCamera::look_at(Vec3::new(3.0, 1.0, 2.0), Vec3::ZERO, Vec3::Z, 1e-5).unwrap();
    let strategy = Strategy::Multi {
        weight: WeightKind::Balance,
        light_samples: 1,
        bsdf_samples: 0,
    };
    let seeds = 32u64;
    let mut slopes = Vec::new();
    for kind in [SamplerKind::Sobol, SamplerKind::Independent] {
        let mut points = Vec::new();
        for m in 2..=10 {
            let spp = 1u32 << m;
            let mut rel_mse = 0.0;
            for seed in 0..seeds {
                let settings = RenderSettings {
                    width: 1,
                    height: 1,
                    spp,
                    seed: 1000 * m as u64 + seed,
                    sampler: kind,
                    ..Default::default()
                };
                let film = render_strategy(&scene, &camera, strategy, &settings, None, &|_| {});
                let e = lum(film.pixel(0, 0).mean) / exact - 1.0;
                rel_mse += e * e / seeds as f64;
            }
            points.push(((spp as f64).ln(), rel_mse.max(1e-300).ln()));
        }
        let k = slope(&points);
        println!("{kind}: relMSE slope {k:.2} over N = 4 … 1024 ({seeds} seeds per N)");
        slopes.push(k);
    }
    assert!(
        slopes[0] < -1.5,
        "Sobol converges no faster than N^-1.5: slope {:.2}",
        slopes[0]
    );
    assert!(
        (-1.25..-0.75).contains(&slopes[1]),
        "independent sampling: slope {:.2}, not ≈ −1",
        slopes[1]
    );
}

/// Negative twin: Sobol points whose selections ([`dims::selected_use`]) are padded as uses of
/// their own (their own index shuffle) instead of the third coordinate of the point they select
/// for — the sampler before selections and points were one 3-D point.
struct PaddedSelection(SobolSampler);

impl Sampler for PaddedSelection {
    fn sample_1d(&mut self, d: Draw) -> f32 {
        if dims::selected_use(d.dimension).is_some() {
            self.0.sample_2d(d).x
        } else {
            self.0.sample_1d(d)
        }
    }
    fn sample_2d(&mut self, d: Draw) -> Vec2 {
        self.0.sample_2d(d)
    }
}

impl PixelSampler for PaddedSelection {
    fn for_sample(key: &SampleKey) -> Self {
        PaddedSelection(SobolSampler::for_sample(key))
    }
}

/// The relMSE slope of light sampling (1 + 0) at a point of a Lambert plane under `scene`'s
/// lights, over N = 4 … 1024 with 32 seeds per N, through the sampler type `P`.
fn light_sampling_slope<P: PixelSampler>(scene: &TestScene, exact: f64) -> f64 {
    struct Run<'a, P>(
        &'a TestScene,
        &'a PinholeCamera,
        RenderSettings,
        std::marker::PhantomData<P>,
    );
    impl<P: PixelSampler> WithEstimator for Run<'_, P> {
        type Output = Film;
        fn run<E: DirectEstimator>(self, e: &E) -> Film {
            render_with::<P, _, _>(self.0, self.1, e, &self.2, None, &|_| {})
        }
    }
    let camera =
        PinholeCamera::look_at(Vec3::new(3.0, 1.0, 2.0), Vec3::ZERO, Vec3::Z, 1e-5).unwrap();
    let strategy = Strategy::Multi {
        weight: WeightKind::Balance,
        light_samples: 1,
        bsdf_samples: 0,
    };
    let seeds = 32u64;
    let mut points = Vec::new();
    for m in 2..=10 {
        let spp = 1u32 << m;
        let mut rel_mse = 0.0;
        for seed in 0..seeds {
            let settings = RenderSettings {
                width: 1,
                height: 1,
                spp,
                seed: 1000 * m as u64 + seed,
                ..Default::default()
            };
            let film = strategy.dispatch(Run::<P>(scene, &camera, settings, Default::default()));
            let e = lum(film.pixel(0, 0).mean) / exact - 1.0;
            rel_mse += e * e / seeds as f64;
        }
        points.push(((spp as f64).ln(), rel_mse.max(1e-300).ln()));
    }
    slope(&points)
}

#[test]
fn convergence_rate_quad_light_of_two_triangles() {
    // The same quad light as two triangles (area sampling, each chosen with probability ½):
    // the light selection and the point on the chosen triangle are one Owen-scrambled 3-D point
    // (at the first shading point, Sobol dimensions 2, 3, 5 of the camera's point: every block
    // of 2ᵐ a (t, m, 3)-net with t ≤ 3 for m ≤ 10; past it the (1, 3)-sequence of dimensions
    // 0, 1, 2), so the points that choose a triangle are a net on it and the estimate converges
    // faster than N⁻¹. Padding the selection as a use of its own pairs it randomly with the
    // point (a Latin hypercube): N⁻¹. Lambert's polygon formula is exact.
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(0.5)).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
    let (corner, e1, e2) = (
        Vec3::new(-0.4, -0.7, 1.5),
        Vec3::new(0.0, 1.2, 0.0),
        Vec3::new(1.0, 0.0, 0.3),
    );
    scene.add_quad_light(corner, e1, e2, Vec3::splat(2.0), TriangleSampling::Area);
    let scene = scene.finish();
    let verts = [corner, corner + e1, corner + e1 + e2, corner + e2];
    let mut sum = 0.0;
    for i in 0..4 {
        let a = verts[i].as_dvec3().normalize();
        let b = verts[(i + 1) % 4].as_dvec3().normalize();
        sum += a.dot(b).clamp(-1.0, 1.0).acos() * glam::DVec3::Z.dot(a.cross(b).normalize());
    }
    let exact = 0.5 / std::f64::consts::PI * (0.5 * 2.0 * sum).abs();
    let sobol = light_sampling_slope::<SobolSampler>(&scene, exact);
    let padded = light_sampling_slope::<PaddedSelection>(&scene, exact);
    println!("two-triangle quad: relMSE slope sobol {sobol:.2}, padded selection {padded:.2}");
    assert!(
        sobol < -1.5,
        "Sobol on two triangles converges no faster than N^-1.5: slope {sobol:.2}"
    );
    assert!(
        padded > -1.25,
        "the padded twin converges faster than N^-1.25: slope {padded:.2}"
    );
}
