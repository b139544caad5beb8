//! `graspmap.calibrate`: a `p_hold` model fitted from executed trials (SPEC §16), as
//! `graspmap calibrate` fits it.

use std::path::PathBuf;

use graspmap::workflows::calibrate::{
    calibrate as fit, calibrate_files, read_trials, CalibrateOptions,
};
use pyo3::prelude::*;

use crate::py_error;

/// Fits a model from the trials files `trials` (a path or a list of paths: graspmap-sim's
/// `trials.csv` or `picks.csv`), with the model's `features` (default the shipped
/// model's) and an L2 penalty `l2`; writes it to `out` when given; returns the model's
/// JSON as a dict.
#[pyfunction]
#[pyo3(signature = (trials, out=None, features=None, l2=1.0))]
pub(crate) fn calibrate<'py>(
    py: Python<'py>,
    trials: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    features: Option<Vec<String>>,
    l2: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let paths: Vec<PathBuf> = match trials.extract::<PathBuf>() {
        Ok(p) => vec![p],
        Err(_) => trials.extract()?,
    };
    let mut options = CalibrateOptions {
        l2,
        command: "graspmap.calibrate".into(),
        ..Default::default()
    };
    if let Some(f) = features {
        options.features = f;
    }
    let doc = py
        .detach(|| match &out {
            Some(path) => calibrate_files(&paths, path, &options),
            None => read_trials(&paths, &options.features).and_then(|t| fit(&t, &options)),
        })
        .map_err(py_error)?;
    let text = serde_json::to_string(&doc).expect("json");
    py.import("json")?.call_method1("loads", (text,))
}
