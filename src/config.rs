//! Reading TOML input files (scenes, sweeps, materials, calibrations) the same way everywhere:
//! serde with unknown fields rejected, `--set dotted.path=value` overrides applied before the
//! file is interpreted, errors that name the file, the line and the field, and physical checks on
//! the values once parsed.

use crate::error::{Error, Result};
use serde::de::DeserializeOwned;
use std::path::Path;

/// One `--set key=value` override: a dotted path into the file and a TOML value.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted path, for example `liquid.viscosity_pa_s` or `effects.lubrication`.
    pub path: String,
    /// The value, parsed as TOML (numbers, booleans, arrays, inline tables); a bare word that is
    /// not valid TOML is taken as a string.
    pub value: toml::Value,
}

impl Override {
    /// Parse `key=value`.
    pub fn parse(text: &str) -> Result<Self> {
        let (path, raw) = text.split_once('=').ok_or_else(|| {
            Error::usage(
                "set",
                format!("`{text}`: expected key=value, for example drop.impact_speed_m_s=2.5"),
            )
        })?;
        let path = path.trim();
        if path.is_empty() || path.split('.').any(|p| p.is_empty()) {
            return Err(Error::usage(
                "set",
                format!("`{text}`: the key must be a dotted path such as liquid.viscosity_pa_s"),
            ));
        }
        Ok(Override { path: path.to_string(), value: parse_value(raw.trim()) })
    }

    /// Apply to a parsed document, creating intermediate tables where needed. Whether the path
    /// names a real field is decided by the typed deserialisation that follows, which rejects
    /// unknown fields.
    pub fn apply(&self, doc: &mut toml::Table) -> Result<()> {
        let mut table = doc;
        let parts: Vec<&str> = self.path.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            if i + 1 == parts.len() {
                table.insert((*part).to_string(), self.value.clone());
                return Ok(());
            }
            let entry =
                table.entry((*part).to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = entry.as_table_mut().ok_or_else(|| {
                Error::usage(
                    "set",
                    format!("{}: `{}` is a value, not a table", self.path, parts[..=i].join(".")),
                )
            })?;
        }
        Ok(())
    }
}

/// Parse a value as TOML; a bare word that is not TOML becomes a string.
pub fn parse_value(raw: &str) -> toml::Value {
    let wrapped = format!("v = {raw}");
    match wrapped.parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    }
}

/// Read `path` as TOML text into a table, with errors located by line and column.
pub fn read_table(path: &Path) -> Result<toml::Table> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    parse_table(path, &text)
}

/// Parse TOML text that came from `path`.
pub fn parse_table(path: &Path, text: &str) -> Result<toml::Table> {
    text.parse::<toml::Table>()
        .map_err(|e| Error::input(path, locate(text, e.span()), e.message().to_string()))
}

/// Read a typed file: parse, apply overrides, then deserialise with unknown fields rejected
/// (the types use `#[serde(deny_unknown_fields)]`).
pub fn load<T: DeserializeOwned>(path: &Path, overrides: &[Override]) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    from_text(path, &text, overrides)
}

/// As [`load`], from text already read. An error names the dotted field it is about and says
/// what the field expects (`drop.diameter_m: expected a number, got the string "big"`).
pub fn from_text<T: DeserializeOwned>(path: &Path, text: &str, overrides: &[Override]) -> Result<T> {
    from_text_renamed(path, text, overrides, &[]).map(|(t, _)| t)
}

/// A field's old name and the name it has now (dotted paths). A file or an override that uses
/// the old name still loads, read under the new name, with a note that names the new one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Renamed {
    /// The old dotted path, such as `drop.speed_m_s`.
    pub old: &'static str,
    /// The dotted path now, such as `drop.impact_speed_m_s`.
    pub new: &'static str,
}

/// As [`load`], reading fields under their old names too: returns the value and one note per old
/// name met (`scene.toml: drop.speed_m_s is an old name: read as drop.impact_speed_m_s ...`).
/// A file that gives a field under both names is refused, naming both.
pub fn load_renamed<T: DeserializeOwned>(
    path: &Path,
    overrides: &[Override],
    renames: &[Renamed],
) -> Result<(T, Vec<String>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    from_text_renamed(path, &text, overrides, renames)
}

/// As [`load_renamed`], from text already read.
pub fn from_text_renamed<T: DeserializeOwned>(
    path: &Path,
    text: &str,
    overrides: &[Override],
    renames: &[Renamed],
) -> Result<(T, Vec<String>)> {
    let mut table = parse_table(path, text)?;
    let mut notes = vec![];
    for r in renames {
        rename_field(path, &mut table, r.old, r.new, "", &mut notes)?;
    }
    let renamed_in_file = !notes.is_empty();
    let overrides: Vec<Override> = overrides
        .iter()
        .map(|o| {
            let mut o = o.clone();
            for r in renames {
                let rest = o.path.strip_prefix(r.old).filter(|rest| rest.is_empty() || rest.starts_with('.'));
                if let Some(rest) = rest {
                    notes.push(format!("the override {} is an old name: read as {}{rest}", o.path, r.new));
                    o.path = format!("{}{rest}", r.new);
                }
            }
            o
        })
        .collect();
    for o in &overrides {
        o.apply(&mut table)?;
    }
    // Re-serialising puts the overridden document through the same typed reader; spans then
    // refer to the re-serialised text, so locate errors by field rather than line when overridden.
    let value = if overrides.is_empty() && !renamed_in_file {
        typed(text).map_err(|(field, e)| {
            Error::input(path, with_field(locate(text, e.span()), &field), plain_message(e.message()))
        })
    } else {
        let merged = toml::to_string(&table).map_err(|e| Error::Failed(e.to_string()))?;
        typed(&merged).map_err(|(field, e)| {
            let message = plain_message(e.message());
            if overrides.iter().any(|o| !field.is_empty() && field.starts_with(&o.path)) {
                return Error::input(path, field, format!("{message} (given as an override)"));
            }
            if overrides.is_empty() {
                return Error::input(path, with_field("document".into(), &field), message);
            }
            let names: Vec<&str> = overrides.iter().map(|o| o.path.as_str()).collect();
            let place = format!("with the overrides {}", names.join(", "));
            Error::input(path, with_field(place, &field), message)
        })
    }?;
    Ok((value, notes))
}

fn get_path<'t>(table: &'t toml::Table, dotted: &str) -> Option<&'t toml::Value> {
    let (head, last) = match dotted.rsplit_once('.') {
        Some((h, l)) => (Some(h), l),
        None => (None, dotted),
    };
    let mut t = table;
    for part in head.into_iter().flat_map(|h| h.split('.')) {
        t = t.get(part)?.as_table()?;
    }
    t.get(last)
}

/// Move the field `old` of `table` to `new`, with a note; `prefix` is where `table` sits in the
/// file (`target[1].`). A path `array[].field` renames the field in every table of the array.
fn rename_field(
    path: &Path,
    table: &mut toml::Table,
    old: &str,
    new: &str,
    prefix: &str,
    notes: &mut Vec<String>,
) -> Result<()> {
    if let (Some((array, old_rest)), Some((_, new_rest))) = (old.split_once("[]."), new.split_once("[].")) {
        let Some(toml::Value::Array(items)) = get_path_mut(table, array) else { return Ok(()) };
        for (i, item) in items.iter_mut().enumerate() {
            if let Some(t) = item.as_table_mut() {
                rename_field(path, t, old_rest, new_rest, &format!("{prefix}{array}[{i}]."), notes)?;
            }
        }
        return Ok(());
    }
    if let Some(value) = take_path(table, old) {
        let (old_in_file, new_in_file) = (format!("{prefix}{old}"), format!("{prefix}{new}"));
        if get_path(table, new).is_some() {
            return Err(Error::input(
                path,
                old_in_file,
                format!(
                    "is the old name of {new_in_file}, which the file also gives: keep only {new_in_file}"
                ),
            ));
        }
        insert_path(table, new, value);
        notes.push(format!(
            "{}: {old_in_file} is an old name: read as {new_in_file} (rename it in the file)",
            path.display()
        ));
    }
    Ok(())
}

fn get_path_mut<'t>(table: &'t mut toml::Table, dotted: &str) -> Option<&'t mut toml::Value> {
    match dotted.split_once('.') {
        None => table.get_mut(dotted),
        Some((head, rest)) => get_path_mut(table.get_mut(head)?.as_table_mut()?, rest),
    }
}

/// Remove a dotted path, and the tables it leaves empty.
fn take_path(table: &mut toml::Table, dotted: &str) -> Option<toml::Value> {
    match dotted.split_once('.') {
        None => table.remove(dotted),
        Some((head, rest)) => {
            let inner = table.get_mut(head)?.as_table_mut()?;
            let v = take_path(inner, rest)?;
            if inner.is_empty() {
                table.remove(head);
            }
            Some(v)
        }
    }
}

fn insert_path(table: &mut toml::Table, dotted: &str, value: toml::Value) {
    match dotted.split_once('.') {
        None => {
            table.insert(dotted.to_string(), value);
        }
        Some((head, rest)) => {
            let entry =
                table.entry(head.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let Some(inner) = entry.as_table_mut() {
                insert_path(inner, rest, value);
            }
        }
    }
}

/// Deserialise, keeping the dotted path of the field an error is about ("" for the document).
fn typed<T: DeserializeOwned>(text: &str) -> std::result::Result<T, (String, toml::de::Error)> {
    serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
        let field = e.path().to_string();
        let field = if field == "." { String::new() } else { field };
        (field, e.into_inner())
    })
}

fn with_field(place: String, field: &str) -> String {
    if field.is_empty() {
        place
    } else {
        format!("{place}: {field}")
    }
}

/// Serde's wording of a type error, in the user's terms: `invalid type: string "big", expected
/// f64` becomes `expected a number, got the string "big"`; an untagged enum's says which forms
/// the field accepts.
pub fn plain_message(message: &str) -> String {
    if let Some(rest) = message.strip_prefix("invalid type: ") {
        if let Some((got, expected)) = rest.rsplit_once(", expected ") {
            return format!("expected {}, got {}", plain_expected(expected), plain_got(got));
        }
    }
    if let Some(rest) = message.strip_prefix("invalid value: ") {
        if let Some((got, expected)) = rest.rsplit_once(", expected ") {
            return format!("expected {}, got {}", plain_expected(expected), plain_got(got));
        }
    }
    if let Some(name) = message.strip_prefix("data did not match any variant of untagged enum ") {
        let name = name.trim();
        return match UNTAGGED_FORMS.iter().find(|(n, _)| *n == name) {
            Some((_, forms)) => format!("expected {forms}"),
            None => format!("expected one of the forms of {name}"),
        };
    }
    if message == "wanted string or table" {
        // toml's word for an enum given as something else.
        return "expected one of its names, as a string".into();
    }
    message.to_string()
}

/// The forms each untagged enum of the input files accepts (serde only names the enum).
const UNTAGGED_FORMS: &[(&str, &str)] = &[
    (
        "EffectsChoice",
        "\"auto\" or a list of effect names, such as [\"hertz\", \"lubrication\"] (hertz, lubrication, \
         gravity, dry_restitution, capillary)",
    ),
    ("Seeds", "a list of seeds, such as [1, 2, 3], or a table such as { first = 1, count = 8 }"),
    (
        "Values",
        "a list of values, such as [0.5, 1.0], or a range such as { from = 0.5, to = 2.0, count = 4 } \
         (with spacing = \"linear\" or \"log\")",
    ),
];

fn plain_expected(expected: &str) -> String {
    let e = expected.trim();
    match e {
        "f64" | "f32" => "a number".into(),
        "u64" | "u32" | "u16" | "u8" | "usize" => "a whole number ≥ 0".into(),
        "i64" | "i32" | "i16" | "i8" | "isize" => "a whole number".into(),
        "a boolean" => "true or false".into(),
        "a sequence" => "a list".into(),
        "a map" => "a table".into(),
        _ if e.starts_with("struct ") => "a table".into(),
        _ if e.starts_with("a sequence") => "a list".into(),
        _ => e.to_string(),
    }
}

fn plain_got(got: &str) -> String {
    let g = got.trim();
    let quoted = |prefix: &str| g.strip_prefix(prefix).map(|v| v.trim_matches('`').to_string());
    if let Some(v) = g.strip_prefix("string ") {
        return format!("the string {v}");
    }
    if let Some(v) = quoted("integer ") {
        return format!("the whole number {v}");
    }
    if let Some(v) = quoted("floating point ") {
        return format!("the number {v}");
    }
    if let Some(v) = quoted("boolean ") {
        return v;
    }
    match g {
        "sequence" => "a list".into(),
        "map" => "a table".into(),
        _ => g.to_string(),
    }
}

fn locate(text: &str, span: Option<std::ops::Range<usize>>) -> String {
    match span {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}")
        }
        None => "document".to_string(),
    }
}

/// Physical checks on parsed values, each error naming the file and the dotted field.
#[derive(Debug, Clone, Copy)]
pub struct Checker<'a> {
    file: &'a Path,
}

impl<'a> Checker<'a> {
    /// Checks whose errors name `file`.
    pub fn new(file: &'a Path) -> Self {
        Checker { file }
    }

    /// The file being checked.
    pub fn file(&self) -> &Path {
        self.file
    }

    /// An error at `field`.
    pub fn fail(&self, field: &str, message: impl Into<String>) -> Error {
        Error::input(self.file, field, message)
    }

    /// A finite number.
    pub fn finite(&self, field: &str, value: f64) -> Result<f64> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.fail(field, format!("expected a finite number, got {value}")))
        }
    }

    /// A finite number > 0.
    pub fn positive(&self, field: &str, value: f64) -> Result<f64> {
        self.finite(field, value)?;
        if value > 0.0 {
            Ok(value)
        } else {
            Err(self.fail(field, format!("expected a number > 0, got {value}")))
        }
    }

    /// A finite number ≥ 0.
    pub fn non_negative(&self, field: &str, value: f64) -> Result<f64> {
        self.finite(field, value)?;
        if value >= 0.0 {
            Ok(value)
        } else {
            Err(self.fail(field, format!("expected a number ≥ 0, got {value}")))
        }
    }

    /// A finite number in the closed interval [lo, hi].
    pub fn within(&self, field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
        self.finite(field, value)?;
        if (lo..=hi).contains(&value) {
            Ok(value)
        } else {
            Err(self.fail(field, format!("expected a number in [{lo}, {hi}], got {value}")))
        }
    }

    /// A finite number with lo < value < hi.
    pub fn strictly_within(&self, field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
        self.finite(field, value)?;
        if value > lo && value < hi {
            Ok(value)
        } else {
            Err(self.fail(field, format!("expected a number strictly between {lo} and {hi}, got {value}")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        speed_m_s: f64,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        drop: Inner,
        #[allow(dead_code)]
        name: String,
    }

    #[test]
    fn override_replaces_a_nested_number() {
        let o = Override::parse("drop.speed_m_s=2.5").unwrap();
        let d: Doc = from_text(Path::new("s.toml"), "name = \"a\"\n[drop]\nspeed_m_s = 1.0\n", &[o]).unwrap();
        assert_eq!(d.drop.speed_m_s, 2.5);
    }

    #[test]
    fn override_of_an_unknown_field_is_rejected_naming_it() {
        let o = Override::parse("drop.sped_m_s=2.5").unwrap();
        let e = from_text::<Doc>(Path::new("s.toml"), "name = \"a\"\n[drop]\nspeed_m_s = 1.0\n", &[o])
            .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("sped_m_s") && msg.contains("s.toml"), "{msg}");
        assert!(e.is_bad_input());
    }

    #[test]
    fn unknown_field_in_file_names_line_and_field() {
        let e =
            from_text::<Doc>(Path::new("s.toml"), "name = \"a\"\n[drop]\nspeed_m_s = 1.0\ncolour = 3\n", &[])
                .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("line 4") && msg.contains("colour"), "{msg}");
    }

    #[test]
    fn type_errors_name_the_dotted_field_and_what_it_expects() {
        let e = from_text::<Doc>(Path::new("s.toml"), "name = \"a\"\n[drop]\nspeed_m_s = \"big\"\n", &[])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3, column 13: drop.speed_m_s: expected a number, got the string \"big\""),
            "{e}"
        );
        let o = Override::parse("drop.speed_m_s=true").unwrap();
        let e = from_text::<Doc>(Path::new("s.toml"), "name = \"a\"\n[drop]\nspeed_m_s = 1.0\n", &[o])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("s.toml: drop.speed_m_s: expected a number, got true (given as an override)"),
            "{e}"
        );
        let e = from_text::<Doc>(Path::new("s.toml"), "name = 3\n[drop]\nspeed_m_s = 1.0\n", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("name: expected a string, got the whole number 3"), "{e}");
    }

    #[test]
    fn old_names_load_with_a_note_naming_the_new_one() {
        const RENAMES: &[Renamed] =
            &[Renamed { old: "drop.sped_m_s", new: "drop.speed_m_s" }, Renamed { old: "title", new: "name" }];
        let p = Path::new("s.toml");
        let (d, notes): (Doc, _) =
            from_text_renamed(p, "title = \"a\"\n[drop]\nsped_m_s = 1.5\n", &[], RENAMES).unwrap();
        assert_eq!((d.name.as_str(), d.drop.speed_m_s), ("a", 1.5));
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(
            notes[0].contains("s.toml: drop.sped_m_s is an old name: read as drop.speed_m_s"),
            "{notes:?}"
        );
        // An override under the old name reaches the new field.
        let o = Override::parse("drop.sped_m_s=3").unwrap();
        let (d, notes): (Doc, _) =
            from_text_renamed(p, "name = \"a\"\n[drop]\nspeed_m_s = 1.0\n", &[o], RENAMES).unwrap();
        assert_eq!(d.drop.speed_m_s, 3.0);
        assert!(
            notes[0].contains("the override drop.sped_m_s is an old name: read as drop.speed_m_s"),
            "{notes:?}"
        );
        // Both names in one file: refused, naming both.
        let e = from_text_renamed::<Doc>(
            p,
            "name = \"a\"\n[drop]\nspeed_m_s = 1.0\nsped_m_s = 2.0\n",
            &[],
            RENAMES,
        )
        .unwrap_err();
        assert!(
            e.is_bad_input() && e.to_string().contains("drop.sped_m_s: is the old name of drop.speed_m_s"),
            "{e}"
        );
        // Without old names, errors keep their line.
        let e = from_text_renamed::<Doc>(p, "name = \"a\"\n[drop]\nspeed_m_s = \"x\"\n", &[], RENAMES)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3"), "{e}");
    }

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Entry {
        particle_weber: f64,
    }
    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Listing {
        target: Vec<Entry>,
    }

    #[test]
    fn old_names_inside_an_array_of_tables_load_per_element() {
        const RENAMES: &[Renamed] = &[Renamed { old: "target[].we_p", new: "target[].particle_weber" }];
        let p = Path::new("c.toml");
        let text = "[[target]]\nwe_p = 14.0\n[[target]]\nparticle_weber = 20.0\n";
        let (l, notes): (Listing, _) = from_text_renamed(p, text, &[], RENAMES).unwrap();
        assert_eq!((l.target[0].particle_weber, l.target[1].particle_weber), (14.0, 20.0));
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].contains("c.toml: target[0].we_p is an old name: read as target[0].particle_weber"),
            "{notes:?}"
        );
        let both = "[[target]]\nwe_p = 14.0\nparticle_weber = 14.0\n";
        let e = from_text_renamed::<Listing>(p, both, &[], RENAMES).unwrap_err();
        assert!(
            e.is_bad_input()
                && e.to_string().contains("target[0].we_p: is the old name of target[0].particle_weber"),
            "{e}"
        );
    }

    #[test]
    fn bare_words_become_strings() {
        assert_eq!(parse_value("auto"), toml::Value::String("auto".into()));
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("[1, 2]").as_array().unwrap().len(), 2);
    }

    #[test]
    fn malformed_override_is_a_usage_error() {
        assert!(Override::parse("novalue").unwrap_err().is_bad_input());
        assert!(Override::parse("a..b=1").is_err());
    }

    #[test]
    fn checker_names_the_field() {
        let c = Checker::new(Path::new("scene.toml"));
        let e = c.positive("particle.radius_m", -1.0).unwrap_err().to_string();
        assert!(e.contains("scene.toml") && e.contains("particle.radius_m") && e.contains("> 0"), "{e}");
        assert!(c.within("wall.beta", 1.5, 0.0, 1.0).is_err());
        assert!(c.finite("x", f64::NAN).is_err());
        assert!(c.strictly_within("phi", 0.64, 0.0, 0.64).is_err());
    }
}
