//! veach's native scene format: a small TOML file (TOML v1.0.0) with a camera, named
//! materials, shapes and lights.
//!
//! Every table rejects unknown keys, and every error names the file, line and column of the
//! offending key or value (`scene.toml:12:1: unknown field `radius2`, ...`). Vectors are
//! arrays of three numbers; colours are linear RGB. Paths are relative to the TOML file.
//!
//! ```toml
//! [camera]                      # optional: without it, a framing camera is made
//! eye = [0, 1, 3.9]
//! target = [0, 1, 0]
//! up = [0, 1, 0]                # default +Y
//! yfov_deg = 39.3               # vertical field of view, default 40
//! aspect = 1.5                  # optional width / height
//!
//! [materials.white]             # a material named "white"
//! type = "lambert"              # "lambert" | "ward" | "ggx"
//! albedo = [0.7, 0.7, 0.7]      # lambert: albedo, each channel in [0, 1]
//!
//! [materials.plate]
//! type = "ward"                 # ward: rho_d, rho_s (each in [0, 1]) and either
//! rho_d = [0.05, 0.05, 0.05]    #   alpha (isotropic) or alpha_x + alpha_y, in (0, 1]
//! rho_s = [0.8, 0.8, 0.8]
//! alpha = 0.05
//!
//! [materials.gold]
//! type = "ggx"                  # ggx: base_color, metallic, roughness (in [0, 1]),
//! base_color = [1, 0.78, 0.34]  #   optional specular (in [0, 1]) and specular_color
//! metallic = 1
//! roughness = 0.3
//!
//! [[shapes]]
//! type = "mesh"                 # a file: .obj, .gltf or .glb (with its lights and cameras)
//! file = "CornellBox-Original.obj"
//! material = "white"            # optional: replaces every material of the file, and with
//!                               #   them the file's own emission
//! transform = { translate = [0, 0, 0], rotate_axis = [0, 1, 0], rotate_deg = 30, scale = 1 }
//!                               # optional; scale (number or [x, y, z]) first, then the
//!                               #   rotation, then the translation
//!
//! [[shapes]]
//! type = "quad"                 # a parallelogram: corner + edge1 + edge2, front face on the
//! corner = [-1, 0, -1]          #   side of edge1 × edge2 ...
//! edge1 = [0, 0, 2]
//! edge2 = [2, 0, 0]
//! # ... or center = [...], size = [w, h], normal = [...], optional tangent = [...] (the
//! #   direction of the w edge; default: any direction in the plane)
//! material = "white"            # required for quads and spheres
//!
//! [[shapes]]
//! type = "sphere"
//! center = [0, 1, 0]
//! radius = 0.5
//! material = "gold"
//! # Any shape may emit: emission = [r, g, b] (radiance, W m⁻² sr⁻¹), or power = W with an
//! #   optional color = [r, g, b] (the radiance is color · P / (K · luminance(color)), K =
//! #   4π²r² for a sphere, πA for a quad or mesh of area A, doubled if two_sided = true).
//! #   Quads and meshes emit from the front face unless two_sided.
//!
//! [[lights]]
//! type = "point"                # position; intensity = [r, g, b] (W/sr) or power (W, I =
//! position = [0, 3, 0]          #   P / 4π) with optional color; optional range (m)
//! intensity = [10, 10, 10]
//!
//! # type = "spot":        position; direction or target; intensity; inner_deg (default 0),
//! #                       outer_deg (default 45); optional range
//! # type = "directional": direction (of travel); irradiance = [r, g, b] (W/m²)
//! # type = "sky":         radiance = [r, g, b] (a constant environment)
//! # type = "sphere":      center, radius; radiance or power (+ color); optional material
//! #                       (default black). The sphere is visible geometry.
//! # type = "quad":        like the quad shape; radiance or power (+ color), two_sided;
//! #                       optional material (default black). Visible geometry.
//!
//! [environment]                 # optional: an equirectangular (2:1) .hdr or .exr lighting
//! file = "sky.hdr"              #   the scene from infinity (image centre along +X, top row
//! rotation_deg = 90             #   up; see veach_lights::EnvironmentMap); rotation about +Y
//! intensity = 1.0               #   (default 0) and a scale (default 1). Not with a sky.
//! ```
//!
//! Validation errors (each naming the line of the offending value): an unknown key, a missing
//! required key, a key that does not belong to the shape's or light's type, a negative or zero
//! radius, a zero-size quad, a non-positive or > 1 alpha, reflectances outside [0, 1], negative
//! radiance or power, an unknown material name, `emission` together with `power`.

use std::collections::BTreeMap;
use std::f32::consts::PI;
use std::ops::Range;
use std::path::Path;

use glam::{Mat4, Quat, Vec2, Vec3};
use serde::Deserialize;
use toml::Spanned;
use veach_lights::{PointLight, SpotLight};

use crate::builder::{Builder, RawTriangle, Xform};
use crate::{Camera, Material, MaterialModel, Overrides, SceneError};

/// Declares a table struct whose fields are all optional and spanned, with `type` as `kind`
/// and a method listing the fields present.
macro_rules! table {
    ($(#[$doc:meta])* $name:ident { $($field:ident : $ty:ty),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Deserialize, Default, Debug)]
        #[serde(deny_unknown_fields)]
        struct $name {
            #[serde(rename = "type")]
            kind: Option<Spanned<String>>,
            $($field: Option<Spanned<$ty>>,)*
        }

        #[allow(dead_code)]
        impl $name {
            /// The fields present in the file, with their spans (`type` excluded).
            fn present(&self) -> Vec<(&'static str, Range<usize>)> {
                let mut v = Vec::new();
                $(if let Some(x) = &self.$field {
                    v.push((stringify!($field), x.span()));
                })*
                v
            }
        }
    };
}

table!(
    /// `[camera]`.
    CameraDef {
        eye: [f32; 3],
        target: [f32; 3],
        up: [f32; 3],
        yfov_deg: f32,
        aspect: f32,
    }
);

table!(
    /// `[materials.NAME]`.
    MaterialDef {
        albedo: [f32; 3],
        rho_d: [f32; 3],
        rho_s: [f32; 3],
        alpha: f32,
        alpha_x: f32,
        alpha_y: f32,
        base_color: [f32; 3],
        metallic: f32,
        roughness: f32,
        specular: f32,
        specular_color: [f32; 3],
    }
);

table!(
    /// `[[shapes]]` and `[[lights]]` share one flat table; which keys each type accepts is
    /// checked after parsing so that errors can point at the key.
    ItemDef {
        material: String,
        file: String,
        transform: TransformDef,
        corner: [f32; 3],
        edge1: [f32; 3],
        edge2: [f32; 3],
        center: [f32; 3],
        size: [f32; 2],
        normal: [f32; 3],
        tangent: [f32; 3],
        radius: f32,
        emission: [f32; 3],
        radiance: [f32; 3],
        power: f32,
        color: [f32; 3],
        two_sided: bool,
        position: [f32; 3],
        direction: [f32; 3],
        target: [f32; 3],
        intensity: [f32; 3],
        range: f32,
        inner_deg: f32,
        outer_deg: f32,
        irradiance: [f32; 3],
    }
);

/// `transform = { ... }` of a mesh shape.
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
struct TransformDef {
    translate: Option<[f32; 3]>,
    scale: Option<ScaleDef>,
    rotate_axis: Option<[f32; 3]>,
    rotate_deg: Option<f32>,
}

#[derive(Deserialize, Debug)]
#[serde(untagged)]
enum ScaleDef {
    Uniform(f32),
    Axes([f32; 3]),
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileDef {
    camera: Option<Spanned<CameraDef>>,
    #[serde(default)]
    materials: BTreeMap<String, Spanned<MaterialDef>>,
    #[serde(default)]
    shapes: Vec<Spanned<ItemDef>>,
    #[serde(default)]
    lights: Vec<Spanned<ItemDef>>,
    environment: Option<crate::env_map::EnvironmentDef>,
}

/// The keys each `type` accepts (besides `type`).
fn allowed(section: &str, kind: &str) -> Option<&'static [&'static str]> {
    const QUAD: &[&str] = &[
        "corner",
        "edge1",
        "edge2",
        "center",
        "size",
        "normal",
        "tangent",
        "material",
        "emission",
        "power",
        "color",
        "two_sided",
    ];
    const QUAD_LIGHT: &[&str] = &[
        "corner",
        "edge1",
        "edge2",
        "center",
        "size",
        "normal",
        "tangent",
        "material",
        "radiance",
        "power",
        "color",
        "two_sided",
    ];
    Some(match (section, kind) {
        ("shapes", "mesh") => &[
            "file",
            "material",
            "transform",
            "emission",
            "power",
            "color",
            "two_sided",
        ],
        ("shapes", "quad") => QUAD,
        ("shapes", "sphere") => &["center", "radius", "material", "emission", "power", "color"],
        ("lights", "point") => &["position", "intensity", "power", "color", "range"],
        ("lights", "spot") => &[
            "position",
            "direction",
            "target",
            "intensity",
            "inner_deg",
            "outer_deg",
            "range",
        ],
        ("lights", "directional") => &["direction", "irradiance"],
        ("lights", "sky") => &["radiance"],
        ("lights", "sphere") => &["center", "radius", "material", "radiance", "power", "color"],
        ("lights", "quad") => QUAD_LIGHT,
        _ => return None,
    })
}

/// Materials allowed keys per type.
fn material_allowed(kind: &str) -> Option<&'static [&'static str]> {
    Some(match kind {
        "lambert" => &["albedo"],
        "ward" => &["rho_d", "rho_s", "alpha", "alpha_x", "alpha_y"],
        "ggx" => &[
            "base_color",
            "metallic",
            "roughness",
            "specular",
            "specular_color",
        ],
        _ => return None,
    })
}

struct Ctx<'a> {
    src: &'a str,
    name: &'a str,
    base_dir: Option<&'a Path>,
    materials: BTreeMap<String, u32>,
}

impl Ctx<'_> {
    /// An error at byte offset range `span`.
    fn at(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        let (line, column) = line_col(self.src, span.start);
        SceneError::Toml {
            path: self.name.to_owned(),
            line,
            column,
            message: crate::error::one_line(message.into()),
        }
    }

    fn req<'v, T>(
        &self,
        v: &'v Option<Spanned<T>>,
        key: &str,
        table: Range<usize>,
        what: &str,
    ) -> Result<&'v Spanned<T>, SceneError> {
        v.as_ref()
            .ok_or_else(|| self.at(table, format!("{what} needs `{key}`")))
    }

    fn vec3(&self, v: &Spanned<[f32; 3]>, key: &str) -> Result<Vec3, SceneError> {
        let x = Vec3::from(*v.get_ref());
        if !x.is_finite() {
            return Err(self.at(v.span(), format!("`{key}` must be finite")));
        }
        Ok(x)
    }

    fn dir(&self, v: &Spanned<[f32; 3]>, key: &str) -> Result<Vec3, SceneError> {
        self.vec3(v, key)?
            .try_normalize()
            .ok_or_else(|| self.at(v.span(), format!("`{key}` must not be the zero vector")))
    }

    fn color(
        &self,
        v: &Spanned<[f32; 3]>,
        key: &str,
        max: Option<f32>,
    ) -> Result<Vec3, SceneError> {
        let c = self.vec3(v, key)?;
        if c.min_element() < 0.0 {
            return Err(self.at(v.span(), format!("`{key}` must not be negative")));
        }
        if let Some(m) = max {
            if c.max_element() > m {
                return Err(self.at(v.span(), format!("`{key}` must be in [0, {m}]")));
            }
        }
        Ok(c)
    }

    fn scalar(
        &self,
        v: &Spanned<f32>,
        key: &str,
        lo: f32,
        lo_open: bool,
        hi: f32,
    ) -> Result<f32, SceneError> {
        let x = *v.get_ref();
        let ok = x.is_finite() && (if lo_open { x > lo } else { x >= lo }) && x <= hi;
        if !ok {
            let l = if lo_open { "(" } else { "[" };
            let h = if hi == f32::INFINITY {
                "∞)".to_owned()
            } else {
                format!("{hi}]")
            };
            return Err(self.at(v.span(), format!("`{key}` = {x} must be in {l}{lo}, {h}")));
        }
        Ok(x)
    }

    fn material_ref(&self, v: &Spanned<String>) -> Result<u32, SceneError> {
        self.materials.get(v.get_ref()).copied().ok_or_else(|| {
            let known: Vec<&str> = self.materials.keys().map(String::as_str).collect();
            self.at(
                v.span(),
                format!(
                    "unknown material `{}` (defined: {})",
                    v.get_ref(),
                    if known.is_empty() {
                        "none".to_owned()
                    } else {
                        known.join(", ")
                    }
                ),
            )
        })
    }

    /// Checks `type` and that only the keys of that type are present.
    fn check_kind<'k>(
        &self,
        kind: &'k Option<Spanned<String>>,
        present: Vec<(&'static str, Range<usize>)>,
        table: Range<usize>,
        section: &str,
        allowed: impl Fn(&str) -> Option<&'static [&'static str]>,
    ) -> Result<&'k str, SceneError> {
        let kind = kind.as_ref().ok_or_else(|| {
            self.at(
                table.clone(),
                format!("every entry of `{section}` needs a `type`"),
            )
        })?;
        let ok = allowed(kind.get_ref()).ok_or_else(|| {
            let valid = match section {
                "shapes" => "\"mesh\", \"quad\" or \"sphere\"",
                "lights" => "\"point\", \"spot\", \"directional\", \"sky\", \"sphere\" or \"quad\"",
                _ => "\"lambert\", \"ward\" or \"ggx\"",
            };
            self.at(
                kind.span(),
                format!(
                    "unknown {section} type `{}` (expected {valid})",
                    kind.get_ref()
                ),
            )
        })?;
        for (key, span) in present {
            if !ok.contains(&key) {
                return Err(self.at(
                    span,
                    format!(
                        "`{key}` is not a key of a {} in `{section}` (allowed: {})",
                        kind.get_ref(),
                        ok.join(", ")
                    ),
                ));
            }
        }
        Ok(kind.get_ref().as_str())
    }
}

/// 1-based line and column (in characters) of byte offset `pos` in `src`.
fn line_col(src: &str, pos: usize) -> (usize, usize) {
    let mut pos = pos.min(src.len());
    while !src.is_char_boundary(pos) {
        pos -= 1;
    }
    let before = &src[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Emission of a shape or light: radiance given directly or from a power.
enum Emit {
    None,
    Radiance(Vec3),
    /// Power (W) and colour (unnormalised).
    Power(f32, Vec3),
}

impl Emit {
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

/// Imports a TOML scene into `b`.
pub(crate) fn import(
    b: &mut Builder,
    src: &str,
    base_dir: Option<&Path>,
    name: &str,
) -> Result<(), SceneError> {
    let mut ctx = Ctx {
        src,
        name,
        base_dir,
        materials: BTreeMap::new(),
    };
    let file: FileDef = toml::from_str(src).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        ctx.at(span, e.message().to_owned())
    })?;

    for (mname, def) in &file.materials {
        let m = material(&ctx, mname, def)?;
        let id = b.add_material(m);
        ctx.materials.insert(mname.clone(), id);
    }
    for item in &file.shapes {
        shape(&ctx, b, item)?;
    }
    for item in &file.lights {
        light(&ctx, b, item)?;
    }
    if let Some(env) = &file.environment {
        let at = |span, message| ctx.at(span, message);
        b.environment_map = Some(crate::env_map::from_toml(env, base_dir, &at)?);
    }
    if let Some(cam) = &file.camera {
        let def = cam.get_ref();
        let table = cam.span();
        if let Some(k) = &def.kind {
            return Err(ctx.at(k.span(), "`type` is not a key of [camera]"));
        }
        let eye = ctx.vec3(ctx.req(&def.eye, "eye", table.clone(), "[camera]")?, "eye")?;
        let target = ctx.vec3(
            ctx.req(&def.target, "target", table.clone(), "[camera]")?,
            "target",
        )?;
        let up = match &def.up {
            Some(u) => ctx.dir(u, "up")?,
            None => Vec3::Y,
        };
        let yfov = match &def.yfov_deg {
            Some(f) => ctx.scalar(f, "yfov_deg", 0.0, true, 179.999)?,
            None => 40.0,
        };
        let aspect = def
            .aspect
            .as_ref()
            .map(|a| ctx.scalar(a, "aspect", 0.0, true, f32::INFINITY))
            .transpose()?;
        let c = Camera::look_at("camera", eye, target, up, yfov.to_radians(), aspect).ok_or_else(
            || {
                ctx.at(
                    table,
                    "degenerate camera: eye equals target or up is parallel to the view direction",
                )
            },
        )?;
        b.cameras.insert(0, c);
    }
    Ok(())
}

fn material(ctx: &Ctx, mname: &str, def: &Spanned<MaterialDef>) -> Result<Material, SceneError> {
    let table = def.span();
    let d = def.get_ref();
    let kind = ctx.check_kind(
        &d.kind,
        d.present(),
        table.clone(),
        "materials",
        material_allowed,
    )?;
    let what = format!("material `{mname}`");
    let model = match kind {
        "lambert" => MaterialModel::Lambert {
            albedo: ctx.color(
                ctx.req(&d.albedo, "albedo", table, &what)?,
                "albedo",
                Some(1.0),
            )?,
        },
        "ward" => {
            let rho_d = ctx.color(
                ctx.req(&d.rho_d, "rho_d", table.clone(), &what)?,
                "rho_d",
                Some(1.0),
            )?;
            let rho_s = ctx.color(
                ctx.req(&d.rho_s, "rho_s", table.clone(), &what)?,
                "rho_s",
                Some(1.0),
            )?;
            let (ax, ay) = match (&d.alpha, &d.alpha_x, &d.alpha_y) {
                (Some(a), None, None) => {
                    let a = ctx.scalar(a, "alpha", 0.0, true, 1.0)?;
                    (a, a)
                }
                (None, Some(x), Some(y)) => (
                    ctx.scalar(x, "alpha_x", 0.0, true, 1.0)?,
                    ctx.scalar(y, "alpha_y", 0.0, true, 1.0)?,
                ),
                (Some(a), _, _) => {
                    return Err(ctx.at(
                        a.span(),
                        "give either `alpha` or `alpha_x` and `alpha_y`, not both",
                    ));
                }
                _ => {
                    return Err(ctx.at(
                        table,
                        format!("{what} needs `alpha` (or `alpha_x` and `alpha_y`)"),
                    ));
                }
            };
            MaterialModel::Ward {
                rho_d,
                rho_s,
                alpha_x: ax,
                alpha_y: ay,
            }
        }
        _ => {
            let base_color = ctx.color(
                ctx.req(&d.base_color, "base_color", table.clone(), &what)?,
                "base_color",
                Some(1.0),
            )?;
            let metallic = ctx.scalar(
                ctx.req(&d.metallic, "metallic", table.clone(), &what)?,
                "metallic",
                0.0,
                false,
                1.0,
            )?;
            let roughness = ctx.scalar(
                ctx.req(&d.roughness, "roughness", table, &what)?,
                "roughness",
                0.0,
                false,
                1.0,
            )?;
            let specular_factor = d
                .specular
                .as_ref()
                .map(|s| ctx.scalar(s, "specular", 0.0, false, 1.0))
                .transpose()?
                .unwrap_or(1.0);
            let specular_color = d
                .specular_color
                .as_ref()
                .map(|s| ctx.color(s, "specular_color", None))
                .transpose()?
                .unwrap_or(Vec3::ONE);
            MaterialModel::Ggx {
                base_color,
                metallic,
                roughness,
                specular_factor,
                specular_color,
            }
        }
    };
    Ok(Material::new(mname, model))
}

/// The emission keys of an item (`emission` for shapes, `radiance` for lights).
fn emission(ctx: &Ctx, d: &ItemDef, radiance_key: &str) -> Result<Emit, SceneError> {
    let radiance = if radiance_key == "emission" {
        &d.emission
    } else {
        &d.radiance
    };
    match (radiance, &d.power) {
        (Some(r), Some(p)) => Err(ctx.at(
            p.span(),
            format!(
                "give either `{radiance_key}` or `power`, not both ({} given on line {})",
                radiance_key,
                line_col(ctx.src, r.span().start).0
            ),
        )),
        (Some(r), None) => {
            if let Some(c) = &d.color {
                return Err(ctx.at(c.span(), "`color` goes with `power`"));
            }
            Ok(Emit::Radiance(ctx.color(r, radiance_key, None)?))
        }
        (None, Some(p)) => {
            let pw = ctx.scalar(p, "power", 0.0, false, f32::INFINITY)?;
            let c = match &d.color {
                Some(c) => {
                    let c = ctx.color(c, "color", None)?;
                    if !(veach_lights::luminance(c) > 0.0) {
                        return Err(ctx.at(
                            d.color.as_ref().map_or(p.span(), |c| c.span()),
                            "`color` must not be black",
                        ));
                    }
                    c
                }
                None => Vec3::ONE,
            };
            Ok(Emit::Power(pw, c))
        }
        (None, None) => {
            if let Some(c) = &d.color {
                return Err(ctx.at(c.span(), "`color` goes with `power`"));
            }
            Ok(Emit::None)
        }
    }
}

/// The corner and two edges of a quad item.
fn quad_geometry(
    ctx: &Ctx,
    d: &ItemDef,
    table: Range<usize>,
) -> Result<(Vec3, Vec3, Vec3), SceneError> {
    let (corner, e1, e2) = match (&d.corner, &d.center) {
        (Some(c), None) => {
            let e1 = ctx.req(&d.edge1, "edge1", table.clone(), "a quad given by `corner`")?;
            let e2 = ctx.req(&d.edge2, "edge2", table.clone(), "a quad given by `corner`")?;
            for (k, v) in [
                ("size", d.size.as_ref().map(|s| s.span())),
                ("normal", d.normal.as_ref().map(|s| s.span())),
                ("tangent", d.tangent.as_ref().map(|s| s.span())),
            ] {
                if let Some(s) = v {
                    return Err(ctx.at(s, format!("`{k}` goes with `center`, not `corner`")));
                }
            }
            (
                ctx.vec3(c, "corner")?,
                ctx.vec3(e1, "edge1")?,
                ctx.vec3(e2, "edge2")?,
            )
        }
        (None, Some(c)) => {
            for (k, v) in [
                ("edge1", d.edge1.as_ref().map(|s| s.span())),
                ("edge2", d.edge2.as_ref().map(|s| s.span())),
            ] {
                if let Some(s) = v {
                    return Err(ctx.at(s, format!("`{k}` goes with `corner`, not `center`")));
                }
            }
            let center = ctx.vec3(c, "center")?;
            let size = ctx.req(&d.size, "size", table.clone(), "a quad given by `center`")?;
            let [w, h] = *size.get_ref();
            if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
                return Err(ctx.at(
                    size.span(),
                    format!("zero-size or invalid quad: size = [{w}, {h}] must be positive"),
                ));
            }
            let n = ctx.dir(
                ctx.req(
                    &d.normal,
                    "normal",
                    table.clone(),
                    "a quad given by `center`",
                )?,
                "normal",
            )?;
            let t = match &d.tangent {
                Some(t) => {
                    let t = ctx.vec3(t, "tangent")?;
                    (t - n * t.dot(n)).try_normalize().ok_or_else(|| {
                        ctx.at(
                            d.tangent.as_ref().map_or(table.clone(), |t| t.span()),
                            "`tangent` must not be parallel to `normal`",
                        )
                    })?
                }
                None => n.any_orthonormal_vector(),
            };
            // edge1 × edge2 = t × (n × t) = n.
            let bt = n.cross(t);
            let e1 = t * w;
            let e2 = bt * h;
            (center - 0.5 * e1 - 0.5 * e2, e1, e2)
        }
        (Some(c), Some(_)) => return Err(ctx.at(
            c.span(),
            "give a quad either by `corner` + edges or by `center` + `size` + `normal`, not both",
        )),
        (None, None) => {
            return Err(ctx.at(
                table,
                "a quad needs `corner`, `edge1`, `edge2` or `center`, `size`, `normal`",
            ));
        }
    };
    let area = e1.cross(e2).length();
    if !(area > 0.0 && area.is_finite())
        || crate::builder::face_normal(&[corner, corner + e1, corner + e1 + e2]).is_none()
    {
        let span = d
            .edge1
            .as_ref()
            .map(|s| s.span())
            .or(d.size.as_ref().map(|s| s.span()))
            .unwrap_or(table);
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

fn radius(ctx: &Ctx, d: &ItemDef, table: Range<usize>, what: &str) -> Result<f32, SceneError> {
    let r = ctx.req(&d.radius, "radius", table, what)?;
    let x = *r.get_ref();
    if !(x.is_finite() && x > 0.0) {
        return Err(ctx.at(r.span(), format!("`radius` = {x} must be positive")));
    }
    Ok(x)
}

fn shape(ctx: &Ctx, b: &mut Builder, item: &Spanned<ItemDef>) -> Result<(), SceneError> {
    let table = item.span();
    let d = item.get_ref();
    let kind = ctx.check_kind(&d.kind, d.present(), table.clone(), "shapes", |k| {
        allowed("shapes", k)
    })?;
    let emit = emission(ctx, d, "emission")?;
    let two_sided = d.two_sided.as_ref().is_some_and(|t| *t.get_ref());
    match kind {
        "mesh" => {
            let file = ctx.req(&d.file, "file", table.clone(), "a mesh shape")?;
            let ov = Overrides {
                material: d
                    .material
                    .as_ref()
                    .map(|m| ctx.material_ref(m))
                    .transpose()?,
            };
            let xf = match &d.transform {
                Some(t) => transform(ctx, t)?,
                None => Xform::IDENTITY,
            };
            let dir = ctx.base_dir.ok_or_else(|| {
                ctx.at(
                    file.span(),
                    "mesh files cannot be resolved without a base directory",
                )
            })?;
            let path = dir.join(file.get_ref());
            let pname = path.display().to_string();
            let ext = path
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
                .unwrap_or_default();
            let sub_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
            let start = b.triangles.len();
            // A mesh file that cannot be read (missing, a directory) is an error of this file,
            // at its `file` value; errors inside the mesh file name the mesh file.
            let read = || {
                std::fs::read(&path).map_err(|e| {
                    ctx.at(
                        file.span(),
                        format!("cannot read mesh file `{}` ({pname}): {e}", file.get_ref()),
                    )
                })
            };
            match ext.as_str() {
                "obj" => {
                    let bytes = read()?;
                    let text = String::from_utf8_lossy(&bytes);
                    crate::obj_loader::import(b, &text, Some(&sub_dir), &pname, &xf, &ov)?;
                }
                "gltf" | "glb" => {
                    let bytes = read()?;
                    crate::gltf_loader::import(b, &bytes, Some(&sub_dir), &pname, &xf, &ov)?;
                }
                _ => {
                    return Err(ctx.at(
                        file.span(),
                        format!("mesh file `{}` must be .obj, .gltf or .glb", file.get_ref()),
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
        }
        "quad" => {
            let m = ctx.material_ref(ctx.req(
                &d.material,
                "material",
                table.clone(),
                "a quad shape",
            )?)?;
            let (c, e1, e2) = quad_geometry(ctx, d, table)?;
            let sides = if two_sided { 2.0 } else { 1.0 };
            let l = emit.radiance(sides * PI * e1.cross(e2).length());
            push_quad(b, c, e1, e2, m, l, two_sided);
        }
        _ => {
            let m = ctx.material_ref(ctx.req(
                &d.material,
                "material",
                table.clone(),
                "a sphere shape",
            )?)?;
            let center = ctx.vec3(
                ctx.req(&d.center, "center", table.clone(), "a sphere shape")?,
                "center",
            )?;
            let r = radius(ctx, d, table, "a sphere shape")?;
            let l = emit.radiance(4.0 * PI * PI * r * r);
            b.push_sphere(center, r, m, l);
        }
    }
    Ok(())
}

fn transform(ctx: &Ctx, t: &Spanned<TransformDef>) -> Result<Xform, SceneError> {
    let d = t.get_ref();
    let translate = Vec3::from(d.translate.unwrap_or([0.0; 3]));
    let scale = match &d.scale {
        None => Vec3::ONE,
        Some(ScaleDef::Uniform(s)) => Vec3::splat(*s),
        Some(ScaleDef::Axes(a)) => Vec3::from(*a),
    };
    let rot = match (d.rotate_axis, d.rotate_deg) {
        (None, None) => Quat::IDENTITY,
        (Some(a), Some(deg)) => {
            let axis = Vec3::from(a)
                .try_normalize()
                .ok_or_else(|| ctx.at(t.span(), "`rotate_axis` must not be the zero vector"))?;
            Quat::from_axis_angle(axis, deg.to_radians())
        }
        _ => return Err(ctx.at(t.span(), "`rotate_axis` and `rotate_deg` go together")),
    };
    let m = Mat4::from_scale_rotation_translation(scale, rot, translate);
    let det = Mat4::from_scale_rotation_translation(scale, rot, Vec3::ZERO).determinant();
    if !m.is_finite() || !translate.is_finite() || !(det.abs() > 0.0) || !det.is_finite() {
        return Err(ctx.at(
            t.span(),
            "the transform must be finite and invertible (no zero scale)",
        ));
    }
    Ok(Xform::new(m))
}

fn light(ctx: &Ctx, b: &mut Builder, item: &Spanned<ItemDef>) -> Result<(), SceneError> {
    let table = item.span();
    let d = item.get_ref();
    let kind = ctx.check_kind(&d.kind, d.present(), table.clone(), "lights", |k| {
        allowed("lights", k)
    })?;
    match kind {
        "point" => {
            let position = ctx.vec3(
                ctx.req(&d.position, "position", table.clone(), "a point light")?,
                "position",
            )?;
            let intensity = match (&d.intensity, &d.power) {
                (Some(_), Some(p)) => {
                    return Err(ctx.at(p.span(), "give either `intensity` or `power`, not both"));
                }
                (Some(i), None) => {
                    if let Some(c) = &d.color {
                        return Err(ctx.at(c.span(), "`color` goes with `power`"));
                    }
                    ctx.color(i, "intensity", None)?
                }
                (None, Some(_)) => emission(ctx, d, "radiance")?.radiance(4.0 * PI),
                (None, None) => {
                    return Err(ctx.at(table, "a point light needs `intensity` or `power`"));
                }
            };
            let range = d
                .range
                .as_ref()
                .map(|r| ctx.scalar(r, "range", 0.0, true, f32::INFINITY))
                .transpose()?;
            if intensity.max_element() > 0.0 {
                b.lights
                    .push(PointLight::new(position, intensity, range).into());
            }
        }
        "spot" => {
            let position = ctx.vec3(
                ctx.req(&d.position, "position", table.clone(), "a spot light")?,
                "position",
            )?;
            let direction = match (&d.direction, &d.target) {
                (Some(v), None) => ctx.dir(v, "direction")?,
                (None, Some(t)) => (ctx.vec3(t, "target")? - position)
                    .try_normalize()
                    .ok_or_else(|| ctx.at(t.span(), "`target` equals `position`"))?,
                (Some(v), Some(_)) => {
                    return Err(ctx.at(v.span(), "give either `direction` or `target`, not both"));
                }
                (None, None) => {
                    return Err(ctx.at(table, "a spot light needs `direction` or `target`"));
                }
            };
            let intensity = ctx.color(
                ctx.req(&d.intensity, "intensity", table.clone(), "a spot light")?,
                "intensity",
                None,
            )?;
            let outer = d
                .outer_deg
                .as_ref()
                .map(|a| ctx.scalar(a, "outer_deg", 0.0, true, 90.0))
                .transpose()?
                .unwrap_or(45.0);
            let inner = d
                .inner_deg
                .as_ref()
                .map(|a| ctx.scalar(a, "inner_deg", 0.0, false, outer))
                .transpose()?
                .unwrap_or(0.0);
            let range = d
                .range
                .as_ref()
                .map(|r| ctx.scalar(r, "range", 0.0, true, f32::INFINITY))
                .transpose()?;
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
        }
        "directional" => {
            let direction = ctx.dir(
                ctx.req(
                    &d.direction,
                    "direction",
                    table.clone(),
                    "a directional light",
                )?,
                "direction",
            )?;
            let e = ctx.color(
                ctx.req(&d.irradiance, "irradiance", table, "a directional light")?,
                "irradiance",
                None,
            )?;
            if e.max_element() > 0.0 {
                b.directional.push((direction, e));
            }
        }
        "sky" => {
            let l = ctx.color(
                ctx.req(&d.radiance, "radiance", table, "a sky")?,
                "radiance",
                None,
            )?;
            if l.max_element() > 0.0 {
                b.environments.push(l);
            }
        }
        "sphere" => {
            let center = ctx.vec3(
                ctx.req(&d.center, "center", table.clone(), "a sphere light")?,
                "center",
            )?;
            let r = radius(ctx, d, table.clone(), "a sphere light")?;
            let emit = emission(ctx, d, "radiance")?;
            if matches!(emit, Emit::None) {
                return Err(ctx.at(table, "a sphere light needs `radiance` or `power`"));
            }
            let m = match &d.material {
                Some(m) => ctx.material_ref(m)?,
                None => b.emitter_material(),
            };
            let l = emit.radiance(4.0 * PI * PI * r * r);
            b.push_sphere(center, r, m, l);
        }
        _ => {
            let emit = emission(ctx, d, "radiance")?;
            if matches!(emit, Emit::None) {
                return Err(ctx.at(table, "a quad light needs `radiance` or `power`"));
            }
            let (c, e1, e2) = quad_geometry(ctx, d, table)?;
            let m = match &d.material {
                Some(m) => ctx.material_ref(m)?,
                None => b.emitter_material(),
            };
            let two_sided = d.two_sided.as_ref().is_some_and(|t| *t.get_ref());
            let sides = if two_sided { 2.0 } else { 1.0 };
            let l = emit.radiance(sides * PI * e1.cross(e2).length());
            push_quad(b, c, e1, e2, m, l, two_sided);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn line_col_counts_characters() {
        let s = "a = 1\nbé = 2\n";
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(line_col(s, 6), (2, 1));
        assert_eq!(line_col(s, s.find('=').unwrap()), (1, 3));
        let second_eq = s.rfind('=').unwrap();
        assert_eq!(line_col(s, second_eq), (2, 4));
    }
}
