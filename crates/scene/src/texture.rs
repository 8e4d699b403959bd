//! Decoded textures and their samplers.
//!
//! Texture coordinates follow the glTF 2.0 convention everywhere in veach (glTF 2.0 §3.6.2.1
//! "Texture coordinates", and §5.26 `sampler`): `(0, 0)` is the **upper-left** corner of the
//! image (its first texel row), `u` grows to the right and `v` grows **down**. The OBJ loader
//! converts its lower-left-origin coordinates to this convention (`v' = 1 − v`).

use std::sync::Arc;

use glam::{Vec2, Vec4};

/// What a texture coordinate outside [0, 1] reads (glTF 2.0 `sampler.wrapS` / `wrapT`,
/// following OpenGL's `GL_REPEAT` = 10497, `GL_MIRRORED_REPEAT` = 33648, `GL_CLAMP_TO_EDGE` =
/// 33071).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum WrapMode {
    /// The integer part is ignored (the glTF default).
    #[default]
    Repeat,
    /// The image is mirrored every other period.
    MirroredRepeat,
    /// Coordinates are clamped to the edge texels.
    ClampToEdge,
}

/// How a texture is reconstructed between texel centres.
///
/// veach has no mip-maps or ray differentials: glTF's `minFilter` is ignored and only
/// `magFilter` chooses between these two (`NEAREST` = 9728 gives [`Filter::Nearest`], anything
/// else, including an absent filter, [`Filter::Bilinear`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The texel whose square contains the coordinate.
    Nearest,
    /// Bilinear interpolation of the four nearest texel centres (the default).
    #[default]
    Bilinear,
}

/// A decoded image with its sampler, ready to be looked up.
#[derive(Clone, Debug)]
pub struct Texture {
    /// A name for diagnostics (the image's URI or name).
    pub name: String,
    /// Width in texels (≥ 1).
    pub width: u32,
    /// Height in texels (≥ 1).
    pub height: u32,
    /// Row-major texels, first row at the **top** of the image (`v = 0`), as **linear** RGBA:
    /// colour textures (glTF baseColor and emissive, OBJ `map_Kd`) are decoded from sRGB with
    /// the IEC 61966-2-1 transfer function; data textures (metallicRoughness) are not. Alpha is
    /// always linear. Shared between textures that use the same image with the same decoding.
    pub texels: Arc<[Vec4]>,
    /// Wrap mode along `u`.
    pub wrap_s: WrapMode,
    /// Wrap mode along `v`.
    pub wrap_t: WrapMode,
    /// Reconstruction filter.
    pub filter: Filter,
}

impl Texture {
    /// A texture from texels (row-major, top row first). `None` unless
    /// `texels.len() == width · height` and both are at least 1.
    pub fn new(name: String, width: u32, height: u32, texels: Arc<[Vec4]>) -> Option<Self> {
        let n = (width as usize).checked_mul(height as usize)?;
        if n == 0 || texels.len() != n {
            return None;
        }
        Some(Texture {
            name,
            width,
            height,
            texels,
            wrap_s: WrapMode::Repeat,
            wrap_t: WrapMode::Repeat,
            filter: Filter::Bilinear,
        })
    }

    /// The texel at integer coordinates `(x, y)` after applying the wrap modes (`y = 0` is the
    /// top row).
    #[inline]
    pub fn texel(&self, x: i64, y: i64) -> Vec4 {
        let xi = wrap_index(x, self.width, self.wrap_s);
        let yi = wrap_index(y, self.height, self.wrap_t);
        self.texels
            .get(yi * self.width as usize + xi)
            .copied()
            .unwrap_or(Vec4::ZERO)
    }

    /// The filtered value at texture coordinate `uv` (glTF convention: `v` down). Texel `(i, j)`
    /// has its centre at `((i + ½)/W, (j + ½)/H)`. A non-finite coordinate reads texel (0, 0).
    pub fn sample(&self, uv: Vec2) -> Vec4 {
        let uv = if uv.is_finite() { uv } else { Vec2::ZERO };
        // Reduce the coordinate to a bounded range first so that huge values cannot overflow
        // the integer texel index; every wrap mode is periodic with period 2 (mirrored) or 1.
        let reduce = |t: f32, mode: WrapMode| match mode {
            WrapMode::ClampToEdge => t.clamp(-1.0, 2.0),
            _ => t - 2.0 * (t * 0.5).floor(),
        };
        let u = reduce(uv.x, self.wrap_s);
        let v = reduce(uv.y, self.wrap_t);
        let x = u * self.width as f32;
        let y = v * self.height as f32;
        match self.filter {
            Filter::Nearest => self.texel(x.floor() as i64, y.floor() as i64),
            Filter::Bilinear => {
                let (xf, yf) = (x - 0.5, y - 0.5);
                let (x0, y0) = (xf.floor(), yf.floor());
                let (tx, ty) = (xf - x0, yf - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let a = self.texel(x0, y0).lerp(self.texel(x0 + 1, y0), tx);
                let b = self.texel(x0, y0 + 1).lerp(self.texel(x0 + 1, y0 + 1), tx);
                a.lerp(b, ty)
            }
        }
    }

    /// Mean of the texels (for diagnostics).
    pub fn mean(&self) -> Vec4 {
        let sum = self.texels.iter().fold(Vec4::ZERO, |s, t| s + *t);
        sum / self.texels.len().max(1) as f32
    }
}

/// `i` wrapped into `0..n` by `mode`.
#[inline]
fn wrap_index(i: i64, n: u32, mode: WrapMode) -> usize {
    let n = i64::from(n.max(1));
    let r = match mode {
        WrapMode::Repeat => i.rem_euclid(n),
        WrapMode::ClampToEdge => i.clamp(0, n - 1),
        WrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n { m } else { 2 * n - 1 - m }
        }
    };
    r as usize
}

/// The sRGB electro-optical transfer function (IEC 61966-2-1): encoded value in [0, 1] →
/// linear value.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Largest width or height of an image that is decoded.
const MAX_IMAGE_SIDE: u32 = 16384;

/// Most texels of a decoded image (64 Mi: 1 GiB of linear RGBA f32).
const MAX_TEXELS: u64 = 1 << 26;

/// Decodes an encoded image (PNG or JPEG) into linear RGBA texels, top row first: `(width,
/// height, texels)`. When `srgb`, the colour channels are decoded from sRGB.
pub(crate) fn decode_image(bytes: &[u8], srgb: bool) -> Result<(u32, u32, Vec<Vec4>), String> {
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    reader.limits(limits);
    if reader.format().is_none() {
        return Err("not a PNG or JPEG image".to_owned());
    }
    // The image crate checks the header's dimensions against these limits (and its default
    // 512 MiB per allocation) before decoding, which bounds what a file can make us allocate.
    let img = reader.decode().map_err(|e| e.to_string())?;
    let (w, h) = (img.width(), img.height());
    if w == 0 || h == 0 {
        return Err("image has no texels".to_owned());
    }
    if u64::from(w) * u64::from(h) > MAX_TEXELS {
        return Err(format!(
            "{w} x {h} image is too large (at most {MAX_TEXELS} texels)"
        ));
    }
    let lut: Vec<f32> = (0..256).map(|i| srgb_to_linear(i as f32 / 255.0)).collect();
    let texels: Vec<Vec4> = match &img {
        image::DynamicImage::ImageRgb8(_)
        | image::DynamicImage::ImageRgba8(_)
        | image::DynamicImage::ImageLuma8(_)
        | image::DynamicImage::ImageLumaA8(_) => {
            let rgba = img.to_rgba8();
            rgba.pixels()
                .map(|p| {
                    let c = |v: u8| {
                        if srgb {
                            lut.get(v as usize).copied().unwrap_or(0.0)
                        } else {
                            f32::from(v) / 255.0
                        }
                    };
                    Vec4::new(c(p[0]), c(p[1]), c(p[2]), f32::from(p[3]) / 255.0)
                })
                .collect()
        }
        _ => {
            let rgba = img.to_rgba32f();
            rgba.pixels()
                .map(|p| {
                    let c = |v: f32| {
                        let v = if v.is_finite() {
                            v.clamp(0.0, 1.0)
                        } else {
                            0.0
                        };
                        if srgb { srgb_to_linear(v) } else { v }
                    };
                    Vec4::new(c(p[0]), c(p[1]), c(p[2]), p[3])
                })
                .collect()
        }
    };
    Ok((w, h, texels))
}
