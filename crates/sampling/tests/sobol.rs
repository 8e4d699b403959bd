//! Exact stratification of the Owen-scrambled Sobol sampler, through its public `Sampler` API.
//!
//! What is required, and why (see `veach_sampling::sobol`):
//! * **within a 2-D use** (CAMERA, LIGHT_POINT, BSDF_DIRECTION, also at deeper path vertices):
//!   every aligned block of 2ᵐ points of the ordered set `n = s · count + j` is a
//!   (0, m, 2)-net — every elementary interval of area 2⁻ᵐ holds exactly one point — for
//!   `count = 1` and `count > 1` (the set over the pixel samples `s` and the draws `j`), in
//!   several pixels under several seeds;
//! * **every 1-D projection** of every use is stratified the same way;
//! * **any prefix length** `N` (a sample count that is not a power of two, or a `--time` render
//!   stopped anywhere): every elementary interval of area 2⁻ᵐ holds between `⌊N/2ᵐ⌋` and
//!   `⌊N/2ᵐ⌋ + popcount(N mod 2ᵐ)` points;
//! * **a selection and what it selects** (the light selection and the point on the light, the
//!   lobe choice and the BSDF direction: `dims::selected_use`) are one 3-D point: every aligned
//!   block of 2ᵐ of them is a (1, m, 3)-net — every elementary box of volume 2¹⁻ᵐ holds exactly
//!   two points (t = 1 is the best any base-2 construction can do with a (0, 2) pair in it, see
//!   the module documentation of `veach_sampling::sobol`);
//! * **across other uses** only what padding can give: the 2-D projection of two different uses
//!   (the camera jitter and the point on the light of the same pixel sample, …) is a Latin
//!   hypercube at every 2ᵐ — each row and each column one point — but *not* a net (the uses are
//!   paired by independent shuffles). Their independence is tested in `sobol_stats.rs`.
//!
//! Negative twins: independent points, an Owen scramble that forgot the bit reversal, an index
//! shuffle that forgot it, and a selection padded as a use of its own, must each fail the test
//! that guards against them.

use glam::Vec2;
use veach_sampling::owen::{fixed_to_f32, laine_karras_permutation, owen_scramble};
use veach_sampling::sobol::{UseSeeds, owen_sobol_selection, pixel_hash, sobol_2d};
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
        let seeds = UseSeeds::derive(pixel_hash(key.seed, key.pixel()), draw.dimension, 0);
        let shuffled = if self.shuffle_unreversed {
            laine_karras_permutation(n, seeds.shuffle)
        } else {
            owen_scramble(n, seeds.shuffle)
        };
        let [x, y] = sobol_2d(shuffled);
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

/// Err(shape) unless `pts` (2ᵐ of them) is a (0, m, 2)-net.
fn net(pts: &[[u32; 2]]) -> Result<(), String> {
    assert!(pts.len().is_power_of_two());
    let m = pts.len().trailing_zeros();
    for a in 0..=m {
        if let Some(c) = cell_counts(pts, a, m - a).iter().find(|&&c| c != 1) {
            return Err(format!(
                "{} points, shape 2^-{a} x 2^-{}: a cell holds {c}",
                pts.len(),
                m - a
            ));
        }
    }
    Ok(())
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
fn every_block(
    pts: &[[u32; 2]],
    max_m: u32,
    check: impl Fn(&[[u32; 2]]) -> Result<(), String>,
) -> Result<(), String> {
    for m in 0..=max_m {
        let len = 1usize << m;
        for (b, block) in pts.chunks_exact(len).enumerate() {
            check(block).map_err(|e| format!("block {b} of 2^{m}: {e}"))?;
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
                if let Err(e) = every_block(&pts, MAX_M, net) {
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
                if let Err(e) = every_block(&pts, MAX_M, |b| stratified(b, 0)) {
                    panic!("{name}, count {count}, {key:?}: {e}");
                }
            }
        }
    }
}

/// Any prefix of N points: every elementary interval of area 2⁻ᵐ (m ≤ 12, every shape) holds
/// between ⌊N/2ᵐ⌋ and ⌊N/2ᵐ⌋ + popcount(N mod 2ᵐ) points.
fn prefix_bounds(pts: &[[u32; 2]]) -> Result<(), String> {
    let n = pts.len() as u32;
    for m in 0..=12u32 {
        let lo = n >> m;
        let hi = lo + (n & ((1 << m) - 1)).count_ones();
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
                if let Err(e) = prefix_bounds(&pts) {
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
                let lhs = |b: &[[u32; 2]]| stratified(b, 0).and(stratified(b, 1));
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

/// Err(box) unless `pts` (2ᵐ of them, m ≥ 1) is a (1, m, 3)-net: every elementary box
/// 2⁻ᵃ × 2⁻ᵇ × 2⁻ᶜ of volume 2¹⁻ᵐ holds exactly two points.
fn net_1_3(pts: &[[u32; 3]]) -> Result<(), String> {
    assert!(pts.len().is_power_of_two() && pts.len() >= 2);
    let q = pts.len().trailing_zeros() - 1;
    for a in 0..=q {
        for b in 0..=q - a {
            let c = q - a - b;
            let mut counts = vec![0u32; 1 << q];
            for p in pts {
                let cell = ((p[0] >> (24 - a)) << (b + c))
                    | ((p[1] >> (24 - b)) << c)
                    | (p[2] >> (24 - c));
                counts[cell as usize] += 1;
            }
            if let Some(k) = counts.iter().find(|&&k| k != 2) {
                return Err(format!(
                    "{} points, box 2^-{a} x 2^-{b} x 2^-{c}: a box holds {k}",
                    pts.len()
                ));
            }
        }
    }
    Ok(())
}

/// A selection and the point it selects for are one Owen-scrambled (1, 3)-sequence: every
/// aligned block of 2ᵐ of their points (m = 1 … 10) is a (1, m, 3)-net, for one and for several
/// draws per pixel sample. So the points that select a light of probability 2⁻ᵏ are a
/// (1, m − k, 2)-net on that light's square; the point's own two coordinates stay a
/// (0, m, 2)-net (`every_2d_use_is_a_net_at_every_power_of_two`).
#[test]
fn selection_and_selected_point_are_a_3d_net() {
    for count in [1u32, 3, 300] {
        for key in keys() {
            for (name, sel) in SELECTIONS {
                let pts = selection_points(key, sel, count, spp_for(count), false);
                for m in 1..=MAX_M {
                    for (b, block) in pts.chunks_exact(1 << m).enumerate() {
                        if let Err(e) = net_1_3(block) {
                            panic!("{name}, count {count}, {key:?}, block {b} of 2^{m}: {e}");
                        }
                    }
                }
            }
        }
    }
}

// ---- negative twins ----

/// A selection padded like every other use (its own index shuffle) is only a Latin hypercube
/// with the point it selects for: the (1, m, 3)-net test must catch it.
#[test]
fn padded_selection_fails_the_3d_net_test() {
    for key in keys() {
        for (name, sel) in SELECTIONS {
            let pts = selection_points(key, sel, 1, 1 << MAX_M, true);
            let failed = (1..=MAX_M).any(|m| {
                pts.chunks_exact(1 << m)
                    .any(|block| net_1_3(block).is_err())
            });
            assert!(
                failed,
                "{name} {key:?}: a padded selection kept every 3-D net"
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
                prefix_bounds(&pts).is_err(),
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
            let r = every_block(&pts, MAX_M, net);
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
            let r = every_block(&pts, MAX_M, net);
            assert!(
                r.is_err(),
                "{name} {key:?}: a non-nested shuffle kept every net"
            );
        }
    }
}
