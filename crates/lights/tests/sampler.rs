//! Light selection: the pmf a `LightSampler` reports is the probability it samples with.

use glam::Vec3;
use veach_lights::{
    ConstantEnvironment, DirectionalLight, Light, LightSampler, PointLight, SphereLight, SpotLight,
    TriangleLight, TriangleSampling,
};
use veach_sampling::Pcg32;
use veach_sampling::chi2::chi2_from_counts;
use veach_sampling::stats::sidak;

const DRAWS: usize = 1_000_000;
/// Positive χ² cases in this file.
const CASES: usize = 2;

fn scene() -> Vec<Light> {
    vec![
        TriangleLight::new(
            [Vec3::ZERO, Vec3::X, Vec3::Y],
            Vec3::new(4.0, 3.0, 2.0),
            false,
            TriangleSampling::SolidAngle,
        )
        .unwrap()
        .into(),
        SphereLight::new(Vec3::new(0.0, 3.0, 0.0), 0.1, Vec3::splat(10.0))
            .unwrap()
            .into(),
        // Zero power: black intensity.
        PointLight::new(Vec3::ONE, Vec3::ZERO, None).into(),
        PointLight::new(Vec3::ONE, Vec3::new(1.0, 2.0, 0.5), Some(3.0)).into(),
        SpotLight::new(Vec3::ZERO, -Vec3::Z, Vec3::splat(20.0), 0.2, 0.5, None).into(),
        // Zero power: no direction.
        SpotLight::new(Vec3::ZERO, Vec3::ZERO, Vec3::splat(20.0), 0.2, 0.5, None).into(),
        DirectionalLight::new(-Vec3::Y, Vec3::splat(0.5), 2.0).into(),
        SphereLight::new(Vec3::new(5.0, 0.0, 0.0), 2.0, Vec3::splat(0.01))
            .unwrap()
            .into(),
        ConstantEnvironment::new(Vec3::splat(0.02), 2.0).into(),
    ]
}

fn check_sampler(name: &str, sampler: &LightSampler, n: usize, seed: u64) {
    let mut rng = Pcg32::new(seed, 3);
    let mut counts = vec![0f64; n];
    for _ in 0..DRAWS {
        let (i, pmf) = sampler.sample(rng.next_f32()).unwrap();
        assert_eq!(pmf.to_bits(), sampler.pmf(i).to_bits(), "{name}: index {i}");
        assert!(pmf > 0.0, "{name}: chose index {i} of pmf 0");
        counts[i] += 1.0;
    }
    let expected: Vec<f64> = (0..n)
        .map(|i| sampler.pmf(i) as f64 * DRAWS as f64)
        .collect();
    let o = chi2_from_counts(&counts, &expected, 5.0, DRAWS as f64);
    println!("chi2 light sampler {name}: {o}");
    assert!(o.passes(sidak(0.01, CASES)), "{name}: {o}");
    let sum: f64 = (0..n).map(|i| sampler.pmf(i) as f64).sum();
    assert!((sum - 1.0).abs() < 1e-5, "{name}: pmf sums to {sum}");
    assert_eq!(sampler.pmf(n), 0.0);
}

#[test]
fn power_sampler_matches_its_pmf() {
    let lights = scene();
    let sampler = LightSampler::power(&lights).unwrap();
    assert_eq!(sampler.light_count(), lights.len());
    // Zero-power lights have pmf 0 (and check_sampler asserts they are never drawn).
    assert_eq!(lights[2].power(), 0.0);
    assert_eq!(lights[5].power(), 0.0);
    assert_eq!(sampler.pmf(2), 0.0);
    assert_eq!(sampler.pmf(5), 0.0);
    // The pmf is proportional to power.
    let total: f64 = lights.iter().map(|l| l.power() as f64).sum();
    for (i, l) in lights.iter().enumerate() {
        let want = l.power() as f64 / total;
        assert!(
            (sampler.pmf(i) as f64 - want).abs() <= 1e-6 + 1e-5 * want,
            "light {i}: pmf {} vs {want}",
            sampler.pmf(i)
        );
    }
    check_sampler("power", &sampler, lights.len(), 1);
}

#[test]
fn uniform_sampler_matches_its_pmf() {
    let sampler = LightSampler::uniform(7).unwrap();
    for i in 0..7 {
        assert_eq!(sampler.pmf(i), 1.0 / 7.0);
    }
    check_sampler("uniform", &sampler, 7, 2);
}

#[test]
fn degenerate_samplers() {
    assert!(LightSampler::uniform(0).is_none());
    assert!(LightSampler::power(&[]).is_none());
    let dark: Vec<Light> = vec![
        PointLight::new(Vec3::ZERO, Vec3::ZERO, None).into(),
        PointLight::new(Vec3::ZERO, Vec3::splat(f32::NAN), None).into(),
        SpotLight::new(Vec3::ZERO, Vec3::ZERO, Vec3::ONE, 0.1, 0.2, None).into(),
    ];
    assert!(LightSampler::power(&dark).is_none());
    // A single light with power is chosen with probability exactly 1.
    let one = [
        dark[0].clone(),
        PointLight::new(Vec3::ZERO, Vec3::ONE, None).into(),
    ];
    let s = LightSampler::power(&one).unwrap();
    for u in [0.0, 0.3, 0.999_999_9, 1.0] {
        assert_eq!(s.sample(u), Some((1, 1.0)));
    }
    assert_eq!(s.pmf(0), 0.0);
    assert!(s.sample(f32::NAN).is_none());
    let u = LightSampler::uniform(3).unwrap();
    assert_eq!(u.sample(1.0).unwrap().0, 2);
    assert_eq!(u.sample(-0.5).unwrap().0, 0);
}
