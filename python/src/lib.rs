//! graspmap for Python (SPEC §12): `load`, `map`, `Map`, `load_map`, `Scorer`, `best`,
//! numpy arrays in and out. The options are the CLI's long flags with `_` for `-`, with the
//! CLI's defaults; errors raise `ValueError` (bad input) or `RuntimeError` (the device),
//! with the CLI's messages. The GIL is released while scoring.

use std::path::{Path, PathBuf};

use glam::Vec3;
use graspmap::cloud::{LoadOptions, PcdData, RawCloud, Units};
use graspmap::map_table::MapTable;
use graspmap::names::Named;
use graspmap::pipeline::{CameraSource, Completion, RadiusSpec, ReachCone};
use graspmap::poses::{GridIndex, PoseSet};
use graspmap::render::{picture, Aggregate, MapScene, PictureSpec};
use graspmap::score::{PoseNoise, Scorer as Engine};
use graspmap::table::{Column, Table};
use graspmap::workflows::best::{best as rank, BestOptions};
use graspmap::{Backend, Cloud as CoreCloud, Directions, Error, GraspMap, Gripper, Inputs};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

mod sim;

/// A library error as the Python exception the CLI's message belongs to.
fn py_error(e: Error) -> PyErr {
    match e {
        Error::Gpu(_) => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// An (N, 3) array of any float type and memory order, as points.
fn points_of(array: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<Vec3>> {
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

fn array_n3<'py>(py: Python<'py>, v: &[Vec3]) -> Bound<'py, PyAny> {
    let flat: Vec<f32> = v.iter().flat_map(|p| p.to_array()).collect();
    Array2::from_shape_vec((v.len(), 3), flat)
        .expect("N × 3 values")
        .into_pyarray(py)
        .into_any()
}

/// `X,Y,Z` as text or a sequence of three numbers.
fn vec3_of(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec3> {
    if let Ok(s) = value.extract::<String>() {
        return graspmap::poses::parse_vec3(&s)
            .map_err(|e| value_error(format!("invalid {name}: {e}")));
    }
    let v: Vec<f32> = value
        .extract()
        .map_err(|_| value_error(format!("invalid {name}: expected three numbers X,Y,Z")))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(value_error(format!(
            "invalid {name}: expected three finite numbers X,Y,Z, got {v:?}"
        ))),
    }
}

/// A library enum by its name.
fn named<T: Named>(value: &Bound<'_, PyAny>, key: &str) -> PyResult<T> {
    let s: String = value
        .extract()
        .map_err(|_| value_error(format!("invalid {key}: expected a name")))?;
    T::from_name(&s).map_err(|e| value_error(format!("invalid {key}: {e}")))
}

/// Text as the CLI would read it: `1,2,3` from a sequence of numbers.
fn text_of(value: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = value.extract::<String>() {
        return Ok(s);
    }
    if let Ok(v) = value.extract::<Vec<f64>>() {
        return Ok(v.iter().map(f64::to_string).collect::<Vec<_>>().join(","));
    }
    Ok(value.str()?.to_string())
}

/// Every option of `map` and `score`, with the CLI's defaults.
#[derive(Clone, Debug)]
struct Options {
    inputs: Inputs,
    directions: Directions,
    rolls: usize,
    radius: RadiusSpec,
    normals_out: Option<PathBuf>,
    pcd_data: PcdData,
    out: Option<PathBuf>,
    grid: bool,
    picture: PictureSpec,
    no_render: bool,
    view: Option<String>,
    views: Option<String>,
}

/// The options `Scorer.score` takes (every `map` option but the pose grid).
const SCORE_OPTIONS: [&str; 27] = [
    "pcd_data",
    "out",
    "gripper",
    "mu",
    "contact_depth",
    "com",
    "peduncle",
    "largest_feature",
    "normals",
    "backend",
    "adapter",
    "reach_cone",
    "obstacles",
    "camera",
    "camera_pixel",
    "occlusion_margin",
    "occlusion",
    "complete",
    "pose_noise",
    "noise_samples",
    "seed",
    "units",
    "sample",
    "knn",
    "viewpoint",
    "normals_out",
    "quiet",
];

/// The options only `map` takes: the pose grid, and the picture drawn into `out`.
const GRID_OPTIONS: [&str; 16] = [
    "directions",
    "grid",
    "rolls",
    "radius",
    "no_render",
    "measure",
    "aggregate",
    "shell",
    "view",
    "views",
    "cut",
    "colormap",
    "size",
    "background",
    "projection",
    "ply",
];

impl Options {
    fn parse(cloud: &Path, kwargs: Option<&Bound<'_, PyDict>>, grid: bool) -> PyResult<Self> {
        let mut o = Options {
            inputs: Inputs::new(cloud),
            directions: Directions::Fibonacci(4096),
            rolls: 16,
            radius: RadiusSpec::Default,
            normals_out: None,
            pcd_data: PcdData::Binary,
            out: None,
            grid,
            picture: PictureSpec::default(),
            no_render: false,
            view: None,
            views: None,
        };
        let mut noise: Option<(f32, f32)> = None;
        let mut samples = graspmap::score::robust::DEFAULT_NOISE_SAMPLES;
        let mut directions = 4096usize;
        let mut grid_spec: Option<String> = None;
        let Some(kwargs) = kwargs else {
            return Ok(o);
        };
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            let known_here = SCORE_OPTIONS.contains(&key.as_str())
                || (grid && GRID_OPTIONS.contains(&key.as_str()));
            if !known_here {
                let mut known: Vec<&str> = SCORE_OPTIONS.to_vec();
                if grid {
                    known.extend(GRID_OPTIONS);
                }
                return Err(PyTypeError::new_err(format!(
                    "unknown option '{key}' (the options are {})",
                    known.join(", ")
                )));
            }
            if value.is_none() {
                continue;
            }
            let bad = |what: &str| value_error(format!("invalid {key}: {what}"));
            let i = &mut o.inputs;
            match key.as_str() {
                "gripper" => {
                    let g: String = value
                        .extract()
                        .map_err(|_| bad("a preset name or a TOML file"))?;
                    i.gripper = Gripper::resolve(&g).map_err(py_error)?;
                }
                "mu" => i.mu = value.extract().map_err(|_| bad("a number"))?,
                "contact_depth" => {
                    i.contact_depth = value.extract().map_err(|_| bad("a number"))?
                }
                "com" => i.load.com = Some(vec3_of(&value, "com")?),
                "peduncle" => i.peduncle = vec3_of(&value, "peduncle")?,
                "largest_feature" => {
                    i.largest_feature = Some(value.extract().map_err(|_| bad("a number"))?)
                }
                "normals" => i.load.normals = named(&value, &key)?,
                "backend" => i.backend = named(&value, &key)?,
                "adapter" => i.adapter = Some(value.extract().map_err(|_| bad("a name"))?),
                "reach_cone" => {
                    i.reach_cone = Some(ReachCone::parse(&text_of(&value)?).map_err(|e| bad(&e))?)
                }
                "obstacles" => {
                    i.obstacles = Some(
                        value
                            .extract::<PathBuf>()
                            .map_err(|_| bad("a cloud file"))?,
                    )
                }
                "camera" => {
                    let items: Vec<Bound<'_, PyAny>> = if value.is_instance_of::<PyString>()
                        || value.extract::<Vec<f64>>().is_ok()
                    {
                        vec![value.clone()]
                    } else {
                        value
                            .extract()
                            .map_err(|_| bad("X,Y,Z, 'file', or a list of them"))?
                    };
                    i.cameras = items
                        .iter()
                        .map(|c| CameraSource::parse(&text_of(c)?).map_err(|e| bad(&e)))
                        .collect::<PyResult<_>>()?;
                }
                "camera_pixel" => {
                    i.camera_pixel = Some(value.extract().map_err(|_| bad("an angle in radians"))?)
                }
                "occlusion_margin" => {
                    i.occlusion_margin = value.extract().map_err(|_| bad("a length"))?
                }
                "occlusion" => {
                    let s: String = value.extract().map_err(|_| bad("bodies or strict"))?;
                    i.strict_occlusion = match s.as_str() {
                        "bodies" => false,
                        "strict" => true,
                        _ => return Err(bad("bodies or strict")),
                    };
                }
                "complete" => {
                    let s: String = value.extract().map_err(|_| bad("none or mirror"))?;
                    i.complete = match s.as_str() {
                        "none" => Completion::None,
                        "mirror" => Completion::Mirror,
                        _ => return Err(bad("none or mirror")),
                    };
                }
                "pose_noise" => {
                    noise = Some(PoseNoise::parse(&text_of(&value)?).map_err(|e| bad(&e))?)
                }
                "noise_samples" => samples = value.extract().map_err(|_| bad("a whole number"))?,
                "seed" => i.load.seed = value.extract().map_err(|_| bad("a whole number ≥ 0"))?,
                "units" => i.load.units = named(&value, &key)?,
                "sample" => {
                    i.load.sample = Some(value.extract().map_err(|_| bad("a whole number"))?)
                }
                "knn" => {
                    let k: usize = value.extract().map_err(|_| bad("a whole number"))?;
                    if k < 3 {
                        return Err(bad(&format!("needs at least 3 neighbours, got {k}")));
                    }
                    i.load.knn = k;
                }
                "viewpoint" => i.load.viewpoint = Some(vec3_of(&value, "viewpoint")?),
                "normals_out" => {
                    o.normals_out = Some(value.extract().map_err(|_| bad("a .ply path"))?)
                }
                "pcd_data" => o.pcd_data = named(&value, &key)?,
                "out" => o.out = Some(value.extract().map_err(|_| bad("a folder"))?),
                // The CLI's quiet: Python prints nothing anyway.
                "quiet" => {}
                "no_render" => o.no_render = value.extract().map_err(|_| bad("True or False"))?,
                "measure" => {
                    o.picture.measure = value.extract().map_err(|_| bad("a measure's name"))?
                }
                "aggregate" => {
                    let a: String = value.extract().map_err(|_| bad("max, mean or roll:M"))?;
                    o.picture.aggregate = Aggregate::parse(&a).map_err(|e| bad(&e))?;
                }
                "shell" => o.picture.shell = value.extract().map_err(|_| bad("a whole number"))?,
                "view" => o.view = Some(text_of(&value)?),
                "views" => o.views = Some(value.extract().map_err(|_| bad("\"AZ,EL;AZ,EL;…\""))?),
                "cut" => o.picture.look.cut = value.extract().map_err(|_| bad("True or False"))?,
                "colormap" => o.picture.look.colormap = named(&value, &key)?,
                "size" => {
                    o.picture.look.size =
                        picture::parse_size(&text_of(&value)?).map_err(py_error)?
                }
                "background" => {
                    o.picture.look.background =
                        picture::parse_background(&text_of(&value)?).map_err(py_error)?
                }
                "projection" => o.picture.look.projection = named(&value, &key)?,
                "ply" => o.picture.ply = Some(value.extract().map_err(|_| bad("a .ply path"))?),
                "directions" => directions = value.extract().map_err(|_| bad("a whole number"))?,
                "grid" => {
                    grid_spec = Some(
                        value
                            .extract()
                            .map_err(|_| bad("fibonacci:K or latlong:NLAT,NLON"))?,
                    )
                }
                "rolls" => o.rolls = value.extract().map_err(|_| bad("a whole number"))?,
                "radius" => {
                    o.radius = if let Ok(r) = value.extract::<f32>() {
                        RadiusSpec::List(vec![r])
                    } else {
                        RadiusSpec::parse(&text_of(&value)?).map_err(|e| bad(&e))?
                    }
                }
                _ => unreachable!("every known option is matched"),
            }
        }
        o.inputs.pose_noise = noise.map(|(t, deg)| PoseNoise {
            translation: t,
            rotation_deg: deg,
            samples,
            seed: o.inputs.load.seed,
        });
        if let Some(v) = &o.views {
            o.picture.look.views = picture::parse_views(v).map_err(py_error)?;
        } else if let Some(v) = &o.view {
            o.picture.look.views = vec![picture::parse_view(v).map_err(py_error)?];
        }
        o.directions = match grid_spec {
            Some(s) => Directions::parse(&s).map_err(py_error)?,
            None => Directions::Fibonacci(directions),
        };
        Ok(o)
    }
}

/// A point cloud with normals (`graspmap.load`).
#[pyclass(module = "graspmap", frozen)]
struct Cloud {
    cloud: CoreCloud,
    path: PathBuf,
}

#[pymethods]
impl Cloud {
    /// The points, (N, 3) float32, metres.
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array_n3(py, &self.cloud.points)
    }

    /// The unit normals, (N, 3) float32.
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array_n3(py, &self.cloud.normals)
    }

    /// The centre of mass, (3,) float32.
    #[getter]
    fn com<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.cloud
            .com
            .to_array()
            .to_vec()
            .into_pyarray(py)
            .into_any()
    }

    /// `R_max`, the largest distance of a point from the centre of mass.
    #[getter]
    fn r_max(&self) -> f32 {
        self.cloud.r_max
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    fn __len__(&self) -> usize {
        self.cloud.points.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "graspmap.Cloud({} points from {}, com {:?})",
            self.cloud.points.len(),
            self.path.display(),
            self.cloud.com.to_array()
        )
    }
}

/// Reads a cloud or mesh file as the CLI does: `sample` surface points of a mesh, `seed`
/// for them, `units` "m" or "mm"; normals from the file, else estimated.
#[pyfunction]
#[pyo3(signature = (path, sample=None, seed=0, units="m"))]
fn load(
    py: Python<'_>,
    path: PathBuf,
    sample: Option<usize>,
    seed: u64,
    units: &str,
) -> PyResult<Cloud> {
    let units = match units {
        "m" => Units::M,
        "mm" => Units::Mm,
        _ => return Err(value_error(format!("invalid units: '{units}' (m or mm)"))),
    };
    let options = LoadOptions {
        sample,
        seed,
        units,
        ..LoadOptions::default()
    };
    let cloud = py
        .detach(|| graspmap::cloud::load(&path, &options))
        .map_err(py_error)?;
    Ok(Cloud { cloud, path })
}

/// The object a call scores: a `Cloud`, a file path, or an (N, 3) array with optional normals.
fn object(
    py: Python<'_>,
    cloud: &Bound<'_, PyAny>,
    normals: Option<&Bound<'_, PyAny>>,
    options: &mut Options,
) -> PyResult<Option<CoreCloud>> {
    if let Ok(c) = cloud.cast::<Cloud>() {
        let c = c.get();
        options.inputs.cloud = c.path.clone();
        return Ok(Some(c.cloud.clone()));
    }
    if cloud.is_instance_of::<PyString>() || cloud.hasattr("__fspath__")? {
        options.inputs.cloud = cloud.extract::<PathBuf>()?;
        return Ok(None);
    }
    let points = points_of(cloud, "points")?;
    let normals = normals.map(|n| points_of(n, "normals")).transpose()?;
    let name = PathBuf::from("<array>");
    options.inputs.cloud = name.clone();
    let raw = RawCloud {
        positions: points,
        normals,
        ..RawCloud::default()
    };
    let load = options.inputs.load.clone();
    py.detach(|| graspmap::cloud::from_raw(&name, raw, &load))
        .map(Some)
        .map_err(py_error)
}

fn prepare(
    py: Python<'_>,
    options: &Options,
    cloud: Option<CoreCloud>,
) -> PyResult<graspmap::Prepared> {
    let inputs = options.inputs.clone();
    py.detach(|| match cloud {
        Some(c) => graspmap::pipeline::prepare_cloud(&inputs, c),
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
/// Options (the CLI's long flags, `_` for `-`, with the CLI's defaults):
/// gripper="jaw-100" (a preset or a TOML file), mu=0.5, contact_depth=0.001,
/// com=None (X,Y,Z; default: mesh volume centroid, else point centroid),
/// peduncle=(0, 0, 1), largest_feature=None (default 2 R_max),
/// backend="auto" ("auto", "cpu", "gpu"), adapter=None (a part of the GPU's name),
/// reach_cone=None ("X,Y,Z,DEG"), obstacles=None (a cloud file),
/// camera=None (X,Y,Z, "file", or a list of them), camera_pixel=None (radians),
/// occlusion_margin=0.002, occlusion="bodies" ("bodies", "strict"),
/// complete="none" ("none", "mirror"), pose_noise=None ((T, DEG): metres, degrees),
/// noise_samples=32, seed=0 (of sample and pose_noise), directions=4096,
/// grid=None ("fibonacci:K" or "latlong:NLAT,NLON"), rolls=16,
/// radius=None (R, [R, ...], "auto" or "auto:STEP"; default R_max + 0.005),
/// units="m" ("m", "mm"), sample=None (points sampled from a mesh), knn=20,
/// viewpoint=None (X,Y,Z: estimated normals turn towards it), normals_out=None (a .ply or
/// .pcd of the points with the normals used), pcd_data="binary" ("ascii", "binary",
/// "binary_compressed"), out=None (a folder: write map.csv, map.json and map.png there, as
/// the CLI does), no_render=False, quiet=False; and map.png's picture: measure="q_fs",
/// aggregate="max" ("max", "mean", "roll:M"), shell=0, view="30,20" (AZ,EL degrees),
/// views=None ("AZ,EL;AZ,EL;…"), cut=False, colormap="viridis" ("viridis", "turbo",
/// "gray"), size="1024,768", background="white" ("white", "black", "gray", "R,G,B"),
/// projection="sphere" ("sphere", "equirect", "mollweide"), ply=None (a coloured .ply too).
#[pyfunction]
#[pyo3(signature = (cloud, normals=None, **options))]
fn map(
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

/// Writes what `normals_out` and `out` ask for, and returns the map.
fn finish(
    py: Python<'_>,
    o: &Options,
    prepared: &graspmap::Prepared,
    map: GraspMap,
) -> PyResult<Map> {
    if let Some(path) = &o.normals_out {
        let c = &prepared.cloud;
        let format = match graspmap::cloud::CloudFormat::from_path(path).map_err(py_error)? {
            graspmap::cloud::CloudFormat::Pcd(_) => graspmap::cloud::CloudFormat::Pcd(o.pcd_data),
            other => other,
        };
        let bytes = graspmap::cloud::encode(&c.points, Some(&c.normals), format);
        graspmap::files::write_atomic(path, &bytes).map_err(py_error)?;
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
struct Map {
    table: Table,
    info: serde_json::Value,
    map: Option<GraspMap>,
}

impl Map {
    fn of(map: GraspMap) -> Self {
        Map {
            table: map.to_table(),
            info: map.to_json(),
            map: Some(map),
        }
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
                    graspmap::files::write_atomic(&dir.join("map.csv"), table.to_csv().as_bytes())?;
                    let text = serde_json::to_string_pretty(info).expect("json serialises");
                    graspmap::files::write_atomic(&dir.join("map.json"), text.as_bytes())?;
                }
            }
            Ok(())
        })
        .map_err(py_error)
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
fn load_map(py: Python<'_>, dir: PathBuf) -> PyResult<Map> {
    py.detach(|| -> graspmap::Result<Map> {
        let csv = dir.join("map.csv");
        let table = if csv.is_file() {
            Table::read_csv(&csv)?
        } else {
            Table::read_parquet(&dir.join("map.parquet"))?
        };
        let json_path = dir.join("map.json");
        let info = match std::fs::read_to_string(&json_path) {
            Ok(t) => serde_json::from_str(&t).map_err(|e| {
                Error::parse(&json_path, format!("line {}", e.line()), e.to_string())
            })?,
            Err(_) => serde_json::Value::Null,
        };
        Ok(Map {
            table,
            info,
            map: None,
        })
    })
    .map_err(py_error)
}

/// A scoring engine kept across calls: its device, pipelines and buffers stay open, so a
/// planner can score new clouds and poses quickly. `backend` is "auto" (a real GPU when
/// there is one, else the CPU), "cpu" or "gpu"; `adapter` picks a GPU by a part of its name.
#[pyclass(module = "graspmap")]
struct Scorer {
    engine: Engine,
    backend: Backend,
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
fn pose_set(poses: &Bound<'_, PyAny>) -> PyResult<PoseSet> {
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

/// The best `ok` poses of a map by `measure`, best first, as a `Map` of those rows; with
/// `min_distance`, a pose within that distance and 15° of a better one is left out.
#[pyfunction]
#[pyo3(signature = (map, measure="q_fs", top=10, min_distance=None))]
fn best(map: &Map, measure: &str, top: usize, min_distance: Option<f32>) -> PyResult<Map> {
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

/// graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.
#[pymodule]
#[pyo3(name = "_core")]
fn graspmap_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(sim::load_mesh, m)?)?;
    m.add_function(wrap_pyfunction!(sim::gripper, m)?)?;
    m.add_function(wrap_pyfunction!(sim::ranking, m)?)?;
    m.add("RANKED_MEASURES", sim::ranked_measures())?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(map, m)?)?;
    m.add_function(wrap_pyfunction!(load_map, m)?)?;
    m.add_function(wrap_pyfunction!(best, m)?)?;
    m.add_class::<Cloud>()?;
    m.add_class::<Map>()?;
    m.add_class::<Scorer>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    let mapping = m.py().import("collections.abc")?.getattr("Mapping")?;
    mapping.call_method1("register", (m.getattr("Map")?,))?;
    Ok(())
}
