//! The per-call sections of the throughput bench: `bsdf` and `lights`, ns per call through the
//! enums as the integrator calls them.

use crate::MICRO_N;
use crate::measure::{Report, fast_group, loadavg};
use criterion::{Criterion, Throughput};
use glam::{Vec2, Vec3};
use std::fmt::Write as _;
use std::hint::black_box;
use veach::bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};
use veach::lights::{
    ConstantEnvironment, Light, PointLight, ShadingPoint, SphereLight, SpotLight, TriangleLight,
    TriangleSampling,
};
use veach::sampling::Pcg32;
use veach::sampling::warp::{sample_cosine_hemisphere, sample_uniform_hemisphere};

/// One BSDF input: `wo`, `wi`, `uc`, `u`.
pub(crate) type BsdfInput = (Vec3, Vec3, f32, Vec2);

pub(crate) fn bench_bsdf(c: &mut Criterion, rep: &mut Report) {
    let mut rng = Pcg32::new(7, 11);
    let inputs: Vec<BsdfInput> = (0..MICRO_N)
        .map(|_| {
            let wo = sample_cosine_hemisphere(rng.next_2d());
            let wi = sample_uniform_hemisphere(rng.next_2d());
            let uc = rng.next_f32();
            (wo, wi, uc, rng.next_2d())
        })
        .collect();
    let bsdfs: [(&str, Bsdf); 4] = [
        ("lambert", Lambert::new(Vec3::splat(0.5)).into()),
        (
            "ward_iso_0.05",
            Ward::isotropic(Vec3::splat(0.05), Vec3::splat(0.8), 0.05).into(),
        ),
        (
            "ward_aniso_0.05x0.2",
            Ward::new(Vec3::splat(0.05), Vec3::splat(0.8), 0.05, 0.2).into(),
        ),
        (
            "ggx_m0.5_r0.5",
            GgxMetalRough::new(Vec3::new(0.9, 0.6, 0.3), 0.5, 0.5).into(),
        ),
    ];
    let sample = |b: &Bsdf| -> f32 {
        let mut acc = 0.0;
        for &(wo, _, uc, u) in &inputs {
            if let Some(s) = b.sample(black_box(wo), uc, u) {
                acc += s.pdf.value();
            }
        }
        acc
    };
    let eval = |b: &Bsdf| -> f32 {
        let mut acc = 0.0;
        for &(wo, wi, _, _) in &inputs {
            acc += b.eval(black_box(wo), wi).x;
        }
        acc
    };
    let pdf = |b: &Bsdf| -> f32 {
        let mut acc = 0.0;
        for &(wo, wi, _, _) in &inputs {
            acc += b.pdf(black_box(wo), wi).value();
        }
        acc
    };
    if rep.explicit {
        let load = loadavg();
        let reps = 400;
        let mut table = String::new();
        for (name, b) in &bsdfs {
            let mut cells = Vec::new();
            for (op, f) in [
                ("sample", &sample as &dyn Fn(&Bsdf) -> f32),
                ("eval", &eval),
                ("pdf", &pdf),
            ] {
                let (ns, cpu) =
                    rep.ns_per_call(&format!("bsdf_{name}_{op}"), MICRO_N * reps, || {
                        (0..reps).map(|_| f(black_box(b))).sum()
                    });
                cells.push(format!("{ns:7.1} /{cpu:7.1}"));
            }
            let _ = writeln!(table, "  {name:<22} {}", cells.join("  "));
        }
        rep.line(format!(
            "BSDF ns/call, wall / on-CPU (loadavg {load}):\n  {:<22} {:>16}  {:>16}  {:>16}\n{}",
            "bsdf",
            "sample",
            "eval",
            "pdf",
            table.trim_end()
        ));
    }
    let mut g = fast_group(c, "bsdf");
    g.throughput(Throughput::Elements(MICRO_N as u64));
    for (name, b) in &bsdfs {
        g.bench_function(format!("{name}/sample"), |bn| bn.iter(|| sample(b)));
        g.bench_function(format!("{name}/eval"), |bn| bn.iter(|| eval(b)));
        g.bench_function(format!("{name}/pdf"), |bn| bn.iter(|| pdf(b)));
    }
    g.finish();
}

/// A light and its shading points with their samples, for `pdf_li`.
pub(crate) struct LightCase {
    name: &'static str,
    light: Light,
    points: Vec<(ShadingPoint, Vec2)>,
    /// `(sp, wi, p_light)` of the points whose sample succeeded.
    pdf_inputs: Vec<(ShadingPoint, Vec3, Vec3)>,
}

pub(crate) fn light_case(name: &'static str, light: Light, inside: bool) -> LightCase {
    let mut rng = Pcg32::new(9, 13);
    let points: Vec<(ShadingPoint, Vec2)> = (0..MICRO_N)
        .map(|_| {
            let p = if inside {
                loop {
                    let p = (Vec3::new(rng.next_f32(), rng.next_f32(), rng.next_f32()) * 2.0 - 1.0)
                        * 0.9;
                    if p.length_squared() < 0.81 {
                        break p;
                    }
                }
            } else {
                let (a, b, c) = (rng.next_f32(), rng.next_f32(), rng.next_f32());
                Vec3::new(2.0 * a - 1.0, 2.0 * b - 1.0, c)
            };
            (ShadingPoint { p, n: Vec3::Z }, rng.next_2d())
        })
        .collect();
    let pdf_inputs = points
        .iter()
        .filter_map(|(sp, u)| light.sample_li(sp, *u).map(|s| (*sp, s.wi, s.p)))
        .collect();
    LightCase {
        name,
        light,
        points,
        pdf_inputs,
    }
}

pub(crate) fn bench_lights(c: &mut Criterion, rep: &mut Report) {
    let tri = [
        Vec3::new(-0.5, -0.5, 2.0),
        Vec3::new(0.5, -0.5, 2.0),
        Vec3::new(0.0, 0.5, 2.0),
    ];
    let tri_light = |s| -> Light {
        TriangleLight::new(tri, Vec3::ONE, true, s)
            .expect("triangle light")
            .into()
    };
    let cases = [
        light_case("triangle_area", tri_light(TriangleSampling::Area), false),
        light_case(
            "triangle_solid_angle",
            tri_light(TriangleSampling::SolidAngle),
            false,
        ),
        light_case(
            "sphere_outside",
            SphereLight::new(Vec3::new(0.0, 0.0, 3.0), 0.5, Vec3::ONE)
                .expect("sphere")
                .into(),
            false,
        ),
        light_case(
            "sphere_inside",
            SphereLight::new(Vec3::ZERO, 1.0, Vec3::ONE)
                .expect("sphere")
                .into(),
            true,
        ),
        light_case(
            "point",
            PointLight::new(Vec3::new(0.0, 0.0, 3.0), Vec3::splat(10.0), None).into(),
            false,
        ),
        light_case(
            "spot",
            SpotLight::new(
                Vec3::new(0.0, 0.0, 3.0),
                Vec3::NEG_Z,
                Vec3::splat(10.0),
                20f32.to_radians(),
                30f32.to_radians(),
                None,
            )
            .into(),
            false,
        ),
        light_case(
            "environment",
            ConstantEnvironment::new(Vec3::ONE, 10.0).into(),
            false,
        ),
    ];
    if let Light::Triangle(t) = &cases[1].light {
        let solid = cases[1]
            .points
            .iter()
            .filter(|(sp, _)| t.technique_at(sp.p) == TriangleSampling::SolidAngle)
            .count();
        assert_eq!(solid, MICRO_N, "every point must use spherical sampling");
    }
    let sample = |lc: &LightCase| -> f32 {
        let mut acc = 0.0;
        for (sp, u) in &lc.points {
            if let Some(s) = lc.light.sample_li(black_box(sp), *u) {
                acc += s.distance;
            }
        }
        acc
    };
    let pdf = |lc: &LightCase| -> f32 {
        let mut acc = 0.0;
        for (sp, wi, p) in &lc.pdf_inputs {
            acc += lc.light.pdf_li(black_box(sp), *wi, *p).value();
        }
        acc
    };
    if rep.explicit {
        let load = loadavg();
        let reps = 400;
        let mut table = String::new();
        for lc in &cases {
            let (ns_s, cpu_s) = rep.ns_per_call(
                &format!("light_{}_sample_li", lc.name),
                MICRO_N * reps,
                || (0..reps).map(|_| sample(black_box(lc))).sum(),
            );
            let (ns_p, cpu_p) = rep.ns_per_call(
                &format!("light_{}_pdf_li", lc.name),
                lc.pdf_inputs.len() * reps,
                || (0..reps).map(|_| pdf(black_box(lc))).sum(),
            );
            let _ = writeln!(
                table,
                "  {:<22} {ns_s:7.1} /{cpu_s:7.1}  {ns_p:7.1} /{cpu_p:7.1}   ({}/{MICRO_N} samples valid)",
                lc.name,
                lc.pdf_inputs.len()
            );
        }
        rep.line(format!(
            "light ns/call, wall / on-CPU (loadavg {load}):\n  {:<22} {:>16}  {:>16}\n{}",
            "light",
            "sample_li",
            "pdf_li",
            table.trim_end()
        ));
    }
    let mut g = fast_group(c, "lights");
    for lc in &cases {
        g.throughput(Throughput::Elements(lc.points.len() as u64));
        g.bench_function(format!("{}/sample_li", lc.name), |b| b.iter(|| sample(lc)));
        g.throughput(Throughput::Elements(lc.pdf_inputs.len().max(1) as u64));
        g.bench_function(format!("{}/pdf_li", lc.name), |b| b.iter(|| pdf(lc)));
    }
    g.finish();
}
