//! SPEC §5 on two contacts: the Rust half of the scoring logic (its WGSL twin is
//! `measures` in `shaders/score.wgsl`).

use glam::Vec3;

use super::hold::{holding, HoldDerived};
use super::{PoseResult, ScoreParams, Status};
use crate::poses::Frame;

/// `mu_min` when a contact line is perpendicular to a normal (tan 90°).
pub const MU_MIN_CAP: f32 = 1e6;

/// The values SPEC §5's measures derive from the parameters, computed here once for both
/// twins: the CPU's [`measures`] and the GPU's `Params` (`score::gpu::GpuParams`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derived {
    /// The friction angle `atan μ`.
    pub friction: f32,
    /// `W_f / 2`, SDW's scale.
    pub half_finger_width: f32,
    /// `L / 2`, SDL's scale.
    pub half_feature: f32,
}

impl Derived {
    /// The derived values of `params`.
    pub fn new(params: &ScoreParams) -> Self {
        Derived {
            friction: params.mu.atan(),
            half_finger_width: params.gripper.pad().width / 2.0,
            half_feature: params.largest_feature / 2.0,
        }
    }
}

/// The angle between the line `u` and the normal line `n` (both unit), in [0, π/2], and
/// its tangent: `atan2(|u × n|, |u · n|)` is exact where `acos(|u · n|)` loses digits.
pub fn line_angle(u: Vec3, n: Vec3) -> (f32, f32) {
    let along = u.dot(n).abs();
    let across = u.cross(n).length();
    let tangent = if along * MU_MIN_CAP > across {
        across / along
    } else {
        MU_MIN_CAP
    };
    (across.atan2(along), tangent)
}

/// The measures of the contacts `p_i, n_i` ("+") and `p_j, n_j` ("−") of the pose `frame`;
/// `width = x_max − x_min`. SPEC §5's, then §16's holding features and `p_hold`.
pub fn measures(
    params: &ScoreParams,
    frame: &Frame,
    width: f32,
    p_i: Vec3,
    n_i: Vec3,
    p_j: Vec3,
    n_j: Vec3,
) -> PoseResult {
    let line = p_j - p_i;
    let dist = line.length();
    let u = line / dist;
    let Derived {
        friction,
        half_finger_width: half_w,
        half_feature: half_l,
    } = Derived::new(params);
    let (theta1, tan1) = line_angle(u, n_i);
    let (theta2, tan2) = line_angle(u, n_j);
    let theta = theta1.max(theta2);
    let fca = if theta < friction {
        (friction - theta) / friction
    } else {
        0.0
    };
    let sd = (params.com - p_i).cross(params.com - p_j).length() / dist;
    let sdw = if sd <= half_w {
        (half_w - sd) / half_w
    } else {
        0.0
    };
    let sdl = if sd <= half_l {
        (half_l - sd) / half_l
    } else {
        0.0
    };
    let pao = frame.b.dot(params.peduncle).abs().min(1.0);
    let q_fs = if fca > 0.0 && sdl > 0.0 {
        0.5 * fca + 0.5 * sdl
    } else {
        0.0
    };
    let q_fsp = if sdw > 0.0 && fca > 0.0 && pao > 0.0 {
        (sdw + fca + pao) / 3.0
    } else {
        0.0
    };
    let q_fw = if fca > 0.0 && sdw > 0.0 {
        0.5 * fca + 0.5 * sdw
    } else {
        0.0
    };
    let mu_min = tan1.max(tan2);
    let hold = holding(
        params.com,
        &params.hold,
        &HoldDerived::new(params.mu, &params.gripper, &params.hold),
        frame,
        p_i,
        n_i,
        p_j,
        n_j,
        [mu_min, fca, sd, width],
    );
    PoseResult {
        status: Status::Ok,
        width,
        p1: p_i,
        n1: n_i,
        p2: p_j,
        n2: n_j,
        theta1,
        theta2,
        fca,
        sd,
        sdw,
        sdl,
        pao,
        q_fs,
        q_fsp,
        fc: if theta <= friction { 1.0 } else { 0.0 },
        mu_min,
        q_fw,
        robust: Default::default(),
        hold,
        work: Default::default(),
    }
}
