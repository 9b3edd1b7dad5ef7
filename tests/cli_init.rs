//! `gearopt init`: templates that parse, check and never clobber a file.

use assert_cmd::Command;

fn gearopt() -> Command {
    Command::cargo_bin("gearopt").unwrap()
}

#[test]
fn init_writes_a_template_that_checks() {
    let dir = tempfile::tempdir().unwrap();
    let out = gearopt()
        .current_dir(dir.path())
        .args(["init", "--kind", "industrial"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let path = dir.path().join("design.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("input_power_kw = 22.0"), "{text}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("gearopt check design.toml"));
    // The file checks at its single speed, with no plausibility warning.
    let check = gearopt()
        .args(["check", "--json", "--quiet"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(check.status.code(), Some(0), "{check:?}");
    assert!(
        check.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
    assert_eq!(v["objective"]["speeds"], 1);
}

#[test]
fn init_never_overwrites_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.toml");
    std::fs::write(&path, "my own work").unwrap();
    let out = gearopt().arg("init").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("exists") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "my own work");
    let out = gearopt()
        .args(["init", "--force", "--json", "--kind", "paper"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["kind"], "paper");
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(v["bytes"], text.len());
    assert!(text.contains("[dimensionless]"));
}

#[test]
fn init_to_stdout_and_bad_kind() {
    let out = gearopt().args(["init", "-"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("# gearopt design file, written by `gearopt init --kind e-axle`"));
    // The default template is the built-in base design of recommend.
    let d = gearopt::input::parse_design(&text, std::path::Path::new("-")).unwrap();
    assert_eq!(
        d,
        gearopt::input::parse_design(gearopt::input::BUILTIN_E_AXLE, std::path::Path::new("-"))
            .unwrap()
    );
    let out = gearopt()
        .args(["init", "--kind", "truck", "-"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("e-axle, spur-reducer, industrial, paper"),
        "{err}"
    );
}
