//! Pictures of a map (SPEC §8): the sphere of wrist directions coloured by the measure,
//! the object inside, a colour bar and a title — drawn on the GPU by wgpu's render
//! pipeline (`gpu.rs`) or by its CPU twin (`cpu.rs`); equirectangular and Mollweide panels;
//! a vertex-coloured PLY export.

pub mod colormap;
pub mod cpu;
pub mod field;
mod glb;
pub mod gpu;
pub mod page;
pub mod picture;
pub mod plan;
pub mod plan_page;
mod ply;
pub mod scene;
pub mod text;
pub mod view;

use std::f32::consts::PI;

use glam::Vec3;

pub use colormap::Colormap;
pub use field::{Aggregate, Field};
pub use glb::export_glb;
pub use picture::PictureSpec;
pub use ply::export_ply;
pub use scene::MapScene;

use crate::error::{Error, Result};
use crate::gpu::AdapterFilter;
use crate::score::Backend;
use colormap::{lut_index, NO_DATA};
use view::{to_byte, GpuView};

/// How the sphere is laid out in the picture.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Projection {
    /// Shaded 3D views of the sphere with the object inside.
    #[default]
    Sphere,
    /// Longitude across, latitude up: the whole map at once.
    Equirect,
    /// The equal-area Mollweide ellipse.
    Mollweide,
}

impl crate::base::names::Named for Projection {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Projection::Sphere,
            "sphere",
            "Shaded 3D views of the sphere with the object inside",
        ),
        (
            Projection::Equirect,
            "equirect",
            "Longitude across, latitude up: the whole map at once",
        ),
        (
            Projection::Mollweide,
            "mollweide",
            "The equal-area Mollweide ellipse",
        ),
    ];
}

/// What a picture shows and how.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Camera azimuth and elevation in degrees, one per view (a row of views).
    pub views: Vec<(f32, f32)>,
    /// Remove the half of the sphere facing the camera.
    pub cut: bool,
    /// The colormap.
    pub colormap: Colormap,
    /// The whole picture's size in pixels.
    pub size: (u32, u32),
    /// Background colour, channels in [0, 1].
    pub background: [f32; 3],
    /// The layout.
    pub projection: Projection,
    /// The title line.
    pub title: String,
    /// The measure's name for the colour bar.
    pub measure: String,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            views: vec![(30.0, 20.0)],
            cut: false,
            colormap: Colormap::Viridis,
            size: (1024, 768),
            background: [1.0; 3],
            projection: Projection::Sphere,
            title: String::new(),
            measure: "q_fs".into(),
        }
    }
}

/// A rectangle of the picture, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left.
    pub x: usize,
    /// Top.
    pub y: usize,
    /// Width.
    pub w: usize,
    /// Height.
    pub h: usize,
}

/// A finished picture and where its parts are.
#[derive(Clone, Debug)]
pub struct Picture {
    /// RGBA bytes, row by row.
    pub rgba: Vec<u8>,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Each view (or the projection panel).
    pub views: Vec<Rect>,
    /// The colour bar (top row is 1, bottom row 0).
    pub bar: Rect,
    /// What drew the views: `"cpu"` or the GPU adapter's name.
    pub engine: String,
}

impl Picture {
    /// The RGB colour of a pixel.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.width + x) * 4;
        [self.rgba[i], self.rgba[i + 1], self.rgba[i + 2]]
    }

    /// Writes the picture as PNG (through a temporary file renamed into place).
    pub fn save_png(&self, path: &std::path::Path) -> Result<()> {
        use image::ImageEncoder;
        let mut bytes = Vec::new();
        image::codecs::png::PngEncoder::new(&mut bytes)
            .write_image(
                &self.rgba,
                self.width as u32,
                self.height as u32,
                image::ExtendedColorType::Rgba8,
            )
            .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
        crate::base::files::write_atomic(path, &bytes)
    }
}

const TITLE_H: usize = 30;
const BAR_AREA_W: usize = 120;

/// Where the views and the colour bar go in a `w × h` picture with `n` views.
pub fn layout(w: usize, h: usize, n: usize) -> (Vec<Rect>, Rect) {
    let area_w = w.saturating_sub(BAR_AREA_W).max(n);
    let view_w = area_w / n.max(1);
    let view_h = h.saturating_sub(TITLE_H).max(1);
    let views = (0..n)
        .map(|k| Rect {
            x: k * view_w,
            y: TITLE_H,
            w: view_w,
            h: view_h,
        })
        .collect();
    let bar = Rect {
        x: area_w + 16,
        y: TITLE_H + 40,
        w: 26,
        h: view_h.saturating_sub(80).max(2),
    };
    (views, bar)
}

/// Which engine draws the views.
enum Engine {
    Cpu,
    Gpu(Box<gpu::GpuRenderer>),
}

fn engine(backend: Backend, adapter: Option<&str>) -> Result<Engine> {
    Ok(match backend {
        Backend::Cpu => Engine::Cpu,
        Backend::Gpu => Engine::Gpu(Box::new(gpu::GpuRenderer::new(
            AdapterFilter::Any,
            adapter,
        )?)),
        Backend::Auto => match gpu::GpuRenderer::new(AdapterFilter::Hardware, adapter) {
            Ok(r) => Engine::Gpu(Box::new(r)),
            Err(_) => Engine::Cpu,
        },
    })
}

/// Draws a picture of `scene`.
pub fn render(
    scene: &MapScene,
    options: &RenderOptions,
    backend: Backend,
    adapter: Option<&str>,
) -> Result<Picture> {
    let (w, h) = (options.size.0 as usize, options.size.1 as usize);
    if w < 200 || h < 150 || w > 16384 || h > 16384 {
        return Err(Error::invalid(
            "size",
            format!("{w}×{h} is outside 200×150 … 16384×16384"),
        ));
    }
    let field = Field::new(&scene.values);
    let lut = options.colormap.table();
    let n = if options.projection == Projection::Sphere {
        options.views.len().max(1)
    } else {
        1
    };
    let (views, bar) = layout(w, h, n);
    let bg = options.background.map(to_byte);
    let mut rgba: Vec<u8> = std::iter::repeat_n([bg[0], bg[1], bg[2], 255], w * h)
        .flatten()
        .collect();
    let mut engine_name = "cpu".to_string();
    match options.projection {
        Projection::Sphere => {
            let eng = engine(backend, adapter)?;
            let colors = vec![view::OBJECT_COLOR; scene.points.len()];
            if let Engine::Gpu(r) = &eng {
                engine_name = r.adapter().name.clone();
            }
            for (rect, &(az, el)) in views.iter().zip(&options.views) {
                let cam = GpuView::new(
                    scene.com,
                    scene.radius,
                    az,
                    el,
                    rect.w as u32,
                    rect.h as u32,
                    options.cut,
                    options.background,
                );
                let layers = view::Layers {
                    field: Some(&field),
                    lut: &lut,
                    points: &scene.points,
                    normals: &scene.normals,
                    radii: &scene.radii,
                    colors: &colors,
                    triangles: &[],
                };
                let pixels = match &eng {
                    Engine::Cpu => cpu::draw(&cam, &layers),
                    Engine::Gpu(r) => r.draw(&cam, &layers)?,
                };
                blit(&mut rgba, w, rect, &pixels);
                draw_hand(&mut rgba, w, rect, &cam, &scene.hand);
            }
        }
        Projection::Equirect | Projection::Mollweide => {
            let rect = views[0];
            let pixels = panel(
                &field,
                &lut,
                rect.w,
                rect.h,
                options.projection,
                options.background,
            );
            blit(&mut rgba, w, &rect, &pixels);
        }
    }
    draw_bar(&mut rgba, w, &bar, &lut, &options.measure);
    text::draw_text(&mut rgba, w, 10, 8, &options.title, 2, [20, 20, 20]);
    Ok(Picture {
        rgba,
        width: w,
        height: h,
        views,
        bar,
        engine: engine_name,
    })
}

/// The edges of a box by its corners' indices (bit 0: x, bit 1: y, bit 2: z).
const EDGES: [(usize, usize); 12] = [
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
];

/// Draws each box of `hand` as a wire frame over the view `rect` (edges 2 px wide, dark).
fn draw_hand(rgba: &mut [u8], width: usize, rect: &Rect, cam: &GpuView, hand: &[[Vec3; 8]]) {
    let ink = [30u8, 30, 30];
    for corners in hand {
        let px: Vec<(f32, f32)> = corners
            .iter()
            .map(|c| {
                let (x, y, _) = cam.project(*c);
                (x, y)
            })
            .collect();
        for (a, b) in EDGES {
            let (p, q) = (px[a], px[b]);
            let steps = (q.0 - p.0).abs().max((q.1 - p.1).abs()).ceil().max(1.0) as usize;
            for k in 0..=steps {
                let t = k as f32 / steps as f32;
                let (x, y) = (p.0 + (q.0 - p.0) * t, p.1 + (q.1 - p.1) * t);
                for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                    let (x, y) = ((x + dx - 0.5).floor(), (y + dy - 0.5).floor());
                    if x < 0.0 || y < 0.0 || x >= rect.w as f32 || y >= rect.h as f32 {
                        continue;
                    }
                    let i = ((rect.y + y as usize) * width + rect.x + x as usize) * 4;
                    rgba[i..i + 3].copy_from_slice(&ink);
                }
            }
        }
    }
}

fn blit(rgba: &mut [u8], width: usize, rect: &Rect, pixels: &[u8]) {
    for y in 0..rect.h {
        let dst = ((rect.y + y) * width + rect.x) * 4;
        rgba[dst..dst + rect.w * 4].copy_from_slice(&pixels[y * rect.w * 4..(y + 1) * rect.w * 4]);
    }
}

fn draw_bar(rgba: &mut [u8], width: usize, bar: &Rect, lut: &[[f32; 3]], measure: &str) {
    for y in 0..bar.h {
        let v = 1.0 - y as f32 / (bar.h - 1) as f32;
        let c = lut[lut_index(v)].map(to_byte);
        for x in 0..bar.w {
            let i = ((bar.y + y) * width + bar.x + x) * 4;
            rgba[i..i + 3].copy_from_slice(&c);
        }
    }
    let ink = [20, 20, 20];
    let label_x = bar.x + bar.w + 6;
    text::draw_text(rgba, width, label_x, bar.y, "1", 2, ink);
    text::draw_text(rgba, width, label_x, bar.y + bar.h / 2 - 7, "0.5", 2, ink);
    text::draw_text(rgba, width, label_x, bar.y + bar.h - 14, "0", 2, ink);
    text::draw_text(
        rgba,
        width,
        bar.x.saturating_sub(6),
        bar.y.saturating_sub(26),
        measure,
        2,
        ink,
    );
}

/// The colour of the field at a direction, unlit (grey where no pose is ok).
pub fn flat_color(field: &Field, lut: &[[f32; 3]], d: Vec3) -> [u8; 3] {
    match field.field_at(d) {
        Some(v) => lut[lut_index(v)].map(to_byte),
        None => NO_DATA.map(to_byte),
    }
}

/// The longitude and latitude shown at pixel centre `(x, y)` of a `w × h` panel, or `None`
/// outside the projection (Mollweide's ellipse).
pub fn panel_lonlat(
    projection: Projection,
    x: usize,
    y: usize,
    w: usize,
    h: usize,
) -> Option<(f32, f32)> {
    let u = (x as f32 + 0.5) / w as f32;
    let v = (y as f32 + 0.5) / h as f32;
    match projection {
        Projection::Mollweide => {
            let s2 = std::f32::consts::SQRT_2;
            let mx = (u * 2.0 - 1.0) * 2.0 * s2;
            let my = (1.0 - v * 2.0) * s2;
            let theta = (my / s2).clamp(-1.0, 1.0).asin();
            let lon = PI * mx / (2.0 * s2 * theta.cos());
            let lat = ((2.0 * theta + (2.0 * theta).sin()) / PI)
                .clamp(-1.0, 1.0)
                .asin();
            (lon.abs() <= PI && (mx / (2.0 * s2)).powi(2) + (my / s2).powi(2) <= 1.0)
                .then_some((lon, lat))
        }
        _ => Some((-PI + u * 2.0 * PI, PI / 2.0 - v * PI)),
    }
}

fn panel(
    field: &Field,
    lut: &[[f32; 3]],
    w: usize,
    h: usize,
    projection: Projection,
    background: [f32; 3],
) -> Vec<u8> {
    let bg = background.map(to_byte);
    let mut out = Vec::with_capacity(w * h * 4);
    for y in 0..h {
        for x in 0..w {
            let c = match panel_lonlat(projection, x, y, w, h) {
                Some((lon, lat)) => flat_color(field, lut, field::direction(lon, lat)),
                None => bg,
            };
            out.extend_from_slice(&[c[0], c[1], c[2], 255]);
        }
    }
    out
}

/// Two maps side by side as equirectangular panels with one colour bar (for `compare`).
pub fn side_by_side(
    a: &[field::DirectionValue],
    b: &[field::DirectionValue],
    labels: [&str; 2],
    measure: &str,
    colormap: Colormap,
) -> Picture {
    let (w, h) = (1280usize, 480usize);
    let lut = colormap.table();
    let mut rgba: Vec<u8> = std::iter::repeat_n([255u8, 255, 255, 255], w * h)
        .flatten()
        .collect();
    let (views, bar) = layout(w, h, 2);
    for ((rect, values), label) in views.iter().zip([a, b]).zip(labels) {
        let inner = Rect {
            x: rect.x + 8,
            y: rect.y + 24,
            w: rect.w - 16,
            h: ((rect.w - 16) / 2).min(rect.h - 30),
        };
        let pixels = panel(
            &Field::new(values),
            &lut,
            inner.w,
            inner.h,
            Projection::Equirect,
            [1.0; 3],
        );
        blit(&mut rgba, w, &inner, &pixels);
        text::draw_text(&mut rgba, w, inner.x, rect.y + 2, label, 2, [20, 20, 20]);
    }
    draw_bar(&mut rgba, w, &bar, &lut, measure);
    text::draw_text(
        &mut rgba,
        w,
        10,
        8,
        &format!(
            "{} - equirectangular, longitude across, latitude up",
            measure.to_uppercase()
        ),
        2,
        [20, 20, 20],
    );
    Picture {
        rgba,
        width: w,
        height: h,
        views,
        bar,
        engine: "cpu".into(),
    }
}
