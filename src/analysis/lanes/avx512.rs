//! The 8-lane kernel written with AVX-512F intrinsics: one `zmm` register
//! per state, one instruction per scalar operation.
//!
//! Why by hand: compiled from the generic lane code with AVX-512F enabled,
//! LLVM vectorised the loops over states (stride 8 lanes) with masked
//! gathers and scatters instead of the loops over lanes, which made the
//! 8-lane kernel four times slower than the AVX2 one on an AMD Zen 5 core
//! (BENCHMARKS.md, issue 10, third step). Here every vector holds one state
//! of the 8 lanes, so there is nothing left for the vectoriser to choose.
//!
//! Exact: each intrinsic is the IEEE operation of the scalar expression it
//! replaces, in the scalar path's order (`_mm512_add_pd` etc. carry no
//! contraction or reassociation flags; `_mm512_fmadd_pd` is the scalar
//! `mul_add`, `_mm512_fnmadd_pd(a, b, c)` the scalar `(-a).mul_add(b, c)`,
//! both one rounding of the exact value). The compare-selects map onto
//! `vmaxpd` / `vminpd`, whose result is the *second* operand unless the
//! first is strictly greater (smaller), NaN and signed zeros included:
//! `max(a, b) = if a > b { a } else { b }`, which is what the scalar code
//! writes. `tests/lanes.rs` asserts bit identity with the scalar path.

use core::arch::x86_64::{
    __m512d, __m512i, _CMP_LE_OQ, _CMP_LT_OQ, _mm512_abs_pd, _mm512_add_pd, _mm512_cmp_pd_mask,
    _mm512_fmadd_pd, _mm512_fnmadd_pd, _mm512_loadu_epi64, _mm512_loadu_pd, _mm512_mask_add_epi64,
    _mm512_max_pd, _mm512_min_pd, _mm512_mul_pd, _mm512_set1_epi64, _mm512_set1_pd,
    _mm512_setzero_pd, _mm512_storeu_epi64, _mm512_storeu_pd, _mm512_sub_pd,
};

use super::{LaneMoments, LaneRunner, LaneSums, OBSERVE_BLOCK};
use crate::model::Coefficients;
use crate::model::Excitation;
use crate::model::pieces::{PieceLanes, PieceRow};
use crate::model::row::TableRow;

/// Row of 8 lanes from memory. `L` must be 8 (checked by the caller).
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn ld<const L: usize>(row: &[f64; L]) -> __m512d {
    debug_assert_eq!(L, 8);
    // SAFETY: `row` holds `L` = 8 readable f64.
    unsafe { _mm512_loadu_pd(row.as_ptr()) }
}

/// Store a row of 8 lanes.
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn st<const L: usize>(row: &mut [f64; L], v: __m512d) {
    debug_assert_eq!(L, 8);
    // SAFETY: `row` holds `L` = 8 writable f64.
    unsafe { _mm512_storeu_pd(row.as_mut_ptr(), v) }
}

/// `model::backlash` per lane: `q - max(-b, min(b, q))`, each
/// `_mm512_min_pd(a, x)`/`_mm512_max_pd(a, x)` the scalar compare-select
/// `if x > a { a } else { x }`/`if x < a { a } else { x }` (the second
/// operand when either is NaN, as the scalar select).
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn backlash(q: __m512d, b: __m512d, neg_b: __m512d) -> __m512d {
    _mm512_sub_pd(q, _mm512_max_pd(neg_b, _mm512_min_pd(b, q)))
}

/// The coefficients of `model::derivative_lanes`, broadcast.
pub(super) struct Splat {
    c11: __m512d,
    c13: __m512d,
    k13: __m512d,
    c22: __m512d,
    c23: __m512d,
    k23: __m512d,
    c33: __m512d,
    neg_k33: __m512d,
    c31: __m512d,
    c32: __m512d,
    k11: __m512d,
    k22: __m512d,
    k31: __m512d,
    k32: __m512d,
    b: [__m512d; 2],
    neg_b: [__m512d; 2],
}

impl Splat {
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    fn new(c: &Coefficients) -> Splat {
        let s = |x: f64| _mm512_set1_pd(x);
        Splat {
            c11: s(c.c11),
            c13: s(c.c13),
            k13: s(c.k13),
            c22: s(c.c22),
            c23: s(c.c23),
            k23: s(c.k23),
            c33: s(c.c33),
            neg_k33: s(-c.k33),
            c31: s(c.c31),
            c32: s(c.c32),
            k11: s(c.k11),
            k22: s(c.k22),
            k31: s(c.k31),
            k32: s(c.k32),
            b: [s(c.backlash[0]), s(c.backlash[1])],
            neg_b: [s(-c.backlash[0]), s(-c.backlash[1])],
        }
    }
}

/// `model::derivative_lanes` for 8 lanes, operation for operation (the
/// fused order of `model::derivative`).
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn derivative<const L: usize>(c: &Splat, y: &[__m512d; 6], ex: &[[f64; L]; 8]) -> [__m512d; 6] {
    let (mul, fma, fnma) = (_mm512_mul_pd, _mm512_fmadd_pd, _mm512_fnmadd_pd);
    let f1 = backlash(y[0], c.b[0], c.neg_b[0]);
    let f2 = backlash(y[1], c.b[1], c.neg_b[1]);
    // fma(c13, q3', fma(-c11, q1', fma(-ex0, f1, fma(k13, q3, ex2))))
    let d3 = fma(
        c.c13,
        y[5],
        fnma(
            c.c11,
            y[3],
            fnma(ld(&ex[0]), f1, fma(c.k13, y[2], ld(&ex[2]))),
        ),
    );
    let d4 = fma(
        c.c23,
        y[5],
        fnma(
            c.c22,
            y[4],
            fnma(ld(&ex[3]), f2, fma(c.k23, y[2], ld(&ex[5]))),
        ),
    );
    // fma(-c33, q3', fma(c32, q2', fma(c31, q1', fma(ex4, f2, fma(ex1, f1, -k33 q3)))))
    let d5 = mul(c.neg_k33, y[2]);
    let d5 = fma(ld(&ex[1]), f1, d5);
    let d5 = fma(ld(&ex[4]), f2, d5);
    let d5 = fma(c.c31, y[3], d5);
    let d5 = fma(c.c32, y[4], d5);
    let d5 = fnma(c.c33, y[5], d5);
    [y[3], y[4], y[5], d3, d4, d5]
}

/// A table row the AVX-512F kernel runs: its derivative and its elastic
/// mesh force in `zmm` registers, operation for operation the scalar
/// row's ([`TableRow`]).
pub(super) trait Avx512Row: TableRow {
    /// `TableRow::derivative_lanes` for 8 lanes.
    ///
    /// # Safety
    /// The CPU must support AVX-512F and FMA; `L` must be 8.
    unsafe fn derivative_zmm<const L: usize>(
        c: &Splat,
        y: &[__m512d; 6],
        rows: &Self::Lanes<L>,
    ) -> [__m512d; 6];

    /// `TableRow::elastic_lanes` of stage `g` for 8 lanes.
    ///
    /// # Safety
    /// As [`Avx512Row::derivative`].
    unsafe fn elastic_zmm<const L: usize>(
        c: &Splat,
        g: usize,
        q: __m512d,
        rows: &Self::Lanes<L>,
    ) -> __m512d;
}

impl Avx512Row for Excitation {
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn derivative_zmm<const L: usize>(
        c: &Splat,
        y: &[__m512d; 6],
        rows: &[[f64; L]; 8],
    ) -> [__m512d; 6] {
        derivative(c, y, rows)
    }

    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn elastic_zmm<const L: usize>(
        c: &Splat,
        g: usize,
        q: __m512d,
        rows: &[[f64; L]; 8],
    ) -> __m512d {
        _mm512_mul_pd(ld(&rows[6 + g]), backlash(q, c.b[g], c.neg_b[g]))
    }
}

/// `PieceRow::force` of stage `g` for 8 lanes: the drive pieces' maximum
/// with 0 plus the coast pieces' minimum with 0 (`vmaxpd(t, d)` is the
/// scalar `if t > d { t } else { d }`, `vminpd` likewise).
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn piece_force<const P: usize, const Q: usize, const L: usize>(
    rows: &PieceLanes<P, Q, L>,
    g: usize,
    q: __m512d,
) -> __m512d {
    let mut d = _mm512_setzero_pd();
    let mut e = _mm512_setzero_pd();
    if g == 0 {
        // Stage 1: every lane's pieces are the same, broadcast.
        for p in &rows.drive1 {
            let t = _mm512_fmadd_pd(_mm512_set1_pd(p[0]), q, _mm512_set1_pd(p[1]));
            d = _mm512_max_pd(t, d);
        }
        for p in &rows.coast1 {
            let t = _mm512_fmadd_pd(_mm512_set1_pd(p[0]), q, _mm512_set1_pd(p[1]));
            e = _mm512_min_pd(t, e);
        }
    } else {
        for p in &rows.drive2 {
            let t = _mm512_fmadd_pd(ld(&p[0]), q, ld(&p[1]));
            d = _mm512_max_pd(t, d);
        }
        for p in &rows.coast2 {
            let t = _mm512_fmadd_pd(ld(&p[0]), q, ld(&p[1]));
            e = _mm512_min_pd(t, e);
        }
    }
    _mm512_add_pd(d, e)
}

impl<const P: usize, const Q: usize> Avx512Row for PieceRow<P, Q> {
    /// `model::derivative_pieces` for 8 lanes, in its fused order.
    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn derivative_zmm<const L: usize>(
        c: &Splat,
        y: &[__m512d; 6],
        rows: &PieceLanes<P, Q, L>,
    ) -> [__m512d; 6] {
        let (mul, fma, fnma) = (_mm512_mul_pd, _mm512_fmadd_pd, _mm512_fnmadd_pd);
        let w1 = piece_force(rows, 0, y[0]);
        let w2 = piece_force(rows, 1, y[1]);
        let d3 = fma(
            c.c13,
            y[5],
            fnma(
                c.c11,
                y[3],
                fnma(c.k11, w1, fma(c.k13, y[2], _mm512_set1_pd(rows.load[0]))),
            ),
        );
        let d4 = fma(
            c.c23,
            y[5],
            fnma(
                c.c22,
                y[4],
                fnma(c.k22, w2, fma(c.k23, y[2], _mm512_set1_pd(rows.load[1]))),
            ),
        );
        let d5 = mul(c.neg_k33, y[2]);
        let d5 = fma(c.k31, w1, d5);
        let d5 = fma(c.k32, w2, d5);
        let d5 = fma(c.c31, y[3], d5);
        let d5 = fma(c.c32, y[4], d5);
        let d5 = fnma(c.c33, y[5], d5);
        [y[3], y[4], y[5], d3, d4, d5]
    }

    #[inline]
    #[target_feature(enable = "avx512f,fma")]
    unsafe fn elastic_zmm<const L: usize>(
        _c: &Splat,
        g: usize,
        q: __m512d,
        rows: &PieceLanes<P, Q, L>,
    ) -> __m512d {
        piece_force(rows, g, q)
    }
}

/// `fma(a, k, y)`, state by state.
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn axpy(y: &[__m512d; 6], a: __m512d, k: &[__m512d; 6]) -> [__m512d; 6] {
    core::array::from_fn(|i| _mm512_fmadd_pd(a, k[i], y[i]))
}

/// `LaneMoments::push` of quantity `i` for the `n` values `x(t)`, `t` in
/// order: the moments stay in registers over the block, and every lane
/// sees the scalar path's operations on its values in the scalar order.
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn push_block<const N: usize, const L: usize>(
    m: &mut LaneMoments<N, L>,
    i: usize,
    n: usize,
    x: impl Fn(usize) -> __m512d,
) {
    let shift = ld(&m.shift[i]);
    let (mut sum, mut sum_sq) = (ld(&m.sum[i]), ld(&m.sum_sq[i]));
    let (mut lo, mut hi) = (ld(&m.lo[i]), ld(&m.hi[i]));
    for t in 0..n {
        let x = x(t);
        let d = _mm512_sub_pd(x, shift);
        sum = _mm512_add_pd(sum, d);
        sum_sq = _mm512_fmadd_pd(d, d, sum_sq);
        // `if x < lo { x } else { lo }` and `if x > hi { x } else { hi }`.
        lo = _mm512_min_pd(x, lo);
        hi = _mm512_max_pd(x, hi);
    }
    st(&mut m.sum[i], sum);
    st(&mut m.sum_sq[i], sum_sq);
    st(&mut m.lo[i], lo);
    st(&mut m.hi[i], hi);
}

/// `LaneSums::observe` for 8 lanes over a block of steps: `ys[t]` is the
/// state after step `t`, which ended at excitation row `table[rows[t]]`.
/// Each quantity takes the block in step order (its own pass, its moments
/// in registers), so every lane's sums see the scalar path's operations in
/// its order; the quantities are independent of one another.
#[inline]
#[target_feature(enable = "avx512f,fma")]
fn observe_block<R: Avx512Row, const L: usize>(
    s: &mut LaneSums<L>,
    c: &Splat,
    ys: &[[__m512d; 6]],
    rows: &[usize],
    table: &[R::Lanes<L>],
    imposed: &[[[f64; L]; 2]],
) {
    let (add, mul) = (_mm512_add_pd, _mm512_mul_pd);
    let splat = |x: f64| _mm512_set1_pd(x);
    let n = ys.len();
    debug_assert_eq!(rows.len(), n);
    for i in 0..6 {
        push_block(&mut s.states, i, n, |t| ys[t][i]);
    }
    let b = s.obs.backlash;
    for g in 0..2 {
        // `(|y| <= b) as u64` and `(y < -b) as u64`: ordered compares, false
        // for NaN like the scalar ones.
        let (bg, minus_bg) = (splat(b[g]), splat(-b[g]));
        let one = _mm512_set1_epi64(1);
        // SAFETY: the rows hold 8 readable and writable u64.
        let (sep_p, back_p) = (
            s.sep[g].as_mut_ptr().cast::<i64>(),
            s.back[g].as_mut_ptr().cast::<i64>(),
        );
        let (mut sep, mut back): (__m512i, __m512i) =
            unsafe { (_mm512_loadu_epi64(sep_p), _mm512_loadu_epi64(back_p)) };
        for y in ys {
            let near = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(_mm512_abs_pd(y[g]), bg);
            sep = _mm512_mask_add_epi64(sep, near, sep, one);
            let behind = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(y[g], minus_bg);
            back = _mm512_mask_add_epi64(back, behind, back, one);
        }
        // SAFETY: as above.
        unsafe {
            _mm512_storeu_epi64(sep_p, sep);
            _mm512_storeu_epi64(back_p, back);
        }
    }
    // The block's values first: w1(q1) + dw1 q1', w2(q2) + dw2 q2' (w = ex6
    // f(q1) for the smooth law), and q1 + (ex2 - F1) / Omega1^2, q2 + (ex5 -
    // F2) / Omega2^2, the quotients from the runner's table of them.
    let dw = [splat(s.obs.dw[0]), splat(s.obs.dw[1])];
    let mut v = [[_mm512_setzero_pd(); 4]; OBSERVE_BLOCK];
    for (t, vt) in v.iter_mut().enumerate().take(n) {
        let y = &ys[t];
        for g in 0..2 {
            // SAFETY: this function's target features are the kernel's.
            let e = unsafe { R::elastic_zmm(c, g, y[g], &table[rows[t]]) };
            vt[2 + g] = add(e, mul(dw[g], y[3 + g]));
            vt[g] = add(y[g], ld(&imposed[rows[t]][g]));
        }
    }
    for g in 0..2 {
        push_block(&mut s.forces, g, n, |t| v[t][2 + g]);
        push_block(&mut s.dte, g, n, |t| v[t][g]);
    }
    if let Some(sums) = s.rows.as_mut() {
        for t in 0..n {
            let row = &mut sums[rows[t] / 2];
            for (q, x) in row.iter_mut().zip(&v[t]) {
                st(q, add(ld(q), *x));
            }
        }
    }
}

/// `lanes::advance` for 8 lanes: `n` RK4 steps (`response::step` per lane),
/// observing each into `sums` when `OBSERVE`.
///
/// # Safety
/// The CPU must support AVX-512F and FMA, and `L` must be 8.
#[target_feature(enable = "avx512f,fma")]
pub(super) unsafe fn advance<R: Avx512Row, const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, R, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    assert_eq!(L, 8, "the AVX-512F kernel holds 8 lanes");
    let (add, fma) = (_mm512_add_pd, _mm512_fmadd_pd);
    let c = Splat::new(&r.c);
    let h = r.h;
    // The scalar step's factors, computed as it computes them.
    let half_h = _mm512_set1_pd(0.5 * h);
    let full_h = _mm512_set1_pd(h);
    let h6 = _mm512_set1_pd(h / 6.0);
    let two = _mm512_set1_pd(2.0);
    let len = r.table.len();
    let mut y: [__m512d; 6] = core::array::from_fn(|i| ld(&r.y[i]));
    let mut j = r.j;
    let step = |y: &mut [__m512d; 6], j: &mut usize| {
        let mut j1 = *j + 2;
        if j1 >= len {
            j1 -= len;
        }
        let (ex0, exh, ex1) = (&r.table[*j], &r.table[*j + 1], &r.table[j1]);
        // SAFETY: this kernel's target features are the derivative's.
        let k1 = unsafe { R::derivative_zmm(&c, y, ex0) };
        let k2 = unsafe { R::derivative_zmm(&c, &axpy(y, half_h, &k1), exh) };
        let k3 = unsafe { R::derivative_zmm(&c, &axpy(y, half_h, &k2), exh) };
        let k4 = unsafe { R::derivative_zmm(&c, &axpy(y, full_h, &k3), ex1) };
        for i in 0..6 {
            // `y = fma(h6, fma(2, k2 + k3, k1) + k4, y)`.
            let s = add(fma(two, add(k2[i], k3[i]), k1[i]), k4[i]);
            y[i] = fma(h6, s, y[i]);
        }
        *j = j1;
    };
    if OBSERVE {
        // The window: blocks of steps, their states kept, then observed
        // (the observation does not feed back into the steps).
        let mut ys = [[_mm512_setzero_pd(); 6]; OBSERVE_BLOCK];
        let mut rows = [0usize; OBSERVE_BLOCK];
        let mut left = n;
        while left > 0 {
            let m = left.min(OBSERVE_BLOCK as u64) as usize;
            for t in 0..m {
                step(&mut y, &mut j);
                ys[t] = y;
                rows[t] = j;
            }
            observe_block::<R, L>(sums, &c, &ys[..m], &rows[..m], r.table, r.imposed);
            left -= m as u64;
        }
    } else {
        for _ in 0..n {
            step(&mut y, &mut j);
        }
    }
    for i in 0..6 {
        st(&mut r.y[i], y[i]);
    }
    r.j = j;
}
