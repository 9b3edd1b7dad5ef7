//! The slice contact law as the integrators see it: at each half step, the
//! mesh force of each stage as a maximum of affine pieces (docs/model.md
//! section 18).
//!
//! For a fixed mesh phase the contact law's force is a convex
//! piecewise-linear function of the mesh displacement on each flank, so it
//! is the maximum of its affine segments: with `q` in units of `b_n` and the
//! force in units of `k_im b_n`,
//!
//! ```text
//! w(q) = max(0, a_1 q + c_1, ..., a_P q + c_P) + min(0, a'_1 q + c'_1, ..., a'_Q q + c'_Q)
//! ```
//!
//! (drive flank `q > b`, coast flank `q < -b`; the half backlash and the
//! flanks' initial separations are in the intercepts). At most one of the
//! two terms is not zero, so their sum is exact. The maximum is exact in
//! any order (a compare-select never rounds, and starting from `+0` a `-0`
//! never replaces it), so lanes may reduce in any order and keep the scalar
//! bits. Fewer pieces than `P` are padded with copies (`max(t, t) = t`).

use super::row::TableRow;
use super::{Coefficients, derivative_pieces, derivative_pieces_lanes};

/// One row of the contact law: per stage `P` drive-flank and `Q`
/// coast-flank pieces `[slope, intercept]` (slope in units of `k_im`,
/// intercept in units of `k_im b_n`), and the loads `[F1, F2]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieceRow<const P: usize, const Q: usize> {
    /// Drive-flank pieces `[stage][piece] = [slope, intercept]`.
    pub drive: [[[f64; 2]; P]; 2],
    /// Coast-flank pieces `[stage][piece] = [slope, intercept]`.
    pub coast: [[[f64; 2]; Q]; 2],
    /// Dimensionless loads `[F1, F2]` of eq. 10.
    pub load: [f64; 2],
}

/// [`PieceRow`] of `L` lanes that run one train at one speed: stage 1's
/// pieces and the loads are the same in every lane (the phasing shifts
/// stage 2 only), so they are kept once and broadcast, which halves the
/// table the kernel streams through; stage 2's pieces are kept per lane,
/// structure of arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PieceLanes<const P: usize, const Q: usize, const L: usize> {
    /// Stage-1 drive pieces `[piece] = [slope, intercept]`, every lane's.
    pub drive1: [[f64; 2]; P],
    /// Stage-1 coast pieces, every lane's.
    pub coast1: [[f64; 2]; Q],
    /// Stage-2 drive pieces `[piece][slope or intercept][lane]`.
    pub drive2: [[[f64; L]; 2]; P],
    /// Stage-2 coast pieces `[piece][slope or intercept][lane]`.
    pub coast2: [[[f64; L]; 2]; Q],
    /// Loads `[F1, F2]`, every lane's.
    pub load: [f64; 2],
}

impl<const P: usize, const Q: usize> PieceRow<P, Q> {
    /// The elastic mesh force of stage `s` at displacement `q` (module
    /// docs).
    #[inline(always)]
    pub fn force(&self, s: usize, q: f64) -> f64 {
        let mut d = 0.0;
        for p in &self.drive[s] {
            let t = p[0].mul_add(q, p[1]);
            d = if t > d { t } else { d };
        }
        let mut e = 0.0;
        for p in &self.coast[s] {
            let t = p[0].mul_add(q, p[1]);
            e = if t < e { t } else { e };
        }
        d + e
    }

    /// The slope `dw/dq` of stage `s` at `q`: that of the piece the force's
    /// selects took (0 in the gap).
    #[inline(always)]
    pub fn slope(&self, s: usize, q: f64) -> f64 {
        let (mut d, mut sd) = (0.0, 0.0);
        for p in &self.drive[s] {
            let t = p[0].mul_add(q, p[1]);
            if t > d {
                (d, sd) = (t, p[0]);
            }
        }
        let (mut e, mut se) = (0.0, 0.0);
        for p in &self.coast[s] {
            let t = p[0].mul_add(q, p[1]);
            if t < e {
                (e, se) = (t, p[0]);
            }
        }
        sd + se
    }
}

/// The force of stage `s` of [`PieceLanes`], lane by lane (the scalar
/// [`PieceRow::force`] per lane).
#[inline(always)]
pub fn force_lanes<const P: usize, const Q: usize, const L: usize>(
    rows: &PieceLanes<P, Q, L>,
    s: usize,
    q: &[f64; L],
) -> [f64; L] {
    let mut d = [0.0; L];
    let mut e = [0.0; L];
    if s == 0 {
        for p in &rows.drive1 {
            for l in 0..L {
                let t = p[0].mul_add(q[l], p[1]);
                d[l] = if t > d[l] { t } else { d[l] };
            }
        }
        for p in &rows.coast1 {
            for l in 0..L {
                let t = p[0].mul_add(q[l], p[1]);
                e[l] = if t < e[l] { t } else { e[l] };
            }
        }
    } else {
        for p in &rows.drive2 {
            for l in 0..L {
                let t = p[0][l].mul_add(q[l], p[1][l]);
                d[l] = if t > d[l] { t } else { d[l] };
            }
        }
        for p in &rows.coast2 {
            for l in 0..L {
                let t = p[0][l].mul_add(q[l], p[1][l]);
                e[l] = if t < e[l] { t } else { e[l] };
            }
        }
    }
    std::array::from_fn(|l| d[l] + e[l])
}

impl<const P: usize, const Q: usize> TableRow for PieceRow<P, Q> {
    type Lanes<const L: usize> = PieceLanes<P, Q, L>;

    fn zero_lanes<const L: usize>() -> PieceLanes<P, Q, L> {
        PieceLanes {
            drive1: [[0.0; 2]; P],
            coast1: [[0.0; 2]; Q],
            drive2: [[[0.0; L]; 2]; P],
            coast2: [[[0.0; L]; 2]; Q],
            load: [0.0; 2],
        }
    }

    /// Stage 1 and the loads are shared: every lane's `row` has the same
    /// (the lanes run one train at one speed), so the last one put stands.
    #[inline(always)]
    fn put_lane<const L: usize>(lanes: &mut PieceLanes<P, Q, L>, l: usize, row: &Self) {
        lanes.drive1 = row.drive[0];
        lanes.coast1 = row.coast[0];
        lanes.load = row.load;
        for p in 0..P {
            for k in 0..2 {
                lanes.drive2[p][k][l] = row.drive[1][p][k];
            }
        }
        for p in 0..Q {
            for k in 0..2 {
                lanes.coast2[p][k][l] = row.coast[1][p][k];
            }
        }
    }

    #[inline(always)]
    fn get_lane<const L: usize>(lanes: &PieceLanes<P, Q, L>, l: usize) -> Self {
        PieceRow {
            drive: [
                lanes.drive1,
                std::array::from_fn(|p| std::array::from_fn(|k| lanes.drive2[p][k][l])),
            ],
            coast: [
                lanes.coast1,
                std::array::from_fn(|p| std::array::from_fn(|k| lanes.coast2[p][k][l])),
            ],
            load: lanes.load,
        }
    }

    #[inline(always)]
    fn derivative(&self, c: &Coefficients, y: &[f64; 6]) -> [f64; 6] {
        derivative_pieces(c, y, [self.force(0, y[0]), self.force(1, y[1])], self.load)
    }

    #[inline(always)]
    fn derivative_lanes<const L: usize>(
        c: &Coefficients,
        y: &[[f64; L]; 6],
        rows: &PieceLanes<P, Q, L>,
    ) -> [[f64; L]; 6] {
        let w = [force_lanes(rows, 0, &y[0]), force_lanes(rows, 1, &y[1])];
        derivative_pieces_lanes(c, y, &w, &[[rows.load[0]; L], [rows.load[1]; L]])
    }

    #[inline(always)]
    fn elastic(&self, _c: &Coefficients, q: [f64; 2]) -> [f64; 2] {
        [self.force(0, q[0]), self.force(1, q[1])]
    }

    #[inline(always)]
    fn elastic_lanes<const L: usize>(
        _c: &Coefficients,
        s: usize,
        q: &[f64; L],
        rows: &PieceLanes<P, Q, L>,
    ) -> [f64; L] {
        force_lanes(rows, s, q)
    }

    #[inline(always)]
    fn load(&self) -> [f64; 2] {
        self.load
    }

    #[inline(always)]
    fn slopes(&self, c: &Coefficients, q: [f64; 2]) -> [[f64; 2]; 2] {
        let (s1, s2) = (self.slope(0, q[0]), self.slope(1, q[1]));
        [[c.k11 * s1, c.k31 * s1], [c.k22 * s2, c.k32 * s2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> PieceRow<2, 1> {
        // Drive: contact at q = 1 with slope 1, stiffening to 3 at q = 2;
        // coast: contact at q = -1 with slope 1.
        PieceRow {
            drive: [[[1.0, -1.0], [3.0, -5.0]], [[2.0, -2.0], [2.0, -2.0]]],
            coast: [[[1.0, 1.0]], [[2.0, 2.0]]],
            load: [0.1, 0.2],
        }
    }

    #[test]
    fn force_is_the_piecewise_linear_law() {
        let r = row();
        for (q, w, k) in [
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (1.5, 0.5, 1.0),
            (2.0, 1.0, 1.0),
            (3.0, 4.0, 3.0),
            (-1.0, 0.0, 0.0),
            (-1.5, -0.5, 1.0),
        ] {
            assert_eq!(r.force(0, q), w, "q = {q}");
            assert_eq!(r.slope(0, q), k, "q = {q}");
        }
        // A padded copy of a piece changes nothing.
        assert_eq!(r.force(1, 0.5), 0.0);
        assert_eq!(r.force(1, 1.5), 1.0);
        assert_eq!(r.force(1, 2.5), 3.0);
    }

    #[test]
    fn lanes_give_the_scalar_bits() {
        // Lanes of one train at one speed share stage 1; stage 2 differs.
        let rows = [row(), {
            let mut r = row();
            r.drive[1][1] = [2.5, -4.1];
            r
        }];
        let mut lanes = PieceRow::<2, 1>::zero_lanes::<2>();
        for (l, r) in rows.iter().enumerate() {
            PieceRow::put_lane(&mut lanes, l, r);
            assert_eq!(PieceRow::get_lane(&lanes, l), *r);
        }
        for q in [-3.0, -1.2, 0.3, 1.7, 2.2, 9.0] {
            for s in 0..2 {
                let w = force_lanes(&lanes, s, &[q, q]);
                for (l, r) in rows.iter().enumerate() {
                    assert_eq!(w[l].to_bits(), r.force(s, q).to_bits());
                }
            }
        }
    }
}

/// Mesh phases per cycle of a stage's [`StagePieces`] grid, at least: the
/// integrators take each half step's pieces from the grid point nearest to
/// its phase (at most `1 / (2 G)` cycles away, below 3.1e-5 cycles).
pub const MIN_LAW_GRID: usize = 1 << 14;

/// The pieces of one stage on a uniform grid of mesh phases `psi_k = k /
/// grid` over one mesh cycle (docs/model.md section 18).
#[derive(Debug, Clone, PartialEq)]
pub struct StagePieces {
    /// Phases per mesh cycle.
    pub grid: usize,
    /// Drive pieces per phase.
    pub drive_count: usize,
    /// Coast pieces per phase.
    pub coast_count: usize,
    /// Drive pieces `[slope, intercept]`, `drive_count` per phase, phase
    /// after phase (slope in units of `k_im`, intercept of `k_im b_n`).
    pub drive: Vec<[f64; 2]>,
    /// Coast pieces, `coast_count` per phase.
    pub coast: Vec<[f64; 2]>,
    /// Largest force error of the pieces against the exact contact law,
    /// units `k_im b_n` (0 when every phase's law has at most the given
    /// pieces).
    pub max_error: f64,
}

impl StagePieces {
    /// The grid index of phase `psi` (cycles): the nearest grid point,
    /// wrapped into `[0, grid)`.
    #[inline]
    pub fn index(&self, psi: f64) -> usize {
        let g = self.grid as f64;
        let k = (psi.rem_euclid(1.0) * g).round();
        let k = if k >= g { 0.0 } else { k };
        k as usize
    }

    /// Asks the cache for grid point `k`'s pieces ahead of a [`Self::fill`]
    /// (no effect on any value; none off x86-64). A table walks stage 2's
    /// grid with a stride of many rows, a stream the hardware prefetchers
    /// lose at every page, so each row would wait for memory.
    #[inline(always)]
    pub fn prefetch(&self, k: usize) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let d = self.drive.as_ptr().wrapping_add(k * self.drive_count);
            let c = self.coast.as_ptr().wrapping_add(k * self.coast_count);
            // A drive row of 4 pieces may straddle two cache lines.
            let d_end = d.wrapping_add(self.drive_count.saturating_sub(1));
            // SAFETY: a prefetch only hints the cache and never faults, at
            // any address; SSE is part of the x86-64 baseline.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(d.cast());
                _mm_prefetch::<_MM_HINT_T0>(d_end.cast());
                _mm_prefetch::<_MM_HINT_T0>(c.cast());
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = k;
    }

    /// The drive and coast pieces at grid point `k`, into `drive` and
    /// `coast` (padded with copies of the last piece).
    #[inline]
    pub fn fill<const P: usize, const Q: usize>(
        &self,
        k: usize,
        drive: &mut [[f64; 2]; P],
        coast: &mut [[f64; 2]; Q],
    ) {
        let d = &self.drive[k * self.drive_count..(k + 1) * self.drive_count];
        if d.len() == P {
            drive.copy_from_slice(d);
        } else {
            for (i, slot) in drive.iter_mut().enumerate() {
                *slot = d[i.min(d.len() - 1)];
            }
        }
        let c = &self.coast[k * self.coast_count..(k + 1) * self.coast_count];
        if c.len() == Q {
            coast.copy_from_slice(c);
        } else {
            for (i, slot) in coast.iter_mut().enumerate() {
                *slot = c[i.min(c.len() - 1)];
            }
        }
    }
}

/// The contact law of both stages, tabulated for the integrators, with the
/// kernel widths it needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PieceLaw {
    /// Stage 1 and stage 2.
    pub stages: [StagePieces; 2],
    /// Slices across the face width of each stage's contact law.
    pub slices: [usize; 2],
}

/// Which compiled kernel a train's mesh force runs in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawKind {
    /// The smooth law (stiffness shape times backlash function).
    Smooth,
    /// Contact law with at most 2 drive and 1 coast piece per stage.
    Pieces21,
    /// Contact law with at most 4 drive and 2 coast pieces per stage.
    Pieces42,
}

/// Most drive and coast pieces per stage a kernel runs.
pub const MAX_PIECES: [usize; 2] = [4, 2];

impl PieceLaw {
    /// The kernel for these widths.
    pub fn kind(&self) -> LawKind {
        let d = self.stages.iter().map(|s| s.drive_count).max().unwrap_or(1);
        let c = self.stages.iter().map(|s| s.coast_count).max().unwrap_or(1);
        if d <= 2 && c <= 1 {
            LawKind::Pieces21
        } else {
            LawKind::Pieces42
        }
    }
}
