//! `Scorer`: a scoring engine kept across calls, and the poses it takes.

use std::path::Path;
use std::sync::Mutex;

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
/// One Scorer may be called from several threads at once: the calls take turns on the
/// engine (the GIL is released while one scores).
#[pyclass(module = "graspmap")]
pub(crate) struct Scorer {
    pub(crate) engine: Mutex<Engine>,
    pub(crate) backend: Backend,
}

/// The engine, even after a call that panicked while holding it.
fn lock(engine: &Mutex<Engine>) -> std::sync::MutexGuard<'_, Engine> {
    engine.lock().unwrap_or_else(|e| e.into_inner())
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
        Ok(Scorer {
            engine: Mutex::new(engine),
            backend,
        })
    }

    /// What scores: "cpu" or "gpu", and the adapter.
    #[getter]
    fn backend(&self) -> (String, String) {
        let engine = lock(&self.engine);
        let e = engine.engine();
        (e.backend.to_string(), e.adapter.clone())
    }

    /// Scores `poses` ((P, 7): px, py, pz, qx, qy, qz, qw, the gripper frame's origin and
    /// orientation) on `cloud` (as `graspmap.map` takes it) and returns their `Map` (`shell`,
    /// `dir`, `roll` are -1). Takes every option of `graspmap.map` but the pose grid
    /// (directions, grid, rolls, radius) and the picture; backend and adapter are the
    /// Scorer's own.
    #[pyo3(signature = (cloud, poses, normals=None, **options))]
    fn score(
        &self,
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
        let map = py
            .detach(|| {
                let mut engine = lock(&self.engine);
                let sampling = graspmap::map::SamplingInfo {
                    kind: "python".into(),
                    directions: None,
                    direction_count: None,
                    rolls: None,
                    radii: None,
                    poses_file: None,
                };
                prepared.score_with(&mut engine, set, sampling, &|_| {})
            })
            .map_err(py_error)?;
        finish(py, &o, &prepared, map)
    }

    /// The best grasps of a scene (SPEC §15), as `graspmap plan` finds them: `cloud` (a
    /// `Cloud`, a path or an (N, 3) array with `normals`) is split into a support plane and
    /// objects (`segment="plane"`, or `"labels"`: the file's label field), each object mapped coarsely (`coarse` directions and
    /// rolls, approach until contact), refined `rounds` times about its best `keep` poses,
    /// and the best `top` by `measure` (SPEC §16's `p_hold`) returned across objects, their
    /// contact midpoints at least `min_distance` apart, each keeping `clearance` (m) between
    /// the object and the palm face, fingertips and open pads, and `table_clearance` (m)
    /// between the table and the whole gripper. `support` (≥ 0) ranks by `logit(p_hold) +
    /// support · ln(1 + n)`, `n` the object's `ok` poses with contacts within 5 mm and an
    /// approach within 46° of the grasp's (0: by `measure` alone). `depth_scale` (a fraction,
    /// 0–0.2; 0: not checked) ranks the best 64 by their `measure` averaged over the grasp as
    /// planned and as a hand moving in until it touches would execute it were the view that
    /// much nearer or farther (a depth camera's scale error; needs a camera). `camera` is `--camera`: (X, Y, Z), `"file"` or a list of them; occlusion
    /// applies, and estimated normals face the first position. Takes the scoring options of
    /// `Scorer.score`. Returns a dict: `object` (K,), `score` (K,), `poses` (K, 7: px, py,
    /// pz, qx, qy, qz, qw), each measure (K,), `predicted` (K,: a contact on a point the
    /// completion predicted; `complete="none"` turns plan's completion off), `timings_s`,
    /// `objects` (plan.json's: each object's label, points, mass, `ok` count, `complete`, its
    /// `complete_candidates` and `complete_note`, …), `plane` and `note` (why there is no
    /// grasp, else None).
    #[pyo3(signature = (cloud, camera=None, segment="plane", top=5, measure="p_hold", normals=None, coarse=(256, 8), rounds=2, keep=16, min_distance=0.02, clearance=0.003, plane_tolerance=0.005, cluster_tolerance=0.01, min_cluster=50, table_clearance=0.002, support=0.0, depth_scale=0.03, **options))]
    #[allow(
        clippy::too_many_arguments,
        reason = "Python keywords, each with its default"
    )]
    fn plan<'py>(
        &self,
        py: Python<'py>,
        cloud: &Bound<'py, PyAny>,
        camera: Option<&Bound<'py, PyAny>>,
        segment: &str,
        top: usize,
        measure: &str,
        normals: Option<&Bound<'py, PyAny>>,
        coarse: (usize, usize),
        rounds: usize,
        keep: usize,
        min_distance: f32,
        clearance: f32,
        plane_tolerance: f32,
        cluster_tolerance: f32,
        min_cluster: usize,
        table_clearance: f32,
        support: f32,
        depth_scale: f32,
        options: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        use graspmap::workflows::plan::{plan, PlanOptions, Segmentation};
        let segmentation = match segment {
            "plane" => Segmentation::Plane,
            "labels" => Segmentation::Labels,
            _ => {
                return Err(value_error(format!(
                    "invalid segment: '{segment}' (plane or labels)"
                )))
            }
        };
        // `camera` is the option of that name, as `map` takes it.
        let options = match (camera, options) {
            (None, o) => o.cloned(),
            (Some(c), o) => {
                let d = o.map_or_else(|| Ok(PyDict::new(py)), |o| o.copy())?;
                d.set_item("camera", c)?;
                Some(d)
            }
        };
        let mut o = Options::parse(Path::new(""), options.as_ref(), false)?;
        o.inputs.backend = self.backend;
        // A `Cloud` is planned in place (a planner's loop passes the same one many times);
        // a path or an array is read first.
        let held = cloud.cast::<crate::cloud::Cloud>().ok();
        let owned;
        let cloud = match &held {
            Some(c) => {
                o.inputs.cloud = c.get().path.clone();
                &c.get().cloud
            }
            None => {
                owned = match object(py, cloud, normals, &mut o)? {
                    Some(c) => c,
                    None => {
                        let inputs = o.inputs.clone();
                        py.detach(|| {
                            graspmap::cloud::load(
                                &inputs.cloud,
                                &graspmap::map::pipeline::load_options(&inputs),
                            )
                        })
                        .map_err(py_error)?
                    }
                };
                &owned
            }
        };
        if let Some(path) = &o.completed_out {
            graspmap::views::complete::completed_format(path).map_err(py_error)?;
        }
        if let Some(path) = &o.normals_out {
            graspmap::cloud::CloudFormat::from_path(path).map_err(py_error)?;
        }
        let inputs = o.inputs.clone();
        let options = PlanOptions {
            segmentation,
            segment: graspmap::cloud::segment::SegmentOptions {
                plane_tolerance,
                cluster_tolerance,
                min_cluster,
                seed: inputs.load.seed,
            },
            coarse,
            rounds,
            keep,
            top,
            measure: measure.to_string(),
            min_distance,
            clearance,
            table_clearance,
            support,
            depth_scale,
            keep_completed: o.completed_out.is_some(),
            ..Default::default()
        };
        let p = py
            .detach(|| {
                let mut engine = lock(&self.engine);
                plan(&inputs, cloud, &options, &mut engine)
            })
            .map_err(py_error)?;
        if let (Some(path), Some(c)) = (&o.completed_out, &p.completed) {
            c.write(path).map_err(py_error)?;
        }
        crate::map::write_normals(&o, cloud)?;
        plan_dict(py, &p, &options)
    }
}

/// A plan as the dict `Scorer.plan` returns.
fn plan_dict<'py>(
    py: Python<'py>,
    p: &graspmap::workflows::plan::Plan,
    options: &graspmap::workflows::plan::PlanOptions,
) -> PyResult<Bound<'py, PyDict>> {
    use numpy::ndarray::Array2;
    use numpy::IntoPyArray;
    let d = PyDict::new(py);
    let g = &p.grasps;
    let reader = graspmap::map::measure_reader(&options.measure).map_err(py_error)?;
    d.set_item(
        "object",
        g.iter()
            .map(|x| x.object as i64)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "score",
        g.iter()
            .map(|x| x.score_value(reader))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    let poses = Array2::from_shape_fn((g.len(), 7), |(i, k)| {
        let (o, q) = (g[i].pose.origin, g[i].pose.rotation);
        [o.x, o.y, o.z, q.x, q.y, q.z, q.w][k]
    });
    d.set_item("poses", poses.into_pyarray(py))?;
    for m in graspmap::workflows::plan::PLAN_FIGURES {
        let r = graspmap::map::figure_reader(m).map_err(py_error)?;
        d.set_item(
            m,
            g.iter()
                .map(|x| r(&x.result))
                .collect::<Vec<_>>()
                .into_pyarray(py),
        )?;
    }
    d.set_item(
        "predicted",
        g.iter()
            .map(|x| x.predicted)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    let timings = PyDict::new(py);
    for (k, v) in &p.timings {
        timings.set_item(*k, *v)?;
    }
    d.set_item("timings_s", timings)?;
    let objects = pyo3::types::PyList::empty(py);
    for o in &p.objects {
        let e = PyDict::new(py);
        e.set_item("label", o.label)?;
        e.set_item("points", o.points)?;
        e.set_item("centre", o.centre.to_vec())?;
        e.set_item("extent", o.extent.to_vec())?;
        e.set_item("mass_kg", o.mass_kg)?;
        e.set_item("mass_source", o.mass_source.clone())?;
        e.set_item("poses_scored", o.poses_scored)?;
        e.set_item("ok", o.ok)?;
        e.set_item("complete", o.complete.clone())?;
        e.set_item("predicted_points", o.predicted_points)?;
        e.set_item("complete_seconds", o.complete_seconds)?;
        e.set_item("complete_note", o.complete_note.clone())?;
        // Through a JSON value, as plan.json is written: the same numbers.
        let tried = serde_json::to_value(&o.complete_candidates)
            .expect("json serialises")
            .to_string();
        e.set_item(
            "complete_candidates",
            py.import("json")?.call_method1("loads", (tried,))?,
        )?;
        objects.append(e)?;
    }
    d.set_item("objects", objects)?;
    d.set_item("plane", p.plane.map(|x| x.to_array().to_vec()))?;
    d.set_item("note", p.note.clone())?;
    Ok(d)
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
