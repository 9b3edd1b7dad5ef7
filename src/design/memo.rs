//! Band evaluations remembered within a run, so that one evaluated twice
//! (the same train, objective, start state and phasing) is integrated once.
//!
//! Inside one analysis the advisor asks for some evaluations again: the
//! sizing loop's band at the as-drawn phasing is the first point of the
//! full check's phasing grid on the same speeds; the check's resolution
//! run of the worst phasing on the dense grid repeats the speed-grid
//! convergence test when the worst phasing is a grid point; the coarse
//! screen's best and worst are its grid's. An evaluation is a
//! deterministic function of its inputs (lane grouping and thread count
//! do not change a bit, `tests/lanes.rs`), so its remembered copy is the
//! result a second integration would give, bit for bit. Measured on the CI
//! smoke of `recommend` the repeats were about 10 % of the RK4 steps
//! (BENCHMARKS.md, issue 10, fifth step).
//!
//! Remembering is on only while a [`MemoScope`] lives (the `check`,
//! `report`, `recommend` and `study` commands hold one for their run), so
//! a library caller's memory does not grow behind its back; the last scope
//! to end forgets everything. The store is bounded by
//! [`MEMO_MAX_POINTS`]; past it, new evaluations are not remembered.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use super::objective::{BandEval, BandObjective};
use crate::analysis::sweep::Progress;
use crate::error::Result;
use crate::model::GearTrain;

/// Most branch points (one speed of one branch) the store holds.
pub const MEMO_MAX_POINTS: usize = 200_000;

/// Bytes the store holds at most (its branch points; the keys and maps add
/// a few per cent), part of the memory estimate of every command that
/// holds a [`MemoScope`]: about 34 MB.
pub const MEMO_MAX_BYTES: u64 =
    (MEMO_MAX_POINTS * std::mem::size_of::<super::objective::BranchPoint>()) as u64;

/// Live scopes.
static SCOPES: AtomicUsize = AtomicUsize::new(0);
/// Evaluations answered from the store since the process started.
static HITS: AtomicU64 = AtomicU64::new(0);

/// The store: per (train, objective, start state), the evaluations by the
/// bits of their reduced phasing.
#[derive(Default)]
struct Store {
    lines: HashMap<String, HashMap<u64, BandEval>>,
    points: usize,
}

static STORE: Mutex<Option<Store>> = Mutex::new(None);

/// While alive, band evaluations are remembered (see the module doc).
#[must_use = "remembering stops when the scope is dropped"]
pub struct MemoScope(());

impl MemoScope {
    /// Start remembering (scopes nest; the last one to end forgets).
    pub fn start() -> MemoScope {
        SCOPES.fetch_add(1, Ordering::SeqCst);
        MemoScope(())
    }
}

impl Drop for MemoScope {
    fn drop(&mut self) {
        let mut store = lock();
        if SCOPES.fetch_sub(1, Ordering::SeqCst) == 1 {
            *store = None;
        }
    }
}

fn lock() -> std::sync::MutexGuard<'static, Option<Store>> {
    // A panic elsewhere while holding the lock leaves a consistent map
    // (inserts are whole), so a poisoned lock is still usable.
    STORE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Evaluations answered from the store in this process so far (all threads).
pub fn memo_hits() -> u64 {
    HITS.load(Ordering::Relaxed)
}

/// Whether evaluations are being remembered now.
pub fn memo_active() -> bool {
    SCOPES.load(Ordering::SeqCst) > 0
}

/// The store's key of the inputs an evaluation depends on besides its
/// phasing: JSON of the train, the objective and the start state (floats
/// written to round-trip exactly).
fn line_key(objective: &BandObjective, train: &GearTrain, y0: &[f64; 6]) -> String {
    let bits: Vec<u64> = y0.iter().map(|v| v.to_bits()).collect();
    serde_json::to_string(&(train, objective, bits)).expect("trains and objectives serialise")
}

fn points(e: &BandEval) -> usize {
    e.branches.iter().map(|(_, b)| b.len()).sum()
}

/// The evaluations at the reduced phasings `reduced` (in `[0, 1)`), in
/// order: the remembered ones from the store (each counted to `progress`
/// with its points, as its sweep would have), the others from
/// `compute(missing)`, which gets the missing phasings in input order and
/// returns their evaluations in that order (its error is the call's:
/// remembered evaluations never fail, so the first failing phasing is
/// still the first in input order). Without a live [`MemoScope`] this is
/// `compute(reduced)`.
pub(crate) fn remembered(
    objective: &BandObjective,
    train: &GearTrain,
    y0: &[f64; 6],
    reduced: &[f64],
    progress: Progress,
    compute: impl FnOnce(&[f64]) -> Result<Vec<BandEval>>,
) -> Result<Vec<BandEval>> {
    if !memo_active() {
        return compute(reduced);
    }
    let key = line_key(objective, train, y0);
    let mut out: Vec<Option<BandEval>> = {
        let store = lock();
        let line = store.as_ref().and_then(|s| s.lines.get(&key));
        reduced
            .iter()
            .map(|p| line.and_then(|l| l.get(&p.to_bits())).cloned())
            .collect()
    };
    let missing: Vec<f64> = reduced
        .iter()
        .zip(&out)
        .filter(|(_, o)| o.is_none())
        .map(|(p, _)| *p)
        .collect();
    for e in out.iter().flatten() {
        HITS.fetch_add(1, Ordering::Relaxed);
        progress(points(e) as u64);
    }
    if missing.is_empty() {
        return Ok(out.into_iter().flatten().collect());
    }
    let fresh = compute(&missing)?;
    for (p, e) in missing.iter().zip(&fresh) {
        insert(&key, *p, e);
    }
    let mut fresh = fresh.into_iter();
    Ok(out
        .iter_mut()
        .map(|o| {
            o.take()
                .unwrap_or_else(|| fresh.next().expect("one evaluation per missing phasing"))
        })
        .collect())
}

/// Whether the store holds the evaluation at the reduced phasing `phi`.
pub(crate) fn holds(objective: &BandObjective, train: &GearTrain, y0: &[f64; 6], phi: f64) -> bool {
    if !memo_active() {
        return false;
    }
    let key = line_key(objective, train, y0);
    let store = lock();
    store
        .as_ref()
        .and_then(|s| s.lines.get(&key))
        .is_some_and(|l| l.contains_key(&phi.to_bits()))
}

/// Remember `e`, the evaluation of `objective` at the reduced phasing
/// `phi`, when a scope is live and the store has room.
pub(crate) fn remember(
    objective: &BandObjective,
    train: &GearTrain,
    y0: &[f64; 6],
    phi: f64,
    e: &BandEval,
) {
    if memo_active() {
        insert(&line_key(objective, train, y0), phi, e);
    }
}

fn insert(key: &str, phi: f64, e: &BandEval) {
    let mut store = lock();
    // The last scope may have ended since the caller looked.
    if !memo_active() {
        return;
    }
    let s = store.get_or_insert_with(Store::default);
    let n = points(e);
    if s.points + n > MEMO_MAX_POINTS {
        return;
    }
    let line = s.lines.entry(key.to_string()).or_default();
    if line.insert(phi.to_bits(), e.clone()).is_none() {
        s.points += n;
    }
}
