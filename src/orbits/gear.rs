//! The two-stage gear train (docs/model.md section 3, paper eq. 10) as a
//! [`Family`] in `Omega1`: the same excitation table, step and state
//! arithmetic as [`crate::analysis::simulate`].

use super::flow::{Family, Flow, Mat};
use crate::analysis::response::Plan;
use crate::analysis::response::Tabulated;
use crate::error::{Error, Result};
use crate::model::pieces::{LawKind, PieceLaw, PieceRow};
use crate::model::row::TableRow;
use crate::model::{Coefficients, Excitation, GearTrain};
use crate::settings::{SimSettings, StepsPerPeriod};
use std::sync::{Arc, Mutex};

pub use crate::model::row::backlash_slope;

/// The rows of a flow's table, of the train's mesh-force law.
#[derive(Debug, Clone)]
enum FlowTable {
    /// The smooth law.
    Smooth(Vec<Excitation>),
    /// The contact law, 2 + 1 pieces.
    Pieces21(Vec<PieceRow<2, 1>>),
    /// The contact law, 4 + 2 pieces.
    Pieces42(Vec<PieceRow<4, 2>>),
}

/// `$body` with `$t` bound to the table's rows, whatever the law (one
/// compiled copy per law; the match is on a value fixed for the flow's
/// life, so it predicts perfectly).
macro_rules! with_rows {
    ($table:expr, $t:ident => $body:expr) => {
        match $table {
            FlowTable::Smooth($t) => $body,
            FlowTable::Pieces21($t) => $body,
            FlowTable::Pieces42($t) => $body,
        }
    };
}

/// The Jacobian of eq. 10 at `row` and `y` (docs/model.md section 10).
#[inline(always)]
fn jacobian_of<R: TableRow>(c: &Coefficients, row: &R, y: &[f64; 6]) -> Mat<6> {
    let [[a1, b1], [a2, b2]] = row.slopes(c, [y[0], y[1]]);
    #[rustfmt::skip]
    let m = Mat::<6>::new(
        0.0, 0.0, 0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        -a1, 0.0, c.k13, -c.c11, 0.0, c.c13,
        0.0, -a2, c.k23, 0.0, -c.c22, c.c23,
        b1, b2, -c.k33, c.c31, c.c32, -c.c33,
    );
    m
}

/// `J(y) phi` without forming `J` (its structure: identity block, two
/// mesh couplings, the shaft).
#[inline(always)]
fn jacobian_times_of<R: TableRow>(c: &Coefficients, row: &R, y: &[f64; 6], phi: &Mat<6>) -> Mat<6> {
    let [[s1, b1], [s2, b2]] = row.slopes(c, [y[0], y[1]]);
    let (a1, a2) = (-s1, -s2);
    let mut out = Mat::<6>::zeros();
    for col in 0..6 {
        let p = phi.column(col);
        let mut o = out.column_mut(col);
        o[0] = p[3];
        o[1] = p[4];
        o[2] = p[5];
        o[3] = a1 * p[0] + c.k13 * p[2] - c.c11 * p[3] + c.c13 * p[5];
        o[4] = a2 * p[1] + c.k23 * p[2] - c.c22 * p[4] + c.c23 * p[5];
        o[5] = b1 * p[0] + b2 * p[1] - c.k33 * p[2] + c.c31 * p[3] + c.c32 * p[4] - c.c33 * p[5];
    }
    out
}

/// The gear train at one `(Omega1, phi2)` on the fixed RK4 grid
/// `h = Tp / N_p`: one natural segment per mesh period `Tp`, `T_sys / Tp`
/// segments per forcing period.
#[derive(Debug, Clone)]
pub struct GearFlow {
    c: Coefficients,
    table: Arc<FlowTable>,
    h: f64,
    n_p: usize,
    sys_tp: usize,
}

impl GearFlow {
    /// The flow of `train` at `(omega1, phi2)` with exactly `n_p` steps per
    /// `Tp`; errors name `omega1`, `phi2` or `steps_per_period` out of range.
    pub fn new(train: &GearTrain, omega1: f64, phi2: f64, n_p: u32) -> Result<GearFlow> {
        Self::with_cache(train, omega1, phi2, n_p, None)
    }

    /// [`GearFlow::new`], taking a contact-law table from `cache` when the
    /// speed's law and loads are those it holds (the rows of a contact law
    /// do not depend on `Omega1` at a fixed step count, only the step `h`
    /// does), and leaving the table built there otherwise.
    fn with_cache(
        train: &GearTrain,
        omega1: f64,
        phi2: f64,
        n_p: u32,
        cache: Option<&Mutex<Option<CachedTable>>>,
    ) -> Result<GearFlow> {
        if !(phi2.is_finite() && (0.0..1.0).contains(&phi2)) {
            return Err(Error::invalid("phi2", phi2, "a number in [0, 1)"));
        }
        let settings = SimSettings {
            steps_per_period: StepsPerPeriod::Fixed(n_p),
            ..SimSettings::default()
        };
        let train = &*train.at_omega1(omega1)?;
        let plan = Plan::new(train, omega1, &settings)?;
        let build = || -> Arc<FlowTable> {
            Arc::new(match train.law_kind() {
                LawKind::Smooth => FlowTable::Smooth(Excitation::table(train, omega1, phi2, &plan)),
                LawKind::Pieces21 => {
                    FlowTable::Pieces21(PieceRow::table(train, omega1, phi2, &plan))
                }
                LawKind::Pieces42 => {
                    FlowTable::Pieces42(PieceRow::table(train, omega1, phi2, &plan))
                }
            })
        };
        let table = match (cache, &train.law) {
            // The smooth law's rows hold the speed (`e Omega^2`): no reuse.
            // The lock is not held while building (flows of one family may
            // be built in parallel).
            (Some(cache), Some(law)) => {
                let loads = [train.params.f1.to_bits(), train.params.f2.to_bits()];
                let lock = || cache.lock().unwrap_or_else(|e| e.into_inner());
                let kept = match &*lock() {
                    Some(c) if Arc::ptr_eq(&c.law, law) && c.loads == loads => {
                        Some(c.table.clone())
                    }
                    _ => None,
                };
                kept.unwrap_or_else(|| {
                    let table = build();
                    *lock() = Some(CachedTable {
                        law: law.clone(),
                        loads,
                        table: table.clone(),
                    });
                    table
                })
            }
            _ => build(),
        };
        Ok(GearFlow {
            c: train.coefficients(),
            table,
            h: plan.h,
            n_p: plan.n_p as usize,
            sys_tp: plan.sys_tp as usize,
        })
    }
}

/// A contact-law table of a [`GearFamily`] with the law and the loads it
/// was built for (the law is held, so its address cannot be reused).
#[derive(Debug)]
struct CachedTable {
    law: Arc<PieceLaw>,
    loads: [u64; 2],
    table: Arc<FlowTable>,
}

impl Flow<6> for GearFlow {
    fn step(&self) -> f64 {
        self.h
    }
    fn segment_steps(&self) -> usize {
        self.n_p
    }
    fn segments(&self) -> usize {
        self.sys_tp
    }
    /// The model's fused derivative, inlined into each compiled copy of the
    /// flow (the FMA copy runs the hardware's `fma`, the fallback the
    /// software one: the same bits), without a feature check per stage.
    #[inline(always)]
    fn field(&self, j: usize, y: &[f64; 6]) -> [f64; 6] {
        let c = &self.c;
        with_rows!(&*self.table, t => t[j % t.len()].derivative(c, y))
    }
    #[inline(always)]
    fn jacobian(&self, j: usize, y: &[f64; 6]) -> Mat<6> {
        let c = &self.c;
        with_rows!(&*self.table, t => jacobian_of(c, &t[j % t.len()], y))
    }
    #[inline(always)]
    fn jacobian_times(&self, j: usize, y: &[f64; 6], phi: &Mat<6>) -> Mat<6> {
        let c = &self.c;
        with_rows!(&*self.table, t => jacobian_times_of(c, &t[j % t.len()], y, phi))
    }
}

/// The gear train as a family in `Omega1` at fixed `phi2` and a fixed step
/// count per mesh period (so the discrete map is smooth in `Omega1`).
#[derive(Debug, Clone)]
pub struct GearFamily<'a> {
    /// The train.
    pub train: &'a GearTrain,
    /// Stage-2 phasing (cycles, in `[0, 1)`).
    pub phi2: f64,
    /// RK4 steps per mesh period `Tp`, the same at every `Omega1`.
    pub n_p: u32,
    /// The last contact-law table built (shared by the clones): the
    /// corrector's many flows at nearby speeds of one law rung reuse it.
    cache: Arc<Mutex<Option<CachedTable>>>,
}

impl<'a> GearFamily<'a> {
    /// The family of `train` at `phi2` with the step count of `settings`
    /// over `[omega_lo, omega_hi]`: a fixed count as given; `auto`
    /// resolved at the lowest speed, where it is largest ([`Plan::new`]),
    /// and kept over the whole range.
    pub fn new(
        train: &'a GearTrain,
        phi2: f64,
        settings: &SimSettings,
        omega_lo: f64,
    ) -> Result<GearFamily<'a>> {
        let plan = Plan::new(train, omega_lo, settings)?;
        if !(phi2.is_finite() && (0.0..1.0).contains(&phi2)) {
            return Err(Error::invalid("phi2", phi2, "a number in [0, 1)"));
        }
        Ok(GearFamily {
            train,
            phi2,
            n_p: plan.n_p,
            cache: Arc::default(),
        })
    }

    /// Simulation settings with this family's fixed step count (the
    /// brute-force integration that the orbits must agree with).
    pub fn sim_settings(&self, base: &SimSettings) -> SimSettings {
        SimSettings {
            steps_per_period: StepsPerPeriod::Fixed(self.n_p),
            ..*base
        }
    }
}

impl Family<6> for GearFamily<'_> {
    type Flow = GearFlow;
    fn flow(&self, omega1: f64) -> Result<GearFlow> {
        GearFlow::with_cache(self.train, omega1, self.phi2, self.n_p, Some(&self.cache))
    }
}

/// The branch of periodic orbits of `train` at `phi2` over the `Omega1`
/// range `range`, started on the orbit that the state `y_init` settles on
/// at `range[0]` (simulated with `base`'s transient at the family's fixed
/// step count, see [`GearFamily::new`]); with the family used.
pub fn gear_branch<'a>(
    train: &'a GearTrain,
    phi2: f64,
    base: &SimSettings,
    range: [f64; 2],
    y_init: &[f64; 6],
    settings: &super::ContinuationSettings,
) -> Result<(GearFamily<'a>, super::Branch<6>)> {
    let family = GearFamily::new(train, phi2, base, range[0])?;
    let start = crate::analysis::simulate(
        train,
        range[0],
        phi2,
        &family.sim_settings(base),
        y_init,
        None,
    )?;
    let branch = super::continue_branch(&family, range, &start.final_state, settings)?;
    Ok((family, branch))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::GearTrain;

    #[test]
    fn jacobian_matches_finite_differences_away_from_corners() {
        let train = GearTrain::paper(40, 20, 0.08);
        let f = GearFlow::new(&train, 0.8, 0.1, 200).unwrap();
        // q1 in contact, q2 inside the gap, both away from the corners.
        for (y, j) in [
            ([1.7, 0.4, -0.3, 0.2, -0.1, 0.05], 7usize),
            ([-1.5, 2.2, 0.3, -0.4, 0.1, 0.2], 333),
        ] {
            let jac = f.jacobian(j, &y);
            for k in 0..6 {
                let d = 1e-6;
                let (mut a, mut b) = (y, y);
                a[k] += d;
                b[k] -= d;
                let (fa, fb) = (f.field(j, &a), f.field(j, &b));
                for i in 0..6 {
                    let fd = (fa[i] - fb[i]) / (2.0 * d);
                    assert!(
                        (fd - jac[(i, k)]).abs() < 1e-8,
                        "({i},{k}): {fd} vs {}",
                        jac[(i, k)]
                    );
                }
            }
        }
    }

    #[test]
    fn structured_product_is_the_matrix_product() {
        let train = GearTrain::paper(40, 21, 0.05);
        let f = GearFlow::new(&train, 0.9, 0.3, 200).unwrap();
        let phi = Mat::<6>::from_fn(|i, k| {
            (i as f64 + 1.0) * 0.3 - k as f64 * 0.7 + (i * k) as f64 * 0.01
        });
        for (y, j) in [
            ([1.7, -2.4, -0.3, 0.2, -0.1, 0.05], 11usize),
            ([0.5, 0.2, 1.0, 0.0, 0.3, -0.2], 4001),
        ] {
            let want = f.jacobian(j, &y) * phi;
            let got = f.jacobian_times(j, &y, &phi);
            assert!((want - got).amax() < 1e-14, "{}", (want - got).amax());
        }
    }

    #[test]
    fn a_family_reuses_its_contact_table_and_equals_fresh_flows() {
        let d = crate::input::parse_design(
            include_str!("../../tests/fixtures/torque-curve-helical.toml"),
            std::path::Path::new("torque-curve-helical.toml"),
        )
        .unwrap();
        let train = crate::model::build::train_from_design(&d).unwrap();
        let p = train.physical.as_ref().unwrap();
        let family = GearFamily::new(&train, 0.2, &SimSettings::default(), 0.1).unwrap();
        // Two speeds below the base speed (one torque, one table), then one
        // on another rung of the refit ladder.
        let speeds = [3000.0, 3100.0, 15500.0].map(|n| p.omega1_from_rpm(n));
        let flows: Vec<GearFlow> = speeds.iter().map(|&w| family.flow(w).unwrap()).collect();
        assert!(Arc::ptr_eq(&flows[0].table, &flows[1].table));
        assert!(!Arc::ptr_eq(&flows[1].table, &flows[2].table));
        let y = [1.2, 0.9, -0.1, 0.05, -0.02, 0.01];
        for (f, &w) in flows.iter().zip(&speeds) {
            let fresh = GearFlow::new(&train, w, 0.2, family.n_p).unwrap();
            assert_eq!(f.h.to_bits(), fresh.h.to_bits());
            for j in [0, 17, 4001, f.n_p * f.sys_tp * 2 - 1] {
                let (a, b) = (f.field(j, &y), fresh.field(j, &y));
                assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "j {j}");
            }
        }
    }

    #[test]
    fn slope_is_one_outside_the_gap_only() {
        assert_eq!(backlash_slope(1.5, 1.0), 1.0);
        assert_eq!(backlash_slope(-1.5, 1.0), 1.0);
        assert_eq!(backlash_slope(0.3, 1.0), 0.0);
        assert_eq!(backlash_slope(1.0, 1.0), 0.0);
        assert_eq!(backlash_slope(-1.0, 1.0), 0.0);
        // Consistent with the backlash function's value on either side.
        assert_eq!(crate::model::backlash(1.0, 1.0), 0.0);
    }
}
