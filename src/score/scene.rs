//! The points a scorer sees, sorted into small spatial blocks so that a pose can skip
//! every block that cannot touch the gripper.

use glam::Vec3;

use super::views::Views;

/// Points per block at most (`BLOCK` in `shaders/score.wgsl` too). 32 culls more tightly
/// than 64 on the CPU (1.57 s against 1.74 s for the YCB apple map).
pub const BLOCK: usize = 32;

/// A contiguous run of points with its bounding sphere.
#[derive(Clone, Copy, Debug)]
pub struct Block {
    /// Centre of the bounding sphere.
    pub center: Vec3,
    /// Radius of the bounding sphere.
    pub radius: f32,
    /// First point.
    pub start: u32,
    /// Number of points (≤ [`BLOCK`]).
    pub len: u32,
}

/// Object points (positions and normals) and obstacle points, each in spatial blocks,
/// stored as separate coordinate arrays so that the CPU loops vectorise.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Positions x, y, z: the object's points first, then the obstacles'.
    pub x: Vec<f32>,
    /// y coordinates.
    pub y: Vec<f32>,
    /// z coordinates.
    pub z: Vec<f32>,
    /// Normals of the object's points.
    pub normals: Vec<Vec3>,
    /// Blocks of object points.
    pub object: Vec<Block>,
    /// Blocks of obstacle points (indices continue after the object's).
    pub obstacles: Vec<Block>,
    /// What the cameras saw (SPEC §10); no cameras: the cloud is complete.
    pub views: Views,
}

impl Scene {
    /// Sorts the object's points (with normals) and the obstacles into blocks.
    pub fn new(points: &[Vec3], normals: &[Vec3], obstacles: &[Vec3]) -> Self {
        let mut scene = Scene::default();
        let mut order: Vec<u32> = (0..points.len() as u32).collect();
        scene.object = scene.push_blocks(points, &mut order);
        scene.normals = order.iter().map(|&i| normals[i as usize]).collect();
        let mut order: Vec<u32> = (0..obstacles.len() as u32).collect();
        scene.obstacles = scene.push_blocks(obstacles, &mut order);
        scene
    }

    /// Number of object and obstacle points.
    pub fn total_points(&self) -> usize {
        self.x.len()
    }

    /// Position of point `i`.
    pub fn point(&self, i: usize) -> Vec3 {
        Vec3::new(self.x[i], self.y[i], self.z[i])
    }

    fn push_blocks(&mut self, points: &[Vec3], order: &mut [u32]) -> Vec<Block> {
        let mut ranges = Vec::new();
        split(points, order, 0, &mut ranges);
        let base = self.x.len() as u32;
        for &i in order.iter() {
            let p = points[i as usize];
            self.x.push(p.x);
            self.y.push(p.y);
            self.z.push(p.z);
        }
        ranges
            .into_iter()
            .map(|(start, len)| {
                let run = &order[start..start + len];
                let (lo, hi) = crate::cloud::bounds(
                    &run.iter().map(|&i| points[i as usize]).collect::<Vec<_>>(),
                );
                let center = (lo + hi) * 0.5;
                let radius = run
                    .iter()
                    .map(|&i| points[i as usize].distance(center))
                    .fold(0.0, f32::max)
                    * (1.0 + 1e-5)
                    + 1e-7;
                Block {
                    center,
                    radius,
                    start: base + start as u32,
                    len: len as u32,
                }
            })
            .collect()
    }
}

/// Splits `order` at the median of its longest axis until every run has ≤ [`BLOCK`] points.
fn split(points: &[Vec3], order: &mut [u32], offset: usize, out: &mut Vec<(usize, usize)>) {
    if order.len() <= BLOCK {
        if !order.is_empty() {
            out.push((offset, order.len()));
        }
        return;
    }
    let (lo, hi) = crate::cloud::bounds(
        &order
            .iter()
            .map(|&i| points[i as usize])
            .collect::<Vec<_>>(),
    );
    let axis = (hi - lo).max_position();
    // Blocks of exactly BLOCK points where possible: split at a multiple of BLOCK.
    let mid = (order.len() / 2).div_ceil(BLOCK) * BLOCK;
    let mid = mid.min(order.len() - 1).max(1);
    order.select_nth_unstable_by(mid, |&a, &b| {
        points[a as usize][axis].total_cmp(&points[b as usize][axis])
    });
    let (left, right) = order.split_at_mut(mid);
    split(points, left, offset, out);
    split(points, right, offset + mid, out);
}
