//! SVG figures of the analysis commands, written next to their CSV files.

use super::common::{speed_axis_label, speed_axis_value};
use super::write_file;
use anyhow::Result;
use gearopt::analysis::Response;
use gearopt::analysis::bifurcation::BifurcationPoint;
use gearopt::analysis::response::History;
use gearopt::analysis::sweep::{Decline, Direction, SweepPoint};
use gearopt::model::GearTrain;
use gearopt::report::plot::{Axes, Series, Style, heat_map, line_plot, panels};
use std::path::Path;

const SIZE: (u32, u32) = (900, 600);
const DOF: [&str; 6] = ["q1", "q2", "q3", "q1'", "q2'", "q3'"];
/// Phasing sweeps with at most this many phi2 values also get line plots.
const MAX_LINES_PHI2: usize = 8;

/// Axis label of an RMS value: displacements in units of the stage-1 half
/// backlash b_n, velocities in b_n w_n.
fn rms_label(k: usize) -> String {
    let unit = if k < 3 { "b_n" } else { "b_n w_n" };
    format!("RMS {} ({unit})", DOF[k])
}

const PHI2_LABEL: &str = "phi2 (stage-2 mesh phasing, cycles)";

fn axes(title: String, x: &str, y: &str) -> Axes {
    Axes {
        title,
        x_label: x.into(),
        y_label: y.into(),
        log_y: false,
    }
}

fn branch_name(d: Direction) -> &'static str {
    match d {
        Direction::Independent => "independent starts",
        Direction::Up => "sweep up",
        Direction::Down => "sweep down",
    }
}

fn branch_style(d: Direction) -> Style {
    match d {
        Direction::Down => Style::Dashed,
        _ => Style::Line,
    }
}

/// Line plots (one file per DOF, RMS displacement over RMS velocity, one
/// curve per branch and phi2) for up to `MAX_LINES_PHI2` phasings; for a
/// phasing map also heat maps of every RMS over speed x phi2 per branch and,
/// with both branches, of their difference. The speed axis is the input speed
/// in rpm for a physical design, else Omega1.
pub fn sweep_plots(
    out: &Path,
    name: &str,
    train: &GearTrain,
    omegas: &[f64],
    phis: &[f64],
    points: &[SweepPoint],
    unbounded: usize,
) -> Result<()> {
    // Points whose response grows without bound have no value to draw.
    let (line_note, map_note) = if unbounded == 0 {
        (String::new(), String::new())
    } else {
        (
            format!("; {unbounded} unbounded, not drawn"),
            format!("; white: {unbounded} unbounded"),
        )
    };
    let mut directions: Vec<Direction> = Vec::new();
    for p in points {
        if !directions.contains(&p.direction) {
            directions.push(p.direction);
        }
    }
    let x_label = speed_axis_label(train);
    let x = |w: f64| speed_axis_value(train, w);
    if phis.len() <= MAX_LINES_PHI2 {
        let series = |k: usize| -> Vec<Series> {
            phis.iter()
                .flat_map(|&phi| directions.iter().map(move |&d| (phi, d)))
                .map(|(phi, d)| {
                    let mut pts: Vec<(f64, f64)> = points
                        .iter()
                        .filter(|p| p.direction == d && p.phi2 == phi)
                        .map(|p| (x(p.omega1), p.rms.to_array()[k]))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let name = if phis.len() == 1 {
                        branch_name(d).to_string()
                    } else {
                        format!("phi2 = {phi}, {}", branch_name(d))
                    };
                    Series {
                        name,
                        points: pts,
                        style: branch_style(d),
                    }
                })
                .collect()
        };
        let phasing = if phis.len() == 1 {
            format!("phi2 = {}", phis[0])
        } else {
            format!("{} phasings", phis.len())
        };
        for dof in 0..3 {
            let title = |k: usize| format!("{name}: RMS of {} ({phasing}{line_note})", DOF[k]);
            let svg = panels(
                &[
                    (axes(title(dof), x_label, &rms_label(dof)), series(dof)),
                    (
                        axes(title(dof + 3), x_label, &rms_label(dof + 3)),
                        series(dof + 3),
                    ),
                ],
                SIZE,
            )?;
            write_file(&out.join(format!("sweep_q{}.svg", dof + 1)), &svg)?;
        }
    }
    if phis.len() <= MAX_ORDER_PHASINGS && points.iter().any(|p| !p.orders.is_empty()) {
        order_plots(out, name, train, phis, &directions, points)?;
    }
    if phis.len() == 1 {
        return Ok(());
    }
    let xs: Vec<f64> = omegas.iter().map(|&w| x(w)).collect();
    // z[iy][ix] with iy over phi2, ix over the speeds.
    let grid = |d: Direction, k: usize| -> Vec<Vec<f64>> {
        let mut z = vec![vec![f64::NAN; omegas.len()]; phis.len()];
        for p in points.iter().filter(|p| p.direction == d) {
            let ix = omegas.iter().position(|w| *w == p.omega1);
            let iy = phis.iter().position(|f| *f == p.phi2);
            if let (Some(ix), Some(iy)) = (ix, iy) {
                z[iy][ix] = p.rms.to_array()[k];
            }
        }
        z
    };
    let file = |k: usize, stem: &str, suffix: &str| {
        if k < 3 {
            format!("{stem}_q{}{suffix}.svg", k + 1)
        } else {
            format!("{stem}_dq{}{suffix}.svg", k - 2)
        }
    };
    for &d in &directions {
        let suffix = match d {
            Direction::Down => "_down",
            Direction::Up if directions.len() > 1 => "_up",
            _ => "",
        };
        for (k, dof) in DOF.iter().enumerate() {
            let title = format!(
                "{name}: RMS of {dof} over speed and phi2 ({}{map_note})",
                branch_name(d)
            );
            let svg = heat_map(
                &axes(title, x_label, PHI2_LABEL),
                &xs,
                phis,
                &grid(d, k),
                &rms_label(k),
                SIZE,
            )?;
            write_file(&out.join(file(k, "map", suffix)), &svg)?;
        }
    }
    if directions.contains(&Direction::Up) && directions.contains(&Direction::Down) {
        // Where the branches differ, the response has coexisting solutions (jumps).
        for (k, dof) in DOF.iter().enumerate() {
            let (up, down) = (grid(Direction::Up, k), grid(Direction::Down, k));
            let z: Vec<Vec<f64>> = up
                .iter()
                .zip(&down)
                .map(|(u, d)| {
                    u.iter()
                        .zip(d)
                        .map(|(a, b)| {
                            let m = a.abs().max(b.abs());
                            if m > 0.0 { 100.0 * (b - a) / m } else { 0.0 }
                        })
                        .collect()
                })
                .collect();
            let title = format!(
                "{name}: RMS of {dof}, sweep down minus sweep up (% of the larger{map_note})"
            );
            let svg = heat_map(
                &axes(title, x_label, PHI2_LABEL),
                &xs,
                phis,
                &z,
                &format!("down - up, RMS {dof} (%)"),
                SIZE,
            )?;
            write_file(&out.join(file(k, "map_hysteresis", "")), &svg)?;
        }
    }
    Ok(())
}

/// Largest number of phasings whose mesh orders [`sweep_plots`] draws (one
/// curve per order, branch and phasing).
const MAX_ORDER_PHASINGS: usize = 2;

/// The mesh-order plots of a sweep (`sweep_orders_force.svg`,
/// `sweep_orders_dte.svg`): per stage a panel with the level of each
/// measured order against speed, one curve per order, branch (run-up
/// solid, run-down dashed) and phasing; dB re 1 N and re 1 um for a
/// physical design, amplitudes in `k_m b_n` and `b_n` otherwise.
fn order_plots(
    out: &Path,
    name: &str,
    train: &GearTrain,
    phis: &[f64],
    directions: &[Direction],
    points: &[SweepPoint],
) -> Result<()> {
    let physical = train.physical.is_some();
    let x_label = speed_axis_label(train);
    let orders = points
        .iter()
        .flat_map(|p| p.orders.iter().map(|o| o.order))
        .max()
        .unwrap_or(0);
    type Level = fn(&gearopt::analysis::response::OrderAmplitude) -> Option<f64>;
    let quantities: [(&str, &str, Level); 2] = if physical {
        [
            ("force", "dynamic mesh force (dB re 1 N)", |o| o.force_db),
            ("dte", "dynamic transmission error (dB re 1 um)", |o| {
                o.dte_db
            }),
        ]
    } else {
        [
            ("force", "dynamic mesh force amplitude (k_m b_n)", |o| {
                Some(o.force)
            }),
            ("dte", "dynamic transmission error amplitude (b_n)", |o| {
                Some(o.dte)
            }),
        ]
    };
    for (file, y_label, level) in quantities {
        let mut charts = Vec::new();
        for stage in 1..=2u8 {
            let mut series = Vec::new();
            for &phi in phis {
                for &d in directions {
                    for h in 1..=orders {
                        let mut pts: Vec<(f64, f64)> = points
                            .iter()
                            .filter(|p| p.direction == d && p.phi2 == phi)
                            .filter_map(|p| {
                                let o =
                                    p.orders.iter().find(|o| o.stage == stage && o.order == h)?;
                                Some((speed_axis_value(train, p.omega1), level(o)?))
                            })
                            .collect();
                        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                        let phasing = if phis.len() > 1 {
                            format!(", phi2 = {phi}")
                        } else {
                            String::new()
                        };
                        series.push(Series {
                            name: format!("order {h}, {}{phasing}", branch_name(d)),
                            points: pts,
                            style: branch_style(d),
                        });
                    }
                }
            }
            let title = format!("{name}: stage {stage} mesh orders, {y_label}");
            charts.push((axes(title, x_label, y_label), series));
        }
        let svg = panels(&charts, SIZE)?;
        write_file(&out.join(format!("sweep_orders_{file}.svg")), &svg)?;
    }
    Ok(())
}

/// Percentage decline of the RMS velocities against Omega1 (paper Fig. 11),
/// with the gain against the as-drawn phi2 = 0 dashed.
pub fn decline_plot(out: &Path, name: &str, train: &GearTrain, rows: &[Decline]) -> Result<()> {
    let x = |w: f64| speed_axis_value(train, w);
    let mut series = Vec::new();
    for (label, pick) in [
        (
            "q1'",
            (|r: &Decline| &r.dq1) as fn(&Decline) -> &gearopt::analysis::sweep::DeclineMeasure,
        ),
        ("q2'", |r: &Decline| &r.dq2),
        ("q3'", |r: &Decline| &r.dq3),
    ] {
        series.push(Series {
            name: format!("decline {label} (worst to best)"),
            points: rows
                .iter()
                .map(|r| (x(r.omega1), pick(r).decline_pct))
                .collect(),
            style: Style::Line,
        });
        series.push(Series {
            name: format!("gain {label} vs phi2 = 0"),
            points: rows
                .iter()
                .map(|r| (x(r.omega1), pick(r).gain_vs_zero_pct))
                .collect(),
            style: Style::Dashed,
        });
    }
    let svg = line_plot(
        &axes(
            format!("{name}: vibration reduction by phasing"),
            speed_axis_label(train),
            "reduction of RMS velocity by the best phi2 (%)",
        ),
        &series,
        SIZE,
    )?;
    write_file(&out.join("decline.svg"), &svg)
}

/// Poincare points of q1 and q2 against the parameter, with the Lyapunov
/// exponent under them when computed (paper Figs. 12, 14).
/// `x` gives the abscissa of a point (the parameter value, or the speed
/// axis value), `param` its axis label.
pub fn bifurcation_plot(
    out: &Path,
    name: &str,
    param: &str,
    x: &dyn Fn(&BifurcationPoint) -> f64,
    points: &[BifurcationPoint],
) -> Result<()> {
    let scatter = |pick: fn(&BifurcationPoint) -> &Vec<f64>| -> Vec<(f64, f64)> {
        points
            .iter()
            .flat_map(|p| pick(p).iter().map(move |v| (x(p), *v)))
            .collect()
    };
    let mut list = vec![
        (
            axes(
                format!("{name}: Poincare section of q1"),
                param,
                "q1 (b_n), once per system period",
            ),
            vec![Series {
                name: "q1 every T_sys".into(),
                points: scatter(|p| &p.poincare_q1),
                style: Style::Points,
            }],
        ),
        (
            axes(
                format!("{name}: Poincare section of q2"),
                param,
                "q2 (b_n), once per system period",
            ),
            vec![Series {
                name: "q2 every T_sys".into(),
                points: scatter(|p| &p.poincare_q2),
                style: Style::Points,
            }],
        ),
    ];
    if points.iter().any(|p| p.lle.is_some()) {
        let lle: Vec<(f64, f64)> = points
            .iter()
            .filter_map(|p| p.lle.map(|l| (x(p), l)))
            .collect();
        let zero = vec![(x(&points[0]), 0.0), (x(&points[points.len() - 1]), 0.0)];
        list.push((
            axes(
                format!("{name}: largest Lyapunov exponent"),
                param,
                "LLE (per unit tau)",
            ),
            vec![
                Series {
                    name: "LLE".into(),
                    points: lle,
                    style: Style::Line,
                },
                Series {
                    name: "zero".into(),
                    points: zero,
                    style: Style::Dashed,
                },
            ],
        ));
    }
    let height = 300 * list.len() as u32;
    write_file(&out.join("bifurcation.svg"), &panels(&list, (900, height))?)
}

/// Phase portraits q_i vs q_i' of both stages with the Poincare points marked
/// (paper Fig. 13).
pub fn portrait_plot(
    out: &Path,
    name: &str,
    r: &Response,
    speed_rpm: Option<f64>,
    hist: &History,
) -> Result<()> {
    let rpm = speed_rpm.map(|v| format!(", {v} rpm")).unwrap_or_default();
    for (stage, (q, dq)) in [(1, (1, 4)), (2, (2, 5))] {
        let orbit: Vec<(f64, f64)> = hist.rows.iter().map(|row| (row[q], row[dq])).collect();
        let marks: Vec<(f64, f64)> = r.poincare.iter().map(|y| (y[q - 1], y[dq - 1])).collect();
        let title = format!(
            "{name}: phase portrait of stage {stage} (Omega1 = {}{rpm}, phi2 = {}, {})",
            r.omega1, r.phi2, r.period
        );
        let svg = line_plot(
            &axes(
                title,
                &format!("q{stage} (b_n)"),
                &format!("q{stage}' (b_n w_n)"),
            ),
            &[
                Series {
                    name: "orbit".into(),
                    points: orbit,
                    style: Style::Line,
                },
                Series {
                    name: "Poincare points".into(),
                    points: marks,
                    style: Style::Points,
                },
            ],
            SIZE,
        )?;
        write_file(&out.join(format!("portrait_q{stage}.svg")), &svg)?;
    }
    Ok(())
}
