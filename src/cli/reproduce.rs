//! `gearopt reproduce`: regenerate the paper reproduction report.

use super::common::progress_bar;
use super::output::errln;
use super::sweep::out_dir;
use super::write_file;
use anyhow::{Context, Result};
use gearopt::report::paper::{PaperDesigns, reproduce, simulation_count};
use std::path::PathBuf;
use std::time::Instant;

/// Flags of `gearopt reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder of the report (README.md and SVG figures).
    #[arg(long, default_value = "gearopt-out/paper")]
    out: PathBuf,
    /// Read the design files from this folder instead of the copies built into the binary.
    #[arg(long)]
    designs: Option<PathBuf>,
    /// Print the written files as JSON on stdout: `{"out", "files"}`.
    #[arg(long)]
    json: bool,
}

/// Run `gearopt reproduce`.
pub fn run(a: Args, quiet: bool) -> Result<()> {
    let start = Instant::now();
    let designs = match &a.designs {
        Some(dir) => PaperDesigns::from_dir(dir)
            .with_context(|| format!("design folder {}", dir.display()))?,
        None => PaperDesigns::builtin()?,
    };
    out_dir(&a.out)?;
    let pb = progress_bar(simulation_count(), quiet, "reproduce");
    let stage = |name: &str| pb.set_message(name.to_string());
    let files = reproduce(&designs, &|n| pb.inc(n), &stage)?;
    pb.finish_and_clear();
    // Figures first, the README last: a report never points at missing figures.
    for f in &files {
        write_file(&a.out.join(&f.name), &f.text)?;
    }
    if a.json {
        let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
        let v = serde_json::json!({ "out": a.out.display().to_string(), "files": names });
        super::output::out!("{}", super::output::json(&v)?)?;
    }
    if !quiet {
        errln!(
            "gearopt: wrote {} files to {} in {:.1} s",
            files.len(),
            a.out.display(),
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
