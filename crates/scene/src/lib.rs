//! # veach-scene
//!
//! Loads scenes for veach and flattens them into what a renderer reads: world-space triangles
//! (for the BVH) with a parallel array of shading data, analytic spheres, materials (a BSDF
//! template plus textures), decoded textures, lights and pinhole cameras.
//!
//! Three formats, dispatched on the file extension by [`load`]:
//!
//! * **glTF 2.0** (`.gltf`, `.glb`; [`load_gltf_slice`]): the Khronos glTF 2.0 specification,
//!   with `KHR_lights_punctual`, `KHR_materials_emissive_strength`, `KHR_materials_specular`
//!   (factors) and `EXT_mesh_gpu_instancing`. See [the glTF notes](#gltf-20).
//! * **Wavefront OBJ + MTL** (`.obj`; [`load_obj_str`]), parsed by `tobj` (faces) and by this
//!   crate (MTL). See [the OBJ notes](#wavefront-obj--mtl).
//! * **veach's own TOML format** (`.toml`; [`load_toml_str`]): a camera, named materials,
//!   shapes (meshes from files, quads, spheres) and lights. Its reference is
//!   `docs/scene-format.md`, generated from the schema in [`toml_format`].
//!
//! ## Conventions
//! * Right-handed world space, +Y up (glTF 2.0 §3.4 "Coordinate system and units"); metres.
//! * A triangle's front face is the side of `(v1 − v0) × (v2 − v0)`: counter-clockwise seen
//!   from the front (glTF 2.0 §3.7.2.1, and the OBJ convention). Transforms with a negative
//!   determinant have their triangles' winding reversed so that this stays true in world space
//!   (glTF 2.0 §3.5.3: "When a mesh primitive uses any triangle-based topology, the determinant
//!   of the node's global transform defines the winding order").
//! * Shading normals are transformed by the inverse transpose of the node's linear part and
//!   normalised; without a `NORMAL` attribute (or `vn` data) they are the flat face normal.
//! * Texture coordinates use glTF's convention ((0, 0) = top-left of the image; see
//!   [`texture`]).
//! * Colours are linear Rec. 709 RGB.
//!
//! ## Radiometric convention
//! veach is radiometric: emitted radiance in W m⁻² sr⁻¹, intensity in W/sr, irradiance in
//! W m⁻². glTF's light units are photometric (KHR_lights_punctual: point and spot intensity in
//! candela = lm/sr, directional illuminance in lux = lm/m²), while its emission
//! (`emissiveFactor` × `KHR_materials_emissive_strength`) is a unitless radiance-like
//! quantity that real-time viewers add to the output unscaled, "nits-like".
//!
//! **veach reads glTF 1 : 1: 1 cd is taken as 1 W/sr, 1 lx as 1 W/m², and an emissive value of
//! 1 as a radiance of 1 W m⁻² sr⁻¹.** This is what the Khronos glTF Sample Viewer and three.js
//! do (their shaders multiply `light.intensity` straight into the BRDF and add the emissive
//! term unscaled), so the sample assets, which were tuned in such viewers, keep the balance
//! their authors saw between punctual lights and emissive surfaces. The physically exact
//! alternative (683 lm/W at 555 nm) would make every punctual light 683× dimmer than the
//! emissive surfaces next to it (a 180 cd bulb of LightsPunctualLamp would light its
//! surroundings less than its own emissive shade does).
//!
//! ## glTF 2.0
//! * The default scene (`scene`), else scene 0, else every node without a parent. Node
//!   hierarchies are flattened with their TRS or matrix transforms; a node reached twice (a
//!   cycle or a second parent, both invalid) is skipped with a warning.
//! * Primitive modes `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` (glTF 2.0 §3.7.2.1),
//!   indexed or not; `POINTS` and the line modes are skipped with a warning (and counted in
//!   [`LoadStats::skipped_primitives`]).
//! * Accessors are read by this crate, with every offset, stride and count checked against the
//!   buffer that holds it (glTF 2.0 §3.6.2): interleaved views, sparse accessors (§3.6.2.3),
//!   accessors without a buffer view (zeros), normalized integer texture coordinates. Buffers
//!   may be the GLB `BIN` chunk, `data:` URIs (base64) or files next to the asset.
//! * Materials: `pbrMetallicRoughness` factors and textures (baseColor sRGB-decoded,
//!   metallicRoughness with B = metallic and G = roughness), the texture's `texCoord` (0 or 1),
//!   sampler wrap modes and `magFilter`; `KHR_materials_specular` factors (its textures are
//!   ignored with a warning); `doubleSided`; `normalTexture` with its `scale` (tangent frame
//!   per triangle from the UVs: [`Material::mapped_normal`]); `alphaMode` `MASK` with
//!   `alphaCutoff` (cut-outs for every ray: [`AlphaMode`]). Occlusion and transmission maps,
//!   alpha mode `BLEND` (rendered opaque), `TANGENT` attributes and vertex colours are ignored
//!   (with a warning).
//! * Emission: `emissiveFactor` × `emissiveStrength` (× `emissiveTexture`). Each triangle with
//!   non-zero emission becomes a [`Light::Triangle`] emitting from its front face only unless
//!   the material is `doubleSided`. **Approximation:** an emitter has one radiance per
//!   triangle; with an emissive texture it is the factor times the mean of the texture over the
//!   triangle's UV footprint, estimated from 16 stratified points of the triangle.
//! * `KHR_lights_punctual`: point, spot (cone angles) and directional lights, with `range`,
//!   placed by their node (position = node origin, direction = node −Z) and converted with the
//!   [radiometric convention](#radiometric-convention).
//! * Perspective cameras (`yfov`, optional `aspectRatio`) placed by their node; orthographic
//!   cameras are skipped with a warning.
//! * A file whose `extensionsRequired` names anything else (`KHR_draco_mesh_compression`,
//!   `KHR_mesh_quantization`, `KHR_materials_unlit`, `KHR_texture_transform`, ...) is refused
//!   with [`SceneError::UnsupportedExtension`] naming the extension.
//!
//! ## Wavefront OBJ + MTL
//! * Faces (triangles, quads, polygons as fans; negative indices) by `tobj`; points and lines
//!   are ignored.
//! * MTL: `Kd` → [`MaterialModel::Lambert`]; if `Ks` is non-zero, [`MaterialModel::Ward`] with
//!   ρd = Kd, ρs = Ks and α = √(2 / (Ns + 2)), the correspondence between a Blinn–Phong
//!   exponent and a Beckmann roughness of Walter et al. 2007 ("Microfacet Models for Refraction
//!   through Rough Surfaces", §5.2), which Ward's lobe shares to first order; `Ke` → emission
//!   from the front face; `map_Kd` → base-colour texture (multiplied by Kd, as the MTL
//!   specification says). A missing MTL file or material gives a warning and a grey Lambertian
//!   material (albedo 0.5).
//! * OBJ has no camera: [`Camera::frame_bounds`] makes one.
//!
//! ## Robustness
//! No input makes a loader panic or allocate more than the data it was given justifies: every
//! index and size that comes from a file is checked before use, and errors name the file
//! ([`SceneError`]). Degenerate or non-finite triangles are dropped and counted
//! ([`LoadStats::degenerate_triangles`]).
//!
//! ## Scenes without lights
//! A scene in which nothing emits (most glTF models) loads like any other, with a warning in
//! [`LoadStats::warnings`]; [`Scene::has_lights`] tells. What to light it with is the caller's
//! choice: [`LoadOptions::sky`] adds a sky at load time, [`Scene::add_sky`] afterwards.

mod builder;
mod camera;
mod env_map;
mod error;
mod gltf_loader;
mod material;
mod obj_loader;
pub mod texture;
pub mod toml_format;

use std::path::Path;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3};
pub use veach_bsdf::Bsdf;
pub use veach_lights::{Light, TriangleSampling};

pub use camera::Camera;
pub use env_map::{
    EnvironmentImage, EnvironmentOptions, load_environment_map, read_environment_image,
};
pub use error::SceneError;
pub use material::{AlphaMode, Material, MaterialModel, TextureBinding, uv_derivatives};
pub use texture::{Filter, Texture, WrapMode};

/// Shading data of one triangle, parallel to [`Scene::triangles`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleInfo {
    /// Unit shading normals at the three vertices (world space); the flat face normal where
    /// the file gives none.
    pub normals: [Vec3; 3],
    /// Texture coordinates at the three vertices, for `TEXCOORD_0` (`uvs[0]`) and `TEXCOORD_1`
    /// (`uvs[1]`); a set the file lacks is a copy of the other one, or zeros.
    pub uvs: [[Vec2; 3]; 2],
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// Index into [`Scene::lights`] of the [`Light::Triangle`] this triangle is, if it emits.
    pub light: Option<u32>,
}

impl TriangleInfo {
    /// The interpolated, normalised shading normal at barycentric coordinates `(b1, b2)` (the
    /// weights of vertices 1 and 2).
    pub fn normal_at(&self, b: Vec2) -> Vec3 {
        let [n0, n1, n2] = self.normals;
        let n = n0 * (1.0 - b.x - b.y) + n1 * b.x + n2 * b.y;
        n.try_normalize().unwrap_or(n0)
    }

    /// The interpolated texture coordinates (both sets) at barycentric coordinates `(b1, b2)`.
    pub fn uvs_at(&self, b: Vec2) -> [Vec2; 2] {
        self.uvs
            .map(|[a, c1, c2]| a * (1.0 - b.x - b.y) + c1 * b.x + c2 * b.y)
    }
}

/// An analytic sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre (world space).
    pub center: Vec3,
    /// Radius (positive).
    pub radius: f32,
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// Index into [`Scene::lights`] of the [`Light::Sphere`] this sphere is, if it emits.
    pub light: Option<u32>,
}

/// What loading found besides the scene.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LoadStats {
    /// Triangles (and spheres) dropped because they were degenerate (no area) or had a
    /// non-finite coordinate.
    pub degenerate_triangles: usize,
    /// Primitives skipped: glTF points and lines, primitives without positions.
    pub skipped_primitives: usize,
    /// Wall-clock time of the load, textures included.
    pub load_time: Duration,
    /// Everything that was ignored or approximated, one line each, prefixed by the file.
    pub warnings: Vec<String>,
}

/// How to load.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// If set, adds a [`Light::Environment`] of this constant radiance, as [`Scene::add_sky`]
    /// does, to every scene (lit or not).
    pub sky: Option<Vec3>,
    /// How emissive triangles are sampled.
    pub triangle_sampling: TriangleSampling,
    /// The aspect ratio (width / height) used to frame a camera for files without one.
    pub default_aspect: f32,
    /// If set, adds a [`Light::EnvironmentMap`] read from this file (`.hdr` or `.exr`); it
    /// replaces the file's own environment and constant skies (with a warning), and together
    /// with [`LoadOptions::sky`] it is an error (one environment at most).
    pub environment: Option<EnvironmentOptions>,
}

impl Default for LoadOptions {
    /// No sky, spherical-triangle (solid angle) sampling, aspect 1, no environment map.
    fn default() -> Self {
        LoadOptions {
            sky: None,
            triangle_sampling: TriangleSampling::SolidAngle,
            default_aspect: 1.0,
            environment: None,
        }
    }
}

/// A loaded scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// World-space triangle vertices; counter-clockwise is the front face.
    pub triangles: Vec<[Vec3; 3]>,
    /// Shading data, parallel to `triangles`.
    pub triangle_info: Vec<TriangleInfo>,
    /// Analytic spheres.
    pub spheres: Vec<Sphere>,
    /// Materials, indexed by [`TriangleInfo::material`] and [`Sphere::material`].
    pub materials: Vec<Material>,
    /// Decoded textures, indexed by [`TextureBinding::texture`].
    pub textures: Vec<Texture>,
    /// Light sources: emissive triangles and spheres, punctual lights, environments.
    pub lights: Vec<Light>,
    /// Cameras; never empty (a framing camera is made for files without one).
    pub cameras: Vec<Camera>,
    /// Axis-aligned bounds of the geometry (triangles and spheres), `(min, max)`; both zero for
    /// a scene without geometry.
    pub bounds: (Vec3, Vec3),
    /// Diagnostics.
    pub stats: LoadStats,
}

impl Scene {
    /// The BSDF of triangle `triangle` at barycentric coordinates `b = (b1, b2)`: its material
    /// with textures evaluated at the interpolated texture coordinates. A grey Lambertian BSDF
    /// if the index is out of range.
    pub fn triangle_bsdf(&self, triangle: usize, b: Vec2) -> Bsdf {
        let Some(info) = self.triangle_info.get(triangle) else {
            return Material::default_grey().bsdf_at(&[], [Vec2::ZERO; 2]);
        };
        match self.materials.get(info.material as usize) {
            Some(m) => m.bsdf_at(&self.textures, info.uvs_at(b)),
            None => Material::default_grey().bsdf_at(&[], [Vec2::ZERO; 2]),
        }
    }

    /// Whether anything lights the scene: a light of positive, finite power (the lights a
    /// power-proportional light sampler can choose). A scene without one loads with a warning
    /// and renders black until a light is added, e.g. by [`Scene::add_sky`].
    pub fn has_lights(&self) -> bool {
        self.lights.iter().any(|l| {
            let p = l.power();
            p > 0.0 && p.is_finite()
        })
    }

    /// Adds a constant environment ([`Light::Environment`]) of radiance `radiance`, sized to the
    /// scene's bounds: the same light that [`LoadOptions::sky`] adds at load time. (It does not
    /// remove the load's warning that the file has no light.)
    pub fn add_sky(&mut self, radiance: Vec3) {
        let r = scene_radius(self.bounds);
        self.lights
            .push(veach_lights::ConstantEnvironment::new(radiance, r).into());
    }

    /// Number of triangles that are lights.
    pub fn emissive_triangle_count(&self) -> usize {
        self.triangle_info
            .iter()
            .filter(|t| t.light.is_some())
            .count()
    }

    /// A few lines describing the scene: triangles, emissive triangles, spheres, lights by
    /// type, materials, textures, cameras, bounds and load statistics.
    pub fn summary(&self) -> String {
        let mut counts = [0usize; 6];
        for l in &self.lights {
            let k = match l {
                Light::Triangle(_) => 0,
                Light::Sphere(_) => 1,
                Light::Point(_) => 2,
                Light::Spot(_) => 3,
                Light::Directional(_) => 4,
                Light::Environment(_) | Light::EnvironmentMap(_) => 5,
            };
            counts[k] += 1;
        }
        let power: f32 = self
            .lights
            .iter()
            .filter(|l| !l.is_environment())
            .map(Light::power)
            .sum();
        let (lo, hi) = self.bounds;
        let mut s = String::new();
        s += &format!(
            "triangles: {} ({} emissive), spheres: {}\n",
            self.triangles.len(),
            self.emissive_triangle_count(),
            self.spheres.len()
        );
        s += &format!(
            "lights: {} (triangle {}, sphere {}, point {}, spot {}, directional {}, environment {}); power {:.4} W excluding environments\n",
            self.lights.len(),
            counts[0],
            counts[1],
            counts[2],
            counts[3],
            counts[4],
            counts[5],
            power
        );
        s += &format!(
            "materials: {}, textures: {}, cameras: {}\n",
            self.materials.len(),
            self.textures.len(),
            self.cameras.len()
        );
        s += &format!(
            "bounds: [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]\n",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        );
        s += &format!(
            "load: {:.1} ms, {} dropped degenerate, {} skipped primitives, {} warnings",
            self.stats.load_time.as_secs_f64() * 1e3,
            self.stats.degenerate_triangles,
            self.stats.skipped_primitives,
            self.stats.warnings.len()
        );
        for w in &self.stats.warnings {
            s += "\n  warning: ";
            s += w;
        }
        s
    }
}

/// Loads the scene in `path`, choosing the format by its extension (`.gltf`, `.glb`, `.obj`,
/// `.toml`, case-insensitive). Files a scene refers to (buffers, images, MTL, meshes) are
/// resolved relative to the directory of `path`.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
    let name = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    match ext.as_str() {
        "gltf" | "glb" => {
            let bytes = read_file(path)?;
            load_gltf_slice(&bytes, Some(&base), &name, options)
        }
        "obj" => {
            // OBJ files are often not UTF-8 (Latin-1 comments, names): decode leniently.
            let bytes = read_file(path)?;
            load_obj_str(
                &String::from_utf8_lossy(&bytes),
                Some(&base),
                &name,
                options,
            )
        }
        "toml" => {
            let src = read_text(path)?;
            load_toml_str(&src, Some(&base), &name, options)
        }
        _ => Err(SceneError::UnknownFormat { path: name }),
    }
}

/// Loads a glTF 2.0 asset from memory: `bytes` is either a `.gltf` JSON document or a `.glb`
/// binary (recognised by its `glTF` magic). External buffers and images are resolved relative
/// to `base_dir` (an error, respectively a warning, when it is `None`); `name` is what errors
/// and warnings call the file.
pub fn load_gltf_slice(
    bytes: &[u8],
    base_dir: Option<&Path>,
    name: &str,
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let start = Instant::now();
    let mut b = builder::Builder::new(options);
    gltf_loader::import(
        &mut b,
        bytes,
        base_dir,
        name,
        &builder::Xform::IDENTITY,
        &Default::default(),
    )?;
    b.finish(name, start)
}

/// Loads a Wavefront OBJ from memory. `mtllib` files and textures are resolved relative to
/// `base_dir` (with `None`, materials are missing: a warning and the grey default).
pub fn load_obj_str(
    src: &str,
    base_dir: Option<&Path>,
    name: &str,
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let start = Instant::now();
    let mut b = builder::Builder::new(options);
    obj_loader::import(
        &mut b,
        src,
        base_dir,
        name,
        &builder::Xform::IDENTITY,
        &Default::default(),
    )?;
    b.finish(name, start)
}

/// Loads a veach TOML scene ([`toml_format`]) from memory. Mesh files it names are resolved
/// relative to `base_dir` (an error when it is `None`).
pub fn load_toml_str(
    src: &str,
    base_dir: Option<&Path>,
    name: &str,
    options: &LoadOptions,
) -> Result<Scene, SceneError> {
    let start = Instant::now();
    let mut b = builder::Builder::new(options);
    toml_format::import(&mut b, src, base_dir, name)?;
    b.finish(name, start)
}

/// The radius of the bounding sphere of `bounds` (`(min, max)`), 1 where that is not positive
/// and finite (a scene without geometry): what lights at infinity are sized to.
pub(crate) fn scene_radius(bounds: (Vec3, Vec3)) -> f32 {
    let (lo, hi) = bounds;
    Some(0.5 * (hi - lo).length())
        .filter(|r| *r > 0.0 && r.is_finite())
        .unwrap_or(1.0)
}

/// How a scene file that is included by another (a TOML `mesh` shape) is overridden.
#[derive(Clone, Debug, Default)]
pub(crate) struct Overrides {
    /// Replace every material of the file by this one (the file's emission is dropped too).
    pub material: Option<u32>,
}

pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, SceneError> {
    std::fs::read(path).map_err(|source| SceneError::Io {
        path: path.display().to_string(),
        source,
    })
}

pub(crate) fn read_text(path: &Path) -> Result<String, SceneError> {
    let bytes = read_file(path)?;
    String::from_utf8(bytes)
        .map_err(|_| SceneError::invalid(&path.display().to_string(), "file is not valid UTF-8"))
}
