//! Scenes split into a support plane and objects (SPEC §15): RANSAC for the dominant plane,
//! then Euclidean clustering of the rest; or the labels a file carries.

use glam::{DMat3, DVec3, Vec3};
use rayon::prelude::*;

use crate::base::rng::SplitMix64;
use crate::cloud::plane::Plane;
use crate::error::{Error, Result};

/// RANSAC trials: fixed, so that a seed gives one answer.
pub const RANSAC_ITERATIONS: usize = 500;
/// Points RANSAC counts its hypotheses' inliers on, at most.
pub const RANSAC_SAMPLE: usize = 2000;

/// How to split a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentOptions {
    /// Plane inliers lie within this distance (metres) of it.
    pub plane_tolerance: f32,
    /// Points closer than this (metres) are in one object.
    pub cluster_tolerance: f32,
    /// Clusters of fewer points are dropped.
    pub min_cluster: usize,
    /// Seeds RANSAC.
    pub seed: u64,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            plane_tolerance: 0.005,
            cluster_tolerance: 0.01,
            min_cluster: 50,
            seed: 0,
        }
    }
}

/// A segmented scene.
#[derive(Clone, Debug)]
pub struct Segments {
    /// The support plane, its normal towards the camera (or the objects' side).
    pub plane: Option<Plane>,
    /// Points on the plane.
    pub plane_points: Vec<usize>,
    /// Each object's point indices, largest first; object `k` has label `k + 1`.
    pub objects: Vec<Vec<usize>>,
    /// Points in clusters too small to keep, or lying flat on a noisy table.
    pub dropped: usize,
    /// The table's depth noise as its points show it: the robust spread (1.4826 × the median
    /// absolute deviation) of their distances to the plane (metres; 0 without a plane).
    pub table_noise: f32,
    /// The plane's band as used: the tolerance, or [`NOISE_SIGMAS`] × `table_noise` when
    /// that is wider (at most [`MAX_BAND`]).
    pub plane_band: f32,
}

/// The plane's band widens to this many times the table's noise when that is wider than
/// the tolerance: a depth camera's noisy table is then the table, not a scatter of objects.
pub const NOISE_SIGMAS: f64 = 3.0;
/// The widest band the noise may ask for (metres).
pub const MAX_BAND: f64 = 0.025;
/// With a widened band, a cluster all of whose points lie within this many bands of the
/// plane is a piece of the table, not an object.
pub const FLAT_BANDS: f64 = 2.0;

/// The robust spread (1.4826 × median absolute deviation) of the distances to the plane
/// `(normal, d)` of the points within `reach` of it (a strided sample of at most 20 000): a
/// depth camera's noise on the table. Taken within the band, not beyond it, so that the feet
/// of what stands on the table do not count as noise.
fn table_noise(points: &[Vec3], normal: DVec3, d: f64, reach: f64) -> f64 {
    let step = (points.len() / 20_000).max(1);
    let mut r: Vec<f64> = points
        .iter()
        .step_by(step)
        .map(|p| normal.dot(p.as_dvec3()) + d)
        .filter(|h| h.abs() <= reach)
        .collect();
    if r.len() < 3 {
        return 0.0;
    }
    let mid = r.len() / 2;
    let median = *r.select_nth_unstable_by(mid, f64::total_cmp).1;
    let mut dev: Vec<f64> = r.iter().map(|h| (h - median).abs()).collect();
    1.4826 * *dev.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// The plane of three points, or `None` when they are (nearly) on a line.
fn plane_of(a: DVec3, b: DVec3, c: DVec3) -> Option<(DVec3, f64)> {
    let n = (b - a).cross(c - a);
    let len = n.length();
    (len > 1e-12).then(|| {
        let n = n / len;
        (n, -n.dot(a))
    })
}

/// The least-squares plane of `points[idx]`: through their mean, normal the covariance's
/// eigenvector of least eigenvalue. The sums run over fixed blocks in parallel, added in
/// block order: the same figures on any number of threads.
fn fit(points: &[Vec3], idx: &[usize]) -> (DVec3, f64) {
    const BLOCK: usize = 8192;
    let in_blocks = |f: &(dyn Fn(&[usize]) -> DMat3 + Sync)| -> DMat3 {
        let parts: Vec<DMat3> = idx.par_chunks(BLOCK).map(f).collect();
        parts.into_iter().fold(DMat3::ZERO, |a, b| a + b)
    };
    let sum = in_blocks(&|block| {
        let s = block.iter().map(|&i| points[i].as_dvec3()).sum::<DVec3>();
        DMat3::from_cols(s, DVec3::ZERO, DVec3::ZERO)
    });
    let mean = sum.x_axis / idx.len() as f64;
    let cov = in_blocks(&|block| {
        let mut cov = DMat3::ZERO;
        for &i in block {
            let d = points[i].as_dvec3() - mean;
            cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        }
        cov
    });
    let n = crate::cloud::normals::smallest_eigenvector(cov);
    (n, -n.dot(mean))
}

/// Finds the dominant plane of `points` by RANSAC and splits the rest into objects.
/// `toward` (a camera) orients the plane's normal; without it the normal points to the
/// side holding more of the other points. No plane with at least `min_cluster` inliers:
/// `plane` is `None` and every point is clustered. The plane's band follows the table's own
/// noise: when [`NOISE_SIGMAS`] times its spread is wider than `plane_tolerance`, the plane is
/// fitted again with that band, and clusters lying flat within [`FLAT_BANDS`] bands of it
/// are table, not objects (a noiseless view keeps the tolerance, and every cluster).
pub fn segment_plane(
    points: &[Vec3],
    toward: Option<Vec3>,
    o: &SegmentOptions,
) -> Result<Segments> {
    check(o)?;
    let tol = o.plane_tolerance as f64;
    let mut rng = SplitMix64::new(o.seed);
    let n = points.len();
    // MSAC (Torr & Zisserman 2000): each hypothesis costs the sum of its squared
    // residuals capped at the tolerance², so that of two planes with the same points within
    // the tolerance the tighter wins (a thin object's top does not lift the table's plane).
    let mut best: Option<(f64, DVec3, f64)> = None;
    if n >= 3 {
        // Hypotheses are counted on a seeded sample of at most RANSAC_SAMPLE points (the best
        // is then taken to the whole cloud), so a 300 000-point view costs what 2 000 do.
        let sample: Vec<DVec3> = if n <= RANSAC_SAMPLE {
            points.iter().map(|p| p.as_dvec3()).collect()
        } else {
            (0..RANSAC_SAMPLE)
                .map(|_| points[(rng.next_u64() % n as u64) as usize].as_dvec3())
                .collect()
        };
        let m = sample.len() as u64;
        for _ in 0..RANSAC_ITERATIONS {
            let mut pick = || sample[(rng.next_u64() % m) as usize];
            let (a, b, c) = (pick(), pick(), pick());
            let Some((normal, d)) = plane_of(a, b, c) else {
                continue;
            };
            let cost: f64 = sample
                .iter()
                .map(|p| (normal.dot(*p) + d).powi(2).min(tol * tol))
                .sum();
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, normal, d));
            }
        }
    }
    let inliers = |normal: DVec3, d: f64, tol: f64| -> Vec<usize> {
        (0..n)
            .into_par_iter()
            .filter(|&i| (normal.dot(points[i].as_dvec3()) + d).abs() <= tol)
            .collect()
    };
    let best = best.map(|(_, normal, d)| (normal, d, inliers(normal, d, tol)));
    let (mut noise, mut band) = (0.0, tol);
    let (plane, on_plane) = match best {
        Some((normal, d, first)) if first.len() >= o.min_cluster.max(3) => {
            // Least squares on the inliers within half the tolerance (the table's own
            // points, not the feet of what stands on it), twice; the inliers are then those
            // within the tolerance of the result.
            let core = |normal: DVec3, d: f64, tol: f64| -> Vec<usize> {
                first
                    .par_iter()
                    .copied()
                    .filter(|&i| (normal.dot(points[i].as_dvec3()) + d).abs() <= tol / 2.0)
                    .collect()
            };
            let mut plane = (normal, d);
            for _ in 0..2 {
                let c = core(plane.0, plane.1, tol);
                plane = fit(points, if c.len() >= 3 { &c } else { &first });
            }
            // The table's noise within the band, then within the wider band it asks for
            // (the first look, cut at the band, sees a wide noise as narrower), and the
            // plane fitted again to the points within half of that.
            noise = table_noise(points, plane.0, plane.1, tol);
            if NOISE_SIGMAS * noise > tol {
                noise = table_noise(
                    points,
                    plane.0,
                    plane.1,
                    (NOISE_SIGMAS * noise).min(MAX_BAND),
                );
            }
            if NOISE_SIGMAS * noise > tol {
                band = (NOISE_SIGMAS * noise).min(MAX_BAND);
                let wide = inliers(plane.0, plane.1, band);
                for _ in 0..2 {
                    let c: Vec<usize> = wide
                        .par_iter()
                        .copied()
                        .filter(|&i| {
                            (plane.0.dot(points[i].as_dvec3()) + plane.1).abs() <= band / 2.0
                        })
                        .collect();
                    if c.len() >= 3 {
                        plane = fit(points, &c);
                    }
                }
            }
            let (normal, d) = plane;
            let on = inliers(normal, d, band);
            let side = match toward {
                Some(c) => normal.dot(c.as_dvec3()) + d,
                None => {
                    let above = points
                        .iter()
                        .map(|p| normal.dot(p.as_dvec3()) + d)
                        .filter(|h| h.abs() > band)
                        .map(|h| h.signum())
                        .sum::<f64>();
                    above
                }
            };
            let (normal, d) = if side < 0.0 {
                (-normal, -d)
            } else {
                (normal, d)
            };
            let plane =
                Plane::new(normal.as_vec3(), d as f32).map_err(|m| Error::invalid("plane", m))?;
            (Some(plane), on)
        }
        _ => (None, Vec::new()),
    };
    let mut rest = vec![true; n];
    for &i in &on_plane {
        rest[i] = false;
    }
    // Only what lies on the free side is an object (a table's underside seen through is not).
    let candidates: Vec<usize> = (0..n)
        .into_par_iter()
        .filter(|&i| rest[i] && plane.is_none_or(|p| p.normal.dot(points[i]) + p.offset >= 0.0))
        .collect();
    let (mut objects, mut dropped) =
        clusters(points, &candidates, o.cluster_tolerance, o.min_cluster);
    if band > tol {
        if let Some(p) = plane {
            let flat = (FLAT_BANDS * band) as f32;
            objects.retain(|idx| {
                let table = idx
                    .iter()
                    .all(|&i| p.normal.dot(points[i]) + p.offset <= flat);
                if table {
                    dropped += idx.len();
                }
                !table
            });
        }
    }
    Ok(Segments {
        plane,
        plane_points: on_plane,
        objects,
        dropped,
        table_noise: noise as f32,
        plane_band: band as f32,
    })
}

fn check(o: &SegmentOptions) -> Result<()> {
    for (key, v) in [
        ("plane_tolerance", o.plane_tolerance),
        ("cluster_tolerance", o.cluster_tolerance),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                key,
                format!("must be a finite length > 0, got {v}"),
            ));
        }
    }
    if o.min_cluster == 0 {
        return Err(Error::invalid("min_cluster", "must be at least 1"));
    }
    Ok(())
}

/// Euclidean clusters of `points[candidates]`: points closer than `tolerance` share one
/// (the connected components of that neighbour graph); those of fewer than `min` points
/// are dropped (their count returned). Largest first, ties by their first point.
///
/// Points are binned in cubes of side `tolerance / √3`, so all points of one cube are
/// within the tolerance of each other and belong together; two cubes near enough to hold
/// such a pair are joined (union-find) as soon as one pair of their points is within the
/// tolerance, and skipped once they are joined already.
pub fn clusters(
    points: &[Vec3],
    candidates: &[usize],
    tolerance: f32,
    min: usize,
) -> (Vec<Vec<usize>>, usize) {
    use std::collections::HashMap;
    if candidates.is_empty() {
        return (Vec::new(), 0);
    }
    let side = tolerance / 3f32.sqrt() * (1.0 - 1e-6);
    let inv = 1.0 / side;
    let cube = |p: Vec3| {
        [
            (p.x * inv).floor() as i64,
            (p.y * inv).floor() as i64,
            (p.z * inv).floor() as i64,
        ]
    };
    let mut order: Vec<([i64; 3], usize)> = candidates
        .par_iter()
        .map(|&i| (cube(points[i]), i))
        .collect();
    order.par_sort_unstable();
    // Each cube's run of points in `order`.
    let mut runs: Vec<([i64; 3], usize, usize)> = Vec::new();
    let mut start = 0;
    for k in 1..=order.len() {
        if k == order.len() || order[k].0 != order[start].0 {
            runs.push((order[start].0, start, k));
            start = k;
        }
    }
    let mut parent: Vec<usize> = (0..runs.len()).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    // Cube offsets "after" the origin (each neighbouring pair once) whose cubes can hold two
    // points within the tolerance.
    let offsets: Vec<[i64; 3]> = (-2..=2)
        .flat_map(|x| (-2..=2).flat_map(move |y| (-2..=2).map(move |z| [x, y, z])))
        .filter(|o| *o > [0, 0, 0])
        .filter(|o| {
            let gap = |d: i64| ((d.abs() - 1).max(0) as f32) * side;
            (gap(o[0]).powi(2) + gap(o[1]).powi(2) + gap(o[2]).powi(2)).sqrt() <= tolerance
        })
        .collect();
    let r2 = tolerance * tolerance;
    for (r, &(c, s0, e0)) in runs.iter().enumerate() {
        for o in &offsets {
            // Runs are in cube order: a neighbour is found by bisection.
            let key = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
            let Ok(q) = runs.binary_search_by(|run| run.0.cmp(&key)) else {
                continue;
            };
            let (a, b) = (find(&mut parent, r), find(&mut parent, q));
            if a == b {
                continue;
            }
            let (_, s1, e1) = runs[q];
            let near = (s0..e0).any(|i| {
                (s1..e1).any(|j| points[order[i].1].distance_squared(points[order[j].1]) <= r2)
            });
            if near {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: HashMap<usize, Vec<usize>> = HashMap::new();
    for (r, &(_, s0, e0)) in runs.iter().enumerate() {
        let root = find(&mut parent, r);
        groups
            .entry(root)
            .or_default()
            .extend(order[s0..e0].iter().map(|x| x.1));
    }
    let mut out = Vec::new();
    let mut dropped = 0;
    for (_, mut idx) in groups {
        if idx.len() < min {
            dropped += idx.len();
            continue;
        }
        idx.sort_unstable();
        out.push(idx);
    }
    out.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
    (out, dropped)
}

/// The objects and plane of a file's `label` field (0 the plane, k > 0 object k): objects in
/// increasing label order, each with at least `min` points (smaller ones dropped); the plane
/// fitted to the label-0 points by least squares when there are at least three.
pub fn segment_labels(
    points: &[Vec3],
    labels: &[i64],
    toward: Option<Vec3>,
    min: usize,
) -> Result<Segments> {
    if labels.len() != points.len() {
        return Err(Error::invalid(
            "label",
            format!("{} labels for {} points", labels.len(), points.len()),
        ));
    }
    if let Some(bad) = labels.iter().find(|l| **l < 0) {
        return Err(Error::invalid(
            "label",
            format!("labels are ≥ 0 (0 the plane), got {bad}"),
        ));
    }
    let plane_points: Vec<usize> = (0..points.len()).filter(|&i| labels[i] == 0).collect();
    let plane = if plane_points.len() >= 3 {
        let (n, d) = fit(points, &plane_points);
        let side = toward.map_or_else(
            || {
                (0..points.len())
                    .filter(|&i| labels[i] > 0)
                    .map(|i| (n.dot(points[i].as_dvec3()) + d).signum())
                    .sum::<f64>()
            },
            |c| n.dot(c.as_dvec3()) + d,
        );
        let (n, d) = if side < 0.0 { (-n, -d) } else { (n, d) };
        Some(Plane::new(n.as_vec3(), d as f32).map_err(|m| Error::invalid("plane", m))?)
    } else {
        None
    };
    let mut by_label: std::collections::BTreeMap<i64, Vec<usize>> = Default::default();
    for (i, &l) in labels.iter().enumerate() {
        if l > 0 {
            by_label.entry(l).or_default().push(i);
        }
    }
    let mut dropped = 0;
    let objects = by_label
        .into_values()
        .filter(|v| {
            let keep = v.len() >= min.max(1);
            if !keep {
                dropped += v.len();
            }
            keep
        })
        .collect();
    Ok(Segments {
        plane,
        plane_points,
        objects,
        dropped,
        table_noise: 0.0,
        plane_band: 0.0,
    })
}
