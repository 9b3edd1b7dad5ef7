//! `gearopt init`: write a commented design template to start from.

use super::output::{self, json, outln};
use anyhow::Result;
use gearopt::input::template::{TemplateKind, design_template};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Flags of `gearopt init`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Starting design: `e-axle` (two helical stages on a 340 N m / 194 kW
    /// motor curve, designs/e-axle.toml, the base design of `recommend`),
    /// `spur-reducer` (ratio 2.56, 120 N m, 2000-16000 rpm), `industrial`
    /// (22 kW at 1480 rpm) or `paper` (the paper's 40/20 case, dimensionless).
    #[arg(long, default_value = "e-axle", value_parser = kind)]
    kind: TemplateKind,
    /// File to write (`-` for standard output).
    #[arg(default_value = "design.toml")]
    path: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    json: super::common::JsonArg,
}

fn kind(s: &str) -> Result<TemplateKind, String> {
    TemplateKind::parse(s).ok_or_else(|| {
        let names: Vec<&str> = TemplateKind::ALL.iter().map(|k| k.name()).collect();
        format!("`{s}` is not a template; one of: {}", names.join(", "))
    })
}

#[derive(Serialize)]
struct Out<'a> {
    path: &'a Path,
    kind: &'static str,
    bytes: usize,
}

/// Run `gearopt init`.
pub fn run(a: Args) -> Result<()> {
    let text = design_template(a.kind);
    if output::is_stdout(&a.path) {
        return super::write_file(&a.path, &text);
    }
    if !a.force && std::fs::symlink_metadata(&a.path).is_ok() {
        return Err(super::input_error(format!(
            "PATH: {} exists; give --force to overwrite it, or another path",
            a.path.display()
        )));
    }
    output::check_file("PATH", &a.path)?;
    super::write_file(&a.path, &text)?;
    if a.json.on {
        outln!(
            "{}",
            json(&Out {
                path: &a.path,
                kind: a.kind.name(),
                bytes: text.len(),
            })?
        )?;
    } else {
        outln!(
            "wrote {} ({} template: every key with its unit, range and default)\n\
             next: gearopt check {}",
            a.path.display(),
            a.kind.name(),
            a.path.display()
        )?;
    }
    Ok(())
}
