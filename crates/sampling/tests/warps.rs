//! Goodness-of-fit and normalisation tests of every warp against its own pdf.
//!
//! Each χ² case runs at family-wise significance 0.01, Šidák-corrected over the cases of this
//! file; every harness has a negative twin (a deliberately wrong pdf) that must fail.

use glam::{DVec3, Vec2, Vec3};
use std::f64::consts::PI;
use veach_sampling::chi2::{SphericalGrid, chi2_from_counts, chi2_test, integrate_sphere};
use veach_sampling::stats::sidak;
use veach_sampling::warp::*;
use veach_sampling::{AliasTable, Pcg32};

/// Number of positive χ² cases in this file (for the Šidák correction).
const CASES: usize = 14;
const SAMPLES: usize = 1_000_000;

fn significance() -> f64 {
    sidak(0.01, CASES)
}

fn check(name: &str, outcome: veach_sampling::chi2::Chi2Outcome) {
    println!("chi2 {name}: {outcome}");
    assert!(outcome.passes(significance()), "{name}: {outcome}");
}

#[test]
fn chi2_cosine_hemisphere() {
    let grid = SphericalGrid::sphere(16);
    let o = chi2_test(
        &grid,
        SAMPLES,
        1,
        |r| Some(sample_cosine_hemisphere(r.next_2d())),
        |w| pdf_cosine_hemisphere(w.z).value() as f64,
    );
    check("cosine hemisphere", o);
}

#[test]
fn chi2_uniform_hemisphere_and_sphere() {
    let grid = SphericalGrid::sphere(16);
    let o = chi2_test(
        &grid,
        SAMPLES,
        2,
        |r| Some(sample_uniform_hemisphere(r.next_2d())),
        |w| pdf_uniform_hemisphere(w.z).value() as f64,
    );
    check("uniform hemisphere", o);
    let o = chi2_test(
        &grid,
        SAMPLES,
        3,
        |r| Some(sample_uniform_sphere(r.next_2d())),
        |_| pdf_uniform_sphere().value() as f64,
    );
    check("uniform sphere", o);
}

#[test]
fn negative_cosine_sampler_against_uniform_pdf_fails() {
    let grid = SphericalGrid::sphere(16);
    let o = chi2_test(
        &grid,
        SAMPLES,
        4,
        |r| Some(sample_cosine_hemisphere(r.next_2d())),
        |w| pdf_uniform_hemisphere(w.z).value() as f64,
    );
    assert!(!o.passes(significance()), "a wrong pdf passed: {o}");
}

fn cone_case(name: &str, cone: UniformCone, seed: u64) {
    let omc = cone.one_minus_cos_theta_max() as f64;
    let theta_max = (1.0 - omc).acos();
    let axis = Vec3::new(0.3, -0.2, 0.9).normalize();
    let frame = veach_sampling::Frame::from_normal(axis);
    let grid = SphericalGrid::cap(axis, (theta_max * 1.3).min(PI), 10, 20);
    // The pdf is 1/Ω inside the cone; measure "inside" in f64 from the angle to the axis.
    let pdf = |w: Vec3| {
        let c = (w.as_dvec3().normalize()).dot(axis.as_dvec3());
        let one_minus_cos = {
            let s2 = w
                .as_dvec3()
                .normalize()
                .cross(axis.as_dvec3())
                .length_squared();
            if c > 0.0 { s2 / (1.0 + c) } else { 1.0 - c }
        };
        if one_minus_cos <= omc {
            1.0 / (2.0 * PI * omc)
        } else {
            0.0
        }
    };
    let o = chi2_test(
        &grid,
        SAMPLES,
        seed,
        |r| Some(frame.to_world(cone.sample(r.next_2d())).normalize()),
        pdf,
    );
    check(name, o);
}

#[test]
fn chi2_uniform_cone_wide_medium_and_tiny() {
    cone_case("cone cos=-0.3", UniformCone::from_cos_theta_max(-0.3), 5);
    cone_case("cone sin2=0.25", UniformCone::from_sin2_theta_max(0.25), 6);
    // r/d = 1e-3: 1 − cos θmax = 5e-7, below f32 resolution near 1.
    cone_case("cone sin2=1e-6", UniformCone::from_sin2_theta_max(1e-6), 7);
}

#[test]
fn negative_cone_with_cos_theta_max_from_f32_subtraction_fails() {
    // The naive 1 − cos θmax in f32 for r/d = 1e-4 is 0 instead of 5e-9.
    let good = UniformCone::from_sin2_theta_max(1e-8);
    let naive = UniformCone::from_cos_theta_max((1.0f32 - 1e-8).sqrt());
    let exact = 2.0 * PI * (1.0 - (1.0f64 - 1e-8).sqrt());
    assert!((good.solid_angle() as f64 / exact - 1.0).abs() < 1e-5);
    let naive_error = (naive.solid_angle() as f64 / exact - 1.0).abs();
    assert!(
        naive_error > 0.5,
        "f32 subtraction is accurate after all? error {naive_error}"
    );
}

#[test]
fn cone_solid_angle_is_accurate_for_tiny_cones() {
    for s2 in [1e-12f64, 1e-9, 1e-6, 1e-3, 0.5, 1.0] {
        let cone = UniformCone::from_sin2_theta_max(s2 as f32);
        let exact = 2.0 * PI * s2 / (1.0 + (1.0 - s2).sqrt());
        let rel = (cone.solid_angle() as f64 / exact - 1.0).abs();
        assert!(rel < 1e-6, "sin2 = {s2}: rel error {rel}");
        // Samples stay inside the cone and unit length.
        let mut rng = Pcg32::new(9, 9);
        for _ in 0..1000 {
            let w = cone.sample(rng.next_2d()).as_dvec3();
            assert!((w.length() - 1.0).abs() < 1e-6);
            let sin2 = w.x * w.x + w.y * w.y;
            assert!(sin2 <= s2 * (1.0 + 1e-5) + 1e-14);
        }
    }
}

/// Ray–triangle intersection in f64 (Möller–Trumbore), for the tests' pdf closures.
fn hits_triangle(p: DVec3, w: DVec3, v: &[Vec3; 3]) -> bool {
    let (v0, v1, v2) = (v[0].as_dvec3(), v[1].as_dvec3(), v[2].as_dvec3());
    let (e1, e2) = (v1 - v0, v2 - v0);
    let pv = w.cross(e2);
    let det = e1.dot(pv);
    if det.abs() < 1e-300 {
        return false;
    }
    let s = p - v0;
    let b1 = s.dot(pv) / det;
    let q = s.cross(e1);
    let b2 = w.dot(q) / det;
    let t = e2.dot(q) / det;
    b1 >= 0.0 && b2 >= 0.0 && b1 + b2 <= 1.0 && t > 0.0
}

/// The χ² case of a spherical triangle, binned on a cap of `res` = (θ′, φ′) cells about its
/// centroid. The pdf is discontinuous at the edges, and the harness's quadrature sees each cell
/// through a few Simpson points: a cell whose points all miss a corner sliver integrates it to 0.
/// The sampled-fraction test measures the mass so lost (returned fraction 1 against ∫pdf), so
/// each case uses a grid on which it is below the harness's `INTEGRAL_TOLERANCE`.
fn spherical_triangle_case(name: &str, p: Vec3, v: [Vec3; 3], res: (usize, usize), seed: u64) {
    let centroid = (v[0] + v[1] + v[2]) / 3.0 - p;
    let axis = centroid.normalize();
    let max_angle = v
        .iter()
        .map(|x| (*x - p).normalize().dot(axis).clamp(-1.0, 1.0).acos())
        .fold(0.0f32, f32::max) as f64;
    let grid = SphericalGrid::cap(axis, (max_angle * 1.2).min(PI), res.0, res.1);
    let omega = spherical_triangle_solid_angle(p, &v) as f64;
    let mut misses = 0usize;
    let o = chi2_test(
        &grid,
        SAMPLES,
        seed,
        |r| {
            let s = sample_spherical_triangle(p, &v, r.next_2d())?;
            // The barycentric point lies along wi.
            let q = v[0] * s.barycentrics[0] + v[1] * s.barycentrics[1] + v[2] * s.barycentrics[2];
            if (q - p).normalize().dot(s.wi) < 1.0 - 1e-4 {
                misses += 1;
            }
            Some(s.wi)
        },
        |w| {
            if hits_triangle(p.as_dvec3(), w.as_dvec3(), &v) {
                1.0 / omega
            } else {
                0.0
            }
        },
    );
    assert_eq!(
        misses, 0,
        "{name}: barycentrics disagree with the direction in {misses} of {SAMPLES} samples"
    );
    check(name, o);
}

#[test]
fn chi2_spherical_triangle() {
    let p = Vec3::ZERO;
    spherical_triangle_case(
        "spherical triangle medium",
        p,
        [
            Vec3::new(-1.0, -0.5, 2.0),
            Vec3::new(1.0, -0.3, 2.2),
            Vec3::new(0.2, 1.0, 1.8),
        ],
        (12, 24),
        10,
    );
    // Large: subtends about a quarter of the hemisphere.
    spherical_triangle_case(
        "spherical triangle large",
        p,
        [
            Vec3::new(-3.0, -3.0, 0.5),
            Vec3::new(3.0, -3.0, 0.5),
            Vec3::new(0.0, 3.0, 0.5),
        ],
        (12, 24),
        11,
    );
    // Tiny: Ω ≈ 4e-4 sr, just above `SPHERICAL_TRIANGLE_MIN_SOLID_ANGLE`, the smallest solid
    // angle for which the f32 map is trusted (below it, lights sample the area instead). On
    // 12 × 24 cells the quadrature loses 2.5e-4 of ∫pdf between its points (the fraction test
    // fails there: 10⁶ of 10⁶ samples returned against an expected fraction of 0.99975; the f32
    // solid angle is accurate to 1.3e-8), on 24 × 48 cells 2.6e-5.
    spherical_triangle_case(
        "spherical triangle tiny",
        p,
        [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.028, 0.0, 1.0),
            Vec3::new(0.0, 0.028, 1.0),
        ],
        (24, 48),
        12,
    );
    // Near-degenerate sliver (20:1): one vertex close to the opposite edge. Thinner slivers
    // defeat the quadrature of the expected counts (a cell whose Simpson points all miss the
    // sliver integrates to 0), not the sampler.
    spherical_triangle_case(
        "spherical triangle sliver",
        p,
        [
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 0.1, 1.0),
        ],
        (12, 24),
        13,
    );
}

#[test]
fn negative_spherical_triangle_with_area_pdf_fails() {
    // Using the area density as if it were the solid-angle density must fail.
    let p = Vec3::ZERO;
    let v = [
        Vec3::new(-3.0, -3.0, 0.5),
        Vec3::new(3.0, -3.0, 0.5),
        Vec3::new(0.0, 3.0, 0.5),
    ];
    let grid = SphericalGrid::cap(Vec3::Z, 1.5, 12, 24);
    let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
    let area = triangle_area(&v) as f64;
    let o = chi2_test(
        &grid,
        SAMPLES,
        14,
        |r| sample_spherical_triangle(p, &v, r.next_2d()).map(|s| s.wi),
        |w| {
            if !hits_triangle(p.as_dvec3(), w.as_dvec3(), &v) {
                return 0.0;
            }
            let t = 0.5 / w.z as f64;
            let cos = (w.dot(n) as f64).abs();
            t * t / (area * cos) * 0.9 + 0.1 / (2.0 * PI)
        },
    );
    assert!(!o.passes(significance()), "a wrong pdf passed: {o}");
}

#[test]
fn solid_angle_matches_closed_forms() {
    // An octant triangle: Ω = 4π/8.
    let v = [Vec3::X, Vec3::Y, Vec3::Z];
    assert!((spherical_triangle_solid_angle(Vec3::ZERO, &v) as f64 - PI / 2.0).abs() < 1e-6);
    // A tiny triangle: Ω ≈ A cos / d².
    let v = [
        Vec3::new(0.0, 0.0, 10.0),
        Vec3::new(1e-3, 0.0, 10.0),
        Vec3::new(0.0, 1e-3, 10.0),
    ];
    let approx = 0.5e-6 / 100.0;
    let omega = spherical_triangle_solid_angle(Vec3::ZERO, &v) as f64;
    assert!((omega / approx - 1.0).abs() < 1e-3, "{omega} vs {approx}");
}

#[test]
fn pdfs_integrate_to_one() {
    let grid = SphericalGrid::sphere(8);
    type Pdf = Box<dyn Fn(Vec3) -> f64>;
    let cases: [(&str, Pdf); 3] = [
        (
            "cosine",
            Box::new(|w: Vec3| pdf_cosine_hemisphere(w.z).value() as f64),
        ),
        (
            "uniform hemisphere",
            Box::new(|w: Vec3| pdf_uniform_hemisphere(w.z).value() as f64),
        ),
        (
            "uniform sphere",
            Box::new(|_| pdf_uniform_sphere().value() as f64),
        ),
    ];
    for (name, pdf) in cases {
        let total = integrate_sphere(&grid, &*pdf);
        assert!((total - 1.0).abs() < 1e-4, "{name}: {total}");
    }
    // The spherical triangle's pdf over the directions that hit it.
    let v = [
        Vec3::new(-1.0, -0.5, 2.0),
        Vec3::new(1.0, -0.3, 2.2),
        Vec3::new(0.2, 1.0, 1.8),
    ];
    let omega = spherical_triangle_solid_angle(Vec3::ZERO, &v) as f64;
    let grid = SphericalGrid::cap(Vec3::Z, 1.2, 16, 32);
    let total = integrate_sphere(&grid, &|w| {
        if hits_triangle(DVec3::ZERO, w.as_dvec3(), &v) {
            1.0 / omega
        } else {
            0.0
        }
    });
    // Discontinuous integrand: quadrature error ~ boundary cells only.
    assert!((total - 1.0).abs() < 2e-3, "spherical triangle: {total}");
}

#[test]
fn chi2_concentric_disk() {
    // Polar grid on the unit disk: ring i, sector j has area fraction ((i+1)² − i²)/R² / S.
    let (rings, sectors) = (12usize, 24usize);
    let mut obs = vec![0f64; rings * sectors];
    let mut rng = Pcg32::new(15, 1);
    for _ in 0..SAMPLES {
        let d = sample_concentric_disk(rng.next_2d());
        assert!(d.length_squared() <= 1.0 + 1e-6);
        let r = (d.length() as f64).min(1.0 - 1e-12);
        let mut phi = (d.y as f64).atan2(d.x as f64);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let i = ((r * r * rings as f64) as usize).min(rings - 1); // equal-area rings
        let j = ((phi / (2.0 * PI) * sectors as f64) as usize).min(sectors - 1);
        obs[i * sectors + j] += 1.0;
    }
    let exp = vec![SAMPLES as f64 / (rings * sectors) as f64; rings * sectors];
    check(
        "concentric disk",
        chi2_from_counts(&obs, &exp, 5.0, SAMPLES as f64),
    );
    assert_eq!(
        pdf_concentric_disk(Vec2::new(0.5, 0.5)).value(),
        std::f32::consts::FRAC_1_PI
    );
}

/// Expected counts of uniform barycentrics on a k × k grid over (b1, b2) ∈ [0,1)²: interior
/// cells hold 2/k² of the mass, cells cut by the diagonal b1 + b2 = 1 half that, outer cells 0.
fn triangle_grid_expectation(k: usize) -> Vec<f64> {
    let mut exp = vec![0f64; k * k];
    for i in 0..k {
        for j in 0..k {
            exp[i * k + j] = SAMPLES as f64
                * match (i + j + 1).cmp(&k) {
                    std::cmp::Ordering::Less => 2.0 / (k * k) as f64,
                    std::cmp::Ordering::Equal => 1.0 / (k * k) as f64,
                    std::cmp::Ordering::Greater => 0.0,
                };
        }
    }
    exp
}

#[test]
fn chi2_uniform_triangle() {
    // Grid over (b1, b2) ∈ [0,1)²: interior cells have 2/k² of the mass, diagonal cells 1/k².
    let k = 20usize;
    let mut obs = vec![0f64; k * k];
    let exp = triangle_grid_expectation(k);
    let mut rng = Pcg32::new(16, 1);
    for _ in 0..SAMPLES {
        let b = sample_uniform_triangle(rng.next_2d());
        assert!(b.iter().all(|x| *x >= -1e-6) && (b[0] + b[1] + b[2] - 1.0).abs() < 1e-6);
        let i = ((b[1] as f64 * k as f64) as usize).min(k - 1);
        let j = ((b[2] as f64 * k as f64) as usize).min(k - 1);
        obs[i * k + j] += 1.0;
    }
    check(
        "uniform triangle",
        chi2_from_counts(&obs, &exp, 5.0, SAMPLES as f64),
    );
    let v = [Vec3::ZERO, Vec3::X * 2.0, Vec3::Y];
    assert_eq!(pdf_uniform_triangle(&v).value(), 1.0);
    assert_eq!(
        pdf_uniform_triangle(&[Vec3::ZERO, Vec3::X, Vec3::X * 2.0]).value(),
        0.0
    );
}

#[test]
fn negative_triangle_harness_rejects_sqrt_free_map() {
    // (u0, u1 (1−u0)) is a classic wrong "uniform" triangle map: it crowds the b2 = 0 corner.
    let k = 20usize;
    let mut obs = vec![0f64; k * k];
    let exp = triangle_grid_expectation(k);
    let mut rng = Pcg32::new(17, 1);
    for _ in 0..SAMPLES {
        let u = rng.next_2d();
        let (b1, b2) = (u.x, u.y * (1.0 - u.x));
        let i = ((b1 as f64 * k as f64) as usize).min(k - 1);
        let j = ((b2 as f64 * k as f64) as usize).min(k - 1);
        obs[i * k + j] += 1.0;
    }
    assert!(!chi2_from_counts(&obs, &exp, 5.0, SAMPLES as f64).passes(significance()));
}

#[test]
fn chi2_alias_table_and_exact_pmf() {
    let weights = [0.0f32, 1.0, 3.0, 0.5, 10.0, 2.5, 0.0, 7.0];
    let table = AliasTable::new(&weights).unwrap();
    let total: f32 = weights.iter().sum();
    let mut obs = vec![0f64; weights.len()];
    let mut rng = Pcg32::new(18, 1);
    for _ in 0..SAMPLES {
        let (i, pmf) = table.sample(rng.next_f32());
        assert_eq!(pmf, table.pmf(i));
        obs[i] += 1.0;
    }
    assert_eq!(obs[0], 0.0);
    assert_eq!(obs[6], 0.0);
    let exp: Vec<f64> = (0..weights.len())
        .map(|i| table.pmf(i) as f64 * SAMPLES as f64)
        .collect();
    check(
        "alias table",
        chi2_from_counts(&obs, &exp, 5.0, SAMPLES as f64),
    );
    let sum: f32 = (0..weights.len()).map(|i| table.pmf(i)).sum();
    assert!((sum - 1.0).abs() < 1e-6);
    for (i, w) in weights.iter().enumerate() {
        assert!((table.pmf(i) - w / total).abs() < 1e-6);
    }
    assert!(AliasTable::new(&[]).is_none());
    assert!(AliasTable::new(&[0.0, 0.0]).is_none());
    assert!(AliasTable::new(&[1.0, f32::NAN]).is_none());
    assert!(AliasTable::new(&[1.0, -1.0]).is_none());
    // u → 1 never indexes out of range.
    let (i, _) = table.sample(1.0 - f32::EPSILON / 2.0);
    assert!(i < weights.len());
}

#[test]
fn negative_alias_harness_rejects_naive_pmf() {
    // Counts from the table, expectations from a uniform pmf: must fail.
    let weights = [1.0f32, 2.0, 3.0, 4.0];
    let table = AliasTable::new(&weights).unwrap();
    let mut obs = vec![0f64; 4];
    let mut rng = Pcg32::new(19, 1);
    for _ in 0..SAMPLES {
        obs[table.sample(rng.next_f32()).0] += 1.0;
    }
    let exp = vec![SAMPLES as f64 / 4.0; 4];
    assert!(!chi2_from_counts(&obs, &exp, 5.0, SAMPLES as f64).passes(significance()));
}

/// The largest `D² / Ω` over the images of the 16 × 16 cells of the square under `warp`: D the
/// largest angle between two points of a cell's image (its boundary, 8 points per edge), Ω
/// the cell's solid angle (`total / 256` for a warp uniform in solid angle). A square patch of
/// a plane has 2; a thin wedge or arc much more.
fn worst_cell_elongation(warp: impl Fn(Vec2) -> Vec3, total: f64) -> f64 {
    const N: usize = 16;
    const PER_EDGE: usize = 8;
    // The cell's side, and how far inside it the boundary points are (so that none is 1).
    let (d, e) = (1.0 / N as f32, 1e-6);
    let mut worst = 0.0f64;
    for i in 0..N {
        for j in 0..N {
            let (x0, y0) = (i as f32 * d, j as f32 * d);
            let mut boundary = Vec::new();
            for k in 0..PER_EDGE {
                let t = k as f32 / PER_EDGE as f32;
                for (x, y) in [
                    (x0 + t * d, y0 + e),
                    (x0 + d - e, y0 + t * d),
                    (x0 + d - t * d, y0 + d - e),
                    (x0 + e, y0 + d - t * d),
                ] {
                    boundary.push(warp(Vec2::new(x, y)).as_dvec3().normalize());
                }
            }
            let mut diameter = 0.0f64;
            for a in &boundary {
                for b in &boundary {
                    diameter = diameter.max(a.dot(*b).clamp(-1.0, 1.0).acos());
                }
            }
            worst = worst.max(diameter * diameter / (total / (N * N) as f64));
        }
    }
    worst
}

/// The cone's sampler sends every cell of the square to a compact patch of the cone (the
/// concentric map's polar form), which is what keeps a low-discrepancy point set stratified on
/// it. Its negative twin is the textbook polar form `1 − cos θ = u₀ (1 − cos θmax), φ = 2π u₁`,
/// of the same density, whose cells at u₀ → 1 are arcs: it must fail the same bound.
#[test]
fn cone_cells_stay_compact() {
    for s2 in [1e-6f32, 0.01, 0.25] {
        let cone = UniformCone::from_sin2_theta_max(s2);
        let total = cone.solid_angle() as f64;
        let concentric = worst_cell_elongation(|u| cone.sample(u), total);
        let omc = cone.one_minus_cos_theta_max();
        let polar = worst_cell_elongation(
            |u| {
                let one_minus_cos = u.x * omc;
                let sin = (one_minus_cos * (2.0 - one_minus_cos)).sqrt();
                let (s, c) = (2.0 * std::f32::consts::PI * u.y).sin_cos();
                Vec3::new(sin * c, sin * s, 1.0 - one_minus_cos)
            },
            total,
        );
        println!("sin²θmax = {s2}: worst D²/Ω concentric {concentric:.2}, polar {polar:.2}");
        assert!(concentric < 6.0, "sin²θmax = {s2}: {concentric}");
        assert!(polar > 6.0, "the polar form passed: {polar}");
    }
}

/// The polar form of the concentric map is Shirley & Chiu's disk point (written out here as the
/// signed-radius form `r (cos θ, sin θ)` that `sample_concentric_disk` had before it was built
/// on the polar form), r ∈ [0, 1], |dir| = 1; and (r², φ/2π) is uniform on the square (χ² on a
/// 16 × 16 grid), the property every warp that takes it for (u₀, u₁) relies on.
#[test]
fn concentric_polar_form_is_the_disk_map_with_uniform_r2_and_phi() {
    let mut rng = Pcg32::new(41, 42);
    let n = 16usize;
    let mut counts = vec![0.0f64; n * n];
    for _ in 0..SAMPLES {
        let u = rng.next_2d();
        let (r, dir) = sample_concentric_polar(u);
        let o = 2.0 * u - Vec2::ONE;
        let disk = if o == Vec2::ZERO {
            Vec2::ZERO
        } else {
            use std::f32::consts::{FRAC_PI_2, FRAC_PI_4};
            let (r0, theta) = if o.x.abs() > o.y.abs() {
                (o.x, FRAC_PI_4 * (o.y / o.x))
            } else {
                (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y))
            };
            let (s, c) = theta.sin_cos();
            r0 * Vec2::new(c, s)
        };
        assert_eq!(r * dir, disk, "u = {u}");
        assert_eq!(sample_concentric_disk(u), disk, "u = {u}");
        assert!((0.0..=1.0).contains(&r), "r = {r}");
        assert!(
            (dir.length() - 1.0).abs() < 1e-6,
            "|dir| = {}",
            dir.length()
        );
        let phi = dir.y.atan2(dir.x).rem_euclid(2.0 * std::f32::consts::PI);
        let a = ((r * r) * n as f32).min(n as f32 - 1.0) as usize;
        let b = (phi / (2.0 * std::f32::consts::PI) * n as f32).min(n as f32 - 1.0) as usize;
        counts[a * n + b] += 1.0;
    }
    let expected = vec![SAMPLES as f64 / (n * n) as f64; n * n];
    let o = chi2_from_counts(&counts, &expected, 5.0, SAMPLES as f64);
    check("concentric polar (r², φ)", o);
}
