//! The ranking of a plan's grasps: their order, and the distinct ones taken best first.

use super::Grasp;

/// The indices of at most `most` distinct `candidates`, best first ([`rank_order`]): each
/// taken when its contact midpoint lies at least `min_distance` from those already taken.
pub(super) fn distinct(candidates: &[Grasp], most: usize, min_distance: f32) -> Vec<usize> {
    let mut ranked: Vec<usize> = (0..candidates.len()).collect();
    ranked.sort_by(|&a, &b| rank_order(&candidates[a], &candidates[b]));
    let mid = |g: &Grasp| 0.5 * (g.result.p1 + g.result.p2);
    let mut taken: Vec<usize> = Vec::new();
    for i in ranked {
        if taken.len() == most {
            break;
        }
        let m = mid(&candidates[i]);
        if !taken
            .iter()
            .any(|&j| mid(&candidates[j]).distance(m) < min_distance)
        {
            taken.push(i);
        }
    }
    taken
}

/// The ranking: by score, highest first, ties by object, then pose.
pub(super) fn rank_order(a: &Grasp, b: &Grasp) -> std::cmp::Ordering {
    b.score
        .total_cmp(&a.score)
        .then(a.object.cmp(&b.object))
        .then(a.index.cmp(&b.index))
}
