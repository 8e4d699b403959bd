//! glTF features the sample models do not cover, on small documents written here: punctual
//! lights (directional, spot with cones and range) placed by rotated nodes, the radiometric
//! convention, KHR_materials_specular, doubleSided emitters, TEXCOORD_1 bindings, sampler wrap
//! modes, and the flat normal of a primitive without NORMAL.

mod common;

use base64::Engine;
use common::*;
use glam::{Quat, Vec2, Vec3};
use serde_json::json;
use veach_scene::{Filter, Light, LoadOptions, MaterialModel, WrapMode, load_gltf_slice};

/// One quad (two triangles, +Z facing) with UVs, and `extra` merged into the document.
fn doc(extra: serde_json::Value) -> Vec<u8> {
    let mut data = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 1., 1., 0., 0., 1., 0.] {
        data.extend_from_slice(&v.to_le_bytes());
    }
    for v in [0f32, 1., 1., 1., 1., 0., 0., 0.] {
        data.extend_from_slice(&v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        data.extend_from_slice(&i.to_le_bytes());
    }
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&data)
    );
    let mut d = json!({
        "asset": {"version": "2.0"},
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_1": 1}, "indices": 2, "material": 0}]}],
        "materials": [{}],
        "buffers": [{"uri": uri, "byteLength": data.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 32},
            {"buffer": 0, "byteOffset": 80, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    });
    merge(&mut d, extra);
    serde_json::to_vec(&d).unwrap()
}

fn merge(a: &mut serde_json::Value, b: serde_json::Value) {
    match (a, b) {
        (serde_json::Value::Object(a), serde_json::Value::Object(b)) => {
            for (k, v) in b {
                merge(a.entry(k).or_insert(serde_json::Value::Null), v);
            }
        }
        (a, b) => *a = b,
    }
}

#[test]
fn punctual_lights_follow_nodes_one_to_one() {
    // Nodes rotated 90° about +X: their local −Z axis, R_x(90°)·(0, 0, −1), is world +Y.
    let q = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let bytes = doc(json!({
        "extensionsUsed": ["KHR_lights_punctual"],
        "extensions": {"KHR_lights_punctual": {"lights": [
            {"type": "directional", "intensity": 3.0, "color": [1.0, 0.5, 0.25]},
            {"type": "spot", "intensity": 20.0, "range": 7.5, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}},
            {"type": "point", "intensity": 0.0}
        ]}},
        "scenes": [{"nodes": [0, 1, 2, 3]}],
        "nodes": [
            {"mesh": 0},
            {"rotation": [q.x, q.y, q.z, q.w], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"translation": [1, 2, 3], "rotation": [q.x, q.y, q.z, q.w], "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"extensions": {"KHR_lights_punctual": {"light": 2}}}
        ]
    }));
    let s = load_gltf_slice(&bytes, None, "lights.gltf", &LoadOptions::default()).unwrap();
    assert_eq!(
        s.lights.len(),
        2,
        "the zero-intensity point light is not a light"
    );
    let mut seen = 0;
    for l in &s.lights {
        match l {
            Light::Directional(d) => {
                assert!(
                    close(d.irradiance(), Vec3::new(3.0, 1.5, 0.75), 1e-6),
                    "1 lx ↦ 1 W/m²"
                );
                // wi points toward the light: against the direction of travel (+Y).
                assert!(close(d.wi(), Vec3::NEG_Y, 1e-6), "{}", d.wi());
                seen += 1;
            }
            Light::Spot(sp) => {
                assert!(
                    close(sp.intensity(), Vec3::splat(20.0), 1e-6),
                    "1 cd ↦ 1 W/sr"
                );
                assert!(close(sp.position(), Vec3::new(1.0, 2.0, 3.0), 1e-6));
                assert!(close(sp.direction(), Vec3::Y, 1e-6));
                let (ci, co) = sp.cos_cone_angles();
                assert!((ci - 0.2f32.cos()).abs() < 1e-6 && (co - 0.4f32.cos()).abs() < 1e-6);
                seen += 1;
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(seen, 2);
}

#[test]
fn specular_extension_double_sided_emission_and_texcoord_1() {
    let bytes = doc(json!({
        "extensionsUsed": ["KHR_materials_specular", "KHR_materials_emissive_strength"],
        "materials": [{
            "doubleSided": true,
            "emissiveFactor": [1.0, 0.5, 0.0],
            "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0], "metallicFactor": 0.25, "roughnessFactor": 0.75},
            "extensions": {
                "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.9, 0.8]},
                "KHR_materials_emissive_strength": {"emissiveStrength": 3.0}
            }
        }]
    }));
    let s = load_gltf_slice(&bytes, None, "spec.gltf", &LoadOptions::default()).unwrap();
    let m = &s.materials[0];
    assert!(m.double_sided);
    assert_eq!(
        m.model,
        MaterialModel::Ggx {
            base_color: Vec3::new(0.2, 0.4, 0.6),
            metallic: 0.25,
            roughness: 0.75,
            specular_factor: 0.5,
            specular_color: Vec3::new(1.0, 0.9, 0.8)
        }
    );
    assert_eq!(s.lights.len(), 2);
    for l in &s.lights {
        let Light::Triangle(t) = l else { panic!() };
        assert!(close(t.radiance(), Vec3::new(3.0, 1.5, 0.0), 1e-6));
        assert!(t.two_sided(), "doubleSided emitters emit from both faces");
    }
    // Only TEXCOORD_1 exists: TEXCOORD_0 is a copy of it. No NORMAL: the flat +Z normal.
    let info = &s.triangle_info[0];
    assert_eq!(info.uvs[0], info.uvs[1]);
    assert_eq!(
        info.uvs[1],
        [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0)
        ]
    );
    assert_eq!(info.normals, [Vec3::Z; 3]);
    let _ = s.triangle_bsdf(0, Vec2::new(0.25, 0.25));
}

#[test]
fn textures_samplers_and_tex_coord_sets() {
    // A 2 × 1 PNG: left texel sRGB 255 (linear 1), right sRGB 128 (linear ≈ 0.2158), in a
    // data URI, sampled with MIRRORED_REPEAT × CLAMP_TO_EDGE and NEAREST magnification.
    let mut png = Vec::new();
    let img =
        image::RgbaImage::from_raw(2, 1, vec![255, 255, 255, 255, 128, 128, 128, 255]).unwrap();
    image::DynamicImage::ImageRgba8(img)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let uri = format!(
        "data:image/png;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&png)
    );
    let bytes = doc(json!({
        "images": [{"uri": uri}],
        "samplers": [{"wrapS": 33648, "wrapT": 33071, "magFilter": 9728}],
        "textures": [{"source": 0, "sampler": 0}],
        "materials": [{
            "emissiveFactor": [1, 1, 1],
            "pbrMetallicRoughness": {
                "baseColorTexture": {"index": 0, "texCoord": 1},
                "metallicRoughnessTexture": {"index": 0}
            }
        }]
    }));
    let s = load_gltf_slice(&bytes, None, "tex.gltf", &LoadOptions::default()).unwrap();
    let m = &s.materials[0];
    let bc = m.base_color_texture.unwrap();
    let mr = m.metallic_roughness_texture.unwrap();
    assert_eq!(bc.tex_coord, 1);
    assert_eq!(mr.tex_coord, 0);
    assert_ne!(
        bc.texture, mr.texture,
        "sRGB and linear decodings are separate textures"
    );
    let t = &s.textures[bc.texture as usize];
    assert_eq!(
        (t.wrap_s, t.wrap_t, t.filter),
        (
            WrapMode::MirroredRepeat,
            WrapMode::ClampToEdge,
            Filter::Nearest
        )
    );
    let lin = |c: f32| ((c + 0.055) / 1.055).powf(2.4);
    assert!((t.sample(Vec2::new(0.25, 0.5)).x - 1.0).abs() < 1e-6);
    assert!((t.sample(Vec2::new(0.75, 0.5)).x - lin(128.0 / 255.0)).abs() < 1e-6);
    // Mirrored: u = 1.25 reads like 0.75; clamped: v = 7 reads the (only) row.
    assert_eq!(
        t.sample(Vec2::new(1.25, 7.0)),
        t.sample(Vec2::new(0.75, 0.5))
    );
    let tl = &s.textures[mr.texture as usize];
    assert!(
        (tl.sample(Vec2::new(0.75, 0.5)).x - 128.0 / 255.0).abs() < 1e-6,
        "data textures stay linear"
    );
    // Emission × emissive texture: none here, so the factor alone.
    assert!(
        s.lights
            .iter()
            .all(|l| matches!(l, Light::Triangle(t) if t.radiance() == Vec3::ONE))
    );
}
