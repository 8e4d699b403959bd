//! The equirectangular environment map: χ² of its sampler against its density, the density's
//! integral and its proportionality to luminance × solid angle, agreement of `sample_li` with
//! `pdf_li` and `le`, unbiasedness of light-sampling estimates against closed forms computed
//! from the texels, and the direction convention (pinned against transcriptions of three.js's
//! `equirectUv` and Cycles' `direction_to_equirectangular`).
//!
//! The χ² tests bin directions by texel — (θ, φ) computed in f64 from each sampled direction by
//! the convention written out again below — so that the expected count of every cell can be
//! integrated exactly: the integrand `pdf_li(ω) sin θ` is constant within a texel, and Gauss–
//! Legendre nodes (all interior) never touch the texel boundaries where it jumps. Each positive
//! case runs at family-wise significance 0.01, Šidák-corrected over [`CASES`]; the negative
//! cases (a sampler without the sin θ factor, a density without the 1/sin θ of the Jacobian)
//! must fail at the same per-case significance.

use glam::{DVec3, Vec2, Vec3};
use std::f64::consts::PI;
use veach_lights::{EnvironmentMap, EnvironmentMapError, Light, LightPdf, ShadingPoint};
use veach_sampling::chi2::{Chi2Outcome, SphericalGrid, chi2_from_counts, chi2_test, sidak};
use veach_sampling::{Pcg32, PiecewiseConstant2D};

/// Number of positive χ² cases in this file (for the Šidák correction).
const CASES: usize = 6;
const SAMPLES: usize = 1_000_000;
const W: usize = 64;
const H: usize = 32;

fn significance() -> f64 {
    sidak(0.01, CASES)
}

fn report(name: &str, o: &Chi2Outcome) {
    println!(
        "chi2 {name}: {o} (per-case significance {:.3e})",
        significance()
    );
}

// ---- the convention, written out independently of the light (f64) ---------------------------

/// `R_y(α) d`.
fn rotate_y(d: DVec3, degrees: f64) -> DVec3 {
    let (s, c) = degrees.to_radians().sin_cos();
    DVec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
}

/// The direction of (θ, φ) in the map's frame: `(sin θ cos φ, cos θ, sin θ sin φ)`.
fn dir(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.cos(),
        theta.sin() * phi.sin(),
    )
}

/// Gauss–Legendre nodes and weights on [−1, 1] (5 points).
const GL: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// `∫∫ f(θ, φ) sin θ dθ dφ` over texel (x, y) by 5 × 5 Gauss–Legendre (interior nodes only).
fn texel_integral(x: usize, y: usize, f: &dyn Fn(f64, f64) -> f64) -> f64 {
    let (t0, t1) = (PI * y as f64 / H as f64, PI * (y + 1) as f64 / H as f64);
    let (p0, p1) = (
        2.0 * PI * (x as f64 / W as f64 - 0.5),
        2.0 * PI * ((x + 1) as f64 / W as f64 - 0.5),
    );
    let mut sum = 0.0;
    for (a, wa) in GL {
        let t = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * a;
        for (b, wb) in GL {
            let p = 0.5 * (p0 + p1) + 0.5 * (p1 - p0) * b;
            sum += wa * wb * f(t, p) * t.sin();
        }
    }
    sum * 0.25 * (t1 - t0) * (p1 - p0)
}

/// The exact solid angle of texel row y: `(2π/W)(cos θ₀ − cos θ₁)`.
fn texel_solid_angle(y: usize) -> f64 {
    let (t0, t1) = (PI * y as f64 / H as f64, PI * (y + 1) as f64 / H as f64);
    2.0 * PI / W as f64 * (t0.cos() - t1.cos())
}

fn lum(c: Vec3) -> f64 {
    0.2126 * c.x as f64 + 0.7152 * c.y as f64 + 0.0722 * c.z as f64
}

// ---- the test maps ----------------------------------------------------------------------------

fn texel_center(x: usize, y: usize) -> (f64, f64) {
    (
        PI * (y as f64 + 0.5) / H as f64,
        2.0 * PI * ((x as f64 + 0.5) / W as f64 - 0.5),
    )
}

/// A smooth, everywhere-positive sky with azimuthal variation.
fn smooth_texels() -> Vec<Vec3> {
    let mut t = Vec::with_capacity(W * H);
    for y in 0..H {
        for x in 0..W {
            let (theta, phi) = texel_center(x, y);
            let (st, ct) = (theta.sin(), theta.cos());
            t.push(Vec3::new(
                (1.0 + 0.9 * ct + 0.3 * phi.sin() * st) as f32,
                (0.8 + 0.5 * st * st) as f32,
                (1.2 - 0.4 * ct) as f32,
            ));
        }
    }
    t
}

/// Black except texel (x, y).
fn one_texel(x: usize, y: usize, c: Vec3) -> Vec<Vec3> {
    let mut t = vec![Vec3::ZERO; W * H];
    t[y * W + x] = c;
    t
}

/// The smooth sky over the upper hemisphere (rows 0 .. H/2), black below the horizon.
fn upper_half_texels() -> Vec<Vec3> {
    let mut t = smooth_texels();
    for v in &mut t[W * H / 2..] {
        *v = Vec3::ZERO;
    }
    t
}

fn map(texels: Vec<Vec3>, degrees: f32) -> EnvironmentMap {
    EnvironmentMap::new(W, H, texels, degrees, 1.0, 10.0).unwrap()
}

fn sp() -> ShadingPoint {
    ShadingPoint::at(Vec3::new(0.3, -0.2, 0.5))
}

// ---- χ² by texel ----------------------------------------------------------------------------

/// Expected probability of every texel under `pdf` (a solid-angle density of world directions),
/// by Gauss–Legendre over its interior.
fn expected_per_texel(degrees: f64, pdf: &dyn Fn(Vec3) -> f64) -> Vec<f64> {
    let mut e = Vec::with_capacity(W * H);
    for y in 0..H {
        for x in 0..W {
            e.push(texel_integral(x, y, &|t, p| {
                pdf(rotate_y(dir(t, p), degrees).as_vec3())
            }));
        }
    }
    e
}

/// The binning of a χ² test: every texel, or (`Zoom`) a `sub × sub` grid in (θ, φ) inside one
/// texel plus one cell for the rest of the sphere — for maps whose light is one texel, where
/// the distribution *within* the texel (uniform in (u, v), so ∝ 1/sin θ in solid angle) is
/// what there is to test.
#[derive(Clone, Copy)]
enum Bins {
    Texels,
    Zoom { x: usize, y: usize, sub: usize },
}

impl Bins {
    fn count(self) -> usize {
        match self {
            Bins::Texels => W * H,
            Bins::Zoom { sub, .. } => sub * sub + 1,
        }
    }

    /// The cell of a world direction.
    fn cell(self, w: Vec3, degrees: f64) -> usize {
        let d = rotate_y(w.as_dvec3().normalize(), -degrees);
        let fy = d.x.hypot(d.z).atan2(d.y) / PI * H as f64;
        let fx = (d.z.atan2(d.x) / (2.0 * PI) + 0.5) * W as f64;
        let (tx, ty) = ((fx as usize).min(W - 1), (fy as usize).min(H - 1));
        match self {
            Bins::Texels => ty * W + tx,
            Bins::Zoom { x, y, sub } => {
                if (tx, ty) != (x, y) {
                    return sub * sub;
                }
                let i = (((fx - x as f64) * sub as f64) as usize).min(sub - 1);
                let j = (((fy - y as f64) * sub as f64) as usize).min(sub - 1);
                j * sub + i
            }
        }
    }

    /// The probability of every cell under `pdf`, by Gauss–Legendre over its interior.
    fn expected(self, degrees: f64, pdf: &dyn Fn(Vec3) -> f64) -> Vec<f64> {
        let per_texel = expected_per_texel(degrees, pdf);
        match self {
            Bins::Texels => per_texel,
            Bins::Zoom { x, y, sub } => {
                let f = |t: f64, p: f64| pdf(rotate_y(dir(t, p), degrees).as_vec3());
                let mut e = Vec::with_capacity(sub * sub + 1);
                let (dt, dp) = (PI / H as f64 / sub as f64, 2.0 * PI / W as f64 / sub as f64);
                let (t0, p0) = (
                    PI * y as f64 / H as f64,
                    2.0 * PI * (x as f64 / W as f64 - 0.5),
                );
                for j in 0..sub {
                    for i in 0..sub {
                        let (ta, pa) = (t0 + j as f64 * dt, p0 + i as f64 * dp);
                        let mut sum = 0.0;
                        for (a, wa) in GL {
                            let t = ta + 0.5 * dt * (1.0 + a);
                            for (b, wb) in GL {
                                let p = pa + 0.5 * dp * (1.0 + b);
                                sum += wa * wb * f(t, p) * t.sin();
                            }
                        }
                        e.push(sum * 0.25 * dt * dp);
                    }
                }
                let rest: f64 = per_texel
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != y * W + x)
                    .map(|(_, p)| p)
                    .sum();
                e.push(rest);
                e
            }
        }
    }
}

/// χ² of `sample` (world directions) binned by `bins` against `pdf`.
fn binned_chi2(
    bins: Bins,
    degrees: f64,
    seed: u64,
    mut sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
    pdf: &dyn Fn(Vec3) -> f64,
) -> Chi2Outcome {
    let mut observed = vec![0f64; bins.count()];
    let mut rng = Pcg32::new(seed, 0xE11);
    for _ in 0..SAMPLES {
        if let Some(w) = sample(&mut rng) {
            assert!(w.is_finite() && (w.length() - 1.0).abs() < 1e-4, "{w}");
            observed[bins.cell(w, degrees)] += 1.0;
        }
    }
    let expected: Vec<f64> = bins
        .expected(degrees, pdf)
        .into_iter()
        .map(|p| p * SAMPLES as f64)
        .collect();
    chi2_from_counts(&observed, &expected, 5.0, SAMPLES as f64)
}

fn texel_chi2(
    degrees: f64,
    seed: u64,
    sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
    pdf: &dyn Fn(Vec3) -> f64,
) -> Chi2Outcome {
    binned_chi2(Bins::Texels, degrees, seed, sample, pdf)
}

fn light_chi2(name: &str, m: &EnvironmentMap, bins: Bins, seed: u64) {
    let light = Light::EnvironmentMap(m.clone());
    let sp = sp();
    let degrees = m.rotation_degrees() as f64;
    let o = binned_chi2(
        bins,
        degrees,
        seed,
        |r| light.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        &|w| light.pdf_li(&sp, w, sp.p + w).value() as f64,
    );
    report(name, &o);
    assert!(o.dof > 0, "{name}: nothing tested");
    assert!(o.passes(significance()), "{name}: {o}");
}

#[test]
fn chi2_smooth_map() {
    light_chi2("smooth map", &map(smooth_texels(), 0.0), Bins::Texels, 1);
}

#[test]
fn chi2_one_bright_texel() {
    light_chi2(
        "one bright texel",
        &map(one_texel(40, 10, Vec3::new(50.0, 40.0, 30.0)), 0.0),
        Bins::Zoom {
            x: 40,
            y: 10,
            sub: 16,
        },
        2,
    );
}

/// The only light is in the top row, whose texels touch the pole (sin θ → 0, the density
/// p(u, v)/(2π² sin θ) grows without bound toward it, integrably).
#[test]
fn chi2_bright_texel_on_the_pole_row() {
    light_chi2(
        "bright texel in the pole row",
        &map(one_texel(7, 0, Vec3::splat(5.0)), 0.0),
        Bins::Zoom {
            x: 7,
            y: 0,
            sub: 16,
        },
        3,
    );
}

/// Black below the horizon, rotated by 30°: no sample, and zero density, there.
#[test]
fn chi2_black_lower_hemisphere_rotated() {
    let m = map(upper_half_texels(), 30.0);
    light_chi2("black lower hemisphere, rotated 30°", &m, Bins::Texels, 4);
    let light = Light::EnvironmentMap(m);
    let sp = sp();
    let mut rng = Pcg32::new(44, 1);
    for _ in 0..100_000 {
        let s = light.sample_li(&sp, rng.next_2d()).unwrap();
        assert!(s.wi.y >= 0.0, "a sample below the horizon: {s:?}");
    }
    for i in 0..1000 {
        let w = Vec3::new(
            (i as f32 * 0.37).cos(),
            -0.05 - i as f32 / 1100.0,
            (i as f32).sin(),
        )
        .normalize();
        let p = light.pdf_li(&sp, w, sp.p + w).value();
        assert_eq!(p, 0.0, "density {p} below the horizon at {w}");
        assert_eq!(light.le(sp.p + w, Vec3::ZERO, -w), Vec3::ZERO);
    }
}

/// The same smooth map through the shared harness (`chi2_test`, adaptive quadrature on a
/// θ′ × φ′ grid whose cells have nothing to do with the texels), rotated by 100°. The grid's
/// axis is +Y: the density grows like 1/sin θ toward the poles (p(u, v) is constant over a
/// polar texel), which the harness's sin θ′ cancels only when its θ′ is θ; about any other
/// axis its quadrature lands arbitrarily close to the singularity.
#[test]
fn chi2_smooth_map_harness_grid() {
    let light = Light::EnvironmentMap(map(smooth_texels(), 100.0));
    let sp = sp();
    let t0 = std::time::Instant::now();
    let o = chi2_test(
        &SphericalGrid::cap(Vec3::Y, PI, 8, 16),
        SAMPLES,
        6,
        |r| light.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        |w| light.pdf_li(&sp, w, sp.p + w).value() as f64,
    );
    report("smooth map, rotated 100°, harness grid about +Y", &o);
    println!("  ({:.2} s)", t0.elapsed().as_secs_f64());
    assert!(o.passes(significance()), "{o}");
}

/// A 2:1 map of 1024 × 512 random texels (most dim, a few very bright): the sampler's texel
/// frequencies against its density, on 8 × 8-texel super-cells.
#[test]
fn chi2_large_random_map() {
    let (w, h) = (1024usize, 512usize);
    let mut rng = Pcg32::new(99, 5);
    let texels: Vec<Vec3> = (0..w * h)
        .map(|_| {
            let r = rng.next_f32();
            let s = if r < 0.001 {
                1e4
            } else if r < 0.3 {
                0.0
            } else {
                r
            };
            Vec3::new(s, s * rng.next_f32(), s * 0.5)
        })
        .collect();
    let m = EnvironmentMap::new(w, h, texels, 0.0, 1.0, 1.0).unwrap();
    let light = Light::EnvironmentMap(m.clone());
    let sp = sp();
    let (cw, ch) = (w / 8, h / 8);
    let cell = |x: usize, y: usize| (y / 8) * cw + x / 8;
    let mut observed = vec![0f64; cw * ch];
    let mut rng = Pcg32::new(7, 7);
    for _ in 0..SAMPLES {
        if let Some(s) = light.sample_li(&sp, rng.next_2d()) {
            let d = s.wi.as_dvec3();
            let theta = d.x.hypot(d.z).atan2(d.y);
            let phi = d.z.atan2(d.x);
            let x = (((phi / (2.0 * PI) + 0.5) * w as f64) as usize).min(w - 1);
            let y = ((theta / PI * h as f64) as usize).min(h - 1);
            observed[cell(x, y)] += 1.0;
        }
    }
    // Expected: each texel's density times its solid angle, the density taken at its centre
    // (p sin θ is constant over a texel, so p(centre) sin θ(centre) ΔθΔφ is exact).
    let mut expected = vec![0f64; cw * ch];
    for y in 0..h {
        let theta = PI * (y as f64 + 0.5) / h as f64;
        for x in 0..w {
            let phi = 2.0 * PI * ((x as f64 + 0.5) / w as f64 - 0.5);
            let d = dir(theta, phi).as_vec3();
            let p = light.pdf_li(&sp, d, sp.p + d).value() as f64;
            expected[cell(x, y)] +=
                p * theta.sin() * (PI / h as f64) * (2.0 * PI / w as f64) * SAMPLES as f64;
        }
    }
    let o = chi2_from_counts(&observed, &expected, 5.0, SAMPLES as f64);
    report("1024 × 512 random map, 8 × 8 super-cells", &o);
    assert!(o.passes(significance()), "{o}");
}

// ---- negative cases -----------------------------------------------------------------------------

/// A sampler that draws (u, v) ∝ luminance alone (no sin θ factor) and maps it with the same
/// convention, tested against the light's density: must fail.
#[test]
fn negative_sampler_without_sin_theta_fails() {
    let m = map(smooth_texels(), 0.0);
    let weights: Vec<f32> = smooth_texels().iter().map(|&c| lum(c) as f32).collect();
    let wrong = PiecewiseConstant2D::new(&weights, W, H).unwrap();
    let sp = sp();
    let o = texel_chi2(
        0.0,
        20,
        |r| Some(m.direction_of(wrong.sample(r.next_2d()).0)),
        &|w| m.pdf_li(&sp, w, sp.p + w).value() as f64,
    );
    report("NEGATIVE sampler without sin θ", &o);
    assert!(!o.passes(significance()), "a wrong sampler passed: {o}");
}

/// The right sampler against the density without the 1/sin θ of the Jacobian (renormalised so
/// that it still integrates to 1): must fail.
#[test]
fn negative_pdf_without_jacobian_sin_fails() {
    let m = map(smooth_texels(), 0.0);
    let sp = sp();
    let sin_theta = |w: Vec3| (w.x as f64).hypot(w.z as f64) / w.as_dvec3().length();
    let unnormalised = |w: Vec3| m.pdf_li(&sp, w, sp.p + w).value() as f64 * sin_theta(w);
    let total: f64 = expected_per_texel(0.0, &unnormalised).iter().sum();
    let o = texel_chi2(
        0.0,
        21,
        |r| m.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        &|w| unnormalised(w) / total,
    );
    report("NEGATIVE pdf without 1/sin θ (renormalised)", &o);
    assert!(!o.passes(significance()), "a wrong pdf passed: {o}");
}

/// The pole-row texel's light against a density that is uniform over the texel's solid angle
/// (the right total, the wrong shape: uniform in (u, v) is ∝ 1/sin θ in solid angle): the
/// zoomed binning must see the difference.
#[test]
fn negative_pole_texel_uniform_in_solid_angle_fails() {
    let m = map(one_texel(7, 0, Vec3::splat(5.0)), 0.0);
    let sp = sp();
    let omega = texel_solid_angle(0);
    let o = binned_chi2(
        Bins::Zoom {
            x: 7,
            y: 0,
            sub: 16,
        },
        0.0,
        22,
        |r| m.sample_li(&sp, r.next_2d()).map(|s| s.wi),
        &|w| {
            if m.pdf_li(&sp, w, sp.p + w).value() > 0.0 {
                1.0 / omega
            } else {
                0.0
            }
        },
    );
    report("NEGATIVE pole texel, uniform in solid angle", &o);
    assert!(!o.passes(significance()), "a wrong pdf passed: {o}");
}

// ---- the density --------------------------------------------------------------------------------

/// ∫ pdf dω = 1 for every test map, and each texel's probability is Y(L) Ω / Σ Y(L) Ω: the
/// sampler is proportional to luminance × solid angle, computed here from the texels alone.
#[test]
fn pdf_integrates_to_one_and_is_proportional_to_luminance_times_solid_angle() {
    let cases: Vec<(&str, Vec<Vec3>, f64)> = vec![
        ("smooth", smooth_texels(), 0.0),
        (
            "one bright texel",
            one_texel(40, 10, Vec3::new(50.0, 40.0, 30.0)),
            0.0,
        ),
        ("pole row", one_texel(7, 0, Vec3::splat(5.0)), 0.0),
        ("upper half, rotated 30°", upper_half_texels(), 30.0),
        ("smooth, rotated −123.4°", smooth_texels(), -123.4),
    ];
    let sp = sp();
    for (name, texels, degrees) in cases {
        let m = map(texels.clone(), degrees as f32);
        let probs = expected_per_texel(degrees, &|w| m.pdf_li(&sp, w, sp.p + w).value() as f64);
        let total: f64 = probs.iter().sum();
        println!("∫ pdf dω ({name}) = {total:.8}");
        assert!((total - 1.0).abs() < 1e-5, "{name}: ∫ pdf = {total}");
        let norm: f64 = (0..W * H)
            .map(|i| lum(texels[i]) * texel_solid_angle(i / W))
            .sum();
        for i in 0..W * H {
            let ideal = lum(texels[i]) * texel_solid_angle(i / W) / norm;
            assert!(
                (probs[i] - ideal).abs() <= 1e-5 * ideal.max(1e-3),
                "{name}: texel {i}: probability {} vs Y Ω / Σ Y Ω = {ideal}",
                probs[i]
            );
        }
        assert!(
            (m.luminance_integral() - norm).abs() < 1e-6 * norm,
            "{name}: ∫ Y dω {} vs {norm}",
            m.luminance_integral()
        );
    }
    // And through the shared harness's quadrature (on a grid about +Y: see
    // `chi2_smooth_map_harness_grid`).
    let m = Light::EnvironmentMap(map(smooth_texels(), 17.0));
    let grid = SphericalGrid::cap(Vec3::Y, PI, 16, 32);
    let total = veach_sampling::chi2::integrate_sphere(&grid, &|w| {
        m.pdf_li(&sp, w, sp.p + w).value() as f64
    });
    println!("∫ pdf dω (smooth, rotated 17°, harness quadrature) = {total:.6}");
    assert!((total - 1.0).abs() < 2e-3, "{total}");
}

/// Every sample is sane, carries exactly the density `pdf_li` gives its direction and exactly
/// the radiance `le` gives it, and lies in a texel of non-zero radiance.
#[test]
fn sample_agrees_with_pdf_li_and_le() {
    let sp = sp();
    for (texels, degrees) in [
        (smooth_texels(), 0.0f32),
        (one_texel(40, 10, Vec3::new(50.0, 40.0, 30.0)), 75.0),
        (one_texel(7, 0, Vec3::splat(5.0)), 0.0),
        (upper_half_texels(), 30.0),
    ] {
        let light = Light::EnvironmentMap(map(texels, degrees));
        assert!(light.is_infinite() && light.is_environment() && !light.is_delta());
        let mut rng = Pcg32::new(5, 5);
        for _ in 0..100_000 {
            let s = light
                .sample_li(&sp, rng.next_2d())
                .expect("a non-black map samples");
            let LightPdf::SolidAngle(pdf) = s.pdf else {
                panic!("delta sample")
            };
            assert!(pdf.is_positive(), "{s:?}");
            assert!(
                s.wi.is_finite() && (s.wi.length() - 1.0).abs() < 1e-5,
                "{s:?}"
            );
            assert_eq!(s.distance, f32::INFINITY);
            assert!(s.p.is_finite() && (s.p - sp.p).length() > 19.0, "{s:?}");
            assert_eq!(light.pdf_li(&sp, s.wi, s.p), pdf);
            assert_eq!(light.le(s.p, s.n, -s.wi), s.li);
            assert!(
                s.li.min_element() >= 0.0 && s.li.max_element() > 0.0,
                "{s:?}"
            );
        }
    }
}

/// Light-sampling estimates are unbiased: the mean of `li / pdf` is `∫ Le dω` and the mean of
/// `li max(0, n·ω) / pdf` the irradiance on a plane of normal n, both computed from the texels
/// by quadrature (z-tests with the measured standard error, |z| < 5).
#[test]
fn light_sampling_is_unbiased() {
    let sp = sp();
    let cases: Vec<(&str, Vec<Vec3>, f64)> = vec![
        ("smooth, rotated 40°", smooth_texels(), 40.0),
        (
            "one bright texel",
            one_texel(40, 10, Vec3::new(50.0, 40.0, 30.0)),
            0.0,
        ),
        ("pole row", one_texel(7, 0, Vec3::splat(5.0)), 0.0),
        ("upper half", upper_half_texels(), 0.0),
    ];
    let normals = [Vec3::Y, -Vec3::Y, Vec3::new(0.6, 0.0, -0.8)];
    for (name, texels, degrees) in cases {
        let m = map(texels.clone(), degrees as f32);
        for n in normals {
            // Reference: Σ over texels of L ∫∫ max(0, n·ω) dω (Gauss–Legendre within the texel;
            // the clamp's kink makes this approximate near the terminator, so 10 × 10 sub-cells).
            let mut reference = 0.0f64;
            for y in 0..H {
                for x in 0..W {
                    let l = lum(texels[y * W + x]);
                    if l == 0.0 {
                        continue;
                    }
                    let cos_int = sub_texel_integral(x, y, 10, &|t, p| {
                        let w = rotate_y(dir(t, p), degrees);
                        w.dot(n.as_dvec3()).max(0.0)
                    });
                    reference += l * cos_int;
                }
            }
            let mut rng = Pcg32::new(17, 3);
            let count = 200_000;
            let (mut sum, mut sum2) = (0.0f64, 0.0f64);
            for _ in 0..count {
                if let Some(s) = m.sample_li(&sp, rng.next_2d()) {
                    let p = s.pdf.solid_angle().unwrap().value() as f64;
                    let f = lum(s.li) * (s.wi.dot(n) as f64).max(0.0) / p;
                    sum += f;
                    sum2 += f * f;
                }
            }
            let mean = sum / count as f64;
            let var = (sum2 / count as f64 - mean * mean).max(0.0);
            let se = (var / count as f64).sqrt();
            let z = (mean - reference) / se.max(1e-6 * reference.abs()).max(1e-12);
            println!(
                "E[Y cos⁺ / p] ({name}, n = {n}): {mean:.6} ± {se:.2e} vs {reference:.6} (z = {z:.2})"
            );
            assert!(z.abs() < 5.0, "{name}, n = {n}: z = {z}");
        }
        // ∫ Y(Le) dω by li / pdf: its variance is small where the sampler is proportional.
        let mut rng = Pcg32::new(18, 3);
        let count = 100_000;
        let mean = (0..count)
            .filter_map(|_| m.sample_li(&sp, rng.next_2d()))
            .map(|s| lum(s.li) / s.pdf.solid_angle().unwrap().value() as f64)
            .sum::<f64>()
            / count as f64;
        let norm: f64 = (0..W * H)
            .map(|i| lum(texels[i]) * texel_solid_angle(i / W))
            .sum();
        println!("E[Y / p] ({name}) = {mean:.6} vs ∫ Y dω = {norm:.6}");
        assert!(
            (mean - norm).abs() < 0.02 * norm,
            "{name}: {mean} vs {norm}"
        );
    }
}

/// `∫∫ f sin θ dθ dφ` over texel (x, y), split into k × k sub-cells of Gauss–Legendre each.
fn sub_texel_integral(x: usize, y: usize, k: usize, f: &dyn Fn(f64, f64) -> f64) -> f64 {
    let (t0, dt) = (PI * y as f64 / H as f64, PI / H as f64 / k as f64);
    let (p0, dp) = (
        2.0 * PI * (x as f64 / W as f64 - 0.5),
        2.0 * PI / W as f64 / k as f64,
    );
    let mut sum = 0.0;
    for i in 0..k {
        for j in 0..k {
            let (ta, pa) = (t0 + i as f64 * dt, p0 + j as f64 * dp);
            for (a, wa) in GL {
                let t = ta + 0.5 * dt * (1.0 + a);
                for (b, wb) in GL {
                    let p = pa + 0.5 * dp * (1.0 + b);
                    sum += wa * wb * f(t, p) * t.sin() * 0.25 * dt * dp;
                }
            }
        }
    }
    sum
}

// ---- orientation ----------------------------------------------------------------------------------

/// A map with a colour around each documented landmark, 2 × 2 texels centred on it: red on the
/// image centre, green a quarter of the width from the left, blue at three quarters, yellow
/// on the left/right edge (rows 15, 16 about the equator); the top row white, the bottom row
/// dim grey.
fn landmark_texels() -> Vec<Vec3> {
    let mut t = vec![Vec3::splat(0.01); W * H];
    let mut put = |x: usize, c: Vec3| {
        for y in [H / 2 - 1, H / 2] {
            t[y * W + x] = c;
        }
    };
    let (red, green, blue, yellow) = (
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 0.0),
    );
    for x in [W / 2 - 1, W / 2] {
        put(x, red);
    }
    for x in [W / 4 - 1, W / 4] {
        put(x, green);
    }
    for x in [3 * W / 4 - 1, 3 * W / 4] {
        put(x, blue);
    }
    for x in [0, W - 1] {
        put(x, yellow);
    }
    for x in 0..W {
        t[x] = Vec3::ONE;
        t[(H - 1) * W + x] = Vec3::splat(0.2);
    }
    t
}

/// The documented convention: image centre → +X, quarter width → −Z, three quarters → +Z,
/// edges → −X, top row → +Y, bottom row → −Y; a rotation α turns all of them by R_y(α).
#[test]
fn orientation_landmarks() {
    let (red, green, blue, yellow) = (
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 1.0, 0.0),
    );
    let landmarks = [
        (Vec3::X, red),
        (-Vec3::Z, green),
        (Vec3::Z, blue),
        (-Vec3::X, yellow),
        (Vec3::Y, Vec3::ONE),
        (-Vec3::Y, Vec3::splat(0.2)),
    ];
    for degrees in [0.0f32, 90.0, -30.0, 200.0] {
        let m = Light::EnvironmentMap(map(landmark_texels(), degrees));
        for (d, c) in landmarks {
            let w = rotate_y(d.as_dvec3(), degrees as f64).as_vec3();
            // le takes the direction of travel: the radiance seen looking along w.
            let seen = m.le(w * 100.0, Vec3::ZERO, -w);
            assert_eq!(
                seen, c,
                "rotation {degrees}°: looking along {w} (landmark {d})"
            );
        }
    }
    // A rotation of +90° brings what was seen along −Z (green) to −X: right-handed about +Y.
    let m = Light::EnvironmentMap(map(landmark_texels(), 90.0));
    assert_eq!(m.le(Vec3::ZERO, Vec3::ZERO, Vec3::X), green);
}

/// A single bright texel: the direction of maximum Le over a dense set of directions, and the
/// mean of the sampled directions, are the direction of the texel's centre by the documented
/// formula `(sin θ cos φ, cos θ, sin θ sin φ)` with θ = π v, φ = 2π (u − ½), turned by the
/// rotation.
#[test]
fn orientation_of_a_bright_texel() {
    for (x, y, degrees) in [(40usize, 10usize, 0.0f32), (16, 15, 0.0), (3, 25, 64.0)] {
        let m = map(one_texel(x, y, Vec3::splat(100.0)), degrees);
        let (theta, phi) = texel_center(x, y);
        let expected = rotate_y(dir(theta, phi), degrees as f64);
        // Maximum of Le over a Fibonacci sphere of 200 000 directions.
        let n = 200_000;
        let golden = PI * (3.0 - 5f64.sqrt());
        let mut best = (0.0f32, DVec3::ZERO);
        let mut bright = Vec::new();
        for i in 0..n {
            let yy = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - yy * yy).sqrt();
            let a = golden * i as f64;
            let w = DVec3::new(r * a.cos(), yy, r * a.sin());
            let l = m.le(Vec3::ZERO, Vec3::ZERO, -w.as_vec3()).x;
            if l > best.0 {
                best = (l, w);
            }
            if l > 0.0 {
                bright.push(w);
            }
        }
        assert_eq!(best.0, 100.0, "no direction sees the bright texel");
        let centroid = bright.iter().sum::<DVec3>().normalize();
        let angle = centroid.angle_between(expected).to_degrees();
        assert!(
            angle < 0.5,
            "texel ({x}, {y}), {degrees}°: Le peaks {angle}° off"
        );
        // Sampled directions.
        let sp = sp();
        let mut rng = Pcg32::new(1, 2);
        let mut mean = DVec3::ZERO;
        for _ in 0..10_000 {
            let s = m.sample_li(&sp, rng.next_2d()).unwrap();
            assert_eq!(s.li, Vec3::splat(100.0));
            mean += s.wi.as_dvec3();
        }
        let angle = mean.normalize().angle_between(expected).to_degrees();
        assert!(
            angle < 0.5,
            "texel ({x}, {y}), {degrees}°: samples {angle}° off"
        );
    }
}

/// The texel seen along a direction is the one three.js and Blender would show: their
/// formulas, transcribed, pick the same texel for 100 000 random directions (away from texel
/// boundaries, where rounding may go either way).
///
/// * three.js `equirectUv(dir)`: `u = atan(dir.z, dir.x) / 2π + 0.5`,
///   `v = asin(clamp(dir.y, −1, 1)) / π + 0.5`, on a texture with `flipY` (RGBELoader's), so
///   image row from the top is `(1 − v) H`.
/// * Cycles `direction_to_equirectangular(dir)` in Blender's Z-up frame, with the glTF axis
///   change (Blender (x, y, z) = glTF (x, −z, y)): `u = (atan2(y, x) − π) / (−2π)`,
///   `v = (acos(z) − π) / (−π)`, image origin at the bottom left, so the row from the top is
///   `(1 − v) H`.
#[test]
fn orientation_agrees_with_three_js_and_blender() {
    let texels: Vec<Vec3> = (0..W * H)
        .map(|i| Vec3::new(i as f32 + 1.0, 0.0, 0.0))
        .collect();
    let m = map(texels, 0.0);
    let mut rng = Pcg32::new(3, 4);
    let mut checked = 0;
    let cell = |u: f64, v_from_top: f64| -> Option<usize> {
        let (fx, fy) = (u * W as f64, v_from_top * H as f64);
        let near = |f: f64| (f - f.round()).abs() < 1e-3;
        if near(fx) || near(fy) {
            return None;
        }
        Some((fy as usize).min(H - 1) * W + (fx as usize).min(W - 1))
    };
    for _ in 0..100_000 {
        let z = 1.0 - 2.0 * rng.next_f64();
        let a = 2.0 * PI * rng.next_f64();
        let r = (1.0 - z * z).sqrt();
        let d = DVec3::new(r * a.cos(), z, r * a.sin());
        // three.js
        let u3 = d.z.atan2(d.x) / (2.0 * PI) + 0.5;
        let v3 = d.y.clamp(-1.0, 1.0).asin() / PI + 0.5;
        // Blender
        let b = DVec3::new(d.x, -d.z, d.y);
        let ub = (b.y.atan2(b.x) - PI) / (-2.0 * PI);
        let vb = (b.z.acos() - PI) / (-PI);
        let (Some(i3), Some(ib)) = (cell(u3, 1.0 - v3), cell(ub, 1.0 - vb)) else {
            continue;
        };
        assert_eq!(i3, ib, "three.js and Blender disagree at {d}");
        let seen = m.le(Vec3::ZERO, Vec3::ZERO, -d.as_vec3()).x as usize - 1;
        assert_eq!(
            seen, i3,
            "veach shows texel {seen}, three.js and Blender {i3}, at {d}"
        );
        checked += 1;
    }
    assert!(checked > 90_000, "{checked}");
}

// ---- construction and edge cases ---------------------------------------------------------------

#[test]
fn construction_errors_and_black_map() {
    let ok = vec![Vec3::ONE; 8];
    assert_eq!(
        EnvironmentMap::new(0, 0, vec![], 0.0, 1.0, 1.0).unwrap_err(),
        EnvironmentMapError::Empty
    );
    assert!(matches!(
        EnvironmentMap::new(4, 2, vec![Vec3::ONE; 7], 0.0, 1.0, 1.0),
        Err(EnvironmentMapError::SizeMismatch {
            expected: 8,
            got: 7
        })
    ));
    for (bad, why) in [
        (Vec3::new(f32::NAN, 0.0, 0.0), "NaN"),
        (Vec3::new(0.0, f32::INFINITY, 0.0), "infinite"),
        (Vec3::new(0.0, 0.0, -1.0), "negative"),
    ] {
        let mut t = ok.clone();
        t[5] = bad;
        let e = EnvironmentMap::new(4, 2, t, 0.0, 1.0, 1.0).unwrap_err();
        assert!(
            matches!(e, EnvironmentMapError::BadTexel { x: 1, y: 1, why: w, .. } if w == why),
            "{e:?}"
        );
        assert!(e.to_string().contains(why), "{e}");
    }
    let e = EnvironmentMap::new(4, 2, vec![Vec3::splat(1e30); 8], 0.0, 1e10, 1.0).unwrap_err();
    assert!(e.to_string().contains("after scaling"), "{e}");
    for s in [-1.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(
            EnvironmentMap::new(4, 2, ok.clone(), 0.0, s, 1.0),
            Err(EnvironmentMapError::BadIntensity(_))
        ));
    }
    assert!(matches!(
        EnvironmentMap::new(4, 2, ok.clone(), f32::NAN, 1.0, 1.0),
        Err(EnvironmentMapError::BadRotation(_))
    ));
    // A black map (or intensity 0) is valid and emits nothing.
    let black = Light::EnvironmentMap(EnvironmentMap::new(4, 2, ok, 0.0, 0.0, 1.0).unwrap());
    let sp = sp();
    assert!(black.sample_li(&sp, Vec2::new(0.3, 0.6)).is_none());
    assert_eq!(black.pdf_li(&sp, Vec3::Y, Vec3::Y).value(), 0.0);
    assert_eq!(black.power(), 0.0);
    // Non-finite inputs never give NaN.
    let m = Light::EnvironmentMap(map(smooth_texels(), 0.0));
    for w in [Vec3::ZERO, Vec3::NAN, Vec3::INFINITY, Vec3::Y, -Vec3::Y] {
        let p = m.pdf_li(&sp, w, sp.p).value();
        assert!(p.is_finite() && p >= 0.0, "{w}: {p}");
        assert!(m.le(sp.p, Vec3::ZERO, w).is_finite(), "{w}");
    }
    // On the exact poles sin θ = 0: density 0, no NaN.
    assert_eq!(m.pdf_li(&sp, Vec3::Y, sp.p).value(), 0.0);
    assert!(
        m.sample_li(&ShadingPoint::at(Vec3::NAN), Vec2::splat(0.5))
            .is_none()
    );
    for u in [
        Vec2::ZERO,
        Vec2::ONE,
        Vec2::new(0.0, 1.0),
        Vec2::splat(f32::NAN),
    ] {
        if let Some(s) = m.sample_li(&sp, u) {
            assert!(
                s.pdf.solid_angle().unwrap().is_positive() && s.wi.is_finite(),
                "{s:?}"
            );
        }
    }
}

/// Power: π R² ∫ Y(Le) dω, which for a constant map is the constant environment's 4π² R² Y(L);
/// intensity scales the texels, and the debug print does not dump them.
#[test]
fn power_intensity_and_debug() {
    let c = Vec3::new(0.2, 0.5, 0.9);
    let m = EnvironmentMap::new(W, H, vec![c; W * H], 0.0, 1.0, 3.0).unwrap();
    let constant = veach_lights::ConstantEnvironment::new(c, 3.0);
    let (a, b) = (Light::from(m).power(), Light::from(constant).power());
    assert!((a - b).abs() < 1e-5 * b, "{a} vs {b}");
    let m2 = EnvironmentMap::new(W, H, vec![c; W * H], 0.0, 2.5, 3.0).unwrap();
    assert_eq!(m2.texel(3, 4), c * 2.5);
    assert!((m2.luminance_integral() - 2.5 * 4.0 * PI * lum(c)).abs() < 1e-5);
    let dbg = format!("{m2:?}");
    assert!(dbg.len() < 300, "{dbg}");
}
