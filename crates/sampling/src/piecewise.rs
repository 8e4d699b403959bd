//! Piecewise-constant distributions on [0, 1) and [0, 1)², sampled by inverting their CDF
//! (Pharr, Jakob & Humphreys, *Physically Based Rendering*, 3rd ed., §13.3.1 "Example:
//! Piecewise-Constant 1D Functions" and §13.6.7 "Piecewise-Constant 2D Distributions";
//! pbrt-v4 `PiecewiseConstant1D` / `PiecewiseConstant2D`).
//!
//! Each distribution's density is the one its sampler *actually* draws from: the probability of
//! bin i is the difference of the stored (f32) CDF values, `cdf[i+1] − cdf[i]`, not the ideal
//! `fᵢ / Σf` (the same care as [`crate::AliasTable::pmf`]). The two agree to f32 rounding; where
//! they differ, an estimator that divides by [`PiecewiseConstant1D::pdf`] divides by the density
//! it sampled with. A bin whose weight is so small against the total that its CDF step rounds
//! to zero is never sampled and has density 0.

use glam::Vec2;

/// The largest f32 below 1.
const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// `x` nudged by ulps until [`PiecewiseConstant1D::pdf`]'s bin lookup `⌊x n⌋` (in f32) finds
/// bin `i`, so that a sample and the density evaluated at it always agree.
#[inline]
fn in_bin(x: f32, i: usize, n: usize) -> f32 {
    let mut x = x.clamp(0.0, ONE_MINUS_EPSILON);
    let bin = |x: f32| ((x * n as f32) as usize).min(n - 1);
    while bin(x) > i && x > 0.0 {
        x = f32::from_bits(x.to_bits() - 1);
    }
    while bin(x) < i && x < ONE_MINUS_EPSILON {
        x = f32::from_bits(x.to_bits() + 1);
    }
    x
}

/// A piecewise-constant density on [0, 1) with `n` equal bins, bin i proportional to a weight
/// `fᵢ ≥ 0`: `p(x) = n (cdf[i+1] − cdf[i])` for `x ∈ [i/n, (i+1)/n)`, which is `n fᵢ / Σf` up
/// to rounding (a density with respect to length on [0, 1)).
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant1D {
    /// `n + 1` non-decreasing values, `cdf[0] = 0`, `cdf[n] = 1`.
    cdf: Vec<f32>,
    /// `Σf / n`, the integral over [0, 1) of the step function of the weights (in f64, rounded).
    integral: f32,
}

impl PiecewiseConstant1D {
    /// The distribution of `weights` (one per bin). `None` for no weights, a negative or
    /// non-finite weight, or weights that are all zero.
    pub fn new(weights: &[f32]) -> Option<Self> {
        let n = weights.len();
        if n == 0 || weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return None;
        }
        let total: f64 = weights.iter().map(|&w| w as f64).sum();
        if !(total > 0.0) || !total.is_finite() {
            return None;
        }
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0f32);
        let mut acc = 0.0f64;
        for &w in weights {
            acc += w as f64;
            cdf.push((acc / total) as f32);
        }
        cdf[n] = 1.0;
        Some(PiecewiseConstant1D {
            cdf,
            integral: (total / n as f64) as f32,
        })
    }

    /// The uniform distribution over `n ≥ 1` bins (density 1).
    pub fn uniform(n: usize) -> Self {
        let n = n.max(1);
        let mut cdf: Vec<f32> = (0..=n).map(|i| (i as f64 / n as f64) as f32).collect();
        cdf[n] = 1.0;
        PiecewiseConstant1D { cdf, integral: 1.0 }
    }

    /// Number of bins.
    #[inline]
    pub fn len(&self) -> usize {
        self.cdf.len() - 1
    }

    /// Never true: a distribution has at least one bin.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `∫₀¹ f(x) dx = Σf / n` of the weights the distribution was built from (1 for
    /// [`PiecewiseConstant1D::uniform`]).
    #[inline]
    pub fn integral(&self) -> f32 {
        self.integral
    }

    /// The probability of bin `i`, `cdf[i+1] − cdf[i]` (0 out of range).
    #[inline]
    pub fn bin_probability(&self, i: usize) -> f32 {
        if i + 1 < self.cdf.len() {
            self.cdf[i + 1] - self.cdf[i]
        } else {
            0.0
        }
    }

    /// Samples x ∈ [0, 1) by inverting the CDF at `u` ∈ [0, 1): the bin i with
    /// `cdf[i] ≤ u < cdf[i+1]`, then `x = (i + (u − cdf[i]) / (cdf[i+1] − cdf[i])) / n`, uniform
    /// within the bin. Returns `(x, p(x), i)`; the density is positive (a bin of zero
    /// probability is never chosen).
    #[inline]
    pub fn sample(&self, u: f32) -> (f32, f32, usize) {
        let n = self.len();
        let u = if u.is_nan() {
            0.0
        } else {
            u.clamp(0.0, ONE_MINUS_EPSILON)
        };
        // The last i with cdf[i] ≤ u; cdf[0] = 0 ≤ u and cdf[n] = 1 > u bound it to [0, n).
        let i = (self.cdf.partition_point(|&c| c <= u) - 1).min(n - 1);
        let (c0, c1) = (self.cdf[i], self.cdf[i + 1]);
        let du = ((u - c0) / (c1 - c0)).clamp(0.0, ONE_MINUS_EPSILON);
        let x = in_bin(((i as f64 + du as f64) / n as f64) as f32, i, n);
        (x, (c1 - c0) * n as f32, i)
    }

    /// The density `p(x)` of [`PiecewiseConstant1D::sample`] at `x` (with respect to length;
    /// 0 outside [0, 1]; x = 1 belongs to the last bin).
    #[inline]
    pub fn pdf(&self, x: f32) -> f32 {
        if !(0.0..=1.0).contains(&x) {
            return 0.0;
        }
        let n = self.len();
        let i = ((x * n as f32) as usize).min(n - 1);
        self.bin_probability(i) * n as f32
    }
}

/// A piecewise-constant density on [0, 1)² over an `nu × nv` grid of cells, cell (i, j) (column
/// i along u, row j along v) proportional to a weight `f(i, j) ≥ 0`, sampled as pbrt does: a
/// row from the marginal distribution over rows (row weights `Σᵢ f(i, j)`), then a column from
/// that row's conditional distribution.
///
/// The density (with respect to area on [0, 1)²) is `p(u, v) = p_v(v) · p_{u|v}(u)`, the
/// product of the two 1-D densities actually sampled with, which is `nu nv f(i, j) / Σf` up to
/// rounding.
#[derive(Clone, Debug, PartialEq)]
pub struct PiecewiseConstant2D {
    /// One per row; rows of zero weight get a uniform conditional that is never sampled.
    conditional: Vec<PiecewiseConstant1D>,
    marginal: PiecewiseConstant1D,
}

impl PiecewiseConstant2D {
    /// The distribution of `weights`, `nu × nv` values in row-major order (`weights[j nu + i]`
    /// is cell (i, j)). `None` if the sizes do not match, a size is zero, a weight is negative
    /// or not finite, or all weights are zero.
    pub fn new(weights: &[f32], nu: usize, nv: usize) -> Option<Self> {
        if nu == 0 || nv == 0 || nu.checked_mul(nv) != Some(weights.len()) {
            return None;
        }
        if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return None;
        }
        let mut row_weights = Vec::with_capacity(nv);
        let conditional = weights
            .chunks_exact(nu)
            .map(|row| {
                let total: f64 = row.iter().map(|&w| w as f64).sum();
                row_weights.push((total / nu as f64) as f32);
                PiecewiseConstant1D::new(row).unwrap_or_else(|| PiecewiseConstant1D::uniform(nu))
            })
            .collect();
        let marginal = PiecewiseConstant1D::new(&row_weights)?;
        Some(PiecewiseConstant2D {
            conditional,
            marginal,
        })
    }

    /// Grid size `(nu, nv)`.
    #[inline]
    pub fn resolution(&self) -> (usize, usize) {
        (self.conditional[0].len(), self.conditional.len())
    }

    /// `∫∫ f du dv = Σf / (nu nv)` of the weights.
    #[inline]
    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }

    /// Samples (u, v) ∈ [0, 1)² from `u` ∈ [0, 1)²: `u.y` picks the row by the marginal
    /// distribution, `u.x` the column within it. Returns `((u, v), p(u, v), (i, j))` with the
    /// cell's column i and row j; the density is positive.
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32, (usize, usize)) {
        let (v, pdf_v, j) = self.marginal.sample(u.y);
        let (x, pdf_u, i) = self.conditional[j].sample(u.x);
        (Vec2::new(x, v), pdf_v * pdf_u, (i, j))
    }

    /// The density of cell (i, j), `nu nv P(i, j)` (0 out of range).
    #[inline]
    pub fn cell_pdf(&self, i: usize, j: usize) -> f32 {
        let (nu, nv) = self.resolution();
        if i >= nu || j >= nv {
            return 0.0;
        }
        self.marginal.bin_probability(j)
            * nv as f32
            * self.conditional[j].bin_probability(i)
            * nu as f32
    }

    /// The density `p(u, v)` of [`PiecewiseConstant2D::sample`] at `p` (with respect to area;
    /// 0 outside [0, 1]²).
    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        if !(0.0..=1.0).contains(&p.x) || !(0.0..=1.0).contains(&p.y) {
            return 0.0;
        }
        let (nu, nv) = self.resolution();
        let i = ((p.x * nu as f32) as usize).min(nu - 1);
        let j = ((p.y * nv as f32) as usize).min(nv - 1);
        self.cell_pdf(i, j)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    #[test]
    fn rejects_bad_weights() {
        assert!(PiecewiseConstant1D::new(&[]).is_none());
        assert!(PiecewiseConstant1D::new(&[0.0, 0.0]).is_none());
        assert!(PiecewiseConstant1D::new(&[1.0, -1.0]).is_none());
        assert!(PiecewiseConstant1D::new(&[1.0, f32::NAN]).is_none());
        assert!(PiecewiseConstant1D::new(&[1.0, f32::INFINITY]).is_none());
        assert!(PiecewiseConstant2D::new(&[1.0, 2.0, 3.0], 2, 2).is_none());
        assert!(PiecewiseConstant2D::new(&[0.0; 4], 2, 2).is_none());
        assert!(PiecewiseConstant2D::new(&[], 0, 0).is_none());
    }

    #[test]
    fn pdf_integrates_to_one_and_matches_weights() {
        let w = [1.0, 0.0, 3.0, 4.0, 0.5];
        let d = PiecewiseConstant1D::new(&w).unwrap();
        let n = w.len();
        let integral: f32 = (0..n)
            .map(|i| d.pdf((i as f32 + 0.5) / n as f32) / n as f32)
            .sum();
        assert!((integral - 1.0).abs() < 1e-6, "{integral}");
        let total: f32 = w.iter().sum();
        for (i, &wi) in w.iter().enumerate() {
            let p = d.pdf((i as f32 + 0.5) / n as f32);
            assert!((p - n as f32 * wi / total).abs() < 1e-5, "bin {i}: {p}");
        }
        assert!((d.integral() - total / n as f32).abs() < 1e-6);
    }

    #[test]
    fn sample_inverts_the_cdf_and_reports_its_pdf() {
        let w = [1.0, 0.0, 3.0, 4.0, 0.5];
        let d = PiecewiseConstant1D::new(&w).unwrap();
        let mut rng = Pcg32::new(7, 1);
        for _ in 0..10_000 {
            let (x, p, i) = d.sample(rng.next_f32());
            assert!((0.0..1.0).contains(&x));
            assert_ne!(i, 1, "a zero-weight bin was sampled");
            assert_eq!(i, (x * 5.0) as usize);
            assert_eq!(p, d.pdf(x));
            assert!(p > 0.0);
        }
        // The end points.
        assert_eq!(d.sample(0.0).0, 0.0);
        assert!(d.sample(1.0).0 < 1.0);
        assert!(d.sample(f32::NAN).1 > 0.0);
    }

    /// A 1-D χ²-style check by counts: 10⁶ samples into the 5 bins, each within 5 standard
    /// deviations of its expected count.
    #[test]
    fn bin_frequencies_match_probabilities() {
        let w = [1.0, 0.0, 3.0, 4.0, 0.5];
        let d = PiecewiseConstant1D::new(&w).unwrap();
        let mut rng = Pcg32::new(11, 3);
        let n = 1_000_000;
        let mut counts = [0usize; 5];
        for _ in 0..n {
            counts[d.sample(rng.next_f32()).2] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            let p = d.bin_probability(i) as f64;
            let sd = (n as f64 * p * (1.0 - p)).sqrt().max(1e-9);
            let z = (c as f64 - n as f64 * p) / sd;
            assert!(z.abs() < 5.0 || (p == 0.0 && c == 0), "bin {i}: z = {z}");
        }
    }

    #[test]
    fn two_d_pdf_is_product_and_integrates_to_one() {
        // 3 columns × 2 rows, the second row all zero.
        let w = [1.0, 2.0, 3.0, 0.0, 0.0, 0.0];
        let d = PiecewiseConstant2D::new(&w, 3, 2).unwrap();
        assert_eq!(d.resolution(), (3, 2));
        let mut total = 0.0;
        for j in 0..2 {
            for i in 0..3 {
                let p = d.pdf(Vec2::new((i as f32 + 0.5) / 3.0, (j as f32 + 0.5) / 2.0));
                assert_eq!(p, d.cell_pdf(i, j));
                total += p / 6.0;
                let expected = 6.0 * w[j * 3 + i] / 6.0;
                assert!(
                    (p - expected).abs() < 1e-5,
                    "cell ({i}, {j}): {p} vs {expected}"
                );
            }
        }
        assert!((total - 1.0).abs() < 1e-6, "{total}");
        let mut rng = Pcg32::new(3, 9);
        for _ in 0..10_000 {
            let (p, pdf, (i, j)) = d.sample(rng.next_2d());
            assert_eq!(j, 0, "a row of zero weight was sampled");
            assert_eq!((i, j), ((p.x * 3.0) as usize, (p.y * 2.0) as usize));
            assert_eq!(pdf, d.pdf(p));
        }
    }
}
