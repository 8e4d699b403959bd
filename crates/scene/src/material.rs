//! Materials: a BSDF template plus the textures that modulate it, an alpha mode for cut-outs
//! and a normal map.

use glam::{Vec2, Vec3, Vec4Swizzles};
use veach_bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};

use crate::texture::Texture;

/// A reference from a material to one of [`crate::Scene::textures`], with the texture
/// coordinate set it reads (glTF 2.0 `textureInfo.texCoord`: 0 for `TEXCOORD_0`, 1 for
/// `TEXCOORD_1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TextureBinding {
    /// Index into [`crate::Scene::textures`].
    pub texture: u32,
    /// Texture coordinate set, 0 or 1.
    pub tex_coord: u8,
}

/// The parameters of a BSDF, before textures are applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaterialModel {
    /// Ideal diffuse reflection ([`veach_bsdf::Lambert`]).
    Lambert {
        /// Albedo ρ, multiplied by the base-colour texture if any.
        albedo: Vec3,
    },
    /// Ward's anisotropic lobe plus a diffuse term ([`veach_bsdf::Ward`]).
    Ward {
        /// Diffuse reflectance ρd, multiplied by the base-colour texture if any.
        rho_d: Vec3,
        /// Specular reflectance ρs.
        rho_s: Vec3,
        /// Roughness (RMS slope) along the tangent.
        alpha_x: f32,
        /// Roughness (RMS slope) along the bitangent.
        alpha_y: f32,
    },
    /// The glTF 2.0 metallic-roughness BRDF ([`veach_bsdf::GgxMetalRough`]), optionally with
    /// `KHR_materials_specular`.
    Ggx {
        /// `baseColorFactor` (RGB, linear), multiplied by the base-colour texture if any.
        base_color: Vec3,
        /// `metallicFactor`, multiplied by the metallicRoughness texture's **B** channel.
        metallic: f32,
        /// `roughnessFactor`, multiplied by the metallicRoughness texture's **G** channel.
        roughness: f32,
        /// `KHR_materials_specular.specularFactor` (1 without the extension).
        specular_factor: f32,
        /// `KHR_materials_specular.specularColorFactor` (white without the extension).
        specular_color: Vec3,
    },
}

/// How a material's alpha (`baseColorFactor` alpha × the base-colour texture's alpha) is used
/// (glTF 2.0 §3.9.4 "Alpha coverage").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is opaque (glTF `OPAQUE`, and `BLEND`, which veach renders
    /// opaque with a warning).
    #[default]
    Opaque,
    /// glTF `MASK`: the surface is present where alpha ≥ `cutoff` and absent (rays pass
    /// through it, camera and shadow rays alike) where alpha < `cutoff`.
    Mask {
        /// `alphaCutoff` (glTF default 0.5).
        cutoff: f32,
    },
}

/// A surface material.
///
/// Emission is not part of the material: emissive surfaces are turned into lights at load time
/// ([`crate::TriangleInfo::light`], [`crate::Sphere::light`]), and the radiance a renderer sees
/// on an emitter is that light's.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name from the file (or a generated one).
    pub name: String,
    /// The BSDF parameters.
    pub model: MaterialModel,
    /// Base colour texture (sRGB-decoded): multiplies Lambert's albedo, Ward's ρd or glTF's
    /// base colour. Its alpha (linear) multiplies [`Material::base_alpha`].
    pub base_color_texture: Option<TextureBinding>,
    /// The alpha of `baseColorFactor` (1 for other formats).
    pub base_alpha: f32,
    /// What alpha does: nothing, or cut-outs ([`AlphaMode::Mask`]).
    pub alpha_mode: AlphaMode,
    /// glTF `normalTexture` (linear): a tangent-space normal map, see
    /// [`Material::mapped_normal`].
    pub normal_texture: Option<TextureBinding>,
    /// glTF `normalTexture.scale`: multiplies the map's X and Y (1 by default).
    pub normal_scale: f32,
    /// glTF metallicRoughness texture (linear): **B** scales metallic, **G** scales roughness
    /// (glTF 2.0 §3.9.2). Only used by [`MaterialModel::Ggx`].
    pub metallic_roughness_texture: Option<TextureBinding>,
    /// glTF `doubleSided`. veach's BSDFs are reflection-only and the renderer decides how to
    /// treat back faces; this flag records the file's intent. (For emitters it has already
    /// been applied: a one-sided emitter's light emits from the front face only.)
    pub double_sided: bool,
}

impl Material {
    /// A material without textures.
    pub fn new(name: impl Into<String>, model: MaterialModel) -> Self {
        Material {
            name: name.into(),
            model,
            base_color_texture: None,
            base_alpha: 1.0,
            alpha_mode: AlphaMode::Opaque,
            normal_texture: None,
            normal_scale: 1.0,
            metallic_roughness_texture: None,
            double_sided: false,
        }
    }

    /// A grey Lambertian material (albedo 0.5), used where a file names no material.
    pub fn default_grey() -> Self {
        Material::new(
            "default",
            MaterialModel::Lambert {
                albedo: Vec3::splat(0.5),
            },
        )
    }

    /// A black Lambertian material, the surface of emitters that were declared only as
    /// lights.
    pub fn black_emitter() -> Self {
        Material::new("emitter", MaterialModel::Lambert { albedo: Vec3::ZERO })
    }

    /// The BSDF at a surface point whose texture coordinates are `uvs` (`uvs[0]` =
    /// `TEXCOORD_0`, `uvs[1]` = `TEXCOORD_1`; glTF convention, `v` down). Texture references
    /// that do not resolve in `textures` are ignored.
    pub fn bsdf_at(&self, textures: &[Texture], uvs: [Vec2; 2]) -> Bsdf {
        let lookup = |b: Option<TextureBinding>| {
            let b = b?;
            let t = textures.get(b.texture as usize)?;
            let uv = uvs.get(b.tex_coord as usize).copied().unwrap_or(uvs[0]);
            Some(t.sample(uv))
        };
        let base = lookup(self.base_color_texture).map_or(Vec3::ONE, |c| c.xyz());
        match self.model {
            MaterialModel::Lambert { albedo } => Lambert::new(albedo * base).into(),
            MaterialModel::Ward {
                rho_d,
                rho_s,
                alpha_x,
                alpha_y,
            } => Ward::new(rho_d * base, rho_s, alpha_x, alpha_y).into(),
            MaterialModel::Ggx {
                base_color,
                metallic,
                roughness,
                specular_factor,
                specular_color,
            } => {
                let (m, r) =
                    lookup(self.metallic_roughness_texture).map_or((1.0, 1.0), |t| (t.z, t.y));
                GgxMetalRough::new(base_color * base, metallic * m, roughness * r)
                    .with_specular(specular_factor, specular_color)
                    .into()
            }
        }
    }

    /// The alpha at texture coordinates `uvs`: [`Material::base_alpha`] times the base-colour
    /// texture's alpha (a texture that does not resolve counts as 1).
    pub fn alpha_at(&self, textures: &[Texture], uvs: [Vec2; 2]) -> f32 {
        let tex = self.base_color_texture.and_then(|b| {
            let t = textures.get(b.texture as usize)?;
            let uv = uvs.get(b.tex_coord as usize).copied().unwrap_or(uvs[0]);
            Some(t.sample(uv).w)
        });
        self.base_alpha * tex.unwrap_or(1.0)
    }

    /// `true` where an [`AlphaMode::Mask`] material is cut out (alpha < cutoff) at texture
    /// coordinates `uvs`; always `false` for opaque materials.
    #[inline]
    pub fn is_cut_out(&self, textures: &[Texture], uvs: [Vec2; 2]) -> bool {
        match self.alpha_mode {
            AlphaMode::Opaque => false,
            // `!(a >= c)`: a NaN alpha counts as cut out.
            AlphaMode::Mask { cutoff } => !(self.alpha_at(textures, uvs) >= cutoff),
        }
    }

    /// The shading normal at barycentrics `b = (b1, b2)` of the triangle with world-space
    /// vertices `p` and per-set texture coordinates `uvs` (as in
    /// [`crate::TriangleInfo::uvs`]), whose interpolated vertex normal is `ns` (unit): `ns`
    /// itself without a normal map, else `ns` tilted by the map.
    ///
    /// glTF 2.0 §3.9.3 (`normalTexture`): the texel `c` in [0, 1]³ encodes the tangent-space
    /// normal `m = ((2c.x − 1) s, (2c.y − 1) s, 2c.z − 1)` (`s` the scale), +X along the
    /// tangent, +Y along the bitangent ("up" in the image, toward *decreasing* glTF `v`), +Z
    /// along `ns`; the result is `normalize(m.x T + m.y B + m.z ns)`.
    ///
    /// **The tangent frame is per triangle**, from the texture coordinates of the map's set:
    /// `T` is `∂p/∂u` of the triangle, made orthogonal to `ns` (Gram–Schmidt) and normalised,
    /// and `B = ± ns × T`, with the sign that makes `B` point along `−∂p/∂v` (mirrored UVs flip
    /// it, as MikkTSpace's handedness bit does). MikkTSpace, which glTF exporters use for the
    /// `TANGENT` attribute and which viewers generate when it is missing, averages these
    /// per-triangle tangents over the triangles that share a vertex and interpolates them; the
    /// two agree on flat or uniformly parametrised surfaces and differ (by a tangent rotation
    /// that changes per triangle) where the UV parametrisation is curved or distorted. The
    /// `TANGENT` attribute is not read. Triangles without usable UVs (zero UV area) keep `ns`.
    pub fn mapped_normal(
        &self,
        textures: &[Texture],
        p: &[Vec3; 3],
        uvs: &[[Vec2; 3]; 2],
        b: Vec2,
        ns: Vec3,
    ) -> Vec3 {
        let Some(binding) = self.normal_texture else {
            return ns;
        };
        let Some(tex) = textures.get(binding.texture as usize) else {
            return ns;
        };
        let set = &uvs[(binding.tex_coord as usize).min(1)];
        let uv = set[0] * (1.0 - b.x - b.y) + set[1] * b.x + set[2] * b.y;
        let c = tex.sample(uv).xyz();
        let m = Vec3::new(
            (2.0 * c.x - 1.0) * self.normal_scale,
            (2.0 * c.y - 1.0) * self.normal_scale,
            2.0 * c.z - 1.0,
        );
        let Some((dpdu, dpdv)) = uv_derivatives(p, set) else {
            return ns;
        };
        let Some(t) = (dpdu - ns * ns.dot(dpdu)).try_normalize() else {
            return ns;
        };
        let b0 = ns.cross(t);
        let bitangent = if b0.dot(dpdv) > 0.0 { -b0 } else { b0 };
        (m.x * t + m.y * bitangent + m.z * ns)
            .try_normalize()
            .unwrap_or(ns)
    }
}

/// The derivatives `(∂p/∂u, ∂p/∂v)` of the linear map from texture coordinates to positions on
/// the triangle `p` with texture coordinates `uv`; `None` if its UV triangle has no area.
///
/// With `e1 = p1 − p0`, `e2 = p2 − p0` and `(Δu1, Δv1)`, `(Δu2, Δv2)` the UV edges,
/// `[e1 e2] = [∂p/∂u ∂p/∂v] · [[Δu1 Δu2] [Δv1 Δv2]]`, solved by Cramer's rule.
pub fn uv_derivatives(p: &[Vec3; 3], uv: &[Vec2; 3]) -> Option<(Vec3, Vec3)> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    let scale = d1.abs().max_element().max(d2.abs().max_element());
    if !(det.abs() > 1e-12 * scale * scale) || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let dpdu = (e1 * d2.y - e2 * d1.y) * inv;
    let dpdv = (e2 * d1.x - e1 * d2.x) * inv;
    (dpdu.is_finite() && dpdv.is_finite()).then_some((dpdu, dpdv))
}
