//! Optimal MIS (Kondapaneni et al. 2019): unbiased for any α against closed forms, including
//! occluded light samples and delta lights; negative twins that the same tests reject (an
//! estimator that takes the occluded samples' densities in the direction domain, and one that
//! adds Σα once but drops the samples of value 0); and a 1-D two-technique integrand where the
//! optimal estimator's variance is known in closed form (zero when f is a combination of the
//! densities) and never above balance's.

mod common;

use common::{TestScene, lum};
use glam::{DVec3, Vec3};
use veach_bsdf::{Lambert, Ward};
use veach_integrator::{
    AlphaMap, DirectEstimate, DirectEstimator, DirectLighting, DirectScene, LIGHT_GROUPS,
    MisMoments, MisWeight, OptimalWeight, PerTechnique, PinholeCamera, RenderSettings,
    ShadingContext, Strategy, Technique, WeightKind, bsdf_technique_sample, light_technique_sample,
    render_optimal, render_strategy, render_with, solve_alpha,
};
use veach_lights::{ConstantEnvironment, LightPdf, PointLight, TriangleSampling};
use veach_sampling::stats::{z_threshold, z_two_sided};
use veach_sampling::{IndependentSampler, PdfSolidAngle, Sampler, SamplerKind};

const RHO: f32 = 0.5;
/// Every z-test of this file, for the Šidák correction.
const COMPARISONS: usize = 40;
const SPP: u32 = 40_000;

fn plane_scene() -> TestScene {
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Lambert::new(Vec3::splat(RHO)).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
    scene
}

/// E at the origin (normal +z) from a uniformly emitting polygon (Lambert's formula; Arvo
/// 1995).
fn polygon_irradiance(vertices: &[Vec3], le: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..vertices.len() {
        let a = vertices[i].as_dvec3().normalize();
        let b = vertices[(i + 1) % vertices.len()].as_dvec3().normalize();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * DVec3::Z.dot(a.cross(b).normalize());
    }
    (0.5 * le * sum).abs()
}

fn square(half: f32, z: f32) -> [Vec3; 4] {
    [
        Vec3::new(-half, -half, z),
        Vec3::new(-half, half, z),
        Vec3::new(half, half, z),
        Vec3::new(half, -half, z),
    ]
}

/// A one-sided square light (half-size 0.5, at z = 2, facing down) over the diffuse plane,
/// partly hidden from the origin by a black square (half-size 0.1) at z = 1, whose shadow on
/// the light's plane is the square of half-size 0.2. Radiance at the origin:
/// ρ/π (E(light) − E(shadow)).
fn occluded_quad_scene() -> (TestScene, f64) {
    let le = 2.0f32;
    let mut scene = plane_scene();
    scene.add_quad_light(
        Vec3::new(-0.5, -0.5, 2.0),
        Vec3::Y,
        Vec3::X,
        Vec3::splat(le),
        TriangleSampling::Area,
    );
    scene.add_rect(Vec3::new(0.0, 0.0, 1.0), Vec3::X * 0.1, Vec3::Y * 0.1, 0);
    let scene = scene.finish();
    let e = polygon_irradiance(&square(0.5, 2.0), le as f64)
        - polygon_irradiance(&square(0.2, 2.0), le as f64);
    (scene, RHO as f64 / std::f64::consts::PI * e)
}

/// A point light beside a sphere light (the light technique's selection pmf < 1, and the
/// point light's samples are atoms that the BSDF technique cannot draw).
fn point_and_sphere_scene() -> (TestScene, f64) {
    let mut scene = plane_scene();
    let (pos, intensity) = (Vec3::new(1.0, 0.5, 2.0), 5.0f32);
    scene.add_light(PointLight::new(pos, Vec3::splat(intensity), None).into());
    let (r, h, le) = (0.5f32, 2.0f32, 3.0f32);
    scene.add_sphere_light(Vec3::new(0.0, 0.0, h), r, Vec3::splat(le));
    let scene = scene.finish();
    let d = pos.as_dvec3().length();
    let point = RHO as f64 / std::f64::consts::PI * intensity as f64 * (pos.z as f64 / d) / (d * d);
    let sphere = (RHO * le * (r * r) / (h * h)) as f64;
    (scene, point + sphere)
}

/// Seven lights, more than [`LIGHT_GROUPS`]: a quad facing the origin (lights 0, 1), a quad
/// facing away from it (lights 2, 3: under power selection the light technique chooses them
/// and `sample_li` draws nothing, the atoms of groups 2 and 3), a sphere light (4), a point
/// light (5, a delta light in the last group) and a second sphere light (6). Light selection by
/// `selection` (power, or the light BVH, whose pmf depends on the point and gives the back of
/// the second quad probability 0). Radiance at the origin: ρ/π Σ E.
fn seven_lights_scene(bvh: bool) -> (TestScene, f64) {
    let mut scene = plane_scene();
    let pi = std::f64::consts::PI;
    let le_a = 2.0f32;
    scene.add_quad_light(
        Vec3::new(-0.5, -0.5, 2.0),
        Vec3::Y,
        Vec3::X,
        Vec3::splat(le_a),
        TriangleSampling::SolidAngle,
    );
    let mut e = polygon_irradiance(&square(0.5, 2.0), le_a as f64);
    // Facing up (+z), above the origin's horizon: the origin sees only its back.
    scene.add_quad_light(
        Vec3::new(1.5, -0.5, 1.5),
        Vec3::X,
        Vec3::Y,
        Vec3::splat(3.0),
        TriangleSampling::Area,
    );
    // A sphere entirely above the horizon: E = π L (r/d)² cos θ.
    let sphere = |scene: &mut TestScene, c: Vec3, r: f32, le: f32| {
        scene.add_sphere_light(c, r, Vec3::splat(le));
        let d = c.as_dvec3().length();
        pi * le as f64 * (r as f64 / d).powi(2) * (c.z as f64 / d)
    };
    e += sphere(&mut scene, Vec3::new(1.5, -1.0, 2.5), 0.3, 4.0);
    let (pos, intensity) = (Vec3::new(-1.0, 1.0, 1.5), 3.0f32);
    scene.add_light(PointLight::new(pos, Vec3::splat(intensity), None).into());
    let d = pos.as_dvec3().length();
    e += intensity as f64 * (pos.z as f64 / d) / (d * d);
    e += sphere(&mut scene, Vec3::new(-1.5, -1.0, 1.0), 0.2, 6.0);
    let mut scene = scene.finish();
    if bvh {
        scene.sampler = veach_lights::LightSampler::bvh(&scene.lights).unwrap();
    }
    (scene, RHO as f64 / pi * e)
}

/// Four sphere lights over the origin and, toward −y, a bright pair of small one-sided
/// triangles that face away from the origin (their normals 100° from the direction toward it,
/// 90° apart around it) but whose union cone does not. Under the light BVH the pair's node has
/// importance > 0 at the origin and both its children 0: a draw that reaches it chooses no
/// light, an atom of the pair's cluster (checked in the test), which a control variate that
/// put it in the last group would get wrong. The pair lights nothing: ρ/π Σ E of the spheres.
fn dead_end_scene() -> (TestScene, f64) {
    let mut scene = plane_scene();
    let pi = std::f64::consts::PI;
    let mut e = 0.0;
    for (x, y) in [(-1.5, 0.5), (1.5, 0.5), (-1.5, 2.5), (1.5, 2.5)] {
        let (c, r, le) = (Vec3::new(x, y, 2.0), 0.2f32, 20.0f32);
        scene.add_sphere_light(c, r, Vec3::splat(le));
        let d = c.as_dvec3().length();
        e += pi * le as f64 * (r as f64 / d).powi(2) * (c.z as f64 / d);
    }
    let at = Vec3::new(0.0, -2.0, 1.5);
    let toward_origin = -at.normalize();
    let (a, b) = toward_origin.any_orthonormal_pair();
    let (s, c) = 100f32.to_radians().sin_cos();
    for (k, (sa, ca)) in [(0.0f32, 1.0f32), (1.0, 0.0)].into_iter().enumerate() {
        let n = c * toward_origin + s * (ca * a + sa * b);
        let (t, u) = n.any_orthonormal_pair();
        let v0 = at + Vec3::X * (0.3 * k as f32);
        // (v₁ − v₀) × (v₂ − v₀) = 0.01 t × u = 0.01 n.
        let v = [v0, v0 + 0.1 * t, v0 + 0.1 * u];
        scene.add_triangle_light(v, Vec3::splat(1800.0), TriangleSampling::SolidAngle);
    }
    let mut scene = scene.finish();
    scene.sampler = veach_lights::LightSampler::bvh(&scene.lights).unwrap();
    (scene, RHO as f64 / pi * e)
}

/// Four sphere lights over the plane under a constant sky, with the light BVH: the sky is a
/// light at infinity, chosen beside the tree and in no cluster (the last group). Radiance at
/// the origin: ρ/π (Σ L Ω⊥ + L_sky (π − Σ Ω⊥)), with Ω⊥ = π (r/d)² cos θ the projected solid
/// angle of a sphere entirely above the horizon.
fn sky_and_spheres_scene() -> (TestScene, f64) {
    let mut scene = plane_scene();
    let pi = std::f64::consts::PI;
    let sky = 0.3f32;
    let (mut e, mut blocked) = (0.0, 0.0);
    for (c, r, le) in [
        (Vec3::new(-1.0, 0.5, 2.0), 0.3f32, 5.0f32),
        (Vec3::new(1.5, -1.0, 1.5), 0.2, 8.0),
        (Vec3::new(0.5, 1.5, 2.5), 0.4, 3.0),
        (Vec3::new(-1.5, -1.5, 1.0), 0.25, 6.0),
    ] {
        scene.add_sphere_light(c, r, Vec3::splat(le));
        let d = c.as_dvec3().length();
        let projected = pi * (r as f64 / d).powi(2) * (c.z as f64 / d);
        e += le as f64 * projected;
        blocked += projected;
    }
    scene.add_light(ConstantEnvironment::new(Vec3::splat(sky), 50.0).into());
    e += sky as f64 * (pi - blocked);
    let mut scene = scene.finish();
    scene.sampler = veach_lights::LightSampler::bvh(&scene.lights).unwrap();
    (scene, RHO as f64 / pi * e)
}

/// The dead-end scene's lights over a glossy Ward plane, with the BSDF-aware light BVH: the
/// selection pmfs and the group masses depend on the receiver's lobe. No closed form: the
/// reference is balance 1 + 1 with the same selection (tested against power selection in
/// `light_bvh.rs`), 4× the samples, another seed.
fn glossy_bvh_bsdf_scene() -> (TestScene, (f64, f64)) {
    let (dead_end, _) = dead_end_scene();
    let mut scene = TestScene::new(vec![
        Lambert::new(Vec3::ZERO).into(),
        Ward::new(Vec3::splat(0.2), Vec3::splat(0.3), 0.05, 0.05).into(),
    ]);
    scene.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
    scene.shapes.extend(dead_end.shapes.iter().skip(1).cloned());
    scene.lights = dead_end.lights.clone();
    scene.sampler = veach_lights::LightSampler::bvh_bsdf(&scene.lights).unwrap();
    let reference = render_strategy(
        &scene,
        &camera(GLOSSY_EYE),
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 1,
            bsdf_samples: 1,
        },
        &settings(999, 4 * SPP),
        None,
        &|_| {},
    );
    (scene, stats(&reference))
}

/// Where the glossy scene is seen from: near the mirror direction of the spheres.
const GLOSSY_EYE: Vec3 = Vec3::new(-2.0, -3.0, 2.5);

fn camera(eye: Vec3) -> PinholeCamera {
    PinholeCamera::look_at(eye, Vec3::ZERO, Vec3::Z, 1e-5).unwrap()
}

fn settings(seed: u64, spp: u32) -> RenderSettings {
    RenderSettings {
        sampler: SamplerKind::Independent,
        width: 1,
        height: 1,
        spp,
        seed,
        ..Default::default()
    }
}

const ESTIMATOR: DirectLighting<OptimalWeight> = DirectLighting {
    weight: OptimalWeight::two_techniques(Vec3::ZERO, Vec3::ZERO),
    light_samples: 2,
    bsdf_samples: 1,
};

/// A fixed α, far from the optimum, in units of the exact value: any α must be unbiased, and
/// a large one makes a wrong density show. With one light group (the two-technique form)
/// or with [`LIGHT_GROUPS`], each group's α different, so that a wrong group mass shows.
fn fixed_alpha(exact: f64, groups: u32) -> AlphaMap {
    let x = exact as f32;
    let mut w = OptimalWeight::two_techniques(Vec3::splat(-2.0 * x), Vec3::splat(3.0 * x));
    if groups > 1 {
        w.light_groups = groups;
        w.light = [-2.0, 4.0, -3.0, 5.0].map(|a| Vec3::splat(a * x));
    }
    AlphaMap {
        width: 1,
        weights: vec![w],
    }
}

/// (mean, standard error) of the luminance of the single pixel.
fn stats(film: &veach_integrator::Film) -> (f64, f64) {
    let p = film.pixel(0, 0);
    assert_eq!(p.nonfinite, 0);
    (lum(p.mean), lum(p.variance_of_mean()).sqrt())
}

fn deviation(name: &str, (mean, se): (f64, f64), exact: f64) -> f64 {
    deviation_from(name, (mean, se), (exact, 0.0))
}

/// The deviation of an estimate from a reference `(value, its standard error)`: 0 for a
/// closed form, an independent estimator's own for a reference render.
fn deviation_from(name: &str, (mean, se): (f64, f64), (exact, exact_se): (f64, f64)) -> f64 {
    let se = se.hypot(exact_se);
    let dev = z_two_sided(mean - exact, se, 1e-5 * exact);
    println!("{name}: {mean:.6} ± {se:.6} vs {exact:.6} ({dev:.2} s.e.)");
    dev
}

fn check_unbiased(name: &str, scene: &TestScene, eye: Vec3, exact: f64, seed: u64) {
    check_unbiased_against(name, scene, eye, (exact, 0.0), seed);
}

/// [`check_unbiased`] against a reference `(value, standard error)`.
fn check_unbiased_against(
    name: &str,
    scene: &TestScene,
    eye: Vec3,
    (exact, exact_se): (f64, f64),
    seed: u64,
) {
    let z = z_threshold(0.01, COMPARISONS);
    let cam = camera(eye);
    // The standard error of a cross-fitted render comes from the spread of its α = 0 samples
    // (the film's variance layer): larger than the optimal estimate's where α helps, so the
    // test is conservative there, and smaller where a poor α hurts, where it fails sooner.
    let cross_fitted = render_strategy(
        scene,
        &cam,
        Strategy::Optimal {
            light_samples: 1,
            bsdf_samples: 1,
        },
        &settings(seed, SPP),
        None,
        &|_| {},
    );
    let dev = deviation_from(
        &format!("{name} / optimal, cross-fitted α"),
        stats(&cross_fitted),
        (exact, exact_se),
    );
    assert!(
        dev < z,
        "{name}: cross-fitted optimal MIS is biased ({dev:.2} s.e.)"
    );
    for groups in 1..=LIGHT_GROUPS as u32 {
        let alpha = fixed_alpha(exact, groups);
        let estimator = DirectLighting {
            weight: OptimalWeight::with_light_groups(groups),
            ..ESTIMATOR
        };
        let fixed = render_optimal(
            scene,
            &cam,
            &estimator,
            &settings(seed + groups as u64, SPP),
            Some(&alpha),
            None,
            &|_| {},
        );
        let dev = deviation_from(
            &format!("{name} / optimal, fixed α, {groups} light groups"),
            stats(&fixed),
            (exact, exact_se),
        );
        assert!(
            dev < z,
            "{name}: optimal MIS with a fixed α over {groups} light groups is biased ({dev:.2} s.e.)"
        );
    }
}

#[test]
fn optimal_mis_is_unbiased_under_an_occluder() {
    let (scene, exact) = occluded_quad_scene();
    check_unbiased("occluded quad", &scene, Vec3::new(3.0, 1.0, 2.0), exact, 11);
}

#[test]
fn optimal_mis_is_unbiased_with_a_delta_light_beside_an_area_light() {
    let (scene, exact) = point_and_sphere_scene();
    check_unbiased(
        "point + sphere",
        &scene,
        Vec3::new(-3.0, 0.0, 3.0),
        exact,
        21,
    );
}

#[test]
fn optimal_mis_is_unbiased_over_light_groups_with_atoms_and_point_dependent_pmfs() {
    for (bvh, seed) in [(false, 41), (true, 51)] {
        let (scene, exact) = seven_lights_scene(bvh);
        let name = if bvh {
            "seven lights, bvh"
        } else {
            "seven lights, power"
        };
        check_unbiased(name, &scene, Vec3::new(2.0, 3.0, 3.0), exact, seed);
    }
}

#[test]
fn optimal_mis_is_unbiased_where_light_bvh_draws_stop_inside_a_cluster() {
    let (scene, exact) = dead_end_scene();
    // The premise: at the origin some draws stop inside a cluster that is not the last group.
    let origin = veach_lights::ShadingPoint {
        p: Vec3::ZERO,
        n: Vec3::Z,
    };
    let mut memo = veach_lights::NodeMemo::default();
    let draws = 1 << 16;
    let stopped = (0..draws)
        .filter(|&i| {
            let u = (i as f32 + 0.5) / draws as f32;
            let group = scene
                .sampler
                .group_of_draw_at_lobe(&origin, None, u, &mut memo);
            scene.sampler.sample_at(&origin, u).is_none()
                && group.is_some_and(|g| (g as usize) < LIGHT_GROUPS - 1)
        })
        .count();
    let fraction = stopped as f64 / draws as f64;
    assert!(
        fraction > 0.05,
        "only {fraction} of the draws stop inside a cluster"
    );
    println!("dead end: {fraction:.3} of the light draws stop inside a cluster");
    check_unbiased("dead end", &scene, Vec3::new(2.0, 3.0, 3.0), exact, 61);
}

#[test]
fn optimal_mis_is_unbiased_beside_a_light_at_infinity_under_the_light_bvh() {
    let (scene, exact) = sky_and_spheres_scene();
    check_unbiased(
        "sky + spheres, bvh",
        &scene,
        Vec3::new(2.0, 3.0, 3.0),
        exact,
        71,
    );
}

#[test]
fn optimal_mis_agrees_with_balance_under_the_bsdf_aware_light_bvh() {
    let (scene, reference) = glossy_bvh_bsdf_scene();
    check_unbiased_against("glossy, bvh-bsdf", &scene, GLOSSY_EYE, reference, 81);
}

#[test]
fn optimal_mis_is_unbiased_with_one_technique_only() {
    // With n_B = 0 (n_L = 0) the BSDF's (the light groups') α has no samples (no constant term)
    // to carry it: the basis function must drop out, or F is biased by −α ∫ p over the other
    // technique's support. A fixed α far from the optimum makes that show.
    let z = z_threshold(0.01, COMPARISONS);
    let (scene, exact) = occluded_quad_scene();
    let cam = camera(Vec3::new(3.0, 1.0, 2.0));
    for (k, (light_samples, bsdf_samples)) in [(1, 0), (0, 1)].into_iter().enumerate() {
        let estimator = DirectLighting {
            weight: OptimalWeight::with_light_groups(LIGHT_GROUPS as u32),
            light_samples,
            bsdf_samples,
        };
        let film = render_optimal(
            &scene,
            &cam,
            &estimator,
            &settings(61 + k as u64, SPP),
            Some(&fixed_alpha(exact, LIGHT_GROUPS as u32)),
            None,
            &|_| {},
        );
        let dev = deviation(
            &format!("occluded quad / optimal {light_samples}+{bsdf_samples}, fixed α"),
            stats(&film),
            exact,
        );
        assert!(
            dev < z,
            "optimal MIS {light_samples}+{bsdf_samples} is biased ({dev:.2} s.e.)"
        );
    }
}

/// Negative twin 1: optimal weights with the light samples' densities in the direction domain
/// (p_B of an occluded light sample taken as the BSDF's density of its direction, as the
/// weights of Veach's family may): the Σₖ αₖ pₖ term no longer integrates to Σ α.
#[derive(Clone, Copy)]
struct DirectionDomain(OptimalWeight);

impl DirectEstimator for DirectionDomain {
    fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        let n = PerTechnique::new(1.0, 1.0);
        if !sc.sees_viewer() {
            return out;
        }
        if let Some(s) = light_technique_sample(scene, sc, sampler, 0, 1) {
            out.radiance += self
                .0
                .contribution(Technique::Light, s.value, &s.densities, &n);
        }
        if let Some(s) = bsdf_technique_sample(scene, sc, sampler, 0, 1) {
            out.radiance += self
                .0
                .contribution(Technique::Bsdf, s.value, &s.densities, &n);
        }
        out
    }
}

/// Negative twin 2: Σ α added once per estimate, the residual summed only over samples with
/// f ≠ 0 (the others dropped as if they were `None`): biased by Σₖ αₖ (1 − ∫ₖₑₚₜ pₖ).
#[derive(Clone, Copy)]
struct DropsZeroSamples(OptimalWeight);

impl DirectEstimator for DropsZeroSamples {
    fn estimate<S: DirectScene, R: Sampler>(
        &self,
        scene: &S,
        sc: &ShadingContext,
        sampler: &mut R,
    ) -> DirectEstimate {
        let mut out = DirectEstimate::default();
        if !sc.sees_viewer() {
            return out;
        }
        let a = self.0;
        out.radiance = a.light[0] + a.bsdf;
        let residual = |t: Technique, value: Vec3, p_l: f32, p_b: f32| {
            let s = p_l + p_b;
            let own = if t == Technique::Light { p_l } else { p_b };
            value * (own / s) - a.light[0] * (p_l / s) - a.bsdf * (p_b / s)
        };
        if let Some(s) = light_technique_sample(scene, sc, sampler, 0, 1) {
            if s.value != Vec3::ZERO {
                let d = s.shared_domain_densities();
                let LightPdf::SolidAngle(p_l) = d.light else {
                    unreachable!("no delta light in this scene")
                };
                out.radiance += residual(Technique::Light, s.value, p_l.value(), d.bsdf.value());
            }
        }
        if let Some(s) = bsdf_technique_sample(scene, sc, sampler, 0, 1) {
            if s.value != Vec3::ZERO {
                let LightPdf::SolidAngle(p_l) = s.densities.light else {
                    unreachable!()
                };
                out.radiance += residual(
                    Technique::Bsdf,
                    s.value,
                    p_l.value(),
                    s.densities.bsdf.value(),
                );
            }
        }
        out
    }
}

/// The single pixel rendered by a hand-written estimator (the twins), independent samples.
fn twin_render<E: DirectEstimator>(
    scene: &TestScene,
    cam: &PinholeCamera,
    e: &E,
    seed: u64,
) -> veach_integrator::Film {
    render_with::<IndependentSampler, _, _>(scene, cam, e, &settings(seed, SPP), None, &|_| {})
}

#[test]
fn the_unbiasedness_test_rejects_wrong_domains_and_dropped_samples() {
    let z = z_threshold(0.01, COMPARISONS);
    let (scene, exact) = occluded_quad_scene();
    let cam = camera(Vec3::new(3.0, 1.0, 2.0));
    let alpha = fixed_alpha(exact, 1).weights[0];
    let twin = twin_render(&scene, &cam, &DirectionDomain(alpha), 31);
    let dev = deviation("direction-domain densities (twin)", stats(&twin), exact);
    assert!(
        dev > z,
        "the test cannot see direction-domain densities ({dev:.2} s.e.)"
    );
    let twin = twin_render(&scene, &cam, &DropsZeroSamples(alpha), 32);
    let dev = deviation("zero samples dropped (twin)", stats(&twin), exact);
    assert!(
        dev > z,
        "the test cannot see dropped samples ({dev:.2} s.e.)"
    );
    // The twins' α = 0 members are balance, and unbiased: the failures above are the α terms'.
    let twin = twin_render(
        &scene,
        &cam,
        &DropsZeroSamples(OptimalWeight::default()),
        33,
    );
    let dev = deviation("zero samples dropped, α = 0", stats(&twin), exact);
    assert!(
        dev < z,
        "balance through the twin is biased ({dev:.2} s.e.)"
    );
}

#[test]
fn cross_fitted_optimal_renders_do_not_depend_on_pass_size_or_threads() {
    let (scene, _) = occluded_quad_scene();
    let cam = PinholeCamera::look_at(Vec3::new(3.0, 1.0, 2.0), Vec3::ZERO, Vec3::Z, 0.6).unwrap();
    let strategy = Strategy::Optimal {
        light_samples: 2,
        bsdf_samples: 1,
    };
    let base = RenderSettings {
        width: 24,
        height: 16,
        // The other three folds hold 36 ≥ OPTIMAL_MIN_SAMPLES samples: α is fitted.
        spp: 48,
        seed: 5,
        pass_spp: 24,
        ..Default::default()
    };
    let a = render_strategy(&scene, &cam, strategy, &base, None, &|_| {});
    let small = RenderSettings {
        pass_spp: 5,
        ..base
    };
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| render_strategy(&scene, &cam, strategy, &small, None, &|_| {}));
    assert_eq!(a.mean(), b.mean());
    // The replays of a pixel's samples (each with the α cross-fitted from the other folds) sum
    // to the pixel as rendered.
    let replayed: Vec3 = (0..base.spp)
        .map(|s| {
            let r = veach_integrator::replay_strategy(&scene, &cam, strategy, &base, (7, 9, s));
            r.emitted + r.direct.radiance + r.splatted
        })
        .sum();
    let rendered = a.pixel(7, 9).mean * base.spp as f32;
    assert!(
        (rendered - replayed).abs().max_element() < 1e-4 * (1.0 + replayed.abs().max_element()),
        "replays {replayed} vs rendered {rendered}"
    );
    // The cross-fitted α is not α = 0: the render differs from balance's.
    let balance = render_strategy(
        &scene,
        &cam,
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 2,
            bsdf_samples: 1,
        },
        &base,
        None,
        &|_| {},
    );
    assert_ne!(balance.pixel(7, 9).mean, a.pixel(7, 9).mean);
}

/// The 1-D integrand: techniques p₁(x) = 1 and p₂(x) = 2x on [0, 1], one sample each. A and b
/// by the midpoint rule (n cells), then the exact variance of one estimate
/// `V = Var_{X~p₁} c₁(X) + Var_{Y~p₂} c₂(Y)` with `c₁ = (f − α·p)/(p₁ + p₂)` (α₁ is the
/// constant term) and `c₂ = α₂ + (f − α·p)/(p₁ + p₂)`.
fn one_d(f: impl Fn(f64) -> f64, alpha: Option<(f64, f64)>) -> (f64, f64, (f64, f64)) {
    let cells = 20_000;
    let n = PerTechnique::new(1.0f32, 1.0);
    let dens = |x: f64| Densities1D(1.0, 2.0 * x);
    // A and b through MisMoments, exactly as the renderer accumulates them (weighting each
    // cell by its probability under the mixture, so that Σ over cells is the integral).
    let mut m = MisMoments::default();
    for k in 0..cells {
        let x = (k as f64 + 0.5) / cells as f64;
        let Densities1D(p1, p2) = dens(x);
        let mix = p1 + p2;
        let d = to_densities(p1, p2);
        // One "sample" at x from the mixture, in the balance estimator of ∫h: h(x)/mix · mix dx.
        let mut cell = MisMoments::default();
        cell.add_sample(
            Technique::Light,
            Some(0),
            Vec3::splat((f(x) / p1) as f32),
            &d,
            &n,
            1,
        );
        let scale = mix / cells as f64;
        m.a_group[0] += cell.a_group[0] * scale;
        m.a_group_bsdf[0] += cell.a_group_bsdf[0] * scale;
        m.a_bsdf += cell.a_bsdf * scale;
        for (b, c) in m.b.iter_mut().zip(&cell.b) {
            *b += *c * scale;
        }
    }
    let w = match alpha {
        Some((a1, a2)) => {
            OptimalWeight::two_techniques(Vec3::splat(a1 as f32), Vec3::splat(a2 as f32))
        }
        None => solve_alpha(&m, 1),
    };
    let (mut e1, mut e1s, mut e2, mut e2s) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..cells {
        let x = (k as f64 + 0.5) / cells as f64;
        let Densities1D(p1, p2) = dens(x);
        let d = to_densities(p1, p2);
        let c1 = w
            .contribution(Technique::Light, Vec3::splat((f(x) / p1) as f32), &d, &n)
            .x as f64;
        let c2 = if p2 > 0.0 {
            w.contribution(Technique::Bsdf, Vec3::splat((f(x) / p2) as f32), &d, &n)
                .x as f64
        } else {
            0.0
        };
        let dx = 1.0 / cells as f64;
        e1 += c1 * p1 * dx;
        e1s += c1 * c1 * p1 * dx;
        e2 += c2 * p2 * dx;
        e2s += c2 * c2 * p2 * dx;
    }
    // The light group's α is not carried by its samples: Σ_G α_G P_G, one group of mass 1.
    let constant = w.constant_term(&[1.0, 0.0, 0.0, 0.0], &n).x as f64;
    (
        e1 + e2 + constant,
        (e1s - e1 * e1) + (e2s - e2 * e2),
        (w.light[0].x as f64, w.bsdf.x as f64),
    )
}

struct Densities1D(f64, f64);

fn to_densities(p1: f64, p2: f64) -> veach_integrator::Densities {
    veach_integrator::Densities {
        light: LightPdf::SolidAngle(PdfSolidAngle(p1 as f32)),
        bsdf: PdfSolidAngle(p2 as f32),
    }
}

#[test]
fn optimal_variance_on_a_one_dimensional_integrand_is_known_and_below_balance() {
    // f = 0.3 p₁ + 0.7 p₂: α = (0.3, 0.7) and zero variance; balance's is not zero.
    let f = |x: f64| 0.3 + 1.4 * x;
    let (mean, var, (a1, a2)) = one_d(f, None);
    let (bal_mean, bal_var, _) = one_d(f, Some((0.0, 0.0)));
    println!(
        "linear: optimal mean {mean} var {var:e} α ({a1}, {a2}); balance mean {bal_mean} var {bal_var:e}"
    );
    assert!((mean - 1.0).abs() < 1e-4 && (bal_mean - 1.0).abs() < 1e-4);
    assert!(
        (a1 - 0.3).abs() < 1e-3 && (a2 - 0.7).abs() < 1e-3,
        "α ({a1}, {a2})"
    );
    assert!(var.abs() < 1e-8, "{var}");
    assert!(bal_var > 1e-3, "{bal_var}");
    // f = x³ (no combination of 1 and 2x): optimal below balance, and below any other α.
    let f = |x: f64| x * x * x;
    let (mean, var, (a1, a2)) = one_d(f, None);
    let (_, bal_var, _) = one_d(f, Some((0.0, 0.0)));
    println!("cubic: optimal var {var:e} α ({a1}, {a2}); balance var {bal_var:e}");
    assert!((mean - 0.25).abs() < 1e-4);
    assert!(var < bal_var, "{var} vs {bal_var}");
    for (d1, d2) in [(0.02, 0.0), (-0.02, 0.0), (0.0, 0.02), (0.0, -0.02)] {
        let (_, v, _) = one_d(f, Some((a1 + d1, a2 + d2)));
        assert!(v > var, "α moved by ({d1}, {d2}): {v} ≤ {var}");
    }
}

#[test]
fn moments_of_a_pixel_give_the_alpha_of_its_integrand() {
    // Under a uniform sky over a Lambert plane f = L ρ cos/π = L ρ p_B: the optimal α is
    // (0, Lρ) and every estimate is exact, whatever the light technique draws.
    let le = 0.8f32;
    let mut scene = plane_scene();
    scene.add_light(veach_lights::ConstantEnvironment::new(Vec3::splat(le), 200.0).into());
    let scene = scene.finish();
    let cam = camera(Vec3::new(2.0, 0.5, 3.0));
    let s = settings(3, 256);
    let alpha = veach_integrator::estimate_alpha(&scene, &cam, &ESTIMATOR, &s);
    let a = alpha.weights[0];
    println!("α_L {} α_B {}", a.light[0], a.bsdf);
    assert!(a.light[0].abs().max_element() < 1e-3, "{}", a.light[0]);
    assert!(
        (a.bsdf - Vec3::splat(le * RHO)).abs().max_element() < 1e-3,
        "{}",
        a.bsdf
    );
    let film = render_optimal(
        &scene,
        &cam,
        &ESTIMATOR,
        &settings(4, 64),
        Some(&alpha),
        None,
        &|_| {},
    );
    let p = film.pixel(0, 0);
    let exact = (le * RHO) as f64;
    assert!(
        (lum(p.mean) - exact).abs() < 1e-4 * exact,
        "{}",
        lum(p.mean)
    );
    assert!(lum(p.variance()) < 1e-8, "variance {}", lum(p.variance()));
    let balance = render_strategy(
        &scene,
        &cam,
        Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples: 1,
            bsdf_samples: 1,
        },
        &settings(4, 64),
        None,
        &|_| {},
    );
    assert!(lum(balance.pixel(0, 0).variance()) > 1e-4);
}
