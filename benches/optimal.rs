//! # Optimal MIS against the balance heuristic (Kondapaneni et al. 2019)
//!
//! ```text
//! cargo bench --bench optimal              # 160 × 90, 64 spp, 8 seeds (~6 min on 2 cores)
//! cargo bench --bench optimal -- --quick   # 96 × 54, 32 spp, 4 seeds
//! ```
//!
//! On `assets/veach-mis` (the lecture's plates, direct lighting, 1 + 1 samples per shading
//! point, the independent sampler for every row so that only the weights differ) it renders, for
//! each seed:
//!
//! * `balance`: the balance heuristic;
//! * `optimal, … cross-fitted α`: optimal MIS with α per pixel cross-fitted from the pixel's
//!   own samples (`render_optimal(.., None, ..)`, what `veach render --mis optimal` does: each
//!   of `OPTIMAL_FOLDS` folds of the samples weighted by the α of the others);
//! * `optimal, … oracle α`: optimal MIS with α from a pilot of `ORACLE_SPP` samples per pixel of
//!   another seed (`estimate_alpha`): the bound that a well-estimated α reaches. The pilot's
//!   cost is not in its time;
//!
//! each with one light group (the paper's two techniques, α_L p_L + α_B p_B) and with one group
//! per light (the scene's four spheres: α_l P(l) p_l per light, + α_B p_B),
//!
//! and reports relMSE against a converged reference (balance, Sobol, `REFERENCE_SPP`, seed 1000:
//! another estimator, sampler and seed than the rows measured), image-wide and over the pixels
//! whose centre ray sees no emitter, the wall time of each render, and the efficiency
//! 1 / (relMSE · seconds). Medians over the seeds; the per-seed ratio to balance is a paired
//! comparison (same seed, same camera rays). The reference is cached in
//! `target/veach-bench/optimal-ref-<w>x<h>-<spp>.exr`.

use std::path::Path;
use std::time::Instant;
use veach::TracedScene;
use veach::glam::Vec3;
use veach::image_io::{read_exr, write_exr};
use veach::integrator::{
    DirectLighting, DirectScene, LIGHT_GROUPS, OptimalWeight, PinholeCamera, RenderSettings,
    Strategy, WeightKind, estimate_alpha, render_optimal, render_strategy,
};
use veach::sampling::SamplerKind;
use veach::scene::{LoadOptions, load};

const REFERENCE_SPP: u32 = 8192;
const ORACLE_SPP: u32 = 1024;

fn rel_mse(x: &[Vec3], r: &[Vec3], keep: &[bool]) -> f64 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for ((a, b), k) in x.iter().zip(r).zip(keep) {
        if !k {
            continue;
        }
        for c in 0..3 {
            let (a, b) = (a[c] as f64, b[c] as f64);
            sum += (a - b) * (a - b) / (b * b + 0.01);
        }
        n += 3;
    }
    sum / n.max(1) as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn settings(w: u32, h: u32, spp: u32, seed: u64, sampler: SamplerKind) -> RenderSettings {
    RenderSettings {
        width: w,
        height: h,
        spp,
        seed,
        pass_spp: spp.min(16),
        sampler,
        ..RenderSettings::default()
    }
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let (w, h, spp, seeds) = if quick {
        (96, 54, 32, 4u64)
    } else {
        (160, 90, 64, 8u64)
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("assets/veach-mis/scene.toml");
    let options = LoadOptions {
        default_aspect: w as f32 / h as f32,
        ..LoadOptions::default()
    };
    let scene = load(&path, &options).expect("load assets/veach-mis");
    let cam = &scene.cameras[0];
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov).expect("camera");
    let traced = TracedScene::new(scene).expect("bvh");
    let quiet = |_| {};

    // The reference: balance, Sobol, seed 1000.
    let cache = root.join(format!(
        "target/veach-bench/optimal-ref-{w}x{h}-{REFERENCE_SPP}.exr"
    ));
    let reference = match read_exr(&cache) {
        Ok(img) if img.width == w as usize && img.height == h as usize => img.pixels,
        _ => {
            eprintln!("rendering the reference ({REFERENCE_SPP} spp)…");
            let balance = Strategy::Multi {
                weight: WeightKind::Balance,
                light_samples: 1,
                bsdf_samples: 1,
            };
            let s = settings(w, h, REFERENCE_SPP, 1000, SamplerKind::Sobol);
            let film = render_strategy(&traced, &camera, balance, &s, None, &quiet);
            let img = film.mean();
            std::fs::create_dir_all(cache.parent().unwrap()).ok();
            let info =
                veach::image_io::RenderInfo::new("assets/veach-mis", REFERENCE_SPP, 1000, balance);
            write_exr(&cache, w as usize, h as usize, &img, None, &[], &info).expect("write ref");
            img
        }
    };

    // Pixels whose centre ray sees no emitter.
    let keep: Vec<bool> = (0..w * h)
        .map(|k| {
            let (x, y) = (k % w, k / w);
            let d = camera.direction(x as f32 + 0.5, y as f32 + 0.5, w, h);
            traced
                .intersect(camera.origin(), d)
                .is_none_or(|hit| hit.light.is_none())
        })
        .collect();
    let all = vec![true; (w * h) as usize];

    // One light group (the paper's two-technique form α_L p_L + α_B p_B) and one group per
    // light (the scene's four spheres: α_l P(l) p_l per light + α_B p_B).
    let arms = [1u32, LIGHT_GROUPS as u32].map(|groups| DirectLighting {
        weight: OptimalWeight::with_light_groups(groups),
        light_samples: 1,
        bsdf_samples: 1,
    });
    let balance = Strategy::Multi {
        weight: WeightKind::Balance,
        light_samples: 1,
        bsdf_samples: 1,
    };
    let names = [
        "balance",
        "optimal, one light group, cross-fitted α",
        "optimal, one light group, oracle α",
        "optimal, per light, cross-fitted α",
        "optimal, per light, oracle α",
    ];
    // rows[strategy] = per seed (relMSE image, relMSE no-emitter, seconds)
    let mut rows: Vec<Vec<(f64, f64, f64)>> = vec![Vec::new(); names.len()];
    for seed in 1..=seeds {
        let s = settings(w, h, spp, seed, SamplerKind::Independent);
        let t = Instant::now();
        let b = render_strategy(&traced, &camera, balance, &s, None, &quiet).mean();
        let mut images = vec![(b, t.elapsed().as_secs_f64())];
        for estimator in &arms {
            let t = Instant::now();
            let o = render_optimal(&traced, &camera, estimator, &s, None, None, &quiet).mean();
            images.push((o, t.elapsed().as_secs_f64()));
            let pilot = settings(w, h, ORACLE_SPP, 5000 + seed, SamplerKind::Independent);
            let alpha = estimate_alpha(&traced, &camera, estimator, &pilot);
            let t = Instant::now();
            let oracle =
                render_optimal(&traced, &camera, estimator, &s, Some(&alpha), None, &quiet).mean();
            images.push((oracle, t.elapsed().as_secs_f64()));
        }
        for (k, (img, secs)) in images.into_iter().enumerate() {
            rows[k].push((
                rel_mse(&img, &reference, &all),
                rel_mse(&img, &reference, &keep),
                secs,
            ));
        }
        let last: Vec<String> = rows
            .iter()
            .zip(names)
            .map(|(r, n)| format!("{n} {:.5}", r[r.len() - 1].0))
            .collect();
        eprintln!("seed {seed}: relMSE {}", last.join(", "));
    }
    println!(
        "\nassets/veach-mis {w}x{h}, {spp} spp, 1 + 1, independent sampler, {seeds} seeds (medians); reference: balance, Sobol, {REFERENCE_SPP} spp, seed 1000\n"
    );
    println!(
        "| strategy | relMSE (image) | ratio to balance | relMSE (no emitter seen) | ratio | seconds | efficiency 1/(relMSE·s) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|");
    for (k, name) in names.iter().enumerate() {
        let r = &rows[k];
        let ratio_img = median(r.iter().zip(&rows[0]).map(|(a, b)| a.0 / b.0).collect());
        let ratio_keep = median(r.iter().zip(&rows[0]).map(|(a, b)| a.1 / b.1).collect());
        let rel = median(r.iter().map(|x| x.0).collect());
        let secs = median(r.iter().map(|x| x.2).collect());
        let eff = median(r.iter().map(|x| 1.0 / (x.0 * x.2)).collect());
        println!(
            "| {name} | {rel:.5} | {ratio_img:.3} | {:.5} | {ratio_keep:.3} | {secs:.2} | {eff:.0} |",
            median(r.iter().map(|x| x.1).collect())
        );
    }
}
