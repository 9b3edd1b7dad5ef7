//! The input torque along a speed sweep (docs/model.md section 21): a
//! design with a torque curve (`[operating] torque_curve_nm`, or
//! `peak_torque_nm` + `base_speed_rpm`) runs each speed at its own torque.
//!
//! A train is built once, at the design torque (the curve's largest over the
//! band). At a speed `Omega1` the torque is `T(n)` with `n` the input speed
//! of `Omega1`, and what scales with it is replaced once per speed point
//! ([`GearTrain::at_omega1`]): the loads `F1`, `F2` of eq. 10 (the same
//! expressions as [`super::physical::map_physical`]), the physical scales'
//! input and output torque (so the static mesh forces are `T / rb1` and
//! `W1 rb2 / rb3` there) and, on the contact law, the piece tables.
//!
//! **Piece tables.** Every kept piece is an exact segment of the contact
//! law; only which segments are kept depends on the static mesh force
//! (the segment of the static approach is kept, docs/model.md section 18).
//! The design torque's table serves a torque when its largest force error
//! (over every phase and every approach from first to full contact, so a
//! bound of its error at that torque's static approach too) is within
//! [`PIECE_TOL`] of that torque's static mesh force on both stages. A table
//! whose largest error is 0 (every phase has at most the kernel's pieces:
//! unmodified or profile-modified spur stages) is the whole law and serves
//! every torque. Otherwise the table is refitted at that torque (the
//! design's laws and slice counts, the static segment of that torque, the
//! kernel [`PIECE_TOL`] chooses there: the table a constant-torque design
//! of that torque has) at the largest rung `T_d / REFIT_RATIO^k` of a
//! ladder that is at or below the torque: a table is never used above the
//! torque it was fitted at, so its absolute force error, within its fit's
//! tolerance of the rung's static force, is within that fraction of the
//! larger static force it serves (the static segment is exact at the rung,
//! not at every torque). The refits are cached by rung (at most
//! [`REFIT_CACHE`] kept). A refit costs what the train's table cost
//! (0.6-1.4 s for the 64-slice helical test fixture on the shared
//! 2-core machine), once per distinct torque.
//!
//! The constant-torque path is untouched: a train without a curve returns
//! itself ([`std::borrow::Cow::Borrowed`]) and no work is added per step.

use super::GearTrain;
use super::contact::{PIECE_TOL, shared_piece_ladder, shared_piece_law};
use super::pieces::PieceLaw;
use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::input::TorqueCurve;
use std::borrow::Cow;
use std::sync::{Arc, Mutex};

/// Piece tables of refitted torques kept per train (a 4 + 2 table of both
/// stages is about 3 MB); the oldest is dropped beyond it.
pub const REFIT_CACHE: usize = 24;

/// Ratio of neighbouring torques of the refit ladder (module docs): the
/// helical test fixture's curve from 340 to 116 N m needs 5 rungs.
pub const REFIT_RATIO: f64 = 1.25;

/// A train's torque curve and what a change of torque needs.
pub struct TorqueLoad {
    /// The input torque against the input speed.
    pub curve: TorqueCurve,
    /// The torque the train was built at (its loads, scales and tables), N m.
    pub design_torque_nm: f64,
    /// The contact law's refit data; `None` for the smooth law or a table
    /// that is exact at every torque.
    refit: Option<Refit>,
}

/// The contact laws of both stages and the mapping's scales, to refit the
/// piece tables at another torque.
struct Refit {
    /// The design torque's table.
    design: Arc<PieceLaw>,
    teeth: [u32; 4],
    laws: [ContactLaw; 2],
    k_m: [f64; 2],
    b_n: f64,
    /// Static mesh forces at the design torque, N: a rung's forces are
    /// these times `rung / T_d`, the same bits from whichever torque the
    /// rung is reached (so trains of one design share the rung's law).
    w_design: [f64; 2],
    /// Refitted tables by torque bits, oldest first.
    cache: Mutex<Vec<(u64, Arc<PieceLaw>)>>,
}

impl std::fmt::Debug for TorqueLoad {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TorqueLoad")
            .field("curve", &self.curve)
            .field("design_torque_nm", &self.design_torque_nm)
            .field("refits", &self.refit.is_some())
            .finish()
    }
}

impl PartialEq for TorqueLoad {
    /// Equal curves at equal design torques (the refit data follow from the
    /// train, which is compared on its own).
    fn eq(&self, o: &Self) -> bool {
        self.curve == o.curve && self.design_torque_nm.to_bits() == o.design_torque_nm.to_bits()
    }
}

impl TorqueLoad {
    /// The curve `curve` of a train built at `design_torque_nm`, with its
    /// piece table and the contact laws, mean mesh stiffnesses (N/m),
    /// reference half backlash (m), teeth and static mesh forces at the
    /// design torque (N) behind it (`None`: the smooth law).
    #[allow(clippy::type_complexity)]
    pub fn new(
        curve: TorqueCurve,
        design_torque_nm: f64,
        table: Option<(
            Arc<PieceLaw>,
            [ContactLaw; 2],
            [f64; 2],
            f64,
            [u32; 4],
            [f64; 2],
        )>,
    ) -> TorqueLoad {
        let refit = table.and_then(|(law, laws, k_m, b_n, teeth, w_design)| {
            let exact = law.stages.iter().all(|s| s.max_error == 0.0);
            (!exact).then(|| Refit {
                design: law,
                teeth,
                laws,
                k_m,
                b_n,
                w_design,
                cache: Mutex::new(Vec::new()),
            })
        });
        TorqueLoad {
            curve,
            design_torque_nm,
            refit,
        }
    }

    /// Whether a torque may get its own piece table: the design table of
    /// the contact law is not exact (module docs).
    pub fn refits(&self) -> bool {
        self.refit.is_some()
    }

    /// Piece tables refitted so far and kept.
    pub fn cached_refits(&self) -> usize {
        self.refit
            .as_ref()
            .map_or(0, |r| r.cache.lock().map_or(0, |c| c.len()))
    }

    /// Fits the tables of every rung that a torque from `t_min_nm` to
    /// `t_max_nm` (N m) would be refitted at (`TorqueLoad::law_at`) and
    /// that is not kept yet, together ([`shared_piece_ladder`]: each
    /// phase's contacts sorted once for every rung, the same tables as one
    /// by one), and keeps them. A train calls it once for its band, so the
    /// speeds of a sweep find their tables instead of fitting them as they
    /// come (two threads at once fitting the same one). Nothing to do
    /// without refits or where the design's table covers the range; at
    /// most [`REFIT_CACHE`] rungs.
    ///
    /// # Errors
    /// A fit that fails (it cannot for a train that was built).
    pub fn prefit(&self, t_min_nm: f64, t_max_nm: f64) -> Result<()> {
        let Some(r) = &self.refit else {
            return Ok(());
        };
        let td = self.design_torque_nm;
        if !(t_min_nm.is_finite() && t_min_nm > 0.0 && t_max_nm >= t_min_nm) {
            return Ok(());
        }
        let covers = |t: f64| {
            (0..2).all(|s| {
                r.design.stages[s].max_error * r.k_m[s] * r.b_n
                    <= PIECE_TOL * (r.w_design[s] * (t / td)).abs()
            })
        };
        let (k_lo, k_hi) = (
            rung_index(td, t_max_nm.min(td)).max(1.0),
            rung_index(td, t_min_nm),
        );
        let mut rungs = Vec::new();
        let mut k = k_lo;
        while k <= k_hi {
            let rung = td / REFIT_RATIO.powf(k);
            // The lowest torque of the range this rung serves.
            if !covers(rung.max(t_min_nm)) {
                rungs.push(rung);
            }
            k += 1.0;
        }
        let poisoned = || Error::invalid("torque curve", "a refit cache", "not poisoned");
        {
            let cache = r.cache.lock().map_err(|_| poisoned())?;
            rungs.retain(|t| !cache.iter().any(|(k, _)| *k == t.to_bits()));
            // At most the rungs the train has room for (the highest
            // torques; lower ones are fitted as they come), so no table is
            // dropped before it is used.
            rungs.truncate(REFIT_CACHE.saturating_sub(cache.len()));
        }
        if rungs.is_empty() {
            return Ok(());
        }
        let forces: Vec<[f64; 2]> = rungs
            .iter()
            .map(|&t| r.w_design.map(|w| w * (t / td)))
            .collect();
        let laws = shared_piece_ladder(r.teeth, &r.laws, r.k_m, r.b_n, &forces)?;
        let mut cache = r.cache.lock().map_err(|_| poisoned())?;
        for (t, law) in rungs.iter().zip(laws) {
            if cache.iter().any(|(k, _)| *k == t.to_bits()) {
                continue;
            }
            if cache.len() >= REFIT_CACHE {
                cache.remove(0);
            }
            cache.push((t.to_bits(), law));
        }
        Ok(())
    }

    /// The piece table at static mesh forces `w_s` (N) of torque
    /// `torque_nm`: from the cache or refitted. The lock is not held while
    /// fitting (the fit runs on rayon, whose workers may come back here):
    /// two threads may fit the same torque, and their tables are the same.
    fn law_at(&self, torque_nm: f64, w_s: [f64; 2]) -> Result<Option<Arc<PieceLaw>>> {
        let Some(r) = &self.refit else {
            return Ok(None);
        };
        let covers = (0..2)
            .all(|s| r.design.stages[s].max_error * r.k_m[s] * r.b_n <= PIECE_TOL * w_s[s].abs());
        if covers {
            return Ok(Some(r.design.clone()));
        }
        // Refit on a ladder of torques (module docs): the largest rung
        // `T_d / REFIT_RATIO^k <= T`, so a table is never used above the
        // torque it was fitted at and its absolute error, within its own
        // fit's tolerance of the rung's static force, is within that
        // fraction of this torque's larger force.
        let td = self.design_torque_nm;
        let rung = (td / REFIT_RATIO.powf(rung_index(td, torque_nm))).min(torque_nm);
        let w_s = if rung == torque_nm {
            w_s
        } else {
            r.w_design.map(|w| w * (rung / td))
        };
        let torque_nm = rung;
        let key = torque_nm.to_bits();
        let poisoned = || Error::invalid("torque curve", "a refit cache", "not poisoned");
        if let Some((_, law)) = r
            .cache
            .lock()
            .map_err(|_| poisoned())?
            .iter()
            .find(|(k, _)| *k == key)
        {
            return Ok(Some(law.clone()));
        }
        let law = shared_piece_law(r.teeth, &r.laws, r.k_m, r.b_n, w_s)?;
        let mut cache = r.cache.lock().map_err(|_| poisoned())?;
        if let Some((_, kept)) = cache.iter().find(|(k, _)| *k == key) {
            return Ok(Some(kept.clone()));
        }
        if cache.len() >= REFIT_CACHE {
            cache.remove(0);
        }
        cache.push((key, law.clone()));
        Ok(Some(law))
    }
}

/// Index `k` of the rung `T_d / REFIT_RATIO^k` that torque `t_nm` is
/// refitted at (module docs): the largest rung at or below it.
fn rung_index(td_nm: f64, t_nm: f64) -> f64 {
    ((td_nm / t_nm).ln() / REFIT_RATIO.ln() - 1e-9)
        .ceil()
        .max(0.0)
}

impl GearTrain {
    /// The input torque at stage-1 mesh frequency `omega1`, N m: the
    /// curve's `T(n)` at the input speed `n` of `omega1`, the constant
    /// torque of a physical design without a curve, `None` for a
    /// dimensionless train.
    pub fn input_torque_nm_at(&self, omega1: f64) -> Option<f64> {
        let p = self.physical.as_ref()?;
        Some(match &self.torque {
            Some(load) => load.curve.torque_at_rpm(p.rpm_from_omega1(omega1)),
            None => p.inputs.input_torque_nm,
        })
    }

    /// The train as it runs at `omega1` (module docs): itself without a
    /// torque curve or where the curve's torque is the train's own;
    /// otherwise a copy with the loads `F1`, `F2`, the physical scales'
    /// torques and (on an inexact contact law) the piece tables of the
    /// torque `T(n)` there. Per-speed work, once per speed point; the copy
    /// keeps the curve, so calling it again at `omega1` returns the copy
    /// itself.
    ///
    /// # Errors
    /// A refit that fails (it cannot for a train that was built).
    pub fn at_omega1(&self, omega1: f64) -> Result<Cow<'_, GearTrain>> {
        let (Some(load), Some(p)) = (&self.torque, &self.physical) else {
            return Ok(Cow::Borrowed(self));
        };
        let t = load.curve.torque_at_rpm(p.rpm_from_omega1(omega1));
        if t.to_bits() == p.inputs.input_torque_nm.to_bits() {
            return Ok(Cow::Borrowed(self));
        }
        let mut out = self.clone();
        let scales = out.physical.as_mut().expect("a physical train");
        let [f1, f2, t2] = scales.loads_at(t);
        scales.inputs.input_torque_nm = t;
        scales.output_torque_nm = t2;
        out.params.f1 = f1;
        out.params.f2 = f2;
        if self.law.is_some()
            && let Some(law) = load.law_at(t, scales.static_mesh_forces_n())?
        {
            out.law = Some(law);
        }
        Ok(Cow::Owned(out))
    }
}
