//! # The variance benchmark: which direct-lighting strategy is most efficient?
//!
//! ```text
//! cargo bench --bench variance              # the full workload (~9 min on 2 shared cores;
//!                                           #   ~6 min once the references are cached)
//! cargo bench --bench variance -- --quick   # a small one (~40 s, ~15 s cached)
//! cargo bench --bench variance -- --fresh   # re-render the cached references too
//! cargo bench --bench variance -- --quick --path-only   # only the path-traced rows
//! cargo bench --bench variance -- --samplers [--quick]   # the sampler axis instead
//! cargo bench --bench variance -- --lights [--quick]     # light selection, optimal MIS
//! ```
//!
//! `--samplers` runs the sampler axis instead of the strategy tables (`variance/samplers.rs`:
//! Sobol against independent at 64 spp, 16 seeds (8 with `--quick`), veach-mis and Cornell
//! 1 + 1 and veach-mis 300 + 300, against Sobol references of other seeds; `samplers.csv`,
//! `samplers-table.md`;
//! ~18 min with `--quick` on 2 loaded cores, most of it the six references, which are cached).
//! The strategy tables below use the independent sampler.
//!
//! The harness is our own (`harness = false`); criterion-style flags that cargo passes
//! (`--bench`) and anything else unknown are ignored with a note. Rayon uses every core.
//!
//! ## What is measured
//!
//! For every (scene, strategy, seed, spp) of the workload below, the benchmark renders the
//! scene's first camera with [`render_strategy`] (one pass, `pass_spp = spp`; the scene load
//! and BVH build are not timed, the render is) and records:
//!
//! * `seconds`: the wall time of the render;
//! * `rel_mse`: `mean over pixels p ∈ M and channels c of (x − r)² / (r² + 0.01)` against the
//!   scene's converged reference r (the formula of [`veach::image_io::compare`]), where **M
//!   excludes every pixel near an emitter seen directly**: 4 × 4 stratified camera rays per
//!   pixel are traced through [`DirectScene::intersect`], and a pixel is dropped if any ray of
//!   it or of its 8 neighbours hits a light. Those pixels carry the anti-aliasing variance of a
//!   light's silhouette, which is the same for all strategies and is not direct lighting, and
//!   it would dominate the mean: a silhouette can cover a sliver of a pixel that all 16 rays
//!   miss, and one jittered sample in 256 that hits the Cornell light (17, 12, 4) puts 17/256
//!   into a pixel whose reference is 0.004 (relMSE ≈ 0.6 for that pixel; without the
//!   one-pixel margin ten such pixels carried 60 % of the Cornell box's relMSE).
//!   `rel_mse_image` is `compare` over the whole image, for reference;
//! * `efficiency = 1 / (rel_mse × seconds)`: per-sample costs differ (1 + 1 traces two rays
//!   from each shading point, 0 + 1 and one-sample MIS one), so strategies are compared at
//!   equal time, not equal spp. For an unbiased estimator rel_mse ∝ 1/spp ∝ 1/time, so the
//!   efficiency is independent of the spp once the fixed per-render overhead is negligible.
//!
//! Reported numbers are **medians over the seeds**: of relMSE and of times, of the per-seed
//! efficiencies, and of the per-seed ratios to balance. Strategies with the same seed share
//! their random numbers (jitter, then the light sample, then the BSDF sample), so for the
//! 1 + 1 strategies, which differ only in their weights, these ratios are paired comparisons.
//! The tables also give the efficiency with the process's CPU time
//! (`clock_gettime(CLOCK_PROCESS_CPUTIME_ID)`, less disturbed than wall time by other load on
//! a shared machine) and `relMSE_balance / relMSE` at equal spp (cost ignored).
//!
//! ## The workload
//!
//! | | full | `--quick` |
//! |---|---|---|
//! | veach-mis (`assets/veach-mis/scene.toml`) | 160 × 90 | 96 × 54 |
//! | Cornell box (`assets/cornell-box/scene.toml`) | 128 × 128 | 64 × 64 |
//! | spp | 1, 2, 4, …, 256 | 1, 2, 4, …, 32 |
//! | seeds | 1, 2, 3 | 1, 2, 3 |
//! | reference spp (MIS balance 1 + 1, seed `REFERENCE_SEED`) | 4096 | 512 |
//! | per-light reference spp (veach-mis regions) | 512 | 128 |
//!
//! Strategies (`Strategy`; n_L + n_B samples per shading point; "weight" is the MIS weight):
//!
//! | id | estimator |
//! |---|---|
//! | `bsdf` | BSDF sampling only, 0 + 1 |
//! | `light` | light sampling only, 1 + 0 (power-proportional light choice) |
//! | `mean` | 1 + 1, arithmetic mean wᵢ = nᵢ/Σn |
//! | `balance` | 1 + 1, balance heuristic |
//! | `power2` | 1 + 1, power heuristic β = 2 |
//! | `max` | 1 + 1, maximum heuristic |
//! | `cutoff0.1` | 1 + 1, cutoff heuristic α = 0.1 |
//! | `onesample` | one-sample MIS, balance heuristic, c_L = 0.5 |
//! | `light-area` | as `light`, emissive triangles sampled by area (Cornell box only) |
//! | `balance-area` | as `balance`, emissive triangles sampled by area (Cornell box only) |
//!
//! All other strategies sample emissive triangles by solid angle (spherical triangles,
//! veach's default). The references are rendered once and cached as
//! `target/veach-bench/ref-<hash>.exr`, where the 64-bit FNV-1a hash covers the bench's
//! reference version, the scene file and the files it includes (the Cornell OBJ and MTL), the
//! light variant (below), the resolution, spp, seed and estimator; a renderer change that
//! alters the converged image is not in the key: pass `--fresh` (or delete the folder).
//! Reference seeds differ from the test seeds, so the reference's own noise is independent
//! of the image under test; it adds about `ref_spp⁻¹/spp⁻¹` (≈ 6 % for balance at 256 spp in
//! the full run, less for noisier strategies) to every measured relMSE.
//!
//! ## Per-region numbers (veach-mis)
//!
//! The plates and the lights are found in the scene, not drawn by hand:
//!
//! * **plates**: the materials with a Ward model, ordered by roughness α (0.2 at the front to
//!   0.005 at the back). A pixel belongs to a plate if all 16 footprint rays hit that plate's
//!   triangles and it is in the metric (edge, occluded and near-emitter pixels are dropped).
//! * **lights**: the scene file is loaded four more times, each time with the `power` of every
//!   `[[lights]]` table but one set to 0 (the zero-power spheres stay as black geometry, so the
//!   images differ only in emission), and each variant is rendered to a per-light reference
//!   L_i. A plate pixel is assigned to the light i* = argmax_i L_i if `L_i* ≥ 0.5 R`, R being
//!   the full scene's reference: that light's reflection dominates there. Pixels where no
//!   light reaches half of the radiance belong to no region. The benchmark prints
//!   `Σᵢ Lᵢ / R` over the plate pixels as a consistency check (1 up to noise).
//!
//! For each of the 4 × 4 (plate, light) regions, `regions.csv` holds the region's relMSE (the
//! formula above over the region's pixels) at the largest spp for every strategy and seed,
//! and `docs/variance-table.md` their medians and the efficiency relative to balance,
//! `(relMSE_balance · t_balance) / (relMSE · t)` with t the whole image's render time,
//! computed seed by seed and then the median.
//!
//! ## Outputs
//!
//! Under `target/veach-bench/` (full) or `target/veach-bench/quick/` (`--quick`):
//! `variance.csv` (`scene,strategy,spp,seed,seconds,rel_mse,rel_mse_image,nonfinite,cpu_seconds`),
//! `regions.csv`, `variance-convergence.{png,svg}` (relMSE against time on log–log axes, one
//! line per strategy, and a line of slope −1), `variance-efficiency.{png,svg}` (efficiency
//! relative to balance, bars at the median over seeds, lines over the seeds' range),
//! `variance-regions.png` (veach-mis's reference above its region masks, 4× enlarged) and
//! `variance-table.md`.
//! A full run copies the charts, the masks and the table into `docs/`.
//!
//! ## Path tracing (`variance/path.rs`)
//!
//! After the direct-lighting workload, the Cornell box is rendered by the path tracer
//! (unbounded, MIS balance / power / BSDF only / next-event estimation only at every vertex)
//! at the same resolution, seeds and spp (up to 64), against Mitsuba 3's converged path-traced
//! reference `benches/mitsuba/cornell-mitsuba-ref.exr`: `variance-path.csv` and
//! `variance-path.md` (see that module). `--path-only` runs only these rows.

#[path = "variance/lights.rs"]
mod lights;
#[path = "variance/path.rs"]
mod path;
#[path = "variance/plot.rs"]
mod plot;
#[path = "variance/regions.rs"]
mod regions;
#[path = "variance/report.rs"]
mod report;
#[path = "variance/samplers.rs"]
mod samplers;

use glam::Vec3;
use std::cell::Cell;
use std::error::Error;
use std::path::{Path, PathBuf};
use std::time::Instant;
use veach::TracedScene;
use veach::image_io::{RenderInfo, RgbImage, read_exr, write_exr};
use veach::integrator::{
    Film, FilmLayers, PinholeCamera, RenderSettings, Strategy, WeightKind, render_strategy,
};
use veach::lights::LightSelection;
use veach::sampling::SamplerKind;
use veach::scene::{LoadOptions, Scene, TriangleSampling, load, load_toml_str};

/// The benchmark's error type.
pub type Result<T> = std::result::Result<T, Box<dyn Error>>;

/// Bumped when the way references are rendered changes, so that old cache entries are unused.
const REFERENCE_VERSION: &str = "veach variance reference v1";
/// Seed of the converged references; the test renders use seeds 1, 2, 3, …
const REFERENCE_SEED: u64 = 0x5EED_2EF0_0000_0000;

/// Sizes of one run.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// `"full"` or `"quick"`.
    pub name: &'static str,
    /// The largest spp of the geometric sequence 1, 2, 4, …
    pub spp_max: u32,
    /// Seeds 1..=seeds.
    pub seeds: u32,
    /// spp of the converged references.
    pub ref_spp: u32,
    /// spp of the per-light references (region masks only).
    pub light_ref_spp: u32,
    /// Resolution of veach-mis.
    pub veach_size: (u32, u32),
    /// Resolution of the Cornell box.
    pub cornell_size: (u32, u32),
}

const FULL: Budget = Budget {
    name: "full",
    spp_max: 256,
    seeds: 3,
    ref_spp: 4096,
    light_ref_spp: 512,
    veach_size: (160, 90),
    cornell_size: (128, 128),
};

const QUICK: Budget = Budget {
    name: "quick",
    spp_max: 32,
    seeds: 3,
    ref_spp: 512,
    light_ref_spp: 128,
    veach_size: (96, 54),
    cornell_size: (64, 64),
};

impl Budget {
    /// 1, 2, 4, …, spp_max.
    pub fn spp_sequence(&self) -> Vec<u32> {
        std::iter::successors(Some(1u32), |s| Some(s * 2))
            .take_while(|s| *s <= self.spp_max)
            .collect()
    }
}

/// One scene of the workload.
#[derive(Clone, Copy, Debug)]
pub struct SceneSpec {
    /// Short name used in files and tables.
    pub id: &'static str,
    /// The scene file, relative to the package root.
    pub path: &'static str,
    /// Files the scene includes (relative to the scene's folder), hashed into the cache key.
    pub includes: &'static [&'static str],
    /// Whether its lights are emissive triangles (adds the area-sampling strategies).
    pub triangle_lights: bool,
    /// Whether to compute the per-(plate, light) regions.
    pub regions: bool,
}

const SCENES: [SceneSpec; 2] = [
    SceneSpec {
        id: "veach-mis",
        path: "assets/veach-mis/scene.toml",
        includes: &[],
        triangle_lights: false,
        regions: true,
    },
    SceneSpec {
        id: "cornell-box",
        path: "assets/cornell-box/scene.toml",
        includes: &["CornellBox-Original.obj", "CornellBox-Original.mtl"],
        triangle_lights: true,
        regions: false,
    },
];

/// One strategy of the workload.
#[derive(Clone, Copy, Debug)]
pub struct StrategySpec {
    /// Short name used in files and tables.
    pub id: &'static str,
    /// The estimator.
    pub strategy: Strategy,
    /// How emissive triangles are sampled.
    pub sampling: TriangleSampling,
    /// Only run on scenes with triangle lights.
    pub triangle_lights_only: bool,
}

const fn multi(weight: WeightKind, light_samples: u32, bsdf_samples: u32) -> Strategy {
    Strategy::Multi {
        weight,
        light_samples,
        bsdf_samples,
    }
}

const fn spec(id: &'static str, strategy: Strategy) -> StrategySpec {
    StrategySpec {
        id,
        strategy,
        sampling: TriangleSampling::SolidAngle,
        triangle_lights_only: false,
    }
}

const fn area(id: &'static str, strategy: Strategy) -> StrategySpec {
    StrategySpec {
        id,
        strategy,
        sampling: TriangleSampling::Area,
        triangle_lights_only: true,
    }
}

/// The id of the strategy everything is compared against.
pub const BASELINE: &str = "balance";

const STRATEGIES: [StrategySpec; 10] = [
    spec("bsdf", multi(WeightKind::Balance, 0, 1)),
    spec("light", multi(WeightKind::Balance, 1, 0)),
    spec("mean", multi(WeightKind::Mean, 1, 1)),
    spec("balance", multi(WeightKind::Balance, 1, 1)),
    spec("power2", multi(WeightKind::Power(2.0), 1, 1)),
    spec("max", multi(WeightKind::Maximum, 1, 1)),
    spec("cutoff0.1", multi(WeightKind::Cutoff(0.1), 1, 1)),
    spec(
        "onesample",
        Strategy::OneSample {
            weight: WeightKind::Balance,
            light_probability: 0.5,
        },
    ),
    area("light-area", multi(WeightKind::Balance, 1, 0)),
    area("balance-area", multi(WeightKind::Balance, 1, 1)),
];

/// The strategies run on `scene`.
pub fn strategies_for(scene: &SceneSpec) -> Vec<StrategySpec> {
    STRATEGIES
        .iter()
        .filter(|s| scene.triangle_lights || !s.triangle_lights_only)
        .copied()
        .collect()
}

/// Every strategy id, in table order.
pub fn all_strategy_ids() -> Vec<&'static str> {
    STRATEGIES.iter().map(|s| s.id).collect()
}

/// Command-line options.
#[derive(Clone, Debug)]
struct Options {
    quick: bool,
    fresh: bool,
    png_text: bool,
    /// Only the path-traced rows (`variance/path.rs`).
    path_only: bool,
    /// Only the sampler axis (`samplers.rs`).
    samplers_only: bool,
    /// Only the light-selection and optimal-MIS axis (`lights.rs`).
    lights_only: bool,
}

fn parse_options() -> Option<Options> {
    let mut o = Options {
        quick: false,
        fresh: false,
        png_text: true,
        path_only: false,
        samplers_only: false,
        lights_only: false,
    };
    for arg in std::env::args().skip(1) {
        match arg.as_str() {
            "--quick" => o.quick = true,
            "--fresh" => o.fresh = true,
            "--no-png-text" => o.png_text = false,
            "--path-only" => o.path_only = true,
            "--samplers" => o.samplers_only = true,
            "--lights" => o.lights_only = true,
            a if a.starts_with("--rows=") || a.starts_with("--seeds=") => {}
            "--bench" => {}
            "-h" | "--help" => {
                println!(
                    "usage: cargo bench --bench variance [-- --quick] [--fresh] [--no-png-text]\n\
                     --quick        small workload (< 1 min on 2 cores)\n\
                     --fresh        re-render the cached references\n\
                     --no-png-text  draw the PNG charts without text (no font needed)\n\
                     --path-only    only the path-traced Cornell box rows\n\
                     --samplers     the sampler axis instead (sobol vs independent at 64 spp)\n\
                     --lights       the light-selection / optimal-MIS axis instead\n\
                     --seeds=N      with --samplers: N seeds per sampler (default 16, 8 quick)\n\
                     --rows=A,B     with --samplers: only these rows (veach-mis 1+1,\n\
                                    cornell-box 1+1, veach-mis 300+300);\n\
                                    with --lights: only these rows (parking-lot, parking-lot 256\n\
                                    spp, veach-mis-tess, veach-mis-tess 256 spp, veach-mis,\n\
                                    veach-mis 1+1, veach-mis-tess 1+1, parking-lot 1+1,\n\
                                    veach-mis optimal, veach-mis-tess optimal,\n\
                                    parking-lot optimal)"
                );
                return None;
            }
            other => eprintln!("variance: ignoring argument '{other}'"),
        }
    }
    Some(o)
}

/// FNV-1a, 64 bits: a hash that is the same on every platform and Rust version.
#[derive(Clone, Copy, Debug)]
pub struct Fnv(u64);

impl Default for Fnv {
    /// The empty hash (FNV-1a's offset basis).
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    /// Hashes `bytes`, preceded by their length (so that concatenations cannot collide).
    pub fn bytes(mut self, bytes: &[u8]) -> Self {
        for b in (bytes.len() as u64).to_le_bytes().iter().chain(bytes) {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
        self
    }

    /// The hash value.
    pub fn finish(self) -> u64 {
        self.0
    }
}

/// The package root (where `assets/`, `target/` and `docs/` are).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A scene ready to render: traced geometry and the camera.
pub struct Loaded {
    /// The scene with its BVH.
    pub traced: TracedScene,
    /// Its first camera.
    pub camera: PinholeCamera,
}

/// Builds the BVH and the camera of a loaded scene, with power-proportional light selection
/// (what the strategy tables compare their weights under).
pub fn prepare(scene: Scene, name: &str) -> Result<Loaded> {
    prepare_selecting(scene, name, LightSelection::Power)
}

/// [`prepare`] with light selection `selection`.
pub fn prepare_selecting(scene: Scene, name: &str, selection: LightSelection) -> Result<Loaded> {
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

fn load_options(sampling: TriangleSampling, size: (u32, u32)) -> LoadOptions {
    LoadOptions {
        sky: None,
        triangle_sampling: sampling,
        default_aspect: size.0 as f32 / size.1 as f32,
        environment: None,
    }
}

/// Loads a scene file (power-proportional light selection, [`prepare`]).
pub fn load_file(path: &Path, sampling: TriangleSampling, size: (u32, u32)) -> Result<Loaded> {
    load_file_selecting(path, sampling, size, LightSelection::Power)
}

/// Loads a scene file with light selection `selection`.
pub fn load_file_selecting(
    path: &Path,
    sampling: TriangleSampling,
    size: (u32, u32),
    selection: LightSelection,
) -> Result<Loaded> {
    let name = path.display().to_string();
    let scene = load(path, &load_options(sampling, size)).map_err(|e| format!("{e}"))?;
    prepare_selecting(scene, &name, selection)
}

/// Loads a TOML scene from text (a light variant), resolving includes next to `path`.
pub fn load_toml_variant(path: &Path, src: &str, name: &str, size: (u32, u32)) -> Result<Loaded> {
    let scene = load_toml_str(
        src,
        path.parent(),
        name,
        &load_options(TriangleSampling::SolidAngle, size),
    )
    .map_err(|e| format!("{e}"))?;
    prepare(scene, name)
}

/// The CPU time consumed so far by the whole process (every thread), in seconds, where the
/// platform reports it (`clock_gettime(CLOCK_PROCESS_CPUTIME_ID)` on 64-bit Linux); NaN
/// elsewhere. Unlike wall time it hardly grows when other processes compete for the cores.
pub fn process_cpu_seconds() -> f64 {
    #[cfg(all(target_os = "linux", target_pointer_width = "64"))]
    {
        #[repr(C)]
        struct Timespec {
            tv_sec: i64,
            tv_nsec: i64,
        }
        unsafe extern "C" {
            fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
        }
        const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
        let mut t = Timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `clock_gettime` writes one `struct timespec` (two 64-bit fields on 64-bit
        // Linux) into the valid, exclusively borrowed `t`.
        let rc = unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut t) };
        if rc == 0 {
            return t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9;
        }
    }
    f64::NAN
}

/// A render's cost: wall time and process CPU time, in seconds.
#[derive(Clone, Copy, Debug)]
pub struct Cost {
    /// Wall time.
    pub wall: f64,
    /// CPU time of all threads (NaN where unknown).
    pub cpu: f64,
}

/// Renders and times one image with the independent sampler (the strategy tables).
pub fn timed_render(
    scene: &Loaded,
    strategy: Strategy,
    size: (u32, u32),
    spp: u32,
    seed: u64,
) -> (Film, Cost) {
    timed_render_with(scene, strategy, size, spp, seed, SamplerKind::Independent)
}

/// Renders and times one image with `sampler`.
pub fn timed_render_with(
    scene: &Loaded,
    strategy: Strategy,
    size: (u32, u32),
    spp: u32,
    seed: u64,
    sampler: SamplerKind,
) -> (Film, Cost) {
    timed_render_layers(scene, strategy, size, spp, seed, sampler, FilmLayers::IMAGE)
}

/// Renders and times one image with `sampler`, accumulating `layers`.
pub fn timed_render_layers(
    scene: &Loaded,
    strategy: Strategy,
    size: (u32, u32),
    spp: u32,
    seed: u64,
    sampler: SamplerKind,
    layers: FilmLayers,
) -> (Film, Cost) {
    let settings = RenderSettings {
        sampler,
        width: size.0,
        height: size.1,
        spp,
        time_limit: None,
        seed,
        pass_spp: spp,
        layers,
        ..Default::default()
    };
    let cpu = process_cpu_seconds();
    let start = Instant::now();
    let film = render_strategy(
        &scene.traced,
        &scene.camera,
        strategy,
        &settings,
        None,
        &|_| {},
    );
    let wall = start.elapsed().as_secs_f64();
    let cost = Cost {
        wall,
        cpu: process_cpu_seconds() - cpu,
    };
    (film, cost)
}

/// The estimator of every reference.
const REFERENCE_STRATEGY: Strategy = multi(WeightKind::Balance, 1, 1);

/// Where references are cached, and whether to ignore what is there.
pub struct Cache<'a> {
    /// The folder (`target/veach-bench`).
    pub dir: &'a Path,
    /// Re-render even if a cached file exists.
    pub fresh: bool,
    /// References rendered so far (not found in the cache).
    pub rendered: Cell<u32>,
    /// Wall time spent rendering them.
    pub seconds: Cell<f64>,
}

/// A scene file, the hash of its content (includes too) and the resolution of the run.
pub struct SceneFiles {
    /// The scene file.
    pub path: PathBuf,
    /// Hash of the scene's content.
    pub key: Fnv,
    /// Resolution.
    pub size: (u32, u32),
}

impl Cache<'_> {
    /// A converged reference of `scene` (MIS balance 1 + 1 at `spp`, seed `seed`), read from
    /// the cache or rendered and cached. `key` is the hash of the scene's content; the
    /// resolution, spp, seed and estimator are added here.
    pub fn reference(
        &self,
        key: Fnv,
        scene: &Loaded,
        size: (u32, u32),
        spp: u32,
        seed: u64,
        what: &str,
    ) -> Result<RgbImage> {
        let hash = key
            .bytes(REFERENCE_VERSION.as_bytes())
            .bytes(&size.0.to_le_bytes())
            .bytes(&size.1.to_le_bytes())
            .bytes(&spp.to_le_bytes())
            .bytes(&seed.to_le_bytes())
            .bytes(format!("{REFERENCE_STRATEGY:?}").as_bytes())
            .finish();
        let path = self.dir.join(format!("ref-{hash:016x}.exr"));
        if !self.fresh && path.exists() {
            match read_exr(&path) {
                Ok(img) if img.width == size.0 as usize && img.height == size.1 as usize => {
                    println!("  reference {what}: cached {}", path.display());
                    return Ok(img);
                }
                Ok(_) => eprintln!("  {}: wrong size, re-rendering", path.display()),
                Err(e) => eprintln!("  {e}: re-rendering"),
            }
        }
        let (film, cost) = timed_render(scene, REFERENCE_STRATEGY, size, spp, seed);
        self.rendered.set(self.rendered.get() + 1);
        self.seconds.set(self.seconds.get() + cost.wall);
        let pixels = film.mean();
        let mut info = RenderInfo::new(what, film.spp, seed, REFERENCE_STRATEGY);
        info.render_time = cost.wall;
        write_exr(
            &path,
            size.0 as usize,
            size.1 as usize,
            &pixels,
            None,
            &[],
            &info,
        )?;
        println!(
            "  reference {what}: rendered {spp} spp in {:.1} s -> {}",
            cost.wall,
            path.display()
        );
        Ok(RgbImage {
            width: size.0 as usize,
            height: size.1 as usize,
            pixels,
        })
    }
}

/// `mean over the pixels i with mask[i] and channels of (x − r)² / (r² + 0.01)` — the relMSE
/// of [`veach::image_io::compare`] restricted to a set of pixels; 0 for an empty set.
pub fn rel_mse_masked(x: &[Vec3], r: &[Vec3], pixels: impl Iterator<Item = usize>) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for i in pixels {
        for c in 0..3 {
            let (a, b) = (x[i][c] as f64, r[i][c] as f64);
            sum += (a - b) * (a - b) / (b * b + 0.01);
        }
        n += 3;
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// The arithmetic mean; NaN for none.
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The median (mean of the middle two for an even count); NaN for none.
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// One render's measurements.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Scene id.
    pub scene: &'static str,
    /// Strategy id.
    pub strategy: &'static str,
    /// Samples per pixel.
    pub spp: u32,
    /// Seed.
    pub seed: u64,
    /// Render wall time.
    pub seconds: f64,
    /// Render CPU time (all threads; NaN where unknown).
    pub cpu_seconds: f64,
    /// relMSE over the pixels that do not see an emitter.
    pub rel_mse: f64,
    /// relMSE over the whole image (`compare`).
    pub rel_mse_image: f64,
    /// Samples the film discarded as non-finite.
    pub nonfinite: u64,
}

/// The region relMSE of one render at the largest spp.
#[derive(Clone, Debug)]
pub struct RegionSample {
    /// Strategy id.
    pub strategy: &'static str,
    /// Seed.
    pub seed: u64,
    /// Whole-image render time.
    pub seconds: f64,
    /// relMSE per region, in [`regions::Regions::regions`] order.
    pub rel_mse: Vec<f64>,
}

/// Everything measured on one scene.
pub struct SceneResult {
    /// The scene.
    pub spec: SceneSpec,
    /// Its resolution.
    pub size: (u32, u32),
    /// Pixels in the metric (not seeing an emitter).
    pub metric_pixels: usize,
    /// The converged reference.
    pub reference: RgbImage,
    /// Every render.
    pub samples: Vec<Sample>,
    /// The regions and their per-render numbers (veach-mis).
    pub regions: Option<(regions::Regions, Vec<RegionSample>)>,
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "n/a".into())
}

fn run_scene(spec: SceneSpec, budget: &Budget, cache: &Cache) -> Result<SceneResult> {
    let path = root().join(spec.path);
    let size = if spec.id == "veach-mis" {
        budget.veach_size
    } else {
        budget.cornell_size
    };
    println!("{} ({}x{}):", spec.id, size.0, size.1);
    let src = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut key = Fnv::default().bytes(&src);
    for inc in spec.includes {
        let p = path.with_file_name(inc);
        key = key.bytes(&std::fs::read(&p).map_err(|e| format!("{}: {e}", p.display()))?);
    }
    let strategies = strategies_for(&spec);
    let solid = load_file(&path, TriangleSampling::SolidAngle, size)?;
    let area = if strategies
        .iter()
        .any(|s| s.sampling == TriangleSampling::Area)
    {
        Some(load_file(&path, TriangleSampling::Area, size)?)
    } else {
        None
    };
    let reference = cache.reference(
        key,
        &solid,
        size,
        budget.ref_spp,
        REFERENCE_SEED,
        "full scene",
    )?;
    let footprint = regions::with_emitter_margin(&regions::classify(&solid, size), size);
    let metric: Vec<usize> = (0..footprint.len())
        .filter(|&i| footprint[i] != regions::Footprint::Emitter)
        .collect();
    println!(
        "  metric: {} of {} pixels (the others are within a pixel of an emitter seen directly)",
        metric.len(),
        footprint.len()
    );
    let regions = if spec.regions {
        let src = String::from_utf8(src.clone()).map_err(|_| "scene is not UTF-8")?;
        let files = SceneFiles { path, key, size };
        Some(regions::Regions::build(
            cache,
            &files,
            &src,
            &solid,
            &footprint,
            &reference,
            budget.light_ref_spp,
        )?)
    } else {
        None
    };

    // Warm-up (caches, page faults, rayon's threads), not recorded.
    let _ = timed_render(&solid, REFERENCE_STRATEGY, size, 4, 0);
    let mut samples = Vec::new();
    let mut region_samples = Vec::new();
    let spps = budget.spp_sequence();
    // Interleave strategies within each (seed, spp) so that a change in the machine's load
    // affects every strategy alike.
    for seed in 1..=budget.seeds as u64 {
        for &spp in &spps {
            for s in &strategies {
                let scene = match s.sampling {
                    TriangleSampling::Area => area.as_ref().unwrap_or(&solid),
                    _ => &solid,
                };
                let (film, cost) = timed_render(scene, s.strategy, size, spp, seed);
                let img = RgbImage {
                    width: size.0 as usize,
                    height: size.1 as usize,
                    pixels: film.mean(),
                };
                let rel_mse =
                    rel_mse_masked(&img.pixels, &reference.pixels, metric.iter().copied());
                let rel_mse_image = veach::image_io::compare(&img, &reference)?.rel_mse;
                if spp == budget.spp_max {
                    if let Some(r) = &regions {
                        region_samples.push(RegionSample {
                            strategy: s.id,
                            seed,
                            seconds: cost.wall,
                            rel_mse: r.rel_mse(&img.pixels, &reference.pixels),
                        });
                    }
                }
                samples.push(Sample {
                    scene: spec.id,
                    strategy: s.id,
                    spp,
                    seed,
                    seconds: cost.wall,
                    cpu_seconds: cost.cpu,
                    rel_mse,
                    rel_mse_image,
                    nonfinite: film.nonfinite(),
                });
            }
        }
        println!("  seed {seed} done (load {})", load_average());
    }
    Ok(SceneResult {
        spec,
        size,
        metric_pixels: metric.len(),
        reference,
        samples,
        regions: regions.map(|r| (r, region_samples)),
    })
}

fn main() -> Result<()> {
    let Some(options) = parse_options() else {
        return Ok(());
    };
    let budget = if options.quick { QUICK } else { FULL };
    let start = Instant::now();
    let load_before = load_average();
    let cache_dir = root().join("target").join("veach-bench");
    let out = if options.quick {
        cache_dir.join("quick")
    } else {
        cache_dir.clone()
    };
    std::fs::create_dir_all(&out)?;
    println!(
        "variance benchmark ({} run, {} threads, load average {load_before}) -> {}",
        budget.name,
        rayon::current_num_threads(),
        out.display()
    );
    if options.path_only {
        path::run(
            budget.cornell_size,
            &budget.spp_sequence(),
            budget.seeds,
            &out,
        )?;
        if !options.quick {
            for name in path::DOC_FILES {
                std::fs::copy(out.join(name), root().join("docs").join(name))?;
            }
        }
        println!(
            "done in {:.1} s (load average {load_before} -> {})",
            start.elapsed().as_secs_f64(),
            load_average()
        );
        return Ok(());
    }
    let cache = Cache {
        dir: &cache_dir,
        fresh: options.fresh,
        rendered: Cell::new(0),
        seconds: Cell::new(0.0),
    };
    if options.samplers_only {
        let sampler_rows = samplers::run(options.quick, &cache)?;
        let header = format!(
            "Sampler axis ({} run, {} threads, load average {load_before} -> {}, {:.0} s)",
            budget.name,
            rayon::current_num_threads(),
            load_average(),
            start.elapsed().as_secs_f64()
        );
        return samplers::write(&sampler_rows, &out, &header);
    }
    if options.lights_only {
        let rows = lights::run(options.quick, &cache)?;
        let header = format!(
            "Light axis ({} run, {} threads, load average {load_before} -> {}, {:.0} s)",
            budget.name,
            rayon::current_num_threads(),
            load_average(),
            start.elapsed().as_secs_f64()
        );
        return lights::write(&rows, &out, &header);
    }
    let mut results = Vec::new();
    for spec in SCENES {
        results.push(run_scene(spec, &budget, &cache)?);
    }
    let run = report::RunInfo {
        budget,
        threads: rayon::current_num_threads(),
        load_before,
        load_after: load_average(),
        seconds: start.elapsed().as_secs_f64(),
        references_rendered: cache.rendered.get(),
        reference_seconds: cache.seconds.get(),
    };
    report::write_all(&results, &run, &out, options.png_text)?;
    path::run(
        budget.cornell_size,
        &budget.spp_sequence(),
        budget.seeds,
        &out,
    )?;
    if !options.quick {
        for name in path::DOC_FILES {
            std::fs::copy(out.join(name), root().join("docs").join(name))?;
        }
        let docs = root().join("docs");
        std::fs::create_dir_all(&docs)?;
        for name in report::DOC_FILES {
            std::fs::copy(out.join(name), docs.join(name))?;
        }
        println!(
            "copied {} into {}",
            report::DOC_FILES.join(", "),
            docs.display()
        );
    }
    println!(
        "done in {:.1} s (load average {} -> {})",
        start.elapsed().as_secs_f64(),
        run.load_before,
        run.load_after
    );
    Ok(())
}
