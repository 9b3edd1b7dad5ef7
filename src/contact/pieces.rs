//! The contact law as a few affine pieces per mesh phase, for the
//! integrators' tables (docs/model.md section 18).
//!
//! At a fixed `psi` the drive-flank force is convex and piecewise linear in
//! `u`: the maximum of its exact affine segments `f_m(u) = S_m u - sum_{i<=m}
//! k_i (b + delta_i)` (the contacts sorted by separation, `S_m` the sum of
//! their stiffnesses) and 0. Keeping a subset of the segments gives a lower
//! bound of the force that is exact on each kept segment. With `p` pieces:
//!
//! * at most `p` distinct segments: all of them (exact);
//! * otherwise the full-contact segment (exact beyond the last breakpoint),
//!   the segment containing the static approach at the given static force
//!   (exact static equilibrium and loaded stiffness), then greedily the
//!   segment that lowers the largest error most, until `p` are kept. With
//!   `p = 1` and a static force the one piece is the static segment.
//!
//! Between two kept segments `f_a`, `f_c` the error `W - max(f_a, f_c)` is
//! largest where they cross (left of it `W - f_a` grows, right of it `W -
//! f_c` falls), so the largest error over `u` from first to full contact is
//! the largest of one force evaluation per gap. The coast flank is the
//! mirror: its pieces are combined with `min(0, ...)`.

use super::law::{ContactLaw, Flank, Segment, Workspace, static_point};
use crate::error::{Error, Result};
use serde::Serialize;

/// One affine piece `slope u + intercept` of the force, `u` from
/// mid-backlash (m), so the intercept includes the half backlash and the
/// separations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Piece {
    /// Slope, N/m (the sum of the stiffnesses in contact on the segment).
    pub slope_n_per_m: f64,
    /// Value at `u = 0`, N.
    pub intercept_n: f64,
}

impl Piece {
    /// `slope u + intercept`, N.
    pub fn at(&self, u_m: f64) -> f64 {
        self.slope_n_per_m * u_m + self.intercept_n
    }
}

/// The force of `pieces` of `flank` at `u_m` (m): `max(0, max_i piece_i(u))`
/// on the drive flank, `min(0, min_i piece_i(u))` on the coast flank, N.
pub fn piece_force_n(pieces: &[Piece], flank: Flank, u_m: f64) -> f64 {
    match flank {
        Flank::Drive => pieces.iter().fold(0.0, |w, p| w.max(p.at(u_m))),
        Flank::Coast => pieces.iter().fold(0.0, |w, p| w.min(p.at(u_m))),
    }
}

impl ContactLaw {
    /// At most `p` (>= 1) affine pieces of the force of `flank` at `psi`
    /// (module docs) into `out` (cleared first, ascending slope), with
    /// `static_force_n` the static mesh force whose segment must be kept
    /// (signed: >= 0 on the drive flank, <= 0 on the coast flank; `None`:
    /// only the full-contact segment is forced). Returns the largest
    /// absolute force error, N, over `u` from first contact to full contact
    /// (0 when exact; beyond full contact the error is 0 unless `p = 1`
    /// keeps a static segment below it, whose error then grows). Nothing is
    /// allocated once `ws` and `out` have grown; the result is
    /// deterministic. A table with a fixed `p` per row may pad a shorter
    /// row with copies of any of its pieces (the maximum is unchanged);
    /// the coast flank of a drive-loaded stage takes `static_force_n =
    /// None`.
    pub fn pieces_into(
        &self,
        psi: f64,
        flank: Flank,
        p: usize,
        static_force_n: Option<f64>,
        ws: &mut Workspace,
        out: &mut Vec<Piece>,
    ) -> Result<f64> {
        check_request(flank, p, static_force_n)?;
        self.segments_into(psi, flank, ws)?;
        Ok(select(ws, flank, p, static_force_n, out))
    }

    /// [`ContactLaw::pieces_into`] for several requests `(p, static force
    /// N)` of one phase and flank, sorting the contacts once: `outs[i]` and
    /// `errors[i]` are what `pieces_into` gives for `requests[i]`, bit for
    /// bit (the same segments, the same selection). For the piece tables of
    /// several torques (rungs) of one law. `outs` and `errors` must be as
    /// long as `requests`.
    pub fn pieces_many_into(
        &self,
        psi: f64,
        flank: Flank,
        requests: &[(usize, Option<f64>)],
        ws: &mut Workspace,
        outs: &mut [Vec<Piece>],
        errors: &mut [f64],
    ) -> Result<()> {
        let fits = FlankRequests {
            requests,
            outs,
            errors,
        };
        fits.check(flank)?;
        self.segments_into(psi, flank, ws)?;
        fits.select(ws, flank);
        Ok(())
    }

    /// [`ContactLaw::pieces_many_into`] of both flanks at one phase: the
    /// same fits, bit for bit, with the contacts sorted once for both when
    /// the coast flank has the drive flank's separations (no coast
    /// modifications of its own), else once per flank.
    pub fn pieces_flanks_into(
        &self,
        psi: f64,
        drive: FlankRequests<'_>,
        coast: FlankRequests<'_>,
        ws: &mut Workspace,
    ) -> Result<()> {
        drive.check(Flank::Drive)?;
        coast.check(Flank::Coast)?;
        self.segments_into(psi, Flank::Drive, ws)?;
        drive.select(ws, Flank::Drive);
        if !self.flanks_alike() {
            self.segments_into(psi, Flank::Coast, ws)?;
        }
        coast.select(ws, Flank::Coast);
        Ok(())
    }

    /// [`ContactLaw::pieces_into`] with fresh buffers: `(pieces, largest
    /// error N)`.
    pub fn pieces(
        &self,
        psi: f64,
        flank: Flank,
        p: usize,
        static_force_n: Option<f64>,
    ) -> Result<(Vec<Piece>, f64)> {
        let (mut ws, mut out) = (Workspace::default(), Vec::new());
        let e = self.pieces_into(psi, flank, p, static_force_n, &mut ws, &mut out)?;
        Ok((out, e))
    }
}

/// One flank's requests `(p, static force N)` of
/// [`ContactLaw::pieces_flanks_into`] and where their fits go: `outs[i]`
/// and `errors[i]` for `requests[i]` (as long as `requests`).
pub struct FlankRequests<'a> {
    /// Piece counts and static forces, as [`ContactLaw::pieces_into`]'s.
    pub requests: &'a [(usize, Option<f64>)],
    /// The pieces of each request.
    pub outs: &'a mut [Vec<Piece>],
    /// The largest force error of each request, N.
    pub errors: &'a mut [f64],
}

impl FlankRequests<'_> {
    /// The buffer lengths and every request's checks.
    fn check(&self, flank: Flank) -> Result<()> {
        let n = self.requests.len();
        if self.outs.len() != n || self.errors.len() != n {
            return Err(Error::invalid(
                "outs, errors",
                format!("{} / {}", self.outs.len(), self.errors.len()),
                format!("one per request ({n})"),
            ));
        }
        for &(p, w) in self.requests {
            check_request(flank, p, w)?;
        }
        Ok(())
    }

    /// Every request's fit from the segments in `ws`.
    fn select(self, ws: &mut Workspace, flank: Flank) {
        for ((&(p, w), out), e) in self.requests.iter().zip(self.outs).zip(self.errors) {
            *e = select(ws, flank, p, w, out);
        }
    }
}

/// The input checks of [`ContactLaw::pieces_into`].
fn check_request(flank: Flank, p: usize, static_force_n: Option<f64>) -> Result<()> {
    if p == 0 {
        return Err(Error::invalid("p", p, "an integer >= 1"));
    }
    if let Some(w) = static_force_n
        && !(w.is_finite() && w * flank.sign() >= 0.0)
    {
        let side = match flank {
            Flank::Drive => ">= 0 on the drive flank",
            Flank::Coast => "<= 0 on the coast flank",
        };
        return Err(Error::invalid(
            "static_force_n",
            w,
            format!("a finite force (N), {side}"),
        ));
    }
    Ok(())
}

/// The pieces of [`ContactLaw::pieces_into`] from the segments already in
/// `ws` (module docs), into `out`; returns the largest error, N.
fn select(
    ws: &mut Workspace,
    flank: Flank,
    p: usize,
    static_force_n: Option<f64>,
    out: &mut Vec<Piece>,
) -> f64 {
    let segs = &ws.segments;
    let chosen = &mut ws.chosen;
    let m = segs.len();
    chosen.clear();
    let error = if m <= p {
        chosen.extend(0..m);
        0.0
    } else {
        let full = m - 1;
        match static_force_n.map(|w| static_point(segs, w.abs()).0) {
            Some(s) if p == 1 => chosen.push(s),
            Some(s) if s != full => chosen.extend([s, full]),
            _ => chosen.push(full),
        }
        greedy(segs, chosen, p)
    };
    out.clear();
    out.extend(chosen.iter().map(|&i| {
        let s = &segs[i];
        Piece {
            slope_n_per_m: s.slope,
            intercept_n: flank.sign() * s.intercept,
        }
    }));
    error
}

/// Adds segments to the sorted `chosen` (non-empty) greedily until `p` are
/// kept or the error is 0; returns the largest error.
fn greedy(segs: &[Segment], chosen: &mut Vec<usize>, p: usize) -> f64 {
    greedy_scan(segs, chosen, p, true)
}

/// [`greedy`], scanning only the largest gap first when `prune` (the same
/// result as the full scan, see the comment inside; the tests compare).
fn greedy_scan(segs: &[Segment], chosen: &mut Vec<usize>, p: usize, prune: bool) -> f64 {
    loop {
        // Errors of the gaps: before chosen[0], between neighbours, tail.
        let (mut top, mut top_at, mut second) = (0.0, usize::MAX, 0.0);
        for g in 0..=chosen.len() {
            let e = gap_of(segs, chosen, g);
            if e > top {
                second = top;
                top = e;
                top_at = g;
            } else if e > second {
                second = e;
            }
        }
        if chosen.len() >= p || top == 0.0 {
            return top;
        }
        // A candidate outside the largest gap leaves that gap's error: `e >=
        // top`. So when a candidate inside it gets below `top`, the first
        // best of the whole scan lies inside it, and the scan of that gap
        // alone finds the same candidate; otherwise every candidate is
        // scanned, in the same order.
        let lo = if top_at == 0 {
            0
        } else {
            chosen[top_at - 1] + 1
        };
        let hi = chosen.get(top_at).copied().unwrap_or(segs.len());
        let mut best = if prune {
            best_candidate(segs, chosen, lo..hi, top, top_at, second)
        } else {
            (f64::INFINITY, 0, 0)
        };
        if best.0 >= top {
            best = best_candidate(segs, chosen, 0..segs.len(), top, top_at, second);
        }
        chosen.insert(best.2, best.1);
    }
}

/// The candidate segment of `range` (not in `chosen`) whose insertion
/// leaves the smallest largest error, the first one in index order among
/// equals: `(error, segment, gap)`, `(inf, 0, 0)` when the range has none.
/// `top` is the largest gap error (of gap `top_at`), `second` the next.
///
/// A candidate's error is `max(left, right, others)`, `others` the largest
/// error of the gaps it leaves alone; only a candidate below the best so far
/// can replace it, so a candidate whose `others` or `left` already reaches
/// the best is passed over without the rest (the same choice as evaluating
/// every term, [`best_candidate_reference`] in the tests). The crossings of
/// neighbouring candidates lie close together, so each side's segment
/// search starts where the previous candidate's ended ([`gap_error_from`]).
fn best_candidate(
    segs: &[Segment],
    chosen: &[usize],
    range: std::ops::Range<usize>,
    top: f64,
    top_at: usize,
    second: f64,
) -> (f64, usize, usize) {
    let mut best = (f64::INFINITY, 0usize, 0usize);
    let (mut left_hint, mut right_hint) = (0, 0);
    // Gap index of candidate i: chosen entries below i.
    let mut g = chosen.partition_point(|&c| c < range.start);
    for i in range {
        if g < chosen.len() && chosen[g] == i {
            g += 1;
            continue;
        }
        let others = if g == top_at { second } else { top };
        if others >= best.0 {
            continue;
        }
        let left = if g == 0 { None } else { Some(chosen[g - 1]) };
        let l = gap_error_from(segs, left, i, &mut left_hint);
        if l >= best.0 {
            continue;
        }
        let r = if g < chosen.len() {
            gap_error_from(segs, Some(i), chosen[g], &mut right_hint)
        } else {
            tail_error(segs, i)
        };
        let e = l.max(r).max(others);
        if e < best.0 {
            best = (e, i, g);
        }
    }
    best
}

/// [`gap_error`], the segment containing the crossing searched from
/// `hint`, the partition point the previous search of this side found (0
/// before the first), which it then holds: the same segment, so the same
/// bits.
fn gap_error_from(segs: &[Segment], a: Option<usize>, c: usize, hint: &mut usize) -> f64 {
    gap_error_with(segs, a, c, |head, lo, x| {
        *hint = partition_near(head, lo, *hint, x);
        *hint
    })
}

/// The partition point of `segs[lo..]` by `start <= x` (an index in `lo..=
/// segs.len()`, `segs[lo].start <= x` given), searched from `guess`: a few
/// steps either way, then by bisection of what is left. The starts ascend
/// strictly, so the point is the one `partition_point` finds.
fn partition_near(segs: &[Segment], lo: usize, guess: usize, x: f64) -> usize {
    const WALK: usize = 8;
    let n = segs.len();
    let mut k = guess.clamp(lo + 1, n);
    if segs[k - 1].start <= x {
        // The point is at k or beyond.
        for _ in 0..WALK {
            if k == n || segs[k].start > x {
                return k;
            }
            k += 1;
        }
        k + segs[k..].partition_point(|s| s.start <= x)
    } else {
        // The point is below k (and above lo, since segs[lo].start <= x).
        for _ in 0..WALK {
            k -= 1;
            if segs[k - 1].start <= x {
                return k;
            }
        }
        lo + 1 + segs[lo + 1..k].partition_point(|s| s.start <= x)
    }
}

/// Error of gap `g` of `chosen`: `g = 0` before the first kept segment,
/// `g = len` after the last.
fn gap_of(segs: &[Segment], chosen: &[usize], g: usize) -> f64 {
    if g == chosen.len() {
        tail_error(segs, chosen[g - 1])
    } else {
        let left = if g == 0 { None } else { Some(chosen[g - 1]) };
        gap_error(segs, left, chosen[g])
    }
}

/// Largest error between kept line `a` (`None`: the zero line) and kept
/// segment `c > a`, none kept in between: at their crossing.
fn gap_error(segs: &[Segment], a: Option<usize>, c: usize) -> f64 {
    gap_error_with(segs, a, c, |head, lo, x| {
        lo + head[lo..].partition_point(|s| s.start <= x)
    })
}

/// [`gap_error`] with the segment containing the crossing `x` found by
/// `find(&segs[..=c], lo, x)`: the partition point of `segs[lo..=c]` by
/// `start <= x`, as an index into `segs`.
fn gap_error_with(
    segs: &[Segment],
    a: Option<usize>,
    c: usize,
    find: impl FnOnce(&[Segment], usize, f64) -> usize,
) -> f64 {
    let lo_index = a.map_or(0, |a| a + 1);
    if lo_index == c {
        return 0.0; // adjacent: they meet on the breakpoint
    }
    let (sa, ia) = a.map_or((0.0, 0.0), |a| (segs[a].slope, segs[a].intercept));
    let (sc, ic) = (segs[c].slope, segs[c].intercept);
    let x = ((ia - ic) / (sc - sa)).clamp(segs[lo_index].start, segs[c].start);
    // `x` lies in [start(lo_index), start(c)] and the starts ascend, so the
    // segment containing it is found among lo_index..=c.
    let w = if x >= segs[lo_index].start && x <= segs[c].start {
        let k = find(&segs[..=c], lo_index, x);
        segs[k - 1].slope * x + segs[k - 1].intercept
    } else {
        force_at(segs, x)
    };
    (w - (sa * x + ia).max(sc * x + ic)).max(0.0)
}

/// Largest error beyond the last kept segment `c`: at full contact.
fn tail_error(segs: &[Segment], c: usize) -> f64 {
    let last = segs.len() - 1;
    if c == last {
        return 0.0;
    }
    let x = segs[last].start;
    (segs[last].force_at_start - (segs[c].slope * x + segs[c].intercept)).max(0.0)
}

/// The exact force magnitude at approach `v` from the segments, N.
fn force_at(segs: &[Segment], v: f64) -> f64 {
    match segs.partition_point(|s| s.start <= v) {
        0 => 0.0,
        k => segs[k - 1].slope * v + segs[k - 1].intercept,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::tests::helical_law;

    /// `f(psi, segments)` at the phases `k / n` of the helical, relieved
    /// law, both flanks, where they have at least `min` segments.
    fn each_phase(n: usize, min: usize, mut f: impl FnMut(f64, &[Segment])) {
        let law = helical_law();
        let mut ws = Workspace::default();
        for k in 0..n {
            let psi = k as f64 / n as f64;
            for flank in [Flank::Drive, Flank::Coast] {
                law.segments_into(psi, flank, &mut ws).unwrap();
                if ws.segments.len() >= min {
                    f(psi, &ws.segments);
                }
            }
        }
    }

    /// [`best_candidate`] as first written: every term of every candidate,
    /// each crossing's segment by bisection ([`gap_error`]).
    fn best_candidate_reference(
        segs: &[Segment],
        chosen: &[usize],
        range: std::ops::Range<usize>,
        top: f64,
        top_at: usize,
        second: f64,
    ) -> (f64, usize, usize) {
        let mut best = (f64::INFINITY, 0usize, 0usize);
        let mut g = chosen.partition_point(|&c| c < range.start);
        for i in range {
            if g < chosen.len() && chosen[g] == i {
                g += 1;
                continue;
            }
            let left = if g == 0 { None } else { Some(chosen[g - 1]) };
            let new = if g < chosen.len() {
                gap_error(segs, left, i).max(gap_error(segs, Some(i), chosen[g]))
            } else {
                gap_error(segs, left, i).max(tail_error(segs, i))
            };
            let others = if g == top_at { second } else { top };
            let e = new.max(others);
            if e < best.0 {
                best = (e, i, g);
            }
        }
        best
    }

    #[test]
    fn the_candidate_scan_is_the_reference_scan() {
        // Every phase of a helical, relieved law, both flanks, kept sets of
        // 1-4 segments at spread positions, every gap as the largest and the
        // whole range: the same candidate, error and gap, to the bit.
        let mut compared = 0;
        each_phase(200, 4, |psi, segs| {
            let m = segs.len();
            for kept in 1..=4usize.min(m - 1) {
                let mut chosen: Vec<usize> = (1..=kept).map(|j| j * (m - 1) / kept).collect();
                chosen.dedup();
                let errs: Vec<f64> = (0..=chosen.len())
                    .map(|g| gap_of(segs, &chosen, g))
                    .collect();
                for top_at in 0..errs.len() {
                    let top = errs[top_at];
                    let second = errs
                        .iter()
                        .enumerate()
                        .filter(|&(g, _)| g != top_at)
                        .map(|(_, &e)| e)
                        .fold(0.0, f64::max);
                    let lo = if top_at == 0 {
                        0
                    } else {
                        chosen[top_at - 1] + 1
                    };
                    let hi = chosen.get(top_at).copied().unwrap_or(m);
                    for range in [lo..hi, 0..m] {
                        let a = best_candidate(segs, &chosen, range.clone(), top, top_at, second);
                        let b = best_candidate_reference(segs, &chosen, range, top, top_at, second);
                        assert_eq!(
                            (a.0.to_bits(), a.1, a.2),
                            (b.0.to_bits(), b.1, b.2),
                            "psi {psi}"
                        );
                        compared += 1;
                    }
                }
            }
        });
        assert!(compared > 2000, "{compared}");
    }

    #[test]
    fn the_near_partition_is_the_partition_point() {
        let law = helical_law();
        let mut ws = Workspace::default();
        law.segments_into(0.3, Flank::Drive, &mut ws).unwrap();
        let segs = &ws.segments;
        let m = segs.len();
        assert!(m > 20, "{m}");
        for lo in [0, 1, m / 2, m - 2] {
            for j in lo..m {
                // Between starts, on a start, beyond the last.
                for x in [
                    segs[j].start,
                    0.5 * (segs[j].start + segs.get(j + 1).map_or(1.0, |s| s.start)),
                ] {
                    let want = lo + segs[lo..].partition_point(|s| s.start <= x);
                    for guess in [0, lo, lo + 1, j, j + 1, (j + 9).min(m), m, m + 5] {
                        assert_eq!(
                            partition_near(segs, lo, guess, x),
                            want,
                            "lo {lo} j {j} guess {guess}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn the_pruned_greedy_is_the_full_scan() {
        // Every phase of a helical, relieved law, both flanks, 2-6 pieces,
        // from the forced segments `pieces_into` starts with.
        let mut compared = 0;
        each_phase(400, 3, |psi, segs| {
            for p in 2..=6 {
                let start = vec![segs.len() / 3, segs.len() - 1];
                let (mut a, mut b) = (start.clone(), start);
                let ea = greedy_scan(segs, &mut a, p, true);
                let eb = greedy_scan(segs, &mut b, p, false);
                assert_eq!((a, ea.to_bits()), (b, eb.to_bits()), "psi {psi} p {p}");
                compared += 1;
            }
        });
        assert!(compared > 1000, "{compared}");
    }
}
