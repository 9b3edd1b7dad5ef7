//! `--set TABLE.KEY=VALUE` overrides of a design file, applied to the TOML table before it is checked.

use std::fmt;
use std::path::Path;

use serde::Deserialize;

use super::{Design, RawDesign, check, parse_design, read_design_text};

use crate::error::{Error, Result};

/// One override of a design value, written `TABLE.KEY=VALUE` (the command
/// line's `--set`), applied to the parsed file before it is deserialized and
/// checked, so an override is validated exactly like the same edit in the file.
///
/// * The key is a dotted path of bare TOML keys (letters, digits, `_`, `-`):
///   `stiffness.harmonics`, `operating.input_speed_rpm`, or a top-level key
///   such as `name`, `teeth`, `phi2`. Tables on the path are created when
///   missing; an array is set whole (`mesh.damping_ratio=[0.05, 0.05]`).
/// * The value is a TOML value: `128`, `0.05`, `true`, `"text"`, `[3000, 9000]`,
///   `{ shape = "rectangular" }` (an inline table replaces the whole table).
///   A bare word that is not valid TOML (letters first, then letters, digits,
///   spaces and `_ - . / + :`) is taken as a string, so `advisor.directions=up`,
///   `numerics.steps_per_period=auto` and `name=EV reducer` need no quotes;
///   TOML's own words win (`true`, `false`, `inf`, `nan`).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOverride {
    arg: String,
    keys: Vec<String>,
    pub(super) value: toml::Value,
}

impl DesignOverride {
    /// Parse `TABLE.KEY=VALUE`; an [`Error::Invalid`] naming `--set` and the
    /// argument when the key path is empty or malformed or the value is not
    /// a TOML value.
    pub fn parse(arg: &str) -> Result<Self> {
        let bad = |why: String| Error::invalid("--set", format!("`{arg}`"), why);
        let Some((key, value)) = arg.split_once('=') else {
            return Err(bad("TABLE.KEY=VALUE (no `=` found)".into()));
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("TABLE.KEY=VALUE with a non-empty key".into()));
        }
        let keys: Vec<String> = key.split('.').map(|k| k.trim().to_owned()).collect();
        let bare = |k: &str| {
            !k.is_empty()
                && k.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        };
        if let Some(k) = keys.iter().find(|k| !bare(k)) {
            return Err(bad(format!(
                "TABLE.KEY=VALUE with keys of letters, digits, `_` and `-` joined by dots \
                 (set an array whole: key=[a, b]); `{k}` is not such a key"
            )));
        }
        let value = parse_override_value(value.trim()).map_err(|why| {
            bad(format!(
                "TABLE.KEY=VALUE with VALUE a TOML value (a number, true/false, \"text\", \
                 [a, b]) or a bare word; {why}"
            ))
        })?;
        Ok(DesignOverride {
            arg: arg.to_owned(),
            keys,
            value,
        })
    }

    /// The argument as written, `TABLE.KEY=VALUE`.
    pub fn as_str(&self) -> &str {
        &self.arg
    }

    /// The dotted key path, e.g. `stiffness.harmonics`.
    pub fn key(&self) -> String {
        self.keys.join(".")
    }

    /// Set the value in `root`, creating missing tables on the way.
    fn apply(&self, root: &mut toml::Table) -> Result<()> {
        let (last, parents) = self
            .keys
            .split_last()
            .expect("parse keeps one key at least");
        let mut table = root;
        for (depth, k) in parents.iter().enumerate() {
            let entry = table
                .entry(k.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                other => {
                    return Err(Error::invalid(
                        "--set",
                        format!("`{}`", self.arg),
                        format!(
                            "a key path through tables, but `{}` is a {} in the design",
                            self.keys[..=depth].join("."),
                            other.type_str()
                        ),
                    ));
                }
            };
        }
        table.insert(last.clone(), self.value.clone());
        Ok(())
    }
}

impl std::str::FromStr for DesignOverride {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        DesignOverride::parse(s)
    }
}

impl fmt::Display for DesignOverride {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.arg)
    }
}

/// A TOML value, or a bare word as a string; the reason when neither.
pub(super) fn parse_override_value(text: &str) -> std::result::Result<toml::Value, String> {
    let doc = format!("v = {text}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) if t.len() == 1 => Ok(t.remove("v").expect("the one key")),
        Ok(_) => Err("found more than one value".into()),
        Err(e) => {
            let first = text.chars().next();
            let word = first.is_some_and(char::is_alphabetic)
                && text
                    .chars()
                    .all(|c| c.is_alphanumeric() || " _-./+:".contains(c));
            if word {
                return Ok(toml::Value::String(text.to_owned()));
            }
            if text.is_empty() {
                return Err("the value is empty (write \"\" for an empty string)".into());
            }
            Err(format!("`{text}`: {}", e.message()))
        }
    }
}

/// [`load_design`](crate::input::load_design) with overrides applied in order (later ones win).
pub fn load_design_with(path: &Path, overrides: &[DesignOverride]) -> Result<Design> {
    let text = read_design_text(path)?;
    parse_design_with(&text, path, overrides)
}

/// [`parse_design`] with overrides applied in order (later ones win): the
/// text is parsed into a TOML table, every override sets its value, then the
/// table is deserialized and checked exactly like a file. A problem with an
/// override (unknown key, wrong type, missing keys in a table it created) is
/// an [`Error::Parse`] naming the `--set` argument; a value out of range is
/// the usual [`Error::Invalid`] naming the dotted key. Without overrides this
/// is [`parse_design`].
pub fn parse_design_with(
    text: &str,
    origin: &Path,
    overrides: &[DesignOverride],
) -> Result<Design> {
    if overrides.is_empty() {
        return parse_design(text, origin);
    }
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| Error::parse(origin, &e.to_string()))?;
    for o in overrides {
        o.apply(&mut table)?;
    }
    let raw = match RawDesign::deserialize(table) {
        Ok(raw) => raw,
        Err(e) => return Err(attribute(&e, text, origin, overrides)),
    };
    check(raw, origin)
}

/// Blame a deserialization error of an overridden design on the last
/// override whose key path leads to (or through) the offending key; on the
/// file when none does.
pub(super) fn attribute(
    e: &toml::de::Error,
    text: &str,
    origin: &Path,
    overrides: &[DesignOverride],
) -> Error {
    let message = e.message().trim_end();
    // Display is the message, then "in `a.b`" for the key path (private field).
    let shown = e.to_string();
    let within = shown
        .strip_prefix(message)
        .map(str::trim)
        .and_then(|r| r.strip_prefix("in `"))
        .and_then(|r| r.strip_suffix('`'))
        .unwrap_or("");
    let mut key: Vec<&str> = within.split('.').filter(|k| !k.is_empty()).collect();
    if let Some(rest) = message.strip_prefix("unknown field `")
        && let Some((field, _)) = rest.split_once('`')
    {
        key.push(field);
    }
    let related = |o: &DesignOverride| {
        let n = o.keys.len().min(key.len());
        n > 0 && o.keys[..n].iter().zip(&key[..n]).all(|(a, b)| a == b)
    };
    let place = if within.is_empty() {
        String::new()
    } else {
        format!(" (in `{within}`)")
    };
    if let Some(o) = overrides.iter().rev().find(|o| related(o)) {
        return Error::parse(origin, &format!("--set `{}`: {message}{place}", o.arg));
    }
    // The file's own mistake: report it as for the file alone, with its line.
    match toml::from_str::<RawDesign>(text) {
        Err(file) => Error::parse(origin, &file.to_string()),
        Ok(_) => Error::parse(
            origin,
            &format!("with the --set overrides: {message}{place}"),
        ),
    }
}
