//! The failure-regime matrix (issue 7, item 1): every light regime × every BSDF regime × a
//! normal and a grazing view, at one shading point of the plane z = 0, for every strategy.
//!
//! # What is tested
//! Scene per cell: the plane z = 0 (a 200 × 200 rect with the BSDF under test) and one light.
//! The shading point is the origin, seen from `wo` = +z ("normal") or from
//! `wo = (−√(1 − 0.02²), 0, 0.02)` ("grazing", cos θo = 0.02; its mirror direction points at
//! +x just above the horizon). Lights: a point light and sphere lights of radius 10⁻³, 0.03
//! and 1 centred at (0, 0, 2) (radiances scaled so that E = π at the origin); a sphere of
//! radius 0.5 at (0.3, 0, 0.5), touching the plane; a sphere light below the plane; a sphere
//! light of radius 2 around the shading point; a one-sided 100 × 100 quad at height 1 facing
//! down (spherical-triangle sampling, the renderer's default); the constant sky.
//!
//! Strategies, [`Strat`]: light only (n_L = 1 and 2), BSDF only (n_B = 1 and 2), MIS 1 + 1 with
//! the arithmetic mean, balance, power (β = 2), maximum and cutoff (α = 0.1) weights, and the
//! one-sample balance heuristic (c_L = ½). Each is called `N` times through
//! `DirectLighting::estimate` / `OneSampleMis::estimate` with its own fixed PCG32 stream.
//!
//! 1. **Validity**: every component of every estimate (`radiance`, both `weighted`, both
//!    `unweighted`) of every strategy is finite and ≥ 0. With a delta light, the BSDF
//!    technique's `weighted` and `unweighted` parts are exactly 0 in every strategy (and the
//!    BSDF-only estimates exactly 0); with the light below the plane, every part of every
//!    estimate is exactly 0.
//! 2. **Means** (luminance): in each cell, every strategy in a CLT regime (rule below) agrees
//!    with the best-converged one (smallest standard error) within their combined standard
//!    error, and, where a closed form exists (Lambert under the point, the on-axis spheres, the
//!    quad by Lambert's polygon formula, inside the sphere: ρL, under the sky: ρL), with it.
//!    Two-sided z-tests, Šidák over all of them at family-wise 0.01. A relative allowance of
//!    1e-5 (f32 rounding) is subtracted from each difference, which only matters for the
//!    zero-variance delta-light cells.
//! 3. **Veach's theorem 9.2** for the balance heuristic, in its exact per-unit-cost form (see
//!    [`bound_tests`]): `V[F_bal(1,1)] ≤ 2·V[F_i(2)] + μ²/2` for each unbiased technique i in a
//!    variance-CLT regime, V[F_i(2)] the variance of technique i alone with 2 samples.
//!    One-sided, margin from the sampling error of the variances (fourth central moments), Šidák
//!    over all of them at 0.01. Also (same family, two-sided) the bookkeeping it rests on:
//!    `V[F_i(2)] = V[F_i(1)]/2`.
//! 4. **The arithmetic mean** (a separate test): in the lecture's cells it has the variance
//!    `(V_L + V_B)/4` of independent halves, hence at least a quarter of the worse technique's,
//!    and at least 10× that of the balance heuristic.
//!
//! # The CLT rule (which comparisons are skipped)
//! A z-test on a sample mean (or a sample variance) needs the central limit theorem to hold at
//! the sample size used. It fails where an estimator draws rarely from a region that carries a
//! noticeable part of its mean or variance: BSDF sampling of a tiny light (it hits the light
//! with probability P_hit = ∫_{Ω_light} p_B ≪ 1/N), light sampling of a sharp lobe under a
//! large light (it lands in the lobe's core rarely), but also — a finding of this matrix — the
//! balance (and arithmetic-mean) combination under a tiny light, where light sampling alone is
//! almost deterministic and the rare BSDF hits carry a share p_B/(p_L + p_B) of μ: with
//! r = 0.03 and a few BSDF hits per N the balance mean is off by hundreds of its (sample)
//! standard errors while being unbiased.
//!
//! The rule decides per cell and strategy, from the densities, not by hand: the skewness
//! γ₁ of one estimate F of the strategy is computed by a deterministic quadrature
//! ([`quadrature`], `M_RULE` samples of the mixture ½p_L + ½p_B, each technique's moments
//! `∫ c^k p_t dω` with the bounded ratio p_t/m ≤ 2, the parts of a multi-sample estimate
//! combined through their cumulants; see [`Quadrature::moments`]). A strategy's **mean** is in
//! the CLT regime if the skewness of the N-sample mean, `|γ₁(F)|/√N`, is ≤ 0.1; its **sample
//! variance** if the same holds for `(F − μ)²`. For the textbook case, BSDF-only under a tiny
//! light on a Lambertian plane, F = ρL·Bernoulli(P_hit), γ₁ ≈ 1/√P_hit, and the rule is
//! exactly "N · P_hit ≥ 100 expected hits" (the count of hits is then normal to within a
//! relative skewness of 0.1); the quadrature generalises it to every strategy and regime
//! (misses of a nearly deterministic estimator, e.g. BSDF sampling of a huge light, count as
//! well). An estimator whose quadrature variance is below the f32 evaluation noise
//! ((1e-5 μ)²) is deterministic and in. With a delta light the BSDF technique is not an
//! estimator of μ at all (it is checked to be exactly 0 instead) and the rest is deterministic
//! (or, for the one-sample estimator, two-valued). Every skipped comparison is printed with
//! its skewness and the expected number of BSDF hits N · P_hit.

mod common;

use common::{TestScene, lum};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::time::Instant;
use veach_bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};
use veach_integrator::{
    ArithmeticMean, Balance, Cutoff, Densities, DirectEstimate, DirectLighting, DirectScene,
    Maximum, MisWeight, OneSampleMis, PerTechnique, Power, ShadingContext, Technique,
    bsdf_technique_sample, light_technique_sample,
};
use veach_lights::{ConstantEnvironment, LightPdf, PointLight, TriangleSampling};
use veach_sampling::stats::{
    CLT_MAX_SKEWNESS as MAX_SKEW, Moments, Skewness, central_moments_from_cumulants,
    cumulants_from_central_moments, z_one_sided, z_threshold, z_threshold_one_sided, z_two_sided,
};
use veach_sampling::{Draw, Pcg32, PdfSolidAngle, Sampler};

/// Estimates per strategy per cell.
const N: usize = 16_384;
/// Mixture samples per cell for the CLT rule's quadrature (see the module documentation).
const M_RULE: usize = 65_536;
/// Family-wise significance of each family of tests.
const ALPHA: f64 = 0.01;
/// Relative rounding allowance of f32 estimates and of closed forms evaluated from f32 inputs.
const F32_ROUNDING: f64 = 1e-5;
const SEED: u64 = 0x57AB_1117;
/// Centre of the point light and of the on-axis sphere lights.
const LIGHT_CENTER: Vec3 = Vec3::new(0.0, 0.0, 2.0);
/// Lambert albedo, Ward albedos, GGX base colour.
const LAMBERT_RHO: Vec3 = Vec3::new(0.7, 0.5, 0.3);
const WARD_RHO_D: f32 = 0.05;
const WARD_RHO_S: f32 = 0.8;
const GGX_BASE: Vec3 = Vec3::new(0.9, 0.6, 0.3);

// ---------------------------------------------------------------------------------------------
// The regimes.

#[derive(Clone, Copy, Debug, PartialEq)]
enum LightCase {
    Point,
    Sphere(f32),
    Touching,
    Behind,
    Inside,
    HugeQuad,
    Sky,
}

const LIGHTS: [LightCase; 9] = [
    LightCase::Point,
    LightCase::Sphere(1e-3),
    LightCase::Sphere(0.03),
    LightCase::Sphere(1.0),
    LightCase::Touching,
    LightCase::Behind,
    LightCase::Inside,
    LightCase::HugeQuad,
    LightCase::Sky,
];

const QUAD_CORNER: Vec3 = Vec3::new(-50.0, -50.0, 1.0);
const QUAD_E1: Vec3 = Vec3::new(0.0, 100.0, 0.0);
const QUAD_E2: Vec3 = Vec3::new(100.0, 0.0, 0.0);

impl LightCase {
    fn name(self) -> String {
        match self {
            LightCase::Point => "point".into(),
            LightCase::Sphere(r) => format!("sphere r={r}"),
            LightCase::Touching => "touching".into(),
            LightCase::Behind => "behind".into(),
            LightCase::Inside => "inside".into(),
            LightCase::HugeQuad => "huge quad".into(),
            LightCase::Sky => "sky".into(),
        }
    }

    fn is_delta(self) -> bool {
        self == LightCase::Point
    }

    /// Sphere radiance for E = π at the origin: L sin²θmax = 1.
    fn sphere_radiance(r: f32) -> f32 {
        (LIGHT_CENTER.z / r) * (LIGHT_CENTER.z / r)
    }

    /// The plane (shape 0, material 1 = `bsdf`) and the light.
    fn scene(self, bsdf: Bsdf) -> TestScene {
        let mut s = TestScene::new(vec![Lambert::new(Vec3::ZERO).into(), bsdf]);
        s.add_rect(Vec3::ZERO, Vec3::X * 100.0, Vec3::Y * 100.0, 1);
        match self {
            LightCase::Point => {
                s.add_light(PointLight::new(LIGHT_CENTER, Vec3::splat(4.0), None).into())
            }
            LightCase::Sphere(r) => {
                s.add_sphere_light(LIGHT_CENTER, r, Vec3::splat(Self::sphere_radiance(r)))
            }
            LightCase::Touching => s.add_sphere_light(Vec3::new(0.3, 0.0, 0.5), 0.5, Vec3::ONE),
            LightCase::Behind => s.add_sphere_light(Vec3::new(0.0, 0.0, -2.0), 0.5, Vec3::ONE),
            LightCase::Inside => s.add_sphere_light(Vec3::new(0.0, 0.0, 0.5), 2.0, Vec3::ONE),
            LightCase::HugeQuad => s.add_quad_light(
                QUAD_CORNER,
                QUAD_E1,
                QUAD_E2,
                Vec3::ONE,
                TriangleSampling::SolidAngle,
            ),
            LightCase::Sky => s.add_light(ConstantEnvironment::new(Vec3::ONE, 100.0).into()),
        }
        s.finish()
    }

    /// The irradiance at the origin (normal +z), where a closed form exists.
    fn irradiance(self) -> Option<f64> {
        match self {
            // I cos θ / d².
            LightCase::Point => Some(4.0 / (LIGHT_CENTER.z as f64).powi(2)),
            // π L sin²θmax (the cap is entirely above the horizon).
            LightCase::Sphere(r) => Some(
                PI * Self::sphere_radiance(r) as f64 * (r as f64 / LIGHT_CENTER.z as f64).powi(2),
            ),
            LightCase::Touching => None,
            LightCase::Behind => Some(0.0),
            // Every upward direction sees L.
            LightCase::Inside | LightCase::Sky => Some(PI),
            LightCase::HugeQuad => Some(polygon_irradiance(
                &[
                    QUAD_CORNER,
                    QUAD_CORNER + QUAD_E1,
                    QUAD_CORNER + QUAD_E1 + QUAD_E2,
                    QUAD_CORNER + QUAD_E2,
                ],
                1.0,
            )),
        }
    }
}

/// Lambert's formula for the irradiance at the origin (normal +z) from a uniformly emitting
/// polygon: E = L/2 Σᵢ Θᵢ (n · γᵢ) (Arvo 1995), as in closed_forms.rs.
fn polygon_irradiance(vertices: &[Vec3], le: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..vertices.len() {
        let a = vertices[i].as_dvec3().normalize();
        let b = vertices[(i + 1) % vertices.len()].as_dvec3().normalize();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * DVec3::Z.dot(a.cross(b).normalize());
    }
    (0.5 * le * sum).abs()
}

#[derive(Clone, Copy, Debug)]
struct BsdfCase {
    name: &'static str,
    bsdf: Bsdf,
    /// The luminance albedo of a Lambertian BSDF (closed forms exist only for it).
    lambert_rho: Option<f64>,
}

fn ward(a: f32, b: f32) -> Bsdf {
    Ward::new(Vec3::splat(WARD_RHO_D), Vec3::splat(WARD_RHO_S), a, b).into()
}

fn bsdfs() -> Vec<BsdfCase> {
    let case = |name, bsdf| BsdfCase {
        name,
        bsdf,
        lambert_rho: None,
    };
    vec![
        BsdfCase {
            name: "lambert",
            bsdf: Lambert::new(LAMBERT_RHO).into(),
            lambert_rho: Some(lum(LAMBERT_RHO)),
        },
        case("ward 0.2", ward(0.2, 0.2)),
        case("ward 0.05", ward(0.05, 0.05)),
        case("ward 0.01", ward(0.01, 0.01)),
        case("ward 0.001", ward(0.001, 0.001)),
        case("ward 0.01x0.2", ward(0.01, 0.2)),
        case(
            "ggx r.05 m0",
            GgxMetalRough::new(GGX_BASE, 0.0, 0.05).into(),
        ),
        case(
            "ggx r.05 m1",
            GgxMetalRough::new(GGX_BASE, 1.0, 0.05).into(),
        ),
        case("ggx r1 m0", GgxMetalRough::new(GGX_BASE, 0.0, 1.0).into()),
        case("ggx r1 m1", GgxMetalRough::new(GGX_BASE, 1.0, 1.0).into()),
    ]
}

const VIEWS: [(&str, f32); 2] = [("normal", 1.0), ("grazing", 0.02)];

fn view_dir(cos_theta_o: f32) -> Vec3 {
    Vec3::new(-(1.0 - cos_theta_o * cos_theta_o).sqrt(), 0.0, cos_theta_o)
}

/// The shading context at the origin of the plane (shape 0), seen from `wo`.
fn shading_at_origin(scene: &TestScene, wo: Vec3) -> ShadingContext {
    let hit = scene
        .intersect_shape(0, wo, -wo)
        .expect("the view ray hits the plane");
    assert!(hit.p.length() < 1e-6, "shading point {:?}", hit.p);
    let material = scene.surface(&hit);
    ShadingContext::new(&hit, wo, material.bsdf, material.ns)
}

// ---------------------------------------------------------------------------------------------
// The strategies.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Strat {
    Light1,
    Bsdf1,
    Light2,
    Bsdf2,
    Mean,
    Balance,
    Power,
    Max,
    Cutoff,
    OneSample,
}

const STRATS: [Strat; 10] = [
    Strat::Light1,
    Strat::Bsdf1,
    Strat::Light2,
    Strat::Bsdf2,
    Strat::Mean,
    Strat::Balance,
    Strat::Power,
    Strat::Max,
    Strat::Cutoff,
    Strat::OneSample,
];

impl Strat {
    fn label(self) -> &'static str {
        match self {
            Strat::Light1 => "light x1",
            Strat::Bsdf1 => "bsdf x1",
            Strat::Light2 => "light x2",
            Strat::Bsdf2 => "bsdf x2",
            Strat::Mean => "mis mean",
            Strat::Balance => "mis balance",
            Strat::Power => "mis power",
            Strat::Max => "mis max",
            Strat::Cutoff => "mis cutoff",
            Strat::OneSample => "one-sample bal",
        }
    }

    fn index(self) -> usize {
        STRATS.iter().position(|s| *s == self).unwrap()
    }

    fn estimate(self, scene: &TestScene, sc: &ShadingContext, rng: &mut Pcg32) -> DirectEstimate {
        fn multi<W: MisWeight>(w: W, l: u32, b: u32) -> DirectLighting<W> {
            DirectLighting {
                weight: w,
                light_samples: l,
                bsdf_samples: b,
            }
        }
        match self {
            Strat::Light1 => multi(Balance, 1, 0).estimate(scene, sc, rng),
            Strat::Bsdf1 => multi(Balance, 0, 1).estimate(scene, sc, rng),
            Strat::Light2 => multi(Balance, 2, 0).estimate(scene, sc, rng),
            Strat::Bsdf2 => multi(Balance, 0, 2).estimate(scene, sc, rng),
            Strat::Mean => multi(ArithmeticMean, 1, 1).estimate(scene, sc, rng),
            Strat::Balance => multi(Balance, 1, 1).estimate(scene, sc, rng),
            Strat::Power => multi(Power::default(), 1, 1).estimate(scene, sc, rng),
            Strat::Max => multi(Maximum, 1, 1).estimate(scene, sc, rng),
            Strat::Cutoff => multi(Cutoff::default(), 1, 1).estimate(scene, sc, rng),
            Strat::OneSample => OneSampleMis {
                weight: Balance,
                light_probability: 0.5,
            }
            .estimate(scene, sc, rng),
        }
    }

    /// The sample counts (n_L, n_B) of a multi-sample strategy; `None` for the one-sample one.
    fn counts(self) -> Option<[f64; 2]> {
        match self {
            Strat::Light1 => Some([1.0, 0.0]),
            Strat::Bsdf1 => Some([0.0, 1.0]),
            Strat::Light2 => Some([2.0, 0.0]),
            Strat::Bsdf2 => Some([0.0, 2.0]),
            Strat::OneSample => None,
            _ => Some([1.0, 1.0]),
        }
    }

    /// The MIS weight of technique `t` that the estimator computes for `q = [n_L p_L, n_B p_B]`.
    fn weight(self, t: usize, p: [f32; 2], n: [f32; 2]) -> f32 {
        let t = Technique::ALL[t];
        let q = Densities {
            light: LightPdf::SolidAngle(PdfSolidAngle(p[0])),
            bsdf: PdfSolidAngle(p[1]),
        };
        let n = PerTechnique::new(n[0], n[1]);
        match self {
            Strat::Mean => ArithmeticMean.weight(t, &q, &n),
            Strat::Power => Power::default().weight(t, &q, &n),
            Strat::Max => Maximum.weight(t, &q, &n),
            Strat::Cutoff => Cutoff::default().weight(t, &q, &n),
            _ => Balance.weight(t, &q, &n),
        }
    }

    /// BSDF sampling alone cannot see a delta light: it does not estimate μ there.
    fn is_bsdf_only(self) -> bool {
        matches!(self, Strat::Bsdf1 | Strat::Bsdf2)
    }
}

// =============================================================================================
// The quadrature's techniques are the estimators' own public technique functions, fed the
// quadrature's numbers through a fixed sampler; the integrand g = lum(f cos L V) is recovered
// from each sample's value times its own density.

/// A sampler that answers every 1-D draw with `.0` and every 2-D draw with `.1`.
struct Fixed(f32, glam::Vec2);

impl Sampler for Fixed {
    fn sample_1d(&mut self, _: Draw) -> f32 {
        self.0
    }
    fn sample_2d(&mut self, _: Draw) -> glam::Vec2 {
        self.1
    }
}

/// The light technique at (u0, u): `None` for no direction or a delta light.
fn light_technique(
    scene: &TestScene,
    sc: &ShadingContext,
    u0: f32,
    u: glam::Vec2,
) -> Option<QSample> {
    let s = light_technique_sample(scene, sc, &mut Fixed(u0, u), 0, 1)?;
    let LightPdf::SolidAngle(p_l) = s.densities.light else {
        return None;
    };
    Some(QSample {
        p_l: p_l.value() as f64,
        p_b: s.densities.bsdf.value() as f64,
        g: lum(s.value) * p_l.value() as f64,
    })
}

/// The BSDF technique at (uc, u).
fn bsdf_technique(
    scene: &TestScene,
    sc: &ShadingContext,
    uc: f32,
    u: glam::Vec2,
) -> Option<QSample> {
    let s = bsdf_technique_sample(scene, sc, &mut Fixed(uc, u), 0, 1)?;
    let p_b = s.densities.bsdf.value() as f64;
    let p_l = match s.densities.light {
        LightPdf::SolidAngle(p) => p.value() as f64,
        LightPdf::Delta => unreachable!("a BSDF sample never has a delta light density"),
    };
    Some(QSample {
        p_l,
        p_b,
        g: lum(s.value) * p_b,
    })
}
// =============================================================================================

// ---------------------------------------------------------------------------------------------
// The CLT rule (the statistics, `Moments`, the z-tests and the skewness rule `Skewness` with its
// bound `MAX_SKEW`, are `veach_sampling::stats`).

/// One direction of the rule's quadrature: both techniques' solid-angle densities as the
/// estimator sees them (light selection included; 0 where a technique cannot produce the
/// direction) and the integrand `lum(f cos θ Le)` (0 where unlit, occluded or below).
#[derive(Clone, Copy, Debug)]
struct QSample {
    p_l: f64,
    p_b: f64,
    g: f64,
}

/// The directions drawn from the mixture ½ p_L + ½ p_B (`draws` draws; the ones where the
/// chosen technique produced no direction are not stored).
struct Quadrature {
    samples: Vec<QSample>,
    draws: usize,
    /// Per technique [light, BSDF]: draws of that half, and how many produced a direction.
    half_draws: [usize; 2],
    half_hits: [usize; 2],
}

/// Draws the rule's quadrature at `sc` (not used for delta lights): each draw picks the light
/// or the BSDF technique with probability ½ and runs it as the estimator does
/// ([`light_technique`], [`bsdf_technique`]).
fn quadrature(scene: &TestScene, sc: &ShadingContext, draws: usize, seed: u64) -> Quadrature {
    let mut rng = Pcg32::for_sample(seed, 0xF0_2E16, 0);
    let mut samples = Vec::with_capacity(draws);
    let (mut half_draws, mut half_hits) = ([0usize; 2], [0usize; 2]);
    for _ in 0..draws {
        let t = if rng.next_f32() < 0.5 { 0 } else { 1 };
        let u0 = rng.next_f32();
        let u = rng.next_2d();
        let s = if t == 0 {
            light_technique(scene, sc, u0, u)
        } else {
            bsdf_technique(scene, sc, u0, u)
        };
        half_draws[t] += 1;
        half_hits[t] += s.is_some() as usize;
        samples.extend(s);
    }
    Quadrature {
        samples,
        draws,
        half_draws,
        half_hits,
    }
}

impl Quadrature {
    /// The self-normalised quadrature weights of technique `t` (`None`: the mixture itself):
    /// `W_j = S_t r_j / Σ r_j` with `r_j = p_t/m` at sample j and `S_t` the fraction of the
    /// technique's own draws that produced a direction, so that the weights sum exactly to
    /// the technique's probability of producing a direction. (Normalising by the noisy
    /// `Σ r_j / draws` instead would add a spurious ~1/√M variance to estimators that are
    /// nearly deterministic, e.g. light sampling of a tiny sphere.)
    fn weights(&self, t: Option<usize>) -> Vec<f64> {
        let ratio = |x: &QSample| match t {
            None => 1.0,
            Some(t) => [x.p_l, x.p_b][t].max(0.0) / (0.5 * (x.p_l + x.p_b)),
        };
        let s_t = self.success(t);
        let total: f64 = self.samples.iter().map(ratio).sum();
        if !(total > 0.0) {
            return vec![0.0; self.samples.len()];
        }
        self.samples
            .iter()
            .map(|x| s_t * ratio(x) / total)
            .collect()
    }

    /// The fraction of technique `t`'s own draws (`None`: of all draws) that produced a
    /// direction: exactly 1 for a technique that never fails.
    fn success(&self, t: Option<usize>) -> f64 {
        match t {
            None => self.samples.len() as f64 / self.draws as f64,
            Some(t) => self.half_hits[t] as f64 / self.half_draws[t].max(1) as f64,
        }
    }

    /// P(a BSDF sample reaches the light): `∫_{integrand > 0} p_B dω`.
    fn bsdf_hit_probability(&self) -> f64 {
        let w = self.weights(Some(1));
        self.samples
            .iter()
            .zip(&w)
            .filter(|(x, _)| x.g > 0.0)
            .map(|(_, w)| w)
            .sum()
    }

    /// Mean and central moments μ₂ … μ₆ of one estimate of strategy `s`. Each technique t of
    /// `s` contributes per sample `c_t = w_t g / p_t` (the one-sample balance heuristic: `g/m`
    /// for a sample of the mixture m itself), whose moments `∫ c_t^k p_t dω` are quadratures
    /// over the mixture samples with the weights of [`Quadrature::weights`] (bounded ratio
    /// p_t/m ≤ 2; the probability that the technique produces no direction enters as c = 0);
    /// the cumulants of the independent parts add, `κ_k(F) = Σ_t n_t^{1−k} κ_k(c_t)`.
    fn moments(&self, s: Strat) -> (f64, [f64; 7]) {
        let parts: Vec<(Option<usize>, f64)> = match s.counts() {
            Some(n) => (0..2)
                .filter(|&t| n[t] > 0.0)
                .map(|t| (Some(t), n[t]))
                .collect(),
            None => vec![(None, 1.0)],
        };
        let mut kappa = [0.0f64; 7];
        for (t, n_t) in parts {
            let contrib = |x: &QSample| -> f64 {
                if !(x.g > 0.0) {
                    return 0.0;
                }
                match t {
                    None => x.g / (0.5 * (x.p_l + x.p_b)),
                    Some(t) => {
                        let p_t = [x.p_l, x.p_b][t];
                        if !(p_t > 0.0) {
                            return 0.0;
                        }
                        let n = s.counts().unwrap();
                        let p = [x.p_l as f32, x.p_b as f32];
                        let w = s.weight(t, p, [n[0] as f32, n[1] as f32]) as f64;
                        w * x.g / p_t
                    }
                }
            };
            let w = self.weights(t);
            let c: Vec<f64> = self.samples.iter().map(contrib).collect();
            // 1 − S_t from the counts, not from Σ W (whose rounding residual ~1e-15 would
            // otherwise enter the higher moments as a spurious atom at c = 0).
            let failure = 1.0 - self.success(t);
            let mean: f64 = c.iter().zip(&w).map(|(c, w)| c * w).sum();
            let mut mu = [0.0f64; 7];
            for (c, w) in c.iter().zip(&w) {
                let d = c - mean;
                let mut p = d * d;
                for m in mu.iter_mut().skip(2) {
                    *m += p * w;
                    p *= d;
                }
            }
            for (k, m) in mu.iter_mut().enumerate().skip(2) {
                *m += failure * (-mean).powi(k as i32);
            }
            let k = cumulants_from_central_moments(mean, &mu);
            kappa[1] += k[1];
            for j in 2..7 {
                kappa[j] += n_t.powi(1 - j as i32) * k[j];
            }
        }
        (kappa[1], central_moments_from_cumulants(&kappa))
    }

    /// The skewness of one estimate of strategy `s` and of its squared deviation, for the
    /// rule: an N-sample mean has skewness `of_estimate/√N`, an N-sample variance about
    /// `of_squared_deviation/√N`.
    fn regime(&self, s: Strat) -> Skewness {
        let (mean, mu) = self.moments(s);
        // Below the f32 evaluation noise the estimator is deterministic.
        if !(mu[2] > (F32_ROUNDING * mean).powi(2)) {
            return Skewness::default();
        }
        Skewness::from_central_moments(&mu)
    }
}

// ---------------------------------------------------------------------------------------------
// One cell.

struct Cell {
    label: String,
    delta: bool,
    behind: bool,
    /// The closed-form reflected luminance, if any.
    exact: Option<f64>,
    stats: [Moments; 10],
    /// The rule's skewnesses per strategy (`None` for delta lights and the light behind).
    regimes: Option<[Skewness; 10]>,
    /// N · P(a BSDF sample reaches the light): the expected BSDF hits.
    bsdf_hits: f64,
    /// Validity violations: (strategy, count, first example).
    invalid: Vec<String>,
}

impl Cell {
    /// `Ok` if the mean of strategy `s` is in a CLT regime; otherwise the reason.
    fn mean_regime(&self, s: Strat) -> Result<(), String> {
        if self.delta && s.is_bsdf_only() {
            return Err("cannot see the delta light (checked exactly 0 instead)".into());
        }
        let Some(r) = &self.regimes else {
            return Ok(());
        };
        let g = r[s.index()].of_mean(N);
        if g <= MAX_SKEW {
            Ok(())
        } else {
            Err(format!(
                "skewness of the mean {g:.3} > {MAX_SKEW} (expected BSDF hits {:.3})",
                self.bsdf_hits
            ))
        }
    }

    /// `Ok` if the sample variance of strategy `s` is in a CLT regime.
    fn var_regime(&self, s: Strat) -> Result<(), String> {
        if self.delta && s.is_bsdf_only() {
            return Err("not an estimator of mu (delta light)".into());
        }
        let Some(r) = &self.regimes else {
            return Ok(());
        };
        let g = r[s.index()].of_variance(N);
        if g <= MAX_SKEW {
            Ok(())
        } else {
            Err(format!(
                "{}: skewness of the variance {g:.3} > {MAX_SKEW}",
                s.label()
            ))
        }
    }
}

fn check_estimate(e: &DirectEstimate, delta: bool, behind: bool, s: Strat) -> Option<String> {
    let parts = [
        ("radiance", e.radiance),
        ("weighted[L]", e.weighted.light),
        ("weighted[B]", e.weighted.bsdf),
        ("unweighted[L]", e.unweighted.light),
        ("unweighted[B]", e.unweighted.bsdf),
    ];
    for (name, v) in parts {
        if !v.is_finite() || v.min_element() < 0.0 {
            return Some(format!("{name} = {v:?}"));
        }
        if behind && v != Vec3::ZERO {
            return Some(format!("light behind the plane, yet {name} = {v:?}"));
        }
    }
    if delta {
        if e.weighted.bsdf != Vec3::ZERO || e.unweighted.bsdf != Vec3::ZERO {
            return Some(format!(
                "delta light: the BSDF technique contributed {:?} / {:?}",
                e.weighted.bsdf, e.unweighted.bsdf
            ));
        }
        if s.is_bsdf_only() && e.radiance != Vec3::ZERO {
            return Some(format!("delta light: BSDF only gave {:?}", e.radiance));
        }
    }
    None
}

fn run_cell(ci: usize, light: LightCase, bsdf: &BsdfCase, view: (&str, f32)) -> Cell {
    let scene = light.scene(bsdf.bsdf);
    let sc = shading_at_origin(&scene, view_dir(view.1));
    let delta = light.is_delta();
    let behind = light == LightCase::Behind;
    let mut stats = [Moments::default(); 10];
    let mut invalid = Vec::new();
    for (k, s) in STRATS.iter().enumerate() {
        let mut rng = Pcg32::for_sample(SEED, ci as u64, k as u64);
        let (mut bad, mut first) = (0usize, None);
        for _ in 0..N {
            let e = s.estimate(&scene, &sc, &mut rng);
            if let Some(msg) = check_estimate(&e, delta, behind, *s) {
                bad += 1;
                first.get_or_insert(msg);
            }
            stats[k].add(lum(e.radiance));
        }
        if let Some(msg) = first {
            invalid.push(format!("{}: {bad} bad estimates, e.g. {msg}", s.label()));
        }
    }
    let (regimes, bsdf_hits) = if delta || behind {
        (None, 0.0)
    } else {
        let q = quadrature(
            &scene,
            &sc,
            M_RULE,
            SEED ^ (ci as u64 + 1).wrapping_mul(0x9E37),
        );
        (
            Some(STRATS.map(|s| q.regime(s))),
            N as f64 * q.bsdf_hit_probability(),
        )
    };
    let exact = bsdf
        .lambert_rho
        .and_then(|rho| light.irradiance().map(|e| rho / PI * e));
    Cell {
        label: format!("{:<12} {:<14} {:<7}", light.name(), bsdf.name, view.0),
        delta,
        behind,
        exact,
        stats,
        regimes,
        bsdf_hits,
        invalid,
    }
}

fn run_matrix() -> Vec<Cell> {
    let bs = bsdfs();
    let mut jobs = Vec::new();
    for light in LIGHTS {
        for b in &bs {
            for view in VIEWS {
                jobs.push((light, *b, view));
            }
        }
    }
    // Two worker threads (the CI machine has two cores); results kept in job order.
    let threads = 2;
    let mut cells: Vec<Option<Cell>> = (0..jobs.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let jobs = &jobs;
                scope.spawn(move || {
                    (t..jobs.len())
                        .step_by(threads)
                        .map(|ci| {
                            let (l, b, v) = jobs[ci];
                            (ci, run_cell(ci, l, &b, v))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (ci, c) in h.join().unwrap() {
                cells[ci] = Some(c);
            }
        }
    });
    cells.into_iter().map(Option::unwrap).collect()
}

// ---------------------------------------------------------------------------------------------
// The tests on the cells.

/// A z-test on the means: `z` compared with the family's threshold.
struct MeanTest {
    cell: usize,
    what: String,
    z: f64,
}

/// The mean comparisons of every cell: each strategy in a CLT regime against the best-converged
/// one and against the closed form. Returns (tests, skipped comparisons with their reasons,
/// per-cell reference strategy).
fn mean_tests(cells: &[Cell]) -> (Vec<MeanTest>, Vec<String>, Vec<Option<Strat>>) {
    let mut tests = Vec::new();
    let mut skipped = Vec::new();
    let mut refs = Vec::new();
    for (ci, c) in cells.iter().enumerate() {
        if c.behind {
            refs.push(None); // every estimate is checked to be exactly 0 instead
            continue;
        }
        let mut eligible = Vec::new();
        for s in STRATS {
            match c.mean_regime(s) {
                Ok(()) => eligible.push(s),
                Err(why) => skipped.push(format!("{} | {:<14} | {why}", c.label, s.label())),
            }
        }
        let best = *eligible
            .iter()
            .min_by(|a, b| c.stats[a.index()].se().total_cmp(&c.stats[b.index()].se()))
            .expect("balance is always eligible");
        refs.push(Some(best));
        let r = &c.stats[best.index()];
        for &s in &eligible {
            let st = &c.stats[s.index()];
            if s != best {
                let d = st.mean() - r.mean();
                let se = (st.se().powi(2) + r.se().powi(2)).sqrt();
                let tol = F32_ROUNDING * st.mean().abs().max(r.mean().abs());
                tests.push(MeanTest {
                    cell: ci,
                    what: format!("{} vs {} (best)", s.label(), best.label()),
                    z: z_two_sided(d, se, tol),
                });
            }
            if let Some(exact) = c.exact {
                tests.push(MeanTest {
                    cell: ci,
                    what: format!("{} vs closed form {exact:.6}", s.label()),
                    z: z_two_sided(st.mean() - exact, st.se(), F32_ROUNDING * exact),
                });
            }
        }
    }
    (tests, skipped, refs)
}

/// A variance test: `z` ≥ −threshold (one-sided) or |z| ≤ threshold (two-sided).
struct VarTest {
    cell: usize,
    what: String,
    z: f64,
    two_sided: bool,
    /// (bound − V_bal) / bound, and (bound − V_bal) / μ², for the report.
    relative_slack: f64,
    slack_mu2: f64,
    /// The naive per-unit-cost form's z, for the report (not asserted).
    naive_z: f64,
}

/// Veach's theorem 9.2 in its per-unit-cost form, and the bookkeeping it rests on.
///
/// Theorem 9.2: for the multi-sample estimator with counts n = (n_L, n_B) and *any* weights
/// satisfying (9.3), `V[F_bal] ≤ V[F_w] + (1/min nᵢ − 1/Σ nᵢ) μ²`. With n = (1, 1) the
/// estimator with weights (1, 0) is unbiased whenever light sampling alone is, and it is light
/// sampling with one sample (the BSDF sample is drawn and ignored): V[F_w] = V[F_L(1)]. The
/// per-unit-cost competitor with the same two samples is F_L(2), light sampling with n_L = 2,
/// and V[F_L(2)] = V[F_L(1)]/2 (mean of two i.i.d. samples). So the exact statement, with the
/// same total of 2 samples on each side, is
///
/// `V[F_bal(1,1)] ≤ 2 V[F_i(2)] + μ²/2`, for i = L and i = B (each where unbiased),
///
/// **not** `V[F_bal(1,1)] ≤ V[F_i(2)] + μ²/2`, which is false in general: if p_B vanishes on
/// the support of f, the BSDF sample of F_bal contributes exactly 0 and F_bal = F_L(1), so
/// V[F_bal] = 2 V[F_L(2)], which exceeds V[F_L(2)] + μ²/2 as soon as V[F_L(1)] > μ². (The naive
/// form's z is printed for information, not asserted.) BSDF sampling is not unbiased for a
/// delta light and is left out there.
///
/// The statistic: `D = 2 V̂ᵢ + μ̂²/2 − V̂_bal`, with standard error
/// `√(4 SE(V̂ᵢ)² + (μ̂ SE(μ̂))² + SE(V̂_bal)²)` (independent streams; SE of a sample variance from
/// the fourth central moment), one-sided at the Šidák-corrected level. μ̂ is the closed form
/// where one exists, else the mean of the best-converged strategy other than balance, light ×2
/// and BSDF ×2 (independent of the three variances). A cell is tested only where the sample
/// variance of balance is in the CLT regime, and only against techniques whose ×2 sample
/// variance is (leaving a technique out only weakens the test, never invalidates it). The
/// relative slack `D/bound` and `D/μ²` are reported too: `D/μ² → ½` where balance is no
/// better than the better technique with the same samples (F_bal ≈ F_i(1)), so that only the
/// theorem's additive term separates it from the bound.
///
/// The bookkeeping: `V̂[F_i(2)] = V̂[F_i(1)]/2`, two-sided, where technique i is in the
/// variance-CLT regime with one sample.
fn bound_tests(cells: &[Cell], refs: &[Option<Strat>]) -> (Vec<VarTest>, Vec<String>) {
    let mut tests = Vec::new();
    let mut skipped = Vec::new();
    for (ci, c) in cells.iter().enumerate() {
        if c.behind {
            continue;
        }
        let (mu, se_mu) = match c.exact {
            Some(e) => (e, 0.0),
            None => {
                let s = STRATS
                    .iter()
                    .filter(|s| !matches!(s, Strat::Balance | Strat::Light2 | Strat::Bsdf2))
                    .filter(|s| c.mean_regime(**s).is_ok())
                    .min_by(|a, b| c.stats[a.index()].se().total_cmp(&c.stats[b.index()].se()))
                    .unwrap_or_else(|| refs[ci].as_ref().unwrap());
                (c.stats[s.index()].mean(), c.stats[s.index()].se())
            }
        };
        let bal = &c.stats[Strat::Balance.index()];
        let bal_regime = c.var_regime(Strat::Balance);
        for (one, two) in [(Strat::Light1, Strat::Light2), (Strat::Bsdf1, Strat::Bsdf2)] {
            if let Err(why) = bal_regime.clone().and(c.var_regime(two)) {
                skipped.push(format!(
                    "{} | bound with {:<9} | {why}",
                    c.label,
                    two.label()
                ));
                continue;
            }
            let v2 = &c.stats[two.index()];
            let bound = 2.0 * v2.var() + 0.5 * mu * mu;
            let slack = bound - bal.var();
            let se =
                (4.0 * v2.se_var().powi(2) + (mu * se_mu).powi(2) + bal.se_var().powi(2)).sqrt();
            let naive = v2.var() + 0.5 * mu * mu - bal.var();
            let se_naive =
                (v2.se_var().powi(2) + (mu * se_mu).powi(2) + bal.se_var().powi(2)).sqrt();
            let tol = F32_ROUNDING * bound;
            tests.push(VarTest {
                cell: ci,
                what: format!("V_bal <= 2 V[{}] + mu^2/2", two.label()),
                z: z_one_sided(slack, se, tol),
                two_sided: false,
                relative_slack: if bound > 0.0 { slack / bound } else { 0.0 },
                slack_mu2: slack / (mu * mu),
                naive_z: z_one_sided(naive, se_naive, tol),
            });
            if let Err(why) = c.var_regime(one) {
                skipped.push(format!(
                    "{} | V[x2] = V[x1]/2 {:<9} | {why}",
                    c.label,
                    one.label()
                ));
                continue;
            }
            let v1 = &c.stats[one.index()];
            let d = v1.var() / 2.0 - v2.var();
            let se = (v1.se_var().powi(2) / 4.0 + v2.se_var().powi(2)).sqrt();
            let tol = F32_ROUNDING * v1.var() + (F32_ROUNDING * mu).powi(2);
            tests.push(VarTest {
                cell: ci,
                what: format!("V[{}] = V[{}]/2", two.label(), one.label()),
                z: z_two_sided(d, se, tol),
                two_sided: true,
                relative_slack: f64::NAN,
                slack_mu2: f64::NAN,
                naive_z: f64::NAN,
            });
        }
    }
    (tests, skipped)
}

fn fmt_z(z: f64) -> String {
    if z.is_infinite() {
        if z > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{z:.2}")
    }
}

#[test]
fn failure_regime_matrix() {
    let start = Instant::now();
    let cells = run_matrix();
    let sim_time = start.elapsed();
    let mut out = String::new();
    let mut failures = Vec::new();

    // 1. Validity (finite, ≥ 0, exact zeros).
    for c in &cells {
        for msg in &c.invalid {
            failures.push(format!("{} | {msg}", c.label));
        }
    }

    // 2. Means.
    let (tests, skipped, refs) = mean_tests(&cells);
    let z_mean = z_threshold(ALPHA, tests.len());
    // 3. Variances.
    let (vtests, vskipped) = bound_tests(&cells, &refs);
    let z1 = z_threshold_one_sided(ALPHA, vtests.len());
    let z2 = z_threshold(ALPHA, vtests.len());

    writeln!(
        out,
        "failure-regime matrix: {} cells, N = {N} estimates per strategy, rule quadrature M = {M_RULE}",
        cells.len()
    )
    .unwrap();
    writeln!(
        out,
        "mean family: {} two-sided z-tests, Šidák threshold {z_mean:.3} at {ALPHA}; \
         variance family: {} tests, one-sided {z1:.3} / two-sided {z2:.3}",
        tests.len(),
        vtests.len()
    )
    .unwrap();
    writeln!(
        out,
        "\n{:<36} {:>12} {:>10} {:>10} {:>6} {:>4} {:>9} {:>8} {:>8} {:>8} {:>9} {:>9} {:>9} {:>8} {:>8}",
        "cell (light, bsdf, view)",
        "mu (best)",
        "se",
        "exact",
        "max|z|",
        "skip",
        "BSDF hits",
        "skew L1",
        "skew B1",
        "skew bal",
        "Vbal/mu2",
        "VL1/mu2",
        "VB1/mu2",
        "bound z",
        "naive z"
    )
    .unwrap();
    for (ci, c) in cells.iter().enumerate() {
        let (mu, se) = match refs[ci] {
            Some(r) => (c.stats[r.index()].mean(), c.stats[r.index()].se()),
            None => (c.stats[Strat::Balance.index()].mean(), 0.0),
        };
        let zmax = tests
            .iter()
            .filter(|t| t.cell == ci)
            .map(|t| t.z)
            .fold(0.0f64, f64::max);
        let nskip = skipped.iter().filter(|s| s.starts_with(&c.label)).count();
        let skew = |s: Strat| {
            c.regimes
                .map_or("-".into(), |r| format!("{:.3}", r[s.index()].of_mean(N)))
        };
        let mu2 = if mu > 0.0 { mu * mu } else { f64::NAN };
        let v = |s: Strat| c.stats[s.index()].var() / mu2;
        let min_z = |f: fn(&VarTest) -> f64| {
            vtests
                .iter()
                .filter(|t| t.cell == ci && !t.two_sided)
                .map(f)
                .reduce(f64::min)
                .map_or("-".to_string(), fmt_z)
        };
        let (bz, nz) = (min_z(|t| t.z), min_z(|t| t.naive_z));
        writeln!(
            out,
            "{:<36} {:>12.6} {:>10.3e} {:>10} {:>6.2} {:>4} {:>9.3e} {:>8} {:>8} {:>8} {:>9.3e} {:>9.3e} {:>9.3e} {:>8} {:>8}",
            c.label,
            mu,
            se,
            c.exact.map_or("-".into(), |x| format!("{x:.6}")),
            zmax,
            nskip,
            c.bsdf_hits,
            skew(Strat::Light1),
            skew(Strat::Bsdf1),
            skew(Strat::Balance),
            v(Strat::Balance),
            v(Strat::Light1),
            v(Strat::Bsdf1),
            bz,
            nz,
        )
        .unwrap();
    }

    writeln!(
        out,
        "\nskipped mean comparisons (rule: skewness of the N-sample mean, from the quadrature, \
         <= {MAX_SKEW}): {}",
        skipped.len()
    )
    .unwrap();
    for s in &skipped {
        writeln!(out, "  {s}").unwrap();
    }
    writeln!(
        out,
        "\nskipped variance tests (rule: skewness of the N-sample variance <= {MAX_SKEW}): {}",
        vskipped.len()
    )
    .unwrap();
    for s in &vskipped {
        writeln!(out, "  {s}").unwrap();
    }

    // Tightest bound cells.
    let mut bounds: Vec<&VarTest> = vtests.iter().filter(|t| !t.two_sided).collect();
    bounds.sort_by(|a, b| a.z.total_cmp(&b.z));
    writeln!(
        out,
        "\nVeach 9.2 (V_bal(1,1) <= 2 V_i(2) + mu^2/2): the 10 tightest of {} (slack in s.e.; \
         relative slack = (bound − V_bal)/bound)",
        bounds.len()
    )
    .unwrap();
    let line = |t: &VarTest| {
        format!(
            "  {} | {:<32} | slack {:>8} s.e. = {:.4} mu^2 | relative {:.4} | naive form z {}",
            cells[t.cell].label,
            t.what,
            fmt_z(t.z),
            t.slack_mu2,
            t.relative_slack,
            fmt_z(t.naive_z)
        )
    };
    for t in bounds.iter().take(10) {
        writeln!(out, "{}", line(t)).unwrap();
    }
    let mut by_relative = bounds.clone();
    by_relative.sort_by(|a, b| a.relative_slack.total_cmp(&b.relative_slack));
    writeln!(out, "the 10 tightest by relative slack:").unwrap();
    for t in by_relative.iter().take(10) {
        writeln!(out, "{}", line(t)).unwrap();
    }
    let naive_violations: Vec<&&VarTest> = bounds.iter().filter(|t| t.naive_z < -z1).collect();
    writeln!(
        out,
        "naive per-unit-cost form V_bal <= V_i(2) + mu^2/2 significantly violated in {} of {} (not asserted)",
        naive_violations.len(),
        bounds.len()
    )
    .unwrap();
    for t in &naive_violations {
        writeln!(
            out,
            "  {} | {} | naive z {}",
            cells[t.cell].label,
            t.what,
            fmt_z(t.naive_z)
        )
        .unwrap();
    }
    let mut book: Vec<&VarTest> = vtests.iter().filter(|t| t.two_sided).collect();
    book.sort_by(|a, b| b.z.total_cmp(&a.z));
    if let Some(t) = book.first() {
        writeln!(
            out,
            "bookkeeping V[x2] = V[x1]/2: {} tests, largest |z| {} ({} | {})",
            book.len(),
            fmt_z(t.z),
            cells[t.cell].label,
            t.what
        )
        .unwrap();
    }

    if let Some(t) = tests.iter().max_by(|a, b| a.z.total_cmp(&b.z)) {
        writeln!(
            out,
            "largest mean deviation: {} s.e. ({} | {}) of threshold {z_mean:.3}",
            fmt_z(t.z),
            cells[t.cell].label,
            t.what
        )
        .unwrap();
    }
    for t in &tests {
        if t.z > z_mean {
            let c = &cells[t.cell];
            failures.push(format!(
                "{} | mean {} | z = {}",
                c.label,
                t.what,
                fmt_z(t.z)
            ));
        }
    }
    for t in &vtests {
        let fail = if t.two_sided { t.z > z2 } else { t.z < -z1 };
        if fail {
            failures.push(format!(
                "{} | {} | z = {}",
                cells[t.cell].label,
                t.what,
                fmt_z(t.z)
            ));
        }
    }
    writeln!(out, "\nfailures: {}", failures.len()).unwrap();
    for f in &failures {
        writeln!(out, "  {f}").unwrap();
    }
    writeln!(
        out,
        "simulation {:.1} s, total {:.1} s",
        sim_time.as_secs_f64(),
        start.elapsed().as_secs_f64()
    )
    .unwrap();
    println!("{out}");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------------
// The arithmetic mean.

/// The fewest and the most estimates per strategy in the arithmetic-mean test.
const MEAN_TEST_MIN_N: usize = 16_384;
const MEAN_TEST_MAX_N: usize = 1 << 21;
/// "Much larger than the balance heuristic's variance": at least this factor.
const MEAN_VS_BALANCE: f64 = 10.0;

/// The lecture's claim: the arithmetic mean of the two techniques ("a very bad combination")
/// keeps the variance of the worse one. With one light and one BSDF sample and weights ½,
/// `F_mean = ½ F_L(1) + ½ F_B(1)` with independent halves, so `V[F_mean] = (V_L + V_B)/4`
/// exactly, hence `V[F_mean] ≥ max(V_L, V_B)/4`: a quarter of the worse technique's variance
/// however good the other one is, while the balance heuristic stays near the better one.
/// Cells: glossy Ward α = 0.01 and 0.001 under the large r = 1 light (light sampling is bad),
/// Lambert under the r = 0.03 and r = 10⁻³ lights (BSDF sampling is bad), normal view.
///
/// Per cell and strategy (light ×1, BSDF ×1, mean, balance), N is chosen by the CLT rule of
/// the matrix: the smallest N (≥ 16384, rounded up to a multiple of 1024) at which the
/// strategy's sample variance has skewness ≤ 0.1 by the quadrature; a cell where one needs
/// more than 2²¹ is skipped (and printed). Tests, with standard errors of the sample variances from their fourth moments
/// and Šidák over all of them at 0.01:
/// (a) `V_mean = (V_L + V_B)/4` (two-sided), (b) `V_mean ≥ max(V_L, V_B)/4` (one-sided),
/// (c) `V_mean ≥ 10 V_bal` (one-sided), (d) the technique the lecture calls bad has the larger
/// variance (one-sided).
#[test]
fn arithmetic_mean_inherits_the_worse_variance() {
    let start = Instant::now();
    let bs = bsdfs();
    let find = |name: &str| *bs.iter().find(|b| b.name == name).unwrap();
    let cases = [
        (LightCase::Sphere(1.0), find("ward 0.01"), "light"),
        (LightCase::Sphere(1.0), find("ward 0.001"), "light"),
        (LightCase::Sphere(0.03), find("lambert"), "bsdf"),
        (LightCase::Sphere(1e-3), find("lambert"), "bsdf"),
    ];
    const USED: [Strat; 4] = [Strat::Light1, Strat::Bsdf1, Strat::Mean, Strat::Balance];
    let mut out = String::new();
    let mut skipped = Vec::new();
    // (cell label, claim, z, two-sided)
    let mut tests: Vec<(String, String, f64, bool)> = Vec::new();
    let mut ran = [0usize; 2];
    writeln!(
        out,
        "arithmetic mean vs the worse technique (normal view; variances per estimate, in mu^2)"
    )
    .unwrap();
    for (k, (light, bsdf, bad)) in cases.iter().enumerate() {
        let scene = light.scene(bsdf.bsdf);
        let sc = shading_at_origin(&scene, view_dir(1.0));
        let label = format!("{:<12} {:<10}", light.name(), bsdf.name);
        let q = quadrature(&scene, &sc, M_RULE, SEED ^ 0xA417 ^ k as u64);
        // Each strategy's own N: the smallest (≥ 16384, a multiple of 1024) at which its sample
        // variance is in the CLT regime.
        let needed: Vec<f64> = USED
            .iter()
            .map(|s| {
                q.regime(*s)
                    .samples_for_variance()
                    .max(MEAN_TEST_MIN_N as f64)
            })
            .collect();
        if let Some((s, n)) = USED
            .iter()
            .zip(&needed)
            .find(|(_, n)| **n > MEAN_TEST_MAX_N as f64)
        {
            skipped.push(format!(
                "{label}: the sample variance of {} needs N = {n:.3e} > {MEAN_TEST_MAX_N} for \
                 skewness <= {MAX_SKEW} (expected BSDF hits per estimate {:.3e})",
                s.label(),
                q.bsdf_hit_probability()
            ));
            continue;
        }
        let counts: Vec<usize> = needed
            .iter()
            .map(|n| (n / 1024.0).ceil() as usize * 1024)
            .collect();
        let stats: Vec<Moments> = USED
            .iter()
            .zip(&counts)
            .enumerate()
            .map(|(i, (s, &n))| {
                let mut rng = Pcg32::for_sample(SEED ^ 0xA417, k as u64, i as u64);
                let mut m = Moments::default();
                for _ in 0..n {
                    let e = s.estimate(&scene, &sc, &mut rng);
                    assert!(check_estimate(&e, false, false, *s).is_none(), "{e:?}");
                    m.add(lum(e.radiance));
                }
                m
            })
            .collect();
        let [l, b, mean, bal] = [&stats[0], &stats[1], &stats[2], &stats[3]];
        let mu = bal.mean();
        let mu2 = mu * mu;
        let (worse, better) = if *bad == "light" { (l, b) } else { (b, l) };
        ran[(*bad == "bsdf") as usize] += 1;
        writeln!(
            out,
            "  {label} N (L, B, mean, bal) = {counts:?}:\n    V_L = {:.4e} ± {:.1e}, V_B = {:.4e} ± \
             {:.1e}, V_mean = {:.4e} ± {:.1e}, (V_L + V_B)/4 = {:.4e}, V_bal = {:.4e} ± {:.1e}, \
             V_mean/V_bal = {:.1}",
            l.var() / mu2,
            l.se_var() / mu2,
            b.var() / mu2,
            b.se_var() / mu2,
            mean.var() / mu2,
            mean.se_var() / mu2,
            (l.var() + b.var()) / 4.0 / mu2,
            bal.var() / mu2,
            bal.se_var() / mu2,
            mean.var() / bal.var()
        )
        .unwrap();
        let tol = (F32_ROUNDING * mu).powi(2);
        let quarter = (l.se_var().powi(2) + b.se_var().powi(2)) / 16.0;
        tests.push((
            label.clone(),
            "V_mean = (V_L + V_B)/4".into(),
            z_two_sided(
                mean.var() - (l.var() + b.var()) / 4.0,
                (mean.se_var().powi(2) + quarter).sqrt(),
                tol,
            ),
            true,
        ));
        tests.push((
            label.clone(),
            format!("V_mean >= V_{bad}/4"),
            z_one_sided(
                mean.var() - worse.var() / 4.0,
                (mean.se_var().powi(2) + worse.se_var().powi(2) / 16.0).sqrt(),
                tol,
            ),
            false,
        ));
        tests.push((
            label.clone(),
            format!("V_mean >= {MEAN_VS_BALANCE} V_bal"),
            z_one_sided(
                mean.var() - MEAN_VS_BALANCE * bal.var(),
                (mean.se_var().powi(2) + (MEAN_VS_BALANCE * bal.se_var()).powi(2)).sqrt(),
                tol,
            ),
            false,
        ));
        tests.push((
            label.clone(),
            format!("{bad} sampling is the worse technique"),
            z_one_sided(
                worse.var() - better.var(),
                (worse.se_var().powi(2) + better.se_var().powi(2)).sqrt(),
                tol,
            ),
            false,
        ));
    }
    let z1 = z_threshold_one_sided(ALPHA, tests.len());
    let z2 = z_threshold(ALPHA, tests.len());
    writeln!(
        out,
        "  {} tests, thresholds: two-sided {z2:.3}, one-sided {z1:.3}",
        tests.len()
    )
    .unwrap();
    let mut failures = Vec::new();
    for (label, what, z, two_sided) in &tests {
        let ok = if *two_sided { *z <= z2 } else { *z >= -z1 };
        writeln!(
            out,
            "  {label} | {what:<36} | z = {} {}",
            fmt_z(*z),
            if ok { "ok" } else { "FAILED" }
        )
        .unwrap();
        if !ok {
            failures.push(format!("{label} | {what} | z = {}", fmt_z(*z)));
        }
    }
    for s in &skipped {
        writeln!(out, "  skipped: {s}").unwrap();
    }
    writeln!(out, "  {:.1} s", start.elapsed().as_secs_f64()).unwrap();
    println!("{out}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        ran[0] >= 1 && ran[1] >= 1,
        "the claim must be shown for a bad light technique and a bad BSDF technique: {skipped:?}"
    );
}
