//! The best grasps of a map: ranked, optionally thinned by non-maximum suppression, and
//! exported for planners (CSV, JSON, graspnet-style `.npy`, 4 × 4 pose matrices).

use std::path::Path;

use glam::{Mat3, Vec3};

use crate::error::{Error, Result};
use crate::map::folder::MapTable;
use crate::map::table::{Column, Table};

pub use crate::map::folder::{best, BestOptions, SUPPRESSION_ANGLE_DEG};

/// Appends the pose columns of `best.csv` and `plan.csv` (`px..qw`, the approach `ax..az`
/// and the closing axis `cx..cz`) of `poses`.
pub(crate) fn push_pose_columns(csv: &mut Table, poses: &[crate::poses::Pose]) {
    let frames: Vec<crate::poses::Frame> = poses.iter().map(|p| p.frame()).collect();
    let figures: [(&str, &dyn Fn(usize) -> f32); 13] = [
        ("px", &|i| poses[i].origin.x),
        ("py", &|i| poses[i].origin.y),
        ("pz", &|i| poses[i].origin.z),
        ("qx", &|i| poses[i].rotation.x),
        ("qy", &|i| poses[i].rotation.y),
        ("qz", &|i| poses[i].rotation.z),
        ("qw", &|i| poses[i].rotation.w),
        ("ax", &|i| frames[i].a.x),
        ("ay", &|i| frames[i].a.y),
        ("az", &|i| frames[i].a.z),
        ("cx", &|i| frames[i].c.x),
        ("cy", &|i| frames[i].c.y),
        ("cz", &|i| frames[i].c.z),
    ];
    for (name, get) in figures {
        csv.push(name, Column::Float((0..poses.len()).map(get).collect()));
    }
}

/// Gripper dimensions `best` needs from `map.json`: how far the pads reach along the
/// approach (the jaw's finger length, a pad's `z0 + length`) and their width.
fn finger_dims(map_dir: &Path) -> (f32, f32) {
    let pad = std::fs::read_to_string(map_dir.join("map.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|j| serde_json::from_value::<crate::Gripper>(j["gripper"].clone()).ok())
        .unwrap_or_default()
        .pad();
    (pad.z0 + pad.length, pad.width)
}

/// graspnet's grasp depth (metres): the fingertips reach this far past the grasp point.
pub const GRASPNET_DEPTH: f32 = 0.02;

/// A grasp's graspnet-style row (score, width, height, depth, the 3 × 3 rotation with x the
/// approach and y the closing axis, the translation `GRASPNET_DEPTH` short of the fingertips,
/// the object id) and its 4 × 4 pose matrix, row by row. `reach` is how far the fingertips
/// lie past the origin along the approach, `finger_width` the pads' width.
pub(crate) fn exported(
    pose: &crate::poses::Pose,
    f: &crate::poses::Frame,
    score: f32,
    width: f32,
    reach: f32,
    finger_width: f32,
    object_id: f32,
) -> ([f32; 17], [f32; 16]) {
    let o = pose.origin;
    let mut g = [0.0f32; 17];
    g[..4].copy_from_slice(&[score, width, finger_width, GRASPNET_DEPTH]);
    let r = Mat3::from_cols(f.a, f.c, f.a.cross(f.c));
    for row in 0..3 {
        g[4 + 3 * row..7 + 3 * row].copy_from_slice(&r.row(row).to_array());
    }
    let t: Vec3 = o + f.a * (reach - GRASPNET_DEPTH);
    g[13..16].copy_from_slice(&t.to_array());
    g[16] = object_id;
    let m = Mat3::from_cols(f.c, f.b, f.a);
    let mut h = [0.0f32; 16];
    for row in 0..3 {
        h[4 * row..4 * row + 3].copy_from_slice(&m.row(row).to_array());
        h[4 * row + 3] = o[row];
    }
    h[15] = 1.0;
    (g, h)
}

/// Writes `best.csv`, `best.json`, `best_graspnet.npy` (K × 17) and `best_poses.npy`
/// (K × 4 × 4) for the chosen rows into `out`.
pub fn write_best(
    table: &MapTable,
    rows: &[usize],
    options: &BestOptions,
    map_dir: &Path,
    out: &Path,
    object_id: f32,
) -> Result<()> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let figures = [
        "width", "fca", "sd", "sdw", "sdl", "pao", "q_fs", "q_fsp", "q_fw", "mu_min",
    ];
    let measures: Vec<(&str, &[f32])> = figures
        .iter()
        .filter_map(|m| table.column(m).ok().map(|c| (*m, c)))
        .collect();
    let score = table.column(&options.measure)?;
    let (finger_length, finger_width) = finger_dims(map_dir);
    let mut csv = Table::default();
    csv.push("rank", Column::Int((0..rows.len() as i64).collect()));
    csv.push(
        "pose",
        Column::Int(rows.iter().map(|&i| i as i64).collect()),
    );
    let figure = |get: &dyn Fn(usize) -> f32| Column::Float(rows.iter().map(|&i| get(i)).collect());
    let chosen: Vec<crate::poses::Pose> = rows.iter().map(|&i| table.poses[i]).collect();
    push_pose_columns(&mut csv, &chosen);
    csv.push("score", figure(&|i| score[i]));
    for (m, col) in &measures {
        csv.push(*m, figure(&|i| col[i]));
    }
    let mut json = Vec::new();
    let (mut graspnet, mut matrices) = (
        Vec::with_capacity(rows.len() * 17),
        Vec::with_capacity(rows.len() * 16),
    );
    for (rank, &i) in rows.iter().enumerate() {
        let pose = &table.poses[i];
        let f = pose.frame();
        let (o, q) = (pose.origin, pose.rotation);
        let mut entry = serde_json::json!({
            "rank": rank, "pose": i, "score": score[i],
            "position": o.to_array(), "quaternion_xyzw": [q.x, q.y, q.z, q.w],
            "approach": f.a.to_array(), "closing": f.c.to_array(),
        });
        for (m, col) in &measures {
            entry[*m] = serde_json::json!(col[i]);
        }
        json.push(entry);
        let width = measures
            .iter()
            .find(|(m, _)| *m == "width")
            .map(|(_, c)| c[i])
            .unwrap_or(0.0);
        let (row17, row16) = exported(
            pose,
            &f,
            score[i],
            width,
            finger_length,
            finger_width,
            object_id,
        );
        graspnet.extend_from_slice(&row17);
        matrices.extend_from_slice(&row16);
    }
    crate::base::files::write_atomic(&out.join("best.csv"), csv.to_csv().as_bytes())?;
    let doc = serde_json::json!({"measure": options.measure, "top": options.top, "min_distance": options.min_distance, "grasps": json});
    crate::base::files::write_atomic(
        &out.join("best.json"),
        serde_json::to_string_pretty(&doc).expect("json").as_bytes(),
    )?;
    super::npy::write_f32(&out.join("best_graspnet.npy"), &[rows.len(), 17], &graspnet)?;
    super::npy::write_f32(&out.join("best_poses.npy"), &[rows.len(), 4, 4], &matrices)
}
