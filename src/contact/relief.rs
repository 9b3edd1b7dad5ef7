//! The linear tip relief that minimises the loaded transmission error
//! (docs/model.md section 19).
//!
//! The same linear tip relief, amount `C_a` (um) starting a roll length `L`
//! (mm) below the tip, is put on the loaded flank of pinion and wheel
//! (replacing their own tip relief there; every other modification stays),
//! and `max over the torques of the loaded TE peak-to-peak` is minimised
//! over `C_a in [0, C_max]`, `L in [l_lo, l_hi] g_alpha`: a coarse grid,
//! then a compass search (steps halved when no neighbour improves) from the
//! best grid points. For comparison, the classical relief: the single-pair
//! deflection at the largest torque, `C_a = W_s / k_pair(pitch point)`
//! (`k_pair` over the whole face width), from the highest point of single
//! contact of each gear, `L = (eps_alpha - 1) p_bt`.

use super::law::FormCache;
use super::law::{ContactLaw, Flank};
use super::modification::{MAX_AMOUNT_UM, Relief, ReliefShape, ReliefStart};
use super::quasi_static::{DEFAULT_PSI_SAMPLES, te_summaries_with};
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;

/// Settings of the tip relief search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReliefSearch {
    /// Grid levels of the amount, in `[3, 200]`.
    pub amount_steps: usize,
    /// Grid levels of the start, in `[3, 200]`.
    pub length_steps: usize,
    /// Largest amount searched, um, in `(0, 500]`; `None`: three times the
    /// classical amount (at most 500).
    pub max_amount_um: Option<f64>,
    /// Range of the start roll length, as fractions of `g_alpha`, within
    /// `(0, 1]`.
    pub length_range: (f64, f64),
    /// Grid points refined by the compass search, in `[1, 20]`.
    pub refine_from: usize,
    /// Psi samples per mesh cycle of each evaluation, in `[4, 2^20]`.
    pub psi_samples: usize,
}

impl Default for ReliefSearch {
    fn default() -> Self {
        ReliefSearch {
            amount_steps: 13,
            length_steps: 12,
            max_amount_um: None,
            length_range: (0.05, 0.95),
            refine_from: 2,
            psi_samples: DEFAULT_PSI_SAMPLES,
        }
    }
}

/// A linear tip relief on both gears and the loaded TE it gives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TipRelief {
    /// Amount `C_a` at the tip, um.
    pub amount_um: f64,
    /// Start, roll length from the tip (the same on both gears), mm.
    pub start_roll_length_mm: f64,
    /// Start diameters of `[pinion, wheel]`, mm.
    pub start_diameter_mm: [f64; 2],
    /// Largest loaded TE peak-to-peak over the torques, um.
    pub te_pp_um: f64,
}

/// The result of [`optimal_tip_relief`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipReliefOptimum {
    /// The flank relieved (the sign of the torques).
    pub flank: Flank,
    /// Pinion torques of the objective, N m.
    pub torques_nm: Vec<f64>,
    /// The optimum.
    pub optimum: TipRelief,
    /// The classical relief (module docs).
    pub classical: TipRelief,
    /// Largest loaded TE peak-to-peak without tip relief on that flank, um.
    pub unrelieved_te_pp_um: f64,
    /// Largest loaded TE peak-to-peak with the law's own modifications, um.
    pub design_te_pp_um: f64,
    /// Objective evaluations made.
    pub evaluations: usize,
}

/// Classical tip relief amount at pinion torque `torque_nm` (N m): the
/// single-pair deflection `|W_s| / k_pair(pitch point)`, um.
pub fn classical_tip_relief_um(law: &ContactLaw, torque_nm: f64) -> Result<f64> {
    let w = law.static_mesh_force_n(torque_nm)?.abs();
    Ok(w / law.single_pair_stiffness_n_per_m(law.pitch_point_roll()) * 1e6)
}

/// The linear tip relief minimising the largest loaded TE peak-to-peak of
/// `law` over the pinion torques `torques_nm` (N m, non-empty, one sign, not
/// all 0; one torque: the design torque). Module docs for the search.
pub fn optimal_tip_relief(
    law: &ContactLaw,
    torques_nm: &[f64],
    search: &ReliefSearch,
) -> Result<TipReliefOptimum> {
    check(search)?;
    let mut t_max: f64 = 0.0;
    for (i, &t) in torques_nm.iter().enumerate() {
        if !t.is_finite() {
            return Err(Error::invalid(
                format!("torques_nm[{i}]"),
                t,
                "a finite torque (N m)",
            ));
        }
        t_max = t_max.max(t.abs());
    }
    if t_max == 0.0 {
        return Err(Error::invalid(
            "torques_nm",
            format!("{torques_nm:?}"),
            "at least one non-zero torque",
        ));
    }
    let flank = if torques_nm.iter().any(|&t| t < 0.0) {
        Flank::Coast
    } else {
        Flank::Drive
    };
    if flank == Flank::Coast && torques_nm.iter().any(|&t| t > 0.0) {
        return Err(Error::invalid(
            "torques_nm",
            format!("{torques_nm:?}"),
            "torques of one sign (one flank)",
        ));
    }
    let t_signed = flank.sign() * t_max;
    let g = law.stage().mesh.length_of_action_mm;
    let classical_um = classical_tip_relief_um(law, t_signed)?;
    let a_max = search
        .max_amount_um
        .unwrap_or((3.0 * classical_um).min(MAX_AMOUNT_UM));
    let (l_lo, l_hi) = (search.length_range.0 * g, search.length_range.1 * g);
    let objective = Objective {
        law,
        flank,
        torques_nm,
        psi_samples: search.psi_samples,
        forms: law.form_cache(flank, search.psi_samples, FORM_CACHE_BYTES)?,
    };

    // Coarse grid, in parallel, in input order.
    let (na, nl) = (search.amount_steps, search.length_steps);
    let at = |k: usize| {
        let (i, j) = (k / nl, k % nl);
        (
            a_max * i as f64 / (na - 1) as f64,
            l_lo + (l_hi - l_lo) * j as f64 / (nl - 1) as f64,
        )
    };
    let grid: Vec<f64> = crate::par::try_map_in_order((0..na * nl).into_par_iter(), |k| {
        let (a, l) = at(k);
        objective.eval(a, l)
    })?;
    let mut evaluations = grid.len();
    let mut order: Vec<usize> = (0..grid.len()).collect();
    order.sort_by(|&x, &y| grid[x].total_cmp(&grid[y]).then(x.cmp(&y)));

    let steps0 = (a_max / (na - 1) as f64, (l_hi - l_lo) / (nl - 1) as f64);
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for &k in order.iter().take(search.refine_from) {
        let (a, l) = at(k);
        let (f, a, l, n) =
            objective.compass((grid[k], a, l), steps0, (0.0, a_max), (l_lo, l_hi))?;
        evaluations += n;
        if f < best.0 {
            best = (f, a, l);
        }
    }
    let relief = |f: f64, a: f64, l: f64| TipRelief {
        amount_um: a,
        start_roll_length_mm: l,
        start_diameter_mm: [0, 1]
            .map(|gear| law.diameter_at_roll_length_mm(gear, law.tip_roll_length_mm(gear) - l)),
        te_pp_um: f,
    };
    let l_classical = ((law.eps_alpha() - 1.0) * law.stage().mesh.base_pitch_mm).clamp(1e-6 * g, g);
    let classical_pp = objective.eval(classical_um, l_classical)?;
    let unrelieved = objective.eval(0.0, l_hi)?;
    let design = objective.worst(law)?;
    Ok(TipReliefOptimum {
        flank,
        torques_nm: torques_nm.to_vec(),
        optimum: relief(best.0, best.1, best.2),
        classical: relief(classical_pp, classical_um, l_classical),
        unrelieved_te_pp_um: unrelieved,
        design_te_pp_um: design,
        evaluations: evaluations + 2,
    })
}

fn check(s: &ReliefSearch) -> Result<()> {
    for (field, v) in [
        ("amount_steps", s.amount_steps),
        ("length_steps", s.length_steps),
    ] {
        if !(3..=200).contains(&v) {
            return Err(Error::invalid(field, v, "an integer in [3, 200]"));
        }
    }
    if !(1..=20).contains(&s.refine_from) {
        return Err(Error::invalid(
            "refine_from",
            s.refine_from,
            "an integer in [1, 20]",
        ));
    }
    if let Some(a) = s.max_amount_um
        && !(a.is_finite() && a > 0.0 && a <= MAX_AMOUNT_UM)
    {
        return Err(Error::invalid(
            "max_amount_um",
            a,
            format!("a number in (0, {MAX_AMOUNT_UM}] um"),
        ));
    }
    let (lo, hi) = s.length_range;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi && hi <= 1.0) {
        return Err(Error::invalid(
            "length_range",
            format!("({lo}, {hi})"),
            "fractions 0 < lo < hi <= 1 of the path of contact",
        ));
    }
    if !(4..=super::quasi_static::MAX_PSI_SAMPLES).contains(&s.psi_samples) {
        return Err(Error::invalid(
            "psi_samples",
            s.psi_samples,
            "an integer in [4, 2^20]",
        ));
    }
    Ok(())
}

/// Largest memory of the search's cached contacts, bytes: about 3 MB at
/// the default 360 samples of a 64-slice helical stage; a finer sampling
/// beyond it computes every candidate's contacts afresh.
const FORM_CACHE_BYTES: usize = 64 << 20;

/// The objective: the largest loaded TE peak-to-peak over the torques with
/// a linear tip relief on both gears' loaded flank.
struct Objective<'a> {
    law: &'a ContactLaw,
    flank: Flank,
    torques_nm: &'a [f64],
    psi_samples: usize,
    /// The law's contacts at the samples with their profile waviness, for
    /// every candidate (a relief changes neither); `None` beyond
    /// [`FORM_CACHE_BYTES`].
    forms: Option<FormCache>,
}

impl Objective<'_> {
    /// TE peak-to-peak (um) with relief `amount_um` from `length_mm` below
    /// the tip; infinite when the relief conflicts with a root relief.
    fn eval(&self, amount_um: f64, length_mm: f64) -> Result<f64> {
        let relief = Relief {
            amount_um,
            start: ReliefStart::RollLengthMm(length_mm),
            shape: ReliefShape::Linear,
        };
        let mut flanks = self.law.stage().flanks;
        for f in &mut flanks {
            match self.flank {
                Flank::Drive => f.drive.tip_relief = Some(relief),
                Flank::Coast => {
                    let mut c = *f.coast_or_drive();
                    c.tip_relief = Some(relief);
                    f.coast = Some(c);
                }
            }
        }
        match self.law.with_flanks(flanks) {
            Ok(law) => self.worst(&law),
            Err(_) => Ok(f64::INFINITY),
        }
    }

    /// The largest loaded TE peak-to-peak of `law` over the torques, um.
    fn worst(&self, law: &ContactLaw) -> Result<f64> {
        let points = te_summaries_with(
            law,
            self.flank,
            self.torques_nm,
            self.psi_samples,
            self.forms.as_ref(),
        )?;
        Ok(points.iter().map(|p| p.te_pp_um).fold(0.0, f64::max))
    }

    /// Compass search from `(f, a, l)` with initial steps `steps`, inside
    /// the bounds; stops when both steps fall below 1e-3 of the initial.
    /// Returns `(f, a, l, evaluations)`.
    fn compass(
        &self,
        start: (f64, f64, f64),
        steps: (f64, f64),
        a_bounds: (f64, f64),
        l_bounds: (f64, f64),
    ) -> Result<(f64, f64, f64, usize)> {
        let (mut f, mut a, mut l) = start;
        let (mut da, mut dl) = steps;
        let mut n = 0;
        for _ in 0..200 {
            if da < 1e-3 * steps.0 && dl < 1e-3 * steps.1 {
                break;
            }
            let mut moved = false;
            for (sa, sl) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                let a2 = (a + sa * da).clamp(a_bounds.0, a_bounds.1);
                let l2 = (l + sl * dl).clamp(l_bounds.0, l_bounds.1);
                if a2 == a && l2 == l {
                    continue;
                }
                let f2 = self.eval(a2, l2)?;
                n += 1;
                if f2 < f {
                    (f, a, l, moved) = (f2, a2, l2, true);
                }
            }
            if !moved {
                da *= 0.5;
                dl *= 0.5;
            }
        }
        Ok((f, a, l, n))
    }
}
