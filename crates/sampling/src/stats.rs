//! The statistics veach's tests share: multiple-testing corrections, normal z-tests, the χ² and
//! binomial distributions, running moments, and the skewness rule that decides where a z-test is
//! meaningful. Written once here so that the χ² harness ([`crate::chi2`]) and the estimator
//! tests of the crates above agree on every threshold.
//!
//! # Multiple testing
//! A test file that runs m independent tests, each at per-test level α′, rejects at least one
//! correct hypothesis with probability 1 − (1 − α′)^m. [`sidak`] chooses α′ so that this
//! family-wise level is α: α′ = 1 − (1 − α)^(1/m) (Šidák 1967).
//!
//! # z-tests
//! For an estimate with (measured) standard error s, the statistic z = d/s of a difference d is
//! approximately standard normal when the central limit theorem holds at the sample size used
//! (see the skewness rule below). Two-sided: reject when |z| exceeds [`z_threshold`], the z with
//! P(|Z| > z) = α′; one-sided: [`z_threshold_one_sided`], the z with P(Z > z) = α′. Estimates
//! computed in `f32` carry a rounding error that no sample size removes: [`z_two_sided`] and
//! [`z_one_sided`] subtract a rounding allowance from the difference before dividing.
//!
//! # χ², gamma and beta functions
//! P(χ²_k ≥ x) = Q(k/2, x/2), with Q the regularised upper incomplete gamma function
//! ([`gamma_q`], Numerical Recipes §6.2), and the normal tail P(|Z| > z) = Q(1/2, z²/2). The
//! binomial tails are regularised incomplete beta functions ([`beta_inc`], Numerical Recipes
//! §6.4): P(X ≥ k) = I_p(k, n − k + 1) for X ~ Binomial(n, p).
//!
//! # The skewness rule
//! A z-test on an N-sample mean needs the mean to be nearly normal. Its skewness is γ₁/√N, with
//! γ₁ the skewness of one sample; the rule accepts a mean as normal when γ₁/√N ≤
//! [`CLT_MAX_SKEWNESS`] = 0.1, and a sample variance when the same holds for the squared
//! deviations (F − μ)². For a Bernoulli(P) count (an estimator that finds its integrand with a
//! small probability P), γ₁ ≈ 1/√P and the rule reads "N P ≥ 100 expected hits". [`Skewness`]
//! holds both skewnesses of one sample, computed from its central moments; a sum of independent
//! parts combines through cumulants ([`cumulants_from_central_moments`],
//! [`central_moments_from_cumulants`]).

use std::f64::consts::PI;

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

/// P(X ≥ x) for X ~ χ² with `dof` degrees of freedom: Q(dof/2, x/2).
pub fn chi2_survival(x: f64, dof: f64) -> f64 {
    gamma_q(0.5 * dof, 0.5 * x)
}

/// P(|Z| > z) for a standard normal Z: erfc(z/√2) = Q(1/2, z²/2) (1 for z ≤ 0).
pub fn normal_two_sided_tail(z: f64) -> f64 {
    if z <= 0.0 {
        1.0
    } else {
        gamma_q(0.5, 0.5 * z * z)
    }
}

/// The z > 0 with P(|Z| > z) = `tail` (0 < tail ≤ 1), by bisection of
/// [`normal_two_sided_tail`] on [0, 40].
pub fn normal_two_sided_quantile(tail: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if normal_two_sided_tail(mid) > tail {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// The two-sided z threshold at family-wise level `alpha` over `tests` tests: the z with
/// P(|Z| > z) = [`sidak`]`(alpha, tests)`.
pub fn z_threshold(alpha: f64, tests: usize) -> f64 {
    normal_two_sided_quantile(sidak(alpha, tests))
}

/// The one-sided z threshold at family-wise level `alpha` over `tests` tests: the z with
/// P(Z > z) = [`sidak`]`(alpha, tests)`, i.e. P(|Z| > z) = 2 · sidak(alpha, tests).
pub fn z_threshold_one_sided(alpha: f64, tests: usize) -> f64 {
    normal_two_sided_quantile(2.0 * sidak(alpha, tests))
}

/// The two-sided z statistic of a difference `d` with standard error `se`, after a rounding
/// allowance `tol` ≥ 0: (|d| − tol)₊ / se, with 0/0 = 0 and x/0 = ∞ (an excess beyond the
/// allowance with zero standard error is infinitely significant). Compare with
/// [`z_threshold`].
pub fn z_two_sided(d: f64, se: f64, tol: f64) -> f64 {
    let excess = (d.abs() - tol).max(0.0);
    if excess == 0.0 {
        0.0
    } else if se > 0.0 {
        excess / se
    } else {
        f64::INFINITY
    }
}

/// The one-sided z statistic for the claim "`slack` ≥ 0" with standard error `se`, after a
/// rounding allowance `tol` ≥ 0 (a negative slack within `tol` of 0 counts as 0): slack/se, ±∞
/// for se = 0. The claim is rejected when z < −[`z_threshold_one_sided`].
pub fn z_one_sided(slack: f64, se: f64, tol: f64) -> f64 {
    let s = if slack < 0.0 {
        (slack + tol).min(0.0)
    } else {
        slack
    };
    if se > 0.0 {
        s / se
    } else if s >= 0.0 {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    }
}

/// The regularised incomplete beta function I_x(a, b) = B(x; a, b)/B(a, b) for a, b > 0,
/// x ∈ [0, 1], by Lentz's continued fraction on the side of the symmetry
/// I_x(a, b) = 1 − I_{1−x}(b, a) where it converges fast (Numerical Recipes §6.4).
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if !(x > 0.0) {
        return 0.0;
    }
    if !(x < 1.0) {
        return 1.0;
    }
    // ln of x^a (1 − x)^b / B(a, b), with ln(1 − x) accurate for small x.
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (-x).ln_1p();
    if x < (a + 1.0) / (a + b + 2.0) {
        (ln_front.exp() * beta_continued_fraction(a, b, x) / a).clamp(0.0, 1.0)
    } else {
        (1.0 - ln_front.exp() * beta_continued_fraction(b, a, 1.0 - x) / b).clamp(0.0, 1.0)
    }
}

/// The continued fraction of I_x(a, b) (modified Lentz), converging for x < (a + 1)/(a + b + 2)
/// in O(√max(a, b)) terms.
fn beta_continued_fraction(a: f64, b: f64, x: f64) -> f64 {
    let tiny = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < tiny {
        d = tiny;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..1_000_000 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = 1.0 + aa / c;
        if c.abs() < tiny {
            c = tiny;
        }
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        if d.abs() < tiny {
            d = tiny;
        }
        c = 1.0 + aa / c;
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
    h
}

/// P(X ≤ k) for X ~ Binomial(n, p): I_{1−p}(n − k, k + 1).
pub fn binomial_cdf(k: u64, n: u64, p: f64) -> f64 {
    if k >= n {
        return 1.0;
    }
    beta_inc((n - k) as f64, (k + 1) as f64, 1.0 - p)
}

/// P(X ≥ k) for X ~ Binomial(n, p): I_p(k, n − k + 1).
pub fn binomial_sf(k: u64, n: u64, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n {
        return 0.0;
    }
    beta_inc(k as f64, (n - k + 1) as f64, p)
}

/// The two-sided p-value of observing `k` successes in `n` trials of probability `p`:
/// min(1, 2 min(P(X ≤ k), P(X ≥ k))). Exact in the tails, where the normal approximation of a
/// count with n p (1 − p) small fails; p = 0 (or 1) gives 1 for k = 0 (or k = n), else 0.
pub fn binomial_two_sided_p(k: u64, n: u64, p: f64) -> f64 {
    let p = p.clamp(0.0, 1.0);
    if p == 0.0 {
        return if k == 0 { 1.0 } else { 0.0 };
    }
    if p == 1.0 {
        return if k == n { 1.0 } else { 0.0 };
    }
    (2.0 * binomial_cdf(k, n, p).min(binomial_sf(k, n, p))).min(1.0)
}

/// Running mean and central moment sums M₂, M₃, M₄ of a stream of samples, in f64, by the
/// one-pass update of Pébay (2008) / Terriberry, exact up to rounding for any order of
/// magnitude of the mean.
#[derive(Clone, Copy, Debug, Default)]
pub struct Moments {
    n: f64,
    mean: f64,
    m2: f64,
    m3: f64,
    m4: f64,
}

impl Moments {
    /// Adds the sample `x`.
    pub fn add(&mut self, x: f64) {
        let n1 = self.n;
        self.n += 1.0;
        let n = self.n;
        let delta = x - self.mean;
        let dn = delta / n;
        let dn2 = dn * dn;
        let term1 = delta * dn * n1;
        self.mean += dn;
        self.m4 += term1 * dn2 * (n * n - 3.0 * n + 3.0) + 6.0 * dn2 * self.m2 - 4.0 * dn * self.m3;
        self.m3 += term1 * dn * (n - 2.0) - 3.0 * dn * self.m2;
        self.m2 += term1;
    }

    /// The number of samples.
    pub fn count(&self) -> f64 {
        self.n
    }

    /// The sample mean.
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// The unbiased sample variance of one sample, M₂/(n − 1).
    pub fn var(&self) -> f64 {
        self.m2 / (self.n - 1.0)
    }

    /// The standard error of the mean, √(s²/n).
    pub fn se(&self) -> f64 {
        (self.var() / self.n).sqrt()
    }

    /// The standard error of the sample variance s²: Var[s²] = (μ₄ − σ⁴ (n − 3)/(n − 1)) / n,
    /// with the fourth central moment μ₄ = M₄/n and σ² = s² estimated from the same samples.
    pub fn se_var(&self) -> f64 {
        let m4 = self.m4 / self.n;
        let s2 = self.var();
        ((m4 - s2 * s2 * (self.n - 3.0) / (self.n - 1.0)) / self.n)
            .max(0.0)
            .sqrt()
    }
}

/// The largest skewness of an N-sample mean (or variance) that the skewness rule accepts as
/// normal enough for a z-test (see the module documentation).
pub const CLT_MAX_SKEWNESS: f64 = 0.1;

/// The cumulants κ₁ … κ₆ (index = order; index 0 unused) of a distribution with mean `mean`
/// and central moments `mu[k]` = μ_k for k = 2 … 6: κ₁ = mean, κ₂ = μ₂, κ₃ = μ₃,
/// κ₄ = μ₄ − 3μ₂², κ₅ = μ₅ − 10μ₃μ₂, κ₆ = μ₆ − 15μ₄μ₂ − 10μ₃² + 30μ₂³. The cumulants of a sum
/// of independent parts add, and the mean of n i.i.d. copies has κ_k/n^(k−1).
pub fn cumulants_from_central_moments(mean: f64, mu: &[f64; 7]) -> [f64; 7] {
    [
        0.0,
        mean,
        mu[2],
        mu[3],
        mu[4] - 3.0 * mu[2] * mu[2],
        mu[5] - 10.0 * mu[3] * mu[2],
        mu[6] - 15.0 * mu[4] * mu[2] - 10.0 * mu[3] * mu[3] + 30.0 * mu[2].powi(3),
    ]
}

/// The inverse of [`cumulants_from_central_moments`]: the central moments μ₂ … μ₆ (index =
/// order; indices 0 and 1 are 0) of a distribution with cumulants `k`.
pub fn central_moments_from_cumulants(k: &[f64; 7]) -> [f64; 7] {
    let [_, _, k2, k3, k4, k5, k6] = *k;
    [
        0.0,
        0.0,
        k2,
        k3,
        k4 + 3.0 * k2 * k2,
        k5 + 10.0 * k3 * k2,
        k6 + 15.0 * k4 * k2 + 10.0 * k3 * k3 + 15.0 * k2.powi(3),
    ]
}

/// The skewness of one sample F and of its squared deviation (F − μ)², for the skewness rule:
/// an N-sample mean has skewness `of_estimate/√N`, an N-sample variance about
/// `of_squared_deviation/√N`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Skewness {
    /// γ₁(F) = μ₃/μ₂^(3/2).
    pub of_estimate: f64,
    /// γ₁((F − μ)²) = (μ₆ − 3μ₄μ₂ + 2μ₂³)/(μ₄ − μ₂²)^(3/2); 0 where (F − μ)² is (numerically)
    /// constant, μ₄ − μ₂² ≤ 10⁻¹² μ₂².
    pub of_squared_deviation: f64,
}

impl Skewness {
    /// Both skewnesses from the central moments `mu[k]` = μ_k, k = 2 … 6.
    pub fn from_central_moments(mu: &[f64; 7]) -> Self {
        let var_sq = mu[4] - mu[2] * mu[2];
        let of_squared_deviation = if var_sq > 1e-12 * mu[2] * mu[2] {
            (mu[6] - 3.0 * mu[4] * mu[2] + 2.0 * mu[2].powi(3)) / var_sq.powf(1.5)
        } else {
            0.0
        };
        Skewness {
            of_estimate: mu[3] / mu[2].powf(1.5),
            of_squared_deviation,
        }
    }

    /// The skewness |γ₁(F)|/√n of an n-sample mean.
    pub fn of_mean(&self, n: usize) -> f64 {
        self.of_estimate.abs() / (n as f64).sqrt()
    }

    /// The skewness |γ₁((F − μ)²)|/√n of an n-sample variance.
    pub fn of_variance(&self, n: usize) -> f64 {
        self.of_squared_deviation.abs() / (n as f64).sqrt()
    }

    /// True when an n-sample mean is normal enough for a z-test: [`Skewness::of_mean`] ≤
    /// [`CLT_MAX_SKEWNESS`].
    pub fn mean_is_normal(&self, n: usize) -> bool {
        self.of_mean(n) <= CLT_MAX_SKEWNESS
    }

    /// True when an n-sample variance is normal enough for a z-test.
    pub fn variance_is_normal(&self, n: usize) -> bool {
        self.of_variance(n) <= CLT_MAX_SKEWNESS
    }

    /// The (real) number of samples from which a sample variance passes the rule:
    /// (γ₁((F − μ)²)/[`CLT_MAX_SKEWNESS`])².
    pub fn samples_for_variance(&self) -> f64 {
        (self.of_squared_deviation / CLT_MAX_SKEWNESS).powi(2)
    }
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
    fn normal_thresholds_match_tables() {
        // z_{0.975} = 1.959964, z_{0.995} = 2.575829, one-sided z_{0.95} = 1.644854.
        assert!((z_threshold(0.05, 1) - 1.959_964).abs() < 1e-5);
        assert!((z_threshold(0.01, 1) - 2.575_829).abs() < 1e-5);
        assert!((z_threshold_one_sided(0.05, 1) - 1.644_854).abs() < 1e-5);
        // Šidák over 10 tests at 0.05: per-test 0.005116, two-sided z = 2.7996.
        assert!((sidak(0.05, 10) - 0.005_116_19).abs() < 1e-8);
        assert!((z_threshold(0.05, 10) - 2.799_6).abs() < 1e-3);
        assert!((normal_two_sided_tail(1.959_964) - 0.05).abs() < 1e-7);
    }

    #[test]
    fn z_statistics_apply_the_allowance() {
        assert_eq!(z_two_sided(0.5, 0.1, 0.0), 5.0);
        assert_eq!(z_two_sided(-0.5, 0.1, 0.3), (0.5 - 0.3) / 0.1);
        assert_eq!(z_two_sided(0.2, 0.0, 0.3), 0.0);
        assert_eq!(z_two_sided(0.4, 0.0, 0.3), f64::INFINITY);
        assert_eq!(z_one_sided(1.0, 0.5, 0.0), 2.0);
        assert_eq!(z_one_sided(-0.1, 0.5, 0.3), 0.0);
        assert_eq!(z_one_sided(-1.0, 0.5, 0.5), -1.0);
        assert_eq!(z_one_sided(-1.0, 0.0, 0.5), f64::NEG_INFINITY);
    }

    /// P(X ≤ k) by direct summation of the pmf, in f64.
    fn cdf_by_sum(k: u64, n: u64, p: f64) -> f64 {
        let mut total = 0.0;
        for i in 0..=k {
            let ln_c = ln_gamma(n as f64 + 1.0)
                - ln_gamma(i as f64 + 1.0)
                - ln_gamma((n - i) as f64 + 1.0);
            total += (ln_c + i as f64 * p.ln() + (n - i) as f64 * (1.0 - p).ln()).exp();
        }
        total
    }

    #[test]
    fn binomial_tails_match_direct_summation() {
        for (n, p) in [(20u64, 0.3), (50, 0.02), (200, 0.97), (1000, 0.5)] {
            for k in [0, 1, n / 4, n / 2, n - 1, n] {
                let want = cdf_by_sum(k, n, p);
                let got = binomial_cdf(k, n, p);
                assert!(
                    (got - want).abs() < 1e-10 * want.max(1e-300) + 1e-13,
                    "cdf({k}; {n}, {p}) = {got}, want {want}"
                );
                let sf = binomial_sf(k, n, p);
                let want_sf = 1.0 - if k == 0 { 0.0 } else { cdf_by_sum(k - 1, n, p) };
                assert!((sf - want_sf).abs() < 1e-10, "sf({k}; {n}, {p})");
            }
        }
        // The p-value of the mean is 1; a count 6 standard deviations (√(n/4) = 707.1) off is
        // 2 Φ(−6) = 1.97e-9 by the normal approximation, which is accurate here.
        assert_eq!(binomial_two_sided_p(500, 1000, 0.5), 1.0);
        let big = binomial_two_sided_p(1_000_000 - 4243, 2_000_000, 0.5);
        assert!((big / 1.97e-9 - 1.0).abs() < 0.05, "{big}");
        assert_eq!(binomial_two_sided_p(0, 10, 0.0), 1.0);
        assert_eq!(binomial_two_sided_p(1, 10, 0.0), 0.0);
        assert_eq!(binomial_two_sided_p(10, 10, 1.0), 1.0);
        assert_eq!(binomial_two_sided_p(9, 10, 1.0), 0.0);
        // Large n: 10⁶ trials at p = 1 − 10⁻⁵ expect 10 failures; 0 failures has p = 2e^-10.
        let p0 = binomial_two_sided_p(1_000_000, 1_000_000, 1.0 - 1e-5);
        assert!((p0 / (2.0 * (-10.0f64).exp()) - 1.0).abs() < 1e-3, "{p0}");
    }

    #[test]
    fn moments_of_a_known_sample() {
        let mut m = Moments::default();
        for x in [1.0, 2.0, 4.0, 8.0] {
            m.add(x);
        }
        assert_eq!(m.count(), 4.0);
        assert!((m.mean() - 3.75).abs() < 1e-15);
        // Σ(x − 3.75)² = 7.5625 + 3.0625 + 0.0625 + 18.0625 = 28.75.
        assert!((m.var() - 28.75 / 3.0).abs() < 1e-12);
        assert!((m.se() - (28.75 / 12.0f64).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn skewness_of_a_bernoulli_count() {
        // Bernoulli(P): μ_k = P (1 − P)^k + (1 − P) (−P)^k.
        let p: f64 = 0.01;
        let mean = p;
        let mut mu = [0.0; 7];
        for (k, m) in mu.iter_mut().enumerate().skip(2) {
            *m = p * (1.0 - mean).powi(k as i32) + (1.0 - p) * (-mean).powi(k as i32);
        }
        let s = Skewness::from_central_moments(&mu);
        let exact = (1.0 - 2.0 * p) / (p * (1.0 - p)).sqrt();
        assert!((s.of_estimate - exact).abs() < 1e-9);
        // The rule for a rare count: N P ≥ ~100 hits.
        assert!(!s.mean_is_normal(9_000));
        assert!(s.mean_is_normal(10_000));
        // Cumulants round-trip, and the mean of 4 copies has skewness / 2.
        let k = cumulants_from_central_moments(mean, &mu);
        let back = central_moments_from_cumulants(&k);
        for i in 2..7 {
            assert!((back[i] - mu[i]).abs() < 1e-15, "{i}");
        }
        let mut k4 = k;
        for (j, kj) in k4.iter_mut().enumerate().skip(2) {
            *kj *= 4f64.powi(1 - j as i32);
        }
        let s4 = Skewness::from_central_moments(&central_moments_from_cumulants(&k4));
        assert!((s4.of_estimate - s.of_estimate / 2.0).abs() < 1e-9);
    }
}
