//! The dependency boundaries that the crates promise, checked with `cargo tree` (offline, from
//! `Cargo.lock`; nothing is built):
//!
//! * `veach-integrator` knows only `DirectScene`: no scene loader or file-format crate is among
//!   its normal dependencies (issue "boundaries before growth");
//! * the `veach` facade without its default `cli` feature pulls in none of the command-line
//!   crates (clap, indicatif, ctrlc, anyhow), so a library user does not pay for them.
//!
//! Each check also asserts that the crates it expects *are* listed, so a `cargo tree` that
//! prints nothing (a wrong package name, a changed output format) fails instead of passing.

use std::collections::BTreeSet;
use std::process::Command;

/// The package names in `cargo tree -e normal` of `args`.
fn normal_dependencies(args: &[&str]) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--offline", "-e", "normal", "--prefix", "none"])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run cargo tree");
    assert!(
        out.status.success(),
        "cargo tree {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_owned)
        .collect()
}

fn assert_boundary(args: &[&str], must_have: &[&str], must_not_have: &[&str]) {
    let deps = normal_dependencies(args);
    for name in must_have {
        assert!(
            deps.contains(*name),
            "{args:?}: expected {name} in {deps:?}"
        );
    }
    let leaked: Vec<_> = must_not_have
        .iter()
        .filter(|n| deps.contains(**n))
        .collect();
    assert!(leaked.is_empty(), "{args:?} depends on {leaked:?}");
}

#[test]
fn the_integrator_depends_on_no_scene_or_format_crate() {
    assert_boundary(
        &["-p", "veach-integrator"],
        &[
            "veach-integrator",
            "veach-sampling",
            "veach-bsdf",
            "veach-lights",
            "glam",
            "rayon",
        ],
        &[
            "veach-scene",
            "veach",
            "gltf",
            "gltf-json",
            "tobj",
            "toml",
            "image",
            "exr",
            "png",
            "serde_json",
        ],
    );
}

#[test]
fn the_library_without_its_cli_feature_has_no_command_line_crates() {
    let cli = ["clap", "indicatif", "ctrlc", "anyhow"];
    assert_boundary(
        &["-p", "veach", "--no-default-features"],
        &["veach", "veach-scene", "veach-integrator", "glam"],
        &cli,
    );
    // The default build has them: the feature, not an accident of the lock file, removes them.
    assert_boundary(&["-p", "veach"], &cli, &[]);
}
