//! The keyword options of `map` and `Scorer.score`: the library's table of options
//! (`graspmap::options`), read through the same `Settings::set` as the command line's flags,
//! so they take the same values and defaults and give the same messages. Python adds `out`
//! (write the files there), `no_render` and `quiet` (the CLI's `map` flags).

use std::path::{Path, PathBuf};

use crate::convert::text_of;
use crate::py_error;
use graspmap::cloud::PcdData;
use graspmap::map::pipeline::RadiusSpec;
use graspmap::options::{self, Group, Settings};
use graspmap::render::PictureSpec;
use graspmap::{Directions, Inputs};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

/// Every option of `map` and `score`, with the CLI's defaults.
#[derive(Clone, Debug)]
pub(crate) struct Options {
    pub(crate) inputs: Inputs,
    pub(crate) directions: Directions,
    pub(crate) rolls: usize,
    pub(crate) radius: RadiusSpec,
    pub(crate) normals_out: Option<PathBuf>,
    pub(crate) completed_out: Option<PathBuf>,
    pub(crate) pcd_data: PcdData,
    pub(crate) out: Option<PathBuf>,
    pub(crate) grid: bool,
    pub(crate) picture: PictureSpec,
    pub(crate) no_render: bool,
}

/// The keywords Python adds to the table's: `Scorer.score` and `map` take `out` and
/// `quiet`, `map` also `no_render`.
const OWN: [&str; 2] = ["out", "quiet"];
const MAP_OWN: [&str; 1] = ["no_render"];

/// The groups of the table a call takes: `Scorer.score` every option but the pose grid
/// and the picture; `map` all.
fn groups(grid: bool) -> &'static [Group] {
    if grid {
        &[Group::Load, Group::Scoring, Group::Grid, Group::Picture]
    } else {
        &[Group::Load, Group::Scoring]
    }
}

/// Every keyword a call takes, in the table's order.
pub(crate) fn keywords(grid: bool) -> Vec<&'static str> {
    let mut names: Vec<&str> = options::OPTIONS
        .iter()
        .filter(|o| groups(grid).contains(&o.group))
        .map(|o| o.name)
        .collect();
    names.extend(OWN);
    if grid {
        names.extend(MAP_OWN);
    }
    names
}

/// The texts a keyword's value stands for, as the command line would read them: a
/// repeated option (`camera`) takes a list of values, a switch `True` or `False`.
fn texts(value: &Bound<'_, PyAny>, o: &options::OptionDef) -> PyResult<Vec<String>> {
    if o.is_switch() {
        let on: bool = value.extract().map_err(|_| {
            PyValueError::new_err(format!("invalid {}: expected True or False", o.name))
        })?;
        return Ok(vec![on.to_string()]);
    }
    if value.is_instance_of::<PyBool>() {
        return Err(PyValueError::new_err(format!(
            "invalid {}: expected a value, not True or False",
            o.name
        )));
    }
    // A dict (`gripper=`) is its keys as JSON, which the library's reader takes.
    if value.is_instance_of::<PyDict>() {
        let json = value.py().import("json")?.call_method1("dumps", (value,))?;
        return Ok(vec![json.extract()?]);
    }
    let single = value.is_instance_of::<PyString>() || value.extract::<Vec<f64>>().is_ok();
    if o.repeated && !single {
        if let Ok(items) = value.extract::<Vec<Bound<'_, PyAny>>>() {
            return items.iter().map(text_of).collect();
        }
    }
    Ok(vec![text_of(value)?])
}

impl Options {
    /// The options in `kwargs` (the grid's and the picture's too when `grid`), over the
    /// CLI's defaults; an unknown keyword raises `TypeError`, a bad value `ValueError`
    /// with the library's message.
    pub(crate) fn parse(
        cloud: &Path,
        kwargs: Option<&Bound<'_, PyDict>>,
        grid: bool,
    ) -> PyResult<Self> {
        let mut settings = Settings::new(cloud);
        let mut out = None;
        let mut no_render = false;
        if let Some(kwargs) = kwargs {
            for (key, value) in kwargs.iter() {
                let key: String = key.extract()?;
                let known = keywords(grid);
                if !known.contains(&key.as_str()) {
                    return Err(PyTypeError::new_err(format!(
                        "unknown option '{key}' (the options are {})",
                        known.join(", ")
                    )));
                }
                if value.is_none() {
                    continue;
                }
                match key.as_str() {
                    "out" => {
                        out =
                            Some(value.extract::<PathBuf>().map_err(|_| {
                                PyValueError::new_err("invalid out: expected a folder")
                            })?)
                    }
                    // The CLI's quiet: Python prints nothing anyway.
                    "quiet" => {}
                    "no_render" => {
                        no_render = value.extract().map_err(|_| {
                            PyValueError::new_err("invalid no_render: expected True or False")
                        })?
                    }
                    name => {
                        let o = options::option(name).expect("a keyword of the table");
                        for text in texts(&value, o)? {
                            settings.set(name, &text).map_err(py_error)?;
                        }
                    }
                }
            }
        }
        Ok(Options {
            inputs: settings.inputs(),
            directions: settings.directions(),
            rolls: settings.rolls,
            radius: settings.radius.clone(),
            normals_out: settings.normals_out.clone(),
            completed_out: settings.completed_out.clone(),
            pcd_data: settings.pcd_data,
            out,
            grid,
            picture: settings.picture(),
            no_render,
        })
    }
}

/// The page's look (`Map.to_html`, `Map.show`) from the page's options in `kwargs` (the
/// table's options marked for the page: measure, aggregate, shell, view, cut, colormap,
/// background), over the CLI's defaults; any other keyword raises `TypeError`.
pub(crate) fn page_picture(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<PictureSpec> {
    let mut settings = Settings::new("");
    let known: Vec<&str> = options::page_options().map(|o| o.name).collect();
    for (key, value) in kwargs.into_iter().flat_map(|k| k.iter()) {
        let key: String = key.extract()?;
        let Some(o) = options::page_options().find(|o| o.name == key) else {
            return Err(PyTypeError::new_err(format!(
                "unknown option '{key}' (the page's options are {})",
                known.join(", ")
            )));
        };
        if value.is_none() {
            continue;
        }
        for text in texts(&value, o)? {
            settings.set(o.name, &text).map_err(py_error)?;
        }
    }
    Ok(settings.picture())
}

/// The library's table of options, as `map` and `Scorer.score` take them: a list of dicts
/// with `name`, `group` ("load", "scoring", "grid", "picture"), `default` (text or None),
/// `help`, `value` (the value's name; None for a switch), `choices`, `repeated` and `page`
/// (whether `Map.to_html` and `graspmap view` take it too).
#[pyfunction]
pub(crate) fn options_table<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    options::OPTIONS
        .iter()
        .map(|o| {
            let d = PyDict::new(py);
            d.set_item("name", o.name)?;
            let group = match o.group {
                Group::Load => "load",
                Group::Scoring => "scoring",
                Group::Grid => "grid",
                Group::Picture => "picture",
            };
            d.set_item("group", group)?;
            d.set_item("default", o.default)?;
            d.set_item("help", o.help)?;
            d.set_item("value", o.value_name)?;
            let choices: Vec<&str> = o.choices.iter().map(|(n, _)| *n).collect();
            d.set_item("choices", choices)?;
            d.set_item("repeated", o.repeated)?;
            d.set_item("page", o.page)?;
            Ok(d)
        })
        .collect()
}
