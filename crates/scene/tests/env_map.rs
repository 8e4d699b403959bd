//! Loading equirectangular environment maps (`.hdr`, `.exr`): round trips, orientation of the
//! file's rows, every kind of bad input (each error names the file), the TOML `[environment]`
//! table, [`LoadOptions::environment`], and the committed `assets/env/sky.hdr`.

use std::path::{Path, PathBuf};

use glam::Vec3;
use image::Rgb;
use image::codecs::hdr::HdrEncoder;
use veach_scene::{
    EnvironmentOptions, Light, LoadOptions, SceneError, load, load_environment_map, load_toml_str,
    read_environment_image,
};

/// A fresh directory under the system's temporary directory for one test.
fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("veach-env-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_hdr(path: &Path, w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) {
    let pixels: Vec<Rgb<f32>> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| Rgb(f(x, y)))
        .collect();
    let file = std::fs::File::create(path).unwrap();
    HdrEncoder::new(std::io::BufWriter::new(file))
        .encode(&pixels, w, h)
        .unwrap();
}

fn write_exr(path: &Path, w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3] + Sync) {
    use exr::prelude::*;
    let channels = SpecificChannels::rgb(|p: Vec2<usize>| {
        let c = f(p.x(), p.y());
        (c[0], c[1], c[2])
    });
    Image::from_channels((w, h), channels)
        .write()
        .to_file(path)
        .unwrap();
}

/// A pattern whose every texel differs and whose top row is brightest.
fn pattern(x: usize, y: usize) -> [f32; 3] {
    [
        1.0 + x as f32 * 0.25,
        0.5 + y as f32 * 0.125,
        if y == 0 { 8.0 } else { 0.0625 },
    ]
}

#[test]
fn hdr_round_trip_and_row_order() {
    let d = temp_dir("hdr-rt");
    let p = d.join("map.hdr");
    write_hdr(&p, 16, 8, pattern);
    let img = read_environment_image(&p).unwrap();
    assert_eq!((img.width, img.height), (16, 8));
    for y in 0..8 {
        for x in 0..16 {
            let want = Vec3::from(pattern(x, y));
            let got = img.texels[y * 16 + x];
            // RGBE keeps 8 bits of mantissa relative to the largest channel.
            let tol = want.max_element() / 128.0;
            assert!(
                (got - want).abs().max_element() <= tol,
                "({x}, {y}): {got} vs {want}"
            );
        }
    }
    // The file's first row is the top of the image: what the light shows looking up (+Y).
    let m = load_environment_map(&EnvironmentOptions::new(&p), 1.0).unwrap();
    let up = Light::EnvironmentMap(m).le(Vec3::ZERO, Vec3::ZERO, -Vec3::Y);
    assert!((up.z - 8.0).abs() < 0.1, "{up}");
}

#[test]
fn exr_round_trip_and_row_order() {
    let d = temp_dir("exr-rt");
    let p = d.join("map.exr");
    write_exr(&p, 16, 8, pattern);
    let img = read_environment_image(&p).unwrap();
    assert_eq!((img.width, img.height), (16, 8));
    for y in 0..8 {
        for x in 0..16 {
            assert_eq!(
                img.texels[y * 16 + x],
                Vec3::from(pattern(x, y)),
                "({x}, {y})"
            );
        }
    }
    let mut o = EnvironmentOptions::new(&p);
    o.intensity = 2.0;
    o.rotation_degrees = 45.0;
    let m = load_environment_map(&o, 1.0).unwrap();
    assert_eq!(m.rotation_degrees(), 45.0);
    assert_eq!(m.texel(3, 0), 2.0 * Vec3::from(pattern(3, 0)));
    let up = Light::EnvironmentMap(m).le(Vec3::ZERO, Vec3::ZERO, -Vec3::Y);
    assert_eq!(up.z, 16.0);
}

/// The error's text, checked to name the file.
fn error_text(e: SceneError, file: &Path) -> String {
    let s = e.to_string();
    assert!(
        s.contains(&file.display().to_string()),
        "error does not name {}: {s}",
        file.display()
    );
    assert_eq!(e.path(), file.display().to_string());
    s
}

#[test]
fn bad_files_give_clear_errors_naming_the_file() {
    let d = temp_dir("bad");
    // Missing.
    let missing = d.join("missing.hdr");
    let e = read_environment_image(&missing).unwrap_err();
    assert!(matches!(e, SceneError::Io { .. }), "{e:?}");
    let s = error_text(e, &missing);
    println!("{s}");
    assert!(s.contains("No such file"), "{s}");
    // Unreadable: not an image at all, truncated, a directory.
    let garbage_hdr = d.join("garbage.hdr");
    std::fs::write(&garbage_hdr, b"this is not a Radiance file\n").unwrap();
    let s = error_text(
        read_environment_image(&garbage_hdr).unwrap_err(),
        &garbage_hdr,
    );
    println!("{s}");
    assert!(s.contains("cannot decode the Radiance HDR image"), "{s}");
    let garbage_exr = d.join("garbage.exr");
    std::fs::write(&garbage_exr, b"\x76\x2f\x31\x01 truncated").unwrap();
    let s = error_text(
        read_environment_image(&garbage_exr).unwrap_err(),
        &garbage_exr,
    );
    println!("{s}");
    assert!(s.contains("cannot decode the OpenEXR image"), "{s}");
    let good = d.join("good.hdr");
    write_hdr(&good, 16, 8, pattern);
    let bytes = std::fs::read(&good).unwrap();
    let truncated = d.join("truncated.hdr");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let s = error_text(read_environment_image(&truncated).unwrap_err(), &truncated);
    assert!(s.contains("cannot decode"), "{s}");
    let dir = d.join("dir.hdr");
    std::fs::create_dir_all(&dir).unwrap();
    error_text(read_environment_image(&dir).unwrap_err(), &dir);
    // Unknown format.
    let png = d.join("map.png");
    std::fs::write(&png, b"\x89PNG").unwrap();
    let s = error_text(read_environment_image(&png).unwrap_err(), &png);
    assert!(s.contains("expected .hdr or .exr"), "{s}");
    // Not 2:1, in both formats.
    for (name, w, h) in [
        ("square.hdr", 8, 8),
        ("wide.exr", 24, 8),
        ("tall.hdr", 4, 8),
    ] {
        let p = d.join(name);
        if name.ends_with(".hdr") {
            write_hdr(&p, w, h, pattern);
        } else {
            write_exr(&p, w, h, pattern);
        }
        let s = error_text(read_environment_image(&p).unwrap_err(), &p);
        println!("{s}");
        assert!(
            s.contains(&format!("{w} × {h}")) && s.contains("2:1"),
            "{s}"
        );
    }
    // NaN, infinite, negative texels (OpenEXR can hold them; RGBE cannot).
    for (name, bad, why) in [
        ("nan.exr", f32::NAN, "NaN"),
        ("inf.exr", f32::INFINITY, "infinite"),
        ("neg.exr", -0.5, "negative"),
    ] {
        let p = d.join(name);
        write_exr(&p, 16, 8, |x, y| {
            if (x, y) == (5, 3) {
                [0.1, bad, 0.1]
            } else {
                pattern(x, y)
            }
        });
        let s = error_text(read_environment_image(&p).unwrap_err(), &p);
        println!("{s}");
        assert!(s.contains(why) && s.contains("(5, 3)"), "{s}");
        // And through the light, and through a scene load.
        error_text(
            load_environment_map(&EnvironmentOptions::new(&p), 1.0).unwrap_err(),
            &p,
        );
        let opts = LoadOptions {
            environment: Some(EnvironmentOptions::new(&p)),
            ..Default::default()
        };
        let e = load_toml_str("", Some(&d), "empty.toml", &opts).unwrap_err();
        error_text(e, &p);
    }
    // A bad intensity reaches the light's check, named by the file.
    let mut o = EnvironmentOptions::new(&good);
    o.intensity = f32::NAN;
    let s = error_text(load_environment_map(&o, 1.0).unwrap_err(), &good);
    assert!(s.contains("intensity"), "{s}");
}

const QUAD: &str = r#"
[materials.white]
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[shapes]]
type = "quad"
center = [0, 0, 0]
size = [2, 2]
normal = [0, 1, 0]
material = "white"
"#;

fn env_lights(lights: &[Light]) -> Vec<&Light> {
    lights.iter().filter(|l| l.is_environment()).collect()
}

#[test]
fn toml_environment_table() {
    let d = temp_dir("toml");
    std::fs::create_dir_all(d.join("maps")).unwrap();
    write_hdr(&d.join("maps/sky.hdr"), 16, 8, pattern);
    let src = format!(
        "{QUAD}\n[environment]\nfile = \"maps/sky.hdr\"\nrotation_deg = 90\nintensity = 0.5\n"
    );
    std::fs::write(d.join("scene.toml"), &src).unwrap();
    // A scene lit only by its environment map is not an error; the file is relative to the
    // TOML file, not to the current directory.
    let scene = load(&d.join("scene.toml"), &LoadOptions::default()).unwrap();
    let envs = env_lights(&scene.lights);
    assert_eq!(envs.len(), 1, "{:?}", scene.lights);
    let Light::EnvironmentMap(m) = envs[0] else {
        panic!("{:?}", envs[0])
    };
    assert_eq!(m.rotation_degrees(), 90.0);
    // pattern(0, 0) = (1, 0.5, 8) (RGBE keeps 8 exactly), times the intensity 0.5.
    assert!((m.texel(0, 0).z - 4.0).abs() < 0.05, "{}", m.texel(0, 0));
    assert!((m.texel(0, 0).x - 0.5).abs() < 0.01, "{}", m.texel(0, 0));
    assert!(
        scene.summary().contains("environment 1"),
        "{}",
        scene.summary()
    );
    // The defaults: no rotation, intensity 1.
    let src = format!("{QUAD}\n[environment]\nfile = \"maps/sky.hdr\"\n");
    let scene = load_toml_str(&src, Some(&d), "scene.toml", &LoadOptions::default()).unwrap();
    let Light::EnvironmentMap(m) = env_lights(&scene.lights)[0] else {
        panic!()
    };
    assert_eq!(m.rotation_degrees(), 0.0);
    assert!((m.texel(0, 0).z - 8.0).abs() < 0.1, "{}", m.texel(0, 0));

    // Errors at the offending line: unknown key, missing file key, bad values.
    let cases = [
        (
            "[environment]\nfile = \"maps/sky.hdr\"\nrotation = 90\n",
            "unknown key `rotation`",
        ),
        ("[environment]\nrotation_deg = 90\n", "`file`"),
        (
            "[environment]\nfile = \"maps/sky.hdr\"\nintensity = -1\n",
            "intensity",
        ),
        (
            "[environment]\nfile = \"maps/sky.hdr\"\nrotation_deg = inf\n",
            "rotation_deg",
        ),
        (
            "[environment]\nfile = \"maps/sky.hdr\"\nintensity = nan\n",
            "intensity",
        ),
        ("[environment]\nfile = 3\n", "file"),
    ];
    for (table, what) in cases {
        let src = format!("{QUAD}\n{table}");
        let e = load_toml_str(&src, Some(&d), "scene.toml", &LoadOptions::default()).unwrap_err();
        let s = e.to_string();
        println!("{s}");
        assert!(matches!(e, SceneError::Toml { .. }), "{s}");
        assert!(s.contains(what), "{table}: {s}");
    }
    // A missing file: an error at the `file` value of the TOML file, naming the image.
    let src = format!("{QUAD}\n[environment]\nfile = \"maps/nope.hdr\"\n");
    let e = load_toml_str(&src, Some(&d), "scene.toml", &LoadOptions::default()).unwrap_err();
    let s = e.to_string();
    println!("{s}");
    assert!(matches!(e, SceneError::Toml { line: 14, .. }), "{s}");
    assert!(
        s.contains(&d.join("maps/nope.hdr").display().to_string()),
        "{s}"
    );
    // Bad images named by the TOML table: not 2:1, NaN and negative texels, not an image.
    write_hdr(&d.join("maps/square.hdr"), 8, 8, pattern);
    for (name, why) in [("nan", f32::NAN), ("neg", -1.0)] {
        write_exr(&d.join(format!("maps/{name}.exr")), 16, 8, |x, y| {
            if (x, y) == (3, 2) {
                [why, 0.0, 0.0]
            } else {
                pattern(x, y)
            }
        });
    }
    std::fs::write(d.join("maps/garbage.hdr"), b"not an image").unwrap();
    for (name, what) in [
        ("square.hdr", "2:1"),
        ("nan.exr", "NaN"),
        ("neg.exr", "negative"),
        ("garbage.hdr", "cannot decode"),
    ] {
        let src = format!("{QUAD}\n[environment]\nfile = \"maps/{name}\"\n");
        let e = load_toml_str(&src, Some(&d), "scene.toml", &LoadOptions::default()).unwrap_err();
        let s = error_text(e, &d.join("maps").join(name));
        println!("{s}");
        assert!(s.contains(what), "{name}: {s}");
    }
    // A sky and an environment map in one file: an error.
    let src = format!(
        "{QUAD}\n[[lights]]\ntype = \"sky\"\nradiance = [1, 1, 1]\n\n[environment]\nfile = \"maps/sky.hdr\"\n"
    );
    let e = load_toml_str(&src, Some(&d), "scene.toml", &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("only one environment"), "{e}");
    // Without a base directory the file cannot be resolved.
    let src = format!("{QUAD}\n[environment]\nfile = \"maps/sky.hdr\"\n");
    let e = load_toml_str(&src, None, "scene.toml", &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("base directory"), "{e}");
}

#[test]
fn load_options_environment() {
    let d = temp_dir("options");
    write_hdr(&d.join("a.hdr"), 16, 8, |_, _| [1.0, 1.0, 1.0]);
    write_hdr(&d.join("b.hdr"), 16, 8, |_, _| [2.0, 2.0, 2.0]);
    let with_env = |file: &str| LoadOptions {
        environment: Some(EnvironmentOptions {
            file: d.join(file),
            rotation_degrees: -30.0,
            intensity: 3.0,
        }),
        ..Default::default()
    };
    // On a scene without any light.
    let scene = load_toml_str(QUAD, Some(&d), "scene.toml", &with_env("a.hdr")).unwrap();
    let envs = env_lights(&scene.lights);
    assert_eq!(envs.len(), 1);
    let Light::EnvironmentMap(m) = envs[0] else {
        panic!()
    };
    assert_eq!(
        (m.rotation_degrees(), m.texel(2, 2)),
        (-30.0, Vec3::splat(3.0))
    );
    // It replaces the file's [environment] and skies, with a warning; the table's file is not
    // read then (a missing one is no error).
    let src = format!(
        "{QUAD}\n[[lights]]\ntype = \"sky\"\nradiance = [1, 1, 1]\n\n[environment]\nfile = \"a.hdr\"\n"
    );
    let missing = format!("{QUAD}\n[environment]\nfile = \"missing.hdr\"\nintensity = 7\n");
    let scene = load_toml_str(&missing, Some(&d), "scene.toml", &with_env("b.hdr")).unwrap();
    let Light::EnvironmentMap(m) = env_lights(&scene.lights)[0] else {
        panic!()
    };
    assert_eq!(
        (m.rotation_degrees(), m.texel(0, 0)),
        (-30.0, Vec3::splat(6.0))
    );
    let scene = load_toml_str(&src, Some(&d), "scene.toml", &with_env("b.hdr")).unwrap();
    let envs = env_lights(&scene.lights);
    assert_eq!(envs.len(), 1, "{:?}", scene.lights);
    let Light::EnvironmentMap(m) = envs[0] else {
        panic!()
    };
    assert_eq!(m.texel(0, 0), Vec3::splat(6.0));
    assert!(
        scene.stats.warnings.iter().any(|w| w.contains("replaces")),
        "{:?}",
        scene.stats.warnings
    );
    // Together with a constant sky: an error.
    let mut opts = with_env("a.hdr");
    opts.sky = Some(Vec3::ONE);
    let e = load_toml_str(QUAD, Some(&d), "scene.toml", &opts).unwrap_err();
    assert!(e.to_string().contains("only one environment"), "{e}");
}

/// The committed procedural sky: 2:1, valid, and its sun where `make_env_sky` documents it
/// (elevation 35°, azimuth −60° from +X toward +Z) under veach's convention.
#[test]
fn committed_sky_asset() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/env/sky.hdr");
    let img = read_environment_image(&p).unwrap();
    assert_eq!((img.width, img.height), (256, 128));
    let m = load_environment_map(&EnvironmentOptions::new(&p), 1.0).unwrap();
    // The brightest direction over a fine Fibonacci sphere.
    let light = Light::EnvironmentMap(m);
    let n = 400_000;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let (mut best, mut bright) = (0.0f32, glam::DVec3::ZERO);
    let (mut sky_e, mut sun_e) = (0.0f64, 0.0f64);
    let (e, a) = (35f64.to_radians(), (-60f64).to_radians());
    let sun = glam::DVec3::new(e.cos() * a.cos(), e.sin(), e.cos() * a.sin());
    for i in 0..n {
        let y = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
        let r = (1.0 - y * y).sqrt();
        let t = golden * i as f64;
        let w = glam::DVec3::new(r * t.cos(), y, r * t.sin());
        let l = light.le(Vec3::ZERO, Vec3::ZERO, -w.as_vec3());
        let lum = 0.2126 * l.x + 0.7152 * l.y + 0.0722 * l.z;
        best = best.max(lum);
        if lum > 1000.0 {
            bright += w;
        }
        let d_omega = 4.0 * std::f64::consts::PI / n as f64;
        if lum > 100.0 {
            sun_e += lum as f64 * w.dot(sun).max(0.0) * d_omega;
        } else {
            sky_e += lum as f64 * y.max(0.0) * d_omega;
        }
    }
    let off = bright.angle_between(sun).to_degrees();
    println!(
        "sky.hdr: brightest {best}, the sun's centroid {off:.3}° from the documented direction; \
         sun irradiance facing it {sun_e:.2}, sky irradiance on the ground {sky_e:.2}"
    );
    assert!(best > 1000.0 && off < 0.5, "{best}, {off}° off");
}
