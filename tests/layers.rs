//! The library's layers run one way: no top-level module imports a module
//! listed after it in README's Layout section (bottom layer first), so the
//! README's order is the architecture and this test keeps both true.
//!
//! Read from the sources: every `crate::NAME` outside comments and outside
//! `#[cfg(test)]` code (unit tests may reach up for fixtures) is an edge
//! from the file's top-level module to `NAME`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The top-level modules in the order of README's Layout section.
fn layout_order() -> Vec<String> {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md");
    let section = readme
        .split("\n## Layout")
        .nth(1)
        .expect("README has a '## Layout' section");
    let section = section.split("\n## ").next().unwrap();
    section
        .lines()
        .filter_map(|l| {
            // "N. `name`: ..." list items.
            let (num, rest) = l.trim_start().split_once(". `")?;
            num.parse::<u32>().ok()?;
            Some(rest.split('`').next()?.to_string())
        })
        .collect()
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source of `text` without comments and without the code from the
/// first `#[cfg(test)]` on (test modules close the files that have them).
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap();
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `crate::NAME` references in `code`.
fn crate_refs(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let before = rest[..i].chars().last();
        rest = &rest[i + "crate::".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // e.g. `gearopt_crate::`
        }
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
    }
    out
}

/// Edges `module -> imported module -> files` of the library.
fn edges() -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut g: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap().to_string_lossy().to_string();
        let top = rel
            .split('/')
            .next()
            .unwrap()
            .trim_end_matches(".rs")
            .to_string();
        if top == "main" || top == "lib" || top == "cli" || rel.ends_with("/tests.rs") {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        for to in crate_refs(&code) {
            if to != top {
                g.entry(top.clone())
                    .or_default()
                    .entry(to)
                    .or_default()
                    .insert(rel.clone());
            }
        }
    }
    g
}

/// The modules `src/lib.rs` declares (public or crate-private).
fn declared_modules() -> BTreeSet<String> {
    let lib =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    lib.lines()
        .filter_map(|l| {
            let l = l.trim();
            l.strip_prefix("pub mod ")
                .or_else(|| l.strip_prefix("pub(crate) mod "))
        })
        .map(|m| m.trim_end_matches(';').to_string())
        .collect()
}

#[test]
fn readme_layout_lists_every_module_once() {
    let order = layout_order();
    let listed: BTreeSet<String> = order.iter().cloned().collect();
    assert_eq!(
        listed.len(),
        order.len(),
        "a module listed twice: {order:?}"
    );
    let declared = declared_modules();
    let missing: Vec<_> = declared.difference(&listed).collect();
    assert!(missing.is_empty(), "README Layout omits {missing:?}");
    let extra: Vec<_> = listed
        .difference(&declared)
        .filter(|m| *m != "cli")
        .collect();
    assert!(extra.is_empty(), "README Layout lists unknown {extra:?}");
}

#[test]
fn no_module_imports_a_module_above_it() {
    let order = layout_order();
    let rank = |m: &str| order.iter().position(|o| o == m);
    let mut upward = Vec::new();
    for (from, tos) in edges() {
        let Some(rf) = rank(&from) else {
            panic!("module {from} is not in README's Layout section");
        };
        for (to, files) in tos {
            match rank(&to) {
                Some(rt) if rt > rf => upward.push(format!("{from} -> {to} ({files:?})")),
                Some(_) => {}
                // `crate::Error` and other re-exports of lib.rs.
                None if to.chars().next().is_some_and(|c| c.is_lowercase()) => {
                    panic!("{from} refers to crate::{to}, which is not a module of the Layout")
                }
                None => {}
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

#[test]
fn the_checker_sees_an_upward_import() {
    // The parts of the check on a synthetic file: a comment and test code
    // do not count, a path in code does.
    let code = code_of(
        "use crate::error::Result; // crate::design in a comment\n\
         fn f() { crate::analysis::simulate(); }\n\
         #[cfg(test)]\nmod tests { use crate::report::x; }",
    );
    let refs = crate_refs(&code);
    assert_eq!(
        refs,
        BTreeSet::from(["analysis".to_string(), "error".to_string()])
    );
}

#[test]
fn code_cites_the_projects_own_model_document() {
    // MODEL.md is not in the repository; comments cite docs/model.md.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let offenders: Vec<String> = files
        .iter()
        .filter(|f| std::fs::read_to_string(f).unwrap().contains("MODEL.md"))
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        offenders.is_empty(),
        "cite docs/model.md, not MODEL.md: {offenders:?}"
    );
}
