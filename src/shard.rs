//! Sharding of a study's work items over independent jobs (Slurm array
//! tasks, Kubernetes Indexed Job pods): which shard computes which items.
//!
//! A study is a list of work items in a fixed order (sweep points or lines,
//! speeds, parameter values, candidates, ratios), each with an estimated
//! cost (RK4 steps, or any positive figure proportional to run time). Shard
//! `k` of `n` computes one contiguous range of items: contiguous, so that a
//! shard keeps the locality the lane integrator and the continuation lines
//! need, and so that a part file names its items by two numbers. The ranges
//! are cut where the running cost crosses `k / n` of the total, so every
//! shard's cost is within one item's cost of the mean (tested below).
//! Nothing here depends on the machine, the thread count or the time: the
//! same items and costs give the same partition everywhere.

use crate::{Error, Result};
use std::ops::Range;

/// Largest shard count accepted (`--shard K/N`).
pub const MAX_SHARDS: usize = 100_000;

/// One shard of `count`: `index` in `0..count` (0-based, as Slurm array
/// task ids and Kubernetes completion indices are).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    /// This shard, `0..count`.
    pub index: usize,
    /// Number of shards, `1..=MAX_SHARDS`.
    pub count: usize,
}

impl ShardSpec {
    /// A checked shard: `count` in `1..=MAX_SHARDS`, `index < count`;
    /// `field` names the flag in the error.
    pub fn new(field: &str, index: usize, count: usize) -> Result<Self> {
        if !(1..=MAX_SHARDS).contains(&count) {
            return Err(Error::invalid(
                field,
                format!("{index}/{count}"),
                format!("K/N with N in [1, {MAX_SHARDS}]"),
            ));
        }
        if index >= count {
            return Err(Error::invalid(
                field,
                format!("{index}/{count}"),
                format!("K/N with K in [0, {}] (0-based)", count - 1),
            ));
        }
        Ok(ShardSpec { index, count })
    }

    /// Parse `K/N` (0-based `K`).
    pub fn parse(field: &str, text: &str) -> Result<Self> {
        let bad = || Error::invalid(field, text, "K/N (shard K of N, 0-based, e.g. 0/4) or auto");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        Self::new(field, k, n)
    }

    /// The shard of this job from its environment (`var` looks a variable
    /// up): a Slurm array task (`SLURM_ARRAY_TASK_ID` minus
    /// `SLURM_ARRAY_TASK_MIN`, of `SLURM_ARRAY_TASK_COUNT`), else a
    /// Kubernetes Indexed Job pod (`JOB_COMPLETION_INDEX`, of
    /// `GEAROPT_SHARD_COUNT`, which the manifest sets to its `completions`).
    pub fn from_env(field: &str, var: impl Fn(&str) -> Option<String>) -> Result<Self> {
        let num = |name: &str| -> Result<Option<usize>> {
            match var(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| Error::invalid(name, v, "a non-negative integer")),
            }
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let count = num("SLURM_ARRAY_TASK_COUNT")?.ok_or_else(|| {
                Error::invalid(
                    "SLURM_ARRAY_TASK_COUNT",
                    "unset",
                    "the array's task count (set by Slurm for --array jobs)",
                )
            })?;
            let index = id.checked_sub(min).ok_or_else(|| {
                Error::invalid(
                    "SLURM_ARRAY_TASK_ID",
                    id,
                    format!(">= SLURM_ARRAY_TASK_MIN = {min}"),
                )
            })?;
            return Self::new(field, index, count);
        }
        if let Some(index) = num("JOB_COMPLETION_INDEX")? {
            let count = num("GEAROPT_SHARD_COUNT")?.ok_or_else(|| {
                Error::invalid(
                    "GEAROPT_SHARD_COUNT",
                    "unset",
                    "the Indexed Job's completions (set it in the manifest)",
                )
            })?;
            return Self::new(field, index, count);
        }
        Err(Error::invalid(
            field,
            "auto",
            "a Slurm array task (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) or a Kubernetes \
             Indexed Job pod (JOB_COMPLETION_INDEX, GEAROPT_SHARD_COUNT); neither is set",
        ))
    }

    /// File name of this shard's part: `part-K-of-N.jsonl`.
    pub fn part_name(&self) -> String {
        format!("part-{}-of-{}.jsonl", self.index, self.count)
    }
}

/// Contiguous ranges of `costs.len()` items for `n` shards, in shard order,
/// covering every item exactly once. The cut after shard `k` is the item
/// boundary whose running cost is nearest `(k + 1) / n` of the total (ties
/// to the earlier boundary), so each shard's cost differs from the mean by
/// less than the two largest item costs. Costs must be finite and
/// non-negative; all zero costs fall back to counts. Shards may be empty
/// when there are fewer items than shards.
pub fn partition(costs: &[f64], n: usize) -> Vec<Range<usize>> {
    assert!(n >= 1, "at least one shard");
    assert!(
        costs.iter().all(|c| c.is_finite() && *c >= 0.0),
        "finite non-negative costs"
    );
    let total: f64 = costs.iter().sum();
    let unit = total <= 0.0;
    let cost = |i: usize| if unit { 1.0 } else { costs[i] };
    let total = if unit { costs.len() as f64 } else { total };
    // prefix[i] = cost of items 0..i.
    let mut prefix = Vec::with_capacity(costs.len() + 1);
    let mut acc = 0.0;
    prefix.push(0.0);
    for i in 0..costs.len() {
        acc += cost(i);
        prefix.push(acc);
    }
    let mut cuts = Vec::with_capacity(n + 1);
    cuts.push(0);
    let mut at = 0;
    for k in 1..n {
        let target = total * k as f64 / n as f64;
        // Advance while the next boundary is at least as near the target.
        while at < costs.len() && (prefix[at + 1] - target).abs() < (prefix[at] - target).abs() {
            at += 1;
        }
        cuts.push(at);
    }
    cuts.push(costs.len());
    cuts.windows(2).map(|w| w[0]..w[1]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn costs(seed: u64, n: usize) -> Vec<f64> {
        // A small LCG: deterministic costs spanning two decades.
        let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                1.0 + 99.0 * ((s >> 11) as f64 / (1u64 << 53) as f64)
            })
            .collect()
    }

    #[test]
    fn every_item_is_in_exactly_one_shard_and_costs_are_balanced() {
        for items in [0usize, 1, 2, 3, 7, 10, 51, 100, 1003] {
            for n in [1usize, 2, 3, 4, 7, 16, 100] {
                let c = costs((items * 131 + n) as u64, items);
                let parts = partition(&c, n);
                assert_eq!(parts.len(), n);
                // Contiguous, in order, covering 0..items.
                let mut next = 0;
                for r in &parts {
                    assert_eq!(r.start, next, "{items} items, {n} shards: {parts:?}");
                    assert!(r.end >= r.start);
                    next = r.end;
                }
                assert_eq!(next, items);
                let total: f64 = c.iter().sum();
                let mean = total / n as f64;
                let mut sorted = c.clone();
                sorted.sort_by(|a, b| b.total_cmp(a));
                let slack = sorted.iter().take(2).sum::<f64>();
                for r in &parts {
                    let s: f64 = c[r.clone()].iter().sum();
                    assert!(
                        (s - mean).abs() <= slack + 1e-9 * total,
                        "{items} items, {n} shards: shard cost {s} vs mean {mean} (slack {slack})"
                    );
                }
                // With many items per shard the costs are within a factor 1.5.
                if items >= 40 * n {
                    let sums: Vec<f64> = parts.iter().map(|r| c[r.clone()].iter().sum()).collect();
                    let (lo, hi) = sums
                        .iter()
                        .fold((f64::INFINITY, 0.0f64), |a, &s| (a.0.min(s), a.1.max(s)));
                    assert!(hi <= 1.5 * lo, "{items} items, {n} shards: {sums:?}");
                }
            }
        }
    }

    #[test]
    fn cost_not_count_decides_the_cut() {
        // One expensive item at the end: it gets a shard of its own.
        let c = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 9.0];
        assert_eq!(partition(&c, 2), vec![0..9, 9..10]);
        // Equal costs: equal counts.
        assert_eq!(partition(&[2.0; 6], 3), vec![0..2, 2..4, 4..6]);
        // Zero costs: counts.
        assert_eq!(partition(&[0.0; 4], 2), vec![0..2, 2..4]);
    }

    #[test]
    fn shard_specs_parse_and_refuse() {
        assert_eq!(
            ShardSpec::parse("--shard", "2/7").unwrap(),
            ShardSpec { index: 2, count: 7 }
        );
        for bad in ["7/7", "1/0", "x/3", "3", "-1/3", "1/200000"] {
            let e = ShardSpec::parse("--shard", bad).unwrap_err().to_string();
            assert!(e.contains("--shard"), "{bad}: {e}");
        }
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "6"),
        ]);
        assert_eq!(
            ShardSpec::from_env("--shard", slurm).unwrap(),
            ShardSpec { index: 4, count: 6 }
        );
        let k8s = env(&[("JOB_COMPLETION_INDEX", "0"), ("GEAROPT_SHARD_COUNT", "3")]);
        assert_eq!(
            ShardSpec::from_env("--shard", k8s).unwrap(),
            ShardSpec { index: 0, count: 3 }
        );
        let none = env(&[]);
        assert!(ShardSpec::from_env("--shard", none).is_err());
        let no_count = env(&[("JOB_COMPLETION_INDEX", "0")]);
        let e = ShardSpec::from_env("--shard", no_count)
            .unwrap_err()
            .to_string();
        assert!(e.contains("GEAROPT_SHARD_COUNT"), "{e}");
    }
}
