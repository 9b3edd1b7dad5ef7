//! What a design review needs from a branch: where stability changes, the
//! stable and unstable stretches, and the parameter intervals where two or
//! more stable orbits coexist (where a jump can happen, and which orbit the
//! gears run on depends on the history).

use super::continuation::{Branch, BranchPoint};
use super::floquet::Crossing;
use serde::Serialize;

/// A stretch of the branch with one stability, in branch order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stretch {
    /// `max |mu| < 1` along it.
    pub stable: bool,
    /// Parameter where it starts (branch order).
    pub from: f64,
    /// Parameter where it ends.
    pub to: f64,
}

/// The stretches of one stability along `branch`, in branch order; a
/// stretch starts and ends at the located special points between them.
pub fn stretches<const N: usize>(branch: &Branch<N>) -> Vec<Stretch> {
    let mut out: Vec<Stretch> = Vec::new();
    for (pt, after) in walk(branch) {
        match out.last_mut() {
            Some(s) if s.stable == pt.stable => s.to = pt.param,
            Some(s) => {
                // A change between two points: the special point located
                // between them (if any) is the boundary, else the midpoint.
                let edge = after.unwrap_or(0.5 * (s.to + pt.param));
                s.to = edge;
                out.push(Stretch {
                    stable: pt.stable,
                    from: edge,
                    to: pt.param,
                });
            }
            None => out.push(Stretch {
                stable: pt.stable,
                from: pt.param,
                to: pt.param,
            }),
        }
    }
    out
}

/// The branch points in order, each with the parameter of the special point
/// located just before it (if one was).
fn walk<const N: usize>(branch: &Branch<N>) -> Vec<(&BranchPoint<N>, Option<f64>)> {
    branch
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let before = branch
                .special
                .iter()
                .filter(|s| i > 0 && s.after == i - 1)
                .map(|s| s.point.param)
                .next();
            (p, before)
        })
        .collect()
}

/// Parameter intervals `[a, b]` (ascending, disjoint) where at least two
/// stable stretches of the branch overlap: two stable orbits coexist there.
pub fn coexistence<const N: usize>(branch: &Branch<N>) -> Vec<[f64; 2]> {
    let stable: Vec<[f64; 2]> = stretches(branch)
        .iter()
        .filter(|s| s.stable)
        .map(|s| [s.from.min(s.to), s.from.max(s.to)])
        .collect();
    let mut pairs: Vec<[f64; 2]> = Vec::new();
    for i in 0..stable.len() {
        for j in i + 1..stable.len() {
            let (a, b) = (
                stable[i][0].max(stable[j][0]),
                stable[i][1].min(stable[j][1]),
            );
            if a < b {
                pairs.push([a, b]);
            }
        }
    }
    pairs.sort_by(|x, y| x[0].total_cmp(&y[0]));
    let mut merged: Vec<[f64; 2]> = Vec::new();
    for p in pairs {
        match merged.last_mut() {
            Some(m) if p[0] <= m[1] => m[1] = m[1].max(p[1]),
            _ => merged.push(p),
        }
    }
    merged
}

/// Parameters of the folds of `branch` (the jump speeds), ascending.
pub fn fold_params<const N: usize>(branch: &Branch<N>) -> Vec<f64> {
    let mut v: Vec<f64> = branch
        .special
        .iter()
        .filter(|s| s.kind == Crossing::Fold)
        .map(|s| s.point.param)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}
