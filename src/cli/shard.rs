//! `--shard K/N`, `--resume` and the part files that `gearopt merge` joins.
//!
//! A sharded command does all its input checks as usual, lists its work
//! items with their estimated costs, and computes only the contiguous range
//! [`gearopt::shard::partition`] gives its shard. The results go to
//! `OUT/part-K-of-N.jsonl` (JSON Lines):
//!
//! * line 1, the header: the part format, the gearopt version, the command,
//!   the study hash (SHA-256 of the command line without the shard and
//!   presentation flags, the design files' text, the version and the item
//!   count), the command line itself, the design files' text, the shard, its
//!   item range, the item count and the estimated costs;
//! * one line per item, `{"item": i, "result": ...}`, in item order.
//!
//! While a shard runs, its items are appended to `part-K-of-N.jsonl.partial`
//! as each chunk finishes (flushed and synced: a pre-empted job loses at
//! most one chunk); at the end the complete part is written atomically and
//! the journal removed. `--resume` keeps the items of the journal (or of a
//! complete or truncated part) that belong to the same study and computes
//! the others; a cut last line is dropped. Every result line is checked to
//! read back into the same value (floats round-trip exactly), so a merge
//! reproduces the unsharded run's outputs byte for byte.
//!
//! `gearopt merge` ([`super::merge`]) reads the parts, checks them, and runs
//! the recorded command line again with the parts as the source of the
//! items' results ([`Mode::Merge`] below), so that the unsharded code path
//! writes every output.

use super::input_error;
use super::output::{errln, outln};
use anyhow::{Context, Result};
use gearopt::shard::{ShardSpec, partition};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock, PoisonError};

/// Version of the part-file layout.
pub const PART_FORMAT: u32 = 2;

/// Flags of every shardable command.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ShardArgs {
    /// Compute only shard K of N (0-based) of the work items, balanced by
    /// estimated cost, and write `part-K-of-N.jsonl` into the `--out`
    /// folder instead of the outputs (join the parts with `gearopt merge`).
    /// `auto`: from `SLURM_ARRAY_TASK_ID`/`SLURM_ARRAY_TASK_COUNT` (a Slurm
    /// array task) or `JOB_COMPLETION_INDEX`/`GEAROPT_SHARD_COUNT` (a
    /// Kubernetes Indexed Job pod).
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// With `--shard`: keep the items already in this shard's part file or
    /// journal (an interrupted or pre-empted run) and compute only the
    /// missing ones; the part is the same, byte for byte.
    #[arg(long, requires = "shard")]
    pub resume: bool,
}

impl ShardArgs {
    /// The shard of this run, if any.
    pub fn spec(&self) -> Result<Option<ShardSpec>> {
        match self.shard.as_deref() {
            None => Ok(None),
            Some("auto") => Ok(Some(ShardSpec::from_env("--shard auto", |k| {
                std::env::var(k).ok()
            })?)),
            Some(t) => Ok(Some(ShardSpec::parse("--shard", t)?)),
        }
    }
}

/// A design file read by the command, as recorded in a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignText {
    /// The path as given on the command line.
    pub path: String,
    /// SHA-256 (hex) of the text.
    pub sha256: String,
    /// The file's text.
    pub text: String,
}

/// First line of a part file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// Part-file layout ([`PART_FORMAT`]).
    pub gearopt_part: u32,
    /// gearopt version that wrote it.
    pub version: String,
    /// The command (`sweep`, `decline`, `bifurcation`, `recommend`, `study`).
    pub command: String,
    /// Study hash: equal for every part of one study.
    pub study: String,
    /// The command line (after `gearopt`) without `--shard`, `--resume`,
    /// `--quiet` and `--json`.
    pub argv: Vec<String>,
    /// The design files the command read.
    pub designs: Vec<DesignText>,
    /// This shard (0-based).
    pub shard: usize,
    /// Number of shards.
    pub of: usize,
    /// Item range `[start, end)` of this shard.
    pub items: [usize; 2],
    /// Items of the whole study.
    pub total_items: usize,
    /// Estimated cost of this shard and of the whole study (RK4 steps, or
    /// the command's own unit).
    pub cost: [f64; 2],
}

impl Header {
    fn range(&self) -> Range<usize> {
        self.items[0]..self.items[1]
    }

    /// `shard K of N`.
    pub fn name(&self) -> String {
        format!("shard {} of {}", self.shard, self.of)
    }
}

/// One result line.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line<R> {
    item: usize,
    result: R,
}

/// Just the item index of a result line.
#[derive(Deserialize)]
struct LineIndex {
    item: usize,
}

/// A part file read for a merge: its header and raw result lines by item.
#[derive(Debug, Clone)]
pub struct Part {
    /// Where it was read.
    pub path: PathBuf,
    /// Its header.
    pub header: Header,
    /// Result lines by item index.
    pub lines: BTreeMap<usize, String>,
}

/// What the parts of a merge provide: set once by `gearopt merge`.
pub struct MergeSource {
    /// The parts, in shard order.
    pub parts: Vec<Part>,
    /// The command line the merge runs (after `gearopt`).
    pub argv: Vec<String>,
}

static MERGE: OnceLock<MergeSource> = OnceLock::new();

/// Set the parts of this process's merge (once, by `gearopt merge`).
pub fn set_merge(source: MergeSource) {
    if MERGE.set(source).is_err() {
        panic!("the merge source is set once");
    }
}

fn merge_source() -> Option<&'static MergeSource> {
    MERGE.get()
}

/// The command line a merge runs (after `gearopt`), when this is a merge.
pub fn merge_argv() -> Option<&'static [String]> {
    merge_source().map(|m| m.argv.as_slice())
}

/// The design files read in this run, in order (recorded in the parts).
static DESIGNS: Mutex<Vec<DesignText>> = Mutex::new(Vec::new());

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The text of the design file `path`: from the parts in a merge (the file
/// need not exist there), else read from disk; recorded for the part
/// header.
pub fn design_text(path: &Path) -> Result<String> {
    let shown = path.display().to_string();
    let text = match merge_source() {
        Some(m) => m
            .parts
            .first()
            .and_then(|p| p.header.designs.iter().find(|d| d.path == shown))
            .map(|d| d.text.clone())
            .ok_or_else(|| {
                input_error(format!(
                    "the parts do not hold the design file {shown} their command line names"
                ))
            })?,
        None => gearopt::input::read_design_text(path)?,
    };
    let mut list = DESIGNS.lock().unwrap_or_else(PoisonError::into_inner);
    if !list.iter().any(|d| d.path == shown) {
        list.push(DesignText {
            path: shown,
            sha256: sha256_hex(text.as_bytes()),
            text: text.clone(),
        });
    }
    Ok(text)
}

/// Flags left out of a study's command line: they choose the shard or the
/// presentation, not the results.
const DROPPED_SWITCHES: [&str; 3] = ["--resume", "--quiet", "--json"];
const DROPPED_VALUED: [&str; 1] = ["--shard"];

/// The command line of this run after `gearopt`, without the shard and
/// presentation flags (in a merge: the recorded one).
pub fn study_argv() -> Vec<String> {
    if let Some(m) = merge_source() {
        return m.argv.clone();
    }
    let argv = strip_argv(std::env::args().skip(1));
    // The part's folder is where it was written, not part of the study:
    // parts of one shard are the same bytes in any folder.
    if argv.iter().any(|a| a == "--out" || a.starts_with("--out=")) {
        with_out(&argv, Some(OUT_PLACEHOLDER))
    } else {
        argv
    }
}

/// The value of `--out` in a part's recorded command line: a merge puts
/// its own `--out` there.
pub const OUT_PLACEHOLDER: &str = "<out>";

/// `args` without [`DROPPED_SWITCHES`] and [`DROPPED_VALUED`] (with their
/// values, as `--shard V` or `--shard=V`).
pub fn strip_argv(args: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut out = Vec::new();
    let mut args = args.into_iter();
    while let Some(a) = args.next() {
        if a == "--" {
            out.push(a);
            out.extend(args.by_ref());
            break;
        }
        if DROPPED_SWITCHES.contains(&a.as_str()) {
            continue;
        }
        if DROPPED_VALUED.contains(&a.as_str()) {
            args.next();
            continue;
        }
        if DROPPED_VALUED
            .iter()
            .any(|f| a.strip_prefix(f).is_some_and(|r| r.starts_with('=')))
        {
            continue;
        }
        out.push(a);
    }
    out
}

/// `argv` with the value of `--out` set to `out` (in place, or appended
/// when `--out` is absent); `None` removes `--out` and its value.
pub fn with_out(argv: &[String], out: Option<&str>) -> Vec<String> {
    let mut res = Vec::with_capacity(argv.len() + 2);
    let mut found = false;
    let mut it = argv.iter();
    while let Some(a) = it.next() {
        if a == "--" {
            res.push(a.clone());
            res.extend(it.by_ref().cloned());
            break;
        }
        let valued = a == "--out";
        if valued || a.starts_with("--out=") {
            if valued {
                it.next();
            }
            if let Some(o) = out
                && !found
            {
                res.push("--out".into());
                res.push(o.into());
            }
            found = true;
            continue;
        }
        res.push(a.clone());
    }
    if let Some(o) = out
        && !found
    {
        // Before a `--` separator, so that it stays a flag.
        let at = res.iter().position(|a| a == "--").unwrap_or(res.len());
        res.insert(at, o.into());
        res.insert(at, "--out".into());
    }
    res
}

/// The study hash of `command` over `total` items (module doc): the
/// command line without `--out` (shards may write to different folders).
fn study_hash(command: &str, argv: &[String], designs: &[DesignText], total: usize) -> String {
    let key = serde_json::json!({
        "gearopt_part": PART_FORMAT,
        "version": env!("CARGO_PKG_VERSION"),
        "command": command,
        "argv": with_out(argv, None),
        "designs": designs.iter().map(|d| (&d.path, &d.sha256)).collect::<Vec<_>>(),
        "total_items": total,
    });
    sha256_hex(key.to_string().as_bytes())
}

/// Whether this run needs the items' costs: a shard or a merge (the
/// partition). A whole run does not compute them.
pub fn needs_costs(args: &ShardArgs) -> bool {
    args.shard.is_some() || merge_source().is_some()
}

/// A command's work: its items' costs and how it is sharded.
pub struct Study<'a> {
    /// The command's name.
    pub command: &'static str,
    /// Folder of the part file (`--out`, or the folder of a `.md` `--out`).
    pub dir: &'a Path,
    /// Number of work items.
    pub items: usize,
    /// Estimated cost per item (any unit proportional to run time), when
    /// [`needs_costs`]; else empty.
    pub costs: Vec<f64>,
    /// Smallest number of items computed at once (a chunk of the journal):
    /// enough to fill the lanes and threads.
    pub min_chunk: usize,
    /// Print a shard's summary as JSON (`--json`).
    pub json: bool,
}

/// The results a command goes on with.
pub enum Outcome<R> {
    /// Every item's result, in item order: computed (no `--shard`) or read
    /// from the parts (`gearopt merge`).
    All(Vec<R>),
    /// A shard was computed and its part written: the command ends.
    Part,
}

/// The items this run computes: all of them without `--shard`, the
/// shard's range with it, none in a merge (for progress totals).
pub fn share(args: &ShardArgs, items: usize, costs: &[f64]) -> Result<Range<usize>> {
    if merge_source().is_some() {
        return Ok(0..0);
    }
    Ok(match args.spec()? {
        None => 0..items,
        Some(spec) => partition(costs, spec.count)[spec.index].clone(),
    })
}

/// The part of `work` (the whole run's estimate) that this run does, for
/// the budget and `--dry-run`: scaled by the shard's share of the cost
/// (simulations, steps, tooth sets and output; the peak memory is kept), or
/// nothing in a merge; with words for the budget's message.
pub fn work_share(
    args: &ShardArgs,
    costs: &[f64],
    work: gearopt::analysis::budget::Work,
) -> Result<(gearopt::analysis::budget::Work, String)> {
    if merge_source().is_some() {
        let none = gearopt::analysis::budget::Work {
            memory_bytes: work.memory_bytes,
            ..Default::default()
        };
        return Ok((none, " (merged from parts)".into()));
    }
    let Some(spec) = args.spec()? else {
        return Ok((work, String::new()));
    };
    let range = partition(costs, spec.count)[spec.index].clone();
    let total: f64 = costs.iter().sum();
    let f = if total > 0.0 {
        (costs[range.clone()].iter().sum::<f64>() + 0.0) / total
    } else {
        range.len() as f64 / costs.len().max(1) as f64
    };
    let scale = |v: u64| (v as f64 * f).ceil() as u64;
    Ok((
        gearopt::analysis::budget::Work {
            simulations: scale(work.simulations),
            steps: scale(work.steps),
            steps_max: scale(work.steps_max),
            memory_bytes: work.memory_bytes,
            output_bytes: scale(work.output_bytes),
            sets: scale(work.sets),
        },
        format!(
            "; shard {} of {}: items {}..{} of {}, {:.1} % of the cost",
            spec.index,
            spec.count,
            range.start,
            range.end,
            costs.len(),
            100.0 * f
        ),
    ))
}

/// Run `study`: the whole computation (`compute(0..n)`), one shard of it
/// (`--shard`: the part file is written, [`Outcome::Part`]), or its merge
/// (the results from the parts). `compute` returns the results of a
/// contiguous item range in item order.
pub fn run<R: Serialize + DeserializeOwned>(
    args: &ShardArgs,
    study: Study,
    quiet: bool,
    mut compute: impl FnMut(Range<usize>) -> Result<Vec<R>>,
) -> Result<Outcome<R>> {
    let n = study.items;
    let argv = study_argv();
    let designs = DESIGNS
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .clone();
    let hash = study_hash(study.command, &argv, &designs, n);
    if let Some(m) = merge_source() {
        return merged(m, &study, &hash).map(Outcome::All);
    }
    let Some(spec) = args.spec()? else {
        let all = compute(0..n)?;
        assert_eq!(all.len(), n, "one result per item");
        return Ok(Outcome::All(all));
    };
    assert_eq!(study.costs.len(), n, "a shard needs every item's cost");
    let ranges = partition(&study.costs, spec.count);
    let range = ranges[spec.index].clone();
    let total_cost: f64 = study.costs.iter().sum();
    let header = Header {
        gearopt_part: PART_FORMAT,
        version: env!("CARGO_PKG_VERSION").to_string(),
        command: study.command.to_string(),
        study: hash,
        argv,
        designs,
        shard: spec.index,
        of: spec.count,
        items: [range.start, range.end],
        total_items: n,
        // `+ 0.0`: the sum of no items is -0.0.
        cost: [
            study.costs[range.clone()].iter().sum::<f64>() + 0.0,
            total_cost,
        ],
    };
    let path = study.dir.join(spec.part_name());
    let journal = study.dir.join(format!("{}.partial", spec.part_name()));
    let mut done: BTreeMap<usize, String> = BTreeMap::new();
    if args.resume {
        done = resumed::<R>(&path, &journal, &header)?;
    } else if (path.exists() || journal.exists()) && !quiet {
        errln!(
            "gearopt: note: replacing the earlier {} in {} (--resume keeps its items)",
            header.name(),
            study.dir.display()
        );
    }
    let kept = done.len();
    let header_line = serde_json::to_string(&header).context("encoding the part header")?;
    let mut j = Journal::create(&journal, &header_line, done.values())?;
    let missing: Vec<usize> = range.clone().filter(|i| !done.contains_key(i)).collect();
    let chunk = study.min_chunk.max(1).max(missing.len().div_ceil(16));
    for run in runs(&missing) {
        let mut at = run.start;
        while at < run.end {
            let end = (at + chunk).min(run.end);
            let results = compute(at..end)?;
            assert_eq!(results.len(), end - at, "one result per item");
            for (k, r) in results.into_iter().enumerate() {
                let line = result_line(at + k, &r)?;
                j.append(&line)?;
                done.insert(at + k, line);
            }
            j.sync()?;
            at = end;
        }
    }
    let mut text = header_line;
    text.push('\n');
    for line in done.values() {
        text.push_str(line);
        text.push('\n');
    }
    super::output::write_atomic(&path, text.as_bytes())?;
    drop(j);
    std::fs::remove_file(&journal)
        .with_context(|| format!("removing the journal {}", journal.display()))?;
    let share_pct = if total_cost > 0.0 {
        100.0 * header.cost[0] / total_cost
    } else {
        100.0 * range.len() as f64 / n.max(1) as f64
    };
    if study.json {
        super::output::print_json(&serde_json::json!({
            "command": study.command,
            "study": header.study,
            "shard": spec.index,
            "of": spec.count,
            "items": [range.start, range.end],
            "total_items": n,
            "cost_share_pct": share_pct,
            "kept": kept,
            "computed": range.len() - kept,
            "part": path.display().to_string(),
        }))?;
    } else {
        outln!(
            "{} of {}: items {}..{} of {} (estimated {:.1} % of the study's cost; {} kept, {} computed); wrote {}",
            header.name(),
            study.command,
            range.start,
            range.end,
            n,
            share_pct,
            kept,
            range.len() - kept,
            path.display()
        )?;
    }
    Ok(Outcome::Part)
}

/// The line of item `item`'s result, checked to read back into the same
/// value (same JSON text after a round trip).
fn result_line<R: Serialize + DeserializeOwned>(item: usize, result: &R) -> Result<String> {
    let line = serde_json::to_string(&Line { item, result }).context("encoding a result")?;
    let back: Line<R> = serde_json::from_str(&line).context("reading a result back")?;
    let again = serde_json::to_string(&back).context("encoding a result")?;
    if again != line {
        return Err(anyhow::anyhow!(
            "the result of item {item} does not survive its part file (a value that JSON cannot \
             hold exactly, such as a NaN or an infinity); it cannot be sharded"
        ));
    }
    Ok(line)
}

/// Maximal runs of consecutive values in the sorted `items`.
fn runs(items: &[usize]) -> Vec<Range<usize>> {
    let mut out: Vec<Range<usize>> = Vec::new();
    for &i in items {
        match out.last_mut() {
            Some(r) if r.end == i => r.end = i + 1,
            _ => out.push(i..i + 1),
        }
    }
    out
}

/// The append-only journal of a running shard.
struct Journal {
    file: std::fs::File,
    path: PathBuf,
}

impl Journal {
    fn create<'a>(
        path: &Path,
        header: &str,
        lines: impl Iterator<Item = &'a String>,
    ) -> Result<Self> {
        let file = std::fs::File::create(path)
            .with_context(|| format!("creating the journal {}", path.display()))?;
        let mut j = Journal {
            file,
            path: path.to_path_buf(),
        };
        j.append(header)?;
        for l in lines {
            j.append(l)?;
        }
        j.sync()?;
        Ok(j)
    }

    fn append(&mut self, line: &str) -> Result<()> {
        let mut buf = Vec::with_capacity(line.len() + 1);
        buf.extend_from_slice(line.as_bytes());
        buf.push(b'\n');
        self.file
            .write_all(&buf)
            .with_context(|| format!("writing the journal {}", self.path.display()))
    }

    fn sync(&mut self) -> Result<()> {
        self.file
            .sync_data()
            .with_context(|| format!("writing the journal {}", self.path.display()))
    }
}

/// Read a part or journal: its header and its complete result lines (a cut
/// or unreadable line ends the list when `lenient`, else is an error).
fn read_part(path: &Path, lenient: bool) -> Result<(Header, BTreeMap<usize, String>, usize)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading the part file {}", path.display()))
        .map_err(|e| input_error(format!("{e:#}")))?;
    let mut lines = text.split_inclusive('\n');
    let first = lines.next().unwrap_or("");
    let header: Header = serde_json::from_str(first.trim_end_matches('\n')).map_err(|e| {
        input_error(format!(
            "{} is not a gearopt part file (its first line is not a part header: {e})",
            path.display()
        ))
    })?;
    if header.gearopt_part != PART_FORMAT {
        return Err(input_error(format!(
            "{}: part format {} (this gearopt reads format {PART_FORMAT})",
            path.display(),
            header.gearopt_part
        )));
    }
    let mut out = BTreeMap::new();
    let mut dropped = 0;
    for (k, l) in lines.enumerate() {
        let complete = l.ends_with('\n');
        let body = l.trim_end_matches('\n');
        let parsed = if complete {
            serde_json::from_str::<LineIndex>(body).ok()
        } else {
            None
        };
        match parsed {
            Some(LineIndex { item }) if header.range().contains(&item) => {
                if let Some(old) = out.insert(item, body.to_string())
                    && old != body
                {
                    return Err(input_error(format!(
                        "{}: item {item} appears twice with different results",
                        path.display()
                    )));
                }
            }
            Some(LineIndex { item }) => {
                return Err(input_error(format!(
                    "{}: item {item} is outside the part's items {}..{}",
                    path.display(),
                    header.items[0],
                    header.items[1]
                )));
            }
            None if lenient => dropped += 1,
            None => {
                return Err(input_error(format!(
                    "{}: line {} is not a complete result line{}",
                    path.display(),
                    k + 2,
                    if complete {
                        ""
                    } else {
                        " (the file is cut: resume the shard with --resume)"
                    }
                )));
            }
        }
    }
    Ok((header, out, dropped))
}

/// The items a `--resume` keeps: those of the complete part, else of the
/// journal, else of nothing (a shard that never started), when they belong
/// to the same study and shard.
fn resumed<R: DeserializeOwned>(
    path: &Path,
    journal: &Path,
    want: &Header,
) -> Result<BTreeMap<usize, String>> {
    let from = if journal.exists() {
        journal
    } else if path.exists() {
        path
    } else {
        return Ok(BTreeMap::new());
    };
    let (got, lines, _dropped) = read_part(from, true)?;
    let same = got.study == want.study
        && got.shard == want.shard
        && got.of == want.of
        && got.items == want.items
        && got.version == want.version;
    if !same {
        return Err(input_error(format!(
            "cannot resume from {}: it is {} of study {} ({} {}), not {} of this study {} ({} {}); \
             remove it or run without --resume",
            from.display(),
            got.name(),
            short(&got.study),
            got.command,
            got.version,
            want.name(),
            short(&want.study),
            want.command,
            want.version
        )));
    }
    // Keep only lines that read back into a result.
    Ok(lines
        .into_iter()
        .filter(|(_, l)| serde_json::from_str::<Line<R>>(l).is_ok())
        .collect())
}

fn short(hash: &str) -> &str {
    &hash[..hash.len().min(12)]
}

/// Read the part files of a merge and check that they make one complete
/// study: one format, version, command, study hash and shard count; every
/// shard exactly once; each part complete.
pub fn load_parts(paths: &[PathBuf]) -> Result<Vec<Part>> {
    if paths.is_empty() {
        return Err(input_error("merge: no part files given".into()));
    }
    let mut parts = Vec::with_capacity(paths.len());
    for p in paths {
        let (header, lines, _) = read_part(p, false)?;
        parts.push(Part {
            path: p.clone(),
            header,
            lines,
        });
    }
    let first = &parts[0];
    for p in &parts[1..] {
        let a = &first.header;
        let b = &p.header;
        if (&a.version, &a.command, &a.study, a.of, a.total_items)
            != (&b.version, &b.command, &b.study, b.of, b.total_items)
        {
            return Err(input_error(format!(
                "{} and {} belong to different studies: {} {} study {} in {} shards, and {} {} \
                 study {} in {} shards",
                first.path.display(),
                p.path.display(),
                a.command,
                a.version,
                short(&a.study),
                a.of,
                b.command,
                b.version,
                short(&b.study),
                b.of
            )));
        }
    }
    if first.header.version != env!("CARGO_PKG_VERSION") {
        return Err(input_error(format!(
            "{} was written by gearopt {}; this is {}: merge with the same version",
            first.path.display(),
            first.header.version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    let of = first.header.of;
    let mut by_shard: BTreeMap<usize, &Part> = BTreeMap::new();
    for p in &parts {
        if let Some(other) = by_shard.insert(p.header.shard, p) {
            return Err(input_error(format!(
                "{} is given twice: {} and {}",
                p.header.name(),
                other.path.display(),
                p.path.display()
            )));
        }
    }
    let missing: Vec<String> = (0..of)
        .filter(|k| !by_shard.contains_key(k))
        .map(|k| format!("part-{k}-of-{of}.jsonl"))
        .collect();
    if !missing.is_empty() {
        return Err(input_error(format!(
            "merge: {} of {of} shards missing: {}",
            missing.len(),
            list(&missing)
        )));
    }
    for p in &parts {
        let want = p.header.items[1] - p.header.items[0];
        if p.lines.len() != want {
            return Err(input_error(format!(
                "{} is incomplete: {} of its {} items ({}..{}); finish it with --shard {}/{} --resume",
                p.path.display(),
                p.lines.len(),
                want,
                p.header.items[0],
                p.header.items[1],
                p.header.shard,
                p.header.of
            )));
        }
    }
    parts.sort_by_key(|p| p.header.shard);
    Ok(parts)
}

/// Up to 8 names, then a count.
fn list(names: &[String]) -> String {
    if names.len() <= 8 {
        names.join(", ")
    } else {
        format!("{}, ... ({} more)", names[..8].join(", "), names.len() - 8)
    }
}

/// The results of every item from the checked parts of a merge.
fn merged<R: DeserializeOwned>(m: &MergeSource, study: &Study, hash: &str) -> Result<Vec<R>> {
    assert_eq!(
        study.costs.len(),
        study.items,
        "a merge needs every item's cost"
    );
    let first = &m.parts[0].header;
    if first.study != hash || first.command != study.command {
        return Err(input_error(format!(
            "the parts' study hash {} does not match the {} they describe ({}): the parts were \
             edited or written by a different build",
            short(&first.study),
            study.command,
            short(hash)
        )));
    }
    let ranges = partition(&study.costs, first.of);
    let mut out = Vec::with_capacity(study.costs.len());
    for (p, r) in m.parts.iter().zip(&ranges) {
        if p.header.range() != *r {
            return Err(input_error(format!(
                "{} holds items {}..{}, but the study's partition gives {} items {}..{}",
                p.path.display(),
                p.header.items[0],
                p.header.items[1],
                p.header.name(),
                r.start,
                r.end
            )));
        }
        for (item, line) in &p.lines {
            let l: Line<R> = serde_json::from_str(line).map_err(|e| {
                input_error(format!(
                    "{}: the result of item {item} does not read as a {} result: {e}",
                    p.path.display(),
                    study.command
                ))
            })?;
            out.push(l.result);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_and_presentation_flags_leave_the_command_line() {
        let v = |s: &str| s.split(' ').map(String::from).collect::<Vec<_>>();
        assert_eq!(
            strip_argv(v(
                "--quiet sweep d.toml --shard 1/3 --omega1 0.5:1:0.1 --json --resume --out x"
            )),
            v("sweep d.toml --omega1 0.5:1:0.1 --out x")
        );
        assert_eq!(
            strip_argv(v("study --shard=auto --ratios 2:3:0.5")),
            v("study --ratios 2:3:0.5")
        );
        let argv = v("sweep --out a --phi2 0");
        assert_eq!(with_out(&argv, Some("b")), v("sweep --out b --phi2 0"));
        assert_eq!(with_out(&argv, None), v("sweep --phi2 0"));
        assert_eq!(
            with_out(&v("sweep --out=a x -- y"), Some("b")),
            v("sweep --out b x -- y")
        );
        assert_eq!(
            with_out(&v("sweep x -- y"), Some("b")),
            v("sweep x --out b -- y")
        );
    }

    #[test]
    fn runs_of_missing_items() {
        assert_eq!(runs(&[1, 2, 3, 7, 9, 10]), vec![1..4, 7..8, 9..11]);
        assert!(runs(&[]).is_empty());
    }
}
