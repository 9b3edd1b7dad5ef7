//! The ranking of `recommend` (docs/sizing.md "Ranking"): candidates by
//! rating status first (pass, not converged, not rated, fail, then sets
//! without a rating), then by the rule `[advisor] rank_by` names, then
//! mass, |ratio error| and teeth (a deterministic tie-break).

use super::Candidate;
use crate::design::check::RatingStatus;
use crate::input::RankBy;

/// The rating status of a candidate (`None`: the base design has no rating).
pub(super) fn status(c: &Candidate) -> Option<RatingStatus> {
    c.check.rating_verdict.as_ref().map(|v| v.status)
}

/// Whether a candidate cannot be signed (its rating status is not `pass`).
pub(super) fn fails(c: &Candidate) -> bool {
    status(c).is_some_and(|s| !s.is_pass())
}

/// The Pareto layer of each of `points` `(vibration, mass)` (0 = the
/// non-dominated front): a point dominates another when it is no worse in
/// both and better in one.
pub fn pareto_layers(points: &[(f64, f64)]) -> Vec<usize> {
    let n = points.len();
    let mut layer = vec![usize::MAX; n];
    let dominates =
        |a: (f64, f64), b: (f64, f64)| a.0 <= b.0 && a.1 <= b.1 && (a.0 < b.0 || a.1 < b.1);
    let mut current = 0;
    let mut left = n;
    while left > 0 {
        let front: Vec<usize> = (0..n)
            .filter(|&i| layer[i] == usize::MAX)
            .filter(|&i| {
                !(0..n).any(|j| j != i && layer[j] == usize::MAX && dominates(points[j], points[i]))
            })
            .collect();
        for &i in &front {
            layer[i] = current;
        }
        left -= front.len();
        current += 1;
    }
    layer
}

/// Sort `candidates` into rank order under `rule`, and return each one's
/// Pareto layer within its rating status (in the new order).
pub(super) fn rank(candidates: &mut Vec<Candidate>, rule: RankBy) -> Vec<usize> {
    let key = |c: &Candidate| (c.ranking_level(), c.mass_kg);
    // Layers within each status group.
    let mut layer = vec![0; candidates.len()];
    let statuses: Vec<Option<RatingStatus>> = candidates.iter().map(status).collect();
    let mut groups: Vec<Option<RatingStatus>> = statuses.clone();
    groups.sort();
    groups.dedup();
    for g in &groups {
        let idx: Vec<usize> = (0..candidates.len())
            .filter(|&i| statuses[i] == *g)
            .collect();
        let pts: Vec<(f64, f64)> = idx.iter().map(|&i| key(&candidates[i])).collect();
        for (k, l) in idx.iter().zip(pareto_layers(&pts)) {
            layer[*k] = l;
        }
    }
    let order_status = |s: Option<RatingStatus>| match s {
        Some(s) => s as usize,
        None => usize::MAX,
    };
    let mut keyed: Vec<(usize, Candidate)> = layer.into_iter().zip(candidates.drain(..)).collect();
    keyed.sort_by(|(la, a), (lb, b)| {
        let by_rule = match rule {
            RankBy::Pareto => la
                .cmp(lb)
                .then(a.mass_kg.total_cmp(&b.mass_kg))
                .then(a.ranking_level().total_cmp(&b.ranking_level())),
            RankBy::Vibration => a
                .ranking_level()
                .total_cmp(&b.ranking_level())
                .then(a.mass_kg.total_cmp(&b.mass_kg)),
            RankBy::Mass => a
                .mass_kg
                .total_cmp(&b.mass_kg)
                .then(a.ranking_level().total_cmp(&b.ranking_level())),
        };
        order_status(status(a))
            .cmp(&order_status(status(b)))
            .then(by_rule)
            .then(a.ratio_error.abs().total_cmp(&b.ratio_error.abs()))
            .then(a.teeth.cmp(&b.teeth))
    });
    let layers = keyed.iter().map(|(l, _)| *l).collect();
    candidates.extend(keyed.into_iter().map(|(_, c)| c));
    layers
}

#[cfg(test)]
mod tests {
    use super::pareto_layers;

    #[test]
    fn pareto_layers_by_hand() {
        // (vibration, mass): A light and loud, B heavy and quiet, C dominated
        // by A, D dominated by everything, E equal to A (not dominated).
        let p = [(2.0, 3.0), (1.0, 9.0), (2.5, 4.0), (3.0, 10.0), (2.0, 3.0)];
        assert_eq!(pareto_layers(&p), vec![0, 0, 1, 2, 0]);
        assert_eq!(pareto_layers(&[]), Vec::<usize>::new());
    }
}
