//! Points bucketed in cubic cells, for nearest-neighbour queries that look only at the few
//! cells about a point: on a scanned view (points a few millimetres apart over a table a
//! metre across) a k-th neighbour distance costs a handful of cells, where a k-d tree walks
//! many nodes.

use glam::Vec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// The points of a cloud sorted by the cell they fall in.
pub struct Cells<'a> {
    points: &'a [Vec3],
    lo: Vec3,
    side: f32,
    /// Point indices, cell by cell.
    order: Vec<u32>,
    /// Each occupied cell's range in `order`.
    ranges: FxHashMap<[i32; 3], (u32, u32)>,
}

impl<'a> Cells<'a> {
    /// `points` in cells of `side` metres (> 0), each cell's points in increasing index.
    pub fn new(points: &'a [Vec3], side: f32) -> Self {
        let (lo, _) = super::bounds(points);
        let keys: Vec<[i32; 3]> = points
            .par_iter()
            .map(|p| ((*p - lo) / side).floor().as_ivec3().to_array())
            .collect();
        // A counting sort: each occupied cell numbered as first met (its number, then its
        // count, held in `ranges` until they become the range), the points placed after.
        let mut ranges: FxHashMap<[i32; 3], (u32, u32)> = FxHashMap::default();
        let mut counts: Vec<u32> = Vec::new();
        let cell_of: Vec<u32> = keys
            .iter()
            .map(|key| {
                let next = counts.len() as u32;
                let id = ranges.entry(*key).or_insert((next, 0)).0;
                if id == next {
                    counts.push(0);
                }
                counts[id as usize] += 1;
                id
            })
            .collect();
        let mut starts: Vec<u32> = counts
            .iter()
            .scan(0u32, |at, &c| {
                let start = *at;
                *at += c;
                Some(start)
            })
            .collect();
        for range in ranges.values_mut() {
            let id = range.0 as usize;
            *range = (starts[id], starts[id] + counts[id]);
        }
        let mut order = vec![0u32; points.len()];
        for (i, &id) in cell_of.iter().enumerate() {
            order[starts[id as usize] as usize] = i as u32;
            starts[id as usize] += 1;
        }
        Cells {
            points,
            lo,
            side,
            order,
            ranges,
        }
    }

    /// A cell side for `points` that holds a few of a surface's points: three times the spacing
    /// of `n` points spread over the bounding box's largest face.
    pub fn side_for(points: &[Vec3]) -> f32 {
        let (lo, hi) = super::bounds(points);
        let e = (hi - lo).max(Vec3::splat(1e-6));
        let face = (e.x * e.y).max(e.y * e.z).max(e.x * e.z);
        3.0 * (face / points.len().max(1) as f32).sqrt().max(1e-6)
    }

    /// The distance from point `i` to its `k`-th nearest other point (the farthest there is
    /// when the cloud has fewer than `k` others; 0 with none): the cells in growing cubes
    /// about its own, until the cube holds the ball of that distance.
    pub fn kth_distance(&self, i: usize, k: usize) -> f32 {
        let p = self.points[i];
        let c = ((p - self.lo) / self.side).floor().as_ivec3();
        let mut best: Vec<f32> = Vec::with_capacity(k + 1);
        let consider = |j: u32, best: &mut Vec<f32>| {
            if j as usize == i {
                return;
            }
            let d = self.points[j as usize].distance_squared(p);
            if best.len() < k {
                best.push(d);
                best.sort_unstable_by(f32::total_cmp);
            } else if d < best[k - 1] {
                best[k - 1] = d;
                best.sort_unstable_by(f32::total_cmp);
            }
        };
        let mut reach: i32 = 1;
        loop {
            best.clear();
            let cube = (2 * reach as i64 + 1).pow(3);
            if cube >= self.ranges.len() as i64 {
                // The cube holds more cells than are occupied: every point, once.
                for &j in &self.order {
                    consider(j, &mut best);
                }
                return best.last().map_or(0.0, |d| d.sqrt());
            }
            for dz in -reach..=reach {
                for dy in -reach..=reach {
                    for dx in -reach..=reach {
                        if let Some(&(a, b)) = self.ranges.get(&[c.x + dx, c.y + dy, c.z + dz]) {
                            for &j in &self.order[a as usize..b as usize] {
                                consider(j, &mut best);
                            }
                        }
                    }
                }
            }
            let covered = reach as f32 * self.side;
            if best.len() == k && best[k - 1] <= covered * covered {
                return best[k - 1].sqrt();
            }
            reach *= 2;
        }
    }

    /// The `k` points nearest to point `i` (itself included, at distance 0), nearest first
    /// (ties by index), their squared distances computed in f64 as a k-d tree over the f64
    /// points computes them: the cells in growing cubes about its own, until the ball of the
    /// `k`-th distance lies inside the cube (or it holds every point).
    pub fn nearest(&self, i: usize, k: usize) -> Vec<usize> {
        let p = self.points[i].as_dvec3();
        let c = ((self.points[i] - self.lo) / self.side).floor().as_ivec3();
        let k = k.min(self.points.len()).max(1);
        let key = |j: u32| {
            let q = self.points[j as usize].as_dvec3();
            (
                (q.x - p.x).powi(2) + (q.y - p.y).powi(2) + (q.z - p.z).powi(2),
                j,
            )
        };
        let order = |a: &(f64, u32), b: &(f64, u32)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        let mut found: Vec<(f64, u32)> = Vec::new();
        let mut reach: i32 = 1;
        loop {
            found.clear();
            let cube = (2 * reach as i64 + 1).pow(3);
            let every = cube >= self.ranges.len() as i64;
            if every {
                found.extend(self.order.iter().map(|&j| key(j)));
            } else {
                for dz in -reach..=reach {
                    for dy in -reach..=reach {
                        for dx in -reach..=reach {
                            if let Some(&(a, b)) = self.ranges.get(&[c.x + dx, c.y + dy, c.z + dz])
                            {
                                found.extend(
                                    self.order[a as usize..b as usize].iter().map(|&j| key(j)),
                                );
                            }
                        }
                    }
                }
            }
            if found.len() > k {
                found.select_nth_unstable_by(k - 1, order);
                found.truncate(k);
            }
            // Every point outside the cube lies farther than its nearest face (less a
            // thousandth of a cell for the rounding of the cells' f32 keys).
            let side = self.side as f64;
            let from = self.lo.as_dvec3() + (c - reach).as_dvec3() * side;
            let to = from + (2 * reach + 1) as f64 * side;
            let covered = (p - from).min(to - p).min_element() - 1e-3 * side;
            if every || (found.len() == k && found.iter().all(|x| x.0 < covered * covered)) {
                break;
            }
            reach *= 2;
        }
        found.sort_unstable_by(order);
        found.into_iter().map(|(_, j)| j as usize).collect()
    }

    /// A cell side for finding `k` neighbours: about the `k`-th neighbour's distance, from
    /// the median nearest-neighbour spacing of a strided sample of at most 1 000 points.
    pub fn side_for_neighbours(points: &[Vec3], k: usize) -> f32 {
        let coarse = Cells::new(points, Cells::side_for(points));
        let step = (points.len() / 1000).max(1);
        let mut nn: Vec<f32> = (0..points.len())
            .step_by(step)
            .map(|i| coarse.kth_distance(i, 1))
            .filter(|d| *d > 0.0)
            .collect();
        if nn.is_empty() {
            return Cells::side_for(points);
        }
        let mid = nn.len() / 2;
        let spacing = *nn.select_nth_unstable_by(mid, f32::total_cmp).1;
        spacing * ((k as f32 / std::f32::consts::PI).sqrt() + 0.5)
    }

    /// Per point, [`Cells::kth_distance`] of the first point of its cell (the cell's point of
    /// lowest index): the local spacing at a cell's resolution, a query per cell instead of
    /// per point.
    pub fn cell_kth_distances(&self, k: usize) -> Vec<f32> {
        let cells: Vec<(u32, u32)> = self.ranges.values().copied().collect();
        let per_cell: Vec<f32> = cells
            .par_iter()
            .map(|&(a, b)| {
                let first = self.order[a as usize..b as usize]
                    .iter()
                    .min()
                    .expect("a cell holds a point");
                self.kth_distance(*first as usize, k)
            })
            .collect();
        let mut out = vec![0.0; self.points.len()];
        for (&(a, b), d) in cells.iter().zip(per_cell) {
            for &j in &self.order[a as usize..b as usize] {
                out[j as usize] = d;
            }
        }
        out
    }

    /// [`Cells::kth_distance`] of every point, in parallel.
    pub fn kth_distances(&self, k: usize) -> Vec<f32> {
        (0..self.points.len())
            .into_par_iter()
            .map(|i| self.kth_distance(i, k))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kth_distances_and_nearest_are_the_brute_force_ones() {
        let mut s = 7u64;
        let mut next = || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 40) as f32 / (1u64 << 24) as f32
        };
        // A patch of a plane, a few points off it and a far one: dense and sparse places.
        let mut points: Vec<Vec3> = (0..600)
            .map(|_| Vec3::new(next() * 0.3, next() * 0.2, 0.0))
            .collect();
        points.extend((0..40).map(|_| Vec3::new(next(), next(), next() * 0.1)));
        points.push(Vec3::new(3.0, 0.0, 0.0));
        for side in [Cells::side_for(&points), 0.001, 0.5] {
            let cells = Cells::new(&points, side);
            for k in [1, 4, 9] {
                for (i, p) in points.iter().enumerate() {
                    let mut d: Vec<f32> = points
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, q)| q.distance_squared(*p))
                        .collect();
                    d.sort_unstable_by(f32::total_cmp);
                    assert_eq!(
                        cells.kth_distance(i, k),
                        d[k - 1].sqrt(),
                        "side {side}, k {k}, point {i}"
                    );
                    let q = p.as_dvec3();
                    let mut all: Vec<(f64, usize)> = points
                        .iter()
                        .enumerate()
                        .map(|(j, r)| (r.as_dvec3().distance_squared(q), j))
                        .collect();
                    all.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                    let brute: Vec<usize> = all[..k].iter().map(|x| x.1).collect();
                    assert_eq!(cells.nearest(i, k), brute, "side {side}, k {k}, point {i}");
                }
            }
        }
        let lone = [Vec3::ZERO];
        assert_eq!(Cells::new(&lone, 0.01).kth_distance(0, 4), 0.0);
        let two = [Vec3::ZERO, Vec3::X];
        assert_eq!(Cells::new(&two, 0.01).kth_distance(0, 4), 1.0);
    }
}
