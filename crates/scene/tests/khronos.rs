//! The Khronos glTF 2.0 sample models in tests/data/khronos: every supported one loads to what
//! its JSON says (computed independently in `common`), conventions (UVs, node transforms,
//! winding under negative scale) hold, and files requiring unsupported extensions are refused.

mod common;

use common::*;
use glam::{Vec2, Vec3};
use veach_scene::{Light, LoadOptions, MaterialModel, SceneError};

/// Every supported model in the test data, with whether it has a light of its own.
const SUPPORTED: &[(&str, bool)] = &[
    ("Box/glTF/Box.gltf", false),
    ("Box/glTF-Binary/Box.glb", false),
    ("Box/glTF-Embedded/Box.gltf", false),
    ("BoxInterleaved/glTF-Binary/BoxInterleaved.glb", false),
    ("BoxTextured/glTF/BoxTextured.gltf", false),
    ("Box With Spaces/glTF/Box With Spaces.gltf", false),
    ("Triangle/glTF-Embedded/Triangle.gltf", false),
    (
        "TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf",
        false,
    ),
    (
        "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
        false,
    ),
    ("SimpleMeshes/glTF/SimpleMeshes.gltf", false),
    ("SimpleInstancing/glTF/SimpleInstancing.gltf", false),
    ("MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf", false),
    ("Cameras/glTF/Cameras.gltf", false),
    ("MultipleScenes/glTF/MultipleScenes.gltf", false),
    (
        "TextureCoordinateTest/glTF/TextureCoordinateTest.gltf",
        false,
    ),
    ("OrientationTest/glTF/OrientationTest.gltf", false),
    ("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb", false),
    ("TwoSidedPlane/glTF/TwoSidedPlane.gltf", false),
    ("EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf", true),
    ("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf", true),
    ("MultiUVTest/glTF/MultiUVTest.gltf", true),
    (
        "MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb",
        false,
    ),
];

#[test]
fn every_supported_model_loads_as_its_json_says() {
    let mut slowest = (0.0, "");
    for &(rel, lit) in SUPPORTED {
        let path = khronos(rel);
        let d = gltf_json(&path);
        let e = expected(&d);
        let scene = load(&path, &with_sky());
        let st = &scene.stats;
        assert_eq!(
            scene.triangles.len() + st.degenerate_triangles,
            e.triangles,
            "{rel}: triangle count"
        );
        assert_eq!(scene.triangles.len(), scene.triangle_info.len(), "{rel}");
        assert_eq!(
            st.skipped_primitives, e.skipped_primitives,
            "{rel}: skipped primitives"
        );
        let count = |f: fn(&Light) -> bool| scene.lights.iter().filter(|l| f(l)).count();
        assert_eq!(
            count(|l| matches!(l, Light::Point(_))),
            e.point_lights,
            "{rel}: point lights"
        );
        assert_eq!(
            count(|l| matches!(l, Light::Spot(_))),
            e.spot_lights,
            "{rel}: spot lights"
        );
        assert_eq!(
            count(|l| matches!(l, Light::Directional(_))),
            e.directional_lights,
            "{rel}"
        );
        assert_eq!(
            count(|l| matches!(l, Light::Environment(_))),
            1,
            "{rel}: the sky"
        );
        let emissive = scene.emissive_triangle_count();
        assert_eq!(
            count(|l| matches!(l, Light::Triangle(_))),
            emissive,
            "{rel}"
        );
        // Untextured emitters all become lights (none is degenerate in these files);
        // textured ones only where the texture is not black under the triangle.
        assert!(
            emissive >= e.emissive_triangles - e.textured_emissive_triangles
                && emissive <= e.emissive_triangles,
            "{rel}: {emissive} emissive triangles, expected {} ({} textured)",
            e.emissive_triangles,
            e.textured_emissive_triangles
        );
        let perspective = scene
            .cameras
            .iter()
            .filter(|c| c.name != "auto-framed")
            .count();
        assert_eq!(perspective, e.perspective_cameras, "{rel}: cameras");
        assert!(!scene.cameras.is_empty());
        if let Some((lo, hi)) = e.bounds {
            let (slo, shi) = scene.bounds;
            let tol = 1e-4 * (1.0 + (hi - lo).max_element());
            assert!(
                slo.cmpge(lo - tol).all() && shi.cmple(hi + tol).all(),
                "{rel}: bounds {slo}..{shi} not within {lo}..{hi}"
            );
        }
        for (t, info) in scene.triangles.iter().zip(&scene.triangle_info) {
            assert!(t.iter().all(|v| v.is_finite()));
            assert!(info.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-3));
            assert!((info.material as usize) < scene.materials.len());
        }
        let ms = st.load_time.as_secs_f64() * 1e3;
        println!(
            "{rel}: {} triangles, {} lights, {ms:.1} ms",
            scene.triangles.len(),
            scene.lights.len()
        );
        if ms > slowest.0 {
            slowest = (ms, rel);
        }
        // Without the sky, a file is lit exactly when it says so ...
        let mut unlit = scene.clone();
        unlit.lights.retain(|l| !matches!(l, Light::Environment(_)));
        assert_eq!(unlit.has_lights(), lit, "{rel}");
        assert!(scene.has_lights(), "{rel}: the sky lights it");
        // ... and one without a light loads without a sky too, with a warning.
        if !lit {
            let dark = load(&path, &LoadOptions::default());
            assert!(!dark.has_lights() && dark.lights.is_empty(), "{rel}");
            assert!(
                dark.stats
                    .warnings
                    .iter()
                    .any(|w| w
                        .ends_with(": the scene has no light source (nothing in it emits light)")),
                "{rel}: {:?}",
                dark.stats.warnings
            );
        }
    }
    println!("slowest: {} ({:.1} ms)", slowest.1, slowest.0);
}

#[test]
fn axis_aligned_models_have_exact_bounds() {
    for rel in [
        "Box/glTF/Box.gltf",
        "Box/glTF-Binary/Box.glb",
        "BoxInterleaved/glTF-Binary/BoxInterleaved.glb",
        "Triangle/glTF-Embedded/Triangle.gltf",
        "SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf",
        "SimpleMeshes/glTF/SimpleMeshes.gltf",
        "EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf",
    ] {
        let path = khronos(rel);
        let e = expected(&gltf_json(&path));
        let (lo, hi) = e.bounds.unwrap();
        let s = load(&path, &with_sky());
        assert!(
            close(s.bounds.0, lo, 1e-5) && close(s.bounds.1, hi, 1e-5),
            "{rel}: {:?} vs {lo}..{hi}",
            s.bounds
        );
    }
}

#[test]
fn box_variants_are_identical() {
    let a = load(&khronos("Box/glTF/Box.gltf"), &with_sky());
    for rel in ["Box/glTF-Binary/Box.glb", "Box/glTF-Embedded/Box.gltf"] {
        let b = load(&khronos(rel), &with_sky());
        assert_eq!(a.triangles, b.triangles, "{rel}");
        assert_eq!(a.triangle_info, b.triangle_info, "{rel}");
    }
    assert_eq!(a.triangles.len(), 12);
    assert!(
        close(a.bounds.0, Vec3::splat(-0.5), 1e-6) && close(a.bounds.1, Vec3::splat(0.5), 1e-6)
    );
    // The box's normals point outward, and counter-clockwise is the front face.
    for (t, info) in a.triangles.iter().zip(&a.triangle_info) {
        let g = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        let c = (t[0] + t[1] + t[2]) / 3.0;
        assert!(g.dot(c) > 0.0 && g.dot(info.normals[0]) > 0.99);
    }
}

#[test]
fn triangle_without_indices_matches_indexed_triangle() {
    let a = load(
        &khronos("Triangle/glTF-Embedded/Triangle.gltf"),
        &with_sky(),
    );
    let b = load(
        &khronos("TriangleWithoutIndices/glTF/TriangleWithoutIndices.gltf"),
        &with_sky(),
    );
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.triangles, vec![[Vec3::ZERO, Vec3::X, Vec3::Y]]);
    // No NORMAL attribute: the flat face normal, +Z for counter-clockwise (0,0,0),(1,0,0),(0,1,0).
    assert_eq!(a.triangle_info[0].normals, [Vec3::Z; 3]);
}

#[test]
fn sparse_accessor_substitutes_values() {
    let path = khronos("SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf");
    let s = load(&path, &with_sky());
    // Base data lies in y = 0 .. 1 (two rows); the three sparse values lift vertices to y = 4,
    // as the accessor's max (which is after substitution) says.
    let d = gltf_json(&path);
    let max_y = d["accessors"][1]["max"][1].as_f64().unwrap() as f32;
    assert_eq!(max_y, 4.0);
    assert_eq!(s.bounds.1.y, max_y);
    let lifted = s.triangles.iter().flatten().filter(|v| v.y > 1.5).count();
    assert!(lifted > 0);
}

#[test]
fn shared_mesh_and_instances() {
    let s = load(&khronos("SimpleMeshes/glTF/SimpleMeshes.gltf"), &with_sky());
    assert_eq!(s.triangles.len(), 2);
    assert_eq!(
        s.triangles[1][0] - s.triangles[0][0],
        Vec3::X,
        "second node is translated by +X"
    );

    let path = khronos("SimpleInstancing/glTF/SimpleInstancing.gltf");
    let s = load(&path, &with_sky());
    assert_eq!(s.triangles.len(), 125 * 12);
    // TRANSLATION spans 0..10 and SCALE 1..2 for a unit cube: the union reaches at least 10.
    assert!(s.bounds.1.max_element() > 10.0 && s.bounds.0.min_element() > -3.0);
}

#[test]
fn primitive_modes() {
    let s = load(
        &khronos("MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf"),
        &with_sky(),
    );
    assert_eq!(
        s.stats.skipped_primitives, 4,
        "points, lines, line loop, line strip"
    );
    assert!(
        s.stats
            .warnings
            .iter()
            .any(|w| w.contains("Points primitives are skipped"))
    );
    // Triangles, strip and fan are all the same square facing +Z: every face normal is +Z.
    for t in &s.triangles {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        assert!(n.z > 0.999, "{n}");
    }
}

#[test]
fn cameras_follow_their_nodes() {
    let path = khronos("Cameras/glTF/Cameras.gltf");
    let d = gltf_json(&path);
    let s = load(&path, &with_sky());
    assert_eq!(s.cameras.len(), 1, "the orthographic camera is skipped");
    assert!(s.stats.warnings.iter().any(|w| w.contains("orthographic")));
    let c = &s.cameras[0];
    let yfov = d["cameras"][0]["perspective"]["yfov"].as_f64().unwrap() as f32;
    let aspect = d["cameras"][0]["perspective"]["aspectRatio"]
        .as_f64()
        .unwrap() as f32;
    assert_eq!(c.yfov, yfov);
    assert_eq!(c.aspect, Some(aspect));
    assert_eq!(c.position, Vec3::new(0.5, 0.5, 3.0));
    assert_eq!(c.forward, Vec3::NEG_Z);
    assert_eq!(c.up, Vec3::Y);

    // MultiUVTest's camera sits under a rotated, translated parent.
    let path = khronos("MultiUVTest/glTF/MultiUVTest.gltf");
    let d = gltf_json(&path);
    let e = expected(&d);
    let s = load(&path, &LoadOptions::default());
    let w = e.world[0].unwrap();
    let c = &s.cameras[0];
    assert!(close(c.position, w.transform_point3(Vec3::ZERO), 1e-5));
    assert!(close(
        c.forward,
        w.transform_vector3(Vec3::NEG_Z).normalize(),
        1e-5
    ));
    // It looks at the cube at the origin.
    assert!(c.forward.dot(-c.position.normalize()) > 0.99);
}

#[test]
fn default_scene_is_loaded() {
    let path = khronos("MultipleScenes/glTF/MultipleScenes.gltf");
    let s = load(&path, &with_sky());
    // "scene": 1 holds the square (2 triangles), scene 0 the triangle.
    assert_eq!(s.triangles.len(), 2);
}

#[test]
fn texture_coordinates_follow_gltf_convention() {
    let path = khronos("TextureCoordinateTest/glTF/TextureCoordinateTest.gltf");
    let s = load(&path, &with_sky());
    // The "TopRight" square spans x, y ∈ [0.2, 1.2]; its texture coordinates u ∈ [0.6, 1],
    // v ∈ [0, 0.4]: its top-right corner (1.2, 1.2) reads the image's top-right corner, (1, 0)
    // in glTF's convention (v down). Likewise its bottom-left corner reads (0.6, 0.4).
    let mut found = [false; 2];
    for (t, info) in s.triangles.iter().zip(&s.triangle_info) {
        for (&p, &uv) in t.iter().zip(&info.uvs[0]) {
            if (p.truncate() - Vec2::new(1.2, 1.2)).length() < 1e-4 {
                assert!((uv - Vec2::new(1.0, 0.0)).length() < 1e-4, "{uv}");
                found[0] = true;
            }
            if (p.truncate() - Vec2::new(0.2, 0.2)).length() < 1e-4 {
                assert!((uv - Vec2::new(0.6, 0.4)).length() < 1e-4, "{uv}");
                found[1] = true;
            }
        }
    }
    assert_eq!(found, [true, true]);
    // The texture's first row is the image's top row: the texel at uv ≈ (0, 0) is the
    // image's pixel (0, 0), decoded from sRGB.
    let binding = s
        .materials
        .iter()
        .find_map(|m| m.base_color_texture)
        .expect("a base colour texture");
    let tex = &s.textures[binding.texture as usize];
    let img = image::open(khronos(
        "TextureCoordinateTest/glTF/TextureCoordinateTemplate.png",
    ))
    .unwrap()
    .to_rgba8();
    let (w, h) = img.dimensions();
    assert_eq!((tex.width, tex.height), (w, h));
    for (px, py) in [(0, 0), (w - 1, 0), (0, h - 1), (w / 3, h / 5)] {
        let p = img.get_pixel(px, py);
        let srgb = |c: u8| {
            let c = c as f32 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let uv = Vec2::new((px as f32 + 0.5) / w as f32, (py as f32 + 0.5) / h as f32);
        let t = tex.sample(uv);
        assert!(
            (t.x - srgb(p[0])).abs() < 1e-5 && (t.y - srgb(p[1])).abs() < 1e-5,
            "({px},{py})"
        );
        assert!((t.w - p[3] as f32 / 255.0).abs() < 1e-5);
    }
}

#[test]
fn orientation_test_arrows_point_at_their_targets() {
    let path = khronos("OrientationTest/glTF/OrientationTest.gltf");
    let d = gltf_json(&path);
    let e = expected(&d);
    let s = load(&path, &with_sky());
    let nodes = d["nodes"].as_array().unwrap();
    for (ni, n) in nodes.iter().enumerate() {
        let name = n["name"].as_str().unwrap();
        let Some(suffix) = name.strip_prefix("Arrow") else {
            continue;
        };
        let mat_name = format!("Mat{suffix}");
        let target = nodes
            .iter()
            .find(|t| t["name"] == format!("Target{suffix}").as_str())
            .unwrap();
        let tmesh = target["mesh"].as_u64().unwrap() as usize;
        let pos = d["meshes"][tmesh]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        let acc = &d["accessors"][pos];
        let v = |k: &str, i: usize| acc[k][i].as_f64().unwrap() as f32;
        let (tlo, thi) = (
            Vec3::new(v("min", 0), v("min", 1), v("min", 2)),
            Vec3::new(v("max", 0), v("max", 1), v("max", 2)),
        );
        let tcenter = 0.5 * (tlo + thi);
        let origin = e.world[ni].unwrap().transform_point3(Vec3::ZERO);
        // The arrow's vertices: its material's, outside the target's box.
        let inside = |p: Vec3| p.cmpge(tlo - 1e-3).all() && p.cmple(thi + 1e-3).all();
        let arrow: Vec<Vec3> = s
            .triangles
            .iter()
            .zip(&s.triangle_info)
            .filter(|(_, info)| s.materials[info.material as usize].name == mat_name)
            .flat_map(|(t, _)| t.iter().copied())
            .filter(|p| !inside(*p))
            .collect();
        // The far end of the arrow: the centroid of its vertices near the maximum distance.
        let far = arrow
            .iter()
            .map(|p| (*p - origin).length())
            .fold(0.0, f32::max);
        let end: Vec<Vec3> = arrow
            .iter()
            .copied()
            .filter(|p| (*p - origin).length() > 0.9 * far)
            .collect();
        let tip = end.iter().copied().sum::<Vec3>() / end.len() as f32;
        let angle = (tip - origin)
            .normalize()
            .dot((tcenter - origin).normalize())
            .acos()
            .to_degrees();
        println!("{name}: {angle:.2} deg; tip {tip} target {tcenter} origin {origin}");
        assert!(
            angle < 5.0,
            "{name}: arrow misses its target by {angle:.1}°"
        );
    }
}

#[test]
fn negative_scale_keeps_counter_clockwise_front_faces() {
    let s = load(
        &khronos("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb"),
        &with_sky(),
    );
    assert!(s.triangles.len() > 100);
    let mut agree = 0;
    for (t, info) in s.triangles.iter().zip(&s.triangle_info) {
        let g = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        let n = (info.normals[0] + info.normals[1] + info.normals[2]).normalize();
        if g.dot(n) > 0.0 {
            agree += 1;
        }
    }
    // The file's normals face the front of every (counter-clockwise) face; a loader that did
    // not flip the winding under the mirrored nodes would disagree on their triangles.
    assert_eq!(agree, s.triangles.len());
}

#[test]
fn two_sided_plane_and_material_factors() {
    let s = load(
        &khronos("TwoSidedPlane/glTF/TwoSidedPlane.gltf"),
        &with_sky(),
    );
    assert!(s.materials.iter().all(|m| m.double_sided));

    let path = khronos("MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb");
    let d = gltf_json(&path);
    let s = load(&path, &with_sky());
    for (i, m) in d["materials"].as_array().unwrap().iter().enumerate() {
        let pbr = &m["pbrMetallicRoughness"];
        let MaterialModel::Ggx {
            metallic,
            roughness,
            base_color,
            ..
        } = s.materials[i].model
        else {
            panic!("not ggx");
        };
        assert_eq!(
            metallic,
            pbr.get("metallicFactor")
                .map_or(1.0, |v| v.as_f64().unwrap() as f32)
        );
        assert_eq!(
            roughness,
            pbr.get("roughnessFactor")
                .map_or(1.0, |v| v.as_f64().unwrap() as f32)
        );
        let bc = pbr
            .get("baseColorFactor")
            .map_or(1.0, |v| v[0].as_f64().unwrap() as f32);
        assert_eq!(base_color.x, bc);
    }
}

#[test]
fn emissive_strength_multiplies_the_factor() {
    let path = khronos("EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf");
    let d = gltf_json(&path);
    let s = load(&path, &LoadOptions::default());
    println!("EmissiveStrengthTest:\n{}", s.summary());
    let mut strengths = Vec::new();
    for l in &s.lights {
        let Light::Triangle(t) = l else {
            panic!("only triangle lights")
        };
        let r = t.radiance();
        // emissiveFactor (0.1, 0.5, 0.9) × strength ∈ {1, 2, 4, 8, 16}
        let k = r.x / 0.1;
        assert!(close(r, Vec3::new(0.1, 0.5, 0.9) * k, 1e-4 * k), "{r}");
        assert!(!t.two_sided());
        strengths.push((k + 0.5) as u32);
    }
    strengths.sort();
    strengths.dedup();
    assert_eq!(strengths, vec![1, 2, 4, 8, 16]);
    assert_eq!(s.lights.len(), expected(&d).emissive_triangles);
    // One-sided emitters emit on the side of their (outward) geometric normal.
    for (t, info) in s.triangles.iter().zip(&s.triangle_info) {
        if let Some(li) = info.light {
            let Light::Triangle(tl) = &s.lights[li as usize] else {
                unreachable!()
            };
            let g = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
            assert!(close(tl.normal(), g, 1e-5));
        }
    }
}

#[test]
fn lights_punctual_lamp() {
    let path = khronos("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf");
    let d = gltf_json(&path);
    let s = load(&path, &LoadOptions::default());
    println!("LightsPunctualLamp:\n{}", s.summary());
    let defs = d["extensions"]["KHR_lights_punctual"]["lights"]
        .as_array()
        .unwrap();
    let points: Vec<_> = s
        .lights
        .iter()
        .filter_map(|l| match l {
            Light::Point(p) => Some(p),
            _ => None,
        })
        .collect();
    assert_eq!(points.len(), 5);
    // 1 cd ↦ 1 W/sr: intensity × colour, at each node's translation (the matrices' 4th column).
    let nodes = d["nodes"].as_array().unwrap();
    for (p, n) in points.iter().zip(
        nodes
            .iter()
            .filter(|n| n["extensions"]["KHR_lights_punctual"].is_object()),
    ) {
        let l = &defs[n["extensions"]["KHR_lights_punctual"]["light"]
            .as_u64()
            .unwrap() as usize];
        let c = l.get("color").map_or(Vec3::ONE, |c| {
            Vec3::new(
                c[0].as_f64().unwrap() as f32,
                c[1].as_f64().unwrap() as f32,
                c[2].as_f64().unwrap() as f32,
            )
        });
        let i = l["intensity"].as_f64().unwrap() as f32;
        assert!(close(p.intensity(), c * i, 1e-4 * i));
        let m = &n["matrix"];
        let t = Vec3::new(
            m[12].as_f64().unwrap() as f32,
            m[13].as_f64().unwrap() as f32,
            m[14].as_f64().unwrap() as f32,
        );
        assert!(close(p.position(), t, 1e-5));
    }
    // The emissive texture (doubleSided materials) lights some triangles, two-sided.
    assert!(s.emissive_triangle_count() > 0);
    assert!(
        s.lights
            .iter()
            .any(|l| matches!(l, Light::Triangle(t) if t.two_sided()))
    );
    assert!(
        s.stats
            .warnings
            .iter()
            .any(|w| w.contains("KHR_materials_transmission"))
    );
    assert!(s.stats.load_time.as_secs_f64() < 10.0);
}

#[test]
fn multi_uv_emissive_texture_uses_texcoord_1() {
    let s = load(
        &khronos("MultiUVTest/glTF/MultiUVTest.gltf"),
        &LoadOptions::default(),
    );
    // The emissive texture reads TEXCOORD_1, which spans [0, 0.25]² of uv1.png; the lights'
    // radiance is the texture's mean over that footprint, so not every face has the same.
    assert_eq!(s.materials[0].base_color_texture.unwrap().tex_coord, 0);
    assert!(s.emissive_triangle_count() > 0);
    for info in &s.triangle_info {
        assert!(info.uvs[1].iter().all(|uv| uv.max_element() <= 0.25 + 1e-6));
        assert_ne!(info.uvs[0], info.uvs[1]);
    }
}

#[test]
fn unsupported_required_extensions_are_refused() {
    for (rel, ext) in [
        ("Box/glTF-Draco/Box.gltf", "KHR_draco_mesh_compression"),
        ("Duck/glTF-Quantized/Duck.gltf", "KHR_mesh_quantization"),
        ("UnlitTest/glTF-Binary/UnlitTest.glb", "KHR_materials_unlit"),
        (
            "IridescenceSuzanne/glTF-Binary/IridescenceSuzanne.glb",
            "KHR_materials_iridescence",
        ),
    ] {
        let err = veach_scene::load(&khronos(rel), &with_sky()).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(&err, SceneError::UnsupportedExtension { extension, .. } if extension == ext),
            "{rel}: {msg}"
        );
        assert!(
            msg.contains(ext) && msg.contains(rel.rsplit('/').next().unwrap()),
            "{msg}"
        );
        assert!(!msg.contains('\n'));
        println!("{msg}");
    }
}
