//! The `veach` command line: `render`, `merge`, `info`, `compare`.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use veach::TracedScene;
use veach::image_io;
use veach_integrator::{
    FilmLayers, Part, PinholeCamera, RenderSettings, RussianRoulette, Strategy, WeightKind,
    render_strategy, replay_strategy,
};
use veach_sampling::SamplerKind;
use veach_scene::{EnvironmentOptions, LoadOptions, TriangleSampling};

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
    Render(RenderArgs),
    /// Print what a scene holds, and its load and BVH build times.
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
        /// sRGB 8-bit PNG output too (tone map: 2^exposure, clamp, sRGB).
        #[arg(long)]
        png: Option<PathBuf>,
        /// Exposure (stops) for the PNG.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        exposure: f32,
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
    },
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file.
    scene: PathBuf,
    /// Linear float EXR output.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// sRGB 8-bit PNG output (tone map: 2^exposure, clamp, sRGB).
    #[arg(long)]
    png: Option<PathBuf>,
    /// Exposure (stops) for the PNG.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    exposure: f32,
    /// Samples per pixel.
    #[arg(long, default_value_t = 64)]
    spp: u32,
    /// Stop after the first whole pass past this many seconds.
    #[arg(long)]
    time: Option<f64>,
    /// Render only part K of N (0 ≤ K < N): for every pixel the samples K·spp/N ..
    /// (K+1)·spp/N, written as a partial EXR for `veach merge`. Not with --time (a time budget
    /// leaves the sample range unknown) nor --png (merge writes the PNG).
    #[arg(long, value_name = "K/N", value_parser = parse_part, conflicts_with_all = ["time", "png"])]
    part: Option<Part>,
    /// Light samples per shading point (n_L); 0 is pure BSDF sampling.
    #[arg(long, default_value_t = 1)]
    light_samples: u32,
    /// BSDF samples per shading point (n_B); 0 is pure light sampling.
    #[arg(long, default_value_t = 1)]
    bsdf_samples: u32,
    /// MIS weight: balance, power, power:BETA, max, cutoff, cutoff:ALPHA, mean.
    #[arg(long, default_value = "balance")]
    mis: WeightKind,
    /// One-sample MIS: choose light sampling with probability n_L/(n_L+n_B) per sample.
    #[arg(long)]
    one_sample: bool,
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
    /// Image width.
    #[arg(long, default_value_t = 320)]
    width: u32,
    /// Image height (default: from the camera's aspect, else 240).
    #[arg(long)]
    height: Option<u32>,
    /// Which of the scene's cameras.
    #[arg(long, default_value_t = 0)]
    camera: usize,
    /// Seed of the random streams.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where the sample points come from: sobol (Owen-scrambled Sobol, Burley 2020) or
    /// independent (PCG32).
    #[arg(long, default_value = "sobol")]
    sampler: SamplerKind,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Extra EXR layers: techniques (weighted and unweighted per technique, and emission),
    /// emission, albedo, normal (first hit, for denoisers), variance (of the mean), all.
    #[arg(long, value_delimiter = ',')]
    aov: Vec<Aov>,
    /// Add a constant sky of this radiance (e.g. 1 or 0.5,0.6,0.8).
    #[arg(long, value_parser = parse_rgb)]
    sky: Option<Vec3>,
    /// An equirectangular (2:1) .hdr or .exr environment map lighting the scene from infinity
    /// (image centre along +X, top row up; see `veach_lights::EnvironmentMap`).
    #[arg(long)]
    env: Option<PathBuf>,
    /// Rotation of the environment map about +Y, in degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    env_rotation: f32,
    /// Scale of the environment map's radiance.
    #[arg(long, default_value_t = 1.0)]
    env_intensity: f32,
    /// How emissive triangles are sampled: solid-angle (spherical triangles) or area.
    #[arg(long, default_value = "solid-angle")]
    triangle_sampling: TriangleSamplingArg,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    /// Replay one pixel sample X,Y,SAMPLE exactly as the render computes it (same random
    /// stream), print what it computed, and write no image (like pbrt-v4's --debugstart).
    #[arg(long, value_parser = parse_sample)]
    debug_sample: Option<(u32, u32, u32)>,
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

fn parse_depth(s: &str) -> Result<MaxDepth, String> {
    match s {
        "unbounded" | "inf" | "infinite" => Ok(MaxDepth(None)),
        _ => match s.parse::<u32>() {
            Ok(d) if d >= 1 => Ok(MaxDepth(Some(d))),
            _ => Err(format!("'{s}': expected a depth >= 1 or 'unbounded'")),
        },
    }
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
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

fn load(
    scene: &Path,
    sky: Option<Vec3>,
    environment: Option<EnvironmentOptions>,
    sampling: TriangleSampling,
    aspect: f32,
) -> Result<(TracedScene, Duration)> {
    if !scene.exists() {
        bail!("{}: no such file", scene.display());
    }
    let options = LoadOptions {
        sky,
        triangle_sampling: sampling,
        default_aspect: aspect,
        environment,
    };
    let start = Instant::now();
    let loaded = veach_scene::load(scene, &options)?;
    let load_time = start.elapsed();
    for w in &loaded.stats.warnings {
        eprintln!("veach: warning: {w}");
    }
    let traced = TracedScene::new(loaded).with_context(|| format!("{}", scene.display()))?;
    Ok((traced, load_time))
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
            .num_threads(t.max(1))
            .build_global()
            .context("cannot set the thread count")?;
    }
    let sampling = match args.triangle_sampling {
        TriangleSamplingArg::SolidAngle => TriangleSampling::SolidAngle,
        TriangleSamplingArg::Area => TriangleSampling::Area,
    };
    let default_aspect = args.width as f32 / args.height.unwrap_or(240) as f32;
    let (traced, load_time) = load(
        &args.scene,
        args.sky,
        args.env.as_ref().map(|file| EnvironmentOptions {
            file: file.clone(),
            rotation_degrees: args.env_rotation,
            intensity: args.env_intensity,
        }),
        sampling,
        default_aspect,
    )?;
    let cameras = &traced.scene.cameras;
    let Some(cam) = cameras.get(args.camera) else {
        bail!(
            "{}: camera {} does not exist (the scene has {})",
            args.scene.display(),
            args.camera,
            cameras.len()
        );
    };
    let width = args.width.max(1);
    let height = args.height.unwrap_or_else(|| match cam.aspect {
        Some(a) => ((width as f32 / a).round() as u32).max(1),
        None => 240,
    });
    let camera =
        PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov).with_context(|| {
            format!(
                "{}: camera {} is degenerate",
                args.scene.display(),
                args.camera
            )
        })?;
    if args.light_samples == 0 && args.bsdf_samples == 0 {
        bail!("--light-samples and --bsdf-samples cannot both be 0");
    }
    let strategy = if args.integrator == IntegratorArg::Path {
        if args.one_sample {
            bail!(
                "--one-sample is a direct-lighting estimator; it cannot be combined with --integrator path"
            );
        }
        Strategy::Path {
            weight: args.mis,
            light_samples: args.light_samples,
            bsdf_samples: args.bsdf_samples,
            max_depth: args.max_depth.0,
            roulette: RussianRoulette {
                start_depth: args.rr_depth,
                ..RussianRoulette::default()
            },
        }
    } else if args.one_sample {
        let c = args.light_samples as f32 / (args.light_samples + args.bsdf_samples) as f32;
        Strategy::OneSample {
            weight: args.mis,
            light_probability: c,
        }
    } else {
        Strategy::Multi {
            weight: args.mis,
            light_samples: args.light_samples,
            bsdf_samples: args.bsdf_samples,
        }
    };
    if let Some((x, y, sample)) = args.debug_sample {
        if x >= width || y >= height {
            bail!("--debug-sample {x},{y}: outside the {width}x{height} image");
        }
        let settings = RenderSettings {
            width,
            height,
            spp: 1,
            time_limit: None,
            seed: args.seed,
            pass_spp: 1,
            sampler: args.sampler,
            ..Default::default()
        };
        let r = replay_strategy(&traced, &camera, strategy, &settings, (x, y, sample));
        println!(
            "pixel ({x}, {y}) sample {sample}, seed {}, sampler {}, strategy {strategy:?}",
            args.seed, args.sampler
        );
        println!("camera ray: origin {} dir {}", r.origin, r.dir);
        match &r.hit {
            Some(h) => println!(
                "hit: t {} p {} ng {} primitive {} uv {} light {:?}",
                h.t, h.p, h.ng, h.primitive, h.uv, h.light
            ),
            None => println!("hit: none"),
        }
        println!("emitted: {}", r.emitted);
        println!("direct: {}", r.direct.radiance);
        println!(
            "  light technique: weighted {} unweighted {}",
            r.direct.weighted.light, r.direct.unweighted.light
        );
        println!(
            "  bsdf technique:  weighted {} unweighted {}",
            r.direct.weighted.bsdf, r.direct.unweighted.bsdf
        );
        let total = r.emitted + r.direct.radiance;
        println!(
            "sample value: {total}{}",
            if total.is_finite() {
                ""
            } else {
                "  <- NON-FINITE"
            }
        );
        return Ok(());
    }
    let outputs: Vec<PathBuf> = args.output.iter().chain(args.png.iter()).cloned().collect();
    let exr_path = match (&args.output, &args.png) {
        (None, None) => Some(PathBuf::from(format!(
            "{}{}.exr",
            args.scene
                .file_stem()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default(),
            args.part
                .map(|p| format!(".part{}of{}", p.index, p.count))
                .unwrap_or_default()
        ))),
        (o, _) => o.clone(),
    };
    for p in outputs.iter().chain(exr_path.iter()) {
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
        spp: if args.time.is_some() && args.spp == 64 {
            u32::MAX
        } else {
            args.spp.max(1)
        },
        time_limit: args.time.map(Duration::from_secs_f64),
        seed: args.seed,
        pass_spp: 1,
        sampler: args.sampler,
        part: args.part.unwrap_or(Part::WHOLE),
        layers: film_layers(&args.aov),
    };
    let scene_bytes = std::fs::read(&args.scene)
        .with_context(|| format!("{}: cannot read", args.scene.display()))?;
    let mut info = image_io::RenderInfo {
        scene_hash: image_io::file_hash(&scene_bytes),
        sampler: args.sampler.to_string(),
        settings: format!(
            "camera {} {camera:?}; sky {:?}; triangle sampling {}",
            args.camera,
            args.sky,
            match sampling {
                TriangleSampling::SolidAngle => "solid-angle",
                TriangleSampling::Area => "area",
            }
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
    let film = render_strategy(&traced, &camera, strategy, &settings, Some(&CANCEL), &|p| {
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
        if let Some(p) = &exr_path {
            veach::partial::write_partial(p, &film, &info, part)?;
        }
    } else {
        info.spp = film.spp;
        if let Some(p) = &exr_path {
            image_io::write_film_exr(p, &film, &info)?;
        }
        if let Some(p) = &args.png {
            image_io::write_png(p, w, h, &film.mean(), args.exposure)?;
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
        load_time.as_secs_f64(),
        traced.build_time.as_secs_f64(),
        samples / seconds / 1e6,
        samples * rays_per_sample / seconds / 1e6,
        film.nonfinite(),
        out_of_range_note(film.out_of_range())
    );
    Ok(())
}

/// The summary's note on samples beyond the film's fixed-point range (none, normally).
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

fn merge(parts: Vec<PathBuf>, output: PathBuf, png: Option<PathBuf>, exposure: f32) -> Result<()> {
    let start = Instant::now();
    let (film, info) = veach::partial::merge_partials(&parts)?;
    image_io::write_film_exr(&output, &film, &info)?;
    if let Some(p) = &png {
        let (w, h) = (film.width as usize, film.height as usize);
        image_io::write_png(p, w, h, &film.mean(), exposure)?;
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
    let (traced, load_time) = load(&scene, sky, None, TriangleSampling::SolidAngle, 4.0 / 3.0)?;
    println!("{}", traced.scene.summary());
    println!("load time: {:.3} s", load_time.as_secs_f64());
    println!("bvh build time: {:.3} s", traced.build_time.as_secs_f64());
    Ok(())
}

fn compare(a: PathBuf, b: PathBuf, json: bool) -> Result<()> {
    let ia = image_io::read_exr(&a)?;
    let ib = image_io::read_exr(&b)?;
    let c = image_io::compare(&ia, &ib)
        .with_context(|| format!("{} vs {}", a.display(), b.display()))?;
    if json {
        println!(
            "{{\"mse\": {:e}, \"rel_mse\": {:e}, \"mean_abs_rel\": {:e}, \"max_abs_diff\": {:e}}}",
            c.mse, c.rel_mse, c.mean_abs_rel, c.max_abs_diff
        );
    } else {
        println!(
            "mse: {:e}\nrel_mse: {:e}\nmean_abs_rel: {:e}\nmax_abs_diff: {:e}",
            c.mse, c.rel_mse, c.mean_abs_rel, c.max_abs_diff
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
        Command::Info { scene, sky } => info(scene, sky),
        Command::Merge {
            parts,
            output,
            png,
            exposure,
        } => merge(parts, output, png, exposure),
        Command::Compare { a, b, json } => compare(a, b, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("veach: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
