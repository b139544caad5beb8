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

/// Writes the sphere (a latitude–longitude mesh, vertex colours from the field) and the
/// object's points (vertices without faces) as ascii PLY.
pub fn export_ply(path: &Path, scene: &MapScene, field: &Field, lut: &[[f32; 3]]) -> Result<()> {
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
            faces.push([a, c, b]);
            faces.push([b, c, d]);
        }
    }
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
    crate::files::write_atomic(path, out.as_bytes())
}
