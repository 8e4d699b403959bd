//! The scene loaders on bad input (issue 7, items 3 and 4).
//!
//! Every file under `tests/data/bad-input/` — the tinyobjloader regression models, the
//! glTF-Validator test corpus (mostly invalid on purpose) and veach's own cases, among them the
//! inputs the fuzz targets in `fuzz/` found — and the inputs generated below must either load
//! into a valid scene that renders an 8 × 8 image without a non-finite pixel, or fail with an
//! error whose message names the file and says what is wrong. No input may make a loader panic
//! (a panic hook counts every panic, also those a loader catches itself) or take a second.
//! Files that are not scenes (`.mtl`, `.bin`, `.json`, images, licenses) must be refused as an
//! unknown format.
//!
//! Run with `--nocapture` to see the summary (files, loaded, refused, slowest).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use glam::Vec3;
use veach::TracedScene;
use veach::integrator::{PinholeCamera, RenderSettings, Strategy, WeightKind, render_strategy};
use veach::lights::Light;
use veach::sampling::SamplerKind;
use veach::scene::{LoadOptions, Scene, SceneError, load};

/// A hang guard for one load, not a speed assertion (speed is measured in `cargo bench`, and
/// wall time on a shared CI machine varies by 10×): every file here loads in milliseconds,
/// so only a hang or work that grows with a declared size rather than with the file (an
/// accidental O(n²) over 10⁶ vertices takes hours) reaches it. The bounds on that work are
/// asserted by what the loader refuses and the message it gives (the amplification tests).
const MAX_LOAD: Duration = Duration::from_secs(30);
/// The same guard for the BVH build and the 8 × 8 render of a loaded scene.
const MAX_RENDER: Duration = Duration::from_secs(60);

const SCENE_EXTENSIONS: &[&str] = &["gltf", "glb", "obj", "toml"];

// ---- panic accounting ------------------------------------------------------------------------

/// Every panic of the process since the hook was installed, including those that a loader
/// catches itself (`catch_unwind` around the `gltf` and `tobj` crates) and turns into an error.
static PANICS: AtomicUsize = AtomicUsize::new(0);
static PANIC_MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn install_panic_counter() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICS.fetch_add(1, Ordering::SeqCst);
            if let Ok(mut m) = PANIC_MESSAGES.lock() {
                m.push(info.to_string());
            }
            default(info);
        }));
    });
}

fn sky() -> LoadOptions {
    LoadOptions {
        sky: Some(Vec3::splat(0.5)),
        ..Default::default()
    }
}

// ---- checking one load ---------------------------------------------------------------------

/// What loading one file gave.
#[derive(Debug)]
enum Outcome {
    /// Loaded, valid, and rendered (or cleanly refused by `TracedScene::new`: `untraceable`).
    Loaded {
        triangles: usize,
        degenerate: usize,
        warnings: Vec<String>,
        untraceable: Option<String>,
    },
    /// A clean error (its message).
    Refused(String),
}

#[derive(Debug)]
struct Report {
    path: PathBuf,
    load_time: Duration,
    render_time: Duration,
    /// Panics seen by the hook while loading and rendering (caught or not).
    panics: usize,
    /// Whether a panic escaped `veach::scene::load` (or the render) to this test.
    escaped: bool,
    outcome: Outcome,
    /// Everything that is wrong: a panic, a slow load, an invalid scene, an error that does
    /// not name the file, a non-finite pixel.
    problems: Vec<String>,
}

/// Loads `path` under `catch_unwind`, times it, and checks the outcome: a valid scene that
/// renders, or an error that names the file.
fn check(path: &Path, options: &LoadOptions) -> Report {
    install_panic_counter();
    let before = PANICS.load(Ordering::SeqCst);
    let mut problems = Vec::new();
    let t0 = Instant::now();
    let result = std::panic::catch_unwind(|| load(path, options));
    let load_time = t0.elapsed();
    if load_time > MAX_LOAD {
        problems.push(format!("load took {load_time:?} (limit {MAX_LOAD:?})"));
    }
    let mut render_time = Duration::ZERO;
    let mut escaped = false;
    let outcome = match result {
        Err(_) => {
            escaped = true;
            problems.push("veach::scene::load panicked".to_owned());
            Outcome::Refused("<panic>".to_owned())
        }
        Ok(Err(e)) => {
            problems.extend(error_problems(path, &e));
            Outcome::Refused(e.to_string())
        }
        Ok(Ok(scene)) => {
            problems.extend(scene_problems(&scene));
            let (triangles, degenerate) = (scene.triangles.len(), scene.stats.degenerate_triangles);
            let warnings = scene.stats.warnings.clone();
            let t1 = Instant::now();
            let rendered = std::panic::catch_unwind(|| render_8x8(scene));
            render_time = t1.elapsed();
            if render_time > MAX_RENDER {
                problems.push(format!("BVH + render took {render_time:?}"));
            }
            let untraceable = match rendered {
                Err(_) => {
                    escaped = true;
                    problems.push("rendering panicked".to_owned());
                    None
                }
                Ok(Err(p)) => {
                    problems.push(p);
                    None
                }
                Ok(Ok(u)) => u,
            };
            Outcome::Loaded {
                triangles,
                degenerate,
                warnings,
                untraceable,
            }
        }
    };
    let panics = PANICS.load(Ordering::SeqCst) - before;
    if panics > 0 && !escaped {
        problems.push(format!(
            "{panics} panic(s) inside the loader (caught by it and turned into an error)"
        ));
    }
    Report {
        path: path.to_owned(),
        load_time,
        render_time,
        panics,
        escaped,
        outcome,
        problems,
    }
}

/// What is wrong with an error for `path`: its message must contain the file name and say
/// something after it.
fn error_problems(path: &Path, e: &SceneError) -> Vec<String> {
    let msg = e.to_string();
    let file = path.file_name().unwrap().to_string_lossy();
    let mut p = Vec::new();
    if !msg.contains(file.as_ref()) {
        p.push(format!("error does not name the file {file:?}: {msg}"));
    }
    let what = msg.rsplit_once(file.as_ref()).map_or("", |(_, w)| w);
    if what.trim_start_matches([':', ' ']).len() < 5 {
        p.push(format!("error does not say what is wrong: {msg}"));
    }
    if msg.contains('\n') {
        p.push(format!("error is not on one line: {msg:?}"));
    }
    p
}

/// What is wrong with a loaded scene: non-finite or inconsistent data, indices out of range.
fn scene_problems(s: &Scene) -> Vec<String> {
    let mut p = Vec::new();
    let mut bad = |m: String| {
        if p.len() < 8 {
            p.push(m);
        }
    };
    if s.triangles.len() != s.triangle_info.len() {
        bad(format!(
            "{} triangles but {} triangle infos",
            s.triangles.len(),
            s.triangle_info.len()
        ));
    }
    let (nm, nl, nt) = (s.materials.len(), s.lights.len(), s.textures.len());
    for (i, (t, info)) in s.triangles.iter().zip(&s.triangle_info).enumerate() {
        if !t.iter().all(|v| v.is_finite()) {
            bad(format!("triangle {i} is not finite: {t:?}"));
        }
        if !info.normals.iter().all(|n| n.is_finite()) {
            bad(format!("triangle {i} has non-finite normals"));
        }
        if !info.uvs.iter().flatten().all(|uv| uv.is_finite()) {
            bad(format!("triangle {i} has non-finite texture coordinates"));
        }
        if info.material as usize >= nm {
            bad(format!("triangle {i}: material {} of {nm}", info.material));
        }
        if let Some(l) = info.light {
            if !matches!(s.lights.get(l as usize), Some(Light::Triangle(_))) {
                bad(format!("triangle {i}: light {l} is not a triangle light"));
            }
        }
    }
    for (i, sp) in s.spheres.iter().enumerate() {
        if !(sp.center.is_finite() && sp.radius.is_finite() && sp.radius > 0.0) {
            bad(format!("sphere {i} is invalid: {sp:?}"));
        }
        if sp.material as usize >= nm {
            bad(format!("sphere {i}: material {} of {nm}", sp.material));
        }
        if let Some(l) = sp.light {
            if !matches!(s.lights.get(l as usize), Some(Light::Sphere(_))) {
                bad(format!("sphere {i}: light {l} is not a sphere light"));
            }
        }
    }
    for (i, m) in s.materials.iter().enumerate() {
        for b in [&m.base_color_texture, &m.metallic_roughness_texture]
            .into_iter()
            .flatten()
        {
            if b.texture as usize >= nt || b.tex_coord > 1 {
                bad(format!("material {i}: texture binding {b:?} of {nt}"));
            }
        }
    }
    for (i, l) in s.lights.iter().enumerate() {
        let w = l.power();
        if !(w.is_finite() && w >= 0.0) {
            bad(format!("light {i} has power {w}"));
        }
    }
    if nl == 0 {
        bad("no light although a sky was requested".to_owned());
    }
    if s.cameras.is_empty() {
        bad("no camera".to_owned());
    }
    for c in &s.cameras {
        if !(c.position.is_finite() && c.forward.is_finite() && c.up.is_finite()) {
            bad(format!("camera {:?} is not finite", c.name));
        }
    }
    if !(s.bounds.0.is_finite() && s.bounds.1.is_finite()) {
        bad(format!("bounds are not finite: {:?}", s.bounds));
    }
    p
}

/// Traces the scene from its first camera into an 8 × 8 image. `Ok(Some(why))` if
/// `TracedScene::new` cleanly refuses it, `Err` if a pixel is not finite.
fn render_8x8(scene: Scene) -> Result<Option<String>, String> {
    let cam = scene.cameras[0].clone();
    let camera = PinholeCamera::new(cam.position, cam.forward, cam.up, cam.yfov)
        .ok_or_else(|| format!("camera {cam:?} is not accepted by PinholeCamera"))?;
    let traced = match TracedScene::new(scene) {
        Ok(t) => t,
        Err(e) => return Ok(Some(e.to_string())),
    };
    let settings = RenderSettings {
        sampler: SamplerKind::default(),
        width: 8,
        height: 8,
        spp: 4,
        pass_spp: 4,
        seed: 7,
        time_limit: None,
        ..Default::default()
    };
    let strategy = Strategy::Multi {
        weight: WeightKind::Balance,
        light_samples: 1,
        bsdf_samples: 1,
    };
    let film = render_strategy(&traced, &camera, strategy, &settings, None, &|_| {});
    if film.nonfinite() != 0 {
        return Err(format!("{} non-finite samples", film.nonfinite()));
    }
    if let Some(px) = film.mean().iter().find(|c| !c.is_finite()) {
        return Err(format!("non-finite pixel {px}"));
    }
    Ok(None)
}

// ---- the corpus ----------------------------------------------------------------------------

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad-input")
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn extension(p: &Path) -> String {
    p.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default()
}

/// `numErrors` of the glTF-Validator report next to a glTF file, if there is one.
fn validator_errors(p: &Path) -> Option<usize> {
    let mut r = p.as_os_str().to_owned();
    r.push(".report.json");
    let text = std::fs::read_to_string(r).ok()?;
    let (_, rest) = text.split_once("\"numErrors\":")?;
    rest.trim_start()
        .split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()
}

#[test]
fn every_file_of_the_corpus_loads_or_is_refused_cleanly() {
    let mut files = Vec::new();
    walk(&corpus_dir(), &mut files);
    assert!(
        files.len() > 800,
        "corpus incomplete: {} files",
        files.len()
    );
    let options = sky();
    let mut reports = Vec::new();
    let mut other = 0usize;
    let mut problems = Vec::new();
    let start = Instant::now();
    for f in &files {
        let ext = extension(f);
        let r = check(f, &options);
        if !SCENE_EXTENSIONS.contains(&ext.as_str()) {
            // Not a scene: must be refused as such, by its extension.
            other += 1;
            let ok =
                matches!(&r.outcome, Outcome::Refused(m) if m.contains("unknown scene format"));
            if !ok {
                problems.push(format!(
                    "{}: expected an unknown-format error, got {:?}",
                    f.display(),
                    r.outcome
                ));
            }
        }
        for p in &r.problems {
            problems.push(format!("{}: {p}", f.display()));
        }
        if SCENE_EXTENSIONS.contains(&ext.as_str()) {
            reports.push(r);
        }
    }
    let total = start.elapsed();

    let loaded: Vec<&Report> = reports
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Loaded { .. }))
        .collect();
    let refused = reports.len() - loaded.len();
    let untraceable = loaded
        .iter()
        .filter(|r| {
            matches!(
                r.outcome,
                Outcome::Loaded {
                    untraceable: Some(_),
                    ..
                }
            )
        })
        .count();
    let with_triangles = loaded
        .iter()
        .filter(|r| matches!(r.outcome, Outcome::Loaded { triangles, .. } if triangles > 0))
        .count();
    let dropped: usize = loaded
        .iter()
        .map(|r| match r.outcome {
            Outcome::Loaded { degenerate, .. } => degenerate,
            _ => 0,
        })
        .sum();
    let panics: usize = reports.iter().map(|r| r.panics).sum();
    let escaped = reports.iter().filter(|r| r.escaped).count();
    let slowest = reports.iter().max_by_key(|r| r.load_time).unwrap();
    let slowest_render = reports.iter().max_by_key(|r| r.render_time).unwrap();
    let rel = |p: &Path| {
        p.strip_prefix(corpus_dir())
            .unwrap_or(p)
            .display()
            .to_string()
    };
    println!(
        "bad-input corpus: {} files: {} scene files ({} loaded — {} with triangles, {} \
         dropped degenerate triangles, {} untraceable — and {} refused), {} other files \
         refused as unknown formats; {} panics ({} escaped); slowest load {:.1} ms ({}), \
         slowest BVH + 8x8 render {:.1} ms ({}); all files in {:.2} s",
        files.len(),
        reports.len(),
        loaded.len(),
        with_triangles,
        dropped,
        untraceable,
        refused,
        other,
        panics,
        escaped,
        slowest.load_time.as_secs_f64() * 1e3,
        rel(&slowest.path),
        slowest_render.render_time.as_secs_f64() * 1e3,
        rel(&slowest_render.path),
        total.as_secs_f64()
    );
    // Files that glTF-Validator finds valid but veach refuses (for information: an asset can
    // be valid and still need something veach does not do, such as a required extension).
    let mut valid_refused = Vec::new();
    for r in &reports {
        if let (Outcome::Refused(m), Some(0)) = (&r.outcome, validator_errors(&r.path)) {
            valid_refused.push(format!("  {}: {m}", rel(&r.path)));
        }
    }
    println!(
        "{} files that glTF-Validator reports without errors are refused by veach:",
        valid_refused.len()
    );
    for l in &valid_refused {
        println!("{l}");
    }
    if let Ok(m) = PANIC_MESSAGES.lock() {
        for msg in m.iter().take(20) {
            println!("panic: {msg}");
        }
    }
    assert!(
        problems.is_empty(),
        "{} problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

// ---- generated bad inputs ------------------------------------------------------------------

/// A fresh scratch directory under the target's temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("bad-input")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Asserts that `path` is refused cleanly (see [`check`]) with a message containing each of
/// `needles`; returns the message.
#[track_caller]
/// Loads `path` without a sky: since veach-scene warns instead of refusing a scene without
/// lights, it must load with no light and a warning that says so.
fn loads_unlit(path: &Path) {
    let scene = load(path, &LoadOptions::default())
        .unwrap_or_else(|e| panic!("{}: refused: {e}", path.display()));
    assert!(
        scene.lights.is_empty(),
        "{}: {:?}",
        path.display(),
        scene.lights
    );
    assert!(
        scene.stats.warnings.iter().any(|w| w.contains("no light")),
        "{}: no warning about the missing light: {:?}",
        path.display(),
        scene.stats.warnings
    );
}

fn refused(path: &Path, options: &LoadOptions, needles: &[&str]) -> String {
    let r = check(path, options);
    assert!(
        r.problems.is_empty(),
        "{}: {:?}",
        path.display(),
        r.problems
    );
    let Outcome::Refused(msg) = r.outcome else {
        panic!("{}: expected an error, got {:?}", path.display(), r.outcome);
    };
    for n in needles {
        assert!(msg.contains(n), "{}: {msg:?} lacks {n:?}", path.display());
    }
    msg
}

/// Asserts that `path` loads into a valid scene that renders (see [`check`]); returns
/// (triangles, dropped degenerate triangles, warnings).
#[track_caller]
fn loaded(path: &Path, options: &LoadOptions) -> (usize, usize, Vec<String>) {
    let r = check(path, options);
    assert!(
        r.problems.is_empty(),
        "{}: {:?}",
        path.display(),
        r.problems
    );
    match r.outcome {
        Outcome::Loaded {
            triangles,
            degenerate,
            warnings,
            untraceable: None,
        } => (triangles, degenerate, warnings),
        o => panic!(
            "{}: expected a scene that renders, got {o:?}",
            path.display()
        ),
    }
}

/// The binary data of a triangle mesh: positions (VEC3 f32) then u16 indices, padded to 4.
fn mesh_bin(positions: &[[f32; 3]], indices: &[u16]) -> Vec<u8> {
    let mut b = Vec::new();
    for v in positions.iter().flatten() {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for i in indices {
        b.extend_from_slice(&i.to_le_bytes());
    }
    while b.len() % 4 != 0 {
        b.push(0);
    }
    b
}

/// A glTF document with one indexed triangle mesh, emissive, read from buffer 0 described by
/// `buffer` (the JSON members of `buffers[0]`). `n_pos` positions, `n_idx` indices.
fn mesh_gltf(buffer: &str, n_pos: u64, n_idx: u64) -> String {
    let pos_len = 12 * n_pos;
    let idx_len = 2 * n_idx;
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
"nodes":[{{"mesh":0}}],
"materials":[{{"emissiveFactor":[1,1,1]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"material":0}}]}}],
"buffers":[{{{buffer}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pos_len}}},
               {{"buffer":0,"byteOffset":{pos_len},"byteLength":{idx_len}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n_pos},"type":"VEC3"}},
             {{"bufferView":1,"componentType":5123,"count":{n_idx},"type":"SCALAR"}}]}}"#
    )
}

/// `mesh_gltf` with its buffer as a base64 `data:` URI.
fn embedded_gltf(positions: &[[f32; 3]], indices: &[u16]) -> String {
    let bin = mesh_bin(positions, indices);
    let buffer = format!(
        r#""byteLength":{},"uri":"data:application/octet-stream;base64,{}""#,
        bin.len(),
        base64(&bin)
    );
    mesh_gltf(&buffer, positions.len() as u64, indices.len() as u64)
}

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A GLB container (glTF 2.0 §4.4) of a JSON chunk and a BIN chunk.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
    out.extend_from_slice(&b);
    out
}

const TRI: [[f32; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

fn tri_glb() -> Vec<u8> {
    let bin = mesh_bin(&TRI, &[0, 1, 2]);
    glb(
        &mesh_gltf(&format!(r#""byteLength":{}"#, bin.len()), 3, 3),
        &bin,
    )
}

#[test]
fn the_generated_gltf_and_glb_load() {
    // The baseline the cases below break: one emissive triangle, as GLB and as .gltf.
    let dir = scratch("baseline");
    let no_sky = LoadOptions::default();
    let (t, d, _) = loaded(&write(&dir, "tri.glb", tri_glb()), &no_sky);
    assert_eq!((t, d), (1, 0));
    let p = write(&dir, "tri.gltf", embedded_gltf(&TRI, &[0, 1, 2]));
    assert_eq!(loaded(&p, &no_sky).0, 1);
    let bin = mesh_bin(&TRI, &[0, 1, 2]);
    write(&dir, "tri.bin", &bin);
    let json = mesh_gltf(
        &format!(r#""byteLength":{},"uri":"tri.bin""#, bin.len()),
        3,
        3,
    );
    assert_eq!(loaded(&write(&dir, "external.gltf", json), &no_sky).0, 1);
}

#[test]
fn truncated_glb_is_refused_at_every_cut() {
    let dir = scratch("truncated-glb");
    let full = tri_glb();
    let json_len = u32::from_le_bytes(full[12..16].try_into().unwrap()) as usize;
    let mut cuts = vec![0, 1, 3, 4, 7, 8, 11, 12, 15, 16, 19, 20, 21];
    cuts.extend([
        20 + json_len / 2,
        20 + json_len - 1,
        20 + json_len,
        24 + json_len,
        27 + json_len,
        28 + json_len,
        full.len() - 8,
        full.len() - 1,
    ]);
    for cut in cuts {
        // As cut (the header's length is then larger than the file) ...
        let p = write(&dir, &format!("cut{cut}.glb"), &full[..cut]);
        refused(&p, &sky(), &[]);
        // ... and with the header's length patched to the cut, so that the chunks are parsed.
        if cut >= 12 {
            let mut b = full[..cut].to_vec();
            b[8..12].copy_from_slice(&(cut as u32).to_le_bytes());
            let p = write(&dir, &format!("cut{cut}-patched.glb"), &b);
            refused(&p, &sky(), &[]);
        }
    }
    let msg = refused(&dir.join("cut16.glb"), &sky(), &[]);
    assert!(msg.contains("GLB header declares"), "{msg}");
    let msg = refused(
        &dir.join(format!("cut{}-patched.glb", 24 + json_len)),
        &sky(),
        &[],
    );
    assert!(msg.contains("chunk header truncated"), "{msg}");
    let msg = refused(
        &dir.join(format!("cut{}-patched.glb", 28 + json_len)),
        &sky(),
        &[],
    );
    assert!(msg.contains("runs past the end"), "{msg}");
}

#[test]
fn gltf_with_a_missing_bin_is_refused() {
    let dir = scratch("missing-bin");
    let json = mesh_gltf(r#""byteLength":44,"uri":"missing.bin""#, 3, 3);
    let p = write(&dir, "needs-bin.gltf", json);
    refused(&p, &sky(), &["missing.bin", "buffer 0"]);
    // A GLB whose buffer refers to a BIN chunk it does not have.
    let json = mesh_gltf(r#""byteLength":44"#, 3, 3);
    let mut j = json.into_bytes();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = b"glTF".to_vec();
    b.extend_from_slice(&2u32.to_le_bytes());
    b.extend_from_slice(&(20 + j.len() as u32).to_le_bytes());
    b.extend_from_slice(&(j.len() as u32).to_le_bytes());
    b.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    b.extend_from_slice(&j);
    refused(&write(&dir, "no-bin-chunk.glb", b), &sky(), &["BIN chunk"]);
}

#[test]
fn indices_out_of_range_are_refused() {
    let dir = scratch("indices");
    let p = write(&dir, "index7.gltf", embedded_gltf(&TRI, &[0, 1, 7]));
    refused(&p, &sky(), &["index 7 out of range"]);
    // A POSITION accessor that does not exist.
    let json = embedded_gltf(&TRI, &[0, 1, 2]).replace(r#""POSITION":0"#, r#""POSITION":9"#);
    refused(&write(&dir, "accessor9.gltf", json), &sky(), &["accessor"]);
    // OBJ faces with indices past the vertices, and index 0 (OBJ indices start at 1).
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    refused(&write(&dir, "index9.obj", obj), &sky(), &[]);
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
    refused(&write(&dir, "index0.obj", obj), &sky(), &[]);
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n";
    refused(&write(&dir, "relative4.obj", obj), &sky(), &[]);
}

#[test]
fn non_finite_positions_are_dropped() {
    let dir = scratch("non-finite");
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    // Two triangles, the second with a NaN vertex; a third with an infinite one.
    let pos = [
        TRI[0],
        TRI[1],
        TRI[2],
        [nan, 0.0, 0.0],
        [0.0, inf, 0.0],
        [f32::MAX, f32::MAX, 0.0],
        [-f32::MAX, f32::MAX, 0.0],
    ];
    let p = write(
        &dir,
        "nan.gltf",
        embedded_gltf(&pos, &[0, 1, 2, 0, 1, 3, 0, 4, 1, 5, 6, 0]),
    );
    let (t, d, w) = loaded(&p, &sky());
    // The f32::MAX triangle has a finite area only in f64: it is dropped too.
    assert_eq!((t, d), (1, 3), "{w:?}");
    assert!(w.iter().any(|w| w.contains("dropped 3")), "{w:?}");
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nv 0 inf 0\nv 1e39 0 0\n\
               f 1 2 3\nf 1 2 4\nf 1 5 2\nf 1 6 3\n";
    let (t, d, _) = loaded(&write(&dir, "nan.obj", obj), &sky());
    assert_eq!((t, d), (1, 3));
    // Non-finite normals and texture coordinates fall back to the face normal and zero.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn nan 0 1\nvn 0 0 0\nvn 0 inf 1\nvt nan 0\nvt 0 inf\n\
               vt 1 1\nf 1/1/1 2/2/2 3/3/3\n";
    assert_eq!(loaded(&write(&dir, "nan-attributes.obj", obj), &sky()).0, 1);
}

#[test]
fn zero_area_triangles_are_dropped() {
    let dir = scratch("zero-area");
    let obj = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\n\
               f 1 2 3\nf 1 1 1\nf 1 2 2\nf 1 2 4\n";
    let (t, d, _) = loaded(&write(&dir, "collinear.obj", obj), &sky());
    assert_eq!((t, d), (1, 3));
    // Only degenerate triangles, one of them emissive: no light is left, so without a sky the
    // scene loads with no light and a warning.
    let pos = [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]];
    let p = write(&dir, "line.gltf", embedded_gltf(&pos, &[0, 1, 2, 0, 0, 0]));
    let (t, d, _) = loaded(&p, &sky());
    assert_eq!((t, d), (0, 2));
    loads_unlit(&p);
    // A sliver whose area is below f32 resolution relative to its size.
    let obj = "v 0 0 0\nv 1e6 0 0\nv 5e5 1e-3 0\nf 1 2 3\n";
    let (t, d, _) = loaded(&write(&dir, "sliver.obj", obj), &sky());
    assert_eq!((t, d), (0, 1));
}

#[test]
fn empty_files_and_directories() {
    let dir = scratch("empty");
    // glTF and GLB: not a document.
    refused(
        &write(&dir, "empty.gltf", ""),
        &sky(),
        &["invalid glTF JSON"],
    );
    refused(
        &write(&dir, "empty.glb", ""),
        &sky(),
        &["invalid glTF JSON"],
    );
    // OBJ and TOML: an empty file is a valid, empty scene; it renders the sky, and without a
    // sky it has no light.
    for f in ["empty.obj", "empty.toml"] {
        let p = write(&dir, f, "");
        assert_eq!(loaded(&p, &sky()).0, 0);
        loads_unlit(&p);
    }
    // Not scene formats, empty or not.
    for f in [
        "empty.mtl",
        "empty.bin",
        "empty",
        "empty.png",
        "empty.GLTF.txt",
    ] {
        refused(&write(&dir, f, ""), &sky(), &["unknown scene format"]);
    }
    // Upper-case extensions are scene formats.
    refused(
        &write(&dir, "EMPTY.GLB", ""),
        &sky(),
        &["invalid glTF JSON"],
    );
    // A directory where a file is expected.
    for d in ["dir.gltf", "dir.glb", "dir.obj", "dir.toml"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
        refused(&dir.join(d), &sky(), &[]);
    }
    // A file that does not exist.
    refused(&dir.join("absent.obj"), &sky(), &[]);
    // A file that is not UTF-8 (TOML must be; OBJ is decoded leniently).
    refused(
        &write(&dir, "latin1.toml", b"# caf\xe9\n"),
        &sky(),
        &["not valid UTF-8"],
    );
    assert_eq!(
        loaded(&write(&dir, "latin1.obj", b"# caf\xe9\n"), &sky()).0,
        0
    );
}

/// 2⁴⁰ bytes: declared sizes this large must be refused without being allocated (the test
/// would abort on the allocation otherwise).
const HUGE: u64 = 1 << 40;

#[test]
fn enormous_declared_sizes_are_refused_without_allocating() {
    let dir = scratch("enormous");
    let bin = mesh_bin(&TRI, &[0, 1, 2]);
    let data = format!("data:application/octet-stream;base64,{}", base64(&bin));
    // buffer.byteLength, with the data in a data: URI, in a file, and in the GLB BIN chunk.
    let json = mesh_gltf(&format!(r#""byteLength":{HUGE},"uri":"{data}""#), 3, 3);
    refused(
        &write(&dir, "buffer-uri.gltf", json),
        &sky(),
        &["1099511627776"],
    );
    write(&dir, "tri.bin", &bin);
    let json = mesh_gltf(&format!(r#""byteLength":{HUGE},"uri":"tri.bin""#), 3, 3);
    refused(
        &write(&dir, "buffer-file.gltf", json),
        &sky(),
        &["1099511627776"],
    );
    let json = mesh_gltf(&format!(r#""byteLength":{HUGE}"#), 3, 3);
    refused(
        &write(&dir, "buffer-bin.glb", glb(&json, &bin)),
        &sky(),
        &[],
    );
    // bufferView.byteLength and accessor.count.
    let ok = format!(r#""byteLength":{},"uri":"{data}""#, bin.len());
    let json =
        mesh_gltf(&ok, 3, 3).replace(r#""byteLength":36"#, &format!(r#""byteLength":{HUGE}"#));
    refused(&write(&dir, "view.gltf", json), &sky(), &["bufferView"]);
    let json = mesh_gltf(&ok, 3, 3).replace(
        r#""count":3,"type":"VEC3""#,
        &format!(r#""count":{HUGE},"type":"VEC3""#),
    );
    refused(&write(&dir, "count.gltf", json), &sky(), &["accessor 0"]);
    // An accessor without a bufferView (zeros) of enormous count.
    let json = mesh_gltf(&ok, 3, 3)
        .replace(r#""bufferView":0,"#, "")
        .replace(
            r#""count":3,"type":"VEC3""#,
            &format!(r#""count":{HUGE},"type":"VEC3""#),
        );
    refused(&write(&dir, "viewless.gltf", json), &sky(), &["accessor 0"]);
    // A GLB whose header and chunk declare 4 GiB.
    let mut b = tri_glb();
    b[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
    refused(
        &write(&dir, "header.glb", &b),
        &sky(),
        &["GLB header declares"],
    );
    let mut b = tri_glb();
    b[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    refused(
        &write(&dir, "chunk.glb", &b),
        &sky(),
        &["runs past the end"],
    );
}

#[test]
fn a_million_vertices_without_faces_load() {
    let dir = scratch("million");
    let mut s = String::with_capacity(24_000_000);
    for i in 0..1_000_000u32 {
        let x = i as f32 * 1e-3;
        s += &format!("v {x} {} -{x}\n", i % 1000);
    }
    let p = write(&dir, "vertices.obj", &s);
    let r = check(&p, &sky());
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert!(matches!(r.outcome, Outcome::Loaded { triangles: 0, .. }));
    println!(
        "OBJ with 10^6 vertices and no faces ({} MB): loaded in {:?}, rendered in {:?}",
        s.len() / 1_000_000,
        r.load_time,
        r.render_time
    );
    // The same with a single face at the very end.
    s += "f 1 2 1000000\n";
    assert_eq!(loaded(&write(&dir, "one-face.obj", &s), &sky()).0, 1);
}

/// `src` with the 1-based line number of the first line containing `needle`.
fn line_of(src: &str, needle: &str) -> usize {
    src.lines().position(|l| l.contains(needle)).unwrap() + 1
}

/// Asserts that the TOML scene `src` is refused with an error at the line of `needle`.
#[track_caller]
fn toml_refused_at(dir: &Path, file: &str, src: &str, needle: &str, what: &str) {
    let p = write(dir, file, src);
    let line = line_of(src, needle);
    let msg = refused(&p, &sky(), &[&format!("{file}:{line}:"), what]);
    match load(&p, &sky()) {
        Err(SceneError::Toml { line: l, .. }) => assert_eq!(l, line, "{msg}"),
        other => panic!("{file}: expected a TOML error, got {other:?}"),
    }
}

const TOML_BASE: &str = r#"[materials.white]
type = "lambert"
albedo = [0.5, 0.5, 0.5]

[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1
material = "white"

[[lights]]
type = "point"
position = [0, 3, 0]
intensity = [10, 10, 10]
"#;

#[test]
fn toml_errors_name_the_line() {
    let dir = scratch("toml");
    // The base scene is fine.
    assert_eq!(
        loaded(
            &write(&dir, "base.toml", TOML_BASE),
            &LoadOptions::default()
        )
        .0,
        0
    );
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "radius = 1",
            "radius = -1",
            "radius = -1",
            "must be positive",
        ),
        ("radius = 1", "radius = 0", "radius = 0", "must be positive"),
        (
            "radius = 1",
            "radius = nan",
            "radius = nan",
            "must be positive",
        ),
        (
            "radius = 1",
            "radius = 1\nradius2 = 3",
            "radius2",
            "unknown key",
        ),
        (
            "[[lights]]",
            "[[lights]]\ncolour = [1, 1, 1]",
            "colour",
            "unknown key",
        ),
        (
            "type = \"lambert\"",
            "type = \"lambertian\"",
            "lambertian",
            "unknown type `lambertian` in [materials.white]",
        ),
        (
            "material = \"white\"",
            "material = \"black\"",
            "black",
            "unknown material `black`",
        ),
        (
            "albedo = [0.5, 0.5, 0.5]",
            "albedo = [0.5, 0.5]",
            "albedo",
            "",
        ),
        (
            "albedo = [0.5, 0.5, 0.5]",
            "albedo = [2, 0.5, 0.5]",
            "albedo",
            "must be in [0, 1]",
        ),
        (
            "intensity = [10, 10, 10]",
            "intensity = [-1, 10, 10]",
            "intensity",
            "must not be negative",
        ),
        (
            "intensity = [10, 10, 10]",
            "intensity = [10, 10, 10]\nradius = 1",
            "radius = 1\n",
            "",
        ),
        (
            "center = [0, 0, 0]",
            "center = [0, 0, inf]",
            "inf",
            "must be finite",
        ),
        // The parser notices the unclosed array on the next line.
        (
            "center = [0, 0, 0]",
            "center = [0, 0, 0",
            "radius = 1",
            "expected `,`",
        ),
    ];
    for (k, (from, to, needle, what)) in cases.iter().enumerate() {
        let src = TOML_BASE.replacen(from, to, 1);
        assert_ne!(src, TOML_BASE);
        // The needle's line in the modified source (a trailing "\n" in it means: the line
        // that is exactly the needle without it, counted from the end).
        let file = format!("case{k}.toml");
        if let Some(exact) = needle.strip_suffix('\n') {
            let p = write(&dir, &file, &src);
            let lines: Vec<&str> = src.lines().collect();
            let line = lines.iter().rposition(|l| *l == exact).unwrap() + 1;
            refused(&p, &sky(), &[&format!("{file}:{line}:"), what]);
        } else {
            toml_refused_at(&dir, &file, &src, needle, what);
        }
    }
    // A mesh shape whose file is missing, or a directory: an error at the `file` line that
    // names both files.
    let src = format!("{TOML_BASE}\n[[shapes]]\ntype = \"mesh\"\nfile = \"nowhere.obj\"\n");
    toml_refused_at(
        &dir,
        "mesh.toml",
        &src,
        "nowhere.obj",
        "cannot read mesh file `nowhere.obj`",
    );
    std::fs::create_dir_all(dir.join("adir.glb")).unwrap();
    let src = format!("{TOML_BASE}\n[[shapes]]\ntype = \"mesh\"\nfile = \"adir.glb\"\n");
    toml_refused_at(
        &dir,
        "mesh-dir.toml",
        &src,
        "adir.glb",
        "cannot read mesh file `adir.glb`",
    );
    // A mesh file that is itself bad: the error names the inner file.
    write(&dir, "bad.gltf", "{");
    let src = format!("{TOML_BASE}\n[[shapes]]\ntype = \"mesh\"\nfile = \"bad.gltf\"\n");
    let p = write(&dir, "mesh-bad.toml", src);
    let r = check(&p, &sky());
    let Outcome::Refused(msg) = r.outcome else {
        panic!("{r:?}")
    };
    assert!(msg.contains("bad.gltf: invalid glTF JSON"), "{msg}");
}

/// A glTF whose mesh has a POSITION accessor without a bufferView (zeros) of `count`
/// elements, drawn as a triangle strip, instantiated by `nodes` nodes.
fn viewless_gltf(count: u64, nodes: usize, prims: usize, extra_node: &str) -> String {
    let node_list: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
    let node_objs: Vec<String> = (0..nodes)
        .map(|_| format!(r#"{{"mesh":0{extra_node}}}"#))
        .collect();
    let prim_objs: Vec<String> = (0..prims)
        .map(|_| r#"{"attributes":{"POSITION":0},"mode":5}"#.to_owned())
        .collect();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"extensionsUsed":["EXT_mesh_gpu_instancing"],"scene":0,"scenes":[{{"nodes":[{}]}}],
"nodes":[{}],
"meshes":[{{"primitives":[{}]}}],
"accessors":[{{"componentType":5126,"count":{count},"type":"VEC3"}},
             {{"componentType":5126,"count":{count},"type":"VEC3"}}]}}"#,
        node_list.join(","),
        node_objs.join(","),
        prim_objs.join(",")
    )
}

#[test]
fn small_files_that_declare_much_work_are_bounded() {
    let dir = scratch("amplification");
    let instancing =
        r#","extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":1}}}"#;
    let cases = [
        // 2 × 10⁶ instances of a mesh of 2 × 10⁶ triangles, from 800 bytes: refused before
        // any triangle is made.
        (
            "instances.gltf",
            viewless_gltf(2_000_000, 1, 1, instancing),
            "more than",
        ),
        // 2000 primitives each reading the same 4 × 10⁶ zeros: refused at the second one
        // (each would otherwise hold 100 MB).
        (
            "prims.gltf",
            viewless_gltf(4_000_000, 1, 2000, ""),
            "implausible count",
        ),
    ];
    for (name, json, what) in cases {
        let p = write(&dir, name, &json);
        let msg = refused(&p, &sky(), &[what]);
        println!("{name} ({} bytes): {msg}", json.len());
    }
}

/// 2000 nodes instantiating one mesh of 1.3 × 10⁶ degenerate triangles (31 kB of JSON): the
/// loader stops after 2²⁷ triangles of work instead of processing 2.7 × 10⁹ of them (which took
/// 80 s per 200 nodes before the work was bounded). Slow by construction (about 6 s),
/// hence ignored by default.
#[test]
#[ignore]
fn many_nodes_instantiating_a_degenerate_mesh_are_bounded() {
    let dir = scratch("amplification-nodes");
    let json = viewless_gltf(4_000_000, 2000, 1, "");
    let p = write(&dir, "nodes.gltf", &json);
    let t0 = Instant::now();
    let e = load(&p, &sky()).unwrap_err().to_string();
    let dt = t0.elapsed();
    println!("nodes.gltf ({} bytes): {e} after {dt:?}", json.len());
    assert!(e.contains("more than"), "{e}");
    assert!(dt < Duration::from_secs(60), "{dt:?}");
}

#[test]
fn extreme_values_render_finite_images() {
    let dir = scratch("extreme");
    // glTF: overflowing material factors, emissive strength, light intensities, cone angles,
    // camera parameters and node transforms.
    let tri = embedded_gltf(&TRI, &[0, 1, 2]);
    let patched = tri
        .replace(
            r#""materials":[{"emissiveFactor":[1,1,1]}]"#,
            r#""materials":[{"emissiveFactor":[1e30,1,1e-45],
                "extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":1e30}},
                "pbrMetallicRoughness":{"baseColorFactor":[1e39,-1,1e-40,1],
                "metallicFactor":1e39,"roughnessFactor":-1e39}}]"#,
        )
        .replace(
            r#""nodes":[{"mesh":0}]"#,
            r#""nodes":[{"mesh":0,"children":[1,2,3,4]},
                {"camera":0,"translation":[1e30,0,0]},
                {"extensions":{"KHR_lights_punctual":{"light":0}},"scale":[1e30,1e-30,0]},
                {"extensions":{"KHR_lights_punctual":{"light":1}},"rotation":[0,0,0,0]},
                {"extensions":{"KHR_lights_punctual":{"light":2}},"translation":[0,0,1e-30]}],
                "cameras":[{"type":"perspective","perspective":{"yfov":1e39,"znear":0.1,"aspectRatio":-1}}],
                "extensionsUsed":["KHR_lights_punctual","KHR_materials_emissive_strength"],
                "extensions":{"KHR_lights_punctual":{"lights":[
                  {"type":"spot","intensity":1e38,"spot":{"innerConeAngle":1.5,"outerConeAngle":0.1}},
                  {"type":"point","intensity":3e38,"color":[1e38,1,1],"range":1e-45},
                  {"type":"directional","intensity":1e-45}]}}"#,
        );
    assert_ne!(patched, tri);
    let p = write(&dir, "extreme.gltf", patched);
    let (_, _, w) = loaded(&p, &sky());
    // The point light (3·10³⁸ cd × colour 10³⁸) has no finite power; the spot light's node
    // scales −Z to zero (a degenerate direction); the camera's yfov is out of range.
    assert!(
        w.iter()
            .any(|w| w.contains("dropped 1 light(s) whose power overflows")),
        "{w:?}"
    );
    loaded(&p, &LoadOptions::default());
    // OBJ + MTL: huge colours, exponents and emission.
    write(
        &dir,
        "extreme.mtl",
        "newmtl a\nKd 1e30 1 1\nKs 1e30 0 0\nNs 1e38\nKe 1e38 1e38 1e38\n\
         newmtl b\nKd -1 -1 -1\nKs 1 1 1\nNs -5\nKe 1e-45 0 0\n",
    );
    let obj = "mtllib extreme.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1e18 0 0\nv 0 1e18 0\n\
               usemtl a\nf 1 2 3\nf 1 5 6\nusemtl b\nf 1 2 4\n";
    loaded(&write(&dir, "extreme.obj", obj), &sky());
    // TOML: powers and radii at the ends of the f32 range.
    let src = r#"[materials.m]
type = "ward"
rho_d = [1, 1, 1]
rho_s = [1, 1, 1]
alpha = 1e-30

[[shapes]]
type = "sphere"
center = [0, 0, 0]
radius = 1e-30
material = "m"
power = 3e38

[[shapes]]
type = "quad"
corner = [-1e9, -1e9, -2]
edge1 = [2e9, 0, 0]
edge2 = [0, 2e9, 0]
material = "m"
power = 1e-45

[[lights]]
type = "sphere"
center = [0, 0, 5]
radius = 1e18
power = 3e38

[[lights]]
type = "point"
position = [0, 3, 0]
power = 3e38
color = [1e-30, 1e-30, 1e-30]
"#;
    loaded(&write(&dir, "extreme.toml", src), &sky());
    // A quad whose area overflows f32 is refused (as degenerate), at its edge.
    let huge = src
        .replace("[2e9, 0, 0]", "[2e19, 0, 0]")
        .replace("[0, 2e9, 0]", "[0, 2e19, 0]");
    toml_refused_at(&dir, "huge-quad.toml", &huge, "edge1", "area overflows");
}

#[test]
fn fuzz_found_inputs_are_refused_cleanly() {
    let dir = corpus_dir().join("veach/fuzz-found");
    // obj_scene, after about 2 minutes (257 000 runs): a relative texture coordinate index
    // (`14/-32`) reaching before the first one overflowed `vt * 2` inside tobj (a panic with
    // overflow checks; without them a wrapped index). The other two are the minimal case
    // and the same for normals (`vn * 3`), written by hand.
    for (file, what) in [
        (
            "obj-relative-texcoord-overflow.obj",
            "line 31: face index -32 refers to no texture coordinate",
        ),
        (
            "obj-relative-texcoord-overflow-min.obj",
            "line 5: face index -32 refers to no texture coordinate",
        ),
        (
            "obj-normal-index-overflow.obj",
            "line 6: face index 6148914691236517206 refers to no normal",
        ),
    ] {
        refused(&dir.join(file), &sky(), &[what]);
    }
}
