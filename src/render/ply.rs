//! A vertex-coloured PLY of the map sphere (triangles) and the object's points, for
//! MeshLab, CloudCompare and Open3D.

use std::f32::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;

use super::field::{direction, Field};
use super::view::{to_byte, OBJECT_COLOR};
use super::{flat_color, MapScene};
use crate::error::Result;

const LATS: usize = 64;
const LONS: usize = 128;

/// The map sphere as a latitude–longitude mesh about `scene.com`: vertices with their
/// colours from `field` through `lut`, and triangles (the PLY's and the glTF's).
#[allow(clippy::type_complexity, reason = "vertices with colours, and faces")]
pub(super) fn sphere_mesh(
    scene: &MapScene,
    field: &Field,
    lut: &[[f32; 3]],
) -> (Vec<(Vec3, [u8; 3])>, Vec<[u32; 3]>) {
    let mut vertices: Vec<(Vec3, [u8; 3])> = Vec::new();
    for j in 0..=LATS {
        let lat = PI / 2.0 - j as f32 * PI / LATS as f32;
        for i in 0..LONS {
            let d = direction(-PI + i as f32 * 2.0 * PI / LONS as f32, lat);
            vertices.push((scene.com + d * scene.radius, flat_color(field, lut, d)));
        }
    }
    let mut faces = Vec::new();
    for j in 0..LATS {
        for i in 0..LONS {
            let (a, b) = (j * LONS + i, j * LONS + (i + 1) % LONS);
            let (c, d) = (a + LONS, b + LONS);
            faces.push([a as u32, c as u32, b as u32]);
            faces.push([b as u32, c as u32, d as u32]);
        }
    }
    (vertices, faces)
}

/// Writes the sphere (`sphere_mesh`) and the object's points (vertices without faces) as
/// ascii PLY.
pub fn export_ply(path: &Path, scene: &MapScene, field: &Field, lut: &[[f32; 3]]) -> Result<()> {
    let (mut vertices, faces) = sphere_mesh(scene, field, lut);
    let object = OBJECT_COLOR.map(to_byte);
    vertices.extend(scene.points.iter().map(|p| (*p, object)));
    let mut out = format!(
        "ply\nformat ascii 1.0\ncomment graspmap map sphere and object\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        vertices.len(),
        faces.len()
    );
    for (p, c) in &vertices {
        let _ = writeln!(out, "{} {} {} {} {} {}", p.x, p.y, p.z, c[0], c[1], c[2]);
    }
    for f in &faces {
        let _ = writeln!(out, "3 {} {} {}", f[0], f[1], f[2]);
    }
    crate::base::files::write_atomic(path, out.as_bytes())
}
