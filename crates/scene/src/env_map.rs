//! Equirectangular environment maps from files: Radiance `.hdr` (RGBE, read by the `image`
//! crate) and OpenEXR `.exr` (the first layer's R, G, B, read by the `exr` crate), turned into
//! an [`EnvironmentMap`] light. The direction convention (image centre along +X, top row up,
//! as in three.js and Blender) is documented on [`EnvironmentMap`].
//!
//! Errors name the file: missing or unreadable ([`SceneError::Io`]), not decodable, not 2:1, or
//! holding a NaN, infinite or negative texel ([`SceneError::Invalid`]).
//!
//! At most one environment lights a scene, because an integrator adds the `Le` of one light
//! to the rays that escape: [`LoadOptions::environment`] (the command line's `--env`) replaces
//! the scene file's own `[environment]` and constant skies (with a warning); a file with both
//! an `[environment]` and a sky, or an environment map together with [`LoadOptions::sky`], is
//! an error.

use std::io::BufReader;
use std::path::{Path, PathBuf};

use glam::Vec3;
use veach_lights::EnvironmentMap;

use crate::{LoadOptions, SceneError};

/// Largest width or height accepted (a 32k × 16k map is 6 GiB of f32 RGB).
const MAX_SIZE: usize = 32_768;
/// Largest decoded size accepted, in bytes of f32 RGB.
const MAX_BYTES: u64 = 4 << 30;

/// An environment map to light the scene with.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentOptions {
    /// The `.hdr` or `.exr` file (a relative path is relative to the current directory; the
    /// TOML format resolves its own relative to the scene file).
    pub file: PathBuf,
    /// Rotation about +Y in degrees, right-handed (see [`EnvironmentMap`]).
    pub rotation_degrees: f32,
    /// Scale of every texel (finite, ≥ 0).
    pub intensity: f32,
}

impl EnvironmentOptions {
    /// `file` unrotated at intensity 1.
    pub fn new(file: impl Into<PathBuf>) -> Self {
        EnvironmentOptions {
            file: file.into(),
            rotation_degrees: 0.0,
            intensity: 1.0,
        }
    }
}

/// A decoded environment image: `width × height` linear RGB texels, row-major, row 0 at the
/// top.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentImage {
    /// Texels per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Linear RGB, `texels[y * width + x]`.
    pub texels: Vec<Vec3>,
}

fn invalid(path: &Path, message: impl Into<String>) -> SceneError {
    SceneError::invalid(&path.display().to_string(), message)
}

fn check_size(path: &Path, width: usize, height: usize) -> Result<(), SceneError> {
    if width == 0 || height == 0 {
        return Err(invalid(path, "the environment map has no texel"));
    }
    if width > MAX_SIZE || height > MAX_SIZE || (width as u64) * (height as u64) * 12 > MAX_BYTES {
        return Err(invalid(
            path,
            format!(
                "environment map of {width} × {height} texels is too large (at most {MAX_SIZE} \
                 per side and {} GiB decoded)",
                MAX_BYTES >> 30
            ),
        ));
    }
    Ok(())
}

/// Reads a `.hdr` (also `.pic`, Radiance's other extension) or `.exr` file (by extension,
/// case-insensitive) and checks it: at least one texel, 2:1 (width = 2 × height), every texel
/// finite and non-negative.
pub fn read_environment_image(path: &Path) -> Result<EnvironmentImage, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let file = std::fs::File::open(path).map_err(|source| SceneError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let image = match ext.as_str() {
        "hdr" | "pic" => read_hdr(path, file)?,
        "exr" => {
            drop(file);
            read_exr(path)?
        }
        _ => {
            return Err(invalid(
                path,
                "unknown environment map format (expected .hdr or .exr)",
            ));
        }
    };
    let (w, h) = (image.width, image.height);
    if w != 2 * h {
        return Err(invalid(
            path,
            format!(
                "environment map is {w} × {h} texels; an equirectangular (latitude-longitude) \
                 map must be 2:1 (width = 2 × height)"
            ),
        ));
    }
    if let Some(i) = image
        .texels
        .iter()
        .position(|c| !(c.is_finite() && c.min_element() >= 0.0))
    {
        let c = image.texels[i];
        let why = if c.is_nan() {
            "NaN"
        } else if !c.is_finite() {
            "infinite"
        } else {
            "negative"
        };
        return Err(invalid(
            path,
            format!(
                "texel ({}, {}) (column, row from the top left) is {why}: ({}, {}, {}); an \
                 environment map must hold finite non-negative radiance",
                i % w,
                i / w,
                c.x,
                c.y,
                c.z
            ),
        ));
    }
    Ok(image)
}

fn read_hdr(path: &Path, file: std::fs::File) -> Result<EnvironmentImage, SceneError> {
    let mut reader = image::ImageReader::with_format(BufReader::new(file), image::ImageFormat::Hdr);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIZE as u32);
    limits.max_image_height = Some(MAX_SIZE as u32);
    limits.max_alloc = Some(MAX_BYTES);
    reader.limits(limits);
    let decoded = reader
        .decode()
        .map_err(|e| invalid(path, format!("cannot decode the Radiance HDR image: {e}")))?
        .into_rgb32f();
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    check_size(path, width, height)?;
    let texels = decoded
        .as_raw()
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    Ok(EnvironmentImage {
        width,
        height,
        texels,
    })
}

fn read_exr(path: &Path) -> Result<EnvironmentImage, SceneError> {
    let why = |e: exr::error::Error| invalid(path, format!("cannot decode the OpenEXR image: {e}"));
    // The size from the header first, so that a corrupt header cannot make us allocate.
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(why)?;
    let size = meta
        .headers
        .first()
        .map(|h| h.layer_size)
        .ok_or_else(|| invalid(path, "the OpenEXR file has no layer"))?;
    check_size(path, size.width(), size.height())?;
    let image = exr::prelude::read_first_rgba_layer_from_file(
        path,
        |resolution, _| EnvironmentImage {
            width: resolution.width(),
            height: resolution.height(),
            texels: vec![Vec3::ZERO; resolution.area()],
        },
        |img: &mut EnvironmentImage, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let w = img.width;
            if let Some(t) = img.texels.get_mut(pos.y() * w + pos.x()) {
                *t = Vec3::new(r, g, b);
            }
        },
    )
    .map_err(why)?;
    let image = image.layer_data.channel_data.pixels;
    check_size(path, image.width, image.height)?;
    Ok(image)
}

/// Reads `options.file` and makes the light ([`EnvironmentMap::new`] with the options'
/// rotation and intensity and `scene_radius`).
pub fn load_environment_map(
    options: &EnvironmentOptions,
    scene_radius: f32,
) -> Result<EnvironmentMap, SceneError> {
    let path = options.file.as_path();
    let image = read_environment_image(path)?;
    EnvironmentMap::new(
        image.width,
        image.height,
        image.texels,
        options.rotation_degrees,
        options.intensity,
        scene_radius,
    )
    .map_err(|e| invalid(path, e.to_string()))
}

/// Which environment map lights the scene, by the rule in the [module documentation](self):
/// `from_file` is the scene file's `[environment]`, `file_skies` its constant skies (cleared
/// when `--env` replaces them). Warnings go to `warn`.
pub(crate) fn choose(
    options: &LoadOptions,
    from_file: Option<EnvironmentOptions>,
    file_skies: &mut Vec<Vec3>,
    path: &str,
    warn: &mut dyn FnMut(String),
) -> Result<Option<EnvironmentOptions>, SceneError> {
    let chosen = match (&options.environment, from_file) {
        (Some(cli), file) => {
            if file.is_some() || !file_skies.is_empty() {
                warn(format!(
                    "the environment map {} replaces the scene's own environment",
                    cli.file.display()
                ));
                file_skies.clear();
            }
            Some(cli.clone())
        }
        (None, Some(file)) => {
            if !file_skies.is_empty() {
                return Err(SceneError::invalid(
                    path,
                    "the scene has both an [environment] map and a sky light; only one \
                     environment can be seen by rays that escape the scene",
                ));
            }
            Some(file)
        }
        (None, None) => None,
    };
    if chosen.is_some() && options.sky.is_some() {
        return Err(SceneError::invalid(
            path,
            "both a constant sky and an environment map were requested; only one environment \
             can be seen by rays that escape the scene",
        ));
    }
    Ok(chosen)
}
