//! The structs `shaders/score.wgsl` shares with Rust, byte for byte (their layouts are
//! checked against the shader through naga by `tests/shaders.rs`), its constants, and the
//! decoding of a result.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::error::{Error, Result};
#[cfg(doc)]
use crate::score::hold::HoldDerived;
use crate::score::hold::{Hold, HoldTerm, MAX_HOLD_TERMS};
use crate::score::robust::Robust;
use crate::score::scene::Node;
use crate::score::{PoseResult, Status, Work};

/// Per-run parameters. WGSL twin: `Params` in `shaders/score.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuParams {
    /// `h = opening / 2`.
    pub h: f32,
    /// `h + T_f`.
    pub outer: f32,
    /// `W_f / 2`.
    pub half_finger_width: f32,
    /// `W_p / 2`.
    pub half_palm_width: f32,
    /// Where the closing region ends along z: `L_f`, or a pad's `z0 + length`.
    pub length: f32,
    /// `D_p`.
    pub palm_depth: f32,
    /// Friction angle `atan μ`.
    pub friction: f32,
    /// Contact depth δ.
    pub depth: f32,
    /// Centre of mass.
    pub com: [f32; 3],
    /// `L / 2`.
    pub half_feature: f32,
    /// Peduncle axis.
    pub peduncle: [f32; 3],
    /// Poses in the current batch.
    pub pose_count: u32,
    /// Cameras in the scene (0: the cloud is complete).
    pub camera_count: u32,
    /// Occlusion margin ε.
    pub margin: f32,
    /// 1 for `--occlusion strict`.
    pub strict: u32,
    /// Noise samples per pose `S` (0 without pose noise). A batch of `P` poses holds
    /// `P·(S + 1)` slots: the poses themselves, then each pose's `S` samples in turn.
    pub samples: u32,
    /// Where the closing region starts along z (0 for the jaw, a pad's `z0`).
    pub z0: f32,
    /// Boxes of a box gripper (SPEC §14) in the `hand` binding; 0: SPEC §2's jaw.
    pub box_count: u32,
    /// 1 when the scene has a support plane (SPEC §15).
    pub has_plane: u32,
    /// Padding.
    pub _pad: u32,
    /// The plane `[a, b, c, d]` (unit normal towards the free side).
    pub plane: [f32; 4],
    /// Gravity's direction `ĝ` (SPEC §16).
    pub gravity: [f32; 3],
    /// The hold model's intercept.
    pub hold_bias: f32,
    /// `2 μ F / (m g)` ([`HoldDerived`]).
    pub grip_ratio: f32,
    /// `m g / (μ F W)`.
    pub torque_scale: f32,
    /// The fingertips along the approach: the pad's `z0 + length`.
    pub tips: f32,
    /// The hold model's terms in use.
    pub hold_terms: u32,
    /// The hold model's terms (the first `hold_terms`).
    pub terms: [GpuHoldTerm; MAX_HOLD_TERMS],
}

/// One term of the hold model ([`HoldTerm`]). WGSL twin: `HoldTerm`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuHoldTerm {
    /// Index into `MODEL_FEATURES`.
    pub feature: u32,
    /// Index into `TRANSFORMS`.
    pub transform: u32,
    /// Added after clamping.
    pub offset: f32,
    /// Lower clamp.
    pub lo: f32,
    /// Upper clamp.
    pub hi: f32,
    /// Standardisation's mean.
    pub mean: f32,
    /// Standardisation's scale.
    pub scale: f32,
    /// Weight.
    pub weight: f32,
}

impl GpuHoldTerm {
    /// The GPU's copy of `t`.
    pub fn new(t: &HoldTerm) -> Self {
        GpuHoldTerm {
            feature: t.feature as u32,
            transform: t.transform as u32,
            offset: t.offset,
            lo: t.min,
            hi: t.max,
            mean: t.mean,
            scale: t.scale,
            weight: t.weight,
        }
    }
}

/// One dispatch's tree and range of blocks (a [`Tree`](crate::score::scene::Tree)). WGSL twin: `Chunk`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuChunk {
    /// First block.
    pub block_begin: u32,
    /// One past the last block.
    pub block_end: u32,
    /// 1 for the first chunk, which resets the pose states.
    pub first: u32,
    /// The tree's root node.
    pub root: u32,
}

/// A node of the hierarchy (a [`Node`]). WGSL twin: `Node`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuNode {
    /// Bounding sphere centre.
    pub center: [f32; 3],
    /// Bounding sphere radius.
    pub radius: f32,
    /// Second child (0 for a leaf).
    pub right: u32,
    /// The node after this node's subtree.
    pub skip: u32,
    /// First block.
    pub block: u32,
    /// Blocks under the node (1: a leaf).
    pub blocks: u32,
    /// Points under the node.
    pub points: u32,
    /// 0 for object points, 1 for obstacle points.
    pub kind: u32,
    /// Padding to 48 bytes.
    pub _pad: [u32; 2],
}

impl GpuNode {
    pub(super) fn new(n: &Node) -> Self {
        GpuNode {
            center: n.center.to_array(),
            radius: n.radius,
            right: n.right,
            skip: n.skip,
            block: n.block,
            blocks: n.blocks,
            points: n.points,
            kind: n.kind,
            _pad: [0; 2],
        }
    }
}

/// A pose frame; each axis carries `axis · origin` in its last component. WGSL twin: `PoseFrame`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuPose {
    /// Closing axis `c`, `c · o`.
    pub c: [f32; 4],
    /// `b = a × c`, `b · o`.
    pub b: [f32; 4],
    /// Approach `a`, `a · o`.
    pub a: [f32; 4],
}

/// A pose's running sums across chunks. WGSL twin: `State`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuState {
    /// A collision was seen.
    pub hit: u32,
    /// Closing-region points.
    pub count: u32,
    /// Largest closing-region `q_x`.
    pub x_max: f32,
    /// Smallest closing-region `q_x`.
    pub x_min: f32,
    /// Sum of patch+ positions.
    pub sum_p1: [f32; 3],
    /// Points in patch+.
    pub count1: u32,
    /// Sum of flipped patch+ normals.
    pub sum_n1: [f32; 3],
    /// 1 when the pose reaches unseen space.
    pub occluded: u32,
    /// Sum of patch− positions.
    pub sum_p2: [f32; 3],
    /// Points in patch−.
    pub count2: u32,
    /// Sum of flipped patch− normals.
    pub sum_n2: [f32; 3],
    /// Pairs classified by `extremes`.
    pub pairs: u32,
    /// Nodes tested by `extremes` and `patches`.
    pub nodes: u32,
    /// Pairs re-read by `patches`.
    pub patch_pairs: u32,
    /// Padding to 96 bytes.
    pub _pad: [u32; 2],
}

/// A pose's result. WGSL twin: `PoseResult`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuResult {
    /// "+" contact.
    pub p1: [f32; 3],
    /// 0 ok, 1 collision, 2 empty, 3 degenerate, 4 occluded.
    pub status: u32,
    /// "+" normal.
    pub n1: [f32; 3],
    /// `x_max − x_min`.
    pub width: f32,
    /// "−" contact.
    pub p2: [f32; 3],
    /// θ_i.
    pub theta1: f32,
    /// "−" normal.
    pub n2: [f32; 3],
    /// θ_j.
    pub theta2: f32,
    /// FCA.
    pub fca: f32,
    /// SD.
    pub sd: f32,
    /// SDW.
    pub sdw: f32,
    /// SDL.
    pub sdl: f32,
    /// PAO.
    pub pao: f32,
    /// Q_FS.
    pub q_fs: f32,
    /// Q_FSP.
    pub q_fsp: f32,
    /// fc.
    pub fc: f32,
    /// mu_min.
    pub mu_min: f32,
    /// q_fw.
    pub q_fw: f32,
    /// p_ok (written by `reduce` into a pose's own slot).
    pub p_ok: f32,
    /// p_fc.
    pub p_fc: f32,
    /// fca_mean.
    pub fca_mean: f32,
    /// q_fs_mean.
    pub q_fs_mean: f32,
    /// q_fsp_mean.
    pub q_fsp_mean: f32,
    /// tau_g (SPEC §16).
    pub tau_g: f32,
    /// grip_ratio.
    pub grip_ratio: f32,
    /// tip_depth.
    pub tip_depth: f32,
    /// opposition.
    pub opposition: f32,
    /// torque_ratio.
    pub torque_ratio: f32,
    /// p_hold.
    pub p_hold: f32,
    /// Pairs classified by `extremes` (with noise: the pose's and its samples', saturating).
    pub pairs: u32,
    /// Nodes tested.
    pub nodes: u32,
    /// Pairs re-read by `patches`.
    pub patch_pairs: u32,
    /// Evaluations: the pose and its samples.
    pub evaluations: u32,
    /// Padding to 176 bytes.
    pub _pad: [u32; 3],
}

/// Invocations per workgroup of every compute entry point of `score.wgsl`.
pub const WORKGROUP_SIZE: u32 = 64;

/// The status codes `score.wgsl` writes (its `STATUS_*` constants). `unreachable` is never
/// written by the GPU: the reach cone is decided before scoring.
pub const STATUS_CODES: [(Status, u32); 5] = [
    (Status::Ok, 0),
    (Status::Collision, 1),
    (Status::Empty, 2),
    (Status::Degenerate, 3),
    (Status::Occluded, 4),
];

impl GpuResult {
    pub(super) fn to_result(self) -> Result<PoseResult> {
        let status = STATUS_CODES
            .iter()
            .find(|(_, code)| *code == self.status)
            .map(|(s, _)| *s)
            .ok_or_else(|| {
                Error::Gpu(format!(
                    "the scorer wrote an unknown status code {} (a shader and its Rust twin disagree)",
                    self.status
                ))
            })?;
        let work = Work {
            evaluations: self.evaluations as u64,
            pairs: self.pairs as u64,
            nodes: self.nodes as u64,
            patch_pairs: self.patch_pairs as u64,
        };
        let robust = Robust {
            p_ok: self.p_ok,
            p_fc: self.p_fc,
            fca_mean: self.fca_mean,
            q_fs_mean: self.q_fs_mean,
            q_fsp_mean: self.q_fsp_mean,
        };
        if status != Status::Ok {
            return Ok(PoseResult {
                status,
                robust,
                work,
                ..Default::default()
            });
        }
        Ok(PoseResult {
            status,
            width: self.width,
            p1: Vec3::from(self.p1),
            n1: Vec3::from(self.n1),
            p2: Vec3::from(self.p2),
            n2: Vec3::from(self.n2),
            theta1: self.theta1,
            theta2: self.theta2,
            fca: self.fca,
            sd: self.sd,
            sdw: self.sdw,
            sdl: self.sdl,
            pao: self.pao,
            q_fs: self.q_fs,
            q_fsp: self.q_fsp,
            fc: self.fc,
            mu_min: self.mu_min,
            q_fw: self.q_fw,
            robust,
            hold: Hold {
                tau_g: self.tau_g,
                grip_ratio: self.grip_ratio,
                tip_depth: self.tip_depth,
                opposition: self.opposition,
                torque_ratio: self.torque_ratio,
                p_hold: self.p_hold,
            },
            work,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_status_code_decodes_and_an_unknown_one_is_an_error() {
        for (status, code) in STATUS_CODES {
            let r = GpuResult {
                status: code,
                ..Zeroable::zeroed()
            };
            assert_eq!(r.to_result().unwrap().status, status);
        }
        let unknown = GpuResult {
            status: 7,
            ..Zeroable::zeroed()
        };
        let e = unknown.to_result().unwrap_err().to_string();
        assert!(e.contains("unknown status code 7"), "{e}");
    }
}
