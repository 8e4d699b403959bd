//! Statistics of the Owen-scrambled Sobol sampler: independence across pixels and across uses,
//! unbiasedness over the scramble, and the convergence rate.
//!
//! Randomised QMC is random only through its scramble, so every variance here is estimated
//! *across* independent scrambles (pixels, or render seeds), never from the spread of the points
//! of one sequence, which are stratified and not independent. Each positive case runs at
//! family-wise significance 0.01, Šidák-corrected over the cases of this file; every test has a
//! negative twin (a sampler with one defect) that must fail it.

use glam::Vec2;
use std::f64::consts::{E, PI};
use veach_sampling::chi2::{Chi2Outcome, chi2_from_counts, chi2_survival, sidak};
use veach_sampling::owen::{fixed_to_f32, laine_karras_permutation, owen_scramble};
use veach_sampling::sobol::{
    UseSeeds, first_vertex_sobol_dimensions, owen_sobol_2d, pixel_hash, sobol_2d,
};
use veach_sampling::{
    Draw, IndependentSampler, PixelSampler, SampleKey, Sampler, SobolSampler, dims,
};

/// Positive statistical cases in this file (for the Šidák correction).
const CASES: usize = 50;

fn alpha() -> f64 {
    sidak(0.01, CASES)
}

/// Two-sided normal p-value of a z statistic (P(χ²₁ ≥ z²)); 0 for a non-finite z.
fn p_of_z(z: f64) -> f64 {
    if z.is_finite() {
        chi2_survival(z * z, 1.0)
    } else {
        0.0
    }
}

/// The samplers under test: the real ones and the negative twins.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Which {
    Sobol,
    Independent,
    /// Every pixel scrambled identically (the pixel is left out of the seeds).
    SharedAcrossPixels,
    /// Every use scrambled identically (the dimension is left out of the seeds).
    SharedAcrossUses,
    /// No index shuffle: every use visits the sequence in the same order.
    Unshuffled,
    /// Plain Sobol points: no shuffle, no scramble (deterministic QMC).
    Unscrambled,
    /// The scrambled point rounded down to 8 bits (a biased conversion).
    Truncated8,
    /// The coordinates' scramble without its bit reversal (not nested).
    ScrambleUnreversed,
    /// A selection (`dims::selected_use`) padded as a use of its own, with its own index
    /// shuffle, instead of the third coordinate of the point it selects for.
    PaddedSelection,
}

struct Twin {
    which: Which,
    key: SampleKey,
}

impl Sampler for Twin {
    fn sample_1d(&mut self, draw: Draw) -> f32 {
        self.sample_2d(draw).x
    }

    fn sample_2d(&mut self, draw: Draw) -> Vec2 {
        let k = self.key;
        let n = k.index * draw.count + draw.index;
        let pixel = if self.which == Which::SharedAcrossPixels {
            0
        } else {
            k.pixel()
        };
        let dim = if self.which == Which::SharedAcrossUses {
            0
        } else {
            draw.dimension
        };
        let seeds = UseSeeds::derive(pixel_hash(k.seed, pixel), dim, 0);
        let [x, y] = match self.which {
            Which::Unshuffled => {
                let [x, y] = sobol_2d(n);
                [owen_scramble(x, seeds.x), owen_scramble(y, seeds.y)]
            }
            Which::Unscrambled => sobol_2d(n),
            Which::Truncated8 => {
                let [x, y] = owen_sobol_2d(n, &seeds);
                [x & 0xff00_0000, y & 0xff00_0000]
            }
            Which::ScrambleUnreversed => {
                let [x, y] = sobol_2d(owen_scramble(n, seeds.shuffle));
                [
                    laine_karras_permutation(x, seeds.x),
                    laine_karras_permutation(y, seeds.y),
                ]
            }
            _ => owen_sobol_2d(n, &seeds),
        };
        Vec2::new(fixed_to_f32(x), fixed_to_f32(y))
    }
}

fn sampler(which: Which, key: &SampleKey) -> Box<dyn Sampler> {
    match which {
        Which::Sobol => Box::new(SobolSampler::for_sample(key)),
        Which::Independent => Box::new(IndependentSampler::for_sample(key)),
        _ => Box::new(Twin { which, key: *key }),
    }
}

const W: u32 = 128;

fn key(seed: u64, x: u32, y: u32, index: u32) -> SampleKey {
    SampleKey {
        seed,
        x,
        y,
        width: W,
        height: W,
        index,
    }
}

/// One coordinate of a use: (name, first dimension, 2-D?, axis).
type Coord = (&'static str, u32, bool, usize);

fn coord(s: &mut dyn Sampler, c: Coord, j: u32, count: u32) -> f64 {
    let d = Draw::new(c.1, j, count);
    if c.2 {
        s.sample_2d(d)[c.3] as f64
    } else {
        s.sample_1d(d) as f64
    }
}

/// Mean and standard error of the mean.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// χ² of pairs against the uniform density on an 8 × 8 grid of [0, 1)².
fn chi2_uniform_pairs(pairs: &[(f64, f64)]) -> Chi2Outcome {
    let mut obs = vec![0f64; 64];
    for &(u, v) in pairs {
        obs[(u * 8.0) as usize * 8 + (v * 8.0) as usize] += 1.0;
    }
    let n = pairs.len() as f64;
    chi2_from_counts(&obs, &vec![n / 64.0; 64], 5.0, n)
}

/// Independence of two coordinates whose values come in pairs from independent scrambles: a χ²
/// of the pairs of one fixed sample against the uniform square, and a z-test of the mean of
/// T = (1/N) Σₛ (uₛ − ½)(vₛ − ½) over the N samples (0 for independent uniforms). Returns the
/// smaller p-value and a description.
fn independence(per_scramble: &[(Vec<f64>, Vec<f64>)]) -> (f64, String) {
    let s0 = 5;
    let pairs: Vec<(f64, f64)> = per_scramble.iter().map(|(u, v)| (u[s0], v[s0])).collect();
    let chi2 = chi2_uniform_pairs(&pairs);
    let t: Vec<f64> = per_scramble
        .iter()
        .map(|(u, v)| {
            u.iter()
                .zip(v)
                .map(|(a, b)| (a - 0.5) * (b - 0.5))
                .sum::<f64>()
                / u.len() as f64
        })
        .collect();
    let (m, se) = mean_se(&t);
    let z = m / se;
    let p = if chi2.failure.is_some() {
        0.0
    } else {
        chi2.p_value.min(p_of_z(z))
    };
    (p, format!("{chi2}; correlation z = {z:.2}"))
}

const SPP: u32 = 16;

// The coordinates the tests below pair up.
const CAMERA_X: Coord = ("camera.x", dims::CAMERA, true, 0);
const LIGHT_SELECT: Coord = ("light select", dims::LIGHT_SELECT, false, 0);
const LIGHT_POINT_X: Coord = ("light point.x", dims::LIGHT_POINT, true, 0);
const LIGHT_POINT_Y: Coord = ("light point.y", dims::LIGHT_POINT, true, 1);
const BSDF_DIRECTION_X: Coord = ("bsdf direction.x", dims::BSDF_DIRECTION, true, 0);
const BSDF_DIRECTION_Y: Coord = ("bsdf direction.y", dims::BSDF_DIRECTION, true, 1);
const BSDF_LOBE: Coord = ("bsdf lobe", dims::BSDF_LOBE, false, 0);
const TECHNIQUE_CHOICE: Coord = ("technique choice", dims::TECHNIQUE_CHOICE, false, 0);
const LIGHT_POINT_X_DEPTH_1: Coord = (
    "light point.x, depth 1",
    dims::LIGHT_POINT + dims::PER_VERTEX,
    true,
    0,
);
const BSDF_DIRECTION_X_DEPTH_1: Coord = (
    "bsdf direction.x, depth 1",
    dims::BSDF_DIRECTION + dims::PER_VERTEX,
    true,
    0,
);

const COORDS: [Coord; 4] = [CAMERA_X, LIGHT_SELECT, LIGHT_POINT_Y, BSDF_DIRECTION_X];

/// The same coordinate in horizontally (`dx = 1`) or vertically adjacent pixels, over disjoint
/// pairs of pixels of a 128 × 128 image.
fn neighbours(which: Which, c: Coord, vertical: bool) -> (f64, String) {
    let mut data = Vec::new();
    for a in 0..W / 2 {
        for b in 0..W {
            let (x0, y0, x1, y1) = if vertical {
                (b, 2 * a, b, 2 * a + 1)
            } else {
                (2 * a, b, 2 * a + 1, b)
            };
            let mut u = Vec::new();
            let mut v = Vec::new();
            for s in 0..SPP {
                u.push(coord(&mut *sampler(which, &key(9, x0, y0, s)), c, 0, 1));
                v.push(coord(&mut *sampler(which, &key(9, x1, y1, s)), c, 0, 1));
            }
            data.push((u, v));
        }
    }
    independence(&data)
}

#[test]
fn neighbouring_pixels_are_independent() {
    for c in COORDS {
        for vertical in [false, true] {
            let (p, what) = neighbours(Which::Sobol, c, vertical);
            println!("{} neighbours (vertical {vertical}): {what}", c.0);
            assert!(
                p >= alpha(),
                "{} neighbours (vertical {vertical}): {what}",
                c.0
            );
        }
    }
}

#[test]
fn negative_identical_pixel_scrambles_fail_the_neighbour_test() {
    for c in COORDS {
        let (p, what) = neighbours(Which::SharedAcrossPixels, c, false);
        println!("twin {}: {what}", c.0);
        assert!(
            p < alpha(),
            "{}: pixels sharing a scramble passed: {what}",
            c.0
        );
    }
}

/// Pairs of different coordinates of one pixel sample (the second field is the draw count).
const CROSS: [(Coord, Coord, u32); 8] = [
    (CAMERA_X, LIGHT_POINT_X, 1),
    (LIGHT_SELECT, LIGHT_POINT_X, 1),
    (LIGHT_SELECT, LIGHT_POINT_Y, 3),
    (LIGHT_POINT_X, BSDF_DIRECTION_X, 1),
    (BSDF_LOBE, BSDF_DIRECTION_Y, 3),
    (TECHNIQUE_CHOICE, BSDF_LOBE, 1),
    (LIGHT_POINT_X, LIGHT_POINT_X_DEPTH_1, 1),
    // The two coordinates of one 2-D use are independent point by point, too.
    (BSDF_DIRECTION_X, BSDF_DIRECTION_Y, 1),
];

/// Two coordinates of the same pixel samples, over the 128 × 128 pixels (with `count` draws,
/// draw j = 1 of each pixel sample).
fn across_uses(which: Which, a: Coord, b: Coord, count: u32) -> (f64, String) {
    let mut data = Vec::new();
    for x in 0..W {
        for y in 0..W {
            let mut u = Vec::new();
            let mut v = Vec::new();
            for s in 0..SPP {
                let mut smp = sampler(which, &key(4, x, y, s));
                let j = count / 2;
                u.push(coord(&mut *smp, a, j, count));
                v.push(coord(&mut *smp, b, j, count));
            }
            data.push((u, v));
        }
    }
    independence(&data)
}

#[test]
fn different_uses_are_independent() {
    for (a, b, count) in CROSS {
        let (p, what) = across_uses(Which::Sobol, a, b, count);
        println!("{} / {} (count {count}): {what}", a.0, b.0);
        assert!(p >= alpha(), "{} / {}: {what}", a.0, b.0);
    }
}

/// With one scramble for every use, the first coordinate of every use is the same number: the
/// pairs of first coordinates must fail. (A 1-D use against the *second* coordinate of a 2-D use
/// is then the two coordinates of one scrambled point, which are independent point by point, so
/// those pairs are left out here.)
#[test]
fn negative_uses_sharing_a_scramble_fail_the_independence_test() {
    for (a, b, count) in CROSS.iter().filter(|(a, b, _)| a.3 == 0 && b.3 == 0) {
        let (p, what) = across_uses(Which::SharedAcrossUses, *a, *b, *count);
        println!("twin {} / {}: {what}", a.0, b.0);
        assert!(
            p < alpha(),
            "{} / {}: uses sharing a scramble passed: {what}",
            a.0,
            b.0
        );
    }
}

/// How two uses are paired: with N = 64 points, the number C of points whose coordinates of
/// both uses fall in the lower half. The index shuffles flip the leading digit of each aligned
/// pair of points {2t, 2t+1} of each use by independent hashes of t, so C counts the pairs whose
/// two flips agree: C ~ Binomial(32, ½), E[(C − 16)²] = 8 exactly — for an ideal nested scramble.
/// (Per-point independence cannot see the pairing: without the shuffle every point is still
/// uniform and independent of the other use, but C is 0 or 32.) z-test of the mean of (C − 16)²
/// over 64 × 64 pixels. Uses that share a shuffle by design ([`PADDED`] leaves them out) are
/// checked as nets in `tests/sobol.rs` instead.
fn pairing(which: Which, a: Coord, b: Coord, count: u32) -> (f64, String) {
    let n = 64;
    let mut d = Vec::new();
    for x in 0..64 {
        for y in 0..64 {
            // The first 64 points n = s · count + j of both uses, in that order.
            let mut c = 0.0;
            for i in 0..n {
                let (s, j) = (i / count, i % count);
                let mut smp = sampler(which, &key(21, x, y, s));
                c += (coord(&mut *smp, a, j, count) < 0.5 && coord(&mut *smp, b, j, count) < 0.5)
                    as u32 as f64;
            }
            d.push((c - 16.0) * (c - 16.0));
        }
    }
    let (m, se) = mean_se(&d);
    let z = (m - 8.0) / se;
    (
        p_of_z(z),
        format!("E[(C-16)^2] = {m:.3} ± {se:.3} (8 expected), z = {z:.2}"),
    )
}

/// Pairs of padded uses (the last with 3 draws each): not a selection and its point, nor two of the
/// camera's and the first shading point's single draws, which share the camera's shuffle by
/// design (C = 16 exactly; `tests/sobol.rs` checks them as one net).
const PADDED: [(Coord, Coord, u32); 5] = [
    (TECHNIQUE_CHOICE, BSDF_LOBE, 1),
    (LIGHT_POINT_X, LIGHT_POINT_X_DEPTH_1, 1),
    (CAMERA_X, BSDF_DIRECTION_X_DEPTH_1, 1),
    (TECHNIQUE_CHOICE, LIGHT_SELECT, 1),
    // Several draws per pixel sample: the two techniques' points stay padded.
    (LIGHT_POINT_X, BSDF_DIRECTION_X, 3),
];

#[test]
fn uses_are_paired_by_independent_shuffles() {
    for (a, b, count) in PADDED {
        let joint = |c: Coord| count == 1 && first_vertex_sobol_dimensions(c.1).is_some();
        assert!(!(joint(a) && joint(b)) && dims::selected_use(a.1) != Some(b.1));
        let (p, what) = pairing(Which::Sobol, a, b, count);
        println!("pairing {} / {} (count {count}): {what}", a.0, b.0);
        assert!(p >= alpha(), "pairing {} / {}: {what}", a.0, b.0);
    }
}

#[test]
fn negative_unshuffled_uses_fail_the_pairing_test() {
    for (a, b, count) in PADDED {
        let (p, what) = pairing(Which::Unshuffled, a, b, count);
        println!("twin pairing {} / {}: {what}", a.0, b.0);
        assert!(p < alpha(), "unshuffled {} / {} passed: {what}", a.0, b.0);
    }
}

// ---- unbiasedness and convergence over scramble seeds ----

/// x · e^{xy} on [0, 1)²: ∫∫ = ∫ (eˣ − 1) dx = e − 2.
fn smooth(p: Vec2) -> f64 {
    let (x, y) = (p.x as f64, p.y as f64);
    x * (x * y).exp()
}

/// The disk of radius 0.4 centred at (½, ½): area 0.16 π.
fn disk(p: Vec2) -> f64 {
    let (x, y) = (p.x as f64 - 0.5, p.y as f64 - 0.5);
    (x * x + y * y < 0.16) as u32 as f64
}

type Integrand = fn(&mut dyn Sampler, u32, u32) -> f64;

/// The integrands of the unbiasedness test, with their exact integrals.
fn integrands() -> Vec<(&'static str, Integrand, f64)> {
    vec![
        (
            "smooth on light point",
            |s, j, c| smooth(s.sample_2d(Draw::new(dims::LIGHT_POINT, j, c))),
            E - 2.0,
        ),
        (
            "disk on bsdf direction",
            |s, j, c| disk(s.sample_2d(Draw::new(dims::BSDF_DIRECTION, j, c))),
            0.16 * PI,
        ),
        (
            "smooth x disk across light point, bsdf direction",
            |s, j, c| {
                let a = smooth(s.sample_2d(Draw::new(dims::LIGHT_POINT, j, c)));
                a * disk(s.sample_2d(Draw::new(dims::BSDF_DIRECTION, j, c)))
            },
            (E - 2.0) * 0.16 * PI,
        ),
        (
            "[select < point.x] across light select, light point",
            |s, j, c| {
                let u = s.sample_1d(Draw::new(dims::LIGHT_SELECT, j, c));
                (u < s.sample_2d(Draw::new(dims::LIGHT_POINT, j, c)).x) as u32 as f64
            },
            0.5,
        ),
        (
            "e^u on bsdf lobe",
            |s, j, c| (s.sample_1d(Draw::new(dims::BSDF_LOBE, j, c)) as f64).exp(),
            E - 1.0,
        ),
    ]
}

/// The estimate of one pixel (5, 7) under render seed `seed`: the mean of `f` over `spp` pixel
/// samples × `count` draws.
fn estimate(which: Which, seed: u64, spp: u32, count: u32, f: Integrand) -> f64 {
    let mut sum = 0.0;
    for s in 0..spp {
        let mut smp = sampler(which, &key(seed, 5, 7, s));
        for j in 0..count {
            sum += f(&mut *smp, j, count);
        }
    }
    sum / (spp * count) as f64
}

const SEEDS: u64 = 256;

/// z of the mean estimate over `SEEDS` render seeds against the exact value, with the standard
/// error from the spread across seeds.
fn unbiased(which: Which, spp: u32, count: u32, f: Integrand, exact: f64) -> (f64, f64) {
    let est: Vec<f64> = (0..SEEDS)
        .map(|k| estimate(which, 1000 + k, spp, count, f))
        .collect();
    let (m, se) = mean_se(&est);
    ((m - exact) / se, se)
}

#[test]
fn unbiased_over_scramble_seeds() {
    for which in [Which::Sobol, Which::Independent] {
        for (spp, count) in [(64, 1), (100, 1), (33, 3)] {
            for (name, f, exact) in integrands() {
                let (z, se) = unbiased(which, spp, count, f, exact);
                println!("{which:?} {spp} spp x {count}, {name}: z = {z:.2} (se {se:.2e})");
                assert!(
                    p_of_z(z) >= alpha(),
                    "{which:?} {spp}x{count} {name}: z = {z}"
                );
            }
        }
    }
}

#[test]
fn negative_unscrambled_and_truncated_points_fail_the_unbiasedness_test() {
    for which in [Which::Unscrambled, Which::Truncated8] {
        let (name, f, exact) = integrands().swap_remove(0);
        let (z, se) = unbiased(which, 64, 1, f, exact);
        println!("twin {which:?}, {name}: z = {z:.2} (se {se:.2e})");
        assert!(
            p_of_z(z) < alpha(),
            "{which:?} passed the unbiasedness test: z = {z}"
        );
    }
}

/// Least-squares slope of ln relMSE over ln N for N = 2⁴ … 2¹², each relMSE from 64 render seeds
/// of its own (no prefix shared between the N).
fn slope(which: Which, f: Integrand, exact: f64) -> f64 {
    let mut pts = Vec::new();
    for m in 4..=12u32 {
        let n = 1u32 << m;
        let mse: f64 = (0..64u64)
            .map(|k| {
                let e = estimate(which, (m as u64) << 32 | k, n, 1, f) / exact - 1.0;
                e * e
            })
            .sum::<f64>()
            / 64.0;
        pts.push(((n as f64).ln(), mse.ln()));
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64,
        pts.iter().map(|p| p.1).sum::<f64>() / pts.len() as f64,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

fn rate_integrands() -> Vec<(&'static str, Integrand, f64)> {
    vec![
        (
            "smooth on light point",
            |s, _, _| smooth(s.sample_2d(Draw::once(dims::LIGHT_POINT))),
            E - 2.0,
        ),
        (
            "e^u on light select",
            |s, _, _| (s.sample_1d(Draw::once(dims::LIGHT_SELECT)) as f64).exp(),
            E - 1.0,
        ),
        (
            "e^select x smooth(light point), one 3-D point",
            |s, _, _| {
                let u = s.sample_1d(Draw::once(dims::LIGHT_SELECT)) as f64;
                u.exp() * smooth(s.sample_2d(Draw::once(dims::LIGHT_POINT)))
            },
            (E - 1.0) * (E - 2.0),
        ),
        (
            "smooth(light point) + smooth(bsdf direction)",
            |s, _, _| {
                smooth(s.sample_2d(Draw::once(dims::LIGHT_POINT)))
                    + smooth(s.sample_2d(Draw::once(dims::BSDF_DIRECTION)))
            },
            2.0 * (E - 2.0),
        ),
    ]
}

/// Owen-scrambled nets have variance O(N⁻³ (log N)^{s−1}) for smooth integrands (Owen 1997):
/// the slope must be clearly steeper than −1, within one use and for a sum over uses; independent
/// points have exactly N⁻¹.
#[test]
fn convergence_rate_on_smooth_integrands() {
    for (name, f, exact) in rate_integrands() {
        let s = slope(Which::Sobol, f, exact);
        println!("Sobol relMSE slope, {name}: {s:.3}");
        assert!(s < -2.0, "Sobol slope {s} on {name}");
    }
    let s = slope(Which::Independent, rate_integrands()[0].1, E - 2.0);
    println!("Independent relMSE slope, smooth on light point: {s:.3}");
    assert!((-1.2..-0.8).contains(&s), "independent slope {s}");
    // Not asserted: a product over two uses pairs them randomly (padding), so its interaction
    // term converges as N⁻¹ and the slope flattens towards −1 at large N.
    let product: Integrand = |s, _, _| {
        smooth(s.sample_2d(Draw::once(dims::LIGHT_POINT)))
            * smooth(s.sample_2d(Draw::once(dims::BSDF_DIRECTION)))
    };
    let s = slope(Which::Sobol, product, (E - 2.0) * (E - 2.0));
    println!("Sobol relMSE slope, smooth(light point) x smooth(bsdf direction): {s:.3}");
}

/// With the selection padded as a use of its own, selection and point are paired randomly and
/// the product's interaction term converges as N⁻¹: the joint rate must be lost.
#[test]
fn negative_padded_selection_fails_the_rate_test() {
    let (name, f, exact) = rate_integrands().swap_remove(2);
    let s = slope(Which::PaddedSelection, f, exact);
    println!("twin PaddedSelection relMSE slope, {name}: {s:.3}");
    assert!(s >= -2.0, "a padded selection kept the joint rate: {s}");
}

#[test]
fn negative_unnested_scramble_fails_the_rate_test() {
    let (name, f, exact) = rate_integrands().swap_remove(0);
    let s = slope(Which::ScrambleUnreversed, f, exact);
    println!("twin ScrambleUnreversed relMSE slope, {name}: {s:.3}");
    assert!(s >= -2.0, "a non-nested scramble kept the rate: {s}");
}
