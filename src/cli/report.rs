//! `gearopt report`: the design-review report of one design.

use super::common::{NumericsArgs, spinner};
use super::output::errln;
use super::{design_or_builtin, input_error, write_file};
use anyhow::Result;
use gearopt::model::build::settings_from;
use std::path::{Path, PathBuf};

/// Flags of `gearopt report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Design file (TOML); the built-in paper design when omitted.
    design: Option<PathBuf>,
    #[command(flatten)]
    set: super::common::SetArgs,
    /// The Markdown report to write; its figures go beside it.
    #[arg(long, default_value = "gearopt-out/review.md")]
    out: PathBuf,
    #[command(flatten)]
    numerics: NumericsArgs,
    #[command(flatten)]
    json: super::common::JsonArg,
    #[command(flatten)]
    budget: super::budget::BudgetArgs,
}

/// The command line as typed, for report footers (program name normalised).
pub fn command_line() -> String {
    if let Some(argv) = super::shard::merge_argv() {
        // A merge writes what the recorded command line would have.
        return std::iter::once("gearopt")
            .chain(argv.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(" ");
    }
    let mut args = std::env::args();
    args.next();
    // Presentation-only flags do not change the result (nor its hash).
    std::iter::once("gearopt".to_string())
        .chain(args.filter(|a| a != "--quiet" && a != "--json"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Create the folder of the `--out` Markdown file and check that the file and
/// its figures can be written there, before the computation.
pub fn out_md(out: &Path, dir: &Path) -> Result<()> {
    super::output::check_dir_of("--out", dir, out)?;
    super::output::check_file("--out", out)
}

/// Split `out` (a `.md` path) into its folder and file stem.
pub fn split_md(out: &Path) -> Result<(PathBuf, String)> {
    if super::output::is_stdout(out) {
        return Err(input_error(format!(
            "--out {}: a Markdown file path ending in .md is expected (its figures are written \
             into the same folder), not standard output",
            out.display()
        )));
    }
    if out.extension().and_then(|e| e.to_str()) != Some("md") {
        return Err(input_error(format!(
            "--out {}: expected a Markdown file name ending in .md",
            out.display()
        )));
    }
    let stem = out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("report")
        .to_string();
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((dir, stem))
}

/// Run `gearopt report`.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    // Evaluations asked for twice in the run are integrated once.
    let _memo = gearopt::design::memo::MemoScope::start();
    let (dir, stem) = split_md(&a.out)?;
    let design = gearopt::Design::from_spec(design_or_builtin(a.design.as_deref(), &a.set)?)?;
    let settings = a.numerics.apply(settings_from(&design.spec().numerics));
    let threads = super::budget::threads();
    let work =
        gearopt::design::check::check_work(design.spec(), design.train(), &settings, threads)?;
    a.budget
        .check(&work, &format!("report of {}", design.spec().name), threads)?;
    out_md(&a.out, &dir)?;
    let pb = spinner(quiet, "report: phasing check and figures");
    let bar = pb.clone();
    let review = design.review(&gearopt::ReviewSpec {
        stem,
        command: Some(command_line()),
        settings: Some(settings),
        progress: Some(std::sync::Arc::new(move |n| bar.inc(n))),
    });
    pb.finish_and_clear();
    let review = review?;
    // Figures first, the Markdown last.
    for f in &review.files {
        write_file(&dir.join(&f.name), &f.text)?;
    }
    let figures = review.files.len() - 1;
    let written = review.written(a.out.display().to_string());
    if a.json.on {
        super::output::out!("{}", super::output::json(&written)?)?;
    }
    if !quiet {
        errln!("gearopt: wrote {} and {} figures", a.out.display(), figures);
    }
    Ok(())
}
