//! Conversions between numpy and Python values and the library's: points, vectors, enums
//! by name, and text as the CLI would read it.

use crate::value_error;
use glam::Vec3;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// An (N, 3) array of any float type and memory order, as points.
pub(crate) fn points_of(array: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec3>> {
    let py = array.py();
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let a = np
        .getattr("ascontiguousarray")?
        .call((array,), Some(&kwargs))
        .map_err(|_| value_error(format!("{what} must be an (N, 3) array of numbers")))?;
    let a: PyReadonlyArray2<f64> = a
        .extract()
        .map_err(|_| value_error(format!("{what} must be an (N, 3) array of numbers")))?;
    let view = a.as_array();
    if view.ncols() != 3 {
        return Err(value_error(format!(
            "{what} must be an (N, 3) array, got shape {:?}",
            view.shape()
        )));
    }
    Ok(view
        .rows()
        .into_iter()
        .map(|r| Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32))
        .collect())
}

pub(crate) fn array_n3<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyAny> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    Array2::from_shape_vec((v.len(), 3), flat)
        .expect("N × 3 values")
        .into_pyarray(py)
        .into_any()
}

/// Text as the CLI would read it: `1,2,3` from a sequence of numbers.
pub(crate) fn text_of(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.extract::<String>() {
        return Ok(s);
    }
    if let Ok(v) = value.extract::<Vec<f64>>() {
        return Ok(v.iter().map(f64::to_string).collect::<Vec<_>>().join(","));
    }
    Ok(value.str()?.to_string())
}
