//! # Cost of drawing numbers through each sampler
//!
//! ```text
//! cargo bench -p veach-sampling --bench sampler
//! ```
//!
//! * `sample_2d/<sampler>`: one `sample_2d` of the LIGHT_POINT use on an existing sampler
//!   (draw `j` of 300, so the point number is `s · 300 + j`), over a rotating `j`.
//! * `pixel_sample/<sampler>`: what a direct-lighting pixel sample with one light and one BSDF
//!   sample asks for: `for_sample`, then the camera jitter, light selection, point on the light,
//!   lobe choice and BSDF direction (two 1-D and three 2-D draws).
//!
//! Criterion's time per iteration is the number to read (ns per draw, ns per pixel sample).

use criterion::{Criterion, black_box};
use veach_sampling::{Draw, IndependentSampler, PixelSampler, SampleKey, SobolSampler, dims};

fn key(index: u32) -> SampleKey {
    SampleKey {
        seed: 7,
        x: 123,
        y: 45,
        width: 640,
        height: 480,
        index,
    }
}

fn sample_2d<S: PixelSampler>(c: &mut Criterion, name: &str) {
    let mut s = S::for_sample(&key(17));
    let mut j = 0u32;
    c.bench_function(&format!("sample_2d/{name}"), |b| {
        b.iter(|| {
            j = if j == 299 { 0 } else { j + 1 };
            s.sample_2d(black_box(Draw::new(dims::LIGHT_POINT, j, 300)))
        })
    });
}

fn pixel_sample<S: PixelSampler>(c: &mut Criterion, name: &str) {
    let mut index = 0u32;
    c.bench_function(&format!("pixel_sample/{name}"), |b| {
        b.iter(|| {
            index = index.wrapping_add(1);
            let mut s = S::for_sample(&key(black_box(index)));
            let cam = s.sample_2d(Draw::once(dims::CAMERA));
            let sel = s.sample_1d(Draw::once(dims::LIGHT_SELECT));
            let lp = s.sample_2d(Draw::once(dims::LIGHT_POINT));
            let lobe = s.sample_1d(Draw::once(dims::BSDF_LOBE));
            let dir = s.sample_2d(Draw::once(dims::BSDF_DIRECTION));
            cam + lp + dir + glam::Vec2::splat(sel + lobe)
        })
    });
}

fn benches(c: &mut Criterion) {
    sample_2d::<IndependentSampler>(c, "independent");
    sample_2d::<SobolSampler>(c, "sobol");
    pixel_sample::<IndependentSampler>(c, "independent");
    pixel_sample::<SobolSampler>(c, "sobol");
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    benches(&mut c);
    c.final_summary();
}
