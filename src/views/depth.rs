//! Single views (SPEC §10): one depth image per camera, built once on the CPU from the
//! cloud and handed unchanged to every backend. The occlusion test that reads them is
//! `occluded` in `cpu.rs` and its WGSL twin in `shaders/score.wgsl`.
//!
//! A camera's image is a pinhole (gnomonic) image with pixels of angular size `α` at its
//! centre: the direction `d` from the camera has image coordinates
//! `u = (d·e1)/(d·w) / α`, `v = (d·e2)/(d·w) / α`, and pixel `(⌊u⌋, ⌊v⌋)`. Straight edges
//! stay straight, so a box's pixels lie within the rectangle of its corners' pixels, and
//! every pixel is a cone of angular radius at most `α·√2/2` about its central ray.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::error::{Error, Result};

/// Pixels per tile side: each tile holds the smallest depth of its `TILE × TILE` pixels, so
/// that a box skips whole tiles that are plainly in front of the surface (`TILE` in
/// `shaders/score.wgsl` too).
pub const TILE: u32 = 8;
/// The depth of a pixel that holds no point (`FAR` in `shaders/score.wgsl`).
pub const FAR: f32 = 3.0e38;
/// At most this many cameras (real and mirrored) per scene (`MAX_CAMERAS` in WGSL).
pub const MAX_CAMERAS: usize = 16;
/// At most this many pixels in one camera's image.
pub const MAX_PIXELS: usize = 1 << 24;
/// Points more than about 84° off a camera's axis (`d·w ≤ 0.1 |d|`) are left out of its
/// image: no depth camera sees them, and they would stretch the image without bound.
pub const MIN_AXIS_COSINE: f32 = 0.1;

/// One camera and where its image lies in [`Views::images`]. WGSL twin: `Camera`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Camera {
    /// The camera centre, in the cloud's frame.
    pub position: [f32; 3],
    /// Angular pixel size `α` (radians).
    pub alpha: f32,
    /// The optical axis `w` (unit, towards the object).
    pub w: [f32; 3],
    /// Image width in pixels.
    pub width: u32,
    /// The image's first axis `e1` (unit, ⟂ w).
    pub e1: [f32; 3],
    /// Image height in pixels.
    pub height: u32,
    /// The image's second axis `e2 = w × e1`.
    pub e2: [f32; 3],
    /// Index of the image's first pixel in [`Views::images`].
    pub depth_offset: u32,
    /// Pixel column of the image's column 0 (`⌊u⌋` there).
    pub i0: i32,
    /// Pixel row of the image's row 0.
    pub j0: i32,
    /// Tiles per row.
    pub tiles_x: u32,
    /// Index of the image's first tile in [`Views::images`].
    pub tile_offset: u32,
}

impl Camera {
    /// The camera centre.
    pub fn position(&self) -> Vec3 {
        Vec3::from(self.position)
    }

    /// Tiles per column.
    pub fn tiles_y(&self) -> u32 {
        self.height.div_ceil(TILE)
    }
}

/// What the cameras saw: their depth images and the occlusion settings.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Views {
    /// The cameras (empty: the cloud is taken as complete).
    pub cameras: Vec<Camera>,
    /// Every camera's pixels (row-major, [`FAR`] where no point fell) and, after each
    /// image's pixels, its tiles' smallest depths.
    pub images: Vec<f32>,
    /// `ε`, `--occlusion-margin` (metres).
    pub margin: f32,
    /// `--occlusion strict`: the closing sweep is tested too.
    pub strict: bool,
}

/// The default angular pixel: the median nearest-neighbour spacing of `points` divided by
/// their median distance to `camera` (SPEC §10).
pub fn default_pixel(points: &[Vec3], spacing: f32, camera: Vec3) -> f32 {
    let mut distances: Vec<f32> = points.iter().map(|p| p.distance(camera)).collect();
    spacing / crate::cloud::median(&mut distances).max(1e-9)
}

/// A camera's pixel coordinates `(u, v)` of `p` (in pixels, not yet floored), or `None`
/// when `p` is too far off the axis to be imaged.
fn project(position: Vec3, w: Vec3, e1: Vec3, e2: Vec3, alpha: f32, p: Vec3) -> Option<(f32, f32)> {
    let d = p - position;
    let dw = d.dot(w);
    (dw > MIN_AXIS_COSINE * d.length()).then(|| (d.dot(e1) / dw / alpha, d.dot(e2) / dw / alpha))
}

impl Views {
    /// The depth images of cameras at `positions` looking at `target`, from `points`; each
    /// point is splatted over the 3 × 3 pixels about its own. `alphas` gives each camera's
    /// angular pixel size.
    pub fn build(
        points: &[Vec3],
        positions: &[Vec3],
        alphas: &[f32],
        target: Vec3,
        margin: f32,
        strict: bool,
    ) -> Result<Views> {
        Views::build_in_scene(points, &[], 0..0, positions, alphas, target, margin, strict)
    }

    /// [`Views::build`] for one object of a scene (SPEC §15): the cameras in `seen_by` (the
    /// real ones) also saw `occluders`, the scene's other objects, so the space behind them is
    /// unseen as well; virtual cameras see the object alone.
    #[allow(
        clippy::too_many_arguments,
        reason = "build's arguments and the occluders with the cameras that saw them"
    )]
    pub fn build_in_scene(
        points: &[Vec3],
        occluders: &[Vec3],
        seen_by: std::ops::Range<usize>,
        positions: &[Vec3],
        alphas: &[f32],
        target: Vec3,
        margin: f32,
        strict: bool,
    ) -> Result<Views> {
        if positions.len() > MAX_CAMERAS {
            return Err(Error::invalid(
                "cameras",
                format!(
                    "at most {MAX_CAMERAS} cameras (mirrored ones included), got {}",
                    positions.len()
                ),
            ));
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(Error::invalid(
                "occlusion margin",
                format!("must be a finite length ≥ 0, got {margin}"),
            ));
        }
        let mut views = Views {
            cameras: Vec::new(),
            images: Vec::new(),
            margin,
            strict,
        };
        for (k, (&position, &alpha)) in positions.iter().zip(alphas).enumerate() {
            if !position.is_finite() {
                return Err(Error::invalid(
                    "camera",
                    format!("camera {} is not finite: {position}", k + 1),
                ));
            }
            if !(alpha.is_finite() && alpha > 0.0) {
                return Err(Error::invalid(
                    "camera pixel",
                    format!("must be a finite angle > 0 (radians), got {alpha}"),
                ));
            }
            let (w, e1, e2) =
                crate::cloud::scan::camera_axes(position, target).ok_or_else(|| {
                    Error::invalid(
                        "camera",
                        format!("camera {} sits on the centre of mass {target}", k + 1),
                    )
                })?;
            let others = if seen_by.contains(&k) { occluders } else { &[] };
            let pixels: Vec<(i64, i64, f32)> = points
                .iter()
                .chain(others)
                .filter_map(|&p| {
                    project(position, w, e1, e2, alpha, p)
                        .map(|(u, v)| (u.floor() as i64, v.floor() as i64, p.distance(position)))
                })
                .collect();
            let (mut i_lo, mut i_hi, mut j_lo, mut j_hi) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
            for &(i, j, _) in &pixels {
                (i_lo, i_hi, j_lo, j_hi) = (i_lo.min(i), i_hi.max(i), j_lo.min(j), j_hi.max(j));
            }
            let mut camera = Camera {
                position: position.to_array(),
                alpha,
                w: w.to_array(),
                e1: e1.to_array(),
                e2: e2.to_array(),
                depth_offset: views.images.len() as u32,
                ..Default::default()
            };
            if !pixels.is_empty() {
                let (width, height) = (i_hi - i_lo + 3, j_hi - j_lo + 3);
                if (width * height) as usize > MAX_PIXELS
                    || i_lo.abs() > (1 << 30)
                    || j_lo.abs() > (1 << 30)
                {
                    return Err(Error::invalid(
                        "camera pixel",
                        format!("camera {}'s image would be {width} × {height} pixels (at most {MAX_PIXELS}); choose a larger angular pixel", k + 1),
                    ));
                }
                camera.i0 = (i_lo - 1) as i32;
                camera.j0 = (j_lo - 1) as i32;
                camera.width = width as u32;
                camera.height = height as u32;
            }
            let (width, height) = (camera.width as usize, camera.height as usize);
            let mut depth = vec![FAR; width * height];
            for &(i, j, t) in &pixels {
                let (x, y) = (
                    (i - camera.i0 as i64) as usize,
                    (j - camera.j0 as i64) as usize,
                );
                for yy in y - 1..=y + 1 {
                    for xx in x - 1..=x + 1 {
                        let d = &mut depth[yy * width + xx];
                        *d = d.min(t);
                    }
                }
            }
            camera.tiles_x = camera.width.div_ceil(TILE);
            let tiles_y = camera.tiles_y() as usize;
            let mut tiles = vec![FAR; camera.tiles_x as usize * tiles_y];
            for (y, row) in depth.chunks(width.max(1)).enumerate().take(height) {
                for (x, &d) in row.iter().enumerate() {
                    let tile = &mut tiles
                        [(y / TILE as usize) * camera.tiles_x as usize + x / TILE as usize];
                    *tile = tile.min(d);
                }
            }
            views.images.extend_from_slice(&depth);
            camera.tile_offset = views.images.len() as u32;
            views.images.extend_from_slice(&tiles);
            views.cameras.push(camera);
        }
        Ok(views)
    }

    /// The depth of pixel `(i, j)` of camera `k` (image indices), [`FAR`] where no point fell
    /// or outside the image.
    pub fn depth(&self, k: usize, i: i64, j: i64) -> f32 {
        let c = &self.cameras[k];
        if i < 0 || j < 0 || i >= c.width as i64 || j >= c.height as i64 {
            return FAR;
        }
        self.images[c.depth_offset as usize + j as usize * c.width as usize + i as usize]
    }

    /// How far `x` lies behind the surface camera `k` observed along its ray (negative: in
    /// front of it); where the ray hit no point, `Err` with whether a point fell within
    /// `halo` of the ray there (`Err(true)` too when `x` is too far off the camera's axis to
    /// be imaged).
    pub fn behind_surface(&self, k: usize, x: Vec3, halo: f32) -> std::result::Result<f32, bool> {
        let c = &self.cameras[k];
        let (w, e1, e2) = (Vec3::from(c.w), Vec3::from(c.e1), Vec3::from(c.e2));
        let Some((u, v)) = project(c.position(), w, e1, e2, c.alpha, x) else {
            return Err(true);
        };
        let (i, j) = (
            u.floor() as i64 - c.i0 as i64,
            v.floor() as i64 - c.j0 as i64,
        );
        let t = x.distance(c.position());
        let d = self.depth(k, i, j);
        if d < FAR {
            return Ok(t - d);
        }
        let r = ((halo / (c.alpha * t)).ceil() as i64).clamp(0, 8);
        Err((-r..=r).any(|dj| (-r..=r).any(|di| self.depth(k, i + di, j + dj) < FAR)))
    }

    /// Whether some camera saw `x` as free space: its ray hit the observed surface more than
    /// `tolerance` beyond `x`, or hit no point and passed no point within `halo` (completion's
    /// test of a prediction).
    pub fn seen_free(&self, x: Vec3, tolerance: f32, halo: f32) -> bool {
        (0..self.cameras.len()).any(|k| match self.behind_surface(k, x, halo) {
            Ok(gap) => gap < -tolerance,
            Err(near_silhouette) => !near_silhouette,
        })
    }

    /// Whether `x` is unseen (SPEC §10): behind the observed surface by more than the margin
    /// for every camera. A pointwise reference for tests; the scorers test whole boxes.
    pub fn unseen(&self, x: Vec3) -> bool {
        !self.cameras.is_empty()
            && self.cameras.iter().enumerate().all(|(k, c)| {
                let (w, e1, e2) = (Vec3::from(c.w), Vec3::from(c.e1), Vec3::from(c.e2));
                let Some((u, v)) = project(c.position(), w, e1, e2, c.alpha, x) else {
                    return false;
                };
                let d = self.depth(
                    k,
                    u.floor() as i64 - c.i0 as i64,
                    v.floor() as i64 - c.j0 as i64,
                );
                d < FAR && x.distance(c.position()) > d + self.margin
            })
    }
}
