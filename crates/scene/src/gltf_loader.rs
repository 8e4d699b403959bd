//! glTF 2.0 loader (Khronos glTF 2.0 specification; extensions KHR_lights_punctual,
//! KHR_materials_emissive_strength, KHR_materials_specular, EXT_mesh_gpu_instancing).
//!
//! The JSON is parsed and validated (index references) by the `gltf` crate; everything that
//! touches binary data (GLB chunks, buffers, accessors, images) is done here with explicit
//! bounds checks, so that no file can make the loader panic or over-allocate.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use base64::Engine;
use glam::{Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::{Mode, Semantic};
use veach_lights::{PointLight, SpotLight};

use crate::builder::{Builder, RawTriangle, Xform};
use crate::texture::{Filter, Texture, WrapMode, decode_image};
use crate::{AlphaMode, Camera, Material, MaterialModel, Overrides, SceneError, TextureBinding};

/// Extensions this loader implements, so that a file may require them.
const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_specular",
    "EXT_mesh_gpu_instancing",
];

/// Most elements that the accessors without a buffer view (all zeros, maybe sparse) of a file
/// may declare, all reads together: such an accessor has no data to validate its count
/// against, and it is read once per primitive (or node) that uses it.
const MAX_VIEWLESS_COUNT: usize = 1 << 22;

/// Imports the glTF asset in `bytes` into `b`, under the transform `xf`.
///
/// Everything is checked explicitly; as a last line of defence against a panic inside the
/// `gltf` crate (its validation indexes some arrays unchecked), the import runs under
/// `catch_unwind` and a panic becomes an error.
pub(crate) fn import(
    b: &mut Builder,
    bytes: &[u8],
    base_dir: Option<&Path>,
    name: &str,
    xf: &Xform,
    ov: &Overrides,
) -> Result<(), SceneError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        import_checked(b, bytes, base_dir, name, xf, ov)
    }))
    .unwrap_or_else(|_| {
        Err(SceneError::invalid(
            name,
            "malformed glTF (the gltf crate failed on it)",
        ))
    })
}

fn import_checked(
    b: &mut Builder,
    bytes: &[u8],
    base_dir: Option<&Path>,
    name: &str,
    xf: &Xform,
    ov: &Overrides,
) -> Result<(), SceneError> {
    let err = |m: String| SceneError::invalid(name, m);
    let (json, bin) = if bytes.starts_with(b"glTF") {
        split_glb(bytes).map_err(err)?
    } else {
        (bytes, None)
    };
    let json = json.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(json);
    let mut root: gltf::json::Root = gltf::json::deserialize::from_slice(json)
        .map_err(|e| err(format!("invalid glTF JSON: {e}")))?;

    let version = root.asset.version.trim().to_owned();
    if !version.starts_with("2.") && version != "2" {
        return Err(err(format!(
            "glTF version {version:?} is not supported (veach reads glTF 2.x)"
        )));
    }
    for ext in &root.extensions_required {
        if !SUPPORTED_REQUIRED.contains(&ext.as_str()) {
            return Err(SceneError::UnsupportedExtension {
                path: name.to_owned(),
                extension: ext.clone(),
            });
        }
    }
    // Checked above against our own list (the gltf crate's list is its own).
    root.extensions_required.clear();
    // gltf-json's primitive validation indexes `accessors` with POSITION unchecked.
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            for (sem, a) in &p.attributes {
                if a.value() >= root.accessors.len() {
                    return Err(err(format!(
                        "invalid glTF: meshes[{mi}].primitives[{pi}].attributes[{:?}]: accessor {} does not exist",
                        sem,
                        a.value()
                    )));
                }
            }
        }
    }
    // Validation of index references (gltf-json), minus three of its checks that are stricter
    // than the specification or than veach needs: an accessor without `bufferView` is valid
    // (glTF 2.0 §5.1.1: "When undefined, the accessor MUST be initialized with zeros"), a
    // texture's `source` may be provided by an extension (§5.29), and POSITION's `min`/`max`
    // are not used.
    let mut errors = Vec::new();
    {
        use gltf::json::validation::Validate;
        root.validate(&root, gltf::json::Path::new, &mut |path, error| {
            errors.push((path(), error))
        });
    }
    errors.retain(|(path, error)| {
        let p = path.as_str();
        let missing = matches!(error, gltf::json::validation::Error::Missing);
        let viewless = p.starts_with("accessors[") && p.ends_with("].bufferView");
        let min_max = p.contains("POSITION") && (p.ends_with(".min") || p.ends_with(".max"));
        // A texture's image may come from an extension (KHR_texture_basisu, ...): the texture
        // is then ignored with a warning.
        let sourceless = p.starts_with("textures[") && p.ends_with("].source");
        !(missing && (viewless || min_max || sourceless))
    });
    if !errors.is_empty() {
        let shown: Vec<String> = errors
            .iter()
            .take(3)
            .map(|(p, e)| format!("{p}: {e}"))
            .collect();
        let more = errors.len().saturating_sub(3);
        let tail = if more > 0 {
            format!(" (and {more} more)")
        } else {
            String::new()
        };
        return Err(err(format!("invalid glTF: {}{tail}", shown.join("; "))));
    }
    let doc = gltf::Document::from_json_without_validation(root);
    for ext in doc.extensions_used() {
        if !SUPPORTED_REQUIRED.contains(&ext) {
            b.warn(
                name,
                format!("extension {ext} is not supported and is ignored"),
            );
        }
    }

    let buffers = load_buffers(&doc, bin, base_dir);
    let mut ctx = Ctx {
        doc: &doc,
        buffers: &buffers,
        base_dir,
        name,
        images: HashMap::new(),
        scene_textures: HashMap::new(),
        emissive_textures: HashMap::new(),
        materials: Vec::new(),
        default_material: None,
        meshes: HashMap::new(),
        viewless_left: std::cell::Cell::new(MAX_VIEWLESS_COUNT),
    };
    ctx.build_materials(b, ov);
    ctx.traverse(b, xf, ov)
}

/// Splits a GLB container (glTF 2.0 §4.4) into its JSON chunk and optional BIN chunk.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    let u32_at = |o: usize| -> Option<u32> {
        let s = bytes.get(o..o.checked_add(4)?)?;
        Some(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    };
    let version = u32_at(4).ok_or("GLB header truncated")?;
    if version != 2 {
        return Err(format!(
            "GLB version {version} is not supported (expected 2)"
        ));
    }
    let length = u32_at(8).ok_or("GLB header truncated")? as usize;
    if length > bytes.len() {
        return Err(format!(
            "GLB header declares {length} bytes but the file has {}",
            bytes.len()
        ));
    }
    let data = &bytes[..length];
    let mut offset = 12usize;
    let mut json = None;
    let mut bin = None;
    let mut first = true;
    while offset < data.len() {
        let chunk_len = u32_at(offset).ok_or("GLB chunk header truncated")? as usize;
        let chunk_type = u32_at(offset + 4).ok_or("GLB chunk header truncated")?;
        let start = offset + 8;
        let end = start
            .checked_add(chunk_len)
            .filter(|e| *e <= data.len())
            .ok_or_else(|| format!("GLB chunk at byte {offset} runs past the end of the file"))?;
        let chunk = &data[start..end];
        match chunk_type {
            0x4E4F_534A => {
                if !first {
                    return Err("GLB JSON chunk is not the first chunk".to_owned());
                }
                json = Some(chunk);
            }
            0x004E_4942 if bin.is_none() => bin = Some(chunk),
            _ => {} // unknown chunks are ignored (§4.4.3.1)
        }
        if first && json.is_none() {
            return Err("GLB's first chunk is not JSON".to_owned());
        }
        first = false;
        offset = end;
    }
    let json = json.ok_or("GLB has no JSON chunk")?;
    Ok((json, bin))
}

/// Decodes a `data:` URI (base64 or percent-encoded payload).
fn decode_data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let rest = uri.strip_prefix("data:").ok_or("not a data URI")?;
    let (meta, payload) = rest.split_once(',').ok_or("data URI without ','")?;
    if meta.ends_with(";base64") {
        let cleaned: String = payload
            .chars()
            .filter(|c| !c.is_ascii_whitespace())
            .collect();
        base64::engine::general_purpose::STANDARD
            .decode(cleaned.as_bytes())
            .or_else(|_| {
                base64::engine::general_purpose::STANDARD_NO_PAD.decode(cleaned.as_bytes())
            })
            .map_err(|e| format!("invalid base64 in data URI: {e}"))
    } else {
        Ok(percent_decode(payload).into_bytes())
    }
}

/// Decodes `%XX` escapes (RFC 3986) in a relative URI; invalid escapes are kept as they are.
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'%' {
            if let Some(h) = bytes.get(i + 1..i + 3) {
                if let Ok(v) = u8::from_str_radix(std::str::from_utf8(h).unwrap_or("zz"), 16) {
                    out.push(v);
                    i += 3;
                    continue;
                }
            }
        }
        out.push(c);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Reads what a URI (data URI or relative file) points to.
fn read_uri(uri: &str, base_dir: Option<&Path>) -> Result<Vec<u8>, String> {
    if uri.starts_with("data:") {
        return decode_data_uri(uri);
    }
    if let Some((scheme, _)) = uri.split_once("://") {
        if scheme
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        {
            return Err(format!(
                "URI {uri:?}: only data: URIs and relative files are supported"
            ));
        }
    }
    let base = base_dir
        .ok_or_else(|| format!("external file {uri:?} cannot be read without a base directory"))?;
    let path = base.join(percent_decode(uri));
    std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The bytes of every buffer, each exactly `byteLength` long.
/// The bytes of every buffer, each exactly `byteLength` long, or why it is not available (an
/// error only if an accessor or image actually reads it).
fn load_buffers<'a>(
    doc: &gltf::Document,
    bin: Option<&'a [u8]>,
    base_dir: Option<&Path>,
) -> Vec<Result<Cow<'a, [u8]>, String>> {
    doc.buffers()
        .map(|buf| {
            let i = buf.index();
            let data: Cow<'a, [u8]> = match buf.source() {
                gltf::buffer::Source::Bin => Cow::Borrowed(bin.ok_or_else(|| {
                    format!("buffer {i} refers to the GLB BIN chunk, which is missing")
                })?),
                gltf::buffer::Source::Uri(uri) => {
                    Cow::Owned(read_uri(uri, base_dir).map_err(|e| format!("buffer {i}: {e}"))?)
                }
            };
            let len = buf.length();
            if data.len() < len {
                return Err(format!(
                    "buffer {i} declares {len} bytes but only {} are available",
                    data.len()
                ));
            }
            Ok(match data {
                Cow::Borrowed(d) => Cow::Borrowed(&d[..len]),
                Cow::Owned(mut d) => {
                    d.truncate(len);
                    Cow::Owned(d)
                }
            })
        })
        .collect()
}

/// Per-material emission, kept apart from the material (it becomes lights).
#[derive(Clone, Copy, Debug, Default)]
struct Emission {
    /// emissiveFactor × emissiveStrength.
    factor: Vec3,
    /// gltf texture index and texCoord set of the emissive texture.
    texture: Option<(usize, u8)>,
    /// glTF `doubleSided`: both faces emit.
    two_sided: bool,
}

/// A primitive's triangles, read once per mesh.
struct Prim {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: [Option<Vec<Vec2>>; 2],
    tris: Vec<[u32; 3]>,
    material: u32,
    /// Per-triangle emitted radiance (empty if the material does not emit).
    emission: Vec<Vec3>,
    two_sided: bool,
}

type DecodedImage = Option<(u32, u32, Arc<[Vec4]>)>;

struct Ctx<'d, 'b> {
    doc: &'d gltf::Document,
    buffers: &'d [Result<Cow<'b, [u8]>, String>],
    base_dir: Option<&'d Path>,
    name: &'d str,
    /// (image index, sRGB) → decoded texels.
    images: HashMap<(usize, bool), DecodedImage>,
    /// (texture index, sRGB) → index into the builder's textures.
    scene_textures: HashMap<(usize, bool), Option<u32>>,
    /// texture index → decoded emissive texture (used at load time only).
    emissive_textures: HashMap<usize, Option<Texture>>,
    /// gltf material index → (builder material, emission).
    materials: Vec<(u32, Emission)>,
    default_material: Option<u32>,
    /// mesh index → its primitives.
    meshes: HashMap<usize, Arc<Vec<Prim>>>,
    /// How many more elements accessors without a buffer view may produce.
    viewless_left: std::cell::Cell<usize>,
}

impl Ctx<'_, '_> {
    fn err(&self, m: impl Into<String>) -> SceneError {
        SceneError::invalid(self.name, m)
    }

    /// The bytes of a buffer view.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8], String> {
        let bi = view.buffer().index();
        let buf = self
            .buffers
            .get(bi)
            .ok_or_else(|| format!("bufferView {} refers to missing buffer {bi}", view.index()))?
            .as_ref()
            .map_err(Clone::clone)?;
        let start = view.offset();
        start
            .checked_add(view.length())
            .and_then(|end| buf.get(start..end))
            .ok_or_else(|| {
                format!(
                    "bufferView {} (offset {}, length {}) exceeds buffer {bi} ({} bytes)",
                    view.index(),
                    start,
                    view.length(),
                    buf.len()
                )
            })
    }

    /// Decoded texels of an image, cached.
    fn image(&mut self, b: &mut Builder, index: usize, srgb: bool) -> DecodedImage {
        if let Some(d) = self.images.get(&(index, srgb)) {
            return d.clone();
        }
        let decoded = self.decode(index, srgb);
        let out = match decoded {
            Ok((w, h, t)) => Some((w, h, Arc::<[Vec4]>::from(t))),
            Err(e) => {
                b.warn(self.name, format!("image {index}: {e}; texture ignored"));
                None
            }
        };
        self.images.insert((index, srgb), out.clone());
        out
    }

    fn decode(&self, index: usize, srgb: bool) -> Result<(u32, u32, Vec<Vec4>), String> {
        // From the JSON, not `Image::source`, which panics without `uri` and `bufferView`
        // or with a `bufferView` but no `mimeType` (the image crate guesses the format).
        let img = self
            .doc
            .as_json()
            .images
            .get(index)
            .ok_or_else(|| format!("no image {index}"))?;
        let bytes: Cow<[u8]> = match (&img.buffer_view, &img.uri) {
            (Some(v), _) => {
                let view = self
                    .doc
                    .views()
                    .nth(v.value())
                    .ok_or_else(|| format!("no bufferView {}", v.value()))?;
                Cow::Borrowed(self.view_bytes(&view)?)
            }
            (None, Some(uri)) => Cow::Owned(read_uri(uri, self.base_dir)?),
            (None, None) => return Err("image has neither uri nor bufferView".to_owned()),
        };
        decode_image(&bytes, srgb)
    }

    /// A texture with its sampler; `None` (after a warning) if its image cannot be decoded.
    fn texture(&mut self, b: &mut Builder, tex: &gltf::Texture, srgb: bool) -> Option<Texture> {
        let Some(source) = tex.source() else {
            b.warn(
                self.name,
                format!(
                    "texture {} has no image veach can read; ignored",
                    tex.index()
                ),
            );
            return None;
        };
        let img = source.index();
        let (w, h, texels) = self.image(b, img, srgb)?;
        let name = match self
            .doc
            .as_json()
            .images
            .get(img)
            .and_then(|j| j.uri.as_deref())
        {
            Some(uri) if !uri.starts_with("data:") => uri.to_owned(),
            _ => tex
                .name()
                .or(source.name())
                .map_or_else(|| format!("image {img}"), str::to_owned),
        };
        let mut t = Texture::new(name, w, h, texels)?;
        let sampler = tex.sampler();
        let wrap = |m: gltf::texture::WrappingMode| match m {
            gltf::texture::WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
            gltf::texture::WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
            gltf::texture::WrappingMode::Repeat => WrapMode::Repeat,
        };
        t.wrap_s = wrap(sampler.wrap_s());
        t.wrap_t = wrap(sampler.wrap_t());
        t.filter = match sampler.mag_filter() {
            Some(gltf::texture::MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Bilinear,
        };
        Some(t)
    }

    /// A binding to a scene texture (decoded once per texture and colour space).
    fn bind(
        &mut self,
        b: &mut Builder,
        info: &gltf::texture::Info,
        srgb: bool,
    ) -> Option<TextureBinding> {
        self.bind_texture(b, info.texture(), info.tex_coord(), srgb)
    }

    /// A binding to texture `tex` read with coordinate set `tex_coord`.
    fn bind_texture(
        &mut self,
        b: &mut Builder,
        tex: gltf::Texture,
        tex_coord: u32,
        srgb: bool,
    ) -> Option<TextureBinding> {
        let key = (tex.index(), srgb);
        let index = match self.scene_textures.get(&key) {
            Some(i) => *i,
            None => {
                let t = self.texture(b, &tex, srgb);
                let i = t.map(|t| {
                    b.textures.push(t);
                    (b.textures.len() - 1) as u32
                });
                self.scene_textures.insert(key, i);
                i
            }
        }?;
        Some(TextureBinding {
            texture: index,
            tex_coord: self.tex_coord(b, tex_coord),
        })
    }

    fn tex_coord(&self, b: &mut Builder, set: u32) -> u8 {
        if set > 1 {
            b.warn(
                self.name,
                format!("TEXCOORD_{set} is not supported; TEXCOORD_0 is used"),
            );
            0
        } else {
            set as u8
        }
    }

    fn build_materials(&mut self, b: &mut Builder, ov: &Overrides) {
        let doc = self.doc;
        for m in doc.materials() {
            let i = m.index().unwrap_or(0);
            if let Some(mat) = ov.material {
                self.materials.push((mat, Emission::default()));
                continue;
            }
            let pbr = m.pbr_metallic_roughness();
            let bc = pbr.base_color_factor();
            let (spec_factor, spec_color) = match m.specular() {
                Some(s) => {
                    if s.specular_texture().is_some() || s.specular_color_texture().is_some() {
                        b.warn(
                            self.name,
                            "KHR_materials_specular textures are ignored (factors are used)",
                        );
                    }
                    (s.specular_factor(), Vec3::from(s.specular_color_factor()))
                }
                None => (1.0, Vec3::ONE),
            };
            let model = MaterialModel::Ggx {
                base_color: Vec3::new(bc[0], bc[1], bc[2]),
                metallic: pbr.metallic_factor(),
                roughness: pbr.roughness_factor(),
                specular_factor: spec_factor,
                specular_color: spec_color,
            };
            let name = m
                .name()
                .map_or_else(|| format!("material {i}"), str::to_owned);
            let mut mat = Material::new(name, model);
            mat.double_sided = m.double_sided();
            mat.base_color_texture = pbr
                .base_color_texture()
                .and_then(|t| self.bind(b, &t, true));
            mat.metallic_roughness_texture = pbr
                .metallic_roughness_texture()
                .and_then(|t| self.bind(b, &t, false));
            mat.base_alpha = bc[3];
            if let Some(n) = m.normal_texture() {
                mat.normal_texture = self.bind_texture(b, n.texture(), n.tex_coord(), false);
                let scale = n.scale();
                mat.normal_scale = if scale.is_finite() { scale } else { 1.0 };
            }
            if m.occlusion_texture().is_some() {
                b.warn(self.name, "occlusion maps are ignored");
            }
            match m.alpha_mode() {
                gltf::material::AlphaMode::Opaque => {}
                gltf::material::AlphaMode::Mask => {
                    // glTF 2.0 §5.19: alphaCutoff defaults to 0.5 (and must not be negative).
                    let cutoff = m.alpha_cutoff().unwrap_or(0.5);
                    mat.alpha_mode = AlphaMode::Mask {
                        cutoff: if cutoff.is_finite() {
                            cutoff.max(0.0)
                        } else {
                            0.5
                        },
                    };
                }
                gltf::material::AlphaMode::Blend => b.warn(
                    self.name,
                    "alpha mode BLEND is not supported (rendered opaque)",
                ),
            }
            let strength = m.emissive_strength().unwrap_or(1.0);
            let factor = Vec3::from(m.emissive_factor()) * strength;
            let mut texture = None;
            if factor.max_element() > 0.0 {
                if let Some(info) = m.emissive_texture() {
                    let set = self.tex_coord(b, info.tex_coord());
                    let ti = info.texture().index();
                    if !self.emissive_textures.contains_key(&ti) {
                        let t = self.texture(b, &info.texture(), true);
                        self.emissive_textures.insert(ti, t);
                    }
                    texture = Some((ti, set));
                }
            }
            let idx = b.add_material(mat);
            self.materials.push((
                idx,
                Emission {
                    factor,
                    texture,
                    two_sided: m.double_sided(),
                },
            ));
        }
    }

    /// The builder material and emission of a primitive's material.
    fn material(
        &mut self,
        b: &mut Builder,
        index: Option<usize>,
        ov: &Overrides,
    ) -> (u32, Emission) {
        if let Some(m) = ov.material {
            return (m, Emission::default());
        }
        if let Some(e) = index.and_then(|i| self.materials.get(i)) {
            return *e;
        }
        // glTF 2.0 §3.9.6: the default material (metallic 1, roughness 1, white).
        let m = match self.default_material {
            Some(m) => m,
            None => {
                let m = b.add_material(Material::new(
                    "glTF default",
                    MaterialModel::Ggx {
                        base_color: Vec3::ONE,
                        metallic: 1.0,
                        roughness: 1.0,
                        specular_factor: 1.0,
                        specular_color: Vec3::ONE,
                    },
                ));
                self.default_material = Some(m);
                m
            }
        };
        (m, Emission::default())
    }

    /// The nodes to instantiate: the default scene, else scene 0, else all parentless nodes.
    fn roots(&self) -> Vec<usize> {
        let doc = self.doc;
        if let Some(s) = doc.default_scene().or_else(|| doc.scenes().next()) {
            return s.nodes().map(|n| n.index()).collect();
        }
        let mut has_parent = vec![false; doc.nodes().len()];
        for n in doc.nodes() {
            for c in n.children() {
                if let Some(p) = has_parent.get_mut(c.index()) {
                    *p = true;
                }
            }
        }
        (0..has_parent.len()).filter(|i| !has_parent[*i]).collect()
    }

    fn traverse(&mut self, b: &mut Builder, xf: &Xform, ov: &Overrides) -> Result<(), SceneError> {
        let doc = self.doc;
        if doc.scenes().len() > 1 {
            b.warn(
                self.name,
                "the file has several scenes; only the default one is loaded",
            );
        }
        let nodes: Vec<gltf::Node> = doc.nodes().collect();
        let mut visited = vec![false; nodes.len()];
        let mut stack: Vec<(usize, Mat4)> =
            self.roots().into_iter().rev().map(|i| (i, xf.m)).collect();
        while let Some((ni, parent)) = stack.pop() {
            let Some(node) = nodes.get(ni) else { continue };
            match visited.get_mut(ni) {
                Some(v) if !*v => *v = true,
                _ => {
                    b.warn(self.name, format!("node {ni} is reached more than once (cycle or several parents); skipped"));
                    continue;
                }
            }
            let local = node_matrix(node);
            let world = parent * local;
            if !world.is_finite() {
                b.warn(
                    self.name,
                    format!("node {ni} has a non-finite transform; skipped"),
                );
                continue;
            }
            if let Some(mesh) = node.mesh() {
                if node.skin().is_some() {
                    b.warn(
                        self.name,
                        "skins are ignored (meshes are loaded in their bind pose)",
                    );
                }
                let instances = self.instances(node)?;
                let prims = self.mesh(b, &mesh, ov)?;
                let per_instance = prims.iter().map(|p| p.tris.len()).sum::<usize>();
                b.count_work(self.name, per_instance.saturating_mul(instances.len()))?;
                for inst in &instances {
                    let x = Xform::new(world * *inst);
                    for p in prims.iter() {
                        self.emit(b, p, &x)?;
                    }
                }
            }
            if let Some(cam) = node.camera() {
                self.camera(b, &cam, node, &world);
            }
            if let Some(light) = node.light() {
                self.light(b, &light, &world);
            }
            for c in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((c.index(), world));
            }
        }
        Ok(())
    }

    /// Adds a primitive's triangles under the transform `x`.
    fn emit(&self, b: &mut Builder, p: &Prim, x: &Xform) -> Result<(), SceneError> {
        b.check_capacity(self.name, p.tris.len())?;
        let get = |v: &[Vec3], i: u32| v.get(i as usize).copied().unwrap_or(Vec3::ZERO);
        let get2 = |v: &[Vec2], i: u32| v.get(i as usize).copied().unwrap_or(Vec2::ZERO);
        for (k, t) in p.tris.iter().enumerate() {
            let pos = t.map(|i| get(&p.positions, i));
            let n = p.normals.as_ref().map(|ns| t.map(|i| get(ns, i)));
            let uv0 = p.uvs[0].as_ref().or(p.uvs[1].as_ref());
            let uv1 = p.uvs[1].as_ref().or(p.uvs[0].as_ref());
            let uv = [
                uv0.map_or([Vec2::ZERO; 3], |u| t.map(|i| get2(u, i))),
                uv1.map_or([Vec2::ZERO; 3], |u| t.map(|i| get2(u, i))),
            ];
            let e = p.emission.get(k).copied().unwrap_or(Vec3::ZERO);
            b.push_triangle(
                x,
                &RawTriangle { p: pos, n, uv },
                p.material,
                e,
                p.two_sided,
            );
        }
        Ok(())
    }

    /// The primitives of a mesh, read once.
    fn mesh(
        &mut self,
        b: &mut Builder,
        mesh: &gltf::Mesh,
        ov: &Overrides,
    ) -> Result<Arc<Vec<Prim>>, SceneError> {
        if let Some(m) = self.meshes.get(&mesh.index()) {
            return Ok(m.clone());
        }
        let mut prims = Vec::new();
        for (pi, prim) in mesh.primitives().enumerate() {
            let what = format!("mesh {} primitive {pi}", mesh.index());
            match self
                .primitive(b, &prim, ov)
                .map_err(|e| self.err(format!("{what}: {e}")))?
            {
                Some(p) => prims.push(p),
                None => b.skipped_primitives += 1,
            }
        }
        let prims = Arc::new(prims);
        self.meshes.insert(mesh.index(), prims.clone());
        Ok(prims)
    }

    fn primitive(
        &mut self,
        b: &mut Builder,
        prim: &gltf::Primitive,
        ov: &Overrides,
    ) -> Result<Option<Prim>, String> {
        let mode = prim.mode();
        if !matches!(
            mode,
            Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
        ) {
            b.warn(
                self.name,
                format!("{mode:?} primitives are skipped (only triangles are rendered)"),
            );
            return Ok(None);
        }
        let Some(pos_acc) = prim.get(&Semantic::Positions) else {
            b.warn(self.name, "a primitive without POSITION is skipped");
            return Ok(None);
        };
        if prim.morph_targets().next().is_some() {
            b.warn(self.name, "morph targets are ignored");
        }
        if prim.get(&Semantic::Colors(0)).is_some() {
            b.warn(self.name, "vertex colours are ignored");
        }
        if prim.get(&Semantic::Tangents).is_some() {
            b.warn(
                self.name,
                "TANGENT attributes are not read (normal maps use per-triangle tangents from the UVs)",
            );
        }
        let positions = self.read_vec3(&pos_acc, "POSITION")?;
        let n = positions.len();
        let normals = match prim.get(&Semantic::Normals) {
            Some(a) => {
                let v = self.read_vec3(&a, "NORMAL")?;
                if v.len() != n {
                    return Err(format!(
                        "NORMAL has {} elements but POSITION has {n}",
                        v.len()
                    ));
                }
                Some(v)
            }
            None => None,
        };
        let mut uvs: [Option<Vec<Vec2>>; 2] = [None, None];
        for (set, slot) in uvs.iter_mut().enumerate() {
            if let Some(a) = prim.get(&Semantic::TexCoords(set as u32)) {
                let v = self.read_vec2(&a, &format!("TEXCOORD_{set}"))?;
                if v.len() != n {
                    return Err(format!(
                        "TEXCOORD_{set} has {} elements but POSITION has {n}",
                        v.len()
                    ));
                }
                *slot = Some(v);
            }
        }
        let indices: Vec<u32> = match prim.indices() {
            Some(a) => {
                let idx = self.read_indices(&a)?;
                if let Some(bad) = idx.iter().find(|i| **i as usize >= n) {
                    return Err(format!("index {bad} out of range ({n} vertices)"));
                }
                idx
            }
            None => {
                let n32 = u32::try_from(n).map_err(|_| "too many vertices".to_owned())?;
                (0..n32).collect()
            }
        };
        let tris = assemble(mode, &indices);
        let (material, em) = self.material(b, prim.material().index(), ov);
        let emission = self.triangle_emission(&em, &tris, &uvs);
        Ok(Some(Prim {
            positions,
            normals,
            uvs,
            tris,
            material,
            emission,
            two_sided: em.two_sided,
        }))
    }

    /// Per-triangle radiance: the factor, times the emissive texture's mean over the triangle's
    /// UV footprint (16 stratified barycentric points) when there is one.
    fn triangle_emission(
        &self,
        em: &Emission,
        tris: &[[u32; 3]],
        uvs: &[Option<Vec<Vec2>>; 2],
    ) -> Vec<Vec3> {
        if !(em.factor.max_element() > 0.0) {
            return Vec::new();
        }
        let tex = em
            .texture
            .and_then(|(ti, set)| Some((self.emissive_textures.get(&ti)?.as_ref()?, set)));
        let Some((tex, set)) = tex else {
            return vec![em.factor; tris.len()];
        };
        let uv = uvs[set as usize].as_ref().or(uvs[0].as_ref());
        let Some(uv) = uv else {
            // No coordinates: every point reads texture coordinate (0, 0).
            let c = tex.sample(Vec2::ZERO);
            return vec![em.factor * Vec3::new(c.x, c.y, c.z); tris.len()];
        };
        let pts = footprint_points();
        tris.iter()
            .map(|t| {
                let [a, b1, c] = t.map(|i| uv.get(i as usize).copied().unwrap_or(Vec2::ZERO));
                let mut sum = Vec3::ZERO;
                for (w1, w2) in pts.iter() {
                    let p = a * (1.0 - w1 - w2) + b1 * *w1 + c * *w2;
                    let s = tex.sample(p);
                    sum += Vec3::new(s.x, s.y, s.z);
                }
                em.factor * sum / pts.len() as f32
            })
            .collect()
    }

    /// EXT_mesh_gpu_instancing: the per-instance transforms (identity without the extension).
    fn instances(&self, node: &gltf::Node) -> Result<Vec<Mat4>, SceneError> {
        let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else {
            return Ok(vec![Mat4::IDENTITY]);
        };
        let attrs = ext.get("attributes").and_then(|a| a.as_object());
        let Some(attrs) = attrs else {
            return Ok(vec![Mat4::IDENTITY]);
        };
        let acc = |key: &str| -> Result<Option<gltf::Accessor>, SceneError> {
            match attrs.get(key) {
                None => Ok(None),
                Some(v) => {
                    let i = v.as_u64().ok_or_else(|| {
                        self.err(format!("EXT_mesh_gpu_instancing {key} is not an index"))
                    })?;
                    self.doc
                        .accessors()
                        .nth(i as usize)
                        .map(Some)
                        .ok_or_else(|| {
                            self.err(format!("EXT_mesh_gpu_instancing {key}: no accessor {i}"))
                        })
                }
            }
        };
        let wrap = |e: String| {
            self.err(format!(
                "node {}: EXT_mesh_gpu_instancing: {e}",
                node.index()
            ))
        };
        let t = acc("TRANSLATION")?
            .map(|a| self.read_vec3(&a, "TRANSLATION"))
            .transpose()
            .map_err(wrap)?;
        let s = acc("SCALE")?
            .map(|a| self.read_vec3(&a, "SCALE"))
            .transpose()
            .map_err(wrap)?;
        let r = acc("ROTATION")?
            .map(|a| self.read_vec4(&a, "ROTATION"))
            .transpose()
            .map_err(wrap)?;
        let counts: Vec<usize> = [
            t.as_ref().map(Vec::len),
            s.as_ref().map(Vec::len),
            r.as_ref().map(Vec::len),
        ]
        .into_iter()
        .flatten()
        .collect();
        let Some(&count) = counts.first() else {
            return Ok(vec![Mat4::IDENTITY]);
        };
        if counts.iter().any(|c| *c != count) {
            return Err(wrap("attributes have different counts".to_owned()));
        }
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            let tr = t
                .as_ref()
                .and_then(|v| v.get(i))
                .copied()
                .unwrap_or(Vec3::ZERO);
            let sc = s
                .as_ref()
                .and_then(|v| v.get(i))
                .copied()
                .unwrap_or(Vec3::ONE);
            let ro = r
                .as_ref()
                .and_then(|v| v.get(i))
                .copied()
                .unwrap_or(Vec4::W);
            let q = unit_quat(ro);
            out.push(Mat4::from_scale_rotation_translation(sc, q, tr));
        }
        Ok(out)
    }

    fn camera(&self, b: &mut Builder, cam: &gltf::Camera, node: &gltf::Node, world: &Mat4) {
        let name = cam
            .name()
            .or(node.name())
            .map_or_else(|| format!("camera {}", cam.index()), str::to_owned);
        // From the JSON, not `Camera::projection`, which panics on a camera whose `type`
        // has no matching object.
        let json = self.doc.as_json().cameras.get(cam.index());
        let kind = json.map(|j| (&j.type_, j.perspective.as_ref()));
        match kind {
            Some((
                gltf::json::validation::Checked::Valid(gltf::json::camera::Type::Perspective),
                Some(p),
            )) => {
                let position = world.transform_point3(Vec3::ZERO);
                let forward = world.transform_vector3(Vec3::NEG_Z);
                let up = world.transform_vector3(Vec3::Y);
                match Camera::from_frame(
                    name.clone(),
                    position,
                    forward,
                    up,
                    p.yfov,
                    p.aspect_ratio,
                ) {
                    Some(c) => b.cameras.push(c),
                    None => b.warn(
                        self.name,
                        format!("{name}: degenerate perspective camera skipped"),
                    ),
                }
            }
            Some((
                gltf::json::validation::Checked::Valid(gltf::json::camera::Type::Orthographic),
                _,
            )) => {
                b.warn(
                    self.name,
                    format!("{name}: orthographic cameras are not supported; skipped"),
                );
            }
            _ => b.warn(self.name, format!("{name}: invalid camera skipped")),
        }
    }

    fn light(&self, b: &mut Builder, light: &gltf::khr_lights_punctual::Light, world: &Mat4) {
        use gltf::khr_lights_punctual::Kind;
        let color = Vec3::from(light.color());
        let intensity = light.intensity();
        if !(intensity.is_finite()
            && intensity >= 0.0
            && color.is_finite()
            && color.min_element() >= 0.0)
        {
            b.warn(
                self.name,
                format!(
                    "light {}: invalid colour or intensity; skipped",
                    light.index()
                ),
            );
            return;
        }
        // 1 cd ↦ 1 W/sr and 1 lx ↦ 1 W/m² (see the crate documentation).
        let value = color * intensity;
        if !(value.max_element() > 0.0) {
            return; // emits nothing: not a light
        }
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let range = light.range().filter(|r| r.is_finite() && *r > 0.0);
        match light.kind() {
            Kind::Point => b
                .lights
                .push(PointLight::new(position, value, range).into()),
            Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                if direction == Vec3::ZERO {
                    b.warn(
                        self.name,
                        format!("light {}: degenerate direction; skipped", light.index()),
                    );
                    return;
                }
                b.lights.push(
                    SpotLight::new(
                        position,
                        direction,
                        value,
                        inner_cone_angle,
                        outer_cone_angle,
                        range,
                    )
                    .into(),
                );
            }
            Kind::Directional => {
                if direction == Vec3::ZERO {
                    b.warn(
                        self.name,
                        format!("light {}: degenerate direction; skipped", light.index()),
                    );
                    return;
                }
                b.directional.push((direction, value));
            }
        }
    }

    // ---- accessors -------------------------------------------------------------------------

    fn read_vec3(&self, a: &gltf::Accessor, what: &str) -> Result<Vec<Vec3>, String> {
        expect(a, what, Dimensions::Vec3, &[DataType::F32])?;
        let d = self.read(a)?;
        Ok(d.chunks_exact(3)
            .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
            .collect())
    }

    fn read_vec4(&self, a: &gltf::Accessor, what: &str) -> Result<Vec<Vec4>, String> {
        expect(
            a,
            what,
            Dimensions::Vec4,
            &[DataType::F32, DataType::I8, DataType::I16],
        )?;
        let d = self.read(a)?;
        Ok(d.chunks_exact(4)
            .map(|c| Vec4::new(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32))
            .collect())
    }

    fn read_vec2(&self, a: &gltf::Accessor, what: &str) -> Result<Vec<Vec2>, String> {
        expect(
            a,
            what,
            Dimensions::Vec2,
            &[DataType::F32, DataType::U8, DataType::U16],
        )?;
        if a.data_type() != DataType::F32 && !a.normalized() {
            return Err(format!(
                "{what} uses unnormalized integers (KHR_mesh_quantization)"
            ));
        }
        let d = self.read(a)?;
        Ok(d.chunks_exact(2)
            .map(|c| Vec2::new(c[0] as f32, c[1] as f32))
            .collect())
    }

    fn read_indices(&self, a: &gltf::Accessor) -> Result<Vec<u32>, String> {
        expect(
            a,
            "indices",
            Dimensions::Scalar,
            &[DataType::U8, DataType::U16, DataType::U32],
        )?;
        let d = self.read(a)?;
        Ok(d.iter().map(|v| *v as u32).collect())
    }

    /// All components of an accessor, converted to f64 (normalized integers mapped as glTF
    /// 2.0 §3.11 says), with the sparse substitution applied. Every byte range is checked.
    fn read(&self, a: &gltf::Accessor) -> Result<Vec<f64>, String> {
        let ai = a.index();
        let dims = a.dimensions().multiplicity();
        let cs = a.data_type().size();
        let elem = dims * cs;
        let count = a.count();
        let norm = a.normalized();
        let dt = a.data_type();
        let mut out: Vec<f64> = match a.view() {
            Some(view) => {
                let bytes = self.view_bytes(&view)?;
                let stride = view.stride().unwrap_or(elem);
                if stride < elem {
                    return Err(format!(
                        "accessor {ai}: byteStride {stride} is smaller than its element ({elem} bytes)"
                    ));
                }
                let need = if count == 0 {
                    Some(0)
                } else {
                    (count - 1)
                        .checked_mul(stride)
                        .and_then(|x| x.checked_add(elem))
                        .and_then(|x| x.checked_add(a.offset()))
                };
                match need {
                    Some(need) if need <= bytes.len() => {}
                    _ => {
                        return Err(format!(
                            "accessor {ai} ({count} elements of {elem} bytes, stride {stride}, offset {}) exceeds bufferView {} ({} bytes)",
                            a.offset(),
                            view.index(),
                            bytes.len()
                        ));
                    }
                }
                let mut out = Vec::with_capacity(count * dims);
                for i in 0..count {
                    let base = a.offset() + i * stride;
                    for c in 0..dims {
                        out.push(component(bytes, base + c * cs, dt, norm));
                    }
                }
                out
            }
            None => {
                let left = self.viewless_left.get();
                if count > left {
                    return Err(format!(
                        "accessor {ai} has no bufferView and an implausible count {count} (at \
                         most {MAX_VIEWLESS_COUNT} such elements per file, {left} left)"
                    ));
                }
                self.viewless_left.set(left - count);
                vec![0.0; count * dims]
            }
        };
        if let Some(sparse) = a.sparse() {
            let n = sparse.count();
            if n > count {
                return Err(format!(
                    "accessor {ai}: sparse count {n} exceeds count {count}"
                ));
            }
            let ib = self.view_bytes(&sparse.indices().view())?;
            let isize_ = match sparse.indices().index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            let ioff = sparse.indices().offset();
            let vb = self.view_bytes(&sparse.values().view())?;
            let voff = sparse.values().offset();
            let fits = |off: usize, size: usize, len: usize| {
                n.checked_mul(size)
                    .and_then(|x| x.checked_add(off))
                    .is_some_and(|x| x <= len)
            };
            if !fits(ioff, isize_, ib.len()) || !fits(voff, elem, vb.len()) {
                return Err(format!("accessor {ai}: sparse data exceeds its bufferView"));
            }
            let idt = match isize_ {
                1 => DataType::U8,
                2 => DataType::U16,
                _ => DataType::U32,
            };
            for k in 0..n {
                let idx = component(ib, ioff + k * isize_, idt, false) as usize;
                if idx >= count {
                    return Err(format!(
                        "accessor {ai}: sparse index {idx} out of range ({count})"
                    ));
                }
                for c in 0..dims {
                    let v = component(vb, voff + k * elem + c * cs, dt, norm);
                    if let Some(slot) = out.get_mut(idx * dims + c) {
                        *slot = v;
                    }
                }
            }
        }
        Ok(out)
    }
}

/// Checks an accessor's type and component type for a semantic.
fn expect(
    a: &gltf::Accessor,
    what: &str,
    dims: Dimensions,
    types: &[DataType],
) -> Result<(), String> {
    if a.dimensions() != dims || !types.contains(&a.data_type()) {
        return Err(format!(
            "{what} accessor {} is {:?} of {:?}, expected {dims:?} of {types:?}",
            a.index(),
            a.dimensions(),
            a.data_type()
        ));
    }
    Ok(())
}

/// One little-endian component at `offset` (0 if out of range, which the callers exclude).
fn component(bytes: &[u8], offset: usize, dt: DataType, normalized: bool) -> f64 {
    let get = |n: usize| bytes.get(offset..offset + n);
    match dt {
        DataType::I8 => get(1).map_or(0.0, |b| {
            let v = f64::from(b[0] as i8);
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }),
        DataType::U8 => get(1).map_or(0.0, |b| {
            let v = f64::from(b[0]);
            if normalized { v / 255.0 } else { v }
        }),
        DataType::I16 => get(2).map_or(0.0, |b| {
            let v = f64::from(i16::from_le_bytes([b[0], b[1]]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }),
        DataType::U16 => get(2).map_or(0.0, |b| {
            let v = f64::from(u16::from_le_bytes([b[0], b[1]]));
            if normalized { v / 65535.0 } else { v }
        }),
        DataType::U32 => get(4).map_or(0.0, |b| {
            f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        }),
        DataType::F32 => get(4).map_or(0.0, |b| {
            f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        }),
    }
}

/// Triangles of a primitive from its index list (glTF 2.0 §3.7.2.1 "Topology types").
fn assemble(mode: Mode, idx: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::Triangles => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        Mode::TriangleStrip => (0..idx.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i], idx[i + 2], idx[i + 1]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..idx.len().saturating_sub(1))
            .map(|i| [idx[0], idx[i], idx[i + 1]])
            .collect(),
        _ => Vec::new(),
    }
}

/// A node's local transform: its matrix, or T·R·S with the rotation quaternion normalised.
fn node_matrix(node: &gltf::Node) -> Mat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = unit_quat(Vec4::from(rotation));
            Mat4::from_scale_rotation_translation(Vec3::from(scale), q, Vec3::from(translation))
        }
    }
}

/// The unit quaternion (x, y, z, w) along `v`; the identity if `v` is zero or not finite.
fn unit_quat(v: Vec4) -> Quat {
    match v.try_normalize() {
        Some(u) => Quat::from_xyzw(u.x, u.y, u.z, u.w),
        None => Quat::IDENTITY,
    }
}

/// 16 stratified barycentric points (b1, b2) of a triangle: the centres of a 4 × 4 grid on the
/// unit square (u, v) mapped by the area-preserving warp b1 = √u (1 − v), b2 = √u v (so that
/// b0 = 1 − √u), i.e. one point in each of 16 equal-area strata of the triangle.
fn footprint_points() -> [(f32, f32); 16] {
    let mut pts = [(0.0, 0.0); 16];
    for (k, p) in pts.iter_mut().enumerate() {
        let u = ((k / 4) as f32 + 0.5) / 4.0;
        let v = ((k % 4) as f32 + 0.5) / 4.0;
        let su = u.sqrt();
        *p = (su * (1.0 - v), su * v);
    }
    pts
}
