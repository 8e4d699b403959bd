//! The `veach` command line: `render`, `info`, `compare`.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use veach::image_io;
use veach::tonemap::{Display, Exposure, ToneMap};
use veach::{ImageFormat, Lighting, LookAt, Prepared, RenderOptions};
use veach_integrator::{
    EmitterSplats, FilmLayers, Part, RenderSettings, RussianRoulette, Strategy, WeightKind,
    render_strategy, replay_strategy,
};
use veach_lights::{Light, LightSelection};
use veach_sampling::SamplerKind;
use veach_scene::{EnvironmentOptions, LoadOptions, Scene, TriangleSampling};

/// `println!` that does not panic when stdout is a closed pipe (`veach compare A B | head -1`):
/// the rest of the output is dropped quietly; any other write error ends the process with a
/// message and status 1.
macro_rules! say {
    ($($arg:tt)*) => {
        say_args(format_args!($($arg)*))
    };
}

fn say_args(args: std::fmt::Arguments) {
    use std::io::Write;
    match writeln!(std::io::stdout().lock(), "{args}") {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
        Err(e) => {
            eprintln!("veach: error: cannot write to standard output: {e}");
            std::process::exit(1);
        }
    }
}

/// veach: direct illumination by multiple importance sampling (Veach & Guibas 1995).
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (.gltf, .glb, .obj or .toml) to EXR and/or PNG.
    Render(Box<RenderArgs>),
    /// Print what a scene holds, how `render` would light it and frame it, and its load and
    /// BVH build times.
    Info {
        /// The scene file.
        scene: PathBuf,
        /// Add a constant sky of this radiance (e.g. 1 or 0.5,0.6,0.8).
        #[arg(long, value_parser = parse_rgb)]
        sky: Option<Vec3>,
    },
    /// Merge the partial EXRs of `veach render … --part K/N` (all N, any order) into the image
    /// of the whole render: bitwise the single-machine render's.
    Merge {
        /// The partial EXRs.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// The merged linear float EXR.
        #[arg(short, long)]
        output: PathBuf,
        /// sRGB 8-bit PNG output too (through --tonemap and --exposure, as `render`'s PNGs).
        #[arg(long)]
        png: Option<PathBuf>,
        /// Tone map of the PNG: agx, aces or clamp.
        #[arg(long, default_value_t = ToneMap::Agx)]
        tonemap: ToneMap,
        /// Exposure of the PNG: stops, or auto.
        #[arg(long, default_value = "0", allow_hyphen_values = true)]
        exposure: Exposure,
    },
    /// Compare an image against a reference: MSE, relMSE, mean absolute relative error, max.
    Compare {
        /// The image under test (EXR).
        a: PathBuf,
        /// The reference (EXR).
        b: PathBuf,
        /// Print JSON instead of `name: value` lines.
        #[arg(long)]
        json: bool,
        /// Compare only the pixels x0 ≤ x < x1, y0 ≤ y < y1 (top row y = 0) of both images.
        #[arg(long, value_parser = parse_region)]
        region: Option<[usize; 4]>,
    },
}

fn parse_region(s: &str) -> Result<[usize; 4], String> {
    let v: Vec<usize> = s
        .split(',')
        .map(|x| x.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("'{s}': {e}"))?;
    match v[..] {
        [x0, y0, x1, y1] if x0 < x1 && y0 < y1 => Ok([x0, y0, x1, y1]),
        _ => Err(format!(
            "'{s}': expected X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1"
        )),
    }
}

/// The pixels of `img` in the rectangle `[x0, y0, x1, y1)`; an error if it leaves the image.
fn crop(img: &image_io::RgbImage, r: [usize; 4], name: &Path) -> Result<image_io::RgbImage> {
    let [x0, y0, x1, y1] = r;
    if x1 > img.width || y1 > img.height {
        bail!(
            "{}: region {x0},{y0},{x1},{y1} leaves the {}x{} image",
            name.display(),
            img.width,
            img.height
        );
    }
    let pixels = (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .map(|(x, y)| img.pixels[y * img.width + x])
        .collect();
    Ok(image_io::RgbImage {
        width: x1 - x0,
        height: y1 - y0,
        pixels,
    })
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file.
    scene: PathBuf,
    /// Output image, its format from its extension: .exr (linear float RGB and the --aov
    /// layers) or .png (8-bit sRGB through --tonemap and --exposure); repeat for several.
    /// Default: SCENE's name with .exr and with .png, in the current folder.
    #[arg(short, long)]
    output: Vec<PathBuf>,
    /// A PNG output (the same as -o FILE; FILE must end in .png).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Tone map of PNG outputs: agx (Sobotka's AgX), aces (Narkowicz's ACES fit) or clamp.
    #[arg(long, default_value_t = ToneMap::Agx)]
    tonemap: ToneMap,
    /// Exposure of PNG outputs: stops (x 2^STOPS before the tone map) or auto (log-average
    /// luminance to 0.18, Reinhard et al. 2002).
    #[arg(long, default_value = "0", allow_hyphen_values = true)]
    exposure: Exposure,
    /// Samples per pixel [default: 64, unlimited with --time].
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true)]
    spp: Option<u32>,
    /// Stop after the first whole pass past this many seconds.
    #[arg(long, value_parser = positive_seconds, allow_negative_numbers = true)]
    time: Option<f64>,
    /// Light samples per shading point (n_L); 0 is pure BSDF sampling.
    #[arg(long, default_value_t = 1, value_parser = non_negative_u32, allow_negative_numbers = true)]
    light_samples: u32,
    /// BSDF samples per shading point (n_B); 0 is pure light sampling.
    #[arg(long, default_value_t = 1, value_parser = non_negative_u32, allow_negative_numbers = true)]
    bsdf_samples: u32,
    /// MIS weight: balance, power, power:BETA, max, cutoff, cutoff:ALPHA, mean, or optimal
    /// (Kondapaneni et al. 2019, a control variate per light group, the light BVH's top
    /// clusters; α per pixel cross-fitted over 4 folds of its samples; direct integrator,
    /// independent sampler).
    #[arg(long, default_value = "balance")]
    mis: MisArg,
    /// One-sample MIS: choose light sampling with probability n_L/(n_L+n_B) per sample.
    #[arg(long)]
    one_sample: bool,
    /// Image width.
    #[arg(long, default_value_t = 320, value_parser = positive_u32, allow_negative_numbers = true)]
    width: u32,
    /// Image height (default: from the file camera's aspect ratio, else 4:3).
    #[arg(long, value_parser = positive_u32, allow_negative_numbers = true)]
    height: Option<u32>,
    /// Which of the scene's cameras (a file without cameras has one: the automatic
    /// three-quarter view of its bounds).
    #[arg(long, default_value_t = 0, value_parser = non_negative_usize, allow_negative_numbers = true)]
    camera: usize,
    /// Place the camera: EYE:TARGET or EYE:TARGET:UP, each x,y,z (e.g. 0,1,3:0,0,0; up
    /// defaults to 0,1,0). Keeps the camera's field of view unless --fov is given.
    #[arg(long, value_parser = parse_look_at, allow_hyphen_values = true)]
    look_at: Option<LookAt>,
    /// Vertical field of view in degrees (0 < DEGREES < 180).
    #[arg(long, value_parser = parse_fov, allow_negative_numbers = true)]
    fov: Option<f32>,
    /// Seed of the random streams.
    #[arg(long, default_value_t = 0, value_parser = non_negative_u64, allow_negative_numbers = true)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = positive_usize, allow_negative_numbers = true)]
    threads: Option<usize>,
    /// Extra EXR layers: techniques (weighted and unweighted per technique, and emission),
    /// emission, albedo, normal (first hit, for denoisers), variance (of the mean), all.
    #[arg(long, value_delimiter = ',')]
    aov: Vec<Aov>,
    /// Light the scene with a constant sky of this radiance (e.g. 1 or 0.5,0.6,0.8), added to
    /// the file's lights; for a file without lights it replaces veach's default sky and sun.
    #[arg(long, value_parser = parse_rgb)]
    sky: Option<Vec3>,
    /// How emissive triangles are sampled: solid-angle (spherical triangles) or area.
    #[arg(long, default_value = "solid-angle")]
    triangle_sampling: TriangleSamplingArg,
    /// How the light technique chooses a light: bvh (the light BVH of Conty Estevez & Kulla
    /// 2018, which knows the shading point), bvh-bsdf (the same times a bound of the BRDF's
    /// glossy lobe: better for light-only sampling, worse under MIS on sharp lobes), power
    /// (proportional to power, the default before bvh) or uniform.
    #[arg(long, default_value_t = LightSelection::default())]
    light_sampler: LightSelection,
    /// Emitters seen directly: "auto" connects 16 points per emitter in view (at most one per
    /// 4 pixels of the image) to the camera per sample and combines them with the camera rays
    /// by MIS, so that lamps smaller than a pixel converge; "off" leaves them to the camera
    /// rays; or a number of points per sample, shared among the emitters in view.
    #[arg(long, default_value = "auto", value_parser = parse_emitter_splats)]
    emitter_splats: EmitterSplats,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Replay one pixel sample X,Y,SAMPLE exactly as the render computes it (same random
    /// stream), print what it computed, and write no image (like pbrt-v4's --debugstart). With
    /// --mis optimal, give the render's --spp: α is cross-fitted from all of the pixel's samples.
    #[arg(long, value_parser = parse_sample)]
    debug_sample: Option<(u32, u32, u32)>,
    /// Render only part K of N (0 ≤ K < N): for every pixel the samples K·spp/N ..
    /// (K+1)·spp/N, written as a partial EXR for `veach merge`. Not with --time (a time budget
    /// leaves the sample range unknown) nor --png (merge writes the PNG).
    #[arg(long, value_name = "K/N", value_parser = parse_part, conflicts_with_all = ["time", "png"])]
    part: Option<Part>,
    /// direct: direct lighting only (the lecture's estimator); path: a path tracer with the
    /// same MIS weights at every vertex.
    #[arg(long, value_enum, default_value = "direct")]
    integrator: IntegratorArg,
    /// Path tracer: the most bounces (1 is direct lighting), or "unbounded" (Russian roulette
    /// and escaping rays end paths).
    #[arg(long, default_value = "unbounded", value_parser = parse_depth)]
    max_depth: MaxDepth,
    /// Path tracer: the first depth at which Russian roulette may end a path.
    #[arg(long, default_value_t = 3)]
    rr_depth: u32,
    /// Where the sample points come from: sobol (Owen-scrambled Sobol, Burley 2020) or
    /// independent (PCG32).
    #[arg(long, default_value = "sobol")]
    sampler: SamplerKind,
    /// An equirectangular (2:1) .hdr or .exr environment map lighting the scene from infinity
    /// (image centre along +X, top row up; see `veach_lights::EnvironmentMap`). Added to a
    /// scene without an environment; it replaces a TOML file's `[environment]` and the file's
    /// skies, with a warning (the replaced table's file is not read).
    #[arg(long)]
    env: Option<PathBuf>,
    /// Rotation of --env's map about +Y, in degrees (a TOML `[environment]` has its own
    /// `rotation_deg`).
    #[arg(
        long,
        default_value_t = 0.0,
        allow_negative_numbers = true,
        requires = "env"
    )]
    env_rotation: f32,
    /// Scale of --env's map's radiance (a TOML `[environment]` has its own `intensity`).
    #[arg(long, default_value_t = 1.0, requires = "env")]
    env_intensity: f32,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Aov {
    Techniques,
    Emission,
    Albedo,
    Normal,
    Variance,
    All,
}

/// The film layers the `--aov` list needs.
fn film_layers(aov: &[Aov]) -> FilmLayers {
    let has = |a: Aov| aov.contains(&a) || aov.contains(&Aov::All);
    FilmLayers {
        techniques: has(Aov::Techniques),
        emission: has(Aov::Techniques) || has(Aov::Emission),
        albedo: has(Aov::Albedo),
        normal: has(Aov::Normal),
        variance: has(Aov::Variance),
    }
}

fn parse_part(s: &str) -> Result<Part, String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("'{s}': expected K/N, e.g. 0/4"))?;
    let k: u32 = k.trim().parse().map_err(|e| format!("'{s}': K: {e}"))?;
    let n: u32 = n.trim().parse().map_err(|e| format!("'{s}': N: {e}"))?;
    if n == 0 {
        return Err(format!("'{s}': N must be at least 1"));
    }
    Part::new(k, n).ok_or_else(|| format!("'{s}': K must be below N (parts are 0 … {})", n - 1))
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum IntegratorArg {
    Direct,
    Path,
}

/// `--max-depth`: a positive number of bounces, or unbounded.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct MaxDepth(Option<u32>);

fn parse_emitter_splats(s: &str) -> Result<EmitterSplats, String> {
    match s {
        "auto" => Ok(EmitterSplats::Auto),
        "off" | "0" => Ok(EmitterSplats::Off),
        _ => match s.parse::<u32>() {
            Ok(k) => Ok(EmitterSplats::PerSample(k)),
            _ => Err(format!(
                "'{s}': expected auto, off or a count of points per sample"
            )),
        },
    }
}

fn parse_depth(s: &str) -> Result<MaxDepth, String> {
    match s {
        "unbounded" | "inf" | "infinite" => Ok(MaxDepth(None)),
        _ => match s.parse::<u32>() {
            Ok(d) if d >= 1 => Ok(MaxDepth(Some(d))),
            _ => Err(format!("'{s}': expected a depth >= 1 or 'unbounded'")),
        },
    }
}

#[derive(Clone, Copy, PartialEq, Eq, Debug, clap::ValueEnum)]
enum TriangleSamplingArg {
    SolidAngle,
    Area,
}

fn parse_rgb(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("'{s}': {e}"))?;
    let c = match v.as_slice() {
        [x] => Vec3::splat(*x),
        [r, g, b] => Vec3::new(*r, *g, *b),
        _ => return Err(format!("'{s}': expected one value or R,G,B")),
    };
    if c.is_finite() && c.min_element() >= 0.0 {
        Ok(c)
    } else {
        Err(format!("'{s}': radiance must be finite and non-negative"))
    }
}

/// Parses an integer in `min..=max`, saying what is expected otherwise (clap's own parser
/// would answer a negative number with its "use --" hint).
fn int_in(s: &str, min: u128, max: u128, what: &str) -> Result<u128, String> {
    match s.trim().parse::<i128>() {
        Ok(v) if v >= min as i128 && v <= max as i128 => Ok(v as u128),
        Ok(v) if v >= min as i128 => Err(format!("must be a {what} at most {max}")),
        _ => Err(format!("must be a {what}")),
    }
}

/// `--mis`: a weight of Veach's family, or optimal MIS (its own strategy).
#[derive(Clone, Copy, Debug, PartialEq)]
enum MisArg {
    Weight(WeightKind),
    Optimal,
}

impl std::str::FromStr for MisArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "optimal" {
            Ok(MisArg::Optimal)
        } else {
            s.parse::<WeightKind>()
                .map(MisArg::Weight)
                .map_err(|e| e.replace("or mean)", "mean or optimal)"))
        }
    }
}

impl MisArg {
    /// The weight for the estimators that take one (optimal MIS is refused before this).
    fn weight(self) -> WeightKind {
        match self {
            MisArg::Weight(w) => w,
            MisArg::Optimal => WeightKind::Balance,
        }
    }
}

fn positive_u32(s: &str) -> Result<u32, String> {
    int_in(s, 1, u32::MAX.into(), "positive integer").map(|v| v as u32)
}

fn non_negative_u32(s: &str) -> Result<u32, String> {
    int_in(s, 0, u32::MAX.into(), "non-negative integer").map(|v| v as u32)
}

fn non_negative_u64(s: &str) -> Result<u64, String> {
    int_in(s, 0, u64::MAX.into(), "non-negative integer").map(|v| v as u64)
}

fn non_negative_usize(s: &str) -> Result<usize, String> {
    int_in(s, 0, u32::MAX.into(), "non-negative integer").map(|v| v as usize)
}

fn positive_usize(s: &str) -> Result<usize, String> {
    // More threads than this is a typo, not a machine.
    int_in(s, 1, 4096, "positive integer").map(|v| v as usize)
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= 1e9 => Ok(v),
        _ => Err("must be a positive number of seconds".to_owned()),
    }
}

fn parse_fov(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v > 0.0 && v < 180.0 => Ok(v),
        _ => Err("must be a number of degrees between 0 and 180 (exclusive)".to_owned()),
    }
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("'{s}': {e}"))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!("'{s}': expected three finite numbers x,y,z")),
    }
}

fn parse_look_at(s: &str) -> Result<LookAt, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let (eye, target, up) = match parts.as_slice() {
        [e, t] => (parse_vec3(e)?, parse_vec3(t)?, Vec3::Y),
        [e, t, u] => (parse_vec3(e)?, parse_vec3(t)?, parse_vec3(u)?),
        _ => return Err("expected EYE:TARGET or EYE:TARGET:UP, each x,y,z".to_owned()),
    };
    if eye == target {
        return Err("the eye and the target are the same point".to_owned());
    }
    Ok(LookAt { eye, target, up })
}

fn triangle_sampling(arg: TriangleSamplingArg) -> TriangleSampling {
    match arg {
        TriangleSamplingArg::SolidAngle => TriangleSampling::SolidAngle,
        TriangleSamplingArg::Area => TriangleSampling::Area,
    }
}

/// Loads and prepares the scene (lighting, camera, size: [`veach::prepare`]), and prints the
/// loader's warnings and, for a scene without lights, the lighting veach adds.
fn load(args: &RenderArgs, strategy: Strategy) -> Result<Prepared> {
    let options = RenderOptions {
        width: args.width,
        height: args.height,
        spp: args.spp.unwrap_or(1),
        seed: args.seed,
        strategy,
        camera: args.camera,
        look_at: args.look_at,
        yfov_deg: args.fov,
        sky: args.sky,
        triangle_sampling: triangle_sampling(args.triangle_sampling),
        environment: args.env.as_ref().map(|file| EnvironmentOptions {
            file: file.clone(),
            rotation_degrees: args.env_rotation,
            intensity: args.env_intensity,
        }),
        sampler: args.sampler,
        light_sampler: args.light_sampler,
    };
    let prepared = veach::prepare(&args.scene, &options)?;
    for w in &prepared.traced.scene.stats.warnings {
        eprintln!("veach: warning: {w}");
    }
    if prepared.lighting == Lighting::Default {
        eprintln!(
            "veach: note: {} has no light; lit by veach's default sky ({}) and sun ({:.3} W/m² \
             from over the camera's left shoulder); --sky R,G,B lights it with a sky instead",
            args.scene.display(),
            veach::DEFAULT_SKY_RADIANCE,
            veach::DEFAULT_SUN_IRRADIANCE
        );
    }
    Ok(prepared)
}

fn parse_sample(s: &str) -> Result<(u32, u32, u32), String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|x| x.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("'{s}': {e}"))?;
    match v.as_slice() {
        [x, y, n] => Ok((*x, *y, *n)),
        _ => Err(format!("'{s}': expected X,Y,SAMPLE")),
    }
}

fn render(args: RenderArgs) -> Result<()> {
    if let Some(t) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build_global()
            .context("cannot set the thread count")?;
    }
    if let Some(h) = args.height {
        veach::check_size(args.width, h)?;
    }
    if args.light_samples == 0 && args.bsdf_samples == 0 {
        bail!("--light-samples and --bsdf-samples cannot both be 0");
    }
    let optimal = args.mis == MisArg::Optimal;
    if optimal && (args.integrator == IntegratorArg::Path || args.one_sample) {
        bail!(
            "--mis optimal is a weight of the direct, multi-sample estimator (not with --integrator path or --one-sample)"
        );
    }
    if optimal && args.part.is_some() {
        bail!(
            "--mis optimal fits α to all of each pixel's samples, so a render cannot be split with --part"
        );
    }
    if optimal && film_layers(&args.aov).variance {
        bail!(
            "--mis optimal: no variance layer (α is fitted once all samples are in, and the samples' spread at α = 0 is not the variance of the optimal estimate)"
        );
    }
    // Optimal MIS draws independent samples (α must not depend on the points it weights).
    let sampler = if optimal {
        SamplerKind::Independent
    } else {
        args.sampler
    };
    let strategy = if optimal {
        Strategy::Optimal {
            light_samples: args.light_samples,
            bsdf_samples: args.bsdf_samples,
        }
    } else if args.integrator == IntegratorArg::Path {
        if args.one_sample {
            bail!(
                "--one-sample is a direct-lighting estimator; it cannot be combined with --integrator path"
            );
        }
        Strategy::Path {
            weight: args.mis.weight(),
            light_samples: args.light_samples,
            bsdf_samples: args.bsdf_samples,
            max_depth: args.max_depth.0,
            roulette: RussianRoulette {
                start_depth: args.rr_depth,
                ..RussianRoulette::default()
            },
        }
    } else if args.one_sample {
        let (n_l, n_b) = (f64::from(args.light_samples), f64::from(args.bsdf_samples));
        let c = (n_l / (n_l + n_b)) as f32;
        Strategy::OneSample {
            weight: args.mis.weight(),
            light_probability: c,
        }
    } else {
        Strategy::Multi {
            weight: args.mis.weight(),
            light_samples: args.light_samples,
            bsdf_samples: args.bsdf_samples,
        }
    };
    let outputs = outputs(&args)?;
    let prepared = load(&args, strategy)?;
    let (traced, camera, width, height) = (
        &prepared.traced,
        &prepared.pinhole,
        prepared.width,
        prepared.height,
    );
    if let Some((x, y, sample)) = args.debug_sample {
        if x >= width || y >= height {
            bail!("--debug-sample {x},{y}: outside the {width}x{height} image");
        }
        let settings = RenderSettings {
            width,
            height,
            // Optimal MIS cross-fits α from all of a pixel's samples: replay with the render's.
            spp: if optimal { args.spp.unwrap_or(64) } else { 1 },
            time_limit: None,
            seed: args.seed,
            pass_spp: 1,
            sampler,
            emitter_splats: args.emitter_splats,
            ..Default::default()
        };
        let r = replay_strategy(traced, camera, strategy, &settings, (x, y, sample));
        say!(
            "pixel ({x}, {y}) sample {sample}, seed {}, sampler {}, strategy {strategy:?}",
            args.seed,
            sampler
        );
        say!("camera ray: origin {} dir {}", r.origin, r.dir);
        match &r.hit {
            Some(h) => say!(
                "hit: t {} p {} ng {} primitive {} uv {} light {:?}",
                h.t,
                h.p,
                h.ng,
                h.primitive,
                h.uv,
                h.light
            ),
            None => say!("hit: none"),
        }
        say!(
            "emitted (camera ray, MIS-weighted against splats): {}",
            r.emitted
        );
        say!("emitter splats landing here: {}", r.splatted);
        say!("direct: {}", r.direct.radiance);
        say!(
            "  light technique: weighted {} unweighted {}",
            r.direct.weighted.light,
            r.direct.unweighted.light
        );
        say!(
            "  bsdf technique:  weighted {} unweighted {}",
            r.direct.weighted.bsdf,
            r.direct.unweighted.bsdf
        );
        let total = r.film_value();
        say!(
            "sample value: {total}{}",
            if total.is_finite() {
                ""
            } else {
                "  <- NON-FINITE"
            }
        );
        return Ok(());
    }
    static CANCEL: AtomicBool = AtomicBool::new(false);
    let _ = ctrlc::set_handler(|| {
        if CANCEL.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        eprintln!(
            "\nveach: interrupted: finishing the current pass and writing what was rendered (Ctrl-C again to abort)"
        );
    });

    let settings = RenderSettings {
        width,
        height,
        spp: match (args.spp, args.time) {
            (Some(n), _) => n,
            (None, Some(_)) => u32::MAX,
            (None, None) => 64,
        },
        time_limit: args.time.map(Duration::from_secs_f64),
        seed: args.seed,
        pass_spp: 1,
        sampler,
        part: args.part.unwrap_or(Part::WHOLE),
        layers: film_layers(&args.aov),
        emitter_splats: args.emitter_splats,
    };
    let scene_bytes = std::fs::read(&args.scene)
        .with_context(|| format!("{}: cannot read", args.scene.display()))?;
    let mut info = image_io::RenderInfo {
        scene_hash: image_io::file_hash(&scene_bytes),
        sampler: sampler.to_string(),
        settings: format!(
            "camera {}; sky {:?}; env {:?}; triangle sampling {:?}; light sampler {}; emitter splats {:?}",
            args.camera,
            args.sky,
            args.env,
            args.triangle_sampling,
            args.light_sampler,
            args.emitter_splats
        ),
        ..image_io::RenderInfo::new(
            args.scene.display().to_string(),
            settings.spp,
            args.seed,
            strategy,
        )
    };
    let total = width as u64 * height as u64 * settings.part.samples(settings.spp).len() as u64;
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let bar = indicatif::ProgressBar::new(if args.time.is_some() { 0 } else { total });
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {elapsed_precise} eta {eta} {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    };
    let start = Instant::now();
    let film = render_strategy(traced, camera, strategy, &settings, Some(&CANCEL), &|p| {
        bar.set_position(p.samples_done);
        let secs = p.elapsed.as_secs_f64().max(1e-9);
        bar.set_message(format!(
            "{:.2} M samples/s",
            p.samples_done as f64 / secs / 1e6
        ));
    });
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let (w, h) = (film.width as usize, film.height as usize);
    info.render_time = seconds;
    if let Some(part) = args.part {
        let expected = part.samples(settings.spp);
        if film.samples() != expected {
            bail!(
                "interrupted after samples {:?} of {expected:?}: part {}/{} was not written (run it again)",
                film.samples(),
                part.index,
                part.count
            );
        }
        for (p, format) in &outputs {
            if *format != ImageFormat::Exr {
                bail!(
                    "{}: a partial render (--part) is written as EXR only",
                    p.display()
                );
            }
            veach::partial::write_partial(p, &film, &info, part)?;
        }
    } else {
        info.spp = film.spp;
        let mean = film.mean();
        let display = Display {
            tonemap: args.tonemap,
            exposure: args.exposure,
        };
        for (p, format) in &outputs {
            match format {
                ImageFormat::Exr => image_io::write_film_exr(p, &film, &info)?,
                ImageFormat::Png => {
                    let stops = veach::tonemap::write_png(p, w, h, &mean, &display)?;
                    if display.exposure == Exposure::Auto {
                        eprintln!(
                            "veach: {}: --exposure auto chose {stops:+.2} stops",
                            p.display()
                        );
                    }
                }
            }
        }
    }
    let samples = film.spp as f64 * (w * h) as f64;
    let rays_per_sample = 1.0
        + match strategy {
            Strategy::Multi {
                light_samples,
                bsdf_samples,
                ..
            } => (light_samples + bsdf_samples) as f64,
            Strategy::Path {
                light_samples,
                bsdf_samples,
                ..
            } => (light_samples + bsdf_samples) as f64,
            Strategy::Optimal {
                light_samples,
                bsdf_samples,
            } => (light_samples + bsdf_samples) as f64,
            Strategy::OneSample { .. } => 1.0,
        };
    eprintln!(
        "veach: {}{} {}x{} {} spp in {:.2} s (load {:.2} s, bvh {:.3} s): {:.2} M samples/s, ≤ {:.2} M rays/s, {} non-finite samples discarded{}",
        args.scene.display(),
        args.part
            .map(|p| format!(
                " part {}/{} (samples {:?})",
                p.index,
                p.count,
                film.samples()
            ))
            .unwrap_or_default(),
        w,
        h,
        film.spp,
        seconds,
        prepared.load_time.as_secs_f64(),
        traced.build_time.as_secs_f64(),
        samples / seconds / 1e6,
        samples * rays_per_sample / seconds / 1e6,
        film.nonfinite(),
        out_of_range_note(film.out_of_range())
    );
    Ok(())
}

/// The output files and their formats (from the extensions), checked before rendering: a known
/// extension, an existing folder. Without `-o` and `--png`: SCENE's stem with `.exr` and `.png`.
fn outputs(args: &RenderArgs) -> Result<Vec<(PathBuf, ImageFormat)>> {
    let mut paths = args.output.clone();
    if let Some(p) = &args.png {
        if ImageFormat::from_path(p).ok() != Some(ImageFormat::Png) {
            bail!(
                "--png {}: the file name must end in .png (the format follows the extension: \
                 -o {} writes what its name says)",
                p.display(),
                p.display()
            );
        }
        paths.push(p.clone());
    }
    if paths.is_empty() {
        let stem = args
            .scene
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "veach".to_owned());
        paths.push(PathBuf::from(format!("{stem}.exr")));
        paths.push(PathBuf::from(format!("{stem}.png")));
    }
    let mut out = Vec::new();
    for p in paths {
        let format = ImageFormat::from_path(&p)?;
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            bail!(
                "{}: cannot write: folder {} does not exist",
                p.display(),
                dir.display()
            );
        }
        out.push((p, format));
    }
    Ok(out)
}

/// `x` with `digits` significant digits: fixed notation between 10⁻³ and 10⁶, else scientific;
/// zero (of either sign) is `0`.
fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    let prec = digits.max(1) - 1;
    let sci = format!("{x:.prec$e}");
    // The decimal exponent after rounding to `digits` digits (exact, unlike floor(log10 |x|)).
    let exp: i64 = sci
        .rsplit_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    if x.is_finite() && (-3..6).contains(&exp) {
        let decimals = (prec as i64 - exp).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        sci
    }
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// What `veach info` prints about a scene: what it holds, how it is lit, its cameras (camera 0
/// as `render` frames it at the default 4:3), its bounds and what loading found. Each warning
/// is listed once.
fn describe(scene: &Scene, lighting: Lighting) -> Result<String> {
    let mut s = String::new();
    s += &format!(
        "triangles: {} ({} emissive), spheres: {}\n",
        scene.triangles.len(),
        scene.emissive_triangle_count(),
        scene.spheres.len()
    );
    let kinds = [
        ("triangle", "triangle"),
        ("sphere", "sphere"),
        ("point", "point"),
        ("spot", "spot"),
        ("directional", "directional"),
        ("environment", "environment"),
    ];
    let mut counts = [0usize; 6];
    for l in &scene.lights {
        counts[match l {
            Light::Triangle(_) => 0,
            Light::Sphere(_) => 1,
            Light::Point(_) => 2,
            Light::Spot(_) => 3,
            Light::Directional(_) => 4,
            Light::Environment(_) | Light::EnvironmentMap(_) => 5,
        }] += 1;
    }
    let by_kind: Vec<String> = kinds
        .iter()
        .zip(counts)
        .filter(|(_, n)| *n > 0)
        .map(|((k, _), n)| format!("{n} {k}"))
        .collect();
    // The sum of an empty f32 iterator is -0.0; adding 0.0 makes it +0.
    let power: f64 = scene
        .lights
        .iter()
        .filter(|l| {
            !matches!(
                l,
                Light::Environment(_) | Light::EnvironmentMap(_) | Light::Directional(_)
            )
        })
        .map(|l| f64::from(l.power()))
        .sum::<f64>()
        + 0.0;
    if scene.lights.is_empty() {
        s += "lights: none\n";
    } else {
        s += &format!(
            "lights: {} ({}); power of the finite ones: {} W\n",
            scene.lights.len(),
            by_kind.join(", "),
            significant(power, 5)
        );
    }
    s += &format!("lighting: {lighting}\n");
    s += &format!(
        "materials: {}, textures: {}, cameras: {}\n",
        scene.materials.len(),
        scene.textures.len(),
        scene.cameras.len()
    );
    let v = |v: Vec3| {
        format!(
            "[{}, {}, {}]",
            significant(v.x.into(), 4),
            significant(v.y.into(), 4),
            significant(v.z.into(), 4)
        )
    };
    for (i, c) in scene.cameras.iter().enumerate() {
        let c = if c.is_auto_framed() {
            veach::choose_camera(scene, i, None, None, 4.0 / 3.0)?
        } else {
            c.clone()
        };
        let what = if c.is_auto_framed() {
            if c.forward == -Vec3::Z {
                " (automatic front view of an interior, at 4:3)".to_owned()
            } else {
                " (automatic three-quarter view of the bounds, at 4:3)".to_owned()
            }
        } else {
            String::new()
        };
        s += &format!(
            "camera {i}: {}{what}: eye {} forward {} up {} yfov {}°{}\n",
            c.name,
            v(c.position),
            v(c.forward),
            v(c.up),
            significant(c.yfov.to_degrees().into(), 4),
            c.aspect
                .map(|a| format!(" aspect {}", significant(a.into(), 4)))
                .unwrap_or_default()
        );
        if i == 0 && lighting == Lighting::Default {
            s += &format!(
                "  default sun for camera 0: toward the light {}\n",
                v(veach::default_sun_direction(&c))
            );
        }
    }
    let (lo, hi) = scene.bounds;
    s += &format!("bounds: {} .. {}\n", v(lo), v(hi));
    let st = &scene.stats;
    s += &format!(
        "load: {} ms, {} dropped as degenerate, {} skipped, {}",
        significant(st.load_time.as_secs_f64() * 1e3, 3),
        plural(st.degenerate_triangles, "primitive", "primitives"),
        plural(st.skipped_primitives, "primitive", "primitives"),
        plural(st.warnings.len(), "warning", "warnings")
    );
    let mut seen = std::collections::HashSet::new();
    for w in &st.warnings {
        if seen.insert(w) {
            s += "\n  warning: ";
            s += w;
        }
    }
    Ok(s)
}

fn out_of_range_note(n: u64) -> String {
    if n == 0 {
        String::new()
    } else {
        format!(
            ", {n} samples beyond the film's range (|value| ≥ {:e}) discarded",
            veach_integrator::fixed::LIMIT
        )
    }
}

fn merge(
    parts: Vec<PathBuf>,
    output: PathBuf,
    png: Option<PathBuf>,
    display: Display,
) -> Result<()> {
    // The formats follow the extensions, as for `render`.
    if ImageFormat::from_path(&output)? != ImageFormat::Exr {
        bail!(
            "-o {}: merge writes the EXR of exact sums; the name must end in .exr (--png for a PNG)",
            output.display()
        );
    }
    if let Some(p) = &png {
        if ImageFormat::from_path(p).ok() != Some(ImageFormat::Png) {
            bail!("--png {}: the file name must end in .png", p.display());
        }
    }
    let start = Instant::now();
    let (film, info) = veach::partial::merge_partials(&parts)?;
    image_io::write_film_exr(&output, &film, &info)?;
    if let Some(p) = &png {
        let (w, h) = (film.width as usize, film.height as usize);
        veach::tonemap::write_png(p, w, h, &film.mean(), &display)?;
    }
    eprintln!(
        "veach: merged {} parts of {}: {}x{} {} spp ({:.2} s of rendering) in {:.2} s, {} non-finite samples discarded{}",
        parts.len(),
        info.scene,
        film.width,
        film.height,
        film.spp,
        info.render_time,
        start.elapsed().as_secs_f64(),
        film.nonfinite(),
        out_of_range_note(film.out_of_range())
    );
    Ok(())
}

fn info(scene: PathBuf, sky: Option<Vec3>) -> Result<()> {
    let options = LoadOptions {
        sky,
        triangle_sampling: TriangleSampling::SolidAngle,
        default_aspect: 4.0 / 3.0,
        environment: None,
    };
    let start = Instant::now();
    let (loaded, lighting) = veach::load_lit(&scene, &options)?;
    let load_time = start.elapsed();
    say!("{}", describe(&loaded, lighting)?);
    let start = Instant::now();
    let bvh = veach::accel::Bvh::build(&loaded.triangles);
    let build_time = start.elapsed();
    drop(bvh);
    say!("load time: {:.3} s", load_time.as_secs_f64());
    say!("bvh build time: {:.3} s", build_time.as_secs_f64());
    Ok(())
}

fn compare(a: PathBuf, b: PathBuf, json: bool, region: Option<[usize; 4]>) -> Result<()> {
    let mut ia = image_io::read_exr(&a)?;
    let mut ib = image_io::read_exr(&b)?;
    if let Some(r) = region {
        ia = crop(&ia, r, &a)?;
        ib = crop(&ib, r, &b)?;
    }
    let c = image_io::compare(&ia, &ib)
        .with_context(|| format!("{} vs {}", a.display(), b.display()))?;
    // Seven significant digits (f32 images: more would be noise), in scientific notation.
    if json {
        say!(
            "{{\"mse\": {:.6e}, \"rel_mse\": {:.6e}, \"mean_abs_rel\": {:.6e}, \"max_abs_diff\": {:.6e}}}",
            c.mse,
            c.rel_mse,
            c.mean_abs_rel,
            c.max_abs_diff
        );
    } else {
        say!(
            "mse: {:.6e}\nrel_mse: {:.6e}\nmean_abs_rel: {:.6e}\nmax_abs_diff: {:.6e}",
            c.mse,
            c.rel_mse,
            c.mean_abs_rel,
            c.max_abs_diff
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(*args),
        Command::Info { scene, sky } => info(scene, sky),
        Command::Merge {
            parts,
            output,
            png,
            tonemap,
            exposure,
        } => merge(parts, output, png, Display { tonemap, exposure }),
        Command::Compare { a, b, json, region } => compare(a, b, json, region),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("veach: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
