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
//! contraction or reassociation flags). The compare-selects map onto
//! `vmaxpd` / `vminpd`, whose result is the *second* operand unless the
//! first is strictly greater (smaller), NaN and signed zeros included:
//! `max(a, b) = if a > b { a } else { b }`, which is what the scalar code
//! writes. `tests/lanes.rs` asserts bit identity with the scalar path.

use core::arch::x86_64::{
    __m512d, __m512i, _CMP_LE_OQ, _CMP_LT_OQ, _mm512_abs_pd, _mm512_add_pd, _mm512_cmp_pd_mask,
    _mm512_div_pd, _mm512_loadu_epi64, _mm512_loadu_pd, _mm512_mask_add_epi64, _mm512_max_pd,
    _mm512_min_pd, _mm512_mul_pd, _mm512_set1_epi64, _mm512_set1_pd, _mm512_setzero_pd,
    _mm512_storeu_epi64, _mm512_storeu_pd, _mm512_sub_pd,
};

use super::{LaneMoments, LaneRunner, LaneSums};
use crate::model::Coefficients;

/// Row of 8 lanes from memory. `L` must be 8 (checked by the caller).
#[inline]
#[target_feature(enable = "avx512f")]
fn ld<const L: usize>(row: &[f64; L]) -> __m512d {
    debug_assert_eq!(L, 8);
    // SAFETY: `row` holds `L` = 8 readable f64.
    unsafe { _mm512_loadu_pd(row.as_ptr()) }
}

/// Store a row of 8 lanes.
#[inline]
#[target_feature(enable = "avx512f")]
fn st<const L: usize>(row: &mut [f64; L], v: __m512d) {
    debug_assert_eq!(L, 8);
    // SAFETY: `row` holds `L` = 8 writable f64.
    unsafe { _mm512_storeu_pd(row.as_mut_ptr(), v) }
}

/// `(cond) as u64` added to a row of 8 counters, `cond` a compare mask.
#[inline]
#[target_feature(enable = "avx512f")]
fn count<const L: usize>(row: &mut [u64; L], cond: u8) {
    debug_assert_eq!(L, 8);
    // SAFETY: `row` holds `L` = 8 readable and writable u64.
    unsafe {
        let p = row.as_mut_ptr().cast::<i64>();
        let v: __m512i = _mm512_loadu_epi64(p);
        _mm512_storeu_epi64(p, _mm512_mask_add_epi64(v, cond, v, _mm512_set1_epi64(1)));
    }
}

/// `model::backlash` per lane: `(if up > 0 { up } else { 0 }) + (if lo < 0
/// { lo } else { 0 })`.
#[inline]
#[target_feature(enable = "avx512f")]
fn backlash(q: __m512d, b: __m512d) -> __m512d {
    let zero = _mm512_setzero_pd();
    let up = _mm512_sub_pd(q, b);
    let lo = _mm512_add_pd(q, b);
    _mm512_add_pd(_mm512_max_pd(up, zero), _mm512_min_pd(lo, zero))
}

/// The coefficients of `model::derivative_lanes`, broadcast.
struct Splat {
    c11: __m512d,
    c13: __m512d,
    k13: __m512d,
    c22: __m512d,
    c23: __m512d,
    k23: __m512d,
    c33: __m512d,
    k33: __m512d,
    c31: __m512d,
    c32: __m512d,
    b: [__m512d; 2],
}

impl Splat {
    #[inline]
    #[target_feature(enable = "avx512f")]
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
            k33: s(c.k33),
            c31: s(c.c31),
            c32: s(c.c32),
            b: [s(c.backlash[0]), s(c.backlash[1])],
        }
    }
}

/// `model::derivative_lanes` for 8 lanes, operation for operation.
#[inline]
#[target_feature(enable = "avx512f")]
fn derivative<const L: usize>(c: &Splat, y: &[__m512d; 6], ex: &[[f64; L]; 8]) -> [__m512d; 6] {
    let (add, sub, mul) = (_mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd);
    let f1 = backlash(y[0], c.b[0]);
    let f2 = backlash(y[1], c.b[1]);
    let shaft1 = add(mul(c.c13, y[5]), mul(c.k13, y[2]));
    let shaft2 = add(mul(c.c23, y[5]), mul(c.k23, y[2]));
    // ex2 + shaft1 - c11 q1' - ex0 f1
    let d3 = sub(
        sub(add(ld(&ex[2]), shaft1), mul(c.c11, y[3])),
        mul(ld(&ex[0]), f1),
    );
    // ex5 + shaft2 - c22 q2' - ex3 f2
    let d4 = sub(
        sub(add(ld(&ex[5]), shaft2), mul(c.c22, y[4])),
        mul(ld(&ex[3]), f2),
    );
    // c31 q1' + ex1 f1 + c32 q2' + ex4 f2 - c33 q3' - k33 q3
    let d5 = sub(
        sub(
            add(
                add(add(mul(c.c31, y[3]), mul(ld(&ex[1]), f1)), mul(c.c32, y[4])),
                mul(ld(&ex[4]), f2),
            ),
            mul(c.c33, y[5]),
        ),
        mul(c.k33, y[2]),
    );
    [y[3], y[4], y[5], d3, d4, d5]
}

/// `y + a k`, state by state.
#[inline]
#[target_feature(enable = "avx512f")]
fn axpy(y: &[__m512d; 6], a: __m512d, k: &[__m512d; 6]) -> [__m512d; 6] {
    core::array::from_fn(|i| _mm512_add_pd(y[i], _mm512_mul_pd(a, k[i])))
}

/// `LaneMoments::push` for 8 lanes.
#[inline]
#[target_feature(enable = "avx512f")]
fn push<const N: usize, const L: usize>(m: &mut LaneMoments<N, L>, y: &[__m512d; N]) {
    for i in 0..N {
        let x = y[i];
        let d = _mm512_sub_pd(x, ld(&m.shift[i]));
        let sum = _mm512_add_pd(ld(&m.sum[i]), d);
        let sum_sq = _mm512_add_pd(ld(&m.sum_sq[i]), _mm512_mul_pd(d, d));
        // `if x < lo { x } else { lo }` and `if x > hi { x } else { hi }`.
        let lo = _mm512_min_pd(x, ld(&m.lo[i]));
        let hi = _mm512_max_pd(x, ld(&m.hi[i]));
        st(&mut m.sum[i], sum);
        st(&mut m.sum_sq[i], sum_sq);
        st(&mut m.lo[i], lo);
        st(&mut m.hi[i], hi);
    }
}

/// `LaneSums::observe` for 8 lanes.
#[inline]
#[target_feature(enable = "avx512f")]
fn observe<const L: usize>(s: &mut LaneSums<L>, y: &[__m512d; 6], ex: &[[f64; L]; 8]) {
    let (add, sub, mul, div) = (_mm512_add_pd, _mm512_sub_pd, _mm512_mul_pd, _mm512_div_pd);
    let splat = |x: f64| _mm512_set1_pd(x);
    push(&mut s.states, y);
    let b = s.obs.backlash;
    for g in 0..2 {
        // `(|y| <= b) as u64` and `(y < -b) as u64`: ordered compares, false
        // for NaN like the scalar ones.
        let near = _mm512_cmp_pd_mask::<_CMP_LE_OQ>(_mm512_abs_pd(y[g]), splat(b[g]));
        count(&mut s.sep[g], near);
        let behind = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(y[g], splat(-b[g]));
        count(&mut s.back[g], behind);
    }
    // ex6 f(q1) + dw1 q1', ex7 f(q2) + dw2 q2'
    let w = [
        add(
            mul(ld(&ex[6]), backlash(y[0], splat(b[0]))),
            mul(splat(s.obs.dw[0]), y[3]),
        ),
        add(
            mul(ld(&ex[7]), backlash(y[1], splat(b[1]))),
            mul(splat(s.obs.dw[1]), y[4]),
        ),
    ];
    // q1 + (ex2 - F1) / Omega1^2, q2 + (ex5 - F2) / Omega2^2
    let k = [
        add(
            y[0],
            div(
                sub(ld(&ex[2]), splat(s.obs.load[0])),
                splat(s.obs.omega_sq[0]),
            ),
        ),
        add(
            y[1],
            div(
                sub(ld(&ex[5]), splat(s.obs.load[1])),
                splat(s.obs.omega_sq[1]),
            ),
        ),
    ];
    push(&mut s.forces, &w);
    push(&mut s.dte, &k);
}

/// `lanes::advance` for 8 lanes: `n` RK4 steps (`response::step` per lane),
/// observing each into `sums` when `OBSERVE`.
///
/// # Safety
/// The CPU must support AVX-512F, and `L` must be 8.
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn advance<const L: usize, const OBSERVE: bool>(
    r: &mut LaneRunner<'_, L>,
    n: u64,
    sums: &mut LaneSums<L>,
) {
    assert_eq!(L, 8, "the AVX-512F kernel holds 8 lanes");
    let (add, mul) = (_mm512_add_pd, _mm512_mul_pd);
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
    for _ in 0..n {
        let mut j1 = j + 2;
        if j1 >= len {
            j1 -= len;
        }
        let (ex0, exh, ex1) = (&r.table[j], &r.table[j + 1], &r.table[j1]);
        let k1 = derivative(&c, &y, ex0);
        let k2 = derivative(&c, &axpy(&y, half_h, &k1), exh);
        let k3 = derivative(&c, &axpy(&y, half_h, &k2), exh);
        let k4 = derivative(&c, &axpy(&y, full_h, &k3), ex1);
        for i in 0..6 {
            // `y += h6 * (k1 + 2 (k2 + k3) + k4)`.
            let s = add(add(k1[i], mul(two, add(k2[i], k3[i]))), k4[i]);
            y[i] = add(y[i], mul(h6, s));
        }
        j = j1;
        if OBSERVE {
            observe(sums, &y, &r.table[j1]);
        }
    }
    for i in 0..6 {
        st(&mut r.y[i], y[i]);
    }
    r.j = j;
}
