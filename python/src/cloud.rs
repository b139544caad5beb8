//! `Cloud` and `load`: a cloud read as the CLI reads it, and the object a call scores.

use std::path::PathBuf;
use std::sync::OnceLock;

use glam::Vec3;

use crate::convert::{array_n3, points_of};
use crate::options::Options;
use crate::{py_error, value_error};
use graspmap::cloud::{LoadOptions, RawCloud, Units};
use graspmap::Cloud as CoreCloud;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyString;

/// A point cloud with normals (`graspmap.load`).
#[pyclass(module = "graspmap", frozen)]
pub(crate) struct Cloud {
    /// As read: normals to be estimated wait (`plan` needs only its objects').
    pub(crate) cloud: CoreCloud,
    /// Those normals once something asked for them.
    estimated: OnceLock<Vec<Vec3>>,
    pub(crate) path: PathBuf,
}

impl Cloud {
    /// Every point's normal, estimated on first use when the file had none.
    fn all_normals(&self) -> &[Vec3] {
        match self.cloud.pending_normals {
            Some(_) => self
                .estimated
                .get_or_init(|| self.cloud.all_normals().into_owned()),
            None => &self.cloud.normals,
        }
    }

    /// The cloud with every normal there, for a map.
    pub(crate) fn filled(&self, py: Python<'_>) -> CoreCloud {
        let normals = py.detach(|| self.all_normals().to_vec());
        CoreCloud {
            normals,
            pending_normals: None,
            ..self.cloud.clone()
        }
    }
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
        let normals = py.detach(|| self.all_normals());
        array_n3(py, normals)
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
/// for them, `units` "m" or "mm"; normals from the file, else estimated when first needed
/// (`Scorer.plan` estimates only its objects').
#[pyfunction]
#[pyo3(signature = (path, sample=None, seed=0, units="m"))]
pub(crate) fn load(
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
        defer_normals: true,
        ..LoadOptions::default()
    };
    let cloud = py
        .detach(|| graspmap::cloud::load(&path, &options))
        .map_err(py_error)?;
    Ok(Cloud {
        cloud,
        estimated: OnceLock::new(),
        path,
    })
}

/// The object a call scores: a `Cloud`, a file path, or an (N, 3) array with optional normals.
pub(crate) fn object(
    py: Python<'_>,
    cloud: &Bound<'_, PyAny>,
    normals: Option<&Bound<'_, PyAny>>,
    options: &mut Options,
) -> PyResult<Option<CoreCloud>> {
    if let Ok(c) = cloud.cast::<Cloud>() {
        let c = c.get();
        options.inputs.cloud = c.path.clone();
        return Ok(Some(c.filled(py)));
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
    let load = graspmap::map::pipeline::load_options(&options.inputs);
    py.detach(|| graspmap::cloud::from_raw(&name, raw, &load))
        .map(Some)
        .map_err(py_error)
}
