//! MIS weighting functions (Veach & Guibas 1995; Veach 1997, ch. 9).
//!
//! A weight is asked for technique `i` at a sample x drawn by technique `i`, given the densities
//! of x under every technique ([`Densities`]: the light technique's as a [`LightPdf`], the BSDF
//! technique's as a [`PdfSolidAngle`]) and the sample counts `n_k` (multi-sample model: n_k
//! samples from technique k) or technique probabilities `c_k` (one-sample model). The heuristics
//! are functions of the effective densities `q_k = n_k p_k(x)` ([`Densities::effective`]); they
//! are written for any number of techniques (the `*_q` functions) and applied to the two of
//! direct lighting.
//!
//! The combined estimator `F = Σᵢ 1/nᵢ Σⱼ wᵢ(Xᵢⱼ) f(Xᵢⱼ)/pᵢ(Xᵢⱼ)` is unbiased if and only if
//! `Σᵢ wᵢ(x) = 1` wherever f(x) ≠ 0, and `wᵢ(x) = 0` wherever `pᵢ(x) = 0` (Veach 1997, eq. 9.3).
//! Every weight here satisfies both for any `q` with at least one positive entry; an infinite
//! `q[k]` (a technique whose density is a Dirac at x: [`LightPdf::Delta`]) takes the whole
//! weight, shared equally among infinite entries.
//!
//! ## State
//! A weight is a small `Copy` value asked through `&self`, so a weight with state is a value
//! with fields: a renderer that wants per-pixel weights (e.g. optimal MIS coefficients
//! estimated from earlier passes) builds one value per pixel, and a path tracer asks the same
//! value at every vertex with that vertex's densities and counts.

use crate::optimal::LIGHT_GROUPS;
use crate::technique::{Densities, PerTechnique, Technique};
use glam::Vec3;
#[cfg(doc)]
use veach_lights::LightPdf;
#[cfg(doc)]
use veach_sampling::PdfSolidAngle;

/// A multiple-importance-sampling weighting function.
///
/// The estimators ask each sample's share of the estimate through
/// [`MisWeight::contribution`], which for the weights of Veach's family is
/// `wᵢ(x) f(x) / (nᵢ pᵢ(x))` (its default). Weights outside that form — the optimal weights
/// of Kondapaneni et al. 2019 ([`crate::OptimalWeight`]), which depend on f(x) itself and add a
/// control variate — override it, and ask for the samples of value 0 as well
/// ([`MisWeight::NEEDS_ZERO_SAMPLES`]).
pub trait MisWeight: Copy + Send + Sync {
    /// Whether samples with f(x) = 0 can contribute (they never do under `wᵢ f / (nᵢ pᵢ)`,
    /// so the estimators skip them unless this is set).
    const NEEDS_ZERO_SAMPLES: bool = false;

    /// The weight of technique `technique` at a sample it drew, whose densities under both
    /// techniques are `densities`, with sample counts (or one-sample probabilities) `n`.
    fn weight(&self, technique: Technique, densities: &Densities, n: &PerTechnique<f32>) -> f32;

    /// The share of the estimate of one sample drawn by `technique`, whose unweighted value is
    /// `value = f(x)/pᵢ(x)` (or `f/pmf` for a delta light): `wᵢ(x) · value / nᵢ`.
    #[inline]
    fn contribution(
        &self,
        technique: Technique,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
    ) -> Vec3 {
        value * (self.weight(technique, densities, n) / n[technique])
    }

    /// How many light groups a control variate splits the light technique's density into
    /// (optimal MIS, [`crate::OptimalWeight`]); 0 for the weights of Veach's family, which have
    /// no control variate.
    #[inline]
    fn light_groups(&self) -> u32 {
        0
    }

    /// [`MisWeight::contribution`] of a sample whose light-technique density p_L is the term of
    /// light group `group` in the mixture `Σₗ P(l) pₗ` (the light sampler's
    /// [`veach_lights::LightSampler::light_group`] of its light; `None`: no group's, or the light
    /// technique's "no light" draw). Only a control variate over light groups needs the group.
    #[inline]
    fn contribution_from(
        &self,
        technique: Technique,
        group: Option<u32>,
        value: Vec3,
        densities: &Densities,
        n: &PerTechnique<f32>,
    ) -> Vec3 {
        let _ = group;
        self.contribution(technique, value, densities, n)
    }

    /// The part of a shading point's estimate that no sample carries: a control variate's
    /// `Σ_G α_G P_G(x)` over the light groups, with `masses[G] = P_G(x)` the probability that
    /// the light technique's draw falls in group G ([`MisWeight::light_groups`]); 0 for the
    /// weights of Veach's family.
    #[inline]
    fn constant_term(&self, masses: &[f32; LIGHT_GROUPS], n: &PerTechnique<f32>) -> Vec3 {
        let _ = (masses, n);
        Vec3::ZERO
    }
}

/// The index of a technique in the `q` and `n` arrays of the `*_q` functions.
#[inline]
fn slot(t: Technique) -> usize {
    match t {
        Technique::Light => 0,
        Technique::Bsdf => 1,
    }
}

/// Implements [`MisWeight`] for a weight through its k-technique form `$q(&self, i, q, n)`.
macro_rules! two_technique_weight {
    ($t:ty) => {
        impl MisWeight for $t {
            #[inline]
            fn weight(&self, technique: Technique, d: &Densities, n: &PerTechnique<f32>) -> f32 {
                let q = d.effective(n);
                self.weight_q(slot(technique), &q, &[n.light, n.bsdf])
            }
        }
    };
}

/// Shared handling of the degenerate cases: q[i] = 0 gives 0; infinite entries take the
/// weight. Returns `Some(weight)` if the case is decided.
#[inline]
fn degenerate(i: usize, q: &[f32]) -> Option<f32> {
    if !(q[i] > 0.0) {
        return Some(0.0);
    }
    if q.iter().any(|x| x.is_infinite()) {
        let infinite = q.iter().filter(|x| x.is_infinite()).count() as f32;
        return Some(if q[i].is_infinite() {
            1.0 / infinite
        } else {
            0.0
        });
    }
    None
}

/// `wᵢ = nᵢ / Σ nₖ` over the techniques that can produce x (`q[k] > 0`): the arithmetic mean
/// of the techniques' estimates, the lecture's "very bad combination" — it keeps the variance
/// of the worse technique wherever one fails.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ArithmeticMean;

two_technique_weight!(ArithmeticMean);

impl ArithmeticMean {
    /// The weight of technique `i` given the effective densities `q[k] = n_k p_k` of all
    /// techniques and the counts `n[k]`.
    #[inline]
    pub fn weight_q(&self, i: usize, q: &[f32], n: &[f32]) -> f32 {
        if let Some(w) = degenerate(i, q) {
            return w;
        }
        let total: f32 = q
            .iter()
            .zip(n)
            .filter(|(q, _)| **q > 0.0)
            .map(|(_, n)| *n)
            .sum();
        n[i] / total
    }
}

/// The balance heuristic `wᵢ = qᵢ / Σ qₖ` (Veach & Guibas 1995, eq. 10): no other weight has
/// variance lower by more than `(1/min nᵢ − 1/Σ nᵢ) μ²` (Veach 1997, theorem 9.2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Balance;

two_technique_weight!(Balance);

impl Balance {
    /// The weight of technique `i` given the effective densities `q[k] = n_k p_k` of all
    /// techniques and the counts `n[k]`.
    #[inline]
    pub fn weight_q(&self, i: usize, q: &[f32], _n: &[f32]) -> f32 {
        if let Some(w) = degenerate(i, q) {
            return w;
        }
        q[i] / q.iter().sum::<f32>()
    }
}

/// The power heuristic `wᵢ = qᵢ^β / Σ qₖ^β` (Veach 1997, eq. 9.13; β = 2 is Veach's choice).
/// Evaluated relative to max q so that qᵢ^β cannot overflow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Power {
    /// The exponent β > 0 (β = 1 is the balance heuristic, β → ∞ the maximum heuristic).
    pub beta: f32,
}

impl Default for Power {
    fn default() -> Self {
        Power { beta: 2.0 }
    }
}

two_technique_weight!(Power);

impl Power {
    /// The weight of technique `i` given the effective densities `q[k] = n_k p_k` of all
    /// techniques and the counts `n[k]`.
    #[inline]
    pub fn weight_q(&self, i: usize, q: &[f32], _n: &[f32]) -> f32 {
        if let Some(w) = degenerate(i, q) {
            return w;
        }
        let max = q.iter().fold(0.0f32, |m, &x| m.max(x));
        let pow = |x: f32| {
            if x > 0.0 {
                (x / max).powf(self.beta)
            } else {
                0.0
            }
        };
        if self.beta == 2.0 {
            let sq = |x: f32| {
                let r = x / max;
                r * r
            };
            return sq(q[i]) / q.iter().map(|&x| sq(x)).sum::<f32>();
        }
        pow(q[i]) / q.iter().map(|&x| pow(x)).sum::<f32>()
    }
}

/// The maximum heuristic: wᵢ = 1 for the technique with the largest qᵢ, 0 for the others
/// (Veach 1997, eq. 9.11); ties share the weight equally so that Σ wᵢ = 1 holds exactly.
///
/// Ties are decided with a relative tolerance, [`MAXIMUM_TIE_TOLERANCE`]: the weight is a step
/// function of the densities, and each technique computes the densities of its own samples by
/// its own code path (the light's `sample_li` against `pdf_li`, `Bsdf::sample` against
/// `Bsdf::pdf`), which round differently. Where two densities are equal in exact arithmetic
/// over a whole region — uniform area sampling inside a sphere has exactly the cosine
/// density, so a diffuse furnace ties everywhere — an exact comparison lets the rounding pick
/// the winner differently for the two techniques at the same x, and Σ wᵢ becomes 0 or 2 there
/// (a 5 % bias in the closed-furnace test of `tests/path.rs`). With the tolerance, the
/// classification can differ only where the ratio lies within rounding of `1 − tolerance`, a
/// set of vanishing measure.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Maximum;

/// The relative tolerance under which the [`Maximum`] heuristic counts two effective densities
/// as tied: far above f32 rounding (~1e-7 per operation), far below any difference that
/// matters for variance.
pub const MAXIMUM_TIE_TOLERANCE: f32 = 1e-4;

two_technique_weight!(Maximum);

impl Maximum {
    /// The weight of technique `i` given the effective densities `q[k] = n_k p_k` of all
    /// techniques and the counts `n[k]`.
    #[inline]
    pub fn weight_q(&self, i: usize, q: &[f32], _n: &[f32]) -> f32 {
        if let Some(w) = degenerate(i, q) {
            return w;
        }
        let max = q.iter().fold(0.0f32, |m, &x| m.max(x));
        let tied = |x: f32| x >= max * (1.0 - MAXIMUM_TIE_TOLERANCE);
        if !tied(q[i]) {
            return 0.0;
        }
        1.0 / q.iter().filter(|&&x| tied(x)).count() as f32
    }
}

/// The cutoff heuristic: techniques with `qₖ < α max q` get weight 0, the rest share by the
/// balance heuristic, `wᵢ = qᵢ / Σ_{qₖ ≥ α max q} qₖ` (Veach 1997, eq. 9.12). α ∈ [0, 1]:
/// α = 0 is the balance heuristic, α = 1 the maximum heuristic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cutoff {
    /// The cutoff α ∈ [0, 1] (Veach suggests 0.1).
    pub alpha: f32,
}

impl Default for Cutoff {
    fn default() -> Self {
        Cutoff { alpha: 0.1 }
    }
}

two_technique_weight!(Cutoff);

impl Cutoff {
    /// The weight of technique `i` given the effective densities `q[k] = n_k p_k` of all
    /// techniques and the counts `n[k]`.
    #[inline]
    pub fn weight_q(&self, i: usize, q: &[f32], _n: &[f32]) -> f32 {
        if let Some(w) = degenerate(i, q) {
            return w;
        }
        let max = q.iter().fold(0.0f32, |m, &x| m.max(x));
        let threshold = self.alpha.clamp(0.0, 1.0) * max;
        if q[i] < threshold {
            return 0.0;
        }
        q[i] / q.iter().filter(|&&x| x >= threshold).sum::<f32>()
    }
}

/// A weight chosen at run time (for the command line), dispatched by `match` — the estimator
/// itself stays generic over [`MisWeight`] and is monomorphised for each concrete weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WeightKind {
    /// [`ArithmeticMean`].
    Mean,
    /// [`Balance`].
    Balance,
    /// [`Power`].
    Power(f32),
    /// [`Maximum`].
    Maximum,
    /// [`Cutoff`].
    Cutoff(f32),
}

impl std::str::FromStr for WeightKind {
    type Err = String;

    /// Parses `mean`, `balance`, `power`, `power:BETA`, `max`, `cutoff`, `cutoff:ALPHA`.
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n, Some(a)),
            None => (s, None),
        };
        let num = |default: f32| -> Result<f32, String> {
            match arg {
                None => Ok(default),
                Some(a) => a
                    .parse::<f32>()
                    .ok()
                    .filter(|x| x.is_finite() && *x >= 0.0)
                    .ok_or_else(|| format!("'{a}' is not a non-negative number in '{s}'")),
            }
        };
        match name {
            "mean" if arg.is_none() => Ok(WeightKind::Mean),
            "balance" if arg.is_none() => Ok(WeightKind::Balance),
            "max" | "maximum" if arg.is_none() => Ok(WeightKind::Maximum),
            "power" => {
                let beta = num(2.0)?;
                if beta > 0.0 {
                    Ok(WeightKind::Power(beta))
                } else {
                    Err("power needs beta > 0".into())
                }
            }
            "cutoff" => {
                let alpha = num(0.1)?;
                if alpha <= 1.0 {
                    Ok(WeightKind::Cutoff(alpha))
                } else {
                    Err("cutoff needs alpha in [0, 1]".into())
                }
            }
            _ => Err(format!(
                "unknown MIS weight '{s}' (expected balance, power[:BETA], max, cutoff[:ALPHA] or mean)"
            )),
        }
    }
}

impl std::fmt::Display for WeightKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WeightKind::Mean => write!(f, "mean"),
            WeightKind::Balance => write!(f, "balance"),
            WeightKind::Power(b) => write!(f, "power:{b}"),
            WeightKind::Maximum => write!(f, "max"),
            WeightKind::Cutoff(a) => write!(f, "cutoff:{a}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use veach_sampling::Pcg32;

    fn check_partition_of_unity(w: impl Fn(usize, &[f32], &[f32]) -> f32, name: &str) {
        let mut rng = Pcg32::new(77, 1);
        let special = [0.0f32, f32::INFINITY, 1e-30, 1e30, f32::MIN_POSITIVE];
        for trial in 0..20_000 {
            let k = 1 + (rng.next_u32() % 4) as usize;
            let mut q: Vec<f32> = (0..k)
                .map(|_| {
                    let r = rng.next_u32() % 8;
                    if (r as usize) < special.len() {
                        special[r as usize]
                    } else {
                        rng.next_f32() * 100.0
                    }
                })
                .collect();
            if q.iter().all(|x| !(*x > 0.0)) {
                q[0] = rng.next_f32() + 1e-3;
            }
            let n: Vec<f32> = (0..k).map(|_| 1.0 + (rng.next_u32() % 4) as f32).collect();
            let ws: Vec<f32> = (0..k).map(|i| w(i, &q, &n)).collect();
            let sum: f32 = ws.iter().sum();
            assert!(
                (sum - 1.0).abs() < 1e-5,
                "{name} trial {trial}: q {q:?} n {n:?} w {ws:?}"
            );
            for (i, wi) in ws.iter().enumerate() {
                assert!(
                    wi.is_finite() && (0.0..=1.0 + 1e-6).contains(wi),
                    "{name}: w {ws:?} for q {q:?}"
                );
                if q[i] == 0.0 {
                    assert_eq!(
                        *wi, 0.0,
                        "{name}: a technique that cannot produce x got weight"
                    );
                }
            }
        }
    }

    #[test]
    fn every_weight_is_a_partition_of_unity() {
        check_partition_of_unity(|i, q, n| ArithmeticMean.weight_q(i, q, n), "mean");
        check_partition_of_unity(|i, q, n| Balance.weight_q(i, q, n), "balance");
        check_partition_of_unity(|i, q, n| Power::default().weight_q(i, q, n), "power 2");
        check_partition_of_unity(|i, q, n| Power { beta: 3.5 }.weight_q(i, q, n), "power 3.5");
        check_partition_of_unity(|i, q, n| Maximum.weight_q(i, q, n), "max");
        check_partition_of_unity(|i, q, n| Cutoff::default().weight_q(i, q, n), "cutoff 0.1");
        check_partition_of_unity(
            |i, q, n| Cutoff { alpha: 1.0 }.weight_q(i, q, n),
            "cutoff 1",
        );
    }

    #[test]
    fn closed_form_values() {
        let q = [1.0, 3.0];
        let n = [1.0, 1.0];
        assert_eq!(Balance.weight_q(0, &q, &n), 0.25);
        assert_eq!(Power::default().weight_q(0, &q, &n), 0.1);
        assert_eq!(Maximum.weight_q(1, &q, &n), 1.0);
        assert_eq!(Cutoff { alpha: 0.5 }.weight_q(0, &q, &n), 0.0);
        assert_eq!(Cutoff { alpha: 0.2 }.weight_q(0, &q, &n), 0.25);
        assert_eq!(ArithmeticMean.weight_q(0, &q, &[3.0, 1.0]), 0.75);
        assert_eq!("power:3".parse::<WeightKind>(), Ok(WeightKind::Power(3.0)));
        assert!("power:-1".parse::<WeightKind>().is_err());
        assert!("bogus".parse::<WeightKind>().is_err());
    }
}
