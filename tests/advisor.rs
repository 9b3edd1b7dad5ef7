//! The design advisor through the library and the binary: the phasing
//! search against a fine grid, recommend's output, determinism of reports
//! across runs and thread counts, infeasible limits.

use assert_cmd::Command;
use gearopt::design::objective::{BandObjective, DEFAULT_WEIGHTS, eval_all};
use gearopt::design::search::{SearchSettings, periodic_grid, search_phase};
use gearopt::input::Directions;
use gearopt::input::{BUILTIN_PAPER_DESIGN, parse_design};
use gearopt::model::build::{settings_from, train_from_design};
use serde_json::Value;
use std::path::Path;

fn gearopt() -> Command {
    Command::cargo_bin("gearopt").unwrap()
}

#[test]
fn phasing_search_is_no_worse_than_a_fine_grid() {
    let design = parse_design(BUILTIN_PAPER_DESIGN, Path::new("builtin")).unwrap();
    let train = train_from_design(&design).unwrap();
    let obj = BandObjective::uniform(
        [0.6, 1.4],
        5,
        DEFAULT_WEIGHTS,
        Directions::Both,
        settings_from(&design.numerics),
    )
    .unwrap();
    let range = train.phasing().phasing_range;
    let s = SearchSettings::default();
    let grid = eval_all(
        &obj,
        &train,
        &periodic_grid(range, s.grid_points),
        &[0.0; 6],
        &|_| {},
    )
    .unwrap();
    let found = search_phase(&train, &obj, grid, &s, &[0.0; 6], &|_| {}).unwrap();
    let fine: Vec<f64> = (0..64)
        .map(|k| {
            obj.value(&train, k as f64 * range / 64.0, &[0.0; 6])
                .unwrap()
        })
        .collect();
    let (lo, hi) = fine
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let o = &found.optimum;
    assert!(
        o.best <= lo * (1.0 + 1e-9),
        "search {} vs fine grid {lo}",
        o.best
    );
    assert!(
        o.worst >= hi * (1.0 - 1e-9),
        "search worst {} vs fine grid {hi}",
        o.worst
    );
    assert!((0.0..range).contains(&o.best_x));
    // The reported optimum is what the objective gives there.
    let again = obj.value(&train, o.best_x, &[0.0; 6]).unwrap();
    assert!(
        (again - o.best).abs() <= 1e-9 * o.best,
        "{again} vs {}",
        o.best
    );
    assert_eq!(found.best_eval().value, o.best);
}

#[test]
fn enumerate_json_keys() {
    let out = gearopt()
        .args(["enumerate", "--ratio", "2.57", "--teeth", "17:40", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let list = v.as_array().unwrap();
    assert!(!list.is_empty());
    for key in ["teeth", "ratio", "ratio_error", "phasing_range", "hunting"] {
        assert!(!list[0][key].is_null(), "{key}");
    }
    for s in list {
        assert!(s["ratio_error"].as_f64().unwrap().abs() <= 0.01 + 1e-12);
    }
    let bad = gearopt()
        .args(["enumerate", "--ratio", "-2"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("ratio"));
}

/// Every file of a folder with its bytes, sorted by name.
fn files_in(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

fn recommend_in(dir: &Path, threads: &str) -> (Vec<u8>, Vec<(String, Vec<u8>)>) {
    let out = gearopt()
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", threads)
        .args([
            "recommend",
            "--ratio",
            "9.03",
            "--pool",
            "1",
            "--references",
            "1",
            "--top",
            "1",
        ])
        .args(["--out", "rec.md", "--json", "--quiet"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let files = files_in(dir);
    (out.stdout, files)
}

#[test]
fn recommend_output_and_determinism_across_thread_counts() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (json_a, files_a) = recommend_in(a.path(), "1");
    let (json_b, files_b) = recommend_in(b.path(), "2");
    assert_eq!(json_a, json_b, "JSON differs between 1 and 2 threads");
    assert_eq!(
        files_a, files_b,
        "report files differ between 1 and 2 threads"
    );
    let v: Value = serde_json::from_slice(&json_a).unwrap();
    let c = v["candidates"].as_array().unwrap();
    assert_eq!(c.len(), 2);
    for key in [
        "teeth",
        "ratio",
        "ratio_error",
        "phasing_range",
        "phasing_matters",
        "optimal_phi2",
        "mounting_angle_deg",
        "reduction_vs_worst_pct",
        "reduction_vs_zero_pct",
        "module_mm",
        "face_width_mm",
        "mass_kg",
        "matters",
        "worst_phi2",
        "uncertainty_pp",
        "tolerance_loss_pct",
        "decision",
        "objective",
        "rating",
        "sizing_loop",
    ] {
        assert!(c[0].get(key).is_some(), "missing {key}");
    }
    for (i, x) in c.iter().enumerate() {
        assert_eq!(x["rank"].as_u64().unwrap() as usize, i + 1);
        if x["phasing_matters"] == false {
            assert!(x["mounting_angle_deg"].is_null());
            assert!(
                x["decision"]
                    .as_str()
                    .unwrap()
                    .contains("any mounting will do")
            );
        } else {
            assert!(x["decision"].as_str().unwrap().starts_with("Mount gear 3"));
        }
        let o = &x["objective"];
        for key in [
            "speeds",
            "speed_rpm",
            "directions",
            "stiffness",
            "steps_per_period",
            "converged",
            "uncertainty_pct",
        ] {
            assert!(!o[key].is_null(), "objective.{key}");
        }
    }
    // The default rule (`rank_by = "pareto"`): the rating verdict first,
    // then the Pareto layer of vibration and mass, the lighter set first
    // within a layer.
    let verdict = |x: &Value| {
        ["pass", "not-converged", "not-rated", "fail"]
            .iter()
            .position(|w| x["rating_status"] == *w)
            .unwrap_or_else(|| panic!("rating_status {}", x["rating_status"]))
    };
    let v: Vec<(usize, u64, f64)> = c
        .iter()
        .map(|x| {
            (
                verdict(x),
                x["pareto_layer"].as_u64().unwrap(),
                x["mass_kg"].as_f64().unwrap(),
            )
        })
        .collect();
    assert!(
        v.windows(2).all(|w| w[0] <= w[1]),
        "not ranked by verdict, Pareto layer, mass: {v:?}"
    );
    let md =
        String::from_utf8(files_a.iter().find(|f| f.0 == "rec.md").unwrap().1.clone()).unwrap();
    assert!(md.contains("## Ranked candidates") && md.contains("Input hash"));
}

#[test]
fn report_is_byte_identical_across_runs_and_threads() {
    let design = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml");
    let run = |threads: &str| {
        let dir = tempfile::tempdir().unwrap();
        let out = gearopt()
            .current_dir(dir.path())
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "report",
                design.to_str().unwrap(),
                "--out",
                "rev.md",
                "--quiet",
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        files_in(dir.path())
    };
    let one = run("1");
    // The review, its map, its two phasing figures and the periodic-orbit
    // figure of the jump section.
    assert_eq!(
        one.len(),
        5,
        "{:?}",
        one.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert_eq!(one, run("2"));
    assert_eq!(one, run("2"));
}

#[test]
fn infeasible_limits_give_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml"),
    )
    .unwrap();
    // The rating's contact limit (the sizing's, with a [rating] section).
    let base = base.replace("sigma_hlim_mpa = 1500.0", "sigma_hlim_mpa = 20.0");
    let path = dir.path().join("weak.toml");
    std::fs::write(&path, base).unwrap();
    let out = gearopt()
        .current_dir(dir.path())
        .args([
            "recommend",
            "--ratio",
            "2.57",
            "--design",
            path.to_str().unwrap(),
            "--out",
            "rec.md",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("no feasible tooth set"), "{text}");
    // Each dropped set carries the limit that rules it out, by its design-file name.
    let names = [
        "contact",
        "bending",
        "centre_distance_max_mm",
        "face_width",
        "module_mm",
    ];
    assert!(
        names.iter().any(|n| text.contains(n)),
        "the reason should name the binding limit: {text}"
    );
    let md = std::fs::read_to_string(dir.path().join("rec.md")).unwrap();
    assert!(md.contains("No feasible tooth set"));
}
