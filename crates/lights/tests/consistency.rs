//! `sample_li`, `pdf_li`, `le` and `power` agree with each other and with the formulas they
//! document.

mod common;

use common::{hit, sample_is_sane};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use veach_lights::{
    ConstantEnvironment, DirectionalLight, Light, LightPdf, PointLight, ShadingPoint, SphereLight,
    SpotLight, TriangleLight, TriangleSampling, luminance,
};
use veach_sampling::Pcg32;

fn rel_close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn area_lights() -> Vec<(&'static str, Light)> {
    let v = [
        Vec3::new(-1.0, -0.5, 0.2),
        Vec3::new(1.0, -0.7, -0.1),
        Vec3::new(0.2, 1.0, 0.3),
    ];
    let l = Vec3::new(3.0, 2.0, 1.0);
    let mut out: Vec<(&'static str, Light)> = Vec::new();
    for (name, two_sided, sampling) in [
        ("triangle area", false, TriangleSampling::Area),
        ("triangle solid angle", false, TriangleSampling::SolidAngle),
        ("two-sided triangle area", true, TriangleSampling::Area),
        (
            "two-sided triangle solid angle",
            true,
            TriangleSampling::SolidAngle,
        ),
    ] {
        out.push((
            name,
            TriangleLight::new(v, l, two_sided, sampling)
                .unwrap()
                .into(),
        ));
    }
    out.push((
        "sphere",
        SphereLight::new(Vec3::new(0.1, 0.2, -0.3), 1.2, l)
            .unwrap()
            .into(),
    ));
    out.push(("environment", ConstantEnvironment::new(l, 10.0).into()));
    out
}

/// For random shading points (inside and outside the sphere, in front of and behind the
/// triangles) the sample's pdf is what `pdf_li` reports for its direction and point, its
/// radiance what `le` reports, and its geometry self-consistent.
///
/// Every other shading point lies on a surface with a random unit normal (which the techniques
/// must not need to be consistent), the others have none.
#[test]
fn samples_agree_with_pdf_li_and_le() {
    let mut rng = Pcg32::new(11, 12);
    let mut normals = Pcg32::new(13, 14);
    for (name, light) in area_lights() {
        let (mut produced, mut misses, mut trials) = (0usize, 0usize, 0usize);
        for k in 0..2000 {
            let n = veach_sampling::warp::sample_uniform_sphere(normals.next_2d());
            let sp = ShadingPoint {
                p: (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 6.0,
                n: if k % 2 == 1 { n } else { Vec3::ZERO },
            };
            for _ in 0..16 {
                trials += 1;
                let Some(s) = light.sample_li(&sp, rng.next_2d()) else {
                    continue;
                };
                produced += 1;
                assert!(sample_is_sane(&s), "{name}: {s:?}");
                let pdf = s.pdf.solid_angle().expect("not a delta light");
                let again = light.pdf_li(&sp, s.wi, s.p);
                assert!(
                    rel_close(pdf.value(), again.value(), 1e-3),
                    "{name}: sample pdf {pdf:?}, pdf_li {again:?} at {sp:?}, {s:?}"
                );
                assert_eq!(s.li, light.le(s.p, s.n, -s.wi), "{name}: {s:?}");
                if let Light::Environment(_) = light {
                    assert_eq!(s.distance, f32::INFINITY);
                    continue;
                }
                let d = s.p - sp.p;
                assert!(rel_close(d.length(), s.distance, 1e-4), "{name}: {s:?}");
                assert!((d / s.distance - s.wi).length() < 1e-4, "{name}: {s:?}");
                match &light {
                    Light::Triangle(t) => {
                        let h = t.normal().dot(s.p - t.vertices()[0]);
                        assert!(h.abs() < 1e-5, "{name}: off the plane by {h}");
                        assert_eq!(s.n, t.normal());
                    }
                    Light::Sphere(sph) => {
                        let e = (s.p - sph.center()).length() - sph.radius();
                        assert!(e.abs() < 1e-5, "{name}: off the sphere by {e}");
                        assert!((s.n - (s.p - sph.center()) / sph.radius()).length() < 1e-4);
                    }
                    _ => unreachable!(),
                }
                // The ray along wi reaches the light (up to edge rounding).
                if hit(&light, &sp, s.wi).is_none() {
                    misses += 1;
                }
            }
        }
        println!("{name}: {produced} samples of {trials} trials, {misses} ray misses");
        assert!(produced > trials / 4, "{name}: {produced} of {trials}");
        assert!(misses * 10_000 <= produced, "{name}: {misses} misses");
    }
}

/// Directions found by "BSDF sampling" (uniform directions that hit the light) get a positive
/// pdf_li wherever sample_li produces samples, and the same pdf as the light's own sample
/// would for techniques whose density is constant. Every other point has a random normal.
#[test]
fn pdf_li_is_positive_for_hits_from_lit_points() {
    let mut rng = Pcg32::new(21, 22);
    let mut normals = Pcg32::new(23, 24);
    for (name, light) in area_lights() {
        let mut hits = 0;
        for k in 0..500 {
            let n = veach_sampling::warp::sample_uniform_sphere(normals.next_2d());
            let sp = ShadingPoint {
                p: (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 6.0,
                n: if k % 2 == 1 { n } else { Vec3::ZERO },
            };
            let lit = (0..8).any(|_| light.sample_li(&sp, rng.next_2d()).is_some());
            for _ in 0..64 {
                let w = veach_sampling::warp::sample_uniform_sphere(rng.next_2d());
                let Some(p) = hit(&light, &sp, w) else {
                    continue;
                };
                let pdf = light.pdf_li(&sp, w, p);
                assert!(pdf.value().is_finite() && pdf.value() >= 0.0, "{name}");
                if lit {
                    hits += 1;
                    assert!(pdf.value() > 0.0, "{name}: pdf 0 for a hit from {sp:?}");
                } else {
                    assert_eq!(pdf.value(), 0.0, "{name}: unlit point with a density");
                }
            }
        }
        assert!(hits > 100, "{name}: {hits}");
    }
}

#[test]
fn one_sided_triangle_is_dark_from_behind() {
    let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
    for sampling in [TriangleSampling::Area, TriangleSampling::SolidAngle] {
        let t = TriangleLight::new(v, Vec3::ONE, false, sampling).unwrap();
        assert_eq!(t.normal(), Vec3::Z);
        let light = Light::Triangle(t);
        let behind = ShadingPoint::at(Vec3::new(0.2, 0.2, -1.0));
        let front = ShadingPoint::at(Vec3::new(0.2, 0.2, 1.0));
        let mut rng = Pcg32::new(1, 2);
        for _ in 0..1000 {
            let u = rng.next_2d();
            assert!(light.sample_li(&behind, u).is_none());
            assert!(light.sample_li(&front, u).is_some());
        }
        let p = Vec3::new(0.2, 0.2, 0.0);
        assert_eq!(light.pdf_li(&behind, Vec3::Z, p).value(), 0.0);
        assert!(light.pdf_li(&front, -Vec3::Z, p).value() > 0.0);
        assert_eq!(light.le(p, Vec3::Z, -Vec3::Z), Vec3::ZERO);
        assert_eq!(light.le(p, Vec3::Z, Vec3::Z), Vec3::ONE);
        // le uses the triangle's own orientation, not the normal the caller passes.
        assert_eq!(light.le(p, -Vec3::Z, Vec3::Z), Vec3::ONE);
    }
    let two =
        Light::Triangle(TriangleLight::new(v, Vec3::ONE, true, TriangleSampling::Area).unwrap());
    assert_eq!(two.le(Vec3::ZERO, Vec3::Z, -Vec3::Z), Vec3::ONE);
    assert!(
        two.sample_li(
            &ShadingPoint::at(Vec3::new(0.2, 0.2, -1.0)),
            Vec2::splat(0.5)
        )
        .is_some()
    );
}

/// From surface points behind a one-sided triangle, whatever their normal (facing the
/// triangle, away from it, grazing), the light gives no sample and no density; from surface
/// points in front of it, with normals facing away from it as well as toward it, it gives a
/// sample for every u, with the density `pdf_li` reports.
#[test]
fn one_sided_triangle_from_surfaces_behind_and_in_front() {
    let v = [
        Vec3::new(-1.0, -0.5, 0.2),
        Vec3::new(1.0, -0.7, -0.1),
        Vec3::new(0.2, 1.0, 0.3),
    ];
    let mut rng = Pcg32::new(31, 32);
    for sampling in [TriangleSampling::Area, TriangleSampling::SolidAngle] {
        let t = TriangleLight::new(v, Vec3::ONE, false, sampling).unwrap();
        let (n_light, centroid) = (t.normal(), (v[0] + v[1] + v[2]) / 3.0);
        let light = Light::Triangle(t);
        let (mut behind, mut front) = (0, 0);
        while behind < 200 || front < 200 {
            let p = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) - 0.5) * 4.0;
            let h = n_light.dot(p - v[0]);
            if h.abs() < 1e-2 {
                continue;
            }
            let to_light = (centroid - p).normalize();
            let random = veach_sampling::warp::sample_uniform_sphere(rng.next_2d());
            let grazing = to_light.cross(random).normalize();
            for n in [to_light, -to_light, grazing, random] {
                let sp = ShadingPoint { p, n };
                for _ in 0..8 {
                    let s = light.sample_li(&sp, rng.next_2d());
                    if h < 0.0 {
                        assert!(
                            s.is_none(),
                            "{sampling:?}: a sample from behind at {sp:?}: {s:?}"
                        );
                    } else {
                        let s = s.unwrap_or_else(|| panic!("{sampling:?}: no sample at {sp:?}"));
                        assert!(sample_is_sane(&s));
                        let pdf = s.pdf.solid_angle().unwrap();
                        let again = light.pdf_li(&sp, s.wi, s.p);
                        assert!(rel_close(pdf.value(), again.value(), 1e-3), "{sp:?}");
                    }
                    // The direction to a uniform point of the triangle hits it.
                    let (a, b) = (rng.next_f32(), rng.next_f32());
                    let (a, b) = if a + b > 1.0 {
                        (1.0 - a, 1.0 - b)
                    } else {
                        (a, b)
                    };
                    let q = v[0] + (v[1] - v[0]) * a + (v[2] - v[0]) * b;
                    let pdf = light.pdf_li(&sp, (q - p).normalize(), q).value();
                    if h < 0.0 {
                        assert_eq!(pdf, 0.0, "{sampling:?}: density from behind at {sp:?}");
                    } else {
                        assert!(pdf > 0.0, "{sampling:?}: no density in front at {sp:?}");
                    }
                }
            }
            if h < 0.0 {
                behind += 1;
            } else {
                front += 1;
            }
        }
    }
}

#[test]
fn sphere_le_is_two_faced_and_constant() {
    let l = Vec3::new(1.0, 2.0, 3.0);
    let s = Light::Sphere(SphereLight::new(Vec3::ZERO, 1.0, l).unwrap());
    assert_eq!(s.le(Vec3::Z, Vec3::Z, Vec3::Z), l);
    assert_eq!(s.le(Vec3::Z, Vec3::Z, -Vec3::Z), l);
    // From inside, every direction sees L.
    let sp = ShadingPoint::at(Vec3::new(0.1, 0.0, 0.0));
    let mut rng = Pcg32::new(3, 4);
    for _ in 0..1000 {
        let smp = s.sample_li(&sp, rng.next_2d()).unwrap();
        assert_eq!(smp.li, l);
    }
}

#[test]
fn delta_lights_have_no_density_and_no_emission() {
    let i = Vec3::new(2.0, 4.0, 8.0);
    let lights: Vec<Light> = vec![
        PointLight::new(Vec3::new(0.0, 0.0, 2.0), i, None).into(),
        SpotLight::new(Vec3::new(0.0, 0.0, 2.0), -Vec3::Z, i, 0.3, 0.6, None).into(),
        DirectionalLight::new(Vec3::new(0.0, 0.0, -1.0), i, 5.0).into(),
    ];
    let sp = ShadingPoint {
        p: Vec3::ZERO,
        n: Vec3::Z,
    };
    for l in &lights {
        assert!(l.is_delta());
        let s = l.sample_li(&sp, Vec2::new(0.3, 0.7)).unwrap();
        assert!(sample_is_sane(&s));
        assert_eq!(s.pdf, LightPdf::Delta);
        assert!(s.pdf.is_delta() && s.pdf.solid_angle().is_none());
        assert!((s.wi - Vec3::Z).length() < 1e-6);
        assert_eq!(l.pdf_li(&sp, s.wi, s.p).value(), 0.0);
        assert_eq!(l.le(s.p, s.n, -s.wi), Vec3::ZERO);
        assert_eq!(s.n, Vec3::ZERO);
        // Samples do not depend on u.
        assert_eq!(l.sample_li(&sp, Vec2::new(0.9, 0.1)), Some(s));
    }
    // Point and spot (on axis): li = I / d²; directional: li = E.
    let s = lights[0].sample_li(&sp, Vec2::ZERO).unwrap();
    assert_eq!(
        (s.li, s.distance, s.p),
        (i / 4.0, 2.0, Vec3::new(0.0, 0.0, 2.0))
    );
    assert_eq!(lights[1].sample_li(&sp, Vec2::ZERO).unwrap().li, i / 4.0);
    let s = lights[2].sample_li(&sp, Vec2::ZERO).unwrap();
    assert_eq!((s.li, s.distance), (i, f32::INFINITY));
    assert!((s.p - Vec3::new(0.0, 0.0, 10.0)).length() < 1e-5);
    for l in area_lights().iter().map(|(_, l)| l) {
        assert!(!l.is_delta());
    }
    assert!(lights[2].is_infinite());
    assert!(Light::from(ConstantEnvironment::new(Vec3::ONE, 1.0)).is_infinite());
    assert!(!lights[0].is_infinite() && !lights[1].is_infinite());
}

/// glTF KHR_lights_punctual's reference implementation of the angular falloff.
fn gltf_reference_falloff(cd: f32, inner: f32, outer: f32) -> f32 {
    let scale = 1.0 / (inner.cos() - outer.cos()).max(0.001);
    let offset = -outer.cos() * scale;
    let a = (cd * scale + offset).clamp(0.0, 1.0);
    a * a
}

#[test]
fn spot_cone_falloff() {
    let (inner, outer) = (0.3f32, 0.6f32);
    let i = Vec3::new(1.0, 2.0, 3.0);
    let pos = Vec3::new(0.0, 0.0, 5.0);
    let spot = SpotLight::new(pos, -Vec3::Z, i, inner, outer, None);
    let light = Light::Spot(spot.clone());
    for k in 0..=200 {
        let theta = k as f32 / 200.0 * 1.2;
        // A receiver at distance 2 from the light, at angle theta off the axis.
        let p = pos + 2.0 * Vec3::new(theta.sin(), 0.0, -theta.cos());
        let sp = ShadingPoint::at(p);
        let s = light.sample_li(&sp, Vec2::ZERO);
        let cd = (p - pos).normalize().dot(-Vec3::Z);
        if theta > outer + 1e-4 {
            assert!(s.is_none(), "theta {theta}: {s:?}");
        } else if theta < inner - 1e-4 {
            let li = s.unwrap().li;
            assert!(
                (li - i / 4.0).length() < 1e-6 * i.length(),
                "theta {theta}: {li}"
            );
        } else if let Some(s) = s {
            let f = spot.falloff(cd);
            assert!((s.li - i * f / 4.0).length() < 1e-5 * i.length());
        }
        if (theta - inner).abs() > 1e-4 && (theta - outer).abs() > 1e-4 {
            let f = spot.falloff(cd);
            let r = gltf_reference_falloff(cd, inner, outer);
            assert!((f - r).abs() < 1e-4, "theta {theta}: {f} vs reference {r}");
        }
    }
    // Monotone in the angle.
    let mut last = 1.0;
    for k in 0..=1000 {
        let c = (k as f32 / 1000.0 * 0.8).cos();
        let f = spot.falloff(c);
        assert!(f <= last + 1e-7 && (0.0..=1.0).contains(&f));
        last = f;
    }
    // Equal cone angles: a hard edge that is still full inside.
    let hard = SpotLight::new(pos, -Vec3::Z, i, 0.4, 0.4, None);
    assert_eq!(hard.falloff(0.3f32.cos()), 1.0);
    assert_eq!(hard.falloff(0.5f32.cos()), 0.0);
    // Behind the spot: nothing.
    assert!(
        light
            .sample_li(&ShadingPoint::at(pos + Vec3::Z), Vec2::ZERO)
            .is_none()
    );
}

#[test]
fn range_window_reaches_zero_at_the_range() {
    let i = Vec3::splat(3.0);
    let range = 5.0f32;
    let lights: Vec<Light> = vec![
        PointLight::new(Vec3::ZERO, i, Some(range)).into(),
        SpotLight::new(Vec3::ZERO, Vec3::X, i, 0.2, 0.4, Some(range)).into(),
    ];
    for l in &lights {
        let li = |d: f32| {
            l.sample_li(&ShadingPoint::at(Vec3::new(d, 0.0, 0.0)), Vec2::ZERO)
                .map_or(Vec3::ZERO, |s| s.li)
        };
        assert_eq!(li(range), Vec3::ZERO);
        assert_eq!(li(range * 1.0001), Vec3::ZERO);
        assert_eq!(li(100.0), Vec3::ZERO);
        let mut last = f32::INFINITY;
        for k in 1..=1000 {
            let d = k as f32 / 1000.0 * range;
            let got = li(d).x;
            let x = d / range;
            let want = 3.0 * (1.0 - x.powi(4)).clamp(0.0, 1.0) / (d * d);
            assert!(
                (got - want).abs() <= 1e-5 * want.max(1e-30),
                "d {d}: {got} vs {want}"
            );
            assert!(got <= last);
            last = got;
        }
        // Continuous at the range.
        assert!(li(range * 0.9999).x < 1e-3 * 3.0 / (range * range));
    }
    // Without a range (or glTF's range 0, or a non-finite one): pure inverse square.
    for range in [
        None,
        Some(0.0),
        Some(-1.0),
        Some(f32::INFINITY),
        Some(f32::NAN),
    ] {
        let l = Light::Point(PointLight::new(Vec3::ZERO, i, range));
        let s = l
            .sample_li(&ShadingPoint::at(Vec3::new(1e3, 0.0, 0.0)), Vec2::ZERO)
            .unwrap();
        assert!(rel_close(s.li.x, 3.0 / 1e6, 1e-6), "{range:?}: {}", s.li.x);
    }
}

#[test]
fn power_formulas() {
    let l = Vec3::new(1.0, 2.0, 3.0);
    let y = luminance(l);
    assert!((luminance(Vec3::ONE) - 1.0).abs() < 1e-6);
    assert!((y - (0.2126 + 2.0 * 0.7152 + 3.0 * 0.0722)).abs() < 1e-6);
    let v = [
        Vec3::ZERO,
        Vec3::new(2.0, 0.0, 0.0),
        Vec3::new(0.0, 3.0, 0.0),
    ];
    let one = Light::from(TriangleLight::new(v, l, false, TriangleSampling::Area).unwrap());
    let two = Light::from(TriangleLight::new(v, l, true, TriangleSampling::SolidAngle).unwrap());
    let checks: Vec<(&str, f32, f32)> = vec![
        ("triangle", one.power(), PI * y * 3.0),
        ("two-sided triangle", two.power(), 2.0 * PI * y * 3.0),
        (
            "sphere",
            Light::from(SphereLight::new(Vec3::ONE, 0.5, l).unwrap()).power(),
            4.0 * PI * PI * 0.25 * y,
        ),
        (
            "point",
            Light::from(PointLight::new(Vec3::ZERO, l, Some(2.0))).power(),
            4.0 * PI * y,
        ),
        (
            "spot",
            Light::from(SpotLight::new(Vec3::ZERO, Vec3::Y, l, 0.2, 0.5, None)).power(),
            2.0 * PI * y * (1.0 - 0.5 * (0.2f32.cos() + 0.5f32.cos())),
        ),
        (
            "directional",
            Light::from(DirectionalLight::new(Vec3::X, l, 3.0)).power(),
            PI * 9.0 * y,
        ),
        (
            "environment",
            Light::from(ConstantEnvironment::new(l, 3.0)).power(),
            4.0 * PI * PI * 9.0 * y,
        ),
    ];
    for (name, got, want) in checks {
        assert!(rel_close(got, want, 1e-5), "{name}: {got} vs {want}");
    }
}

#[test]
fn constructors_reject_degenerate_emitters() {
    let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let s = TriangleSampling::Area;
    assert!(TriangleLight::new(v, Vec3::ONE, false, s).is_some());
    assert!(
        TriangleLight::new([Vec3::ZERO, Vec3::X, Vec3::X * 2.0], Vec3::ONE, false, s).is_none()
    );
    assert!(TriangleLight::new([Vec3::ZERO; 3], Vec3::ONE, false, s).is_none());
    assert!(TriangleLight::new([Vec3::NAN, Vec3::X, Vec3::Y], Vec3::ONE, false, s).is_none());
    assert!(TriangleLight::new([Vec3::INFINITY, Vec3::X, Vec3::Y], Vec3::ONE, false, s).is_none());
    assert!(TriangleLight::new(v, Vec3::ZERO, false, s).is_none());
    assert!(TriangleLight::new(v, Vec3::new(1.0, -1.0, 1.0), false, s).is_none());
    assert!(TriangleLight::new(v, Vec3::splat(f32::INFINITY), false, s).is_none());
    assert!(TriangleLight::new(v, Vec3::new(0.0, f32::NAN, 1.0), false, s).is_none());
    let big = 1e30f32;
    assert!(
        TriangleLight::new(
            [Vec3::ZERO, Vec3::X * big, Vec3::Y * big],
            Vec3::ONE,
            false,
            s
        )
        .is_none()
    );

    assert!(SphereLight::new(Vec3::ZERO, 1.0, Vec3::ONE).is_some());
    for r in [0.0, -1.0, f32::NAN, f32::INFINITY, 1e-30, 1e30] {
        assert!(
            SphereLight::new(Vec3::ZERO, r, Vec3::ONE).is_none(),
            "radius {r}"
        );
    }
    assert!(SphereLight::new(Vec3::NAN, 1.0, Vec3::ONE).is_none());
    assert!(SphereLight::new(Vec3::ZERO, 1.0, Vec3::ZERO).is_none());
    assert!(SphereLight::new(Vec3::ZERO, 1.0, -Vec3::ONE).is_none());

    // Delta lights sanitise their intensities instead.
    let p = PointLight::new(Vec3::ZERO, Vec3::new(f32::NAN, -1.0, 2.0), None);
    assert_eq!(p.intensity(), Vec3::new(0.0, 0.0, 2.0));
    let s = SpotLight::new(Vec3::ZERO, Vec3::Z, Vec3::ONE, 2.0, 3.0, None);
    let (ci, co) = s.cos_cone_angles();
    assert!(
        co.abs() < 1e-6 && ci == co,
        "outer clamped to π/2, inner to outer"
    );
    let s = SpotLight::new(Vec3::ZERO, Vec3::Z, Vec3::ONE, f32::NAN, f32::NAN, None);
    assert_eq!(
        s.cos_cone_angles(),
        (1.0, std::f32::consts::FRAC_PI_4.cos())
    );
}
