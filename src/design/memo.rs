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
//! to end forgets everything. The store is bounded by [`MEMO_MAX_BYTES`];
//! past it, new evaluations are not remembered.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use super::objective::{BandEval, BandObjective, BranchPoint};
use crate::analysis::sweep::Progress;
use crate::error::Result;
use crate::model::GearTrain;

/// Bytes the store holds at most: its evaluations (their branch points)
/// and, per (train, objective, start state), the key and the copies that
/// a hit is compared with (counted as twice the key's length). Part of the
/// memory estimate of every command that holds a [`MemoScope`].
pub const MEMO_MAX_BYTES: u64 = 64_000_000;

/// Live scopes.
static SCOPES: AtomicUsize = AtomicUsize::new(0);
/// Evaluations answered from the store since the process started.
static HITS: AtomicU64 = AtomicU64::new(0);

/// The evaluations of one (train, objective, start state), by the bits of
/// their reduced phasing, with the inputs themselves: a hit needs equal
/// values (`==`), not only an equal key, so nothing the key might leave out
/// can make two inputs share an answer.
struct Line {
    train: GearTrain,
    objective: BandObjective,
    y0: [u64; 6],
    evals: HashMap<u64, BandEval>,
}

/// The store: lines by the JSON of their inputs.
#[derive(Default)]
struct Store {
    lines: HashMap<String, Vec<Line>>,
    bytes: u64,
}

/// What an evaluation depends on besides its phasing, with its JSON (floats
/// written to round-trip exactly) as the store's key.
struct Key<'a> {
    json: String,
    train: &'a GearTrain,
    objective: &'a BandObjective,
    y0: [u64; 6],
}

impl<'a> Key<'a> {
    fn new(objective: &'a BandObjective, train: &'a GearTrain, y0: &[f64; 6]) -> Self {
        let y0 = y0.map(f64::to_bits);
        let json = serde_json::to_string(&(train, objective, y0))
            .expect("trains and objectives serialise");
        Key {
            json,
            train,
            objective,
            y0,
        }
    }

    fn is(&self, l: &Line) -> bool {
        l.y0 == self.y0 && l.objective == *self.objective && l.train == *self.train
    }
}

impl Store {
    fn line(&self, k: &Key) -> Option<&Line> {
        self.lines.get(&k.json)?.iter().find(|l| k.is(l))
    }

    /// Keep `e` at `phi` when it fits in [`MEMO_MAX_BYTES`].
    fn insert(&mut self, k: &Key, phi: f64, e: &BandEval) {
        let eval_bytes = (points(e) * std::mem::size_of::<BranchPoint>()
            + std::mem::size_of::<BandEval>()) as u64;
        let lines = self.lines.entry(k.json.clone()).or_default();
        let at = lines.iter().position(|l| k.is(l));
        let line_bytes = if at.is_some() {
            0
        } else {
            2 * k.json.len() as u64
        };
        if self.bytes + eval_bytes + line_bytes > MEMO_MAX_BYTES {
            return;
        }
        let line = match at {
            Some(i) => &mut lines[i],
            None => {
                lines.push(Line {
                    train: k.train.clone(),
                    objective: k.objective.clone(),
                    y0: k.y0,
                    evals: HashMap::new(),
                });
                lines.last_mut().expect("just pushed")
            }
        };
        if line.evals.insert(phi.to_bits(), e.clone()).is_none() {
            self.bytes += eval_bytes + line_bytes;
        }
    }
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
    let key = Key::new(objective, train, y0);
    let mut out: Vec<Option<BandEval>> = {
        let store = lock();
        let line = store.as_ref().and_then(|s| s.line(&key));
        reduced
            .iter()
            .map(|p| line.and_then(|l| l.evals.get(&p.to_bits())).cloned())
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
    let key = Key::new(objective, train, y0);
    let store = lock();
    store
        .as_ref()
        .and_then(|s| s.line(&key))
        .is_some_and(|l| l.evals.contains_key(&phi.to_bits()))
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
        insert(&Key::new(objective, train, y0), phi, e);
    }
}

fn insert(key: &Key, phi: f64, e: &BandEval) {
    let mut store = lock();
    // The last scope may have ended since the caller looked.
    if memo_active() {
        store.get_or_insert_with(Store::default).insert(key, phi, e);
    }
}
