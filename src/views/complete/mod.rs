//! Completion of a single view's unseen side (SPEC §10, `--complete`): an object standing on
//! a support plane, seen by one camera, shows its top and its front. A completion predicts
//! the rest — a box or an upright cylinder fitted to the points on the plane, or the points
//! mirrored through a vertical plane found by search (Bohg et al. 2011) — and the prediction
//! is tested against what the camera saw: a predicted point in space the camera saw free (in
//! front of the observed surface, or along a ray that hit nothing) contradicts it. The
//! predicted points are object like seen ones; a virtual camera that saw them (the real one
//! turned half a turn about the primitive's axis, or mirrored through the symmetry plane)
//! makes the space outside the prediction no longer unseen, and the rest stays so.

mod cuboid;
mod cylinder;
mod evidence;
mod prism;
mod symmetry;

use cuboid::fit_box;
use cylinder::fit_cylinder;
use evidence::{Evidence, Prediction};
use prism::fit_prism;
use symmetry::fit_symmetry;

use std::collections::BTreeMap;

use glam::Vec3;
use serde::Serialize;

use crate::cloud::plane::Plane;
use crate::error::{Error, Result};

/// How the unseen side is completed (`--complete`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Completion {
    /// None: unseen space stays unseen.
    #[default]
    None,
    /// Bohg et al. (ICRA 2011): the observed points mirrored through the plane that holds
    /// the centre of mass and `u_p` and is perpendicular to the horizontal part of each
    /// camera's viewing direction; the mirrored points are object, and each camera's mirror
    /// image is added as a camera that saw them.
    Mirror,
    /// The observed points mirrored through the vertical plane (through the support plane's
    /// normal) found by search: the nearest to the camera, per direction, whose mirror image
    /// the camera does not contradict, and of those directions the one that gives the
    /// smallest footprint.
    Symmetry,
    /// A box standing on the plane: the smallest rectangle about the points' shadow, up to
    /// their top.
    Box,
    /// An upright cylinder standing on the plane: a circle fitted to the side points'
    /// shadow, up to their top.
    Cylinder,
    /// An upright prism standing on the plane: the convex outline of the points' shadow
    /// extruded up to their top (a box with rounded corners, an oval tin).
    Prism,
    /// Per object the prediction the data supports: the better fitting of box and cylinder
    /// when one fits and its top was seen, else the prism when it fits and its top was seen,
    /// else symmetry when a plane is found, else none.
    Auto,
}

impl crate::base::names::Named for Completion {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (Completion::None, "none", "No completion: unseen space stays unseen"),
        (
            Completion::Mirror,
            "mirror",
            "The points mirrored through the plane of the centre of mass and the peduncle axis that faces the camera (Bohg et al. 2011)",
        ),
        (
            Completion::Symmetry,
            "symmetry",
            "The points mirrored through a vertical plane found by search, the nearest the camera does not contradict (needs a support plane)",
        ),
        (
            Completion::Box,
            "box",
            "A box standing on the support plane about the points' shadow, up to their top",
        ),
        (
            Completion::Cylinder,
            "cylinder",
            "An upright cylinder standing on the support plane fitted to the side points",
        ),
        (
            Completion::Prism,
            "prism",
            "An upright prism standing on the support plane: the convex outline of the points' shadow, up to their top",
        ),
        (
            Completion::Auto,
            "auto",
            "Per object what the data supports: box or cylinder when one fits and its top was seen, else the prism, else symmetry, else none",
        ),
    ];
}

/// A prediction's mean distance of the seen points to its surface may be at most this share
/// of its largest side (or [`MIN_RESIDUAL`]) for `auto` to take it.
pub const MAX_RESIDUAL_SHARE: f32 = 0.025;
/// The same for the prism, which `auto` tries only when neither box nor cylinder fits: a
/// scanned tin's seams and lid rim leave its seen points some 3 mm from the extruded outline.
pub const MAX_PRISM_RESIDUAL_SHARE: f32 = 0.04;
/// … or this many metres, whichever is larger.
pub const MIN_RESIDUAL: f32 = 0.002;
/// The share of the points a box's side may leave outside it (each side), so that points
/// scattered outward by depth noise do not widen the box (Kinect noise, σ ≈ 1.2 mm at 0.55 m,
/// widened the YCB pudding box's 89.7 mm side by 2.3 mm). A side seen only as the top's
/// edge moves in by the width of this share of the points: at most 0.6 mm on a noiseless
/// view of a 60 × 40 × 100 mm box (1.9 mm at 1 %).
pub const BOX_TRIM: f32 = 0.003;
/// At most this share of a prediction's points may lie where a camera saw free space.
pub const MAX_VIOLATIONS: f32 = 0.02;
/// The same for the whole mirror image of a symmetry the search (on a sample of the points,
/// at [`MAX_VIOLATIONS`]) found.
pub const MAX_SYMMETRY_VIOLATIONS: f32 = 0.03;
/// At least this share of a sample of the seen points, mirrored through a symmetry's plane,
/// must land on seen points (within twice their spacing, 3 mm at least) for `auto` to take
/// it: the seen side overlapping its own mirror image (a top seen whole, two sides seen
/// aslant) is the evidence of the symmetry, where a plane the cameras only do not contradict
/// bounds the back from one side. The symmetries accepted on the single-view benchmark's
/// views land 31–81 %; the YCB bleach bottle seen face on, 7–14 %, its back 15–16 mm beyond
/// the mirror image.
pub const MIN_SYMMETRY_SUPPORT: f32 = 0.25;
/// At least this share of a primitive's top must hold seen points for `auto` to take it
/// (a top not seen leaves the footprint unknown).
pub const MIN_TOP_COVERAGE: f32 = 0.6;
/// The unseen side is predicted at least this much fuller than the fit (metres).
pub const INFLATE: f32 = 0.003;
/// At most this many predicted points (their spacing grows to keep within it).
pub const MAX_PREDICTED: usize = 4_000;
/// Predicted points lie at least this far apart (metres): dense enough for a finger's pad
/// to find them, sparse enough to keep scoring quick.
pub const MIN_PREDICTED_SPACING: f32 = 0.003;

/// What a completion needs: the seen points, the support plane and the cameras.
#[derive(Clone, Copy, Debug)]
pub struct Input<'a> {
    /// The observed points.
    pub points: &'a [Vec3],
    /// Their normals (outward).
    pub normals: &'a [Vec3],
    /// The support plane the object stands on.
    pub plane: Option<&'a Plane>,
    /// The real cameras.
    pub cameras: &'a [Vec3],
    /// `ε` of SPEC §10 (metres).
    pub margin: f32,
}

/// One prediction tried, as `map.json`'s `completion.candidates` lists it.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// `box`, `cylinder` or `symmetry`.
    pub method: String,
    /// Whether `auto` could take it.
    pub accepted: bool,
    /// The seen points' mean distance to the predicted surface (metres; symmetry: to their
    /// mirror image's nearest seen point, over those that landed on seen ones).
    pub residual: f32,
    /// The share of predicted points that lie where a camera saw free space.
    pub violations: f32,
    /// The share of a primitive's top holding seen points.
    pub top_coverage: Option<f32>,
    /// The fit: `centre` (x, y, z of the axis at the plane), `axes`, `size` (box: length,
    /// width, height; cylinder: radius, height; prism: height), `outline` (prism: x, y, z of
    /// each corner of its footprint on the plane, in turn), `normal` (symmetry: the plane's
    /// normal and offset).
    pub parameters: BTreeMap<String, Vec<f32>>,
    /// Why it was not taken, when it was not.
    pub note: Option<String>,
}

impl Candidate {
    /// A fitted primitive's candidate, not yet judged (`Evidence::accept_primitive`).
    fn fitted(
        method: &str,
        residual: f32,
        violations: f32,
        coverage: f32,
        parameters: BTreeMap<String, Vec<f32>>,
    ) -> Candidate {
        Candidate {
            method: method.into(),
            accepted: false,
            residual,
            violations,
            top_coverage: Some(coverage),
            parameters,
            note: None,
        }
    }
}

/// A completion's outcome.
#[derive(Clone, Debug, Default)]
pub struct Completed {
    /// The method used (`auto` resolved), or [`Completion::None`] when `auto` found none.
    pub method: Completion,
    /// The predicted points, none within reach of a seen one.
    pub points: Vec<Vec3>,
    /// Their outward normals.
    pub normals: Vec<Vec3>,
    /// The virtual cameras that saw them (a mirror image's: the real ones mirrored).
    pub cameras: Vec<Vec3>,
    /// Every prediction tried.
    pub candidates: Vec<Candidate>,
    /// Why `auto` completed nothing, when it did not.
    pub note: Option<String>,
}

/// Completes a view by `method` (not [`Completion::None`] or [`Completion::Mirror`], which
/// the pipeline does itself). `box`, `cylinder` and `symmetry` need the plane and a camera;
/// `auto` completes nothing without them.
pub fn complete(method: Completion, input: &Input<'_>) -> Result<Completed> {
    let name = crate::base::names::Named::name(method);
    let none = |note: &str| Completed {
        note: Some(note.into()),
        ..Default::default()
    };
    let Some(plane) = input.plane else {
        if method == Completion::Auto {
            return Ok(none(
                "no support plane: nothing is known of the unseen side",
            ));
        }
        return Err(Error::invalid(
            "complete",
            format!("{name} completion needs the support plane the object stands on (`plane`, or plan's segmentation)"),
        ));
    };
    if input.cameras.is_empty() || input.points.len() < 8 {
        if method == Completion::Auto {
            return Ok(none(
                "no camera or too few points: the cloud is taken as it is",
            ));
        }
        return Err(Error::invalid(
            "complete",
            format!("{name} completion needs the camera that saw the cloud (`camera`) and at least 8 points"),
        ));
    }
    let ev = Evidence::new(*input, plane)?;
    let mut tried: Vec<Prediction> = Vec::new();
    match method {
        Completion::Box => tried.extend(fit_box(&ev)),
        Completion::Cylinder => tried.extend(fit_cylinder(&ev)),
        Completion::Prism => tried.extend(fit_prism(&ev)),
        Completion::Symmetry => tried.extend(fit_symmetry(&ev)),
        Completion::Auto => {
            tried.extend(fit_box(&ev));
            tried.extend(fit_cylinder(&ev));
            if !tried.iter().any(|p| p.candidate.accepted) {
                tried.extend(fit_prism(&ev));
            }
            if !tried.iter().any(|p| p.candidate.accepted) {
                tried.extend(fit_symmetry(&ev));
            }
        }
        Completion::None | Completion::Mirror => {
            return Err(Error::invalid(
                "complete",
                format!("{name} is not a fitted completion"),
            ))
        }
    }
    let candidates: Vec<Candidate> = tried.iter().map(|p| p.candidate.clone()).collect();
    let chosen = if method == Completion::Auto {
        tried
            .into_iter()
            .filter(|p| p.candidate.accepted)
            .min_by(|a, b| a.candidate.residual.total_cmp(&b.candidate.residual))
    } else {
        tried.into_iter().next()
    };
    let Some(p) = chosen else {
        return Ok(Completed {
            candidates,
            note: Some(if method == Completion::Auto {
                "no prediction fits: unseen space stays unseen".into()
            } else {
                format!("{name}: the points give no fit")
            }),
            ..Default::default()
        });
    };
    let method = match p.candidate.method.as_str() {
        "box" => Completion::Box,
        "cylinder" => Completion::Cylinder,
        "prism" => Completion::Prism,
        _ => Completion::Symmetry,
    };
    Ok(Completed {
        method,
        points: p.points,
        normals: p.normals,
        cameras: p.cameras,
        candidates,
        note: None,
    })
}

/// The format a completed cloud is written in at `path`: `.ply` or `.pcd`, which carry the
/// label field (checked before the work that makes the cloud).
pub fn completed_format(path: &std::path::Path) -> Result<crate::cloud::CloudFormat> {
    let format = crate::cloud::CloudFormat::from_path(path)?;
    if matches!(format, crate::cloud::CloudFormat::Xyz) {
        return Err(Error::invalid(
            "completed_out",
            format!(
                "{}: needs .ply or .pcd (a label field marks the predicted points)",
                path.display()
            ),
        ));
    }
    Ok(format)
}

/// Writes a completed cloud to `path` (`.ply` or `.pcd` by extension): the points, their
/// normals and a `label` field, 0 seen and 1 predicted, with `viewpoint` as the camera.
pub fn write_completed(
    path: &std::path::Path,
    points: &[Vec3],
    normals: &[Vec3],
    labels: &[u32],
    viewpoint: Vec3,
) -> Result<()> {
    let format = completed_format(path)?;
    let bytes = crate::cloud::encode_labelled(points, normals, labels, format, viewpoint);
    crate::base::files::write_atomic(path, &bytes)
}
