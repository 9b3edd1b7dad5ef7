//! Flags and helpers shared by several commands.

use super::input_error;
use anyhow::Result;
use gearopt::input::DesignOverride;
use gearopt::model::GearTrain;
use gearopt::settings::{SimSettings, StepsPerPeriod, Transient};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;

/// Numerics overrides of the design's `[numerics]`.
#[derive(Debug, Clone, clap::Args)]
pub struct NumericsArgs {
    /// RK4 steps per mesh period Tp: an integer in [16, 100000], or `auto`.
    #[arg(long, value_parser = steps, allow_negative_numbers = true)]
    pub steps_per_period: Option<StepsPerPeriod>,
    /// Transient in Tp (rounded up to whole system periods), or `auto`.
    #[arg(long, value_parser = transient, allow_negative_numbers = true)]
    pub transient_periods: Option<Transient>,
    /// Measurement window in Tp (rounded up to whole system periods), >= 1.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000), allow_negative_numbers = true)]
    pub measure_periods: Option<u32>,
}

impl NumericsArgs {
    /// Apply the overrides to `s`.
    pub fn apply(&self, mut s: SimSettings) -> SimSettings {
        if let Some(v) = self.steps_per_period {
            s.steps_per_period = v;
        }
        if let Some(v) = self.transient_periods {
            s.transient = v;
        }
        if let Some(v) = self.measure_periods {
            s.measure_periods = v;
        }
        s
    }
}

/// How many mesh orders the window measures (`gearopt simulate`, `sweep`).
#[derive(Debug, Clone, clap::Args)]
pub struct OrdersArg {
    /// Mesh orders 1..=N of each stage whose amplitudes (dynamic
    /// transmission error, dynamic mesh force; um, N and dB for physical
    /// designs) are measured over the window; 0 for none. At most 12, and
    /// below the step's Nyquist frequency.
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub orders: u32,
}

impl OrdersArg {
    /// Apply to `s`.
    pub fn apply(&self, s: SimSettings) -> SimSettings {
        SimSettings {
            orders: self.orders,
            ..s
        }
    }
}

fn steps(s: &str) -> Result<StepsPerPeriod, String> {
    if s == "auto" {
        return Ok(StepsPerPeriod::Auto);
    }
    match s.parse::<u32>() {
        Ok(n) if (16..=100_000).contains(&n) => Ok(StepsPerPeriod::Fixed(n)),
        _ => Err(format!("`{s}` is not `auto` or an integer in [16, 100000]")),
    }
}

fn transient(s: &str) -> Result<Transient, String> {
    if s == "auto" {
        return Ok(Transient::Auto);
    }
    match s.parse::<u32>() {
        Ok(n) if n <= 1_000_000 => Ok(Transient::Fixed(n)),
        _ => Err(format!("`{s}` is not `auto` or an integer in [0, 1000000]")),
    }
}

/// Check a `--csv FILE` flag before the computation (a usage error naming
/// the flag if it cannot be written). Returns whether the CSV goes to
/// standard output (`-`): it then takes the place of the table, and
/// conflicts with `--json`.
pub fn csv_flag(csv: Option<&Path>, json: bool) -> Result<bool> {
    let Some(path) = csv else {
        return Ok(false);
    };
    let stdout = super::output::is_stdout(path);
    if stdout && json {
        return Err(input_error(format!(
            "--csv {}: standard output carries the JSON; give --csv a file, or drop --json",
            path.display()
        )));
    }
    super::output::check_file("--csv", path)?;
    Ok(stdout)
}

/// The middle of the design's operating band as Omega1 (the default
/// operating point of the single-point commands); an input error without a band.
pub fn mid_band_omega1(
    design: &gearopt::input::Design,
    train: &gearopt::model::GearTrain,
) -> Result<f64> {
    let ([lo, hi], _) = gearopt::design::check::band_of(design, train)?;
    Ok(0.5 * (lo + hi))
}

/// Parse `A:B:STEP` (inclusive of `B` within 1e-9 of a step) or a single
/// value `X` into the list of values `A + k STEP`. `flag` names the flag in
/// errors.
pub fn parse_range(flag: &str, text: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    let num = |s: &str| -> Result<f64> {
        match s.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(input_error(format!(
                "invalid --{flag} `{text}`: `{s}` is not a finite number"
            ))),
        }
    };
    match parts.as_slice() {
        [x] => Ok(vec![num(x)?]),
        [a, b, step] => {
            let (a, b, step) = (num(a)?, num(b)?, num(step)?);
            if step <= 0.0 || b < a {
                return Err(input_error(format!(
                    "invalid --{flag} `{text}`: expected A:B:STEP with A <= B and STEP > 0"
                )));
            }
            // The library's range (the front door's sweeps count the same
            // values); only its count can fail here.
            gearopt::range(flag, a, b, step).map_err(|_| {
                let n = ((b - a) / step + 1e-9).floor() + 1.0;
                input_error(format!(
                    "invalid --{flag} `{text}`: {n} values, at most {}",
                    gearopt::front::MAX_RANGE_VALUES
                ))
            })
        }
        _ => Err(input_error(format!(
            "invalid --{flag} `{text}`: expected X or A:B:STEP"
        ))),
    }
}

/// `--set TABLE.KEY=VALUE`: overrides of design values, for every command
/// that reads a design.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SetArgs {
    /// Override one design value without editing the file (repeatable, applied
    /// in order, then checked like the file): a dotted key and a TOML value,
    /// e.g. `stiffness.harmonics=31`, `mesh.damping_ratio=[0.05,0.05]`,
    /// `operating.input_speed_rpm=[3000,9000]`, `teeth=[25,40,20,32]`.
    /// Missing tables are created; a bare word is a string (`name=EV2`).
    #[arg(long = "set", value_name = "TABLE.KEY=VALUE", value_parser = design_override)]
    pub set: Vec<DesignOverride>,
}

fn design_override(s: &str) -> Result<DesignOverride, String> {
    DesignOverride::parse(s).map_err(|e| match e {
        // clap names the flag and the argument already.
        gearopt::Error::Invalid { expected, .. } => format!("expected {expected}"),
        other => other.to_string(),
    })
}

/// `--omega1 X | --speed-rpm N`: one operating speed.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SpeedArgs {
    /// Operating point as the dimensionless stage-1 mesh frequency Omega1;
    /// default the middle of the design's operating band.
    #[arg(long, conflicts_with = "speed_rpm", allow_negative_numbers = true)]
    pub omega1: Option<f64>,
    /// Operating point as the input speed in rpm (> 0; physical designs
    /// only), instead of --omega1.
    #[arg(long, value_name = "RPM", allow_negative_numbers = true)]
    pub speed_rpm: Option<f64>,
}

impl SpeedArgs {
    /// Omega1 from the flags, `None` when neither was given.
    pub fn omega1(&self, train: &GearTrain) -> Result<Option<f64>> {
        match (self.omega1, self.speed_rpm) {
            (Some(w), _) => Ok(Some(w)),
            (None, Some(rpm)) => Ok(Some(omega1_from_rpm(train, rpm, &rpm.to_string())?)),
            (None, None) => Ok(None),
        }
    }

    /// Omega1 from the flags, or the middle of the design's band.
    pub fn omega1_or_mid_band(
        &self,
        design: &gearopt::input::Design,
        train: &GearTrain,
    ) -> Result<f64> {
        match self.omega1(train)? {
            Some(w) => Ok(w),
            None => mid_band_omega1(design, train),
        }
    }
}

/// `--omega1 A:B:STEP | --speed-rpm A:B:STEP`: the speeds of a sweep.
#[derive(Debug, Clone, clap::Args)]
#[group(required = true, multiple = false)]
pub struct SpeedRangeArgs {
    /// Dimensionless stage-1 mesh frequencies Omega1: `A:B:STEP` or one value.
    #[arg(long, value_name = "A:B:STEP", allow_hyphen_values = true)]
    pub omega1: Option<String>,
    /// Input speeds in rpm instead of --omega1: `A:B:STEP` or one value, each
    /// > 0 (physical designs only), e.g. `2000:16000:500`.
    #[arg(long, value_name = "A:B:STEP", allow_hyphen_values = true)]
    pub speed_rpm: Option<String>,
}

impl SpeedRangeArgs {
    /// The flag as given, e.g. `--omega1 0.2:2.2:0.01`, for messages.
    pub fn flag_text(&self) -> String {
        match (&self.omega1, &self.speed_rpm) {
            (Some(t), _) => format!("--omega1 {t}"),
            (None, Some(t)) => format!("--speed-rpm {t}"),
            (None, None) => "the speeds".into(),
        }
    }

    /// The Omega1 values of the range, in the order given.
    pub fn omegas(&self, train: &GearTrain) -> Result<Vec<f64>> {
        match (&self.omega1, &self.speed_rpm) {
            (Some(t), _) => parse_range("omega1", t),
            (None, Some(t)) => rpm_range(train, t),
            // clap's group requires one of them.
            (None, None) => Err(input_error("give --omega1 or --speed-rpm".into())),
        }
    }
}

/// Omega1 values of `--speed-rpm A:B:STEP` (or one value), each checked > 0.
pub fn rpm_range(train: &GearTrain, text: &str) -> Result<Vec<f64>> {
    let rpms = parse_range("speed-rpm", text)?;
    rpms.iter()
        .map(|&rpm| omega1_from_rpm(train, rpm, text))
        .collect()
}

/// Omega1 of an input speed given with `--speed-rpm` as `text`: an input
/// error naming the flag for a dimensionless design or a speed <= 0.
pub fn omega1_from_rpm(train: &GearTrain, rpm: f64, text: &str) -> Result<f64> {
    let Some(p) = &train.physical else {
        return Err(input_error(format!(
            "--speed-rpm {text}: the design is dimensionless (no gear data to convert rpm); \
             give the speed as --omega1"
        )));
    };
    if !(rpm.is_finite() && rpm > 0.0) {
        let value = if rpm.to_string() == text {
            String::new()
        } else {
            format!(" (value {rpm})")
        };
        return Err(input_error(format!(
            "invalid --speed-rpm {text}{value}: expected input speeds > 0 rpm (finite)"
        )));
    }
    Ok(p.omega1_from_rpm(rpm))
}

/// Input speed (rpm) of `omega1` for a physical design, rounded to 1e-6 rpm
/// so that speeds given in rpm read back as written; `None` for a
/// dimensionless design. A function of `omega1` alone: `--speed-rpm N` and
/// the equivalent `--omega1` give identical output.
pub fn speed_rpm(train: &GearTrain, omega1: f64) -> Option<f64> {
    gearopt::front::speed_rpm(train, omega1)
}

/// The label of a speed axis: input rpm for a physical design, else Omega1.
pub fn speed_axis_label(train: &GearTrain) -> &'static str {
    if train.physical.is_some() {
        "input speed (rpm)"
    } else {
        "Omega1 (stage-1 mesh frequency / w_n)"
    }
}

/// The value plotted on a speed axis: input rpm for a physical design, else Omega1.
pub fn speed_axis_value(train: &GearTrain, omega1: f64) -> f64 {
    speed_rpm(train, omega1).unwrap_or(omega1)
}

/// Whether progress may be drawn: not with `--quiet`, and only when stderr
/// is a terminal.
fn show_progress(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// Progress on stderr for work whose total is not known up front (the
/// phasing check refines its speed grid until it converges; recommend's
/// sizing loop re-checks a set until its rating holds): a spinner, the
/// stage (`stage`, changed with `set_message`), the simulations done so far
/// and the elapsed time; no bar, percentage or time left, which would be
/// guesses. Hidden with `--quiet` or when stderr is not a terminal.
pub fn spinner(quiet: bool, stage: &str) -> ProgressBar {
    if !show_progress(quiet) {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new_spinner();
    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg}: {pos} simulations, {elapsed}")
    {
        pb.set_style(style);
    }
    pb.set_message(stage.to_string());
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    pb
}

/// A progress bar on stderr for exactly `total` simulations; hidden with
/// `--quiet` or when stderr is not a terminal.
pub fn progress_bar(total: u64, quiet: bool, what: &str) -> ProgressBar {
    if !show_progress(quiet) {
        return ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
    }
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta} left)") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(what.to_string());
    pb
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges() {
        assert_eq!(parse_range("x", "0.5").unwrap(), vec![0.5]);
        let r = parse_range("x", "0.2:2.2:0.01").unwrap();
        assert_eq!(r.len(), 201);
        assert!((r[200] - 2.2).abs() < 1e-12);
        assert_eq!(parse_range("x", "0:0.5:0.01").unwrap().len(), 51);
        assert!(parse_range("x", "1:0:0.1").is_err());
        assert!(parse_range("x", "0:1:0").is_err());
        assert!(parse_range("x", "a:1:0.1").is_err());
        assert!(parse_range("x", "0:1").is_err());
    }
}

/// `--json`: machine-readable output instead of the table (each command's
/// keys: docs/commands.md).
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct JsonArg {
    /// Print JSON instead of the table (the keys of each command:
    /// docs/commands.md).
    #[arg(id = "json", long = "json")]
    pub on: bool,
}

/// `--dry-run`: the work estimate instead of the run.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct DryRunArg {
    /// Print the estimate (simulations, RK4 steps, time, memory, output)
    /// and exit without running.
    #[arg(id = "dry_run", long = "dry-run")]
    pub on: bool,
}

/// `--load-case NAME`: run one of the design's `[[load_case]]` tables
/// (its torque, band and, on the coast flank, the mirrored flanks;
/// docs/model.md section 24) instead of the design's own operating point.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct LoadCaseArg {
    /// Run the design's load case NAME (`[[load_case]] name`): its torque,
    /// speed range and flank (coast: the mirrored flanks, docs/model.md
    /// section 24); default the design's own `[operating]` torque.
    #[arg(long = "load-case", value_name = "NAME")]
    pub name: Option<String>,
}

impl LoadCaseArg {
    /// `design` as it runs in the named case (unchanged without one), with
    /// a note on stderr (unless `quiet`) of what the case is; a coast case
    /// says that its figures are in the mirrored coordinates.
    pub fn apply_noted(
        &self,
        design: gearopt::input::Design,
        quiet: bool,
    ) -> gearopt::Result<gearopt::input::Design> {
        let Some(name) = &self.name else {
            return Ok(design);
        };
        let case = design.load_case_named("--load-case", name)?.clone();
        if !quiet {
            super::output::errln!(
                "gearopt: load case {:?} ({}){}",
                case.name,
                case.torque_words(),
                if case.coast {
                    ": the coast flank carries the load; states, forces and contact fractions are \
                     those of the mirrored flanks (docs/model.md section 24): magnitudes as on \
                     the coast flank, signs flipped, back-side contact = the drive flank"
                } else {
                    ""
                }
            );
        }
        design.for_load_case(&case)
    }
}
