//! The cloud file formats: PLY, PCD (with LZF for `binary_compressed`), XYZ, OBJ and STL,
//! each read into a [`RawCloud`] and, where a format can hold one, written from points.

mod lzf;
mod obj;
mod pcd;
mod ply;
mod stl;
mod xyz;

use std::path::Path;

use glam::Vec3;

use crate::error::{Error, Result};

/// What a reader returns: positions, the file's normals when it has them, and triangles.
#[derive(Clone, Debug, Default)]
pub struct RawCloud {
    /// Vertex positions, in the file's units.
    pub positions: Vec<Vec3>,
    /// Per-vertex normals from the file, unnormalised.
    pub normals: Option<Vec<Vec3>>,
    /// Triangles (polygons are fanned); empty for a plain point cloud.
    pub faces: Vec<[u32; 3]>,
    /// Per-vertex colours (`red green blue`) when a PLY file has them.
    pub colors: Option<Vec<[u8; 3]>>,
    /// The sensor position the file records: a PCD `VIEWPOINT`'s translation, or a PLY
    /// `comment camera X Y Z` line (as `graspmap scan` writes), in the file's units.
    pub viewpoint: Option<Vec3>,
    /// Per-vertex labels (a PLY `label` property: 0 the support plane, k > 0 object k).
    pub labels: Option<Vec<i64>>,
}

/// The byte encoding of a PLY body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLe,
    /// `format binary_big_endian 1.0`.
    BinaryBe,
}

/// A file format graspmap writes clouds in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CloudFormat {
    /// PLY in the given encoding.
    Ply(Encoding),
    /// `x y z nx ny nz` text with a header line.
    Xyz,
    /// PCD with this `DATA` section.
    Pcd(PcdData),
}

/// The `DATA` section of a PCD file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PcdData {
    /// Text, a point per line.
    Ascii,
    /// Little-endian values, point after point.
    #[default]
    Binary,
    /// LZF-compressed values, field after field (PCL's `savePCDFileBinaryCompressed`).
    BinaryCompressed,
}

impl crate::base::names::Named for PcdData {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (PcdData::Ascii, "ascii", "Text, a point per line"),
        (
            PcdData::Binary,
            "binary",
            "Little-endian values, point after point",
        ),
        (
            PcdData::BinaryCompressed,
            "binary_compressed",
            "LZF-compressed values, field after field (as PCL and Open3D write it)",
        ),
    ];
}

const READABLE: &str = ".ply, .xyz, .txt, .csv, .pts, .pcd, .obj, .stl";

/// Reads any supported file, chosen by extension and checked by content.
pub fn read_raw(path: &Path) -> Result<RawCloud> {
    read_format(path)?;
    let data = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    read_bytes(path, &data)
}

/// Reads a file's content `data`, in the format `path`'s extension names (`path` only
/// names it in messages).
pub fn read_bytes(path: &Path, data: &[u8]) -> Result<RawCloud> {
    read_format(path)?(path, data)
}

/// Whether `path`'s extension names a format graspmap reads (clouds and meshes).
pub fn is_readable(path: &Path) -> bool {
    read_format(path).is_ok()
}

/// Whether `path`'s extension names a format that can hold a triangle mesh (PLY, OBJ, STL).
pub fn is_mesh_format(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| ["ply", "obj", "stl"].contains(&e.to_ascii_lowercase().as_str()))
}

type Reader = fn(&Path, &[u8]) -> Result<RawCloud>;

fn read_format(path: &Path) -> Result<Reader> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    Ok(match ext.as_str() {
        "ply" => ply::read,
        "xyz" | "txt" | "csv" | "pts" => xyz::read,
        "pcd" => pcd::read,
        "obj" => obj::read,
        "stl" => stl::read,
        _ => {
            return Err(Error::UnknownFormat {
                path: path.into(),
                ext,
                expected: READABLE,
            })
        }
    })
}

/// Encodes points (and normals) in `format`.
pub fn encode(points: &[Vec3], normals: Option<&[Vec3]>, format: CloudFormat) -> Vec<u8> {
    encode_view(points, normals, format, None)
}

/// Encodes points (and normals) in `format`, recording the sensor position `viewpoint`: PCD
/// in its `VIEWPOINT` line, PLY in a `comment camera X Y Z` line (XYZ text has no place for it).
pub fn encode_view(
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    format: CloudFormat,
    viewpoint: Option<Vec3>,
) -> Vec<u8> {
    let mut out = Vec::new();
    match format {
        CloudFormat::Ply(encoding) => {
            ply::write(&mut out, points, normals, None, encoding, viewpoint);
        }
        CloudFormat::Xyz => xyz::write(&mut out, points, normals),
        CloudFormat::Pcd(body) => pcd::write(
            &mut out,
            points,
            normals,
            None,
            body,
            viewpoint.unwrap_or(Vec3::ZERO),
        ),
    }
    out
}

/// Encodes points, normals and a per-point `label` (SPEC §15) in `format` (PLY: a `uint
/// label` property; PCD: a `label` field, `U 4`) recording the sensor position; XYZ text has
/// no place for labels and is written without them.
pub fn encode_labelled(
    points: &[Vec3],
    normals: &[Vec3],
    labels: &[u32],
    format: CloudFormat,
    viewpoint: Vec3,
) -> Vec<u8> {
    let mut out = Vec::new();
    match format {
        CloudFormat::Ply(encoding) => {
            ply::write(
                &mut out,
                points,
                Some(normals),
                Some(labels),
                encoding,
                Some(viewpoint),
            );
        }
        CloudFormat::Pcd(body) => {
            pcd::write(
                &mut out,
                points,
                Some(normals),
                Some(labels),
                body,
                viewpoint,
            );
        }
        CloudFormat::Xyz => xyz::write(&mut out, points, Some(normals)),
    }
    out
}

/// Encodes a triangle mesh (vertices, normals, faces) as binary little-endian PLY.
pub fn encode_mesh(vertices: &[Vec3], normals: Option<&[Vec3]>, faces: &[[u32; 3]]) -> Vec<u8> {
    let mut out = Vec::new();
    ply::write_mesh(
        &mut out,
        vertices,
        normals,
        None,
        faces,
        Encoding::BinaryLe,
        None,
    );
    out
}

impl CloudFormat {
    /// The format a path's extension asks for: `.ply` (binary little-endian), `.xyz`/`.txt`/`.csv`, `.pcd` (binary).
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        Ok(match ext.as_str() {
            "ply" => CloudFormat::Ply(Encoding::BinaryLe),
            "xyz" | "txt" | "csv" => CloudFormat::Xyz,
            "pcd" => CloudFormat::Pcd(PcdData::Binary),
            _ => {
                return Err(Error::UnknownFormat {
                    path: path.into(),
                    ext,
                    expected: ".ply, .xyz, .txt, .csv, .pcd",
                })
            }
        })
    }
}
