//! `Scorer`: a scoring engine kept across calls, and the poses it takes.

use std::path::Path;

use crate::cloud::object;
use crate::map::{finish, prepare, Map};
use crate::options::Options;
use crate::{py_error, value_error};
use graspmap::poses::{GridIndex, PoseSet};
use graspmap::score::Scorer as Engine;
use graspmap::Backend;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A scoring engine kept across calls: its device, pipelines and buffers stay open, so a
/// planner can score new clouds and poses quickly. `backend` is "auto" (a real GPU when
/// there is one, else the CPU), "cpu" or "gpu"; `adapter` picks a GPU by a part of its name.
#[pyclass(module = "graspmap")]
pub(crate) struct Scorer {
    pub(crate) engine: Engine,
    pub(crate) backend: Backend,
}

#[pymethods]
impl Scorer {
    #[new]
    #[pyo3(signature = (backend="auto", adapter=None))]
    fn new(py: Python<'_>, backend: &str, adapter: Option<String>) -> PyResult<Self> {
        let backend = match backend {
            "auto" => Backend::Auto,
            "cpu" => Backend::Cpu,
            "gpu" => Backend::Gpu,
            _ => {
                return Err(value_error(format!(
                    "invalid backend: '{backend}' (auto, cpu or gpu)"
                )))
            }
        };
        let engine = py
            .detach(|| Engine::new(backend, adapter.as_deref()))
            .map_err(py_error)?;
        Ok(Scorer { engine, backend })
    }

    /// What scores: "cpu" or "gpu", and the adapter.
    #[getter]
    fn backend(&self) -> (String, String) {
        let e = self.engine.engine();
        (e.backend.to_string(), e.adapter.clone())
    }

    /// Scores `poses` ((P, 7): px, py, pz, qx, qy, qz, qw, the gripper frame's origin and
    /// orientation) on `cloud` (as `graspmap.map` takes it) and returns their `Map` (`shell`,
    /// `dir`, `roll` are -1). Takes every option of `graspmap.map` but the pose grid
    /// (directions, grid, rolls, radius) and the picture; backend and adapter are the
    /// Scorer's own.
    #[pyo3(signature = (cloud, poses, normals=None, **options))]
    fn score(
        &mut self,
        py: Python<'_>,
        cloud: &Bound<'_, PyAny>,
        poses: &Bound<'_, PyAny>,
        normals: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Map> {
        let mut o = Options::parse(Path::new(""), options, false)?;
        o.inputs.backend = self.backend;
        let loaded = object(py, cloud, normals, &mut o)?;
        let set = pose_set(poses)?;
        let prepared = prepare(py, &o, loaded)?;
        let engine = &mut self.engine;
        let map = py
            .detach(|| {
                let sampling = graspmap::map::SamplingInfo {
                    kind: "python".into(),
                    directions: None,
                    direction_count: None,
                    rolls: None,
                    radii: None,
                    poses_file: None,
                };
                prepared.score_with(engine, set, sampling, &|_| {})
            })
            .map_err(py_error)?;
        finish(py, &o, &prepared, map)
    }
}

/// A (P, 7) array of `px,py,pz,qx,qy,qz,qw` as poses (quaternions normalised, `qw ≥ 0`).
pub(crate) fn pose_set(poses: &Bound<'_, PyAny>) -> PyResult<PoseSet> {
    let py = poses.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let a = py
        .import("numpy")?
        .getattr("ascontiguousarray")?
        .call((poses,), Some(&kwargs))
        .map_err(|_| value_error("poses must be a (P, 7) array"))?;
    let a: PyReadonlyArray2<f64> = a
        .extract()
        .map_err(|_| value_error("poses must be a (P, 7) array: px,py,pz,qx,qy,qz,qw"))?;
    let view = a.as_array();
    if view.ncols() != 7 {
        return Err(value_error(format!(
            "poses must be a (P, 7) array (px,py,pz,qx,qy,qz,qw), got shape {:?}",
            view.shape()
        )));
    }
    let mut set = PoseSet::default();
    for (i, r) in view.rows().into_iter().enumerate() {
        let v: Vec<f32> = r.iter().map(|x| *x as f32).collect();
        if !v.iter().all(|x| x.is_finite()) {
            return Err(value_error(format!("pose {i}: not finite: {v:?}")));
        }
        let values: [f32; 7] = v.try_into().expect("7 columns");
        let (pose, _) = graspmap::poses::pose_from_values(values)
            .map_err(|m| value_error(format!("pose {i}: {m}")))?;
        set.poses.push(pose);
        set.index.push(GridIndex::NONE);
    }
    Ok(set)
}
