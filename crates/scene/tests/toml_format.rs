//! The native TOML format: errors name the line, validation, and `power` ≡ `radiance`.

mod common;

use std::f32::consts::PI;

use common::*;
use glam::Vec3;
use veach_scene::{Light, LoadOptions, SceneError, load_toml_str};

fn toml_err(src: &str) -> (usize, String) {
    match load_toml_str(src, None, "t.toml", &with_sky()) {
        Ok(_) => panic!("expected an error for:\n{src}"),
        Err(SceneError::Toml {
            line,
            message,
            path,
            ..
        }) => {
            assert_eq!(path, "t.toml");
            assert!(!message.contains('\n'));
            (line, message)
        }
        Err(e) => panic!("not a TOML error: {e}"),
    }
}

const MAT: &str = "[materials.m]\ntype = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]\n";

#[test]
fn unknown_keys_name_their_line() {
    let src = format!(
        "{MAT}\n[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\nradiuss = 2\n"
    );
    let (line, msg) = toml_err(&src);
    assert_eq!(line, 10, "{msg}");
    assert!(msg.contains("radiuss"), "{msg}");
    let err = load_toml_str(&src, None, "t.toml", &with_sky())
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "t.toml:10:1: unknown key `radiuss` in [[shapes]] of type `sphere`; expected one of \
         `center`, `radius`, `material`, `emission`, `power` or `color`"
    );

    // A key of another type is refused too, at its line.
    let src = format!(
        "{MAT}[[shapes]]\ntype = \"quad\"\ncorner = [0, 0, 0]\nedge1 = [1, 0, 0]\nedge2 = [0, 1, 0]\nradius = 3\nmaterial = \"m\"\n"
    );
    let (line, msg) = toml_err(&src);
    assert_eq!(line, 9, "{msg}");
    assert!(
        msg.contains("unknown key `radius` in [[shapes]] of type `quad`")
            && msg.contains("(`radius` is a key of type `sphere`)"),
        "{msg}"
    );

    let (line, msg) = toml_err("[camera]\neye = [0, 0, 1]\ntarget = [0, 0, 0]\nfov = 30\n");
    assert_eq!(line, 4, "{msg}");
    let (line, msg) = toml_err("[bogus]\nx = 1\n");
    assert_eq!(line, 1, "{msg}");
    let (line, msg) = toml_err("[[lights]]\ntype = \"lamp\"\n");
    assert_eq!(line, 2, "{msg}");
    assert!(msg.contains("unknown type `lamp` in [[lights]]"), "{msg}");
    let (line, msg) =
        toml_err("[[lights]]\ntype = \"point\"\nposition = [0, 0]\nintensity = [1, 1, 1]\n");
    assert_eq!(line, 3, "{msg}");
    let (line, _) = toml_err("[[lights]]\ntype = \"point\"\nposition = [0, 0, 0\n");
    assert_eq!(line, 3);
}

#[test]
fn invalid_values_are_errors() {
    let (line, msg) =
        toml_err("[[lights]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1\npower = 10\n");
    assert_eq!(line, 4);
    assert!(msg.contains("radius") && msg.contains("positive"), "{msg}");
    let (line, msg) =
        toml_err("[[lights]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 0\npower = 10\n");
    assert_eq!(line, 4);
    assert_eq!(msg, "`radius` = 0 must be positive");
    let (line, msg) = toml_err(&format!(
        "{MAT}[[shapes]]\ntype = \"quad\"\ncorner = [0, 0, 0]\nedge1 = [1, 0, 0]\nedge2 = [2, 0, 0]\nmaterial = \"m\"\n"
    ));
    assert_eq!(line, 7, "{msg}");
    assert!(msg.contains("zero-size quad"), "{msg}");
    let (line, msg) = toml_err(&format!(
        "{MAT}[[shapes]]\ntype = \"quad\"\ncenter = [0, 0, 0]\nsize = [0, 1]\nnormal = [0, 1, 0]\nmaterial = \"m\"\n"
    ));
    assert_eq!(line, 7, "{msg}");
    let (line, msg) = toml_err(
        "[materials.w]\ntype = \"ward\"\nrho_d = [0.1, 0.1, 0.1]\nrho_s = [0.5, 0.5, 0.5]\nalpha = -0.1\n",
    );
    assert_eq!(line, 5, "{msg}");
    assert!(msg.contains("alpha"), "{msg}");
    let (line, msg) = toml_err("[materials.l]\ntype = \"lambert\"\nalbedo = [1.5, 0, 0]\n");
    assert_eq!(line, 3, "{msg}");
    let (line, msg) = toml_err(
        "[[shapes]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"nope\"\n",
    );
    assert_eq!(line, 5, "{msg}");
    assert!(msg.contains("unknown material `nope`"), "{msg}");
    let (line, msg) = toml_err(
        "[[lights]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nradiance = [1, 1, 1]\npower = 3\n",
    );
    assert_eq!(line, 6, "{msg}");
    let (line, msg) = toml_err("[[lights]]\ntype = \"point\"\nposition = [0, 0, 0]\npower = -3\n");
    assert_eq!(line, 4, "{msg}");
    let (line, msg) = toml_err("[camera]\neye = [0, 0, 0]\ntarget = [0, 0, 0]\n");
    assert_eq!(line, 1, "{msg}");
    // A mesh needs a base directory.
    let (line, _) = toml_err("[[shapes]]\ntype = \"mesh\"\nfile = \"x.obj\"\n");
    assert_eq!(line, 3);
}

/// The single light of a scene given as TOML.
fn one_light(src: &str) -> Light {
    let s = load_toml_str(src, None, "t.toml", &LoadOptions::default()).unwrap();
    let lights: Vec<_> = s
        .lights
        .into_iter()
        .filter(|l| !matches!(l, Light::Triangle(_)))
        .collect();
    if lights.len() == 1 {
        lights.into_iter().next().unwrap()
    } else {
        panic!("{lights:?}")
    }
}

#[test]
fn power_and_radiance_agree() {
    // Sphere: P = 4π² r² L.
    let (r, l) = (0.3f32, 2.5f32);
    let p = 4.0 * PI * PI * r * r * l;
    let a = one_light(&format!(
        "[[lights]]\ntype = \"sphere\"\ncenter = [1, 2, 3]\nradius = {r}\nradiance = [{l}, {l}, {l}]\n"
    ));
    let b = one_light(&format!(
        "[[lights]]\ntype = \"sphere\"\ncenter = [1, 2, 3]\nradius = {r}\npower = {p}\n"
    ));
    let (Light::Sphere(a), Light::Sphere(b)) = (&a, &b) else {
        panic!()
    };
    assert!(close(a.radiance(), b.radiance(), 1e-5 * l));
    assert!((b.power() - p).abs() < 1e-5 * p);
    // With a colour: the luminance-weighted power is P.
    let c = one_light(&format!(
        "[[lights]]\ntype = \"sphere\"\ncenter = [1, 2, 3]\nradius = {r}\npower = {p}\ncolor = [1, 0.5, 0.25]\n"
    ));
    assert!((c.power() - p).abs() < 1e-5 * p);
    let Light::Sphere(cs) = &c else { panic!() };
    let rad = cs.radiance();
    assert!((rad.y / rad.x - 0.5).abs() < 1e-6 && (rad.z / rad.x - 0.25).abs() < 1e-6);

    // Point: P = 4π I.
    let a =
        one_light("[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = [3, 3, 3]\n");
    let b = one_light(&format!(
        "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\npower = {}\n",
        4.0 * PI * 3.0
    ));
    let (Light::Point(a), Light::Point(b)) = (&a, &b) else {
        panic!()
    };
    assert!(close(a.intensity(), b.intensity(), 1e-5));

    // Quad: P = π A L one-sided, 2π A L two-sided; the two triangles share it.
    for two_sided in [false, true] {
        let area = 2.0 * 3.0;
        let sides = if two_sided { 2.0 } else { 1.0 };
        let p = sides * PI * area * 4.0;
        let q = |emit: String| {
            let src = format!(
                "[[lights]]\ntype = \"quad\"\ncorner = [0, 0, 0]\nedge1 = [2, 0, 0]\nedge2 = [0, 0, -3]\ntwo_sided = {two_sided}\n{emit}\n"
            );
            load_toml_str(&src, None, "t.toml", &LoadOptions::default()).unwrap()
        };
        let a = q("radiance = [4, 4, 4]".into());
        let b = q(format!("power = {p}"));
        assert_eq!(a.lights.len(), 2);
        let pa: f32 = a.lights.iter().map(Light::power).sum();
        let pb: f32 = b.lights.iter().map(Light::power).sum();
        assert!(
            (pa - p).abs() < 1e-4 * p && (pb - p).abs() < 1e-4 * p,
            "{pa} {pb} {p}"
        );
        // edge1 × edge2 = (2,0,0) × (0,0,-3) = (0, 6, 0): the quad faces +Y.
        let Light::Triangle(t) = &a.lights[0] else {
            panic!()
        };
        assert!(close(t.normal(), Vec3::Y, 1e-6));
        assert_eq!(t.two_sided(), two_sided);
    }
}

#[test]
fn quads_by_center_and_all_light_types() {
    let src = r#"
[camera]
eye = [0, 1, 5]
target = [0, 1, 0]

[materials.g]
type = "ggx"
base_color = [0.9, 0.6, 0.2]
metallic = 1
roughness = 0.3

[materials.w]
type = "ward"
rho_d = [0.1, 0.1, 0.1]
rho_s = [0.4, 0.4, 0.4]
alpha_x = 0.1
alpha_y = 0.3

[[shapes]]
type = "quad"
center = [0, 0, 0]
size = [4, 2]
normal = [0, 1, 0]
tangent = [1, 0, 0]
material = "w"

[[shapes]]
type = "sphere"
center = [0, 1, 0]
radius = 0.5
material = "g"
emission = [0.1, 0.1, 0.1]

[[lights]]
type = "spot"
position = [0, 3, 0]
target = [0, 0, 0]
intensity = [5, 5, 5]
inner_deg = 10
outer_deg = 30

[[lights]]
type = "directional"
direction = [0, -1, 0]
irradiance = [1, 1, 1]

[[lights]]
type = "sky"
radiance = [0.1, 0.2, 0.3]
"#;
    let s = load_toml_str(src, None, "t.toml", &LoadOptions::default()).unwrap();
    println!("{}", s.summary());
    assert_eq!(s.triangles.len(), 2);
    let (lo, hi) = (s.bounds.0.min(Vec3::splat(0.0)), s.bounds.1);
    assert!(
        close(lo, Vec3::new(-2.0, 0.0, -1.0), 1e-6) && hi.x == 2.0,
        "{:?}",
        s.bounds
    );
    for t in &s.triangles {
        assert!(close(
            (t[1] - t[0]).cross(t[2] - t[0]).normalize(),
            Vec3::Y,
            1e-6
        ));
    }
    assert_eq!(s.spheres.len(), 1);
    assert!(s.spheres[0].light.is_some());
    let kinds: Vec<&str> = s
        .lights
        .iter()
        .map(|l| match l {
            Light::Spot(_) => "spot",
            Light::Directional(_) => "directional",
            Light::Environment(_) => "sky",
            Light::Sphere(_) => "sphere",
            _ => "other",
        })
        .collect();
    assert_eq!(kinds, ["spot", "directional", "sky", "sphere"]);
    let Light::Spot(sp) = &s.lights[0] else {
        panic!()
    };
    assert!(close(sp.direction(), Vec3::NEG_Y, 1e-6));
    assert_eq!(s.cameras[0].position, Vec3::new(0.0, 1.0, 5.0));
    assert!((s.cameras[0].yfov - 40f32.to_radians()).abs() < 1e-6);
}

#[test]
fn mesh_shapes_with_transform_and_material_override() {
    let dir = asset("cornell-box");
    let src = r#"
[materials.grey]
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[shapes]]
type = "mesh"
file = "CornellBox-Original.obj"
transform = { translate = [10, 0, 0], scale = 2, rotate_axis = [0, 1, 0], rotate_deg = 90 }

[[shapes]]
type = "mesh"
file = "CornellBox-Original.obj"
material = "grey"
"#;
    let s = load_toml_str(src, Some(&dir), "t.toml", &LoadOptions::default()).unwrap();
    let n = s.triangles.len() / 2;
    let direct = load(
        &dir.join("CornellBox-Original.obj"),
        &LoadOptions::default(),
    );
    assert_eq!(n, direct.triangles.len());
    // First copy: v ↦ T R S v (scale 2, 90° about +Y, +10 X).
    let m = glam::Mat4::from_scale_rotation_translation(
        Vec3::splat(2.0),
        glam::Quat::from_rotation_y(PI / 2.0),
        Vec3::new(10.0, 0.0, 0.0),
    );
    for (a, b) in s.triangles[..n].iter().zip(&direct.triangles) {
        for k in 0..3 {
            assert!(close(a[k], m.transform_point3(b[k]), 1e-4));
        }
    }
    // Second copy: every triangle uses the override, and the file's light is dropped with it.
    assert!(
        s.triangle_info[n..]
            .iter()
            .all(|t| s.materials[t.material as usize].name == "grey" && t.light.is_none())
    );
    assert_eq!(s.emissive_triangle_count(), 2);
}
