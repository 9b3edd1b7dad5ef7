//! The slice contact law of a physical design's stages, and its tables for
//! the integrators (docs/model.md section 18).
//!
//! A physical design without a synthetic `[mesh] static_te_um` runs on the
//! contact law: per stage a [`ContactLaw`] of its geometry, face width,
//! material, bores, flank modifications (`[modifications]`, plus the
//! deviations of the ISO 1328 grade when `[mesh] quality` is given) and
//! backlash; then, on a uniform grid of mesh phases, at most a few affine
//! pieces of its force per flank ([`ContactLaw::pieces_into`]) in the
//! units of eq. 10 ([`PieceLaw`]). The integrators take each half step's
//! pieces from the grid point nearest to its phase.

use super::pieces::{MIN_LAW_GRID, PieceLaw, StagePieces};
use crate::contact::{
    ContactLaw, ContactStage, FlankModification, FlankRequests, GearFlanks, Piece, ProfileForm,
    SliceCount, Workspace,
};
use crate::error::{Error, Result};
use crate::geometry::Mesh;
use crate::input::{PhysicalSpec, modification_field};
use crate::rating::quality::{QualityGrade, ToothSize, profile_form_f_falpha_um};
use crate::stiffness::potential_energy::PeMaterial;
use rayon::prelude::*;
use serde::Serialize;

/// Largest force error of the integrators' pieces accepted with the
/// narrower kernel (2 drive and 1 coast piece per stage), as a fraction of
/// the static mesh force; above it the 4 + 2 kernel runs.
pub const PIECE_TOL: f64 = 0.01;

/// What the ISO 1328 grade of a design adds to every flank of a gear: the
/// profile form and helix slope deviations at their tolerance limits
/// (docs/model.md section 18).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct GradeDeviations {
    /// ISO 1328-1:1995 grade.
    pub grade: u8,
    /// Profile form tolerance `f_falpha` of gears 1..4, um: a tooth-periodic
    /// one-wave profile waviness of this peak-to-peak on each gear.
    pub profile_form_um: [f64; 4],
    /// Helix slope tolerance `f_Hbeta` of gears 1..4, um: a lead deviation
    /// across the face, the pinion's and the wheel's adding (worst case).
    pub helix_slope_um: [f64; 4],
}

/// Helix slope deviation tolerance `f_Hbeta` of ISO 1328-1:1995, um, for
/// reference diameter `d_mm` and face width `b_mm`, grade `grade`:
/// `(0.07 sqrt(d) + 0.45 sqrt(b) + 3) 2^((Q - 5) / 2)` with `d` and `b` the
/// geometric means of the standard's ranges (b: 4/10/20/40/80/160/250/400/
/// 650/1000 mm), rounded by the 1995 rule.
pub fn helix_slope_f_hbeta_um(grade: QualityGrade, d_mm: f64, b_mm: f64) -> f64 {
    const D: [f64; 13] = [
        5.0, 20.0, 50.0, 125.0, 280.0, 560.0, 1000.0, 1600.0, 2500.0, 4000.0, 6000.0, 8000.0,
        10000.0,
    ];
    const B: [f64; 10] = [
        4.0, 10.0, 20.0, 40.0, 80.0, 160.0, 250.0, 400.0, 650.0, 1000.0,
    ];
    let mean = |bounds: &[f64], v: f64| {
        let v = v.clamp(bounds[0], bounds[bounds.len() - 1]);
        let k = bounds[1..]
            .iter()
            .position(|&hi| v <= hi)
            .unwrap_or(bounds.len() - 2);
        (bounds[k] * bounds[k + 1]).sqrt()
    };
    let (d, b) = (mean(&D, d_mm), mean(&B, b_mm));
    crate::rating::quality::round_iso1328_um(
        (0.07 * d.sqrt() + 0.45 * b.sqrt() + 3.0) * grade.step_factor(),
    )
}

/// The deviations of `p`'s grade, when it gives one.
pub fn grade_deviations(teeth: [u32; 4], p: &PhysicalSpec) -> Result<Option<GradeDeviations>> {
    let Some(q) = p.mesh.quality else {
        return Ok(None);
    };
    let grade = QualityGrade::new(q)?;
    let g = &p.gears;
    let mut form = [0.0; 4];
    let mut slope = [0.0; 4];
    for i in 0..4 {
        let s = i / 2;
        let d = g.transverse_module_mm(s) * teeth[i] as f64;
        let size = ToothSize::new(d, g.module_mm[s]).map_err(|e| match e {
            Error::Invalid {
                value, expected, ..
            } => Error::invalid(
                format!("mesh.quality (gear {} of d = {value} mm)", i + 1),
                q,
                format!("a gear size the ISO 1328-1 formulas cover: {expected}"),
            ),
            other => other,
        })?;
        form[i] = profile_form_f_falpha_um(grade, &size);
        slope[i] = helix_slope_f_hbeta_um(grade, d, g.face_width_mm[s]);
    }
    Ok(Some(GradeDeviations {
        grade: q,
        profile_form_um: form,
        helix_slope_um: slope,
    }))
}

/// `m` with a grade's deviations of one gear added: the profile waviness
/// (when the flank has none of its own) and the helix slope.
fn with_deviations(m: &FlankModification, form_um: f64, slope_um: f64) -> FlankModification {
    let mut out = *m;
    if out.profile_form.is_none() && form_um > 0.0 {
        out.profile_form = Some(ProfileForm {
            amplitude_um: 0.5 * form_um,
            waves: 1.0,
        });
    }
    out.helix_slope_um += slope_um;
    out
}

/// The flanks of gears 1..4 the contact law uses: the design's
/// `[modifications]` with its grade's deviations.
pub fn law_flanks(p: &PhysicalSpec, dev: Option<&GradeDeviations>) -> [GearFlanks; 4] {
    std::array::from_fn(|i| {
        let f = &p.modifications[i];
        match dev {
            None => *f,
            Some(d) => {
                let (a, b) = (d.profile_form_um[i], d.helix_slope_um[i]);
                GearFlanks {
                    drive: with_deviations(&f.drive, a, b),
                    coast: f.coast.as_ref().map(|c| with_deviations(c, a, b)),
                }
            }
        }
    })
}

/// Pinion torque of stage `s` (0 or 1), N m.
pub fn pinion_torque_nm(teeth: [u32; 4], p: &PhysicalSpec, s: usize) -> f64 {
    if s == 0 {
        p.torque_nm
    } else {
        p.torque_nm * teeth[1] as f64 / teeth[0] as f64
    }
}

/// The contact law of stage `s` (0 or 1) of a physical design with the
/// flanks `flanks` (of gears 1..4): errors name the design-file keys
/// (`modifications.gear3.drive.tip_relief.amount_um`).
pub fn stage_law(
    teeth: [u32; 4],
    p: &PhysicalSpec,
    mesh: &Mesh,
    flanks: &[GearFlanks; 4],
    s: usize,
) -> Result<ContactLaw> {
    let g = &p.gears;
    let stage = ContactStage {
        mesh: mesh.clone(),
        face_width_mm: g.face_width_mm[s],
        bore_radius_mm: [
            g.bore_diameter_mm[2 * s] / 2.0,
            g.bore_diameter_mm[2 * s + 1] / 2.0,
        ],
        material: PeMaterial {
            youngs_modulus_mpa: p.material.youngs_modulus_mpa,
            poisson: p.material.poisson,
        },
        flanks: [flanks[2 * s], flanks[2 * s + 1]],
        half_backlash_m: p.mesh.backlash_mm[s] * 0.5e-3,
        slices: match p.mesh.slices {
            Some(n) => SliceCount::Fixed(n),
            None => SliceCount::Auto {
                torque_nm: pinion_torque_nm(teeth, p, s),
            },
        },
    };
    ContactLaw::new(&stage).map_err(|e| match e {
        Error::Invalid {
            field,
            value,
            expected,
        } => Error::Invalid {
            field: match field.as_str() {
                "slices" => "mesh.slices".to_string(),
                f => modification_field(f, s),
            },
            value,
            expected,
        },
        other => other,
    })
}

/// Grid points per mesh cycle of stage `s`'s piece table: at least
/// [`MIN_LAW_GRID`]; for stage 2 a multiple of `z2 / gcd(z2, z3)`, so that
/// a phasing shift by `Phi_2` (and the start-time shift of docs/model.md
/// section 16) moves the grid onto itself and the gcd periodicity holds
/// to the bit.
pub fn law_grid(teeth: [u32; 4], s: usize) -> usize {
    if s == 0 {
        return MIN_LAW_GRID;
    }
    let unit = (teeth[1] / crate::phasing::gcd(teeth[1] as u64, teeth[2] as u64) as u32) as usize;
    MIN_LAW_GRID.div_ceil(unit) * unit
}

/// The drive pieces, coast pieces and largest force error (N) of one phase.
type PhaseRow = (Vec<[f64; 2]>, Vec<[f64; 2]>, f64);

/// One stage's pieces on its grid with `p` drive and `q` coast pieces per
/// phase, in the units of eq. 10 (slopes over `k_m`, intercepts over `k_m
/// b_n`): the drive flank keeps the segment of the static mesh force
/// `w_s_n` (N).
pub fn stage_pieces(
    law: &ContactLaw,
    grid: usize,
    [p, q]: [usize; 2],
    w_s_n: f64,
    k_m: f64,
    b_n: f64,
) -> Result<StagePieces> {
    let mut one = stage_pieces_many(law, grid, &[[p, q]], &[w_s_n], k_m, b_n)?;
    Ok(one.pop().expect("one rung fitted"))
}

/// The piece law of both stages: the 2 + 1 kernel when its force error is
/// within [`PIECE_TOL`] of the static mesh force on both stages, else 4 + 2.
/// `k_m` the stages' mean mesh stiffnesses (N/m, the mapping's), `b_n` the
/// reference half backlash (m), `w_s` the static mesh forces (N).
///
/// The 2 + 1 fit is first tried on every [`PRECHECK_STRIDE`]-th phase of
/// the grid: a phase there beyond the tolerance decides for 4 + 2 without
/// fitting the whole grid twice (the choice is the one the whole grid
/// makes, since those phases are grid phases).
pub fn piece_law(
    teeth: [u32; 4],
    laws: &[ContactLaw; 2],
    k_m: [f64; 2],
    b_n: f64,
    w_s: [f64; 2],
) -> Result<PieceLaw> {
    let mut one = piece_ladder(teeth, laws, k_m, b_n, &[w_s])?;
    Ok(one.pop().expect("one law fitted"))
}

/// [`piece_law`] at several static force pairs `w_s` (N) of one design's
/// laws (the rungs of a torque ladder, [`super::torque`]): each law is
/// the one fitted at its `w_s` alone, bit for bit (the tests compare), but
/// every phase's contacts are sorted once for all of them and the coast
/// pieces, which do not depend on the static force, are fitted once per
/// piece count. The kernel of each is chosen as [`piece_law`] says.
pub fn piece_ladder(
    teeth: [u32; 4],
    laws: &[ContactLaw; 2],
    k_m: [f64; 2],
    b_n: f64,
    w_s: &[[f64; 2]],
) -> Result<Vec<PieceLaw>> {
    let n = w_s.len();
    let within = |s: usize, r: usize, max_error: f64| {
        max_error * k_m[s] * b_n <= PIECE_TOL * w_s[r][s].abs()
    };
    let stage_forces =
        |s: usize, rungs: &[usize]| -> Vec<f64> { rungs.iter().map(|&r| w_s[r][s]).collect() };
    let all: Vec<usize> = (0..n).collect();
    let mut narrow_fails = vec![false; n];
    for s in 0..2 {
        let errors = stage_max_errors(
            &laws[s],
            law_grid(teeth, s),
            &stage_forces(s, &all),
            k_m[s],
            b_n,
        )?;
        for (r, e) in errors.into_iter().enumerate() {
            narrow_fails[r] |= !within(s, r, e);
        }
    }
    let widths: Vec<[usize; 2]> = narrow_fails
        .iter()
        .map(|&f| if f { [4, 2] } else { [2, 1] })
        .collect();
    let fit = |s: usize, widths: &[[usize; 2]], rungs: &[usize]| {
        stage_pieces_many(
            &laws[s],
            law_grid(teeth, s),
            widths,
            &stage_forces(s, rungs),
            k_m[s],
            b_n,
        )
    };
    let (mut s0, mut s1) = (fit(0, &widths, &all)?, fit(1, &widths, &all)?);
    // A 2 + 1 fit the pre-check passed but the whole grid does not: 4 + 2.
    let redo: Vec<usize> = (0..n)
        .filter(|&r| {
            widths[r] == [2, 1] && !(within(0, r, s0[r].max_error) && within(1, r, s1[r].max_error))
        })
        .collect();
    if !redo.is_empty() {
        let wide = vec![[4, 2]; redo.len()];
        for (s, fits) in [&mut s0, &mut s1].into_iter().enumerate() {
            for (&r, f) in redo.iter().zip(fit(s, &wide, &redo)?) {
                fits[r] = f;
            }
        }
    }
    Ok(s0
        .into_iter()
        .zip(s1)
        .map(|(a, b)| PieceLaw {
            stages: [a, b],
            slices: [laws[0].n_slices(), laws[1].n_slices()],
        })
        .collect())
}

/// One flank's requests `(pieces, static force)` of [`many_fits`] and
/// their fits.
#[derive(Default)]
struct FlankFits {
    requests: Vec<(usize, Option<f64>)>,
    out: Vec<Vec<Piece>>,
    err: Vec<f64>,
}

impl FlankFits {
    /// The requests and their buffers (grown to the requests' count).
    fn requests(&mut self) -> FlankRequests<'_> {
        let n = self.requests.len();
        self.out.resize_with(n, Vec::new);
        self.err.resize(n, 0.0);
        FlankRequests {
            requests: &self.requests,
            outs: &mut self.out[..n],
            errors: &mut self.err[..n],
        }
    }
}

/// Buffers of one worker of [`many_fits`].
#[derive(Default)]
struct ManyScratch {
    ws: Workspace,
    drive: FlankFits,
    coast: FlankFits,
}

/// The fits of one phase for every rung `r` (`widths[r] = [p, q]`, the
/// drive flank keeping the segment of `w_s_n[r]`): what [`stage_pieces`]
/// fits there, left in `sc` (drive fit `r` at index `r` of `sc.drive`, the
/// coast fit of rung `r` at the index of its `q` in `sc.coast`, each count
/// once: the coast fits do not depend on the static force).
fn many_fits(
    law: &ContactLaw,
    psi: f64,
    widths: &[[usize; 2]],
    w_s_n: &[f64],
    sc: &mut ManyScratch,
) -> Result<()> {
    sc.drive.requests.clear();
    sc.drive
        .requests
        .extend(widths.iter().zip(w_s_n).map(|(w, &f)| (w[0], Some(f))));
    sc.coast.requests.clear();
    for w in widths {
        if !sc.coast.requests.iter().any(|c| c.0 == w[1]) {
            sc.coast.requests.push((w[1], None));
        }
    }
    law.pieces_flanks_into(psi, sc.drive.requests(), sc.coast.requests(), &mut sc.ws)
}

/// The index in `sc.coast` of coast piece count `q`.
fn coast_index(sc: &ManyScratch, q: usize) -> usize {
    sc.coast
        .requests
        .iter()
        .position(|c| c.0 == q)
        .expect("every rung's coast count was fitted")
}

/// The first `n` of `pieces` (the last repeated to pad a shorter row) in
/// the units of eq. 10: slopes over `k_m`, intercepts over `k_m b_n`.
fn scaled(pieces: &[Piece], n: usize, k_m: f64, b_n: f64) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let pc = pieces[i.min(pieces.len() - 1)];
            [pc.slope_n_per_m / k_m, pc.intercept_n / (k_m * b_n)]
        })
        .collect()
}

/// [`stage_pieces`] of every rung `r` (`widths[r]`, static force
/// `w_s_n[r]`, N) in one pass over the grid.
fn stage_pieces_many(
    law: &ContactLaw,
    grid: usize,
    widths: &[[usize; 2]],
    w_s_n: &[f64],
    k_m: f64,
    b_n: f64,
) -> Result<Vec<StagePieces>> {
    if widths.len() != w_s_n.len() {
        return Err(Error::invalid(
            "static forces",
            w_s_n.len(),
            format!("one per piece count ({})", widths.len()),
        ));
    }
    let rows: Vec<Result<Vec<PhaseRow>>> = (0..grid)
        .into_par_iter()
        .map_init(ManyScratch::default, |sc, k| {
            many_fits(law, k as f64 / grid as f64, widths, w_s_n, sc)?;
            Ok(widths
                .iter()
                .enumerate()
                .map(|(r, &[p, q])| {
                    let c = coast_index(sc, q);
                    (
                        scaled(&sc.drive.out[r], p, k_m, b_n),
                        scaled(&sc.coast.out[c], q, k_m, b_n),
                        worse(sc.drive.err[r], sc.coast.err[c]),
                    )
                })
                .collect())
        })
        .collect();
    let mut out: Vec<PhaseRow> = widths
        .iter()
        .map(|&[p, q]| {
            (
                Vec::with_capacity(grid * p),
                Vec::with_capacity(grid * q),
                0.0,
            )
        })
        .collect();
    for row in rows {
        for (o, (d, c, e)) in out.iter_mut().zip(row?) {
            o.0.extend(d);
            o.1.extend(c);
            o.2 = worse(o.2, e);
        }
    }
    Ok(out
        .into_iter()
        .zip(widths)
        .map(|((drive, coast, err), &[p, q])| StagePieces {
            grid,
            drive_count: p,
            coast_count: q,
            drive,
            coast,
            max_error: err / (k_m * b_n),
        })
        .collect())
}

/// The largest force error of the 2 + 1 [`stage_pieces`] over every
/// [`PRECHECK_STRIDE`]-th phase of its grid (same units and arithmetic as
/// its `max_error`), at every static force of `w_s_n` (N), sorting each
/// phase's contacts once.
fn stage_max_errors(
    law: &ContactLaw,
    grid: usize,
    w_s_n: &[f64],
    k_m: f64,
    b_n: f64,
) -> Result<Vec<f64>> {
    let widths = vec![[2, 1]; w_s_n.len()];
    let errors: Vec<Result<Vec<f64>>> = (0..grid)
        .step_by(PRECHECK_STRIDE)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map_init(ManyScratch::default, |sc, k| {
            many_fits(law, k as f64 / grid as f64, &widths, w_s_n, sc)?;
            let c = coast_index(sc, 1);
            Ok((0..widths.len())
                .map(|r| worse(sc.drive.err[r], sc.coast.err[c]))
                .collect())
        })
        .collect();
    let mut err = vec![0.0; w_s_n.len()];
    for e in errors {
        for (a, b) in err.iter_mut().zip(e?) {
            *a = worse(*a, b);
        }
    }
    Ok(err.into_iter().map(|e| e / (k_m * b_n)).collect())
}

/// Every how many grid phases the 2 + 1 pre-check of [`piece_law`] fits.
pub const PRECHECK_STRIDE: usize = 64;

/// The larger of two fit errors, N; a NaN error counts as infinite (so it
/// cannot pass [`PIECE_TOL`] or serve as an exact table), where `f64::max`
/// would drop it.
fn worse(err: f64, e: f64) -> f64 {
    if err.is_nan() || e.is_nan() {
        f64::INFINITY
    } else if e > err {
        e
    } else {
        err
    }
}

/// Piece laws kept by [`shared_piece_law`] (a 4 + 2 law of both stages is
/// about 3 MB); the least recently used is dropped beyond it.
pub const SHARED_LAWS: usize = 16;

/// What a piece law is a function of: the teeth, each stage's contact-law
/// input with its resolved slice count, and the mapping's scales and
/// static forces (bits).
#[derive(PartialEq)]
struct LawKey {
    teeth: [u32; 4],
    stages: [ContactStage; 2],
    slices: [usize; 2],
    scales: [u64; 5],
}

/// The process's shared piece laws, most recently used last.
static SHARED: std::sync::Mutex<Vec<(LawKey, std::sync::Arc<PieceLaw>)>> =
    std::sync::Mutex::new(Vec::new());

/// [`piece_law`], shared: trains built from the same design (the advisor
/// builds one per refinement, rating and candidate check) and the refits of
/// a torque curve at the same rung fit the same law once. The lock is not
/// held while fitting (the fit runs on rayon): two threads may fit the same
/// law, and their tables are the same.
pub fn shared_piece_law(
    teeth: [u32; 4],
    laws: &[ContactLaw; 2],
    k_m: [f64; 2],
    b_n: f64,
    w_s: [f64; 2],
) -> Result<std::sync::Arc<PieceLaw>> {
    let key = law_key(teeth, laws, k_m, b_n, w_s);
    let lock = || SHARED.lock().unwrap_or_else(|e| e.into_inner());
    {
        let mut kept = lock();
        if let Some(i) = kept.iter().position(|(k, _)| *k == key) {
            let entry = kept.remove(i);
            let law = entry.1.clone();
            kept.push(entry);
            return Ok(law);
        }
    }
    let law = std::sync::Arc::new(piece_law(teeth, laws, k_m, b_n, w_s)?);
    let mut kept = lock();
    if let Some(i) = kept.iter().position(|(k, _)| *k == key) {
        return Ok(kept[i].1.clone());
    }
    if kept.len() >= SHARED_LAWS {
        kept.remove(0);
    }
    kept.push((key, law.clone()));
    Ok(law)
}

/// The cache key of a law.
fn law_key(
    teeth: [u32; 4],
    laws: &[ContactLaw; 2],
    k_m: [f64; 2],
    b_n: f64,
    w_s: [f64; 2],
) -> LawKey {
    LawKey {
        teeth,
        stages: [laws[0].stage().clone(), laws[1].stage().clone()],
        slices: [laws[0].n_slices(), laws[1].n_slices()],
        scales: [
            k_m[0].to_bits(),
            k_m[1].to_bits(),
            b_n.to_bits(),
            w_s[0].to_bits(),
            w_s[1].to_bits(),
        ],
    }
}

/// [`shared_piece_law`] at several static force pairs: the laws kept are
/// taken, the others fitted together by [`piece_ladder`] (the same tables
/// as one by one) and kept.
pub fn shared_piece_ladder(
    teeth: [u32; 4],
    laws: &[ContactLaw; 2],
    k_m: [f64; 2],
    b_n: f64,
    w_s: &[[f64; 2]],
) -> Result<Vec<std::sync::Arc<PieceLaw>>> {
    let lock = || SHARED.lock().unwrap_or_else(|e| e.into_inner());
    let keys: Vec<LawKey> = w_s
        .iter()
        .map(|&w| law_key(teeth, laws, k_m, b_n, w))
        .collect();
    // Kept laws are taken and become the most recently used.
    let mut found: Vec<Option<std::sync::Arc<PieceLaw>>> = {
        let mut kept = lock();
        keys.iter()
            .map(|key| {
                let i = kept.iter().position(|(k, _)| k == key)?;
                let entry = kept.remove(i);
                let law = entry.1.clone();
                kept.push(entry);
                Some(law)
            })
            .collect()
    };
    let missing: Vec<usize> = (0..w_s.len()).filter(|&i| found[i].is_none()).collect();
    if !missing.is_empty() {
        let forces: Vec<[f64; 2]> = missing.iter().map(|&i| w_s[i]).collect();
        let fitted = piece_ladder(teeth, laws, k_m, b_n, &forces)?;
        let mut kept = lock();
        for (&i, law) in missing.iter().zip(fitted) {
            let law = std::sync::Arc::new(law);
            if let Some(j) = kept.iter().position(|(k, _)| *k == keys[i]) {
                found[i] = Some(kept[j].1.clone());
                continue;
            }
            if kept.len() >= SHARED_LAWS {
                kept.remove(0);
            }
            kept.push((law_key(teeth, laws, k_m, b_n, w_s[i]), law.clone()));
            found[i] = Some(law);
        }
    }
    Ok(found
        .into_iter()
        .map(|l| l.expect("every law found or fitted"))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::worse;

    #[test]
    fn a_nan_fit_error_is_never_within_tolerance() {
        assert_eq!(worse(0.0, 2.0), 2.0);
        assert_eq!(worse(3.0, 2.0), 3.0);
        assert_eq!(worse(1.0, f64::NAN), f64::INFINITY);
        assert_eq!(worse(f64::NAN, 1.0), f64::INFINITY);
        // Later finite errors do not hide it.
        assert_eq!(worse(worse(0.0, f64::NAN), 5.0), f64::INFINITY);
    }
}
