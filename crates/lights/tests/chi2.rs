//! χ² goodness-of-fit of the directions `sample_li` draws against the density `pdf_li` reports
//! (found as an integrator finds it: intersect the ray with the light, then ask `pdf_li`).
//!
//! Each positive case runs at family-wise significance 0.01, Šidák-corrected over the
//! [`CASES`] cases of this file; the negative cases (deliberately wrong pdfs, a sampler that
//! never returns a sample, one that drops some) must fail at the same per-case significance.
//! The first cases probe the lights from points without a normal (`ShadingPoint::at`); the
//! `chi2_*_with_normal` cases from points on a surface, with the light straddling the surface's
//! horizon, behind it, or (two-sided) seen from its back. Run with `--nocapture` to see every
//! p-value.

mod common;

use common::{angle_between, pdf_of};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use veach_lights::{Light, ShadingPoint, SphereLight, TriangleLight, TriangleSampling};
use veach_sampling::chi2::{Chi2Outcome, SphericalGrid, chi2_test};
use veach_sampling::stats::sidak;

/// Number of positive χ² cases in this file (for the Šidák correction).
const CASES: usize = 22;
const SAMPLES: usize = 1_000_000;

fn significance() -> f64 {
    sidak(0.01, CASES)
}

fn report(name: &str, o: &Chi2Outcome) {
    println!(
        "chi2 {name}: {o} (per-case significance {:.3e})",
        significance()
    );
}

/// Runs the χ² test of `light` at `sp` on `grid`.
fn run(light: &Light, sp: ShadingPoint, grid: &SphericalGrid, seed: u64) -> Chi2Outcome {
    chi2_test(
        grid,
        SAMPLES,
        seed,
        |r| light.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        |w| pdf_of(light, &sp, w),
    )
}

fn check(name: &str, light: &Light, sp: ShadingPoint, grid: &SphericalGrid, seed: u64) {
    let t0 = std::time::Instant::now();
    let o = run(light, sp, grid, seed);
    report(name, &o);
    println!("  ({:.2} s)", t0.elapsed().as_secs_f64());
    assert!(o.passes(significance()), "{name}: {o}");
}

/// The cap about the direction from `p` to the triangle's centroid that holds the whole
/// triangle, with a 5% margin. The cells are fine (20 × 40) so that the thin slivers a
/// triangle's corners cut from some cells, which the harness's quadrature can miss entirely,
/// hold fewer samples than its tolerance for samples in cells of zero expected count.
fn triangle_grid(p: Vec3, v: &[Vec3; 3]) -> SphericalGrid {
    triangle_grid_res(p, v, 20, 40)
}

fn triangle_grid_res(p: Vec3, v: &[Vec3; 3], theta_res: usize, phi_res: usize) -> SphericalGrid {
    let c = (v[0] + v[1] + v[2]) / 3.0;
    let axis = (c - p).as_dvec3().normalize();
    let theta = v
        .iter()
        .map(|x| angle_between(axis, (*x - p).as_dvec3()))
        .fold(0.0, f64::max);
    SphericalGrid::cap(
        axis.as_vec3(),
        (theta * 1.05 + 1e-6).min(PI),
        theta_res,
        phi_res,
    )
}

fn sphere_grid(p: Vec3, center: Vec3, radius: f32, margin: f64) -> SphericalGrid {
    let d = (center - p).as_dvec3();
    let theta = (radius as f64 / d.length()).asin();
    SphericalGrid::cap(d.normalize().as_vec3(), (theta * margin).min(PI), 12, 24)
}

struct TriangleCase {
    name: &'static str,
    v: [Vec3; 3],
    two_sided: bool,
    sp: Vec3,
    /// The technique `SolidAngle` lights must actually use at `sp` (after the fallback).
    expect_solid_angle_lights_use: TriangleSampling,
}

fn normal_triangle() -> [Vec3; 3] {
    [
        Vec3::new(-1.0, -0.5, 0.0),
        Vec3::new(1.0, -0.7, 0.0),
        Vec3::new(0.2, 1.0, 0.0),
    ]
}

fn large_triangle() -> [Vec3; 3] {
    [
        Vec3::new(-20.0, -15.0, 0.0),
        Vec3::new(25.0, -10.0, 0.0),
        Vec3::new(0.0, 30.0, 0.0),
    ]
}

fn triangle_case(i: usize) -> TriangleCase {
    match i {
        0 => TriangleCase {
            name: "normal",
            v: normal_triangle(),
            two_sided: false,
            sp: Vec3::new(1.5, 0.8, 1.5),
            expect_solid_angle_lights_use: TriangleSampling::SolidAngle,
        },
        1 => TriangleCase {
            name: "large close (Ω ≈ 5.6 sr)",
            v: large_triangle(),
            two_sided: false,
            sp: Vec3::new(0.5, 1.0, 2.0),
            expect_solid_angle_lights_use: TriangleSampling::SolidAngle,
        },
        2 => TriangleCase {
            name: "hemisphere-filling (Ω > 6.22 sr: area fallback)",
            v: large_triangle(),
            two_sided: false,
            sp: Vec3::new(0.5, 1.0, 0.1),
            expect_solid_angle_lights_use: TriangleSampling::Area,
        },
        3 => TriangleCase {
            name: "tiny far (Ω < 3e-4 sr: area fallback)",
            v: [
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(0.01, 0.002, 0.0),
                Vec3::new(0.003, 0.012, 0.0),
            ],
            two_sided: false,
            sp: Vec3::new(1.0, -0.5, 3.5),
            expect_solid_angle_lights_use: TriangleSampling::Area,
        },
        4 => TriangleCase {
            name: "grazing",
            v: normal_triangle(),
            two_sided: false,
            sp: Vec3::new(3.0, 0.2, 0.08),
            expect_solid_angle_lights_use: TriangleSampling::SolidAngle,
        },
        5 => TriangleCase {
            name: "two-sided seen from the back",
            v: normal_triangle(),
            two_sided: true,
            sp: Vec3::new(-0.4, 0.6, -1.2),
            expect_solid_angle_lights_use: TriangleSampling::SolidAngle,
        },
        _ => unreachable!(),
    }
}

fn triangle_chi2(i: usize, sampling: TriangleSampling, seed: u64) {
    triangle_chi2_at(i, sampling, None, seed);
}

/// The χ² case `i` of [`triangle_case`], at a point without a normal or, with `normal`, on a
/// surface of that normal.
fn triangle_chi2_at(i: usize, sampling: TriangleSampling, normal: Option<Vec3>, seed: u64) {
    let c = triangle_case(i);
    let t = TriangleLight::new(c.v, Vec3::splat(2.0), c.two_sided, sampling).unwrap();
    let used = t.technique_at(c.sp);
    let expected_technique = match sampling {
        TriangleSampling::Area => TriangleSampling::Area,
        TriangleSampling::SolidAngle => c.expect_solid_angle_lights_use,
    };
    assert_eq!(
        used,
        expected_technique,
        "{}: Ω = {}",
        c.name,
        t.solid_angle(c.sp)
    );
    let grid = match i {
        // Seen from 0.1 above its plane, the triangle fills almost the whole hemisphere and
        // area sampling's density d³/(A h) is steep toward the horizon: a coarser grid keeps
        // the quadrature affordable (its cells are large against any corner sliver).
        2 => triangle_grid_res(c.sp, &c.v, 12, 24),
        // Seen at grazing incidence, the triangle is a band ~1° thin but ~40° long, whose thin
        // tips run radially across a cap about its centroid, where the harness's quadrature
        // (17 × 17 points per cell) misses them. A cap about the direction into the plane
        // (−n) turns the band's thickness into θ′, resolved by 0.25° rows.
        4 => {
            let n = t.normal();
            let into_plane = if n.dot(c.sp - c.v[0]) > 0.0 { -n } else { n };
            SphericalGrid::cap(into_plane, PI / 2.0, 360, 144)
        }
        _ => triangle_grid(c.sp, &c.v),
    };
    let sp = match normal {
        Some(n) => ShadingPoint {
            p: c.sp,
            n: n.normalize(),
        },
        None => ShadingPoint::at(c.sp),
    };
    let name = format!(
        "triangle {} [{sampling:?} → {used:?}, Ω = {:.3e} sr, n = {}]",
        c.name,
        t.solid_angle(c.sp),
        sp.n
    );
    check(&name, &Light::Triangle(t), sp, &grid, seed);
}

#[test]
fn chi2_triangle_normal() {
    triangle_chi2(0, TriangleSampling::Area, 10);
    triangle_chi2(0, TriangleSampling::SolidAngle, 11);
}

#[test]
fn chi2_triangle_large_close() {
    triangle_chi2(1, TriangleSampling::Area, 12);
    triangle_chi2(1, TriangleSampling::SolidAngle, 13);
}

/// Only the `SolidAngle` light: an `Area` light draws the very same samples here (that is
/// the fallback), and this is by far the most expensive case to integrate.
#[test]
fn chi2_triangle_hemisphere_filling() {
    triangle_chi2(2, TriangleSampling::SolidAngle, 15);
}

#[test]
fn chi2_triangle_tiny_far() {
    triangle_chi2(3, TriangleSampling::Area, 16);
    triangle_chi2(3, TriangleSampling::SolidAngle, 17);
}

#[test]
fn chi2_triangle_grazing() {
    triangle_chi2(4, TriangleSampling::Area, 18);
    triangle_chi2(4, TriangleSampling::SolidAngle, 19);
}

#[test]
fn chi2_triangle_two_sided_back() {
    triangle_chi2(5, TriangleSampling::Area, 20);
    triangle_chi2(5, TriangleSampling::SolidAngle, 21);
}

fn sphere_outside(name: &str, radius: f32, r_over_d: f32, margin: f64, seed: u64) {
    sphere_outside_at(name, radius, r_over_d, margin, |_| Vec3::ZERO, seed);
}

/// The sphere case at a shading point whose normal is `normal(dir)`, `dir` the unit direction
/// from the centre to the shading point (`Vec3::ZERO`: no normal).
fn sphere_outside_at(
    name: &str,
    radius: f32,
    r_over_d: f32,
    margin: f64,
    normal: impl Fn(Vec3) -> Vec3,
    seed: u64,
) {
    let center = Vec3::new(0.2, -0.1, 0.3);
    let dir = Vec3::new(0.3, -0.7, 0.5).normalize();
    let p = center + dir * (radius / r_over_d);
    let s = SphereLight::new(center, radius, Vec3::ONE).unwrap();
    assert!(!s.is_inside(p));
    let grid = sphere_grid(p, center, radius, margin);
    let sp = ShadingPoint {
        p,
        n: normal(dir).normalize_or_zero(),
    };
    check(
        &format!("sphere outside {name} (r/d = {r_over_d}, n = {})", sp.n),
        &Light::Sphere(s),
        sp,
        &grid,
        seed,
    );
}

#[test]
fn chi2_sphere_outside_moderate() {
    sphere_outside("moderate", 1.0, 1.0 / 3.0, 1.1, 30);
}

#[test]
fn chi2_sphere_outside_tiny() {
    sphere_outside("tiny", 5e-3, 1e-3, 1.25, 31);
}

#[test]
fn chi2_sphere_outside_huge() {
    sphere_outside("huge", 1.0, 0.99, 1.05, 32);
}

#[test]
fn chi2_sphere_inside() {
    let center = Vec3::new(0.2, -0.1, 0.3);
    let sp = center + Vec3::new(0.3, -0.2, 0.4);
    let s = SphereLight::new(center, 1.0, Vec3::ONE).unwrap();
    assert!(s.is_inside(sp));
    check(
        "sphere inside (area sampling)",
        &Light::Sphere(s),
        ShadingPoint::at(sp),
        &SphericalGrid::sphere(16),
        33,
    );
}

/// The normal case's shading point on a surface of normal +y: of the triangle's vertices, one
/// lies above the surface's horizon and two below it, so the light straddles the horizon.
#[test]
fn chi2_triangle_straddling_the_horizon_with_normal() {
    let sp = triangle_case(0).sp;
    let above = normal_triangle()
        .iter()
        .filter(|v| (**v - sp).dot(Vec3::Y) > 0.0)
        .count();
    assert_eq!(above, 1);
    triangle_chi2_at(0, TriangleSampling::Area, Some(Vec3::Y), 50);
    triangle_chi2_at(0, TriangleSampling::SolidAngle, Some(Vec3::Y), 51);
}

/// The two-sided triangle seen from its back, from a surface that faces it.
#[test]
fn chi2_two_sided_triangle_back_with_normal() {
    let c = triangle_case(5);
    let toward = (c.v[0] + c.v[1] + c.v[2]) / 3.0 - c.sp;
    triangle_chi2_at(5, TriangleSampling::Area, Some(toward), 52);
    triangle_chi2_at(5, TriangleSampling::SolidAngle, Some(toward), 53);
}

/// The moderate sphere from a surface whose horizon cuts it in half (normal ⟂ the direction to
/// the centre), and from one that faces away from it (the light is entirely below the horizon:
/// the light's technique does not cull by the receiver's normal, the integrator's cosine does).
#[test]
fn chi2_sphere_outside_with_normal() {
    sphere_outside_at(
        "moderate, straddling the horizon",
        1.0,
        1.0 / 3.0,
        1.1,
        |dir| dir.cross(Vec3::Z),
        54,
    );
    sphere_outside_at(
        "moderate, behind the surface",
        1.0,
        1.0 / 3.0,
        1.1,
        |dir| dir,
        55,
    );
}

/// A surface point inside a sphere light.
#[test]
fn chi2_sphere_inside_with_normal() {
    let center = Vec3::new(0.2, -0.1, 0.3);
    let p = center + Vec3::new(0.3, -0.2, 0.4);
    let s = SphereLight::new(center, 1.0, Vec3::ONE).unwrap();
    assert!(s.is_inside(p));
    let sp = ShadingPoint {
        p,
        n: Vec3::new(-0.2, 0.9, 0.4).normalize(),
    };
    check(
        "sphere inside (area sampling), n = (-0.2, 0.9, 0.4)/|.|",
        &Light::Sphere(s),
        sp,
        &SphericalGrid::sphere(16),
        56,
    );
}

/// A one-sided triangle seen from its back, from a surface facing it: `sample_li` never
/// returns a sample and `pdf_li` is 0 everywhere. That is correct, but it is no χ² test: there
/// are no degrees of freedom, and the harness must say so (it used to report p = 1 and pass,
/// so that a light that never returns a sample passed its χ² test).
#[test]
fn negative_one_sided_back_has_nothing_to_test() {
    let v = normal_triangle();
    let t = TriangleLight::new(v, Vec3::ONE, false, TriangleSampling::SolidAngle).unwrap();
    let p = Vec3::new(0.3, 0.1, -1.2);
    assert!(t.normal().dot(p - v[0]) < 0.0, "the point is behind");
    let sp = ShadingPoint { p, n: Vec3::Z };
    let light = Light::Triangle(t);
    let o = run(&light, sp, &triangle_grid(p, &v), 42);
    report(
        "NEGATIVE one-sided triangle from behind (no samples, pdf 0)",
        &o,
    );
    assert_eq!(o.returned, 0, "{o}");
    assert!(
        !o.passes(significance()),
        "nothing was tested, yet it passed: {o}"
    );
}

/// A light "sampler" that never returns a sample, against the light's true pdf: must fail.
#[test]
fn negative_sampler_that_never_samples_fails() {
    let v = normal_triangle();
    let sp = ShadingPoint {
        p: Vec3::new(1.5, 0.8, 1.5),
        n: Vec3::Y,
    };
    let light = Light::Triangle(
        TriangleLight::new(v, Vec3::ONE, false, TriangleSampling::SolidAngle).unwrap(),
    );
    let o = chi2_test(
        &triangle_grid(sp.p, &v),
        SAMPLES,
        43,
        |_| None,
        |w| pdf_of(&light, &sp, w),
    );
    report("NEGATIVE sampler that always returns None", &o);
    assert!(
        !o.passes(significance()),
        "a sampler without samples passed: {o}"
    );
}

/// The light's own samples with a fraction dropped at random (returned as `None`) while the pdf
/// still integrates to 1: must fail. At 5 % both tests see it; at 0.5 % the histogram's shape is
/// unchanged and only the sampled-fraction test can (the χ² statistic moves by 0.5 %² · N = 25
/// against its own spread √(2 dof) ≈ 29).
#[test]
fn negative_sampler_that_drops_samples_fails() {
    let v = normal_triangle();
    let sp = ShadingPoint {
        p: Vec3::new(1.5, 0.8, 1.5),
        n: Vec3::Y,
    };
    let light = Light::Triangle(
        TriangleLight::new(v, Vec3::ONE, false, TriangleSampling::SolidAngle).unwrap(),
    );
    for (drop, seed) in [(0.05f32, 44), (0.005, 45)] {
        let o = chi2_test(
            &triangle_grid(sp.p, &v),
            SAMPLES,
            seed,
            |r| {
                let s = light.sample_li(&sp, r.next_2d())?;
                (r.next_f32() >= drop).then_some(s.wi)
            },
            |w| pdf_of(&light, &sp, w),
        );
        report(
            &format!("NEGATIVE sampler dropping {}% of its samples", drop * 100.0),
            &o,
        );
        assert!(
            !o.passes(significance()),
            "a sampler dropping {drop} passed: {o}"
        );
        assert!(
            o.fraction_p_value < sidak(significance(), 2),
            "the fraction test missed a drop of {drop}: {o}"
        );
    }
}

/// Area sampling tested against the area pdf *without* the `1/|cos θ_y|` factor of the
/// Jacobian: must fail.
#[test]
fn negative_area_pdf_without_cosine_fails() {
    let v = normal_triangle();
    let sp = ShadingPoint::at(Vec3::new(1.5, 0.8, 1.5));
    let t = TriangleLight::new(v, Vec3::ONE, false, TriangleSampling::Area).unwrap();
    let area = t.area() as f64;
    let light = Light::Triangle(t);
    let o = chi2_test(
        &triangle_grid(sp.p, &v),
        SAMPLES,
        40,
        |r| light.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        |w| match common::ray_triangle(sp.p, w, &v) {
            Some(p) => (p - sp.p).as_dvec3().length_squared() / area,
            None => 0.0,
        },
    );
    report("NEGATIVE area pdf without cos θ_y", &o);
    assert!(!o.passes(significance()), "a wrong pdf passed: {o}");
}

/// The tiny sphere's cone tested against the density a naive `1 − cos θmax` evaluated in f32
/// gives (cos θmax = √(1 − 1e-6) rounds to 0.99999952, 5% off): must fail.
#[test]
fn negative_tiny_sphere_with_f32_cancelling_solid_angle_fails() {
    let center = Vec3::new(0.2, -0.1, 0.3);
    let (radius, r_over_d) = (5e-3f32, 1e-3f32);
    let sp = ShadingPoint::at(center + Vec3::X * (radius / r_over_d));
    let light = Light::Sphere(SphereLight::new(center, radius, Vec3::ONE).unwrap());
    let cos_theta_max = (1.0f32 - r_over_d * r_over_d).sqrt();
    let naive_pdf = 1.0 / (2.0 * PI * (1.0 - cos_theta_max) as f64);
    let o = chi2_test(
        &sphere_grid(sp.p, center, radius, 1.25),
        SAMPLES,
        41,
        |r| light.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        |w| {
            if common::ray_sphere(sp.p, w, center, radius).is_some() {
                naive_pdf
            } else {
                0.0
            }
        },
    );
    report("NEGATIVE tiny sphere with f32 1 − cos θmax", &o);
    assert!(!o.passes(significance()), "a wrong pdf passed: {o}");
}

/// The pdf closures used above integrate to the fraction of trials that produce a sample (1
/// for all these cases): a sanity check of the intersection helpers.
#[test]
fn pdf_closures_integrate_to_one() {
    let v = normal_triangle();
    let sp = ShadingPoint::at(Vec3::new(1.5, 0.8, 1.5));
    for sampling in [TriangleSampling::Area, TriangleSampling::SolidAngle] {
        let light = Light::Triangle(TriangleLight::new(v, Vec3::ONE, false, sampling).unwrap());
        let total = veach_sampling::chi2::integrate_sphere(&triangle_grid(sp.p, &v), &|w| {
            pdf_of(&light, &sp, w)
        });
        println!("∫ pdf_li (triangle, {sampling:?}) = {total:.6}");
        assert!((total - 1.0).abs() < 2e-3, "{sampling:?}: {total}");
    }
    let center = Vec3::ZERO;
    let sp = ShadingPoint::at(DVec3::new(0.0, 0.0, 3.0).as_vec3());
    let light = Light::Sphere(SphereLight::new(center, 1.0, Vec3::ONE).unwrap());
    let total =
        veach_sampling::chi2::integrate_sphere(&sphere_grid(sp.p, center, 1.0, 1.1), &|w| {
            pdf_of(&light, &sp, w)
        });
    println!("∫ pdf_li (sphere outside) = {total:.6}");
    assert!((total - 1.0).abs() < 2e-3, "{total}");
}
