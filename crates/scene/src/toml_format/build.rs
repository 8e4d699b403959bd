//! What each type of the schema adds to the scene. Every function here is named by the
//! [`Type::build`](super::schema::Type) of its schema entry and reads its table only through
//! [`Item`], by key name; the values are already checked against their kinds and the type's
//! rules, so what is left here is what needs more than one key (geometry, emission from power)
//! or the rest of the scene (material names, mesh files).

use std::f32::consts::PI;
use std::ops::Range;
use std::path::Path;

use glam::{Mat4, Quat, Vec2, Vec3};
use veach_lights::{PointLight, SpotLight};

use super::Ctx;
use super::validate::Item;
use crate::builder::{Builder, RawTriangle, Xform};
use crate::{Camera, Material, MaterialModel, Overrides, SceneError};

/// Turns a validated table into scene content.
pub(crate) type Build = fn(&mut Ctx<'_>, &mut Builder<'_>, &Item) -> Result<(), SceneError>;

// ---- camera ---------------------------------------------------------------------------------

/// `[camera]`. It goes first in the scene's camera list, before any camera of a glTF mesh.
pub(crate) fn camera(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let eye: Vec3 = t.req(ctx, "eye")?;
    let target: Vec3 = t.req(ctx, "target")?;
    let up: Vec3 = t.req(ctx, "up")?;
    let yfov: f32 = t.req(ctx, "yfov_deg")?;
    let aspect: Option<f32> = t.get("aspect");
    let c =
        Camera::look_at("camera", eye, target, up, yfov.to_radians(), aspect).ok_or_else(|| {
            ctx.at(
                t.span.clone(),
                "degenerate camera: eye equals target or up is parallel to the view direction",
            )
        })?;
    b.cameras.insert(0, c);
    Ok(())
}

// ---- materials ------------------------------------------------------------------------------

fn add_material(
    ctx: &mut Ctx,
    b: &mut Builder,
    t: &Item,
    model: MaterialModel,
) -> Result<(), SceneError> {
    let name = t.name.clone().unwrap_or_default();
    let id = b.add_material(Material::new(name.clone(), model));
    ctx.materials.insert(name, id);
    Ok(())
}

/// `type = "lambert"`.
pub(crate) fn lambert(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let albedo = t.req(ctx, "albedo")?;
    add_material(ctx, b, t, MaterialModel::Lambert { albedo })
}

/// `type = "ward"`.
pub(crate) fn ward(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let rho_d = t.req(ctx, "rho_d")?;
    let rho_s = t.req(ctx, "rho_s")?;
    let (alpha_x, alpha_y) = match t.get::<f32>("alpha") {
        Some(a) => (a, a),
        None => (t.req(ctx, "alpha_x")?, t.req(ctx, "alpha_y")?),
    };
    add_material(
        ctx,
        b,
        t,
        MaterialModel::Ward {
            rho_d,
            rho_s,
            alpha_x,
            alpha_y,
        },
    )
}

/// `type = "ggx"`.
pub(crate) fn ggx(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let model = MaterialModel::Ggx {
        base_color: t.req(ctx, "base_color")?,
        metallic: t.req(ctx, "metallic")?,
        roughness: t.req(ctx, "roughness")?,
        specular_factor: t.req(ctx, "specular")?,
        specular_color: t.req(ctx, "specular_color")?,
    };
    add_material(ctx, b, t, model)
}

/// The material named by `key`, if given.
fn material(ctx: &Ctx, t: &Item, key: &str) -> Result<Option<u32>, SceneError> {
    t.text(key)
        .map(|(m, span)| ctx.material_ref(m, span))
        .transpose()
}

/// The material named by `key`, which must be given.
fn required_material(ctx: &Ctx, t: &Item, key: &str) -> Result<u32, SceneError> {
    material(ctx, t, key)?
        .ok_or_else(|| ctx.at(t.span.clone(), format!("{} needs `{key}`", t.label)))
}

// ---- emission -------------------------------------------------------------------------------

/// Emission of a shape or light: radiance given directly or from a power.
enum Emit {
    None,
    Radiance(Vec3),
    /// Power (W) and colour (unnormalised).
    Power(f32, Vec3),
}

impl Emit {
    /// The emission keys of a table: `radiance_key` (`emission` for shapes, `radiance` for
    /// lights), or `power` with `color`.
    fn of(ctx: &Ctx, t: &Item, radiance_key: &str) -> Result<Emit, SceneError> {
        if let Some(l) = t.get(radiance_key) {
            return Ok(Emit::Radiance(l));
        }
        match t.get::<f32>("power") {
            Some(p) => Ok(Emit::Power(p, t.req(ctx, "color")?)),
            None => Ok(Emit::None),
        }
    }

    /// The radiance of an emitter whose power formula is `k · L` (L luminance-weighted).
    fn radiance(&self, k: f32) -> Vec3 {
        match self {
            Emit::None => Vec3::ZERO,
            Emit::Radiance(l) => *l,
            Emit::Power(p, c) => {
                let lum = veach_lights::luminance(*c);
                if *p > 0.0 && k > 0.0 && lum > 0.0 {
                    *c * (*p / (k * lum))
                } else {
                    Vec3::ZERO
                }
            }
        }
    }
}

// ---- geometry -------------------------------------------------------------------------------

/// The corner and two edges of a quad table (by corner and edges, or by centre, size and
/// normal: the schema's rules have made sure that exactly one of them is given).
fn quad_geometry(ctx: &Ctx, t: &Item) -> Result<(Vec3, Vec3, Vec3), SceneError> {
    let (corner, e1, e2) = match t.get::<Vec3>("corner") {
        Some(corner) => (corner, t.req(ctx, "edge1")?, t.req(ctx, "edge2")?),
        None => {
            let center: Vec3 = t.req(ctx, "center")?;
            let size: Vec2 = t.req(ctx, "size")?;
            let n: Vec3 = t.req(ctx, "normal")?;
            let tangent = match t.get::<Vec3>("tangent") {
                Some(tv) => (tv - n * tv.dot(n)).try_normalize().ok_or_else(|| {
                    ctx.at(
                        t.span("tangent").unwrap_or(t.span.clone()),
                        "`tangent` must not be parallel to `normal`",
                    )
                })?,
                None => n.any_orthonormal_vector(),
            };
            // edge1 × edge2 = t × (n × t) = n.
            let bt = n.cross(tangent);
            let e1 = tangent * size.x;
            let e2 = bt * size.y;
            (center - 0.5 * e1 - 0.5 * e2, e1, e2)
        }
    };
    let area = e1.cross(e2).length();
    if !(area > 0.0 && area.is_finite())
        || crate::builder::face_normal(&[corner, corner + e1, corner + e1 + e2]).is_none()
    {
        let span = t
            .span("edge1")
            .or_else(|| t.span("size"))
            .unwrap_or(t.span.clone());
        return Err(ctx.at(
            span,
            "zero-size quad: its edges are parallel or zero (or so long that its area \
             overflows)",
        ));
    }
    Ok((corner, e1, e2))
}

fn push_quad(
    b: &mut Builder,
    corner: Vec3,
    e1: Vec3,
    e2: Vec3,
    material: u32,
    radiance: Vec3,
    two_sided: bool,
) {
    let p = [corner, corner + e1, corner + e1 + e2, corner + e2];
    let uv = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    for [i, j, k] in [[0usize, 1, 2], [0, 2, 3]] {
        let uvs = [uv[i], uv[j], uv[k]];
        b.push_triangle(
            &Xform::IDENTITY,
            &RawTriangle {
                p: [p[i], p[j], p[k]],
                n: None,
                uv: [uvs, uvs],
            },
            material,
            radiance,
            two_sided,
        );
    }
}

/// `transform = { ... }`: scale, then rotation, then translation.
fn transform(ctx: &Ctx, t: &Item) -> Result<Xform, SceneError> {
    let translate: Vec3 = t.req(ctx, "translate")?;
    let scale: Vec3 = t.req(ctx, "scale")?;
    // The schema's rules make `rotate_axis` and `rotate_deg` come together.
    let rot = match (t.get::<Vec3>("rotate_axis"), t.get::<f32>("rotate_deg")) {
        (Some(axis), Some(deg)) => Quat::from_axis_angle(axis, deg.to_radians()),
        _ => Quat::IDENTITY,
    };
    let m = Mat4::from_scale_rotation_translation(scale, rot, translate);
    let det = Mat4::from_scale_rotation_translation(scale, rot, Vec3::ZERO).determinant();
    if !m.is_finite() || !translate.is_finite() || !(det.abs() > 0.0) || !det.is_finite() {
        return Err(ctx.at(
            t.span.clone(),
            "the transform must be finite and invertible (no zero scale)",
        ));
    }
    Ok(Xform::new(m))
}

// ---- shapes ---------------------------------------------------------------------------------

/// `[[shapes]]` of type `mesh`.
pub(crate) fn mesh(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let emit = Emit::of(ctx, t, "emission")?;
    let two_sided: bool = t.req(ctx, "two_sided")?;
    let (file, file_span) = t
        .text("file")
        .ok_or_else(|| ctx.at(t.span.clone(), format!("{} needs `file`", t.label)))?;
    let ov = Overrides {
        material: material(ctx, t, "material")?,
    };
    let xf = match t.table("transform") {
        Some(tr) => transform(ctx, tr)?,
        None => Xform::IDENTITY,
    };
    let dir = ctx.base_dir.ok_or_else(|| {
        ctx.at(
            file_span.clone(),
            "mesh files cannot be resolved without a base directory",
        )
    })?;
    let path = dir.join(file);
    let pname = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let sub_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let start = b.triangles.len();
    // A mesh file that cannot be read (missing, a directory) is an error of this file, at its
    // `file` value; errors inside the mesh file name the mesh file.
    let read = |span: Range<usize>| {
        std::fs::read(&path).map_err(|e| {
            ctx.at(
                span,
                format!("cannot read mesh file `{file}` ({pname}): {e}"),
            )
        })
    };
    match ext.as_str() {
        "obj" => {
            let bytes = read(file_span)?;
            let text = String::from_utf8_lossy(&bytes);
            crate::obj_loader::import(b, &text, Some(&sub_dir), &pname, &xf, &ov)?;
        }
        "gltf" | "glb" => {
            let bytes = read(file_span)?;
            crate::gltf_loader::import(b, &bytes, Some(&sub_dir), &pname, &xf, &ov)?;
        }
        _ => {
            return Err(ctx.at(
                file_span,
                format!("mesh file `{file}` must be .obj, .gltf or .glb"),
            ));
        }
    }
    if !matches!(emit, Emit::None) {
        let end = b.triangles.len();
        let area: f32 = b.triangles[start..end]
            .iter()
            .map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length())
            .sum();
        let sides = if two_sided { 2.0 } else { 1.0 };
        let l = emit.radiance(sides * PI * area);
        for e in &mut b.emission[start..end] {
            *e = (l, two_sided);
        }
    }
    Ok(())
}

/// `[[shapes]]` of type `quad`.
pub(crate) fn quad_shape(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let emit = Emit::of(ctx, t, "emission")?;
    let two_sided: bool = t.req(ctx, "two_sided")?;
    let m = required_material(ctx, t, "material")?;
    let (c, e1, e2) = quad_geometry(ctx, t)?;
    let sides = if two_sided { 2.0 } else { 1.0 };
    let l = emit.radiance(sides * PI * e1.cross(e2).length());
    push_quad(b, c, e1, e2, m, l, two_sided);
    Ok(())
}

/// `[[shapes]]` of type `sphere`.
pub(crate) fn sphere_shape(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let emit = Emit::of(ctx, t, "emission")?;
    let m = required_material(ctx, t, "material")?;
    let center: Vec3 = t.req(ctx, "center")?;
    let r: f32 = t.req(ctx, "radius")?;
    let l = emit.radiance(4.0 * PI * PI * r * r);
    b.push_sphere(center, r, m, l);
    Ok(())
}

// ---- lights ---------------------------------------------------------------------------------

/// `[[lights]]` of type `point`.
pub(crate) fn point_light(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let position: Vec3 = t.req(ctx, "position")?;
    let intensity = match t.get::<Vec3>("intensity") {
        Some(i) => i,
        None => Emit::Power(t.req(ctx, "power")?, t.req(ctx, "color")?).radiance(4.0 * PI),
    };
    let range: Option<f32> = t.get("range");
    if intensity.max_element() > 0.0 {
        b.lights
            .push(PointLight::new(position, intensity, range).into());
    }
    Ok(())
}

/// `[[lights]]` of type `spot`.
pub(crate) fn spot_light(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let position: Vec3 = t.req(ctx, "position")?;
    let direction = match t.get::<Vec3>("direction") {
        Some(d) => d,
        None => {
            let target: Vec3 = t.req(ctx, "target")?;
            (target - position).try_normalize().ok_or_else(|| {
                ctx.at(
                    t.span("target").unwrap_or(t.span.clone()),
                    "`target` equals `position`",
                )
            })?
        }
    };
    let intensity: Vec3 = t.req(ctx, "intensity")?;
    let outer: f32 = t.req(ctx, "outer_deg")?;
    let inner: f32 = t.req(ctx, "inner_deg")?;
    if inner > outer {
        return Err(ctx.at(
            t.span("inner_deg").unwrap_or(t.span.clone()),
            format!("`inner_deg` = {inner} must not exceed `outer_deg` = {outer}"),
        ));
    }
    let range: Option<f32> = t.get("range");
    if intensity.max_element() > 0.0 {
        b.lights.push(
            SpotLight::new(
                position,
                direction,
                intensity,
                inner.to_radians(),
                outer.to_radians(),
                range,
            )
            .into(),
        );
    }
    Ok(())
}

/// `[[lights]]` of type `directional`.
pub(crate) fn directional_light(
    ctx: &mut Ctx,
    b: &mut Builder,
    t: &Item,
) -> Result<(), SceneError> {
    let direction: Vec3 = t.req(ctx, "direction")?;
    let e: Vec3 = t.req(ctx, "irradiance")?;
    if e.max_element() > 0.0 {
        b.directional.push((direction, e));
    }
    Ok(())
}

/// `[[lights]]` of type `sky`.
pub(crate) fn sky_light(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let l: Vec3 = t.req(ctx, "radiance")?;
    if l.max_element() > 0.0 {
        b.environments.push(l);
    }
    Ok(())
}

/// `[[lights]]` of type `sphere`.
pub(crate) fn sphere_light(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let center: Vec3 = t.req(ctx, "center")?;
    let r: f32 = t.req(ctx, "radius")?;
    let emit = Emit::of(ctx, t, "radiance")?;
    let m = match material(ctx, t, "material")? {
        Some(m) => m,
        None => b.emitter_material(),
    };
    let l = emit.radiance(4.0 * PI * PI * r * r);
    b.push_sphere(center, r, m, l);
    Ok(())
}

/// `[[lights]]` of type `quad`.
pub(crate) fn quad_light(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let emit = Emit::of(ctx, t, "radiance")?;
    let (c, e1, e2) = quad_geometry(ctx, t)?;
    let m = match material(ctx, t, "material")? {
        Some(m) => m,
        None => b.emitter_material(),
    };
    let two_sided: bool = t.req(ctx, "two_sided")?;
    let sides = if two_sided { 2.0 } else { 1.0 };
    let l = emit.radiance(sides * PI * e1.cross(e2).length());
    push_quad(b, c, e1, e2, m, l, two_sided);
    Ok(())
}

// ---- environment ----------------------------------------------------------------------------

/// `[environment]`: the map's file, resolved against the TOML file's directory, with its
/// rotation and intensity. The image is read when the scene is built (the light needs the
/// scene's radius), unless the command line's `--env` ([`crate::LoadOptions::environment`])
/// replaces it; its errors name the image file. A file that cannot be found is reported here
/// already, at the `file` value (not when `--env` replaces the table: it is not read then).
pub(crate) fn environment(ctx: &mut Ctx, b: &mut Builder, t: &Item) -> Result<(), SceneError> {
    let (file, file_span) = t
        .text("file")
        .ok_or_else(|| ctx.at(t.span.clone(), format!("{} needs `file`", t.label)))?;
    let dir = ctx.base_dir.ok_or_else(|| {
        ctx.at(
            file_span.clone(),
            "environment files cannot be resolved without a base directory",
        )
    })?;
    let path = dir.join(file);
    let replaced = b.options.environment.is_some();
    if let (false, Err(e)) = (replaced, std::fs::metadata(&path)) {
        return Err(ctx.at(
            file_span,
            format!(
                "cannot read environment map `{file}` ({}): {e}",
                path.display()
            ),
        ));
    }
    b.environment_map = Some(crate::EnvironmentOptions {
        file: path,
        rotation_degrees: t.req(ctx, "rotation_deg")?,
        intensity: t.req(ctx, "intensity")?,
    });
    Ok(())
}
