//! Quasi-static results of the slice contact law (docs/model.md section
//! 19): the loaded static transmission error over a mesh cycle, the no-load
//! TE, the loaded mesh stiffness, the load sharing between tooth pairs and
//! along the face, and the Harris map.
//!
//! At pinion torque `T` (N m) the static transverse mesh force is
//! `W_s = T / r_b1` (transverse base radius); `T >= 0` loads the drive
//! flank, `T < 0` the coast flank. The static displacement `u_s(psi)`
//! solves `W(u_s, psi) = W_s`, unique because `W` is increasing once in
//! contact; the loaded TE is reported as `u_s - b` (drive) or `u_s + b`
//! (coast, negative), so 0 is rigid contact of unmodified flanks. Results
//! are sampled at `psi_i = i / psi_samples`.

use super::law::{Contact, ContactLaw, Flank, FormCache, Segment, Workspace, static_point};
use crate::error::{Error, Result};
use serde::Serialize;

/// Default psi samples per mesh cycle of the quasi-static results.
pub const DEFAULT_PSI_SAMPLES: usize = 360;

/// Most psi samples per mesh cycle accepted.
pub const MAX_PSI_SAMPLES: usize = 1 << 20;

/// Settings of the quasi-static results.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuasiStaticSettings {
    /// Samples per mesh cycle, `psi_i = i / psi_samples`, in `[4, 2^20]`.
    pub psi_samples: usize,
}

impl Default for QuasiStaticSettings {
    fn default() -> Self {
        QuasiStaticSettings {
            psi_samples: DEFAULT_PSI_SAMPLES,
        }
    }
}

impl QuasiStaticSettings {
    fn check(&self) -> Result<usize> {
        let n = self.psi_samples;
        if !(4..=MAX_PSI_SAMPLES).contains(&n) {
            return Err(Error::invalid(
                "psi_samples",
                n,
                format!("an integer in [4, {MAX_PSI_SAMPLES}]"),
            ));
        }
        Ok(n)
    }
}

/// The load carried by one tooth pair as it passes through the mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadShare {
    /// Roll position of the pair in the mid-face plane, base pitches from
    /// the start of active profile, ascending (a helical pair is in contact
    /// from `-eps_beta / 2` to `eps_alpha + eps_beta / 2`).
    pub mid_face_roll: Vec<f64>,
    /// Share of the static mesh force the pair carries there, in `[0, 1]`
    /// (all 0 at zero torque).
    pub share: Vec<f64>,
}

/// Load per unit face width along the face.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceLoad {
    /// Slice positions `y_j`, mm.
    pub y_mm: Vec<f64>,
    /// Line load of each slice averaged over the mesh cycle, N/mm.
    pub mean_n_per_mm: Vec<f64>,
    /// Largest line load of each slice over the cycle, N/mm.
    pub max_n_per_mm: Vec<f64>,
    /// Face load factor `K_Hbeta` = largest cycle-mean line load / mean
    /// line load `W_s / b` (1 at zero torque).
    pub k_h_beta: f64,
    /// Largest instantaneous line load over the face and the cycle / `W_s /
    /// b` (includes the phase fluctuation of helical contact lines).
    pub k_h_beta_peak: f64,
}

/// Quasi-static results of one stage at one torque.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuasiStatic {
    /// Pinion torque, N m.
    pub torque_nm: f64,
    /// The flank loaded.
    pub flank: Flank,
    /// Static transverse mesh force `W_s = T / r_b1`, N (signed).
    pub mesh_force_n: f64,
    /// Number of slices of the law.
    pub slices: usize,
    /// Mesh phases `psi_i`, cycles.
    pub psi: Vec<f64>,
    /// Loaded static TE `u_s - b` (drive) / `u_s + b` (coast), um.
    pub te_um: Vec<f64>,
    /// Peak-to-peak of `te_um`, um.
    pub te_pp_um: f64,
    /// Mean of `te_um`, um.
    pub te_mean_um: f64,
    /// No-load TE: the smallest separation in the zone (signed like
    /// `te_um`), um.
    pub no_load_te_um: Vec<f64>,
    /// Loaded mesh stiffness `dW/du` at `u_s`, N/m.
    pub stiffness_n_per_m: Vec<f64>,
    /// Mean of `stiffness_n_per_m`, N/m.
    pub stiffness_mean_n_per_m: f64,
    /// Load sharing between tooth pairs.
    pub load_share: LoadShare,
    /// Load distribution along the face.
    pub face: FaceLoad,
}

/// One point of the Harris map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HarrisPoint {
    /// Pinion torque, N m.
    pub torque_nm: f64,
    /// Static transverse mesh force, N (signed).
    pub mesh_force_n: f64,
    /// Loaded static TE peak-to-peak, um.
    pub te_pp_um: f64,
    /// Mean loaded static TE, um (signed as [`QuasiStatic::te_um`]).
    pub te_mean_um: f64,
    /// Mean loaded mesh stiffness, N/m.
    pub stiffness_mean_n_per_m: f64,
}

/// Quasi-static results of `law` at pinion torque `torque_nm` (N m).
pub fn quasi_static(
    law: &ContactLaw,
    torque_nm: f64,
    settings: &QuasiStaticSettings,
) -> Result<QuasiStatic> {
    let n = settings.check()?;
    let signed_w = law.static_mesh_force_n(torque_nm)?;
    let flank = law.flank_of_torque(torque_nm);
    let (sign, w, b) = (flank.sign(), signed_w.abs(), law.half_backlash_m());
    let ns = law.n_slices();
    let dy = law.slice_width_mm();
    let mut ws = Workspace::default();
    let mut out = QuasiStatic {
        torque_nm,
        flank,
        mesh_force_n: signed_w,
        slices: ns,
        psi: Vec::with_capacity(n),
        te_um: Vec::with_capacity(n),
        te_pp_um: 0.0,
        te_mean_um: 0.0,
        no_load_te_um: Vec::with_capacity(n),
        stiffness_n_per_m: Vec::with_capacity(n),
        stiffness_mean_n_per_m: 0.0,
        load_share: LoadShare {
            mid_face_roll: Vec::new(),
            share: Vec::new(),
        },
        face: FaceLoad {
            y_mm: law.slice_positions_mm().to_vec(),
            mean_n_per_mm: vec![0.0; ns],
            max_n_per_mm: vec![0.0; ns],
            k_h_beta: 1.0,
            k_h_beta_peak: 1.0,
        },
    };
    let mut slice_force = vec![0.0; ns];
    let mut pair_force: Vec<f64> = Vec::new();
    let mut share: Vec<(f64, f64)> = Vec::new();
    for i in 0..n {
        let psi = i as f64 / n as f64;
        law.segments_into(psi, flank, &mut ws)?;
        let (m, v) = static_point(&ws.segments, w);
        out.psi.push(psi);
        out.te_um.push(sign * (v - b) * 1e6);
        out.no_load_te_um
            .push(sign * (ws.segments[0].start - b) * 1e6);
        out.stiffness_n_per_m.push(ws.segments[m].slope);
        let (pmin, pmax) = ws
            .contacts
            .iter()
            .fold((i64::MAX, i64::MIN), |(lo, hi), c| {
                (lo.min(c.pair), hi.max(c.pair))
            });
        pair_force.clear();
        pair_force.resize((pmax - pmin + 1) as usize, 0.0);
        slice_force.fill(0.0);
        for c in &ws.contacts {
            let f = c.stiffness_n_per_m * (v - b - c.separation_m).max(0.0);
            pair_force[(c.pair - pmin) as usize] += f;
            slice_force[c.slice] += f;
        }
        for (k, f) in pair_force.iter().enumerate() {
            let s = if w > 0.0 { f / w } else { 0.0 };
            share.push((psi + (pmin + k as i64) as f64, s));
        }
        for (j, f) in slice_force.iter().enumerate() {
            let line = f / dy;
            out.face.mean_n_per_mm[j] += line / n as f64;
            out.face.max_n_per_mm[j] = out.face.max_n_per_mm[j].max(line);
        }
    }
    share.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    out.load_share.mid_face_roll = share.iter().map(|s| s.0).collect();
    out.load_share.share = share.iter().map(|s| s.1).collect();
    let (lo, hi, mean) = stats(&out.te_um);
    out.te_pp_um = hi - lo;
    out.te_mean_um = mean;
    out.stiffness_mean_n_per_m = stats(&out.stiffness_n_per_m).2;
    let mean_line = stats(&out.face.mean_n_per_mm).2;
    if mean_line > 0.0 {
        out.face.k_h_beta = stats(&out.face.mean_n_per_mm).1 / mean_line;
        out.face.k_h_beta_peak = stats(&out.face.max_n_per_mm).1 / mean_line;
    }
    Ok(out)
}

/// The Harris map: loaded TE peak-to-peak, mean TE and mean loaded
/// stiffness of `law` at each pinion torque of `torques_nm` (N m, either
/// sign; in input order). The contact segments of each flank are built
/// once per psi sample and shared by all torques.
pub fn harris_map(
    law: &ContactLaw,
    torques_nm: &[f64],
    settings: &QuasiStaticSettings,
) -> Result<Vec<HarrisPoint>> {
    let n = settings.check()?;
    for (i, &t) in torques_nm.iter().enumerate() {
        law.static_mesh_force_n(t)
            .map_err(|_| Error::invalid(format!("torques_nm[{i}]"), t, "a finite torque (N m)"))?;
    }
    let mut cycles: [Option<SegmentCycle>; 2] = [None, None];
    torques_nm
        .iter()
        .map(|&t| {
            let flank = law.flank_of_torque(t);
            let slot = &mut cycles[usize::from(flank == Flank::Coast)];
            if slot.is_none() {
                *slot = Some(SegmentCycle::new(law, flank, n)?);
            }
            Ok(slot.as_ref().expect("built above").summary(law, t))
        })
        .collect()
}

/// The sorted contact segments of one flank at every psi sample of a mesh
/// cycle, to solve the static TE at many loads.
pub(super) struct SegmentCycle {
    flank: Flank,
    segments: Vec<Segment>,
    /// `segments[offsets[i]..offsets[i + 1]]` belong to `psi_i`.
    offsets: Vec<usize>,
}

impl SegmentCycle {
    /// Segments of `flank` at `psi_i = i / n`.
    pub fn new(law: &ContactLaw, flank: Flank, n: usize) -> Result<SegmentCycle> {
        let mut ws = Workspace::default();
        let mut segments = Vec::new();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        for i in 0..n {
            law.segments_into(i as f64 / n as f64, flank, &mut ws)?;
            segments.extend_from_slice(&ws.segments);
            offsets.push(segments.len());
        }
        Ok(SegmentCycle {
            flank,
            segments,
            offsets,
        })
    }

    /// The Harris point at pinion torque `torque_nm` (finite, of this
    /// cycle's flank).
    pub fn summary(&self, law: &ContactLaw, torque_nm: f64) -> HarrisPoint {
        let signed_w = torque_nm / law.pinion_base_radius_m();
        let (w, b, sign) = (signed_w.abs(), law.half_backlash_m(), self.flank.sign());
        let (mut lo, mut hi, mut sum, mut ksum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
        let n = self.offsets.len() - 1;
        for i in 0..n {
            let segs = &self.segments[self.offsets[i]..self.offsets[i + 1]];
            let (m, v) = static_point(segs, w);
            let te = sign * (v - b) * 1e6;
            lo = lo.min(te);
            hi = hi.max(te);
            sum += te;
            ksum += segs[m].slope;
        }
        HarrisPoint {
            torque_nm,
            mesh_force_n: signed_w,
            te_pp_um: hi - lo,
            te_mean_um: sum / n as f64,
            stiffness_mean_n_per_m: ksum / n as f64,
        }
    }
}

/// The Harris points of `law` at the pinion torques `torques_nm` (finite,
/// all loading `flank`) on `n` psi samples, without sorting the contacts:
/// the static approach of each torque by Newton's method on the convex
/// force, warm-started from the previous phase. From the right of the root
/// each step lands on the root of the current segment's line, so it ends,
/// exactly, when the active contacts stop changing (few steps); the same
/// results as [`harris_map`] to rounding, faster for a few torques.
pub(super) fn te_summaries(
    law: &ContactLaw,
    flank: Flank,
    torques_nm: &[f64],
    n: usize,
) -> Result<Vec<HarrisPoint>> {
    te_summaries_with(law, flank, torques_nm, n, None)
}

/// [`te_summaries`], the contacts from `cache` when given (of `flank` at
/// `n` phases of a law of the same geometry, [`ContactLaw::contacts_from`]):
/// the same results, bit for bit.
pub(super) fn te_summaries_with(
    law: &ContactLaw,
    flank: Flank,
    torques_nm: &[f64],
    n: usize,
    cache: Option<&FormCache>,
) -> Result<Vec<HarrisPoint>> {
    let cache = cache.filter(|c| c.covers(flank, n));
    let r_b1 = law.pinion_base_radius_m();
    let (b, sign) = (law.half_backlash_m(), flank.sign());
    let w: Vec<f64> = torques_nm.iter().map(|t| (t / r_b1).abs()).collect();
    let mut warm = vec![f64::NAN; w.len()];
    let mut acc = vec![(f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0); w.len()];
    let mut ws = Workspace::default();
    for i in 0..n {
        let psi = i as f64 / n as f64;
        match cache {
            Some(c) => law.contacts_from(c, i, &mut ws.contacts)?,
            None => law.contacts_into(psi, flank, &mut ws.contacts)?,
        }
        for (k, &wk) in w.iter().enumerate() {
            let (v, slope) = match newton(&ws.contacts, b, wk, warm[k]) {
                Some(x) => x,
                None => {
                    law.segments_into(psi, flank, &mut ws)?;
                    let (m, v) = static_point(&ws.segments, wk);
                    (v, ws.segments[m].slope)
                }
            };
            warm[k] = v;
            let te = sign * (v - b) * 1e6;
            let a = &mut acc[k];
            *a = (a.0.min(te), a.1.max(te), a.2 + te, a.3 + slope);
        }
    }
    Ok(torques_nm
        .iter()
        .zip(&acc)
        .map(|(&t, a)| HarrisPoint {
            torque_nm: t,
            mesh_force_n: t / r_b1,
            te_pp_um: a.1 - a.0,
            te_mean_um: a.2 / n as f64,
            stiffness_mean_n_per_m: a.3 / n as f64,
        })
        .collect())
}

/// Static approach `v` (m) of force magnitude `w >= 0` on `contacts` with
/// half backlash `b`, and the loaded stiffness there (right derivative),
/// by Newton's method from `warm` (NaN: from full contact). `None` when it
/// did not settle in 100 steps.
fn newton(contacts: &[Contact], b: f64, w: f64, warm: f64) -> Option<(f64, f64)> {
    let eval = |v: f64| {
        let (mut f, mut s) = (0.0, 0.0);
        for c in contacts {
            let d = v - (b + c.separation_m);
            if d >= 0.0 {
                f += c.stiffness_n_per_m * d;
                s += c.stiffness_n_per_m;
            }
        }
        (f, s)
    };
    let first = b + contacts
        .iter()
        .map(|c| c.separation_m)
        .fold(f64::INFINITY, f64::min);
    if w <= 0.0 {
        return Some((first, eval(first).1));
    }
    let mut v = if warm.is_finite() {
        warm.max(first)
    } else {
        let last = contacts.iter().map(|c| c.separation_m).fold(0.0, f64::max);
        let total: f64 = contacts.iter().map(|c| c.stiffness_n_per_m).sum();
        b + last + w / total
    };
    let (mut f, mut s) = eval(v);
    for _ in 0..100 {
        let v2 = v - (f - w) / s;
        let (f2, s2) = eval(v2);
        // The active set only shrinks (or grows on a first step from the
        // left), so an unchanged slope is an unchanged set: v2 is the root.
        if s2 == s {
            return Some((v2, s2));
        }
        (v, f, s) = (v2.max(first), f2, s2);
        if v != v2 {
            (f, s) = eval(v);
        }
    }
    None
}

/// `(min, max, mean)` of a non-empty slice.
fn stats(v: &[f64]) -> (f64, f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi, v.iter().sum::<f64>() / v.len() as f64)
}
