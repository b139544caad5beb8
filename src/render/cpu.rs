//! The CPU twin of `shaders/render.wgsl`: the same sphere ray cast per pixel centre and the
//! same point splats with a depth test, so that it draws the picture the GPU draws; its
//! entry points and helpers carry the WGSL names (`sphere_fragment`, `point_vertex`,
//! `point_fragment`, `field_at`, `depth_of`, `sphere_hit`, `project`, `shade_sphere`,
//! `shade_point`, `lut_index`).

use glam::Vec3;
use rayon::prelude::*;

use super::colormap::lut_index;
use super::field::Field;
use super::view::{to_byte, GpuView};

/// The sphere's colour and depth at the pixel centre `(px, py)`, or `None` off the sphere.
/// WGSL twin: `sphere_fragment`.
pub fn sphere_fragment(
    view: &GpuView,
    field: &Field,
    lut: &[[f32; 3]],
    px: f32,
    py: f32,
) -> Option<([f32; 3], f32)> {
    let (offset, normal, d) = view.sphere_hit(px, py)?;
    let base = match field.field_at(offset / view.radius) {
        Some(v) => lut[lut_index(v)],
        None => view.grey,
    };
    Some((view.shade_sphere(base, normal), d))
}

/// A point's splat: its centre in pixels, its depth, its disc radius in pixels (from its
/// radius in metres) and its shaded colour. WGSL twin: `point_vertex`.
pub fn point_vertex(
    view: &GpuView,
    p: Vec3,
    n: Vec3,
    radius: f32,
) -> (f32, f32, f32, f32, [f32; 3]) {
    let (cx, cy, d) = view.project(p);
    (cx, cy, d, view.splat_px(radius), view.shade_point(n))
}

/// Whether the pixel `(dx, dy)` from a splat's centre lies on its disc of `r` pixels. WGSL
/// twin: `point_fragment`.
pub fn point_fragment(dx: f32, dy: f32, r: f32) -> bool {
    dx * dx + dy * dy <= r * r
}

/// One view as RGBA bytes, `width × height`.
pub fn draw(
    view: &GpuView,
    field: &Field,
    lut: &[[f32; 3]],
    points: &[Vec3],
    normals: &[Vec3],
    radii: &[f32],
) -> Vec<u8> {
    let (w, h) = (view.width as usize, view.height as usize);
    let mut color = vec![[0f32; 3]; w * h];
    let mut depth = vec![1f32; w * h];
    color
        .par_chunks_mut(w)
        .zip(depth.par_chunks_mut(w))
        .enumerate()
        .for_each(|(y, (row, zrow))| {
            for x in 0..w {
                row[x] = view.background;
                if let Some((c, d)) =
                    sphere_fragment(view, field, lut, x as f32 + 0.5, y as f32 + 0.5)
                {
                    row[x] = c;
                    zrow[x] = d;
                }
            }
        });
    for ((p, n), radius) in points.iter().zip(normals).zip(radii) {
        let (cx, cy, d, r, shaded) = point_vertex(view, *p, *n, *radius);
        let (x0, x1) = (
            ((cx - r - 1.0).floor().max(0.0)) as usize,
            ((cx + r + 1.0).ceil().min(w as f32)) as usize,
        );
        let (y0, y1) = (
            ((cy - r - 1.0).floor().max(0.0)) as usize,
            ((cy + r + 1.0).ceil().min(h as f32)) as usize,
        );
        for y in y0..y1 {
            for x in x0..x1 {
                let (dx, dy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
                let k = y * w + x;
                if point_fragment(dx, dy, r) && d < depth[k] {
                    depth[k] = d;
                    color[k] = shaded;
                }
            }
        }
    }
    color
        .iter()
        .flat_map(|c| [to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), 255])
        .collect()
}
