//! Shared fixtures of the statistical tests: the BSDF cases, the outgoing directions, and the
//! χ² grids fitted to each lobe.
#![allow(dead_code)]

use glam::Vec3;
use veach_bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};
use veach_sampling::Pcg32;
use veach_sampling::chi2::SphericalGrid;

/// Samples per χ² case.
pub const CHI2_SAMPLES: usize = 1_000_000;

/// Family-wise significance of all χ² cases together (Šidák-corrected per case).
pub const FAMILY_SIGNIFICANCE: f64 = 0.01;

/// The unit direction with cos θ = `cos_theta` and azimuth `phi`.
pub fn direction(cos_theta: f32, phi: f32) -> Vec3 {
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// The outgoing directions of the χ² cases: cos θo ∈ {≈1 (slightly off-normal), 0.5, 0.05
/// (grazing)}, at an azimuth that is not aligned with the anisotropy axes.
pub fn outgoing() -> Vec<(&'static str, Vec3)> {
    vec![
        ("cos=0.9999", direction(0.9999, 0.7)),
        ("cos=0.5", direction(0.5, 0.7)),
        ("cos=0.05", direction(0.05, 0.7)),
    ]
}

/// The mirror direction of `wo` about the normal: the centre of a specular lobe.
pub fn mirror(wo: Vec3) -> Vec3 {
    Vec3::new(-wo.x, -wo.y, wo.z)
}

/// The shape of a BSDF's lobe, for choosing the χ² grid.
#[derive(Clone, Copy, Debug)]
pub enum Lobe {
    /// No sharp lobe: the whole-sphere grid.
    Broad,
    /// A Ward lobe of (largest) roughness α: Gaussian in tan θh, so beyond tan θh = 4α
    /// (ωi about 8α from the mirror direction) lies a mass of e⁻¹⁶.
    Ward(f32),
    /// An anisotropic Ward lobe (αx, αy), narrow in one direction and wide in the other.
    WardAniso(f32, f32),
    /// A GGX lobe of roughness α: heavy tails (the mass beyond tan θh = t is 1/(1 + t²/α²)),
    /// so the cap is wider (16α) and the outer cell holds ≈ 1.5 % of the lobe.
    Ggx(f32),
}

/// One χ² / integration case.
pub struct Case {
    /// Printed name.
    pub name: String,
    /// Family ("lambert", "ward-rough", "ward-0.05", "ward-0.01", "ggx-smooth", "ggx-rough"),
    /// to split the cases over test functions (which the harness runs in parallel).
    pub family: &'static str,
    /// The BSDF under test.
    pub bsdf: Bsdf,
    /// The outgoing direction.
    pub wo: Vec3,
    /// The binning.
    pub grid: SphericalGrid,
}

/// The χ² grid for a lobe: the whole sphere at 32 × 64 cells for broad lobes; for sharp lobes
/// a cap about the mirror direction spanning the lobe with 20 × 40 cells (so the lobe covers
/// many cells), everything else one outer cell.
pub fn chi2_grid(lobe: Lobe, wo: Vec3) -> SphericalGrid {
    match lobe {
        Lobe::Broad => SphericalGrid::sphere(32),
        Lobe::Ward(a) if 8.0 * a <= 1.0 => SphericalGrid::cap(mirror(wo), 8.0 * a as f64, 20, 40),
        Lobe::Ggx(a) if 16.0 * a <= 1.0 => SphericalGrid::cap(mirror(wo), 16.0 * a as f64, 20, 40),
        // A wide Ward lobe, or an anisotropic one (wide in one direction, narrow in the other):
        // a large, finely binned cap.
        Lobe::Ward(_) | Lobe::WardAniso(..) => SphericalGrid::cap(mirror(wo), 1.2, 40, 80),
        Lobe::Ggx(_) => SphericalGrid::sphere(32),
    }
}

/// The grid of the normalisation quadrature: the same caps with fewer cells (the cells are
/// only the pre-split of the adaptive quadrature, which refines within them), fine enough that
/// a quarter cell (the quadrature's first split) is not wider than the lobe's narrow direction.
pub fn integration_grid(lobe: Lobe, wo: Vec3) -> SphericalGrid {
    match lobe {
        Lobe::Broad => SphericalGrid::sphere(8),
        Lobe::Ward(a) if 8.0 * a <= 1.0 => SphericalGrid::cap(mirror(wo), 8.0 * a as f64, 8, 16),
        Lobe::Ggx(a) if 16.0 * a <= 1.0 => SphericalGrid::cap(mirror(wo), 16.0 * a as f64, 8, 16),
        Lobe::Ward(_) => SphericalGrid::cap(mirror(wo), 1.2, 8, 16),
        Lobe::WardAniso(ax, ay) => {
            let res = ((1.2 / (4.0 * 2.0 * ax.min(ay))).ceil() as usize).clamp(8, 40);
            SphericalGrid::cap(mirror(wo), 1.2, res, 2 * res)
        }
        Lobe::Ggx(_) => SphericalGrid::sphere(8),
    }
}

fn is_cap(grid: &SphericalGrid) -> bool {
    grid.theta_max < std::f64::consts::PI
}

type GridFn = fn(Lobe, Vec3) -> SphericalGrid;

fn push(
    cases: &mut Vec<Case>,
    grid_fn: GridFn,
    family: &'static str,
    label: &str,
    bsdf: Bsdf,
    lobe: Lobe,
    also_sphere: bool,
) {
    for (wname, wo) in outgoing() {
        let grid = grid_fn(lobe, wo);
        let gname = if is_cap(&grid) { "cap" } else { "sphere" };
        cases.push(Case {
            name: format!("{label} {wname} [{gname}]"),
            family,
            bsdf,
            wo,
            grid,
        });
        if also_sphere && is_cap(&grid) {
            cases.push(Case {
                name: format!("{label} {wname} [sphere]"),
                family,
                bsdf,
                wo,
                grid: grid_fn(Lobe::Broad, wo),
            });
        }
    }
}

/// The BSDFs of the χ² cases, with their lobes and whether they mix a sharp lobe with a
/// diffuse one: Lambert; Ward α ∈ {0.2, 0.05, 0.01} with ρd > 0 and ρd = 0; anisotropic Ward
/// (0.05, 0.2); GGX roughness ∈ {0.1, 0.5, 1} × metallic ∈ {0, 1}.
fn chi2_bsdfs() -> Vec<(&'static str, String, Bsdf, Lobe, bool)> {
    let mut v: Vec<(&'static str, String, Bsdf, Lobe, bool)> = Vec::new();
    v.push((
        "lambert",
        "lambert rho=0.8".into(),
        Lambert::new(Vec3::splat(0.8)).into(),
        Lobe::Broad,
        false,
    ));
    for alpha in [0.2f32, 0.05, 0.01] {
        for rho_d in [0.3f32, 0.0] {
            let family = if alpha > 0.1 {
                "ward-rough"
            } else if alpha > 0.02 {
                "ward-0.05"
            } else {
                "ward-0.01"
            };
            let w = Ward::isotropic(Vec3::splat(rho_d), Vec3::new(0.6, 0.5, 0.4), alpha);
            v.push((
                family,
                format!("ward alpha={alpha} rho_d={rho_d}"),
                w.into(),
                Lobe::Ward(alpha),
                rho_d > 0.0,
            ));
        }
    }
    let w = Ward::new(Vec3::splat(0.3), Vec3::splat(0.6), 0.05, 0.2);
    v.push((
        "ward-rough",
        "ward alpha=(0.05,0.2) rho_d=0.3".into(),
        w.into(),
        Lobe::Ward(0.2),
        false,
    ));
    for roughness in [0.1f32, 0.5, 1.0] {
        for metallic in [0.0f32, 1.0] {
            let g = GgxMetalRough::new(Vec3::new(0.9, 0.6, 0.3), metallic, roughness);
            let family = if roughness < 0.5 {
                "ggx-smooth"
            } else {
                "ggx-rough"
            };
            let label = format!("ggx roughness={roughness} metallic={metallic}");
            v.push((
                family,
                label,
                g.into(),
                Lobe::Ggx(roughness * roughness),
                metallic < 1.0,
            ));
        }
    }
    v
}

/// All χ² cases: [`chi2_bsdfs`] at each of the three outgoing directions. Mixtures of a sharp
/// lobe with a diffuse one are binned on the cap *and* on the whole sphere (the cap's outer
/// cell alone would not test the diffuse lobe's shape).
pub fn chi2_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for (family, label, bsdf, lobe, mixed) in chi2_bsdfs() {
        push(&mut cases, chi2_grid, family, &label, bsdf, lobe, mixed);
    }
    cases
}

/// The cases of the normalisation tests: every BSDF × outgoing direction of the χ² cases, on
/// [`integration_grid`], plus lobes sharper than the χ² cases cover: Ward α = 0.001, the
/// anisotropic Ward (0.001, 0.3), and GGX roughness 0.03 (α = 9·10⁻⁴), metal and dielectric.
pub fn integration_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for (family, label, bsdf, lobe, _) in chi2_bsdfs() {
        push(
            &mut cases,
            integration_grid,
            family,
            &label,
            bsdf,
            lobe,
            false,
        );
    }
    let w = Ward::isotropic(Vec3::ZERO, Vec3::splat(0.8), 0.001);
    push(
        &mut cases,
        integration_grid,
        "ward-sharp",
        "ward alpha=0.001 rho_d=0",
        w.into(),
        Lobe::Ward(0.001),
        false,
    );
    let w = Ward::new(Vec3::splat(0.2), Vec3::splat(0.8), 0.001, 0.3);
    let label = "ward alpha=(0.001,0.3) rho_d=0.2";
    push(
        &mut cases,
        integration_grid,
        "ward-sharp",
        label,
        w.into(),
        Lobe::WardAniso(0.001, 0.3),
        false,
    );
    for metallic in [1.0f32, 0.0] {
        let g = GgxMetalRough::new(Vec3::new(0.9, 0.6, 0.3), metallic, 0.03);
        let label = format!("ggx roughness=0.03 metallic={metallic}");
        push(
            &mut cases,
            integration_grid,
            "ggx-sharp",
            &label,
            g.into(),
            Lobe::Ggx(0.03 * 0.03),
            false,
        );
    }
    cases
}

/// The per-case significance: Šidák's correction of [`FAMILY_SIGNIFICANCE`] over all cases.
pub fn case_significance() -> f64 {
    veach_sampling::stats::sidak(FAMILY_SIGNIFICANCE, chi2_cases().len())
}

/// One draw of `bsdf.sample` from the harness's generator (uc first, then u).
#[inline]
pub fn draw(bsdf: &Bsdf, wo: Vec3, rng: &mut Pcg32) -> Option<Vec3> {
    let uc = rng.next_f32();
    let u = rng.next_2d();
    bsdf.sample(wo, uc, u).map(|s| s.wi)
}

/// `bsdf.pdf(wo, wi)` as the χ² harness's quadrature needs it, with two corrections for
/// artefacts of the harness's floating point (not of the BSDFs):
///
/// * The quadrature's directions are built component by component in `f32` and are unit only
///   to O(2⁻²⁴) per component; the BSDF API takes unit vectors, so `wi` is renormalised first.
///   (Without this, the rounding jitter of the input direction biases the integral of the
///   sharpest lobes at grazing incidence by ~6·10⁻⁶, measured at Ward α = 0.001,
///   cos θo = 0.05 against an `f64` evaluation; with it, by ~4·10⁻⁷.)
/// * The whole-sphere grid has a cell boundary at θ = π/2, where the harness's direction has
///   z = cos(π/2) = 6.1·10⁻¹⁷ > 0 in floating point: the adaptive Simpson rule of the first
///   row of cells *below* the horizon then sees the upper hemisphere's (non-zero) density at
///   its end point, and with the harness's absolute tolerance (10⁻⁷ per cell) it accepts up to
///   ~3·10⁻⁷ of probability per such cell where no sample can fall — 3 expected counts per
///   cell at 10⁷ samples, enough to fail a correct GGX mixture (measured: p ≈ 10⁻⁵⁰ at 10⁷
///   samples for GGX roughness 0.5, metallic 0, cos θo ≈ 1; χ² inflated by ~20 at 10⁶).
///   Directions with |z| < 10⁻⁹ (a band of 6·10⁻⁹ sr, a negligible probability) are
///   therefore given density 0, which is the reflection-only density at the horizon.
#[inline]
pub fn pdf_at(bsdf: &Bsdf, wo: Vec3, wi: Vec3) -> f64 {
    let wi = wi.normalize_or_zero();
    if wi.z.abs() < 1e-9 {
        return 0.0;
    }
    bsdf.pdf(wo, wi).value() as f64
}
