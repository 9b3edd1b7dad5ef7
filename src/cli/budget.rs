//! Budget flags and the refusal of runs above them (exit code 2), and the
//! `--dry-run` estimate. The estimates are the library's
//! (`gearopt::analysis::budget`).

use super::input_error;
use super::output::{json, out, outln};
use anyhow::Result;
use gearopt::analysis::budget::{
    Budget, Exceeded, MEMORY_FRACTION, NS_PER_STEP, Resource, Work, ns_per_lane_step,
    total_memory_bytes,
};
use gearopt::analysis::lanes::Isa;
use serde::Serialize;

/// `--force`, `--max-steps`, `--max-memory-mb`: the budget of a run.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct BudgetArgs {
    /// Run even when the estimate exceeds a budget (steps, memory, output
    /// bytes, tooth sets).
    #[arg(long)]
    pub force: bool,
    /// Step budget: most RK4 steps of the run (default 5e10, about 30 min
    /// on one core).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_steps: Option<u64>,
    /// Memory budget in MB (default half the machine's memory).
    #[arg(long, value_name = "MB", value_parser = clap::value_parser!(u64).range(1..))]
    pub max_memory_mb: Option<u64>,
}

impl BudgetArgs {
    /// The budget the flags ask for.
    pub fn budget(&self) -> Budget {
        if self.force {
            return Budget::unlimited();
        }
        let mut b = Budget::default();
        if let Some(n) = self.max_steps {
            b.max_steps = n;
        }
        if let Some(mb) = self.max_memory_mb {
            b.max_memory_bytes = mb.saturating_mul(1_000_000);
        }
        b
    }

    /// Refuse `w` (exit code 2) when it exceeds the budget; `what` says
    /// which flags or fields made the work, e.g. `--omega1 A:B:STEP x --phi2 ...`;
    /// `threads` run it (for the time in the message).
    pub fn check(&self, w: &Work, what: &str, threads: usize) -> Result<()> {
        match self.budget().check(w) {
            None => Ok(()),
            Some(ex) => Err(refusal(w, &ex, what, threads)),
        }
    }
}

/// Worker threads of the sweeps (rayon's pool).
pub fn threads() -> usize {
    rayon::current_num_threads()
}

/// Bytes for people: kB, MB, GB (decimal).
pub fn bytes(b: u64) -> String {
    let x = b as f64;
    if x >= 1e12 {
        format!("{:.3e} bytes", x)
    } else if x >= 1e9 {
        format!("{:.1} GB", x / 1e9)
    } else if x >= 1e6 {
        format!("{:.1} MB", x / 1e6)
    } else {
        format!("{:.1} kB", x / 1e3)
    }
}

/// Seconds for people.
pub fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 86400.0 * 365.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.2e} years", s / (86400.0 * 365.0))
    }
}

/// The time estimate of `w` on `n` threads, from all steps in the lanes
/// of this CPU's instruction set to all on the scalar path, with the
/// per-step costs behind it, and the most steps and time when transients
/// run to their caps.
fn time_range(w: &Work, n: usize) -> String {
    let isa = Isa::detect();
    let most = if w.steps_max > w.steps {
        format!(
            "; at most {:.3e} steps ({} on the scalar path) with every automatic transient run to its cap and every loop to its bound",
            w.steps_max as f64,
            duration(w.seconds_max(n))
        )
    } else {
        String::new()
    };
    format!(
        "{} to {} on {n} threads, {} ns per step in {} lanes to {NS_PER_STEP} ns per step on the scalar path{most}",
        duration(w.seconds_in_lanes(n, isa)),
        duration(w.seconds(n)),
        ns_per_lane_step(isa),
        isa.name()
    )
}

fn refusal(w: &Work, ex: &Exceeded, what: &str, n: usize) -> anyhow::Error {
    let msg = match ex.resource {
        Resource::Steps => format!(
            "{what}: estimated {:.3e} RK4 steps in {} simulations (about {}), \
             above the step budget of {:.3e} steps; reduce the work, or raise the budget with --max-steps N or --force",
            ex.estimate as f64,
            w.simulations,
            time_range(w, n),
            ex.budget as f64
        ),
        Resource::Memory => format!(
            "{what}: estimated {} of memory, above the memory budget of {} ({} % of this machine's {}); \
             reduce the work, or raise the budget with --max-memory-mb MB or --force",
            bytes(ex.estimate),
            bytes(ex.budget),
            MEMORY_FRACTION * 100.0,
            bytes(total_memory_bytes())
        ),
        Resource::Output => format!(
            "{what}: estimated {} of output, above the output budget of {}; \
             reduce the work, or go beyond with --force",
            bytes(ex.estimate),
            bytes(ex.budget)
        ),
        Resource::Sets => format!(
            "{what}: estimated {:.3e} tooth sets, above the budget of {:.0e} sets; \
             narrow the tolerance or the teeth range, or go beyond with --force",
            ex.estimate as f64, ex.budget as f64
        ),
    };
    input_error(msg)
}

/// The `--dry-run` view: the estimate and whether it fits the budget.
#[derive(Serialize)]
struct DryRun<'a> {
    command: &'a str,
    #[serde(flatten)]
    work: &'a Work,
    threads: usize,
    /// Scalar-path cost per step, ns, and the time at it (upper end).
    ns_per_step: f64,
    seconds: f64,
    /// The time of `steps_max` on the scalar path (the most).
    seconds_max: f64,
    /// Instruction set of the lane kernel on this CPU, its cost per
    /// simulation-step, ns, and the time if every step runs in lanes.
    isa: &'static str,
    ns_per_lane_step: f64,
    seconds_in_lanes: f64,
    budget: Budget,
    within_budget: bool,
}

/// Print the estimate of `command` (`--dry-run`), as a line or as JSON.
pub fn print_dry_run(command: &str, w: &Work, b: &BudgetArgs, as_json: bool) -> Result<()> {
    let n = threads();
    let isa = Isa::detect();
    let budget = b.budget();
    let within = budget.check(w).is_none();
    if as_json {
        return out!(
            "{}",
            json(&DryRun {
                command,
                work: w,
                threads: n,
                ns_per_step: NS_PER_STEP,
                seconds: w.seconds(n),
                seconds_max: w.seconds_max(n),
                isa: isa.name(),
                ns_per_lane_step: ns_per_lane_step(isa),
                seconds_in_lanes: w.seconds_in_lanes(n, isa),
                budget,
                within_budget: within,
            })?
        );
    }
    outln!("Estimate of {command} (dry run, nothing computed)")?;
    outln!(
        "  {} simulations, {:.3e} RK4 steps: about {}",
        w.simulations,
        w.steps as f64,
        time_range(w, n)
    )?;
    if w.sets > 0 {
        outln!("  {} tooth sets (estimate)", w.sets)?;
    }
    outln!(
        "  memory about {}, output about {}",
        bytes(w.memory_bytes),
        bytes(w.output_bytes)
    )?;
    let steps = if budget.max_steps == u64::MAX {
        "unlimited".to_string()
    } else {
        format!("{:.3e} steps", budget.max_steps as f64)
    };
    let mem = if budget.max_memory_bytes == u64::MAX {
        "unlimited".to_string()
    } else {
        bytes(budget.max_memory_bytes)
    };
    outln!(
        "  budget: {steps}, memory {mem} ({}): {}",
        if b.force {
            "--force"
        } else if b.max_steps.is_some() || b.max_memory_mb.is_some() {
            "from the flags"
        } else {
            "defaults"
        },
        if within {
            "within"
        } else {
            "ABOVE the budget (the run would be refused)"
        }
    )?;
    Ok(())
}
