//! The library's front door (issue 30, `src/front/`): the same results
//! as the command line, errors with the same fields.

mod common;

use gearopt::{CheckOptions, Design, SimulateSpec};
use std::path::Path;

fn path(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn check_is_the_commands_check() {
    let file = path("tests/fixtures/load-cases.toml");
    let d = Design::load(&file).unwrap();
    let r = serde_json::to_value(d.check(&CheckOptions::default()).unwrap()).unwrap();
    let mut cli = common::gearopt_json(&["check", &file]);
    // The command adds the jump speeds of its orbit branch.
    cli.as_object_mut().unwrap().remove("jumps");
    assert_eq!(r, cli);
}

#[test]
fn with_is_set_and_a_load_case_is_the_commands() {
    let file = path("tests/fixtures/load-cases.toml");
    let d = Design::load(&file).unwrap();
    let spec = SimulateSpec {
        speed_rpm: Some(9000.0),
        orders: 2,
        ..Default::default()
    };
    let coast = d.load_case("coast").unwrap().simulate(&spec).unwrap();
    let cli = common::gearopt_json(&[
        "simulate",
        &file,
        "--load-case",
        "coast",
        "--speed-rpm",
        "9000",
        "--orders",
        "2",
    ]);
    assert_eq!(cli["rms"], serde_json::to_value(coast.rms).unwrap());
    assert_eq!(cli["orders"], serde_json::to_value(&coast.orders).unwrap());
    let e = d.load_case("nope").unwrap_err().to_string();
    assert!(e.contains("\"drive\", \"coast\""), "{e}");
    // `with` is `--set`: the same design, the same error fields.
    let w = d.with("mesh.damping_ratio", "[0.07, 0.05]").unwrap();
    let set = gearopt::input::load_design_with(
        Path::new(&file),
        &[gearopt::input::DesignOverride::parse("mesh.damping_ratio=[0.07, 0.05]").unwrap()],
    )
    .unwrap();
    assert_eq!(w.spec(), &set);
    // A design of one load case stays in it when changed.
    let coast_then_set = d
        .load_case("coast")
        .unwrap()
        .with("mesh.damping_ratio", "[0.07, 0.05]")
        .unwrap();
    let set_then_coast = w.load_case("coast").unwrap();
    assert_eq!(coast_then_set.spec(), set_then_coast.spec());
    assert_ne!(coast_then_set.spec(), w.spec());
    let e = d.with("mesh.damping_ratio", "[-1.0, 0.05]").unwrap_err();
    assert!(
        e.is_input_error() && e.to_string().contains("mesh.damping_ratio[0]"),
        "{e}"
    );
    let e = d.with("mesh.dampingratio", "0.05").unwrap_err().to_string();
    assert!(e.contains("dampingratio"), "{e}");
}

#[test]
fn bad_input_names_its_field() {
    let e = Design::load("/nonexistent/d.toml").unwrap_err();
    assert!(e.is_input_error() && e.to_string().contains("/nonexistent/d.toml"));
    let d = Design::load(path("designs/paper-40-20.toml")).unwrap();
    let e = d
        .simulate(&SimulateSpec {
            speed_rpm: Some(3000.0),
            ..Default::default()
        })
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("speed_rpm") && e.contains("dimensionless"),
        "{e}"
    );
    let e = d
        .simulate(&SimulateSpec {
            phi2: Some(1.5),
            ..Default::default()
        })
        .unwrap_err()
        .to_string();
    assert!(e.contains("phi2"), "{e}");
}

#[test]
fn sweep_stiffness_te_and_recommend_are_the_commands() {
    let file = path("designs/spur-reducer.toml");
    let d = Design::load(&file).unwrap();
    let s = d
        .sweep(&gearopt::SweepSpec {
            speed_rpm: Some(gearopt::range("speed_rpm", 3000.0, 12000.0, 3000.0).unwrap()),
            phi2: Some(vec![0.0, 0.25]),
            direction: Some(gearopt::analysis::sweep::Sweep::Up),
            ..Default::default()
        })
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_string_lossy().into_owned();
    let cli = common::gearopt_json(&[
        "sweep",
        &file,
        "--speed-rpm",
        "3000:12000:3000",
        "--phi2",
        "0:0.25:0.25",
        "--direction",
        "up",
        "--out",
        &out,
    ]);
    assert_eq!(serde_json::to_value(&s).unwrap(), cli);
    assert_eq!(s.points.len(), 8);
    // The columns written are the command's CSV, byte for byte.
    let mut csv = Vec::new();
    s.write_csv(d.train(), &mut csv).unwrap();
    assert_eq!(
        String::from_utf8(csv).unwrap(),
        std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap()
    );
    let k = d.stiffness().unwrap();
    assert_eq!(
        serde_json::to_value(&k).unwrap(),
        common::gearopt_json(&["stiffness", &file])
    );
    let axle = path("designs/e-axle.toml");
    let te = Design::load(&axle)
        .unwrap()
        .loaded_te(&gearopt::design::te::TeSettings::default())
        .unwrap();
    assert_eq!(
        serde_json::to_value(&te).unwrap(),
        common::gearopt_json(&["te", &axle])
    );
    // A dimensionless design has no gear geometry: the field is named.
    let paper = Design::load(path("designs/paper-40-20.toml")).unwrap();
    let e = paper
        .loaded_te(&gearopt::design::te::TeSettings::default())
        .unwrap_err();
    assert!(
        e.to_string().contains("invalid design = dimensionless"),
        "{e}"
    );
    let r = gearopt::recommend(&gearopt::RecommendSpec {
        ratio: "4".into(),
        teeth: (18, 40),
        pool: 1,
        references: 0,
        ..Default::default()
    })
    .unwrap();
    let md = dir.path().join("r.md").to_string_lossy().into_owned();
    let cli = common::gearopt_json(&[
        "recommend",
        "--ratio",
        "4",
        "--teeth",
        "18:40",
        "--pool",
        "1",
        "--references",
        "0",
        "--out",
        &md,
    ]);
    assert_eq!(serde_json::to_value(&r).unwrap(), cli);
    let e = gearopt::recommend(&gearopt::RecommendSpec {
        ratio: "4".into(),
        pool: 0,
        ..Default::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("invalid pool = 0"), "{e}");
}

#[test]
fn report_writes_the_review_atomically() {
    let d = Design::load(path("tests/fixtures/load-cases.toml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("review.md");
    let r = d
        .report(&gearopt::ReportSpec {
            out: out.clone(),
            command: Some("test".into()),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(r.files.last().map(String::as_str), Some("review.md"));
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want = r.files.clone();
    want.sort();
    assert_eq!(names, want, "no temporary file left beside the report");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains(r.outcome.decision().split('.').next().unwrap()));
    // In memory, the same files.
    let review = d
        .review(&gearopt::ReviewSpec {
            stem: "review".into(),
            command: Some("test".into()),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(review.files.last().unwrap().text, text);
    let bad = d.report(&gearopt::ReportSpec {
        out: dir.path().join("review.txt"),
        ..Default::default()
    });
    assert!(bad.unwrap_err().to_string().contains("invalid out ="));
}

#[test]
fn the_readme_rust_lines_are_the_front_doors_doc_test() {
    let readme = std::fs::read_to_string(path("README.md")).unwrap();
    let block = readme
        .split("## Use from Rust")
        .nth(1)
        .and_then(|s| s.split("```rust\n").nth(1))
        .and_then(|s| s.split("```").next())
        .unwrap();
    assert!(block.lines().filter(|l| !l.trim().is_empty()).count() <= 10);
    let front = std::fs::read_to_string(path("src/front/mod.rs")).unwrap();
    let doc: String = front
        .lines()
        .filter_map(|l| l.strip_prefix("//! ").or(l.strip_prefix("//!")))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(
        doc.contains(block),
        "README block not in the doc-test:\n{block}"
    );
}
