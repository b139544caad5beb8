//! Area-weighted, deterministic surface sampling of a mesh (`--sample N --seed S`).

use glam::{DVec3, Vec3};

use crate::base::rng::SplitMix64;

/// `n` points on the mesh surface, area-weighted, each with its face's normal (by winding).
/// The same mesh, `n` and `seed` always give the same points.
pub fn sample_surface(
    positions: &[Vec3],
    faces: &[[u32; 3]],
    n: usize,
    seed: u64,
) -> (Vec<Vec3>, Vec<Vec3>) {
    let corners = |f: &[u32; 3]| f.map(|i| positions[i as usize].as_dvec3());
    let mut cdf = Vec::with_capacity(faces.len());
    let mut total = 0.0f64;
    for f in faces {
        let [a, b, c] = corners(f);
        total += 0.5 * (b - a).cross(c - a).length();
        cdf.push(total);
    }
    let mut rng = SplitMix64::new(seed);
    let (mut points, mut normals) = (Vec::with_capacity(n), Vec::with_capacity(n));
    if total <= 0.0 {
        return (points, normals);
    }
    for _ in 0..n {
        let target = rng.next_f64() * total;
        let t = cdf.partition_point(|&c| c <= target).min(faces.len() - 1);
        let [a, b, c] = corners(&faces[t]);
        let (r1, r2) = (rng.next_f64().sqrt(), rng.next_f64());
        let p: DVec3 = a * (1.0 - r1) + b * (r1 * (1.0 - r2)) + c * (r1 * r2);
        points.push(p.as_vec3());
        normals.push((b - a).cross(c - a).normalize_or_zero().as_vec3());
    }
    (points, normals)
}
