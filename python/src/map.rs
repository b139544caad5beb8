//! `map` (a map of every pose on shells), `Map` (its columns as numpy arrays), `load_map`
//! and `best`.

use std::path::{Path, PathBuf};

use crate::cloud::object;
use crate::options::Options;
use crate::{py_error, value_error};
use graspmap::map::folder::MapTable;
use graspmap::map::table::{Column, Table};
use graspmap::render::{picture, MapScene};
use graspmap::workflows::best::{best as rank, BestOptions};
use graspmap::{Cloud as CoreCloud, GraspMap};
use numpy::IntoPyArray;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

/// The object prepared for scoring (points, normals, centre of mass) with the GIL released.
pub(crate) fn prepare(
    py: Python<'_>,
    options: &Options,
    cloud: Option<CoreCloud>,
) -> PyResult<graspmap::Prepared> {
    let inputs = options.inputs.clone();
    py.detach(|| match cloud {
        Some(c) => graspmap::map::pipeline::prepare_cloud(&inputs, c),
        None => graspmap::prepare(&inputs),
    })
    .map_err(py_error)
}

/// Scores every pose on shells about the object and returns the `Map`.
///
/// `cloud`: a `Cloud` from `graspmap.load`, a file path, or an (N, 3) array of points
/// (float32 or float64, any memory order) with `normals` beside it (estimated when None).
/// normals=None: an (N, 3) array for points, or for a file "auto", "file" or "estimate".
///
/// Options: the CLI's long flags with `_` for `-` and the CLI's defaults, from the library's
/// table of options (listed below by `graspmap.map`'s help); `out=DIR` writes map.csv,
/// map.json and map.png there, as the CLI does (`no_render=True`: no map.png).
#[pyfunction]
#[pyo3(signature = (cloud, normals=None, **options))]
pub(crate) fn map(
    py: Python<'_>,
    cloud: &Bound<'_, PyAny>,
    normals: Option<&Bound<'_, PyAny>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<Map> {
    let mut o = Options::parse(Path::new(""), options, true)?;
    let normals = match normals {
        Some(n) if n.is_instance_of::<PyString>() => {
            let d = PyDict::new(py);
            d.set_item("normals", n)?;
            o.inputs.load.normals = Options::parse(Path::new(""), Some(&d), false)?
                .inputs
                .load
                .normals;
            None
        }
        other => other,
    };
    let loaded = object(py, cloud, normals, &mut o)?;
    let prepared = prepare(py, &o, loaded)?;
    let grid = (o.directions, o.rolls, o.radius.clone());
    let map = py
        .detach(|| {
            let mut scorer = prepared.scorer()?;
            prepared.map_grid_with(&mut scorer, grid.0, grid.1, &grid.2, &|_| {})
        })
        .map_err(py_error)?;
    finish(py, &o, &prepared, map)
}

/// Writes `c` with its normals when `normals_out` asks (a .pcd with `pcd_data`).
pub(crate) fn write_normals(o: &Options, c: &graspmap::cloud::Cloud) -> PyResult<()> {
    if let Some(path) = &o.normals_out {
        let format = match graspmap::cloud::CloudFormat::from_path(path).map_err(py_error)? {
            graspmap::cloud::CloudFormat::Pcd(_) => graspmap::cloud::CloudFormat::Pcd(o.pcd_data),
            other => other,
        };
        let bytes = graspmap::cloud::encode(&c.points, Some(&c.all_normals()), format);
        graspmap::base::files::write_atomic(path, &bytes).map_err(py_error)?;
    }
    Ok(())
}

/// Writes what `normals_out` and `out` ask for, and returns the map.
pub(crate) fn finish(
    py: Python<'_>,
    o: &Options,
    prepared: &graspmap::Prepared,
    map: GraspMap,
) -> PyResult<Map> {
    write_normals(o, &prepared.cloud)?;
    if let Some(path) = &o.completed_out {
        prepared.write_completed(path).map_err(py_error)?;
    }
    let draw = o.out.is_some() && o.grid && !o.no_render;
    let picture = if draw {
        let c = &prepared.cloud;
        let scene = MapScene::from_map(
            &map,
            &c.points,
            &c.normals,
            &o.picture.measure,
            o.picture.aggregate,
            o.picture.shell,
        )
        .map_err(py_error)?;
        let occluded = map.counts()[&graspmap::Status::Occluded] as u64;
        Some((
            scene,
            picture::with_occluded(picture::object_name(&o.inputs.cloud), occluded),
        ))
    } else {
        None
    };
    if let Some(html) = &o.picture.html {
        let (c, spec) = (&prepared.cloud, &o.picture);
        let dir = o.out.clone().unwrap_or_default();
        py.detach(|| {
            graspmap::render::page::write_map_page(
                &map,
                &c.points,
                &c.normals,
                prepared.predicted_flags().as_deref(),
                spec,
                &dir,
                html,
            )
        })
        .map_err(py_error)?;
    }
    let mut m = Map::of(map);
    if let Some(dir) = o.out.clone() {
        m.write(py, dir.clone(), "csv")?;
        if let Some((scene, name)) = picture {
            let (spec, backend, adapter) = (&o.picture, o.inputs.backend, o.inputs.adapter.clone());
            py.detach(|| {
                spec.draw(
                    &scene,
                    &name,
                    backend,
                    adapter.as_deref(),
                    &dir.join("map.png"),
                )
            })
            .map_err(py_error)?;
        }
    }
    Ok(m)
}

/// A scored map: a mapping from each `map.csv` column name to a numpy array (`status` as
/// str, `pose`, `shell`, `dir`, `roll` as int64, figures as float32), so that
/// `pandas.DataFrame(dict(m))` is the table; `.info` holds `map.json`'s content.
#[pyclass(module = "graspmap", mapping)]
pub(crate) struct Map {
    pub(crate) table: Table,
    pub(crate) info: serde_json::Value,
    pub(crate) map: Option<GraspMap>,
}

impl Map {
    fn of(map: GraspMap) -> Self {
        Map {
            table: map.to_table(),
            info: map.to_json(),
            map: Some(map),
        }
    }

    /// The page's HTML, the object from `cloud` or the file `info["cloud"]` names.
    fn html(
        &self,
        py: Python<'_>,
        cloud: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<String> {
        let spec = crate::options::page_picture(options)?;
        let given: Option<CoreCloud> = match cloud {
            Some(c) => match c.cast::<crate::cloud::Cloud>() {
                Ok(c) => Some(c.get().filled(py)),
                Err(_) => {
                    let path: PathBuf = c.extract().map_err(|_| {
                        value_error("invalid cloud: expected a Cloud or a file path")
                    })?;
                    Some(
                        py.detach(|| {
                            graspmap::render::scene::map_cloud(
                                &self.info,
                                Path::new("map.json"),
                                Some(&path),
                            )
                        })
                        .map_err(py_error)?,
                    )
                }
            },
            None => None,
        };
        py.detach(|| {
            let object = match given {
                Some(c) => c,
                None => {
                    graspmap::render::scene::map_cloud(&self.info, Path::new("map.json"), None)?
                }
            };
            graspmap::render::page::page_html(&graspmap::render::page::PageInput {
                table: &self.table,
                json: &self.info,
                points: &object.points,
                normals: &object.normals,
                predicted: None,
                spec: &spec,
                source: Path::new("map.csv"),
            })
        })
        .map_err(py_error)
    }

    fn column<'py>(&self, py: Python<'py>, c: &Column) -> PyResult<Bound<'py, PyAny>> {
        Ok(match c {
            Column::Int(v) => v.clone().into_pyarray(py).into_any(),
            Column::Float(v) => v.clone().into_pyarray(py).into_any(),
            Column::Text(v) => py
                .import("numpy")?
                .call_method1("array", (PyList::new(py, v)?, "str"))?,
        })
    }
}

#[pymethods]
impl Map {
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let c = self
            .table
            .get(key)
            .ok_or_else(|| PyKeyError::new_err(key.to_string()))?;
        self.column(py, c)
    }

    fn __len__(&self) -> usize {
        self.table.names.len()
    }

    fn __contains__(&self, key: &str) -> bool {
        self.table.get(key).is_some()
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyList::new(py, &self.table.names)?.try_iter()?.into_any())
    }

    /// The column names, in `map.csv`'s order.
    fn keys(&self) -> Vec<String> {
        self.table.names.clone()
    }

    /// The columns, in order.
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        self.table
            .columns
            .iter()
            .map(|c| self.column(py, c))
            .collect()
    }

    /// `(name, column)` pairs, in order.
    fn items<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
        self.table
            .names
            .iter()
            .zip(&self.table.columns)
            .map(|(n, c)| Ok((n.clone(), self.column(py, c)?)))
            .collect()
    }

    /// The number of rows (poses).
    #[getter]
    fn rows(&self) -> usize {
        self.table.rows()
    }

    /// `map.json`'s content, as a dict.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (self.info.to_string(),))
    }

    /// Writes `dir/map.csv` and `dir/map.json` as the CLI does (and `dir/map.parquet` with
    /// `format="parquet"`).
    #[pyo3(signature = (dir, format="csv"))]
    fn write(&mut self, py: Python<'_>, dir: PathBuf, format: &str) -> PyResult<()> {
        let parquet = match format {
            "csv" => false,
            "parquet" => true,
            _ => {
                return Err(value_error(format!(
                    "invalid format: '{format}' (csv or parquet)"
                )))
            }
        };
        let (table, info, map) = (&self.table, &mut self.info, &mut self.map);
        py.detach(|| -> graspmap::Result<()> {
            if parquet {
                table.write_parquet(&dir.join("map.parquet"))?;
            }
            match map {
                Some(m) => {
                    m.write(&dir)?;
                    *info = m.to_json();
                }
                None => {
                    graspmap::base::files::write_atomic(
                        &dir.join("map.csv"),
                        table.to_csv().as_bytes(),
                    )?;
                    let text = serde_json::to_string_pretty(info).expect("json serialises");
                    graspmap::base::files::write_atomic(&dir.join("map.json"), text.as_bytes())?;
                }
            }
            Ok(())
        })
        .map_err(py_error)
    }

    /// The map as one self-contained interactive HTML page (what `graspmap view` writes),
    /// written to `path`. `cloud`: the object (a `Cloud` or a file path) when not the file
    /// `info["cloud"]` names. Options: the page's first look, as `graspmap view` takes them
    /// (measure, aggregate, shell, view, cut, colormap, background).
    #[pyo3(signature = (path, cloud=None, **options))]
    fn to_html(
        &self,
        py: Python<'_>,
        path: PathBuf,
        cloud: Option<&Bound<'_, PyAny>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let html = self.html(py, cloud, options)?;
        graspmap::base::files::write_atomic(&path, html.as_bytes()).map_err(py_error)
    }

    /// Shows the page of `to_html`: inline in a Jupyter notebook, else written to a
    /// temporary file and opened in the web browser (whose path is returned).
    #[pyo3(signature = (cloud=None, **options))]
    fn show<'py>(
        &self,
        py: Python<'py>,
        cloud: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let html = self.html(py, cloud, options)?;
        py.import("graspmap._show")?.call_method1("show", (html,))
    }

    fn __repr__(&self) -> String {
        let counts = &self.info["summary"]["counts"];
        format!(
            "graspmap.Map({} poses, {} columns, ok {})",
            self.table.rows(),
            self.table.names.len(),
            counts["ok"]
        )
    }
}

/// Reads a map folder written by `graspmap map`, `score`, `batch` or `Map.write`: its
/// `map.csv` (else its `map.parquet`) and `map.json`.
#[pyfunction]
pub(crate) fn load_map(py: Python<'_>, dir: PathBuf) -> PyResult<Map> {
    py.detach(|| -> graspmap::Result<Map> {
        let (_, table, info) = graspmap::map::folder::read_folder(&dir)?;
        Ok(Map {
            table,
            info,
            map: None,
        })
    })
    .map_err(py_error)
}

/// The best `ok` poses of a map by `measure`, best first, as a `Map` of those rows; with
/// `min_distance`, a pose within that distance and 15° of a better one is left out.
#[pyfunction]
#[pyo3(signature = (map, measure="q_fs", top=10, min_distance=None))]
pub(crate) fn best(
    map: &Map,
    measure: &str,
    top: usize,
    min_distance: Option<f32>,
) -> PyResult<Map> {
    let table =
        MapTable::from_table(Path::new("<map>"), &map.table, map.info.clone()).map_err(py_error)?;
    let rows = rank(
        &table,
        &BestOptions {
            measure: measure.into(),
            top,
            min_distance,
        },
    )
    .map_err(py_error)?;
    let mut picked = Table::default();
    for (name, c) in map.table.names.iter().zip(&map.table.columns) {
        let column = match c {
            Column::Int(v) => Column::Int(rows.iter().map(|&i| v[i]).collect()),
            Column::Float(v) => Column::Float(rows.iter().map(|&i| v[i]).collect()),
            Column::Text(v) => Column::Text(rows.iter().map(|&i| v[i].clone()).collect()),
        };
        picked.push(name.clone(), column);
    }
    Ok(Map {
        table: picked,
        info: map.info.clone(),
        map: None,
    })
}

/// The colormap `name` (viridis, turbo, gray) as `render` and the page draw it: a
/// (256, 3) uint8 array, row k the colour of the value k / 255.
#[pyfunction]
pub(crate) fn colormap<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    use graspmap::base::names::Named;
    let c = graspmap::render::Colormap::from_name(name)
        .map_err(|e| value_error(format!("invalid colormap: {e}")))?;
    let bytes: Vec<u8> = c
        .table()
        .iter()
        .flat_map(|x| x.map(graspmap::render::view::to_byte))
        .collect();
    Ok(numpy::ndarray::Array2::from_shape_vec((256, 3), bytes)
        .expect("256 × 3 values")
        .into_pyarray(py)
        .into_any())
}
