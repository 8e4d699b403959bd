//! The TOML format's schema and its loader agree, entry by entry: every key of every type is
//! accepted and changes the scene, a default given explicitly changes nothing, and unknown
//! keys, values of the wrong kind, out-of-range values, missing keys and broken rules are
//! refused at their line with the schema's message.
//!
//! Everything here is generated from `veach_scene::toml_format::SECTIONS`: a key added to the
//! schema but not handled by the loader (or handled differently) fails these tests without
//! any test being written for it.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

use veach_scene::toml_format::{
    Bound, Key, Kind, Layout, Presence, RgbRange, Rule, SECTIONS, Section, Type, Value,
};
use veach_scene::{LoadOptions, Scene, SceneError, load_toml_str};

/// Two materials every generated scene defines, for keys that name one.
const PRELUDE: &str = "[materials.m]\ntype = \"lambert\"\nalbedo = [0.2, 0.4, 0.6]\n\n\
                       [materials.n]\ntype = \"lambert\"\nalbedo = [0.6, 0.4, 0.2]\n\n";

/// A directory with two different mesh files, for keys that name a file (written once: the
/// tests run in parallel).
fn mesh_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("veach-toml-schema");
        std::fs::create_dir_all(&dir).unwrap();
        for (name, obj) in [
            ("a.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"),
            ("b.obj", "v 0 0 1\nv 2 0 1\nv 0 2 1\nf 1 2 3\n"),
        ] {
            // Written aside and renamed, so that another run reading them sees whole files.
            let tmp = dir.join(format!("{name}.{}", std::process::id()));
            std::fs::write(&tmp, obj).unwrap();
            std::fs::rename(&tmp, dir.join(name)).unwrap();
        }
        // Two different 2:1 environment maps, for `file` keys whose example is an `.hdr`.
        for (name, c) in [("a.hdr", 1.0f32), ("b.hdr", 2.0)] {
            let tmp = dir.join(format!("{name}.{}", std::process::id()));
            let pixels = vec![image::Rgb([c, 0.5 * c, 0.25 * c]); 8 * 4];
            let file = std::fs::File::create(&tmp).unwrap();
            image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file))
                .encode(&pixels, 8, 4)
                .unwrap();
            std::fs::rename(&tmp, dir.join(name)).unwrap();
        }
        dir
    })
}

/// The scene, with its load time (the one field that differs between loads) cleared.
fn dump(s: &Scene) -> String {
    let mut s = s.clone();
    s.stats.load_time = Duration::ZERO;
    format!("{s:?}")
}

fn parse_numbers(s: &str) -> Vec<f32> {
    s.trim()
        .trim_start_matches('[')
        .trim_end_matches(']')
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<f32>()
                .unwrap_or_else(|e| panic!("{s}: {e}"))
        })
        .collect()
}

fn array(v: &[f32]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", items.join(", "))
}

/// The extension of the files of a `file` key, from its example: `hdr` for environment
/// maps, else `obj` (mesh files).
fn file_ext(key: &Key) -> &'static str {
    if key.example.ends_with(".hdr\"") {
        "hdr"
    } else {
        "obj"
    }
}

/// A valid value of `key` as TOML: its example, or (`variant`) a different valid one.
fn sample(key: &Key, variant: bool) -> String {
    let ex = key.example;
    if !variant {
        return match key.kind {
            Kind::Material => "\"m\"".to_owned(),
            Kind::File => format!("\"a.{}\"", file_ext(key)),
            Kind::Table(t) => inline_table(t, None, false),
            _ => ex.to_owned(),
        };
    }
    let nums = || parse_numbers(ex);
    let zip = |d: &[f32], f: fn(f32, f32) -> f32| -> String {
        array(
            &nums()
                .iter()
                .zip(d)
                .map(|(a, b)| f(*a, *b))
                .collect::<Vec<_>>(),
        )
    };
    match key.kind {
        Kind::Number(i) => {
            let x: f32 = ex.parse().unwrap();
            let c = [0.5 * x, x + 1.0, x - 1.0, 0.5 * (x + 1.0)]
                .into_iter()
                .find(|c| i.contains(*c) && *c != x)
                .unwrap_or_else(|| panic!("{}: no other value in {i}", key.name));
            format!("{c}")
        }
        Kind::Scale => match ex.parse::<f32>() {
            Ok(s) => array(&[s, 2.0 * s, 0.5 * s]),
            Err(_) => zip(&[1.0, 2.0, 0.5], |a, b| a * b),
        },
        Kind::Point => zip(&[0.25, -0.5, 0.125], |a, b| a + b),
        Kind::Direction => zip(&[0.3, 0.2, 0.1], |a, b| a + b),
        // A change of colour, not only of brightness (power normalises brightness away).
        Kind::Rgb(_) => zip(&[1.0, 0.5, 0.25], |a, b| a * b),
        Kind::Size => zip(&[0.5, 0.75], |a, b| a * b),
        Kind::Bool => format!("{}", !ex.parse::<bool>().unwrap()),
        Kind::Material => "\"n\"".to_owned(),
        Kind::File => format!("\"b.{}\"", file_ext(key)),
        Kind::Table(t) => inline_table(t, None, true),
        _ => panic!("a kind this test does not know: {:?}", key.kind),
    }
}

/// A default as TOML.
fn literal(v: Value) -> String {
    match v {
        Value::Number(x) => format!("{x}"),
        Value::Vec3(a) => array(&a),
        Value::Bool(b) => format!("{b}"),
    }
}

/// The keys a table of type `ty` that gives `focus` needs: the required keys, `focus`, the
/// keys its rules ask for (an alternative of each choice, the partners of `Needs`, what gives
/// `OnlyWith` keys their effect), chosen to agree with `focus`.
fn keys_for(ty: &Type, focus: Option<&str>) -> Vec<&'static str> {
    let mut set: Vec<&'static str> = ty
        .keys
        .iter()
        .filter(|k| k.presence == Presence::Required || Some(k.name) == focus)
        .map(|k| k.name)
        .collect();
    loop {
        let before = set.len();
        // What the keys in the set need, first: it decides the alternatives.
        for r in ty.rules {
            match *r {
                Rule::Needs { key, with } if set.contains(&key) && !set.contains(&with) => {
                    set.push(with);
                }
                Rule::OnlyWith { key, any_of }
                    if set.contains(&key) && !any_of.iter().any(|k| set.contains(k)) =>
                {
                    set.push(any_of[0]);
                }
                _ => {}
            }
        }
        if set.len() == before {
            // Then one alternative of each choice: the one the set touches, else the first.
            for r in ty.rules {
                if let Rule::OneOf {
                    alternatives,
                    required,
                } = *r
                {
                    let touched: Vec<_> = alternatives
                        .iter()
                        .filter(|a| a.iter().any(|k| set.contains(k)))
                        .collect();
                    assert!(
                        touched.len() <= 1,
                        "{}: {set:?} touches {touched:?}",
                        ty.name
                    );
                    let chosen = touched.first().copied().or(if required {
                        alternatives.first()
                    } else {
                        None
                    });
                    for k in chosen.into_iter().flat_map(|a| a.iter()) {
                        if !set.contains(k) {
                            set.push(k);
                        }
                    }
                }
            }
        }
        if set.len() == before {
            break;
        }
    }
    // In schema order.
    ty.keys
        .iter()
        .map(|k| k.name)
        .filter(|k| set.contains(k))
        .collect()
}

/// `key = value` lines of a table of type `ty` around `focus`: `value` for `focus` (left out
/// if `None`), `variant` values for the others if asked, else examples.
fn lines(ty: &Type, focus: Option<&str>, value: Option<&str>) -> Vec<(String, String)> {
    keys_for(ty, focus)
        .into_iter()
        .filter_map(|k| {
            let key = ty.key(k).unwrap();
            if Some(k) == focus {
                value.map(|v| (k.to_owned(), v.to_owned()))
            } else {
                Some((k.to_owned(), sample(key, false)))
            }
        })
        .collect()
}

/// An inline table of type `ty`: every key, at its example or its variant.
fn inline_table(ty: &Type, focus: Option<(&str, Option<&str>)>, variant: bool) -> String {
    let kv: Vec<(String, String)> = match focus {
        Some((f, v)) => lines(ty, Some(f), v),
        None => ty
            .keys
            .iter()
            .map(|k| (k.name.to_owned(), sample(k, variant)))
            .collect(),
    };
    let items: Vec<String> = kv.iter().map(|(k, v)| format!("{k} = {v}")).collect();
    format!("{{ {} }}", items.join(", "))
}

/// The header of the table under test (and its `type` line).
fn header(s: &Section, ty: &Type) -> String {
    match s.layout {
        Layout::Table => format!("[{}]\n", s.name),
        Layout::Named => format!("[{}.t]\ntype = \"{}\"\n", s.name, ty.name),
        Layout::List => format!("[[{}]]\ntype = \"{}\"\n", s.name, ty.name),
    }
}

/// What the loader calls the table under test.
fn label(s: &Section, ty: &Type) -> String {
    match s.layout {
        Layout::Table => format!("[{}]", s.name),
        Layout::Named => format!("[{}.t] of type `{}`", s.name, ty.name),
        Layout::List => format!("[[{}]] of type `{}`", s.name, ty.name),
    }
}

/// A scene whose last table is of type `ty`, built around `focus` = `value`; also returns the
/// 1-based line of `focus` (or of the table's header).
fn scene(s: &Section, ty: &Type, focus: Option<&str>, value: Option<&str>) -> (String, usize) {
    let mut src = PRELUDE.to_owned();
    let table_line = src.lines().count() + 1;
    src += &header(s, ty);
    let mut line = table_line;
    for (k, v) in lines(ty, focus, value) {
        if Some(k.as_str()) == focus {
            line = src.lines().count() + 1;
        }
        src += &format!("{k} = {v}\n");
    }
    (src, line)
}

fn load(src: &str) -> Result<Scene, SceneError> {
    load_toml_str(src, Some(mesh_dir()), "t.toml", &LoadOptions::default())
}

fn loaded(src: &str, what: &str) -> Scene {
    let s = load(src).unwrap_or_else(|e| panic!("{what}: {e}\n{src}"));
    // The TOML loader's own warnings (not those of the mesh files it reads).
    for w in s.stats.warnings.iter().filter(|w| w.starts_with("t.toml")) {
        assert!(
            w.contains("the scene has no light source"),
            "{what}: {w}\n{src}"
        );
    }
    s
}

/// The error of `src`, which must be a TOML error at `line`.
fn refused(src: &str, line: usize, what: &str) -> String {
    match load(src) {
        Ok(_) => panic!("{what}: accepted\n{src}"),
        Err(SceneError::Toml {
            line: l, message, ..
        }) => {
            assert_eq!(l, line, "{what}: {message}\n{src}");
            message
        }
        Err(e) => panic!("{what}: not a TOML error: {e}\n{src}"),
    }
}

/// Every (section, type) of the schema.
fn types() -> impl Iterator<Item = (&'static Section, &'static Type)> {
    SECTIONS
        .iter()
        .flat_map(|s| s.types.iter().map(move |t| (s, t)))
}

/// Every key of the schema: (section, type, key, key of the sub-table if any). Keys of a
/// sub-table (`transform`) are tested through the key that holds them.
fn keys() -> Vec<(
    &'static Section,
    &'static Type,
    &'static Key,
    Option<&'static Key>,
)> {
    let mut v = Vec::new();
    for (s, ty) in types() {
        for k in ty.keys {
            v.push((s, ty, k, None));
            if let Kind::Table(sub) = k.kind {
                for sk in sub.keys {
                    v.push((s, ty, k, Some(sk)));
                }
            }
        }
    }
    v
}

/// The scene that sets `key` (or the sub-key `sub` of it) to `value`.
fn scene_with(
    s: &Section,
    ty: &Type,
    key: &Key,
    sub: Option<&Key>,
    value: Option<&str>,
) -> (String, usize) {
    match (sub, key.kind) {
        (Some(sk), Kind::Table(t)) => {
            let table = inline_table(t, Some((sk.name, value)), false);
            scene(s, ty, Some(key.name), Some(&table))
        }
        _ => scene(s, ty, Some(key.name), value),
    }
}

fn name(ty: &Type, key: &Key, sub: Option<&Key>) -> String {
    match sub {
        Some(sk) => format!("{}.{}.{}", ty.name, key.name, sk.name),
        None => format!("{}.{}", ty.name, key.name),
    }
}

#[test]
fn the_schema_is_not_empty() {
    let n = keys().len();
    let types = types().count();
    assert!(types >= 13 && n >= 70, "{types} types, {n} keys");
}

#[test]
fn every_key_is_accepted_and_changes_the_scene() {
    let mut tested = 0;
    for (s, ty, key, sub) in keys() {
        let k = sub.unwrap_or(key);
        let what = name(ty, key, sub);
        let (a, _) = scene_with(s, ty, key, sub, Some(&sample(k, false)));
        let (b, _) = scene_with(s, ty, key, sub, Some(&sample(k, true)));
        let (sa, sb) = (loaded(&a, &what), loaded(&b, &what));
        assert_ne!(
            dump(&sa),
            dump(&sb),
            "{what}: the scene does not depend on it\n{a}\n{b}"
        );
        tested += 1;
    }
    assert_eq!(tested, keys().len());
}

#[test]
fn a_default_given_explicitly_changes_nothing() {
    let mut tested = 0;
    for (s, ty, key, sub) in keys() {
        let k = sub.unwrap_or(key);
        let Presence::Default(v) = k.presence else {
            continue;
        };
        let what = name(ty, key, sub);
        let (given, _) = scene_with(s, ty, key, sub, Some(&literal(v)));
        let (left_out, _) = scene_with(s, ty, key, sub, None);
        assert_eq!(
            dump(&loaded(&given, &what)),
            dump(&loaded(&left_out, &what)),
            "{what}: the default {v:?} is not what leaving it out gives\n{given}\n{left_out}"
        );
        tested += 1;
    }
    assert!(tested >= 10, "{tested}");
}

fn code_list(keys: &[&str]) -> String {
    let v: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
    match v.as_slice() {
        [one] => one.clone(),
        [rest @ .., last] => format!("one of {} or {last}", rest.join(", ")),
        [] => unreachable!(),
    }
}

#[test]
fn unknown_keys_are_refused_with_the_schemas_message() {
    for (s, ty) in types() {
        let (src, _) = scene(s, ty, None, None);
        let line = src.lines().count() + 1;
        let src = format!("{src}bogus_key = 1\n");
        let msg = refused(&src, line, ty.name);
        let names: Vec<&str> = ty.keys.iter().map(|k| k.name).collect();
        assert_eq!(
            msg,
            format!(
                "unknown key `bogus_key` in {}; expected {}",
                label(s, ty),
                code_list(&names)
            )
        );
        // And inside sub-tables.
        for k in ty.keys {
            if let Kind::Table(sub) = k.kind {
                let (src, line) = scene(s, ty, Some(k.name), Some("{ bogus_key = 1 }"));
                let msg = refused(&src, line, k.name);
                let names: Vec<&str> = sub.keys.iter().map(|k| k.name).collect();
                assert_eq!(
                    msg,
                    format!(
                        "unknown key `bogus_key` in `{}`; expected {}",
                        k.name,
                        code_list(&names)
                    )
                );
            }
        }
    }
}

/// A value of another TOML type than `kind` takes, and that type's name.
fn wrong_type(kind: &Kind) -> (&'static str, &'static str) {
    match kind {
        Kind::Bool | Kind::Material | Kind::File | Kind::Table(_) => ("3", "an integer"),
        _ => ("\"text\"", "a string"),
    }
}

#[test]
fn values_of_the_wrong_kind_are_refused_with_the_schemas_message() {
    for (s, ty, key, sub) in keys() {
        let k = sub.unwrap_or(key);
        let what = name(ty, key, sub);
        let (v, t) = wrong_type(&k.kind);
        let (src, line) = scene_with(s, ty, key, sub, Some(v));
        let msg = refused(&src, line, &what);
        assert_eq!(
            msg,
            format!("`{}` must be {}, not {t}", k.name, k.kind.describe())
        );
        // Arrays of the wrong length.
        let len = match k.kind {
            Kind::Point | Kind::Direction | Kind::Rgb(_) | Kind::Scale | Kind::Size => 4,
            _ => continue,
        };
        let (src, line) = scene_with(s, ty, key, sub, Some("[1, 2, 3, 4]"));
        let msg = refused(&src, line, &what);
        assert_eq!(
            msg,
            format!(
                "`{}` must be {}, not an array of {len}",
                k.name,
                k.kind.describe()
            )
        );
    }
}

#[test]
fn values_out_of_range_are_refused() {
    let mut tested = 0;
    for (s, ty, key, sub) in keys() {
        let k = sub.unwrap_or(key);
        let what = name(ty, key, sub);
        let bad: Vec<(String, &str)> = match k.kind {
            Kind::Number(i) => {
                let mut v = Vec::new();
                match i.min {
                    Bound::Closed(a) => v.push((format!("{}", a - 1.0), "must be")),
                    Bound::Open(a) => v.push((format!("{a}"), "must be")),
                    Bound::Unbounded => {}
                }
                match i.max {
                    Bound::Closed(b) => v.push((format!("{}", b + 1.0), "must be")),
                    Bound::Open(b) => v.push((format!("{b}"), "must be")),
                    Bound::Unbounded => {}
                }
                v.push(("nan".to_owned(), "must be"));
                v.push(("inf".to_owned(), "must be"));
                v
            }
            Kind::Point => vec![("[nan, 0, 0]".to_owned(), "must be finite")],
            Kind::Direction => vec![
                ("[0, 0, 0]".to_owned(), "must not be the zero vector"),
                ("[1e39, 0, 0]".to_owned(), "must be finite"),
            ],
            Kind::Rgb(r) => {
                let mut v = vec![("[-1, 0, 0]".to_owned(), "must not be negative")];
                match r {
                    RgbRange::Reflectance => {
                        v.push(("[1.5, 0, 0]".to_owned(), "must be in [0, 1]"))
                    }
                    RgbRange::Tint => v.push(("[0, 0, 0]".to_owned(), "must not be black")),
                    _ => {}
                }
                v
            }
            Kind::Size => vec![
                ("[0, 1]".to_owned(), "must be two positive numbers"),
                ("[1, -1]".to_owned(), "must be two positive numbers"),
            ],
            Kind::Scale => vec![("inf".to_owned(), "must be finite")],
            _ => continue,
        };
        for (v, expect) in bad {
            let (src, line) = scene_with(s, ty, key, sub, Some(&v));
            let msg = refused(&src, line, &what);
            assert!(
                msg.starts_with(&format!("`{}` ", k.name)) && msg.contains(expect),
                "{what} = {v}: {msg}"
            );
            tested += 1;
        }
    }
    assert!(tested >= 60, "{tested}");
}

#[test]
fn missing_keys_are_refused_with_the_schemas_message() {
    for (s, ty) in types() {
        let table_line = PRELUDE.lines().count() + 1;
        for k in ty.keys.iter().filter(|k| k.presence == Presence::Required) {
            let mut src = format!("{PRELUDE}{}", header(s, ty));
            for (name, v) in lines(ty, None, None) {
                if name != k.name {
                    src += &format!("{name} = {v}\n");
                }
            }
            let msg = refused(&src, table_line, k.name);
            assert_eq!(msg, format!("{} needs `{}`", label(s, ty), k.name));
        }
        for r in ty.rules {
            if let Rule::OneOf {
                alternatives,
                required: true,
            } = r
            {
                let mut src = format!("{PRELUDE}{}", header(s, ty));
                for (k, v) in lines(ty, None, None) {
                    if alternatives.iter().all(|a| !a.contains(&k.as_str())) {
                        src += &format!("{k} = {v}\n");
                    }
                }
                let msg = refused(&src, table_line, ty.name);
                let either: Vec<String> = alternatives
                    .iter()
                    .map(|a| {
                        a.iter()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(" + ")
                    })
                    .collect();
                assert_eq!(
                    msg,
                    format!("{} needs {}", label(s, ty), either.join(" or "))
                );
            }
        }
    }
}

#[test]
fn broken_rules_are_refused_or_warned_about() {
    let mut tested = 0;
    for (s, ty) in types() {
        for r in ty.rules {
            match *r {
                Rule::OneOf { alternatives, .. } => {
                    // Two alternatives at once: refused at the later one.
                    let (mut src, _) = scene(
                        s,
                        ty,
                        Some(alternatives[0][0]),
                        Some(&sample(ty.key(alternatives[0][0]).unwrap(), false)),
                    );
                    let other = alternatives[1][0];
                    let line = src.lines().count() + 1;
                    src += &format!("{other} = {}\n", sample(ty.key(other).unwrap(), false));
                    let msg = refused(&src, line, ty.name);
                    assert!(
                        msg.starts_with(&format!("`{other}` cannot be given with `"))
                            && msg.contains(", not both"),
                        "{}: {msg}",
                        ty.name
                    );
                    // Part of a multi-key alternative: refused, naming the missing key.
                    if let Some(a) = alternatives.iter().find(|a| a.len() > 1) {
                        let mut src = format!("{PRELUDE}{}", header(s, ty));
                        for (k, v) in
                            lines(ty, Some(a[0]), Some(&sample(ty.key(a[0]).unwrap(), false)))
                        {
                            if k != a[a.len() - 1] {
                                src += &format!("{k} = {v}\n");
                            }
                        }
                        let msg = refused(&src, PRELUDE.lines().count() + 1, ty.name);
                        assert!(
                            msg.starts_with(&format!(
                                "{} needs `{}` too",
                                label(s, ty),
                                a[a.len() - 1]
                            )),
                            "{}: {msg}",
                            ty.name
                        );
                    }
                }
                Rule::Needs { key, with } => {
                    let mut src = format!("{PRELUDE}{}", header(s, ty));
                    for (k, v) in lines(ty, Some(key), Some(&sample(ty.key(key).unwrap(), false))) {
                        if k != with {
                            src += &format!("{k} = {v}\n");
                        }
                    }
                    // Without `with`, a required choice may need its other alternative.
                    let src = fill_choice(ty, &src, with);
                    let msg = refused(&src, line_of(&src, key), key);
                    assert_eq!(
                        msg,
                        format!("`{key}` goes with `{with}`, which is not given")
                    );
                }
                Rule::OnlyWith { key, any_of } => {
                    let mut src = format!("{PRELUDE}{}", header(s, ty));
                    let mut line = 0;
                    for (k, v) in lines(ty, Some(key), Some(&sample(ty.key(key).unwrap(), false))) {
                        if any_of.contains(&k.as_str()) {
                            continue;
                        }
                        if k == key {
                            line = src.lines().count() + 1;
                        }
                        src += &format!("{k} = {v}\n");
                    }
                    let sc = load(&src).unwrap_or_else(|e| panic!("{e}\n{src}"));
                    let w = format!(
                        "t.toml:{line}:{}: `{key}` has no effect in {} without ",
                        key.len() + 4,
                        label(s, ty)
                    );
                    assert!(
                        sc.stats.warnings.iter().any(|x| x.starts_with(&w)),
                        "{w}: {:?}",
                        sc.stats.warnings
                    );
                }
            }
            tested += 1;
        }
        // The rules of sub-tables.
        for k in ty.keys {
            let Kind::Table(sub) = k.kind else { continue };
            for r in sub.rules {
                let Rule::Needs { key, with } = *r else {
                    panic!("a rule this test does not know in `{}`: {r:?}", k.name)
                };
                let table = format!("{{ {key} = {} }}", sample(sub.key(key).unwrap(), false));
                let (src, line) = scene(s, ty, Some(k.name), Some(&table));
                let msg = refused(&src, line, key);
                assert_eq!(
                    msg,
                    format!("`{key}` goes with `{with}`, which is not given")
                );
                tested += 1;
            }
        }
    }
    assert!(tested >= 20, "{tested}");
}

/// The 1-based line of the last `key = ...` of `src`.
fn line_of(src: &str, key: &str) -> usize {
    let lines: Vec<&str> = src.lines().collect();
    lines
        .iter()
        .rposition(|l| l.starts_with(&format!("{key} = ")))
        .unwrap_or_else(|| panic!("no `{key}` in\n{src}"))
        + 1
}

/// `src` with the keys of the other alternative of the required choice that contained `gone`
/// added (so that leaving `gone` out breaks only the rule under test).
fn fill_choice(ty: &Type, src: &str, gone: &str) -> String {
    let mut src = src.to_owned();
    for r in ty.rules {
        if let Rule::OneOf {
            alternatives,
            required: true,
        } = r
        {
            if let Some(a) = alternatives.iter().find(|a| a.contains(&gone)) {
                // The alternative lost `gone`: replace it by another complete one.
                let other = alternatives.iter().find(|b| *b != a).unwrap();
                let kept: Vec<&str> = src
                    .lines()
                    .filter(|l| !a.iter().any(|k| l.starts_with(&format!("{k} = "))))
                    .collect();
                src = kept.join("\n") + "\n";
                for k in other.iter() {
                    src += &format!("{k} = {}\n", sample(ty.key(k).unwrap(), false));
                }
            }
        }
    }
    src
}
