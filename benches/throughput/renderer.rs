//! The `render` section of the throughput bench: samples/s of the whole renderer on veach-mis,
//! on 1 and 2 threads.

use crate::measure::{Report, loadavg, slow_group};
use crate::workloads::veach_mis;
use crate::{HEIGHT, RENDER_SPP, WIDTH};
use criterion::{Criterion, Throughput};
use veach::integrator::{Balance, DirectLighting, RenderSettings, render};

pub(crate) fn bench_render(c: &mut Criterion, rep: &mut Report) {
    let (scene, camera) = veach_mis();
    let estimator = DirectLighting {
        weight: Balance,
        light_samples: 1,
        bsdf_samples: 1,
    };
    let settings = RenderSettings {
        sampler: veach::sampling::SamplerKind::Independent,
        // what `veach render` accumulates by default: the image only
        layers: veach::integrator::FilmLayers::IMAGE,
        part: veach::integrator::Part::WHOLE,
        width: WIDTH,
        height: HEIGHT,
        spp: RENDER_SPP,
        time_limit: None,
        seed: 0,
        pass_spp: 1,
    };
    let pools: Vec<(usize, rayon::ThreadPool)> = [1, 2]
        .into_iter()
        .map(|n| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .expect("thread pool");
            (n, pool)
        })
        .collect();
    let pixel_samples = WIDTH as u64 * HEIGHT as u64 * RENDER_SPP as u64;
    let run = |pool: &rayon::ThreadPool| {
        pool.install(|| render(&scene, &camera, &estimator, &settings, None, &|_| {}))
    };
    if rep.explicit {
        let mut rates = Vec::new();
        let mut cpu_rates = Vec::new();
        for (n, pool) in &pools {
            let load = loadavg();
            let t = rep.time(true, || run(pool));
            assert_eq!(t.out.spp, RENDER_SPP);
            let rate = pixel_samples as f64 / t.wall;
            let cpu_rate = pixel_samples as f64 / t.proc_cpu;
            rep.line(format!(
                "render veach-mis {WIDTH}x{HEIGHT} {RENDER_SPP} spp balance 1+1, {n} thread(s): \
                 {:.3} s, {:.3} M pixel samples/s = {:.3} M direct-lighting samples/s; \
                 {:.3} M pixel samples per CPU-second (all threads), {:.2} cores busy \
                 (runs: {}) (loadavg {load})",
                t.wall,
                rate / 1e6,
                2.0 * rate / 1e6,
                cpu_rate / 1e6,
                t.proc_cpu / t.wall,
                t.walls
                    .iter()
                    .map(|w| format!("{w:.3}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            rep.value(&format!("render_{n}thread_msamples"), rate / 1e6);
            rep.value(&format!("render_{n}thread_cpu_msamples"), cpu_rate / 1e6);
            rates.push(rate);
            cpu_rates.push(cpu_rate);
        }
        let ratio = rates[1] / rates[0];
        // Work per sample at 2 threads vs 1: the scaling two idle cores would give.
        let ideal = 2.0 * cpu_rates[1] / cpu_rates[0];
        rep.line(format!(
            "render scaling 2 threads / 1 thread: {ratio:.3} by wall time; {ideal:.3} from CPU \
             time per sample (what two otherwise idle cores would give)"
        ));
        rep.value("render_scaling", ratio);
        rep.value("render_scaling_cpu", ideal);
    }
    let mut g = slow_group(c, "render", 10);
    g.throughput(Throughput::Elements(pixel_samples));
    for (n, pool) in &pools {
        g.bench_function(format!("veach_mis_{WIDTH}x{HEIGHT}/{n}threads"), |b| {
            b.iter(|| run(pool))
        });
    }
    g.finish();
}
