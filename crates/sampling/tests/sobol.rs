//! Exact stratification of the Owen-scrambled Sobol sampler, through its public `Sampler` API.
//!
//! What is required, and why (see `veach_sampling::sobol`):
//! * **within a 2-D use** (CAMERA, LIGHT_POINT, BSDF_DIRECTION, also at deeper path vertices):
//!   every aligned block of 2ᵐ points of the ordered set `n = s · count + j` is a
//!   (0, m, 2)-net — every elementary interval of area 2⁻ᵐ holds exactly one point — for
//!   `count > 1` (the set over the pixel samples `s` and the draws `j`) and for every use of
//!   `count = 1` but the first shading point's, in several pixels under several seeds. The
//!   single draws of the first shading point are coordinates of the camera's point (below), so
//!   a block of theirs is a (t, m, 2)-net with exactly the t of their Sobol dimensions
//!   ([`T_LIGHT_POINT`], [`T_BSDF_DIRECTION`]): at most 2;
//! * **every 1-D projection** of every use is stratified the same way;
//! * **any prefix length** `N` (a sample count that is not a power of two, or a `--time` render
//!   stopped anywhere): every elementary interval of area 2⁻ᵐ holds between the counts that the
//!   nets of the binary digits of `N` imply (`⌊N/2ᵐ⌋` and `⌊N/2ᵐ⌋ + popcount(N mod 2ᵐ)` where
//!   t = 0);
//! * **a selection and what it selects** (the light selection and the point on the light, the
//!   lobe choice and the BSDF direction: `dims::selected_use`) are one 3-D point: every aligned
//!   block of 2ᵐ of them is a (1, m, 3)-net — every elementary box of volume 2¹⁻ᵐ holds exactly
//!   two points (t = 1 is the best any base-2 construction can do with a (0, 2) pair in it, see
//!   the module documentation of `veach_sampling::sobol`); the first shading point's single
//!   draws, a (t, m, 3)-net with their dimensions' t ([`T_LIGHT_SELECTION`],
//!   [`T_BSDF_SELECTION`]);
//! * **the camera and the first shading point** (single draws) are one 8-D point: every aligned
//!   block is a (t, m, 8)-net, and the camera jitter with the point on the light, and with the
//!   BSDF direction, (t, m, 4)-nets, each with exactly its t ([`T_CAMERA_LIGHT`],
//!   [`T_CAMERA_BSDF`], [`T_FIRST_VERTEX`]);
//! * **across other uses** only what padding can give: the 2-D projection of two different uses
//!   (the point on the light and the BSDF direction for `count` > 1, …) is a Latin
//!   hypercube at every 2ᵐ — each row and each column one point — but *not* a net (the uses are
//!   paired by independent shuffles). Their independence is tested in `sobol_stats.rs`.
//!
//! The t tables are checked against the unscrambled points of the Sobol dimensions that the
//! sampler documents ([`t_tables_are_those_of_the_unscrambled_dimensions`]); that a nested
//! scramble keeps t exactly (it maps every elementary interval onto one of the same shape) is
//! what the tests of the scrambled points then check.
//!
//! Negative twins: independent points, an Owen scramble that forgot the bit reversal, an index
//! shuffle that forgot it, a selection padded as a use of its own, and a first shading point
//! padded like the other uses, must each fail the test that guards against them.

use glam::Vec2;
use veach_sampling::owen::{fixed_to_f32, laine_karras_permutation, owen_scramble};
use veach_sampling::sobol::{
    UseSeeds, first_vertex_sobol_dimensions, owen_sobol_2d, owen_sobol_selection, pixel_hash,
    sobol_dimension,
};
use veach_sampling::{
    Draw, IndependentSampler, PixelSampler, SampleKey, Sampler, SobolSampler, dims,
};

/// 2-D uses, including path vertices at depths 1 and 3.
const USES_2D: [(&str, u32); 5] = [
    ("camera", dims::CAMERA),
    ("light point", dims::LIGHT_POINT),
    ("bsdf direction", dims::BSDF_DIRECTION),
    ("light point, depth 1", dims::LIGHT_POINT + dims::PER_VERTEX),
    (
        "bsdf direction, depth 3",
        dims::BSDF_DIRECTION + 3 * dims::PER_VERTEX,
    ),
];

/// 1-D uses, including one at depth 2.
const USES_1D: [(&str, u32); 5] = [
    ("technique choice", dims::TECHNIQUE_CHOICE),
    ("light select", dims::LIGHT_SELECT),
    ("bsdf lobe", dims::BSDF_LOBE),
    ("roulette", dims::ROULETTE),
    (
        "light select, depth 2",
        dims::LIGHT_SELECT + 2 * dims::PER_VERTEX,
    ),
];

/// t of every aligned block of 2ᵐ points, m = 0 … 10, of the first shading point's point on
/// the light (single draws): Sobol dimensions 2 and 3.
const T_LIGHT_POINT: [u32; 11] = [0, 0, 1, 2, 0, 1, 1, 1, 1, 1, 1];
/// The same for the first shading point's BSDF direction: dimensions 4 and 6.
const T_BSDF_DIRECTION: [u32; 11] = [0, 0, 0, 0, 0, 1, 2, 1, 2, 1, 1];
/// The first shading point's light selection and point on the light: dimensions 2, 3, 5.
const T_LIGHT_SELECTION: [u32; 11] = [0, 0, 1, 2, 1, 2, 2, 2, 2, 3, 3];
/// The first shading point's lobe choice and BSDF direction: dimensions 4, 6, 7.
const T_BSDF_SELECTION: [u32; 11] = [0, 0, 1, 1, 2, 3, 2, 2, 3, 3, 2];
/// The camera jitter and the first point on the light: dimensions 0, 1, 2, 3.
const T_CAMERA_LIGHT: [u32; 11] = [0, 0, 1, 2, 2, 2, 2, 2, 3, 3, 2];
/// The camera jitter and the first BSDF direction: dimensions 0, 1, 4, 6.
const T_CAMERA_BSDF: [u32; 11] = [0, 0, 1, 2, 3, 2, 2, 3, 3, 3, 3];
/// All eight coordinates of the camera and the first shading point, m = 0 … 8.
const T_FIRST_VERTEX: [u32; 9] = [0, 0, 1, 2, 3, 3, 4, 4, 4];

/// The t of a block of 2ᵐ points of the 2-D use `dim` drawn `count` times per pixel sample.
fn t_2d(dim: u32, count: u32, m: u32) -> u32 {
    match (dim, count) {
        (dims::LIGHT_POINT, 1) => T_LIGHT_POINT[m as usize],
        (dims::BSDF_DIRECTION, 1) => T_BSDF_DIRECTION[m as usize],
        _ => 0,
    }
}

/// The t of a block of 2ᵐ points of the selection `sel` and the point it selects for.
fn t_selection(sel: u32, count: u32, m: u32) -> u32 {
    match (sel, count) {
        (dims::LIGHT_SELECT, 1) => T_LIGHT_SELECTION[m as usize],
        (dims::BSDF_LOBE, 1) => T_BSDF_SELECTION[m as usize],
        // Dimensions 0, 1, 2 (no (0, m, 3)-net exists in base 2 from m = 2 on).
        _ => (m >= 2) as u32,
    }
}

/// Pixel samples of a 640 × 480 image in a few pixels under a few seeds.
fn keys() -> Vec<SampleKey> {
    let mut keys = Vec::new();
    for seed in [0u64, 1, 0xdead_beef_cafe] {
        for (x, y) in [(0, 0), (1, 0), (17, 9), (639, 479)] {
            keys.push(SampleKey {
                seed,
                x,
                y,
                width: 640,
                height: 480,
                index: 0,
            });
        }
    }
    keys
}

/// A point source under test: (pixel sample, draw) → point; 1-D draws put their value in `x`.
trait Source {
    fn point(&self, key: &SampleKey, draw: Draw, two_d: bool) -> Vec2;
}

struct Through<S>(std::marker::PhantomData<S>);

impl<S: PixelSampler> Source for Through<S> {
    fn point(&self, key: &SampleKey, draw: Draw, two_d: bool) -> Vec2 {
        let mut s = S::for_sample(key);
        if two_d {
            s.sample_2d(draw)
        } else {
            Vec2::new(s.sample_1d(draw), 0.0)
        }
    }
}

const SOBOL: Through<SobolSampler> = Through(std::marker::PhantomData);
const INDEPENDENT: Through<IndependentSampler> = Through(std::marker::PhantomData);

/// Negative twin: the sampler with one of its two scrambles broken.
struct Broken {
    /// The coordinates' scramble applies the reversed-domain hash without reversing the bits: a
    /// bijection of `u32`, but not nested (low digits change the leading ones).
    coordinates_unreversed: bool,
    /// The index shuffle does the same: blocks of consecutive numbers no longer map onto blocks.
    shuffle_unreversed: bool,
}

impl Source for Broken {
    fn point(&self, key: &SampleKey, draw: Draw, _two_d: bool) -> Vec2 {
        let n = key.index * draw.count + draw.index;
        let h = pixel_hash(key.seed, key.pixel());
        let seeds = UseSeeds::derive(h, draw.dimension, 0);
        // A single draw of the first shading point takes its Sobol dimensions of the camera's
        // shuffled number; every other draw dimensions 0 and 1 of its own.
        let (shuffle, [dx, dy]) = match first_vertex_sobol_dimensions(draw.dimension) {
            Some(d) if draw.count == 1 => (UseSeeds::derive(h, dims::CAMERA, 0).shuffle, d),
            _ => (seeds.shuffle, [0, 1]),
        };
        let shuffled = if self.shuffle_unreversed {
            laine_karras_permutation(n, shuffle)
        } else {
            owen_scramble(n, shuffle)
        };
        let [x, y] = [sobol_dimension(dx, shuffled), sobol_dimension(dy, shuffled)];
        let scramble = |v: u32, s: u32| {
            if self.coordinates_unreversed {
                laine_karras_permutation(v, s)
            } else {
                owen_scramble(v, s)
            }
        };
        Vec2::new(
            fixed_to_f32(scramble(x, seeds.x)),
            fixed_to_f32(scramble(y, seeds.y)),
        )
    }
}

/// A coordinate as 24-bit fixed point (exact: the samplers return multiples of 2⁻²⁴ in [0, 1)).
fn fixed(v: f32) -> u32 {
    let f = v as f64 * 16_777_216.0;
    assert!((0.0..16_777_216.0).contains(&f) && f.fract() == 0.0, "{v}");
    f as u32
}

/// The points of one use in one pixel, ordered by `n = s · count + j`, as 24-bit fixed point.
fn use_points(
    src: &impl Source,
    key: SampleKey,
    dim: u32,
    count: u32,
    spp: u32,
    two_d: bool,
) -> Vec<[u32; 2]> {
    let mut pts = Vec::with_capacity((spp * count) as usize);
    for s in 0..spp {
        let k = SampleKey { index: s, ..key };
        for j in 0..count {
            let p = src.point(&k, Draw::new(dim, j, count), two_d);
            pts.push([fixed(p.x), fixed(p.y)]);
        }
    }
    pts
}

/// The number of points in each elementary interval of shape 2⁻ᵃ × 2⁻ᵇ.
fn cell_counts(pts: &[[u32; 2]], a: u32, b: u32) -> Vec<u32> {
    let mut counts = vec![0u32; 1 << (a + b)];
    for p in pts {
        counts[(((p[0] >> (24 - a)) << b) | (p[1] >> (24 - b))) as usize] += 1;
    }
    counts
}

/// Every shape of elementary box of volume 2⁻q in K dimensions: the compositions of q into K
/// non-negative parts.
fn shapes<const K: usize>(q: u32) -> Vec<[u32; K]> {
    fn rec<const K: usize>(q: u32, k: usize, cur: &mut [u32; K], out: &mut Vec<[u32; K]>) {
        if k == K - 1 {
            cur[k] = q;
            out.push(*cur);
            return;
        }
        for a in 0..=q {
            cur[k] = a;
            rec(q - a, k + 1, cur, out);
        }
    }
    let mut out = Vec::new();
    rec(q, 0, &mut [0; K], &mut out);
    out
}

/// Err(box) unless `pts` (2ᵐ of them, 24-bit fixed point) is a (t, m, K)-net: every
/// elementary box of volume 2ᵗ⁻ᵐ holds exactly 2ᵗ points.
fn t_net<const K: usize>(pts: &[[u32; K]], t: u32) -> Result<(), String> {
    assert!(pts.len().is_power_of_two());
    let m = pts.len().trailing_zeros();
    assert!(t <= m);
    for shape in shapes::<K>(m - t) {
        let mut counts = vec![0u32; 1 << (m - t)];
        for p in pts {
            let mut cell = 0u32;
            for (x, &a) in p.iter().zip(&shape) {
                cell = (cell << a) | if a == 0 { 0 } else { x >> (24 - a) };
            }
            counts[cell as usize] += 1;
        }
        if let Some(c) = counts.iter().find(|&&c| c != 1 << t) {
            return Err(format!(
                "{} points, t = {t}, box 2^-{shape:?}: a box holds {c}",
                pts.len()
            ));
        }
    }
    Ok(())
}

/// Err unless `pts` is a (t, m, K)-net with exactly this t: a (t, m, K)-net and, for t > 0, not
/// a (t − 1, m, K)-net.
fn exact_t<const K: usize>(pts: &[[u32; K]], t: u32) -> Result<(), String> {
    t_net(pts, t)?;
    if t > 0 && t_net(pts, t - 1).is_ok() {
        return Err(format!(
            "{} points: a (t-1)-net, t = {t} expected",
            pts.len()
        ));
    }
    Ok(())
}

/// Err(shape) unless `pts` (2ᵐ of them) is a (0, m, 2)-net.
fn net(pts: &[[u32; 2]]) -> Result<(), String> {
    t_net(pts, 0)
}

/// Err unless every 1-D projection `axis` of `pts` (2ᵐ of them) has one point per 2⁻ᵐ interval.
fn stratified(pts: &[[u32; 2]], axis: usize) -> Result<(), String> {
    let m = pts.len().trailing_zeros();
    let (a, b) = if axis == 0 { (m, 0) } else { (0, m) };
    match cell_counts(pts, a, b).iter().find(|&&c| c != 1) {
        Some(c) => Err(format!(
            "{} points, axis {axis}: an interval holds {c}",
            pts.len()
        )),
        None => Ok(()),
    }
}

/// Applies `check` to every aligned block of 2ᵐ points, m ≤ `max_m`.
fn every_block<const K: usize>(
    pts: &[[u32; K]],
    max_m: u32,
    check: impl Fn(&[[u32; K]], u32) -> Result<(), String>,
) -> Result<(), String> {
    for m in 0..=max_m {
        let len = 1usize << m;
        for (b, block) in pts.chunks_exact(len).enumerate() {
            check(block, m).map_err(|e| format!("block {b} of 2^{m}: {e}"))?;
        }
    }
    Ok(())
}

const MAX_M: u32 = 10;

fn spp_for(count: u32) -> u32 {
    (1u32 << MAX_M).div_ceil(count)
}

#[test]
fn every_2d_use_is_a_net_at_every_power_of_two() {
    for count in [1u32, 2, 3, 4, 300] {
        for key in keys() {
            for (name, dim) in USES_2D {
                let pts = use_points(&SOBOL, key, dim, count, spp_for(count), true);
                let check = |b: &[[u32; 2]], m| exact_t(b, t_2d(dim, count, m));
                if let Err(e) = every_block(&pts, MAX_M, check) {
                    panic!("{name}, count {count}, {key:?}: {e}");
                }
            }
        }
    }
}

#[test]
fn every_1d_use_is_stratified_at_every_power_of_two() {
    for count in [1u32, 3, 300] {
        for key in keys() {
            for (name, dim) in USES_1D {
                let pts = use_points(&SOBOL, key, dim, count, spp_for(count), false);
                if let Err(e) = every_block(&pts, MAX_M, |b, _| stratified(b, 0)) {
                    panic!("{name}, count {count}, {key:?}: {e}");
                }
            }
        }
    }
}

/// Any prefix of N points, the union of the aligned blocks of the binary digits of N (N =
/// Σ 2ᵏ, each block a (tₖ, k, 2)-net): every elementary interval of area 2⁻ᵐ (m ≤ 12, every
/// shape) holds exactly 2ᵏ⁻ᵐ points of a block with k − tₖ ≥ m, and at most min(2ᵏ, 2ᵗᵏ) of a
/// smaller one (the interval lies in an elementary interval of area 2^(tₖ−k), which holds 2ᵗᵏ).
/// With t = 0 the bounds are ⌊N/2ᵐ⌋ and ⌊N/2ᵐ⌋ + popcount(N mod 2ᵐ).
fn prefix_bounds(pts: &[[u32; 2]], t: impl Fn(u32) -> u32) -> Result<(), String> {
    let n = pts.len() as u32;
    for m in 0..=12u32 {
        let (mut lo, mut hi) = (0, 0);
        for k in (0..32).filter(|k| n >> k & 1 == 1) {
            // (The t tables stop at 2^MAX_M: a longer block indexes past them and panics.)
            let tk = t(k);
            if k >= m + tk {
                lo += 1 << (k - m);
                hi += 1 << (k - m);
            } else {
                hi += 1 << k.min(tk);
            }
        }
        for a in 0..=m {
            for c in cell_counts(pts, a, m - a) {
                if c < lo || c > hi {
                    return Err(format!(
                        "N = {n}, shape 2^-{a} x 2^-{}: {c} points, not in [{lo}, {hi}]",
                        m - a
                    ));
                }
            }
        }
    }
    Ok(())
}

#[test]
fn any_sample_count_is_a_union_of_nets() {
    for (spp, count) in [
        (1u32, 1u32),
        (3, 1),
        (5, 1),
        (7, 1),
        (12, 1),
        (100, 1),
        (333, 1),
        (1000, 1),
        (1025, 1),
        (7, 3),
        (33, 3),
        (3, 300),
    ] {
        for key in keys() {
            for (name, dim) in USES_2D {
                let pts = use_points(&SOBOL, key, dim, count, spp, true);
                if let Err(e) = prefix_bounds(&pts, |k| t_2d(dim, count, k)) {
                    panic!("{name}, {spp} spp x {count}, {key:?}: {e}");
                }
            }
        }
    }
}

/// The pairs of different uses that an estimator combines within one technique sample or one
/// pixel sample: (first use, its axis, second use, its axis, both 2-D?).
const CROSS: [(&str, u32, bool, usize, u32, bool, usize); 5] = [
    (
        "light select / light point.x",
        dims::LIGHT_SELECT,
        false,
        0,
        dims::LIGHT_POINT,
        true,
        0,
    ),
    (
        "light select / light point.y",
        dims::LIGHT_SELECT,
        false,
        0,
        dims::LIGHT_POINT,
        true,
        1,
    ),
    (
        "bsdf lobe / bsdf direction.x",
        dims::BSDF_LOBE,
        false,
        0,
        dims::BSDF_DIRECTION,
        true,
        0,
    ),
    (
        "camera.x / light point.x",
        dims::CAMERA,
        true,
        0,
        dims::LIGHT_POINT,
        true,
        0,
    ),
    (
        "light point.y / bsdf direction.y",
        dims::LIGHT_POINT,
        true,
        1,
        dims::BSDF_DIRECTION,
        true,
        1,
    ),
];

fn cross_points(
    src: &impl Source,
    key: SampleKey,
    c: (&str, u32, bool, usize, u32, bool, usize),
    count: u32,
) -> Vec<[u32; 2]> {
    let (_, da, a2, aa, db, b2, ab) = c;
    let a = use_points(src, key, da, count, spp_for(count), a2);
    let b = use_points(src, key, db, count, spp_for(count), b2);
    a.iter().zip(&b).map(|(p, q)| [p[aa], q[ab]]).collect()
}

#[test]
fn pairs_across_uses_are_latin_hypercubes() {
    let (mut blocks, mut nets) = (0usize, 0usize);
    for count in [1u32, 300] {
        for key in keys() {
            for c in CROSS {
                let pts = cross_points(&SOBOL, key, c, count);
                let lhs = |b: &[[u32; 2]], _| stratified(b, 0).and(stratified(b, 1));
                if let Err(e) = every_block(&pts, MAX_M, lhs) {
                    panic!("{}, count {count}, {key:?}: {e}", c.0);
                }
                // Not asserted (padding does not promise it): how often a 16-point block happens
                // to be a net as well.
                for block in pts.chunks_exact(16) {
                    blocks += 1;
                    nets += net(block).is_ok() as usize;
                }
            }
        }
    }
    println!("cross-use 16-point blocks that are also (0,4,2)-nets: {nets} of {blocks}");
}

/// The selections and the 2-D uses they select for (`dims::selected_use`), at depths 0 and 2.
const SELECTIONS: [(&str, u32); 4] = [
    ("light select + light point", dims::LIGHT_SELECT),
    ("bsdf lobe + bsdf direction", dims::BSDF_LOBE),
    (
        "light select + light point, depth 2",
        dims::LIGHT_SELECT + 2 * dims::PER_VERTEX,
    ),
    (
        "bsdf lobe + bsdf direction, depth 1",
        dims::BSDF_LOBE + dims::PER_VERTEX,
    ),
];

/// The 3-D points (point.x, point.y, selection) of a selection use and the use it selects for,
/// ordered by `n = s · count + j`, as 24-bit fixed point. `padded`: the negative twin, whose
/// selection is a use of its own (its own index shuffle), as every other 1-D use.
fn selection_points(key: SampleKey, sel: u32, count: u32, spp: u32, padded: bool) -> Vec<[u32; 3]> {
    let mut pts = Vec::with_capacity((spp * count) as usize);
    for s in 0..spp {
        let k = SampleKey { index: s, ..key };
        let mut smp = SobolSampler::for_sample(&k);
        for j in 0..count {
            let z = if padded {
                let n = s * count + j;
                let own = UseSeeds::derive(pixel_hash(k.seed, k.pixel()), sel, 0);
                fixed_to_f32(owen_sobol_selection(n, &own, own.x))
            } else {
                smp.sample_1d(Draw::new(sel, j, count))
            };
            let p = smp.sample_2d(Draw::new(sel + 1, j, count));
            pts.push([fixed(p.x), fixed(p.y), fixed(z)]);
        }
    }
    pts
}

/// A selection and the point it selects for are one Owen-scrambled (1, 3)-sequence: every
/// aligned block of 2ᵐ of their points (m = 1 … 10) is a (1, m, 3)-net, for several draws per
/// pixel sample and for single draws past the first shading point. So the points that select a
/// light of probability 2⁻ᵏ are a (1, m − k, 2)-net on that light's square; the point's own two
/// coordinates stay a (0, m, 2)-net (`every_2d_use_is_a_net_at_every_power_of_two`). The first
/// shading point's single draws are coordinates of the camera's point, a (t, m, 3)-net with
/// their Sobol dimensions' t.
#[test]
fn selection_and_selected_point_are_a_3d_net() {
    for count in [1u32, 3, 300] {
        for key in keys() {
            for (name, sel) in SELECTIONS {
                let pts = selection_points(key, sel, count, spp_for(count), false);
                let check = |b: &[[u32; 3]], m| exact_t(b, t_selection(sel, count, m));
                if let Err(e) = every_block(&pts, MAX_M, check) {
                    panic!("{name}, count {count}, {key:?}: {e}");
                }
            }
        }
    }
}

/// The single draws of the camera and the first shading point of pixel samples 0 … spp − 1, as
/// one 8-D point each: camera x, y, light point x, y, light selection, BSDF direction x, y,
/// lobe choice. `padded`: the negative twin, each use the point of its own shuffle (as every
/// use past the first shading point).
fn first_vertex_points(key: SampleKey, spp: u32, padded: bool) -> Vec<[u32; 8]> {
    let h = pixel_hash(key.seed, key.pixel());
    let seeds = |d: u32| UseSeeds::derive(h, d, 0);
    (0..spp)
        .map(|s| {
            let mut smp = SobolSampler::for_sample(&SampleKey { index: s, ..key });
            let mut two = |d: u32| {
                let p = if padded {
                    let [x, y] = owen_sobol_2d(s, &seeds(d));
                    Vec2::new(fixed_to_f32(x), fixed_to_f32(y))
                } else {
                    smp.sample_2d(Draw::once(d))
                };
                [fixed(p.x), fixed(p.y)]
            };
            let [cx, cy] = two(dims::CAMERA);
            let [lx, ly] = two(dims::LIGHT_POINT);
            let [bx, by] = two(dims::BSDF_DIRECTION);
            let mut one = |sel: u32| {
                let z = if padded {
                    fixed_to_f32(owen_sobol_selection(s, &seeds(sel + 1), seeds(sel).x))
                } else {
                    smp.sample_1d(Draw::once(sel))
                };
                fixed(z)
            };
            let (ls, bl) = (one(dims::LIGHT_SELECT), one(dims::BSDF_LOBE));
            [cx, cy, lx, ly, ls, bx, by, bl]
        })
        .collect()
}

/// The camera jitter and the first shading point's single draws are coordinates of one
/// Owen-scrambled Sobol point: every aligned block of 2ᵐ of them is a (t, m, 8)-net (m ≤ 8),
/// and the camera with the point on the light, and with the BSDF direction, (t, m, 4)-nets
/// (m ≤ 10), each with exactly the t of its Sobol dimensions. So the jitter and the technique
/// points are stratified jointly, where padding pairs them at random.
#[test]
fn camera_and_first_shading_point_are_one_net() {
    for key in keys() {
        let pts = first_vertex_points(key, 1 << MAX_M, false);
        let light: Vec<[u32; 4]> = pts.iter().map(|p| [p[0], p[1], p[2], p[3]]).collect();
        let bsdf: Vec<[u32; 4]> = pts.iter().map(|p| [p[0], p[1], p[5], p[6]]).collect();
        let r = every_block(&light, MAX_M, |b, m| exact_t(b, T_CAMERA_LIGHT[m as usize]))
            .and(every_block(&bsdf, MAX_M, |b, m| {
                exact_t(b, T_CAMERA_BSDF[m as usize])
            }))
            .and(every_block(&pts[..256], 8, |b, m| {
                exact_t(b, T_FIRST_VERTEX[m as usize])
            }));
        if let Err(e) = r {
            panic!("{key:?}: {e}");
        }
    }
}

/// The Sobol dimensions of the camera's and the first shading point's single draws are the
/// module documentation's table, and no other use has any.
#[test]
fn first_vertex_dimensions_are_the_documented_table() {
    let table = [
        (dims::CAMERA, [0, 1]),
        (dims::LIGHT_POINT, [2, 3]),
        (dims::LIGHT_SELECT, [5, 5]),
        (dims::BSDF_DIRECTION, [4, 6]),
        (dims::BSDF_LOBE, [7, 7]),
    ];
    for (u, d) in table {
        assert_eq!(first_vertex_sobol_dimensions(u), Some(d), "use {u}");
    }
    for u in 0..5 * dims::PER_VERTEX {
        if table.iter().all(|&(v, _)| v != u) {
            assert_eq!(first_vertex_sobol_dimensions(u), None, "use {u}");
        }
    }
}

/// The tables of t are those of the unscrambled Sobol dimensions that
/// `first_vertex_sobol_dimensions` documents (the first block and one at an offset: a digital
/// sequence's aligned blocks are digital shifts of each other), so the tests above check the
/// scramble against the construction, not against a table fitted to the sampler's output.
#[test]
fn t_tables_are_those_of_the_unscrambled_dimensions() {
    let d = |u: u32| first_vertex_sobol_dimensions(u).unwrap();
    let ([c0, c1], [l0, l1], [ls, _], [b0, b1], [bl, _]) = (
        d(dims::CAMERA),
        d(dims::LIGHT_POINT),
        d(dims::LIGHT_SELECT),
        d(dims::BSDF_DIRECTION),
        d(dims::BSDF_LOBE),
    );
    let at = |n: u32, ds: &[usize]| -> Vec<u32> {
        ds.iter().map(|&k| sobol_dimension(k, n) >> 8).collect()
    };
    fn block<const K: usize>(f: &impl Fn(u32) -> Vec<u32>, start: u32, m: u32) -> Vec<[u32; K]> {
        (start..start + (1 << m))
            .map(|n| f(n).try_into().unwrap())
            .collect()
    }
    for start_block in [0u32, 5] {
        for m in 0..=MAX_M {
            let start = start_block << m;
            let checks = [
                exact_t(&block::<2>(&|n| at(n, &[c0, c1]), start, m), 0),
                exact_t(
                    &block::<2>(&|n| at(n, &[l0, l1]), start, m),
                    T_LIGHT_POINT[m as usize],
                ),
                exact_t(
                    &block::<2>(&|n| at(n, &[b0, b1]), start, m),
                    T_BSDF_DIRECTION[m as usize],
                ),
                exact_t(
                    &block::<3>(&|n| at(n, &[l0, l1, ls]), start, m),
                    T_LIGHT_SELECTION[m as usize],
                ),
                exact_t(
                    &block::<3>(&|n| at(n, &[b0, b1, bl]), start, m),
                    T_BSDF_SELECTION[m as usize],
                ),
                exact_t(
                    &block::<4>(&|n| at(n, &[c0, c1, l0, l1]), start, m),
                    T_CAMERA_LIGHT[m as usize],
                ),
                exact_t(
                    &block::<4>(&|n| at(n, &[c0, c1, b0, b1]), start, m),
                    T_CAMERA_BSDF[m as usize],
                ),
            ];
            for (i, c) in checks.iter().enumerate() {
                if let Err(e) = c {
                    panic!("table {i}, block {start_block} of 2^{m}: {e}");
                }
            }
            if m <= 8 {
                let all = [c0, c1, l0, l1, ls, b0, b1, bl];
                let b = block::<8>(&|n| at(n, &all), start, m);
                exact_t(&b, T_FIRST_VERTEX[m as usize]).unwrap();
            }
        }
    }
}

// ---- negative twins ----

/// A selection padded like every other use (its own index shuffle) is only a Latin hypercube
/// with the point it selects for: the 3-D net test must catch it.
#[test]
fn padded_selection_fails_the_3d_net_test() {
    for key in keys() {
        for (name, sel) in SELECTIONS {
            let pts = selection_points(key, sel, 1, 1 << MAX_M, true);
            let failed = (1..=MAX_M).any(|m| {
                pts.chunks_exact(1 << m)
                    .any(|block| t_net(block, t_selection(sel, 1, m)).is_err())
            });
            assert!(
                failed,
                "{name} {key:?}: a padded selection kept every 3-D net"
            );
        }
    }
}

/// The first shading point padded like the other uses (each use its own index shuffle) pairs
/// the jitter and the technique points at random: the 4-D net tests must catch it.
#[test]
fn padded_first_shading_point_fails_the_camera_net_test() {
    for key in keys() {
        let pts = first_vertex_points(key, 1 << MAX_M, true);
        for (name, [a, b]) in [("light point", [2, 3]), ("bsdf direction", [5, 6])] {
            let four: Vec<[u32; 4]> = pts.iter().map(|p| [p[0], p[1], p[a], p[b]]).collect();
            let t = if a == 2 {
                T_CAMERA_LIGHT
            } else {
                T_CAMERA_BSDF
            };
            let kept = every_block(&four, MAX_M, |blk, m| t_net(blk, t[m as usize]));
            assert!(
                kept.is_err(),
                "{name} {key:?}: padded points kept every 4-D net"
            );
        }
    }
}

#[test]
fn independent_points_fail_the_net_and_latin_hypercube_tests() {
    for key in keys() {
        for (name, dim) in USES_2D {
            let pts = use_points(&INDEPENDENT, key, dim, 1, 16, true);
            assert!(
                net(&pts).is_err(),
                "{name} {key:?}: 16 independent points form a net"
            );
            let pts = use_points(&INDEPENDENT, key, dim, 1, 100, true);
            assert!(
                prefix_bounds(&pts, |_| 0).is_err(),
                "{name} {key:?}: independent prefix within net bounds"
            );
        }
        for c in CROSS {
            let pts: Vec<_> = cross_points(&INDEPENDENT, key, c, 1)[..16].to_vec();
            assert!(
                stratified(&pts, 0).is_err(),
                "{}: independent points stratified",
                c.0
            );
        }
    }
}

/// The twin matches the real sampler when nothing is broken (so the twins differ from the
/// sampler only in the broken part).
#[test]
fn unbroken_twin_reproduces_the_sampler() {
    let ok = Broken {
        coordinates_unreversed: false,
        shuffle_unreversed: false,
    };
    for key in keys() {
        for (_, dim) in USES_2D {
            for count in [1, 3] {
                assert_eq!(
                    use_points(&ok, key, dim, count, 50, true),
                    use_points(&SOBOL, key, dim, count, 50, true)
                );
            }
        }
    }
}

#[test]
fn scramble_without_bit_reversal_fails_the_net_test() {
    let twin = Broken {
        coordinates_unreversed: true,
        shuffle_unreversed: false,
    };
    for key in keys() {
        for (name, dim) in USES_2D {
            let pts = use_points(&twin, key, dim, 1, 1 << MAX_M, true);
            let r = every_block(&pts, MAX_M, |b, m| t_net(b, t_2d(dim, 1, m)));
            assert!(
                r.is_err(),
                "{name} {key:?}: a non-nested scramble kept every net"
            );
        }
    }
}

#[test]
fn shuffle_without_bit_reversal_fails_the_net_test() {
    let twin = Broken {
        coordinates_unreversed: false,
        shuffle_unreversed: true,
    };
    for key in keys() {
        for (name, dim) in USES_2D {
            let pts = use_points(&twin, key, dim, 1, 1 << MAX_M, true);
            let r = every_block(&pts, MAX_M, |b, m| t_net(b, t_2d(dim, 1, m)));
            assert!(
                r.is_err(),
                "{name} {key:?}: a non-nested shuffle kept every net"
            );
        }
    }
}
