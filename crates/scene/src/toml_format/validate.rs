//! Reads a TOML document against the [schema](super::schema): every table's type, keys,
//! value kinds and rules, with errors at the offending key or value. What comes out is a list
//! of [`Item`]s whose values are typed and checked, which the builder reads by key name.

use std::cell::{Cell, RefCell};
use std::ops::Range;

use glam::{Vec2, Vec3};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::Ctx;
use super::doc::code_list;
use super::schema::{Key, Kind, Layout, Presence, RgbRange, Rule, SECTIONS, Section, Type, Value};
use crate::SceneError;

/// A checked value.
#[derive(Debug)]
pub(crate) enum Val {
    Number(f32),
    /// A point, a scale, a colour, or a direction (normalised).
    Vec3(Vec3),
    Size(Vec2),
    Bool(bool),
    Text(String),
    Table(Box<Item>),
}

#[derive(Debug)]
struct Entry {
    /// Index of the key in the type's [`Type::keys`].
    key: usize,
    /// Where the value is.
    span: Range<usize>,
    val: Val,
}

/// One validated table: its type and its values, which the builder reads through
/// [`Item::get`] and friends. It records which keys were read, so that [`Item::finish`] can
/// report a key that the schema accepts but the builder ignored, or one that the builder reads
/// but the schema does not list (both bugs of veach, not of the file).
#[derive(Debug)]
pub(crate) struct Item {
    pub ty: &'static Type,
    /// The name of a `[materials.NAME]` table.
    pub name: Option<String>,
    /// What messages call the table: "[[lights]] of type `point`", "[camera]", "`transform`".
    pub label: String,
    /// Where the table is.
    pub span: Range<usize>,
    entries: Vec<Entry>,
    /// Bit i: key i was read.
    used: Cell<u64>,
    /// Reads that do not match the schema.
    misuse: RefCell<Vec<String>>,
}

/// Conversion of a [`Val`] to what the builder asks for.
pub(crate) trait FromVal: Sized {
    fn from_val(v: &Val) -> Option<Self>;
}

impl FromVal for f32 {
    fn from_val(v: &Val) -> Option<Self> {
        match v {
            Val::Number(x) => Some(*x),
            _ => None,
        }
    }
}

impl FromVal for Vec3 {
    fn from_val(v: &Val) -> Option<Self> {
        match v {
            Val::Vec3(x) => Some(*x),
            _ => None,
        }
    }
}

impl FromVal for Vec2 {
    fn from_val(v: &Val) -> Option<Self> {
        match v {
            Val::Size(x) => Some(*x),
            _ => None,
        }
    }
}

impl FromVal for bool {
    fn from_val(v: &Val) -> Option<Self> {
        match v {
            Val::Bool(x) => Some(*x),
            _ => None,
        }
    }
}

/// The value a default stands for, for a key of kind `kind`.
pub(crate) fn default_val(kind: &Kind, v: Value) -> Option<Val> {
    Some(match (kind, v) {
        (Kind::Number(_), Value::Number(x)) => Val::Number(x),
        (Kind::Scale, Value::Number(x)) => Val::Vec3(Vec3::splat(x)),
        (Kind::Scale | Kind::Point | Kind::Rgb(_), Value::Vec3(a)) => Val::Vec3(Vec3::from(a)),
        (Kind::Direction, Value::Vec3(a)) => Val::Vec3(Vec3::from(a).try_normalize()?),
        (Kind::Bool, Value::Bool(b)) => Val::Bool(b),
        _ => return None,
    })
}

impl Item {
    /// The index of `key` in the schema, recording a misuse if it is not there.
    fn index(&self, key: &str) -> Option<usize> {
        let i = self.ty.keys.iter().position(|k| k.name == key);
        if i.is_none() {
            self.misuse.borrow_mut().push(format!(
                "reads `{key}`, which is not a key of {}",
                self.label
            ));
        }
        i
    }

    fn entry(&self, i: usize) -> Option<&Entry> {
        self.entries.iter().find(|e| e.key == i)
    }

    /// Where the value of `key` is, if it is given.
    pub fn span(&self, key: &str) -> Option<Range<usize>> {
        let i = self.index(key)?;
        self.entry(i).map(|e| e.span.clone())
    }

    /// The value of `key`: the file's, else the schema's default, else `None`.
    pub fn get<T: FromVal>(&self, key: &str) -> Option<T> {
        let i = self.index(key)?;
        self.used.set(self.used.get() | 1 << i);
        let k = &self.ty.keys[i];
        let v = match self.entry(i) {
            Some(e) => T::from_val(&e.val),
            None => match k.presence {
                Presence::Default(d) => default_val(&k.kind, d).and_then(|v| T::from_val(&v)),
                _ => return None,
            },
        };
        if v.is_none() {
            self.misuse.borrow_mut().push(format!(
                "reads `{key}` of {} as a {}, which its kind ({:?}) does not give",
                self.label,
                std::any::type_name::<T>(),
                k.kind
            ));
        }
        v
    }

    /// The value of `key`, which must be there (given, or defaulted): a missing one is the
    /// error "{table} needs `key`".
    pub fn req<T: FromVal>(&self, ctx: &Ctx, key: &str) -> Result<T, SceneError> {
        self.get(key)
            .ok_or_else(|| ctx.at(self.span.clone(), format!("{} needs `{key}`", self.label)))
    }

    /// A string value (material name, file name) and where it is.
    pub fn text(&self, key: &str) -> Option<(&str, Range<usize>)> {
        let i = self.index(key)?;
        self.used.set(self.used.get() | 1 << i);
        let e = self.entry(i)?;
        match &e.val {
            Val::Text(s) => Some((s.as_str(), e.span.clone())),
            _ => {
                self.misuse
                    .borrow_mut()
                    .push(format!("reads `{key}` of {} as a string", self.label));
                None
            }
        }
    }

    /// A sub-table.
    pub fn table(&self, key: &str) -> Option<&Item> {
        let i = self.index(key)?;
        self.used.set(self.used.get() | 1 << i);
        match &self.entry(i)?.val {
            Val::Table(t) => Some(t),
            _ => {
                self.misuse
                    .borrow_mut()
                    .push(format!("reads `{key}` of {} as a table", self.label));
                None
            }
        }
    }

    /// After the builder is done with the table: an (internal) error if it read a key that
    /// the schema does not list, or ignored one that the file gives.
    pub fn finish(&self, ctx: &Ctx) -> Result<(), SceneError> {
        if let Some(m) = self.misuse.borrow().first() {
            return Err(ctx.at(
                self.span.clone(),
                format!("internal error (a bug in veach's TOML loader): the loader {m}"),
            ));
        }
        for e in &self.entries {
            if self.used.get() & (1 << e.key) == 0 {
                return Err(ctx.at(
                    e.span.clone(),
                    format!(
                        "internal error (a bug in veach's TOML loader): `{}` of {} is accepted \
                         but not used",
                        self.ty.keys[e.key].name, self.label
                    ),
                ));
            }
            if let Val::Table(t) = &e.val {
                t.finish(ctx)?;
            }
        }
        Ok(())
    }
}

/// The entries of a table in the order of the file.
fn in_file_order<'t, 'i>(
    t: &'t DeTable<'i>,
) -> Vec<(
    &'t Spanned<std::borrow::Cow<'i, str>>,
    &'t Spanned<DeValue<'i>>,
)> {
    let mut v: Vec<_> = t.iter().collect();
    v.sort_by_key(|(k, _)| k.span().start);
    v
}

/// `a` or `an`, and the TOML type of a value.
fn a_type(v: &DeValue) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// The checked items of the document, section by section in the order of [`SECTIONS`]
/// (named tables sorted by name, arrays of tables in the order of the file).
pub(crate) fn document(ctx: &Ctx) -> Result<Vec<Item>, SceneError> {
    let root = DeTable::parse(ctx.src).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        ctx.at(span, e.message().to_owned())
    })?;
    let mut found: Vec<Option<&Spanned<DeValue>>> = vec![None; SECTIONS.len()];
    for (k, v) in in_file_order(root.get_ref()) {
        match SECTIONS.iter().position(|s| s.name == k.get_ref().as_ref()) {
            Some(i) => found[i] = Some(v),
            None => {
                return Err(ctx.at(
                    k.span(),
                    format!(
                        "unknown section `{}`; expected one of {}",
                        k.get_ref(),
                        code_list(SECTIONS.iter().map(|s| s.name), "or")
                    ),
                ));
            }
        }
    }
    let mut items = Vec::new();
    for (s, v) in SECTIONS.iter().zip(found) {
        if let Some(v) = v {
            section(ctx, s, v, &mut items)?;
        }
    }
    Ok(items)
}

fn section(
    ctx: &Ctx,
    s: &'static Section,
    v: &Spanned<DeValue>,
    items: &mut Vec<Item>,
) -> Result<(), SceneError> {
    match s.layout {
        Layout::Table => match v.get_ref() {
            DeValue::Table(t) => items.push(typed_table(ctx, s, None, t, v.span())?),
            other => {
                return Err(ctx.at(
                    v.span(),
                    format!(
                        "`{}` must be one table, written {}, not {}",
                        s.name,
                        s.header(),
                        a_type(other)
                    ),
                ));
            }
        },
        Layout::Named => {
            let DeValue::Table(t) = v.get_ref() else {
                return Err(ctx.at(
                    v.span(),
                    format!(
                        "`{}` must be a table of named tables, written {}, not {}",
                        s.name,
                        s.header(),
                        a_type(v.get_ref())
                    ),
                ));
            };
            let mut named = Vec::new();
            for (name, e) in in_file_order(t) {
                let DeValue::Table(et) = e.get_ref() else {
                    return Err(ctx.at(
                        e.span(),
                        format!(
                            "{} must be a table, not {}",
                            header_of(s, name.get_ref()),
                            a_type(e.get_ref())
                        ),
                    ));
                };
                named.push(typed_table(ctx, s, Some(name.get_ref()), et, e.span())?);
            }
            // Sorted by name whatever the map's order (it decides the material indices).
            named.sort_by(|a, b| a.name.cmp(&b.name));
            items.extend(named);
        }
        Layout::List => {
            let wrong = |what: &DeValue, span| {
                ctx.at(
                    span,
                    format!(
                        "`{}` must be an array of tables, written {}, not {}",
                        s.name,
                        s.header(),
                        a_type(what)
                    ),
                )
            };
            let DeValue::Array(a) = v.get_ref() else {
                return Err(wrong(v.get_ref(), v.span()));
            };
            for e in a.iter() {
                let DeValue::Table(et) = e.get_ref() else {
                    return Err(wrong(e.get_ref(), e.span()));
                };
                items.push(typed_table(ctx, s, None, et, e.span())?);
            }
        }
    }
    Ok(())
}

/// `[materials.NAME]` for a given name (quoted unless it is a bare key).
fn header_of(s: &Section, name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        format!("[{}.{name}]", s.name)
    } else {
        format!("[{}.{name:?}]", s.name)
    }
}

/// A table of a section: its `type` (unless the section has none), then its keys.
fn typed_table(
    ctx: &Ctx,
    s: &'static Section,
    name: Option<&str>,
    t: &DeTable,
    span: Range<usize>,
) -> Result<Item, SceneError> {
    let header = match name {
        Some(n) => header_of(s, n),
        None => s.header(),
    };
    let types = || code_list(s.types.iter().map(|t| t.name), "or");
    let (ty, label) = if s.layout == Layout::Table {
        (&s.types[0], header)
    } else {
        let kind = t.iter().find(|(k, _)| k.get_ref().as_ref() == "type");
        let Some((_, kind)) = kind else {
            return Err(ctx.at(span, format!("{header} needs a `type`: one of {}", types())));
        };
        let DeValue::String(k) = kind.get_ref() else {
            return Err(ctx.at(
                kind.span(),
                format!(
                    "`type` must be a string, one of {}, not {}",
                    types(),
                    a_type(kind.get_ref())
                ),
            ));
        };
        let Some(ty) = s.get(k) else {
            return Err(ctx.at(
                kind.span(),
                format!(
                    "unknown type `{k}` in {header}; expected one of {}",
                    types()
                ),
            ));
        };
        (ty, format!("{header} of type `{}`", ty.name))
    };
    let mut item = table(ctx, ty, label, t, span, s.layout != Layout::Table, Some(s))?;
    item.name = name.map(str::to_owned);
    Ok(item)
}

/// The keys of a table of type `ty`: unknown keys, value kinds, required keys, rules.
fn table(
    ctx: &Ctx,
    ty: &'static Type,
    label: String,
    t: &DeTable,
    span: Range<usize>,
    skip_type: bool,
    section: Option<&Section>,
) -> Result<Item, SceneError> {
    let mut entries = Vec::new();
    for (k, v) in in_file_order(t) {
        let kname: &str = k.get_ref();
        if skip_type && kname == "type" {
            continue;
        }
        let Some(i) = ty.keys.iter().position(|key| key.name == kname) else {
            return Err(ctx.at(k.span(), unknown_key(kname, ty, &label, section)));
        };
        let val = value(ctx, &ty.keys[i], v)?;
        entries.push(Entry {
            key: i,
            span: v.span(),
            val,
        });
    }
    let given = |name: &str| {
        ty.keys
            .iter()
            .position(|k| k.name == name)
            .and_then(|i| entries.iter().find(|e| e.key == i))
    };
    for k in ty.keys {
        if k.presence == Presence::Required && given(k.name).is_none() {
            return Err(ctx.at(span, format!("{label} needs `{}`", k.name)));
        }
    }
    for rule in ty.rules {
        match *rule {
            Rule::OneOf {
                alternatives,
                required,
            } => {
                let mut present: Vec<(&str, Range<usize>)> = alternatives
                    .iter()
                    .flat_map(|a| a.iter())
                    .filter_map(|k| given(k).map(|e| (*k, e.span.clone())))
                    .collect();
                present.sort_by_key(|(_, s)| s.start);
                let either = alternatives
                    .iter()
                    .map(|a| join_plus(a))
                    .collect::<Vec<_>>()
                    .join(" or ");
                let Some((first, first_span)) = present.first().cloned() else {
                    if required {
                        return Err(ctx.at(span, format!("{label} needs {either}")));
                    }
                    continue;
                };
                let alt = alternatives
                    .iter()
                    .find(|a| a.contains(&first))
                    .copied()
                    .unwrap_or(&[]);
                if let Some((other, other_span)) = present.iter().find(|(k, _)| !alt.contains(k)) {
                    let line = super::line_col(ctx.src, first_span.start).0;
                    return Err(ctx.at(
                        other_span.clone(),
                        format!(
                            "`{other}` cannot be given with `{first}` (line {line}): give \
                             either {either}, not both"
                        ),
                    ));
                }
                if let Some(missing) = alt.iter().find(|k| given(k).is_none()) {
                    return Err(ctx.at(
                        span,
                        format!(
                            "{label} needs `{missing}` too: {} go together",
                            code_list(alt.iter().copied(), "and")
                        ),
                    ));
                }
            }
            Rule::Needs { key, with } => {
                if let (Some(e), None) = (given(key), given(with)) {
                    return Err(ctx.at(
                        e.span.clone(),
                        format!("`{key}` goes with `{with}`, which is not given"),
                    ));
                }
            }
            Rule::OnlyWith { key, any_of } => {
                if let Some(e) = given(key) {
                    if any_of.iter().all(|k| given(k).is_none()) {
                        ctx.warn(
                            e.span.clone(),
                            format!(
                                "`{key}` has no effect in {label} without {}",
                                code_list(any_of.iter().copied(), "or")
                            ),
                        );
                    }
                }
            }
        }
    }
    Ok(Item {
        ty,
        name: None,
        label,
        span,
        entries,
        used: Cell::new(0),
        misuse: RefCell::new(Vec::new()),
    })
}

/// `a` + `b` + `c`, or `a` alone.
fn join_plus(keys: &[&str]) -> String {
    keys.iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(" + ")
}

/// "unknown key `x` in [[lights]] of type `sphere`; expected one of ..." (and which other types
/// of the section have it).
fn unknown_key(key: &str, ty: &Type, label: &str, section: Option<&Section>) -> String {
    let mut m = format!("unknown key `{key}` in {label}; expected ");
    if ty.keys.len() == 1 {
        m += &format!("`{}`", ty.keys[0].name);
    } else {
        m += "one of ";
        m += &code_list(ty.keys.iter().map(|k| k.name), "or");
    }
    if let Some(s) = section.filter(|s| s.layout != Layout::Table) {
        let others: Vec<&str> = s
            .types
            .iter()
            .filter(|t| t.key(key).is_some())
            .map(|t| t.name)
            .collect();
        if !others.is_empty() {
            m += &format!(
                " (`{key}` is a key of type {})",
                code_list(others.into_iter(), "and")
            );
        }
    }
    m
}

/// A number: a TOML integer or float, converted to f32 as serde does (`as`).
fn number(ctx: &Ctx, name: &str, kind: &Kind, v: &Spanned<DeValue>) -> Result<f32, SceneError> {
    match v.get_ref() {
        DeValue::Integer(i) => i128::from_str_radix(i.as_str(), i.radix())
            .map(|x| x as f32)
            .map_err(|_| ctx.at(v.span(), format!("`{name}` = {i} is out of range"))),
        DeValue::Float(f) => {
            let s = f.as_str();
            match s.parse::<f64>() {
                // TOML's `inf` is infinite by intent; any other infinity is an overflow (as the
                // toml crate's own deserializer has it). NaN passes, to fail the range check.
                Ok(x) if !x.is_infinite() || s.contains("inf") => Ok(x as f32),
                _ => Err(ctx.at(v.span(), format!("`{name}` = {s} overflows"))),
            }
        }
        other => Err(ctx.at(
            v.span(),
            format!(
                "`{name}` must be {}, not {}",
                kind.describe(),
                a_type(other)
            ),
        )),
    }
}

/// `n` numbers in an array.
fn numbers<const N: usize>(
    ctx: &Ctx,
    key: &Key,
    v: &Spanned<DeValue>,
) -> Result<[f32; N], SceneError> {
    let name = key.name;
    let wrong = |what: String| {
        ctx.at(
            v.span(),
            format!("`{name}` must be {}, not {what}", key.kind.describe()),
        )
    };
    let DeValue::Array(a) = v.get_ref() else {
        return Err(wrong(a_type(v.get_ref()).to_owned()));
    };
    if a.len() != N {
        return Err(wrong(format!("an array of {}", a.len())));
    }
    let mut out = [0.0; N];
    for (o, e) in out.iter_mut().zip(a.iter()) {
        if !matches!(e.get_ref(), DeValue::Integer(_) | DeValue::Float(_)) {
            return Err(wrong(format!("an array holding {}", a_type(e.get_ref()))));
        }
        *o = number(ctx, name, &key.kind, e)?;
    }
    Ok(out)
}

/// The checked value of `key`.
fn value(ctx: &Ctx, key: &Key, v: &Spanned<DeValue>) -> Result<Val, SceneError> {
    let name = key.name;
    let err = |m: String| Err(ctx.at(v.span(), m));
    let finite3 = |a: [f32; 3]| -> Result<Vec3, SceneError> {
        let x = Vec3::from(a);
        if x.is_finite() {
            Ok(x)
        } else {
            Err(ctx.at(v.span(), format!("`{name}` must be finite")))
        }
    };
    let wrong = || {
        format!(
            "`{name}` must be {}, not {}",
            key.kind.describe(),
            a_type(v.get_ref())
        )
    };
    Ok(match &key.kind {
        Kind::Number(interval) => {
            let x = number(ctx, name, &key.kind, v)?;
            if !interval.contains(x) {
                let d = interval.to_string();
                let d = if d.starts_with(['(', '[']) {
                    format!("in {d}")
                } else {
                    d
                };
                return err(format!("`{name}` = {x} must be {d}"));
            }
            Val::Number(x)
        }
        Kind::Scale => {
            let s = match v.get_ref() {
                DeValue::Integer(_) | DeValue::Float(_) => {
                    Vec3::splat(number(ctx, name, &key.kind, v)?)
                }
                _ => finite3(numbers::<3>(ctx, key, v)?)?,
            };
            if !s.is_finite() {
                return err(format!("`{name}` must be finite"));
            }
            Val::Vec3(s)
        }
        Kind::Point => Val::Vec3(finite3(numbers::<3>(ctx, key, v)?)?),
        Kind::Direction => {
            let d = finite3(numbers::<3>(ctx, key, v)?)?;
            match d.try_normalize() {
                Some(u) => Val::Vec3(u),
                None => return err(format!("`{name}` must not be the zero vector")),
            }
        }
        Kind::Rgb(range) => {
            let c = finite3(numbers::<3>(ctx, key, v)?)?;
            if c.min_element() < 0.0 {
                return err(format!("`{name}` must not be negative"));
            }
            match range {
                RgbRange::Reflectance if c.max_element() > 1.0 => {
                    return err(format!("`{name}` must be in [0, 1]"));
                }
                RgbRange::Tint if !(veach_lights::luminance(c) > 0.0) => {
                    return err(format!("`{name}` must not be black"));
                }
                _ => {}
            }
            Val::Vec3(c)
        }
        Kind::Size => {
            let [w, h] = numbers::<2>(ctx, key, v)?;
            if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0) {
                return err(format!(
                    "`{name}` = [{w}, {h}] must be two positive numbers"
                ));
            }
            Val::Size(Vec2::new(w, h))
        }
        Kind::Bool => match v.get_ref() {
            DeValue::Boolean(b) => Val::Bool(*b),
            _ => return err(wrong()),
        },
        Kind::Material | Kind::File => match v.get_ref() {
            DeValue::String(s) => Val::Text(s.to_string()),
            _ => return err(wrong()),
        },
        Kind::Table(sub) => match v.get_ref() {
            DeValue::Table(t) => Val::Table(Box::new(table(
                ctx,
                sub,
                format!("`{name}`"),
                t,
                v.span(),
                false,
                None,
            )?)),
            _ => return err(wrong()),
        },
    })
}
