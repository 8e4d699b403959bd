//! The light-selection and optimal-MIS axis of the variance benchmark (issue 13, deliverable 4):
//! power against BVH light selection on the tessellated lecture scene and the parking lot, and
//! balance against optimal MIS on the lecture scene, per region and image-wide, at equal spp and
//! at equal time.
//!
//! ```text
//! cargo bench --bench variance -- --lights [--quick] [--rows=parking-lot,veach-mis-tess,...]
//! ```
//!
//! Rows: `parking-lot`, `parking-lot 256 spp`, `veach-mis-tess`, `veach-mis-tess 256 spp`,
//! `veach-mis`, `veach-mis 1+1`, `veach-mis-tess 1+1`, `parking-lot 1+1`, `veach-mis optimal`,
//! `veach-mis-tess optimal`, `parking-lot optimal` (`--rows=` takes a comma-separated list of
//! them). The light-only rows took ~12 min on 2 loaded cores, about 4 of them the six
//! references (cached afterwards); `--quick` renders smaller images against 256-spp references.
//!
//! ## What is measured
//!
//! Every row is a scene and its *arms*, which differ in one thing only:
//!
//! * `veach-mis-tess`, `parking-lot`, `veach-mis` light-only: light selection `power` against
//!   `bvh` and `bvh-bsdf` (`--light-sampler`), one light sample and no BSDF sample per shading
//!   point (`--bsdf-samples 0 --light-samples 1`), Sobol sampler, 16 spp — and
//!   `veach-mis-tess` again at 256 spp: light-only sampling of its near-mirror plates is
//!   heavy-tailed (power selection's relMSE of one render *grows* from 256 to 1024 spp, seed 5:
//!   0.22 → 0.30), so that 16-spp renders mostly miss the rare huge samples and their median
//!   flatters the estimator with the heavier tail;
//! * `veach-mis 1+1`, `veach-mis-tess 1+1`, `parking-lot 1+1`: the same three selections under
//!   the estimator that renders by default, MIS balance 1 + 1, Sobol, 64 spp (which chose the
//!   default, `bvh`);
//! * `veach-mis`, `veach-mis-tess` and `parking-lot` optimal: MIS balance 1 + 1 against optimal MIS
//!   1 + 1 with a control variate per light group and α cross-fitted over folds of the pixel's
//!   samples (`--mis optimal`), both with the independent sampler (which optimal MIS always
//!   uses) and BVH selection.
//!
//! For every seed `1 ..= seeds` each arm renders one image at `spp` (arms interleaved within a
//! seed, so load drifts hit both alike), and its relMSE (the formula of
//! [`veach::image_io::compare`]) is taken against a converged reference: MIS balance 1 + 1, BVH
//! selection, Sobol, `ref_spp`, seed [`REF_SEEDS`]`[0]` (no test seed). A second reference of
//! seed [`REF_SEEDS`]`[1]` measures the first one's own error, `relMSE(ref₁, ref₀) / 2`, which is
//! reported (never subtracted). The references are cached in `target/veach-bench/`.
//!
//! **Regions** come from the pixels' footprints ([`regions::classify`], 4 × 4 camera rays per
//! pixel): `emitter` holds every pixel within one pixel of an emitter that one of 16 × 16 camera
//! rays through it hits (the parking lot's far lamps are a tenth of a pixel) — their error
//! is the anti-aliasing noise of a light's silhouette, the same under every light selection
//! (the camera ray's jitter, not the light sample, decides it) — then one region per material
//! whose footprint covers the whole pixel, and `mixed` for the rest. `metric` is every pixel but
//! the emitter region (the metric of the strategy tables), `image` every pixel.
//!
//! Reported per row, region and arm: median and mean over the seeds of relMSE; the ratio of
//! each arm to the first of the medians and of the means (equal spp); and the ratio at equal
//! time, `(relMSE · t) / (relMSE₀ · t₀)` of the medians, with t the median CPU time of a render
//! (all threads, `clock_gettime(CLOCK_PROCESS_CPUTIME_ID)`): for an unbiased estimator relMSE ∝
//! 1/time, so this is the ratio the two arms would reach in the same time. Outputs
//! `lights.csv` and `lights-table.md`.

use crate::{Cache, Fnv, Loaded, Result, load_average, median, regions, rel_mse_masked, root};
use std::path::Path;
use veach::TracedScene;
use veach::image_io::{RenderInfo, RgbImage, read_exr, write_exr};
use veach::integrator::{Film, PinholeCamera, Strategy, WeightKind};
use veach::lights::LightSelection;
use veach::sampling::SamplerKind;
use veach::scene::{LoadOptions, TriangleSampling, load};

/// Seeds of the two references of a row (the test renders use 1 ..= seeds).
pub const REF_SEEDS: [u64; 2] = [0x11_6475_0000_0000, 0x11_6475_0000_0001];

/// One arm of a row: a light selection, a strategy and a sampler.
#[derive(Clone, Copy, Debug)]
pub struct Arm {
    /// Name in the tables.
    pub name: &'static str,
    /// The light selection.
    pub selection: LightSelection,
    /// The estimator.
    pub strategy: Strategy,
    /// The sampler.
    pub sampler: SamplerKind,
}

/// One row: a scene, a size, its arms (the first is the baseline).
#[derive(Clone, Debug)]
pub struct Row {
    /// Short name used in files, tables and `--rows=`.
    pub id: &'static str,
    /// The scene file, relative to the package root.
    pub path: &'static str,
    /// Resolution.
    pub size: (u32, u32),
    /// spp of every measured render.
    pub spp: u32,
    /// spp of the references.
    pub ref_spp: u32,
    /// The baseline and the candidates.
    pub arms: Vec<Arm>,
}

const LIGHT_ONLY: Strategy = Strategy::Multi {
    weight: WeightKind::Balance,
    light_samples: 1,
    bsdf_samples: 0,
};

const BALANCE_1_1: Strategy = Strategy::Multi {
    weight: WeightKind::Balance,
    light_samples: 1,
    bsdf_samples: 1,
};

/// Power, `bvh` and `bvh-bsdf` selection, light-only (one light sample, no BSDF sample).
fn selection_arms() -> Vec<Arm> {
    selection_arms_with(LIGHT_ONLY)
}

/// Power, `bvh` and `bvh-bsdf` selection under `strategy`, Sobol sampler.
fn selection_arms_with(strategy: Strategy) -> Vec<Arm> {
    let arm = |name, selection| Arm {
        name,
        selection,
        strategy,
        sampler: SamplerKind::Sobol,
    };
    vec![
        arm("power", LightSelection::Power),
        arm("bvh", LightSelection::Bvh),
        arm("bvh-bsdf", LightSelection::BvhBsdf),
    ]
}

/// Balance 1 + 1 against optimal MIS 1 + 1, both with BVH selection and the independent
/// sampler (which optimal MIS always uses).
fn optimal_arms() -> Vec<Arm> {
    vec![
        Arm {
            name: "balance",
            selection: LightSelection::Bvh,
            strategy: BALANCE_1_1,
            sampler: SamplerKind::Independent,
        },
        Arm {
            name: "optimal",
            selection: LightSelection::Bvh,
            strategy: Strategy::Optimal {
                light_samples: 1,
                bsdf_samples: 1,
            },
            sampler: SamplerKind::Independent,
        },
    ]
}

/// The rows and seed count of a run.
pub fn rows(quick: bool) -> (Vec<Row>, u32) {
    let (tess, lot, mis, ref_spp) = if quick {
        ((96, 54), (75, 50), (96, 54), 256)
    } else {
        ((192, 108), (150, 100), (160, 90), 1024)
    };
    let seeds = 8;
    let rows = vec![
        Row {
            id: "parking-lot",
            path: "assets/parking-lot/scene.toml",
            size: lot,
            spp: 16,
            ref_spp,
            arms: selection_arms(),
        },
        Row {
            id: "parking-lot 256 spp",
            path: "assets/parking-lot/scene.toml",
            size: lot,
            spp: 256,
            ref_spp: ref_spp * 4,
            arms: selection_arms(),
        },
        Row {
            id: "veach-mis-tess",
            path: "assets/veach-mis-tess/scene.toml",
            size: tess,
            spp: 16,
            ref_spp,
            arms: selection_arms(),
        },
        Row {
            id: "veach-mis-tess 256 spp",
            path: "assets/veach-mis-tess/scene.toml",
            size: tess,
            spp: 256,
            ref_spp,
            arms: selection_arms(),
        },
        Row {
            id: "veach-mis",
            path: "assets/veach-mis/scene.toml",
            size: mis,
            spp: 16,
            ref_spp,
            arms: selection_arms(),
        },
        Row {
            id: "veach-mis 1+1",
            path: "assets/veach-mis/scene.toml",
            size: mis,
            spp: 64,
            ref_spp,
            arms: selection_arms_with(BALANCE_1_1),
        },
        Row {
            id: "veach-mis-tess 1+1",
            path: "assets/veach-mis-tess/scene.toml",
            size: tess,
            spp: 64,
            ref_spp,
            arms: selection_arms_with(BALANCE_1_1),
        },
        Row {
            id: "parking-lot 1+1",
            path: "assets/parking-lot/scene.toml",
            size: lot,
            spp: 64,
            ref_spp,
            arms: selection_arms_with(BALANCE_1_1),
        },
        Row {
            id: "veach-mis optimal",
            path: "assets/veach-mis/scene.toml",
            size: mis,
            spp: 64,
            ref_spp,
            arms: optimal_arms(),
        },
        Row {
            id: "parking-lot optimal",
            path: "assets/parking-lot/scene.toml",
            size: lot,
            spp: 64,
            ref_spp,
            arms: optimal_arms(),
        },
        Row {
            id: "veach-mis-tess optimal",
            path: "assets/veach-mis-tess/scene.toml",
            size: tess,
            spp: 64,
            ref_spp,
            arms: optimal_arms(),
        },
    ];
    (rows, seeds)
}

/// Loads `path` with light selection `selection` (first camera).
fn load_with(path: &Path, size: (u32, u32), selection: LightSelection) -> Result<Loaded> {
    let options = LoadOptions {
        sky: None,
        triangle_sampling: TriangleSampling::SolidAngle,
        default_aspect: size.0 as f32 / size.1 as f32,
        environment: None,
    };
    let name = path.display().to_string();
    let scene = load(path, &options).map_err(|e| format!("{e}"))?;
    let cam = scene
        .cameras
        .first()
        .ok_or_else(|| format!("{name}: no camera"))?;
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov)
        .ok_or_else(|| format!("{name}: degenerate camera"))?;
    let traced =
        TracedScene::with_light_selection(scene, selection).map_err(|e| format!("{name}: {e}"))?;
    Ok(Loaded { traced, camera })
}

/// One render and its CPU seconds ([`crate::timed_render_with`]).
fn render(
    scene: &Loaded,
    strategy: Strategy,
    size: (u32, u32),
    spp: u32,
    seed: u64,
    sampler: SamplerKind,
) -> (Film, f64) {
    let (film, cost) = crate::timed_render_with(scene, strategy, size, spp, seed, sampler);
    (film, cost.cpu)
}

fn image(size: (u32, u32), film: &Film) -> RgbImage {
    RgbImage {
        width: size.0 as usize,
        height: size.1 as usize,
        pixels: film.mean(),
    }
}

/// The reference of `row` at `seed` (balance 1 + 1, BVH, Sobol), cached.
fn reference(cache: &Cache, key: Fnv, scene: &Loaded, row: &Row, seed: u64) -> Result<RgbImage> {
    let hash = key
        // v3: rendered with emitter splats (16 per emitter in view), whose emitter pixels
        // converge far faster than v1's (camera rays only).
        .bytes(b"veach lights-axis reference v3")
        .bytes(&row.size.0.to_le_bytes())
        .bytes(&row.size.1.to_le_bytes())
        .bytes(&row.ref_spp.to_le_bytes())
        .bytes(&seed.to_le_bytes())
        .finish();
    let path = cache.dir.join(format!("ref-{hash:016x}.exr"));
    if !cache.fresh && path.exists() {
        if let Ok(img) = read_exr(&path) {
            if (img.width, img.height) == (row.size.0 as usize, row.size.1 as usize) {
                println!("  reference {} seed {seed:#x}: cached", row.id);
                return Ok(img);
            }
        }
    }
    let start = std::time::Instant::now();
    let (film, _) = render(
        scene,
        BALANCE_1_1,
        row.size,
        row.ref_spp,
        seed,
        SamplerKind::Sobol,
    );
    let wall = start.elapsed().as_secs_f64();
    cache.rendered.set(cache.rendered.get() + 1);
    cache.seconds.set(cache.seconds.get() + wall);
    let img = image(row.size, &film);
    let mut info = RenderInfo::new(row.id, film.spp, seed, BALANCE_1_1);
    info.render_time = wall;
    write_exr(&path, img.width, img.height, &img.pixels, None, &[], &info)?;
    println!(
        "  reference {} seed {seed:#x}: rendered {} spp in {wall:.1} s",
        row.id, row.ref_spp
    );
    Ok(img)
}

/// A named set of pixels.
#[derive(Clone, Debug)]
pub struct PixelRegion {
    /// Name in the tables.
    pub name: String,
    /// Row-major pixel indices.
    pub pixels: Vec<usize>,
}

/// Camera rays per pixel side of the emitter test: the parking lot's far lamps are a tenth of
/// a pixel, which the strategy tables' 4 × 4 footprint rays can miss in every pixel.
const EMITTER_RAYS: u32 = 16;

/// Per pixel: whether one of `EMITTER_RAYS`² stratified camera rays through it hits an emitter.
fn sees_emitter(scene: &Loaded, size: (u32, u32)) -> Vec<bool> {
    use veach::integrator::DirectScene;
    let origin = scene.camera.origin();
    let k = EMITTER_RAYS;
    let mut out = Vec::with_capacity((size.0 * size.1) as usize);
    for y in 0..size.1 {
        for x in 0..size.0 {
            out.push((0..k * k).any(|s| {
                let dir = scene.camera.direction(
                    x as f32 + ((s % k) as f32 + 0.5) / k as f32,
                    y as f32 + ((s / k) as f32 + 0.5) / k as f32,
                    size.0,
                    size.1,
                );
                scene
                    .traced
                    .intersect(origin, dir)
                    .is_some_and(|h| h.light.is_some())
            }));
        }
    }
    out
}

/// `image`, `metric`, `emitter`, one region per material, `mixed` (empty ones left out).
/// Emitter pixels: a footprint ray of the pixel or of one of its 8 neighbours
/// ([`regions::with_emitter_margin`]) hits an emitter, with `EMITTER_RAYS`² rays per pixel.
fn pixel_regions(scene: &Loaded, size: (u32, u32)) -> Vec<PixelRegion> {
    use regions::Footprint;
    let fine: Vec<Footprint> = regions::classify(scene, size)
        .into_iter()
        .zip(sees_emitter(scene, size))
        .map(|(f, e)| if e { Footprint::Emitter } else { f })
        .collect();
    let fp = regions::with_emitter_margin(&fine, size);
    let n = fp.len();
    let mut out = vec![
        PixelRegion {
            name: "image".into(),
            pixels: (0..n).collect(),
        },
        PixelRegion {
            name: "metric (no emitter in view)".into(),
            pixels: (0..n).filter(|&i| fp[i] != Footprint::Emitter).collect(),
        },
        PixelRegion {
            name: "emitter in view (±1 px)".into(),
            pixels: (0..n).filter(|&i| fp[i] == Footprint::Emitter).collect(),
        },
    ];
    for (m, material) in scene.traced.scene.materials.iter().enumerate() {
        out.push(PixelRegion {
            name: material.name.clone(),
            pixels: (0..n)
                .filter(|&i| fp[i] == Footprint::Material(m as u32))
                .collect(),
        });
    }
    out.push(PixelRegion {
        name: "mixed".into(),
        pixels: (0..n).filter(|&i| fp[i] == Footprint::Mixed).collect(),
    });
    out.retain(|r| !r.pixels.is_empty());
    out
}

/// One measured render.
#[derive(Clone, Debug)]
pub struct Measure {
    /// Arm index.
    pub arm: usize,
    /// Seed.
    pub seed: u64,
    /// CPU time of all threads.
    pub cpu_seconds: f64,
    /// relMSE per region (in the order of [`RowResult::regions`]).
    pub rel_mse: Vec<f64>,
}

/// What one row measured.
pub struct RowResult {
    /// The row.
    pub row: Row,
    /// The regions.
    pub regions: Vec<PixelRegion>,
    /// Every render.
    pub measures: Vec<Measure>,
    /// `relMSE(ref₁, ref₀) / 2` per region: the reference's own error.
    pub ref_error: Vec<f64>,
}

fn selected_rows(quick: bool) -> (Vec<Row>, u32) {
    let (mut rows, seeds) = rows(quick);
    if let Some(list) = std::env::args().find_map(|a| a.strip_prefix("--rows=").map(String::from)) {
        let want: Vec<&str> = list.split(',').collect();
        rows.retain(|r| want.contains(&r.id));
    }
    (rows, seeds)
}

/// Runs the light axis.
pub fn run(quick: bool, cache: &Cache) -> Result<Vec<RowResult>> {
    let (rows, seeds) = selected_rows(quick);
    let mut out = Vec::new();
    for row in rows {
        let names: Vec<&str> = row.arms.iter().map(|a| a.name).collect();
        println!(
            "{} ({}x{}, {} spp, {seeds} seeds): {}",
            row.id,
            row.size.0,
            row.size.1,
            row.spp,
            names.join(" vs ")
        );
        let path = root().join(row.path);
        let mut key = Fnv::default().bytes(&std::fs::read(&path)?);
        if row.path.contains("tess") {
            key = key.bytes(&std::fs::read(path.with_file_name("icosphere.obj"))?);
        }
        let scenes = row
            .arms
            .iter()
            .map(|a| load_with(&path, row.size, a.selection))
            .collect::<Result<Vec<_>>>()?;
        let bvh = load_with(&path, row.size, LightSelection::Bvh)?;
        let bvh = &bvh;
        let refs = [
            reference(cache, key, bvh, &row, REF_SEEDS[0])?,
            reference(cache, key, bvh, &row, REF_SEEDS[1])?,
        ];
        let regions = pixel_regions(&scenes[0], row.size);
        let ref_error = regions
            .iter()
            .map(|r| {
                rel_mse_masked(&refs[1].pixels, &refs[0].pixels, r.pixels.iter().copied()) / 2.0
            })
            .collect();
        // Warm-up (page faults, thread pool).
        for (a, arm) in row.arms.iter().enumerate() {
            let _ = render(&scenes[a], arm.strategy, row.size, 1, 0, arm.sampler);
        }
        let mut measures = Vec::new();
        for seed in 1..=seeds as u64 {
            for (a, arm) in row.arms.iter().enumerate() {
                let (film, cpu) = render(
                    &scenes[a],
                    arm.strategy,
                    row.size,
                    row.spp,
                    seed,
                    arm.sampler,
                );
                let img = image(row.size, &film);
                measures.push(Measure {
                    arm: a,
                    seed,
                    cpu_seconds: cpu,
                    rel_mse: regions
                        .iter()
                        .map(|r| {
                            rel_mse_masked(&img.pixels, &refs[0].pixels, r.pixels.iter().copied())
                        })
                        .collect(),
                });
            }
        }
        println!("  done (load {})", load_average());
        let r = RowResult {
            row,
            regions,
            measures,
            ref_error,
        };
        for line in table_rows(&r) {
            println!("  {line}");
        }
        out.push(r);
    }
    Ok(out)
}

/// (median relMSE, mean relMSE) of arm `a` over region `k`, and the arm's median CPU seconds.
fn summary(r: &RowResult, a: usize, k: usize) -> (f64, f64, f64) {
    let m: Vec<&Measure> = r.measures.iter().filter(|m| m.arm == a).collect();
    let rel: Vec<f64> = m.iter().map(|m| m.rel_mse[k]).collect();
    let cpu: Vec<f64> = m.iter().map(|m| m.cpu_seconds).collect();
    (median(&rel), crate::mean(&rel), median(&cpu))
}

/// The markdown rows of one row result: a line per region and arm, the ratios against the
/// first arm.
fn table_rows(r: &RowResult) -> Vec<String> {
    let arms = r.row.arms.len();
    let seeds = r.measures.len() / arms;
    let times: Vec<String> = (0..arms)
        .map(|a| format!("{} {:.2}", r.row.arms[a].name, summary(r, a, 0).2))
        .collect();
    let base = r.row.arms[0].name;
    let mut out = vec![format!(
        "| {} ({}×{}, {} spp, {seeds} seeds; CPU s per render: {}) | pixels | arm | relMSE median (mean) | / {base}, equal spp: median (mean) | / {base}, equal time | ref. error |",
        r.row.id,
        r.row.size.0,
        r.row.size.1,
        r.row.spp,
        times.join(", "),
    )];
    for (k, region) in r.regions.iter().enumerate() {
        let (m0, u0, t0) = summary(r, 0, k);
        for a in 0..arms {
            let (m, u, t) = summary(r, a, k);
            let (label, pixels, err) = if a == 0 {
                (
                    region.name.as_str(),
                    region.pixels.len().to_string(),
                    format!("{:.1e}", r.ref_error[k]),
                )
            } else {
                ("", String::new(), String::new())
            };
            let ratios = if a == 0 {
                "| |".to_string()
            } else {
                format!(
                    "| **{:.3}** ({:.3}) | {:.3} |",
                    m / m0,
                    u / u0,
                    (m * t) / (m0 * t0)
                )
            };
            out.push(format!(
                "| {label} | {pixels} | {} | {m:.3e} ({u:.3e}) {ratios} {err} |",
                r.row.arms[a].name
            ));
        }
    }
    out
}

/// Writes `lights.csv` and `lights-table.md` into `out`.
pub fn write(results: &[RowResult], out: &Path, header: &str) -> Result<()> {
    let mut csv = String::from("row,arm,region,pixels,spp,seed,cpu_seconds,rel_mse\n");
    for r in results {
        for m in &r.measures {
            for (k, region) in r.regions.iter().enumerate() {
                csv += &format!(
                    "{},{},{},{},{},{},{:.4},{:.6e}\n",
                    r.row.id,
                    r.row.arms[m.arm].name,
                    region.name,
                    region.pixels.len(),
                    r.row.spp,
                    m.seed,
                    m.cpu_seconds,
                    m.rel_mse[k]
                );
            }
        }
    }
    std::fs::write(out.join("lights.csv"), csv)?;
    let mut md = format!("{header}\n");
    for r in results {
        md.push('\n');
        for (i, line) in table_rows(r).into_iter().enumerate() {
            md += &line;
            md.push('\n');
            if i == 0 {
                md += "|---|---:|---:|---:|---:|---:|---:|\n";
            }
        }
    }
    std::fs::write(out.join("lights-table.md"), md)?;
    println!(
        "wrote lights.csv and lights-table.md into {}",
        out.display()
    );
    Ok(())
}
