//! Directional albedo ρ(ωo) = ∫ f(ωo, ωi) cos θi dωi, estimated by each BSDF's own sampler
//! (the mean of `weight`, a failed sample counting 0).

mod common;

use glam::Vec3;
use veach_bsdf::{Bsdf, GgxMetalRough, Lambert, Ward};
use veach_sampling::Pcg32;

/// cos θo of the outgoing directions, from normal to grazing.
const COS_THETA_O: [f32; 9] = [1.0, 0.9, 0.7, 0.5, 0.3, 0.2, 0.1, 0.05, 0.02];

/// Mean and standard error (per channel) of the albedo estimator with `n` samples.
fn albedo(bsdf: &Bsdf, wo: Vec3, n: usize, seed: u64) -> (Vec3, Vec3) {
    let mut rng = Pcg32::new(seed, 3);
    let (mut sum, mut sum2) = (glam::DVec3::ZERO, glam::DVec3::ZERO);
    for _ in 0..n {
        let uc = rng.next_f32();
        let u = rng.next_2d();
        if let Some(s) = bsdf.sample(wo, uc, u) {
            let w = s.weight.as_dvec3();
            sum += w;
            sum2 += w * w;
        }
    }
    let n = n as f64;
    let mean = sum / n;
    let var = (sum2 / n - mean * mean).max(glam::DVec3::ZERO);
    (mean.as_vec3(), (var / n).sqrt().as_vec3())
}

fn wo_at(cos: f32) -> Vec3 {
    // cos θo = 1 exactly is a legal direction; the azimuth is irrelevant then.
    common::direction(cos, 0.7)
}

/// The white-furnace test: Lambert's weight is exactly ρ (up to rounding), so its albedo is ρ.
#[test]
fn lambert_white_furnace() {
    for rho in [Vec3::ONE, Vec3::new(0.8, 0.5, 0.2)] {
        let bsdf: Bsdf = Lambert::new(rho).into();
        for (i, cos) in COS_THETA_O.into_iter().enumerate() {
            let wo = wo_at(cos);
            let mut rng = Pcg32::new(11 + i as u64, 5);
            for _ in 0..20_000 {
                let s = bsdf
                    .sample(wo, rng.next_f32(), rng.next_2d())
                    .expect("cosine sampling succeeds");
                assert!(
                    (s.weight - rho).abs().max_element() <= 1e-6 * rho.max_element(),
                    "{s:?}"
                );
            }
            let (mean, se) = albedo(&bsdf, wo, 100_000, 17 + i as u64);
            // The estimator is constant but for (measure-zero) failed samples: 3 SE plus f32
            // rounding of the mean.
            assert!(
                ((mean - rho).abs() - 3.0 * se).max_element() <= 1e-5,
                "ρ = {rho}: {mean} ± {se}"
            );
        }
    }
}

/// Energy conservation: albedo ≤ 1 (+ 3 SE, + 10⁻⁵ for the `f32` rounding of weights that are
/// exactly 1 in exact arithmetic, e.g. a white mirror-like metal) for unit reflectances, for
/// every model and many incidences. The glTF dielectric is checked lobe by lobe (its specular
/// lobe alone: black base colour; its diffuse lobe alone: specularFactor = 0): as the glTF
/// specification defines it, the sum of the two exceeds 1 at grazing incidence (printed by
/// `gltf_dielectric_albedo`).
#[test]
fn albedo_at_most_one() {
    let mut bsdfs: Vec<(String, Bsdf)> =
        vec![("lambert rho=1".into(), Lambert::new(Vec3::ONE).into())];
    for alpha in [1e-4f32, 0.001, 0.01, 0.05, 0.2, 0.5, 1.0] {
        bsdfs.push((
            format!("ward alpha={alpha} rho_s=1"),
            Ward::isotropic(Vec3::ZERO, Vec3::ONE, alpha).into(),
        ));
        let w = Ward::isotropic(Vec3::splat(0.5), Vec3::splat(0.5), alpha);
        bsdfs.push((format!("ward alpha={alpha} rho_d=rho_s=0.5"), w.into()));
    }
    for (ax, ay) in [(0.05f32, 0.2f32), (0.001, 0.3), (1.0, 0.01)] {
        bsdfs.push((
            format!("ward alpha=({ax},{ay}) rho_s=1"),
            Ward::new(Vec3::ZERO, Vec3::ONE, ax, ay).into(),
        ));
    }
    for roughness in [0.0f32, 0.03, 0.1, 0.3, 0.5, 0.7, 1.0] {
        let metal = GgxMetalRough::new(Vec3::ONE, 1.0, roughness);
        bsdfs.push((
            format!("ggx metal base=1 roughness={roughness}"),
            metal.into(),
        ));
        let spec = GgxMetalRough::new(Vec3::ZERO, 0.0, roughness);
        bsdfs.push((
            format!("ggx dielectric specular lobe roughness={roughness}"),
            spec.into(),
        ));
        let spec =
            GgxMetalRough::new(Vec3::ZERO, 0.0, roughness).with_specular(1.0, Vec3::splat(25.0));
        bsdfs.push((
            format!("ggx dielectric f0=1 specular lobe roughness={roughness}"),
            spec.into(),
        ));
        let diffuse = GgxMetalRough::new(Vec3::ONE, 0.0, roughness).with_specular(0.0, Vec3::ONE);
        bsdfs.push((
            format!("ggx dielectric diffuse lobe roughness={roughness}"),
            diffuse.into(),
        ));
    }
    let mut failures = Vec::new();
    for (k, (name, bsdf)) in bsdfs.iter().enumerate() {
        for (i, cos) in COS_THETA_O.into_iter().enumerate() {
            let (mean, se) = albedo(bsdf, wo_at(cos), 100_000, (k * 100 + i) as u64);
            if (mean - 3.0 * se).max_element() > 1.0 + 1e-5 {
                failures.push(format!("{name} cos θo = {cos}: albedo {mean} ± {se}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The albedos that the lead quotes: Ward α = 0.01, ρs = 1, ρd = 0 at cos θo ∈ {1, 0.5, 0.1}
/// (→ ρs = 1 at normal incidence as α → 0), with 10⁶ samples each.
#[test]
fn ward_sharp_albedo() {
    let bsdf: Bsdf = Ward::isotropic(Vec3::ZERO, Vec3::ONE, 0.01).into();
    for (i, cos) in [1.0f32, 0.5, 0.1].into_iter().enumerate() {
        let (mean, se) = albedo(&bsdf, wo_at(cos), 1_000_000, 4242 + i as u64);
        println!(
            "albedo: ward alpha=0.01 rho_s=1 rho_d=0 cos θo = {cos}: {:.6} ± {:.1e}",
            mean.x, se.x
        );
        assert!(mean.x - 3.0 * se.x <= 1.0 + 1e-5);
        // At normal incidence a sharp lobe reflects almost everything: the albedo there is
        // E[cos θi / ((ωo·ĥ) cos θh)] = 1 − O(α²).
        if cos == 1.0 {
            assert!((mean.x - 1.0).abs() <= 3.0 * se.x + 1e-3, "{mean} ± {se}");
        }
    }
}

/// The albedo of a white glTF dielectric (base colour 1, metallic 0), printed: the glTF
/// definition weights the diffuse term by 1 − F(ωo·ĥ) per direction instead of by the specular
/// lobe's albedo, so at grazing incidence the total exceeds 1 (not asserted: it is the model).
#[test]
fn gltf_dielectric_albedo() {
    for roughness in [0.1f32, 0.5, 1.0] {
        let bsdf: Bsdf = GgxMetalRough::new(Vec3::ONE, 0.0, roughness).into();
        for (i, cos) in [1.0f32, 0.5, 0.1, 0.02].into_iter().enumerate() {
            let (mean, se) = albedo(&bsdf, wo_at(cos), 200_000, 77 + i as u64);
            println!(
                "albedo: ggx white dielectric roughness={roughness} cos θo = {cos}: {:.4} ± {:.4}",
                mean.x, se.x
            );
            assert!(mean.is_finite() && mean.min_element() >= 0.0);
        }
    }
}
