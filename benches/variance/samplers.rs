//! The sampler axis of the variance benchmark: relMSE at 64 spp with each [`SamplerKind`], on
//! the rows of issue 12's "Done means" (veach-mis 1 + 1, the Cornell box 1 + 1, and veach-mis
//! with the lecture's 300 + 300 on a small image).
//!
//! ```text
//! cargo bench --bench variance -- --samplers            # this section (full sizes)
//! cargo bench --bench variance -- --samplers --quick    # this section, small
//! cargo bench --bench variance -- --samplers --seeds=32 "--rows=veach-mis 300+300"
//! ```
//!
//! ## What is measured
//!
//! For every row, sampler and seed `1 ..= seeds` one render at [`SPP`] spp (balance heuristic,
//! one pass, the command line's default light selection), and its relMSE against a converged reference: `rel_mse` over the pixels that are
//! not within a pixel of an emitter seen directly (the metric of the strategy tables; those
//! pixels hold the anti-aliasing noise of a light's silhouette), `rel_mse_image` over the whole
//! image ([`veach::image_io::compare`]). Randomised QMC is random only through its scramble, so
//! its error is measured across seeds, never from the spread within a pixel.
//!
//! **The references are never a prefix of a sequence under test.** Each row has two, rendered
//! with the Sobol sampler at `ref_spp` and seeds [`REF_SEEDS`] (neither is a test seed, so their
//! scrambles are independent of every render measured). The first is the reference; the second
//! only measures it: for two independent references of equal error, `relMSE(ref₁, ref₀) ≈ 2 ·
//! err(ref)`, so the bench prints `err(ref) ≈ relMSE(ref₁, ref₀) / 2` and how many times smaller
//! it is than the median relMSE of the best sampler — the issue asks for ≥ 10×. That estimated
//! error is *not* subtracted from the reported numbers (it would only lower them).
//!
//! Reported: median and mean relMSE over the seeds for each sampler, the ratio Sobol /
//! independent of the medians and of the means, samples/s from the median CPU time (all threads,
//! `clock_gettime(CLOCK_PROCESS_CPUTIME_ID)`) and its ratio. Renders interleave the samplers
//! within each seed. Every seed and sampler also renders at [`CHART_SPP`] (not in the table), so
//! that `samplers-convergence.{png,svg}` can draw relMSE against CPU time for both samplers, one
//! panel per row (median over the seeds at each spp, the metric's relMSE). Outputs
//! `samplers.csv` (every render, with its spp), `samplers-table.md` and the chart next to the
//! other outputs.
//!
//! ## Where the error is: pixels of rare events
//!
//! A scrambled net stratifies what it can resolve: an integrand feature that N points cannot
//! straddle — a set of probability below about 2/N per sample, hit by fewer than two of a
//! pixel's N samples on average — is found by a net's points as often, and as randomly, as by
//! independent points (each point of a scrambled net is uniform, and the few that can land in
//! so small a set are as good as independent). Such a pixel's error is the same for both
//! samplers. So each row also reports how its error splits between pixels whose value comes
//! from rare events and the rest. A pixel's events are rare when its relative per-sample
//! variance `ρ = mean over channels of σ² / (r² + 0.01)` — σ² the variance of one sample,
//! measured by the spread within the pixel of a render with the *independent* sampler at
//! `ref_spp / 4` and seed [`VARIANCE_SEED`], r the reference — exceeds a threshold: an event of
//! probability p carrying the whole pixel value has ρ ≈ 1/p. The thresholds are
//! [`RARE_THRESHOLDS`] × N (N = [`SPP`]): ρ > N/2 is "fewer than two expected hits per render".
//! The split is a diagnostic: the ratio the issue asks about is the one over all metric pixels,
//! and the selection comes from a render independent of every render measured, so it favours
//! neither sampler.

use crate::{
    Cache, Fnv, Loaded, Result, load_average, load_file_selecting, median, regions, rel_mse_masked,
    root, timed_render_layers, timed_render_with,
};
use veach::image_io::{RenderInfo, RgbImage, read_exr, write_exr};
use veach::integrator::{FilmLayers, Strategy, WeightKind};
use veach::lights::LightSelection;
use veach::sampling::SamplerKind;
use veach::scene::TriangleSampling;

/// Samples per pixel of every measured render (the issue's 64).
pub const SPP: u32 = 64;
/// The smaller sample counts that only the error-versus-time chart uses (with [`SPP`]).
pub const CHART_SPP: [u32; 2] = [4, 16];
/// Seeds of the two references of a row (the test renders use 1 ..= seeds).
pub const REF_SEEDS: [u64; 2] = [0x5EED_5AB0_0000_0000, 0x5EED_5AB0_0000_0001];
/// Seed of the independent-sampler render that measures each pixel's per-sample variance
/// (see "Where the error is").
pub const VARIANCE_SEED: u64 = 0x5EED_5AB0_0000_0002;
/// The thresholds of the relative per-sample variance ρ above which a pixel counts as one of
/// rare events, as fractions of [`SPP`]: ρ > N/8, N/2, 2N.
pub const RARE_THRESHOLDS: [f64; 3] = [0.125, 0.5, 2.0];

/// One row: a scene, an estimator, a size.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Short name used in files and tables.
    pub id: &'static str,
    /// The scene file, relative to the package root.
    pub path: &'static str,
    /// n_L = n_B, balance heuristic.
    pub samples: u32,
    /// Resolution.
    pub size: (u32, u32),
    /// spp of the references.
    pub ref_spp: u32,
}

/// The rows and seed count of a run.
pub fn rows(quick: bool) -> (Vec<Row>, u32) {
    let (mis, cornell, mis300, ref_spp, ref300, seeds) = if quick {
        ((96, 54), (64, 64), (16, 9), 2048, 512, 8)
    } else {
        ((160, 90), (128, 128), (32, 18), 4096, 1024, 16)
    };
    let row = |id, path, samples, size, ref_spp| Row {
        id,
        path,
        samples,
        size,
        ref_spp,
    };
    (
        vec![
            row(
                "veach-mis 1+1",
                "assets/veach-mis/scene.toml",
                1,
                mis,
                ref_spp,
            ),
            row(
                "cornell-box 1+1",
                "assets/cornell-box/scene.toml",
                1,
                cornell,
                ref_spp,
            ),
            row(
                "veach-mis 300+300",
                "assets/veach-mis/scene.toml",
                300,
                mis300,
                ref300,
            ),
        ],
        seeds,
    )
}

fn strategy(row: &Row) -> Strategy {
    Strategy::Multi {
        weight: WeightKind::Balance,
        light_samples: row.samples,
        bsdf_samples: row.samples,
    }
}

fn image(row: &Row, film: &veach::integrator::Film) -> RgbImage {
    RgbImage {
        width: row.size.0 as usize,
        height: row.size.1 as usize,
        pixels: film.mean(),
    }
}

/// A Sobol reference of `row` at seed `seed`, from the cache or rendered and cached.
fn reference(cache: &Cache, key: Fnv, scene: &Loaded, row: &Row, seed: u64) -> Result<RgbImage> {
    let s = strategy(row);
    let hash = key
        .bytes(b"veach sampler-axis reference v1")
        .bytes(&row.size.0.to_le_bytes())
        .bytes(&row.size.1.to_le_bytes())
        .bytes(&row.ref_spp.to_le_bytes())
        .bytes(&seed.to_le_bytes())
        .bytes(format!("{s:?} sobol").as_bytes())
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
    let (film, cost) = timed_render_with(scene, s, row.size, row.ref_spp, seed, SamplerKind::Sobol);
    cache.rendered.set(cache.rendered.get() + 1);
    cache.seconds.set(cache.seconds.get() + cost.wall);
    let img = image(row, &film);
    let mut info = RenderInfo::new(row.id, film.spp, seed, s);
    info.render_time = cost.wall;
    write_exr(&path, img.width, img.height, &img.pixels, None, &[], &info)?;
    println!(
        "  reference {} seed {seed:#x}: rendered {} spp in {:.1} s",
        row.id, row.ref_spp, cost.wall
    );
    Ok(img)
}

/// Per metric pixel (in the order of `metric`), the relative per-sample variance
/// `ρ = mean over channels of σ² / (r² + 0.01)`, σ² measured by an independent-sampler render of
/// `row` at `ref_spp / 4` spp and [`VARIANCE_SEED`] (see "Where the error is"), r the reference.
fn relative_sample_variance(
    scene: &Loaded,
    row: &Row,
    reference: &RgbImage,
    metric: &[usize],
) -> Result<Vec<f64>> {
    let spp = (row.ref_spp / 4).max(16);
    let layers = FilmLayers {
        variance: true,
        ..FilmLayers::IMAGE
    };
    let (film, cost) = timed_render_layers(
        scene,
        strategy(row),
        row.size,
        spp,
        VARIANCE_SEED,
        SamplerKind::Independent,
        layers,
    );
    let var = film
        .variance_of_mean()
        .ok_or("the variance render did not accumulate the variance layer")?;
    println!(
        "  per-sample variance: independent, {spp} spp, rendered in {:.1} s",
        cost.wall
    );
    Ok(metric
        .iter()
        .map(|&i| {
            (0..3)
                .map(|c| {
                    let r = reference.pixels[i][c] as f64;
                    var[i][c] as f64 * spp as f64 / (r * r + 0.01)
                })
                .sum::<f64>()
                / 3.0
        })
        .collect())
}

/// One measured render.
#[derive(Clone, Debug)]
pub struct Measure {
    /// Row id.
    pub row: &'static str,
    /// Sampler.
    pub sampler: SamplerKind,
    /// Samples per pixel ([`SPP`], or one of [`CHART_SPP`] for the chart).
    pub spp: u32,
    /// Seed.
    pub seed: u64,
    /// Wall time.
    pub seconds: f64,
    /// CPU time of all threads.
    pub cpu_seconds: f64,
    /// relMSE without the pixels next to emitters seen directly.
    pub rel_mse: f64,
    /// relMSE of the whole image.
    pub rel_mse_image: f64,
    /// Per threshold of [`RARE_THRESHOLDS`], the part of `rel_mse` from the pixels of rare events
    /// (their summed error over the metric's pixel count: `rel_mse` minus it is the rest's).
    pub rel_mse_rare: [f64; RARE_THRESHOLDS.len()],
}

/// What one row measured.
pub struct RowResult {
    /// The row.
    pub row: Row,
    /// Every render.
    pub measures: Vec<Measure>,
    /// `relMSE(ref₁, ref₀) / 2` (metric pixels, whole image): the reference's own error.
    pub ref_error: (f64, f64),
    /// Pixels in the metric.
    pub metric_pixels: usize,
    /// Per threshold of [`RARE_THRESHOLDS`], the metric's pixels of rare events.
    pub rare_pixels: [usize; RARE_THRESHOLDS.len()],
}

/// Runs the sampler axis.
pub fn run(quick: bool, cache: &Cache) -> Result<Vec<RowResult>> {
    let (mut rows, mut seeds) = rows(quick);
    // `--seeds=N` overrides the seed count, `--rows=A,B` keeps only those rows (by id).
    for arg in std::env::args() {
        if let Some(n) = arg.strip_prefix("--seeds=") {
            seeds = n
                .parse::<u32>()
                .ok()
                .filter(|&n| n >= 2)
                .ok_or_else(|| format!("--seeds={n}: expected a whole number of at least 2"))?;
        } else if let Some(list) = arg.strip_prefix("--rows=") {
            let wanted: Vec<&str> = list.split(',').map(str::trim).collect();
            if let Some(bad) = wanted.iter().find(|w| !rows.iter().any(|r| r.id == **w)) {
                let ids: Vec<&str> = rows.iter().map(|r| r.id).collect();
                return Err(format!("--rows: no row '{bad}' (rows: {})", ids.join(", ")).into());
            }
            rows.retain(|r| wanted.contains(&r.id));
        }
    }
    let mut out = Vec::new();
    for row in rows {
        println!(
            "{} ({}x{}, {SPP} spp, {seeds} seeds):",
            row.id, row.size.0, row.size.1
        );
        let path = root().join(row.path);
        let mut key = Fnv::default().bytes(&std::fs::read(&path)?);
        if row.path.contains("cornell") {
            for inc in ["CornellBox-Original.obj", "CornellBox-Original.mtl"] {
                key = key.bytes(&std::fs::read(path.with_file_name(inc))?);
            }
        }
        // The command line's light selection: the sampler is compared as a user renders.
        let selection = LightSelection::default();
        key = key.bytes(selection.to_string().as_bytes());
        let scene = load_file_selecting(&path, TriangleSampling::SolidAngle, row.size, selection)?;
        let refs = [
            reference(cache, key, &scene, &row, REF_SEEDS[0])?,
            reference(cache, key, &scene, &row, REF_SEEDS[1])?,
        ];
        let footprint =
            regions::with_emitter_margin(&regions::classify(&scene, row.size), row.size);
        let metric: Vec<usize> = (0..footprint.len())
            .filter(|&i| footprint[i] != regions::Footprint::Emitter)
            .collect();
        let ref_error = (
            rel_mse_masked(&refs[1].pixels, &refs[0].pixels, metric.iter().copied()) / 2.0,
            veach::image_io::compare(&refs[1], &refs[0])?.rel_mse / 2.0,
        );
        let rho = relative_sample_variance(&scene, &row, &refs[0], &metric)?;
        let rare: [Vec<usize>; RARE_THRESHOLDS.len()] = RARE_THRESHOLDS.map(|f| {
            let threshold = f * SPP as f64;
            metric
                .iter()
                .zip(&rho)
                .filter(|&(_, &r)| r > threshold)
                .map(|(&i, _)| i)
                .collect()
        });
        let _ = timed_render_with(&scene, strategy(&row), row.size, 2, 0, SamplerKind::Sobol);
        let mut measures = Vec::new();
        for seed in 1..=seeds as u64 {
            for (spp, sampler) in std::iter::once(SPP)
                .chain(CHART_SPP)
                .flat_map(|spp| SamplerKind::ALL.map(|k| (spp, k)))
            {
                let (film, cost) =
                    timed_render_with(&scene, strategy(&row), row.size, spp, seed, sampler);
                let img = image(&row, &film);
                measures.push(Measure {
                    row: row.id,
                    sampler,
                    spp,
                    seed,
                    seconds: cost.wall,
                    cpu_seconds: cost.cpu,
                    rel_mse: rel_mse_masked(&img.pixels, &refs[0].pixels, metric.iter().copied()),
                    rel_mse_image: veach::image_io::compare(&img, &refs[0])?.rel_mse,
                    rel_mse_rare: rare.each_ref().map(|set| {
                        rel_mse_masked(&img.pixels, &refs[0].pixels, set.iter().copied())
                            * set.len() as f64
                            / metric.len() as f64
                    }),
                });
            }
        }
        println!("  done (load {})", load_average());
        let r = RowResult {
            row,
            measures,
            ref_error,
            metric_pixels: metric.len(),
            rare_pixels: rare.each_ref().map(Vec::len),
        };
        for line in table_rows(&r).into_iter().chain(rare_rows(&r)) {
            println!("  {line}");
        }
        out.push(r);
    }
    Ok(out)
}

/// Per-sampler summary of a row: (median relMSE, mean relMSE, median image relMSE, mean image
/// relMSE, samples/s from the median CPU time).
fn summary(r: &RowResult, sampler: SamplerKind) -> [f64; 5] {
    let m: Vec<&Measure> = r
        .measures
        .iter()
        .filter(|m| m.sampler == sampler && m.spp == SPP)
        .collect();
    let rel: Vec<f64> = m.iter().map(|m| m.rel_mse).collect();
    let img: Vec<f64> = m.iter().map(|m| m.rel_mse_image).collect();
    let cpu: Vec<f64> = m.iter().map(|m| m.cpu_seconds).collect();
    let samples = (r.row.size.0 * r.row.size.1 * SPP) as f64;
    [
        median(&rel),
        crate::mean(&rel),
        median(&img),
        crate::mean(&img),
        samples / median(&cpu),
    ]
}

/// The markdown rows of one row result (two samplers and the ratio).
fn table_rows(r: &RowResult) -> Vec<String> {
    let s = summary(r, SamplerKind::Sobol);
    let i = summary(r, SamplerKind::Independent);
    let seeds = r.measures.iter().filter(|m| m.spp == SPP).count() / SamplerKind::ALL.len();
    let name = format!(
        "{} ({}×{}, {} metric pixels, {seeds} seeds)",
        r.row.id, r.row.size.0, r.row.size.1, r.metric_pixels
    );
    let line = |label: &str, v: [f64; 5]| {
        format!(
            "| {name} | {label} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3} |",
            v[0],
            v[1],
            v[2],
            v[3],
            v[4] / 1e6
        )
    };
    vec![
        line("independent", i),
        line("sobol", s),
        format!(
            "| | **sobol / independent** | **{:.3}** | {:.3} | {:.3} | {:.3} | {:.3} |",
            s[0] / i[0],
            s[1] / i[1],
            s[2] / i[2],
            s[3] / i[3],
            s[4] / i[4]
        ),
        format!(
            "| | reference error (relMSE(ref₁, ref₀)/2) | {:.2e} ({:.0}× below sobol) | | {:.2e} ({:.0}× below) | | |",
            r.ref_error.0,
            s[0] / r.ref_error.0,
            r.ref_error.1,
            s[2] / r.ref_error.1
        ),
    ]
}

/// The header of the table of [`rare_rows`].
const RARE_HEADER: &str = "| row | pixels of rare events (ρ > threshold) | share of independent's error | \
     share of sobol's error | sobol / independent there (means) | sobol / independent elsewhere \
     (means) | sobol / independent elsewhere (medians) |\n|---|---|---:|---:|---:|---:|---:|\n";

/// The markdown rows of where a row's error is (see "Where the error is"): per threshold of
/// [`RARE_THRESHOLDS`], the pixels of rare events, each sampler's share of its summed error
/// there, and the Sobol / independent ratios of the summed errors there and elsewhere, and of
/// the median over seeds elsewhere.
fn rare_rows(r: &RowResult) -> Vec<String> {
    let at = |sampler: SamplerKind| -> Vec<&Measure> {
        r.measures
            .iter()
            .filter(|m| m.sampler == sampler && m.spp == SPP)
            .collect()
    };
    let (s, i) = (at(SamplerKind::Sobol), at(SamplerKind::Independent));
    let total = |m: &[&Measure]| m.iter().map(|m| m.rel_mse).sum::<f64>();
    (0..RARE_THRESHOLDS.len())
        .map(|k| {
            let rare = |m: &[&Measure]| m.iter().map(|m| m.rel_mse_rare[k]).sum::<f64>();
            let rest_median = |m: &[&Measure]| {
                median(
                    &m.iter()
                        .map(|m| m.rel_mse - m.rel_mse_rare[k])
                        .collect::<Vec<_>>(),
                )
            };
            // No pixels of rare events: no ratio there.
            let there = if r.rare_pixels[k] == 0 {
                "—".to_string()
            } else {
                format!("{:.3}", rare(&s) / rare(&i))
            };
            format!(
                "| {} | ρ > {}: {} of {} | {:.3} | {:.3} | {there} | {:.3} | {:.3} |",
                r.row.id,
                RARE_THRESHOLDS[k] * SPP as f64,
                r.rare_pixels[k],
                r.metric_pixels,
                rare(&i) / total(&i),
                rare(&s) / total(&s),
                (total(&s) - rare(&s)) / (total(&i) - rare(&i)),
                rest_median(&s) / rest_median(&i),
            )
        })
        .collect()
}

/// Writes `samplers.csv` and `samplers-table.md` into `out`.
pub fn write(results: &[RowResult], out: &std::path::Path, header: &str) -> Result<()> {
    let mut csv = String::from(
        "row,sampler,spp,seed,seconds,cpu_seconds,rel_mse,rel_mse_image,\
         rel_mse_rare_n8,rel_mse_rare_n2,rel_mse_rare_2n\n",
    );
    for r in results {
        for m in &r.measures {
            csv += &format!(
                "{},{},{},{},{:.4},{:.4},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e}\n",
                m.row,
                m.sampler,
                m.spp,
                m.seed,
                m.seconds,
                m.cpu_seconds,
                m.rel_mse,
                m.rel_mse_image,
                m.rel_mse_rare[0],
                m.rel_mse_rare[1],
                m.rel_mse_rare[2]
            );
        }
    }
    std::fs::write(out.join("samplers.csv"), csv)?;
    let mut md = format!(
        "{header}\n\n| row | sampler | median relMSE | mean relMSE | median relMSE (whole image) \
         | mean relMSE (whole image) | M samples/s (CPU) |\n|---|---|---:|---:|---:|---:|---:|\n"
    );
    for r in results {
        for line in table_rows(r) {
            md += &line;
            md.push('\n');
        }
    }
    md += "\nWhere the error is (pixels of rare events; see the bench's module documentation):\n\n";
    md += RARE_HEADER;
    for r in results {
        for line in rare_rows(r) {
            md += &line;
            md.push('\n');
        }
    }
    std::fs::write(out.join("samplers-table.md"), md)?;
    let panels: Vec<crate::plot::Panel> = results.iter().map(panel).collect();
    crate::plot::convergence(&out.join("samplers-convergence"), &panels, true)
        .map_err(|e| format!("samplers-convergence: {e}"))?;
    println!(
        "wrote samplers.csv, samplers-table.md and samplers-convergence.{{png,svg}} into {}",
        out.display()
    );
    Ok(())
}

/// The chart panel of one row: per sampler, (median CPU seconds, median relMSE) over the seeds at
/// each spp of [`CHART_SPP`] and [`SPP`], by increasing spp; the slope −1 line through
/// independent's last point.
fn panel(r: &RowResult) -> crate::plot::Panel {
    let mut spps: Vec<u32> = CHART_SPP.iter().copied().chain([SPP]).collect();
    spps.sort_unstable();
    let curves = SamplerKind::ALL
        .iter()
        .enumerate()
        .map(|(color, &sampler)| crate::plot::Curve {
            label: sampler.to_string(),
            color,
            points: spps
                .iter()
                .map(|&spp| {
                    let m = || {
                        r.measures
                            .iter()
                            .filter(move |m| m.sampler == sampler && m.spp == spp)
                    };
                    let cpu: Vec<f64> = m().map(|m| m.cpu_seconds).collect();
                    let rel: Vec<f64> = m().map(|m| m.rel_mse).collect();
                    (median(&cpu), median(&rel))
                })
                .collect(),
        })
        .collect();
    crate::plot::Panel {
        title: format!("{} ({}×{})", r.row.id, r.row.size.0, r.row.size.1),
        curves,
        anchor: SamplerKind::ALL
            .iter()
            .position(|&k| k == SamplerKind::Independent)
            .unwrap_or(0),
    }
}
