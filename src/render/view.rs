//! The camera and the shading both renderers share; [`GpuView`] carries them to the GPU;
//! [`Layers`] is what one view draws.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// The smallest point disc, in pixels (`SPLAT_MIN_PX` in `shaders/render.wgsl` too).
pub const SPLAT_MIN_PX: f32 = 1.0;
/// The largest point disc, in pixels (`SPLAT_MAX_PX` in `shaders/render.wgsl` too).
pub const SPLAT_MAX_PX: f32 = 24.0;

/// The base colour of the object's points.
pub const OBJECT_COLOR: [f32; 3] = [0.86, 0.78, 0.66];

/// An orthographic camera looking at the map sphere, with the light and the options of
/// one view. WGSL twin: `View` in `shaders/render.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuView {
    /// Sphere centre (the centre of mass).
    pub center: [f32; 3],
    /// Sphere radius (the shell radius).
    pub radius: f32,
    /// Camera right axis.
    pub right: [f32; 3],
    /// Half the view's width in metres.
    pub half_width: f32,
    /// Camera up axis.
    pub up: [f32; 3],
    /// Half the view's height in metres.
    pub half_height: f32,
    /// View direction, from the camera into the scene.
    pub view: [f32; 3],
    /// Pixels per metre in this view (a point's disc is its radius in metres times this,
    /// clamped to [`SPLAT_MIN_PX`, `SPLAT_MAX_PX`]).
    pub pixels_per_m: f32,
    /// Unit direction towards the light.
    pub light: [f32; 3],
    /// 1 to remove the half of the sphere facing the camera.
    pub cut: u32,
    /// Background colour.
    pub background: [f32; 3],
    /// View width in pixels.
    pub width: f32,
    /// Colour where no pose is ok.
    pub grey: [f32; 3],
    /// View height in pixels.
    pub height: f32,
}

impl GpuView {
    /// A camera at azimuth `az` and elevation `el` (degrees; 0, 0 looks along +y with +x
    /// to the right and +z up; azimuth turns the camera towards +x) framing a sphere of
    /// `radius` about `center` in a `width × height` view.
    #[allow(
        clippy::too_many_arguments,
        reason = "a view is its camera, target, distance, field and image size"
    )]
    pub fn new(
        center: Vec3,
        radius: f32,
        az: f32,
        el: f32,
        width: u32,
        height: u32,
        cut: bool,
        background: [f32; 3],
    ) -> Self {
        let (az, el) = (az.to_radians(), el.clamp(-89.9, 89.9).to_radians());
        let eye = Vec3::new(az.sin() * el.cos(), -az.cos() * el.cos(), el.sin());
        let view = -eye;
        let right = view.cross(Vec3::Z).normalize();
        let up = right.cross(view);
        let half_height = radius * 1.12;
        let half_width = half_height * width as f32 / height as f32;
        let light = (eye * 0.8 + up * 0.5 - right * 0.35).normalize();
        GpuView {
            center: center.to_array(),
            radius,
            right: right.to_array(),
            half_width,
            up: up.to_array(),
            half_height,
            view: view.to_array(),
            pixels_per_m: height as f32 / (2.0 * half_height),
            light: light.to_array(),
            cut: cut as u32,
            background,
            width: width as f32,
            grey: super::colormap::NO_DATA,
            height: height as f32,
        }
    }

    /// The sphere point seen at a pixel centre `(px, py)`: its offset from the centre (a unit
    /// direction times the radius), its normal facing the camera, and its depth in [0, 1].
    /// WGSL twin: `sphere_hit`.
    pub fn sphere_hit(&self, px: f32, py: f32) -> Option<(Vec3, Vec3, f32)> {
        let x = (px / self.width) * 2.0 - 1.0;
        let y = 1.0 - (py / self.height) * 2.0;
        let lateral = Vec3::from(self.right) * (x * self.half_width)
            + Vec3::from(self.up) * (y * self.half_height);
        let d2 = lateral.length_squared();
        let r2 = self.radius * self.radius;
        if d2 > r2 {
            return None;
        }
        let h = (r2 - d2).sqrt();
        let view = Vec3::from(self.view);
        // The front hit faces the camera; a cut view sees the inside of the back half.
        let (offset, normal) = if self.cut == 1 {
            let p = lateral + view * h;
            (p, -p / self.radius)
        } else {
            let p = lateral - view * h;
            (p, p / self.radius)
        };
        Some((offset, normal, self.depth_of(offset)))
    }

    /// Depth in [0, 1] of a point at `offset` from the centre, nearer is smaller.
    /// WGSL twin: `depth_of`.
    pub fn depth_of(&self, offset: Vec3) -> f32 {
        (offset.dot(Vec3::from(self.view)) / (2.2 * self.radius) + 0.5).clamp(0.0, 1.0)
    }

    /// Pixel coordinates and depth of a world point. WGSL twin: `project`.
    pub fn project(&self, p: Vec3) -> (f32, f32, f32) {
        let offset = p - Vec3::from(self.center);
        let x = offset.dot(Vec3::from(self.right)) / self.half_width;
        let y = offset.dot(Vec3::from(self.up)) / self.half_height;
        (
            (x + 1.0) * 0.5 * self.width,
            (1.0 - y) * 0.5 * self.height,
            self.depth_of(offset),
        )
    }

    /// A disc's radius in pixels for a point disc of `radius` metres. WGSL twin: `splat_px`.
    pub fn splat_px(&self, radius: f32) -> f32 {
        (radius * self.pixels_per_m).clamp(SPLAT_MIN_PX, SPLAT_MAX_PX)
    }

    /// Lit colour of the sphere with surface colour `base` and camera-facing normal `n`.
    /// WGSL twin: `shade_sphere`.
    pub fn shade_sphere(&self, base: [f32; 3], n: Vec3) -> [f32; 3] {
        let s = 0.45 + 0.55 * n.dot(Vec3::from(self.light)).max(0.0);
        base.map(|c| c * s)
    }

    /// Lit colour of a point of colour `base` with normal `n` (two-sided). WGSL twin:
    /// `shade_point`.
    pub fn shade_point(&self, base: [f32; 3], n: Vec3) -> [f32; 3] {
        let s = 0.35 + 0.65 * n.dot(Vec3::from(self.light)).abs();
        base.map(|c| c * s)
    }

    /// An orthographic camera looking along `-eye` (a unit vector from the target towards the
    /// camera) at `center`, `up` as near the picture's up as it can be, framing a disc of
    /// `frame` metres radius in a `width × height` view, its depth range spanning `depth`
    /// metres either side of `center`: a plan's pictures, which draw no sphere.
    #[allow(
        clippy::too_many_arguments,
        reason = "a view is its camera, target, up, framing, depth and image size"
    )]
    pub fn looking(
        center: Vec3,
        eye: Vec3,
        up: Vec3,
        frame: f32,
        depth: f32,
        width: u32,
        height: u32,
        background: [f32; 3],
    ) -> Self {
        let view = -eye.normalize();
        let right = view
            .cross(up)
            .try_normalize()
            .unwrap_or_else(|| view.any_orthonormal_vector());
        let up = right.cross(view);
        let half_width = frame * width as f32 / height as f32;
        let light = (-view * 0.8 + up * 0.5 - right * 0.35).normalize();
        GpuView {
            center: center.to_array(),
            radius: depth,
            right: right.to_array(),
            half_width,
            up: up.to_array(),
            half_height: frame,
            view: view.to_array(),
            pixels_per_m: height as f32 / (2.0 * frame),
            light: light.to_array(),
            cut: 0,
            background,
            width: width as f32,
            grey: super::colormap::NO_DATA,
            height: height as f32,
        }
    }
}

/// A colour channel in [0, 1] as a byte, rounded as a unorm render target rounds.
pub fn to_byte(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// A solid triangle: its corners in world coordinates and its colour, already shaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// The three corners.
    pub corners: [Vec3; 3],
    /// Its colour, channels in [0, 1].
    pub color: [f32; 3],
}

impl Triangle {
    /// The four `vec4`s of the shader's `triangles` array: the corners, then the colour.
    pub fn to_gpu(&self) -> [[f32; 4]; 4] {
        let [a, b, c] = self.corners;
        let [r, g, bl] = self.color;
        [
            a.extend(0.0).to_array(),
            b.extend(0.0).to_array(),
            c.extend(0.0).to_array(),
            [r, g, bl, 1.0],
        ]
    }
}

/// What one view draws, in this order: the map's sphere coloured by `field` (none on a plan's
/// pictures), the points as discs (each of radius `radii[k]` metres and base colour
/// `colors[k]`), and solid triangles; each later layer depth-tested against the earlier.
#[derive(Clone, Copy, Debug)]
pub struct Layers<'a> {
    /// The map's field on the sphere, or `None` for no sphere.
    pub field: Option<&'a super::field::Field>,
    /// The colormap of the field.
    pub lut: &'a [[f32; 3]],
    /// Point positions.
    pub points: &'a [Vec3],
    /// Point normals (for the shading).
    pub normals: &'a [Vec3],
    /// Point disc radii, metres.
    pub radii: &'a [f32],
    /// Point base colours.
    pub colors: &'a [[f32; 3]],
    /// Solid triangles.
    pub triangles: &'a [Triangle],
}
