//! The library's front door (issue 30, `src/front.rs`): the same results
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
