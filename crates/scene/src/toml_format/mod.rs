//! veach's native scene format: a small TOML file with a camera, named materials, shapes and
//! lights.
//!
//! **The format's reference is `docs/scene-format.md`** in the repository: every section, type
//! and key with its kind, default and meaning, the rules between keys, and an example scene
//! ([`EXAMPLE`]). That file is generated from the schema in this module, [`SECTIONS`], by
//! [`reference_markdown`]; the test `crates/scene/tests/scene_format_doc.rs` fails when it is
//! out of date, and regenerates it when run as
//! `VEACH_BLESS=1 cargo test -p veach-scene --release --test scene_format_doc`.
//!
//! The schema is the one place where the format's types and keys are written down: the loader
//! accepts exactly its keys, checks each value against its [`Kind`] and each type's [`Rule`]s,
//! takes defaults from it and words its errors from it, and each [`Type`] names the function
//! that builds it. Every error names the file, line and column of the offending key or value,
//! e.g. ``scene.toml:12:1: unknown key `radiuss` in [[shapes]] of type `sphere`; expected one
//! of `center`, `radius`, `material`, `emission`, `power` or `color` ``. The tests in
//! `crates/scene/tests/toml_schema.rs` walk the schema, so that a key it lists but the loader
//! ignores (or the other way round) fails them.

mod build;
mod doc;
mod schema;
mod validate;

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

pub use doc::reference_markdown;
pub use schema::{
    Bound, Interval, Key, Kind, Layout, Presence, RgbRange, Rule, SECTIONS, Section, TRANSFORM,
    Type, Value, section,
};

use crate::SceneError;
use crate::builder::Builder;

/// A short, complete scene in this format, as `docs/scene-format.md` shows it. Its one mesh,
/// `CornellBox-Original.obj`, is the one in the repository's `assets/cornell-box/`.
pub const EXAMPLE: &str = include_str!("example.toml");

/// What the loader of one TOML file knows while it reads it.
pub(crate) struct Ctx<'a> {
    src: &'a str,
    name: &'a str,
    base_dir: Option<&'a Path>,
    /// Material name → index in the scene.
    materials: BTreeMap<String, u32>,
    /// Warnings, at their place in the file.
    warnings: RefCell<Vec<(Range<usize>, String)>>,
}

impl Ctx<'_> {
    /// An error at byte offset range `span`.
    fn at(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        let (line, column) = line_col(self.src, span.start);
        SceneError::Toml {
            path: self.name.to_owned(),
            line,
            column,
            message: crate::error::one_line(message.into()),
        }
    }

    /// A warning at byte offset range `span`.
    fn warn(&self, span: Range<usize>, message: String) {
        self.warnings.borrow_mut().push((span, message));
    }

    /// The index of the material called `name`, or an error at `span` listing the defined ones.
    fn material_ref(&self, name: &str, span: Range<usize>) -> Result<u32, SceneError> {
        self.materials.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = self.materials.keys().map(String::as_str).collect();
            self.at(
                span,
                format!(
                    "unknown material `{name}` (defined: {})",
                    if known.is_empty() {
                        "none".to_owned()
                    } else {
                        known.join(", ")
                    }
                ),
            )
        })
    }
}

/// Imports a TOML scene into `b`: checks the whole file against the schema, then builds each
/// table, section by section.
pub(crate) fn import(
    b: &mut Builder,
    src: &str,
    base_dir: Option<&Path>,
    name: &str,
) -> Result<(), SceneError> {
    let mut ctx = Ctx {
        src,
        name,
        base_dir,
        materials: BTreeMap::new(),
        warnings: RefCell::new(Vec::new()),
    };
    let items = validate::document(&ctx)?;
    for item in &items {
        let Some(build) = item.ty.build else {
            return Err(ctx.at(
                item.span.clone(),
                format!(
                    "internal error (a bug in veach's TOML loader): nothing builds {}",
                    item.label
                ),
            ));
        };
        build(&mut ctx, b, item)?;
        item.finish(&ctx)?;
    }
    for (span, w) in ctx.warnings.take() {
        let (line, column) = line_col(src, span.start);
        b.warn(&format!("{name}:{line}:{column}"), w);
    }
    Ok(())
}

/// 1-based line and column (in characters) of byte offset `pos` in `src`.
fn line_col(src: &str, pos: usize) -> (usize, usize) {
    let mut pos = pos.min(src.len());
    while !src.is_char_boundary(pos) {
        pos -= 1;
    }
    let before = &src[..pos];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::line_col;

    #[test]
    fn line_col_counts_characters() {
        let s = "a = 1\nbé = 2\n";
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(line_col(s, 6), (2, 1));
        assert_eq!(line_col(s, s.find('=').unwrap()), (1, 3));
        let second_eq = s.rfind('=').unwrap();
        assert_eq!(line_col(s, second_eq), (2, 4));
    }
}
