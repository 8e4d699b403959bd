//! Any model file to an image in one call: [`render_file`], and the pieces the `veach` command
//! line shares with it — the default lighting of scenes without lights, the camera choice
//! (file camera, automatic three-quarter view, `look_at`, field of view), the image size and
//! its limit, and output files whose format follows their extension.
//!
//! ```no_run
//! let options = veach::RenderOptions { spp: 16, ..Default::default() };
//! let image = veach::render_file("model.glb", &options)?;
//! image.save("model.png")?;
//! # Ok::<(), veach::Error>(())
//! ```
//!
//! ## The default lighting
//! Most glTF models carry no light. When a scene has no light with positive power and no sky
//! was asked for, veach lights it with [`DEFAULT_SKY_RADIANCE`] (a uniform white sky, which
//! also gives the background) plus a directional key light ("sun") of irradiance
//! [`DEFAULT_SUN_IRRADIANCE`] arriving from over the camera's left shoulder
//! ([`default_sun_direction`]). A white Lambertian surface facing the sun under the open sky
//! then has radiance `0.3 + 0.7 = 1`. The sky alone would render every face of a convex model
//! with the same radiance (`Box.glb` would be a flat red hexagon); the sun, tied to the camera
//! so that it lights the faces in view, gives the faces of different orientation different
//! brightness and the model a shadow. Asking for a sky (`sky`, `--sky`) replaces the default:
//! the scene is then lit by that sky alone.

use crate::image_io::{self, ImageError};
use crate::tonemap::{self, Display};
use crate::traced::{NoLightError, TracedScene};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use veach_integrator::{PinholeCamera, RenderSettings, Strategy, WeightKind, render_strategy};
use veach_lights::{ConstantEnvironment, DirectionalLight, TriangleSampling};
use veach_scene::{Camera, LoadOptions, Scene, SceneError};

/// Radiance (W m⁻² sr⁻¹, white) of the uniform sky of [the default lighting](self#the-default-lighting).
pub const DEFAULT_SKY_RADIANCE: f32 = 0.3;

/// Irradiance (W m⁻², white, on a surface facing it) of the sun of
/// [the default lighting](self#the-default-lighting): `0.7 π`, so that it adds a radiance of
/// 0.7 to a white Lambertian surface that faces it.
pub const DEFAULT_SUN_IRRADIANCE: f32 = 0.7 * std::f32::consts::PI;

/// The most pixels an image may have: 2²⁵ = 33,554,432. 8K UHD (7680 × 4320 = 33.2 M) fits.
/// The film keeps at least 64 bytes per pixel (four sample counts and the `i128` sums of R, G,
/// B: 2.1 GB at the limit), 48 more per extra layer and 96 for the variance, and the EXR and PNG
/// outputs need their own copies besides.
pub const MAX_PIXELS: u64 = 1 << 25;

/// The vertical field of view of the automatic camera and of `look_at` cameras when none is
/// given: 40°.
pub const DEFAULT_YFOV_DEG: f32 = 40.0;

/// What [`render_file`] failed on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scene could not be loaded.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The scene path is a folder.
    #[error("{}: is a folder, not a scene file{}", path.display(), candidates_note(candidates))]
    Directory {
        /// The folder.
        path: PathBuf,
        /// Scene files found in it and in its subfolders (two levels), relative to it.
        candidates: Vec<PathBuf>,
    },
    /// No light could be sampled (only possible with an explicit sky of zero radiance).
    #[error("{}: {source}", path.display())]
    NoLight {
        /// The scene.
        path: PathBuf,
        /// Why.
        source: NoLightError,
    },
    /// The options do not describe a renderable image or camera.
    #[error("{0}")]
    Options(String),
    /// An output file name has no known image extension.
    #[error("{}: unknown image format (expected .exr or .png)", path.display())]
    UnknownImageFormat {
        /// The file.
        path: PathBuf,
    },
    /// Writing an image failed.
    #[error(transparent)]
    Image(#[from] ImageError),
}

fn candidates_note(c: &[PathBuf]) -> String {
    if c.is_empty() {
        " (and it holds no .gltf, .glb, .obj or .toml file)".to_owned()
    } else {
        let shown: Vec<String> = c.iter().take(4).map(|p| p.display().to_string()).collect();
        let more = if c.len() > 4 {
            format!(" and {} more", c.len() - 4)
        } else {
            String::new()
        };
        format!("; scene files in it: {}{more}", shown.join(", "))
    }
}

/// A camera placed by eye, target and up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookAt {
    /// Eye position.
    pub eye: Vec3,
    /// The point looked at.
    pub target: Vec3,
    /// Up hint (need not be orthogonal to the view direction).
    pub up: Vec3,
}

/// What to render and how. `Default` gives the command line's defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels (≥ 1).
    pub width: u32,
    /// Image height; `None`: from the file camera's aspect ratio, else 4:3.
    pub height: Option<u32>,
    /// Samples per pixel (≥ 1).
    pub spp: u32,
    /// Seed of the random streams.
    pub seed: u64,
    /// Estimator and MIS weight.
    pub strategy: Strategy,
    /// Which of the scene's cameras (the automatic one is camera 0 of a file without cameras).
    pub camera: usize,
    /// Replaces the camera's placement.
    pub look_at: Option<LookAt>,
    /// Vertical field of view in degrees, in (0, 180); `None`: the camera's (40° for the
    /// automatic and `look_at` cameras).
    pub yfov_deg: Option<f32>,
    /// A uniform sky of this radiance; it replaces [the default lighting](self#the-default-lighting).
    pub sky: Option<Vec3>,
    /// How emissive triangles are sampled.
    pub triangle_sampling: TriangleSampling,
    /// An environment map lighting the scene from infinity.
    pub environment: Option<veach_scene::EnvironmentOptions>,
    /// Where the sample points come from.
    pub sampler: veach_sampling::SamplerKind,
    /// How the light technique chooses a light (`uniform`, `power`, `bvh`, `bvh-bsdf`); the
    /// default is the light BVH ([`veach_lights::LightSelection::Bvh`]).
    pub light_sampler: veach_lights::LightSelection,
}

impl Default for RenderOptions {
    /// 320 pixels wide, 64 spp, seed 0, balance heuristic with 1 light + 1 BSDF sample,
    /// camera 0, default lighting.
    fn default() -> Self {
        RenderOptions {
            width: 320,
            height: None,
            spp: 64,
            seed: 0,
            strategy: Strategy::Multi {
                weight: WeightKind::Balance,
                light_samples: 1,
                bsdf_samples: 1,
            },
            camera: 0,
            look_at: None,
            yfov_deg: None,
            sky: None,
            triangle_sampling: TriangleSampling::SolidAngle,
            environment: None,
            sampler: veach_sampling::SamplerKind::default(),
            light_sampler: veach_lights::LightSelection::default(),
        }
    }
}

/// How a loaded scene is lit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lighting {
    /// By the file's own lights (plus a sky of this radiance, if one was asked for).
    File {
        /// The requested sky.
        sky: Option<Vec3>,
    },
    /// The file has no light: by the requested sky alone.
    Sky(Vec3),
    /// The file has no light: by the requested environment map (and sky, if one was asked for).
    EnvironmentMap,
    /// The file has no light: by [the default lighting](self#the-default-lighting).
    Default,
}

impl std::fmt::Display for Lighting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Lighting::File { sky: None } => write!(f, "the file's lights"),
            Lighting::File { sky: Some(s) } => {
                write!(
                    f,
                    "the file's lights and a uniform sky of radiance {}",
                    rgb(*s)
                )
            }
            Lighting::Sky(s) => write!(
                f,
                "the file has no light; a uniform sky of radiance {} (--sky)",
                rgb(*s)
            ),
            Lighting::EnvironmentMap => {
                write!(f, "the file has no light; the environment map (--env)")
            }
            Lighting::Default => write!(
                f,
                "the file has no light; veach's default: a uniform sky of radiance \
                 {DEFAULT_SKY_RADIANCE} and a sun of irradiance {:.3} W/m² from over the \
                 camera's left shoulder (--sky R,G,B replaces it)",
                DEFAULT_SUN_IRRADIANCE
            ),
        }
    }
}

fn rgb(c: Vec3) -> String {
    if c.x == c.y && c.y == c.z {
        format!("{}", c.x)
    } else {
        format!("{},{},{}", c.x, c.y, c.z)
    }
}

/// Radius of the bounding sphere of the scene's bounds (1 for an empty scene), the radius the
/// loaders give directional lights and environments.
fn scene_radius(scene: &Scene) -> f32 {
    let (lo, hi) = scene.bounds;
    let r = 0.5 * (hi - lo).length();
    if r > 0.0 && r.is_finite() { r } else { 1.0 }
}

/// Loads `path` and decides its [`Lighting`]: the one place where a scene without lights is
/// given the default sky. A file without lights is loaded with `options.sky` if set, else with
/// the default sky (`veach-scene` loads a file without lights with a warning; the sky is added
/// here). The default sun is added later,
/// once the camera is known ([`add_default_sun`]).
///
/// A folder gives [`Error::Directory`] with the scene files found in it.
pub fn load_lit(path: &Path, options: &LoadOptions) -> Result<(Scene, Lighting), Error> {
    if path.is_dir() {
        return Err(Error::Directory {
            path: path.to_path_buf(),
            candidates: scene_files_in(path),
        });
    }
    match veach_scene::load(path, options) {
        Ok(mut scene) => {
            // A requested sky or environment map is an environment light; the file's own
            // environments count as the file's lights only when none was requested.
            let requested = options.sky.is_some() || options.environment.is_some();
            let file_lit = scene
                .lights
                .iter()
                .filter(|l| !(requested && l.is_environment()))
                .any(|l| l.power() > 0.0 && l.power().is_finite());
            if file_lit {
                return Ok((scene, Lighting::File { sky: options.sky }));
            }
            // The loader warns that nothing emits light; the lighting chosen here (reported as
            // `Lighting`) answers that warning, so it is not repeated.
            scene
                .stats
                .warnings
                .retain(|w| !w.contains("the scene has no light source"));
            if options.environment.is_some() {
                return Ok((scene, Lighting::EnvironmentMap));
            }
            if let Some(s) = options.sky {
                return Ok((scene, Lighting::Sky(s)));
            }
            let r = scene_radius(&scene);
            scene
                .lights
                .push(ConstantEnvironment::new(Vec3::splat(DEFAULT_SKY_RADIANCE), r).into());
            Ok((scene, Lighting::Default))
        }
        Err(e) => Err(e.into()),
    }
}

/// Scene files (by extension) in `dir` and its subfolders down to two levels, sorted.
fn scene_files_in(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![(dir.to_path_buf(), 0)];
    while let Some((d, depth)) = todo.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                if depth < 2 {
                    todo.push((p, depth + 1));
                }
            } else if p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                ["gltf", "glb", "obj", "toml"].contains(&e.to_ascii_lowercase().as_str())
            }) {
                out.push(p.strip_prefix(dir).unwrap_or(&p).to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// The direction *toward* the default sun for `camera`: from behind the camera, above it and
/// to its left, `normalize(0.8 back + up + 0.6 left)` in the camera's frame (a key light over
/// the camera's left shoulder, about 45° above the view direction).
pub fn default_sun_direction(camera: &Camera) -> Vec3 {
    (-0.8 * camera.forward + camera.up - 0.6 * camera.right()).normalize()
}

/// Adds the default sun for `camera` to a scene whose lighting is [`Lighting::Default`].
pub fn add_default_sun(scene: &mut Scene, camera: &Camera) {
    let r = scene_radius(scene);
    let toward = default_sun_direction(camera);
    scene
        .lights
        .push(DirectionalLight::new(-toward, Vec3::splat(DEFAULT_SUN_IRRADIANCE), r).into());
}

/// The image size for a camera: the given height, else `width / aspect` for a file camera with
/// an aspect ratio, else 3/4 of the width (4:3). Errors for a zero size or more than
/// [`MAX_PIXELS`].
pub fn image_size(
    width: u32,
    height: Option<u32>,
    aspect: Option<f32>,
) -> Result<(u32, u32), Error> {
    if width == 0 || height == Some(0) {
        return Err(Error::Options(
            "the image width and height must be positive".to_owned(),
        ));
    }
    let height = height.unwrap_or_else(|| {
        let a = aspect
            .filter(|a| a.is_finite() && *a > 0.0)
            .unwrap_or(4.0 / 3.0);
        ((width as f64 / a as f64).round() as u32).max(1)
    });
    check_size(width, height)?;
    Ok((width, height))
}

/// An error if `width × height` exceeds [`MAX_PIXELS`].
pub fn check_size(width: u32, height: u32) -> Result<(), Error> {
    let n = u64::from(width) * u64::from(height);
    if n > MAX_PIXELS {
        return Err(Error::Options(format!(
            "a {width}x{height} image has {n} pixels, more than the limit of {MAX_PIXELS} \
             (2^25: 8K UHD fits; the film takes at least 64 bytes per pixel)"
        )));
    }
    Ok(())
}

/// The camera to render through: `scene.cameras[index]`, placed by `look_at` if given, the
/// automatic camera re-framed for the image's `aspect` and field of view, and `yfov_deg`
/// replacing the field of view.
pub fn choose_camera(
    scene: &Scene,
    index: usize,
    look_at: Option<LookAt>,
    yfov_deg: Option<f32>,
    aspect: f32,
) -> Result<Camera, Error> {
    let Some(cam) = scene.cameras.get(index) else {
        return Err(Error::Options(format!(
            "camera {index} does not exist (the scene has {})",
            scene.cameras.len()
        )));
    };
    let yfov = match yfov_deg {
        Some(d) if d > 0.0 && d < 180.0 => Some(d.to_radians()),
        Some(d) => {
            return Err(Error::Options(format!(
                "field of view {d}°: must be between 0 and 180 degrees"
            )));
        }
        None => None,
    };
    if let Some(l) = look_at {
        let fov = yfov.unwrap_or(if cam.is_auto_framed() {
            DEFAULT_YFOV_DEG.to_radians()
        } else {
            cam.yfov
        });
        return Camera::look_at("look-at", l.eye, l.target, l.up, fov, cam.aspect).ok_or_else(
            || {
                Error::Options(format!(
                    "look-at eye {} target {} up {}: degenerate (eye at the target, up parallel to \
                 the view, or not finite)",
                    l.eye, l.target, l.up
                ))
            },
        );
    }
    if cam.is_auto_framed() {
        return Ok(Camera::frame_scene(
            &scene.triangles,
            scene.bounds,
            aspect,
            yfov.unwrap_or(DEFAULT_YFOV_DEG.to_radians()),
        ));
    }
    let mut c = cam.clone();
    if let Some(f) = yfov {
        c.yfov = f;
    }
    Ok(c)
}

/// A scene ready to render: traced, with its camera and image size.
pub struct Prepared {
    /// The scene and its BVH.
    pub traced: TracedScene,
    /// The camera rendered through.
    pub camera: Camera,
    /// The same, as the integrator's pinhole camera.
    pub pinhole: PinholeCamera,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// How the scene is lit.
    pub lighting: Lighting,
    /// Wall time of the load.
    pub load_time: Duration,
}

/// Loads `path` and prepares it for rendering with `options` (lighting, camera, size; see
/// the [module docs](self)). Loader warnings are in `traced.scene.stats.warnings`.
pub fn prepare(path: impl AsRef<Path>, options: &RenderOptions) -> Result<Prepared, Error> {
    let path = path.as_ref();
    if options.spp == 0 {
        return Err(Error::Options("spp must be positive".to_owned()));
    }
    if let Some(h) = options.height {
        check_size(options.width.max(1), h.max(1))?;
    }
    let load_options = LoadOptions {
        sky: options.sky,
        triangle_sampling: options.triangle_sampling,
        default_aspect: 4.0 / 3.0,
        environment: options.environment.clone(),
    };
    let start = Instant::now();
    let (mut scene, lighting) = load_lit(path, &load_options)?;
    let load_time = start.elapsed();
    let file_aspect = scene.cameras.get(options.camera).and_then(|c| c.aspect);
    let (width, height) = image_size(options.width, options.height, file_aspect)?;
    let camera = choose_camera(
        &scene,
        options.camera,
        options.look_at,
        options.yfov_deg,
        width as f32 / height as f32,
    )?;
    if lighting == Lighting::Default {
        add_default_sun(&mut scene, &camera);
    }
    let pinhole = PinholeCamera::new(camera.position, camera.forward, camera.up, camera.yfov)
        .ok_or_else(|| Error::Options(format!("camera {} is degenerate", camera.name)))?;
    let traced =
        TracedScene::with_light_selection(scene, options.light_sampler).map_err(|source| {
            Error::NoLight {
                path: path.to_path_buf(),
                source,
            }
        })?;
    Ok(Prepared {
        traced,
        camera,
        pinhole,
        width,
        height,
        lighting,
        load_time,
    })
}

/// A rendered image: linear radiance (W m⁻² sr⁻¹), row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The pixel means.
    pub pixels: Vec<Vec3>,
    /// Samples per pixel.
    pub spp: u32,
}

/// An output image format, from a file name's extension (case-insensitive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// `.exr`: linear float RGB (and layers).
    Exr,
    /// `.png`: 8-bit sRGB, tone mapped.
    Png,
}

impl ImageFormat {
    /// The format `path`'s extension names; [`Error::UnknownImageFormat`] for anything but
    /// `.exr` and `.png`.
    pub fn from_path(path: &Path) -> Result<Self, Error> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("exr") => Ok(ImageFormat::Exr),
            Some("png") => Ok(ImageFormat::Png),
            _ => Err(Error::UnknownImageFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

impl Image {
    /// Writes the image in the format its extension names: EXR (linear) or PNG (tone mapped
    /// with the default [`Display`]: AgX at exposure 0).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        self.save_with(path, &Display::default()).map(|_| ())
    }

    /// As [`Image::save`], with the tone map and exposure of PNGs chosen; returns the exposure
    /// (stops) applied to a PNG (0 for an EXR).
    pub fn save_with(&self, path: impl AsRef<Path>, display: &Display) -> Result<f32, Error> {
        let path = path.as_ref();
        Ok(match ImageFormat::from_path(path)? {
            ImageFormat::Exr => {
                // An `Image` keeps its pixels and spp only: the header records those.
                let any = Strategy::Multi {
                    weight: veach_integrator::WeightKind::Balance,
                    light_samples: 1,
                    bsdf_samples: 1,
                };
                let mut info = image_io::RenderInfo::new("", self.spp, 0, any);
                info.strategy = "not recorded".into();
                info.integrator = "not recorded".into();
                image_io::write_exr(
                    path,
                    self.width,
                    self.height,
                    &self.pixels,
                    None,
                    &[],
                    &info,
                )?;
                0.0
            }
            ImageFormat::Png => {
                tonemap::write_png(path, self.width, self.height, &self.pixels, display)?
            }
        })
    }
}

/// Renders the scene file `path` (`.gltf`, `.glb`, `.obj`, `.toml`) with `options` on all
/// cores (rayon's global pool): the common case of the library in one call.
pub fn render_file(path: impl AsRef<Path>, options: &RenderOptions) -> Result<Image, Error> {
    let p = prepare(path, options)?;
    let settings = RenderSettings {
        width: p.width,
        height: p.height,
        spp: options.spp,
        time_limit: None,
        seed: options.seed,
        pass_spp: options.spp.clamp(1, 4),
        sampler: options.sampler,
        ..Default::default()
    };
    let film = render_strategy(
        &p.traced,
        &p.pinhole,
        options.strategy,
        &settings,
        None,
        &|_| {},
    );
    Ok(Image {
        width: film.width as usize,
        height: film.height as usize,
        pixels: film.mean(),
        spp: film.spp,
    })
}
