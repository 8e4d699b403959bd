//! The format's reference, `docs/scene-format.md`, generated from the schema.

use std::fmt::Write;

use super::EXAMPLE;
use super::schema::{Key, Kind, Layout, Presence, Rule, SECTIONS, Section, TRANSFORM, Type, Value};

/// `` `a`, `b` and `c` `` (with `conj` = "and"), `` `a` `` alone.
pub(crate) fn code_list<'a>(items: impl Iterator<Item = &'a str>, conj: &str) -> String {
    let v: Vec<String> = items.map(|s| format!("`{s}`")).collect();
    match v.as_slice() {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} {conj} {last}", rest.join(", ")),
    }
}

/// A default as TOML.
fn toml_value(v: Value) -> String {
    match v {
        Value::Number(x) => format!("{x}"),
        Value::Vec3([x, y, z]) => format!("[{x}, {y}, {z}]"),
        Value::Bool(b) => format!("{b}"),
    }
}

/// The alternative of a required [`Rule::OneOf`] that `key` belongs to, if any.
fn in_required_choice(ty: &Type, key: &str) -> bool {
    ty.rules.iter().any(|r| match r {
        Rule::OneOf {
            alternatives,
            required: true,
        } => alternatives.iter().any(|a| a.contains(&key)),
        _ => false,
    })
}

fn alternative(keys: &[&str]) -> String {
    keys.iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(" + ")
}

/// One sentence per rule.
fn rule_text(r: &Rule) -> String {
    match r {
        Rule::OneOf {
            alternatives,
            required,
        } => {
            let alts: Vec<String> = alternatives.iter().map(|a| alternative(a)).collect();
            let sep = if alternatives.iter().all(|a| a.len() == 1) {
                " or "
            } else {
                ", or "
            };
            format!(
                "Give {} of {}.",
                if *required {
                    "exactly one"
                } else {
                    "at most one"
                },
                alts.join(sep)
            )
        }
        Rule::Needs { key, with } => format!("`{key}` only together with `{with}`."),
        Rule::OnlyWith { key, any_of } => format!(
            "`{key}` has an effect only with {} (without, it is accepted with a warning).",
            code_list(any_of.iter().copied(), "or")
        ),
    }
}

/// A table cell: no line breaks, `|` escaped.
fn cell(s: &str) -> String {
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace('|', "\\|")
}

fn key_row(out: &mut String, ty: &Type, k: &Key) {
    let need = match k.presence {
        Presence::Required => "**required**".to_owned(),
        Presence::Optional if in_required_choice(ty, k.name) => "one of (see below)".to_owned(),
        Presence::Optional => "optional".to_owned(),
        Presence::Default(_) => "optional".to_owned(),
    };
    let default = match k.presence {
        Presence::Default(v) => format!("`{}`", toml_value(v)),
        _ => "—".to_owned(),
    };
    let kind = match k.kind {
        Kind::Table(_) => "an inline table (below)".to_owned(),
        kind => kind.describe(),
    };
    let _ = writeln!(
        out,
        "| `{}` | {} | {need} | {default} | {} |",
        k.name,
        cell(&kind),
        cell(k.doc)
    );
}

/// A minimal table of the type, from the schema's examples: its required keys and the first
/// alternative of each required choice.
pub(crate) fn minimal_example(s: &Section, ty: &Type) -> String {
    let mut out = match s.layout {
        Layout::Table => format!("[{}]\n", s.name),
        Layout::Named => format!("[{}.example]\ntype = \"{}\"\n", s.name, ty.name),
        Layout::List => format!("[[{}]]\ntype = \"{}\"\n", s.name, ty.name),
    };
    let mut wanted: Vec<&str> = ty
        .keys
        .iter()
        .filter(|k| k.presence == Presence::Required)
        .map(|k| k.name)
        .collect();
    for r in ty.rules {
        if let Rule::OneOf {
            alternatives,
            required: true,
        } = r
        {
            wanted.extend(alternatives[0].iter().copied());
        }
    }
    for k in ty.keys.iter().filter(|k| wanted.contains(&k.name)) {
        let _ = writeln!(out, "{} = {}", k.name, k.example);
    }
    out
}

fn type_section(out: &mut String, s: Option<&Section>, ty: &Type, heading: &str) {
    if !heading.is_empty() {
        let _ = writeln!(out, "{heading}\n");
    }
    if !ty.doc.is_empty() {
        let _ = writeln!(out, "{}\n", ty.doc);
    }
    out.push_str("| key | value | | default | meaning |\n|---|---|---|---|---|\n");
    for k in ty.keys {
        key_row(out, ty, k);
    }
    out.push('\n');
    for r in ty.rules {
        let _ = writeln!(out, "* {}", rule_text(r));
    }
    if !ty.rules.is_empty() {
        out.push('\n');
    }
    if let Some(s) = s {
        let _ = writeln!(
            out,
            "The smallest such table:\n\n```toml\n{}```\n",
            minimal_example(s, ty)
        );
    }
}

/// The text of `docs/scene-format.md`: every section, type and key of [`SECTIONS`] with its
/// kind, default and meaning, the rules between keys, and [`EXAMPLE`](super::EXAMPLE).
///
/// The test `crates/scene/tests/scene_format_doc.rs` compares the file with this text; with
/// `VEACH_BLESS=1` in the environment it writes the file instead.
pub fn reference_markdown() -> String {
    let mut out = String::new();
    out.push_str(
        "<!-- Generated from the schema in crates/scene/src/toml_format/schema.rs by\n     \
         veach_scene::toml_format::reference_markdown(); do not edit by hand. After changing the\n     \
         schema, regenerate it with\n     \
         VEACH_BLESS=1 cargo test -p veach-scene --release --test scene_format_doc -->\n\n",
    );
    out.push_str("# The veach scene format\n\n");
    let headers: Vec<String> = SECTIONS.iter().map(Section::header).collect();
    let _ = writeln!(
        out,
        "A veach scene file is a [TOML](https://toml.io) file (extension `.toml`) with up to \
         {} sections: {}. veach also reads glTF 2.0 and Wavefront OBJ files directly; a TOML \
         file is the way to combine them, place them, light them and choose the camera.\n",
        [
            "no", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine"
        ]
        .get(SECTIONS.len())
        .map_or_else(|| SECTIONS.len().to_string(), |w| (*w).to_owned()),
        code_list(headers.iter().map(String::as_str), "and")
    );
    out.push_str(
        "* Every table accepts exactly the keys listed here. An unknown key, a value of the wrong \
         kind, a missing key or an invalid value is an error that names the file, line and \
         column, e.g. `scene.toml:12:1: unknown key ...`.\n\
         * Numbers may be written as integers or floats. Points and vectors are arrays of three \
         numbers, in metres; colours are linear Rec. 709 RGB.\n\
         * World space is right-handed with +Y up, as in glTF. A triangle's or quad's front face \
         is the side its vertices turn counter-clockwise around.\n\
         * Units are radiometric: radiance in W m⁻² sr⁻¹, intensity in W/sr, irradiance in \
         W/m², power in W.\n\
         * File names are relative to the directory of the TOML file.\n\
         * A scene without any light loads, with a warning.\n\n",
    );
    out.push_str("## Example\n\n```toml\n");
    out.push_str(EXAMPLE);
    if !EXAMPLE.ends_with('\n') {
        out.push('\n');
    }
    out.push_str(
        "```\n\nIts mesh, `CornellBox-Original.obj` with its `.mtl`, is the one in the \
         repository's `assets/cornell-box/`.\n\n",
    );
    for s in SECTIONS {
        let _ = writeln!(out, "## `{}`\n\n{}\n", s.header(), s.doc);
        if s.layout == Layout::Table {
            type_section(&mut out, Some(s), &s.types[0], "");
        } else {
            let _ = writeln!(
                out,
                "Each table has a `type`: {}.\n",
                code_list(s.types.iter().map(|t| t.name), "or")
            );
            for ty in s.types {
                let heading = format!("### `{}` of type `{}`", s.header(), ty.name);
                type_section(&mut out, Some(s), ty, &heading);
            }
        }
    }
    out.push_str(
        "## The `transform` table\n\n`transform = { ... }`, an inline table of a mesh shape.\n\n",
    );
    type_section(&mut out, None, &TRANSFORM, "");
    // No trailing blank line.
    while out.ends_with("\n\n") {
        out.pop();
    }
    out
}
