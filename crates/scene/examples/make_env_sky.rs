//! Writes the procedural environment map `assets/env/sky.hdr`: a 256 × 128 equirectangular
//! Radiance HDR of a clear sky (blue zenith to a pale horizon), a dim ground below the horizon
//! and a small sun, in veach's direction convention (image centre along +X, top row along +Y;
//! see `veach_lights::EnvironmentMap`).
//!
//! ```sh
//! cargo run -p veach-scene --release --example make_env_sky -- assets/env/sky.hdr
//! ```
//!
//! The sun: centre at elevation 35° above the horizon, azimuth φ = −60° (from +X toward +Z, so
//! toward (0.5, ·, −0.866): ahead and to the right of a camera looking along −Z), angular
//! radius 2.5°, radiance 2000 (white): its irradiance on a surface facing it is ≈ 11.9 W/m²,
//! five times the rest of the sky's irradiance on the ground plane, ≈ 2.4 W/m² (both measured
//! by `crates/scene/tests/env_map.rs`, `committed_sky_asset`).

use std::f64::consts::PI;
use std::io::BufWriter;

use image::Rgb;
use image::codecs::hdr::HdrEncoder;

const WIDTH: usize = 256;
const HEIGHT: usize = 128;
/// Sun elevation, azimuth and angular radius (degrees), and radiance.
const SUN_ELEVATION: f64 = 35.0;
const SUN_AZIMUTH: f64 = -60.0;
const SUN_RADIUS: f64 = 2.5;
const SUN_RADIANCE: f32 = 2000.0;

/// Radiance seen along the unit direction `d` (glTF frame, +Y up).
fn sky(d: [f64; 3]) -> [f32; 3] {
    let (e, a) = (SUN_ELEVATION.to_radians(), SUN_AZIMUTH.to_radians());
    let sun = [e.cos() * a.cos(), e.sin(), e.cos() * a.sin()];
    let cos_to_sun = d[0] * sun[0] + d[1] * sun[1] + d[2] * sun[2];
    if cos_to_sun >= SUN_RADIUS.to_radians().cos() {
        return [SUN_RADIANCE; 3];
    }
    let y = d[1];
    if y < 0.0 {
        // Ground: a dim warm grey, darker toward the nadir.
        let t = (-y).powf(0.5) as f32;
        let g = 0.25 - 0.1 * t;
        return [g * 1.0, g * 0.9, g * 0.75];
    }
    // Sky: pale at the horizon, blue at the zenith, brighter toward the sun (a simple
    // glow, not a physical model).
    let t = y.powf(0.4) as f32;
    let glow = (8.0 * (cos_to_sun - 1.0)).exp() as f32;
    let horizon = [1.3f32, 1.35, 1.4];
    let zenith = [0.25f32, 0.45, 1.0];
    let mut c = [0f32; 3];
    for i in 0..3 {
        c[i] = horizon[i] * (1.0 - t) + zenith[i] * t + 1.5 * glow * [1.0, 0.9, 0.7][i];
    }
    c
}

fn main() {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "assets/env/sky.hdr".to_owned());
    // Each texel is the mean of 4 × 4 stratified directions within it (so the sun's edge is
    // antialiased).
    let n = 4;
    let mut pixels = Vec::with_capacity(WIDTH * HEIGHT);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            let mut acc = [0f64; 3];
            for j in 0..n {
                for i in 0..n {
                    let u = (x as f64 + (i as f64 + 0.5) / n as f64) / WIDTH as f64;
                    let v = (y as f64 + (j as f64 + 0.5) / n as f64) / HEIGHT as f64;
                    let (theta, phi) = (PI * v, 2.0 * PI * (u - 0.5));
                    let d = [
                        theta.sin() * phi.cos(),
                        theta.cos(),
                        theta.sin() * phi.sin(),
                    ];
                    let c = sky(d);
                    for k in 0..3 {
                        acc[k] += c[k] as f64 / (n * n) as f64;
                    }
                }
            }
            pixels.push(Rgb([acc[0] as f32, acc[1] as f32, acc[2] as f32]));
        }
    }
    let file = std::fs::File::create(&out).unwrap_or_else(|e| panic!("{out}: {e}"));
    HdrEncoder::new(BufWriter::new(file))
        .encode(&pixels, WIDTH, HEIGHT)
        .unwrap_or_else(|e| panic!("{out}: {e}"));
    println!("wrote {out} ({WIDTH} × {HEIGHT})");
}
