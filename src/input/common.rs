//! Validators and value shapes shared by the sections of a design file (intervals, integers, fixed-length arrays, bands, `"auto"`).

use std::fmt;
use std::path::Path;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Unexpected, Visitor};

use crate::error::{Error, Result, check_positive};

/// An integer or a word (checked later against `"auto"`, so the message can
/// name the key).
pub(super) enum IntOrWord {
    Int(i64),
    Word(String),
}

impl<'de> Deserialize<'de> for IntOrWord {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = IntOrWord;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an integer or the string \"auto\"")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<IntOrWord, E> {
                Ok(IntOrWord::Int(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<IntOrWord, E> {
                i64::try_from(v)
                    .map(IntOrWord::Int)
                    .map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &self))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<IntOrWord, E> {
                Ok(IntOrWord::Word(v.to_owned()))
            }
        }
        d.deserialize_any(V)
    }
}

/// A number (meaning "the same for every stage") or an array of numbers.
pub(super) enum OneOrList {
    One(f64),
    List(Vec<f64>),
}

impl<'de> Deserialize<'de> for OneOrList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = OneOrList;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<OneOrList, E> {
                Ok(OneOrList::One(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<OneOrList, E> {
                Ok(OneOrList::One(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<OneOrList, E> {
                Ok(OneOrList::One(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<OneOrList, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(OneOrList::List(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// A structural problem (missing key, mixed forms, key not used with this
/// choice): reported like a parse error, against the file.
pub(super) fn structural(origin: &Path, message: impl Into<String>) -> Error {
    Error::parse(origin, &message.into())
}

pub(super) fn missing(origin: &Path, key: &str, why: &str) -> Error {
    structural(origin, format!("missing key `{key}` ({why})"))
}

/// `value` finite and in an interval whose ends may be open; `note` is
/// appended to the expected range.
pub(super) fn check_interval(
    field: &str,
    value: f64,
    (lo, lo_closed): (f64, bool),
    (hi, hi_closed): (f64, bool),
) -> Result<f64> {
    let above = if lo_closed { value >= lo } else { value > lo };
    let below = if hi_closed { value <= hi } else { value < hi };
    if value.is_finite() && above && below {
        Ok(value)
    } else {
        let (l, r) = (
            if lo_closed { '[' } else { '(' },
            if hi_closed { ']' } else { ')' },
        );
        Err(Error::invalid(
            field,
            value,
            format!("a number in {l}{lo}, {hi}{r}"),
        ))
    }
}

/// Damping ratios: [0, 10).
pub(super) fn check_damping(field: &str, value: f64) -> Result<f64> {
    check_interval(field, value, (0.0, true), (10.0, false))
}

pub(super) fn check_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(field, value, "a finite number"))
    }
}

pub(super) fn check_int(field: &str, value: i64, (lo, hi): (u32, u32)) -> Result<u32> {
    if value >= i64::from(lo) && value <= i64::from(hi) {
        Ok(value as u32)
    } else {
        Err(Error::invalid(
            field,
            value,
            format!("an integer in [{lo}, {hi}]"),
        ))
    }
}

pub(super) fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| x.to_string()).collect();
    format!("[{}]", items.join(", "))
}

/// Exactly `N` numbers, each passing `check` under the name `field[i]`.
pub(super) fn each<const N: usize>(
    field: &str,
    v: Vec<f64>,
    check: impl Fn(&str, f64) -> Result<f64>,
) -> Result<[f64; N]> {
    let len = v.len();
    let arr: [f64; N] = v.try_into().map_err(|v: Vec<f64>| {
        Error::invalid(
            field,
            fmt_list(&v),
            format!("an array of {N} numbers (got {len})"),
        )
    })?;
    for (i, x) in arr.iter().enumerate() {
        check(&format!("{field}[{i}]"), *x)?;
    }
    Ok(arr)
}

/// A band [lo, hi] with 0 < lo <= hi.
pub(super) fn check_band(field: &str, v: Vec<f64>) -> Result<[f64; 2]> {
    let band = each::<2>(field, v, check_positive)?;
    if band[0] <= band[1] {
        Ok(band)
    } else {
        Err(Error::invalid(
            field,
            fmt_list(&band),
            "a band [lo, hi] with 0 < lo <= hi",
        ))
    }
}

pub(super) fn int_or_auto(field: &str, v: IntOrWord, range: (u32, u32)) -> Result<Option<u32>> {
    let expected = || format!("an integer in [{}, {}] or \"auto\"", range.0, range.1);
    match v {
        IntOrWord::Word(w) if w == "auto" => Ok(None),
        IntOrWord::Word(w) => Err(Error::invalid(field, format!("{w:?}"), expected())),
        IntOrWord::Int(n) => check_int(field, n, range)
            .map(Some)
            .map_err(|_| Error::invalid(field, n, expected())),
    }
}
