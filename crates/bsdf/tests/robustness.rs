//! No NaN, infinity or negative value anywhere: degenerate directions (tangent, ±1e-8, below
//! the surface, denormal, non-finite), clamp-floor and invalid parameters, and extreme sample
//! values (0 and 1 − 2⁻²⁴).

use glam::{Vec2, Vec3};
use veach_bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};
use veach_sampling::Pcg32;
use veach_sampling::warp::sample_uniform_sphere;

/// The largest `f32` below 1 (what `Pcg32::next_f32` can return at most).
const ONE_MINUS: f32 = 1.0 - 1.0 / 16_777_216.0;

fn bsdfs() -> Vec<(String, Bsdf)> {
    let colors = [
        Vec3::ONE,
        Vec3::new(0.9, 0.6, 0.3),
        Vec3::ZERO,
        Vec3::new(f32::NAN, 2.0, -1.0),
        Vec3::INFINITY,
    ];
    let mut v: Vec<(String, Bsdf)> = Vec::new();
    for c in colors {
        v.push((format!("lambert {c}"), Lambert::new(c).into()));
    }
    let alphas = [
        0.0f32,
        1e-6,
        1e-4,
        1e-3,
        0.01,
        0.2,
        1.0,
        5.0,
        -1.0,
        f32::NAN,
        f32::INFINITY,
    ];
    for (i, &ax) in alphas.iter().enumerate() {
        let ay = alphas[(i * 7 + 3) % alphas.len()];
        for (rd, rs) in [
            (Vec3::ZERO, Vec3::ONE),
            (Vec3::splat(0.5), Vec3::splat(0.5)),
            (colors[3], colors[4]),
        ] {
            v.push((
                format!("ward ({ax}, {ay}) {rd} {rs}"),
                Ward::new(rd, rs, ax, ay).into(),
            ));
            v.push((
                format!("ward {ax} {rd} {rs}"),
                Ward::isotropic(rd, rs, ax).into(),
            ));
        }
    }
    let roughnesses = [
        0.0f32,
        1e-3,
        0.01,
        0.1,
        0.5,
        1.0,
        2.0,
        f32::NAN,
        f32::INFINITY,
    ];
    let metallics = [0.0f32, 0.5, 1.0, f32::NAN];
    for r in roughnesses {
        for m in metallics {
            for c in [colors[0], colors[3]] {
                let g = GgxMetalRough::new(c, m, r);
                v.push((format!("ggx {c} m={m} r={r}"), g.into()));
                for (sf, sc) in [
                    (0.0, Vec3::ONE),
                    (0.5, Vec3::splat(100.0)),
                    (f32::NAN, colors[3]),
                ] {
                    v.push((
                        format!("ggx {c} m={m} r={r} specular ({sf}, {sc})"),
                        g.with_specular(sf, sc).into(),
                    ));
                }
            }
        }
    }
    v.push((
        "ggx black".into(),
        GgxMetalRough::new(Vec3::ZERO, -3.0, -1.0)
            .with_specular(3.0, Vec3::INFINITY)
            .into(),
    ));
    v
}

fn directions() -> Vec<Vec3> {
    let mut d = vec![
        Vec3::Z,
        -Vec3::Z,
        Vec3::X,
        Vec3::Y,
        Vec3::new(0.6, 0.8, 0.0),
        Vec3::new(-0.6, -0.8, 0.0),
        Vec3::new(1.0, 0.0, 1e-8),
        Vec3::new(-1.0, 0.0, 1e-8),
        Vec3::new(0.0, 1.0, 1e-8),
        Vec3::new(0.6, 0.8, -1e-8),
        Vec3::new(1.0, 0.0, 1e-40),
        Vec3::new(-1.0, 0.0, 1e-40),
        Vec3::new(0.0, 0.0, f32::NAN),
        Vec3::new(f32::NAN, 0.0, 0.5),
        Vec3::new(0.0, 1e-30, 1.0),
    ];
    for z in [1e-6f32, 1e-4, 1e-3, 0.01, 0.05, 0.5, 0.99, 1.0 - 1e-7] {
        for phi in [0.0f32, 0.7, 2.0, std::f32::consts::PI, 4.5] {
            let r = (1.0 - z * z).sqrt();
            let w = Vec3::new(r * phi.cos(), r * phi.sin(), z);
            d.push(w);
            d.push(Vec3::new(-w.x, -w.y, w.z)); // the mirror direction
            d.push(Vec3::new(w.x, w.y, -w.z)); // below the surface
        }
    }
    let mut rng = Pcg32::new(3, 3);
    d.extend((0..20).map(|_| sample_uniform_sphere(rng.next_2d())));
    d
}

/// Strictly above the surface (false for NaN).
fn above(w: Vec3) -> bool {
    w.z > 0.0
}

fn check_value(v: Vec3) -> bool {
    v.is_finite() && v.min_element() >= 0.0
}

#[test]
fn no_nan_inf_or_negative_anywhere() {
    let dirs = directions();
    let us = [0.0f32, 0.5, ONE_MINUS, 1e-7, 0.25, 0.75];
    let mut rng = Pcg32::new(9, 9);
    for (name, bsdf) in bsdfs() {
        assert!(
            check_value(bsdf.albedo_hint()),
            "{name}: albedo_hint {}",
            bsdf.albedo_hint()
        );
        for &wo in &dirs {
            for &wi in &dirs {
                let (f, p) = (bsdf.eval(wo, wi), bsdf.pdf(wo, wi).value());
                assert!(check_value(f), "{name}: wo {wo}, wi {wi}: eval = {f}");
                assert!(
                    p.is_finite() && p >= 0.0,
                    "{name}: wo {wo}, wi {wi}: pdf = {p}"
                );
                if !(above(wo) && above(wi)) {
                    assert!(
                        f == Vec3::ZERO && p == 0.0,
                        "{name}: wo {wo}, wi {wi}: {f} {p}"
                    );
                }
            }
            let mut draws: Vec<(f32, Vec2)> = Vec::new();
            for &uc in &us {
                for &u0 in &us {
                    for &u1 in &us {
                        draws.push((uc, Vec2::new(u0, u1)));
                    }
                }
            }
            draws.extend((0..100).map(|_| (rng.next_f32(), rng.next_2d())));
            for (uc, u) in draws {
                let s = bsdf.sample(wo, uc, u);
                if !above(wo) {
                    assert!(s.is_none(), "{name}: wo {wo}, uc {uc}, u {u}: {s:?}");
                }
                if let Some(s) = s {
                    let ok = s.wi.is_finite()
                        && (s.wi.length() - 1.0).abs() < 1e-4
                        && s.wi.z > 0.0
                        && check_value(s.f)
                        && check_value(s.weight)
                        && s.pdf.is_positive();
                    assert!(ok, "{name}: wo {wo}, uc {uc}, u {u}: {s:?}");
                }
            }
        }
    }
}
