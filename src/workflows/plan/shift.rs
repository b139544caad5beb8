//! Grasps judged by what they keep when the depth camera's scale is off: a depth image a
//! few per cent too deep or too shallow moves the whole scene along the camera's rays, and
//! a grasp planned where an object seemed to be closes beside it. Each checked grasp is
//! executed, in the scorer, where the view would put it were the scale off by `±scale`:
//! its wrist moved along the camera's ray by that fraction of its distance, approached from
//! [`BACK_STEPS`] × [`BACK_STEP`] back along its approach and stopped before the first
//! contact, as a hand moving in until it touches does.

use glam::Vec3;

use super::rank::distinct;
use super::{score_list, with_prepass_views, Grasp, PlanOptions};
use crate::error::Result;
use crate::poses::Pose;
use crate::score::{PoseResult, Scorer, Status};

/// Grasps [`PlanOptions::depth_scale`] checks: the best, their contact midpoints at least
/// half of `min_distance` apart.
pub const SHIFT_CHECKED: usize = 64;

/// The approach's steps back from the moved wrist (metres).
pub(super) const BACK_STEP: f32 = 0.005;
/// Steps back: the hand comes in from 5 cm, as SPEC §18's execution does.
pub(super) const BACK_STEPS: usize = 10;

/// Where the hand stops: the wrist of `pose` moved along the ray from `camera` by `s` of its
/// distance, then each step back along the approach, farthest first.
fn path(pose: &Pose, camera: Vec3, s: f32) -> Vec<Pose> {
    let origin = camera + (1.0 + s) * (pose.origin - camera);
    let a = pose.rotation * Vec3::Z;
    (0..=BACK_STEPS)
        .rev()
        .map(|k| Pose {
            origin: origin - a * (k as f32 * BACK_STEP),
            rotation: pose.rotation,
        })
        .collect()
}

/// The result where a hand moving along `path` (farthest first) stops: the last pose before
/// the first that touches anything (a collision, or space no camera saw); `None` when the
/// first already does (the hand is blocked where it starts).
fn stop(results: &[PoseResult]) -> Option<PoseResult> {
    let touches = |r: &PoseResult| matches!(r.status, Status::Collision | Status::Occluded);
    match results.iter().position(touches) {
        Some(0) => None,
        Some(k) => Some(results[k - 1]),
        None => results.last().copied(),
    }
}

/// [`PlanOptions::depth_scale`]'s check: the best [`SHIFT_CHECKED`] of `candidates` (and
/// their neighbour `counts`, when `--support` counted them), each scored by
/// [`shifted_scores`]; the others are dropped.
pub(super) fn check(
    candidates: Vec<Grasp>,
    counts: Option<Vec<usize>>,
    prepared: &mut [crate::Prepared],
    scorer: &mut Scorer,
    camera: Vec3,
    options: &PlanOptions,
    value: &dyn Fn(&PoseResult) -> f32,
) -> Result<(Vec<Grasp>, Option<Vec<usize>>)> {
    let checked = distinct(&candidates, SHIFT_CHECKED, 0.5 * options.min_distance);
    let grasps: Vec<Grasp> = checked.iter().map(|&i| candidates[i]).collect();
    let scores = shifted_scores(
        &grasps,
        prepared,
        scorer,
        camera,
        options.depth_scale,
        options.clearance,
        value,
    )?;
    let counts = counts.map(|c| checked.iter().map(|&i| c[i]).collect());
    let grasps = grasps
        .into_iter()
        .zip(scores)
        .map(|(g, score)| Grasp {
            score,
            shifted: Some(score),
            ..g
        })
        .collect();
    Ok((grasps, counts))
}

/// The mean of `value` (a grasp's `p_hold`; 0 for a result not `ok`) over the grasp as
/// planned and as executed with the scale off by `-scale` and `+scale`, for each of
/// `grasps`; `prepared` holds every object's scene, as scored.
fn shifted_scores(
    grasps: &[Grasp],
    prepared: &mut [crate::Prepared],
    scorer: &mut Scorer,
    camera: Vec3,
    scale: f32,
    clearance: f32,
    value: &dyn Fn(&PoseResult) -> f32,
) -> Result<Vec<f32>> {
    let held = |r: Option<PoseResult>| match r {
        Some(r) if r.status == Status::Ok => value(&r),
        _ => 0.0,
    };
    let mut scores: Vec<f32> = grasps.iter().map(|g| g.score).collect();
    let steps = BACK_STEPS + 1;
    for (o, prepared) in prepared.iter_mut().enumerate() {
        let mine: Vec<usize> = (0..grasps.len())
            .filter(|&i| grasps[i].object == o + 1)
            .collect();
        if mine.is_empty() {
            continue;
        }
        let poses: Vec<Pose> = mine
            .iter()
            .flat_map(|&i| {
                [-scale, scale]
                    .into_iter()
                    .flat_map(move |s| path(&grasps[i].pose, camera, s))
            })
            .collect();
        let results: Vec<PoseResult> = with_prepass_views(prepared, |prepared, views| {
            score_list(prepared, views, scorer, poses, clearance)
        })?
        .into_iter()
        .map(|(_, r)| r)
        .collect();
        for (n, &i) in mine.iter().enumerate() {
            let near = &results[2 * n * steps..(2 * n + 1) * steps];
            let far = &results[(2 * n + 1) * steps..(2 * n + 2) * steps];
            scores[i] = (scores[i] + held(stop(near)) + held(stop(far))) / 3.0;
        }
    }
    Ok(scores)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A result told apart from the others by its width.
    fn result(status: Status, width: f32) -> PoseResult {
        PoseResult {
            status,
            width,
            ..Default::default()
        }
    }

    #[test]
    fn the_hand_stops_before_its_first_contact() {
        let ok = |p| result(Status::Ok, p);
        let hit = result(Status::Collision, 0.0);
        let empty = result(Status::Empty, 0.0);
        // Free all the way: the pose itself.
        assert_eq!(stop(&[empty, empty, ok(0.7)]).unwrap().width, 0.7);
        // A contact on the way in stops it before, though the pose itself is free.
        assert_eq!(stop(&[empty, ok(0.4), hit, ok(0.9)]).unwrap().width, 0.4);
        // Unseen space stops it too; blocked where it starts: nothing.
        let unseen = result(Status::Occluded, 0.0);
        assert_eq!(
            stop(&[empty, unseen, ok(0.9)]).unwrap().status,
            Status::Empty
        );
        assert!(stop(&[hit, ok(0.9)]).is_none());
    }

    #[test]
    fn the_path_runs_along_the_ray_then_the_approach() {
        let pose = Pose {
            origin: Vec3::new(0.0, 0.0, 0.5),
            rotation: glam::Quat::IDENTITY,
        };
        let camera = Vec3::ZERO;
        let p = path(&pose, camera, 0.02);
        assert_eq!(p.len(), BACK_STEPS + 1);
        // The last pose is the wrist 2 % farther along the ray; the first 5 cm back.
        assert!((p[BACK_STEPS].origin - Vec3::new(0.0, 0.0, 0.51)).length() < 1e-6);
        assert!((p[0].origin - Vec3::new(0.0, 0.0, 0.46)).length() < 1e-6);
    }
}
