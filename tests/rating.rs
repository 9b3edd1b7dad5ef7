//! The ISO 6336 rating wired into the design check: the dynamic factor and
//! the contact loss come from the dynamic model; a weak design fails with
//! the binding limit named; the accuracy grade sets the static
//! transmission error.

use gearopt::design::check::{Loads, check_design};
use gearopt::design::rate::rate_design;
use gearopt::input::{Design, DesignForm, parse_design};
use gearopt::model::build::{settings_from, train_from_design};
use std::path::Path;

fn ev(edit: impl Fn(String) -> String) -> Design {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/spur-reducer.toml"),
    )
    .unwrap();
    parse_design(&edit(text), Path::new("spur-reducer.toml")).unwrap()
}

#[test]
fn undersized_base_design_fails_with_the_binding_limit_and_the_models_kv() {
    let mut d = ev(|t| t);
    d.advisor.speeds = Some(17);
    let train = train_from_design(&d).unwrap();
    let r = check_design(&d, &train, &settings_from(&d.numerics), &|_| {}).unwrap();
    let rating = r
        .rating
        .as_ref()
        .expect("the EV design has a [rating] section");
    assert_eq!(rating.stages.len(), 2);
    for (s, st) in rating.stages.iter().enumerate() {
        // The stresses use the dynamic factor of the model, not an assumed one.
        assert_eq!(st.kv_model, r.loads.dynamic_factor[s]);
        assert_eq!(st.contact_loss, r.loads.contact_loss[s]);
        assert!(st.kv_iso >= 1.0 && st.kv_iso.is_finite());
        assert!(st.kv_model > 1.0, "stage {s}: K_v = {}", st.kv_model);
    }
    // S = limit / stress, so a higher K_v means a lower safety factor: the
    // same stages rated again with the model's K_v (the same rating), with
    // K_v halfway to 1, and with K_v = 1.
    let again = rate_design(&d, &r.loads).unwrap().unwrap();
    assert_eq!(&again, rating);
    let with_kv = |f: &dyn Fn(f64) -> f64| {
        let loads = Loads {
            dynamic_factor: r.loads.dynamic_factor.map(f),
            ..r.loads.clone()
        };
        rate_design(&d, &loads).unwrap().unwrap()
    };
    let half = with_kv(&|k| 0.5 * (k + 1.0));
    let one = with_kv(&|_| 1.0);
    for s in 0..2 {
        let (model, half, one) = (&rating.stages[s], &half.stages[s], &one.stages[s]);
        assert_eq!(one.kv_model, 1.0);
        for g in 0..2 {
            for (what, a, b, c) in [
                ("S_H", model.s_h[g], half.s_h[g], one.s_h[g]),
                ("S_F", model.s_f[g], half.s_f[g], one.s_f[g]),
            ] {
                assert!(
                    a < b && b < c,
                    "stage {s} gear {g}: {what} {a} (K_v {}) {b} (K_v {}) {c} (K_v 1)",
                    model.kv_model,
                    half.kv_model
                );
            }
        }
        // Bending: sigma_F is proportional to K_v K_Falpha (method B's
        // K_Falpha depends on the load, so it is taken from each rating).
        let ratio = one.s_f[0] / model.s_f[0];
        let want = model.kv_model * model.k_alpha[1] / one.k_alpha[1];
        assert!((ratio / want - 1.0).abs() < 1e-12, "{ratio} vs {want}");
    }
    // Module 2 mm for 5.1 / 10.2 kN of mesh force with K_v above 3 (tooth
    // separation at high speed): bending of the pinions binds.
    assert!(!rating.pass);
    assert!(
        rating
            .flags
            .iter()
            .any(|f| f.contains("bending") && f.contains("S_F")),
        "{:?}",
        rating.flags
    );
    assert!(
        // The verdict leads: failing stresses, or (teeth separating) not
        // rated, saying the ISO figures would fail as well.
        r.decision
            .starts_with("The gears fail their ISO 6336 rating")
            || r.decision.starts_with("Not rated:")
                && r.decision.contains("the ISO figures would fail as well"),
        "{}",
        r.decision
    );
}

#[test]
fn rating_reacts_to_the_dynamic_factor() {
    // The same stage rated with K_v = 1 passes where the model's K_v fails:
    // sigma scales with sqrt(K_v) (contact) and K_v (bending).
    use gearopt::rating::{GearMaterial, PairGeometry, RatingInput, rate_stage};
    let d = ev(|t| t);
    let DesignForm::Physical(p) = &d.form else {
        panic!()
    };
    let st = gearopt::model::build::physical_stages(d.teeth, p).unwrap();
    let m = GearMaterial::steel(1500.0, 430.0, true);
    let mut input = RatingInput::new(
        PairGeometry::from_mesh(&st[0].mesh, p.gears.face_width_mm[0]),
        [m, m],
        30.0,
        8000.0,
    );
    // Method B's K_alpha depends on the load (F_tH = F_t K_A K_v K_Hbeta):
    // fix it so the ratios are exact.
    input.transverse_load_factor = Some(1.0);
    let calm = rate_stage(&input).unwrap();
    input.kv_model = 2.0;
    let shaken = rate_stage(&input).unwrap();
    assert!((shaken.sigma_f_mpa[0] / calm.sigma_f_mpa[0] - 2.0).abs() < 1e-9);
    assert!((shaken.sigma_h_mpa[0] / calm.sigma_h_mpa[0] - 2f64.sqrt()).abs() < 1e-9);
    assert!((calm.s_f[0] / shaken.s_f[0] - 2.0).abs() < 1e-9);
}

/// Without `static_te_um` the excitation is the slice contact law (issue
/// 26): the grade stays the rating's and the contact law's (its deviations),
/// no synthetic amplitude is derived from it, and a design with neither is
/// valid (unmodified, perfect flanks).
#[test]
fn without_a_static_te_the_contact_law_takes_the_grade() {
    let no_te = |t: String| {
        t.replace(
            "static_te_um = [4.0, 4.0]           # transmission error amplitude (ground gears); overrides quality\n",
            "",
        )
    };
    let d = ev(|t| no_te(t).replace("quality = 5 ", "quality = 7 "));
    let DesignForm::Physical(p) = &d.form else {
        panic!()
    };
    assert_eq!(p.mesh.quality, Some(7));
    assert_eq!(p.mesh.static_te_um, None);
    let d = ev(|t| no_te(t).replace("quality = 5 ", "# quality = 5 "));
    let DesignForm::Physical(p) = &d.form else {
        panic!()
    };
    assert_eq!((p.mesh.quality, p.mesh.static_te_um), (None, None));
    // A given amplitude keeps the synthetic sinusoid.
    let d = ev(|t| t);
    let DesignForm::Physical(p) = &d.form else {
        panic!()
    };
    assert_eq!(p.mesh.static_te_um, Some([4.0, 4.0]));
}
