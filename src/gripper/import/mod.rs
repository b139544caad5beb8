//! Grippers from robot description files (MuJoCo MJCF, URDF): the collision geometry of a
//! palm and two finger bodies in an open pose, turned into SPEC §14's boxes in a gripper
//! frame found from the pads.
//!
//! The frame: `x` runs from the "−" pad's centre to the "+" pad's centre; `z` is the pad
//! box's axis most nearly along the direction from the palm body's origin to the "+" pad,
//! pointing away from the palm (`x` is then made square to it); `y = z × x`. The origin
//! lies midway between the pads' inner faces along `x`, midway between the pads' centres
//! along `y`, and at the palm's front face along `z` (the largest `z` of any palm box; the
//! palm body's origin when the palm has no collision geometry).

mod mjcf;
mod urdf;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat3, DQuat, DVec3};

use super::{Boxes, Gripper, GripperBox, Pad, MAX_BOXES};
use crate::cloud::Units;
use crate::error::{Error, Result};

/// Boxes one mesh is covered with at most, by default.
pub const DEFAULT_MESH_BOXES: usize = 4;

/// The description file's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// MuJoCo's MJCF.
    Mjcf,
    /// ROS's URDF.
    Urdf,
}

/// What to take from the file.
#[derive(Clone, Debug)]
pub struct ImportSpec {
    /// The format.
    pub format: Format,
    /// The palm's body (MJCF) or link (URDF); `None`: the root.
    pub palm: Option<String>,
    /// The "+" finger's body or link.
    pub finger: String,
    /// The "−" finger's body or link; `None`: the one body with a geom the pad's size.
    pub finger_minus: Option<String>,
    /// Joint values of the open pose; the others are 0.
    pub joints: Vec<(String, f64)>,
    /// The "+" finger's geom whose inner face is the pad (MJCF: a geom name; URDF: a
    /// collision name or `LINK:INDEX`).
    pub pad: String,
    /// Boxes per mesh at most.
    pub mesh_boxes: usize,
    /// Leave out meshes whose files are absent, with a warning.
    pub skip_missing_meshes: bool,
}

/// An imported gripper.
#[derive(Clone, Debug)]
pub struct Imported {
    /// The gripper (no `force`: the file's actuators do not say the closing force).
    pub gripper: Gripper,
    /// Palm boxes.
    pub palm_boxes: usize,
    /// Boxes of the "+" finger.
    pub finger_boxes: usize,
    /// What was left out, and why.
    pub warnings: Vec<String>,
}

/// A rigid transform.
#[derive(Clone, Copy, Debug)]
struct Pose {
    p: DVec3,
    q: DQuat,
}

impl Pose {
    const IDENTITY: Pose = Pose {
        p: DVec3::ZERO,
        q: DQuat::IDENTITY,
    };
    fn then(&self, child: &Pose) -> Pose {
        Pose {
            p: self.p + self.q * child.p,
            q: (self.q * child.q).normalize(),
        }
    }
}

/// A collision shape in its geom frame.
#[derive(Clone, Debug)]
enum Solid {
    /// Half sizes.
    Box(DVec3),
    /// A mesh file and its scale.
    Mesh(PathBuf, DVec3),
}

#[derive(Clone, Debug)]
struct Geom {
    name: String,
    pose: Pose,
    solid: Solid,
}

#[derive(Clone, Debug)]
struct Body {
    name: String,
    parent: Option<usize>,
    /// The body's frame in its parent's, joints at their values.
    pose: Pose,
    geoms: Vec<Geom>,
}

/// `v` rounded to a nanometre (or a nano-degree), as f32: imported figures print short.
fn nano(v: f64) -> f32 {
    ((v * 1e9).round() / 1e9) as f32
}

/// Where element `n` starts, for messages.
fn line(doc: &roxmltree::Document<'_>, n: roxmltree::Node<'_, '_>) -> String {
    format!("line {}", doc.text_pos_at(n.range().start).row)
}

fn bad(path: &Path, at: impl Into<String>, message: impl Into<String>) -> Error {
    Error::parse(path, at, message)
}

fn numbers(path: &Path, what: &str, text: &str, n: usize) -> Result<Vec<f64>> {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad(path, what, format!("'{text}' is not a list of numbers")))?;
    if v.len() < n || v.iter().any(|x| !x.is_finite()) {
        return Err(bad(
            path,
            what,
            format!("'{text}': expected {n} finite numbers"),
        ));
    }
    Ok(v)
}

fn vec3(path: &Path, what: &str, text: &str) -> Result<DVec3> {
    let v = numbers(path, what, text, 3)?;
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// `R = Rz(y) Ry(p) Rx(r)`, URDF's and SPEC §14's convention (radians here).
fn rpy_quat(r: f64, p: f64, y: f64) -> DQuat {
    DQuat::from_rotation_z(y) * DQuat::from_rotation_y(p) * DQuat::from_rotation_x(r)
}

/// Imports the gripper `spec` describes from `file`.
pub fn import(file: &Path, spec: &ImportSpec) -> Result<Imported> {
    let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
    import_text(file, &text, spec)
}

/// Imports the gripper `spec` describes from `text`, the content of `file` (which names it
/// in messages and anchors relative mesh paths).
pub fn import_text(file: &Path, text: &str, spec: &ImportSpec) -> Result<Imported> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        bad(
            file,
            format!("line {}", e.pos().row),
            format!("not well-formed XML: {e}"),
        )
    })?;
    let joints: HashMap<String, f64> = spec.joints.iter().cloned().collect();
    let mut used = Vec::new();
    let bodies = match spec.format {
        Format::Mjcf => mjcf::bodies(file, &doc, &joints, &mut used)?,
        Format::Urdf => urdf::bodies(file, &doc, &joints, &mut used)?,
    };
    if let Some((name, _)) = spec.joints.iter().find(|(n, _)| !used.contains(n)) {
        return Err(Error::invalid(
            "joint",
            format!("{}: no joint named '{name}'", file.display()),
        ));
    }
    build(file, &bodies, spec)
}

/// The index of body `name`.
fn find(file: &Path, bodies: &[Body], name: &str, what: &str) -> Result<usize> {
    bodies.iter().position(|b| b.name == name).ok_or_else(|| {
        let names: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
        Error::invalid(
            what,
            format!(
                "{}: no body or link named '{name}' (there are: {})",
                file.display(),
                names.join(", ")
            ),
        )
    })
}

/// Whether body `i` is `root` or below it.
fn under(bodies: &[Body], mut i: usize, root: usize) -> bool {
    loop {
        if i == root {
            return true;
        }
        match bodies[i].parent {
            Some(p) => i = p,
            None => return false,
        }
    }
}

fn world(bodies: &[Body], i: usize) -> Pose {
    match bodies[i].parent {
        None => bodies[i].pose,
        Some(p) => world(bodies, p).then(&bodies[i].pose),
    }
}

/// A geom's box in the gripper frame, or the boxes covering its mesh.
struct Placed {
    name: String,
    /// The geom's frame in the gripper frame.
    frame: Pose,
    solid: Solid,
}

fn build(file: &Path, bodies: &[Body], spec: &ImportSpec) -> Result<Imported> {
    let palm = match &spec.palm {
        Some(n) => find(file, bodies, n, "palm")?,
        None => 0,
    };
    let plus = find(file, bodies, &spec.finger, "finger")?;
    let collect = |root: usize, skip: &[usize]| -> Vec<(Geom, Pose)> {
        let mut out = Vec::new();
        for (i, b) in bodies.iter().enumerate() {
            if under(bodies, i, root) && !skip.iter().any(|&s| under(bodies, i, s)) {
                let w = world(bodies, i);
                out.extend(b.geoms.iter().map(|g| (g.clone(), w.then(&g.pose))));
            }
        }
        out
    };
    let finger_geoms = collect(plus, &[]);
    let (pad_geom, pad_pose) = finger_geoms
        .iter()
        .find(|(g, _)| g.name == spec.pad)
        .cloned()
        .ok_or_else(|| {
            let names: Vec<&str> = finger_geoms.iter().map(|(g, _)| g.name.as_str()).collect();
            Error::invalid(
                "pad",
                format!(
                    "{}: the finger '{}' has no colliding geom named '{}' (its colliding geoms: {})",
                    file.display(),
                    spec.finger,
                    spec.pad,
                    names.join(", ")
                ),
            )
        })?;
    let Solid::Box(pad_half) = pad_geom.solid else {
        return Err(Error::invalid(
            "pad",
            format!(
                "{}: the pad geom '{}' is a mesh; a pad must be a box, sphere, capsule or cylinder",
                file.display(),
                spec.pad
            ),
        ));
    };
    // The "−" finger and its pad: a geom of the pad's size outside the "+" finger.
    let same_size =
        |g: &Geom| matches!(g.solid, Solid::Box(h) if (h - pad_half).abs().max_element() < 1e-9);
    let minus = match &spec.finger_minus {
        Some(n) => find(file, bodies, n, "finger-minus")?,
        None => {
            let candidates: Vec<usize> = (0..bodies.len())
                .filter(|&i| !under(bodies, i, plus) && bodies[i].geoms.iter().any(same_size))
                .collect();
            match candidates.as_slice() {
                [one] => *one,
                [] => {
                    return Err(Error::invalid(
                        "finger-minus",
                        format!("{}: no body outside '{}' has a geom the pad's size; name the \"−\" finger with --finger-minus", file.display(), spec.finger),
                    ))
                }
                many => {
                    let names: Vec<&str> = many.iter().map(|&i| bodies[i].name.as_str()).collect();
                    return Err(Error::invalid(
                        "finger-minus",
                        format!("{}: several bodies could be the \"−\" finger ({}); choose one with --finger-minus", file.display(), names.join(", ")),
                    ));
                }
            }
        }
    };
    let minus_geoms = collect(minus, &[]);
    let (_, minus_pose) = minus_geoms
        .iter()
        .find(|(g, _)| same_size(g))
        .cloned()
        .ok_or_else(|| {
            Error::invalid(
                "finger-minus",
                format!(
                    "{}: the \"−\" finger '{}' has no geom the size of the pad '{}'",
                    file.display(),
                    bodies[minus].name,
                    spec.pad
                ),
            )
        })?;
    // The frame.
    let palm_origin = world(bodies, palm).p;
    let x0 = pad_pose.p - minus_pose.p;
    if x0.length() < 1e-6 {
        return Err(Error::invalid(
            "joint",
            format!(
                "{}: the two pads coincide in this pose: open the fingers with --joint NAME=VALUE",
                file.display()
            ),
        ));
    }
    let x0 = x0.normalize();
    let toward = pad_pose.p - palm_origin;
    let axes = DMat3::from_quat(pad_pose.q);
    let z = [axes.x_axis, axes.y_axis, axes.z_axis]
        .into_iter()
        .filter(|a| a.dot(x0).abs() < 0.9)
        .max_by(|a, b| a.dot(toward).abs().total_cmp(&b.dot(toward).abs()))
        .expect("two of a box's axes are across any direction");
    let z = if z.dot(toward) < 0.0 { -z } else { z };
    let x = (x0 - x0.dot(z) * z).normalize();
    let y = z.cross(x);
    let rot = DMat3::from_cols(x, y, z);
    let to_grip = |w: &Pose| Pose {
        p: rot.transpose() * w.p,
        q: (DQuat::from_mat3(&rot).inverse() * w.q).normalize(),
    };
    let extent = |pose: &Pose, half: DVec3| {
        let m = DMat3::from_quat(pose.q);
        let r = DVec3::new(
            m.row(0).abs().dot(half),
            m.row(1).abs().dot(half),
            m.row(2).abs().dot(half),
        );
        (pose.p - r, pose.p + r)
    };
    let (plus_lo, plus_hi) = extent(&to_grip(&pad_pose), pad_half);
    let (_, minus_hi) = extent(&to_grip(&minus_pose), pad_half);
    let opening = plus_lo.x - minus_hi.x;
    if opening <= 1e-6 {
        return Err(Error::invalid(
            "joint",
            format!("{}: the pads' inner faces are {:.3} mm apart in this pose: open the fingers with --joint NAME=VALUE", file.display(), opening * 1e3),
        ));
    }
    let mut warnings = Vec::new();
    let palm_geoms = collect(palm, &[plus, minus]);
    let place = |list: &[(Geom, Pose)]| -> Vec<Placed> {
        list.iter()
            .map(|(g, w)| Placed {
                name: g.name.clone(),
                frame: to_grip(w),
                solid: g.solid.clone(),
            })
            .collect()
    };
    let palm_placed = place(&palm_geoms);
    let finger_placed = place(&finger_geoms);
    let palm_boxes = boxes_of(file, &palm_placed, spec, &mut warnings)?;
    let front = palm_boxes
        .iter()
        .map(|(frame, half)| extent(frame, *half).1.z)
        .fold(f64::NEG_INFINITY, f64::max);
    let front = if front.is_finite() {
        front
    } else {
        (rot.transpose() * palm_origin).z
    };
    let origin = DVec3::new(
        0.5 * (plus_lo.x + minus_hi.x),
        0.5 * (to_grip(&pad_pose).p.y + to_grip(&minus_pose).p.y),
        front,
    );
    let shift = |(frame, half): (Pose, DVec3)| {
        gripper_box(
            &Pose {
                p: frame.p - origin,
                q: frame.q,
            },
            half,
        )
    };
    let palm_boxes: Vec<GripperBox> = palm_boxes.into_iter().map(shift).collect();
    let finger_boxes: Vec<GripperBox> = boxes_of(file, &finger_placed, spec, &mut warnings)?
        .into_iter()
        .map(shift)
        .collect();
    for (what, n) in [("palm", palm_boxes.len()), ("finger", finger_boxes.len())] {
        if n > MAX_BOXES {
            return Err(Error::invalid(
                what,
                format!("{}: the {what} imports to {n} boxes, more than {MAX_BOXES}; lower --mesh-boxes", file.display()),
            ));
        }
    }
    let pad = Pad {
        opening: nano(opening),
        width: nano(plus_hi.y - plus_lo.y),
        length: nano(plus_hi.z - plus_lo.z),
        z0: nano(plus_lo.z - origin.z),
    };
    // The "−" finger must be the "+" one's mirror image.
    let minus_boxes: Vec<GripperBox> = boxes_of(file, &place(&minus_geoms), spec, &mut Vec::new())?
        .into_iter()
        .map(shift)
        .collect();
    if spec.finger_minus.is_some() {
        check_mirror(file, &finger_boxes, &minus_boxes, &bodies[minus].name)?;
    }
    let n = (palm_boxes.len(), finger_boxes.len());
    let gripper = Gripper::from_boxes(
        Boxes {
            pad,
            palm: palm_boxes,
            finger: finger_boxes,
        },
        None,
    )
    .map_err(|(k, m)| Error::invalid(format!("imported gripper {k}"), m))?;
    Ok(Imported {
        gripper,
        palm_boxes: n.0,
        finger_boxes: n.1,
        warnings,
    })
}

/// Checks that the "−" finger's boxes are the mirror images of the "+" finger's (each
/// within 0.1 mm), in any order.
fn check_mirror(file: &Path, plus: &[GripperBox], minus: &[GripperBox], name: &str) -> Result<()> {
    let close = |a: &GripperBox, b: &GripperBox| {
        a.corners().iter().all(|c| {
            b.corners()
                .iter()
                .any(|d| (*c - *d).abs().max_element() < 1e-4)
        })
    };
    let mirrored: Vec<GripperBox> = plus.iter().map(GripperBox::mirrored).collect();
    let ok =
        mirrored.len() == minus.len() && mirrored.iter().all(|m| minus.iter().any(|b| close(m, b)));
    if ok {
        Ok(())
    } else {
        Err(Error::invalid(
            "finger-minus",
            format!(
                "{}: '{name}' is not the mirror image of the \"+\" finger in this pose ({} and {} boxes); set both fingers' joints open with --joint",
                file.display(),
                plus.len(),
                minus.len()
            ),
        ))
    }
}

/// Every placed geom as boxes (frame and half sizes, gripper coordinates): primitives as
/// their tight boxes, meshes as covers.
fn boxes_of(
    file: &Path,
    placed: &[Placed],
    spec: &ImportSpec,
    warnings: &mut Vec<String>,
) -> Result<Vec<(Pose, DVec3)>> {
    let mut out = Vec::new();
    for p in placed {
        match &p.solid {
            Solid::Box(half) => out.push((p.frame, *half)),
            Solid::Mesh(path, scale) => {
                if !path.exists() {
                    let message = format!(
                        "{}: geom '{}' names the mesh file {}, which is absent",
                        file.display(),
                        p.name,
                        path.display()
                    );
                    if spec.skip_missing_meshes {
                        warnings.push(format!("{message}; left out (--skip-missing-meshes)"));
                        continue;
                    }
                    return Err(Error::invalid(
                        "mesh",
                        format!("{message} (or pass --skip-missing-meshes to leave it out)"),
                    ));
                }
                let ((vertices, faces), _) = crate::cloud::load_mesh(path, Units::M)?;
                let local: Vec<DVec3> = vertices
                    .iter()
                    .map(|v| DVec3::new(v.x as f64, v.y as f64, v.z as f64) * *scale)
                    .collect();
                for (center, half) in cover(&local, &faces, spec.mesh_boxes.max(1)) {
                    let frame = p.frame.then(&Pose {
                        p: center,
                        q: DQuat::IDENTITY,
                    });
                    out.push((frame, half));
                }
            }
        }
    }
    Ok(out)
}

/// A box of half sizes `half` at `frame` as a [`GripperBox`]: a rotation that only permutes
/// or flips the axes becomes an unrotated box with its sizes permuted.
fn gripper_box(frame: &Pose, half: DVec3) -> GripperBox {
    let m = DMat3::from_quat(frame.q);
    let c = frame.p;
    let center = [nano(c.x), nano(c.y), nano(c.z)];
    let axis_aligned = (0..3).all(|i| {
        let col = m.col(i).abs();
        (col.max_element() - 1.0).abs() < 1e-9
    });
    if axis_aligned {
        let r = DVec3::new(
            m.row(0).abs().dot(half),
            m.row(1).abs().dot(half),
            m.row(2).abs().dot(half),
        ) * 2.0;
        return GripperBox {
            center,
            size: [nano(r.x), nano(r.y), nano(r.z)],
            rpy: [0.0; 3],
        };
    }
    let pitch = (-m.x_axis.z).clamp(-1.0, 1.0).asin();
    let (roll, yaw) = if m.x_axis.z.abs() < 1.0 - 1e-12 {
        (m.y_axis.z.atan2(m.z_axis.z), m.x_axis.y.atan2(m.x_axis.x))
    } else {
        ((-m.z_axis.y).atan2(m.y_axis.y), 0.0)
    };
    let deg = |a: f64| {
        let d = a.to_degrees();
        if d.abs() < 1e-9 {
            0.0
        } else {
            nano(d)
        }
    };
    GripperBox {
        center,
        size: [nano(2.0 * half.x), nano(2.0 * half.y), nano(2.0 * half.z)],
        rpy: [deg(roll), deg(pitch), deg(yaw)],
    }
}

/// At most `n` boxes (centre, half sizes; in the mesh's frame, unrotated) whose union holds
/// every triangle's bounding box, so every vertex: the mesh's bounding box split again and
/// again, the box of most volume first, along its longest side at the median triangle
/// centre, each half shrunk to its triangles.
pub fn cover(vertices: &[DVec3], faces: &[[u32; 3]], n: usize) -> Vec<(DVec3, DVec3)> {
    let bound = |tris: &[usize]| {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for &t in tris {
            for &v in &faces[t] {
                lo = lo.min(vertices[v as usize]);
                hi = hi.max(vertices[v as usize]);
            }
        }
        (lo, hi)
    };
    let mut parts: Vec<(Vec<usize>, DVec3, DVec3, bool)> = Vec::new();
    let all: Vec<usize> = (0..faces.len()).collect();
    if all.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = bound(&all);
    parts.push((all, lo, hi, true));
    while parts.len() < n {
        let Some(k) = (0..parts.len()).filter(|&k| parts[k].3).max_by(|&a, &b| {
            let v = |k: usize| (parts[k].2 - parts[k].1).element_product();
            v(a).total_cmp(&v(b))
        }) else {
            break;
        };
        let (tris, lo, hi, _) = parts.swap_remove(k);
        let size = hi - lo;
        let axis = if size.x >= size.y && size.x >= size.z {
            0
        } else if size.y >= size.z {
            1
        } else {
            2
        };
        let centre = |t: usize| {
            faces[t]
                .iter()
                .map(|&v| vertices[v as usize][axis])
                .sum::<f64>()
                / 3.0
        };
        let mut keyed: Vec<(f64, usize)> = tris.iter().map(|&t| (centre(t), t)).collect();
        keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
        let half = keyed.len() / 2;
        if half == 0 {
            parts.push((tris, lo, hi, false));
            continue;
        }
        let (a, b): (Vec<usize>, Vec<usize>) = (
            keyed[..half].iter().map(|x| x.1).collect(),
            keyed[half..].iter().map(|x| x.1).collect(),
        );
        let (alo, ahi) = bound(&a);
        let (blo, bhi) = bound(&b);
        let vol = |l: DVec3, h: DVec3| (h - l).element_product();
        if vol(alo, ahi) + vol(blo, bhi) >= vol(lo, hi) {
            parts.push((tris, lo, hi, false));
            continue;
        }
        parts.push((a, alo, ahi, true));
        parts.push((b, blo, bhi, true));
    }
    parts
        .into_iter()
        .map(|(_, lo, hi, _)| ((lo + hi) * 0.5, ((hi - lo) * 0.5).max(DVec3::splat(1e-6))))
        .collect()
}
