//! What the pure-Python physics trials (`graspmap.sim`, SPEC §13) take from the library:
//! the meshes the Rust readers parse, grippers resolved as the CLI resolves them, and the
//! rankings `graspmap validate` reports, so that none of these exists twice.

use std::path::PathBuf;

use graspmap::base::names::Named;
use graspmap::cloud::Units;
use graspmap::workflows::validate::{rank_outcomes, ranking as rank, Ranking};
use graspmap::Gripper;
use numpy::ndarray::Array2;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{py_error, value_error};

/// Reads a triangle mesh (PLY, OBJ, STL) as the CLI's readers do: `(vertices, faces)`, an
/// (V, 3) float64 array in metres and an (F, 3) int64 array of vertex indices. A file
/// without faces raises `ValueError`.
#[pyfunction]
#[pyo3(signature = (path, units="m"))]
pub(crate) fn load_mesh<'py>(
    py: Python<'py>,
    path: PathBuf,
    units: &str,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let units = Units::from_name(units).map_err(|e| value_error(format!("invalid units: {e}")))?;
    let ((vertices, faces), warnings) = py
        .detach(|| graspmap::cloud::load_mesh(&path, units))
        .map_err(py_error)?;
    let warn = py.import("warnings")?;
    for w in warnings {
        warn.call_method1("warn", (w,))?;
    }
    let v = Array2::from_shape_fn((vertices.len(), 3), |(i, k)| vertices[i][k] as f64);
    let f = Array2::from_shape_fn((faces.len(), 3), |(i, k)| faces[i][k] as i64);
    Ok((v.into_pyarray(py).into_any(), f.into_pyarray(py).into_any()))
}

/// Quiets Mesa's window-system probing on a headless machine, as the CLI does: when
/// `XDG_RUNTIME_DIR` names no folder, it is pointed at a private empty one. For worker
/// processes, before their first map.
#[pyfunction]
pub(crate) fn quiet_window_system() {
    graspmap::gpu::quiet_window_system();
}

/// A gripper as `gripper=` takes it — a preset name, a TOML file, or the TOML's keys as
/// JSON — as JSON: SPEC §14's boxes (`pad`, `palm`, `finger`; a jaw converted), `force`
/// (newtons, the default when the TOML has none) and, for SPEC §2's jaw, its six keys.
#[pyfunction]
pub(crate) fn gripper_json(py: Python<'_>, spec: &str) -> PyResult<String> {
    let g = py.detach(|| Gripper::resolve(spec)).map_err(py_error)?;
    // Through text, so that each f32 reads as the decimal it was written as.
    let text = serde_json::to_string(&g.boxes()).map_err(|e| value_error(e.to_string()))?;
    let mut v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| value_error(e.to_string()))?;
    v["force"] = serde_json::json!(decimal(g.force()));
    if let graspmap::gripper::Shape::Jaw(j) = g.shape() {
        for (key, x) in j.fields() {
            v[key] = serde_json::json!(decimal(x));
        }
    }
    Ok(v.to_string())
}

/// An f32 as the decimal it was written as (0.1, not 0.10000000149).
fn decimal(v: f32) -> f64 {
    v.to_string().parse::<f64>().unwrap_or(v as f64)
}

/// The measures ranked against physical outcomes (`validate`, `graspmap.sim`): each map
/// column name and whether a lower value is the better grasp (ranked by its negative).
pub(crate) fn ranked_measures() -> Vec<(&'static str, bool)> {
    use graspmap::workflows::validate::{LOWER_IS_BETTER, RANKED_MEASURES};
    RANKED_MEASURES
        .iter()
        .chain(graspmap::map::ROBUST_COLUMNS.iter())
        .map(|n| (*n, LOWER_IS_BETTER.contains(n)))
        .collect()
}

/// How well `values` (higher is better; ties by position) rank an `outcome` (booleans):
/// `{"top": {k: success of the best k}, "auc": ROC AUC or None}`, as `graspmap validate`
/// computes them (SPEC §13).
#[pyfunction]
pub(crate) fn ranking<'py>(
    py: Python<'py>,
    values: Vec<f32>,
    outcome: Vec<bool>,
) -> PyResult<Bound<'py, PyDict>> {
    if values.len() != outcome.len() {
        return Err(value_error(format!(
            "values and outcome differ in length ({} and {})",
            values.len(),
            outcome.len()
        )));
    }
    ranking_dict(py, &rank(&values, &outcome))
}

/// A ranking as `{"top": {k: rate}, "auc": ROC AUC or None}`.
fn ranking_dict<'py>(py: Python<'py>, r: &Ranking) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let top = PyDict::new(py);
    for (k, v) in &r.top {
        top.set_item(*k, *v)?;
    }
    d.set_item("top", top)?;
    d.set_item("auc", r.auc)?;
    Ok(d)
}

/// The measure `columns` (`(name, one value per trial)`, in order) ranked against `held`
/// over the executed `ok` trials, as `graspmap validate` reports them (SPEC §13): a dict of
/// `blocked`, `executed_ok`, `random_ok`, `random_ok_stable` and `held` (per measure, in the
/// columns' order, its `ranking`).
#[pyfunction]
#[pyo3(signature = (ok, blocked, held, stable, columns))]
pub(crate) fn outcomes<'py>(
    py: Python<'py>,
    ok: Vec<bool>,
    blocked: Vec<bool>,
    held: Vec<bool>,
    stable: Option<Vec<bool>>,
    columns: Vec<(String, Vec<f32>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = held.len();
    let lengths = [ok.len(), blocked.len(), stable.as_ref().map_or(n, Vec::len)];
    let mut all = lengths
        .into_iter()
        .chain(columns.iter().map(|(_, c)| c.len()));
    if all.any(|l| l != n) {
        return Err(value_error(format!(
            "every outcome and measure column needs {n} values, one a trial"
        )));
    }
    let o = rank_outcomes(&ok, &blocked, &held, stable.as_deref(), &columns);
    let d = PyDict::new(py);
    d.set_item("blocked", o.blocked)?;
    d.set_item("executed_ok", o.executed_ok)?;
    d.set_item("random_ok", o.random_ok)?;
    d.set_item("random_ok_stable", o.random_ok_stable)?;
    let measures = PyDict::new(py);
    for (name, _) in &columns {
        measures.set_item(name, ranking_dict(py, &o.held[name.as_str()])?)?;
    }
    d.set_item("held", measures)?;
    Ok(d)
}
