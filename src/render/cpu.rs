//! The CPU twin of `shaders/render.wgsl`: the same sphere ray cast per pixel centre and the
//! same point splats and solid triangles with a depth test, so that it draws the picture the
//! GPU draws; its entry points and helpers carry the WGSL names (`sphere_fragment`,
//! `point_vertex`, `point_fragment`, `box_vertex`, `field_at`, `depth_of`, `sphere_hit`,
//! `project`, `shade_sphere`, `shade_point`, `lut_index`).

use glam::Vec3;
use rayon::prelude::*;

use super::colormap::lut_index;
use super::field::Field;
use super::view::{to_byte, GpuView, Layers, Triangle};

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
/// radius in metres) and its shaded colour (from its base colour). WGSL twin:
/// `point_vertex`.
pub fn point_vertex(
    view: &GpuView,
    p: Vec3,
    n: Vec3,
    radius: f32,
    base: [f32; 3],
) -> (f32, f32, f32, f32, [f32; 3]) {
    let (cx, cy, d) = view.project(p);
    (cx, cy, d, view.splat_px(radius), view.shade_point(base, n))
}

/// Whether the pixel `(dx, dy)` from a splat's centre lies on its disc of `r` pixels. WGSL
/// twin: `point_fragment`.
pub fn point_fragment(dx: f32, dy: f32, r: f32) -> bool {
    dx * dx + dy * dy <= r * r
}

/// A triangle's corner `k` in pixels and depth. WGSL twin: `box_vertex`.
pub fn box_vertex(view: &GpuView, t: &Triangle, k: usize) -> (f32, f32, f32) {
    view.project(t.corners[k])
}

/// One view of `layers` as RGBA bytes, `width × height`.
pub fn draw(view: &GpuView, layers: &Layers<'_>) -> Vec<u8> {
    let (w, h) = (view.width as usize, view.height as usize);
    let mut color = vec![view.background; w * h];
    let mut depth = vec![1f32; w * h];
    if let Some(field) = layers.field {
        color
            .par_chunks_mut(w)
            .zip(depth.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, (row, zrow))| {
                for x in 0..w {
                    if let Some((c, d)) =
                        sphere_fragment(view, field, layers.lut, x as f32 + 0.5, y as f32 + 0.5)
                    {
                        row[x] = c;
                        zrow[x] = d;
                    }
                }
            });
    }
    let points = layers.points.iter().zip(layers.normals).zip(layers.radii);
    for (((p, n), radius), base) in points.zip(layers.colors) {
        let (cx, cy, d, r, shaded) = point_vertex(view, *p, *n, *radius, *base);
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
    for t in layers.triangles {
        rasterize(view, t, &mut color, &mut depth, w, h);
    }
    color
        .iter()
        .flat_map(|c| [to_byte(c[0]), to_byte(c[1]), to_byte(c[2]), 255])
        .collect()
}

/// Draws a triangle's pixels whose centres it covers (edges shared by two triangles drawn
/// once: the top-left rule), its depth interpolated across it and tested; the CPU side of
/// the rasterizer that runs between `box_vertex` and `box_fragment` (which returns the
/// triangle's colour).
fn rasterize(
    view: &GpuView,
    t: &Triangle,
    color: &mut [[f32; 3]],
    depth: &mut [f32],
    w: usize,
    h: usize,
) {
    let v: [(f32, f32, f32); 3] = std::array::from_fn(|k| box_vertex(view, t, k));
    let edge = |a: (f32, f32, f32), b: (f32, f32, f32), x: f32, y: f32| {
        (b.0 - a.0) * (y - a.1) - (b.1 - a.1) * (x - a.0)
    };
    let area = edge(v[0], v[1], v[2].0, v[2].1);
    if area == 0.0 || !area.is_finite() {
        return;
    }
    // Counter-clockwise on the screen (y down), so that inside is positive for every edge.
    let v = if area < 0.0 { [v[0], v[2], v[1]] } else { v };
    let area = area.abs();
    // An edge is top or left when, walking it with the inside on its right in y-down
    // coordinates, it runs left (top) or down (left).
    let top_left = |a: (f32, f32, f32), b: (f32, f32, f32)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        (dy == 0.0 && dx < 0.0) || dy > 0.0
    };
    let edges = [(1, 2), (2, 0), (0, 1)];
    let bias: [bool; 3] = edges.map(|(a, b)| top_left(v[a], v[b]));
    let lo_x = v
        .iter()
        .map(|p| p.0)
        .fold(f32::INFINITY, f32::min)
        .floor()
        .max(0.0) as usize;
    let hi_x = v
        .iter()
        .map(|p| p.0)
        .fold(f32::NEG_INFINITY, f32::max)
        .ceil()
        .min(w as f32) as usize;
    let lo_y = v
        .iter()
        .map(|p| p.1)
        .fold(f32::INFINITY, f32::min)
        .floor()
        .max(0.0) as usize;
    let hi_y = v
        .iter()
        .map(|p| p.1)
        .fold(f32::NEG_INFINITY, f32::max)
        .ceil()
        .min(h as f32) as usize;
    for y in lo_y..hi_y {
        for x in lo_x..hi_x {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let e = edges.map(|(a, b)| edge(v[a], v[b], px, py));
            let inside = (0..3).all(|i| e[i] > 0.0 || (e[i] == 0.0 && bias[i]));
            if !inside {
                continue;
            }
            let d = (e[0] * v[0].2 + e[1] * v[1].2 + e[2] * v[2].2) / area;
            let k = y * w + x;
            if d < depth[k] {
                depth[k] = d;
                color[k] = t.color;
            }
        }
    }
}
