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
//! `Q(dof/2, χ²/2)`.

use crate::frame::Frame;
use crate::rng::Pcg32;
use glam::Vec3;
use std::f64::consts::PI;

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
    /// Why the test failed before any statistic was meaningful (non-finite direction, samples in
    /// a cell of zero density); `None` otherwise.
    pub failure: Option<String>,
}

impl Chi2Outcome {
    /// True when no failure occurred and the p-value is at least `significance`.
    pub fn passes(&self, significance: f64) -> bool {
        self.failure.is_none() && self.p_value >= significance
    }
}

impl std::fmt::Display for Chi2Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.failure {
            Some(why) => write!(f, "failed: {why}"),
            None => write!(
                f,
                "chi2 = {:.2}, dof = {}, p = {:.4}",
                self.statistic, self.dof, self.p_value
            ),
        }
    }
}

/// Runs the χ² test: `samples` trials of `sample` (given the test's own fixed-seed generator;
/// `None` means the trial produced no direction), binned on `grid`, against `pdf` (a density
/// over solid angle, per trial).
pub fn chi2_test(
    grid: &SphericalGrid,
    samples: usize,
    seed: u64,
    mut sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
) -> Chi2Outcome {
    let mut observed = vec![0f64; grid.cell_count()];
    let mut rng = Pcg32::new(seed, 0xC0FFEE);
    for _ in 0..samples {
        if let Some(w) = sample(&mut rng) {
            if !w.is_finite() || (w.length() - 1.0).abs() > 1e-3 {
                return Chi2Outcome {
                    statistic: f64::INFINITY,
                    dof: 0,
                    p_value: 0.0,
                    failure: Some(format!(
                        "sampler returned a non-unit or non-finite direction {w}"
                    )),
                };
            }
            observed[grid.cell_of(w)] += 1.0;
        }
    }
    let expected: Vec<f64> = integrate_cells(grid, &pdf, 1e-7)
        .into_iter()
        .map(|p| p * samples as f64)
        .collect();
    chi2_from_counts(&observed, &expected, 5.0, samples as f64)
}

/// Pearson's test on given observed and expected counts, pooling cells whose expected count is
/// below `min_expected` (pbrt-v4's scheme). Observations in cells of zero expected count fail
/// the test when they exceed `total × 1e-5` (room for rounding at cell boundaries).
pub fn chi2_from_counts(
    observed: &[f64],
    expected: &[f64],
    min_expected: f64,
    total: f64,
) -> Chi2Outcome {
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_obs, mut pooled_exp, mut pooled_cells) = (0.0, 0.0, 0usize);
    let (mut chsq, mut dof) = (0.0, 0usize);
    for &i in &order {
        let (o, e) = (observed[i], expected[i]);
        if !(e >= 0.0) || !e.is_finite() {
            return Chi2Outcome {
                statistic: f64::INFINITY,
                dof: 0,
                p_value: 0.0,
                failure: Some(format!(
                    "expected count of cell {i} is {e}: the pdf is not finite"
                )),
            };
        }
        if e == 0.0 {
            if o > total * 1e-5 {
                return Chi2Outcome {
                    statistic: f64::INFINITY,
                    dof: 0,
                    p_value: 0.0,
                    failure: Some(format!(
                        "{o} samples in cell {i}, where the pdf integrates to 0"
                    )),
                };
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
    let dof = dof.saturating_sub(1);
    let p_value = if dof == 0 {
        1.0
    } else {
        chi2_survival(chsq, dof as f64)
    };
    Chi2Outcome {
        statistic: chsq,
        dof,
        p_value,
        failure: None,
    }
}

/// Šidák's per-test significance for `tests` independent tests at family-wise level `alpha`:
/// 1 − (1 − α)^(1/tests).
pub fn sidak(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests as f64)
}

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, n = 9; ~15 significant digits).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised upper incomplete gamma function Q(a, x) = Γ(a, x)/Γ(a), by its series for
/// x < a + 1 and Lentz's continued fraction otherwise (Numerical Recipes §6.2).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let ln_prefactor = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let (mut sum, mut term, mut ap) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-15 {
                break;
            }
        }
        (1.0 - sum * ln_prefactor.exp()).clamp(0.0, 1.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        (ln_prefactor.exp() * h).clamp(0.0, 1.0)
    }
}

/// P(X ≥ x) for X ~ χ² with `dof` degrees of freedom.
pub fn chi2_survival(x: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survival_function_matches_tables() {
        // Critical values from standard χ² tables.
        assert!((chi2_survival(3.841_459, 1.0) - 0.05).abs() < 1e-6);
        assert!((chi2_survival(18.307_04, 10.0) - 0.05).abs() < 1e-6);
        assert!((chi2_survival(135.806_7, 100.0) - 0.01).abs() < 1e-6);
        assert!((chi2_survival(2.0, 2.0) - (-1.0f64).exp()).abs() < 1e-12);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
    }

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
}
