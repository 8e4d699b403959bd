//! # The lecture's MIS figure
//!
//! Reproduces the figure of Veach & Guibas 1995 ("Optimally Combining Sampling Techniques for
//! Monte Carlo Rendering", SIGGRAPH 95, fig. 2; Veach's thesis, fig. 9.2) as the MIS lecture
//! shows it (`shared/lecture-mis.txt`: "BRDF IS 600 samples", "light IS 600 samples",
//! "MIS 300 + 300 samples"): four glossy Ward plates of decreasing roughness lit by four
//! spherical lights of equal power and very different sizes (`assets/veach-mis/scene.toml`).
//!
//! Five panels, 320 pixels wide, the height from the camera's aspect:
//!
//! 1. **BRDF IS**: BSDF sampling only, 600 samples per pixel (n_L = 0, n_B = 1). Good on the
//!    sharp plates and the large light, noisy where a rough plate reflects a small light.
//! 2. **Light IS**: light sampling only, 600 samples per pixel (n_L = 1, n_B = 0). Good on
//!    the rough plates and the small lights, noisy where a sharp plate reflects a large light.
//! 3. **MIS**: the balance heuristic, 300 samples per pixel with one sample of each technique
//!    (n_L = n_B = 1), i.e. "300 + 300": as good as the better technique everywhere.
//! 4. **w1 × BRDF sampling** and 5. **w2 × light sampling**: the two weighted technique
//!    images of the MIS render, which sum to its direct lighting (panel 3 less what the camera
//!    sees directly): each technique keeps the part of the integrand that it samples well.
//!
//! Every render is timed; the program prints `name: seconds, M samples/s`, counting as the
//! figure does the direct-lighting samples (light plus BSDF samples per pixel, 600 in every
//! panel at full scale). The panels, each under a black strip that names it and gives its
//! render time in a small built-in 5×7 bitmap font, are composed 3 over 2 into one PNG
//! (`docs/lecture-figure.png`), and each panel is written as a linear EXR to
//! `target/lecture-figure/NAME.exr` for relMSE comparisons (`veach compare`).
//!
//! ```text
//! cargo run --release --example lecture_figure [-- --spp-scale F --out PATH --exposure EV]
//! ```
//!
//! `--spp-scale 0.1` scales every sample count (at least 1 spp) for a quick look.

use glam::Vec3;
use std::error::Error;
use std::path::{Path, PathBuf};
use std::time::Instant;
use veach::TracedScene;
use veach::image_io::{RenderInfo, tonemap, write_exr};
use veach::integrator::{
    Balance, DirectLighting, Film, FilmLayers, PinholeCamera, RenderSettings, Strategy, Technique,
    WeightKind, render,
};
use veach::sampling::SamplerKind;
use veach::scene::{LoadOptions, load};

type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// Panel width in pixels.
const WIDTH: u32 = 320;
/// Samples per pixel of the single-technique panels (the figure's 600).
const SINGLE_SPP: u32 = 600;
/// Samples per pixel of the MIS panel (the figure's 300 + 300).
const MIS_SPP: u32 = 300;
/// Pixels between panels and around the figure.
const GAP: usize = 8;
/// Grey of the gaps between panels.
const GAP_GREY: u8 = 48;

/// Command-line options.
struct Options {
    spp_scale: f64,
    out: PathBuf,
    exposure: f32,
}

fn usage() -> &'static str {
    "usage: lecture_figure [--spp-scale F] [--out PATH.png] [--exposure EV]\n\
     Renders Veach & Guibas 1995's MIS figure to docs/lecture-figure.png and the panels to\n\
     target/lecture-figure/*.exr (both under the veach package folder)."
}

fn parse_options() -> Result<Option<Options>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut options = Options {
        spp_scale: 1.0,
        out: root.join("docs").join("lecture-figure.png"),
        exposure: 0.0,
    };
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .ok_or_else(|| format!("{name} needs a value\n{}", usage()))
        };
        match arg.as_str() {
            "--spp-scale" => {
                let v = value("--spp-scale")?;
                options.spp_scale = v.parse().map_err(|e| format!("--spp-scale '{v}': {e}"))?;
                if !(options.spp_scale > 0.0 && options.spp_scale.is_finite()) {
                    return Err(format!("--spp-scale '{v}' must be positive").into());
                }
            }
            "--out" => options.out = PathBuf::from(value("--out")?),
            "--exposure" => {
                let v = value("--exposure")?;
                options.exposure = v.parse().map_err(|e| format!("--exposure '{v}': {e}"))?;
            }
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(None);
            }
            other => return Err(format!("unknown argument '{other}'\n{}", usage()).into()),
        }
    }
    Ok(Some(options))
}

/// One panel of the figure: a linear image and the two lines of its label.
struct Panel {
    /// File stem of its EXR.
    file: &'static str,
    title: String,
    subtitle: String,
    pixels: Vec<Vec3>,
    spp: u32,
}

/// A timed render.
struct Timed {
    film: Film,
    seconds: f64,
}

/// Renders with n_L light and n_B BSDF samples per pixel sample, balance-heuristic weights,
/// and prints the time and the rate of direct-lighting samples.
fn timed_render(
    name: &str,
    scene: &TracedScene,
    camera: &PinholeCamera,
    settings: &RenderSettings,
    light_samples: u32,
    bsdf_samples: u32,
) -> Timed {
    let estimator = DirectLighting {
        weight: Balance,
        light_samples,
        bsdf_samples,
    };
    let start = Instant::now();
    let film = render(scene, camera, &estimator, settings, None, &|_| {});
    let seconds = start.elapsed().as_secs_f64();
    let samples = film.spp as f64
        * (film.width as f64 * film.height as f64)
        * (light_samples + bsdf_samples) as f64;
    println!(
        "{name}: {seconds:.2} s, {:.2} M samples/s",
        samples / seconds.max(1e-9) / 1e6
    );
    if film.nonfinite() > 0 {
        eprintln!(
            "{name}: warning: {} non-finite samples discarded",
            film.nonfinite()
        );
    }
    Timed { film, seconds }
}

fn scaled(spp: u32, scale: f64) -> u32 {
    ((spp as f64 * scale).round() as u32).max(1)
}

fn main() -> Result<()> {
    let Some(options) = parse_options()? else {
        return Ok(());
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene_path = root.join("assets").join("veach-mis").join("scene.toml");
    let scene = load(&scene_path, &LoadOptions::default())
        .map_err(|e| format!("{}: {e}", scene_path.display()))?;
    for w in &scene.stats.warnings {
        eprintln!("warning: {w}");
    }
    let cam = scene
        .cameras
        .first()
        .ok_or_else(|| format!("{}: the scene has no camera", scene_path.display()))?
        .clone();
    let height = match cam.aspect {
        Some(a) if a > 0.0 => ((WIDTH as f32 / a).round() as u32).max(1),
        _ => WIDTH * 3 / 4,
    };
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov)
        .ok_or_else(|| format!("{}: the camera is degenerate", scene_path.display()))?;
    let scene = TracedScene::new(scene).map_err(|e| format!("{}: {e}", scene_path.display()))?;

    let settings = |spp: u32| RenderSettings {
        sampler: SamplerKind::Independent,
        width: WIDTH,
        height,
        spp,
        time_limit: None,
        seed: 0,
        pass_spp: 1,
        // the MIS panels show the technique layers
        layers: FilmLayers {
            techniques: true,
            ..FilmLayers::IMAGE
        },
        ..Default::default()
    };
    let single_spp = scaled(SINGLE_SPP, options.spp_scale);
    let mis_spp = scaled(MIS_SPP, options.spp_scale);
    println!(
        "veach-mis: {WIDTH}x{height}, {single_spp} spp single-technique, {mis_spp}+{mis_spp} MIS"
    );

    let rate = |t: &Timed, samples_per_pixel: u32| {
        let samples = t.film.spp as f64 * (WIDTH * height) as f64 * samples_per_pixel as f64;
        format!(
            "{:.2} S, {:.2} M SAMPLES/S",
            t.seconds,
            samples / t.seconds.max(1e-9) / 1e6
        )
    };
    let bsdf = timed_render("BRDF IS", &scene, &camera, &settings(single_spp), 0, 1);
    let light = timed_render("light IS", &scene, &camera, &settings(single_spp), 1, 0);
    let mis = timed_render("MIS balance", &scene, &camera, &settings(mis_spp), 1, 1);
    let panels = vec![
        Panel {
            file: "bsdf_is",
            title: format!("BRDF IS: {} SAMPLES", bsdf.film.spp),
            subtitle: rate(&bsdf, 1),
            pixels: bsdf.film.mean(),
            spp: bsdf.film.spp,
        },
        Panel {
            file: "light_is",
            title: format!("LIGHT IS: {} SAMPLES", light.film.spp),
            subtitle: rate(&light, 1),
            pixels: light.film.mean(),
            spp: light.film.spp,
        },
        Panel {
            file: "mis",
            title: format!("MIS: {0} + {0} SAMPLES", mis.film.spp),
            subtitle: rate(&mis, 2),
            pixels: mis.film.mean(),
            spp: mis.film.spp,
        },
        Panel {
            file: "mis_w1_bsdf",
            title: "W1 × BRDF SAMPLING".into(),
            subtitle: format!("PART OF MIS, {:.2} S", mis.seconds),
            pixels: mis.film.technique(Technique::Bsdf, true),
            spp: mis.film.spp,
        },
        Panel {
            file: "mis_w2_light",
            title: "W2 × LIGHT SAMPLING".into(),
            subtitle: format!("PART OF MIS, {:.2} S", mis.seconds),
            pixels: mis.film.technique(Technique::Light, true),
            spp: mis.film.spp,
        },
    ];

    let exr_dir = root.join("target").join("lecture-figure");
    std::fs::create_dir_all(&exr_dir).map_err(|e| format!("{}: {e}", exr_dir.display()))?;
    for p in &panels {
        let path = exr_dir.join(format!("{}.exr", p.file));
        let (light_samples, bsdf_samples) = match p.file {
            "bsdf_is" => (0, 1),
            "light_is" => (1, 0),
            _ => (1, 1),
        };
        let strategy = Strategy::Multi {
            weight: WeightKind::Balance,
            light_samples,
            bsdf_samples,
        };
        let scene_name = format!("{} ({})", scene_path.display(), p.file);
        let info = RenderInfo::new(scene_name, p.spp, 0, strategy);
        write_exr(
            &path,
            WIDTH as usize,
            height as usize,
            &p.pixels,
            None,
            &[],
            &info,
        )?;
    }

    let figure = compose(&panels, WIDTH as usize, height as usize, options.exposure);
    if let Some(dir) = options.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    image::save_buffer_with_format(
        &options.out,
        &figure.rgb,
        figure.width as u32,
        figure.height as u32,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| format!("{}: {e}", options.out.display()))?;
    println!(
        "wrote {} and {}/*.exr",
        options.out.display(),
        exr_dir.display()
    );
    Ok(())
}

// --- composition ------------------------------------------------------------------------------

/// An 8-bit sRGB canvas, row-major, row 0 at the top.
struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(width: usize, height: usize, grey: u8) -> Self {
        Canvas {
            width,
            height,
            rgb: vec![grey; width * height * 3],
        }
    }

    /// Sets pixel (x, y); pixels outside the canvas are ignored.
    fn put(&mut self, x: usize, y: usize, c: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = 3 * (y * self.width + x);
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn fill(&mut self, x0: usize, y0: usize, w: usize, h: usize, c: [u8; 3]) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.put(x, y, c);
            }
        }
    }

    /// Draws `text` with its top-left corner at (x0, y0), each font pixel `scale`² pixels.
    fn text(&mut self, x0: usize, y0: usize, text: &str, scale: usize, c: [u8; 3]) {
        for (k, ch) in text.chars().enumerate() {
            let rows = glyph(ch);
            let gx = x0 + k * ADVANCE * scale;
            for (j, row) in rows.iter().enumerate() {
                for i in 0..GLYPH_W {
                    if row >> (GLYPH_W - 1 - i) & 1 == 1 {
                        self.fill(gx + i * scale, y0 + j * scale, scale, scale, c);
                    }
                }
            }
        }
    }
}

/// Height of a panel's label strip: two lines of scale-2 text with padding.
const STRIP: usize = 4 + 2 * GLYPH_H + 4 + 2 * GLYPH_H + 4;

/// The largest text scale (at most 2) at which `text` fits in `width` pixels less padding.
fn fit_scale(text: &str, width: usize) -> usize {
    let units = (text.chars().count() * ADVANCE).saturating_sub(1);
    if 2 * units + 8 <= width { 2 } else { 1 }
}

/// Lays the panels out three over two (the second row centred), each under its label strip.
fn compose(panels: &[Panel], w: usize, h: usize, exposure: f32) -> Canvas {
    let cell_h = STRIP + h;
    let width = 3 * w + 4 * GAP;
    let rows = panels.len().div_ceil(3);
    let height = rows * cell_h + (rows + 1) * GAP;
    let mut canvas = Canvas::new(width, height, GAP_GREY);
    for (n, panel) in panels.iter().enumerate() {
        let (row, col) = (n / 3, n % 3);
        let in_row = (panels.len() - 3 * row).min(3);
        let row_x = (width - (in_row * w + (in_row - 1) * GAP)) / 2;
        let x0 = row_x + col * (w + GAP);
        let y0 = GAP + row * (cell_h + GAP);
        canvas.fill(x0, y0, w, STRIP, [0, 0, 0]);
        let lines = [(&panel.title, 4), (&panel.subtitle, 4 + 2 * GLYPH_H + 4)];
        for (line, dy) in lines {
            let scale = fit_scale(line, w);
            let dy = dy + (2 - scale) * GLYPH_H / 2;
            canvas.text(x0 + 4, y0 + dy, line, scale, [255, 255, 255]);
        }
        for y in 0..h {
            for x in 0..w {
                let c = tonemap(panel.pixels[y * w + x], exposure);
                canvas.put(x0 + x, y0 + STRIP + y, c);
            }
        }
    }
    canvas
}

// --- a 5×7 bitmap font ------------------------------------------------------------------------

/// Glyph width in font pixels.
const GLYPH_W: usize = 5;
/// Glyph height in font pixels.
const GLYPH_H: usize = 7;
/// Horizontal advance: the glyph and one column of spacing.
const ADVANCE: usize = GLYPH_W + 1;

/// The 5×7 glyph of `c`, one byte per row from the top, bit 4 the leftmost column. Covers
/// A–Z (lower case drawn as upper case), 0–9 and ` .,:+-=()/×%`; anything else is a box.
fn glyph(c: char) -> [u8; GLYPH_H] {
    match c.to_ascii_uppercase() {
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        ' ' => [0x00; GLYPH_H],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '×' => [0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x00],
        _ => [0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F],
    }
}
