//! From a file to a [`Cloud`]: read, scale, check, sample, centre of mass, normals.

use std::path::Path;

use glam::Vec3;

use super::centroid::{mesh_centroid, point_centroid, ComSource};
use super::normals::{estimate_normals, Orientation};
use super::{read_raw, sample_surface, Cloud, NormalsSource, PendingNormals, RawCloud};
use crate::error::{Error, Result};

/// The length unit of a file's coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Units {
    /// Metres (no scaling).
    #[default]
    M,
    /// Millimetres (scaled by 0.001).
    Mm,
}

impl crate::base::names::Named for Units {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (Units::M, "m", "Metres (no scaling)"),
        (Units::Mm, "mm", "Millimetres (scaled by 0.001)"),
    ];
}

/// Where normals come from (`--normals`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalsMode {
    /// From the file (or the mesh's faces) when it has them, else estimated.
    #[default]
    Auto,
    /// From the file or mesh; an error when it has none.
    File,
    /// Always estimated (SPEC §6).
    Estimate,
}

impl crate::base::names::Named for NormalsMode {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            NormalsMode::Auto,
            "auto",
            "From the file (or the mesh's faces) when it has them, else estimated",
        ),
        (
            NormalsMode::File,
            "file",
            "From the file or mesh; an error when it has none",
        ),
        (
            NormalsMode::Estimate,
            "estimate",
            "Always estimated (SPEC §6)",
        ),
    ];
}

/// How to turn a file into a cloud.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// The file's length unit.
    pub units: Units,
    /// Sample this many surface points of a mesh instead of using its vertices.
    pub sample: Option<usize>,
    /// Seed of the surface sampling.
    pub seed: u64,
    /// Where normals come from.
    pub normals: NormalsMode,
    /// Neighbours used for normal estimation, the point included.
    pub knn: usize,
    /// Turn estimated normals towards this sensor position instead of away from `c_m`.
    pub viewpoint: Option<Vec3>,
    /// The centre of mass, when the user knows it (metres, after unit scaling).
    pub com: Option<Vec3>,
    /// Normals to be estimated are left pending ([`Cloud::pending_normals`]) until a caller
    /// asks for them: `plan` estimates only its objects' (a view's table is most of it).
    pub defer_normals: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            units: Units::M,
            sample: None,
            seed: 0,
            normals: NormalsMode::Auto,
            knn: 20,
            viewpoint: None,
            com: None,
            defer_normals: false,
        }
    }
}

fn read_scaled(path: &Path, units: Units) -> Result<(RawCloud, Vec<String>)> {
    scaled(path, read_raw(path)?, units)
}

/// `raw` in metres, checked for non-finite coordinates, with a warning for a cloud that
/// looks like millimetres; `path` names it in messages.
fn scaled(path: &Path, mut raw: RawCloud, units: Units) -> Result<(RawCloud, Vec<String>)> {
    if units == Units::Mm {
        raw.positions.iter_mut().for_each(|p| *p *= 0.001);
        raw.viewpoint = raw.viewpoint.map(|v| v * 0.001);
    }
    if let Some(i) = raw.positions.iter().position(|p| !p.is_finite()) {
        return Err(Error::parse(
            path,
            format!("point {i}"),
            format!("coordinate is not finite: {}", raw.positions[i]),
        ));
    }
    let mut warnings = Vec::new();
    if !raw.positions.is_empty() {
        let (lo, hi) = super::bounds(&raw.positions);
        let extent = (hi - lo).max_element();
        if units == Units::M && extent > 2.0 {
            warnings.push(format!(
                "{}: the cloud is {extent:.1} units across; if it is in millimetres, pass `units` mm",
                path.display()
            ));
        }
    }
    Ok((raw, warnings))
}

/// Reads an obstacle cloud (positions only: obstacles collide, never contact).
pub fn load_obstacles(path: &Path, units: Units) -> Result<Vec<Vec3>> {
    let (raw, _) = read_scaled(path, units)?;
    if raw.positions.is_empty() {
        return Err(Error::BadCloud {
            path: path.into(),
            message: "the obstacle cloud has no points".into(),
        });
    }
    Ok(raw.positions)
}

/// A triangle mesh in metres: its vertices and faces (vertex indices).
pub type Mesh = (Vec<Vec3>, Vec<[u32; 3]>);

/// A triangle mesh read as the cloud readers read it (PLY, OBJ, STL; polygons fanned), in
/// metres: its vertices, its faces and the readers' warnings. A file without faces is an
/// error (the physics trials of SPEC §13 need the object's surface), as is a face that
/// names a vertex the file does not have.
pub fn load_mesh(path: &Path, units: Units) -> Result<(Mesh, Vec<String>)> {
    let (raw, warnings) = read_scaled(path, units)?;
    if raw.faces.is_empty() {
        return Err(Error::BadCloud {
            path: path.into(),
            message: "has no faces: a mesh (PLY, OBJ or STL with triangles) is needed, not a \
                      point cloud"
                .into(),
        });
    }
    let n = raw.positions.len();
    if let Some(i) = raw
        .faces
        .iter()
        .position(|f| f.iter().any(|&v| v as usize >= n))
    {
        return Err(Error::parse(
            path,
            format!("face {i}"),
            format!("names a vertex past the {n} the file has"),
        ));
    }
    Ok(((raw.positions, raw.faces), warnings))
}

/// Loads the object to be grasped, as SPEC §1 and §6 say.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Cloud> {
    from_raw(path, read_raw(path)?, options)
}

/// The object of points (and normals, faces) already in memory, as [`load`] makes it from
/// a file; `name` stands for the file in messages (a `numpy` array, say).
pub fn from_raw(name: &Path, raw: RawCloud, options: &LoadOptions) -> Result<Cloud> {
    if let Some(n) = &raw.normals {
        if n.len() != raw.positions.len() {
            return Err(Error::BadCloud {
                path: name.into(),
                message: format!("{} normals for {} points", n.len(), raw.positions.len()),
            });
        }
    }
    let path = name;
    let (raw, mut warnings) = scaled(path, raw, options.units)?;
    let bad = |message: &str| Error::BadCloud {
        path: path.into(),
        message: message.into(),
    };
    match raw.positions.len() {
        0 => return Err(bad("the cloud has no points")),
        1 => return Err(bad("the cloud has a single point; a grasp needs a surface")),
        _ => {}
    }
    let (lo, hi) = super::bounds(&raw.positions);
    if (hi - lo).max_element() <= 0.0 {
        return Err(bad("all points coincide"));
    }
    let mesh_com = (!raw.faces.is_empty())
        .then(|| mesh_centroid(&raw.positions, &raw.faces))
        .flatten();
    let (points, file_normals, from_faces) = match options.sample {
        Some(0) => return Err(Error::invalid("sample", "needs at least one point")),
        Some(n) => {
            if raw.faces.is_empty() {
                return Err(bad("`sample` needs a mesh (faces), and this file has none"));
            }
            let (p, n) = sample_surface(&raw.positions, &raw.faces, n, options.seed);
            (p, Some(n), true)
        }
        None if raw.normals.is_none() && !raw.faces.is_empty() => {
            let normals = vertex_normals_from_faces(&raw);
            (raw.positions.clone(), Some(normals), true)
        }
        None => (raw.positions.clone(), raw.normals.clone(), false),
    };
    let volume = mesh_com.and_then(|(_, _, v)| v);
    let (com, com_source) = match (options.com, mesh_com) {
        (Some(c), _) => (c, ComSource::User),
        (None, Some((c, source, _))) => (c, source),
        (None, None) => (point_centroid(&points), ComSource::Points),
    };
    let orientation = match options.viewpoint {
        Some(v) => Orientation::Viewpoint(v),
        None => Orientation::Outward(com),
    };
    let normals_start = std::time::Instant::now();
    let estimate = matches!(
        (options.normals, &file_normals),
        (NormalsMode::Estimate, _) | (NormalsMode::Auto, None)
    );
    let pending_normals = (estimate && options.defer_normals).then_some(PendingNormals {
        knn: options.knn,
        orientation,
    });
    let (normals, normals_source, bad_normals) = match (options.normals, file_normals) {
        _ if pending_normals.is_some() => (Vec::new(), NormalsSource::Estimated, 0),
        (NormalsMode::Estimate, _) | (NormalsMode::Auto, None) => {
            let all: Vec<usize> = (0..points.len()).collect();
            (
                estimate_normals(&points, &all, options.knn, orientation),
                NormalsSource::Estimated,
                0,
            )
        }
        (NormalsMode::File, None) => {
            return Err(bad("`normals` file, but the file has no normals"))
        }
        (_, Some(mut normals)) => {
            let bad_idx: Vec<usize> = normals
                .iter()
                .enumerate()
                .filter(|(_, n)| !n.is_finite() || n.length_squared() < 1e-24)
                .map(|(i, _)| i)
                .collect();
            for n in normals.iter_mut() {
                *n = n.normalize_or_zero();
            }
            if !bad_idx.is_empty() {
                let fixed = estimate_normals(&points, &bad_idx, options.knn, orientation);
                for (&i, n) in bad_idx.iter().zip(fixed) {
                    normals[i] = n;
                }
                warnings.push(format!(
                    "{}: {} normal(s) were zero or not finite and were replaced by estimated ones",
                    path.display(),
                    bad_idx.len()
                ));
            }
            let source = if from_faces {
                NormalsSource::Faces
            } else {
                NormalsSource::File
            };
            (normals, source, bad_idx.len())
        }
    };
    let r_max = points
        .iter()
        .map(|p| p.distance(com))
        .fold(0.0f32, f32::max);
    Ok(Cloud {
        points,
        normals,
        face_count: raw.faces.len(),
        com,
        com_source,
        volume,
        r_max,
        normals_source,
        bad_normals,
        normals_seconds: normals_start.elapsed().as_secs_f64(),
        warnings,
        viewpoint: raw.viewpoint,
        labels: raw.labels.clone().filter(|_| options.sample.is_none()),
        pending_normals,
    })
}

/// Area-weighted vertex normals from the faces' winding (zero for a vertex no face uses).
fn vertex_normals_from_faces(raw: &RawCloud) -> Vec<Vec3> {
    let mut normals = vec![Vec3::ZERO; raw.positions.len()];
    for f in &raw.faces {
        let [a, b, c] = f.map(|i| raw.positions[i as usize]);
        let n = (b - a).cross(c - a);
        for &i in f {
            normals[i as usize] += n;
        }
    }
    normals
}
