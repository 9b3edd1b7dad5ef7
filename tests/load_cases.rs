//! Load cases (issue 29 item 2, docs/model.md section 24): a coast case
//! runs the mirrored flanks under the positive torque, which is the coast
//! flank under the negative torque (checked against the law at a negative
//! torque and against the dynamics run with negated loads); each case has
//! its own result and the combined objective is their weighted sum.

mod common;

use gearopt::analysis::simulate;
use gearopt::contact::{QuasiStaticSettings, quasi_static};
use gearopt::input::{Design, DesignForm, LoadCase, PhysicalSpec, parse_design};
use gearopt::model::build::{design_laws, physical_stages, train_from_design};
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use std::path::Path;

fn text(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

fn parse(t: &str) -> gearopt::Result<Design> {
    parse_design(t, Path::new("cases.toml"))
}

fn physical(d: &Design) -> &PhysicalSpec {
    match &d.form {
        DesignForm::Physical(p) => p,
        DesignForm::Dimensionless(_) => panic!("a physical design"),
    }
}

/// The helical relieved fixture with a coast flank of its own on gears 1
/// and 2 (a smaller tip relief than the drive flank's).
fn helical_with_coast() -> String {
    text("tests/fixtures/helical-relief.toml").replace(
        "[modifications.gear3.drive]",
        "[modifications.gear1.coast]\ntip_relief = { amount_um = 3.0, start = { roll_length_mm = 1.0 } }\n\
         [modifications.gear2.coast]\ncrowning_um = 5.0\n[modifications.gear3.drive]",
    )
}

fn case(name: &str, torque_pct: f64) -> LoadCase {
    LoadCase {
        name: name.into(),
        torque: gearopt::input::CaseTorque::FullLoadPct {
            pct: torque_pct.abs(),
        },
        coast: torque_pct < 0.0,
        speed_range_rpm: None,
        weight: 1.0,
        speed_weights: None,
        duty_cycle: None,
    }
}

#[test]
fn the_coast_case_law_is_the_coast_flank_under_the_negative_torque() {
    let d = parse(&helical_with_coast()).unwrap();
    let p = physical(&d);
    let laws = design_laws(d.teeth, p, &physical_stages(d.teeth, p).unwrap()).unwrap();
    let c = d.for_load_case(&case("coast", -100.0)).unwrap();
    let pc = physical(&c);
    let mirrored = design_laws(c.teeth, pc, &physical_stages(c.teeth, pc).unwrap()).unwrap();
    let qs = QuasiStaticSettings { psi_samples: 64 };
    for s in 0..2 {
        // The automatic slice count converges the loaded flank's TE, which
        // is the coast flank in the coast case: compared at its count.
        let law = laws[s].with_slice_count(mirrored[s].n_slices()).unwrap();
        let t = p.torque_nm
            * if s == 0 {
                1.0
            } else {
                d.teeth[1] as f64 / d.teeth[0] as f64
            };
        let coast = quasi_static(&law, -t, &qs).unwrap();
        let drive_of_mirror = quasi_static(&mirrored[s], t, &qs).unwrap();
        let drive = quasi_static(&law, t, &qs).unwrap();
        assert_eq!(coast.flank, gearopt::contact::Flank::Coast);
        // Loaded TE u_s + b on the coast flank is minus u_s - b of the
        // mirrored drive flank, sample by sample.
        let err = coast
            .te_um
            .iter()
            .zip(&drive_of_mirror.te_um)
            .map(|(a, b)| (a + b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9 * coast.te_pp_um.max(1.0), "stage {s}: {err}");
        assert!(coast.te_mean_um < 0.0, "{}", coast.te_mean_um);
        // Stage 1 has coast flanks of its own, so its coast TE differs from
        // the drive flank's; stage 2 has none and is the drive flank's mirror.
        let diff = coast
            .te_um
            .iter()
            .zip(&drive.te_um)
            .map(|(a, b)| (a + b).abs())
            .fold(0.0, f64::max);
        if s == 0 {
            assert!(diff > 0.05, "stage 1 coast and drive TE differ: {diff}");
        } else {
            assert!(diff < 1e-9 * drive.te_pp_um.max(1.0), "stage 2: {diff}");
        }
    }
}

/// The spur reducer on the contact law of unmodified spur gears.
fn spur_contact() -> Design {
    let t: String = text("designs/spur-reducer.toml")
        .lines()
        .filter(|l| !l.starts_with("static_te_um") && !l.starts_with("quality"))
        .collect::<Vec<_>>()
        .join("\n");
    parse(&t).unwrap()
}

fn settings() -> SimSettings {
    SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(128),
        transient: Transient::Fixed(300),
        measure_periods: 40,
        ..SimSettings::default()
    }
}

#[test]
fn a_coast_case_runs_the_dynamics_of_the_negative_torque_on_the_coast_flank() {
    // The unmodified spur law has the same flanks both ways, so the coast
    // case's train is the drive train; run with the loads negated it is in
    // contact on the coast flank (u < -b), and its response is the
    // mirror image of the coast case's.
    let d = spur_contact();
    let drive = train_from_design(&d).unwrap();
    let c = d.for_load_case(&case("coast", -100.0)).unwrap();
    let mirrored = train_from_design(&c).unwrap();
    let mut negative = drive.clone();
    negative.params.f1 = -negative.params.f1;
    negative.params.f2 = -negative.params.f2;
    let s = settings();
    let y0 = [0.0; 6];
    for rpm in [3000.0, 9000.0] {
        let w = drive.physical.as_ref().unwrap().omega1_from_rpm(rpm);
        let direct = simulate(&negative, w, 0.3, &s, &y0, None).unwrap();
        let case = simulate(&mirrored, w, 0.3, &s, &y0, None).unwrap();
        // Contact on the coast flank most of the time when negated; on
        // the drive flank in the case's (mirrored) coordinates.
        for st in 0..2 {
            assert!(
                direct.backside_fraction[st] > 0.9,
                "{rpm} rpm stage {}: {:?}",
                st + 1,
                direct.backside_fraction
            );
            assert!(
                case.backside_fraction[st] < 0.1,
                "{:?}",
                case.backside_fraction
            );
            assert!(
                (direct.backside_fraction[st]
                    - (1.0 - case.backside_fraction[st] - case.separation_fraction[st]))
                    .abs()
                    < 1e-9
            );
        }
        let rel = common::max_rel(&direct.rms.to_array(), &case.rms.to_array());
        assert!(rel < 1e-9, "{rpm} rpm: RMS differ by {rel}");
        let rel = common::max_rel(&direct.mesh_force_std_dev, &case.mesh_force_std_dev);
        assert!(rel < 1e-9, "{rpm} rpm: dynamic mesh forces differ by {rel}");
    }
}

#[test]
fn differing_coast_modifications_give_different_coast_results() {
    // Coast flanks equal to the drive flanks: the coast case at full load
    // is the drive case, to the bit; coast flanks of their own: not.
    let plain = parse(&text("tests/fixtures/helical-relief.toml")).unwrap();
    let own = parse(&helical_with_coast()).unwrap();
    let s = settings();
    let y0 = [0.0; 6];
    let run = |d: &Design, pct: f64| {
        let c = d.for_load_case(&case("c", pct)).unwrap();
        let t = train_from_design(&c).unwrap();
        let w = t.physical.as_ref().unwrap().omega1_from_rpm(7000.0);
        simulate(&t, w, 0.2, &s, &y0, None).unwrap()
    };
    let (drive, coast) = (run(&plain, 100.0), run(&plain, -100.0));
    assert_eq!(drive.rms.to_array(), coast.rms.to_array());
    let (drive, coast) = (run(&own, 100.0), run(&own, -100.0));
    let rel = common::max_rel(&drive.mesh_force_std_dev, &coast.mesh_force_std_dev);
    assert!(rel > 1e-3, "own coast flanks: {rel}");
    // The drive case of the design with coast flanks is that of the plain
    // design: the coast flanks play no part under a positive torque.
    assert_eq!(drive.rms.to_array(), run(&plain, 100.0).rms.to_array());
}

#[test]
fn load_case_tables_are_checked_with_their_field() {
    let base = text("tests/fixtures/helical-relief.toml");
    let bad = |table: &str, field: &str| {
        let e = parse(&format!("{base}\n{table}")).unwrap_err().to_string();
        assert!(e.contains(field), "{table}: {e}");
    };
    bad("[[load_case]]\nname = \"a\"\n", "load_case[0].torque_nm");
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_nm = 10.0\ntorque_pct = 5.0\n",
        "exactly one of",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_nm = 0.0\n",
        "load_case[0].torque_nm",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_pct = 250.0\n",
        "load_case[0].torque_pct",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_pct = 50.0\nweight = -1.0\n",
        "load_case[0].weight",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_pct = 50.0\nspeed_range_rpm = [1000.0, 5000.0]\n",
        "load_case[0].speed_range_rpm",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_pct = 50.0\n[[load_case]]\nname = \"a\"\ntorque_pct = 20.0\n",
        "load_case[1].name",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_pct = 50.0\nspeed = 3\n",
        "unknown field `speed`",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_curve_nm = [[2000.0, -50.0], [16000.0, 20.0]]\n",
        "load_case[0].torque_curve_nm[1][1]",
    );
    bad(
        "[[load_case]]\nname = \"a\"\ntorque_curve_nm = [[3000.0, 50.0], [16000.0, 20.0]]\n",
        "load_case[0].torque_curve_nm",
    );
    // A coast case needs the contact law: the synthetic TE of the spur
    // reducer has no coast flank.
    let spur = parse(&format!(
        "{}\n[[load_case]]\nname = \"coast\"\ntorque_nm = -50.0\n",
        text("designs/spur-reducer.toml")
    ))
    .unwrap();
    let e = spur
        .for_load_case(&spur.load_cases[0])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("load_case \"coast\"") && e.contains("static_te_um"),
        "{e}"
    );
    // A dimensionless design takes none.
    let e = parse(&format!(
        "{}\n[[load_case]]\nname = \"a\"\ntorque_pct = 50.0\n",
        text("designs/paper-40-20.toml")
    ))
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("load_case") && e.contains("dimensionless"),
        "{e}"
    );
}

#[test]
fn a_case_scales_the_full_load_curve_and_keeps_its_band() {
    let d = parse(&text("designs/e-axle.toml")).unwrap();
    let c = d
        .for_load_case(&LoadCase {
            speed_range_rpm: Some([4000.0, 12000.0]),
            ..case("part", 30.0)
        })
        .unwrap();
    assert_eq!(c.operating.speed_rpm, Some([4000.0, 12000.0]));
    for rpm in [4000.0, 5449.0, 8000.0, 12000.0] {
        let (a, b) = (
            d.operating.torque_at_rpm(rpm),
            c.operating.torque_at_rpm(rpm),
        );
        assert!((b - 0.3 * a).abs() < 1e-9 * a, "{rpm}: {a} {b}");
    }
    // The case's design torque is its largest over its own band.
    assert!((physical(&c).torque_nm - 0.3 * 340.0).abs() < 1e-9);
    assert!(c.load_cases.is_empty());
    // The default case is the design itself.
    assert_eq!(
        d.for_load_case(&LoadCase::full_load()).unwrap(),
        Design {
            load_cases: Vec::new(),
            ..d.clone()
        }
    );
}

fn fixture(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .to_string_lossy()
        .into_owned()
}

#[test]
fn check_reports_every_case_and_the_weighted_combination() {
    let path = fixture("tests/fixtures/load-cases.toml");
    let r = common::gearopt_json(&["check", &path]);
    let cases = r["load_cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    let (drive, coast) = (&cases[0], &cases[1]);
    assert_eq!(drive["name"], "drive");
    assert_eq!(coast["coast"], true);
    assert_eq!(coast["loaded_flank"], "coast");
    assert_eq!(coast["torque_nm"], -60.0);
    assert_eq!(coast["band_rpm"], serde_json::json!([6000.0, 16000.0]));
    assert_eq!(drive["reference"], true);
    for s in 0..2 {
        assert!(drive["static_mesh_force_n"][s].as_f64().unwrap() > 0.0);
        assert!(coast["static_mesh_force_n"][s].as_f64().unwrap() < 0.0);
    }
    let share = |c: &serde_json::Value| c["share"].as_f64().unwrap();
    assert!((share(drive) - 0.75).abs() < 1e-15 && (share(coast) - 0.25).abs() < 1e-15);
    // The combined objective as drawn is the shares' sum of the cases'.
    let j = |c: &serde_json::Value| c["objective_as_drawn"].as_f64().unwrap();
    let combined = r["search"]["optimum"]["at_zero"].as_f64().unwrap();
    let sum = share(drive) * j(drive) + share(coast) * j(coast);
    assert!((combined - sum).abs() <= 1e-12 * sum, "{combined} {sum}");
    // And at the recommended mounting (the combination's own tolerance-band
    // sum or its grid) it is the shares' sum of each case's value there.
    let at = |c: &serde_json::Value| c["objective_at_mounting"].as_f64().unwrap();
    let mounting = r["mounting_objective"].as_f64().unwrap();
    let sum = share(drive) * at(drive) + share(coast) * at(coast);
    assert!((mounting - sum).abs() <= 1e-12 * sum, "{mounting} {sum}");
    assert!(
        r["decision"]
            .as_str()
            .unwrap()
            .contains("Judged over 2 load cases")
    );

    // A case alone is the check of that case: the coast entry is what a
    // design with the coast case only reports.
    let text = std::fs::read_to_string(&path).unwrap();
    let only = text.split("[[load_case]]").next().unwrap().to_string()
        + "[[load_case]]\nname = \"coast\"\ntorque_nm = -60.0\nspeed_range_rpm = [6000.0, 16000.0]\n";
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("coast.toml");
    std::fs::write(&one, only).unwrap();
    let alone = common::gearopt_json(&["check", one.to_str().unwrap()]);
    let a = &alone["load_cases"][0];
    for key in [
        "optimal_phi2",
        "worst_phi2",
        "reduction_vs_worst_pct",
        "uncertainty_pp",
        "matters",
    ] {
        assert_eq!(a[key], coast[key], "{key}");
    }
    assert_eq!(alone["optimal_phi2"], coast["optimal_phi2"]);
}

#[test]
fn a_design_without_load_cases_reports_its_full_load_case() {
    let path = fixture("tests/fixtures/helical-relief.toml");
    let r = common::gearopt_json(&["check", &path, "--set", "advisor.speeds=5"]);
    let cases = r["load_cases"].as_array().unwrap();
    assert_eq!(cases.len(), 1);
    let c = &cases[0];
    assert_eq!(c["name"], "full load");
    assert_eq!(c["share"], 1.0);
    assert_eq!(c["coast"], false);
    assert_eq!(c["torque_nm"], 120.0);
    for key in [
        "optimal_phi2",
        "worst_phi2",
        "reduction_vs_worst_pct",
        "matters",
        "decision",
    ] {
        assert_eq!(c[key], r[key], "{key}");
    }
    assert_eq!(c["objective_at_mounting"], r["mounting_objective"]);
}

#[test]
fn the_review_shows_every_case_and_an_order_objective_over_cases_in_db() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.md");
    let status = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .args(["report", &fixture("tests/fixtures/load-cases.toml")])
        .args([
            "--set",
            "advisor.objective=\"order-peak\"",
            "--set",
            "advisor.orders=[1]",
        ])
        .args(["--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let md = std::fs::read_to_string(&out).unwrap();
    for words in [
        "## Load cases",
        "| drive | 75 % | drive, 100 % of full load | 2000-16000 | drive |",
        "| coast | 25 % | coast, -60 N m | 6000-16000 | coast |",
        "weighted over 2 load cases",
        "Judged over 2 load cases",
        "the case with the largest torque (drive)",
    ] {
        assert!(md.contains(words), "{words}\n{md}");
    }
    // The cases' own gains are in dB with an order objective.
    let section = md.split("## Load cases").nth(1).unwrap();
    let rows: Vec<&str> = section
        .lines()
        .filter(|l| l.starts_with("| drive") || l.starts_with("| coast"))
        .collect();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.contains(" dB +/- ")), "{rows:?}");
}

#[test]
fn speed_weights_weight_the_band_objective() {
    use gearopt::design::check::start_objective;
    use gearopt::model::build::settings_from;
    // The same evaluation with and without weights: J is the weighted mean
    // of the points' values, and speeds that weigh 0 do not count.
    let base = text("tests/fixtures/helical-relief.toml")
        + "\n[advisor]\nspeeds = 7\ndirections = \"up\"\n";
    let plain = parse(&base).unwrap();
    let weighted = parse(&format!(
        "{base}\n[[load_case]]\nname = \"city\"\ntorque_pct = 100.0\n\
         speed_weights = [[2000.0, 0.0], [6000.0, 4.0], [10000.0, 0.0]]\n"
    ))
    .unwrap();
    let wd = weighted.for_load_case(&weighted.load_cases[0]).unwrap();
    let t = train_from_design(&plain).unwrap();
    let s = settings_from(&plain.numerics);
    let o = start_objective(&plain, &t, &s).unwrap();
    let ow = start_objective(&wd, &t, &s).unwrap();
    assert!(o.speed_weights.is_none() && ow.speed_weights.is_some());
    let e = o.eval(&t, 0.1, &[0.0; 6], &|_| {}).unwrap();
    let ew = ow.eval(&t, 0.1, &[0.0; 6], &|_| {}).unwrap();
    let p = t.physical.as_ref().unwrap();
    let (mut sum, mut total) = (0.0, 0.0);
    for pt in ew.points() {
        let rpm = p.rpm_from_omega1(pt.omega1);
        let w = if rpm <= 6000.0 {
            4.0 * (rpm - 2000.0) / 4000.0
        } else {
            (4.0 * (10000.0 - rpm) / 4000.0).max(0.0)
        };
        sum += w * pt.value;
        total += w;
    }
    assert!(
        (ew.value - sum / total).abs() < 1e-12 * ew.value,
        "{} {}",
        ew.value,
        sum / total
    );
    // The points are the unweighted evaluation's; only J differs.
    assert_eq!(
        e.points().map(|p| p.value).collect::<Vec<_>>(),
        ew.points().map(|p| p.value).collect::<Vec<_>>()
    );
    assert_ne!(e.value, ew.value);
}

/// A design with one load case reading the duty cycle `csv` (written
/// beside it) with the extra keys `keys`.
fn with_duty_cycle(csv: &str, keys: &str) -> (tempfile::TempDir, gearopt::Result<Design>) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cycle.csv"), csv).unwrap();
    let toml = dir.path().join("d.toml");
    std::fs::write(
        &toml,
        format!(
            "{}\n[[load_case]]\nname = \"cycle\"\nduty_cycle_csv = \"cycle.csv\"\n{keys}\n",
            text("tests/fixtures/helical-relief.toml")
        ),
    )
    .unwrap();
    let d = gearopt::input::load_design(&toml);
    (dir, d)
}

#[test]
fn a_duty_cycle_gives_the_time_share_and_the_mean_torque_per_speed() {
    // 2000-16000 rpm in 24 bins of 583.3 rpm. Drive samples: 10 s at
    // 3000 rpm (bin 1) with 100 and 140 N m for 5 s each, 30 s at 9000 rpm
    // (bin 12) at 60 N m; coast samples (-40 N m) do not count for a
    // drive case, nor does a sample beyond the band.
    let csv = "# a drive cycle\ntime_s,speed_rpm,torque_nm,gear\n\
               0,3000,100,1\n5,3000,140,1\n10,9000,60,1\n40,9000,-40,1\n50,17000,50,1\n60,17000,50,1\n";
    let (_dir, d) = with_duty_cycle(csv, "flank = \"drive\"");
    let d = d.unwrap();
    let c = &d.load_cases[0];
    let dc = c.duty_cycle.as_ref().unwrap();
    assert_eq!((dc.samples, dc.counted, dc.timed), (6, 3, true));
    assert!((dc.counted_time_s - 40.0).abs() < 1e-12 && (dc.total_time_s - 70.0).abs() < 1e-12);
    let cd = d.for_load_case(c).unwrap();
    let width = 14000.0 / 24.0;
    let centre = |b: f64| 2000.0 + (b + 0.5) * width;
    // Time shares at the bin centres: 10/40 and 30/40.
    assert!((cd.operating.speed_weight_at_rpm(centre(1.0)) - 0.25).abs() < 1e-12);
    assert!((cd.operating.speed_weight_at_rpm(centre(12.0)) - 0.75).abs() < 1e-12);
    assert_eq!(cd.operating.speed_weight_at_rpm(centre(6.0)), 0.0);
    // The time-mean torque of each bin, and the line between them.
    let t = |rpm: f64| cd.operating.torque_at_rpm(rpm);
    assert!((t(centre(1.0)) - 120.0).abs() < 1e-9);
    assert!((t(centre(12.0)) - 60.0).abs() < 1e-9);
    assert!((t(centre(6.0)) - (120.0 + 5.0 / 11.0 * (60.0 - 120.0))).abs() < 1e-9);
    assert!((t(16000.0) - 60.0).abs() < 1e-9);
    assert!(c.torque_words().contains("duty cycle"));
    // The coast flank of the same file: the one coast sample.
    let (_dir, d) = with_duty_cycle(csv, "flank = \"coast\"");
    let d = d.unwrap();
    assert!(d.load_cases[0].coast);
    let cd = d.for_load_case(&d.load_cases[0]).unwrap();
    assert!((cd.operating.torque_at_rpm(9000.0) - 40.0).abs() < 1e-9);
}

#[test]
fn duty_cycle_errors_name_the_file_line_and_column() {
    let bad = |csv: &str, keys: &str, words: &[&str]| {
        let (_dir, d) = with_duty_cycle(csv, keys);
        let e = d.unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{w}: {e}");
        }
    };
    let k = "flank = \"drive\"";
    bad(
        "speed_rad_s,torque_nm\n1,2\n",
        k,
        &["cycle.csv", "line 1", "speed_rad_s", "speed_rpm"],
    );
    bad(
        "time_s,speed_rpm\n0,1000\n",
        k,
        &["speed_rpm and torque_nm"],
    );
    bad(
        "speed_rpm,torque_nm\n3000,10\n3000,abc\n",
        k,
        &["line 3", "torque_nm", "abc", "a finite number"],
    );
    bad(
        "time_s,speed_rpm,torque_nm\n0,3000,10\n0,3000,10\n",
        k,
        &["line 3", "time_s", "after the previous sample"],
    );
    bad(
        "speed_rpm,torque_nm\n3000,-10\n",
        k,
        &["drive flank", "torque_nm > 0"],
    );
    bad(
        "speed_rpm,torque_nm\n3000,10\n",
        "",
        &["load_case[0].flank", "missing"],
    );
    bad(
        "speed_rpm,torque_nm\n3000,10\n",
        "flank = \"drive\"\nspeed_weights = [[2000.0, 1.0], [3000.0, 1.0]]",
        &["load_case[0].speed_weights"],
    );
    bad(
        "speed_rpm,torque_nm\n3000,10\n",
        "torque_nm = 50.0\nflank = \"drive\"",
        &["load_case[0].flank"],
    );
    // A missing file names its path.
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("d.toml");
    std::fs::write(
        &toml,
        format!(
            "{}\n[[load_case]]\nname = \"c\"\nduty_cycle_csv = \"nowhere.csv\"\nflank = \"drive\"\n",
            text("tests/fixtures/helical-relief.toml")
        ),
    )
    .unwrap();
    let e = gearopt::input::load_design(&toml).unwrap_err().to_string();
    assert!(e.contains("nowhere.csv"), "{e}");
}

#[test]
fn simulate_and_sweep_run_a_named_case() {
    let path = fixture("tests/fixtures/load-cases.toml");
    let run = |case: &str| {
        common::gearopt_json(&[
            "simulate",
            &path,
            "--load-case",
            case,
            "--speed-rpm",
            "9000",
        ])
    };
    let (drive, coast) = (run("drive"), run("coast"));
    // The coast case runs -60 N m: half the drive case's 120 N m, so its
    // static mesh forces are half (their magnitudes; the mirrored flanks).
    let force = |r: &serde_json::Value, s: usize| {
        r["engineering"]["static_mesh_force_n"][s].as_f64().unwrap()
    };
    for s in 0..2 {
        assert!((force(&coast, s) / force(&drive, s) - 0.5).abs() < 1e-12);
    }
    let sweep = common::gearopt_json(&[
        "sweep",
        &path,
        "--load-case",
        "coast",
        "--speed-rpm",
        "6000:16000:2000",
    ]);
    // Six independent points of the coast case: the one at 10,000 rpm is
    // the coast case's simulation there.
    let points = sweep["points"].as_array().unwrap();
    assert_eq!(points.len(), 6);
    let at = points
        .iter()
        .find(|p| p["speed_rpm"] == 10000.0)
        .expect("a point at 10000 rpm");
    let one = common::gearopt_json(&[
        "simulate",
        &path,
        "--load-case",
        "coast",
        "--speed-rpm",
        "10000",
    ]);
    assert_eq!(at["rms"], one["rms"]);
    let out = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .args([
            "simulate",
            &path,
            "--load-case",
            "nope",
            "--speed-rpm",
            "9000",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("--load-case") && e.contains("\"drive\", \"coast\""),
        "{e}"
    );
}
