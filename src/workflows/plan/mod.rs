//! Online planning in a scene (SPEC §15): segment the view into a support plane and objects,
//! map each object coarsely (approach until contact), refine about its best poses, and
//! return the best grasps across all objects.

mod files;
mod object;
mod rank;
mod shift;

use std::time::Instant;

use glam::{Quat, Vec3};
use serde::Serialize;

use crate::base::rng::SplitMix64;
use crate::cloud::plane::Plane;
use crate::cloud::segment::{segment_labels, segment_plane, SegmentOptions, Segments};
use crate::cloud::Cloud;
use crate::error::{Error, Result};
use crate::map::pipeline::{prepare_parts, Inputs};
use crate::poses::{Directions, Pose};
use crate::score::cpu::certainly_not_ok;
use crate::score::{PoseResult, Scorer, Status};
use crate::views::Views;
pub use files::{
    drawn_grasps, plan_picture, write_plan, write_plan_page, write_plan_pictures, PICTURE_SIZE,
};
use object::{object_cloud, object_normals};
use rank::distinct;
pub use shift::SHIFT_CHECKED;

/// How a scene is split into a plane and objects (SPEC §15).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Segmentation {
    /// RANSAC for the plane, then Euclidean clusters.
    #[default]
    Plane,
    /// The file's `label` field (0 the plane, k > 0 object k).
    Labels,
}

impl crate::base::names::Named for Segmentation {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Segmentation::Plane,
            "plane",
            "RANSAC for the support plane, then Euclidean clusters",
        ),
        (
            Segmentation::Labels,
            "labels",
            "The file's label field: 0 the plane, k > 0 object k",
        ),
    ];
}

/// How `plan` searches.
#[derive(Clone, Debug)]
pub struct PlanOptions {
    /// Plane and clusters, or the file's labels.
    pub segmentation: Segmentation,
    /// The segmentation's tolerances and seed.
    pub segment: SegmentOptions,
    /// The coarse map: directions and rolls.
    pub coarse: (usize, usize),
    /// The coarse map's shell step (approach until contact), metres; the refinement's
    /// approach steps reach as far, so the coarse map need not be finer.
    pub step: f32,
    /// Refinement rounds.
    pub rounds: usize,
    /// Poses refined about per object and round.
    pub keep: usize,
    /// Grasps returned.
    pub top: usize,
    /// The ranking measure (a `map.csv` column; `mu_min` is ranked lowest first).
    pub measure: String,
    /// The contact midpoints of two returned grasps lie at least this far apart (metres;
    /// 0: any grasps, the same contacts at other rolls too).
    pub min_distance: f32,
    /// Every returned grasp keeps the object and its neighbours at least this far (metres)
    /// from the palm face, the fingertips and the open pads
    /// ([`crate::Gripper::with_clearance`]): room for the robot's error and for a shape a
    /// little fuller than its points.
    pub clearance: f32,
    /// The table is an obstacle this much higher (metres): every part of the gripper keeps
    /// at least this far above it, fingertips pointing down `clearance` more (their boxes
    /// are that much longer).
    pub table_clearance: f32,
    /// With `p_hold` as the measure, rank by `logit(p_hold) + support · ln(1 + n)`, `n` the
    /// object's `ok` poses scored (coarse and refined) whose contact midpoint lies within
    /// [`SUPPORT_RADIUS`] of the grasp's and whose approach is within `acos(`[`SUPPORT_COS`]`)`
    /// of its own, itself included: grasps that a few millimetres of error leave `ok` first
    /// (0: by `p_hold` alone, SPEC §15).
    pub support: f32,
    /// How far a depth camera's scale may be off (a fraction; 0: not checked): with a
    /// measure ranked highest first (`p_hold`) and a camera known, the best
    /// [`SHIFT_CHECKED`] grasps are ranked by that measure averaged (0 where not `ok`) over the grasp as planned and as a hand moving in
    /// until it touches would execute it were the view this much nearer or farther.
    pub depth_scale: f32,
    /// Keep every object's points and predicted points in [`Plan::completed`]
    /// (`--completed-out`).
    pub keep_completed: bool,
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            segmentation: Segmentation::Plane,
            segment: SegmentOptions::default(),
            coarse: (256, 8),
            step: 0.02,
            rounds: 2,
            keep: 16,
            top: 5,
            measure: "p_hold".into(),
            min_distance: 0.02,
            clearance: DEFAULT_CLEARANCE,
            table_clearance: DEFAULT_TABLE_CLEARANCE,
            support: 0.0,
            depth_scale: DEFAULT_DEPTH_SCALE,
            keep_completed: false,
        }
    }
}

/// One returned grasp.
#[derive(Clone, Copy, Debug)]
pub struct Grasp {
    /// The object's label (1, 2, … as segmented).
    pub object: usize,
    /// The pose's index among the object's scored poses (coarse first, then each round's).
    pub index: usize,
    /// The pose.
    pub pose: Pose,
    /// Its result.
    pub result: PoseResult,
    /// Its ranking value (the measure, negated for `mu_min`; with [`PlanOptions::support`],
    /// `logit(p_hold) + support · ln(1 + n)`).
    pub score: f32,
    /// Whether a contact lies on a point completion predicted (SPEC §10).
    pub predicted: bool,
    /// The measure averaged over the grasp as planned and as executed with the depth scale
    /// off ([`PlanOptions::depth_scale`]), when that check ran: what it is ranked by, and
    /// `plan.csv`'s `score`.
    pub shifted: Option<f32>,
}

impl Grasp {
    /// `plan.csv`'s `score`: [`Grasp::shifted`] when the depth-scale check ran, else the
    /// measure (`reader`, from [`crate::map::measure_reader`]).
    pub fn score_value(&self, reader: crate::map::Measure) -> f32 {
        self.shifted.unwrap_or_else(|| reader(&self.result))
    }
}

/// What `plan.json` says of an object.
#[derive(Clone, Debug, Serialize)]
pub struct PlanObject {
    /// Its label.
    pub label: usize,
    /// Its points.
    pub points: usize,
    /// The centre of its points (the centre of mass the maps use).
    pub centre: [f32; 3],
    /// Its bounding box's size, metres.
    pub extent: [f32; 3],
    /// The mass its holding measures assume, kg (SPEC §16: `--mass`, else `--density` × the
    /// volume of the hull of its points and their shadow on the plane).
    pub mass_kg: f32,
    /// Where that mass came from.
    pub mass_source: String,
    /// Poses scored for it: every coarse shell's and every refinement's.
    pub poses_scored: usize,
    /// Its `ok` poses.
    pub ok: usize,
    /// How its unseen side was completed (`none`, `box`, `cylinder`, `symmetry`, …).
    pub complete: String,
    /// Points the completion added.
    pub predicted_points: usize,
    /// Seconds the completion took (within the coarse stage).
    pub complete_seconds: f64,
    /// Why nothing was completed, when nothing was (`--complete auto` and no prediction
    /// fits, or no camera or plane).
    pub complete_note: Option<String>,
    /// Every prediction tried, with its fit and why it was not taken (as `map.json`'s
    /// `completion.candidates`).
    pub complete_candidates: Vec<crate::views::complete::Candidate>,
}

/// A plan: the grasps, best first, and what was found and done.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The best grasps across objects.
    pub grasps: Vec<Grasp>,
    /// The objects.
    pub objects: Vec<PlanObject>,
    /// The support plane, when one was found.
    pub plane: Option<Plane>,
    /// Points on the plane.
    pub plane_points: usize,
    /// The table's depth noise its points show, and the plane's band it asked for (metres;
    /// [`Segments`]'s `table_noise` and `plane_band`).
    pub table_noise: (f32, f32),
    /// Seconds per stage: segmentation, coarse maps, refinement.
    pub timings: Vec<(&'static str, f64)>,
    /// Why there is no grasp, when there is none.
    pub note: Option<String>,
    /// Every object's points and the points its completion predicted, as scored, when
    /// [`PlanOptions::keep_completed`] asks.
    pub completed: Option<CompletedObjects>,
    /// Each point of the view's segment: [`TABLE`](crate::render::plan::TABLE), the object
    /// labelled `k ≥ 1`, or [`UNSEGMENTED`](crate::render::plan::UNSEGMENTED).
    pub segments: Vec<u32>,
    /// Where the camera that saw the view stood, when it is known.
    pub camera: Option<Vec3>,
    /// The view's file, and how it was read (`plan.json` records them, so that
    /// `graspmap view` can draw the plan's page from the folder).
    pub view: (std::path::PathBuf, crate::cloud::LoadOptions),
    /// Each object's points (indices into the view) and their normals as the plan used
    /// them (estimated then, when the view had none), for its pictures.
    pub object_normals: Vec<(Vec<usize>, Vec<Vec3>)>,
}

/// A view's objects with their unseen sides predicted (SPEC §10).
#[derive(Clone, Debug, Default)]
pub struct CompletedObjects {
    /// Each object's points, then its predicted points, object after object.
    pub points: Vec<Vec3>,
    /// Their normals.
    pub normals: Vec<Vec3>,
    /// Per point 0 (seen) or 1 (predicted).
    pub labels: Vec<u32>,
    /// Per object, the method used (`none` when nothing fitted).
    pub methods: Vec<String>,
    /// The camera that saw the view.
    pub camera: Vec3,
}

impl CompletedObjects {
    /// Writes the points to `path` (`.ply` or `.pcd`) with their `label` field.
    pub fn write(&self, path: &std::path::Path) -> Result<()> {
        crate::views::complete::write_completed(
            path,
            &self.points,
            &self.normals,
            &self.labels,
            self.camera,
        )
    }
}

/// A view's objects completed (SPEC §10): every object `segments` found, seen by `camera`,
/// completed by `method` on the segments' plane; and per object, every prediction tried.
pub fn complete_objects(
    cloud: &Cloud,
    segments: &Segments,
    camera: Vec3,
    method: crate::views::complete::Completion,
    margin: f32,
) -> Result<(
    CompletedObjects,
    Vec<Vec<crate::views::complete::Candidate>>,
)> {
    let mut out = CompletedObjects {
        camera,
        ..Default::default()
    };
    let CompletedObjects {
        points,
        normals,
        labels,
        methods,
        ..
    } = &mut out;
    let mut tried = Vec::with_capacity(segments.objects.len());
    for (idx, seen) in segments
        .objects
        .iter()
        .zip(object_normals(cloud, &segments.objects))
    {
        let object = object_cloud(cloud, idx, seen, segments.plane.as_ref(), None);
        let done = crate::views::complete::complete(
            method,
            &crate::views::complete::Input {
                points: &object.points,
                normals: &object.normals,
                plane: segments.plane.as_ref(),
                cameras: &[camera],
                margin,
            },
        )?;
        points.extend_from_slice(&object.points);
        normals.extend_from_slice(&object.normals);
        labels.extend(std::iter::repeat_n(0, object.points.len()));
        points.extend_from_slice(&done.points);
        normals.extend_from_slice(&done.normals);
        labels.extend(std::iter::repeat_n(1, done.points.len()));
        methods.push(crate::base::names::Named::name(done.method).to_string());
        tried.push(done.candidates);
    }
    Ok((out, tried))
}

/// The figures of each grasp `plan.csv` (and Python's `Scorer.plan`) gives, after its
/// pose and `score`: SPEC §5's, the contacts, and SPEC §16's holding.
pub const PLAN_FIGURES: [&str; 22] = [
    "width",
    "fca",
    "sd",
    "sdw",
    "sdl",
    "pao",
    "q_fs",
    "q_fsp",
    "q_fw",
    "mu_min",
    "p1x",
    "p1y",
    "p1z",
    "p2x",
    "p2y",
    "p2z",
    "tau_g",
    "grip_ratio",
    "tip_depth",
    "opposition",
    "torque_ratio",
    "p_hold",
];

/// `plan`'s clearance by default (metres).
pub const DEFAULT_CLEARANCE: f32 = 0.003;

/// `--support`'s neighbours: contact midpoints within this distance (metres)…
pub const SUPPORT_RADIUS: f32 = 0.005;
/// … and approach directions whose cosine is above this (46°).
pub const SUPPORT_COS: f32 = 0.7;

/// Per grasp, how many of `grasps` (itself included) are its `--support` neighbours: the
/// same object, contact midpoints within [`SUPPORT_RADIUS`], approaches within
/// `acos(`[`SUPPORT_COS`]`)`. Midpoints are hashed into cells of the radius, so each grasp
/// looks at 27 cells.
pub fn support_counts(grasps: &[Grasp]) -> Vec<usize> {
    let mid = |g: &Grasp| 0.5 * (g.result.p1 + g.result.p2);
    let cell = |p: Vec3| (p / SUPPORT_RADIUS).floor().as_ivec3();
    let mut cells: rustc_hash::FxHashMap<(usize, glam::IVec3), Vec<usize>> = Default::default();
    for (i, g) in grasps.iter().enumerate() {
        cells.entry((g.object, cell(mid(g)))).or_default().push(i);
    }
    let approach: Vec<Vec3> = grasps.iter().map(|g| g.pose.rotation * Vec3::Z).collect();
    grasps
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let (m, c) = (mid(g), cell(mid(g)));
            let mut n = 0;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(near) = cells.get(&(g.object, c + glam::IVec3::new(dx, dy, dz)))
                        else {
                            continue;
                        };
                        n += near
                            .iter()
                            .filter(|&&j| {
                                mid(&grasps[j]).distance(m) < SUPPORT_RADIUS
                                    && approach[j].dot(approach[i]) > SUPPORT_COS
                            })
                            .count();
                    }
                }
            }
            n
        })
        .collect()
}

/// `plan`'s [`PlanOptions::depth_scale`] by default: about one standard deviation of the
/// depth scale of GIGA's `dex` noise (a Gamma(1000, 1/1000) factor), and of the few per cent
/// a depth camera's calibration may be off.
pub const DEFAULT_DEPTH_SCALE: f32 = 0.03;

/// `plan`'s table clearance by default (metres). With the fingers [`DEFAULT_CLEARANCE`]
/// longer, a fingertip pointing down keeps 5 mm from the table, a tilted one at least 2 mm.
pub const DEFAULT_TABLE_CLEARANCE: f32 = 0.002;

/// Perturbed poses per kept pose and refinement round.
const PERTURBATIONS: usize = 16;

/// Small random turns about `com`, rolls and approach steps of `pose`, `spread` scaling
/// each (1: the coarse grid's spacing).
fn perturb(
    pose: &Pose,
    com: Vec3,
    spread: f32,
    grid: (f32, f32, f32),
    rng: &mut SplitMix64,
) -> Pose {
    let (angle, roll, depth) = grid;
    let mut u = || (rng.next_f64() * 2.0 - 1.0) as f32;
    let axis = Vec3::new(u(), u(), u()).normalize_or(Vec3::X);
    let turn = Quat::from_axis_angle(axis, u() * angle * spread);
    let rotation = (turn * pose.rotation * Quat::from_rotation_z(u() * roll * spread)).normalize();
    let a = rotation * Vec3::Z;
    let origin = com + turn * (pose.origin - com) + a * (u() * depth * spread);
    let rotation = if rotation.w < 0.0 {
        -rotation
    } else {
        rotation
    };
    Pose { origin, rotation }
}

/// Scores `poses` for the object of `prepared` (a pose set off any grid), in order. A pose
/// reaching below the plane or into unseen space is not `ok` whatever its points say: it is
/// dropped before the scorer sees it ([`certainly_not_ok`], on the CPU for either backend),
/// which is most of a view's hidden side for the price of its boxes. `views` are the
/// object's; they are out of `prepared`'s scene when that prepass decides occlusion alone,
/// so that the scorer does not test again what it found.
/// An `ok` pose whose contacts lie closer than `clearance` to a pad's inner face when open
/// is a `collision` for `plan`: its fingers would brush the object on the way in.
/// `f(prepared, views)`, `views` those the poses are judged against: with the views not strict
/// and no pose noise, the prepass decides every scored pose's occlusion, and the scorer is
/// handed the scene without them (they are put back after `f`).
fn with_prepass_views<T>(
    prepared: &mut crate::Prepared,
    f: impl FnOnce(&crate::Prepared, &Views) -> Result<T>,
) -> Result<T> {
    if prepared.noise.is_some() || prepared.scene.views.strict {
        return f(prepared, &prepared.scene.views);
    }
    let views = std::mem::take(&mut prepared.scene.views);
    let result = f(prepared, &views);
    prepared.scene.views = views;
    result
}

fn score_list(
    prepared: &crate::Prepared,
    views: &Views,
    scorer: &mut Scorer,
    poses: Vec<Pose>,
    clearance: f32,
) -> Result<Vec<(Pose, PoseResult)>> {
    use rayon::prelude::*;
    let early: Vec<Option<Status>> = poses
        .par_iter()
        .map(|p| certainly_not_ok(&prepared.scene, views, &prepared.params, &p.frame()))
        .collect();
    let rest: Vec<Pose> = poses
        .iter()
        .zip(&early)
        .filter(|(_, e)| e.is_none())
        .map(|(p, _)| *p)
        .collect();
    let mut scored = prepared.results_with(scorer, &rest, &|_| {})?.into_iter();
    let half = prepared.params.gripper.pad().opening / 2.0 - clearance;
    let brushes = |pose: &Pose, r: &PoseResult| {
        let f = pose.frame();
        r.status == Status::Ok
            && (f.c.dot(r.p1 - f.origin) > half || f.c.dot(r.p2 - f.origin) < -half)
    };
    Ok(poses
        .into_iter()
        .zip(early)
        .map(|(pose, e)| {
            let result = match e {
                Some(status) => PoseResult {
                    status,
                    ..Default::default()
                },
                None => scored.next().expect("a result for every pose scored"),
            };
            let result = if brushes(&pose, &result) {
                PoseResult {
                    status: Status::Collision,
                    ..Default::default()
                }
            } else {
                result
            };
            (pose, result)
        })
        .collect())
}

/// Plans in `cloud` (the whole view, its normals facing the camera): segments it, maps each
/// object (the other objects' points as obstacles, the plane as an exact one) and returns the
/// best grasps. `inputs` carries the scoring options (gripper, μ, δ, cameras, noise, reach);
/// `scorer` is kept by the caller between calls.
pub fn plan(
    inputs: &Inputs,
    cloud: &Cloud,
    options: &PlanOptions,
    scorer: &mut Scorer,
) -> Result<Plan> {
    let reader = crate::map::measure_reader(&options.measure)?;
    let lower = crate::workflows::validate::LOWER_IS_BETTER.contains(&options.measure.as_str());
    if options.top == 0 || options.keep == 0 || options.coarse.0 == 0 || options.coarse.1 == 0 {
        return Err(Error::invalid(
            "plan",
            "top, keep and the coarse grid's directions and rolls need at least 1",
        ));
    }
    if !(options.min_distance.is_finite() && options.min_distance >= 0.0) {
        return Err(Error::invalid("min_distance", "must be a length ≥ 0"));
    }
    for (name, value) in [
        ("clearance", options.clearance),
        ("table_clearance", options.table_clearance),
    ] {
        if !(value.is_finite() && (0.0..=0.05).contains(&value)) {
            return Err(Error::invalid(name, "must be a length from 0 to 0.05 m"));
        }
    }
    if !(options.depth_scale.is_finite() && (0.0..=0.2).contains(&options.depth_scale)) {
        return Err(Error::invalid(
            "depth_scale",
            "must be a fraction from 0 to 0.2",
        ));
    }
    if !(options.support.is_finite() && (0.0..=10.0).contains(&options.support)) {
        return Err(Error::invalid("support", "must be a weight from 0 to 10"));
    }
    if options.support > 0.0 && options.measure != "p_hold" {
        return Err(Error::invalid(
            "support",
            format!(
                "weighs the neighbours against p_hold's logit: it needs --measure p_hold, not {}",
                options.measure
            ),
        ));
    }
    let gripper = inputs.gripper.with_clearance(options.clearance)?;
    let start = Instant::now();
    let camera = inputs.cameras.iter().find_map(|c| match c {
        crate::map::pipeline::CameraSource::At(p) => Some(*p),
        crate::map::pipeline::CameraSource::File => cloud.viewpoint,
    });
    let toward = camera.or(cloud.viewpoint);
    let segments = segment_view(cloud, toward, options, &inputs.cloud)?;
    // A given centre of mass is one object's: the one whose points come nearest to it (a
    // scan can split one object, a pitcher's handle from its body; in a scene, the object
    // the user names by it).
    let given_com = inputs.load.com.map(|c| {
        let nearest = |idx: &Vec<usize>| {
            idx.iter()
                .map(|&i| cloud.points[i].distance_squared(c))
                .fold(f32::INFINITY, f32::min)
        };
        let object = (0..segments.objects.len())
            .min_by(|&a, &b| {
                nearest(&segments.objects[a])
                    .total_cmp(&nearest(&segments.objects[b]))
                    .then(a.cmp(&b))
            })
            .unwrap_or(0);
        (object, c)
    });
    let seen_normals = object_normals(cloud, &segments.objects);
    let mut object_normals = seen_normals.clone();
    let mut timings = vec![("segment", start.elapsed().as_secs_f64())];
    let value = |r: &PoseResult| if lower { -reader(r) } else { reader(r) };
    let (mut coarse_s, mut refine_s) = (0.0, 0.0);
    let mut candidates: Vec<Grasp> = Vec::new();
    let mut objects = Vec::new();
    let mut rng = SplitMix64::new(options.segment.seed ^ 0x5eed);
    let (k, m) = options.coarse;
    let grid = (
        (4.0 * std::f32::consts::PI / k as f32).sqrt(),
        std::f32::consts::PI / m as f32 / 2.0,
        options.step,
    );
    // Each object's scene (its points, the others' as obstacles, the plane, its views) is
    // built on its own thread; the scoring that follows uses every thread per object.
    let t = Instant::now();
    let mut prepared: Vec<crate::Prepared> = {
        use rayon::prelude::*;
        segments
            .objects
            .par_iter()
            .zip(object_normals.par_drain(..))
            .enumerate()
            .map(|(o, (idx, normals))| {
                let obstacles: Vec<Vec3> = segments
                    .objects
                    .iter()
                    .enumerate()
                    .filter(|(other, _)| *other != o)
                    .flat_map(|(_, ids)| ids.iter().map(|&i| cloud.points[i]))
                    .collect();
                let mut object_inputs = inputs.clone();
                object_inputs.gripper = gripper.clone();
                // The table the object stands on: its completion, volume and gravity.
                object_inputs.plane = segments.plane.or(inputs.plane);
                object_inputs.obstacles = None;
                // The unseen side completed when the object stands on a plane (SPEC §10).
                if object_inputs.complete.is_none() && segments.plane.is_some() {
                    object_inputs.complete = Some(crate::views::complete::Completion::Auto);
                }
                // Gravity pulls towards the table (SPEC §16).
                if object_inputs.gravity.is_none() {
                    object_inputs.gravity = object_inputs.plane.map(|p| -p.normal);
                }
                let given = given_com.filter(|(given, _)| *given == o).map(|(_, c)| c);
                let object = object_cloud(cloud, idx, normals, segments.plane.as_ref(), given);
                let mut prepared = prepare_parts(&object_inputs, object, obstacles)?;
                // The table as an obstacle `table_clearance` higher: no part of the gripper
                // comes closer to it.
                prepared.scene.plane = prepared.scene.plane.map(|p| Plane {
                    offset: p.offset - options.table_clearance,
                    ..p
                });
                Ok(prepared)
            })
            .collect::<Result<_>>()?
    };
    coarse_s += t.elapsed().as_secs_f64();
    for (o, (idx, prepared)) in segments.objects.iter().zip(&mut prepared).enumerate() {
        let t = Instant::now();
        let (scored, evaluated) = with_prepass_views(prepared, |prepared, views| {
            let mut evaluated = 0;
            let mut scored: Vec<(Pose, PoseResult)> = prepared
                .approach(Directions::Fibonacci(k), m, options.step, |poses| {
                    evaluated += poses.len();
                    Ok(
                        score_list(prepared, views, scorer, poses, options.clearance)?
                            .into_iter()
                            .map(|(_, r)| r)
                            .collect(),
                    )
                })?
                .into_iter()
                .map(|(p, r, _)| (p, r))
                .collect();
            coarse_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            let com = prepared.params.com;
            for round in 0..options.rounds {
                let spread = 0.5f32.powi(round as i32);
                let mut order: Vec<usize> = (0..scored.len())
                    .filter(|&i| scored[i].1.status == Status::Ok)
                    .collect();
                order.sort_by(|&a, &b| {
                    value(&scored[b].1)
                        .total_cmp(&value(&scored[a].1))
                        .then(a.cmp(&b))
                });
                order.truncate(options.keep);
                if order.is_empty() {
                    break;
                }
                let poses: Vec<Pose> = order
                    .iter()
                    .flat_map(|&i| {
                        let base = scored[i].0;
                        // Half the perturbations at the round's spread, half at a quarter of it.
                        (0..PERTURBATIONS)
                            .map(|j| {
                                let spread = if j % 2 == 0 { spread } else { spread / 4.0 };
                                perturb(&base, com, spread, grid, &mut rng)
                            })
                            .collect::<Vec<_>>()
                    })
                    .collect();
                evaluated += poses.len();
                scored.extend(score_list(
                    prepared,
                    views,
                    scorer,
                    poses,
                    options.clearance,
                )?);
            }
            refine_s += t.elapsed().as_secs_f64();
            Ok((scored, evaluated))
        })?;
        let com = prepared.params.com;
        let ok = scored
            .iter()
            .filter(|(_, r)| r.status == Status::Ok)
            .count();
        let (lo, hi) = crate::cloud::bounds(&prepared.cloud.points);
        objects.push(PlanObject {
            label: o + 1,
            points: idx.len(),
            centre: com.to_array(),
            extent: (hi - lo).to_array(),
            mass_kg: prepared.params.hold.mass,
            mass_source: prepared.params.hold.mass_source.clone(),
            poses_scored: evaluated,
            ok,
            complete: prepared.completion.as_ref().map_or_else(
                || {
                    crate::base::names::Named::name(prepared.inputs.complete.unwrap_or_default())
                        .into()
                },
                |c| c.method.clone(),
            ),
            predicted_points: prepared.cloud.points.len() - prepared.observed_points,
            complete_seconds: prepared.completion.as_ref().map_or(0.0, |c| c.seconds),
            complete_note: prepared.completion.as_ref().and_then(|c| c.note.clone()),
            complete_candidates: prepared
                .completion
                .as_ref()
                .map_or_else(Vec::new, |c| c.candidates.clone()),
        });
        candidates.extend(
            scored
                .iter()
                .enumerate()
                .filter(|(_, (_, r))| r.status == Status::Ok)
                .map(|(i, (p, r))| Grasp {
                    object: o + 1,
                    index: i,
                    pose: *p,
                    result: *r,
                    score: value(r),
                    predicted: false,
                    shifted: None,
                }),
        );
    }
    let mut counts = (options.support > 0.0).then(|| support_counts(&candidates));
    if let (Some(camera), true) = (camera, options.depth_scale > 0.0 && !lower) {
        let t = Instant::now();
        (candidates, counts) = shift::check(
            candidates,
            counts,
            &mut prepared,
            scorer,
            camera,
            options,
            &value,
        )?;
        refine_s += t.elapsed().as_secs_f64();
    }
    timings.push(("coarse", coarse_s));
    timings.push(("refine", refine_s));
    if let Some(counts) = counts {
        for (g, n) in candidates.iter_mut().zip(counts) {
            let p = g.score.clamp(1e-6, 1.0 - 1e-6);
            g.score = (p / (1.0 - p)).ln() + options.support * (n as f32).ln_1p();
        }
    }
    let mut grasps: Vec<Grasp> = distinct(&candidates, options.top, options.min_distance)
        .into_iter()
        .map(|i| candidates[i])
        .collect();
    // Which grasps hold a predicted point: one look per object at its own points.
    for (o, prepared) in prepared.iter().enumerate() {
        let mine: Vec<usize> = (0..grasps.len())
            .filter(|&i| grasps[i].object == o + 1)
            .collect();
        let results: Vec<PoseResult> = mine.iter().map(|&i| grasps[i].result).collect();
        if let Some(flags) = prepared.predicted(&results) {
            for (&i, flag) in mine.iter().zip(flags) {
                grasps[i].predicted = flag;
            }
        }
    }
    let note = if segments.objects.is_empty() {
        Some(match segments.plane {
            Some(_) if segments.dropped == 0 => "the plane has nothing on it".to_string(),
            _ if segments.dropped > 0 => format!(
                "no object: every cluster has fewer than {} points ({} points dropped)",
                options.segment.min_cluster, segments.dropped
            ),
            _ => "no object found".to_string(),
        })
    } else if grasps.is_empty() {
        Some("no pose of any object is ok".into())
    } else {
        None
    };
    let completed = options.keep_completed.then(|| CompletedObjects {
        points: prepared
            .iter()
            .flat_map(|p| p.cloud.points.clone())
            .collect(),
        normals: prepared
            .iter()
            .flat_map(|p| p.cloud.normals.clone())
            .collect(),
        labels: prepared.iter().flat_map(|p| p.labels()).collect(),
        methods: objects.iter().map(|o| o.complete.clone()).collect(),
        camera: camera.unwrap_or(Vec3::ZERO),
    });
    let labels = point_segments(&segments, cloud.points.len());
    Ok(Plan {
        grasps,
        objects,
        plane: segments.plane,
        plane_points: segments.plane_points.len(),
        table_noise: (segments.table_noise, segments.plane_band),
        timings,
        note,
        completed,
        segments: labels,
        camera: toward,
        view: (inputs.cloud.clone(), inputs.load.clone()),
        object_normals: segments.objects.into_iter().zip(seen_normals).collect(),
    })
}

/// The view's table and objects as `plan` finds them (SPEC §15): the plane and Euclidean
/// clusters, or the file's labels (`name` names the file in messages); `toward` is where the
/// camera stood.
pub fn segment_view(
    cloud: &Cloud,
    toward: Option<Vec3>,
    options: &PlanOptions,
    name: &std::path::Path,
) -> Result<Segments> {
    match options.segmentation {
        Segmentation::Plane => segment_plane(&cloud.points, toward, &options.segment),
        Segmentation::Labels => {
            let labels = cloud.labels.as_ref().ok_or_else(|| {
                Error::invalid(
                    "segment",
                    format!(
                        "labels: {} has no label field (a PLY vertex property or PCD field named label, as scan --scene writes)",
                        name.display()
                    ),
                )
            })?;
            segment_labels(&cloud.points, labels, toward, options.segment.min_cluster)
        }
    }
}

/// Each of `n` points' segment in `segments`: [`TABLE`](crate::render::plan::TABLE), the
/// object labelled `k ≥ 1` (object `k − 1` of the list), or
/// [`UNSEGMENTED`](crate::render::plan::UNSEGMENTED).
pub fn point_segments(segments: &Segments, n: usize) -> Vec<u32> {
    let mut labels = vec![crate::render::plan::UNSEGMENTED; n];
    for &i in &segments.plane_points {
        labels[i] = crate::render::plan::TABLE;
    }
    for (k, idx) in segments.objects.iter().enumerate() {
        for &i in idx {
            labels[i] = k as u32 + 1;
        }
    }
    labels
}
