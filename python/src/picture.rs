//! `draw_grasps`: the pictures `graspmap plan` draws, for any points and grasps from Python —
//! the points by segment (the table grey), each grasp as the gripper's boxes at its pose
//! with the fingers at its width, coloured by its value and numbered, seen from a camera
//! and from the side; `write_png` writes such a picture.

use std::path::PathBuf;

use glam::Vec3;
use graspmap::render::plan::{draw_plan, DrawnGrasp, PlanPicture};
use graspmap::score::Backend;
use graspmap::{Gripper, Pose};
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray3};
use pyo3::prelude::*;

use crate::convert::points_of;
use crate::{py_error, value_error};

/// Two pictures as (H, W, 4) uint8 arrays: from the camera, and from the side.
type Pictures<'py> = (Bound<'py, PyArray3<u8>>, Bound<'py, PyArray3<u8>>);

/// A picture's RGBA bytes as an (H, W, 4) uint8 array.
fn rgba_array<'py>(py: Python<'py>, p: &graspmap::render::Picture) -> Bound<'py, PyArray3<u8>> {
    Array3::from_shape_vec((p.height, p.width, 4), p.rgba.clone())
        .expect("H × W × 4 bytes")
        .into_pyarray(py)
}

/// Draws `points` and `grasps` as `graspmap plan` draws a plan: returns the picture from
/// `camera` and the one from the side, each an (H, W, 4) uint8 array, and writes them to
/// `out` and `side_out` as PNG when given.
///
/// points: (N, 3); normals: (N, 3) or None (each point lit as if it faced the camera);
/// segments: N integers, 0 the table, k ≥ 1 object k, −1 none [every point object 1];
/// grasps: (K, 7) wrist poses px,py,pz,qx,qy,qz,qw, best first; widths: K finger widths
/// [open]; values: K scores in [0, 1], the boxes' colours [1]; gripper: a preset, a TOML
/// file; camera: where the view was taken from [35° above the table]; up: the table's up
/// [+z]; size: (width, height) pixels.
#[pyfunction]
#[pyo3(signature = (points, grasps=None, widths=None, values=None, segments=None, normals=None,
    gripper="jaw-100", camera=None, up=None, title="", measure="p_hold", size=(1024, 768),
    backend="auto", out=None, side_out=None))]
#[allow(
    clippy::too_many_arguments,
    reason = "Python's keyword arguments, each with its default"
)]
pub(crate) fn draw_grasps<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    grasps: Option<&Bound<'py, PyAny>>,
    widths: Option<Vec<f32>>,
    values: Option<Vec<f32>>,
    segments: Option<Vec<i64>>,
    normals: Option<&Bound<'py, PyAny>>,
    gripper: &str,
    camera: Option<[f32; 3]>,
    up: Option<[f32; 3]>,
    title: &str,
    measure: &str,
    size: (u32, u32),
    backend: &str,
    out: Option<PathBuf>,
    side_out: Option<PathBuf>,
) -> PyResult<Pictures<'py>> {
    use graspmap::base::names::Named;
    let points = points_of(points, "points")?;
    let n = points.len();
    let camera = camera.map(Vec3::from);
    let normals = match normals {
        Some(a) => points_of(a, "normals")?,
        None => points
            .iter()
            .map(|p| camera.map_or(Vec3::Z, |c| (c - *p).normalize_or(Vec3::Z)))
            .collect(),
    };
    if normals.len() != n {
        return Err(value_error(format!(
            "{} normals for {n} points",
            normals.len()
        )));
    }
    let segments: Vec<u32> = match segments {
        Some(s) if s.len() != n => {
            return Err(value_error(format!("{} segments for {n} points", s.len())))
        }
        Some(s) => s
            .iter()
            .map(|&k| {
                if k < 0 {
                    graspmap::render::plan::UNSEGMENTED
                } else {
                    k as u32
                }
            })
            .collect(),
        None => vec![1; n],
    };
    let poses: Vec<Pose> = match grasps {
        None => Vec::new(),
        Some(g) => crate::scorer::pose_set(g)?.poses,
    };
    let k = poses.len();
    let widths = widths.unwrap_or_else(|| vec![0.0; k]);
    let values = values.unwrap_or_else(|| vec![1.0; k]);
    if widths.len() != k || values.len() != k {
        return Err(value_error(format!(
            "{k} grasps, {} widths and {} values: give one of each per grasp",
            widths.len(),
            values.len()
        )));
    }
    let drawn: Vec<DrawnGrasp> = poses
        .iter()
        .zip(&widths)
        .zip(&values)
        .map(|((&pose, &width), &value)| DrawnGrasp {
            pose,
            width,
            value: value.clamp(0.0, 1.0),
        })
        .collect();
    let gripper = py.detach(|| Gripper::resolve(gripper)).map_err(py_error)?;
    let backend = Backend::from_name(backend).map_err(value_error)?;
    let picture = PlanPicture {
        points: &points,
        normals: normals.into(),
        segments: &segments,
        grasps: &drawn,
        gripper: &gripper,
        camera,
        up: up.map_or(Vec3::Z, Vec3::from),
        measure,
        title,
    };
    let [front, side] = py
        .detach(|| draw_plan(&picture, size, backend, None))
        .map_err(py_error)?;
    for (path, p) in [(&out, &front), (&side_out, &side)] {
        if let Some(path) = path {
            p.save_png(path).map_err(py_error)?;
        }
    }
    Ok((rgba_array(py, &front), rgba_array(py, &side)))
}

/// Writes an (H, W, 4) or (H, W, 3) uint8 array as a PNG file (whole or not at all).
#[pyfunction]
pub(crate) fn write_png(image: &Bound<'_, PyAny>, path: PathBuf) -> PyResult<()> {
    let a: PyReadonlyArray3<u8> = image
        .extract()
        .map_err(|_| value_error("image must be an (H, W, 4) or (H, W, 3) uint8 array"))?;
    let v = a.as_array();
    let (h, w, c) = v.dim();
    if !(c == 3 || c == 4) || h == 0 || w == 0 {
        return Err(value_error(format!(
            "image must be an (H, W, 4) or (H, W, 3) uint8 array, got shape {:?}",
            v.shape()
        )));
    }
    let mut rgba = Vec::with_capacity(h * w * 4);
    for y in 0..h {
        for x in 0..w {
            let px = [v[[y, x, 0]], v[[y, x, 1]], v[[y, x, 2]]];
            let alpha = if c == 4 { v[[y, x, 3]] } else { 255 };
            rgba.extend_from_slice(&[px[0], px[1], px[2], alpha]);
        }
    }
    graspmap::render::Picture {
        rgba,
        width: w,
        height: h,
        views: Vec::new(),
        bar: graspmap::render::Rect {
            x: 0,
            y: 0,
            w: 0,
            h: 0,
        },
        engine: String::new(),
    }
    .save_png(&path)
    .map_err(py_error)
}
