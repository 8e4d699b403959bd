//! What the benchmark writes: the CSV files, the charts, the region masks and the markdown
//! tables (medians over seeds).

use crate::plot::{self, Bar, Bars, Curve, Panel};
use crate::{BASELINE, Budget, Result, SceneResult, all_strategy_ids, median, strategies_for};
use std::fmt::Write as _;
use std::path::Path;

/// The files a full run copies into `docs/`.
pub const DOC_FILES: [&str; 6] = [
    "variance-convergence.png",
    "variance-convergence.svg",
    "variance-efficiency.png",
    "variance-efficiency.svg",
    "variance-regions.png",
    "variance-table.md",
];

/// How the run went.
pub struct RunInfo {
    /// Its sizes.
    pub budget: Budget,
    /// Rayon threads.
    pub threads: usize,
    /// `/proc/loadavg` (1, 5, 15 min) at the start.
    pub load_before: String,
    /// … and at the end of the measurements.
    pub load_after: String,
    /// Wall time of the whole run until the report.
    pub seconds: f64,
    /// References rendered (not found in the cache).
    pub references_rendered: u32,
    /// Wall time spent rendering them.
    pub reference_seconds: f64,
}

/// Medians over seeds of one (scene, strategy) at one spp.
#[derive(Clone, Copy, Debug)]
pub struct Point {
    /// Samples per pixel.
    pub spp: u32,
    /// Median render time.
    pub seconds: f64,
    /// Median render CPU time.
    pub cpu_seconds: f64,
    /// Median relMSE (emitter pixels excluded).
    pub rel_mse: f64,
    /// Median whole-image relMSE.
    pub rel_mse_image: f64,
    /// Median of the per-seed efficiencies 1/(relMSE × seconds).
    pub efficiency: f64,
    /// Total non-finite samples over the seeds.
    pub nonfinite: u64,
}

/// The per-spp medians of `strategy` on `scene`.
pub fn points(scene: &SceneResult, strategy: &str, spps: &[u32]) -> Vec<Point> {
    spps.iter()
        .filter_map(|&spp| {
            let s: Vec<_> = scene
                .samples
                .iter()
                .filter(|s| s.strategy == strategy && s.spp == spp)
                .collect();
            if s.is_empty() {
                return None;
            }
            let pick = |f: &dyn Fn(&crate::Sample) -> f64| -> f64 {
                median(&s.iter().map(|x| f(x)).collect::<Vec<_>>())
            };
            Some(Point {
                spp,
                seconds: pick(&|x| x.seconds),
                cpu_seconds: pick(&|x| x.cpu_seconds),
                rel_mse: pick(&|x| x.rel_mse),
                rel_mse_image: pick(&|x| x.rel_mse_image),
                efficiency: pick(&|x| 1.0 / (x.rel_mse * x.seconds)),
                nonfinite: s.iter().map(|x| x.nonfinite).sum(),
            })
        })
        .collect()
}

/// What a paired comparison divides: the baseline's `cost(sample) × relMSE` by the strategy's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Efficiency with wall time.
    Wall,
    /// Efficiency with CPU time.
    Cpu,
    /// relMSE at equal spp (cost ignored).
    Spp,
}

impl Measure {
    fn cost(self, seconds: f64, cpu_seconds: f64) -> f64 {
        match self {
            Measure::Wall => seconds,
            Measure::Cpu => cpu_seconds,
            Measure::Spp => 1.0,
        }
    }
}

/// The efficiency of `strategy` divided by the baseline's **at the same seed** and `spp`
/// (`measure` says which cost; `Spp` compares relMSE alone): median, min and max over the
/// seeds. The 1 + 1 strategies draw the same light and BSDF samples for a seed (only their
/// weights differ), so for them these ratios are paired comparisons, far less noisy than a
/// ratio of independent medians.
pub fn paired_ratio(
    scene: &SceneResult,
    strategy: &str,
    spp: u32,
    measure: Measure,
) -> Option<Bar> {
    let badness = |id: &str, seed: u64| {
        scene
            .samples
            .iter()
            .find(|s| s.strategy == id && s.spp == spp && s.seed == seed)
            .map(|s| s.rel_mse * measure.cost(s.seconds, s.cpu_seconds))
    };
    let ratios: Vec<f64> = scene
        .samples
        .iter()
        .filter(|s| s.strategy == strategy && s.spp == spp)
        .filter_map(|s| Some(badness(BASELINE, s.seed)? / badness(strategy, s.seed)?))
        .filter(|x| x.is_finite())
        .collect();
    bar(&ratios)
}

/// Median, min and max of `values`; None if empty.
fn bar(values: &[f64]) -> Option<Bar> {
    if values.is_empty() {
        return None;
    }
    Some(Bar {
        median: median(values),
        min: values.iter().copied().fold(f64::INFINITY, f64::min),
        max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// Least-squares slope of ln relMSE against ln spp over the points with spp ≥ 4.
pub fn slope(points: &[Point]) -> f64 {
    let xy: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.spp >= 4 && p.rel_mse > 0.0)
        .map(|p| ((p.spp as f64).ln(), p.rel_mse.ln()))
        .collect();
    let n = xy.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let (mx, my) = (
        xy.iter().map(|p| p.0).sum::<f64>() / n,
        xy.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

fn write_csvs(results: &[SceneResult], out: &Path) -> Result<()> {
    let mut csv = String::from(
        "scene,strategy,spp,seed,seconds,rel_mse,rel_mse_image,nonfinite,cpu_seconds\n",
    );
    for r in results {
        for s in &r.samples {
            writeln!(
                csv,
                "{},{},{},{},{:.6},{:.6e},{:.6e},{},{:.6}",
                s.scene,
                s.strategy,
                s.spp,
                s.seed,
                s.seconds,
                s.rel_mse,
                s.rel_mse_image,
                s.nonfinite,
                s.cpu_seconds
            )?;
        }
    }
    std::fs::write(out.join("variance.csv"), csv)?;

    let mut csv =
        String::from("scene,strategy,plate_alpha,light_radius,pixels,spp,seed,seconds,rel_mse\n");
    for r in results {
        let Some((regions, samples)) = &r.regions else {
            continue;
        };
        for s in samples {
            for (region, rel) in regions.regions.iter().zip(&s.rel_mse) {
                writeln!(
                    csv,
                    "{},{},{},{},{},{},{},{:.6},{:.6e}",
                    r.spec.id,
                    s.strategy,
                    regions.plates[region.plate].alpha,
                    regions.lights[region.light].radius,
                    region.pixels.len(),
                    r.samples.iter().map(|x| x.spp).max().unwrap_or(0),
                    s.seed,
                    s.seconds,
                    rel
                )?;
            }
        }
    }
    std::fs::write(out.join("regions.csv"), csv)?;
    Ok(())
}

/// A number with 3 significant digits, in scientific notation when small or large.
fn sig(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v == 0.0 {
        "0".into()
    } else if (0.01..10_000.0).contains(&v.abs()) {
        let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.2e}")
    }
}

/// Per-region efficiency of `strategy` relative to the baseline, seed by seed (paired, see
/// [`paired_ratio`]), median over the seeds; one value per region.
fn region_ratios(scene: &SceneResult, strategy: &str) -> Option<Vec<f64>> {
    let (regions, samples) = scene.regions.as_ref()?;
    let pairs: Vec<_> = samples
        .iter()
        .filter(|s| s.strategy == strategy)
        .filter_map(|s| {
            let b = samples
                .iter()
                .find(|b| b.strategy == BASELINE && b.seed == s.seed)?;
            Some((s, b))
        })
        .collect();
    if pairs.is_empty() {
        return None;
    }
    Some(
        (0..regions.regions.len())
            .map(|i| {
                let v: Vec<f64> = pairs
                    .iter()
                    .map(|(s, b)| (b.rel_mse[i] * b.seconds) / (s.rel_mse[i] * s.seconds))
                    .filter(|x| x.is_finite())
                    .collect();
                median(&v)
            })
            .collect(),
    )
}

/// Per-region medians at the largest spp: (relMSE per region, seconds) for `strategy`.
fn region_medians(scene: &SceneResult, strategy: &str) -> Option<(Vec<f64>, f64)> {
    let (regions, samples) = scene.regions.as_ref()?;
    let s: Vec<_> = samples.iter().filter(|s| s.strategy == strategy).collect();
    if s.is_empty() {
        return None;
    }
    let rel = (0..regions.regions.len())
        .map(|i| median(&s.iter().map(|x| x.rel_mse[i]).collect::<Vec<_>>()))
        .collect();
    let secs = median(&s.iter().map(|x| x.seconds).collect::<Vec<_>>());
    Some((rel, secs))
}

fn markdown(results: &[SceneResult], run: &RunInfo) -> Result<String> {
    let b = &run.budget;
    let spps = b.spp_sequence();
    let ids = all_strategy_ids();
    let mut md = String::new();
    writeln!(md, "# Variance benchmark ({} run)\n", b.name)?;
    writeln!(
        md,
        "Written by `cargo bench --bench variance{}` (`benches/variance.rs` documents the \
         workload). {} rayon threads; load average (1, 5, 15 min) {} at the start, {} at the end \
         (the machine was shared); {:.0} s in all, of which {:.0} s rendered the {} references \
         that were not cached yet.\n",
        if b.name == "quick" { " -- --quick" } else { "" },
        run.threads,
        run.load_before,
        run.load_after,
        run.seconds,
        run.reference_seconds,
        run.references_rendered
    )?;
    writeln!(
        md,
        "Strategies: `bsdf` 0 + 1, `light` 1 + 0, `mean`/`balance`/`power2`/`max`/`cutoff0.1` \
         1 + 1 with that MIS weight, `onesample` one-sample balance with c = 0.5; `-area`: \
         emissive triangles sampled by area instead of solid angle. spp {}…{}, seeds 1…{}, \
         references: MIS balance 1 + 1 at {} spp. relMSE = mean of (x − r)²/(r² + 0.01) over \
         the pixels not within one pixel of an emitter seen directly; efficiency = 1/(relMSE × render seconds); \
         medians over seeds. Where the range over the seeds is wider than the difference \
         between two strategies, this run does not resolve that difference.\n",
        spps[0], b.spp_max, b.seeds, b.ref_spp
    )?;

    // Efficiency tables, one per scene.
    for r in results {
        writeln!(
            md,
            "## {}: efficiency at {} spp\n\n{}×{} pixels, {} of them in the metric. relMSE and \
             times: medians over the seeds. \"vs balance\": the efficiency divided by the \
             balance heuristic's at the same seed (> 1: better), median and (range) over the \
             seeds, with wall time (the efficiency defined above) and with the process's CPU \
             time (less disturbed by other load on the machine). \"relMSE vs balance\": \
             relMSE_balance / relMSE at the same seed and spp, cost ignored — for the 1 + 1 \
             strategies, which trace the same rays, the cleanest comparison of the weights.\n",
            r.spec.id, b.spp_max, r.size.0, r.size.1, r.metric_pixels
        )?;
        writeln!(
            md,
            "| strategy | relMSE | wall s | CPU s | efficiency | vs balance (wall) | vs balance \
             (CPU) | relMSE vs balance |\n|---|---:|---:|---:|---:|---:|---:|---:|"
        )?;
        let range = |q: Option<Bar>| match q {
            Some(q) => format!("{} ({}–{})", sig(q.median), sig(q.min), sig(q.max)),
            None => "–".into(),
        };
        for id in strategies_for(&r.spec).iter().map(|s| s.id) {
            let Some(p) = points(r, id, &spps).last().copied() else {
                continue;
            };
            writeln!(
                md,
                "| `{id}` | {} | {} | {} | {} | {} | {} | {} |",
                sig(p.rel_mse),
                sig(p.seconds),
                sig(p.cpu_seconds),
                sig(p.efficiency),
                range(paired_ratio(r, id, b.spp_max, Measure::Wall)),
                range(paired_ratio(r, id, b.spp_max, Measure::Cpu)),
                range(paired_ratio(r, id, b.spp_max, Measure::Spp)),
            )?;
        }
        writeln!(md)?;
    }

    // Convergence slopes and whole-image numbers.
    writeln!(
        md,
        "## Convergence\n\nSlope of ln relMSE against ln spp (spp ≥ 4; −1 for an unbiased \
         estimator, flatter where the reference's own noise or a bias shows), the whole-image \
         relMSE at {} spp (`veach::image_io::compare`, emitter pixels included) and the \
         non-finite samples the film discarded (all seeds and spp).\n",
        b.spp_max
    )?;
    let mut header = String::from("| strategy |");
    let mut rule = String::from("|---|");
    for r in results {
        write!(
            header,
            " {0} slope | {0} image relMSE | {0} non-finite |",
            r.spec.id
        )?;
        rule += "---:|---:|---:|";
    }
    writeln!(md, "{header}\n{rule}")?;
    for id in &ids {
        let mut row = format!("| `{id}` |");
        let mut any = false;
        for r in results {
            let p = points(r, id, &spps);
            match p.last() {
                Some(last) => {
                    any = true;
                    let nonfinite: u64 = p.iter().map(|x| x.nonfinite).sum();
                    write!(
                        row,
                        " {:.2} | {} | {} |",
                        slope(&p),
                        sig(last.rel_mse_image),
                        nonfinite
                    )?;
                }
                None => row += " | | |",
            }
        }
        if any {
            writeln!(md, "{row}")?;
        }
    }

    // Regions.
    for r in results {
        let Some((regions, _)) = &r.regions else {
            continue;
        };
        let strategies: Vec<&str> = strategies_for(&r.spec).iter().map(|s| s.id).collect();
        let medians: Vec<(&str, Vec<f64>, f64)> = strategies
            .iter()
            .filter_map(|id| region_medians(r, id).map(|(rel, s)| (*id, rel, s)))
            .collect();
        if !medians.iter().any(|m| m.0 == BASELINE) {
            continue;
        }
        writeln!(
            md,
            "\n## {} per region: relMSE at {} spp\n\nRegion (plate α, light radius r): the \
             pixels whose 4×4 footprint rays all hit that plate and where that light's \
             per-light reference ({} spp) is the largest and at least half of the full \
             reference; \"mean r\" is the region's mean reference radiance. Σ per-light / full reference over the plate pixels: {:.4}. The lowest \
             relMSE of each row is in bold. See `variance-regions.png` for the masks (red, \
             green, blue, yellow: r = {}).\n",
            r.spec.id,
            b.spp_max,
            b.light_ref_spp,
            regions.energy_ratio,
            regions
                .lights
                .iter()
                .map(|l| l.radius.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )?;
        let header: String = medians.iter().map(|m| format!(" `{}` |", m.0)).collect();
        let rule: String = medians.iter().map(|_| "---:|").collect();
        writeln!(
            md,
            "| plate α | light r | pixels | mean r |{header}\n|---:|---:|---:|---:|{rule}"
        )?;
        for (i, region) in regions.regions.iter().enumerate() {
            let best = medians.iter().map(|m| m.1[i]).fold(f64::INFINITY, f64::min);
            let cells: String = medians
                .iter()
                .map(|m| {
                    if region.pixels.is_empty() {
                        " – |".to_owned()
                    } else if m.1[i] == best {
                        format!(" **{}** |", sig(m.1[i]))
                    } else {
                        format!(" {} |", sig(m.1[i]))
                    }
                })
                .collect();
            writeln!(
                md,
                "| {} | {} | {} | {} |{cells}",
                regions.plates[region.plate].alpha,
                regions.lights[region.light].radius,
                region.pixels.len(),
                sig(region.mean_reference)
            )?;
        }
        writeln!(
            md,
            "\n## {} per region: efficiency relative to balance\n\n(relMSE_balance × \
             t_balance) / (relMSE × t) at {} spp, t the whole image's render time, computed \
             seed by seed (paired) and then the median over the seeds. Below 1: worse than \
             balance in that region.\n",
            r.spec.id, b.spp_max
        )?;
        writeln!(md, "| plate α | light r |{header}\n|---:|---:|{rule}")?;
        let ratios: Vec<Option<Vec<f64>>> = medians.iter().map(|m| region_ratios(r, m.0)).collect();
        for (i, region) in regions.regions.iter().enumerate() {
            let cells: String = ratios
                .iter()
                .map(|ratio| match ratio {
                    Some(v) if !region.pixels.is_empty() => format!(" {} |", sig(v[i])),
                    _ => " – |".to_owned(),
                })
                .collect();
            writeln!(
                md,
                "| {} | {} |{cells}",
                regions.plates[region.plate].alpha, regions.lights[region.light].radius
            )?;
        }
    }
    Ok(md)
}

fn charts(results: &[SceneResult], run: &RunInfo, out: &Path, png_text: bool) -> Result<()> {
    let spps = run.budget.spp_sequence();
    let ids = all_strategy_ids();
    let panels: Vec<Panel> = results
        .iter()
        .map(|r| {
            let curves: Vec<Curve> = strategies_for(&r.spec)
                .iter()
                .map(|s| Curve {
                    label: s.id.to_owned(),
                    color: ids.iter().position(|i| *i == s.id).unwrap_or(0),
                    points: points(r, s.id, &spps)
                        .iter()
                        .map(|p| (p.seconds, p.rel_mse))
                        .collect(),
                })
                .collect();
            let anchor = curves.iter().position(|c| c.label == BASELINE).unwrap_or(0);
            Panel {
                title: format!(
                    "{} {}×{}, spp 1…{}",
                    r.spec.id, r.size.0, r.size.1, run.budget.spp_max
                ),
                curves,
                anchor,
            }
        })
        .collect();
    plot::convergence(&out.join("variance-convergence"), &panels, png_text)?;

    let bars = Bars {
        strategies: ids.iter().map(|s| s.to_string()).collect(),
        scenes: results
            .iter()
            .map(|r| {
                let values = ids
                    .iter()
                    .map(|id| paired_ratio(r, id, run.budget.spp_max, Measure::Wall))
                    .collect();
                (r.spec.id.to_owned(), values)
            })
            .collect(),
    };
    plot::efficiency(&out.join("variance-efficiency"), &bars, png_text)?;

    for r in results {
        if let Some((regions, _)) = &r.regions {
            // The reference above the masks, each enlarged 4× (nearest neighbour).
            const SCALE: usize = 4;
            let (w, h) = (r.size.0 as usize, r.size.1 as usize);
            let mut picture = Vec::with_capacity(w * h * 2 * SCALE * SCALE);
            for img in [&r.reference.pixels, &regions.mask_image()] {
                for y in 0..h * SCALE {
                    for x in 0..w * SCALE {
                        picture.push(img[(y / SCALE) * w + x / SCALE]);
                    }
                }
            }
            veach::image_io::write_png(
                &out.join("variance-regions.png"),
                w * SCALE,
                2 * h * SCALE,
                &picture,
                0.0,
            )?;
        }
    }
    Ok(())
}

/// Writes the CSVs, the charts, the masks and the markdown table into `out`, and prints the
/// table.
pub fn write_all(results: &[SceneResult], run: &RunInfo, out: &Path, png_text: bool) -> Result<()> {
    write_csvs(results, out)?;
    charts(results, run, out, png_text)?;
    let md = markdown(results, run)?;
    std::fs::write(out.join("variance-table.md"), &md)?;
    println!("\n{md}");
    Ok(())
}
