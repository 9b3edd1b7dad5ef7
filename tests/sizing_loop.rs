//! The design loop of issue 8: sets sized with the ISO 6336 rating, with the
//! dynamic factor of the model, pass their own rating; the sizing's
//! stresses are the rating's stresses of the built design.

use gearopt::design::check::Loads;
use gearopt::design::rate::{SizingKv, SizingRater, rate_design};
use gearopt::design::recommend::sizing_limits;
use gearopt::design::sizing::{RatedOutcome, size_train_rated};
use gearopt::input::{Design, DesignForm, parse_design};
use std::path::Path;

fn ev() -> Design {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml"),
    )
    .unwrap();
    parse_design(&text, Path::new("spur-reducer.toml")).unwrap()
}

/// The spur reducer's limits with room for any K_v up to about 4.
fn wide_limits(
    base: &Design,
    p: &gearopt::input::PhysicalSpec,
) -> gearopt::design::sizing::SizingLimits {
    sizing_limits(
        &gearopt::input::LimitsSpec {
            face_width_mm: Some([8.0, 80.0]),
            centre_distance_max_mm: Some(200.0),
            module_mm: Some([1.0, 8.0]),
            ..base.limits.clone()
        },
        p,
    )
}

/// Size the spur reducer's teeth for given model K_v, build the design with
/// the result and rate it with loads carrying the same K_v: the rating of
/// the built design sees exactly the stresses the sizing saw, so it passes.
#[test]
fn sized_geometry_passes_the_rating_of_the_built_design() {
    let base = ev();
    let DesignForm::Physical(p) = &base.form else {
        unreachable!()
    };
    let teeth = [19, 25, 20, 39];
    let shift = [0.0; 4];
    let limits = wide_limits(&base, p);
    let mut last_mass = 0.0;
    for kv in [[1.0, 1.0], [2.0, 3.0], [3.1, 4.2]] {
        let at = [9000.0, 14000.0];
        let kvs = [0, 1].map(|s| SizingKv::Model {
            k_v: kv[s],
            at_rpm: at[s],
        });
        let rater = SizingRater::new(&base, teeth, shift, kvs).unwrap();
        let RatedOutcome::Sized { stages, .. } =
            size_train_rated(teeth, p.torque_nm, &limits, |s, m, b| {
                rater.stresses(s, m, b)
            })
            .unwrap()
        else {
            panic!("feasible for K_v = {kv:?}");
        };
        let mut d = base.clone();
        d.teeth = teeth;
        let DesignForm::Physical(q) = &mut d.form else {
            unreachable!()
        };
        q.gears.module_mm = [stages[0].snapped.module_mm, stages[1].snapped.module_mm];
        q.gears.face_width_mm = [
            stages[0].snapped.face_width_mm,
            stages[1].snapped.face_width_mm,
        ];
        q.gears.profile_shift = shift;
        let loads = Loads {
            dynamic_factor: kv,
            dynamic_factor_at: at,
            dynamic_factor_grid_change_pct: [0.0; 2],
            contact_loss: [0.0; 2],
            contact_loss_at: [0.0; 2],
            curve_point: None,
        };
        let rating = rate_design(&d, &loads).unwrap().unwrap();
        assert!(rating.pass, "K_v {kv:?}: {:?}", rating.flags);
        for s in 0..2 {
            let st = &rating.stages[s];
            assert_eq!(st.kv_model, kv[s]);
            assert_eq!(st.sigma_f_mpa, stages[s].stresses.bending_mpa);
            assert_eq!(st.sigma_h_mpa, stages[s].stresses.contact_mpa);
            assert!(st.s_h.iter().all(|&x| x >= 1.0) && st.s_f.iter().all(|&x| x >= 1.4));
        }
        // A higher K_v never gives a lighter gear set.
        let mass: f64 = stages.iter().map(|s| s.snapped.mass_kg).sum();
        assert!(
            mass >= last_mass,
            "K_v {kv:?}: {mass} kg after {last_mass} kg"
        );
        last_mass = mass;
    }
}

/// The rated sizing grows with K_v: mass is non-decreasing in K_v, and the
/// ISO method B start is at most as heavy as K_v = 2.
#[test]
fn rated_mass_grows_with_the_dynamic_factor() {
    let base = ev();
    let DesignForm::Physical(p) = &base.form else {
        unreachable!()
    };
    let teeth = [19, 25, 20, 39];
    let limits = wide_limits(&base, p);
    let mass = |kv: [SizingKv; 2]| {
        let rater = SizingRater::new(&base, teeth, [0.0; 4], kv).unwrap();
        match size_train_rated(teeth, p.torque_nm, &limits, |s, m, b| {
            rater.stresses(s, m, b)
        })
        .unwrap()
        {
            RatedOutcome::Sized { mass_kg, .. } => mass_kg,
            other => panic!("{other:?}"),
        }
    };
    let model = |k: f64| {
        mass(
            [SizingKv::Model {
                k_v: k,
                at_rpm: 12000.0,
            }; 2],
        )
    };
    let iso = mass([SizingKv::Iso; 2]);
    let masses: Vec<f64> = [1.0, 1.5, 2.0, 3.0, 4.0]
        .iter()
        .map(|&k| model(k))
        .collect();
    assert!(masses.windows(2).all(|w| w[1] >= w[0]), "{masses:?}");
    assert!(masses[4] > 2.0 * masses[0], "{masses:?}");
    assert!(iso <= masses[2], "ISO K_v about 1.2: {iso} vs {masses:?}");
}

fn recommend_json(extra: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rec.md");
    let mut args = vec![
        "recommend",
        "--ratio",
        "2.57",
        "--design",
        concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml"),
        "--pool",
        "1",
        "--references",
        "0",
        "--quiet",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .args(&args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The spur reducer: the loop starts from ISO's K_v, the dynamics
/// give more, and the loop ends on a geometry that passes its
/// rating with the K_v of its own full check; K_v and mass never decrease
/// along the loop.
#[test]
fn loop_converges_on_the_spur_reducer_and_the_set_passes_with_its_own_kv() {
    let v = recommend_json(&[]);
    let c = &v["candidates"][0];
    let l = &c["sizing_loop"];
    assert_eq!(l["converged"], true, "{l}");
    let steps = l["steps"].as_array().unwrap();
    assert_eq!(steps[0]["k_v_source"], "iso");
    assert!(steps.len() >= 2, "{l}");
    let kv = |i: usize, s: usize| steps[i]["k_v"][s].as_f64().unwrap();
    // ISO's method B K_v (>= 1) is well below the model's for this band.
    assert!(kv(0, 0) >= 1.0 && kv(0, 1) >= 1.0, "{l}");
    assert!(kv(1, 0) > kv(0, 0) && kv(1, 1) > kv(0, 1), "{l}");
    for i in 2..steps.len() {
        for s in 0..2 {
            assert!(kv(i, s) >= kv(i - 1, s), "{l}");
        }
        assert!(
            steps[i]["mass_kg"].as_f64() >= steps[i - 1]["mass_kg"].as_f64(),
            "{l}"
        );
    }
    // The final geometry is the last sizing's, and its rating passes with
    // its own model K_v, which the last sizing covered.
    let last = steps.last().unwrap();
    assert_eq!(c["module_mm"], last["module_mm"]);
    assert_eq!(c["face_width_mm"], last["face_width_mm"]);
    let r = &c["rating"];
    assert_eq!(r["pass"], true, "{r}");
    for s in 0..2 {
        let st = &r["stages"][s];
        for g in 0..2 {
            assert!(st["s_h"][g].as_f64().unwrap() >= 1.0, "{st}");
            assert!(st["s_f"][g].as_f64().unwrap() >= 1.4, "{st}");
        }
        let own = st["kv_model"].as_f64().unwrap();
        assert!(own > 2.0, "the model's K_v, not ISO's: {own}");
        assert!(own <= kv(steps.len() - 1, s) * 1.05, "{own} vs {l}");
    }
}

/// The envelope of the first release (110 mm centre distance, 40 mm face
/// width) cannot carry the model's K_v: the loop stops, names the binding
/// limit, and the report leads with "do not build".
#[test]
fn too_small_an_envelope_stops_the_loop_with_the_binding_limit() {
    let v = recommend_json(&[
        "--set",
        "limits.centre_distance_max_mm=110",
        "--set",
        "limits.face_width_mm=[8,40]",
        "--set",
        "limits.module_mm=[1,4]",
    ]);
    let c = &v["candidates"][0];
    let l = &c["sizing_loop"];
    assert_eq!(l["converged"], false, "{l}");
    let outcome = l["outcome"].as_str().unwrap();
    assert!(outcome.contains("finds no size"), "{outcome}");
    // The binding limit is one of the envelope's (rank 1 depends on the
    // ranking rule).
    assert!(
        outcome.contains("face_width_mm max 40") || outcome.contains("centre_distance_max_mm 110"),
        "{outcome}"
    );
    assert_eq!(c["rating"]["pass"], false);
    assert!(
        c["rating"]["flags"][0].as_str().unwrap().contains("< 1.4")
            || c["rating"]["flags"][0].as_str().unwrap().contains("< 1.0")
    );
    // A second selection sized every set with the model's K_v.
    let sel = v["selections"].as_array().unwrap();
    assert_eq!(sel.len(), 2);
    assert!(sel[1]["k_v"][1].as_f64().unwrap() > 3.0);
}
