//! The CPU twin of `shaders/render.wgsl`: the same sphere ray cast per pixel centre and the
//! same point splats with a depth test, so that it draws the picture the GPU draws.

use glam::Vec3;
use rayon::prelude::*;

use super::colormap::lut_index;
use super::field::Field;
use super::view::{to_byte, GpuView};

/// One view as RGBA bytes, `width × height`.
pub fn draw(
    view: &GpuView,
    field: &Field,
    lut: &[[f32; 3]],
    points: &[Vec3],
    normals: &[Vec3],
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
                if let Some((offset, normal, d)) = view.sphere_hit(x as f32 + 0.5, y as f32 + 0.5) {
                    let base = match field.at(offset / view.radius) {
                        Some(v) => lut[lut_index(v)],
                        None => view.grey,
                    };
                    row[x] = view.shade_sphere(base, normal);
                    zrow[x] = d;
                }
            }
        });
    let r = view.splat_px;
    for (p, n) in points.iter().zip(normals) {
        let (cx, cy, d) = view.project(*p);
        let shaded = view.shade_point(*n);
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
                if dx * dx + dy * dy <= r * r && d < depth[k] {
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
