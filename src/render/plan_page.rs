//! A plan as one self-contained interactive HTML page (`graspmap view PLAN_DIR`): three.js
//! (vendored, inlined, as on a map's page) draws the view's points by segment and each of
//! the plan's grasps as the gripper's boxes at its pose; a grasp clicked, in the scene or
//! in the list, shows its `plan.csv` row. The data travel in the page packed as a map
//! page's do; no request leaves it.

use glam::Vec3;
use serde_json::json;

use super::colormap::lut_index;
use super::page::{carry_rows, fill_template, strided, Blob};
use super::plan::{hand_local, segment_color, PlanPicture};
use super::view::to_byte;
use crate::error::Result;
use crate::map::table::Table;

/// The most points a plan's page draws (evenly strided beyond).
pub const MAX_POINTS: usize = 120_000;

const TEMPLATE: &str = include_str!("../../viewer/plan.html");
const APP: &str = include_str!("../../viewer/plan.js");

/// What a plan's page shows: the plan's picture inputs (points, segments, grasps, gripper,
/// camera, the table's up), its `plan.csv` rows and where the plan is.
pub struct PlanPage<'a> {
    /// The view, its segments and the grasps, as the plan's pictures draw them.
    pub picture: &'a PlanPicture<'a>,
    /// `plan.csv`'s columns, a row per grasp in rank order.
    pub table: &'a Table,
    /// The plan's folder (for the caption).
    pub source: &'a std::path::Path,
}

/// The page's HTML.
pub fn plan_page_html(input: &PlanPage<'_>) -> Result<String> {
    let plan = input.picture;
    let mut blob = Blob::default();
    let keep = strided(plan.points.len(), MAX_POINTS);
    let points: Vec<f32> = keep
        .iter()
        .flat_map(|&i| plan.points[i].to_array())
        .collect();
    blob.f32("points", &points);
    let colors: Vec<u8> = keep
        .iter()
        .flat_map(|&i| segment_color(plan.segments[i]).map(to_byte))
        .collect();
    blob.u8("colors", &colors);
    // Each grasp: its boxes in the gripper's frame with the fingers at its width (the page
    // places them at the row's pose), and its colour.
    let lut = super::Colormap::Viridis.table();
    let mut hands = Vec::new();
    let mut boxes = Vec::new();
    let mut grasp_colors = Vec::new();
    for g in plan.grasps {
        let hand = hand_local(plan.gripper, g.width);
        boxes.push(hand.len() as u32);
        hands.extend(hand.iter().flatten().flat_map(|c| c.to_array()));
        grasp_colors.extend(lut[lut_index(g.value)].map(to_byte));
    }
    blob.f32("hands", &hands);
    blob.u32("boxes", &boxes);
    blob.u8("grasp_colors", &grasp_colors);
    let rows: Vec<usize> = (0..input.table.rows()).collect();
    let columns = carry_rows(&mut blob, input.table, &rows);
    let objects: Vec<Vec3> = plan
        .points
        .iter()
        .zip(plan.segments)
        .filter(|(_, &s)| s != super::plan::TABLE && s != super::plan::UNSEGMENTED)
        .map(|(p, _)| *p)
        .collect();
    let (lo, hi) = crate::cloud::bounds(if objects.is_empty() {
        plan.points
    } else {
        &objects
    });
    let center = (lo + hi) / 2.0;
    let extent = (hi - lo).length().max(0.05);
    let up = plan.up.try_normalize().unwrap_or(Vec3::Z);
    let camera = plan
        .camera
        .unwrap_or(center + (up + up.any_orthonormal_vector()).normalize() * 4.0 * extent);
    // Each point a square as wide as the pictures' discs: twice their median radius.
    let kept: Vec<Vec3> = keep.iter().map(|&i| plan.points[i]).collect();
    let cells = crate::cloud::cells::Cells::new(&kept, crate::cloud::cells::Cells::side_for(&kept));
    let mut radii = cells.cell_kth_distances(super::scene::SPLAT_NEIGHBOUR);
    radii.sort_unstable_by(f32::total_cmp);
    let point_size = 1.5 * radii.get(radii.len() / 2).copied().unwrap_or(0.002);
    let meta = json!({
        "title": plan.title,
        "source": input.source.display().to_string(),
        "measure": plan.measure,
        "center": center.to_array(),
        "extent": extent,
        "camera": camera.to_array(),
        "up": up.to_array(),
        "points": keep.len(),
        "points_total": plan.points.len(),
        "point_size": point_size,
        "grasps": plan.grasps.len(),
        "columns": columns,
        "box_triangles": super::glb::BOX_TRIANGLES,
        "box_edges": super::EDGES,
        "arrays": blob.arrays,
        "generator": concat!("graspmap ", env!("CARGO_PKG_VERSION")),
    });
    Ok(fill_template(TEMPLATE, APP, &meta, &blob.bytes))
}

/// Writes the page of `input` to `path` (through a temporary file renamed into place).
pub fn write_plan_page(path: &std::path::Path, input: &PlanPage<'_>) -> Result<()> {
    crate::base::files::write_atomic(path, plan_page_html(input)?.as_bytes())
}
