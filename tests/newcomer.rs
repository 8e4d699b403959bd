//! A newcomer's first commands (issue 15): a model without lights or camera renders in one
//! command, outputs are what their names say, bad arguments get clear errors, `info` and
//! `compare` print sensibly, glTF normal maps and alpha masks work, and the library renders a
//! file in one call. Each test fails on the behaviour the issue reported.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use veach::glam::{Quat, Vec2, Vec3};
use veach::integrator::DirectScene;
use veach::tonemap::ToneMap;

fn veach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_veach"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn khronos(rel: &str) -> String {
    format!("{}/tests/data/khronos/{rel}", env!("CARGO_MANIFEST_DIR"))
}

const BOX: &str = "Box/glTF-Binary/Box.glb";

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Runs and requires success; returns (stdout, stderr).
fn ok(cmd: &mut Command) -> (String, String) {
    let out = cmd.output().unwrap();
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "{e}");
    (o, e)
}

/// Runs and requires a clean failure; returns stderr.
fn fails(cmd: &mut Command) -> String {
    let out: Output = cmd.output().unwrap();
    let e = text(&out.stderr);
    assert!(!out.status.success(), "succeeded: {e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn read_exr(p: &Path) -> veach::image_io::RgbImage {
    veach::image_io::read_exr(p).unwrap()
}

/// Mean of a (2r+1)² window of an image.
fn window(img: &veach::image_io::RgbImage, x: usize, y: usize, r: usize) -> Vec3 {
    let mut s = Vec3::ZERO;
    for j in y - r..=y + r {
        for i in x - r..=x + r {
            s += img.pixels[j * img.width + i];
        }
    }
    s / ((2 * r + 1) * (2 * r + 1)) as f32
}

/// The three numbers after `key [` in `s`.
fn vec_after(s: &str, key: &str) -> Vec3 {
    let start = s.find(key).unwrap_or_else(|| panic!("no {key:?} in {s}")) + key.len();
    let rest = &s[start..];
    let open = rest.find('[').unwrap();
    let close = rest.find(']').unwrap();
    let v: Vec<f32> = rest[open + 1..close]
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect();
    Vec3::new(v[0], v[1], v[2])
}

// ---- 1. Scenes without lights ---------------------------------------------------------------

#[test]
fn a_model_without_lights_renders_under_the_default_sky_and_sun() {
    let dir = scratch("newcomer-light");
    let exr = dir.join("box.exr");
    let (_, err) = ok(veach()
        .args([
            "render",
            &khronos(BOX),
            "--width",
            "80",
            "--spp",
            "8",
            "-q",
            "-o",
        ])
        .arg(&exr));
    assert_eq!(
        err.matches("has no light; lit by veach's default sky")
            .count(),
        1,
        "{err}"
    );
    let img = read_exr(&exr);
    assert_eq!((img.width, img.height), (80, 60));
    // Camera rays that miss see the default sky.
    assert_eq!(img.pixels[0], Vec3::splat(veach::DEFAULT_SKY_RADIANCE));
    // The box is red, and the sun (over the camera's left shoulder) lights its top face more
    // than its front (+Z) face and that more than its right (+X) face, which only the sky
    // lights; under the sky alone the three would be equal.
    let (top, front, right) = (
        window(&img, 40, 15, 2),
        window(&img, 25, 38, 2),
        window(&img, 55, 38, 2),
    );
    for f in [top, front, right] {
        assert!(f.x > 4.0 * f.y.max(1e-3), "not red: {f}");
    }
    assert!(
        top.x > 1.15 * front.x && front.x > 1.3 * right.x,
        "{top} {front} {right}"
    );

    // `info` describes the scene instead of refusing it, and says how it would be lit.
    let (out, _) = ok(veach().args(["info", &khronos(BOX)]));
    assert!(
        out.contains("lighting: the file has no light; veach's default"),
        "{out}"
    );
    assert!(out.contains("default sun for camera 0"), "{out}");
    // An explicit sky replaces the default.
    let (out, _) = ok(veach().args(["info", &khronos(BOX), "--sky", "0.5"]));
    assert!(
        out.contains("a uniform sky of radiance 0.5 (--sky)"),
        "{out}"
    );
}

#[test]
fn a_scene_with_lights_keeps_them() {
    let (out, _) = ok(veach().args([
        "info",
        &khronos("EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf"),
    ]));
    assert!(out.contains("lighting: the file's lights\n"), "{out}");
}

// ---- 2. Camera control ----------------------------------------------------------------------

#[test]
fn a_room_without_a_camera_is_seen_from_its_open_front() {
    // The Cornell box's walls face inward: seen from the three-quarter view above, only their
    // backs would show. The automatic camera looks in from the front (+Z), at mid-height.
    let obj = format!(
        "{}/assets/cornell-box/CornellBox-Original.obj",
        env!("CARGO_MANIFEST_DIR")
    );
    let (out, _) = ok(veach().args(["info", &obj]));
    let line = out.lines().find(|l| l.starts_with("camera 0:")).unwrap();
    assert!(line.contains("front view of an interior"), "{line}");
    let (eye, f) = (vec_after(line, " eye "), vec_after(line, " forward "));
    assert_eq!(f, Vec3::new(0.0, 0.0, -1.0), "{line}");
    // In front of the box (z ≤ 1.04 in the file), at the height of its centre (y ∈ [0, 1.99]).
    assert!(eye.z > 2.5 && (eye.y - 0.995).abs() < 0.01, "{line}");
    // An object (Box.glb, outward normals) keeps the three-quarter view.
    let (out, _) = ok(veach().args(["info", &khronos(BOX)]));
    assert!(out.contains("three-quarter view"), "{out}");
}

#[test]
fn the_automatic_camera_is_a_three_quarter_view_that_sees_every_corner() {
    let (out, _) = ok(veach().args(["info", &khronos(BOX)]));
    let line = out.lines().find(|l| l.starts_with("camera 0:")).unwrap();
    assert!(line.contains("auto-framed"), "{line}");
    let (eye, f, up) = (
        vec_after(line, " eye "),
        vec_after(line, " forward "),
        vec_after(line, " up "),
    );
    let yfov: f32 = line
        .split("yfov ")
        .nth(1)
        .unwrap()
        .trim_end_matches('°')
        .parse()
        .unwrap();
    let b = out.lines().find(|l| l.starts_with("bounds:")).unwrap();
    let (lo, hi) = (vec_after(b, "bounds:"), vec_after(b, ".."));
    let center = 0.5 * (lo + hi);
    // From above, in front (+Z) and to the right (+X), looking at the centre.
    let v = eye - center;
    assert!(
        v.x > 0.2 * v.length() && v.y > 0.2 * v.length() && v.z > 0.5 * v.length(),
        "{v}"
    );
    assert!(f.dot(-v.normalize()) > 0.999);
    // Every corner projects inside the 4:3 image.
    let t = (0.5 * yfov.to_radians()).tan();
    let right = f.cross(up);
    for k in 0..8 {
        let p = Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        let d = p - eye;
        let z = d.dot(f);
        assert!(z > 0.0);
        assert!(
            (d.dot(right) / z).abs() < t * 4.0 / 3.0 && (d.dot(up) / z).abs() < t,
            "corner {p}"
        );
    }
    // In the render, the model touches no border: under a uniform sky every border pixel is
    // exactly the sky, and the centre is the box.
    let dir = scratch("newcomer-camera");
    let exr = dir.join("framed.exr");
    ok(veach()
        .args([
            "render",
            &khronos(BOX),
            "--width",
            "48",
            "--spp",
            "1",
            "--sky",
            "1",
            "-q",
            "-o",
        ])
        .arg(&exr));
    let img = read_exr(&exr);
    let (w, h) = (img.width, img.height);
    assert_eq!((w, h), (48, 36));
    for (i, p) in img.pixels.iter().enumerate() {
        let (x, y) = (i % w, i / w);
        if x == 0 || y == 0 || x == w - 1 || y == h - 1 {
            assert_eq!(*p, Vec3::ONE, "pixel ({x}, {y}) is not sky");
        }
    }
    assert_ne!(img.pixels[(h / 2) * w + w / 2], Vec3::ONE);
}

/// The camera ray that `--debug-sample X,Y,0` prints: (origin, direction).
fn debug_ray(args: &[&str], x: u32, y: u32) -> (Vec3, Vec3) {
    let (out, _) = ok(veach()
        .args(["render"])
        .args(args)
        .args(["--debug-sample", &format!("{x},{y},0")]));
    let line = out.lines().find(|l| l.starts_with("camera ray:")).unwrap();
    (vec_after(line, "origin"), vec_after(line, "dir"))
}

#[test]
fn look_at_and_fov_place_the_camera_and_the_file_camera_wins_otherwise() {
    let boxf = khronos(BOX);
    let args = [
        &boxf,
        "--look-at",
        "0,0,3:0,0,0",
        "--fov",
        "30",
        "--width",
        "40",
        "--height",
        "40",
    ];
    let (o, d) = debug_ray(&args, 20, 20);
    assert_eq!(o, Vec3::new(0.0, 0.0, 3.0));
    assert!(d.dot(Vec3::NEG_Z) > 0.999, "{d}");
    // Pixel column 0 spans the left 1/40 of the 30° view: between -15° and -14.3°.
    let (_, d) = debug_ray(&args, 0, 20);
    let angle = d.x.atan2(-d.z).to_degrees();
    assert!((-15.0..-14.2).contains(&angle), "{angle}");
    // A negative eye coordinate and an explicit up.
    let (o, _) = debug_ray(
        &[&boxf, "--look-at", "-2,1,-3:0,0,0:0,1,0", "--width", "8"],
        4,
        3,
    );
    assert_eq!(o, Vec3::new(-2.0, 1.0, -3.0));
    // The file's camera (Cameras.gltf: at (0.5, 0.5, 3), aspect 1) when there is one.
    let cams = khronos("Cameras/glTF/Cameras.gltf");
    let (o, _) = debug_ray(&[&cams, "--width", "8"], 4, 4);
    assert_eq!(o, Vec3::new(0.5, 0.5, 3.0));
    // --fov changes only the field of view of the file's camera.
    let (o, d) = debug_ray(&[&cams, "--width", "40", "--fov", "30"], 0, 20);
    assert_eq!(o, Vec3::new(0.5, 0.5, 3.0));
    assert!(
        (-15.0..-14.2).contains(&d.x.atan2(-d.z).to_degrees()),
        "{d}"
    );
    // A degenerate look-at is refused.
    let e = fails(veach().args(["render", &boxf, "--look-at", "1,1,1:1,1,1"]));
    assert!(e.contains("same point"), "{e}");
}

#[test]
fn width_alone_keeps_the_cameras_aspect_or_four_to_three() {
    let dir = scratch("newcomer-aspect");
    for (scene, want) in [(BOX, (64, 48)), ("Cameras/glTF/Cameras.gltf", (64, 64))] {
        let exr = dir.join("a.exr");
        ok(veach()
            .args([
                "render",
                &khronos(scene),
                "--width",
                "64",
                "--spp",
                "1",
                "-q",
                "-o",
            ])
            .arg(&exr));
        let img = read_exr(&exr);
        assert_eq!((img.width, img.height), want, "{scene}");
    }
}

// ---- 3. Output formats ----------------------------------------------------------------------

#[test]
fn the_output_format_follows_the_extension() {
    let dir = scratch("newcomer-formats");
    let (png, exr, upper) = (dir.join("x.png"), dir.join("x.exr"), dir.join("y.PNG"));
    ok(veach()
        .args(["render", &khronos(BOX), "--width", "8", "--spp", "1", "-q"])
        .arg("-o")
        .arg(&png)
        .arg("-o")
        .arg(&exr)
        .arg("-o")
        .arg(&upper));
    let magic = |p: &Path| std::fs::read(p).unwrap()[..4].to_vec();
    assert_eq!(magic(&png), b"\x89PNG");
    assert_eq!(magic(&upper), b"\x89PNG");
    assert_eq!(magic(&exr), [0x76, 0x2f, 0x31, 0x01]);
    // --png with another extension, and unknown extensions, are errors before rendering.
    let bad = dir.join("z.exr");
    let e = fails(
        veach()
            .args([
                "render",
                &khronos(BOX),
                "--width",
                "8",
                "--spp",
                "1",
                "--png",
            ])
            .arg(&bad),
    );
    assert!(e.contains("must end in .png"), "{e}");
    assert!(!bad.exists());
    let jpg = dir.join("z.jpg");
    let e = fails(veach().args(["render", &khronos(BOX), "-o"]).arg(&jpg));
    assert!(
        e.contains("unknown image format (expected .exr or .png)"),
        "{e}"
    );
    assert!(!jpg.exists());
}

#[test]
fn merge_writes_what_its_names_say_and_tone_maps_like_render() {
    let dir = scratch("newcomer-merge");
    let args = ["--width", "16", "--spp", "4", "-q"];
    let parts: Vec<PathBuf> = (0..2)
        .map(|k| {
            let p = dir.join(format!("part-{k}.exr"));
            ok(veach()
                .args(["render", &khronos(BOX)])
                .args(args)
                .args(["--part", &format!("{k}/2"), "-o"])
                .arg(&p));
            p
        })
        .collect();
    let (merged, merged_png, single_png) = (
        dir.join("merged.exr"),
        dir.join("merged.png"),
        dir.join("single.png"),
    );
    ok(veach()
        .arg("merge")
        .args(&parts)
        .arg("-o")
        .arg(&merged)
        .arg("--png")
        .arg(&merged_png));
    ok(veach()
        .args(["render", &khronos(BOX)])
        .args(args)
        .arg("-o")
        .arg(&single_png));
    // The merged PNG is the single render's PNG: the same tone map (AgX by default).
    assert_eq!(
        std::fs::read(&merged_png).unwrap(),
        std::fs::read(&single_png).unwrap()
    );
    // A PNG name for the EXR, or another name for the PNG, is refused.
    let e = fails(
        veach()
            .arg("merge")
            .args(&parts)
            .arg("-o")
            .arg(dir.join("m.png")),
    );
    assert!(e.contains("must end in .exr"), "{e}");
    let e = fails(
        veach()
            .arg("merge")
            .args(&parts)
            .arg("-o")
            .arg(dir.join("m.exr"))
            .arg("--png")
            .arg(dir.join("m.tif")),
    );
    assert!(e.contains("must end in .png"), "{e}");
}

// ---- 4. Tone mapping ------------------------------------------------------------------------

#[test]
fn png_pixels_are_the_tone_map_of_the_radiance() {
    // Looking away from the box, every pixel sees the sky of radiance 4 (luminance 4).
    let dir = scratch("newcomer-tonemap");
    let view = [
        &khronos(BOX),
        "--sky",
        "4",
        "--look-at",
        "10,0,0:20,0,0",
        "--width",
        "4",
        "--height",
        "4",
        "--spp",
        "1",
        "-q",
    ];
    let auto = (0.18f32 / (4.0 + 1e-4)).log2();
    for (tm, exposure, curve, stops) in [
        (None, "0", ToneMap::Agx, 0.0),
        (Some("clamp"), "0", ToneMap::Clamp, 0.0),
        (Some("aces"), "0", ToneMap::Aces, 0.0),
        (Some("agx"), "-2", ToneMap::Agx, -2.0),
        (Some("clamp"), "auto", ToneMap::Clamp, auto),
    ] {
        let png = dir.join("t.png");
        let mut cmd = veach();
        cmd.arg("render")
            .args(view)
            .args(["--exposure", exposure, "-o"])
            .arg(&png);
        if let Some(t) = tm {
            cmd.args(["--tonemap", t]);
        }
        ok(&mut cmd);
        let img = image::open(&png).unwrap().to_rgb8();
        let y = curve.apply(Vec3::splat(4.0 * stops.exp2()));
        let want = (veach::image_io::linear_to_srgb(y.x) * 255.0 + 0.5) as i32;
        for p in img.pixels() {
            assert!(
                (i32::from(p[0]) - want).abs() <= 1,
                "{tm:?} {exposure}: {p:?} vs {want}"
            );
        }
    }
    // The default curve does not clip a radiance of 4 to white; clamp does.
    assert!(ToneMap::default().apply(Vec3::splat(4.0)).x < 0.95);
    let e = fails(veach().args(["render", &khronos(BOX), "--tonemap", "filmic"]));
    assert!(e.contains("expected clamp, aces or agx"), "{e}");
}

// ---- 5. Input validation --------------------------------------------------------------------

#[test]
fn sizes_counts_and_paths_are_validated_with_clear_errors() {
    let boxf = khronos(BOX);
    for (flag, value, msg) in [
        ("--spp", "0", "must be a positive integer"),
        ("--spp", "-5", "must be a positive integer"),
        ("--width", "0", "must be a positive integer"),
        ("--width", "-1", "must be a positive integer"),
        ("--height", "0", "must be a positive integer"),
        ("--threads", "0", "must be a positive integer"),
        ("--threads", "-2", "must be a positive integer"),
        (
            "--spp",
            "5000000000",
            "must be a positive integer at most 4294967295",
        ),
        ("--seed", "-1", "must be a non-negative integer"),
        ("--camera", "-1", "must be a non-negative integer"),
        ("--time", "-1", "must be a positive number of seconds"),
        ("--fov", "180", "between 0 and 180"),
        ("--exposure", "x", "or 'auto'"),
    ] {
        let e = fails(veach().args(["render", &boxf, flag, value]));
        assert!(
            e.contains(msg) && !e.contains("use --"),
            "{flag} {value}: {e}"
        );
    }
    // Too large an image is refused before anything is allocated.
    let start = std::time::Instant::now();
    let e = fails(veach().args(["render", &boxf, "--width", "100000", "--height", "100000"]));
    assert!(e.contains("more than the limit of 33554432"), "{e}");
    let e = fails(veach().args(["render", &boxf, "--width", "100000"]));
    assert!(e.contains("100000x75000"), "{e}");
    assert!(start.elapsed().as_secs() < 30);
    // A folder: its own message, with the scene files inside.
    let e = fails(veach().args(["render", &khronos("Box")]));
    assert!(
        e.contains("is a folder, not a scene file") && e.contains("glTF-Binary/Box.glb"),
        "{e}"
    );
    let e = fails(veach().args(["info", &khronos("Box")]));
    assert!(e.contains("is a folder"), "{e}");
}

// ---- 6. info and compare --------------------------------------------------------------------

#[test]
fn info_and_compare_print_sensibly() {
    let (out, _) = ok(veach().args(["info", &khronos(BOX), "--sky", "1"]));
    let lights = out.lines().find(|l| l.starts_with("lights:")).unwrap();
    assert!(
        lights.ends_with("power of the finite ones: 0 W") && !lights.contains("-0"),
        "{out}"
    );
    // Box.glb has no light: the lighting line says so once, and the loader's no-light
    // warning, which that line answers, is not repeated ("0 warnings").
    let out = veach().args(["info", &khronos(BOX)]).output().unwrap();
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert!(o.contains(", 0 warnings\n"), "{o}");
    assert!(o.contains("lighting: the file has no light"), "{o}");
    assert_eq!((o.clone() + &e).matches("no light").count(), 1, "{o}{e}");
    // One warning (an orthographic camera): singular, listed once (not also on stderr).
    let out = veach()
        .args(["info", &khronos("Cameras/glTF/Cameras.gltf")])
        .output()
        .unwrap();
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert!(
        o.contains(", 1 warning\n") && !o.contains("1 warnings"),
        "{o}"
    );
    assert_eq!(
        (o.clone() + &e).matches("orthographic").count(),
        1,
        "{o}{e}"
    );
    // Four: plural, each once.
    let out = veach()
        .args([
            "info",
            &khronos("MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf"),
        ])
        .output()
        .unwrap();
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert!(o.contains(", 4 warnings\n"), "{o}");
    for kind in ["Points", "Lines", "LineLoop", "LineStrip"] {
        let needle = format!("{kind} primitives are skipped");
        assert_eq!((o.clone() + &e).matches(&needle).count(), 1, "{o}{e}");
    }

    let dir = scratch("newcomer-compare");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    for (p, seed) in [(&a, "1"), (&b, "2")] {
        ok(veach()
            .args([
                "render",
                &khronos(BOX),
                "--width",
                "16",
                "--spp",
                "2",
                "-q",
                "--seed",
                seed,
                "-o",
            ])
            .arg(p));
    }
    let (out, _) = ok(veach().arg("compare").arg(&a).arg(&b));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4);
    for l in lines {
        // name: d.dddddde±x — seven significant digits.
        let v = l.split(": ").nth(1).unwrap();
        let (mantissa, exp) = v.split_once('e').unwrap();
        assert!(mantissa.len() == 8 && mantissa.as_bytes()[1] == b'.', "{l}");
        assert!(
            exp.parse::<i32>().is_ok() && v.parse::<f64>().is_ok(),
            "{l}"
        );
    }
}

// ---- 7. glTF normal maps and alpha masks, on generated files --------------------------------

/// A quad `center ± u ± v` (front face along u × v) with texture coordinates (0, 0) at
/// `center − u + v` and (1, 1) at `center + u − v` (glTF's v runs down the image, i.e. along
/// −v); `mirror` flips u.
struct Quad {
    center: Vec3,
    u: Vec3,
    v: Vec3,
    mirror: bool,
    material: usize,
}

/// Writes `name.gltf` + `name.bin` in `dir`: one mesh and node per quad, then `extra_nodes`;
/// `extra` is inserted as top-level JSON members (materials, textures, lights ...).
fn write_gltf(
    dir: &Path,
    name: &str,
    quads: &[Quad],
    extra: &str,
    extra_nodes: &[String],
) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut meshes, mut nodes) = (vec![], vec![], vec![], vec![]);
    let f = |x: f32| format!("{x}");
    for (i, q) in quads.iter().enumerate() {
        let n = q.u.cross(q.v).normalize();
        let p = [
            q.center - q.u - q.v,
            q.center + q.u - q.v,
            q.center + q.u + q.v,
            q.center - q.u + q.v,
        ];
        let mut uv = [
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ];
        if q.mirror {
            for t in &mut uv {
                t.x = 1.0 - t.x;
            }
        }
        let start = bin.len();
        for v in p {
            v.to_array()
                .iter()
                .for_each(|c| bin.extend(c.to_le_bytes()));
        }
        for _ in 0..4 {
            n.to_array()
                .iter()
                .for_each(|c| bin.extend(c.to_le_bytes()));
        }
        for t in uv {
            t.to_array()
                .iter()
                .for_each(|c| bin.extend(c.to_le_bytes()));
        }
        for k in [0u16, 1, 2, 0, 2, 3] {
            bin.extend(k.to_le_bytes());
        }
        for (off, len) in [(0, 48), (48, 48), (96, 32), (128, 12)] {
            views.push(format!(
                r#"{{"buffer":0,"byteOffset":{},"byteLength":{len}}}"#,
                start + off
            ));
        }
        let (lo, hi) = (
            p.iter().fold(p[0], |a, b| a.min(*b)),
            p.iter().fold(p[0], |a, b| a.max(*b)),
        );
        let a = 4 * i;
        accessors.push(format!(
            r#"{{"bufferView":{a},"componentType":5126,"count":4,"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}}"#,
            f(lo.x), f(lo.y), f(lo.z), f(hi.x), f(hi.y), f(hi.z)
        ));
        accessors.push(format!(
            r#"{{"bufferView":{},"componentType":5126,"count":4,"type":"VEC3"}}"#,
            a + 1
        ));
        accessors.push(format!(
            r#"{{"bufferView":{},"componentType":5126,"count":4,"type":"VEC2"}}"#,
            a + 2
        ));
        accessors.push(format!(
            r#"{{"bufferView":{},"componentType":5123,"count":6,"type":"SCALAR"}}"#,
            a + 3
        ));
        meshes.push(format!(
            r#"{{"primitives":[{{"attributes":{{"POSITION":{a},"NORMAL":{},"TEXCOORD_0":{}}},"indices":{},"material":{}}}]}}"#,
            a + 1, a + 2, a + 3, q.material
        ));
        nodes.push(format!(r#"{{"mesh":{i}}}"#));
    }
    nodes.extend(extra_nodes.iter().cloned());
    let all: Vec<String> = (0..nodes.len()).map(|i| i.to_string()).collect();
    std::fs::write(dir.join(format!("{name}.bin")), &bin).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},{extra},"scene":0,"scenes":[{{"nodes":[{}]}}],"nodes":[{}],"meshes":[{}],
        "buffers":[{{"uri":"{name}.bin","byteLength":{}}}],"bufferViews":[{}],"accessors":[{}]}}"#,
        all.join(","),
        nodes.join(","),
        meshes.join(","),
        bin.len(),
        views.join(","),
        accessors.join(",")
    );
    let path = dir.join(format!("{name}.gltf"));
    std::fs::write(&path, json).unwrap();
    path
}

/// Writes a `w` × `h` RGBA PNG.
fn write_png(path: &Path, w: u32, h: u32, texel: impl Fn(u32, u32) -> [u8; 4]) {
    let mut data = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            data.extend(texel(x, y));
        }
    }
    image::save_buffer(path, &data, w, h, image::ExtendedColorType::Rgba8).unwrap();
}

/// A directional light node whose light travels along `d` (the node's −Z).
fn sun_node(d: Vec3) -> String {
    let q = Quat::from_rotation_arc(Vec3::NEG_Z, d.normalize());
    format!(
        r#"{{"rotation":[{},{},{},{}],"extensions":{{"KHR_lights_punctual":{{"light":0}}}}}}"#,
        q.x, q.y, q.z, q.w
    )
}

const SUN: &str = r#""extensionsUsed":["KHR_lights_punctual"],"extensions":{"KHR_lights_punctual":{"lights":[{"type":"directional","intensity":3.0}]}}"#;

/// Planes facing +Z with constant normal maps: `m1 = (0.6, 0, 0.8)` (scale 1 and 0.5, and with
/// mirrored UVs) and `m2 = (0, 0.6, 0.8)`, each 2 × 2, centred at x = 0, 3, 6, 9.
fn normal_mapped_planes(dir: &Path, with_maps: bool) -> PathBuf {
    let enc = |m: Vec3| {
        let c = (m + 1.0) * 0.5 * 255.0;
        [c.x.round() as u8, c.y.round() as u8, c.z.round() as u8, 255]
    };
    write_png(&dir.join("m1.png"), 2, 2, |_, _| {
        enc(Vec3::new(0.6, 0.0, 0.8))
    });
    write_png(&dir.join("m2.png"), 2, 2, |_, _| {
        enc(Vec3::new(0.0, 0.6, 0.8))
    });
    let map = |t: usize, scale: f32| {
        if with_maps {
            format!(r#","normalTexture":{{"index":{t},"scale":{scale}}}"#)
        } else {
            String::new()
        }
    };
    let mat = |t, s| {
        format!(
            r#"{{"pbrMetallicRoughness":{{"metallicFactor":0}}{}}}"#,
            map(t, s)
        )
    };
    let extra = format!(
        r#"{SUN},"materials":[{},{},{}],"images":[{{"uri":"m1.png"}},{{"uri":"m2.png"}}],"textures":[{{"source":0}},{{"source":1}}]"#,
        mat(0, 1.0),
        mat(1, 1.0),
        mat(0, 0.5)
    );
    let q = |x: f32, mirror, material| Quad {
        center: Vec3::new(x, 0.0, 0.0),
        u: Vec3::X,
        v: Vec3::Y,
        mirror,
        material,
    };
    let quads = [
        q(0.0, false, 0),
        q(3.0, true, 0),
        q(6.0, false, 1),
        q(9.0, false, 2),
    ];
    let name = if with_maps { "normals" } else { "flat" };
    // The light travels toward -(0.6, 0, 0.8): it faces the tilted normal m1 head-on.
    write_gltf(
        dir,
        name,
        &quads,
        &extra,
        &[sun_node(-Vec3::new(0.6, 0.0, 0.8))],
    )
}

#[test]
fn normal_maps_tilt_the_shading_normal_in_the_uv_tangent_frame() {
    let dir = scratch("newcomer-normal-map");
    let path = normal_mapped_planes(&dir, true);
    let scene = veach::scene::load(&path, &Default::default()).unwrap();
    let traced = veach::TracedScene::new(scene).unwrap();
    let q = |v: f32| (((v + 1.0) * 0.5 * 255.0).round() / 255.0) * 2.0 - 1.0; // 8-bit texel
    let m1 = Vec3::new(q(0.6), q(0.0), q(0.8));
    let m2 = Vec3::new(q(0.0), q(0.6), q(0.8));
    for (x, want) in [
        // Tangent = ∂p/∂u = +X, bitangent = "up" in the image = +Y, normal +Z.
        (0.0, m1),
        // Mirrored u: the tangent is -X, the bitangent stays +Y.
        (3.0, Vec3::new(-m1.x, m1.y, m1.z)),
        (6.0, m2),
        // scale 0.5 halves the map's x and y.
        (9.0, Vec3::new(0.5 * m1.x, 0.5 * m1.y, m1.z)),
    ] {
        for (dx, dy) in [(0.3, -0.2), (-0.6, 0.7)] {
            let hit = traced
                .intersect(Vec3::new(x + dx, dy, 2.0), Vec3::NEG_Z)
                .unwrap();
            let ns = traced.surface(&hit).ns;
            assert!(
                (ns - want.normalize()).length() < 1e-3,
                "plane at x = {x}: {ns} vs {}",
                want.normalize()
            );
        }
    }
    // Rendered: facing the light, the mapped plane is brighter than the same plane without
    // its map (cos θ = 1 instead of 0.8 for the diffuse part).
    let flat = normal_mapped_planes(&dir, false);
    let mut pixel = Vec::new();
    for p in [&path, &flat] {
        let exr = dir.join("n.exr");
        ok(veach()
            .arg("render")
            .arg(p)
            .args([
                "--look-at",
                "0,0,3:0,0,0",
                "--fov",
                "10",
                "--width",
                "8",
                "--height",
                "8",
                "--spp",
                "4",
                "-q",
                "-o",
            ])
            .arg(&exr));
        pixel.push(window(&read_exr(&exr), 4, 4, 1).x);
    }
    assert!(pixel[0] > 1.15 * pixel[1], "{pixel:?}");
}

/// A 4 × 4 floor (y = 0, grey) under a 2 × 2 quad at y = 1 whose base-colour texture has a
/// checkerboard alpha (4 × 4 texels, nearest filtering), alphaMode MASK, and a sun whose light
/// travels along `sun`.
fn masked_quad(dir: &Path, mask: bool, sun: Vec3) -> PathBuf {
    write_png(&dir.join("checker.png"), 4, 4, |x, y| {
        [255, 255, 255, if (x + y) % 2 == 0 { 255 } else { 0 }]
    });
    let alpha = if mask {
        r#","alphaMode":"MASK","alphaCutoff":0.5"#
    } else {
        ""
    };
    let extra = format!(
        r#"{SUN},"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.8,0.8,0.8,1],"metallicFactor":0}}}},
        {{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}},"metallicFactor":0}},"doubleSided":true{alpha}}}],
        "images":[{{"uri":"checker.png"}}],"samplers":[{{"magFilter":9728,"minFilter":9728}}],"textures":[{{"source":0,"sampler":0}}]"#
    );
    let quads = [
        Quad {
            center: Vec3::ZERO,
            u: 2.0 * Vec3::X,
            v: -2.0 * Vec3::Z,
            mirror: false,
            material: 0,
        },
        Quad {
            center: Vec3::Y,
            u: Vec3::X,
            v: Vec3::NEG_Z,
            mirror: false,
            material: 1,
        },
    ];
    write_gltf(
        dir,
        if mask { "masked" } else { "opaque" },
        &quads,
        &extra,
        &[sun_node(sun)],
    )
}

/// Whether texel (i, j) of the checker is opaque; the quad's (u, v) = ((x + 1)/2, (z + 1)/2).
fn solid_at(x: f32, z: f32) -> bool {
    let (i, j) = (
        ((x + 1.0) * 2.0).floor() as i32,
        ((z + 1.0) * 2.0).floor() as i32,
    );
    (i + j) % 2 == 0
}

#[test]
fn alpha_masks_cut_holes_for_camera_and_shadow_rays() {
    let dir = scratch("newcomer-alpha");
    let load = |p: &Path| {
        veach::TracedScene::new(veach::scene::load(p, &Default::default()).unwrap()).unwrap()
    };
    let masked = load(&masked_quad(&dir, true, Vec3::NEG_Y));
    let opaque = load(&masked_quad(&dir, false, Vec3::NEG_Y));
    assert!(masked.has_cut_outs() && !opaque.has_cut_outs());
    let (mut holes, mut solid) = (0, 0);
    for i in 0..4 {
        for j in 0..4 {
            let (x, z) = (-1.0 + (i as f32 + 0.5) * 0.5, -1.0 + (j as f32 + 0.5) * 0.5);
            let want = solid_at(x, z);
            // A camera ray from above hits the quad (t = 2) or, through a hole, the floor (t = 3).
            let hit = masked.intersect(Vec3::new(x, 3.0, z), Vec3::NEG_Y).unwrap();
            assert!(
                (hit.t - if want { 2.0 } else { 3.0 }).abs() < 1e-4,
                "({x}, {z}): t {}",
                hit.t
            );
            // A shadow ray from the floor up is blocked only by the opaque texels.
            let from = Vec3::new(x, 1e-3, z);
            assert_eq!(masked.occluded(from, Vec3::Y, 10.0), want, "({x}, {z})");
            // Without MASK the quad is opaque everywhere.
            assert!(opaque.occluded(from, Vec3::Y, 10.0));
            assert!(
                (opaque
                    .intersect(Vec3::new(x, 3.0, z), Vec3::NEG_Y)
                    .unwrap()
                    .t
                    - 2.0)
                    .abs()
                    < 1e-4
            );
            if want { solid += 1 } else { holes += 1 }
        }
    }
    assert_eq!((holes, solid), (8, 8));

    // Rendered from above, with the light coming in at 45° from +X: the quad's shadow falls on
    // the floor 1 to the left; where it is not under the quad (x in (-2, -1)), it is a
    // checkerboard of lit and shadowed squares. Without MASK that strip is all in shadow.
    let sun = Vec3::new(-1.0, -1.0, 0.0);
    for (mask, want_lit) in [(true, true), (false, false)] {
        let exr = dir.join("shadow.exr");
        ok(veach()
            .arg("render")
            .arg(masked_quad(&dir, mask, sun))
            .args([
                "--look-at",
                "0,6,0:0,0,0:0,0,-1",
                "--fov",
                "50",
                "--width",
                "64",
                "--height",
                "64",
                "--spp",
                "2",
                "-q",
                "-o",
            ])
            .arg(&exr));
        let img = read_exr(&exr);
        let half = 6.0 * 25f32.to_radians().tan();
        let (mut lit, mut dark) = (0, 0);
        for py in 0..64 {
            for px in 0..64 {
                // Pixel centre → floor point (image right = +X, image down = +Z).
                let x = (2.0 * (px as f32 + 0.5) / 64.0 - 1.0) * half;
                let z = (2.0 * (py as f32 + 0.5) / 64.0 - 1.0) * half;
                let frac = |t: f32| (t * 2.0).rem_euclid(1.0);
                // The strip, away from texel edges (the shadow of texel edges).
                let inner =
                    (0.15..0.85).contains(&frac(x + 1.0)) && (0.15..0.85).contains(&frac(z + 1.0));
                // Camera rays to x < -1.2 pass beside the quad (x · 5/6 < -1 at y = 1).
                if x > -1.9 && x < -1.25 && z > -0.9 && z < 0.9 && inner {
                    let v = img.pixels[py * 64 + px];
                    // The shadow caster of floor point (x, z) is the quad point (x + 1, z).
                    let expect_lit = !solid_at(x + 1.0, z);
                    if v.max_element() > 0.0 {
                        lit += 1;
                        assert!(mask && expect_lit, "lit at ({x}, {z})");
                    } else {
                        dark += 1;
                        assert!(!mask || !expect_lit, "dark at ({x}, {z})");
                    }
                }
            }
        }
        assert!(dark > 20, "{dark} dark");
        assert_eq!(lit > 20, want_lit, "mask {mask}: {lit} lit, {dark} dark");
    }
}

// ---- 8. The library in one call --------------------------------------------------------------

#[test]
fn render_file_is_the_common_case_in_one_call() {
    let options = veach::RenderOptions {
        width: 16,
        spp: 2,
        ..Default::default()
    };
    let image = veach::render_file(khronos(BOX), &options).unwrap();
    assert_eq!((image.width, image.height, image.spp), (16, 12, 2));
    assert!(image.pixels.iter().all(|p| p.is_finite()));
    let dir = scratch("newcomer-library");
    image.save(dir.join("box.png")).unwrap();
    image.save(dir.join("box.exr")).unwrap();
    assert_eq!(read_exr(&dir.join("box.exr")).pixels, image.pixels);
    assert!(matches!(
        image.save(dir.join("box.tif")),
        Err(veach::Error::UnknownImageFormat { .. })
    ));
    assert!(matches!(
        veach::render_file(khronos("Box"), &options),
        Err(veach::Error::Directory { .. })
    ));
    // The same image as the command line's.
    let exr = dir.join("cli.exr");
    ok(veach()
        .args([
            "render",
            &khronos(BOX),
            "--width",
            "16",
            "--spp",
            "2",
            "-q",
            "-o",
        ])
        .arg(&exr));
    assert_eq!(read_exr(&exr).pixels, image.pixels);
}
