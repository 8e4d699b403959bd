//! The `veach` command line, end to end.

use std::path::PathBuf;
use std::process::Command;

fn veach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_veach"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn asset(path: &str) -> String {
    format!("{}/assets/{path}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn render_writes_a_readable_exr_and_png() {
    let dir = scratch("cli-render");
    let (exr, png) = (dir.join("out.exr"), dir.join("out.png"));
    let out = veach()
        .args([
            "render",
            &asset("veach-mis/scene.toml"),
            "--width",
            "32",
            "--height",
            "18",
            "--spp",
            "2",
            "-q",
        ])
        .args(["--aov", "techniques,variance", "-o"])
        .arg(&exr)
        .arg("--png")
        .arg(&png)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("0 non-finite"), "{stderr}");
    let img = veach::image_io::read_exr(&exr).unwrap();
    assert_eq!((img.width, img.height), (32, 18));
    assert!(img.pixels.iter().all(|p| p.is_finite()));
    assert!(
        img.pixels.iter().any(|p| p.max_element() > 0.0),
        "a black image"
    );
    let png = image::open(&png).unwrap();
    assert_eq!((png.width(), png.height()), (32, 18));
    // No temporary files are left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());

    // compare: an image against itself is exact.
    let cmp = veach().arg("compare").arg(&exr).arg(&exr).output().unwrap();
    let text = String::from_utf8_lossy(&cmp.stdout);
    assert!(
        cmp.status.success(),
        "{}",
        String::from_utf8_lossy(&cmp.stderr)
    );
    assert!(text.contains("rel_mse: 0.000000e0"), "{text}");
}

#[test]
fn bad_input_is_one_clear_line_and_a_failure() {
    let dir = scratch("cli-bad");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[camera]\neye = [0, 0, 1]\nbogus_key = 3\n").unwrap();
    let missing = dir.join("missing.gltf");
    for (scene, needle) in [(&missing, "missing.gltf"), (&bad, "bad.toml")] {
        let out = veach()
            .arg("render")
            .arg(scene)
            .arg("-o")
            .arg(dir.join("x.exr"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert!(
            stderr.contains(needle) && stderr.contains("error"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!dir.join("x.exr").exists());
    }
    let out = veach()
        .args([
            "render",
            &asset("veach-mis/scene.toml"),
            "-o",
            "/nonexistent-dir/x.exr",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent-dir"));
}

#[test]
fn compare_refuses_images_of_different_size() {
    let dir = scratch("cli-compare");
    let (a, b) = (dir.join("a.exr"), dir.join("b.exr"));
    for (p, w) in [(&a, "8"), (&b, "9")] {
        let out = veach()
            .args([
                "render",
                &asset("veach-mis/scene.toml"),
                "--width",
                w,
                "--height",
                "4",
                "--spp",
                "1",
                "-q",
                "-o",
            ])
            .arg(p)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = veach().arg("compare").arg(&a).arg(&b).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("differ in size"));
}

#[test]
fn debug_sample_replays_one_sample_and_writes_nothing() {
    let dir = scratch("cli-debug");
    let out = veach()
        .args([
            "render",
            &asset("veach-mis/scene.toml"),
            "--width",
            "32",
            "--height",
            "18",
            "--debug-sample",
            "16,9,3",
            "-o",
        ])
        .arg(dir.join("never.exr"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("pixel (16, 9) sample 3") && text.contains("sample value:"),
        "{text}"
    );
    assert!(!dir.join("never.exr").exists());
    let bad = veach()
        .args([
            "render",
            &asset("veach-mis/scene.toml"),
            "--width",
            "8",
            "--height",
            "8",
            "--debug-sample",
            "9,0,0",
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_after_the_pass_and_writes_what_was_rendered() {
    let dir = scratch("cli-interrupt");
    let exr = dir.join("partial.exr");
    let _ = std::fs::remove_file(&exr);
    let child = veach()
        .args([
            "render",
            &asset("veach-mis/scene.toml"),
            "--width",
            "64",
            "--height",
            "36",
            "--spp",
            "1000000",
            "-q",
            "-o",
        ])
        .arg(&exr)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let img = veach::image_io::read_exr(&exr).unwrap();
    assert_eq!((img.width, img.height), (64, 36));
    assert!(img.pixels.iter().all(|p| p.is_finite()));
    // The summary reports how many whole passes were rendered: fewer than asked.
    assert!(!stderr.contains(" 1000000 spp"), "{stderr}");
}

#[test]
fn optimal_mis_renders_with_independent_samples_and_refuses_what_it_cannot_do() {
    let dir = scratch("cli-optimal");
    let out_path = dir.join("optimal.exr");
    let scene = asset("veach-mis/scene.toml");
    let common = [
        "--width", "32", "--height", "18", "--spp", "8", "--mis", "optimal",
    ];
    let out = veach()
        .args(["render", &scene])
        .args(common)
        .arg("-o")
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let attrs = veach::image_io::read_exr_channels(&out_path)
        .unwrap()
        .attributes;
    assert_eq!(attrs["veach.sampler"], "independent");
    assert_eq!(attrs["veach.strategy"], "multi Optimal 1+1");
    let img = veach::image_io::read_exr(&out_path).unwrap();
    assert!(img.pixels.iter().all(|p| p.is_finite()));
    for (extra, needle) in [
        (&["--integrator", "path"][..], "--integrator path"),
        (&["--one-sample"][..], "--one-sample"),
        (&["--part", "0/2"][..], "--part"),
        (&["--aov", "variance"][..], "variance"),
    ] {
        let out = veach()
            .args(["render", &scene])
            .args(common)
            .args(extra)
            .arg("-o")
            .arg(dir.join("refused.exr"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{extra:?} accepted");
        assert!(
            stderr.contains(needle) && stderr.contains("optimal"),
            "{stderr}"
        );
    }
    assert!(!dir.join("refused.exr").exists());
}

/// Writes a `w × h` OpenEXR image of constant radiance `c`.
fn write_constant_exr(path: &std::path::Path, w: usize, h: usize, c: f32) {
    use exr::prelude::*;
    Image::from_channels((w, h), SpecificChannels::rgb(|_: Vec2<usize>| (c, c, c)))
        .write()
        .to_file(path)
        .unwrap();
}

/// `--env` against a TOML file's `[environment]`: the table lights the scene; `--env` replaces
/// it (with a warning, and the table's file unread), its `--env-intensity` applying to the
/// command line's map; `--env-intensity` without `--env` is refused. A scene of nothing but the
/// environment, so that every camera ray escapes and each pixel is the map's constant radiance.
#[test]
fn env_flag_replaces_the_toml_environment() {
    let dir = scratch("cli-env");
    std::fs::create_dir_all(dir.join("maps")).unwrap();
    write_constant_exr(&dir.join("maps/one.exr"), 16, 8, 1.0);
    write_constant_exr(&dir.join("four.exr"), 16, 8, 4.0);
    let scene = dir.join("env.toml");
    let camera = "[camera]\neye = [0, 0, 0]\ntarget = [1, 0, 0]\n\n";
    std::fs::write(
        &scene,
        format!("{camera}[environment]\nfile = \"maps/one.exr\"\nintensity = 0.5\n"),
    )
    .unwrap();
    let render = |extra: &[&str]| {
        let exr = dir.join("out.exr");
        let _ = std::fs::remove_file(&exr);
        let out = veach()
            .arg("render")
            .arg(&scene)
            .args(["--width", "8", "--height", "4", "--spp", "1", "-q", "-o"])
            .arg(&exr)
            .args(extra)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        if !out.status.success() {
            return (None, stderr);
        }
        let img = veach::image_io::read_exr(&exr).unwrap();
        let mean = img.pixels.iter().map(|p| p.x as f64).sum::<f64>() / img.pixels.len() as f64;
        (Some(mean), stderr)
    };
    // The file's own table: 1 × its intensity 0.5, the map relative to the TOML file.
    let (mean, stderr) = render(&[]);
    assert_eq!(mean, Some(0.5), "{stderr}");
    // --env replaces it; --env-intensity scales --env's map, not the table's.
    let four = dir.join("four.exr");
    let four = four.to_str().unwrap();
    let (mean, stderr) = render(&["--env", four]);
    assert_eq!(mean, Some(4.0), "{stderr}");
    assert!(
        stderr.contains("replaces the scene's own environment"),
        "{stderr}"
    );
    let (mean, stderr) = render(&["--env", four, "--env-intensity", "0.25"]);
    assert_eq!(mean, Some(1.0), "{stderr}");
    // A table whose map is missing: an error at its line naming the map, unless --env
    // replaces the table.
    std::fs::write(
        &scene,
        format!("{camera}[environment]\nfile = \"maps/gone.exr\"\n"),
    )
    .unwrap();
    let (mean, stderr) = render(&[]);
    assert_eq!(mean, None);
    assert!(
        stderr.contains("env.toml:6:8") && stderr.contains("gone.exr"),
        "{stderr}"
    );
    let (mean, stderr) = render(&["--env", four]);
    assert_eq!(mean, Some(4.0), "{stderr}");
    // --env-intensity or --env-rotation alone would silently do nothing: refused (on a scene
    // that renders without them).
    std::fs::write(
        &scene,
        format!("{camera}[environment]\nfile = \"maps/one.exr\"\n"),
    )
    .unwrap();
    assert_eq!(render(&[]).0, Some(1.0));
    for flag in ["--env-intensity", "--env-rotation"] {
        let (mean, stderr) = render(&[flag, "2"]);
        assert_eq!(mean, None, "{flag}");
        assert!(stderr.contains("--env <ENV>"), "{flag}: {stderr}");
    }
}

/// Output into a closed pipe (`veach compare A B | head -1`, `veach info … | head`) is dropped
/// quietly: status 0 and no panic (`println!` panics on EPIPE, as Rust ignores SIGPIPE).
#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    let dir = scratch("cli-pipe");
    let exr = dir.join("a.exr");
    write_constant_exr(&exr, 8, 4, 0.5);
    let scene = asset("veach-mis/scene.toml");
    let exr = exr.to_string_lossy().into_owned();
    for args in [
        vec!["compare", exr.as_str(), exr.as_str()],
        vec!["info", scene.as_str()],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        // Closed before the child writes anything: every write fails with EPIPE.
        drop(reader);
        let out = veach()
            .args(&args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}
