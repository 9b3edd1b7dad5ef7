//! Command-line layer: clap definitions, conversion of raw flags into
//! checked library inputs, and printing. Nothing below this module knows
//! about clap or terminals.

mod advisor;
mod budget;
mod chaos;
mod check;
mod common;
mod init;
mod merge;
mod orbits;
mod output;
mod phasing;
mod plots;
mod report;
mod reproduce;
mod shard;
mod signals;
mod simulate;
mod stiffness;
mod study;
mod sweep;
mod te;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use common::SetArgs;
use gearopt::input::{BUILTIN_PAPER_DESIGN, Design, parse_design_with};
use std::path::Path;

/// Tooth numbers and mesh phasing of two-stage spur reducers.
#[derive(Debug, Parser)]
#[command(name = "gearopt", version, about, propagate_version = true)]
pub struct Cli {
    /// Print no progress on stderr.
    #[arg(long, global = true)]
    pub quiet: bool,
    /// Refuse a design with implausible values (likely unit slips) instead
    /// of warning (exit 2); `recommend` checks its base design strictly
    /// unless `--allow-implausible` is given.
    #[arg(long, global = true)]
    pub strict: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Write a commented design template (every key with its unit, range and default).
    Init(init::Args),
    /// Phasing rule for intermediate-shaft teeth z2/z3: does mesh phasing matter?
    Phasing(phasing::Args),
    /// Mesh stiffness of a design: contact ratio, potential energy curve, ISO 6336, Fourier fit.
    Stiffness(stiffness::Args),
    /// Quasi-static transmission error per stage: loaded TE, Harris map, load sharing, optimal tip relief.
    Te(te::Args),
    /// Simulate one operating point: RMS, peak-to-peak, contact loss, period.
    Simulate(simulate::Args),
    /// Frequency response over the speed (Omega1 or input rpm; with continuation), or the speed x phi2 map.
    Sweep(sweep::Args),
    /// Phasing benefit: worst and best phi2 per speed and the percentage decline.
    Decline(sweep::DeclineArgs),
    /// Bifurcation diagram: Poincare points (and the Lyapunov exponent) against a parameter.
    Bifurcation(chaos::BifurcationArgs),
    /// Phase portrait (q vs q') with the Poincare points marked.
    Portrait(chaos::PortraitArgs),
    /// Largest Lyapunov exponent at one operating point.
    Lyapunov(chaos::LyapunovArgs),
    /// Periodic orbits over a speed range by shooting and continuation: stable and unstable branches, folds (jump speeds), period doublings.
    Orbits(orbits::Args),
    /// Does phasing matter for this design? gcd rule, measured spread, best mounting angle.
    Check(check::Args),
    /// Every tooth set (z1, z2, z3, z4) for a target ratio, with the classic filters.
    Enumerate(advisor::EnumerateArgs),
    /// Ranked, sized and phased tooth sets for a target ratio, with a design-review report.
    Recommend(advisor::RecommendArgs),
    /// Design-review report of one design (Markdown with SVG figures).
    Report(report::Args),
    /// Regenerate the reproduction of the paper's study (Markdown report with SVG figures).
    Reproduce(reproduce::Args),
    /// `recommend` for every ratio of a list, and a catalogue (best set, mass, vibration, phasing per ratio).
    Study(study::Args),
    /// Join the part files of a sharded run (`--shard K/N`) into the outputs the unsharded run writes.
    Merge(merge::Args),
}

/// An error caused by the user's input (exit code 2), with its message.
#[derive(Debug)]
struct InputError(String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Whether `err` is a closed standard output (EPIPE): the program then ends
/// quietly with exit code 0, as Unix tools do.
pub fn is_closed_stdout(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.downcast_ref::<output::ClosedStdout>().is_some())
}

/// Exit code for an error: 2 for bad input, 1 for runtime failures.
pub fn exit_code(err: &anyhow::Error) -> u8 {
    let input = err.chain().any(|e| {
        e.downcast_ref::<InputError>().is_some()
            || e.downcast_ref::<gearopt::Error>()
                .is_some_and(gearopt::Error::is_input_error)
    });
    if input { 2 } else { 1 }
}

/// Parse the command line and run it. SIGINT, SIGTERM and SIGHUP end the
/// run with exit code 128 + the signal number, removing the temporary files
/// of unfinished writes (see `signals`).
pub fn run() -> Result<()> {
    signals::install().context("installing the signal handler")?;
    let cli = Cli::parse();
    STRICT.store(cli.strict, std::sync::atomic::Ordering::Relaxed);
    run_command(cli)?;
    output::flush_stdout()
}

fn run_command(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Init(a) => init::run(a),
        Command::Phasing(a) => phasing::run(a),
        Command::Stiffness(a) => stiffness::run(a),
        Command::Te(a) => te::run(a),
        Command::Simulate(a) => simulate::run(a, cli.quiet),
        Command::Sweep(a) => sweep::run(a, cli.quiet),
        Command::Decline(a) => sweep::run_decline(a, cli.quiet),
        Command::Bifurcation(a) => chaos::run_bifurcation(a, cli.quiet),
        Command::Portrait(a) => chaos::run_portrait(a),
        Command::Lyapunov(a) => chaos::run_lyapunov(a),
        Command::Reproduce(a) => reproduce::run(a, cli.quiet),
        Command::Orbits(a) => orbits::run(a, cli.quiet),
        Command::Check(a) => check::run(a, cli.quiet),
        Command::Report(a) => report::run(a, cli.quiet),
        Command::Enumerate(a) => advisor::run_enumerate(a),
        Command::Recommend(a) => advisor::run_recommend(a, cli.quiet),
        Command::Study(a) => study::run(a, cli.quiet),
        Command::Merge(a) => merge::run(a, cli.quiet),
    }
}

/// `--strict` of this run.
static STRICT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Warn about the implausible values of `design` on stderr
/// ([`gearopt::plausibility`]), or refuse it (exit 2) when `strict` or
/// `--strict`; `what` names its source.
pub(crate) fn plausible(design: &Design, what: &str, strict: bool) -> Result<()> {
    let found = gearopt::plausibility::check_plausible(design);
    if found.is_empty() {
        return Ok(());
    }
    if strict || STRICT.load(std::sync::atomic::Ordering::Relaxed) {
        let list: Vec<String> = found.iter().map(|f| f.to_string()).collect();
        return Err(input_error(format!(
            "{what}: {} (refused: --strict{}; fix the value or its unit)",
            list.join("; "),
            if strict {
                ", the default for recommend's base design, lift it with --allow-implausible"
            } else {
                ""
            }
        )));
    }
    for f in &found {
        output::errln!("gearopt: warning: {what}: {f}");
    }
    Ok(())
}

/// Load a design file, or the built-in paper design when `path` is `None`,
/// with the `--set` overrides applied.
pub(crate) fn design_or_builtin(path: Option<&Path>, set: &SetArgs) -> Result<Design> {
    design_or(path, set, BUILTIN_PAPER_DESIGN, "built-in paper design")
}

/// The design file at `path`, or the built-in e-axle (commands that
/// need a physical design).
pub(crate) fn design_or_e_axle(path: Option<&Path>, set: &SetArgs) -> Result<Design> {
    design_or(path, set, gearopt::input::BUILTIN_E_AXLE, "built-in e-axle")
}

fn design_or(path: Option<&Path>, set: &SetArgs, builtin: &str, name: &str) -> Result<Design> {
    let origin = format!("<{name}>");
    let (loaded, what) = match path {
        Some(p) => (
            load_design_text_with(p, &set.set)?,
            format!("design file {}", p.display()),
        ),
        None => (
            parse_design_with(builtin, Path::new(&origin), &set.set),
            name.to_string(),
        ),
    };
    // Parse and I/O errors name the file (and the --set argument) already;
    // range errors name the key, so say where the value came from.
    let design = loaded.map_err(|e| match &e {
        gearopt::Error::Invalid { field, .. } => {
            let from_set: Vec<String> = set
                .set
                .iter()
                .filter(|o| {
                    let key = o.key();
                    field.strip_prefix(key.as_str()).is_some_and(|rest| {
                        rest.is_empty() || rest.starts_with('.') || rest.starts_with('[')
                    })
                })
                .map(|o| format!("--set {o}"))
                .collect();
            let context = match from_set.last() {
                Some(arg) => format!("{what} with {arg}"),
                None => what.clone(),
            };
            anyhow::Error::new(e).context(context)
        }
        _ => e.into(),
    })?;
    plausible(&design, &what, false)?;
    Ok(design)
}

/// Read the design file `path` (from the parts in a merge, see
/// [`shard::design_text`]) and parse it with the overrides: the parse
/// result, or the read error.
pub(crate) fn load_design_text_with(
    p: &Path,
    set: &[gearopt::input::DesignOverride],
) -> Result<gearopt::Result<Design>> {
    match shard::design_text(p) {
        Ok(text) => Ok(parse_design_with(&text, p, set)),
        Err(e) => match e.downcast::<gearopt::Error>() {
            Ok(ge) => Ok(Err(ge)),
            Err(e) => Err(e),
        },
    }
}

/// Write `text` to the output `path` (atomically for a regular file, in
/// place for a device or FIFO, `-` for standard output), with the path in
/// any error.
pub(crate) fn write_file(path: &Path, text: &str) -> Result<()> {
    output::write_output(path, text.as_bytes())
}

/// An input error (exit code 2) with a message.
pub(crate) fn input_error(msg: String) -> anyhow::Error {
    anyhow::Error::new(InputError(msg))
}
