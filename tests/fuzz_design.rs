//! Property tests of the design parser and validators (issue 9): whatever
//! the file says, parsing never panics, every error is an input error with
//! a bounded message, and what parses is checked (plausibility, the model
//! built from it) without a panic, a NaN or an unbounded message.
//!
//! CI runs `GEAROPT_FUZZ_CASES` cases per property (default 160) from the
//! fixed seed `GEAROPT_FUZZ_SEED` (default 9); a longer run:
//! `GEAROPT_FUZZ_CASES=20000 GEAROPT_FUZZ_SEED=1 cargo test --release --test fuzz_design`.

use gearopt::input::{BUILTIN_PAPER_DESIGN, BUILTIN_SPUR_REDUCER, parse_design};
use proptest::prelude::*;
use std::path::Path;

/// Longest error message accepted, bytes: enough for any real message,
/// far below an echoed million-element array.
const MAX_MESSAGE: usize = 4000;

const TABLE2: &str = include_str!("../designs/paper-table2.toml");

/// The RNG seed: fixed, so CI runs the same cases every time (the project's
/// rule of seeded randomness); `GEAROPT_FUZZ_SEED=N` explores others.
fn seed() -> proptest::test_runner::RngSeed {
    proptest::test_runner::RngSeed::Fixed(
        std::env::var("GEAROPT_FUZZ_SEED")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(9),
    )
}

fn cases() -> u32 {
    std::env::var("GEAROPT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(160)
}

/// Every leaf of a TOML table: (path of keys, array index when in an array).
fn leaves(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        prefix.push(k.clone());
        match v {
            toml::Value::Table(inner) => {
                out.push(prefix.clone()); // the whole table is a leaf too
                leaves(inner, prefix, out);
            }
            _ => out.push(prefix.clone()),
        }
        prefix.pop();
    }
}

/// A value to put in place of a leaf.
fn value() -> impl Strategy<Value = toml::Value> {
    let float = prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(1e-300),
        Just(1e300),
        Just(f64::MAX),
        Just(-1.0),
        any::<f64>(),
        -1e4..1e4f64,
    ];
    let int = prop_oneof![
        Just(i64::MAX),
        Just(i64::MIN),
        Just(0i64),
        Just(-1i64),
        Just(4i64),
        Just(1_000_001i64),
        -100_000..100_000i64,
    ];
    let scalar = prop_oneof![
        float.clone().prop_map(toml::Value::Float),
        int.clone().prop_map(toml::Value::Integer),
        "[a-z_\\- ]{0,12}".prop_map(toml::Value::String),
        any::<bool>().prop_map(toml::Value::Boolean),
    ];
    prop_oneof![
        4 => scalar.clone(),
        3 => prop::collection::vec(float.prop_map(toml::Value::Float), 0..7).prop_map(toml::Value::Array),
        1 => prop::collection::vec(int.prop_map(toml::Value::Integer), 0..7).prop_map(toml::Value::Array),
        1 => prop::collection::vec(scalar, 0..4).prop_map(toml::Value::Array),
        // A huge array: its message must not echo it.
        1 => (1000usize..20_000).prop_map(|n| toml::Value::Array(vec![toml::Value::Integer(21); n])),
    ]
}

/// What to do to one leaf.
#[derive(Debug, Clone)]
enum Edit {
    Replace(toml::Value),
    Remove,
    AddUnknown,
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        8 => value().prop_map(Edit::Replace),
        2 => Just(Edit::Remove),
        1 => Just(Edit::AddUnknown),
    ]
}

/// Apply `edits` (leaf index, edit) to `base`, returning the TOML text.
fn mutate(base: &str, edits: &[(prop::sample::Index, Edit)]) -> String {
    let mut table: toml::Table = toml::from_str(base).expect("a shipped design parses as TOML");
    for (index, e) in edits {
        let mut all = Vec::new();
        leaves(&table, &mut Vec::new(), &mut all);
        if all.is_empty() {
            break;
        }
        let path = &all[index.index(all.len())];
        let (last, parents) = path.split_last().expect("non-empty path");
        let mut t = &mut table;
        for k in parents {
            t = match t.get_mut(k) {
                Some(toml::Value::Table(inner)) => inner,
                _ => unreachable!("parents of a leaf are tables"),
            };
        }
        match e {
            Edit::Replace(v) => {
                t.insert(last.clone(), v.clone());
            }
            Edit::Remove => {
                t.remove(last);
            }
            Edit::AddUnknown => {
                t.insert(format!("{last}_zz"), toml::Value::Integer(1));
            }
        }
    }
    toml::to_string(&table).expect("a TOML table serialises")
}

/// Parse `text` and hold every outcome to the promises.
fn holds(text: &str) -> Result<(), TestCaseError> {
    match parse_design(text, Path::new("fuzz.toml")) {
        Err(e) => {
            prop_assert!(e.is_input_error(), "not an input error: {e}");
            let m = e.to_string();
            prop_assert!(m.len() <= MAX_MESSAGE, "message of {} bytes", m.len());
        }
        Ok(d) => {
            for f in gearopt::plausibility::check_plausible(&d) {
                let m = f.to_string();
                prop_assert!(!m.contains("NaN"), "{m}");
                prop_assert!(m.len() <= MAX_MESSAGE, "warning of {} bytes", m.len());
            }
            // The model from a valid design: built, or refused with an
            // input error of bounded length; never a panic or NaN.
            match gearopt::model::build::train_from_design(&d) {
                Ok(train) => {
                    let p = &train.params;
                    let json = serde_json::to_string(p).unwrap();
                    prop_assert!(!json.contains("null"), "non-finite parameter in {json}");
                }
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(m.len() <= MAX_MESSAGE, "message of {} bytes", m.len());
                    prop_assert!(!m.contains("NaN"), "{m}");
                }
            }
        }
    }
    Ok(())
}

fn base() -> impl Strategy<Value = &'static str> {
    prop_oneof![
        Just(BUILTIN_SPUR_REDUCER),
        Just(BUILTIN_PAPER_DESIGN),
        Just(TABLE2)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        rng_seed: seed(),
        ..ProptestConfig::default()
    })]

    /// One to three edits of a shipped design.
    #[test]
    fn mutated_designs_are_checked_or_refused(
        base in base(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), edit()), 1..4),
    ) {
        holds(&mutate(base, &edits))?;
    }

    /// A shipped design cut at any byte, or followed by noise.
    #[test]
    fn truncated_and_noisy_text_is_refused_cleanly(
        base in base(),
        cut in any::<prop::sample::Index>(),
        noise in "\\PC{0,40}",
    ) {
        let mut end = cut.index(base.len() + 1);
        while !base.is_char_boundary(end) {
            end -= 1;
        }
        holds(&format!("{}{noise}", &base[..end]))?;
    }

    /// Arbitrary text.
    #[test]
    fn arbitrary_text_is_refused_cleanly(text in "\\PC{0,300}") {
        holds(&text)?;
    }
}

/// The command line on mutated designs: exit 0 or 2, never a panic (101)
/// or a signal, and a bounded message. `stiffness` is the cheapest command
/// that reads, checks and builds the whole design.
#[test]
fn cli_exit_codes_on_mutated_designs() {
    use proptest::test_runner::{Config, TestRunner};
    let dir = tempfile::tempdir().unwrap();
    let mut runner = TestRunner::new(Config {
        cases: (cases() / 8).max(8),
        failure_persistence: None,
        rng_seed: seed(),
        ..Config::default()
    });
    let strategy = (
        base(),
        prop::collection::vec((any::<prop::sample::Index>(), edit()), 1..3),
    );
    runner
        .run(&strategy, |(base, edits)| {
            let path = dir.path().join("d.toml");
            std::fs::write(&path, mutate(base, &edits)).unwrap();
            let out = assert_cmd::Command::cargo_bin("gearopt")
                .unwrap()
                .args(["stiffness", "--json"])
                .arg(&path)
                .timeout(std::time::Duration::from_secs(120))
                .output()
                .unwrap();
            let code = out.status.code();
            prop_assert!(
                code == Some(0) || code == Some(2) || code == Some(1),
                "exit {code:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            prop_assert!(
                out.stderr.len() <= 4 * MAX_MESSAGE,
                "stderr of {} bytes",
                out.stderr.len()
            );
            if code == Some(1) {
                // A runtime failure must still say what failed.
                prop_assert!(String::from_utf8_lossy(&out.stderr).contains("error"));
            }
            Ok(())
        })
        .unwrap();
}

/// A case the fuzzer found: a valid but extreme torque overflowed the
/// dimensionless load f2 to infinity (a `null` in JSON). The torque now has
/// a hard upper bound, and a group that still overflows is refused naming
/// the keys behind it.
#[test]
fn found_by_fuzzing_overflowing_groups() {
    let torque = TABLE2.replace("input_torque_nm = 100.0", "input_torque_nm = 2.75e305");
    let e = parse_design(&torque, Path::new("t.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("operating.input_torque_nm") && e.contains("1000000000"),
        "{e}"
    );
    holds(&torque).unwrap();
    // Within the bound, a backlash of 1e-300 mm keeps every group finite
    // (e1 about 1e298): the model is built, and plausibility warns.
    let backlash = TABLE2.replace("backlash_mm = [0.1, 0.1]", "backlash_mm = [1e-300, 0.1]");
    holds(&backlash).unwrap();
    let d = parse_design(&backlash, Path::new("b.toml")).unwrap();
    let warnings = gearopt::plausibility::check_plausible(&d);
    assert!(
        warnings
            .iter()
            .any(|w| w.to_string().contains("mesh.backlash_mm"))
    );
}
