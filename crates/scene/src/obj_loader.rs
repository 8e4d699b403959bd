//! Wavefront OBJ + MTL loader.
//!
//! Faces are parsed by `tobj` (triangulated as fans, one index per vertex). MTL files are parsed
//! here (tobj's MTL parser panics on short colour lines such as `Kd 0.5`), leniently: a line that
//! cannot be parsed is skipped with a warning. As a last line of defence, a panic inside `tobj`
//! is caught and reported as an error.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};

use crate::builder::{Builder, RawTriangle, Xform};
use crate::texture::{Texture, decode_image};
use crate::{Material, MaterialModel, Overrides, SceneError, TextureBinding};

/// One MTL material, as far as veach reads it.
#[derive(Clone, Debug, Default)]
struct Mtl {
    name: String,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ke: Option<Vec3>,
    ns: Option<f32>,
    map_kd: Option<String>,
}

/// The MTL keywords that are read but have no effect in veach (reported once per file).
const IGNORED_MAPS: &[&str] = &[
    "map_Ks", "map_Ke", "map_Ns", "map_d", "map_Bump", "map_bump", "bump", "norm", "disp", "decal",
    "refl", "map_Ka", "map_Pr", "map_Pm",
];

/// Parses an MTL file. Unknown keywords are ignored; malformed lines are skipped with a
/// warning.
fn parse_mtl(src: &str, file: &str, warnings: &mut Vec<String>) -> Vec<Mtl> {
    let mut out: Vec<Mtl> = Vec::new();
    let mut cur: Option<Mtl> = None;
    let mut ignored: Vec<&str> = Vec::new();
    for (ln, raw) in src.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (key, rest) = match line.split_once(char::is_whitespace) {
            Some((k, r)) => (k, r.trim()),
            None => (line, ""),
        };
        let bad = |warnings: &mut Vec<String>| {
            warnings.push(format!(
                "{file}:{}: cannot parse {key:?}; line skipped",
                ln + 1
            ));
        };
        if key == "newmtl" {
            if let Some(m) = cur.take() {
                out.push(m);
            }
            cur = Some(Mtl {
                name: rest.to_owned(),
                ..Default::default()
            });
            continue;
        }
        let Some(m) = cur.as_mut() else {
            continue;
        };
        match key {
            "Kd" | "Ks" | "Ke" => match parse_color(rest) {
                Some(c) => {
                    let slot = match key {
                        "Kd" => &mut m.kd,
                        "Ks" => &mut m.ks,
                        _ => &mut m.ke,
                    };
                    *slot = Some(c);
                }
                None => bad(warnings),
            },
            "Ns" => match rest
                .split_whitespace()
                .next()
                .and_then(|t| t.parse::<f32>().ok())
            {
                Some(v) if v.is_finite() => m.ns = Some(v),
                _ => bad(warnings),
            },
            "map_Kd" => match map_file(rest) {
                Some(f) => m.map_kd = Some(f),
                None => bad(warnings),
            },
            k if IGNORED_MAPS.contains(&k) && !ignored.contains(&k) => ignored.push(k),
            _ => {}
        }
    }
    if let Some(m) = cur.take() {
        out.push(m);
    }
    if !ignored.is_empty() {
        warnings.push(format!("{file}: {} are ignored", ignored.join(", ")));
    }
    out
}

/// An MTL colour: three numbers, or one (grey). `spectral` and `xyz` forms are not supported.
fn parse_color(s: &str) -> Option<Vec3> {
    let v: Vec<f32> = s
        .split_whitespace()
        .map(|t| t.parse::<f32>())
        .collect::<Result<_, _>>()
        .ok()?;
    let c = match v.as_slice() {
        [g] => Vec3::splat(*g),
        [r, g, b, ..] => Vec3::new(*r, *g, *b),
        _ => return None,
    };
    c.is_finite().then_some(c)
}

/// The file name of a texture statement, after its options (`-o u v w`, `-s ...`, `-bm x`,
/// ...). File names may contain spaces.
fn map_file(s: &str) -> Option<String> {
    let toks: Vec<&str> = s.split_whitespace().collect();
    let mut i = 0;
    while i < toks.len() {
        let t = toks[i];
        if !t.starts_with('-') {
            break;
        }
        i += 1;
        // Skip the option's arguments: words or numbers up to the next option, but always leave
        // at least one token for the file name.
        let max_args = match t {
            "-o" | "-s" | "-t" => 3,
            "-mm" => 2,
            _ => 1,
        };
        let mut n = 0;
        while n < max_args && i + 1 < toks.len() && !toks[i].starts_with('-') {
            let is_num = toks[i].parse::<f32>().is_ok();
            let is_word = matches!(toks[i], "on" | "off") || !toks[i].contains('.');
            if !(is_num || (n == 0 && is_word)) {
                break;
            }
            i += 1;
            n += 1;
        }
    }
    let name = toks.get(i..)?.join(" ");
    (!name.is_empty()).then_some(name)
}

/// Checks the face (and line) indices of an OBJ before `tobj` sees them: tobj resolves them
/// with unchecked arithmetic, so that a relative index reaching before the first texture
/// coordinate or normal, or an index far past the last one, overflows its `vt * 2` or
/// `vn * 3` (a panic where overflow checks are on, a wrapped index and a wrong element or a
/// late error where they are off). Rejects, naming the line, any index of a kind of element
/// the file has that points before the first element defined so far (relative) or past the
/// last one in the file (absolute). Indices of texture coordinates or normals in a file that
/// has none are ignored, as tobj ignores them; index 0 is left to tobj.
fn check_face_indices(src: &str) -> Result<(), String> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let kind = |w: Option<&str>| match w {
        Some("v") => Some(0),
        Some("vt") => Some(1),
        Some("vn") => Some(2),
        _ => None,
    };
    let mut total = [0usize; 3];
    for line in src.lines() {
        if let Some(k) = kind(line.split_whitespace().next()) {
            total[k] += 1;
        }
    }
    let mut seen = [0usize; 3];
    for (ln, line) in src.lines().enumerate() {
        let mut words = line.split_whitespace();
        let first = words.next();
        if let Some(k) = kind(first) {
            seen[k] += 1;
            continue;
        }
        if !matches!(first, Some("f" | "l")) {
            continue;
        }
        for w in words {
            for (k, part) in w.split('/').take(3).enumerate() {
                // Unparsable indices are tobj's to report.
                let Ok(x) = part.parse::<i64>() else {
                    continue;
                };
                if k > 0 && total[k] == 0 {
                    continue;
                }
                let ok = if x < 0 {
                    x.unsigned_abs() <= seen[k] as u64
                } else {
                    x.unsigned_abs() <= total[k] as u64
                };
                if !ok {
                    let n = if x < 0 { seen[k] } else { total[k] };
                    let before = if x < 0 { " before this line" } else { "" };
                    return Err(format!(
                        "line {}: face index {x} refers to no {} ({n} defined{before})",
                        ln + 1,
                        KINDS[k]
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Imports the OBJ in `src` into `b`, under the transform `xf`.
pub(crate) fn import(
    b: &mut Builder,
    src: &str,
    base_dir: Option<&Path>,
    name: &str,
    xf: &Xform,
    ov: &Overrides,
) -> Result<(), SceneError> {
    let parsed: RefCell<Vec<Mtl>> = RefCell::new(Vec::new());
    let warnings: RefCell<Vec<String>> = RefCell::new(Vec::new());
    let loader = |p: &Path| -> tobj::MTLLoadResult {
        let Some(dir) = base_dir else {
            warnings.borrow_mut().push(format!(
                "mtllib {} cannot be read without a base directory; default material used",
                p.display()
            ));
            return Ok((Vec::new(), HashMap::new()));
        };
        let file = dir.join(p);
        match std::fs::read(&file) {
            Ok(bytes) => {
                let text = String::from_utf8_lossy(&bytes);
                let mtls = parse_mtl(
                    &text,
                    &file.display().to_string(),
                    &mut warnings.borrow_mut(),
                );
                let mut mats = Vec::with_capacity(mtls.len());
                let mut map = HashMap::new();
                for (i, m) in mtls.iter().enumerate() {
                    map.insert(m.name.clone(), i);
                    mats.push(tobj::Material {
                        name: m.name.clone(),
                        ..Default::default()
                    });
                }
                parsed.borrow_mut().extend(mtls);
                Ok((mats, map))
            }
            Err(e) => {
                warnings.borrow_mut().push(format!(
                    "MTL file {} not found ({e}); default grey Lambert used",
                    file.display()
                ));
                Ok((Vec::new(), HashMap::new()))
            }
        }
    };
    check_face_indices(src).map_err(|m| SceneError::invalid(name, m))?;
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut std::io::Cursor::new(src.as_bytes()), &opts, loader)
    }));
    let models = match result {
        Ok(Ok((models, _))) => models,
        Ok(Err(e)) => return Err(SceneError::invalid(name, format!("OBJ parse error: {e}"))),
        Err(_) => {
            return Err(SceneError::invalid(
                name,
                "OBJ parser failed on malformed input",
            ));
        }
    };
    for w in warnings.into_inner() {
        b.warn(name, w);
    }
    let mtls = parsed.into_inner();

    // Materials, created on first use.
    let mut mat_ids: Vec<Option<u32>> = vec![None; mtls.len()];
    let mut textures: HashMap<PathBuf, Option<u32>> = HashMap::new();
    let total: usize = models.iter().map(|m| m.mesh.indices.len() / 3).sum();
    b.check_capacity(name, total)?;
    for model in &models {
        let mesh = &model.mesh;
        let (material, emission) = match (
            ov.material,
            mesh.material_id.and_then(|i| mtls.get(i).map(|m| (i, m))),
        ) {
            (Some(m), _) => (m, Vec3::ZERO),
            (None, Some((i, mtl))) => {
                let id = match mat_ids.get(i).copied().flatten() {
                    Some(id) => id,
                    None => {
                        let m = make_material(b, mtl, base_dir, name, &mut textures);
                        let id = b.add_material(m);
                        if let Some(slot) = mat_ids.get_mut(i) {
                            *slot = Some(id);
                        }
                        id
                    }
                };
                (id, mtl.ke.unwrap_or(Vec3::ZERO))
            }
            (None, None) => {
                if mesh.material_id.is_none() && !mtls.is_empty() {
                    b.warn(
                        name,
                        format!(
                            "object {:?} has no (known) material; default grey Lambert used",
                            model.name
                        ),
                    );
                } else if mtls.is_empty() {
                    b.warn(name, "no materials; default grey Lambert used");
                }
                (b.default_material(), Vec3::ZERO)
            }
        };
        let pos = |i: u32| -> Option<Vec3> {
            let i = i as usize;
            Some(Vec3::new(
                *mesh.positions.get(3 * i)?,
                *mesh.positions.get(3 * i + 1)?,
                *mesh.positions.get(3 * i + 2)?,
            ))
        };
        let nrm = |i: u32| -> Option<Vec3> {
            let i = i as usize;
            Some(Vec3::new(
                *mesh.normals.get(3 * i)?,
                *mesh.normals.get(3 * i + 1)?,
                *mesh.normals.get(3 * i + 2)?,
            ))
        };
        let tc = |i: u32| -> Option<Vec2> {
            let i = i as usize;
            // OBJ's v points up from the bottom of the image; veach uses glTF's (v down).
            Some(Vec2::new(
                *mesh.texcoords.get(2 * i)?,
                1.0 - *mesh.texcoords.get(2 * i + 1)?,
            ))
        };
        for t in mesh.indices.chunks_exact(3) {
            let idx = [t[0], t[1], t[2]];
            let p = idx.map(pos);
            let [Some(p0), Some(p1), Some(p2)] = p else {
                b.degenerate += 1;
                continue;
            };
            let n = match idx.map(nrm) {
                [Some(a), Some(c), Some(d)] => Some([a, c, d]),
                _ => None,
            };
            let uv = match idx.map(tc) {
                [Some(a), Some(c), Some(d)] => [a, c, d],
                _ => [Vec2::ZERO; 3],
            };
            b.push_triangle(
                xf,
                &RawTriangle {
                    p: [p0, p1, p2],
                    n,
                    uv: [uv, uv],
                },
                material,
                emission,
                false,
            );
        }
    }
    Ok(())
}

/// The veach material of an MTL material (see the crate documentation for the mapping).
fn make_material(
    b: &mut Builder,
    mtl: &Mtl,
    base_dir: Option<&Path>,
    name: &str,
    textures: &mut HashMap<PathBuf, Option<u32>>,
) -> Material {
    let kd = mtl.kd.unwrap_or(Vec3::splat(0.5));
    let ks = mtl.ks.unwrap_or(Vec3::ZERO);
    let model = if ks.max_element() > 0.0 {
        let ns = mtl.ns.unwrap_or(0.0).max(0.0);
        let alpha = (2.0 / (ns + 2.0)).sqrt();
        MaterialModel::Ward {
            rho_d: kd,
            rho_s: ks,
            alpha_x: alpha,
            alpha_y: alpha,
        }
    } else {
        MaterialModel::Lambert { albedo: kd }
    };
    let mut m = Material::new(mtl.name.clone(), model);
    if let (Some(file), Some(dir)) = (&mtl.map_kd, base_dir) {
        let path = dir.join(file.replace('\\', "/"));
        let id = match textures.get(&path) {
            Some(id) => *id,
            None => {
                let id = match std::fs::read(&path)
                    .map_err(|e| e.to_string())
                    .and_then(|bytes| decode_image(&bytes, true))
                {
                    Ok((w, h, texels)) => {
                        Texture::new(file.clone(), w, h, Arc::<[Vec4]>::from(texels)).map(|t| {
                            b.textures.push(t);
                            (b.textures.len() - 1) as u32
                        })
                    }
                    Err(e) => {
                        b.warn(
                            name,
                            format!("map_Kd {}: {e}; texture ignored", path.display()),
                        );
                        None
                    }
                };
                textures.insert(path, id);
                id
            }
        };
        m.base_color_texture = id.map(|texture| TextureBinding {
            texture,
            tex_coord: 0,
        });
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_indices_are_checked_before_tobj() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n";
        for ok in [
            "f 1 2 3",
            "f -3 -2 -1",
            "f 1/1/1 2/1/1 3/-1/-1",
            "f 1/0 2/0 3/0",
            "l 1 2",
            "f 1 2 3 x",
        ] {
            assert_eq!(check_face_indices(&format!("{tri}{ok}\n")), Ok(()), "{ok}");
        }
        // Texture coordinate indices in a file without any are ignored (as tobj does).
        assert_eq!(check_face_indices("v 0 0 0\nf 1/7 1/7 1/7\n"), Ok(()));
        for (bad, what) in [
            (
                "f 1/-2 2/1 3/1",
                "face index -2 refers to no texture coordinate",
            ),
            ("f 1//7000000000000000000 2 3", "no normal (1 defined)"),
            ("f 1 2 -4", "no vertex (3 defined before this line)"),
            ("f 1 2 4", "no vertex (3 defined)"),
            ("l 1/2 2/2", "no texture coordinate"),
        ] {
            let e = check_face_indices(&format!("{tri}{bad}\n")).unwrap_err();
            assert!(e.starts_with("line 6: ") && e.contains(what), "{bad}: {e}");
        }
        // A relative index counts what is defined before its line only.
        let e = check_face_indices("v 0 0 0\nf -2 -1 -1\nv 1 0 0\n").unwrap_err();
        assert!(e.contains("line 2:"), "{e}");
    }

    #[test]
    fn map_file_skips_options() {
        assert_eq!(map_file("tex.png").as_deref(), Some("tex.png"));
        assert_eq!(map_file("-s 1 1 1 tex.png").as_deref(), Some("tex.png"));
        assert_eq!(
            map_file("-bm 0.5 my tex.png").as_deref(),
            Some("my tex.png")
        );
        assert_eq!(map_file("-clamp on tex.png").as_deref(), Some("tex.png"));
        assert_eq!(map_file(""), None);
    }

    #[test]
    fn mtl_parses_short_and_commented_lines() {
        let mut w = Vec::new();
        let m = parse_mtl(
            "newmtl a\nKd 0.5\nKs 0.1 0.2 0.3 # comment\nNs 10\nKe x y z\nnewmtl b\nKe 1 2 3\n",
            "t.mtl",
            &mut w,
        );
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].kd, Some(Vec3::splat(0.5)));
        assert_eq!(m[0].ks, Some(Vec3::new(0.1, 0.2, 0.3)));
        assert_eq!(m[0].ns, Some(10.0));
        assert_eq!(m[1].ke, Some(Vec3::new(1.0, 2.0, 3.0)));
        assert_eq!(w.len(), 1, "{w:?}");
    }
}
