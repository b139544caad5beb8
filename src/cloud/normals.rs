//! Normal estimation (SPEC §6): k nearest neighbours, covariance, smallest eigenvector.

use std::num::NonZero;

use glam::{DMat3, DVec3, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// How estimated normals are turned: away from the centre of mass or towards a sensor.
#[derive(Clone, Copy, Debug)]
pub enum Orientation {
    /// `dot(n, p − c_m) > 0` (star-shaped objects such as fruit).
    Outward(Vec3),
    /// `dot(n, v − p) > 0` for a sensor at `v`.
    Viewpoint(Vec3),
}

/// Estimated unit normals at the points `targets` of `points`, from their `k` nearest
/// neighbours (the point included).
pub fn estimate_normals(
    points: &[Vec3],
    targets: &[usize],
    k: usize,
    orientation: Orientation,
) -> Vec<Vec3> {
    let coords: Vec<[f64; 3]> = points.iter().map(|p| p.as_dvec3().to_array()).collect();
    let tree: ImmutableKdTree<f64, 3> =
        ImmutableKdTree::new_from_slice(&coords).expect("finite points build a k-d tree");
    let k = NonZero::new(k.clamp(3, points.len().max(3))).expect("k ≥ 3");
    targets
        .par_iter()
        .map(|&i| {
            let neighbours = tree
                .query(&coords[i])
                .nearest_n::<SquaredEuclidean<f64>>(k)
                .execute();
            let mean = neighbours
                .iter()
                .map(|nb| DVec3::from(coords[nb.item as usize]))
                .sum::<DVec3>()
                / neighbours.len() as f64;
            let mut cov = DMat3::ZERO;
            for nb in &neighbours {
                let d = DVec3::from(coords[nb.item as usize]) - mean;
                cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
            }
            let mut n = smallest_eigenvector(cov);
            let p = points[i].as_dvec3();
            let facing = match orientation {
                Orientation::Outward(c) => n.dot(p - c.as_dvec3()),
                Orientation::Viewpoint(v) => n.dot(v.as_dvec3() - p),
            };
            if facing < 0.0 {
                n = -n;
            }
            n.as_vec3()
        })
        .collect()
}

/// The unit eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix (cyclic Jacobi).
pub(super) fn smallest_eigenvector(m: DMat3) -> DVec3 {
    let mut a = m.to_cols_array_2d();
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    for _ in 0..32 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        if off < 1e-30 * (a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2)).max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (arp, arq) = (row[p], row[q]);
                row[p] = c * arp - s * arq;
                row[q] = s * arp + c * arq;
            }
            let (ap, aq) = (a[p], a[q]);
            for r in 0..3 {
                a[p][r] = c * ap[r] - s * aq[r];
                a[q][r] = s * ap[r] + c * aq[r];
            }
            for row in v.iter_mut() {
                let (vrp, vrq) = (row[p], row[q]);
                row[p] = c * vrp - s * vrq;
                row[q] = s * vrp + c * vrq;
            }
        }
    }
    let j = (0..3)
        .min_by(|&x, &y| a[x][x].total_cmp(&a[y][y]))
        .expect("three eigenvalues");
    DVec3::new(v[0][j], v[1][j], v[2][j]).normalize_or(DVec3::Z)
}

/// Each point's distance to its `k`-th nearest other point (the farthest there is when the
/// cloud has no `k` others; 0 for a lone point): the local spacing of the cloud.
pub fn neighbour_distances(points: &[Vec3], k: usize) -> Vec<f32> {
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    use rayon::prelude::*;
    if points.len() < 2 {
        return vec![0.0; points.len()];
    }
    let coords: Vec<[f32; 3]> = points.iter().map(|p| p.to_array()).collect();
    let tree: ImmutableKdTree<f32, 3> =
        ImmutableKdTree::new_from_slice(&coords).expect("finite points build a k-d tree");
    let n = std::num::NonZero::new((k + 1).min(points.len())).expect("at least 2");
    coords
        .par_iter()
        .map(|c| {
            let nn = tree
                .query(c)
                .nearest_n::<SquaredEuclidean<f32>>(n)
                .execute();
            nn.iter().map(|n| n.distance).fold(0.0f32, f32::max).sqrt()
        })
        .collect()
}

/// The median nearest-neighbour spacing of `points` (over at most 20 000 of them, evenly
/// strided, so that large clouds stay quick).
pub fn median_spacing(points: &[Vec3]) -> f32 {
    let coords: Vec<[f32; 3]> = points.iter().map(|p| p.to_array()).collect();
    let tree: kiddo::ImmutableKdTree<f32, 3> =
        kiddo::ImmutableKdTree::new_from_slice(&coords).expect("finite points build a k-d tree");
    median_spacing_in(&tree, &coords, 20_000)
}

/// [`median_spacing`] of the points `coords` that `tree` holds, over at most `at_most` of
/// them.
pub fn median_spacing_in(
    tree: &kiddo::ImmutableKdTree<f32, 3>,
    coords: &[[f32; 3]],
    at_most: usize,
) -> f32 {
    use kiddo::SquaredEuclidean;
    use rayon::prelude::*;
    let k = std::num::NonZero::new(2).expect("2 > 0");
    let stride = coords.len().div_ceil(at_most.max(1)).max(1);
    let mut gaps: Vec<f32> = coords
        .par_iter()
        .step_by(stride)
        .map(|c| {
            let nn = tree
                .query(c)
                .nearest_n::<SquaredEuclidean<f32>>(k)
                .execute();
            nn.iter().map(|n| n.distance).fold(0.0f32, f32::max).sqrt()
        })
        .collect();
    super::median(&mut gaps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvector_of_a_rotated_diagonal_matrix() {
        let r = DMat3::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 1.1);
        let m = r * DMat3::from_diagonal(DVec3::new(3.0, 0.01, 1.5)) * r.transpose();
        let n = smallest_eigenvector(m);
        assert!(
            n.dot(r.col(1)).abs() > 1.0 - 1e-9,
            "{n:?} vs {:?}",
            r.col(1)
        );
    }

    #[test]
    fn plane_normals_point_to_the_viewpoint() {
        let points: Vec<Vec3> = (0..100)
            .map(|i| Vec3::new((i % 10) as f32 * 0.01, (i / 10) as f32 * 0.01, 0.0))
            .collect();
        let targets: Vec<usize> = (0..points.len()).collect();
        let normals = estimate_normals(
            &points,
            &targets,
            8,
            Orientation::Viewpoint(Vec3::new(0.0, 0.0, -1.0)),
        );
        assert!(
            normals.iter().all(|n| (n.z + 1.0).abs() < 1e-5),
            "{:?}",
            &normals[..3]
        );
    }
}
