//! The project's own procedurally generated objects (`graspmap gen`), with exact normals.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use crate::rng::SplitMix64;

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
}

/// About `n` points on `shape` with unit outward normals, centred on the origin; `noise`
/// displaces every point by a Gaussian of that standard deviation (metres) along each axis.
pub fn generate(shape: Shape, n: usize, noise: f32, seed: u64) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut points, normals) = match shape {
        Shape::Apple => fibonacci_surface(n, apple_point),
        Shape::Sphere(r) => fibonacci_surface(n, |theta, phi| spherical(theta, phi) * r as f64),
        Shape::Cube => rounded_box(DVec3::splat(0.0575), 0.002, n),
        Shape::Box(size) => rounded_box(size.as_dvec3(), 0.0, n),
    };
    if noise > 0.0 {
        let mut rng = SplitMix64::new(seed);
        for p in &mut points {
            let d = DVec3::new(rng.next_gaussian(), rng.next_gaussian(), rng.next_gaussian()) * noise as f64;
            *p += d.as_vec3();
        }
    }
    (points, normals)
}

/// Writes `n` points of `shape` (no noise) with their normals to `path` as binary PLY.
pub fn write_generated(path: &std::path::Path, shape: Shape, n: usize) -> crate::error::Result<()> {
    let (points, normals) = generate(shape, n, 0.0, 0);
    let bytes = super::encode(&points, Some(&normals), super::CloudFormat::Ply(super::Encoding::BinaryLe));
    crate::map::write_atomic(path, &bytes)
}

fn spherical(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
}

/// The apple's surface at polar angle `theta` (from +z) and azimuth `phi`: a slightly
/// oblate radius with a 12 mm stem dimple at the top and a shallower calyx at the bottom.
fn apple_point(theta: f64, phi: f64) -> DVec3 {
    let r = 0.036 * (1.0 + 0.04 * theta.sin().powi(2)) - 0.012 * (-(theta / 0.35).powi(2)).exp()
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
