//! Parallel maps whose error does not depend on the scheduling.
//!
//! Rayon's `collect::<Result<_>>()` returns whichever error a thread met
//! first, so a run in which several simulations fail could name a
//! different one from run to run. [`try_map_in_order`] returns the error
//! of the first failing item in input order, whatever the thread count,
//! and still skips the items after a known failure.

use crate::Result;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Maps `items` with `f` in parallel and collects the results in input
/// order. On failure the error is that of the first failing item in input
/// order: every item before it runs; items after the first failure known
/// at their start are skipped (their result could not be returned).
pub fn try_map_in_order<I, T, F>(items: I, f: F) -> Result<Vec<T>>
where
    I: IndexedParallelIterator,
    T: Send,
    F: Fn(I::Item) -> Result<T> + Sync + Send,
{
    let first_failed = AtomicUsize::new(usize::MAX);
    let results: Vec<Option<Result<T>>> = items
        .enumerate()
        .map(|(i, item)| {
            // Only items after a failing one are skipped, so the first
            // failing item in order always runs.
            if i > first_failed.load(Ordering::Relaxed) {
                return None;
            }
            let r = f(item);
            if r.is_err() {
                first_failed.fetch_min(i, Ordering::Relaxed);
            }
            Some(r)
        })
        .collect();
    let mut out = Vec::with_capacity(results.len());
    for r in results {
        match r {
            Some(Ok(v)) => out.push(v),
            Some(Err(e)) => return Err(e),
            // A skipped item follows a failing one, which returned above.
            None => unreachable!("an item is skipped only after a failing one"),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;

    #[test]
    fn the_error_is_that_of_the_first_failing_item_in_order() {
        // Many failing items on several threads: always the first one.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        for _ in 0..50 {
            let r = pool.install(|| {
                try_map_in_order((0..400usize).into_par_iter(), |i| {
                    if i >= 137 && i % 3 == 0 {
                        Err(Error::invalid("item", i, "below 137"))
                    } else {
                        Ok(i * 2)
                    }
                })
            });
            let e = r.unwrap_err().to_string();
            assert!(e.contains("138"), "{e}");
        }
    }

    #[test]
    fn results_come_in_input_order() {
        let v = try_map_in_order((0..1000usize).into_par_iter(), |i| Ok(i * i)).unwrap();
        assert_eq!(v, (0..1000usize).map(|i| i * i).collect::<Vec<_>>());
    }
}
