//! graspmap for Python (SPEC §12): `load`, `map`, `Map`, `load_map`, `Scorer`, `best`,
//! numpy arrays in and out. The options are the CLI's long flags with `_` for `-`, with the
//! CLI's defaults; errors raise `ValueError` (bad input) or `RuntimeError` (the device),
//! with the CLI's messages. The GIL is released while scoring.
//!
//! One file a concept: `convert` (numpy and Python values to the library's), `options`
//! (keyword options), `cloud` (`Cloud`, `load`), `map` (`map`, `Map`, `load_map`, `best`),
//! `scorer` (`Scorer`), `sim` (what the pure-Python simulator takes from the library),
//! `calibrate` (`calibrate`: a `p_hold` model from trials), `dataset` (what the dataset
//! writer takes: input lists, shards, a gripper's TOML, Parquet bytes), `picture`
//! (`draw_grasps`, `write_png`: plan pictures of any points and grasps), and
//! this module (errors, the module's contents).

use graspmap::Error;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod calibrate;
#[path = "../../src/cli/mod.rs"]
#[allow(
    dead_code,
    unreachable_pub,
    reason = "the binary's command line, of which Python calls run_cli"
)]
mod cli;
mod cloud;
mod convert;
mod dataset;
mod map;
mod options;
mod picture;
mod scorer;
mod sim;

/// A library error as the Python exception the CLI's message belongs to.
fn py_error(e: Error) -> PyErr {
    match e {
        Error::Gpu(_) => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A `ValueError` with `message`.
fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// The `graspmap` command line run in this process (`argv` as `sys.argv`: the program's
/// name first): its exit code. The package's `graspmap` command is this call.
#[pyfunction]
fn command_line(py: Python<'_>, argv: Vec<String>) -> u8 {
    py.detach(|| cli::run_cli(argv))
}

/// graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.
#[pymodule]
#[pyo3(name = "_core")]
fn graspmap_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(command_line, m)?)?;
    m.add_function(wrap_pyfunction!(options::options_table, m)?)?;
    m.add_function(wrap_pyfunction!(sim::load_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(sim::gripper_json, m)?)?;
    m.add_function(wrap_pyfunction!(sim::quiet_window_system, m)?)?;
    m.add_function(wrap_pyfunction!(sim::ranking, m)?)?;
    m.add_function(wrap_pyfunction!(sim::outcomes, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(dataset::gather_meshes, m)?)?;
    m.add_function(wrap_pyfunction!(dataset::shard, m)?)?;
    m.add_function(wrap_pyfunction!(dataset::gripper_toml, m)?)?;
    m.add_function(wrap_pyfunction!(dataset::parquet_bytes, m)?)?;
    m.add("DEFAULT_FORCE", graspmap::gripper::DEFAULT_FORCE)?;
    m.add("RANKED_MEASURES", sim::ranked_measures())?;
    m.add_function(wrap_pyfunction!(cloud::load, m)?)?;
    m.add_function(wrap_pyfunction!(map::map, m)?)?;
    m.add_function(wrap_pyfunction!(map::load_map, m)?)?;
    m.add_function(wrap_pyfunction!(map::best, m)?)?;
    m.add_function(wrap_pyfunction!(map::colormap, m)?)?;
    m.add_function(wrap_pyfunction!(picture::draw_grasps, m)?)?;
    m.add_function(wrap_pyfunction!(picture::write_png, m)?)?;
    m.add_class::<cloud::Cloud>()?;
    m.add_class::<map::Map>()?;
    m.add_class::<scorer::Scorer>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let mapping = m.py().import("collections.abc")?.getattr("Mapping")?;
    mapping.call_method1("register", (m.getattr("Map")?,))?;
    Ok(())
}
