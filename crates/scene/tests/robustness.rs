//! Bad input never panics: degenerate and NaN triangles are dropped and counted, malformed
//! glTF and OBJ give one-line errors, and the third-party corpora of invalid files (in
//! tests/data/bad-input) load or fail cleanly.

mod common;

use std::path::Path;

use common::*;
use veach_scene::{LoadOptions, load_gltf_slice, load_obj_str};

#[test]
fn degenerate_and_nan_triangles_are_dropped_and_counted() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv nan 0 0\nv 1e39 0 0\n\
        f 1 2 3\nf 1 2 4\nf 1 1 3\nf 5 2 3\nf 6 2 3\n";
    let s = load_obj_str(obj, None, "deg.obj", &with_sky()).unwrap();
    assert_eq!(s.triangles.len(), 1);
    assert_eq!(s.stats.degenerate_triangles, 4);
    assert!(
        s.stats
            .warnings
            .iter()
            .any(|w| w.contains("dropped 4 degenerate")),
        "{:?}",
        s.stats.warnings
    );
}

#[test]
fn no_light_is_a_warning_and_a_sky_lights_it() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let warning = "dark.obj: the scene has no light source (nothing in it emits light)";
    let s = load_obj_str(obj, None, "dark.obj", &LoadOptions::default()).unwrap();
    assert!(!s.has_lights());
    assert!(s.lights.is_empty());
    assert_eq!(s.triangles.len(), 1);
    assert!(
        s.stats.warnings.iter().any(|w| w == warning),
        "{:?}",
        s.stats.warnings
    );
    // The library names no command-line flag: what to light it with is the caller's choice.
    assert!(s.stats.warnings.iter().all(|w| !w.contains("--")));

    // A sky at load time lights it, without the warning ...
    let lit = load_obj_str(obj, None, "dark.obj", &with_sky()).unwrap();
    assert!(lit.has_lights());
    assert_eq!(lit.lights.len(), 1);
    assert!(lit.stats.warnings.iter().all(|w| w != warning));
    // ... and a sky added afterwards is the same light.
    let mut later = s.clone();
    later.add_sky(with_sky().sky.unwrap());
    assert!(later.has_lights());
    assert_eq!(format!("{:?}", later.lights), format!("{:?}", lit.lights));

    // An emitter of zero power is not a light either.
    let z = veach_scene::load_toml_str(
        "[[lights]]\ntype = \"point\"\nposition = [0,0,0]\nintensity = [0,0,0]\n",
        None,
        "z.toml",
        &LoadOptions::default(),
    )
    .unwrap();
    assert!(!z.has_lights());
    assert!(
        z.stats
            .warnings
            .iter()
            .any(|w| w == "z.toml: the scene has no light source (nothing in it emits light)"),
        "{:?}",
        z.stats.warnings
    );
    // Nor is one whose power underflows to zero (a light in the list, but none that a
    // power-proportional sampler can pick): luminance(1e-45, 0, 0) rounds to 0 in f32.
    let tiny = veach_scene::load_toml_str(
        "[[lights]]\ntype = \"point\"\nposition = [0,0,0]\nintensity = [1e-45,0,0]\n",
        None,
        "tiny.toml",
        &LoadOptions::default(),
    )
    .unwrap();
    assert!(!tiny.lights.is_empty() && !tiny.has_lights());
    assert!(
        tiny.stats
            .warnings
            .iter()
            .any(|w| w.contains("no light source")),
        "{:?}",
        tiny.stats.warnings
    );
}

/// A glTF document with one triangle in a base64 buffer, with `patch` applied to its JSON.
fn gltf_with(patch: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    use base64::Engine;
    let mut data = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        data.extend_from_slice(&v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        data.extend_from_slice(&i.to_le_bytes());
    }
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&data)
    );
    let mut d = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"uri": uri, "byteLength": 44}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 8}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}
        ]
    });
    patch(&mut d);
    serde_json::to_vec(&d).unwrap()
}

fn gltf_err(bytes: &[u8]) -> String {
    match load_gltf_slice(bytes, None, "t.gltf", &with_sky()) {
        Ok(s) => panic!("expected an error, got {} triangles", s.triangles.len()),
        Err(e) => {
            let m = e.to_string();
            assert!(m.starts_with("t.gltf"), "{m}");
            assert!(!m.contains('\n'), "{m}");
            m
        }
    }
}

#[test]
fn malformed_gltf_is_refused_cleanly() {
    // The reference document loads.
    let s = load_gltf_slice(&gltf_with(|_| {}), None, "t.gltf", &with_sky()).unwrap();
    assert_eq!(s.triangles.len(), 1);

    let m = gltf_err(&gltf_with(|d| d["accessors"][0]["count"] = 4.into()));
    assert!(m.contains("exceeds bufferView"), "{m}");
    let m = gltf_err(&gltf_with(|d| {
        d["accessors"][0]["count"] = 4_000_000_000u64.into()
    }));
    assert!(m.contains("accessor 0"), "{m}");
    let m = gltf_err(&gltf_with(|d| {
        d["bufferViews"][0]["byteLength"] = 1000.into()
    }));
    assert!(m.contains("exceeds buffer"), "{m}");
    let m = gltf_err(&gltf_with(|d| d["buffers"][0]["byteLength"] = 1000.into()));
    assert!(m.contains("declares 1000 bytes"), "{m}");
    let m = gltf_err(&gltf_with(|d| d["nodes"][0]["mesh"] = 7.into()));
    assert!(m.contains("invalid glTF"), "{m}");
    let m = gltf_err(&gltf_with(|d| {
        d["accessors"][0]["componentType"] = 5123.into()
    }));
    assert!(m.contains("POSITION"), "{m}");
    let m = gltf_err(&gltf_with(|d| {
        let bad = serde_json::json!({"bufferView": 0, "byteOffset": 12, "componentType": 5125, "count": 3, "type": "SCALAR"});
        d["accessors"][1] = bad;
    }));
    assert!(m.contains("out of range"), "{m}");
    let m = gltf_err(&gltf_with(|d| d["asset"]["version"] = "1.0".into()));
    assert!(m.contains("version"), "{m}");
    let m = gltf_err(&gltf_with(|d| {
        d["extensionsRequired"] = serde_json::json!(["KHR_texture_transform"])
    }));
    assert!(
        m.contains("requires the glTF extension KHR_texture_transform"),
        "{m}"
    );
    let m = gltf_err(b"{ not json");
    assert!(m.contains("JSON"), "{m}");
    let m = gltf_err(b"glTF\x02\0\0\0\xff\xff\xff\x7f");
    assert!(m.contains("GLB"), "{m}");
    let m = gltf_err(b"glTF\x02\0\0\0\x14\0\0\0\x10\0\0\0JSON");
    assert!(m.contains("GLB"), "{m}");
    // External buffers need a base directory.
    let m = gltf_err(&gltf_with(|d| {
        d["buffers"][0]["uri"] = "missing.bin".into()
    }));
    assert!(m.contains("base directory"), "{m}");

    // A node cycle (0 → 1 → 0) is cut, with a warning; the mesh is loaded once.
    let s = load_gltf_slice(
        &gltf_with(|d| {
            d["nodes"] = serde_json::json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
        }),
        None,
        "t.gltf",
        &with_sky(),
    )
    .unwrap();
    assert_eq!(s.triangles.len(), 1);
    assert!(
        s.stats
            .warnings
            .iter()
            .any(|w| w.contains("more than once"))
    );

    // NaN positions through a node scale: dropped and counted.
    let s = load_gltf_slice(
        &gltf_with(|d| d["nodes"][0]["scale"] = serde_json::json!([1, 0, 1])),
        None,
        "t.gltf",
        &with_sky(),
    )
    .unwrap();
    assert_eq!(s.triangles.len(), 0);
    assert_eq!(s.stats.degenerate_triangles, 1);

    // Sparse with an out-of-range index (the bits of 1.0f read as a u32).
    let m = gltf_err(&gltf_with(|d| {
        d["accessors"][0]["sparse"] = serde_json::json!({
            "count": 1,
            "indices": {"bufferView": 0, "byteOffset": 12, "componentType": 5125},
            "values": {"bufferView": 0}
        });
    }));
    assert!(m.contains("sparse index 1065353216 out of range"), "{m}");
}

#[test]
fn malformed_obj_is_refused_cleanly() {
    for src in [
        "v 0 0 0\nf 1 2 3\n",
        "v a b c\n",
        "f 1/2/3/4 1 1\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/9 2/9 3/9\n",
    ] {
        match load_obj_str(src, None, "bad.obj", &with_sky()) {
            Ok(_) => {}
            Err(e) => {
                let m = e.to_string();
                assert!(m.starts_with("bad.obj: ") && !m.contains('\n'), "{m}");
            }
        }
    }
}

fn corpus(dir: &Path, exts: &[&str], out: &mut Vec<std::path::PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            corpus(&p, exts, out);
        } else if p
            .extension()
            .and_then(|x| x.to_str())
            .is_some_and(|x| exts.contains(&x))
        {
            out.push(p);
        }
    }
}

/// The glTF-Validator and tinyobjloader corpora of mostly invalid files (copied with their
/// licenses into the repository's tests/data/bad-input): each loads or fails with a one-line
/// error, never panics. (`tests/bad_input.rs` of the root package also renders what loads.)
#[test]
fn third_party_bad_input_corpora() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/bad-input");
    let mut files = Vec::new();
    corpus(&dir, &["gltf", "glb", "obj"], &mut files);
    assert!(
        files.len() > 400,
        "the corpus at {} is missing",
        dir.display()
    );
    let (mut ok, mut err) = (0, 0);
    for f in &files {
        match veach_scene::load(f, &with_sky()) {
            Ok(s) => {
                ok += 1;
                assert!(s.triangles.iter().flatten().all(|v| v.is_finite()));
            }
            Err(e) => {
                err += 1;
                let m = e.to_string();
                assert!(!m.contains('\n'), "{}: {m}", f.display());
            }
        }
    }
    println!("{} files: {ok} loaded, {err} refused", files.len());
}
