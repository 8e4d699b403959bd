//! Shared helpers of the integration tests: paths, and an independent reading of glTF JSON
//! (with serde_json and glam, not the loader) to compute what a file should load to.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec3};
use serde_json::Value;
use veach_scene::{LoadOptions, Scene};

pub const KHRONOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/khronos");
pub const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

pub fn khronos(rel: &str) -> PathBuf {
    Path::new(KHRONOS).join(rel)
}

pub fn asset(rel: &str) -> PathBuf {
    Path::new(ASSETS).join(rel)
}

/// Options with a dim sky, for files without lights.
pub fn with_sky() -> LoadOptions {
    LoadOptions {
        sky: Some(Vec3::splat(0.5)),
        ..Default::default()
    }
}

pub fn load(path: &Path, opts: &LoadOptions) -> Scene {
    match veach_scene::load(path, opts) {
        Ok(s) => s,
        Err(e) => panic!("{} failed to load: {e}", path.display()),
    }
}

/// The JSON document of a .gltf or .glb file.
pub fn gltf_json(path: &Path) -> Value {
    let bytes = std::fs::read(path).unwrap();
    let json = if bytes.starts_with(b"glTF") {
        let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        bytes[20..20 + len].to_vec()
    } else {
        bytes
    };
    serde_json::from_slice(&json).unwrap()
}

fn f(v: &Value) -> f32 {
    v.as_f64().unwrap() as f32
}

fn vec3(v: &Value) -> Vec3 {
    Vec3::new(f(&v[0]), f(&v[1]), f(&v[2]))
}

/// A node's local matrix from its JSON (glTF 2.0 §5.25: matrix, or T · R · S).
pub fn node_matrix(n: &Value) -> Mat4 {
    if let Some(m) = n.get("matrix") {
        let a: Vec<f32> = m.as_array().unwrap().iter().map(f).collect();
        return Mat4::from_cols_slice(&a);
    }
    let t = n.get("translation").map_or(Vec3::ZERO, vec3);
    let s = n.get("scale").map_or(Vec3::ONE, vec3);
    let r = n.get("rotation").map_or(Quat::IDENTITY, |r| {
        Quat::from_xyzw(f(&r[0]), f(&r[1]), f(&r[2]), f(&r[3])).normalize()
    });
    Mat4::from_scale_rotation_translation(s, r, t)
}

/// What a glTF file should load to, computed from its JSON alone.
#[derive(Debug, Default)]
pub struct Expected {
    /// Triangles of the triangle-topology primitives of the default scene, instances counted.
    pub triangles: usize,
    /// Primitives with points/lines topology.
    pub skipped_primitives: usize,
    /// Triangles whose material has a non-zero emissive factor × strength.
    pub emissive_triangles: usize,
    /// Of those, triangles whose material has an emissive texture.
    pub textured_emissive_triangles: usize,
    pub point_lights: usize,
    pub spot_lights: usize,
    pub directional_lights: usize,
    pub perspective_cameras: usize,
    /// The union of the POSITION min/max boxes, each transformed (8 corners) by its node's
    /// world matrix: contains the true bounds, and equals them for axis-aligned transforms.
    pub bounds: Option<(Vec3, Vec3)>,
    /// True if some node uses EXT_mesh_gpu_instancing (then `bounds` is not computed).
    pub instanced: bool,
    /// World matrices of the nodes visited, by node index.
    pub world: Vec<Option<Mat4>>,
}

pub fn expected(d: &Value) -> Expected {
    let mut e = Expected::default();
    let nodes = d["nodes"].as_array().cloned().unwrap_or_default();
    e.world = vec![None; nodes.len()];
    let scene = d.get("scene").and_then(Value::as_u64).unwrap_or(0) as usize;
    let roots: Vec<usize> = d["scenes"][scene]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let lights = &d["extensions"]["KHR_lights_punctual"]["lights"];
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    fn visit(
        d: &Value,
        i: usize,
        parent: Mat4,
        e: &mut Expected,
        lights: &Value,
        lo: &mut Vec3,
        hi: &mut Vec3,
    ) {
        let n = &d["nodes"][i];
        let world = parent * node_matrix(n);
        e.world[i] = Some(world);
        if let Some(m) = n.get("mesh").and_then(Value::as_u64) {
            let inst = n["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["TRANSLATION"]
                .as_u64()
                .map(|a| d["accessors"][a as usize]["count"].as_u64().unwrap() as usize);
            if inst.is_some() {
                e.instanced = true;
            }
            let copies = inst.unwrap_or(1);
            for p in d["meshes"][m as usize]["primitives"].as_array().unwrap() {
                let mode = p.get("mode").and_then(Value::as_u64).unwrap_or(4);
                let pos = p["attributes"]["POSITION"].as_u64().unwrap() as usize;
                let count = match p.get("indices").and_then(Value::as_u64) {
                    Some(ix) => d["accessors"][ix as usize]["count"].as_u64().unwrap() as usize,
                    None => d["accessors"][pos]["count"].as_u64().unwrap() as usize,
                };
                let tris = match mode {
                    4 => count / 3,
                    5 | 6 => count.saturating_sub(2),
                    _ => {
                        e.skipped_primitives += 1;
                        continue;
                    }
                };
                e.triangles += tris * copies;
                if let Some(mi) = p.get("material").and_then(Value::as_u64) {
                    let mat = &d["materials"][mi as usize];
                    let strength =
                        mat["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"]
                            .as_f64()
                            .unwrap_or(1.0);
                    let ef = mat.get("emissiveFactor").map_or(Vec3::ZERO, vec3) * strength as f32;
                    if ef.max_element() > 0.0 {
                        e.emissive_triangles += tris * copies;
                        if mat.get("emissiveTexture").is_some() {
                            e.textured_emissive_triangles += tris * copies;
                        }
                    }
                }
                let acc = &d["accessors"][pos];
                let (mn, mx) = (vec3(&acc["min"]), vec3(&acc["max"]));
                for k in 0..8 {
                    let c = Vec3::new(
                        if k & 1 == 0 { mn.x } else { mx.x },
                        if k & 2 == 0 { mn.y } else { mx.y },
                        if k & 4 == 0 { mn.z } else { mx.z },
                    );
                    let w = world.transform_point3(c);
                    *lo = lo.min(w);
                    *hi = hi.max(w);
                }
            }
        }
        if let Some(c) = n.get("camera").and_then(Value::as_u64) {
            if d["cameras"][c as usize]["type"] == "perspective" {
                e.perspective_cameras += 1;
            }
        }
        if let Some(l) = n["extensions"]["KHR_lights_punctual"]["light"].as_u64() {
            let l = &lights[l as usize];
            let on = l.get("intensity").and_then(Value::as_f64).unwrap_or(1.0) > 0.0;
            match l["type"].as_str().unwrap() {
                "point" if on => e.point_lights += 1,
                "spot" if on => e.spot_lights += 1,
                "directional" if on => e.directional_lights += 1,
                _ => {}
            }
        }
        if let Some(ch) = n.get("children").and_then(Value::as_array) {
            for c in ch {
                visit(d, c.as_u64().unwrap() as usize, world, e, lights, lo, hi);
            }
        }
    }
    for r in roots {
        visit(d, r, Mat4::IDENTITY, &mut e, lights, &mut lo, &mut hi);
    }
    if !e.instanced && lo.cmple(hi).all() {
        e.bounds = Some((lo, hi));
    }
    e
}

/// |a − b| ≤ tol in every component.
pub fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}
