//! No NaN or infinity ever leaves a light: degenerate configurations give `None` or 0.

mod common;

use common::sample_is_sane;
use glam::{Vec2, Vec3};
use veach_lights::{
    ConstantEnvironment, DirectionalLight, Light, PointLight, ShadingPoint, SphereLight, SpotLight,
    TriangleLight, TriangleSampling,
};
use veach_sampling::Pcg32;

/// Corner and random values of u.
fn us() -> Vec<Vec2> {
    let one = 1.0 - f32::EPSILON / 2.0;
    let mut v = vec![
        Vec2::ZERO,
        Vec2::new(one, one),
        Vec2::new(0.0, one),
        Vec2::new(one, 0.0),
        Vec2::splat(0.5),
        Vec2::ONE,
    ];
    let mut rng = Pcg32::new(9, 9);
    v.extend((0..64).map(|_| rng.next_2d()));
    v
}

/// Every sample is sane, and pdf_li / le for it are finite and non-negative.
fn assert_sane_everywhere(name: &str, light: &Light, sp: &ShadingPoint) -> usize {
    let mut produced = 0;
    for u in us() {
        if let Some(s) = light.sample_li(sp, u) {
            produced += 1;
            assert!(sample_is_sane(&s), "{name} at {sp:?}, u {u}: {s:?}");
            let pdf = light.pdf_li(sp, s.wi, s.p).value();
            assert!(pdf.is_finite() && pdf >= 0.0, "{name}: pdf_li {pdf}");
            let le = light.le(s.p, s.n, -s.wi);
            assert!(le.is_finite() && le.min_element() >= 0.0, "{name}: le {le}");
        }
        // pdf_li and le for arbitrary (even bogus) arguments are finite too.
        let w = veach_sampling::warp::sample_uniform_sphere(u);
        for p_light in [sp.p + w, sp.p, Vec3::ZERO] {
            let pdf = light.pdf_li(sp, w, p_light).value();
            assert!(
                pdf.is_finite() && pdf >= 0.0,
                "{name}: pdf_li {pdf} at {sp:?}"
            );
            assert!(light.le(p_light, w, w).is_finite());
        }
    }
    produced
}

fn triangles() -> Vec<(String, Light)> {
    let v = [
        Vec3::new(-1.0, -0.5, 0.0),
        Vec3::new(1.0, -0.7, 0.0),
        Vec3::new(0.2, 1.0, 0.0),
    ];
    let mut out = Vec::new();
    for two_sided in [false, true] {
        for sampling in [TriangleSampling::Area, TriangleSampling::SolidAngle] {
            out.push((
                format!("triangle {sampling:?} two-sided {two_sided}"),
                TriangleLight::new(v, Vec3::ONE, two_sided, sampling)
                    .unwrap()
                    .into(),
            ));
        }
    }
    out
}

#[test]
fn shading_point_in_the_triangle_plane_gives_nothing() {
    let in_plane = [
        Vec3::new(0.0, 0.0, 0.0),   // inside
        Vec3::new(0.2, 1.0, 0.0),   // a vertex
        Vec3::new(0.0, -0.6, 0.0),  // on an edge
        Vec3::new(5.0, 3.0, 0.0),   // outside
        Vec3::new(-1e4, 2e4, 0.0),  // far outside
        Vec3::new(0.3, 0.1, 1e-30), // rounding distance above
    ];
    for (name, light) in triangles() {
        for p in in_plane {
            let sp = ShadingPoint { p, n: Vec3::Z };
            for u in us() {
                assert!(light.sample_li(&sp, u).is_none(), "{name} at {p}");
            }
            assert_eq!(light.pdf_li(&sp, Vec3::X, Vec3::ZERO).value(), 0.0);
            assert_sane_everywhere(&name, &light, &sp);
        }
        // Just off the plane: samples, all sane.
        for h in [1e-3f32, 1e-5, -1e-4] {
            let sp = ShadingPoint::at(Vec3::new(0.1, 0.1, h));
            assert_sane_everywhere(&name, &light, &sp);
        }
    }
}

#[test]
fn sphere_surface_centre_and_inside_boundary() {
    let center = Vec3::new(0.3, -0.2, 0.1);
    let r = 0.7f32;
    let light = Light::Sphere(SphereLight::new(center, r, Vec3::ONE).unwrap());
    let mut rng = Pcg32::new(5, 5);
    let mut points = vec![center];
    for _ in 0..200 {
        let d = veach_sampling::warp::sample_uniform_sphere(rng.next_2d());
        for scale in [
            1.0,
            1.0 + 1e-4,
            1.0 + 0.99e-4,
            1.0 + 1.01e-4,
            1.0 + 3e-4,
            1.0 - 1e-7,
            1.0 + 1e-7,
            0.5,
            1e-6,
        ] {
            points.push(center + d * (r * scale));
        }
    }
    for p in points {
        let sp = ShadingPoint { p, n: Vec3::Z };
        let n = assert_sane_everywhere("sphere", &light, &sp);
        assert!(n > 0, "no sample at {p}");
    }
}

fn all_light_kinds(at: Vec3, size: f32) -> Vec<(String, Light)> {
    let mut out = vec![
        (
            "sphere".to_string(),
            SphereLight::new(at, size, Vec3::ONE).map(Light::from),
        ),
        (
            "point".to_string(),
            Some(PointLight::new(at, Vec3::ONE, None).into()),
        ),
        (
            "point with range".to_string(),
            Some(PointLight::new(at, Vec3::ONE, Some(size * 10.0)).into()),
        ),
        (
            "spot".to_string(),
            Some(SpotLight::new(at, -at, Vec3::ONE, 0.1, 0.3, None).into()),
        ),
        (
            "directional".to_string(),
            Some(DirectionalLight::new(-at, Vec3::ONE, size).into()),
        ),
        (
            "environment".to_string(),
            Some(ConstantEnvironment::new(Vec3::ONE, size).into()),
        ),
    ];
    for sampling in [TriangleSampling::Area, TriangleSampling::SolidAngle] {
        let v = [
            at,
            at + Vec3::new(size, 0.0, 0.0),
            at + Vec3::new(0.0, size, 0.0),
        ];
        out.push((
            format!("triangle {sampling:?}"),
            TriangleLight::new(v, Vec3::ONE, true, sampling).map(Light::from),
        ));
    }
    out.into_iter()
        .filter_map(|(n, l)| l.map(|l| (n, l)))
        .collect()
}

#[test]
fn lights_at_huge_and_tiny_distances() {
    for dist in [
        1e-6f32, 1e-3, 1.0, 1e6, 1e15, 1e18, 1e19, 3e19, 1e25, 1e30, 3e38,
    ] {
        for size in [1e-3f32, 1.0, 1e3] {
            let at = Vec3::new(0.6, -0.48, 0.64) * dist;
            for (name, light) in all_light_kinds(at, size) {
                for sp in [Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0)] {
                    assert_sane_everywhere(
                        &format!("{name} at {dist} size {size}"),
                        &light,
                        &ShadingPoint::at(sp),
                    );
                }
            }
        }
    }
}

#[test]
fn non_finite_shading_points_give_nothing() {
    for (name, light) in all_light_kinds(Vec3::new(0.0, 0.0, 2.0), 1.0) {
        for p in [
            Vec3::NAN,
            Vec3::new(0.0, f32::INFINITY, 0.0),
            Vec3::new(f32::NEG_INFINITY, 0.0, 1.0),
        ] {
            let sp = ShadingPoint { p, n: Vec3::NAN };
            for u in us() {
                assert!(light.sample_li(&sp, u).is_none(), "{name} at {p}");
            }
            let pdf = light.pdf_li(&sp, Vec3::Z, Vec3::new(0.0, 0.0, 2.0)).value();
            assert!(pdf.is_finite(), "{name}: {pdf}");
        }
    }
}

/// Random lights and shading points over many orders of magnitude.
#[test]
fn fuzz_random_configurations() {
    let mut rng = Pcg32::new(77, 78);
    let log_uniform = |lo: f32, hi: f32, r: &mut Pcg32| -> f32 {
        (lo.ln() + r.next_f32() * (hi.ln() - lo.ln())).exp()
    };
    let mut produced = 0;
    for _ in 0..3000 {
        let dir = veach_sampling::warp::sample_uniform_sphere(rng.next_2d());
        let at = dir * log_uniform(1e-4, 1e8, &mut rng);
        let size = log_uniform(1e-5, 1e5, &mut rng);
        let sp = ShadingPoint::at(
            veach_sampling::warp::sample_uniform_sphere(rng.next_2d())
                * log_uniform(1e-4, 1e4, &mut rng),
        );
        for (name, light) in all_light_kinds(at, size) {
            produced += assert_sane_everywhere(&name, &light, &sp);
        }
    }
    assert!(produced > 100_000, "{produced}");
}
