//! EXR and PNG output, EXR input, and image comparison metrics.

use glam::Vec3;
use std::path::{Path, PathBuf};

/// An image I/O failure, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// Writing failed.
    #[error("{path}: cannot write image: {reason}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// Reading failed.
    #[error("{path}: cannot read EXR image: {reason}")]
    Read {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// The images cannot be compared.
    #[error("images differ in size: {a_width}x{a_height} vs {b_width}x{b_height}")]
    SizeMismatch {
        /// Width of the first.
        a_width: usize,
        /// Height of the first.
        a_height: usize,
        /// Width of the second.
        b_width: usize,
        /// Height of the second.
        b_height: usize,
    },
}

/// A linear RGB image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The pixels.
    pub pixels: Vec<Vec3>,
}

/// Writes `path` through a temporary file in the same folder and a rename, so that a crash or
/// an interrupted write never leaves a truncated image under the real name.
fn write_atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), String>,
) -> Result<(), ImageError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "image".into());
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()));
    let err = |reason: String| ImageError::Write {
        path: path.to_path_buf(),
        reason,
    };
    if let Err(e) = write(&tmp) {
        let _ = std::fs::remove_file(&tmp);
        return Err(err(e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e.to_string())
    })
}

/// Writes a linear float EXR: channels R, G, B of `rgb`, and for each `(name, image)` of
/// `layers` the channels `name.R`, `name.G`, `name.B` (OpenEXR's layer naming). `spp` is
/// recorded in the header's comments.
pub fn write_exr(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[Vec3],
    layers: &[(&str, Vec<Vec3>)],
    spp: u32,
) -> Result<(), ImageError> {
    use exr::prelude::*;
    write_atomically(path, |tmp| {
        let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
        let mut push = |prefix: &str, img: &[Vec3]| {
            for (c, name) in ["R", "G", "B"].iter().enumerate() {
                let full = if prefix.is_empty() {
                    name.to_string()
                } else {
                    format!("{prefix}.{name}")
                };
                channels.push(AnyChannel::new(
                    full.as_str(),
                    FlatSamples::F32(img.iter().map(|p| p[c]).collect()),
                ));
            }
        };
        push("", rgb);
        for (name, img) in layers {
            push(name, img);
        }
        let mut attributes = LayerAttributes::named("veach");
        attributes.comments = Some(Text::from(format!("veach render, spp={spp}").as_str()));
        let layer = Layer::new(
            (width, height),
            attributes,
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(channels.into()),
        );
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .map_err(|e| e.to_string())
    })
}

/// Reads the R, G, B channels of the first layer of an EXR file.
pub fn read_exr(path: &Path) -> Result<RgbImage, ImageError> {
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| RgbImage {
            width: resolution.width(),
            height: resolution.height(),
            pixels: vec![Vec3::ZERO; resolution.area()],
        },
        |img: &mut RgbImage, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            img.pixels[pos.y() * w + pos.x()] = Vec3::new(r, g, b);
        },
    )
    .map_err(|e| ImageError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok(image.layer_data.channel_data.pixels)
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1].
#[inline]
pub fn linear_to_srgb(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// The PNG tone map: multiply by 2^exposure, clamp to [0, 1], encode sRGB, quantise to 8 bits.
/// Non-finite values (which the film never produces) map to black.
pub fn tonemap(rgb: Vec3, exposure: f32) -> [u8; 3] {
    let scale = exposure.exp2();
    let q = |v: f32| {
        let v = if v.is_finite() {
            (v * scale).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (linear_to_srgb(v) * 255.0 + 0.5) as u8
    };
    [q(rgb.x), q(rgb.y), q(rgb.z)]
}

/// Writes an 8-bit sRGB PNG with [`tonemap`].
pub fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[Vec3],
    exposure: f32,
) -> Result<(), ImageError> {
    write_atomically(path, |tmp| {
        let bytes: Vec<u8> = rgb.iter().flat_map(|p| tonemap(*p, exposure)).collect();
        image::save_buffer_with_format(
            tmp,
            &bytes,
            width as u32,
            height as u32,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| e.to_string())
    })
}

/// Error metrics of an image `a` against a reference `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// Mean over pixels and channels of (a − b)².
    pub mse: f64,
    /// Mean over pixels and channels of (a − b)² / (b² + 0.01) (the relMSE of veach's DESIGN).
    pub rel_mse: f64,
    /// Mean over pixels and channels of |a − b| / (|b| + 0.01).
    pub mean_abs_rel: f64,
    /// max |a − b| over pixels and channels.
    pub max_abs_diff: f64,
}

/// Compares `a` against the reference `b`. Images of different size are an error.
pub fn compare(a: &RgbImage, b: &RgbImage) -> Result<Comparison, ImageError> {
    if a.width != b.width || a.height != b.height {
        return Err(ImageError::SizeMismatch {
            a_width: a.width,
            a_height: a.height,
            b_width: b.width,
            b_height: b.height,
        });
    }
    let (mut mse, mut rel, mut mar, mut max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            let (x, r) = (pa[c] as f64, pb[c] as f64);
            let d = x - r;
            mse += d * d;
            rel += d * d / (r * r + 0.01);
            mar += d.abs() / (r.abs() + 0.01);
            max = max.max(d.abs());
        }
    }
    let n = (3 * a.pixels.len()).max(1) as f64;
    Ok(Comparison {
        mse: mse / n,
        rel_mse: rel / n,
        mean_abs_rel: mar / n,
        max_abs_diff: max,
    })
}
