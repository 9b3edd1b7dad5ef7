//! The slice contact law of one stage (docs/model.md section 18): every
//! tooth pair and slice in contact, its stiffness and initial separation,
//! and the mesh force.
//!
//! Mesh phase `psi` in cycles; `psi = 0` is the instant a new pair enters
//! contact at the start of active profile in the mid-face transverse plane.
//! Slice `j` works at `psi_j = psi - eps_beta (y_j / b - 1/2)`, and tooth
//! pair `n` (an integer, 0 the pair that entered at mid-face at `psi = 0`
//! of this cycle) is at `roll = psi_j + n` base pitches from the start of
//! active profile, in contact while `0 <= roll < eps_alpha`. Its stiffness
//! `k_nj = k'(roll) dy` (N/m, [`PathStiffness`]) and its initial separation
//! `delta_nj >= 0` (m) is the sum of the pinion's and the wheel's profile
//! modifications at that roll (on each gear's own profile position) and
//! lead modifications at `y_j`, for the flank in use. With `u` the relative
//! displacement along the transverse line of action from mid-backlash (m)
//! and `b` the half backlash:
//!
//! ```text
//! W(u, psi) = sum_nj k_nj max(u - b - delta_nj, 0)              (drive flank, u > b)
//!           - sum_nj k_nj max(-u - b - delta'_nj, 0)            (coast flank, u < -b)
//! ```
//!
//! The coast flank is the mirror image: the same pairs at the same roll
//! positions with the coast-flank separations `delta'` (the coast flank's
//! own cycle phase is not modelled, as in docs/model.md section 4).

use super::modification::{
    ActiveProfile, GearFlanks, LeadSeparation, ProfileSeparation, pair_helix_slope_m,
};
use super::path::PathStiffness;
use super::slices::{
    MAX_SLICES, SliceCount, auto_slice_count, slice_phase_offsets, slice_positions_mm,
};
use crate::error::{Error, Result, check_non_negative, check_positive};
use crate::geometry::Mesh;
use crate::stiffness::potential_energy::{PeMaterial, PeStage};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which flanks are in contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Flank {
    /// Drive flanks, `u > b` (positive pinion torque).
    Drive,
    /// Coast flanks, `u < -b` (negative pinion torque).
    Coast,
}

impl Flank {
    fn index(self) -> usize {
        match self {
            Flank::Drive => 0,
            Flank::Coast => 1,
        }
    }

    /// `+1` for the drive flank, `-1` for the coast flank: the sign of `u`
    /// and of the mesh force on it.
    pub fn sign(self) -> f64 {
        match self {
            Flank::Drive => 1.0,
            Flank::Coast => -1.0,
        }
    }
}

/// The input of the contact law of one stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactStage {
    /// The transverse mesh (spur or helical); `mesh.pinion` drives.
    pub mesh: Mesh,
    /// Face width `b`, mm, > 0.
    pub face_width_mm: f64,
    /// Hub bore radius of `[pinion, wheel]`, mm (as
    /// [`PeStage::bore_radius_mm`]).
    pub bore_radius_mm: [f64; 2],
    /// Material of both gears.
    pub material: PeMaterial,
    /// Flank modifications of `[pinion, wheel]`.
    pub flanks: [GearFlanks; 2],
    /// Half backlash `b` along the transverse line of action, m, >= 0.
    pub half_backlash_m: f64,
    /// Slice count.
    pub slices: SliceCount,
}

/// One tooth pair and slice in contact (possibly with a separation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    /// Tooth pair `n` (module docs): at mid-face roll `psi + n`.
    pub pair: i64,
    /// Slice index `j`, `0..n_slices`.
    pub slice: usize,
    /// Roll position of the contact, base pitches from the start of active
    /// profile, in `[0, eps_alpha)`.
    pub roll: f64,
    /// Stiffness `k_nj` of the pair in this slice along the transverse line
    /// of action, N/m.
    pub stiffness_n_per_m: f64,
    /// Initial separation `delta_nj >= 0`, m.
    pub separation_m: f64,
}

/// Reusable buffers of the law's evaluations (contacts, sorted segments,
/// piece selection): pass the same one to every call of a loop and nothing
/// is allocated once it has grown.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub(super) contacts: Vec<Contact>,
    pub(super) segments: Vec<Segment>,
    pub(super) chosen: Vec<usize>,
}

/// The contacts of one flank of a law at `n` phases with their profile
/// waviness terms ([`ContactLaw::form_cache`]).
#[derive(Debug, Clone)]
pub(super) struct FormCache {
    flank: Flank,
    n: usize,
    n_slices: usize,
    /// [`ContactLaw::geometry_bits`] of the law it was built from.
    geometry: [u64; 6],
    /// Its path stiffness table.
    path: Arc<PathStiffness>,
    /// The flank's profile separations the terms are of.
    profile: [ProfileSeparation; 2],
    contacts: Vec<Contact>,
    /// `[pinion, wheel]` waviness per contact, m.
    forms: Vec<[f64; 2]>,
    /// `contacts[offsets[i]..offsets[i + 1]]` are those of phase `i / n`.
    offsets: Vec<usize>,
}

impl FormCache {
    /// Whether it holds `flank` at the phases `i / n`.
    pub(super) fn covers(&self, flank: Flank, n: usize) -> bool {
        self.flank == flank && self.n == n
    }
}

/// One affine segment of the force on one flank, in the flank's own
/// approach `v` (`u` on the drive flank, `-u` on the coast flank, m): for
/// `v` from `start` to the next segment's start the force magnitude is
/// `slope v + intercept`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Segment {
    /// `b + delta` of the contacts that start here, m.
    pub start: f64,
    /// Sum of the stiffnesses of all contacts started so far, N/m.
    pub slope: f64,
    /// `-sum k (b + delta)` of those contacts, N.
    pub intercept: f64,
    /// Force magnitude at `start`, N.
    pub force_at_start: f64,
}

/// The checked separations of one flank of the pair.
#[derive(Debug, Clone, PartialEq)]
struct FlankLaw {
    /// Profile separations of `[pinion, wheel]`.
    profile: [ProfileSeparation; 2],
    /// Lead separation of each slice (both gears, helix slope included), m.
    lead_m: Vec<f64>,
    /// Lead separations of `[pinion, wheel]` and the pair's helix slope
    /// (m), to rebuild `lead_m` for another slice count.
    lead: [LeadSeparation; 2],
    helix_slope_m: f64,
}

/// The slice contact law of one stage (module docs). Built once
/// ([`ContactLaw::new`]); every evaluation is cheap.
#[derive(Debug, Clone)]
pub struct ContactLaw {
    stage: ContactStage,
    path: Arc<PathStiffness>,
    eps_alpha: f64,
    eps_beta: f64,
    n_slices: usize,
    slice_count_converged: bool,
    dy_mm: f64,
    offsets: Vec<f64>,
    y_mm: Vec<f64>,
    flanks: [FlankLaw; 2],
    profiles: [ActiveProfile; 2],
    /// `T1 A`, `T1 T2` and `p_bt`, mm.
    approach_start_mm: f64,
    tangency_mm: f64,
    base_pitch_mm: f64,
}

impl ContactLaw {
    /// Builds the law: tabulates the path stiffness, checks the flank
    /// modifications against each gear's active profile (errors name
    /// `pinion.drive.tip_relief.amount_um` and the like), resolves the
    /// slice count. Errors also for the stage data of [`PeStage`]
    /// (`face_width_mm`, `bore_radius_mm[i]`, material, interference),
    /// `half_backlash_m` and `slices`.
    pub fn new(stage: &ContactStage) -> Result<ContactLaw> {
        check_positive("face_width_mm", stage.face_width_mm)?;
        check_non_negative("half_backlash_m", stage.half_backlash_m)?;
        let pe = PeStage {
            mesh: &stage.mesh,
            face_width_mm: stage.face_width_mm,
            bore_radius_mm: stage.bore_radius_mm,
            material: stage.material,
        };
        let path = Arc::new(PathStiffness::new(&pe)?);
        let fixed = match stage.slices {
            SliceCount::Fixed(n) => {
                if !(1..=MAX_SLICES).contains(&n) {
                    return Err(Error::invalid(
                        "slices",
                        n,
                        format!("an integer in [1, {MAX_SLICES}]"),
                    ));
                }
                n as usize
            }
            SliceCount::Auto { .. } => 1,
        };
        let law = Self::build(stage.clone(), path, fixed)?;
        match stage.slices {
            SliceCount::Fixed(_) => Ok(law),
            SliceCount::Auto { torque_nm } => {
                let auto = auto_slice_count(&law, torque_nm)?;
                let mut law = law.with_slice_count(auto.n as usize)?;
                law.slice_count_converged = auto.converged;
                Ok(law)
            }
        }
    }

    fn build(stage: ContactStage, path: Arc<PathStiffness>, n: usize) -> Result<ContactLaw> {
        let mesh = &stage.mesh;
        let b = stage.face_width_mm;
        let g_alpha = mesh.length_of_action_mm;
        let approach = mesh.approach_start_mm();
        let tangency = mesh.tangency_distance_mm();
        let tip =
            |g: &crate::geometry::Gear| (g.tip_radius_mm.powi(2) - g.base_radius_mm.powi(2)).sqrt();
        let profiles = [
            ActiveProfile {
                base_radius_mm: mesh.pinion.base_radius_mm,
                sap_mm: approach,
                tip_mm: tip(&mesh.pinion),
            },
            ActiveProfile {
                base_radius_mm: mesh.wheel.base_radius_mm,
                sap_mm: tangency - approach - g_alpha,
                tip_mm: tip(&mesh.wheel),
            },
        ];
        let y_mm = slice_positions_mm(b, n);
        let mut flanks = Vec::with_capacity(2);
        for flank in [Flank::Drive, Flank::Coast] {
            let mut profile = [ProfileSeparation::default(); 2];
            let mut lead = [LeadSeparation::default(); 2];
            let mut slope_um = 0.0;
            for (i, name) in ["pinion", "wheel"].into_iter().enumerate() {
                let (m, fname) = match flank {
                    Flank::Drive => (&stage.flanks[i].drive, format!("{name}.drive")),
                    Flank::Coast => match &stage.flanks[i].coast {
                        Some(c) => (c, format!("{name}.coast")),
                        None => (&stage.flanks[i].drive, format!("{name}.drive")),
                    },
                };
                let (p, l) = m.check(&fname, &profiles[i], b)?;
                profile[i] = p;
                lead[i] = l;
                slope_um += m.helix_slope_um;
            }
            let helix_slope_m = slope_um * 1e-6;
            flanks.push(FlankLaw {
                profile,
                lead_m: lead_separations(&lead, helix_slope_m, &y_mm, b),
                lead,
                helix_slope_m,
            });
        }
        let flanks: [FlankLaw; 2] = flanks.try_into().expect("two flanks");
        let eps_beta = mesh.overlap_ratio(b);
        Ok(ContactLaw {
            eps_alpha: mesh.contact_ratio,
            eps_beta,
            n_slices: n,
            slice_count_converged: true,
            dy_mm: b / n as f64,
            offsets: slice_phase_offsets(eps_beta, n),
            y_mm,
            flanks,
            profiles,
            approach_start_mm: approach,
            tangency_mm: tangency,
            base_pitch_mm: mesh.base_pitch_mm,
            path,
            stage,
        })
    }

    /// The same law with `n` slices (`[1, MAX_SLICES]`), sharing the path
    /// stiffness table.
    pub fn with_slice_count(&self, n: usize) -> Result<ContactLaw> {
        if !(1..=MAX_SLICES as usize).contains(&n) {
            return Err(Error::invalid(
                "slices",
                n,
                format!("an integer in [1, {MAX_SLICES}]"),
            ));
        }
        let b = self.stage.face_width_mm;
        let y_mm = slice_positions_mm(b, n);
        let mut law = self.clone();
        for f in &mut law.flanks {
            f.lead_m = lead_separations(&f.lead, f.helix_slope_m, &y_mm, b);
        }
        law.n_slices = n;
        law.dy_mm = b / n as f64;
        law.offsets = slice_phase_offsets(self.eps_beta, n);
        law.y_mm = y_mm;
        law.stage.slices = SliceCount::Fixed(n as u32);
        Ok(law)
    }

    /// The same law (same slice count and path stiffness table) with other
    /// flank modifications; errors as in [`ContactLaw::new`].
    pub fn with_flanks(&self, flanks: [GearFlanks; 2]) -> Result<ContactLaw> {
        let mut stage = self.stage.clone();
        stage.flanks = flanks;
        stage.slices = SliceCount::Fixed(self.n_slices as u32);
        let mut law = Self::build(stage, Arc::clone(&self.path), self.n_slices)?;
        law.slice_count_converged = self.slice_count_converged;
        Ok(law)
    }

    /// The stage the law was built from (with the resolved slice count).
    pub fn stage(&self) -> &ContactStage {
        &self.stage
    }

    /// The slice stiffness table along the path of contact.
    pub fn path(&self) -> &PathStiffness {
        &self.path
    }

    /// Number of slices `N_s`.
    pub fn n_slices(&self) -> usize {
        self.n_slices
    }

    /// False when [`SliceCount::Auto`] stopped at
    /// [`super::slices::AUTO_MAX_SLICES`] without meeting its tolerance.
    pub fn slice_count_converged(&self) -> bool {
        self.slice_count_converged
    }

    /// Axial positions `y_j` of the slices, mm.
    pub fn slice_positions_mm(&self) -> &[f64] {
        &self.y_mm
    }

    /// Slice width `dy = b / N_s`, mm.
    pub fn slice_width_mm(&self) -> f64 {
        self.dy_mm
    }

    /// Transverse contact ratio `eps_alpha`.
    pub fn eps_alpha(&self) -> f64 {
        self.eps_alpha
    }

    /// Overlap ratio `eps_beta = b sin(beta) / (pi m_n)` (0 for spur).
    pub fn eps_beta(&self) -> f64 {
        self.eps_beta
    }

    /// Half backlash `b`, m.
    pub fn half_backlash_m(&self) -> f64 {
        self.stage.half_backlash_m
    }

    /// Transverse base radius of the pinion, m.
    pub fn pinion_base_radius_m(&self) -> f64 {
        self.stage.mesh.pinion.base_radius_mm * 1e-3
    }

    /// Static transverse mesh force `W_s = T / r_b1` of pinion torque
    /// `torque_nm` (N m; negative on the coast flank), N.
    pub fn static_mesh_force_n(&self, torque_nm: f64) -> Result<f64> {
        if !torque_nm.is_finite() {
            return Err(Error::invalid(
                "torque_nm",
                torque_nm,
                "a finite torque (N m)",
            ));
        }
        Ok(torque_nm / self.pinion_base_radius_m())
    }

    /// The flank a pinion torque loads: drive for `>= 0`, coast below.
    pub fn flank_of_torque(&self, torque_nm: f64) -> Flank {
        if torque_nm < 0.0 {
            Flank::Coast
        } else {
            Flank::Drive
        }
    }

    /// Stiffness of one tooth pair over the whole face width with the
    /// contact at `roll` in every slice (a spur pair's `k_total`), N/m.
    pub fn single_pair_stiffness_n_per_m(&self, roll: f64) -> f64 {
        self.path.per_mm(roll) * self.stage.face_width_mm
    }

    /// Roll of the pitch point, base pitches from the start of active
    /// profile (clamped to the path of contact).
    pub fn pitch_point_roll(&self) -> f64 {
        self.stage
            .mesh
            .pitch_point_roll()
            .clamp(0.0, self.eps_alpha)
    }

    /// Roll lengths of `[pinion, wheel]` at `roll` (mm from each gear's
    /// base tangency point).
    pub fn roll_lengths_mm(&self, roll: f64) -> [f64; 2] {
        let xi1 = self.approach_start_mm + roll * self.base_pitch_mm;
        [xi1, self.tangency_mm - xi1]
    }

    /// Diameter of `gear` (0 pinion, 1 wheel) at roll length `xi_mm`
    /// from its tangency point, mm.
    pub(super) fn diameter_at_roll_length_mm(&self, gear: usize, xi_mm: f64) -> f64 {
        self.profiles[gear].diameter_mm(xi_mm)
    }

    /// Roll length of the tip of `gear` (0 pinion, 1 wheel), mm.
    pub(super) fn tip_roll_length_mm(&self, gear: usize) -> f64 {
        self.profiles[gear].tip_mm
    }

    /// True when one slice is exact: spur and no lead modification on any
    /// flank in use.
    pub(super) fn one_slice_is_exact(&self) -> bool {
        self.eps_beta == 0.0
            && self
                .flanks
                .iter()
                .all(|f| f.lead.iter().all(|l| l.is_none()) && f.helix_slope_m == 0.0)
    }

    /// Every tooth pair and slice in contact at `psi` (cycles, any real),
    /// with the separations of `flank`.
    pub fn contacts(&self, psi: f64, flank: Flank) -> Result<Vec<Contact>> {
        let mut out = Vec::new();
        self.contacts_into(psi, flank, &mut out)?;
        Ok(out)
    }

    /// [`ContactLaw::contacts`] into `out` (cleared first), ordered by
    /// slice, then pair.
    pub fn contacts_into(&self, psi: f64, flank: Flank, out: &mut Vec<Contact>) -> Result<()> {
        if !psi.is_finite() {
            return Err(Error::invalid("psi", psi, "a finite mesh phase (cycles)"));
        }
        out.clear();
        let p = psi.rem_euclid(1.0);
        let f = &self.flanks[flank.index()];
        let eps = self.eps_alpha;
        // A helical slice is a strip of phase width `w = eps_beta / N_s`
        // (its contact line's roll runs over `w` across the strip): a pair
        // whose roll interval `[r - w/2, r + w/2]` is partly inside the path
        // of contact `[0, eps_alpha)` contributes that fraction of the
        // strip, at the roll of the covered part's middle. The sum over
        // slices is then continuous in psi (second order in 1 / N_s, not a
        // staircase of entering and leaving strips); spur slices (`w = 0`)
        // are the points they were.
        let w = self.eps_beta / self.offsets.len() as f64;
        let half = 0.5 * w;
        for (j, (&offset, &lead)) in self.offsets.iter().zip(&f.lead_m).enumerate() {
            let pj = p + offset;
            let mut n = (-(pj + half)).ceil() as i64;
            loop {
                let centre = pj + n as f64;
                if centre - half >= eps {
                    break;
                }
                let (lo, hi) = ((centre - half).max(0.0), (centre + half).min(eps));
                let (roll, fraction) = if w == 0.0 {
                    (centre, if centre >= 0.0 { 1.0 } else { 0.0 })
                } else {
                    (0.5 * (lo + hi), ((hi - lo) / w).clamp(0.0, 1.0))
                };
                if fraction > 0.0 && roll >= 0.0 && roll < eps {
                    let [xi1, xi2] = self.roll_lengths_mm(roll);
                    out.push(Contact {
                        pair: n,
                        slice: j,
                        roll,
                        stiffness_n_per_m: self.path.per_mm(roll) * self.dy_mm * fraction,
                        separation_m: f.profile[0].at(xi1) + f.profile[1].at(xi2) + lead,
                    });
                }
                n += 1;
            }
        }
        Ok(())
    }

    /// The contacts of `flank` at the phases `i / n` (`i < n`) with each
    /// one's profile waviness terms of `[pinion, wheel]` (m), for a search
    /// that evaluates many laws of this geometry that differ only in their
    /// reliefs ([`ContactLaw::contacts_from`]); `None` when it would hold
    /// more than `max_bytes` (the search then computes each law's contacts
    /// afresh, as without a cache).
    pub(super) fn form_cache(
        &self,
        flank: Flank,
        n: usize,
        max_bytes: usize,
    ) -> Result<Option<FormCache>> {
        let per_contact = std::mem::size_of::<Contact>() + std::mem::size_of::<[f64; 2]>();
        let f = &self.flanks[flank.index()];
        let mut cache = FormCache {
            flank,
            n,
            n_slices: self.n_slices,
            geometry: self.geometry_bits(),
            path: Arc::clone(&self.path),
            profile: f.profile,
            contacts: Vec::new(),
            forms: Vec::new(),
            offsets: Vec::with_capacity(n + 1),
        };
        cache.offsets.push(0);
        let mut buf = Vec::new();
        for i in 0..n {
            self.contacts_into(i as f64 / n as f64, flank, &mut buf)?;
            for c in &buf {
                let [xi1, xi2] = self.roll_lengths_mm(c.roll);
                cache
                    .forms
                    .push([f.profile[0].form_at(xi1), f.profile[1].form_at(xi2)]);
            }
            cache.contacts.extend_from_slice(&buf);
            cache.offsets.push(cache.contacts.len());
            if cache.contacts.len().saturating_mul(per_contact) > max_bytes {
                return Ok(None);
            }
        }
        Ok(Some(cache))
    }

    /// [`ContactLaw::contacts_into`] at phase `i / cache.n` from `cache`
    /// (of a law of the same geometry and slice count, whose flank has the
    /// same waviness as this one's): the same contacts, bit for bit, with
    /// this law's separations, and no cosine. Another waviness, slice count
    /// or flank computes them afresh.
    pub(super) fn contacts_from(
        &self,
        cache: &FormCache,
        i: usize,
        out: &mut Vec<Contact>,
    ) -> Result<()> {
        let f = &self.flanks[cache.flank.index()];
        let same = cache.n_slices == self.n_slices
            && cache.geometry == self.geometry_bits()
            && Arc::ptr_eq(&cache.path, &self.path)
            && (0..2).all(|g| f.profile[g].same_form(&cache.profile[g]));
        if !same || i >= cache.n {
            return self.contacts_into(i as f64 / cache.n as f64, cache.flank, out);
        }
        out.clear();
        let range = cache.offsets[i]..cache.offsets[i + 1];
        for (c, forms) in cache.contacts[range.clone()]
            .iter()
            .zip(&cache.forms[range])
        {
            let [xi1, xi2] = self.roll_lengths_mm(c.roll);
            out.push(Contact {
                separation_m: f.profile[0].at_with_form(xi1, forms[0])
                    + f.profile[1].at_with_form(xi2, forms[1])
                    + f.lead_m[c.slice],
                ..*c
            });
        }
        Ok(())
    }

    /// What the contacts' rolls and stiffnesses depend on besides the
    /// path stiffness and the slice count: `eps_alpha`, `eps_beta`, the
    /// slice width and the roll-length mapping (bits).
    fn geometry_bits(&self) -> [u64; 6] {
        [
            self.eps_alpha,
            self.eps_beta,
            self.dy_mm,
            self.approach_start_mm,
            self.tangency_mm,
            self.base_pitch_mm,
        ]
        .map(f64::to_bits)
    }

    /// Mesh stiffness at `psi` with every contact closed: the sum of the
    /// stiffnesses of all pairs and slices in the zone of contact, N/m
    /// (flank independent; the loaded stiffness is
    /// [`super::quasi_static::QuasiStatic::stiffness_n_per_m`]).
    pub fn stiffness_n_per_m(&self, psi: f64, ws: &mut Workspace) -> Result<f64> {
        self.contacts_into(psi, Flank::Drive, &mut ws.contacts)?;
        Ok(ws.contacts.iter().map(|c| c.stiffness_n_per_m).sum())
    }

    /// Mesh force `W(u, psi)` of both flanks (module docs), N, at the
    /// displacement `u_m` (m, from mid-backlash) and phase `psi` (cycles).
    pub fn force_n(&self, u_m: f64, psi: f64, ws: &mut Workspace) -> Result<f64> {
        if !u_m.is_finite() {
            return Err(Error::invalid("u_m", u_m, "a finite displacement (m)"));
        }
        let b = self.stage.half_backlash_m;
        if u_m > b {
            self.flank_force_n(u_m, psi, Flank::Drive, ws)
        } else if u_m < -b {
            self.flank_force_n(u_m, psi, Flank::Coast, ws)
        } else {
            Ok(0.0)
        }
    }

    /// The force of one flank alone at `u_m` (m), N: `sum k max(u - b -
    /// delta, 0)` (drive) or `-sum k max(-u - b - delta', 0)` (coast).
    pub fn flank_force_n(
        &self,
        u_m: f64,
        psi: f64,
        flank: Flank,
        ws: &mut Workspace,
    ) -> Result<f64> {
        self.contacts_into(psi, flank, &mut ws.contacts)?;
        let v = flank.sign() * u_m - self.stage.half_backlash_m;
        let w: f64 = ws
            .contacts
            .iter()
            .map(|c| c.stiffness_n_per_m * (v - c.separation_m).max(0.0))
            .sum();
        Ok(flank.sign() * w)
    }

    /// Whether the coast flank's separations are the drive flank's (no
    /// gear of the stage has coast modifications of its own, so both
    /// flanks were built from the same ones): then both flanks have the
    /// same contacts and segments, bit for bit.
    pub(super) fn flanks_alike(&self) -> bool {
        self.stage.flanks.iter().all(|f| f.coast.is_none())
    }

    /// Fills `ws.contacts` (sorted by separation, then pair and slice) and
    /// `ws.segments` for `psi` and `flank`.
    pub(super) fn segments_into(&self, psi: f64, flank: Flank, ws: &mut Workspace) -> Result<()> {
        self.contacts_into(psi, flank, &mut ws.contacts)?;
        ws.contacts.sort_unstable_by(|a, b| {
            a.separation_m
                .total_cmp(&b.separation_m)
                .then(a.pair.cmp(&b.pair))
                .then(a.slice.cmp(&b.slice))
        });
        build_segments(&ws.contacts, self.stage.half_backlash_m, &mut ws.segments);
        Ok(())
    }
}

/// The affine segments of `sorted` contacts (ascending separation) with
/// half backlash `b`, into `out`.
fn build_segments(sorted: &[Contact], b: f64, out: &mut Vec<Segment>) {
    out.clear();
    let (mut slope, mut sum_ke) = (0.0, 0.0);
    for c in sorted {
        let e = b + c.separation_m;
        match out.last_mut() {
            Some(last) if last.start == e => {
                slope += c.stiffness_n_per_m;
                sum_ke += c.stiffness_n_per_m * e;
                last.slope = slope;
                last.intercept = -sum_ke;
            }
            _ => {
                let force_at_start = slope * e - sum_ke;
                slope += c.stiffness_n_per_m;
                sum_ke += c.stiffness_n_per_m * e;
                out.push(Segment {
                    start: e,
                    slope,
                    intercept: -sum_ke,
                    force_at_start: force_at_start.max(0.0),
                });
            }
        }
    }
}

/// Lead separation of each slice: both gears' crowning and end relief and
/// the pair's helix slope, m.
fn lead_separations(lead: &[LeadSeparation; 2], slope_m: f64, y_mm: &[f64], b: f64) -> Vec<f64> {
    y_mm.iter()
        .map(|&y| lead[0].at(y) + lead[1].at(y) + pair_helix_slope_m(slope_m, y, b))
        .collect()
}

/// Index of the segment containing the static approach of force magnitude
/// `w_n >= 0` and that approach `v` (m): the last segment whose start force
/// is `<= w_n`. `segments` must not be empty.
pub(super) fn static_point(segments: &[Segment], w_n: f64) -> (usize, f64) {
    let m = segments
        .partition_point(|s| s.force_at_start <= w_n)
        .saturating_sub(1);
    let s = &segments[m];
    let v = if w_n <= 0.0 {
        segments[0].start
    } else {
        ((w_n - s.intercept) / s.slope).max(s.start)
    };
    (m, v)
}
