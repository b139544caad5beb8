//! Pictures of a plan (`plan.png`, `plan_side.png`): the view's points seen from its camera
//! (or from the side), each segment its own colour and the table grey, and the best grasps
//! drawn as the gripper's own boxes (SPEC §14) at their poses with the fingers closed to
//! each grasp's width, coloured by their score and numbered by rank, with a colour bar.
//! The same [`Layers`] go to the GPU render pipeline or its CPU twin, as a map's do.

use glam::Vec3;

use super::colormap::lut_index;
use super::view::{to_byte, GpuView, Layers, Triangle};
use super::{blit, cpu, draw_bar, engine, layout, text, Engine, Picture, Rect};
use crate::cloud::cells::Cells;
use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::poses::Pose;
use crate::score::Backend;

/// A point's segment when it is the table's (`segments` of [`PlanPicture`]).
pub const TABLE: u32 = 0;
/// A point's segment when segmentation left it out (a cluster too small, say).
pub const UNSEGMENTED: u32 = u32::MAX;
/// The table's colour.
pub const TABLE_COLOR: [f32; 3] = [0.62, 0.62, 0.62];
/// The colour of points in no segment.
pub const UNSEGMENTED_COLOR: [f32; 3] = [0.82, 0.82, 0.82];

/// Object `k`'s colour (k ≥ 1): Tableau's ten, grey left out, in turn.
pub fn segment_color(segment: u32) -> [f32; 3] {
    match segment {
        TABLE => TABLE_COLOR,
        UNSEGMENTED => UNSEGMENTED_COLOR,
        k => {
            const PALETTE: [usize; 9] = [0, 1, 2, 3, 4, 5, 6, 8, 9];
            let c = colorous::TABLEAU10[PALETTE[(k as usize - 1) % PALETTE.len()]];
            [c.r as f32 / 255.0, c.g as f32 / 255.0, c.b as f32 / 255.0]
        }
    }
}

/// One grasp to draw: its wrist pose, the width its fingers close to, and its score in
/// [0, 1] (its colour).
#[derive(Clone, Copy, Debug)]
pub struct DrawnGrasp {
    /// The wrist pose.
    pub pose: Pose,
    /// The fingers' inner faces this far apart (the grasp's `width`; the gripper's opening
    /// when it is 0).
    pub width: f32,
    /// Its score, in [0, 1].
    pub value: f32,
}

/// What a plan's picture shows.
#[derive(Clone, Debug)]
pub struct PlanPicture<'a> {
    /// The view's points.
    pub points: &'a [Vec3],
    /// Their normals (shading only).
    pub normals: std::borrow::Cow<'a, [Vec3]>,
    /// Each point's segment: [`TABLE`], an object `k ≥ 1`, or [`UNSEGMENTED`].
    pub segments: &'a [u32],
    /// The grasps, best first.
    pub grasps: &'a [DrawnGrasp],
    /// The gripper.
    pub gripper: &'a Gripper,
    /// Where the view's camera stood; `None`: from 35° above the table.
    pub camera: Option<Vec3>,
    /// The table's up direction (its plane's normal), or `+z`.
    pub up: Vec3,
    /// The score's name, for the colour bar.
    pub measure: &'a str,
    /// The title line.
    pub title: &'a str,
}

/// The corners, in the gripper's frame (SPEC §2), of every box of `gripper` with the
/// fingers closed so that the pads' inner faces lie `width` apart (0: open); the palm's
/// boxes do not move, and the "−" finger is the "+" finger's mirror image.
pub fn hand_local(gripper: &Gripper, width: f32) -> Vec<[Vec3; 8]> {
    let b = gripper.boxes();
    let close = if width > 0.0 {
        (b.pad.opening - width.min(b.pad.opening)) as f64 / 2.0
    } else {
        0.0
    };
    let shifted = |x: &crate::gripper::GripperBox, dx: f64| {
        x.corners().map(|c| (c + glam::DVec3::X * dx).as_vec3())
    };
    b.palm
        .iter()
        .map(|x| shifted(x, 0.0))
        .chain(b.finger.iter().map(|x| shifted(x, -close)))
        .chain(b.finger.iter().map(|x| shifted(&x.mirrored(), close)))
        .collect()
}

/// [`hand_local`]'s boxes at `pose`, in the cloud's frame.
pub fn grasp_boxes(gripper: &Gripper, pose: &Pose, width: f32) -> Vec<[Vec3; 8]> {
    let f = pose.frame();
    hand_local(gripper, width)
        .into_iter()
        .map(|corners| corners.map(|c| f.origin + f.c * c.x + f.b * c.y + f.a * c.z))
        .collect()
}

/// A box's 12 triangles (its corners indexed by bits x, y, z), each face lit as a point of
/// `base` colour with the face's normal is.
pub fn box_triangles(corners: &[Vec3; 8], base: [f32; 3], view: &GpuView) -> [Triangle; 12] {
    // Each face: four corners around it.
    const FACES: [[usize; 4]; 6] = [
        [0, 2, 6, 4],
        [1, 5, 7, 3],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 6, 7, 5],
    ];
    let mut out = [Triangle {
        corners: [Vec3::ZERO; 3],
        color: base,
    }; 12];
    for (k, face) in FACES.iter().enumerate() {
        let q = face.map(|i| corners[i]);
        let n = (q[1] - q[0]).cross(q[3] - q[0]).normalize_or_zero();
        let color = view.shade_point(base, n);
        out[2 * k] = Triangle {
            corners: [q[0], q[1], q[2]],
            color,
        };
        out[2 * k + 1] = Triangle {
            corners: [q[0], q[2], q[3]],
            color,
        };
    }
    out
}

/// The pictures of `plan`, `size` pixels each: from its camera, and from the side (a
/// quarter turn about the table's up direction, 15° above it); drawn by `backend`'s engine
/// (a GPU adapter, or the CPU twin).
pub fn draw_plan(
    plan: &PlanPicture<'_>,
    size: (u32, u32),
    backend: Backend,
    adapter: Option<&str>,
) -> Result<[Picture; 2]> {
    let engine = engine(backend, adapter)?;
    // Each point's disc as a map picture's ([`super::scene::splat_radii`]), from the spacing
    // at its cell's first point: a view's hundred thousand points in a few milliseconds.
    let cells = Cells::new(plan.points, Cells::side_for(plan.points));
    let radii: Vec<f32> = cells
        .cell_kth_distances(super::scene::SPLAT_NEIGHBOUR)
        .into_iter()
        .map(|d| 0.75 * d)
        .collect();
    let (front, side) = match engine {
        // The CPU twin draws one view's points on one thread: the two views side by side.
        Engine::Cpu => rayon::join(
            || draw_view(plan, &radii, false, size, &engine),
            || draw_view(plan, &radii, true, size, &engine),
        ),
        Engine::Gpu(_) => (
            draw_view(plan, &radii, false, size, &engine),
            draw_view(plan, &radii, true, size, &engine),
        ),
    };
    Ok([front?, side?])
}

fn draw_view(
    plan: &PlanPicture<'_>,
    radii: &[f32],
    side: bool,
    size: (u32, u32),
    engine: &Engine,
) -> Result<Picture> {
    let (w, h) = (size.0 as usize, size.1 as usize);
    if w < 200 || h < 150 || w > 16384 || h > 16384 {
        return Err(Error::invalid(
            "size",
            format!("{w}×{h} is outside 200×150 … 16384×16384"),
        ));
    }
    if plan.normals.len() != plan.points.len() || plan.segments.len() != plan.points.len() {
        return Err(Error::invalid(
            "plan picture",
            "points, normals and segments differ in number",
        ));
    }
    let up = plan.up.try_normalize().unwrap_or(Vec3::Z);
    let hands: Vec<Vec<[Vec3; 8]>> = plan
        .grasps
        .iter()
        .map(|g| grasp_boxes(plan.gripper, &g.pose, g.width))
        .collect();
    // The objects framed (the table too when there is no object), with room about them
    // for the gripper's reach: the frame does not depend on the grasps drawn.
    let framed: Vec<Vec3> = plan
        .points
        .iter()
        .zip(plan.segments)
        .filter(|(_, &s)| s != TABLE && s != UNSEGMENTED)
        .map(|(p, _)| *p)
        .collect();
    let framed: &[Vec3] = if framed.is_empty() {
        plan.points
    } else {
        &framed
    };
    let reach = hand_local(plan.gripper, 0.0)
        .iter()
        .flatten()
        .map(|c| c.length())
        .fold(0.0f32, f32::max);
    let (lo, hi) = crate::cloud::bounds(framed);
    let center = (lo + hi) / 2.0;
    let level = |v: Vec3| (v - up * v.dot(up)).try_normalize();
    let toward = plan
        .camera
        .and_then(|c| (c - center).try_normalize())
        .unwrap_or_else(|| {
            let across = level(Vec3::X).or_else(|| level(Vec3::Y)).unwrap_or(Vec3::X);
            (across * 35f32.to_radians().cos() + up * 35f32.to_radians().sin()).normalize()
        });
    let eye = if side {
        let flat = level(toward).unwrap_or_else(|| up.any_orthonormal_vector());
        let across = up.cross(flat);
        (across * 15f32.to_radians().cos() + up * 15f32.to_radians().sin()).normalize()
    } else {
        toward
    };
    let (views, bar) = layout(w, h, 1);
    let rect: Rect = views[0];
    // A frame that holds every framed point as seen from the eye, with a margin.
    let view0 = GpuView::looking(
        center,
        eye,
        up,
        1.0,
        1.0,
        rect.w as u32,
        rect.h as u32,
        [1.0; 3],
    );
    let (right, vup) = (Vec3::from(view0.right), Vec3::from(view0.up));
    let aspect = rect.w as f32 / rect.h as f32;
    let frame = framed
        .iter()
        .map(|p| {
            let o = *p - center;
            (o.dot(vup).abs()).max(o.dot(right).abs() / aspect)
        })
        .fold(0.02f32, f32::max)
        + reach;
    let depth = plan
        .points
        .iter()
        .map(|p| p.distance(center))
        .fold(frame + reach, f32::max)
        * 1.01;
    let background = [1.0; 3];
    let cam = GpuView::looking(
        center,
        eye,
        up,
        frame,
        depth,
        rect.w as u32,
        rect.h as u32,
        background,
    );
    let lut = super::Colormap::Viridis.table();
    let colors: Vec<[f32; 3]> = plan.segments.iter().map(|&s| segment_color(s)).collect();
    let triangles: Vec<Triangle> = hands
        .iter()
        .zip(plan.grasps)
        .flat_map(|(hand, g)| {
            let base = lut[lut_index(g.value)];
            hand.iter()
                .flat_map(move |corners| box_triangles(corners, base, &cam))
        })
        .collect();
    let layers = Layers {
        field: None,
        lut: &lut,
        points: plan.points,
        normals: &plan.normals,
        radii,
        colors: &colors,
        triangles: &triangles,
    };
    let (pixels, engine_name) = match engine {
        Engine::Cpu => (cpu::draw(&cam, &layers), "cpu".to_string()),
        Engine::Gpu(r) => (r.draw(&cam, &layers)?, r.adapter().name.clone()),
    };
    let bg = background.map(to_byte);
    let mut rgba: Vec<u8> = std::iter::repeat_n([bg[0], bg[1], bg[2], 255], w * h)
        .flatten()
        .collect();
    blit(&mut rgba, w, &rect, &pixels);
    // Each grasp's rank at its palm, on a white label.
    for (rank, hand) in hands.iter().enumerate() {
        let palm = hand
            .first()
            .map_or(Vec3::ZERO, |c| c.iter().sum::<Vec3>() / 8.0);
        let (x, y, _) = cam.project(palm);
        let label = format!("{}", rank + 1);
        let (tw, th) = (text::text_width(&label, 2) + 4, 18);
        let (x, y) = (
            x.round() as i64 - tw as i64 / 2,
            y.round() as i64 - th as i64 - 6,
        );
        if x < 0 || y < 0 || x as usize + tw >= rect.w || y as usize + th >= rect.h {
            continue;
        }
        let (x, y) = (rect.x + x as usize, rect.y + y as usize);
        for yy in y..y + th {
            for xx in x..x + tw {
                let i = (yy * w + xx) * 4;
                rgba[i..i + 3].copy_from_slice(&[255, 255, 255]);
            }
        }
        text::draw_text(&mut rgba, w, x + 3, y + 2, &label, 2, [20, 20, 20]);
    }
    draw_bar(&mut rgba, w, &bar, &lut, plan.measure);
    text::draw_text(&mut rgba, w, 10, 8, plan.title, 2, [20, 20, 20]);
    Ok(Picture {
        rgba,
        width: w,
        height: h,
        views,
        bar,
        engine: engine_name,
    })
}

/// Writes `plan` as `.glb` (glTF 2.0): the view's points (node `points`, each its segment's
/// colour) and one mesh per grasp, best first (nodes `grasp_0`, `grasp_1`, …): the gripper's
/// boxes in the gripper's frame with the fingers at the grasp's width, coloured by its
/// score, the node's transform its wrist pose (`px … qw` of `plan.csv`).
pub fn export_plan_glb(path: &std::path::Path, plan: &PlanPicture<'_>) -> Result<()> {
    use super::glb::{container, layout, Part, BOX_TRIANGLES};
    let lut = super::Colormap::Viridis.table();
    let mut parts = vec![Part {
        name: "points".into(),
        positions: plan.points.to_vec(),
        colors: Some(
            plan.segments
                .iter()
                .map(|&s| {
                    let c = segment_color(s).map(to_byte);
                    [c[0], c[1], c[2], 255]
                })
                .collect(),
        ),
        triangles: None,
        material: None,
        transform: None,
    }];
    for (rank, g) in plan.grasps.iter().enumerate() {
        let hand = hand_local(plan.gripper, g.width);
        let c = lut[lut_index(g.value)];
        let q = g.pose.rotation;
        parts.push(Part {
            name: format!("grasp_{rank}"),
            positions: hand.iter().flatten().copied().collect(),
            colors: None,
            triangles: Some(
                (0..hand.len() as u32)
                    .flat_map(|b| BOX_TRIANGLES.map(|t| t.map(|k| 8 * b + k)))
                    .collect(),
            ),
            material: Some([c[0], c[1], c[2], 1.0]),
            transform: Some((g.pose.origin.to_array(), [q.x, q.y, q.z, q.w])),
        });
    }
    let (doc, bin) = layout(&parts);
    crate::base::files::write_atomic(path, &container(&doc, &bin))
}
