//! The options of `map` and `Scorer.score`: the CLI's long flags with `_` for `-`, with
//! the CLI's defaults.

use std::path::{Path, PathBuf};

use crate::convert::{named, text_of, vec3_of};
use crate::{py_error, value_error};
use graspmap::cloud::PcdData;
use graspmap::pipeline::{CameraSource, Completion, RadiusSpec, ReachCone};
use graspmap::render::{picture, Aggregate, PictureSpec};
use graspmap::score::PoseNoise;
use graspmap::{Directions, Gripper, Inputs};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

/// Every option of `map` and `score`, with the CLI's defaults.
#[derive(Clone, Debug)]
pub(crate) struct Options {
    pub(crate) inputs: Inputs,
    pub(crate) directions: Directions,
    pub(crate) rolls: usize,
    pub(crate) radius: RadiusSpec,
    pub(crate) normals_out: Option<PathBuf>,
    pub(crate) pcd_data: PcdData,
    pub(crate) out: Option<PathBuf>,
    pub(crate) grid: bool,
    pub(crate) picture: PictureSpec,
    pub(crate) no_render: bool,
    pub(crate) view: Option<String>,
    pub(crate) views: Option<String>,
}

/// The options `Scorer.score` takes (every `map` option but the pose grid).
pub(crate) const SCORE_OPTIONS: [&str; 27] = [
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
pub(crate) const GRID_OPTIONS: [&str; 16] = [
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
    pub(crate) fn parse(
        cloud: &Path,
        kwargs: Option<&Bound<'_, PyDict>>,
        grid: bool,
    ) -> PyResult<Self> {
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
