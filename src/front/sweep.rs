//! [`Design::sweep`]: a frequency response or a speed x phasing map, as
//! `gearopt sweep` runs it, with its CSV columns as numbers.

use serde::Serialize;

use super::{Design, ProgressFn};
use crate::analysis::sweep::{MapPoint, Sweep, SweepPoint, UnboundedPoint, sweep_map};
use crate::error::{Error, Result};
use crate::model::GearTrain;
use crate::settings::SimSettings;

/// What [`Design::sweep`] runs (a request: `Default` plus struct update).
#[derive(Clone, Default)]
pub struct SweepSpec {
    /// Input speeds, rpm (physical designs), in the order given; see
    /// [`range`] for `A:B:STEP`.
    pub speed_rpm: Option<Vec<f64>>,
    /// Stage-1 dimensionless mesh frequencies Omega1, instead of
    /// `speed_rpm`.
    pub omega1: Option<Vec<f64>>,
    /// Phasings phi_2 in [0, 1) (several: the speed x phi_2 map); `None`:
    /// the design's `phi2`.
    pub phi2: Option<Vec<f64>>,
    /// Continuation (`--direction`); `None`: every point starts from the
    /// design's initial state.
    pub direction: Option<Sweep>,
    /// Mesh orders measured per stage (`--orders`, at most 12); `None`:
    /// those of `settings` when given, else 3 (the command's default).
    pub orders: Option<u32>,
    /// Integration settings; `None`: the design's `[numerics]`.
    pub settings: Option<SimSettings>,
    /// Called as simulations finish (from worker threads).
    pub progress: Option<ProgressFn>,
}

impl std::fmt::Debug for SweepSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweepSpec")
            .field("speed_rpm", &self.speed_rpm)
            .field("omega1", &self.omega1)
            .field("phi2", &self.phi2)
            .field("direction", &self.direction)
            .field("orders", &self.orders)
            .field("settings", &self.settings)
            .field("progress", &self.progress.is_some())
            .finish()
    }
}

/// Most values of one [`range`] (as the CLI's `A:B:STEP`).
pub const MAX_RANGE_VALUES: usize = 1_000_000;

/// The values `a, a + step, ..` up to `b` (inclusive within 1e-9 steps),
/// as the CLI reads `A:B:STEP`.
///
/// ```
/// assert_eq!(gearopt::range("speed_rpm", 2000.0, 3000.0, 500.0)?, [2000.0, 2500.0, 3000.0]);
/// assert!(gearopt::range("speed_rpm", 3000.0, 2000.0, 500.0).is_err());
/// # Ok::<(), gearopt::Error>(())
/// ```
///
/// # Errors
/// A value not finite, `b < a`, `step <= 0`, more than
/// [`MAX_RANGE_VALUES`] values; the error names `field`.
pub fn range(field: &str, a: f64, b: f64, step: f64) -> Result<Vec<f64>> {
    if !(a.is_finite() && b.is_finite() && step.is_finite()) {
        return Err(Error::invalid(
            field,
            format!("{a}:{b}:{step}"),
            "finite A:B:STEP",
        ));
    }
    if step <= 0.0 || b < a {
        return Err(Error::invalid(
            field,
            format!("{a}:{b}:{step}"),
            "A:B:STEP with A <= B and STEP > 0",
        ));
    }
    let n = ((b - a) / step + 1e-9).floor() as usize + 1;
    if n > MAX_RANGE_VALUES {
        return Err(Error::invalid(
            field,
            format!("{a}:{b}:{step} ({n} values)"),
            format!("at most {MAX_RANGE_VALUES} values"),
        ));
    }
    Ok((0..n).map(|k| a + k as f64 * step).collect())
}

/// A sweep point as `gearopt sweep --json` prints it: the point and its
/// input speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct SweepRow {
    /// The point.
    #[serde(flatten)]
    pub point: SweepPoint,
    /// Input speed (rpm, rounded to 1e-6 rpm) of a physical design, else
    /// null.
    pub speed_rpm: Option<f64>,
}

/// The result of [`Design::sweep`]: what `gearopt sweep --json` prints,
/// and every point in order for the CSV columns ([`SweepReport::columns`]).
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct SweepReport {
    /// Design name.
    pub design: String,
    /// The bounded points, in order (phi_2-major, then speed, then branch).
    pub points: Vec<SweepRow>,
    /// The points whose response grows without bound (not in `points`; on
    /// a continuation line, its last point).
    pub unbounded: Vec<UnboundedPoint>,
    /// Every point in order (bounded and not), for the columns.
    #[serde(skip)]
    pub all: Vec<MapPoint>,
    /// Mesh orders measured per stage.
    #[serde(skip)]
    pub orders: u32,
}

/// One column of the sweep CSV: numbers (NaN where the CSV cell is
/// empty) or words.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnValues {
    /// A number per point; NaN: no value (an empty cell).
    Numbers(Vec<f64>),
    /// A word per point (`direction`, `period`, `converged`).
    Words(Vec<String>),
}

/// A named column of [`SweepReport::columns`].
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The CSV header, e.g. `rms_dq1` or `stage1_order1_force_db_re_1n`.
    pub name: String,
    /// One value per point.
    pub values: ColumnValues,
}

impl Design {
    /// A sweep (`gearopt sweep`): independent points or continuation
    /// branches over the speeds, for every phasing.
    ///
    /// ```
    /// use gearopt::{Design, SweepSpec, range};
    /// let d = Design::load("designs/spur-reducer.toml")?;
    /// let s = d.sweep(&SweepSpec { speed_rpm: Some(range("speed_rpm", 3000.0, 9000.0, 3000.0)?), ..Default::default() })?;
    /// assert_eq!(s.points.len(), 3);
    /// assert_eq!(s.points[1].speed_rpm, Some(6000.0));
    /// # Ok::<(), gearopt::Error>(())
    /// ```
    ///
    /// # Errors
    /// No speeds, both `speed_rpm` and `omega1`, rpm for a dimensionless
    /// design, a speed <= 0, phi_2 outside [0, 1), settings out of range.
    pub fn sweep(&self, spec: &SweepSpec) -> Result<SweepReport> {
        let omegas = self.omegas(spec.speed_rpm.as_deref(), spec.omega1.as_deref())?;
        let phis = spec.phi2.clone().unwrap_or_else(|| vec![self.spec.phi2]);
        if let Some(p) = phis.iter().find(|p| !(0.0..1.0).contains(*p)) {
            return Err(Error::invalid("phi2", p, "values in [0, 1)"));
        }
        let settings = match spec.settings {
            Some(s) => SimSettings {
                orders: spec.orders.unwrap_or(s.orders),
                ..s
            },
            None => SimSettings {
                orders: spec.orders.unwrap_or(3),
                ..self.settings()
            },
        };
        let progress = |n: u64| {
            if let Some(p) = &spec.progress {
                p(n)
            }
        };
        let mode = spec.direction.unwrap_or(Sweep::Independent);
        let lines = sweep_map(
            &self.train,
            &omegas,
            &phis,
            mode,
            &settings,
            &self.spec.initial_state,
            &progress,
        )?;
        Ok(SweepReport::new(
            &self.spec.name,
            &self.train,
            lines.into_iter().flatten().collect(),
            settings.orders,
        ))
    }

    /// The Omega1 values of a request: `omega1` as given, or `speed_rpm`
    /// converted (physical designs); each checked > 0.
    pub(super) fn omegas(&self, rpm: Option<&[f64]>, omega1: Option<&[f64]>) -> Result<Vec<f64>> {
        match (rpm, omega1) {
            (Some(_), Some(_)) => Err(Error::invalid(
                "speed_rpm and omega1",
                "both given",
                "one of them",
            )),
            (None, None) => Err(Error::invalid(
                "speed_rpm",
                "none",
                "input speeds in rpm (or omega1)",
            )),
            (None, Some(w)) => {
                if w.is_empty() {
                    return Err(Error::invalid("omega1", "an empty list", "at least one"));
                }
                w.iter()
                    .map(|&v| crate::error::check_positive("omega1", v))
                    .collect()
            }
            (Some(r), None) => {
                let Some(p) = self.train.physical.as_ref() else {
                    return Err(Error::invalid(
                        "speed_rpm",
                        "given",
                        "omega1 for a dimensionless design (it has no gear data to convert rpm)",
                    ));
                };
                if r.is_empty() {
                    return Err(Error::invalid("speed_rpm", "an empty list", "at least one"));
                }
                r.iter()
                    .map(|&v| Ok(p.omega1_from_rpm(crate::error::check_positive("speed_rpm", v)?)))
                    .collect()
            }
        }
    }
}

/// Input speed (rpm, rounded to 1e-6 rpm) of `omega1` for a physical
/// design, else `None`.
pub fn speed_rpm(train: &GearTrain, omega1: f64) -> Option<f64> {
    train
        .physical
        .as_ref()
        .map(|p| (p.rpm_from_omega1(omega1) * 1e6).round() / 1e6)
}

impl SweepReport {
    /// The report of the points `all` (in order) of `design` on `train`
    /// with `orders` measured per stage.
    pub fn new(design: &str, train: &GearTrain, all: Vec<MapPoint>, orders: u32) -> SweepReport {
        let points = all
            .iter()
            .filter_map(|m| match m {
                MapPoint::Bounded(p) => Some(SweepRow {
                    point: p.clone(),
                    speed_rpm: speed_rpm(train, p.omega1),
                }),
                MapPoint::Unbounded(_) => None,
            })
            .collect();
        let unbounded = all
            .iter()
            .filter_map(|m| match m {
                MapPoint::Unbounded(u) => Some(u.clone()),
                MapPoint::Bounded(_) => None,
            })
            .collect();
        SweepReport {
            design: design.to_string(),
            points,
            unbounded,
            all,
            orders,
        }
    }

    /// The columns of the sweep CSV (`sweep.csv` of `gearopt sweep`), one
    /// value per point of [`SweepReport::all`]: Omega1, rpm, phi_2, branch,
    /// the six RMS, period, separation and back-side fractions, transient
    /// and convergence; for a physical design the kinematic DTE (RMS about
    /// the mean, um), the dynamic mesh force (RMS about the mean, N) and the
    /// dynamic factor of each stage; then per stage and order its
    /// amplitudes (um, dB re 1 um, N, dB re 1 N; dimensionless `b_n` and
    /// `k_m b_n` for a dimensionless design). `train` must be the sweep's
    /// design's.
    pub fn columns(&self, train: &GearTrain) -> Vec<Column> {
        let mut cols: Vec<(String, Vec<Cell>)> =
            column_names(train.physical.is_some(), self.orders)
                .into_iter()
                .map(|n| (n, Vec::with_capacity(self.all.len())))
                .collect();
        for m in &self.all {
            for (c, v) in cols.iter_mut().zip(point_cells(train, m, self.orders)) {
                c.1.push(v);
            }
        }
        cols.into_iter()
            .map(|(name, cells)| {
                let values = if cells.iter().all(|c| matches!(c, Cell::Number(_))) {
                    ColumnValues::Numbers(
                        cells
                            .iter()
                            .map(|c| match c {
                                Cell::Number(v) => *v,
                                Cell::Word(_) => unreachable!(),
                            })
                            .collect(),
                    )
                } else if cells
                    .iter()
                    .all(|c| !matches!(c, Cell::Number(v) if !v.is_nan()))
                {
                    ColumnValues::Words(
                        cells
                            .iter()
                            .map(|c| match c {
                                Cell::Word(w) => w.clone(),
                                Cell::Number(_) => String::new(),
                            })
                            .collect(),
                    )
                } else {
                    unreachable!("a column holds numbers or words")
                };
                Column { name, values }
            })
            .collect()
    }

    /// Write the sweep CSV (header and one row per point) to `w`: the
    /// columns of [`SweepReport::columns`], an empty cell where a number is
    /// NaN.
    ///
    /// # Errors
    /// What writing to `w` returns.
    pub fn write_csv(&self, train: &GearTrain, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let cols = self.columns(train);
        let names: Vec<&str> = cols.iter().map(|c| c.name.as_str()).collect();
        writeln!(w, "{}", names.join(","))?;
        let mut line = String::new();
        for k in 0..self.all.len() {
            line.clear();
            for (j, c) in cols.iter().enumerate() {
                if j > 0 {
                    line.push(',');
                }
                match &c.values {
                    ColumnValues::Numbers(v) if v[k].is_nan() => {}
                    ColumnValues::Numbers(v) => line.push_str(&v[k].to_string()),
                    ColumnValues::Words(v) => line.push_str(&v[k]),
                }
            }
            writeln!(w, "{line}")?;
        }
        Ok(())
    }
}

/// A cell of the CSV: a number (NaN: empty) or a word (`""`: empty).
enum Cell {
    Number(f64),
    Word(String),
}

/// The CSV header.
fn column_names(physical: bool, orders: u32) -> Vec<String> {
    let mut c: Vec<String> = [
        "omega1",
        "speed_rpm",
        "phi2",
        "direction",
        "rms_q1",
        "rms_q2",
        "rms_q3",
        "rms_dq1",
        "rms_dq2",
        "rms_dq3",
        "period",
        "separation1",
        "separation2",
        "backside1",
        "backside2",
        "transient_periods",
        "converged",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if physical {
        for s in 1..=2 {
            c.push(format!("dte{s}_rms_um"));
        }
        for s in 1..=2 {
            c.push(format!("dynamic_mesh_force{s}_rms_n"));
        }
        for s in 1..=2 {
            c.push(format!("dynamic_factor{s}"));
        }
    }
    for s in 1..=2 {
        for h in 1..=orders {
            if physical {
                c.push(format!("stage{s}_order{h}_dte_um"));
                c.push(format!("stage{s}_order{h}_dte_db_re_1um"));
                c.push(format!("stage{s}_order{h}_force_n"));
                c.push(format!("stage{s}_order{h}_force_db_re_1n"));
            } else {
                c.push(format!("stage{s}_order{h}_dte_bn"));
                c.push(format!("stage{s}_order{h}_force_kmbn"));
            }
        }
    }
    c
}

fn direction_name(d: crate::analysis::sweep::Direction) -> &'static str {
    use crate::analysis::sweep::Direction;
    match d {
        Direction::Independent => "independent",
        Direction::Up => "up",
        Direction::Down => "down",
    }
}

/// The cells of one point, in the order of [`column_names`]. A point whose
/// response grows without bound has the period `unbounded` and no value
/// where it has none.
fn point_cells(train: &GearTrain, m: &MapPoint, orders: u32) -> Vec<Cell> {
    let rpm = |w: f64| Cell::Number(speed_rpm(train, w).unwrap_or(f64::NAN));
    let physical = train.physical.as_ref();
    let extra = column_names(physical.is_some(), orders).len() - 17;
    let p = match m {
        MapPoint::Bounded(p) => p,
        MapPoint::Unbounded(u) => {
            let mut c = vec![
                Cell::Number(u.finding.omega1),
                rpm(u.finding.omega1),
                Cell::Number(u.finding.phi2),
                Cell::Word(direction_name(u.direction).into()),
            ];
            c.extend((0..6).map(|_| Cell::Number(f64::NAN)));
            c.push(Cell::Word("unbounded".into()));
            c.extend((0..5).map(|_| Cell::Number(f64::NAN)));
            c.push(Cell::Word(String::new()));
            c.extend((0..extra).map(|_| Cell::Number(f64::NAN)));
            return c;
        }
    };
    let mut c = vec![
        Cell::Number(p.omega1),
        rpm(p.omega1),
        Cell::Number(p.phi2),
        Cell::Word(direction_name(p.direction).into()),
    ];
    c.extend(p.rms.to_array().iter().map(|v| Cell::Number(*v)));
    c.push(Cell::Word(p.period.to_string()));
    c.extend(p.separation_fraction.iter().map(|v| Cell::Number(*v)));
    c.extend(p.backside_fraction.iter().map(|v| Cell::Number(*v)));
    c.push(Cell::Number(p.transient_periods as f64));
    c.push(Cell::Word(p.converged.to_string()));
    if let Some(ph) = physical {
        // The static forces at this speed's torque (a torque curve's point
        // carries it; they are proportional to the torque).
        let design = ph.static_mesh_forces_n();
        let fs = match p.input_torque_nm {
            Some(t) => design.map(|f| f * t / ph.inputs.input_torque_nm),
            None => design,
        };
        for s in 0..2 {
            c.push(Cell::Number(p.dte_std_dev[s] * ph.b_n_m * 1e6));
        }
        for s in 0..2 {
            c.push(Cell::Number(ph.mesh_force_n(s, p.mesh_force_std_dev[s])));
        }
        for (s, f) in fs.iter().enumerate() {
            c.push(Cell::Number(ph.mesh_force_n(s, p.mesh_force_max[s]) / f));
        }
    }
    let num = |v: Option<f64>| Cell::Number(v.unwrap_or(f64::NAN));
    for s in 1..=2u8 {
        for h in 1..=orders {
            let o = p.orders.iter().find(|o| o.stage == s && o.order == h);
            if physical.is_some() {
                c.push(num(o.and_then(|o| o.dte_um)));
                c.push(num(o.and_then(|o| o.dte_db)));
                c.push(num(o.and_then(|o| o.force_n)));
                c.push(num(o.and_then(|o| o.force_db)));
            } else {
                c.push(num(o.map(|o| o.dte)));
                c.push(num(o.map(|o| o.force)));
            }
        }
    }
    c
}
