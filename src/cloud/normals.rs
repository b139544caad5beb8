//! Normal estimation (SPEC §6): k nearest neighbours, covariance, smallest eigenvector.

use glam::{DMat3, DVec3, Vec3};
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
/// neighbours (the point included), found by [`Cells`](super::cells::Cells): the neighbours
/// a k-d tree finds, in its order (nearest first), at a fraction of its cost on a view.
pub fn estimate_normals(
    points: &[Vec3],
    targets: &[usize],
    k: usize,
    orientation: Orientation,
) -> Vec<Vec3> {
    let k = k.clamp(3, points.len().max(3));
    if targets.len() * 4 < points.len() {
        return few_normals(points, targets, k, orientation);
    }
    let cells =
        super::cells::Cells::new(points, super::cells::Cells::side_for_neighbours(points, k));
    targets
        .par_iter()
        .map(|&i| normal_of(points, &cells.nearest(i, k), i, orientation))
        .collect()
}

/// [`estimate_normals`] of a few `targets` of many points (a view's objects, its table
/// aside): their neighbours are looked for among the points in the targets' bounding box
/// grown by a quarter of its largest side (at least 1 cm) only, and among all of them for
/// the targets whose `k`-th neighbour lies beyond the box's nearest face; the same
/// neighbours either way (kept in the order of their indices, so ties fall alike).
fn few_normals(
    points: &[Vec3],
    targets: &[usize],
    k: usize,
    orientation: Orientation,
) -> Vec<Vec3> {
    use super::cells::Cells;
    let (lo, hi) = targets.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &i| (lo.min(points[i]), hi.max(points[i])),
    );
    let grow = (0.25 * (hi - lo).max_element()).max(0.01);
    let (lo, hi) = (lo - grow, hi + grow);
    let near: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].cmpge(lo).all() && points[i].cmple(hi).all())
        .collect();
    let local: Vec<Vec3> = near.iter().map(|&i| points[i]).collect();
    let cells = Cells::new(&local, Cells::side_for_neighbours(&local, k));
    let (lo, hi) = (lo.as_dvec3(), hi.as_dvec3());
    let found: Vec<Option<Vec3>> = targets
        .par_iter()
        .map(|&i| {
            let at = near
                .binary_search(&i)
                .expect("a target lies in its own box");
            let nb: Vec<usize> = cells.nearest(at, k).into_iter().map(|j| near[j]).collect();
            let p = points[i].as_dvec3();
            let face = (p - lo).min(hi - p).min_element();
            let kth = nb.last().map_or(f64::INFINITY, |&j| {
                let q = points[j].as_dvec3();
                (q.x - p.x).powi(2) + (q.y - p.y).powi(2) + (q.z - p.z).powi(2)
            });
            (nb.len() == k && kth < face * face).then(|| normal_of(points, &nb, i, orientation))
        })
        .collect();
    let rest: Vec<usize> = targets
        .iter()
        .zip(&found)
        .filter(|(_, n)| n.is_none())
        .map(|(&i, _)| i)
        .collect();
    let mut rest = if rest.is_empty() {
        Vec::new()
    } else {
        let cells = Cells::new(points, Cells::side_for_neighbours(points, k));
        rest.par_iter()
            .map(|&i| normal_of(points, &cells.nearest(i, k), i, orientation))
            .collect()
    }
    .into_iter();
    found
        .into_iter()
        .map(|n| n.unwrap_or_else(|| rest.next().expect("a normal for every target left")))
        .collect()
}

/// The normal at point `i` from its neighbours `nb` (nearest first): their covariance's
/// smallest eigenvector, turned as `orientation` says.
fn normal_of(points: &[Vec3], nb: &[usize], i: usize, orientation: Orientation) -> Vec3 {
    let mean = nb.iter().map(|&j| points[j].as_dvec3()).sum::<DVec3>() / nb.len() as f64;
    let mut cov = DMat3::ZERO;
    for &j in nb {
        let d = points[j].as_dvec3() - mean;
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
    use std::num::NonZero;

    use kiddo::{ImmutableKdTree, SquaredEuclidean};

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

    /// The k-d tree's normals, as they were estimated before the cells: the twin the cells'
    /// must equal bit for bit.
    fn by_tree(points: &[Vec3], k: usize, orientation: Orientation) -> Vec<Vec3> {
        let coords: Vec<[f64; 3]> = points.iter().map(|p| p.as_dvec3().to_array()).collect();
        let tree: ImmutableKdTree<f64, 3> = ImmutableKdTree::new_from_slice(&coords).unwrap();
        let k = NonZero::new(k).unwrap();
        (0..points.len())
            .map(|i| {
                let nb: Vec<usize> = tree
                    .query(&coords[i])
                    .nearest_n::<SquaredEuclidean<f64>>(k)
                    .execute()
                    .iter()
                    .map(|n| n.item as usize)
                    .collect();
                normal_of(points, &nb, i, orientation)
            })
            .collect()
    }

    #[test]
    fn the_cells_normals_are_the_k_d_trees_bit_for_bit() {
        let mut s = 11u64;
        let mut next = || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        // A noisy table and a sphere above it, as a view holds them.
        let mut points: Vec<Vec3> = (0..4000)
            .map(|_| Vec3::new(next() * 0.4, next() * 0.3, (next() - 0.5) * 0.002))
            .collect();
        points.extend((0..2000).map(|_| {
            let (u, v) = (next() * std::f32::consts::TAU, next() * 2.0 - 1.0);
            let r = (1.0 - v * v).sqrt();
            Vec3::new(
                0.2 + 0.04 * r * u.cos(),
                0.15 + 0.04 * r * u.sin(),
                0.05 + 0.04 * v,
            )
        }));
        let all: Vec<usize> = (0..points.len()).collect();
        for (k, orientation) in [
            (20, Orientation::Viewpoint(Vec3::new(0.2, -0.4, 0.5))),
            (5, Orientation::Outward(Vec3::new(0.2, 0.15, 0.05))),
        ] {
            let cells = estimate_normals(&points, &all, k, orientation);
            let tree = by_tree(&points, k, orientation);
            let differ = cells.iter().zip(&tree).filter(|(a, b)| a != b).count();
            assert_eq!(differ, 0, "k {k}: {differ} normals differ");
            // A few targets (every other point of the sphere; one table point, whose
            // neighbours reach past their box): looked for near them, the same normals.
            for few in [(4000..6000).step_by(2).collect::<Vec<usize>>(), vec![10]] {
                let got = estimate_normals(&points, &few, k, orientation);
                let want: Vec<Vec3> = few.iter().map(|&i| tree[i]).collect();
                assert_eq!(got, want, "k {k}, {} targets", few.len());
            }
        }
    }
}
