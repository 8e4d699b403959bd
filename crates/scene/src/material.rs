//! Materials: a BSDF template plus the textures that modulate it.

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
    /// base colour. Its alpha is ignored (veach renders every material opaque).
    pub base_color_texture: Option<TextureBinding>,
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
}
