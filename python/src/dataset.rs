//! What the pure-Python dataset writer (`graspmap.sim.datasets`, issue 31) takes from the
//! library, so that none of it exists twice: `batch`'s input list and shards, a gripper's
//! TOML, and `map.parquet`'s writer.

use std::path::PathBuf;

use graspmap::map::table::{Column, Table};
use graspmap::workflows::batch::{gather_where, Shard};
use graspmap::Gripper;
use numpy::PyReadonlyArray1;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::{py_error, value_error};

/// The meshes `inputs` name, as `graspmap batch` lists its objects: a file, each PLY, OBJ or
/// STL file of a folder (not its subfolders), or each row of a manifest CSV (a `path`
/// column, relative to the manifest); sorted by path, each once, their stems distinct.
#[pyfunction]
pub(crate) fn gather_meshes(py: Python<'_>, inputs: Vec<PathBuf>) -> PyResult<Vec<PathBuf>> {
    let objects = py
        .detach(|| gather_where(&inputs, graspmap::cloud::is_mesh_format))
        .map_err(py_error)?;
    Ok(objects.into_iter().map(|o| o.path).collect())
}

/// A shard as `graspmap batch --shard` takes it: `"K/N"` (1-based), or `"auto"` from a
/// Slurm job array or a Kubernetes Indexed Job (`shards` = its completions), as a 0-based
/// `(index, count)`.
#[pyfunction]
#[pyo3(signature = (spec, shards=None))]
pub(crate) fn shard(spec: &str, shards: Option<usize>) -> PyResult<(usize, usize)> {
    let s = if spec == "auto" {
        Shard::from_env(|k| std::env::var(k).ok(), shards)
    } else {
        Shard::parse(spec)
    }
    .map_err(|e| value_error(format!("invalid shard: {e}")))?;
    Ok((s.index, s.count))
}

/// A gripper (a preset, a TOML file, or its keys as JSON) as TOML, in the form it was
/// given: what `graspmap gripper` reads back as the same gripper.
#[pyfunction]
pub(crate) fn gripper_toml(py: Python<'_>, spec: &str) -> PyResult<String> {
    let g = py.detach(|| Gripper::resolve(spec)).map_err(py_error)?;
    Ok(g.to_toml())
}

/// The bytes of a Parquet file of `columns` (`(name, values)` in order, each an int64 or
/// float32 numpy array or a list of str), as `map.parquet` is written.
#[pyfunction]
pub(crate) fn parquet_bytes<'py>(
    py: Python<'py>,
    columns: Vec<(String, Bound<'py, PyAny>)>,
) -> PyResult<Bound<'py, PyBytes>> {
    let mut table = Table::default();
    for (name, values) in columns {
        let column = if let Ok(v) = values.extract::<PyReadonlyArray1<'py, i64>>() {
            Column::Int(v.as_array().to_vec())
        } else if let Ok(v) = values.extract::<PyReadonlyArray1<'py, f32>>() {
            Column::Float(v.as_array().to_vec())
        } else if let Ok(v) = values.extract::<Vec<String>>() {
            Column::Text(v)
        } else {
            return Err(value_error(format!(
                "column {name}: an int64 or float32 array or a list of str"
            )));
        };
        if table.rows() != column.len() && !table.columns.is_empty() {
            return Err(value_error(format!(
                "column {name}: {} values, the others {}",
                column.len(),
                table.rows()
            )));
        }
        table.push(name, column);
    }
    let bytes = py.detach(|| table.to_parquet_bytes()).map_err(py_error)?;
    Ok(PyBytes::new(py, &bytes))
}
