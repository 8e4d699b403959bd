//! Partial renders (`veach render --part K/N`) and their exact merge (`veach merge`): the merged
//! image equals the single-machine render bitwise; merge refuses parts that do not belong
//! together, are missing, repeated, corrupted or truncated; and the film layers of the EXR
//! (emission + techniques = image, coverage alpha) mean what they say.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use veach::image_io::{ChannelData, read_exr_channels};

fn veach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_veach"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn asset(path: &str) -> String {
    format!("{}/assets/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// The lecture's scene at 80×45, 16 spp (not divisible by 3 or 7), every layer.
const RENDER: [(&str, &str); 5] = [
    ("--width", "80"),
    ("--height", "45"),
    ("--spp", "16"),
    ("--seed", "5"),
    ("--aov", "all"),
];

/// [`RENDER`]'s options with those of `extra` (flag, value pairs) replaced or added, and -q.
fn render_args(extra: &[&str]) -> Vec<String> {
    let mut opts: Vec<(String, String)> = RENDER
        .iter()
        .map(|(f, v)| (f.to_string(), v.to_string()))
        .collect();
    for pair in extra.chunks(2) {
        let (f, v) = (pair[0].to_string(), pair[1].to_string());
        match opts.iter_mut().find(|(g, _)| *g == f) {
            Some(o) => o.1 = v,
            None => opts.push((f, v)),
        }
    }
    let mut args: Vec<String> = opts.into_iter().flat_map(|(f, v)| [f, v]).collect();
    args.push("-q".into());
    args
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("cannot run veach")
}

fn ok(out: Output) -> Output {
    assert!(
        out.status.success(),
        "veach failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs a veach command that must fail with a clear error (exit 1 or clap's 2, never a
/// panic's 101); returns its stderr.
fn fails(cmd: &mut Command) -> String {
    let out = run(cmd);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "expected a failure");
    assert!(
        matches!(out.status.code(), Some(1 | 2)),
        "not a clean error exit ({:?}): {stderr}",
        out.status.code()
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

fn render_whole(dir: &Path, extra: &[&str]) -> PathBuf {
    let out = dir.join("whole.exr");
    ok(run(veach()
        .arg("render")
        .arg(asset("veach-mis/scene.toml"))
        .args(render_args(extra))
        .arg("-o")
        .arg(&out)));
    out
}

fn render_part(dir: &Path, k: u32, n: u32, extra: &[&str]) -> PathBuf {
    let out = dir.join(format!("part-{k}-of-{n}.exr"));
    ok(run(veach()
        .arg("render")
        .arg(asset("veach-mis/scene.toml"))
        .args(render_args(extra))
        .args(["--part", &format!("{k}/{n}"), "-o"])
        .arg(&out)));
    out
}

fn merge(parts: &[PathBuf], out: &Path) -> Output {
    run(veach().arg("merge").args(parts).arg("-o").arg(out))
}

/// Every channel of an EXR as raw bits (so −0 ≠ +0 and the comparison is bitwise).
fn channel_bits(path: &Path) -> BTreeMap<String, Vec<u32>> {
    read_exr_channels(path)
        .unwrap()
        .channels
        .into_iter()
        .map(|(name, data)| {
            let bits = match data {
                ChannelData::F32(v) => v.into_iter().map(f32::to_bits).collect(),
                ChannelData::U32(v) => v,
            };
            (name, bits)
        })
        .collect()
}

fn f32_channel(path: &Path, name: &str) -> Vec<f32> {
    match read_exr_channels(path).unwrap().channels.remove(name) {
        Some(ChannelData::F32(v)) => v,
        other => panic!("{}: channel {name}: {other:?}", path.display()),
    }
}

#[test]
fn merged_parts_equal_the_single_machine_render_bitwise() {
    let dir = scratch("cluster-bitwise");
    let whole = render_whole(&dir, &[]);
    let reference = channel_bits(&whole);
    for name in [
        "R",
        "A",
        "light.G",
        "emission.R",
        "albedo.B",
        "normal.R",
        "variance.G",
    ] {
        assert!(reference.contains_key(name), "{name} missing");
    }
    for n in [1u32, 2, 3, 7] {
        let mut parts: Vec<PathBuf> = (0..n).map(|k| render_part(&dir, k, n, &[])).collect();
        let merged = dir.join(format!("merged-{n}.exr"));
        ok(merge(&parts, &merged));
        assert!(
            channel_bits(&merged) == reference,
            "N = {n}: the merged image differs from the single render"
        );
        // any order of the parts on the command line
        parts.reverse();
        ok(merge(&parts, &merged));
        assert!(channel_bits(&merged) == reference, "N = {n}, reversed");
    }
    // the header: the schema's attributes
    let attrs = read_exr_channels(&dir.join("merged-3.exr"))
        .unwrap()
        .attributes;
    assert_eq!(attrs["veach.spp"], "16");
    assert_eq!(attrs["veach.seed"], "5");
    assert_eq!(attrs["veach.strategy"], "multi Balance 1+1");
    assert_eq!(attrs["veach.integrator"], "direct");
    assert_eq!(attrs["veach.sampler"], "sobol");
    assert_eq!(attrs["veach.version"], env!("CARGO_PKG_VERSION"));
    assert!(attrs["veach.scene"].ends_with("scene.toml"));
    let whole_attrs = read_exr_channels(&whole).unwrap().attributes;
    assert_eq!(whole_attrs["veach.sceneHash"], attrs["veach.sceneHash"]);
    let part_attrs = read_exr_channels(&dir.join("part-1-of-3.exr"))
        .unwrap()
        .attributes;
    assert_eq!(part_attrs["veach.part"], "1/3");
    assert_eq!(part_attrs["veach.samples"], "5..10");
}

#[test]
fn more_parts_than_samples_and_one_sample_parts_merge_exactly() {
    // 5 spp in 7 parts: two parts hold no samples at all.
    let dir = scratch("cluster-sparse");
    let extra = ["--spp", "5", "--aov", "variance"];
    let whole = render_whole(&dir, &extra);
    let parts: Vec<PathBuf> = (0..7).map(|k| render_part(&dir, k, 7, &extra)).collect();
    let merged = dir.join("merged.exr");
    ok(merge(&parts, &merged));
    assert!(channel_bits(&merged) == channel_bits(&whole));
}

#[test]
fn rerunning_only_a_missing_part_gives_the_same_image() {
    let dir = scratch("cluster-rerun");
    let parts: Vec<PathBuf> = (0..3).map(|k| render_part(&dir, k, 3, &[])).collect();
    let first = dir.join("first.exr");
    ok(merge(&parts, &first));
    std::fs::remove_file(&parts[1]).unwrap();
    let err = fails(
        veach()
            .arg("merge")
            .args([&parts[0], &parts[2]])
            .arg("-o")
            .arg(dir.join("x.exr")),
    );
    assert!(err.contains("1 of 3 parts missing: 1/3"), "{err}");
    assert!(!dir.join("x.exr").exists());
    render_part(&dir, 1, 3, &[]);
    let second = dir.join("second.exr");
    ok(merge(&parts, &second));
    assert!(channel_bits(&first) == channel_bits(&second));
}

#[test]
fn merge_refuses_parts_that_do_not_belong_together() {
    let dir = scratch("cluster-refuse");
    let p0 = render_part(&dir, 0, 2, &[]);
    let p1 = render_part(&dir, 1, 2, &[]);
    let out = dir.join("out.exr");
    let refuse = |parts: &[&Path], expect: &str| {
        let err = fails(veach().arg("merge").args(parts).arg("-o").arg(&out));
        assert!(err.contains(expect), "expected '{expect}' in: {err}");
        assert!(!out.exists(), "a refused merge wrote {}", out.display());
    };
    refuse(&[&p0, &p0, &p1], "part 0/2 is given twice");
    refuse(&[&p1], "1 of 2 parts missing: 0/2");

    // One setting different in each: every one is named.
    let variants: [(&[&str], &str); 6] = [
        (&["--seed", "6"], "the seed: 6, but 5"),
        (&["--spp", "18"], "spp: 18, but 16"),
        (&["--width", "64"], "the image size: 64x45, but 80x45"),
        (
            &["--mis", "power"],
            "the strategy: multi Power(2.0) 1+1, but multi Balance 1+1",
        ),
        (
            &["--aov", "variance"],
            "the layers: image,variance, but image,light,",
        ),
        (&["--sky", "0.5"], "the settings: camera 0"),
    ];
    for (k, (args, expect)) in variants.iter().enumerate() {
        let sub = dir.join(format!("variant-{k}"));
        std::fs::create_dir_all(&sub).unwrap();
        let odd = sub.join("part-1.exr");
        ok(run(veach()
            .arg("render")
            .arg(asset("veach-mis/scene.toml"))
            .args(render_args(args))
            .args(["--part", "1/2", "-o"])
            .arg(&odd)));
        refuse(&[&p0, &odd], expect);
    }
    // another part count
    let third = render_part(&dir, 2, 3, &[]);
    refuse(&[&p0, &third], "the number of parts: 3, but 2");
    // another scene file: the scene hash differs
    let other_scene = dir.join("cornell.exr");
    ok(run(veach()
        .arg("render")
        .arg(asset("cornell-box/scene.toml"))
        .args(render_args(&[]))
        .args(["--part", "1/2", "-o"])
        .arg(&other_scene)));
    refuse(&[&p0, &other_scene], "the scene hash: ");
    // a whole render is not a part
    let whole = render_whole(&dir, &[]);
    refuse(&[&p0, &whole], "not a partial render");
    // a file that does not exist
    refuse(&[&p0, &dir.join("nope.exr")], "nope.exr");
    // truncated and corrupted parts
    let bytes = std::fs::read(&p1).unwrap();
    let truncated = dir.join("truncated.exr");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    refuse(&[&p0, &truncated], "truncated.exr");
    let corrupted = dir.join("corrupted.exr");
    let mut bad = bytes.clone();
    let at = bad.len() * 2 / 3;
    bad[at] ^= 0x10;
    std::fs::write(&corrupted, &bad).unwrap();
    refuse(&[&p0, &corrupted], "corrupted.exr");
    // and the good parts still merge
    ok(merge(&[p0, p1], &out));
}

#[test]
fn part_flags_are_validated() {
    let dir = scratch("cluster-flags");
    let scene = asset("veach-mis/scene.toml");
    let o = dir.join("p.exr");
    let err = fails(
        veach()
            .args(["render", &scene, "--part", "0/2", "--time", "3", "-o"])
            .arg(&o),
    );
    assert!(
        err.contains("--time") && err.contains("cannot be used"),
        "{err}"
    );
    for (bad, expect) in [
        ("2/2", "K must be below N"),
        ("0/0", "N must be at least 1"),
        ("1", "expected K/N"),
        ("a/3", "K:"),
    ] {
        let err = fails(
            veach()
                .args(["render", &scene, "--part", bad, "-o"])
                .arg(&o),
        );
        assert!(err.contains(expect), "--part {bad}: {err}");
    }
    let err = fails(
        veach()
            .args(["render", &scene, "--part", "0/2", "--png"])
            .arg(dir.join("p.png")),
    );
    assert!(err.contains("--png"), "{err}");
    assert!(!o.exists());
}

#[test]
fn corrupted_or_truncated_parts_are_errors_never_wrong_images() {
    // Every truncation and many single-byte corruptions of a part: reading it either fails
    // with an error or (for bytes that carry nothing the merge uses) gives exactly the film.
    let dir = scratch("cluster-corrupt");
    let out = dir.join("small.exr");
    ok(run(veach()
        .arg("render")
        .arg(asset("veach-mis/scene.toml"))
        .args([
            "--width",
            "12",
            "--height",
            "7",
            "--spp",
            "3",
            "--aov",
            "variance,emission",
        ])
        .args(["--part", "1/2", "-q", "-o"])
        .arg(&out)));
    let good = veach::partial::read_partial(&out).unwrap();
    let bytes = std::fs::read(&out).unwrap();
    let probe = dir.join("probe.exr");
    let mut errors = 0;
    let mut check = |data: &[u8], what: String| {
        std::fs::write(&probe, data).unwrap();
        let r = std::panic::catch_unwind(|| veach::partial::read_partial(&probe));
        match r {
            Err(_) => panic!("{what}: reading panicked"),
            Ok(Err(e)) => {
                assert!(e.to_string().contains("probe.exr"), "{what}: {e}");
                errors += 1;
            }
            Ok(Ok(p)) => assert!(p == good, "{what}: read a different film without an error"),
        }
    };
    let step = (bytes.len() / 97).max(1);
    for len in (0..bytes.len()).step_by(step) {
        check(&bytes[..len], format!("truncated to {len} bytes"));
    }
    for at in (0..bytes.len()).step_by(step / 2 + 1) {
        let mut b = bytes.clone();
        b[at] ^= 0x5a;
        check(&b, format!("byte {at} of {} changed", bytes.len()));
    }
    assert!(errors > 100, "only {errors} mutations detected");
}

#[test]
fn emission_and_the_techniques_sum_to_the_image() {
    // Direct integrator, the lecture's balance weights: light + bsdf + emission = image, up to
    // the f32 rounding of each sample's sum (the layers' sums are exact).
    let dir = scratch("cluster-layers");
    let whole = render_whole(&dir, &[]);
    let mut max_rel = 0f64;
    let mut emitting = 0;
    for c in ["R", "G", "B"] {
        let image = f32_channel(&whole, c);
        let light = f32_channel(&whole, &format!("light.{c}"));
        let bsdf = f32_channel(&whole, &format!("bsdf.{c}"));
        let emission = f32_channel(&whole, &format!("emission.{c}"));
        for i in 0..image.len() {
            let (l, b, e) = (light[i] as f64, bsdf[i] as f64, emission[i] as f64);
            let scale = l.abs() + b.abs() + e.abs();
            let diff = (l + b + e - image[i] as f64).abs();
            assert!(
                diff <= 1e-6 * scale + 1e-30,
                "{c}[{i}]: {l} + {b} + {e} = {} vs image {}",
                l + b + e,
                image[i]
            );
            max_rel = max_rel.max(diff / scale.max(1e-30));
            emitting += (e > 0.0) as usize;
        }
    }
    // the lights are seen directly: without the emission layer the sum would be far off there
    assert!(emitting > 10, "{emitting} pixels see an emitter");
    eprintln!("max relative |light + bsdf + emission − image| = {max_rel:e}");
    // albedo in [0, 1], normals of unit length or shorter (averaged)
    for c in ["R", "G", "B"] {
        assert!(
            f32_channel(&whole, &format!("albedo.{c}"))
                .iter()
                .all(|a| (0.0..=1.0).contains(a))
        );
    }
    let (nx, ny, nz) = (
        f32_channel(&whole, "normal.R"),
        f32_channel(&whole, "normal.G"),
        f32_channel(&whole, "normal.B"),
    );
    for i in 0..nx.len() {
        let len = (nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]).sqrt();
        assert!(len <= 1.0 + 1e-5, "normal length {len}");
    }
}

#[test]
fn alpha_is_the_coverage_of_a_sphere_against_the_sky() {
    // A sphere of radius 1 at distance 5 in front of a square pinhole camera of 40° vertical
    // field of view, under a sky: its image is a disc of radius ρ = tan(asin(1/5)) / tan(20°)
    // in normalised device coordinates, covering π ρ² / 4 of the image.
    let dir = scratch("cluster-alpha");
    let scene = dir.join("sphere.toml");
    std::fs::write(
        &scene,
        r#"
[camera]
eye = [0, 0, 5]
target = [0, 0, 0]
yfov_deg = 40
aspect = 1

[materials.grey]
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "grey"

[[lights]]
type = "sky"
radiance = [0.25, 0.5, 1]
"#,
    )
    .unwrap();
    let out = dir.join("sphere.exr");
    ok(run(veach()
        .arg("render")
        .arg(&scene)
        .args([
            "--width", "64", "--height", "64", "--spp", "16", "--aov", "emission", "-q",
        ])
        .arg("-o")
        .arg(&out)));
    let alpha = f32_channel(&out, "A");
    let idx = |x: usize, y: usize| y * 64 + x;
    assert_eq!(alpha[idx(0, 0)], 0.0);
    assert_eq!(alpha[idx(63, 63)], 0.0);
    assert_eq!(alpha[idx(32, 32)], 1.0);
    assert!(
        alpha.iter().any(|&a| a > 0.0 && a < 1.0),
        "no partly covered pixel"
    );
    let rho = (0.2f64.asin().tan()) / 20f64.to_radians().tan();
    let expected = std::f64::consts::PI * rho * rho / 4.0;
    let mean = alpha.iter().map(|&a| a as f64).sum::<f64>() / alpha.len() as f64;
    assert!(
        (mean / expected - 1.0).abs() < 0.01,
        "coverage {mean} vs {expected}"
    );
    // where the camera sees the sky, the image is the sky's radiance, all of it emission
    let (r, b, e) = (
        f32_channel(&out, "R"),
        f32_channel(&out, "B"),
        f32_channel(&out, "emission.B"),
    );
    assert_eq!((r[idx(0, 0)], b[idx(0, 0)], e[idx(0, 0)]), (0.25, 1.0, 1.0));
}

#[test]
fn parts_tile_the_sample_range() {
    use veach::integrator::Part;
    for spp in [0u32, 1, 5, 16, 17, 1000, u32::MAX] {
        for n in [1u32, 2, 3, 7, 64] {
            let mut next = 0;
            for k in 0..n {
                let r = Part::new(k, n).unwrap().samples(spp);
                assert_eq!(r.start, next, "spp {spp}, part {k}/{n}");
                let len = r.end - r.start;
                assert!(
                    len == spp / n || len == spp / n + 1,
                    "spp {spp}, part {k}/{n}: {len}"
                );
                next = r.end;
            }
            assert_eq!(next, spp, "spp {spp}, {n} parts");
        }
    }
    assert_eq!(Part::new(3, 3), None);
    assert_eq!(Part::WHOLE.samples(9), 0..9);
}
