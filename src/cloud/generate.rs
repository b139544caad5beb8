//! The project's own procedurally generated objects (`graspmap gen`), with exact normals.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::base::rng::SplitMix64;

/// A generated object's shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// An apple-like surface of revolution about +z, about 75 mm across, with a stem dimple on top.
    Apple,
    /// A 57.5 mm cube, axis-aligned and centred on the origin, with 2 mm rounded edges.
    Cube,
    /// A sphere of the given radius (metres).
    Sphere(f32),
    /// An axis-aligned box with the given full sizes (metres), sharp edges.
    Box(Vec3),
    /// An 80 × 80 × 40 mm box with a 60 × 60 × 30 mm cavity open towards +z: a concave
    /// object whose inner walls a camera sees only from above.
    Tray,
}

/// About `n` points on `shape` with unit outward normals, centred on the origin; `noise`
/// displaces every point by a Gaussian of that standard deviation (metres) along each axis.
pub fn generate(shape: Shape, n: usize, noise: f32, seed: u64) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut points, normals) = match shape {
        Shape::Apple => fibonacci_surface(n, apple_point),
        Shape::Sphere(r) => fibonacci_surface(n, |theta, phi| spherical(theta, phi) * r as f64),
        Shape::Cube => rounded_box(DVec3::splat(0.0575), 0.002, n),
        Shape::Box(size) => rounded_box(size.as_dvec3(), 0.0, n),
        Shape::Tray => {
            let (vertices, faces) = mesh(Shape::Tray);
            super::sample_surface(&vertices, &faces, n, seed)
        }
    };
    if noise > 0.0 {
        let mut rng = SplitMix64::new(seed);
        for p in &mut points {
            let d = DVec3::new(
                rng.next_gaussian(),
                rng.next_gaussian(),
                rng.next_gaussian(),
            ) * noise as f64;
            *p += d.as_vec3();
        }
    }
    (points, normals)
}

/// Writes `n` points of `shape` (no noise) with their normals to `path` as binary PLY.
pub fn write_generated(path: &std::path::Path, shape: Shape, n: usize) -> crate::error::Result<()> {
    let (points, normals) = generate(shape, n, 0.0, 0);
    let bytes = super::encode(
        &points,
        Some(&normals),
        super::CloudFormat::Ply(super::Encoding::BinaryLe),
    );
    crate::base::files::write_atomic(path, &bytes)
}

fn spherical(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// The apple's surface at polar angle `theta` (from +z) and azimuth `phi`: a slightly
/// oblate radius with a 12 mm stem dimple at the top and a shallower calyx at the bottom.
fn apple_point(theta: f64, phi: f64) -> DVec3 {
    let r = 0.036 * (1.0 + 0.04 * theta.sin().powi(2))
        - 0.012 * (-(theta / 0.35).powi(2)).exp()
        - 0.005 * (-((PI - theta) / 0.35).powi(2)).exp();
    spherical(theta, phi) * r
}

/// Points of a parametric surface at Fibonacci-sphere parameters; normals from the
/// cross product of the partial derivatives, turned outward (the surfaces are star-shaped).
fn fibonacci_surface(n: usize, surface: impl Fn(f64, f64) -> DVec3) -> (Vec<Vec3>, Vec<Vec3>) {
    let golden = PI * (3.0 - 5f64.sqrt());
    let h = 1e-6;
    (0..n)
        .map(|k| {
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            let theta = z.clamp(-1.0, 1.0).acos();
            let phi = k as f64 * golden;
            let p = surface(theta, phi);
            let dt = surface(theta + h, phi) - surface(theta - h, phi);
            let dp = surface(theta, phi + h) - surface(theta, phi - h);
            let mut normal = dt.cross(dp).normalize_or(p.normalize_or(DVec3::Z));
            if normal.dot(p) < 0.0 {
                normal = -normal;
            }
            (p.as_vec3(), normal.as_vec3())
        })
        .unzip()
}

/// A box of full sizes `size` whose edges are rounded with radius `round`, sampled on a
/// regular grid on each face (symmetric under the box's own symmetries).
fn rounded_box(size: DVec3, round: f64, n: usize) -> (Vec<Vec3>, Vec<Vec3>) {
    let half = size / 2.0;
    let inner = half - DVec3::splat(round);
    let area = 2.0 * (size.x * size.y + size.y * size.z + size.x * size.z);
    let spacing = (area / n.max(1) as f64).sqrt();
    let mut points = Vec::new();
    let mut normals = Vec::new();
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let nu = ((size[u] / spacing).round() as usize).max(1);
        let nv = ((size[v] / spacing).round() as usize).max(1);
        for sign in [-1.0, 1.0] {
            for i in 0..nu {
                for j in 0..nv {
                    let mut p = DVec3::ZERO;
                    p[axis] = sign * half[axis];
                    p[u] = -half[u] + (i as f64 + 0.5) * size[u] / nu as f64;
                    p[v] = -half[v] + (j as f64 + 0.5) * size[v] / nv as f64;
                    let core = p.clamp(-inner, inner);
                    let (point, normal) = if round > 0.0 {
                        let d = (p - core).normalize();
                        (core + d * round, d)
                    } else {
                        let mut nrm = DVec3::ZERO;
                        nrm[axis] = sign;
                        (p, nrm)
                    };
                    points.push(point.as_vec3());
                    normals.push(normal.as_vec3());
                }
            }
        }
    }
    (points, normals)
}

/// A triangle mesh of `shape` (outward winding), for `graspmap scan` and completeness tests:
/// the apple and sphere as latitude–longitude grids (96 rings × 192), the cube as a sharp
/// 57.5 mm box (its generated points have 2 mm rounded edges), boxes and the tray exactly.
pub fn mesh(shape: Shape) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    match shape {
        Shape::Apple => revolution_mesh(apple_point),
        Shape::Sphere(r) => revolution_mesh(|theta, phi| spherical(theta, phi) * r as f64),
        Shape::Cube => box_mesh(DVec3::splat(0.0575)),
        Shape::Box(size) => box_mesh(size.as_dvec3()),
        Shape::Tray => tray_mesh(),
    }
}

fn revolution_mesh(surface: impl Fn(f64, f64) -> DVec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (rings, around) = (96usize, 192usize);
    let mut vertices = vec![surface(0.0, 0.0).as_vec3()];
    for i in 1..rings {
        let theta = PI * i as f64 / rings as f64;
        for j in 0..around {
            vertices.push(surface(theta, 2.0 * PI * j as f64 / around as f64).as_vec3());
        }
    }
    vertices.push(surface(PI, 0.0).as_vec3());
    let south = (vertices.len() - 1) as u32;
    let at = |i: usize, j: usize| (1 + (i - 1) * around + j % around) as u32;
    let mut faces = Vec::new();
    for j in 0..around {
        faces.push([0, at(1, j), at(1, j + 1)]);
        faces.push([south, at(rings - 1, j + 1), at(rings - 1, j)]);
        for i in 1..rings - 1 {
            faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    orient_outward(&vertices, &mut faces, |centre, _| centre);
    (vertices, faces)
}

/// Turns each triangle so that its winding normal points along `outward(centre, normal)`.
fn orient_outward(vertices: &[Vec3], faces: &mut [[u32; 3]], outward: impl Fn(Vec3, Vec3) -> Vec3) {
    for f in faces.iter_mut() {
        let [a, b, c] = f.map(|i| vertices[i as usize]);
        let n = (b - a).cross(c - a);
        if n.dot(outward((a + b + c) / 3.0, n)) < 0.0 {
            f.swap(1, 2);
        }
    }
}

/// Two triangles for the rectangle `corner`, `corner + u`, `corner + u + v`, `corner + v`,
/// wound so that their normal is `normal`.
fn quad(
    vertices: &mut Vec<Vec3>,
    faces: &mut Vec<[u32; 3]>,
    corner: DVec3,
    u: DVec3,
    v: DVec3,
    normal: DVec3,
) {
    let base = vertices.len() as u32;
    for p in [corner, corner + u, corner + u + v, corner + v] {
        vertices.push(p.as_vec3());
    }
    let (mut t1, mut t2) = ([base, base + 1, base + 2], [base, base + 2, base + 3]);
    if u.cross(v).dot(normal) < 0.0 {
        t1.swap(1, 2);
        t2.swap(1, 2);
    }
    faces.push(t1);
    faces.push(t2);
}

fn box_mesh(size: DVec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let half = size / 2.0;
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for sign in [-1.0, 1.0] {
            let mut corner = -half;
            corner[axis] = sign * half[axis];
            let mut du = DVec3::ZERO;
            du[u] = size[u];
            let mut dv = DVec3::ZERO;
            dv[v] = size[v];
            let mut normal = DVec3::ZERO;
            normal[axis] = sign;
            quad(&mut vertices, &mut faces, corner, du, dv, normal);
        }
    }
    (vertices, faces)
}

fn tray_mesh() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let (a, b, h, floor) = (0.04, 0.03, 0.02, -0.01);
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    let (x, y, z) = (DVec3::X, DVec3::Y, DVec3::Z);
    let mut q = |corner: DVec3, u: DVec3, v: DVec3, normal: DVec3| {
        quad(&mut vertices, &mut faces, corner, u, v, normal);
    };
    // Outside: bottom and four walls.
    q(DVec3::new(-a, -a, -h), x * 2.0 * a, y * 2.0 * a, -z);
    q(DVec3::new(a, -a, -h), y * 2.0 * a, z * 2.0 * h, x);
    q(DVec3::new(-a, -a, -h), y * 2.0 * a, z * 2.0 * h, -x);
    q(DVec3::new(-a, a, -h), x * 2.0 * a, z * 2.0 * h, y);
    q(DVec3::new(-a, -a, -h), x * 2.0 * a, z * 2.0 * h, -y);
    // The rim around the opening, as four rectangles.
    q(DVec3::new(-a, b, h), x * 2.0 * a, y * (a - b), z);
    q(DVec3::new(-a, -a, h), x * 2.0 * a, y * (a - b), z);
    q(DVec3::new(b, -b, h), x * (a - b), y * 2.0 * b, z);
    q(DVec3::new(-a, -b, h), x * (a - b), y * 2.0 * b, z);
    // Inside: four walls facing the cavity, and its floor.
    let depth = h - floor;
    q(DVec3::new(b, -b, floor), y * 2.0 * b, z * depth, -x);
    q(DVec3::new(-b, -b, floor), y * 2.0 * b, z * depth, x);
    q(DVec3::new(-b, b, floor), x * 2.0 * b, z * depth, -y);
    q(DVec3::new(-b, -b, floor), x * 2.0 * b, z * depth, y);
    q(DVec3::new(-b, -b, floor), x * 2.0 * b, y * 2.0 * b, z);
    (vertices, faces)
}
