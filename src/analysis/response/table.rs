//! The table of a run: one row per half step over one system period, for
//! the smooth law ([`Excitation`]: stiffness shapes, loads and imposed
//! errors) or the contact law ([`PieceRow`]: the force pieces at each
//! stage's phase, and the loads).

use super::Plan;
use crate::model::pieces::{PieceLaw, PieceRow};
use crate::model::row::TableRow;
use crate::model::{Excitation, GearTrain};
use std::f64::consts::PI;

/// A table row the integrators can build for a train (docs/model.md
/// section 10).
pub(crate) trait Tabulated: TableRow {
    /// What the phasings of one speed share (the stage-1 rows).
    type Shared: Send + Sync;

    /// The shared part for `train` and `plan`.
    fn shared(train: &GearTrain, plan: &Plan) -> Self::Shared;

    /// The rows of one system period at `(omega1, phi2)` in order, handed
    /// to `sink(j, row)`.
    fn rows(
        train: &GearTrain,
        omega1: f64,
        phi2: f64,
        plan: &Plan,
        shared: &Self::Shared,
        sink: impl FnMut(usize, Self),
    );

    /// The whole table.
    fn table(train: &GearTrain, omega1: f64, phi2: f64, plan: &Plan) -> Vec<Self> {
        let mut out = Vec::with_capacity(2 * plan.n_p as usize * plan.sys_tp as usize);
        Self::rows(
            train,
            omega1,
            phi2,
            plan,
            &Self::shared(train, plan),
            |_, row| out.push(row),
        );
        out
    }
}

impl Tabulated for Excitation {
    type Shared = Stage1Grid;

    fn shared(train: &GearTrain, plan: &Plan) -> Stage1Grid {
        Stage1Grid::new(train, plan)
    }

    fn rows(
        train: &GearTrain,
        omega1: f64,
        phi2: f64,
        plan: &Plan,
        shared: &Stage1Grid,
        sink: impl FnMut(usize, Self),
    ) {
        excitation_rows(train, omega1, phi2, plan, shared, sink)
    }
}

/// The contact law of a train that runs it.
fn law_of(train: &GearTrain) -> &PieceLaw {
    train
        .law
        .as_deref()
        .expect("a piece table is built only for a train with a contact law")
}

impl<const P: usize, const Q: usize> Tabulated for PieceRow<P, Q> {
    /// The stage-1 grid indices of the half steps of one mesh period.
    type Shared = Vec<usize>;

    fn shared(train: &GearTrain, plan: &Plan) -> Vec<usize> {
        let st = &law_of(train).stages[0];
        let half_steps = 2 * plan.n_p as usize;
        (0..half_steps)
            .map(|j| st.index(j as f64 / half_steps as f64))
            .collect()
    }

    fn rows(
        train: &GearTrain,
        _omega1: f64,
        phi2: f64,
        plan: &Plan,
        shared: &Vec<usize>,
        mut sink: impl FnMut(usize, Self),
    ) {
        let law = law_of(train);
        let [_z1, z2, z3, _z4] = train.teeth.map(|z| z as u64);
        let half_steps = 2 * plan.n_p as u64;
        let len = half_steps * plan.sys_tp as u64;
        let big_m = half_steps * z2;
        let load = [train.params.f1, train.params.f2];
        let mut row = PieceRow {
            drive: [[[0.0; 2]; P]; 2],
            coast: [[[0.0; 2]; Q]; 2],
            load,
        };
        // psi2 = (j z3 mod M) / M - phi2, M = 2 N_p z2 (exact integers).
        let k2_of = |j: u64| law.stages[1].index(((j * z3) % big_m) as f64 / big_m as f64 - phi2);
        // Rows this far ahead are asked for while the current one is
        // copied; `ahead[j % AHEAD]` holds row j's index once it was asked.
        const AHEAD: usize = 16;
        let mut ahead = [0usize; AHEAD];
        for (j, slot) in ahead.iter_mut().enumerate().take(len as usize) {
            *slot = k2_of(j as u64);
            law.stages[1].prefetch(*slot);
        }
        for j in 0..len {
            let k1 = shared[(j % half_steps) as usize];
            let slot = &mut ahead[j as usize % AHEAD];
            let k2 = *slot;
            if j + (AHEAD as u64) < len {
                *slot = k2_of(j + AHEAD as u64);
                law.stages[1].prefetch(*slot);
            }
            let [d1, d2] = &mut row.drive;
            let [c1, c2] = &mut row.coast;
            law.stages[0].fill(k1, d1, c1);
            law.stages[1].fill(k2, d2, c2);
            sink(j as usize, row);
        }
    }
}

/// The stage-1 grids of an excitation table: the stiffness shape and
/// `cos(2 pi psi1)` at the half steps of one mesh period. They depend only on
/// the stage-1 shape and the plan's steps per mesh period, so the phasings of
/// one speed (and trains that differ only in `e1`, `e2`) share them.
pub(crate) struct Stage1Grid {
    /// Shape `g1(psi1)`, mean one.
    shape: Vec<f64>,
    /// `cos(2 pi psi1)`.
    cos: Vec<f64>,
}

impl Stage1Grid {
    /// The grids of `train` (stage-1 shape) for `plan`.
    pub(crate) fn new(train: &GearTrain, plan: &Plan) -> Self {
        let half_steps = 2 * plan.n_p as usize;
        Stage1Grid {
            shape: train.shapes[0].eval_grid(half_steps, 0.0),
            cos: cos_grid(half_steps, 0.0),
        }
    }
}

/// The smooth law's rows of one system period, at every half step,
/// `[kap1, F1 + e1 Omega1^2 cos(2 pi psi1), kap2, F2 + e2 Omega2^2 cos(2
/// pi psi2)]`, in order, handed to `sink(j, row)`, with the stage-1 grids `s1` of `Stage1Grid::new(train, plan)` (same values,
/// computed once for many phasings).
pub(crate) fn excitation_rows(
    train: &GearTrain,
    omega1: f64,
    phi2: f64,
    plan: &Plan,
    s1: &Stage1Grid,
    mut sink: impl FnMut(usize, Excitation),
) {
    let c = train.coefficients();
    let [_z1, z2, z3, _z4] = train.teeth.map(|z| z as u64);
    let half_steps = 2 * plan.n_p as u64;
    let len = half_steps * plan.sys_tp as u64;
    let p = &train.params;
    let omega2 = train.omega2(omega1);
    let (e1, e2) = (p.e1 * omega1 * omega1, p.e2 * omega2 * omega2);
    // Stage 1 repeats every mesh period: one value per half step of Tp.
    debug_assert_eq!(s1.shape.len(), half_steps as usize);
    let stage1: Vec<[f64; 2]> = s1
        .cos
        .iter()
        .zip(&s1.shape)
        .map(|(c, g)| [*g, p.f1 + e1 * c])
        .collect();
    // psi1 = j / (2 N_p) exactly; psi2 = psi1 z3 / z2 - phi2 takes the
    // values k d / M - phi2, M = 2 N_p z2, d = gcd(z3, M): reduced with
    // integer arithmetic so the table is exact to rounding, and evaluated
    // once per distinct value.
    let big_m = half_steps * z2;
    let d = crate::phasing::gcd(z3, big_m);
    let m2 = (big_m / d) as usize;
    let g2 = train.shapes[1].eval_grid(m2, phi2);
    let stage2: Vec<[f64; 2]> = cos_grid(m2, phi2)
        .into_iter()
        .zip(&g2)
        .map(|(c, g)| [*g, p.f2 + e2 * c])
        .collect();
    let curves = train.curves.as_ref().map(|cv| {
        let k1: Vec<f64> = (0..half_steps)
            .map(|j| cv[0].eval(j as f64 / half_steps as f64))
            .collect();
        let k2: Vec<f64> = (0..m2)
            .map(|k| cv[1].eval(k as f64 / m2 as f64 - phi2))
            .collect();
        (k1, k2)
    });
    // Row j uses stage-1 value j mod 2 N_p and stage-2 value
    // (j z3 mod M) / d = j (z3 / d) mod m2, advanced without divisions.
    let step2 = ((z3 / d) % m2 as u64) as usize;
    let (mut i1, mut i2) = (0usize, 0usize);
    for j in 0..len as usize {
        let ([g1, x1], [g2, x2]) = (stage1[i1], stage2[i2]);
        let mut row = c.excitation(g1, x1, g2, x2);
        // Forces with the curve behind the series (see GearTrain::curves).
        if let Some((k1, k2)) = &curves {
            row[6] = k1[i1];
            row[7] = k2[i2];
        }
        sink(j, row);
        i1 += 1;
        if i1 == half_steps as usize {
            i1 = 0;
        }
        i2 += step2;
        if i2 >= m2 {
            i2 -= m2;
        }
    }
}

/// `cos(2 pi (k / m - offset))` for `k = 0..m`: exact `sin_cos` every 64
/// values, a rotation in between (relative error below 1e-14).
fn cos_grid(m: usize, offset: f64) -> Vec<f64> {
    const RESEED: usize = 64;
    let (sd, cd) = (2.0 * PI / m as f64).sin_cos();
    let mut out = Vec::with_capacity(m);
    let (mut c, mut s) = (1.0, 0.0);
    for k in 0..m {
        if k % RESEED == 0 {
            (s, c) = (2.0 * PI * (k as f64 / m as f64 - offset)).sin_cos();
        }
        out.push(c);
        (c, s) = (c * cd - s * sd, s * cd + c * sd);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_grid_matches_the_direct_values() {
        for (m, offset) in [(1, 0.0), (400, 0.0), (48_001, 0.3137), (97, -0.2)] {
            let g = cos_grid(m, offset);
            assert_eq!(g.len(), m);
            for (k, c) in g.iter().enumerate() {
                let direct = (2.0 * PI * (k as f64 / m as f64 - offset)).cos();
                assert!((c - direct).abs() < 1e-13, "m {m} k {k}: {c} vs {direct}");
            }
        }
    }
}
