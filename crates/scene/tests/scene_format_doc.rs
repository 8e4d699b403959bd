//! `docs/scene-format.md` is generated from the TOML format's schema
//! (`veach_scene::toml_format::reference_markdown`). This test fails when the file is out of
//! date; regenerate it with
//!
//! ```text
//! VEACH_BLESS=1 cargo test -p veach-scene --release --test scene_format_doc
//! ```
//!
//! It also loads every TOML block the document shows: the example scene and the smallest table
//! of each type.

use std::path::Path;

use veach_scene::toml_format::{EXAMPLE, reference_markdown};
use veach_scene::{Light, LoadOptions, load_toml_str};

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scene-format.md");
const CORNELL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/cornell-box");

#[test]
fn docs_scene_format_md_is_generated_from_the_schema() {
    let want = reference_markdown();
    if std::env::var_os("VEACH_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(DOC, &want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(DOC).unwrap_or_default();
    if have != want {
        let line = have
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(have.lines().count().min(want.lines().count()));
        panic!(
            "docs/scene-format.md is out of date with the schema (crates/scene/src/toml_format/\
             schema.rs); first difference at line {}:\n  file:   {:?}\n  schema: {:?}\n\
             Regenerate it with VEACH_BLESS=1 cargo test -p veach-scene --release --test \
             scene_format_doc",
            line + 1,
            have.lines().nth(line).unwrap_or(""),
            want.lines().nth(line).unwrap_or("")
        );
    }
}

/// The ```toml blocks of the document.
fn toml_blocks(md: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut rest = md;
    while let Some(i) = rest.find("```toml\n") {
        rest = &rest[i + "```toml\n".len()..];
        let end = rest.find("```").expect("an unterminated code block");
        blocks.push(rest[..end].to_owned());
        rest = &rest[end + 3..];
    }
    blocks
}

#[test]
fn the_example_scene_loads() {
    let s = load_toml_str(
        EXAMPLE,
        Some(Path::new(CORNELL)),
        "example.toml",
        &LoadOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(s.stats.warnings.is_empty(), "{:?}", s.stats.warnings);
    assert!(s.has_lights());
    assert_eq!(s.cameras[0].name, "camera");
    // The box, plus the quad's two triangles.
    let box_only = veach_scene::load(
        &Path::new(CORNELL).join("CornellBox-Original.obj"),
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(s.triangles.len(), box_only.triangles.len() + 2);
    assert_eq!(s.spheres.len(), 2);
    let count = |f: fn(&Light) -> bool| s.lights.iter().filter(|l| f(l)).count();
    assert_eq!(count(|l| matches!(l, Light::Sphere(_))), 1);
    assert_eq!(count(|l| matches!(l, Light::Environment(_))), 1);
    assert_eq!(
        count(|l| matches!(l, Light::Triangle(_))),
        box_only.emissive_triangle_count()
    );
    // The document shows it.
    assert_eq!(toml_blocks(&reference_markdown())[0], EXAMPLE);
}

#[test]
fn every_toml_block_of_the_document_loads() {
    let md = reference_markdown();
    let blocks = toml_blocks(&md);
    // The example, and one smallest table per type of every section.
    let types: usize = veach_scene::toml_format::SECTIONS
        .iter()
        .map(|s| s.types.len())
        .sum();
    assert_eq!(blocks.len(), 1 + types);
    for b in &blocks[1..] {
        // The smallest tables name the material `white`.
        let src = format!("[materials.white]\ntype = \"lambert\"\nalbedo = [0.5, 0.5, 0.5]\n\n{b}");
        let s = load_toml_str(
            &src,
            Some(Path::new(CORNELL)),
            "t.toml",
            &LoadOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{e}\n{src}"));
        assert!(
            s.stats
                .warnings
                .iter()
                .all(|w| w.contains("the scene has no light source")),
            "{b}: {:?}",
            s.stats.warnings
        );
    }
}
