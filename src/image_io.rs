//! EXR and PNG output, EXR input, and image comparison metrics.

use glam::Vec3;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use veach_integrator::{Film, Layer, Strategy};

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

/// The version of veach that wrote a file (recorded in every EXR header).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// What every EXR that veach writes says about how it was made: the one header schema. Each
/// field is written as a string attribute `veach.<name>` (the names are [`RenderInfo::NAMES`]);
/// partial renders ([`crate::partial`]) add their own attributes to it.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderInfo {
    /// The scene file, as given on the command line.
    pub scene: String,
    /// [`file_hash`] of the scene file's bytes, 16 hex digits ("" if unknown). Only the file
    /// itself: meshes or textures it refers to are not hashed.
    pub scene_hash: String,
    /// Samples per pixel: rendered (for a whole image), or of the whole render (for a part).
    pub spp: u32,
    /// The seed of the random streams.
    pub seed: u64,
    /// The sampler that drew the random numbers (e.g. `independent`).
    pub sampler: String,
    /// The estimator and MIS weight (e.g. `multi balance 1+1`).
    pub strategy: String,
    /// The integrator (e.g. `direct`).
    pub integrator: String,
    /// Wall seconds the rendering took (summed over the parts of a merged render).
    pub render_time: f64,
    /// Everything else that changes the pixels: the camera actually used (exact `f32`s), the
    /// sky, the light-sampling options. Parts merge only if this is equal.
    pub settings: String,
    /// veach's version ([`VERSION`] when written by this build).
    pub version: String,
}

impl RenderInfo {
    /// The settings of a render of `scene` with `spp` samples, `seed` and `strategy`, by the
    /// independent sampler and the integrator the strategy names; no scene hash, render time or other
    /// settings (set those fields where they are known).
    pub fn new(scene: impl Into<String>, spp: u32, seed: u64, strategy: Strategy) -> RenderInfo {
        RenderInfo {
            scene: scene.into(),
            scene_hash: String::new(),
            spp,
            seed,
            sampler: "independent".into(),
            strategy: strategy_text(strategy),
            integrator: match strategy {
                Strategy::Path { .. } => "path",
                Strategy::Multi { .. } | Strategy::Optimal { .. } | Strategy::OneSample { .. } => {
                    "direct"
                }
            }
            .into(),
            render_time: 0.0,
            settings: String::new(),
            version: VERSION.into(),
        }
    }

    /// The attribute names, in the order of the fields.
    pub const NAMES: [&'static str; 10] = [
        "veach.scene",
        "veach.sceneHash",
        "veach.spp",
        "veach.seed",
        "veach.sampler",
        "veach.strategy",
        "veach.integrator",
        "veach.renderTime",
        "veach.settings",
        "veach.version",
    ];

    /// The header attributes, `(name, value)`.
    pub fn attributes(&self) -> Vec<(String, String)> {
        let values = [
            self.scene.clone(),
            self.scene_hash.clone(),
            self.spp.to_string(),
            self.seed.to_string(),
            self.sampler.clone(),
            self.strategy.clone(),
            self.integrator.clone(),
            format!("{:.3}", self.render_time),
            self.settings.clone(),
            self.version.clone(),
        ];
        RenderInfo::NAMES
            .iter()
            .map(|n| n.to_string())
            .zip(values)
            .collect()
    }

    /// Parses the attributes [`RenderInfo::attributes`] wrote; names the first one missing or
    /// malformed.
    pub fn from_attributes(attrs: &BTreeMap<String, String>) -> Result<RenderInfo, String> {
        let get = |name: &str| {
            attrs
                .get(name)
                .cloned()
                .ok_or_else(|| format!("attribute {name} is missing"))
        };
        let num = |name: &str| -> Result<u64, String> {
            let v = get(name)?;
            v.parse()
                .map_err(|_| format!("attribute {name} = '{v}' is not a number"))
        };
        let spp = num("veach.spp")?;
        let time = get("veach.renderTime")?;
        Ok(RenderInfo {
            scene: get("veach.scene")?,
            scene_hash: get("veach.sceneHash")?,
            spp: u32::try_from(spp).map_err(|_| format!("veach.spp = {spp} is too large"))?,
            seed: num("veach.seed")?,
            sampler: get("veach.sampler")?,
            strategy: get("veach.strategy")?,
            integrator: get("veach.integrator")?,
            render_time: time
                .parse()
                .map_err(|_| format!("attribute veach.renderTime = '{time}' is not a number"))?,
            settings: get("veach.settings")?,
            version: get("veach.version")?,
        })
    }

    /// A one-line summary for the EXR `comments` attribute.
    pub fn summary(&self) -> String {
        format!(
            "veach {} render of {}: {} spp, seed {}, {}, {} integrator, {} sampler, {:.3} s",
            self.version,
            self.scene,
            self.spp,
            self.seed,
            self.strategy,
            self.integrator,
            self.sampler,
            self.render_time
        )
    }
}

/// A [`Strategy`] as the header records it: `multi WEIGHT nL+nB` or `one-sample WEIGHT c_L=…`.
pub fn strategy_text(strategy: Strategy) -> String {
    match strategy {
        Strategy::Multi {
            weight,
            light_samples,
            bsdf_samples,
        } => format!("multi {weight:?} {light_samples}+{bsdf_samples}"),
        Strategy::Path {
            weight,
            light_samples,
            bsdf_samples,
            max_depth,
            roulette,
        } => format!(
            "path {weight:?} {light_samples}+{bsdf_samples} max_depth={} rr_depth={}",
            max_depth.map_or("unbounded".to_string(), |d| d.to_string()),
            roulette.start_depth
        ),
        Strategy::Optimal {
            light_samples,
            bsdf_samples,
        } => format!("multi Optimal {light_samples}+{bsdf_samples}"),
        Strategy::OneSample {
            weight,
            light_probability,
        } => format!("one-sample {weight:?} c_L={light_probability:?}"),
    }
}

/// The 64-bit FNV-1a hash of `bytes` (Fowler, Noll & Vo), as 16 hex digits: the scene hash
/// of [`RenderInfo::scene_hash`]. Not cryptographic: it tells different scene files apart, it
/// does not resist forgery.
pub fn file_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// `s` with every character outside Latin-1 (which EXR texts cannot hold) written as
/// `\u{…}`: what an attribute value reads back as.
pub fn latin1(s: &str) -> String {
    s.chars()
        .flat_map(|c| {
            if (c as u32) < 256 {
                vec![c]
            } else {
                format!("\\u{{{:x}}}", c as u32).chars().collect()
            }
        })
        .collect()
}

/// An EXR attribute text (see [`latin1`]).
fn exr_text(s: &str) -> exr::prelude::Text {
    exr::prelude::Text::new_or_none(latin1(s)).unwrap_or_else(|| exr::prelude::Text::from("?"))
}

/// One channel of an EXR file veach writes or reads.
#[derive(Clone, Debug, PartialEq)]
pub enum ChannelData {
    /// 32-bit float samples.
    F32(Vec<f32>),
    /// 32-bit unsigned integer samples.
    U32(Vec<u32>),
}

/// All channels and the string attributes of an EXR file's first layer.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrFile {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The channels by name (row-major samples, row 0 at the top).
    pub channels: BTreeMap<String, ChannelData>,
    /// The string attributes by name (other attribute types are left out).
    pub attributes: BTreeMap<String, String>,
}

/// Writes an EXR of arbitrary channels (each `width × height` samples) with the string
/// attributes `attributes` and the `comments` attribute `comments`, atomically.
pub fn write_exr_channels(
    path: &Path,
    width: usize,
    height: usize,
    channels: &BTreeMap<String, ChannelData>,
    attributes: &[(String, String)],
    comments: &str,
) -> Result<(), ImageError> {
    use exr::prelude::*;
    write_atomically(path, |tmp| {
        let list: Vec<AnyChannel<FlatSamples>> = channels
            .iter()
            .map(|(name, data)| {
                let samples = match data {
                    ChannelData::F32(v) => FlatSamples::F32(v.clone()),
                    ChannelData::U32(v) => FlatSamples::U32(v.clone()),
                };
                AnyChannel::new(exr_text(name), samples)
            })
            .collect();
        let mut layer_attributes = LayerAttributes::named("veach");
        layer_attributes.comments = Some(exr_text(comments));
        layer_attributes.software_name = Some(exr_text(&format!("veach {VERSION}")));
        for (name, value) in attributes {
            layer_attributes
                .other
                .insert(exr_text(name), AttributeValue::Text(exr_text(value)));
        }
        let layer = Layer::new(
            (width, height),
            layer_attributes,
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(list.into()),
        );
        Image::from_layer(layer)
            .write()
            .to_file(tmp)
            .map_err(|e| e.to_string())
    })
}

/// Reads every channel (f32 or u32; f16 is widened to f32) and the string attributes of the
/// first layer of an EXR file. A truncated or malformed file is an error.
pub fn read_exr_channels(path: &Path) -> Result<ExrFile, ImageError> {
    use exr::prelude::*;
    let err = |reason: String| ImageError::Read {
        path: path.to_path_buf(),
        reason,
    };
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| err(e.to_string()))?;
    let layer = image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    let mut channels = BTreeMap::new();
    for c in layer.channel_data.list {
        let data = match c.sample_data {
            FlatSamples::F32(v) => ChannelData::F32(v),
            FlatSamples::U32(v) => ChannelData::U32(v),
            FlatSamples::F16(v) => ChannelData::F32(v.into_iter().map(|x| x.to_f32()).collect()),
        };
        channels.insert(c.name.to_string(), data);
    }
    let mut attributes = BTreeMap::new();
    let text_attrs = layer.attributes.other.iter().chain(&image.attributes.other);
    for (name, value) in text_attrs {
        if let AttributeValue::Text(t) = value {
            attributes.insert(name.to_string(), t.to_string());
        }
    }
    if let Some(c) = &layer.attributes.comments {
        attributes.insert("comments".into(), c.to_string());
    }
    Ok(ExrFile {
        width,
        height,
        channels,
        attributes,
    })
}

/// The channels R, G, B of `rgb`, A of `alpha` if given, and for each `(name, image)` of
/// `layers` the channels `name.R`, `name.G`, `name.B` (OpenEXR's layer naming).
pub fn rgb_channels(
    rgb: &[Vec3],
    alpha: Option<&[f32]>,
    layers: &[(&str, Vec<Vec3>)],
) -> BTreeMap<String, ChannelData> {
    let mut channels = BTreeMap::new();
    let mut push = |prefix: &str, img: &[Vec3]| {
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            let full = if prefix.is_empty() {
                name.to_string()
            } else {
                format!("{prefix}.{name}")
            };
            channels.insert(full, ChannelData::F32(img.iter().map(|p| p[c]).collect()));
        }
    };
    push("", rgb);
    for (name, img) in layers {
        push(name, img);
    }
    if let Some(a) = alpha {
        channels.insert("A".into(), ChannelData::F32(a.to_vec()));
    }
    channels
}

/// Writes a linear float EXR: channels R, G, B of `rgb`, A of `alpha` if given, and for each
/// `(name, image)` of `layers` the channels `name.R`, `name.G`, `name.B` (OpenEXR's layer
/// naming), with the header attributes of `info`.
pub fn write_exr(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[Vec3],
    alpha: Option<&[f32]>,
    layers: &[(&str, Vec<Vec3>)],
    info: &RenderInfo,
) -> Result<(), ImageError> {
    let channels = rgb_channels(rgb, alpha, layers);
    write_exr_channels(
        path,
        width,
        height,
        &channels,
        &info.attributes(),
        &info.summary(),
    )
}

/// The layers of a rendered film as EXR layers: every layer it accumulated (technique layers,
/// emission, albedo, normal) and `variance` (of the mean) if it accumulated the variance.
pub fn film_layers(film: &Film) -> Vec<(&'static str, Vec<Vec3>)> {
    let mut layers: Vec<(&'static str, Vec<Vec3>)> = film
        .layers()
        .layers()
        .into_iter()
        .filter(|&l| l != Layer::Image)
        .filter_map(|l| film.layer(l).map(|img| (l.name(), img)))
        .collect();
    if let Some(v) = film.variance_of_mean() {
        layers.push(("variance", v));
    }
    layers
}

/// Writes a rendered film as a linear float EXR: the mean image (R, G, B), the coverage (A),
/// [`film_layers`], and the header of `info`. The channel data is a pure function of the film,
/// so a merged film and the single-machine film of the same render give the same channels.
pub fn write_film_exr(path: &Path, film: &Film, info: &RenderInfo) -> Result<(), ImageError> {
    let (w, h) = (film.width as usize, film.height as usize);
    write_exr(
        path,
        w,
        h,
        &film.mean(),
        Some(&film.alpha()),
        &film_layers(film),
        info,
    )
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
