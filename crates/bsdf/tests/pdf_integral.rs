//! Every pdf integrates over the sphere (the χ² harness's adaptive quadrature, on a grid fitted
//! to the lobe) to the probability that `sample` succeeds, estimated by Monte Carlo.

mod common;

use common::{Case, draw, integration_cases, pdf_at};
use veach_sampling::Pcg32;
use veach_sampling::chi2::integrate_cells;

/// Draws per case for the success fraction.
const DRAWS: usize = 400_000;

/// The quadrature's nominal absolute error budget for the whole integral: each of a grid's n
/// cells is integrated to absolute tolerance `QUADRATURE_BUDGET / n`.
const QUADRATURE_BUDGET: f64 = 1e-4;

fn check(case: &Case, seed: u64) -> Result<(), String> {
    let (bsdf, wo) = (case.bsdf, case.wo);
    // integrate_sphere's quadrature with an explicit tolerance.
    let outer = usize::from(case.grid.theta_max < std::f64::consts::PI);
    let n_cells = case.grid.theta_res * case.grid.phi_res + outer;
    let cells = integrate_cells(
        &case.grid,
        &|wi| pdf_at(&bsdf, wo, wi),
        QUADRATURE_BUDGET / n_cells as f64,
    );
    let integral: f64 = cells.iter().sum();
    let quadrature_budget = QUADRATURE_BUDGET;
    let mut rng = Pcg32::new(seed, 7);
    let successes = (0..DRAWS)
        .filter(|_| draw(&bsdf, wo, &mut rng).is_some())
        .count();
    let fraction = successes as f64 / DRAWS as f64;
    // If the pdf integrates to the success probability, the success count is
    // Binomial(DRAWS, integral): standard error √(p(1 − p)/N) at p = integral.
    let p = integral.clamp(0.0, 1.0);
    let se = (p * (1.0 - p) / DRAWS as f64).sqrt();
    let dev = (integral - fraction).abs();
    let tolerance = 5.0 * se + quadrature_budget;
    println!(
        "integral: {:<50} ∫pdf = {integral:.7}, success fraction = {fraction:.7}, |Δ| = {dev:.2e} \
         (5 SE = {:.1e}, quadrature budget = {quadrature_budget:.1e})",
        case.name,
        5.0 * se
    );
    if dev <= tolerance {
        Ok(())
    } else {
        Err(format!(
            "{}: ∫pdf = {integral}, success fraction = {fraction}, tolerance {tolerance:.2e}",
            case.name
        ))
    }
}

fn run(filter: impl Fn(&Case) -> bool) {
    let failures: Vec<String> = integration_cases()
        .iter()
        .filter(|c| filter(c))
        .enumerate()
        .filter_map(|(i, c)| check(c, 1000 + i as u64).err())
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn pdf_integrates_to_success_probability_lambert_ward() {
    run(|c| c.family == "lambert" || c.family.starts_with("ward"));
}

#[test]
fn pdf_integrates_to_success_probability_ggx() {
    run(|c| c.family.starts_with("ggx"));
}

/// The microfacet distribution's own normalisations: ∫ D(ĥ) cos θh dĥ = 1 and, for the
/// visible normals, ∫ D_ωo(ĥ) dĥ = 1 (Heitz 2018, eq. 2–3).
#[test]
fn trowbridge_reitz_normalisation() {
    use veach_bsdf::TrowbridgeReitz;
    use veach_sampling::chi2::{SphericalGrid, integrate_sphere};
    let grid = SphericalGrid::sphere(16);
    for alpha in [0.1f32, 0.5, 1.0] {
        let d = TrowbridgeReitz::new(alpha);
        let projected = integrate_sphere(&grid, &|h| {
            let h = h.normalize_or_zero();
            d.d(h) as f64 * h.z.max(0.0) as f64
        });
        println!("integral: TR alpha={alpha}: ∫ D cos θh = {projected:.7}");
        assert!((projected - 1.0).abs() <= QUADRATURE_BUDGET, "{projected}");
        for (_, wo) in common::outgoing() {
            let visible =
                integrate_sphere(&grid, &|h| d.pdf_visible(wo, h.normalize_or_zero()) as f64);
            println!(
                "integral: TR alpha={alpha} wo.z={}: ∫ D_wo = {visible:.7}",
                wo.z
            );
            assert!((visible - 1.0).abs() <= QUADRATURE_BUDGET, "{visible}");
        }
    }
}
