//! A simulated depth camera (`graspmap scan`): a pinhole camera renders a mesh (a z-buffer
//! of its triangles) or a cloud (each point splatted as a small disc) and returns one point
//! per pixel that sees the object, with the surface normal turned towards the camera, and
//! optional depth noise along the ray.

use glam::Vec3;

use crate::base::rng::SplitMix64;
use crate::error::{Error, Result};

/// Depth noise along each ray.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum DepthNoise {
    /// Exact depths.
    #[default]
    None,
    /// A Gaussian of this standard deviation (metres).
    Sigma(f32),
    /// The Kinect's axial model of Nguyen et al. (2012): `σ(z) = 0.0012 + 0.0019 (z − 0.4)²` m.
    Kinect,
    /// DexNet's, as GIGA applies it (SPEC §18): the whole depth image times one
    /// Gamma(1000, 1/1000) factor, then with probability ½ a Gaussian field of σ 5 mm drawn on
    /// a quarter-resolution grid and resized bilinearly.
    Dex,
}

/// [`DepthNoise::Dex`]'s gamma shape (its scale is the inverse: mean 1).
pub const DEX_GAMMA_SHAPE: f64 = 1000.0;
/// [`DepthNoise::Dex`]'s field: its standard deviation (metres), the grid's coarseness
/// (pixels per grid cell each way), and the chance it is added.
pub const DEX_FIELD: (f64, u32, f64) = (0.005, 4, 0.5);

impl DepthNoise {
    /// Parses `SIGMA` (metres), `kinect` or `dex`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        if s.eq_ignore_ascii_case("kinect") {
            return Ok(DepthNoise::Kinect);
        }
        if s.eq_ignore_ascii_case("dex") {
            return Ok(DepthNoise::Dex);
        }
        match s.trim().parse::<f32>() {
            Ok(v) if v.is_finite() && v == 0.0 => Ok(DepthNoise::None),
            Ok(v) if v.is_finite() && v > 0.0 => Ok(DepthNoise::Sigma(v)),
            _ => Err(format!(
                "'{s}' is neither a standard deviation ≥ 0 in metres nor 'kinect' nor 'dex'"
            )),
        }
    }

    /// The standard deviation along the ray at axial depth `z` (0 for `dex`, which is no
    /// pixel's own noise).
    pub fn sigma(self, z: f32) -> f32 {
        match self {
            DepthNoise::None | DepthNoise::Dex => 0.0,
            DepthNoise::Sigma(s) => s,
            DepthNoise::Kinect => 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4),
        }
    }
}

/// A Gamma(`shape`, 1/`shape`) number (mean 1): Marsaglia and Tsang's method (2000).
fn gamma_unit(rng: &mut SplitMix64, shape: f64) -> f64 {
    let d = shape - 1.0 / 3.0;
    let c = 1.0 / (9.0 * d).sqrt();
    loop {
        let x = rng.next_gaussian();
        let v = (1.0 + c * x).powi(3);
        if v <= 0.0 {
            continue;
        }
        let u = 1.0 - rng.next_f64();
        if u.ln() < 0.5 * x * x + d - d * v + d * v.ln() {
            return d * v / shape;
        }
    }
}

/// DexNet's depth noise for a `width × height` image: the factor every depth is multiplied
/// by, and the field added after (metres per pixel, row by row; empty when the coin said
/// none). The field is Gaussian on a grid `DEX_FIELD.1` times coarser, resized to the image
/// bilinearly with zeros outside it (as skimage's `resize(order=1, mode="constant")`).
pub fn dex_noise(width: u32, height: u32, seed: u64) -> (f32, Vec<f32>) {
    let mut rng = SplitMix64::new(seed);
    let factor = gamma_unit(&mut rng, DEX_GAMMA_SHAPE) as f32;
    let (sigma, coarse, rate) = DEX_FIELD;
    if rng.next_f64() >= rate {
        return (factor, Vec::new());
    }
    let (gw, gh) = ((width / coarse).max(1), (height / coarse).max(1));
    let grid: Vec<f64> = (0..gw * gh).map(|_| rng.next_gaussian() * sigma).collect();
    let at = |x: i64, y: i64| -> f64 {
        if x < 0 || y < 0 || x >= gw as i64 || y >= gh as i64 {
            0.0
        } else {
            grid[(y as u32 * gw + x as u32) as usize]
        }
    };
    let mut field = Vec::with_capacity((width * height) as usize);
    for j in 0..height {
        let fy = (j as f64 + 0.5) * gh as f64 / height as f64 - 0.5;
        let (y0, ty) = (fy.floor(), fy - fy.floor());
        for i in 0..width {
            let fx = (i as f64 + 0.5) * gw as f64 / width as f64 - 0.5;
            let (x0, tx) = (fx.floor(), fx - fx.floor());
            let (x, y) = (x0 as i64, y0 as i64);
            let top = at(x, y) * (1.0 - tx) + at(x + 1, y) * tx;
            let bottom = at(x, y + 1) * (1.0 - tx) + at(x + 1, y + 1) * tx;
            field.push((top * (1.0 - ty) + bottom * ty) as f32);
        }
    }
    (factor, field)
}

/// The camera of a scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanCamera {
    /// The camera centre.
    pub position: Vec3,
    /// The point the optical axis passes through.
    pub look_at: Vec3,
    /// Image width and height in pixels.
    pub size: (u32, u32),
    /// Horizontal field of view in degrees.
    pub fov_deg: f32,
    /// Depth noise.
    pub noise: DepthNoise,
    /// Seed of the noise.
    pub seed: u64,
    /// The axial depths a pixel sees, near and far clipping planes (metres); `None`: all.
    pub range: Option<(f32, f32)>,
}

impl ScanCamera {
    /// A RealSense-D435-like camera (640 × 480 pixels, 58° horizontal field of view, no
    /// noise) at `position` looking at `look_at`.
    pub fn new(position: Vec3, look_at: Vec3) -> Self {
        ScanCamera {
            position,
            look_at,
            size: (640, 480),
            fov_deg: 58.0,
            noise: DepthNoise::None,
            seed: 0,
            range: None,
        }
    }
}

/// The image axes of a camera at `position` looking at `target`: `w` towards the target,
/// `e1 = normalize(w × z)` (or `w × x` when the axis is within 2.6° of ±z), `e2 = w × e1`.
pub fn camera_axes(position: Vec3, target: Vec3) -> Option<(Vec3, Vec3, Vec3)> {
    let w = (target - position).try_normalize()?;
    let up = if w.dot(Vec3::Z).abs() > 0.999 {
        Vec3::X
    } else {
        Vec3::Z
    };
    let e1 = w.cross(up).normalize();
    Some((w, e1, w.cross(e1)))
}

/// The pinhole model: axes, focal length in pixels, and the ray of each pixel.
struct Pinhole {
    camera: ScanCamera,
    w: Vec3,
    e1: Vec3,
    e2: Vec3,
    focal: f32,
}

impl Pinhole {
    fn new(camera: &ScanCamera) -> Result<Self> {
        let (w, h) = camera.size;
        if w == 0 || h == 0 || w > 16384 || h > 16384 {
            return Err(Error::invalid(
                "size",
                format!("needs 1 to 16384 pixels each way, got {w},{h}"),
            ));
        }
        if !(camera.fov_deg > 0.0 && camera.fov_deg < 179.0) {
            return Err(Error::invalid(
                "fov",
                format!("needs an angle in (0, 179) degrees, got {}", camera.fov_deg),
            ));
        }
        if !camera.position.is_finite() || !camera.look_at.is_finite() {
            return Err(Error::invalid("camera", "must be finite"));
        }
        let (ax, e1, e2) = camera_axes(camera.position, camera.look_at)
            .ok_or_else(|| Error::invalid("look_at", "the camera sits on the point it looks at"))?;
        let focal = 0.5 * w as f32 / (0.5 * camera.fov_deg.to_radians()).tan();
        Ok(Pinhole {
            camera: *camera,
            w: ax,
            e1,
            e2,
            focal,
        })
    }

    /// Unit ray of pixel `(i, j)`.
    fn ray(&self, i: u32, j: u32) -> Vec3 {
        let (w, h) = self.camera.size;
        let x = (i as f32 + 0.5 - 0.5 * w as f32) / self.focal;
        let y = (j as f32 + 0.5 - 0.5 * h as f32) / self.focal;
        (self.w + x * self.e1 + y * self.e2).normalize()
    }

    /// Continuous pixel coordinates of `p`, or `None` behind the camera.
    fn pixel(&self, p: Vec3) -> Option<(f32, f32)> {
        let d = p - self.camera.position;
        let z = d.dot(self.w);
        let (w, h) = self.camera.size;
        (z > 1e-6).then(|| {
            (
                d.dot(self.e1) / z * self.focal + 0.5 * w as f32,
                d.dot(self.e2) / z * self.focal + 0.5 * h as f32,
            )
        })
    }

    /// Pixels whose centres may fall in the box `[lo, hi]` of continuous coordinates.
    fn span(&self, lo: (f32, f32), hi: (f32, f32)) -> Option<(u32, u32, u32, u32)> {
        let (w, h) = self.camera.size;
        let i0 = (lo.0 - 0.5).ceil().max(0.0);
        let j0 = (lo.1 - 0.5).ceil().max(0.0);
        let i1 = (hi.0 - 0.5).floor().min(w as f32 - 1.0);
        let j1 = (hi.1 - 0.5).floor().min(h as f32 - 1.0);
        (i0 <= i1 && j0 <= j1).then_some((i0 as u32, i1 as u32, j0 as u32, j1 as u32))
    }

    /// One point per hit pixel, with the hit's normal turned towards the camera and noise added.
    fn finish(&self, depth: &[f32], normal: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
        let (points, normals, _) = self.finish_pixels(depth, normal);
        (points, normals)
    }

    /// [`Pinhole::finish`], and each point's pixel index.
    fn finish_pixels(&self, depth: &[f32], normal: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>, Vec<usize>) {
        let mut rng = SplitMix64::new(self.camera.seed);
        let (mut points, mut normals, mut pixels) = (Vec::new(), Vec::new(), Vec::new());
        let (width, height) = self.camera.size;
        let (factor, field) = match self.camera.noise {
            DepthNoise::Dex => dex_noise(width, height, self.camera.seed),
            _ => (1.0, Vec::new()),
        };
        for (k, (&t, &n)) in depth.iter().zip(normal).enumerate() {
            if !t.is_finite() {
                continue;
            }
            let ray = self.ray(k as u32 % width, k as u32 / width);
            let axial = ray.dot(self.w);
            if let Some((near, far)) = self.camera.range {
                if !(near..=far).contains(&(t * axial)) {
                    continue;
                }
            }
            let sigma = self.camera.noise.sigma(t * axial);
            let t = if sigma > 0.0 {
                t + sigma * rng.next_gaussian() as f32
            } else {
                t
            };
            // Dex: the axial depth scaled, then the field added to it.
            let t = t * factor + field.get(k).map_or(0.0, |d| d / axial);
            points.push(self.camera.position + t * ray);
            normals.push(if n.dot(ray) > 0.0 { -n } else { n });
            pixels.push(k);
        }
        (points, normals, pixels)
    }
}

/// The nearest hit of every pixel so far: its distance and the surface normal there.
struct ZBuffer {
    width: u32,
    depth: Vec<f32>,
    normal: Vec<Vec3>,
    label: Vec<u32>,
}

impl ZBuffer {
    fn new((w, h): (u32, u32)) -> Self {
        ZBuffer {
            width: w,
            depth: vec![f32::INFINITY; (w * h) as usize],
            normal: vec![Vec3::ZERO; (w * h) as usize],
            label: vec![0; (w * h) as usize],
        }
    }

    /// Keeps the hit at distance `t` with normal `n` (of a surface labelled `label`) in pixel
    /// `(i, j)` if it is the nearest.
    fn keep(&mut self, i: u32, j: u32, t: f32, n: Vec3, label: u32) {
        let k = (j * self.width + i) as usize;
        if t < self.depth[k] {
            self.depth[k] = t;
            self.normal[k] = n;
            self.label[k] = label;
        }
    }
}

/// Scans a triangle mesh: every pixel's ray meets the nearest triangle (a z-buffer), and the
/// pixel's point is that exact intersection with the face's normal. Triangles reaching
/// behind the camera are left out.
pub fn scan_mesh(
    vertices: &[Vec3],
    faces: &[[u32; 3]],
    camera: &ScanCamera,
) -> Result<(Vec<Vec3>, Vec<Vec3>)> {
    let (points, normals, _) = scan_mesh_labelled(vertices, faces, &[], camera)?;
    Ok((points, normals))
}

/// [`scan_mesh`] of a scene whose faces carry labels (`face_labels[f]`, or 0 past its end):
/// each point gets the label of the face its pixel sees, so objects hide each other and the
/// table as a camera's view does (SPEC §15).
pub fn scan_mesh_labelled(
    vertices: &[Vec3],
    faces: &[[u32; 3]],
    face_labels: &[u32],
    camera: &ScanCamera,
) -> Result<(Vec<Vec3>, Vec<Vec3>, Vec<u32>)> {
    let pin = Pinhole::new(camera)?;
    let mut z = ZBuffer::new(camera.size);
    for (fi, f) in faces.iter().enumerate() {
        let label = face_labels.get(fi).copied().unwrap_or(0);
        let [a, b, c] = f.map(|i| vertices[i as usize]);
        let (Some(pa), Some(pb), Some(pc)) = (pin.pixel(a), pin.pixel(b), pin.pixel(c)) else {
            continue;
        };
        let lo = (pa.0.min(pb.0).min(pc.0), pa.1.min(pb.1).min(pc.1));
        let hi = (pa.0.max(pb.0).max(pc.0), pa.1.max(pb.1).max(pc.1));
        let Some((i0, i1, j0, j1)) = pin.span(lo, hi) else {
            continue;
        };
        let face_normal = (b - a).cross(c - a).normalize_or_zero();
        for j in j0..=j1 {
            for i in i0..=i1 {
                let ray = pin.ray(i, j);
                if let Some(t) = ray_triangle(camera.position, ray, a, b, c) {
                    z.keep(i, j, t, face_normal, label);
                }
            }
        }
    }
    let (points, normals, pixels) = pin.finish_pixels(&z.depth, &z.normal);
    let labels = pixels.iter().map(|&k| z.label[k]).collect();
    Ok((points, normals, labels))
}

/// Scans a point cloud: each point is a disc in its tangent plane, `spacing` in radius; a
/// pixel's point is where its ray meets the nearest disc.
pub fn scan_points(
    points: &[Vec3],
    normals: &[Vec3],
    spacing: f32,
    camera: &ScanCamera,
) -> Result<(Vec<Vec3>, Vec<Vec3>)> {
    let pin = Pinhole::new(camera)?;
    let mut z = ZBuffer::new(camera.size);
    for (&p, &n) in points.iter().zip(normals) {
        let Some((u, v)) = pin.pixel(p) else { continue };
        let reach = spacing * pin.focal / (p - camera.position).dot(pin.w) + 1.0;
        let Some((i0, i1, j0, j1)) = pin.span((u - reach, v - reach), (u + reach, v + reach))
        else {
            continue;
        };
        for j in j0..=j1 {
            for i in i0..=i1 {
                let ray = pin.ray(i, j);
                let along = ray.dot(n);
                let t = if along.abs() > 0.1 {
                    (p - camera.position).dot(n) / along
                } else {
                    (p - camera.position).dot(ray)
                };
                if t > 0.0 && (camera.position + t * ray).distance(p) <= spacing {
                    z.keep(i, j, t, n, 0);
                }
            }
        }
    }
    Ok(pin.finish(&z.depth, &z.normal))
}

/// Möller–Trumbore: the distance along the unit ray `d` from `o` to triangle `abc`.
fn ray_triangle(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-20 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(-1e-6..=1.0 + 1e-6).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < -1e-6 || u + v > 1.0 + 1e-6 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some(t)
}

/// A scene's table is scanned as square cells at most this wide (metres).
const TABLE_CELL: f32 = 0.05;

/// A scene to scan (SPEC §15): meshes placed on a table, from a TOML file.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// The table: a rectangle facing up.
    pub table: Option<SceneTable>,
    /// The objects, labelled 1, 2, … in this order.
    #[serde(default)]
    pub object: Vec<SceneObject>,
}

/// A table top: the rectangle `center ± size/2` in x, y at `z = height`, facing +z.
#[derive(Clone, Copy, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneTable {
    /// z of the top, metres.
    pub height: f32,
    /// Extent in x and y, metres.
    pub size: [f32; 2],
    /// Centre in x and y [0, 0].
    #[serde(default)]
    pub center: [f32; 2],
}

/// A mesh placed in the scene: its vertices `v` go to `position + R v`.
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    /// The mesh file (PLY, OBJ, STL), relative to the scene file.
    pub mesh: std::path::PathBuf,
    /// Where its origin goes, metres.
    pub position: [f32; 3],
    /// Its orientation `qx, qy, qz, qw` (or give `rpy`).
    pub quaternion: Option<[f32; 4]>,
    /// Its orientation in degrees about x, then y, then z.
    pub rpy: Option<[f32; 3]>,
    /// The mesh's length unit: `m` (the default) or `mm`.
    pub units: Option<String>,
    /// A factor the mesh is scaled by about its origin, before it is placed (default 1).
    pub scale: Option<f32>,
}

/// A scene's triangles: vertices, faces and each face's label (0 the table, k object k).
pub type LabelledMesh = (Vec<Vec3>, Vec<[u32; 3]>, Vec<u32>);

/// The triangles of a scene file and each face's label (0 the table, k object k), the
/// meshes read relative to the file's folder.
pub fn load_scene(path: &std::path::Path) -> Result<LabelledMesh> {
    use glam::Quat;
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let scene: SceneFile = toml::from_str(&text).map_err(|e| {
        let at = e
            .span()
            .map(|s| format!("line {}", text[..s.start].matches('\n').count() + 1))
            .unwrap_or_else(|| "toml".into());
        Error::parse(path, at, e.message().to_string())
    })?;
    if scene.table.is_none() && scene.object.is_empty() {
        return Err(Error::parse(
            path,
            "toml",
            "the scene has neither a [table] nor an [[object]]",
        ));
    }
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    let (mut vertices, mut faces, mut labels) = (Vec::new(), Vec::new(), Vec::new());
    if let Some(t) = scene.table {
        if !(t.size[0] > 0.0 && t.size[1] > 0.0 && t.height.is_finite()) {
            return Err(Error::parse(
                path,
                "key table",
                "size must be > 0 and height finite",
            ));
        }
        // A grid of cells at most TABLE_CELL wide: a triangle reaching behind the camera is
        // left out of a scan, and with two triangles a camera above a corner saw no table.
        let (hx, hy) = (t.size[0] / 2.0, t.size[1] / 2.0);
        let [cx, cy] = t.center;
        let cells = |len: f32| ((len / TABLE_CELL).ceil() as u32).clamp(1, 256);
        let (nx, ny) = (cells(t.size[0]), cells(t.size[1]));
        for j in 0..=ny {
            for i in 0..=nx {
                vertices.push(Vec3::new(
                    cx - hx + t.size[0] * i as f32 / nx as f32,
                    cy - hy + t.size[1] * j as f32 / ny as f32,
                    t.height,
                ));
            }
        }
        for j in 0..ny {
            for i in 0..nx {
                let v = j * (nx + 1) + i;
                faces.extend([[v, v + 1, v + nx + 2], [v, v + nx + 2, v + nx + 1]]);
                labels.extend([0, 0]);
            }
        }
    }
    for (k, o) in scene.object.iter().enumerate() {
        let key = |what: &str| format!("key object[{k}].{what}");
        let rotation = match (o.quaternion, o.rpy) {
            (Some(_), Some(_)) => {
                return Err(Error::parse(
                    path,
                    key("rpy"),
                    "give quaternion or rpy, not both",
                ))
            }
            (Some([x, y, z, w]), None) => {
                let q = Quat::from_xyzw(x, y, z, w);
                if !(q.length() > 1e-6 && q.is_finite()) {
                    return Err(Error::parse(
                        path,
                        key("quaternion"),
                        "must be finite and not zero",
                    ));
                }
                q.normalize()
            }
            (None, Some([r, p, y])) => {
                Quat::from_rotation_z(y.to_radians())
                    * Quat::from_rotation_y(p.to_radians())
                    * Quat::from_rotation_x(r.to_radians())
            }
            (None, None) => Quat::IDENTITY,
        };
        let units = match o.units.as_deref() {
            None | Some("m") => super::Units::M,
            Some("mm") => super::Units::Mm,
            Some(other) => {
                return Err(Error::parse(
                    path,
                    key("units"),
                    format!("'{other}': m or mm"),
                ))
            }
        };
        let scale = o.scale.unwrap_or(1.0);
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::parse(path, key("scale"), "must be a number > 0"));
        }
        let file = dir.join(&o.mesh);
        let ((v, f), _) = super::load_mesh(&file, units)?;
        let base = vertices.len() as u32;
        let at = Vec3::from(o.position);
        vertices.extend(v.iter().map(|p| at + rotation * (*p * scale)));
        faces.extend(f.iter().map(|t| t.map(|i| i + base)));
        labels.extend(std::iter::repeat_n(k as u32 + 1, f.len()));
    }
    Ok((vertices, faces, labels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dex_noise_scales_by_a_unit_gamma_and_adds_a_smooth_field_half_of_the_time() {
        // Gamma(1000, 1/1000): mean 1, standard deviation 1/√1000 ≈ 0.0316.
        let n = 4000;
        let (mut sum, mut sum2, mut fields) = (0.0f64, 0.0f64, 0);
        for seed in 0..n {
            let (k, field) = dex_noise(64, 48, seed);
            sum += k as f64;
            sum2 += (k as f64) * (k as f64);
            fields += !field.is_empty() as usize;
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        assert!((mean - 1.0).abs() < 0.002, "mean {mean}");
        assert!((sd - 1000f64.sqrt().recip()).abs() < 0.002, "sd {sd}");
        let share = fields as f64 / n as f64;
        assert!(
            (share - 0.5).abs() < 0.03,
            "a field in {share} of the images"
        );
        // The field: σ 5 mm on the coarse grid's nodes (pixels 4k + 1.5 sit between four),
        // smooth between them (neighbouring pixels differ by far less than σ).
        let (_, field) = (0..)
            .map(|s| dex_noise(640, 480, s))
            .find(|(_, f)| !f.is_empty())
            .unwrap();
        assert_eq!(field.len(), 640 * 480);
        let inner: Vec<f32> = (40..440)
            .flat_map(|j| (40..600).map(move |i| (i, j)))
            .map(|(i, j)| field[j * 640 + i])
            .collect();
        let rms = (inner.iter().map(|v| v * v).sum::<f32>() / inner.len() as f32).sqrt();
        assert!(rms > 0.002 && rms < 0.005, "rms {rms}");
        let f = &field;
        let step = (40..440)
            .flat_map(|j| (40..599).map(move |i| (f[j * 640 + i + 1] - f[j * 640 + i]).abs()))
            .fold(0.0f32, f32::max);
        assert!(step < 0.01, "largest step between neighbours {step}");
        // The same seed, the same noise.
        assert_eq!(dex_noise(640, 480, 7), dex_noise(640, 480, 7));
    }

    #[test]
    fn a_dex_view_of_a_plane_is_the_noiseless_one_scaled_and_shifted_smoothly() {
        // A table 1 m below a camera looking straight down: every depth times the factor,
        // plus the field.
        let (vertices, faces) = (
            vec![
                Vec3::new(-2.0, -2.0, 0.0),
                Vec3::new(2.0, -2.0, 0.0),
                Vec3::new(2.0, 2.0, 0.0),
                Vec3::new(-2.0, 2.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let mut camera = ScanCamera::new(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO);
        camera.size = (64, 48);
        let (exact, _) = scan_mesh(&vertices, &faces, &camera).unwrap();
        camera.noise = DepthNoise::Dex;
        for seed in 0..6 {
            camera.seed = seed;
            let (noisy, _) = scan_mesh(&vertices, &faces, &camera).unwrap();
            let (k, field) = dex_noise(64, 48, seed);
            assert_eq!(noisy.len(), exact.len());
            for (p, (q, d)) in noisy.iter().zip(
                exact
                    .iter()
                    .zip(field.iter().copied().chain(std::iter::repeat(0.0))),
            ) {
                // Axial depth (camera at z = 1 looking down): 1 − z.
                let want = (1.0 - q.z) * k + d;
                assert!(
                    (1.0 - p.z - want).abs() < 1e-5,
                    "seed {seed}: {p} vs {want}"
                );
            }
        }
        // The clipping planes keep the depths between them.
        camera.noise = DepthNoise::None;
        camera.range = Some((0.1, 0.5));
        assert!(scan_mesh(&vertices, &faces, &camera).unwrap().0.is_empty());
        camera.range = Some((0.1, 2.0));
        assert_eq!(
            scan_mesh(&vertices, &faces, &camera).unwrap().0.len(),
            exact.len()
        );
    }
}
