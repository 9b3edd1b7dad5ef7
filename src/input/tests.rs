//! Unit tests of the design file format: parsing, validation, defaults and overrides.

use super::*;
use approx::assert_relative_eq;
use std::path::PathBuf;

const TABLE2: &str = include_str!("../../designs/paper-table2.toml");

fn designs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("designs")
}

fn parse(text: &str) -> Result<Design> {
    parse_design(text, Path::new("test.toml"))
}

/// The error message of a design that must fail.
fn err(text: &str) -> String {
    match parse(text) {
        Ok(d) => panic!("expected an error, parsed {d:?}"),
        Err(e) => e.to_string(),
    }
}

/// Replace exactly one occurrence of `from` in `text`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}` must occur once");
    text.replacen(from, to, 1)
}

/// The builtin design with its `[stiffness]` section body replaced.
fn with_stiffness(body: &str) -> String {
    let start = BUILTIN_PAPER_DESIGN.find("[stiffness]\n").unwrap();
    let end = BUILTIN_PAPER_DESIGN.find("[numerics]").unwrap();
    format!(
        "{}[stiffness]\n{body}\n{}",
        &BUILTIN_PAPER_DESIGN[..start],
        &BUILTIN_PAPER_DESIGN[end..]
    )
}

fn assert_contains(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(message.contains(p), "`{p}` not in message: {message}");
    }
}

fn dimensionless(d: &Design) -> &DimensionlessSpec {
    match &d.form {
        DesignForm::Dimensionless(s) => s,
        other => panic!("expected dimensionless form, got {other:?}"),
    }
}

fn physical(d: &Design) -> &PhysicalSpec {
    match &d.form {
        DesignForm::Physical(s) => s,
        other => panic!("expected physical form, got {other:?}"),
    }
}

#[test]
fn paper_40_20_parses() {
    let d = load_design(&designs_dir().join("paper-40-20.toml")).unwrap();
    assert_eq!(d.name, "paper, z2/z3 = 40/20");
    assert_eq!(d.teeth, [21, 40, 20, 27]);
    assert_eq!(d.phi2, 0.0);
    assert_eq!(d.initial_state, [0.0; 6]);
    assert_eq!(d.spline_positions, None);
    let s = dimensionless(&d);
    assert_eq!(
        [s.w11, s.w22, s.w33, s.w13, s.w23, s.w31, s.w32],
        [1.0, 1.5, 0.316, 0.120, 0.244, 0.414, 1.467]
    );
    let z = &s.zeta;
    for v in [z.z11, z.z22, z.z33, z.z13, z.z23, z.z31, z.z32] {
        assert_eq!(v, 0.08);
    }
    assert_eq!(
        [s.f1, s.f2, s.e1, s.e2, s.backlash2],
        [0.1, 0.1, 0.1, 0.1, 1.0]
    );
    assert_eq!(
        s.stiffness,
        StiffnessSpec::Rectangular {
            contact_ratio: Some([1.64, 1.59]),
            double_to_single: [1.7, 1.7],
            harmonics: Harmonics::Fixed(7),
        }
    );
    assert_eq!(
        d.numerics,
        Numerics {
            steps_per_period: StepsPerPeriod::Fixed(200),
            transient: TransientSpec::Auto,
            measure_periods: 50,
            transient_tol: 1e-6,
            transient_cap_periods: 3000,
        }
    );
    assert_eq!(d.operating.omega1, Some([0.2, 2.2]));
    assert_eq!(d.operating.speed_rpm, None);
}

#[test]
fn builtin_design_is_the_committed_file() {
    let builtin = parse_design(BUILTIN_PAPER_DESIGN, Path::new("<builtin>")).unwrap();
    let file = load_design(&designs_dir().join("paper-40-20.toml")).unwrap();
    assert_eq!(builtin, file);
}

#[test]
fn paper_table2_parses() {
    let d = load_design(&designs_dir().join("paper-table2.toml")).unwrap();
    assert_eq!(d.name, "paper Table 2");
    assert_eq!(d.teeth, [21, 40, 20, 27]);
    let p = physical(&d);
    assert_eq!(p.gears.module_mm, [3.0, 3.0]);
    assert_eq!(p.gears.pressure_angle_deg, 20.0);
    assert_eq!(p.gears.face_width_mm, [20.0, 20.0]);
    assert_eq!(p.gears.profile_shift, [0.0; 4]);
    assert_eq!(p.gears.bore_diameter_mm, [20.0, 30.0, 20.0, 25.0]);
    assert_eq!(
        p.gears.inertia_kg_mm2,
        Some([171.55, 2105.69, 255.59, 819.02])
    );
    assert_eq!(
        p.material,
        MaterialSpec {
            youngs_modulus_mpa: 2.0e5,
            poisson: 0.3,
            density_kg_m3: 7850.0
        }
    );
    assert_eq!(p.mesh.backlash_mm, [0.1, 0.1]);
    assert_eq!(p.mesh.damping_ratio, [0.08, 0.08]);
    assert_eq!(p.mesh.static_te_um, Some([5.0, 5.0]));
    assert_eq!(p.shaft.torsional_stiffness_nm_per_rad, 6.3e4);
    assert_eq!(p.shaft.damping_ratio, 0.02);
    assert_eq!(p.torque_nm, 100.0);
    assert_eq!(
        p.stiffness,
        StiffnessSpec::PotentialEnergy {
            harmonics: Harmonics::Auto,
            samples: 720
        }
    );
    assert_eq!(d.operating.speed_rpm, Some([1000.0, 6000.0]));
    assert_eq!(d.operating.omega1, None);
    // Physical defaults: automatic step and transient.
    assert_eq!(d.numerics.steps_per_period, StepsPerPeriod::Auto);
    assert_eq!(d.numerics.transient, TransientSpec::Auto);
    assert_eq!(d.numerics.measure_periods, 50);
}

#[test]
fn integers_are_accepted_where_floats_are_expected() {
    let d = parse(&edit(BUILTIN_PAPER_DESIGN, "w11 = 1.0", "w11 = 1")).unwrap();
    assert_eq!(dimensionless(&d).w11, 1.0);
    let d = parse(&edit(
        TABLE2,
        "pressure_angle_deg = 20.0",
        "pressure_angle_deg = 20",
    ))
    .unwrap();
    assert_eq!(physical(&d).gears.pressure_angle_deg, 20.0);
}

#[test]
fn optional_top_level_keys_and_sections() {
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "teeth = [21, 40, 20, 27]\n",
        "teeth = [21, 40, 20, 27]\nphi2 = 0.25\n",
    ) + "[initial]\nstate = [1, 0.5, 0, 0, 0, -0.1]\n[phasing]\npositions = 6\n";
    let d = parse(&text).unwrap();
    assert_eq!(d.phi2, 0.25);
    assert_eq!(d.initial_state, [1.0, 0.5, 0.0, 0.0, 0.0, -0.1]);
    assert_eq!(d.spline_positions, Some(6));

    let short = BUILTIN_PAPER_DESIGN.to_owned() + "[initial]\nstate = [1, 2]\n";
    assert_contains(&err(&short), &["initial.state", "6 numbers"]);
    let zero = BUILTIN_PAPER_DESIGN.to_owned() + "[phasing]\npositions = 0\n";
    assert_contains(&err(&zero), &["phasing.positions = 0"]);
}

#[test]
fn zeta_overrides_and_auto_numerics() {
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "zeta = 0.08",
        "zeta = 0.08\nzeta33 = 0.01",
    );
    // The builtin already asks for an automatic transient.
    assert_eq!(text.matches("transient_periods = \"auto\"").count(), 1);
    let text = edit(
        &text,
        "steps_per_period = 200",
        "steps_per_period = \"auto\"",
    );
    let d = parse(&text).unwrap();
    let z = &dimensionless(&d).zeta;
    assert_eq!((z.z11, z.z33), (0.08, 0.01));
    assert_eq!(d.numerics.transient, TransientSpec::Auto);
    assert_eq!(d.numerics.steps_per_period, StepsPerPeriod::Auto);

    // Without `zeta`, all seven are needed.
    let text = edit(BUILTIN_PAPER_DESIGN, "zeta = 0.08", "zeta11 = 0.08");
    assert_contains(&err(&text), &["dimensionless.zeta22", "missing"]);
}

#[test]
fn unknown_key_at_top_level() {
    let text = "nmae = \"x\"\n".to_owned() + BUILTIN_PAPER_DESIGN;
    assert_contains(&err(&text), &["unknown field `nmae`", "line 1"]);
}

#[test]
fn unknown_key_in_a_section() {
    let text = edit(BUILTIN_PAPER_DESIGN, "harmonics = 7", "harmonic = 7");
    assert_contains(&err(&text), &["unknown field `harmonic`", "line"]);
    let text = edit(TABLE2, "poisson = 0.3", "poisson = 0.3\npoison = 0.3");
    assert_contains(&err(&text), &["unknown field `poison`"]);
}

#[test]
fn teeth_below_five() {
    let text = edit(BUILTIN_PAPER_DESIGN, "[21, 40, 20, 27]", "[3, 40, 20, 27]");
    assert_contains(
        &err(&text),
        &["teeth[0] = 3: expected an integer in [5, 1000]"],
    );
    let text = edit(BUILTIN_PAPER_DESIGN, "[21, 40, 20, 27]", "[21, 40, 20]");
    assert_contains(&err(&text), &["teeth", "4 integers"]);
}

#[test]
fn contact_ratio_below_one() {
    let text = edit(BUILTIN_PAPER_DESIGN, "[1.64, 1.59]", "[1.64, 0.95]");
    assert_contains(
        &err(&text),
        &[
            "stiffness.contact_ratio[1] = 0.95",
            "(1, 2]",
            "spur gears need",
            "eps >= 1",
        ],
    );
}

#[test]
fn negative_damping() {
    let text = edit(BUILTIN_PAPER_DESIGN, "zeta = 0.08", "zeta = -0.08");
    assert_contains(&err(&text), &["dimensionless.zeta = -0.08", "[0, 10)"]);
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "zeta = 0.08",
        "zeta = 0.08\nzeta22 = -0.01",
    );
    assert_contains(&err(&text), &["dimensionless.zeta22 = -0.01"]);
    let text = edit(
        TABLE2,
        "damping_ratio = [0.08, 0.08]",
        "damping_ratio = [0.08, -0.08]",
    );
    assert_contains(&err(&text), &["mesh.damping_ratio[1] = -0.08"]);
    let text = edit(TABLE2, "damping_ratio = 0.02", "damping_ratio = -0.02");
    assert_contains(&err(&text), &["shaft.damping_ratio = -0.02"]);
}

#[test]
fn phi2_of_one_is_rejected() {
    let text = "phi2 = 1.0\n".to_owned() + BUILTIN_PAPER_DESIGN;
    assert_contains(&err(&text), &["phi2 = 1: expected a number in [0, 1)"]);
}

#[test]
fn missing_required_keys() {
    let text = edit(BUILTIN_PAPER_DESIGN, "w22 = 1.5\n", "");
    assert_contains(&err(&text), &["missing field `w22`"]);
    let text = edit(TABLE2, "input_torque_nm = 100.0\n", "");
    assert_contains(&err(&text), &["operating.input_torque_nm", "physical"]);
    let text = edit(BUILTIN_PAPER_DESIGN, "contact_ratio = [1.64, 1.59]\n", "");
    assert_contains(&err(&text), &["stiffness.contact_ratio"]);
    let text = edit(BUILTIN_PAPER_DESIGN, "shape = \"rectangular\"", "");
    assert_contains(&err(&text), &["stiffness.shape"]);
    let text = edit(TABLE2, "[shaft]", "[shaft_]");
    assert_contains(&err(&text), &["shaft_"]);
}

#[test]
fn mixing_forms_names_both() {
    let start = TABLE2.find("[gears]").unwrap();
    let end = TABLE2.find("[material]").unwrap();
    let text = BUILTIN_PAPER_DESIGN.to_owned() + &TABLE2[start..end];
    assert_contains(&err(&text), &["[dimensionless]", "[gears]"]);

    let text = BUILTIN_PAPER_DESIGN.to_owned() + "input_speed_rpm = [1000.0, 2000.0]\n";
    assert_contains(&err(&text), &["operating.input_speed_rpm", "physical"]);
    let text = edit(
        TABLE2,
        "input_torque_nm = 100.0",
        "input_torque_nm = 100.0\nomega1 = [0.2, 2]",
    );
    assert_contains(&err(&text), &["operating.omega1", "dimensionless"]);
    let text = TABLE2.to_owned() + "[stiffness]\nshape = \"rectangular\"\nsamples = 100\n";
    assert_contains(&err(&text), &["stiffness.samples"]);
}

#[test]
fn bad_auto_string() {
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "steps_per_period = 200",
        "steps_per_period = \"automatic\"",
    );
    assert_contains(
        &err(&text),
        &[
            "numerics.steps_per_period = \"automatic\"",
            "[16, 100000] or \"auto\"",
        ],
    );
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "transient_periods = \"auto\"",
        "transient_periods = 150.5",
    );
    assert_contains(
        &err(&text),
        &["transient_periods", "an integer or the string \"auto\""],
    );
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "steps_per_period = 200",
        "steps_per_period = 8",
    );
    assert_contains(&err(&text), &["numerics.steps_per_period = 8"]);
}

#[test]
fn nan_and_infinity_are_rejected() {
    let text = edit(BUILTIN_PAPER_DESIGN, "w33 = 0.316", "w33 = nan");
    assert_contains(&err(&text), &["dimensionless.w33 = NaN"]);
    let text = edit(BUILTIN_PAPER_DESIGN, "f1 = 0.1", "f1 = inf");
    assert_contains(&err(&text), &["dimensionless.f1 = inf"]);
    let text = edit(TABLE2, "[1000.0, 6000.0]", "[1000.0, nan]");
    assert_contains(&err(&text), &["operating.input_speed_rpm[1] = NaN"]);
}

#[test]
fn wrong_type() {
    let text = edit(BUILTIN_PAPER_DESIGN, "w11 = 1.0", "w11 = \"one\"");
    assert_contains(&err(&text), &["w11", "invalid type", "line"]);
    let text = edit(
        BUILTIN_PAPER_DESIGN,
        "[21, 40, 20, 27]",
        "[21, 40.0, 20, 27]",
    );
    assert_contains(&err(&text), &["teeth", "invalid type"]);
}

#[test]
fn shaft_given_both_ways() {
    let text = edit(
        TABLE2,
        "damping_ratio = 0.02",
        "damping_ratio = 0.02\ndiameter_mm = 20.0\nlength_mm = 100.0",
    );
    assert_contains(
        &err(&text),
        &[
            "shaft.torsional_stiffness_nm_per_rad",
            "shaft.diameter_mm",
            "not both",
        ],
    );
}

#[test]
fn shaft_stiffness_from_geometry() {
    let text = edit(
        TABLE2,
        "torsional_stiffness_nm_per_rad = 6.3e4",
        "diameter_mm = 20.0\nlength_mm = 100.0",
    );
    let d = parse(&text).unwrap();
    // G = 2e5 / 2.6 MPa, J = pi 20^4 / 32 mm^4, k = G J / L.
    let expected = 2.0e5 / 2.6 * std::f64::consts::PI * 160_000.0 / 32.0 / 100.0 / 1000.0;
    assert_relative_eq!(
        physical(&d).shaft.torsional_stiffness_nm_per_rad,
        expected,
        max_relative = 1e-12
    );
    assert_relative_eq!(expected, 12_083.05, max_relative = 1e-5);

    let text = edit(
        TABLE2,
        "torsional_stiffness_nm_per_rad = 6.3e4",
        "diameter_mm = 20.0",
    );
    assert_contains(&err(&text), &["shaft.length_mm"]);
}

#[test]
fn stiffness_variants() {
    let fourier =
        "shape = \"fourier\"\na = [[0.1, 0.05], [0.2, 0.0]]\nb = [[0.0, 0.0], [0.1, 0.02]]";
    let d = parse(&with_stiffness(fourier)).unwrap();
    assert_eq!(
        dimensionless(&d).stiffness,
        StiffnessSpec::Fourier {
            a: [vec![0.1, 0.05], vec![0.2, 0.0]],
            b: [vec![0.0, 0.0], vec![0.1, 0.02]],
        }
    );
    let negative = "shape = \"fourier\"\na = [[1.5], [0.2]]\nb = [[0.0], [0.1]]";
    assert_contains(&err(&with_stiffness(negative)), &["stiffness.a[0]", "> 0"]);
    let uneven = "shape = \"fourier\"\na = [[0.1], [0.2]]\nb = [[0.0], [0.1, 0.1]]";
    assert_contains(&err(&with_stiffness(uneven)), &["stiffness.b[1]"]);

    let pe = "shape = \"potential-energy\"";
    assert_contains(&err(&with_stiffness(pe)), &["stiffness.shape", "physical"]);
    let typo = "shape = \"rectangle\"";
    assert_contains(
        &err(&with_stiffness(typo)),
        &["stiffness.shape = \"rectangle\""],
    );

    let per_stage = edit(
        BUILTIN_PAPER_DESIGN,
        "double_to_single = 1.7",
        "double_to_single = [1.7, 2]",
    );
    match dimensionless(&parse(&per_stage).unwrap()).stiffness {
        StiffnessSpec::Rectangular {
            double_to_single, ..
        } => assert_eq!(double_to_single, [1.7, 2.0]),
        ref other => panic!("{other:?}"),
    }
    let text = edit(BUILTIN_PAPER_DESIGN, "harmonics = 7", "harmonics = 513");
    assert_contains(&err(&text), &["stiffness.harmonics = 513", "[0, 512]"]);

    // Physical rectangular: contact ratio optional (from geometry).
    let text = TABLE2.to_owned() + "[stiffness]\nshape = \"rectangular\"\ndouble_to_single = 1.7\n";
    match physical(&parse(&text).unwrap()).stiffness {
        StiffnessSpec::Rectangular {
            contact_ratio,
            harmonics,
            ..
        } => {
            assert_eq!((contact_ratio, harmonics), (None, Harmonics::Auto));
        }
        ref other => panic!("{other:?}"),
    }
    let text = TABLE2.to_owned() + "[stiffness]\nsamples = 32\n";
    assert_contains(&err(&text), &["stiffness.samples = 32", "[64, 1000000]"]);
}

#[test]
fn physical_ranges() {
    let cases = [
        (
            "module_mm = [3.0, 3.0]",
            "module_mm = [3.0, 0.0]",
            "gears.module_mm[1] = 0",
        ),
        (
            "pressure_angle_deg = 20.0",
            "pressure_angle_deg = 45.0",
            "gears.pressure_angle_deg = 45",
        ),
        (
            "profile_shift = [0.0, 0.0, 0.0, 0.0]",
            "profile_shift = [0.0, 1.5, 0.0, 0.0]",
            "gears.profile_shift[1] = 1.5",
        ),
        (
            "[20.0, 30.0, 20.0, 25.0]",
            "[20.0, 30.0, 60.0, 25.0]",
            "gears.bore_diameter_mm[2] = 60",
        ),
        (
            "poisson = 0.3",
            "poisson = 0.5",
            "material.poisson = 0.5: expected a number in (0, 0.5)",
        ),
        (
            "backlash_mm = [0.1, 0.1]",
            "backlash_mm = [0.1, -0.1]",
            "mesh.backlash_mm[1] = -0.1",
        ),
        (
            "[1000.0, 6000.0]",
            "[6000.0, 1000.0]",
            "operating.input_speed_rpm = [6000, 1000]",
        ),
        (
            "input_torque_nm = 100.0",
            "input_torque_nm = 0.0",
            "operating.input_torque_nm = 0",
        ),
    ];
    for (from, to, message) in cases {
        assert_contains(&err(&edit(TABLE2, from, to)), &[message]);
    }
}

#[test]
fn missing_file_is_an_io_error() {
    let e = load_design(&designs_dir().join("no-such-design.toml")).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Io {
                action: "reading",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.is_input_error());
}

fn overrides(args: &[&str]) -> Vec<DesignOverride> {
    args.iter()
        .map(|a| DesignOverride::parse(a).unwrap())
        .collect()
}

fn with(text: &str, args: &[&str]) -> Result<Design> {
    parse_design_with(text, Path::new("test.toml"), &overrides(args))
}

#[test]
fn override_values() {
    let v = |a: &str| DesignOverride::parse(a).unwrap().value;
    assert_eq!(v("a.b=128"), toml::Value::Integer(128));
    assert_eq!(v("a.b = 0.05"), toml::Value::Float(0.05));
    assert_eq!(v("a=\"x y\""), toml::Value::String("x y".into()));
    assert_eq!(v("a=up"), toml::Value::String("up".into()));
    assert_eq!(
        v("a=EV reducer 2"),
        toml::Value::String("EV reducer 2".into())
    );
    assert_eq!(v("a=true"), toml::Value::Boolean(true));
    assert_eq!(
        v("a=[3000,9000]"),
        toml::Value::Array(vec![3000.into(), 9000.into()])
    );
    assert_eq!(DesignOverride::parse("x.y=1").unwrap().key(), "x.y");
    for bad in [
        "=1", "a", "a..b=1", "a.=1", "a[0]=1", "a=", "a=[1,", "a=1.2.3", "a=1\nb=2",
    ] {
        let e = DesignOverride::parse(bad).unwrap_err();
        assert!(matches!(e, Error::Invalid { .. }), "{bad}: {e:?}");
        assert_contains(&e.to_string(), &["--set", bad]);
    }
}

#[test]
fn override_equals_editing_the_file() {
    let edited = edit(
        TABLE2,
        "damping_ratio = [0.08, 0.08]",
        "damping_ratio = [0.05, 0.05]",
    );
    let edited = edit(&edited, "[1000.0, 6000.0]", "[3000, 9000]");
    assert_eq!(
        with(
            TABLE2,
            &[
                "mesh.damping_ratio=[0.05,0.05]",
                "operating.input_speed_rpm=[3000,9000]"
            ]
        )
        .unwrap(),
        parse(&edited).unwrap()
    );
    let d = with(
        BUILTIN_PAPER_DESIGN,
        &["stiffness.harmonics=31", "name=x", "phi2=0.25"],
    )
    .unwrap();
    assert_eq!((d.name.as_str(), d.phi2), ("x", 0.25));
    let d = with(BUILTIN_PAPER_DESIGN, &["teeth=[25,40,20,32]"]).unwrap();
    assert_eq!(d.teeth, [25, 40, 20, 32]);
    // Later overrides win; no overrides is parse_design.
    let d = with(BUILTIN_PAPER_DESIGN, &["phi2=0.1", "phi2=0.2"]).unwrap();
    assert_eq!(d.phi2, 0.2);
    assert_eq!(with(TABLE2, &[]).unwrap(), parse(TABLE2).unwrap());
}

#[test]
fn override_errors_name_the_argument() {
    let e = with(TABLE2, &["stiffness.harmonicz=3"]).unwrap_err();
    assert!(matches!(e, Error::Parse { .. }), "{e:?}");
    assert_contains(
        &e.to_string(),
        &["--set `stiffness.harmonicz=3`", "harmonicz"],
    );
    let e = with(TABLE2, &["bogus=1"]).unwrap_err();
    assert_contains(&e.to_string(), &["--set `bogus=1`", "bogus"]);
    let e = with(TABLE2, &["stiffness.samples=many"]).unwrap_err();
    assert_contains(&e.to_string(), &["--set `stiffness.samples=many`"]);
    let e = with(TABLE2, &["name.first=x"]).unwrap_err();
    assert_contains(
        &e.to_string(),
        &["--set", "name.first=x", "`name` is a string"],
    );
    // Ranges are checked like the file's, naming the key.
    let e = with(TABLE2, &["stiffness.harmonics=600"]).unwrap_err();
    assert!(matches!(e, Error::Invalid { .. }), "{e:?}");
    assert_contains(&e.to_string(), &["stiffness.harmonics", "600"]);
    // A mistake of the file is reported as without overrides, with its line.
    let bad = edit(
        TABLE2,
        "damping_ratio = [0.08, 0.08]",
        "damping_ratioo = [0.08, 0.08]",
    );
    assert_eq!(
        with(&bad, &["phi2=0.1"]).unwrap_err().to_string(),
        parse(&bad).unwrap_err().to_string()
    );
}

#[test]
fn input_power_gives_the_torque_at_the_top_speed() {
    // 100 N m at 6000 rpm is 62.83 kW: the same design from the power.
    let kw = 100.0 * 6000.0 * std::f64::consts::TAU / 60.0 / 1e3;
    let text = edit(
        TABLE2,
        "input_torque_nm = 100.0\n",
        &format!("input_power_kw = {kw}\n"),
    );
    let d = parse(&text).unwrap();
    assert_relative_eq!(physical(&d).torque_nm, 100.0, max_relative = 1e-12);
    assert_eq!(d.operating.input_power_kw, Some(kw));
    // Given the torque, no power is recorded (and none is serialised).
    let t = parse(TABLE2).unwrap();
    assert_eq!(t.operating.input_power_kw, None);
    assert!(
        !serde_json::to_string(&t.operating)
            .unwrap()
            .contains("power")
    );
    // Both, or neither, or out of range: errors naming the keys.
    let both = edit(
        TABLE2,
        "input_torque_nm = 100.0\n",
        "input_torque_nm = 100.0\ninput_power_kw = 60.0\n",
    );
    assert_contains(
        &err(&both),
        &[
            "operating.input_torque_nm",
            "operating.input_power_kw",
            "not both",
        ],
    );
    let neither = edit(TABLE2, "input_torque_nm = 100.0\n", "");
    assert_contains(&err(&neither), &["operating.input_power_kw"]);
    let negative = edit(TABLE2, "input_torque_nm = 100.0\n", "input_power_kw = -5\n");
    assert_contains(&err(&negative), &["operating.input_power_kw", "-5"]);
    let dimless = edit(
        BUILTIN_PAPER_DESIGN,
        "[operating]\n",
        "[operating]\ninput_power_kw = 5.0\n",
    );
    assert_contains(
        &err(&dimless),
        &["operating.input_power_kw", "physical form"],
    );
}

#[test]
fn a_single_speed_may_be_a_scalar() {
    let text = edit(
        TABLE2,
        "input_speed_rpm = [1000.0, 6000.0]",
        "input_speed_rpm = 1500",
    );
    assert_eq!(
        parse(&text).unwrap().operating.speed_rpm,
        Some([1500.0, 1500.0])
    );
    let zero = edit(
        TABLE2,
        "input_speed_rpm = [1000.0, 6000.0]",
        "input_speed_rpm = 0",
    );
    assert_contains(&err(&zero), &["operating.input_speed_rpm", "0"]);
    let text = edit(BUILTIN_PAPER_DESIGN, "omega1 = [0.2, 2.2]", "omega1 = 0.8");
    assert_eq!(parse(&text).unwrap().operating.omega1, Some([0.8, 0.8]));
}

#[test]
fn standard_values_have_defaults() {
    // Pressure angle 20 deg, no profile shift, steel: the same design
    // whether written out or left to the defaults.
    let full = parse(TABLE2).unwrap();
    let mut short = edit(TABLE2, "pressure_angle_deg = 20.0\n", "");
    short = edit(&short, "profile_shift = [0.0, 0.0, 0.0, 0.0]\n", "");
    short = edit(
        &short,
        "youngs_modulus_mpa = 2.0e5\n",
        "youngs_modulus_mpa = 2.06e5\n",
    );
    let steel = parse(&short).unwrap();
    let omitted = parse(&edit(
        &short,
        "[material]\nyoungs_modulus_mpa = 2.06e5\npoisson = 0.3\ndensity_kg_m3 = 7850.0\n",
        "",
    ))
    .unwrap();
    assert_eq!(steel, omitted);
    let (f, s) = (physical(&full), physical(&steel));
    assert_eq!(s.gears.pressure_angle_deg, 20.0);
    assert_eq!(s.gears.profile_shift, [0.0; 4]);
    assert_eq!(s.material, MaterialSpec::STEEL);
    assert_eq!(f.gears, s.gears);
    // A [material] section alone still marks the physical form, so mixing
    // it with [dimensionless] is refused.
    let mixed = edit(
        BUILTIN_PAPER_DESIGN,
        "[numerics]",
        "[material]\npoisson = 0.3\n[numerics]",
    );
    assert_contains(&err(&mixed), &["[dimensionless]", "[material]"]);
}

/// The keys the parser accepts in `section` ("" = top level), read from
/// serde's "unknown field ..., expected one of ..." message.
fn accepted_keys(section: &str) -> Vec<String> {
    let mut inner = toml::Table::new();
    inner.insert("zzz_unknown".into(), toml::Value::Integer(1));
    let table = if section.is_empty() {
        inner
    } else if section == "load_case" {
        let mut t = toml::Table::new();
        t.insert(
            section.into(),
            toml::Value::Array(vec![toml::Value::Table(inner)]),
        );
        t
    } else {
        let mut t = toml::Table::new();
        t.insert(section.into(), toml::Value::Table(inner));
        t
    };
    let Err(e) = RawDesign::deserialize(table) else {
        panic!("an unknown key in [{section}] must be refused");
    };
    let message = e.message().to_owned();
    let expected = message
        .split_once("expected")
        .unwrap_or_else(|| panic!("no expected list in {message}"))
        .1;
    expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect()
}

#[test]
fn templates_document_every_key_the_parser_accepts() {
    use super::template::documented_keys;
    let documented = documented_keys();
    let sections: Vec<String> = accepted_keys("")
        .into_iter()
        .filter(|k| !["name", "teeth", "phi2"].contains(&k.as_str()))
        .collect();
    assert!(sections.len() >= 13, "{sections:?}");
    let mut all = vec![("".to_string(), "name".to_string())];
    all.extend(["teeth", "phi2"].map(|k| (String::new(), k.to_string())));
    for s in &sections {
        for k in accepted_keys(s) {
            all.push((s.clone(), k));
        }
    }
    for (s, k) in &all {
        assert!(
            documented.contains(&(s.as_str(), k.as_str())),
            "[{s}] {k} is accepted by the parser but missing from the templates"
        );
    }
    // And nothing documented that the parser would refuse.
    for (s, k) in &documented {
        assert!(
            all.iter().any(|(a, b)| a == s && b == k),
            "[{s}] {k} is in the templates but not accepted by the parser"
        );
    }
}

#[test]
fn templates_parse_to_their_designs_without_warnings() {
    use super::template::{TemplateKind, design_template};
    for kind in TemplateKind::ALL {
        let text = design_template(kind);
        let d = parse(&text).unwrap_or_else(|e| panic!("{}: {e}\n{text}", kind.name()));
        let warnings = crate::plausibility::check_plausible(&d);
        assert!(warnings.is_empty(), "{}: {warnings:?}", kind.name());
        // Every line is blank, a comment, a section header or `key = value`,
        // at most 100 characters; a key common to both forms is listed.
        for line in text.lines() {
            assert!(line.len() <= 100, "{}: long line {line}", kind.name());
            let well_formed = line.is_empty()
                || line.starts_with('#')
                || (line.starts_with('[') && line.ends_with(']'))
                || line.split_once(" = ").is_some_and(|(k, v)| {
                    !v.is_empty()
                        && k.chars()
                            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                });
            assert!(well_formed, "{}: line `{line}`", kind.name());
        }
        assert!(
            text.contains("mounting_tolerance_deg = 0.5"),
            "{}",
            kind.name()
        );
    }
    let ea = parse(&design_template(TemplateKind::EAxle)).unwrap();
    assert_eq!(ea, parse(super::BUILTIN_E_AXLE).unwrap());
    let ev = parse(&design_template(TemplateKind::SpurReducer)).unwrap();
    assert_eq!(ev, parse(BUILTIN_SPUR_REDUCER).unwrap());
    let paper = parse(&design_template(TemplateKind::Paper)).unwrap();
    assert_eq!(paper, parse(BUILTIN_PAPER_DESIGN).unwrap());
    let ind = parse(&design_template(TemplateKind::Industrial)).unwrap();
    assert_eq!(ind.operating.speed_rpm, Some([1480.0, 1480.0]));
    assert_eq!(ind.operating.input_power_kw, Some(22.0));
    let t = physical(&ind).torque_nm;
    assert_relative_eq!(
        t,
        22e3 / (1480.0 * std::f64::consts::TAU / 60.0),
        max_relative = 1e-12
    );
    assert_eq!(
        TemplateKind::parse("industrial"),
        Some(TemplateKind::Industrial)
    );
    assert_eq!(TemplateKind::parse("nope"), None);
}

/// TABLE2 (1000-6000 rpm, 100 N m) with its load replaced by `load`.
fn with_load(load: &str) -> String {
    edit(TABLE2, "input_torque_nm = 100.0\n", load)
}

#[test]
fn a_torque_curve_interpolates_its_points() {
    let d = parse(&with_load(
        "torque_curve_nm = [[0, 120.0], [3000, 120.0], [6000.0, 60.0]]\n",
    ))
    .unwrap();
    let op = &d.operating;
    assert!(!op.torque_is_constant());
    assert_eq!(op.torque_at_rpm(3000.0), 120.0);
    assert_eq!(op.torque_at_rpm(4500.0), 90.0);
    assert_eq!(op.torque_at_rpm(6000.0), 60.0);
    // The design torque is the largest over the band.
    assert_eq!(physical(&d).torque_nm, 120.0);
    assert_eq!(
        op.torque_points_in_band(),
        vec![(1000.0, 120.0), (3000.0, 120.0), (6000.0, 60.0)]
    );
    // Serialised only for a curve.
    let json = serde_json::to_string(op).unwrap();
    assert!(json.contains("\"points\""), "{json}");
    let constant = parse(TABLE2).unwrap();
    assert!(constant.operating.torque_is_constant());
    assert_eq!(constant.operating.torque_at_rpm(5000.0), 100.0);
    assert_eq!(
        constant.operating.torque_points_in_band(),
        vec![(1000.0, 100.0), (6000.0, 100.0)]
    );
    assert!(
        !serde_json::to_string(&constant.operating)
            .unwrap()
            .contains("torque")
    );
}

#[test]
fn a_motor_curve_is_constant_torque_then_constant_power() {
    // 120 N m up to 3000 rpm: 37.7 kW, so 60 N m at 6000 rpm.
    let d = parse(&with_load(
        "peak_torque_nm = 120.0\nbase_speed_rpm = 3000.0\n",
    ))
    .unwrap();
    let op = &d.operating;
    assert_eq!(op.torque_at_rpm(2000.0), 120.0);
    assert_eq!(op.torque_at_rpm(3000.0), 120.0);
    assert_relative_eq!(op.torque_at_rpm(6000.0), 60.0, max_relative = 1e-14);
    assert_relative_eq!(op.torque_at_rpm(4000.0), 90.0, max_relative = 1e-14);
    assert_eq!(op.input_power_kw, None);
    assert_eq!(physical(&d).torque_nm, 120.0);
    let pts = op.torque_points_in_band();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[1], (3000.0, 120.0));
    // A lower power: a step down at the base speed.
    let kw = parse(&with_load(
        "peak_torque_nm = 120.0\nbase_speed_rpm = 3000.0\ninput_power_kw = 30.0\n",
    ))
    .unwrap();
    assert_relative_eq!(
        kw.operating.torque_at_rpm(6000.0),
        30e3 / (6000.0 * std::f64::consts::TAU / 60.0),
        max_relative = 1e-14
    );
    // A base speed below the band: constant power over all of it.
    let below = parse(&with_load(
        "peak_torque_nm = 120.0\nbase_speed_rpm = 500.0\n",
    ))
    .unwrap();
    assert_relative_eq!(physical(&below).torque_nm, 60.0, max_relative = 1e-14);
}

#[test]
fn bad_torque_curves_are_refused_naming_the_field() {
    let cases: [(&str, &[&str]); 12] = [
        (
            "torque_curve_nm = [[0, 100.0], [5000, 90.0], [4000, 80.0], [7000, 70.0]]\n",
            &[
                "operating.torque_curve_nm[2][0]",
                "4000",
                "above the previous point's 5000",
            ],
        ),
        (
            "torque_curve_nm = [[0, 100.0], [7000, -5.0]]\n",
            &["operating.torque_curve_nm[1][1]", "-5", "(0, 1000000000]"],
        ),
        (
            "torque_curve_nm = [[2000, 100.0], [7000, 50.0]]\n",
            &[
                "operating.torque_curve_nm",
                "2000 to 7000 rpm",
                "[1000, 6000]",
            ],
        ),
        (
            "torque_curve_nm = [[0, 100.0], [5000, 50.0]]\n",
            &[
                "operating.torque_curve_nm",
                "0 to 5000 rpm",
                "not extrapolated",
            ],
        ),
        (
            "torque_curve_nm = [[0, 100.0]]\n",
            &["operating.torque_curve_nm", "1 points", "2 to 1000"],
        ),
        (
            "torque_curve_nm = [[0, 100.0, 3.0], [7000, 50.0]]\n",
            &["operating.torque_curve_nm[0]", "[0, 100, 3]", "a pair"],
        ),
        (
            "torque_curve_nm = [[-1, 100.0], [7000, 50.0]]\n",
            &["operating.torque_curve_nm[0][0]", "-1", ">= 0"],
        ),
        (
            "input_torque_nm = 100.0\ntorque_curve_nm = [[0, 100.0], [7000, 50.0]]\n",
            &[
                "load given 2 ways",
                "`operating.input_torque_nm`",
                "`operating.torque_curve_nm`",
                "not both",
            ],
        ),
        (
            "torque_curve_nm = [[0, 100.0], [7000, 50.0]]\npeak_torque_nm = 100.0\n\
             base_speed_rpm = 3000.0\n",
            &[
                "load given 2 ways",
                "`operating.peak_torque_nm` + `base_speed_rpm`",
            ],
        ),
        (
            "peak_torque_nm = 100.0\n",
            &["missing key `operating.base_speed_rpm`"],
        ),
        (
            "peak_torque_nm = 100.0\nbase_speed_rpm = 3000.0\ninput_power_kw = 40.0\n",
            &[
                "operating.input_power_kw",
                "40",
                "at most the peak torque's power",
            ],
        ),
        (
            "base_speed_rpm = 0.0\npeak_torque_nm = 100.0\n",
            &["operating.base_speed_rpm", "> 0"],
        ),
    ];
    for (load, parts) in cases {
        assert_contains(&err(&with_load(load)), parts);
    }
    // The dimensionless form takes none of them.
    let dimless = edit(
        BUILTIN_PAPER_DESIGN,
        "[operating]\n",
        "[operating]\npeak_torque_nm = 5.0\n",
    );
    assert_contains(
        &err(&dimless),
        &["operating.peak_torque_nm", "physical form"],
    );
}
