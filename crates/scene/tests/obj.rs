//! OBJ + MTL: McGuire's Cornell box (directly and through its TOML wrapper) and small
//! in-memory files for the MTL mapping, polygons, negative indices and missing files.

mod common;

use std::f32::consts::PI;

use common::*;
use glam::Vec3;
use veach_scene::{Light, LoadOptions, MaterialModel, load_obj_str};

/// Triangles a fan triangulation of the OBJ's faces gives (Σ (n − 2)), counted from the text.
fn obj_triangles(src: &str) -> usize {
    src.lines()
        .filter_map(|l| l.trim().strip_prefix("f "))
        .map(|f| f.split_whitespace().count() - 2)
        .sum()
}

#[test]
fn cornell_box_obj() {
    let path = asset("cornell-box/CornellBox-Original.obj");
    let src = std::fs::read_to_string(&path).unwrap();
    let s = load(&path, &LoadOptions::default());
    println!("CornellBox-Original.obj:\n{}", s.summary());
    assert_eq!(
        s.triangles.len() + s.stats.degenerate_triangles,
        obj_triangles(&src)
    );
    assert_eq!(s.stats.degenerate_triangles, 0);
    // Bounds as SOURCE.md states them: x ∈ [-1.02, 1], y ∈ [0, 1.99], z ∈ [-1.04, 0.99].
    assert!(
        close(s.bounds.0, Vec3::new(-1.02, 0.0, -1.04), 1e-5),
        "{:?}",
        s.bounds
    );
    assert!(
        close(s.bounds.1, Vec3::new(1.0, 1.99, 0.99), 1e-5),
        "{:?}",
        s.bounds
    );
    // The light: one quad (2 triangles) with Ke 17 12 4, facing down into the box.
    assert_eq!(s.emissive_triangle_count(), 2);
    assert_eq!(s.lights.len(), 2);
    for l in &s.lights {
        let Light::Triangle(t) = l else { panic!() };
        assert_eq!(t.radiance(), Vec3::new(17.0, 12.0, 4.0));
        assert!(!t.two_sided());
        assert!(
            t.normal().y < -0.99,
            "the light must face down: {}",
            t.normal()
        );
    }
    // Kd → Lambert (Ks is 0 everywhere).
    let red = s.materials.iter().find(|m| m.name == "leftWall").unwrap();
    assert_eq!(
        red.model,
        MaterialModel::Lambert {
            albedo: Vec3::new(0.63, 0.065, 0.05)
        }
    );
    // No camera in the OBJ: the framing camera looks at the box from above its front (+Z),
    // three-quarter view (see `Camera::frame_bounds_fov`), and sees all of it.
    let c = &s.cameras[0];
    assert!(c.is_auto_framed());
    assert!(c.forward.z < 0.0 && c.forward.y < 0.0 && c.forward.x < 0.0);
    assert!(c.position.z > 0.99 && c.position.y > 1.0);
    assert!((c.yfov - 40f32.to_radians()).abs() < 1e-6);
    for v in s.triangles.iter().flatten() {
        let d = *v - c.position;
        let z = d.dot(c.forward);
        let t = (0.5 * c.yfov).tan();
        assert!(
            z > 0.0
                && (d.dot(c.up) / z).abs() <= t + 1e-4
                && (d.dot(c.right()) / z).abs() <= t + 1e-4
        );
    }
}

#[test]
fn cornell_box_toml_wrapper() {
    let s = load(&asset("cornell-box/scene.toml"), &LoadOptions::default());
    println!("cornell-box/scene.toml:\n{}", s.summary());
    assert_eq!(s.cameras.len(), 1);
    let c = &s.cameras[0];
    assert_eq!(c.position, Vec3::new(0.0, 1.0, 3.9));
    assert!(close(c.forward, Vec3::NEG_Z, 1e-6));
    assert!((c.yfov - 39.3f32.to_radians()).abs() < 1e-6);
    assert_eq!(s.emissive_triangle_count(), 2);
    let direct = load(
        &asset("cornell-box/CornellBox-Original.obj"),
        &LoadOptions::default(),
    );
    assert_eq!(s.triangles, direct.triangles);
}

#[test]
fn mtl_mapping_polygons_and_negative_indices() {
    let dir = std::env::temp_dir().join(format!("veach-scene-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl shiny\nKd 0.2 0.3 0.4\nKs 0.5 0.5 0.5\nNs 98\n\nnewmtl lamp\nKd 0 0 0\nKe 2 2 2\nmap_Bump nothing.png\n",
    )
    .unwrap();
    let obj = "mtllib m.mtl\n\
        v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\n\
        usemtl shiny\n\
        f 1 2 3 5 4\n\
        usemtl lamp\n\
        f -5 -4 -3 -2\n";
    let s = load_obj_str(obj, Some(&dir), "inline.obj", &LoadOptions::default()).unwrap();
    assert_eq!(s.triangles.len(), 3 + 2, "pentagon fan + quad");
    let shiny = s.materials.iter().find(|m| m.name == "shiny").unwrap();
    let a = (2.0f32 / 100.0).sqrt();
    assert_eq!(
        shiny.model,
        MaterialModel::Ward {
            rho_d: Vec3::new(0.2, 0.3, 0.4),
            rho_s: Vec3::splat(0.5),
            alpha_x: a,
            alpha_y: a
        }
    );
    // The quad emits 2 W m⁻² sr⁻¹ from its front (+Z) face: power π L A = 2π.
    let power: f32 = s.lights.iter().map(Light::power).sum();
    let lum = veach_lights::luminance(Vec3::splat(2.0));
    assert!((power - PI * lum * 1.0).abs() < 1e-4, "{power}");
    assert!(s.stats.warnings.iter().any(|w| w.contains("map_Bump")));
    // Without the MTL: a warning and the grey default.
    std::fs::remove_file(dir.join("m.mtl")).unwrap();
    let s = load_obj_str(obj, Some(&dir), "inline.obj", &veach_scene_sky()).unwrap();
    assert!(
        s.stats.warnings.iter().any(|w| w.contains("not found")),
        "{:?}",
        s.stats.warnings
    );
    assert!(s.materials.iter().all(|m| m.model
        == MaterialModel::Lambert {
            albedo: Vec3::splat(0.5)
        }));
    // Nothing emits: without a sky it loads unlit, with a warning naming the file.
    let s = load_obj_str(obj, Some(&dir), "inline.obj", &LoadOptions::default()).unwrap();
    assert!(!s.has_lights() && s.lights.is_empty());
    assert!(
        s.stats.warnings.contains(
            &"inline.obj: the scene has no light source (nothing in it emits light)".to_owned()
        ),
        "{:?}",
        s.stats.warnings
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn veach_scene_sky() -> LoadOptions {
    with_sky()
}

#[test]
fn obj_uvs_are_flipped_to_gltf_convention() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    let s = load_obj_str(obj, None, "uv.obj", &with_sky()).unwrap();
    let uv = s.triangle_info[0].uvs[0];
    assert_eq!(
        uv,
        [
            glam::Vec2::new(0.0, 1.0),
            glam::Vec2::new(1.0, 1.0),
            glam::Vec2::new(0.0, 0.0)
        ]
    );
}
