//! Pearson's χ² goodness-of-fit test of a direction sampler against its own pdf, the harness
//! that pbrt-v4 (`bsdfs_test.cpp`) and Mitsuba (`chi2.py`) use to validate importance sampling.
//!
//! Directions are binned on a θ′ × φ′ grid about an axis of the caller's choice (for a sharp
//! lobe: its centre, with a small `theta_max`; everything beyond `theta_max` is one extra cell).
//! The expected count of a cell is `N ∫∫ pdf(ω(θ′, φ′)) sin θ′ dθ′ dφ′`, integrated by nested
//! adaptive Simpson quadrature, where N counts *all* trials — a sampler that fails (returns
//! `None`) for a fraction of them is tested against a pdf that integrates to that fraction.
//! Cells expected to receive fewer than `min_expected` samples are pooled; a sample in a cell
//! whose expected count is 0 fails the test outright. The p-value is the χ² survival function
//! `Q(dof/2, χ²/2)` ([`crate::stats::chi2_survival`]).
//!
//! Two more ways to fail, which the shape test alone would miss:
//! * **Nothing to test.** A sampler that returns no direction at all, tested against a pdf that
//!   is 0 everywhere, leaves zero degrees of freedom; that is a failure, not p = 1.
//! * **The sampled fraction.** The number K of trials that return a direction is
//!   Binomial(N, P) with P = ∫pdf over the sphere, by the same quadrature. The harness tests K
//!   against N P with the exact binomial tail ([`crate::stats::binomial_two_sided_p`]), giving
//!   the quadrature an absolute accuracy [`INTEGRAL_TOLERANCE`] on P (the p-value is the
//!   largest over P′ ∈ [P − tol, P + tol] ∩ [0, 1]). This catches a sampler that silently drops
//!   samples while its pdf integrates to 1 (a uniform drop of a few per cent changes the χ²
//!   statistic of 10⁶ samples by less than its own spread over 10³ cells) and a pdf that
//!   integrates to more than 1. BSDFs that lose the samples below the horizon pass: there the
//!   pdf integrates over the sphere to the probability of a reflected sample.
//!
//! A case passes ([`Chi2Outcome::passes`]) when both p-values clear the Šidák split of its
//! significance over the two tests.

use crate::frame::Frame;
use crate::rng::Pcg32;
use crate::stats::binomial_two_sided_p;
use glam::Vec3;
use std::f64::consts::PI;

// The distribution functions moved to [`crate::stats`]; re-exported for existing callers.
pub use crate::stats::{chi2_survival, gamma_q, ln_gamma, sidak};

/// The absolute accuracy on ∫pdf over the sphere that the sample-fraction test grants the
/// harness's quadrature. Measured over the χ² cases of this workspace, the quadrature (per-cell
/// tolerance 10⁻⁷) integrates smooth densities to ~10⁻⁶ and densities with discontinuities (a
/// triangle's edges, a cone's rim, seen by a few Simpson points per cell) to at most 4·10⁻⁵;
/// 10⁻⁴ is the same budget that the BSDF normalisation tests grant it.
pub const INTEGRAL_TOLERANCE: f64 = 1e-4;

/// The binning of the sphere of directions.
#[derive(Clone, Copy, Debug)]
pub struct SphericalGrid {
    /// θ′ is measured from `frame.n`, φ′ from `frame.s` toward `frame.t`.
    pub frame: Frame,
    /// Number of θ′ bins over [0, `theta_max`].
    pub theta_res: usize,
    /// Number of φ′ bins over [0, 2π).
    pub phi_res: usize,
    /// Upper end of the gridded θ′ range; directions beyond it share one cell.
    pub theta_max: f64,
}

impl SphericalGrid {
    /// The whole sphere about +z: `theta_res` × `2 theta_res` bins (pbrt-v4's layout).
    pub fn sphere(theta_res: usize) -> Self {
        SphericalGrid {
            frame: Frame::from_normal(Vec3::Z),
            theta_res,
            phi_res: 2 * theta_res,
            theta_max: PI,
        }
    }

    /// A cap of half-angle `theta_max` about `axis`, `theta_res` × `phi_res` bins, plus the
    /// rest of the sphere as one cell.
    pub fn cap(axis: Vec3, theta_max: f64, theta_res: usize, phi_res: usize) -> Self {
        SphericalGrid {
            frame: Frame::from_normal(axis.normalize()),
            theta_res,
            phi_res,
            theta_max: theta_max.min(PI),
        }
    }

    fn has_outer_cell(&self) -> bool {
        self.theta_max < PI
    }

    fn cell_count(&self) -> usize {
        self.theta_res * self.phi_res + usize::from(self.has_outer_cell())
    }

    fn direction(&self, theta: f64, phi: f64) -> Vec3 {
        let (st, ct) = theta.sin_cos();
        let (sp, cp) = phi.sin_cos();
        let f = &self.frame;
        let w = f.s.as_dvec3() * (st * cp) + f.t.as_dvec3() * (st * sp) + f.n.as_dvec3() * ct;
        w.as_vec3()
    }

    fn cell_of(&self, w: Vec3) -> usize {
        // Local coordinates in f64, θ′ by atan2: accurate for caps far narrower than f32's
        // resolution of cos θ near 1.
        let w = w.as_dvec3();
        let l = glam::DVec3::new(
            w.dot(self.frame.s.as_dvec3()),
            w.dot(self.frame.t.as_dvec3()),
            w.dot(self.frame.n.as_dvec3()),
        );
        let theta = (l.x.hypot(l.y)).atan2(l.z);
        if theta >= self.theta_max {
            return self.theta_res * self.phi_res;
        }
        let mut phi = l.y.atan2(l.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let i = ((theta / self.theta_max * self.theta_res as f64) as usize).min(self.theta_res - 1);
        let j = ((phi / (2.0 * PI) * self.phi_res as f64) as usize).min(self.phi_res - 1);
        i * self.phi_res + j
    }
}

/// Adaptive Simpson quadrature of `f` over [a, b] to absolute tolerance `eps`.
pub fn adaptive_simpson(
    f: &mut dyn FnMut(f64) -> f64,
    a: f64,
    b: f64,
    eps: f64,
    max_depth: u32,
) -> f64 {
    #[allow(clippy::too_many_arguments)] // the recursion carries its three samples and estimate
    fn rec(
        f: &mut dyn FnMut(f64) -> f64,
        a: f64,
        b: f64,
        fa: f64,
        fm: f64,
        fb: f64,
        whole: f64,
        eps: f64,
        depth: u32,
    ) -> f64 {
        let m = 0.5 * (a + b);
        let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
        let (flm, frm) = (f(lm), f(rm));
        let h = (b - a) / 12.0;
        let left = h * (fa + 4.0 * flm + fm);
        let right = h * (fm + 4.0 * frm + fb);
        let delta = left + right - whole;
        if depth == 0 || delta.abs() <= 15.0 * eps {
            left + right + delta / 15.0
        } else {
            rec(f, a, m, fa, flm, fm, left, eps / 2.0, depth - 1)
                + rec(f, m, b, fm, frm, fb, right, eps / 2.0, depth - 1)
        }
    }
    let m = 0.5 * (a + b);
    let (fa, fm, fb) = (f(a), f(m), f(b));
    let whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    rec(f, a, b, fa, fm, fb, whole, eps, max_depth)
}

/// ∫∫ over θ′ ∈ [t0, t1], φ′ ∈ [p0, p1] of pdf(ω) sin θ′, by nested adaptive Simpson with a
/// 4 × 4 pre-split (so a lobe narrower than a cell is not missed by the first evaluations).
fn integrate_patch(
    grid: &SphericalGrid,
    pdf: &dyn Fn(Vec3) -> f64,
    t0: f64,
    t1: f64,
    p0: f64,
    p1: f64,
    eps: f64,
) -> f64 {
    const SPLIT: usize = 4;
    let mut total = 0.0;
    for a in 0..SPLIT {
        let ta = t0 + (t1 - t0) * a as f64 / SPLIT as f64;
        let tb = t0 + (t1 - t0) * (a + 1) as f64 / SPLIT as f64;
        for b in 0..SPLIT {
            let pa = p0 + (p1 - p0) * b as f64 / SPLIT as f64;
            let pb = p0 + (p1 - p0) * (b + 1) as f64 / SPLIT as f64;
            let sub_eps = eps / (SPLIT * SPLIT) as f64;
            total += adaptive_simpson(
                &mut |theta| {
                    let s = theta.sin();
                    adaptive_simpson(
                        &mut |phi| pdf(grid.direction(theta, phi)) * s,
                        pa,
                        pb,
                        sub_eps,
                        10,
                    )
                },
                ta,
                tb,
                sub_eps,
                10,
            );
        }
    }
    total
}

/// The integral of `pdf` (a density over solid angle) over each cell of `grid`, in the order
/// the cells are indexed (row-major θ′ × φ′, then the outer cell).
pub fn integrate_cells(grid: &SphericalGrid, pdf: &dyn Fn(Vec3) -> f64, eps: f64) -> Vec<f64> {
    let dt = grid.theta_max / grid.theta_res as f64;
    let dp = 2.0 * PI / grid.phi_res as f64;
    let mut cells = Vec::with_capacity(grid.cell_count());
    for i in 0..grid.theta_res {
        for j in 0..grid.phi_res {
            let (t0, p0) = (i as f64 * dt, j as f64 * dp);
            cells.push(integrate_patch(grid, pdf, t0, t0 + dt, p0, p0 + dp, eps));
        }
    }
    if grid.has_outer_cell() {
        let mut outer = 0.0;
        for j in 0..grid.phi_res {
            let p0 = j as f64 * dp;
            outer += integrate_patch(grid, pdf, grid.theta_max, PI, p0, p0 + dp, eps);
        }
        cells.push(outer);
    }
    cells
}

/// The integral of a solid-angle density over the whole sphere (1 for a pdf whose sampler never
/// fails), by the same quadrature as the χ² test, with the grid's cells as the pre-split.
pub fn integrate_sphere(grid: &SphericalGrid, pdf: &dyn Fn(Vec3) -> f64) -> f64 {
    integrate_cells(grid, pdf, 1e-8).iter().sum()
}

/// The result of a χ² test.
#[derive(Clone, Debug)]
pub struct Chi2Outcome {
    /// Pearson's statistic Σ (observed − expected)² / expected over the (pooled) cells.
    pub statistic: f64,
    /// Degrees of freedom: the number of cells used, minus one.
    pub dof: usize,
    /// P(χ²_dof ≥ statistic): the probability of a worse fit if the sampler were correct.
    pub p_value: f64,
    /// The number of trials N.
    pub trials: u64,
    /// The number K of trials that returned a direction (landed in some cell).
    pub returned: u64,
    /// The fraction P of trials expected to return a direction: Σ expected / N (∫pdf over the
    /// sphere, by the harness's quadrature).
    pub expected_fraction: f64,
    /// The two-sided binomial p-value of K against N P′, the largest over
    /// P′ ∈ [P − [`INTEGRAL_TOLERANCE`], P + [`INTEGRAL_TOLERANCE`]] ∩ [0, 1].
    pub fraction_p_value: f64,
    /// Why the test failed before any statistic was meaningful (non-finite direction, samples in
    /// a cell of zero density, no degrees of freedom); `None` otherwise.
    pub failure: Option<String>,
}

impl Chi2Outcome {
    /// True when no failure occurred and both the χ² p-value and the sampled-fraction p-value
    /// are at least [`sidak`]`(significance, 2)`, so that the case as a whole is tested at
    /// level `significance`.
    pub fn passes(&self, significance: f64) -> bool {
        let per_test = sidak(significance, 2);
        self.failure.is_none() && self.p_value >= per_test && self.fraction_p_value >= per_test
    }

    fn failed(why: String, trials: u64, returned: u64) -> Self {
        Chi2Outcome {
            statistic: f64::INFINITY,
            dof: 0,
            p_value: 0.0,
            trials,
            returned,
            expected_fraction: f64::NAN,
            fraction_p_value: 0.0,
            failure: Some(why),
        }
    }
}

impl std::fmt::Display for Chi2Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.failure {
            Some(why) => write!(f, "failed: {why}"),
            None => write!(
                f,
                "chi2 = {:.2}, dof = {}, p = {:.4}; returned {} of {} (expected fraction {:.6}, p = {:.4})",
                self.statistic,
                self.dof,
                self.p_value,
                self.returned,
                self.trials,
                self.expected_fraction,
                self.fraction_p_value
            ),
        }
    }
}

/// The p-value of `returned` successes in `trials` trials when the success probability is
/// `fraction` up to an absolute error `tolerance`: the two-sided binomial p-value at the
/// probability in [fraction − tolerance, fraction + tolerance] ∩ [0, 1] nearest to
/// returned/trials (the most favourable one). 0 when that interval is empty (a pdf that
/// integrates to more than 1 + tolerance, or a negative or non-finite one).
pub fn fraction_p_value(returned: u64, trials: u64, fraction: f64, tolerance: f64) -> f64 {
    let (lo, hi) = (
        (fraction - tolerance).max(0.0),
        (fraction + tolerance).min(1.0),
    );
    if !fraction.is_finite() || !(lo <= hi) || trials == 0 {
        return 0.0;
    }
    let observed = returned as f64 / trials as f64;
    binomial_two_sided_p(returned, trials, observed.clamp(lo, hi))
}

/// Runs the χ² test: `samples` trials of `sample` (given the test's own fixed-seed generator;
/// `None` means the trial produced no direction), binned on `grid`, against `pdf` (a density
/// over solid angle, per trial), and the test of the fraction of trials that return a direction
/// against ∫pdf.
pub fn chi2_test(
    grid: &SphericalGrid,
    samples: usize,
    seed: u64,
    mut sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
) -> Chi2Outcome {
    let mut observed = vec![0f64; grid.cell_count()];
    let mut rng = Pcg32::new(seed, 0xC0FFEE);
    let mut returned = 0u64;
    for _ in 0..samples {
        if let Some(w) = sample(&mut rng) {
            if !w.is_finite() || (w.length() - 1.0).abs() > 1e-3 {
                return Chi2Outcome::failed(
                    format!("sampler returned a non-unit or non-finite direction {w}"),
                    samples as u64,
                    returned,
                );
            }
            observed[grid.cell_of(w)] += 1.0;
            returned += 1;
        }
    }
    let expected: Vec<f64> = integrate_cells(grid, &pdf, 1e-7)
        .into_iter()
        .map(|p| p * samples as f64)
        .collect();
    chi2_from_counts(&observed, &expected, 5.0, samples as f64)
}

/// Pearson's test on given observed and expected counts out of `total` trials, pooling cells
/// whose expected count is below `min_expected` (pbrt-v4's scheme), and the sampled-fraction
/// test of Σ observed against `total` · Σ expected / `total` (see the module documentation).
/// Observations in cells of zero expected count fail the test when they exceed `total × 1e-5`
/// (room for rounding at cell boundaries); fewer than two cells with positive expected count
/// (zero degrees of freedom: nothing is tested) fail it too.
pub fn chi2_from_counts(
    observed: &[f64],
    expected: &[f64],
    min_expected: f64,
    total: f64,
) -> Chi2Outcome {
    let trials = total.round() as u64;
    let returned = observed.iter().sum::<f64>().round() as u64;
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_obs, mut pooled_exp, mut pooled_cells) = (0.0, 0.0, 0usize);
    let (mut chsq, mut dof) = (0.0, 0usize);
    for &i in &order {
        let (o, e) = (observed[i], expected[i]);
        if !(e >= 0.0) || !e.is_finite() {
            return Chi2Outcome::failed(
                format!("expected count of cell {i} is {e}: the pdf is not finite"),
                trials,
                returned,
            );
        }
        if e == 0.0 {
            if o > total * 1e-5 {
                return Chi2Outcome::failed(
                    format!("{o} samples in cell {i}, where the pdf integrates to 0"),
                    trials,
                    returned,
                );
            }
        } else if e < min_expected || (pooled_exp > 0.0 && pooled_exp < min_expected) {
            pooled_obs += o;
            pooled_exp += e;
            pooled_cells += 1;
        } else {
            chsq += (o - e) * (o - e) / e;
            dof += 1;
        }
    }
    if pooled_cells > 0 && pooled_exp > 0.0 {
        chsq += (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp;
        dof += 1;
    }
    if dof < 2 {
        return Chi2Outcome::failed(
            format!(
                "zero degrees of freedom: {returned} of {trials} trials returned a direction, \
                 and the pdf puts mass in {dof} (pooled) cell(s); nothing was tested"
            ),
            trials,
            returned,
        );
    }
    let dof = dof - 1;
    let expected_fraction = expected.iter().sum::<f64>() / total;
    Chi2Outcome {
        statistic: chsq,
        dof,
        p_value: chi2_survival(chsq, dof as f64),
        trials,
        returned,
        expected_fraction,
        fraction_p_value: fraction_p_value(returned, trials, expected_fraction, INTEGRAL_TOLERANCE),
        failure: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simpson_integrates_smooth_and_peaked_functions() {
        let s = adaptive_simpson(&mut |x| x.sin(), 0.0, PI, 1e-10, 20);
        assert!((s - 2.0).abs() < 1e-9);
        let g = adaptive_simpson(
            &mut |x| (-(x * x) / (2.0 * 1e-4)).exp(),
            -1.0,
            1.0,
            1e-10,
            30,
        );
        assert!((g - (2.0 * PI * 1e-4).sqrt()).abs() < 1e-8);
    }

    use crate::warp::{pdf_uniform_sphere, sample_uniform_sphere};

    const N: usize = 200_000;
    const SIG: f64 = 0.01;

    fn uniform(r: &mut Pcg32) -> Vec3 {
        sample_uniform_sphere(r.next_2d())
    }

    fn uniform_pdf(_: Vec3) -> f64 {
        pdf_uniform_sphere().value() as f64
    }

    #[test]
    fn a_correct_sampler_passes_also_when_it_fails_half_the_time() {
        let grid = SphericalGrid::sphere(8);
        let o = chi2_test(&grid, N, 1, |r| Some(uniform(r)), uniform_pdf);
        assert!(o.passes(SIG), "{o}");
        assert_eq!(o.returned, N as u64);
        // Half the trials fail, and the pdf integrates to 1/2: consistent.
        let o = chi2_test(
            &grid,
            N,
            2,
            |r| {
                let w = uniform(r);
                (r.next_f32() < 0.5).then_some(w)
            },
            |w| 0.5 * uniform_pdf(w),
        );
        assert!(o.passes(SIG), "{o}");
        assert!((o.expected_fraction - 0.5).abs() < 1e-6, "{o}");
    }

    #[test]
    fn no_samples_and_no_density_is_a_failure_not_p_1() {
        let o = chi2_test(&SphericalGrid::sphere(8), N, 3, |_| None, |_| 0.0);
        assert!(!o.passes(SIG), "{o}");
        assert!(
            o.failure
                .as_deref()
                .unwrap()
                .contains("zero degrees of freedom")
        );
        // All expected mass in one cell is nothing to test either.
        let o = chi2_from_counts(&[0.0, 10.0, 0.0], &[0.0, 10.0, 0.0], 5.0, 10.0);
        assert!(!o.passes(SIG), "{o}");
    }

    #[test]
    fn a_sampler_that_drops_samples_fails_on_its_fraction() {
        let grid = SphericalGrid::sphere(8);
        // 1 % of the samples dropped uniformly: the shape of the histogram is unchanged.
        let o = chi2_test(
            &grid,
            N,
            4,
            |r| {
                let w = uniform(r);
                (r.next_f32() >= 0.01).then_some(w)
            },
            uniform_pdf,
        );
        assert!(!o.passes(SIG), "{o}");
        assert!(o.fraction_p_value < 1e-100, "{o}");
        // A pdf that integrates to 1.01 with a sampler that never fails.
        let o = chi2_test(&grid, N, 5, |r| Some(uniform(r)), |w| 1.01 * uniform_pdf(w));
        assert!(!o.passes(SIG), "{o}");
        assert_eq!(o.fraction_p_value, 0.0, "{o}");
    }

    #[test]
    fn fraction_p_value_grants_the_tolerance() {
        // 10⁶ trials, all returned, quadrature says 1 − 5·10⁻⁵: within the tolerance.
        assert_eq!(
            fraction_p_value(1_000_000, 1_000_000, 1.0 - 5e-5, 1e-4),
            1.0
        );
        // ... but not 1 − 2·10⁻⁴ (P′ = 1 − 10⁻⁴ expects 100 failures, 0 seen).
        assert!(fraction_p_value(1_000_000, 1_000_000, 1.0 - 2e-4, 1e-4) < 1e-40);
        assert_eq!(fraction_p_value(0, 1000, 0.0, 1e-4), 1.0);
        assert_eq!(fraction_p_value(0, 1000, 1.0, 1e-4), 0.0);
        assert_eq!(fraction_p_value(10, 10, 1.0 + 2e-4, 1e-4), 0.0);
        assert_eq!(fraction_p_value(5, 10, f64::NAN, 1e-4), 0.0);
    }
}
