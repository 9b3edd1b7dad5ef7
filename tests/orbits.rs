//! Periodic orbits by shooting and continuation (issue 11): closed forms,
//! independent references, and the paper design against brute-force sweeps.

use gearopt::analysis::simulate;
use gearopt::analysis::sweep::{Direction, Sweep, sweep};
use gearopt::model::GearTrain;
use gearopt::orbits::floquet::unstable_counts;
use gearopt::orbits::{
    ContinuationSettings, Crossing, Family, Flow, GearFamily, GearFlow, Mat, Method,
    ShootingSettings, continue_branch, multipliers, shoot,
};
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use gearopt::stiffness::FourierShape;
use nalgebra::Complex;
use std::f64::consts::PI;

/// `x'' + 2 zeta w x' + w^2 x + alpha x^3 = F cos(W t) + (delta_m + eps cos(W t)) x`-type
/// test oscillators: a forced Duffing oscillator with an optional
/// parametric term `eps cos(W t) x` (Mathieu), `n` RK4 steps per period.
#[derive(Clone, Copy)]
struct Osc {
    w: f64,
    zeta: f64,
    alpha: f64,
    eps: f64,
    force: f64,
    omega: f64,
    n: usize,
}

impl Osc {
    fn h(&self) -> f64 {
        2.0 * PI / (self.omega * self.n as f64)
    }
    fn t(&self, j: usize) -> f64 {
        (j % (2 * self.n)) as f64 * 0.5 * self.h()
    }
    fn stiffness(&self, j: usize) -> f64 {
        self.w * self.w + self.eps * (self.omega * self.t(j)).cos()
    }
}

impl Flow<2> for Osc {
    fn step(&self) -> f64 {
        self.h()
    }
    fn segment_steps(&self) -> usize {
        self.n
    }
    fn segments(&self) -> usize {
        1
    }
    fn field(&self, j: usize, y: &[f64; 2]) -> [f64; 2] {
        let t = self.t(j);
        [
            y[1],
            self.force * (self.omega * t).cos()
                - 2.0 * self.zeta * self.w * y[1]
                - self.stiffness(j) * y[0]
                - self.alpha * y[0].powi(3),
        ]
    }
    fn jacobian(&self, j: usize, y: &[f64; 2]) -> Mat<2> {
        Mat::<2>::new(
            0.0,
            1.0,
            -self.stiffness(j) - 3.0 * self.alpha * y[0] * y[0],
            -2.0 * self.zeta * self.w,
        )
    }
}

/// The oscillator as a family in the forcing frequency.
struct InOmega(Osc);

impl Family<2> for InOmega {
    type Flow = Osc;
    fn flow(&self, p: f64) -> gearopt::Result<Osc> {
        Ok(Osc { omega: p, ..self.0 })
    }
}

fn linear(n: usize) -> Osc {
    Osc {
        w: 1.0,
        zeta: 0.05,
        alpha: 0.0,
        eps: 0.0,
        force: 0.7,
        omega: 0.83,
        n,
    }
}

#[test]
fn linear_oscillator_orbit_matches_the_closed_form() {
    let o = linear(400);
    // x = Re(X e^{i W t}), X = F / (w^2 - W^2 + 2 i zeta w W).
    let x = Complex::new(o.force, 0.0)
        / Complex::new(o.w * o.w - o.omega * o.omega, 2.0 * o.zeta * o.w * o.omega);
    let exact = [x.re, -o.omega * x.im];
    let err = |n: usize| {
        let orbit = shoot(&linear(n), &[0.0, 0.0], &ShootingSettings::default());
        assert!(orbit.converged, "n = {n}: {}", orbit.eval.rel);
        assert!(orbit.eval.rel <= 1e-10);
        // A linear map: Newton lands in one step (a second only polishes rounding).
        assert!(orbit.iterations <= 2, "{} iterations", orbit.iterations);
        let y = orbit.y0();
        ((y[0] - exact[0]).powi(2) + (y[1] - exact[1]).powi(2)).sqrt() / x.norm()
    };
    let (e200, e400) = (err(200), err(400));
    // RK4's global error, about N (h w)^5 / 120 per period: 1.3e-7 at 200
    // steps, 4e-9 at 400.
    assert!(e400 < 1e-8, "relative error {e400:e} at 400 steps");
    // RK4's h^4: halving the step divides the error by about 16.
    let order = (e200 / e400).log2();
    eprintln!("linear oscillator: error {e200:e} (200 steps), {e400:e} (400), order {order}");
    assert!(
        (order - 4.0).abs() < 0.2,
        "observed order {order} ({e200:e}, {e400:e})"
    );
    // Multipliers of the linear system: exp(lambda T), lambda = -zeta w +- i w sqrt(1 - zeta^2).
    // At 400 steps (RK4's error in exp(lambda h)^N is about N (h |lambda|)^5 / 120 = 4e-9).
    let orbit = shoot(&linear(400), &[0.0, 0.0], &ShootingSettings::default());
    let mu = multipliers(&orbit.eval.monodromy());
    let t = 2.0 * PI / o.omega;
    let lam = Complex::new(-o.zeta * o.w, o.w * (1.0 - o.zeta * o.zeta).sqrt());
    let want = (lam * t).exp();
    let got = if mu[0].im > 0.0 { mu[0] } else { mu[1] };
    assert!((got - want).norm() < 1e-8 * want.norm(), "{got} vs {want}");
}

/// Independent reference: the 2x2 fundamental matrix of the Mathieu
/// equation by plain RK4 at `steps` steps over one period, columns
/// integrated separately with the equation written out here.
fn mathieu_reference(o: &Osc, steps: usize) -> [Complex<f64>; 2] {
    let t_end = 2.0 * PI / o.omega;
    let h = t_end / steps as f64;
    let f = |t: f64, y: [f64; 2]| {
        [
            y[1],
            -2.0 * o.zeta * o.w * y[1] - (o.w * o.w + o.eps * (o.omega * t).cos()) * y[0],
        ]
    };
    let mut cols = [[1.0, 0.0], [0.0, 1.0]];
    for y in cols.iter_mut() {
        for k in 0..steps {
            let t = k as f64 * h;
            let k1 = f(t, *y);
            let k2 = f(
                t + h / 2.0,
                [y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]],
            );
            let k3 = f(
                t + h / 2.0,
                [y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]],
            );
            let k4 = f(t + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
            for i in 0..2 {
                y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    // Eigenvalues of [[a, b], [c, d]] = columns (a, c), (b, d).
    let (a, c, b, d) = (cols[0][0], cols[0][1], cols[1][0], cols[1][1]);
    let tr = a + d;
    let det = a * d - b * c;
    let disc = Complex::new(tr * tr - 4.0 * det, 0.0).sqrt();
    let mut mu = [(tr + disc) / 2.0, (tr - disc) / 2.0];
    mu.sort_by(|x, y| y.norm().total_cmp(&x.norm()).then(y.im.total_cmp(&x.im)));
    mu
}

#[test]
fn mathieu_multipliers_match_an_independent_reference() {
    // delta = w^2, eps cos(t): inside the first instability tongue near
    // delta = 1/4 (period doubling: a real multiplier below -1), and a
    // stable point between the tongues (a complex pair inside the circle).
    for (w2, eps, unstable) in [(0.25, 0.3, true), (0.6, 0.3, false)] {
        let o = Osc {
            w: f64::sqrt(w2),
            zeta: 0.02 / f64::sqrt(w2),
            alpha: 0.0,
            eps,
            force: 0.1,
            omega: 1.0,
            n: 1000,
        };
        let orbit = shoot(&o, &[0.0, 0.0], &ShootingSettings::default());
        assert!(orbit.converged, "{}", orbit.eval.rel);
        let mu = multipliers(&orbit.eval.monodromy());
        let reference = mathieu_reference(&o, 20_000);
        for (m, r) in mu.iter().zip(&reference) {
            eprintln!(
                "Mathieu w2 = {w2}: multiplier {m} vs reference {r}: {:e}",
                (m - r).norm()
            );
            assert!((m - r).norm() < 1e-8, "{mu:?} vs {reference:?}");
        }
        // Liouville: mu1 mu2 = exp(-2 zeta w T) = exp(-0.04 * 2 pi).
        let prod = (mu[0] * mu[1]).re;
        assert!(
            (prod / (-0.04 * 2.0 * PI).exp() - 1.0).abs() < 1e-9,
            "{prod}"
        );
        assert_eq!(!gearopt::orbits::is_stable(&mu), unstable, "{mu:?}");
        if unstable {
            assert_eq!(unstable_counts(&mu), [0, 1, 0], "{mu:?}");
        } else {
            assert!(mu[0].im != 0.0, "{mu:?}");
        }
    }
}

/// Turning points `Omega` of the first-order harmonic balance of
/// `x'' + 2 zeta x' + x + alpha x^3 = F cos(Omega t)`:
/// `a^2 [(1 + 3/4 alpha a^2 - Omega^2)^2 + (2 zeta Omega)^2] = F^2`, as the
/// extrema of `Omega^2(a)` on its two roots. Returns `(Omega, a)` ascending in Omega.
fn harmonic_balance_folds(zeta: f64, alpha: f64, force: f64) -> Vec<(f64, f64)> {
    let roots = |a: f64| {
        let k = 1.0 + 0.75 * alpha * a * a;
        let d = (k - 2.0 * zeta * zeta).powi(2) - k * k + force * force / (a * a);
        (d >= 0.0).then(|| {
            [
                k - 2.0 * zeta * zeta + d.sqrt(),
                k - 2.0 * zeta * zeta - d.sqrt(),
            ]
        })
    };
    let n = 200_000;
    let a_max = force / (2.0 * zeta) * 1.5;
    let grid: Vec<f64> = (1..n).map(|i| a_max * i as f64 / n as f64).collect();
    let mut folds = Vec::new();
    for r in 0..2 {
        let w: Vec<Option<f64>> = grid.iter().map(|&a| roots(a).map(|x| x[r])).collect();
        for i in 1..n - 2 {
            if let (Some(a), Some(b), Some(c)) = (w[i - 1], w[i], w[i + 1])
                && ((b > a && b > c) || (b < a && b < c))
            {
                // Parabolic refinement of the extremum.
                let den = a - 2.0 * b + c;
                let off = 0.5 * (a - c) / den;
                let w2 = b - 0.25 * (a - c) * off;
                folds.push((w2.sqrt(), grid[i] + off * (grid[1] - grid[0])));
            }
        }
    }
    folds.sort_by(|x, y| x.0.total_cmp(&y.0));
    folds
}

#[test]
fn duffing_folds_match_the_harmonic_balance() {
    let (zeta, alpha, force) = (0.002, 0.01, 0.008);
    let o = Osc {
        w: 1.0,
        zeta,
        alpha,
        eps: 0.0,
        force,
        omega: 0.95,
        n: 400,
    };
    let hb = harmonic_balance_folds(zeta, alpha, force);
    assert_eq!(hb.len(), 2, "{hb:?}");
    let settings = ContinuationSettings::default();
    let b = continue_branch(&InOmega(o), [0.95, 1.06], &[0.0, 0.0], &settings).unwrap();
    let folds: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind == Crossing::Fold)
        .collect();
    assert_eq!(
        folds.len(),
        2,
        "{:?}",
        b.special.iter().map(|s| s.point.param).collect::<Vec<_>>()
    );
    let mut found: Vec<(f64, f64)> = folds
        .iter()
        .map(|s| (s.point.param, s.point.amplitude[0]))
        .collect();
    found.sort_by(|x, y| x.0.total_cmp(&y.0));
    for ((w, a), (w_hb, a_hb)) in found.iter().zip(&hb) {
        // First-order harmonic balance neglects O((alpha a^2)^2) in the frequency.
        let tol = (alpha * a_hb * a_hb).powi(2);
        eprintln!("fold {w} (a = {a}) vs harmonic balance {w_hb} (a = {a_hb}), tol {tol:e}");
        assert!((w - w_hb).abs() < tol, "fold {w} vs {w_hb}");
        assert!((a / a_hb - 1.0).abs() < 0.02, "amplitude {a} vs {a_hb}");
    }
    // A smooth system: one multiplier at +1 at each fold, and the branch is
    // unstable exactly between them.
    for s in &folds {
        let near = s
            .point
            .multipliers
            .iter()
            .map(|m| (m - 1.0).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-3, "{:?}", s.point.multipliers);
    }
    let (i0, i1) = (
        folds[0].after.min(folds[1].after),
        folds[0].after.max(folds[1].after),
    );
    for (i, p) in b.points.iter().enumerate() {
        assert_eq!(p.stable, !(i > i0 && i <= i1), "point {i} at {}", p.param);
    }
}

fn constant_stiffness_train() -> GearTrain {
    let mut t = GearTrain::paper(40, 20, 0.08);
    t.shapes = [FourierShape::constant(), FourierShape::constant()];
    t.params.f1 = 3.0;
    t.params.f2 = 3.0;
    t
}

#[test]
fn linear_limit_multipliers_are_exp_lambda_t() {
    let train = constant_stiffness_train();
    let omega1 = 0.8;
    let flow = GearFlow::new(&train, omega1, 0.1, 2000).unwrap();
    let orbit = shoot(
        &flow,
        &[2.0, 2.0, 0.0, 0.0, 0.0, 0.0],
        &ShootingSettings::default(),
    );
    assert!(
        orbit.converged && orbit.eval.rel <= 1e-10,
        "{}",
        orbit.eval.rel
    );
    // No backlash reached: both meshes stay in contact over the whole orbit.
    let lo = orbit.eval.stats.lo;
    assert!(lo[0] > 1.0 && lo[1] > 1.0, "{lo:?}");
    let t_sys = 2.0 * 2.0 * PI / omega1;
    let mu = multipliers(&orbit.eval.monodromy());
    let lam = train
        .coefficients()
        .mean_state_matrix()
        .complex_eigenvalues();
    let mut used = [false; 6];
    for l in lam.iter() {
        let want = (l * t_sys).exp();
        let (k, d) = mu
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, m)| (k, (m - want).norm()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        used[k] = true;
        eprintln!(
            "linear limit: exp(lambda T) = {want}: relative deviation {:e}",
            d / want.norm()
        );
        assert!(
            d <= 1e-8 * want.norm(),
            "exp(lambda T) = {want}: nearest multiplier off by {d:e}"
        );
    }
}

fn paper_family(train: &GearTrain) -> (GearFamily<'_>, SimSettings) {
    let s = SimSettings::default();
    (GearFamily::new(train, 0.0, &s, 0.5).unwrap(), s)
}

#[test]
fn orbit_rms_matches_a_long_simulation_at_stable_points() {
    let train = GearTrain::paper(40, 20, 0.08);
    let (fam, base) = paper_family(&train);
    let sim = SimSettings {
        transient: Transient::Auto,
        transient_tol: 1e-12,
        transient_cap_periods: 20_000,
        measure_periods: 200,
        ..fam.sim_settings(&base)
    };
    // 0.6: the only orbit; 0.70 high branch (reached from the orbit's start
    // state perturbed by 1e-3), 0.70 low branch (from rest).
    let b = continue_branch(
        &fam,
        [0.5, 1.0],
        &[0.0; 6],
        &ContinuationSettings::default(),
    )
    .unwrap();
    let mut checked = 0;
    for (w, high) in [(0.6, false), (0.70, false), (0.70, true)] {
        let p = b
            .points
            .iter()
            .filter(|p| p.stable)
            .filter(|p| (p.param - w).abs() < 0.02)
            .filter(|p| (p.rms[3] > 0.15) == high)
            .min_by(|a, c| (a.param - w).abs().total_cmp(&(c.param - w).abs()))
            .unwrap();
        let start = if high {
            p.y0.map(|v| v * (1.0 + 1e-3))
        } else {
            [0.0; 6]
        };
        let r = simulate(&train, p.param, 0.0, &sim, &start, None).unwrap();
        assert!(r.transient.converged, "{:?}", r.transient);
        let rms = r.rms.to_array();
        for (k, got) in rms.iter().enumerate() {
            let rel = (got - p.rms[k]).abs() / p.rms[k];
            eprintln!(
                "RMS at Omega1 {} dof {k}: orbit {} vs simulate {got}: {rel:e}",
                p.param, p.rms[k]
            );
            assert!(
                rel < 1e-6,
                "Omega1 {} dof {k}: {} vs {} ({rel:e})",
                p.param,
                got,
                p.rms[k]
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 3);
}

/// Where a continuation sweep jumps: the pair of neighbouring speeds with
/// the largest relative change of RMS q1'.
fn jump(points: &[(f64, f64)]) -> (f64, f64) {
    let (i, _) = points
        .windows(2)
        .enumerate()
        .map(|(i, w)| (i, (w[1].1 - w[0].1).abs() / w[0].1.max(w[1].1)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let (a, b) = (points[i].0, points[i + 1].0);
    (a.min(b), a.max(b))
}

#[test]
fn paper_folds_bracket_the_brute_force_jumps() {
    let train = GearTrain::paper(40, 20, 0.08);
    let (fam, base) = paper_family(&train);
    let b = continue_branch(
        &fam,
        [0.5, 1.0],
        &[0.0; 6],
        &ContinuationSettings::default(),
    )
    .unwrap();
    let folds: Vec<f64> = b
        .special
        .iter()
        .filter(|s| s.kind == Crossing::Fold)
        .map(|s| s.point.param)
        .collect();
    assert_eq!(folds.len(), 2, "{:?}", b.special);
    let (lo, hi) = (folds[0].min(folds[1]), folds[0].max(folds[1]));
    assert!((0.72..0.74).contains(&hi), "upper fold {hi}");
    // Brute force at a fine step, with the orbit's step count.
    let step = 0.001;
    let omegas: Vec<f64> = (0..=100).map(|k| 0.66 + k as f64 * step).collect();
    let sim = fam.sim_settings(&base);
    let pts = sweep(
        &train,
        &omegas,
        &[0.0],
        Sweep::Both,
        &sim,
        &[0.0; 6],
        &|_| {},
    )
    .unwrap();
    let branch = |d: Direction| -> Vec<(f64, f64)> {
        pts.iter()
            .filter(|p| p.direction == d)
            .map(|p| (p.omega1, p.rms.dq1))
            .collect()
    };
    let (up, down) = (jump(&branch(Direction::Up)), jump(&branch(Direction::Down)));
    eprintln!("folds {lo} {hi}; up-sweep jump {up:?}, down-sweep jump {down:?}");
    assert!(up.0 < hi && hi <= up.1, "up-sweep jump {up:?} vs fold {hi}");
    assert!(
        down.0 <= lo && lo < down.1,
        "down-sweep jump {down:?} vs fold {lo}"
    );
}

#[test]
fn shooting_methods_agree_on_an_unstable_orbit() {
    // The middle (unstable) branch of the paper design: single and
    // multiple shooting find the same orbit with the same multipliers.
    let train = GearTrain::paper(40, 20, 0.08);
    let (fam, _) = paper_family(&train);
    let b = continue_branch(
        &fam,
        [0.5, 1.0],
        &[0.0; 6],
        &ContinuationSettings::default(),
    )
    .unwrap();
    let p = b
        .points
        .iter()
        .find(|p| !p.stable && p.multipliers[0].norm() > 2.0)
        .unwrap();
    let flow = fam.flow(p.param).unwrap();
    let guess = p.y0.map(|v| v + 1e-4);
    let run = |method| {
        shoot(
            &flow,
            &guess,
            &ShootingSettings {
                method,
                ..Default::default()
            },
        )
    };
    let (single, multiple) = (run(Method::Single), run(Method::Multiple));
    assert!(single.converged && multiple.converged);
    assert_eq!(single.states.len(), 1);
    assert_eq!(multiple.states.len(), 2);
    let (a, c) = (single.y0(), multiple.y0());
    for k in 0..6 {
        assert!(
            (a[k] - c[k]).abs() < 1e-9 * a[k].abs().max(1.0),
            "{a:?} vs {c:?}"
        );
        assert!(
            (a[k] - p.y0[k]).abs() < 1e-9 * a[k].abs().max(1.0),
            "{a:?} vs {:?}",
            p.y0
        );
    }
    let (ma, mb) = (
        multipliers(&single.eval.monodromy()),
        multipliers(&multiple.eval.monodromy()),
    );
    assert!(
        (ma[0] - mb[0]).norm() < 1e-8 * ma[0].norm(),
        "{ma:?} vs {mb:?}"
    );
    assert!(
        ma[0].norm() > 1.0 && ma[0].im == 0.0 && ma[0].re > 0.0,
        "{ma:?}"
    );
}

#[test]
fn subharmonic_period_request_finds_the_same_orbit_twice_around() {
    // A 1T orbit is also a 2T orbit: with --period 2 its multipliers are the squares.
    let train = GearTrain::paper(40, 20, 0.08);
    let flow = GearFlow::new(&train, 0.6, 0.0, 200).unwrap();
    let sim = SimSettings {
        steps_per_period: StepsPerPeriod::Fixed(200),
        ..SimSettings::default()
    };
    let r = simulate(&train, 0.6, 0.0, &sim, &[0.0; 6], None).unwrap();
    let one = shoot(&flow, &r.final_state, &ShootingSettings::default());
    let two = shoot(
        &flow,
        &r.final_state,
        &ShootingSettings {
            period: 2,
            ..Default::default()
        },
    );
    assert!(one.converged && two.converged);
    let (m1, m2) = (
        multipliers(&one.eval.monodromy()),
        multipliers(&two.eval.monodromy()),
    );
    let mut used = vec![false; m2.len()];
    for a in &m1 {
        let (k, d) = m2
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, b)| (k, (a * a - b).norm()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .unwrap();
        used[k] = true;
        assert!(
            d < 1e-9,
            "{a} squared: nearest 2T multiplier off by {d:e} ({m2:?})"
        );
    }
    // The same orbit: the 2T solve starts where the 1T orbit starts.
    for k in 0..6 {
        assert!((one.y0()[k] - two.y0()[k]).abs() < 1e-9 * one.y0()[k].abs().max(1.0));
    }
}

#[test]
fn paper_branch_summary_names_the_coexistence_interval() {
    let train = GearTrain::paper(40, 20, 0.08);
    let (fam, _) = paper_family(&train);
    let b = continue_branch(
        &fam,
        [0.5, 1.0],
        &[0.0; 6],
        &ContinuationSettings::default(),
    )
    .unwrap();
    let folds = gearopt::orbits::summary::fold_params(&b);
    let st = gearopt::orbits::summary::stretches(&b);
    // stable up to the upper fold, unstable back to the lower fold, stable again.
    assert_eq!(
        st.iter().map(|s| s.stable).collect::<Vec<_>>(),
        [true, false, true]
    );
    assert_eq!((st[0].from, st[2].to), (0.5, 1.0));
    assert_eq!((st[0].to, st[1].from), (folds[1], folds[1]));
    assert_eq!((st[1].to, st[2].from), (folds[0], folds[0]));
    assert_eq!(
        gearopt::orbits::summary::coexistence(&b),
        vec![[folds[0], folds[1]]]
    );
}

// ---- The command line ----

/// `gearopt orbits ARGS`, run in a fresh temporary folder (default outputs
/// land there, not in the working tree).
fn gearopt_orbits(args: &[&str]) -> std::process::Output {
    let cwd = tempfile::tempdir().unwrap();
    assert_cmd::Command::cargo_bin("gearopt")
        .unwrap()
        .current_dir(cwd.path())
        .arg("orbits")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn cli_json_lists_the_branch_and_its_folds_in_branch_order() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = gearopt_orbits(&[
        concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-40-20.toml"),
        "--omega1",
        "0.5:1.0",
        "--phi2",
        "0",
        "--no-sweep",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let points = v["points"].as_array().unwrap();
    assert!(points.len() > 20);
    assert_eq!(points[0]["omega1"], 0.5);
    assert_eq!(points.last().unwrap()["omega1"], 1.0);
    for p in points {
        // Dimensionless design: no speed_rpm.
        assert!(p.get("speed_rpm").is_none());
        assert_eq!(p["multipliers"].as_array().unwrap().len(), 6);
        assert_eq!(p["multipliers"][0].as_array().unwrap().len(), 2);
        for k in ["q1", "q2", "q3", "dq1", "dq2", "dq3"] {
            assert!(p["rms"][k].as_f64().unwrap() > 0.0);
        }
        assert!(p["stable"].is_boolean());
    }
    let special = v["special"].as_array().unwrap();
    let kinds: Vec<&str> = special
        .iter()
        .map(|s| s["kind"].as_str().unwrap())
        .collect();
    assert_eq!(kinds, ["fold", "fold"]);
    // Branch order: the upper fold (jump up on run-up) comes first.
    let w: Vec<f64> = special
        .iter()
        .map(|s| s["omega1"].as_f64().unwrap())
        .collect();
    assert!(
        (0.72..0.74).contains(&w[0]) && (0.66..0.70).contains(&w[1]),
        "{w:?}"
    );
    // Unstable exactly between the folds, in branch order.
    let flags: Vec<bool> = points
        .iter()
        .map(|p| p["stable"].as_bool().unwrap())
        .collect();
    let changes = flags.windows(2).filter(|x| x[0] != x[1]).count();
    assert_eq!(changes, 2, "{flags:?}");
    for f in [
        "orbits.csv",
        "orbits_special.csv",
        "orbits.json",
        "orbits.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("orbits.csv")).unwrap();
    assert_eq!(csv.lines().count(), points.len() + 1);
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("orbits.json")).unwrap()).unwrap();
    assert_eq!(file, v);
}

#[test]
fn cli_text_names_the_jump_speeds_and_the_coexistence_interval() {
    let dir = tempfile::tempdir().unwrap();
    let o = gearopt_orbits(&[
        "--omega1",
        "0.5:1.0",
        "--phi2",
        "0",
        "--sweep-step",
        "0.01",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("fold             at Omega1 = 0.729057"),
        "{text}"
    );
    assert!(
        text.contains("fold             at Omega1 = 0.679502"),
        "{text}"
    );
    assert!(
        text.contains("coexisting stable orbits: between Omega1 = 0.679502 and Omega1 = 0.729057"),
        "{text}"
    );
    assert!(
        text.contains("brute-force sweep up: jump between Omega1 = 0.72 and Omega1 = 0.73"),
        "{text}"
    );
    assert!(
        text.contains("brute-force sweep down: jump between Omega1 = 0.67 and Omega1 = 0.68"),
        "{text}"
    );
}

#[test]
fn cli_bad_input_is_a_usage_error_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    for (args, needle) in [
        (vec!["--omega1", "1.0:0.5"], "--omega1"),
        (vec!["--omega1", "0.5"], "--omega1"),
        (vec!["--omega1", "0:1"], "--omega1"),
        (vec!["--omega1", "0.5:1", "--phi2", "1.5"], "--phi2"),
        (vec!["--speed-rpm", "1000:2000"], "--speed-rpm"),
        (vec!["--omega1", "0.5:1", "--max-step", "-1"], "--max-step"),
        (
            vec!["--omega1", "0.5:1", "--sweep-step", "0"],
            "--sweep-step",
        ),
        (
            vec!["--omega1", "0.5:1", "--max-steps", "1000"],
            "--max-steps",
        ),
        (vec!["--omega1", "0.5:1", "--period", "0"], "--period"),
    ] {
        let mut all = args.clone();
        all.extend(["--out", d]);
        let o = gearopt_orbits(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
    }
}

/// `det(M + I)` of the Mathieu equation from the independent reference.
fn mathieu_pd_test(o: &Osc) -> f64 {
    let mu = mathieu_reference(o, 20_000);
    ((1.0 + mu[0]) * (1.0 + mu[1])).re
}

#[test]
fn period_doubling_is_located_and_the_doubled_branch_is_followed() {
    // x'' + 2 zeta x' + (1 + eps cos(W t)) x + alpha x^3 = 0: the trivial
    // orbit loses stability by period doubling at the edges of the
    // principal parametric resonance W ~ 2, where a 2T branch bifurcates.
    let o = Osc {
        w: 1.0,
        zeta: 0.01,
        alpha: 0.1,
        eps: 0.2,
        force: 0.0,
        omega: 1.8,
        n: 400,
    };
    let settings = ContinuationSettings::default();
    let b = continue_branch(&InOmega(o), [1.8, 2.2], &[0.0, 0.0], &settings).unwrap();
    let pds: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind == Crossing::PeriodDoubling)
        .collect();
    assert_eq!(pds.len(), 2, "{:?}", b.special);
    for s in &pds {
        // Independent location: det(M + I) = 0 by bisection on the reference.
        let f = |w: f64| mathieu_pd_test(&Osc { omega: w, ..o });
        let (mut lo, mut hi) = (s.point.param - 0.01, s.point.param + 0.01);
        assert!(f(lo) * f(hi) < 0.0);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let w_ref = 0.5 * (lo + hi);
        eprintln!("period doubling at {} vs reference {w_ref}", s.point.param);
        assert!(
            (s.point.param - w_ref).abs() < 1e-7,
            "{} vs {w_ref}",
            s.point.param
        );
        let near = s
            .point
            .multipliers
            .iter()
            .map(|m| (m + 1.0).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(near < 1e-6, "{:?}", s.point.multipliers);
    }
    // Unstable (a multiplier below -1) between the two, stable outside.
    let (w0, w1) = (pds[0].point.param, pds[1].point.param);
    for p in &b.points {
        let inside = p.param > w0.min(w1) && p.param < w0.max(w1);
        assert_eq!(p.stable, !inside, "at {}", p.param);
    }
    // The 2T branch from the lower period doubling (supercritical for a
    // hardening spring): stable, truly of period 2T, growing in amplitude
    // with the speed like the averaging solution
    // (1 + 3/4 alpha a^2 - nu^2)^2 + (2 zeta nu)^2 = eps^2 / 4, nu = W / 2.
    let lower = if w0 < w1 { pds[0] } else { pds[1] };
    let b2 = gearopt::orbits::switch_at_period_doubling(&InOmega(o), lower, [1.8, 2.2], &settings)
        .unwrap();
    assert!(b2.points.len() > 10, "{:?}", b2.end);
    assert_eq!(b2.end, gearopt::orbits::BranchEnd::Range);
    let last = b2.points.last().unwrap();
    assert!((last.param - 2.2).abs() < 1e-12, "{}", last.param);
    for p in &b2.points {
        assert!(p.param >= lower.point.param - 1e-9, "{}", p.param);
        assert!(
            p.stable,
            "2T orbit at {} unstable: {:?}",
            p.param, p.multipliers
        );
        // Not a 1T orbit: one forcing period does not close it.
        let flow = InOmega(o).flow(p.param).unwrap();
        let mut y = p.y0;
        gearopt::orbits::flow::advance(&flow, 0, flow.period_steps(), &mut y, None);
        let gap = ((y[0] - p.y0[0]).powi(2) + (y[1] - p.y0[1]).powi(2)).sqrt();
        assert!(gap > 1e-3, "at {}: 1T gap {gap:e}", p.param);
    }
    let nu = last.param / 2.0;
    let a2 = 4.0 / (3.0 * o.alpha)
        * (nu * nu - 1.0 + (o.eps * o.eps / 4.0 - 4.0 * o.zeta * o.zeta * nu * nu).sqrt());
    let a = last.amplitude[0];
    eprintln!(
        "2T amplitude at {}: {a} vs averaging {}",
        last.param,
        a2.sqrt()
    );
    assert!((a / a2.sqrt() - 1.0).abs() < 0.05, "{a} vs {}", a2.sqrt());
}

#[test]
fn check_lists_the_jump_speeds_and_the_coexistence_interval() {
    let band = [
        concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-40-20.toml"),
        "--set",
        "operating.omega1=[0.5,1.0]",
        "--quiet",
    ];
    let run = |json: bool| {
        let mut args = vec!["check"];
        args.extend(band);
        if json {
            args.push("--json");
        }
        let cwd = tempfile::tempdir().unwrap();
        let o = assert_cmd::Command::cargo_bin("gearopt")
            .unwrap()
            .current_dir(cwd.path())
            .args(&args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let text = run(false);
    assert!(
        text.contains("Jump speeds (folds of the periodic response, where a stable orbit ends and the gears jump to another): Omega1 = 0.679502, Omega1 = 0.729057."),
        "{text}"
    );
    assert!(
        text.contains("Between Omega1 = 0.679502 and Omega1 = 0.729057 two stable orbits coexist"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_str(&run(true)).unwrap();
    let folds: Vec<f64> = v["jumps"]["folds_omega1"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(folds.len(), 2);
    assert!(
        (folds[0] - 0.679502).abs() < 1e-6 && (folds[1] - 0.729057).abs() < 1e-6,
        "{folds:?}"
    );
    assert_eq!(
        v["jumps"]["coexistence_omega1"][0][0].as_f64().unwrap(),
        folds[0]
    );
    // The branch crossed the band, and says where it looked.
    assert_eq!(v["jumps"]["end"]["reason"], "range", "{}", v["jumps"]);
    let covered = &v["jumps"]["covered_omega1"];
    let (lo, hi) = (covered[0].as_f64().unwrap(), covered[1].as_f64().unwrap());
    assert!(lo < folds[0] && hi > folds[1], "{covered}");
    // The check's own keys stay at the top level.
    assert!(v.get("decision").is_some(), "{v}");
}

#[test]
fn cli_period_two_finds_the_same_folds_on_the_doubled_orbits() {
    let dir = tempfile::tempdir().unwrap();
    let folds = |period: &str| -> Vec<f64> {
        let o = gearopt_orbits(&[
            "--omega1",
            "0.5:1.0",
            "--phi2",
            "0",
            "--period",
            period,
            "--no-sweep",
            "--json",
            "--out",
            dir.path().to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["period"], period.parse::<u64>().unwrap());
        v["special"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s["omega1"].as_f64().unwrap())
            .collect()
    };
    let (one, two) = (folds("1"), folds("2"));
    assert_eq!(one.len(), 2);
    assert_eq!(two.len(), 2, "{two:?}");
    for (a, b) in one.iter().zip(&two) {
        assert!((a - b).abs() < 1e-6, "{one:?} vs {two:?}");
    }
}

#[test]
fn multiple_shooting_continuation_finds_the_same_branch() {
    let train = GearTrain::paper(40, 20, 0.08);
    let (fam, _) = paper_family(&train);
    let run = |method| {
        let s = ContinuationSettings {
            shooting: ShootingSettings {
                method,
                ..Default::default()
            },
            ..Default::default()
        };
        continue_branch(&fam, [0.5, 1.0], &[0.0; 6], &s).unwrap()
    };
    let (single, multiple) = (run(Method::Single), run(Method::Multiple));
    assert!(single.points.iter().all(|p| p.segments == 1));
    assert!(multiple.points.iter().all(|p| p.segments == 2));
    let f1 = gearopt::orbits::summary::fold_params(&single);
    let f2 = gearopt::orbits::summary::fold_params(&multiple);
    assert_eq!(f1.len(), 2);
    assert_eq!(f2.len(), 2);
    for (a, b) in f1.iter().zip(&f2) {
        assert!((a - b).abs() < 1e-6, "{f1:?} vs {f2:?}");
    }
    assert!(multiple.points.iter().all(|p| p.residual <= 1e-10));
}

#[test]
fn neimark_sacker_interval_is_where_brute_force_turns_aperiodic() {
    // The spur reducer near its stage-1 primary resonance: the periodic orbit
    // loses stability through a complex pair between two Neimark-Sacker
    // points; a simulation there does not settle on a periodic orbit.
    let dir = tempfile::tempdir().unwrap();
    let o = gearopt_orbits(&[
        concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml"),
        "--speed-rpm",
        "7800:8600",
        "--no-sweep",
        "--json",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let ns: Vec<f64> = v["special"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["kind"] == "neimark-sacker")
        .map(|s| s["speed_rpm"].as_f64().unwrap())
        .collect();
    assert_eq!(ns.len(), 2, "{}", v["special"]);
    let n_p = v["steps_per_period"].as_u64().unwrap().to_string();
    let period = |rpm: f64| -> String {
        let cwd = tempfile::tempdir().unwrap();
        let o = assert_cmd::Command::cargo_bin("gearopt")
            .unwrap()
            .current_dir(cwd.path())
            .args([
                "simulate",
                concat!(env!("CARGO_MANIFEST_DIR"), "/designs/spur-reducer.toml"),
                "--speed-rpm",
                &rpm.to_string(),
                "--phi2",
                "0",
                "--steps-per-period",
                &n_p,
                "--json",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        r["period"].as_str().unwrap().to_string()
    };
    let (a, b) = (ns[0].min(ns[1]), ns[0].max(ns[1]));
    assert_eq!(
        period(0.5 * (a + b)),
        "aperiodic",
        "between {a} and {b} rpm"
    );
    assert_eq!(period(b + 40.0), "1T");
    assert_eq!(period(a - 40.0), "1T");
}

#[test]
fn paper_subharmonic_branch_from_the_period_doubling_matches_brute_force() {
    // Near 2 w11 the paper design's 1T orbit period-doubles; the 2T branch
    // switched onto there is what a long simulation settles on.
    let train = GearTrain::paper(40, 20, 0.08);
    let base = SimSettings::default();
    let settings = ContinuationSettings::default();
    let (fam, b) =
        gearopt::orbits::gear::gear_branch(&train, 0.0, &base, [1.5, 2.1], &[0.0; 6], &settings)
            .unwrap();
    let pds: Vec<_> = b
        .special
        .iter()
        .filter(|s| s.kind == Crossing::PeriodDoubling)
        .collect();
    assert_eq!(
        pds.len(),
        2,
        "{:?}",
        b.special
            .iter()
            .map(|s| (s.kind, s.point.param))
            .collect::<Vec<_>>()
    );
    let first = pds
        .iter()
        .min_by(|x, y| x.point.param.total_cmp(&y.point.param))
        .unwrap();
    let b2 =
        gearopt::orbits::switch_at_period_doubling(&fam, first, [1.5, 2.1], &settings).unwrap();
    let p = b2
        .points
        .iter()
        .filter(|p| p.stable && (p.param - 1.75).abs() < 0.03)
        .min_by(|x, y| (x.param - 1.75).abs().total_cmp(&(y.param - 1.75).abs()))
        .expect("a stable 2T orbit near Omega1 = 1.75");
    let sim = SimSettings {
        transient: Transient::Auto,
        transient_tol: 1e-12,
        transient_cap_periods: 20_000,
        measure_periods: 200,
        ..fam.sim_settings(&base)
    };
    let r = simulate(
        &train,
        p.param,
        0.0,
        &sim,
        &p.y0.map(|v| v * (1.0 + 1e-3)),
        None,
    )
    .unwrap();
    assert_eq!(
        r.period,
        gearopt::analysis::Period::Periodic(2),
        "{:?}",
        r.transient
    );
    for (k, got) in r.rms.to_array().iter().enumerate() {
        let rel = (got - p.rms[k]).abs() / p.rms[k];
        eprintln!(
            "2T orbit at {}: dof {k} orbit {} vs simulate {got}: {rel:e}",
            p.param, p.rms[k]
        );
        assert!(rel < 1e-6, "dof {k}: {got} vs {}", p.rms[k]);
    }
}

#[test]
fn cli_follow_doubling_adds_the_doubled_branches() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = gearopt_orbits(&[
        "--omega1",
        "1.5:2.1",
        "--phi2",
        "0",
        "--no-sweep",
        "--follow-doubling",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let pd: Vec<f64> = v["special"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["kind"] == "period-doubling")
        .map(|s| s["omega1"].as_f64().unwrap())
        .collect();
    let doubled = v["doubled"].as_array().unwrap();
    assert_eq!(doubled.len(), pd.len());
    assert_eq!(pd.len(), 2);
    for (d, w) in doubled.iter().zip(&pd) {
        assert_eq!(d["period"], 2);
        assert_eq!(d["from_omega1"].as_f64().unwrap(), *w);
        assert!(d["points"].as_array().unwrap().len() > 10);
    }
    // From the lower period doubling (a regular pitchfork) the first orbit
    // lies next to the bifurcation. (At the upper one the doubled branch
    // turns at a fold 1e-5 from the period doubling, so its first orbit,
    // 0.01 along the arclength, can lie further away in Omega1.)
    let first = doubled[0]["points"][0]["omega1"].as_f64().unwrap();
    assert!((first - pd[0]).abs() < 0.01, "{first} vs {}", pd[0]);
    for f in [
        "orbits_doubled_1.csv",
        "orbits_doubled_1.svg",
        "orbits_doubled_2.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // Without the flag there is no `doubled` key.
    let o = gearopt_orbits(&[
        "--omega1",
        "1.5:2.1",
        "--phi2",
        "0",
        "--no-sweep",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("doubled").is_none());
}

#[test]
fn cli_follow_doubling_counts_in_the_budget_estimate() {
    // The estimate adds two branches of orbits of twice the period, each up
    // to --max-points orbits (6 corrector evaluations of 26 plain steps per
    // step with the variational equations, one more run for the switch).
    let dry = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-40-20.toml"),
            "--omega1",
            "1.5:2.1",
            "--no-sweep",
            "--max-points",
            "100",
            "--dry-run",
            "--json",
        ];
        args.extend_from_slice(extra);
        let o = gearopt_orbits(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (plain, follow) = (dry(&[]), dry(&["--follow-doubling"]));
    let steps = |v: &serde_json::Value| v["steps"].as_u64().unwrap();
    // 40/20 at 200 steps per Tp: an orbit of 2 Tp is 400 steps.
    let doubled_orbit = 2 * 400u64;
    assert_eq!(
        steps(&follow) - steps(&plain),
        2 * 101 * 6 * doubled_orbit * 26,
        "{plain}\n{follow}"
    );
    assert_eq!(
        follow["simulations"].as_u64().unwrap() - plain["simulations"].as_u64().unwrap(),
        200
    );
    // A step budget between the two: enough without, refused with the flag named.
    let limit = ((steps(&plain) + steps(&follow)) / 2).to_string();
    let run = |extra: &[&str]| {
        let mut args = vec![
            concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-40-20.toml"),
            "--omega1",
            "1.5:2.1",
            "--no-sweep",
            "--max-points",
            "100",
            "--max-steps",
            &limit,
            "--dry-run",
        ];
        args.extend_from_slice(extra);
        gearopt_orbits(&args)
    };
    assert!(run(&[]).status.success());
    let o = run(&["--follow-doubling"]);
    let err = String::from_utf8_lossy(&o.stderr);
    // --dry-run prints the estimate and exits 0 even above a budget; the
    // real run is refused with exit 2 naming the doubled branches.
    assert!(o.status.success(), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = gearopt_orbits(&[
        concat!(env!("CARGO_MANIFEST_DIR"), "/designs/paper-40-20.toml"),
        "--omega1",
        "1.5:2.1",
        "--no-sweep",
        "--max-points",
        "100",
        "--max-steps",
        &limit,
        "--follow-doubling",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--follow-doubling"), "{err}");
}
