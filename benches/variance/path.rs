//! The path-traced rows of the variance benchmark (issue 14): the Cornell box rendered by the
//! path tracer ([`Strategy::Path`], unbounded, Russian roulette from depth 3) with MIS at every
//! vertex — balance, power (β = 2), BSDF sampling only (0 + 1) and next-event estimation only
//! (1 + 0) — compared at equal time against a converged path-traced reference that veach did
//! not make.
//!
//! **The reference** is Mitsuba 3's `path` integrator on the twin of the Cornell box,
//! `benches/mitsuba/cornell-mitsuba-ref.exr` (128 × 128, 4096 spp, unbounded; see
//! `benches/mitsuba/README.md`, where veach's path tracer is shown to agree with it: image mean
//! −0.008 %, 16 × 16 blocks within 0.73 %). The twin's camera is that of
//! `assets/cornell-box/scene.toml`, the scene rendered here. The full run renders at 128 × 128
//! and uses it as it is; `--quick` renders at 64 × 64 and uses its 2 × 2 block means: with a
//! box pixel filter a 64 × 64 pixel covers exactly four 128 × 128 pixels, so their mean has the
//! same expectation (and 4 × 4096 samples). Its own noise adds about `1/(4096 · spp⁻¹)` of the
//! relMSE at 128 × 128 (≈ 1.6 % for balance at 64 spp), the same for every strategy.
//!
//! **The metric** is the bench's: relMSE `(x − r)² / (r² + 0.01)` over the pixels not within a
//! pixel of the light seen directly ([`super::regions::classify`]), per seed; efficiency
//! `1 / (relMSE · seconds)` with the render's wall time (and with its process CPU time);
//! medians over the seeds, ratios to `path-balance` seed by seed. The spp sequence is the
//! bench's, capped at [`PATH_SPP_MAX`] (a path costs several direct-lighting samples).
//!
//! Outputs, next to the bench's: `variance-path.csv`
//! (`strategy,spp,seed,seconds,cpu_seconds,rel_mse,mean_rel,nonfinite`) and
//! `variance-path.md` (copied into `docs/` by a full run).

use super::{Loaded, Result, load_file, median, regions, rel_mse_masked};
use std::fmt::Write as _;
use std::path::Path;
use veach::image_io::read_exr;
use veach::integrator::{RussianRoulette, Strategy, WeightKind};
use veach::scene::TriangleSampling;

/// The scene, relative to the package root.
const SCENE: &str = "assets/cornell-box/scene.toml";
/// Mitsuba's converged path-traced reference of the same scene (128 × 128).
const REFERENCE: &str = "benches/mitsuba/cornell-mitsuba-ref.exr";
/// The largest spp of the path-traced rows.
pub const PATH_SPP_MAX: u32 = 64;
/// The id everything is compared against.
const BASELINE: &str = "path-balance";
/// The files a full run copies into `docs/`.
pub const DOC_FILES: [&str; 1] = ["variance-path.md"];

const fn path(weight: WeightKind, light_samples: u32, bsdf_samples: u32) -> Strategy {
    Strategy::Path {
        weight,
        light_samples,
        bsdf_samples,
        max_depth: None,
        roulette: RussianRoulette {
            start_depth: 3,
            max_survival: 0.95,
        },
    }
}

/// The path-traced strategies: id, estimator, what it is.
const STRATEGIES: [(&str, Strategy, &str); 4] = [
    (
        "path-balance",
        path(WeightKind::Balance, 1, 1),
        "1 + 1 per vertex, balance heuristic",
    ),
    (
        "path-power2",
        path(WeightKind::Power(2.0), 1, 1),
        "1 + 1 per vertex, power heuristic β = 2",
    ),
    (
        "path-bsdf",
        path(WeightKind::Balance, 0, 1),
        "BSDF sampling only (0 + 1): emission found by the path's own rays",
    ),
    (
        "path-light",
        path(WeightKind::Balance, 1, 0),
        "next-event estimation only (1 + 0); the path continues by BSDF sampling",
    ),
];

/// One render's measurements.
struct Row {
    strategy: &'static str,
    spp: u32,
    seed: u64,
    seconds: f64,
    cpu_seconds: f64,
    rel_mse: f64,
    /// (image mean − reference mean) / reference mean over the metric's pixels.
    mean_rel: f64,
    nonfinite: u64,
}

/// The reference at `size`: Mitsuba's 128 × 128 image, or its `k × k` block means for
/// `128 / k` (box filter: the same expectation).
fn reference(size: (u32, u32)) -> Result<Vec<glam::Vec3>> {
    let path = super::root().join(REFERENCE);
    let img = read_exr(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (w, h) = (size.0 as usize, size.1 as usize);
    if img.width % w != 0 || img.height % h != 0 || img.width / w != img.height / h {
        return Err(format!(
            "{}: {} × {} cannot be averaged down to {w} × {h}",
            path.display(),
            img.width,
            img.height
        )
        .into());
    }
    let k = img.width / w;
    let mut out = vec![glam::Vec3::ZERO; w * h];
    for y in 0..h {
        for x in 0..w {
            let mut s = glam::DVec3::ZERO;
            for dy in 0..k {
                for dx in 0..k {
                    s += img.pixels[(y * k + dy) * img.width + x * k + dx].as_dvec3();
                }
            }
            out[y * w + x] = (s / (k * k) as f64).as_vec3();
        }
    }
    Ok(out)
}

/// Renders `strategy` once (one pass of `spp`) and times it: the image's mean pixels, the
/// wall and process CPU seconds, the samples discarded as non-finite.
fn render(
    scene: &Loaded,
    strategy: Strategy,
    size: (u32, u32),
    spp: u32,
    seed: u64,
) -> (Vec<glam::Vec3>, f64, f64, u64) {
    let (film, cost) = super::timed_render(scene, strategy, size, spp, seed);
    (film.mean(), cost.wall, cost.cpu, film.nonfinite())
}

/// Runs the path-traced rows at the Cornell box size `size` with seeds `1..=seeds` and the
/// bench's spp sequence `spps` (capped at [`PATH_SPP_MAX`]); writes `variance-path.csv` and
/// `variance-path.md` into `out` and returns the Markdown.
pub fn run(size: (u32, u32), spps: &[u32], seeds: u32, out: &Path) -> Result<String> {
    println!("cornell-box, path-traced ({}x{}):", size.0, size.1);
    let scene = load_file(
        &super::root().join(SCENE),
        TriangleSampling::SolidAngle,
        size,
    )?;
    let r = reference(size)?;
    let footprint = regions::with_emitter_margin(&regions::classify(&scene, size), size);
    let metric: Vec<usize> = (0..footprint.len())
        .filter(|&i| footprint[i] != regions::Footprint::Emitter)
        .collect();
    let mean = |p: &[glam::Vec3]| {
        metric
            .iter()
            .map(|&i| p[i].as_dvec3().element_sum())
            .sum::<f64>()
            / metric.len() as f64
    };
    let r_mean = mean(&r);
    let spps: Vec<u32> = spps
        .iter()
        .copied()
        .filter(|s| *s <= PATH_SPP_MAX)
        .collect();
    let spp_max = *spps.last().ok_or("no spp")?;
    // Warm-up, not recorded.
    let _ = render(&scene, STRATEGIES[0].1, size, 1, 0);
    let mut rows = Vec::new();
    for seed in 1..=seeds as u64 {
        for &spp in &spps {
            for (id, strategy, _) in STRATEGIES {
                let (pixels, seconds, cpu_seconds, nonfinite) =
                    render(&scene, strategy, size, spp, seed);
                rows.push(Row {
                    strategy: id,
                    spp,
                    seed,
                    seconds,
                    cpu_seconds,
                    rel_mse: rel_mse_masked(&pixels, &r, metric.iter().copied()),
                    mean_rel: mean(&pixels) / r_mean - 1.0,
                    nonfinite,
                });
            }
        }
        println!("  seed {seed} done");
    }
    let mut csv =
        String::from("strategy,spp,seed,seconds,cpu_seconds,rel_mse,mean_rel,nonfinite\n");
    for x in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{:.6},{:.6},{:.6e},{:.6e},{}",
            x.strategy, x.spp, x.seed, x.seconds, x.cpu_seconds, x.rel_mse, x.mean_rel, x.nonfinite
        );
    }
    std::fs::write(out.join("variance-path.csv"), csv)?;

    // The table at the largest spp.
    let at = |id: &str, seed: u64| {
        rows.iter()
            .find(|x| x.strategy == id && x.seed == seed && x.spp == spp_max)
            .expect("every strategy was rendered at every seed")
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "### Path tracing: the Cornell box, MIS at every vertex\n\n\
         `{SCENE}`, {}×{}, {spp_max} spp, unbounded paths (Russian roulette from depth 3, \
         survival min(0.95, max β)), independent sampler, seeds 1–{seeds}; reference: Mitsuba \
         3 `path`, 4096 spp at 128 × 128 (`{REFERENCE}`{}); relMSE over the {} of {} pixels \
         not next to the light seen directly. Medians over the seeds; ratios to \
         `{BASELINE}` seed by seed. Efficiency = 1 / (relMSE · s).\n",
        size.0,
        size.1,
        if size.0 == 128 {
            String::new()
        } else {
            format!(", {0}×{0} block means", 128 / size.0)
        },
        metric.len(),
        footprint.len()
    );
    md.push_str(
        "| strategy | estimator | relMSE | s (wall) | efficiency | vs balance (wall) | vs balance (CPU) | relMSE_balance / relMSE at equal spp | mean vs reference |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let seeds_v: Vec<u64> = (1..=seeds as u64).collect();
    for (id, _, what) in STRATEGIES {
        let med =
            |f: &dyn Fn(u64) -> f64| median(&seeds_v.iter().map(|&s| f(s)).collect::<Vec<_>>());
        let rel = med(&|s| at(id, s).rel_mse);
        let secs = med(&|s| at(id, s).seconds);
        let eff = med(&|s| 1.0 / (at(id, s).rel_mse * at(id, s).seconds));
        let vs = med(&|s| {
            let (b, x) = (at(BASELINE, s), at(id, s));
            (b.rel_mse * b.seconds) / (x.rel_mse * x.seconds)
        });
        let vs_cpu = med(&|s| {
            let (b, x) = (at(BASELINE, s), at(id, s));
            (b.rel_mse * b.cpu_seconds) / (x.rel_mse * x.cpu_seconds)
        });
        let equal_spp = med(&|s| at(BASELINE, s).rel_mse / at(id, s).rel_mse);
        let bias = med(&|s| at(id, s).mean_rel);
        let nonfinite: u64 = seeds_v.iter().map(|&s| at(id, s).nonfinite).sum();
        let _ = writeln!(
            md,
            "| `{id}` | {what} | {rel:.3e} | {secs:.3} | {eff:.1} | {vs:.2} | {vs_cpu:.2} | \
             {equal_spp:.2} | {:+.2} %{} |",
            100.0 * bias,
            if nonfinite > 0 {
                format!(" ({nonfinite} non-finite)")
            } else {
                String::new()
            }
        );
    }
    std::fs::write(out.join("variance-path.md"), &md)?;
    println!("\n{md}");
    Ok(md)
}
