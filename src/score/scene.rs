//! The points a scorer sees, sorted into small spatial blocks, and a hierarchy of bounding
//! spheres over the blocks (one tree per chunk of blocks) so that a pose tests few nodes
//! and skips every subtree that cannot touch the gripper.

use glam::Vec3;

use crate::views::depth::Views;

/// Points per block at most (`BLOCK` in `shaders/score.wgsl` too). 32 culls more tightly
/// than 64 on the CPU (1.57 s against 1.74 s for the YCB apple map).
pub const BLOCK: usize = 32;

/// Blocks per tree on the GPU (one dispatch each) by default: an invocation then loops at
/// most 2 047 nodes + 1 024 × BLOCK points (+ two descents of ≤ 11 levels) per dispatch,
/// about half the 65 535 iterations after which llvmpipe silently stops an invocation (a
/// conformance case walks such a worst case). The CPU has no such limit and walks one tree.
pub const DEFAULT_CHUNK_BLOCKS: u32 = 1024;

/// `Node::kind` of object points (`KIND_OBJECT` in `shaders/score.wgsl`); obstacles are 1.
pub const KIND_OBJECT: u32 = 0;
/// `Node::kind` of obstacle points.
pub const KIND_OBSTACLE: u32 = 1;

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
    /// Every block's coordinates in [`BLOCK`] lanes, padded with NaN (which no region
    /// test accepts), so that a CPU leaf loop has a fixed trip count and vectorises.
    pub lanes: Vec<Lanes>,
    /// Blocks of object points.
    pub object: Vec<Block>,
    /// Blocks of obstacle points (indices continue after the object's).
    pub obstacles: Vec<Block>,
    /// The hierarchy the CPU walks: one tree over the object's blocks, one over the
    /// obstacles' (the GPU builds its own with [`Scene::forest`]).
    pub forest: Forest,
    /// What the cameras saw (SPEC §10); no cameras: the cloud is complete.
    pub views: Views,
    /// A support plane no palm or finger box may reach below (SPEC §15).
    pub plane: Option<super::Plane>,
}

/// One block's coordinates, [`BLOCK`] lanes each; lanes past the block's points hold NaN.
#[derive(Clone, Copy, Debug)]
pub struct Lanes {
    /// x coordinates.
    pub x: [f32; BLOCK],
    /// y coordinates.
    pub y: [f32; BLOCK],
    /// z coordinates.
    pub z: [f32; BLOCK],
}

/// A node of a bounding-sphere hierarchy over a run of consecutive blocks: a leaf is one
/// block; an internal node's children are the first and second halves of its run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Node {
    /// Centre of the bounding sphere of the node's points.
    pub center: Vec3,
    /// Radius of that sphere.
    pub radius: f32,
    /// Index of the second child (the first is the next node); 0 for a leaf.
    pub right: u32,
    /// Index of the node after this node's subtree (depth-first order): where a walk goes
    /// when it skips the node, so no walk needs a stack.
    pub skip: u32,
    /// First block (an index into the object's blocks, then the obstacles').
    pub block: u32,
    /// Blocks under the node (1 for a leaf).
    pub blocks: u32,
    /// Points under the node.
    pub points: u32,
    /// First point under the node.
    pub start: u32,
    /// [`KIND_OBJECT`] or [`KIND_OBSTACLE`].
    pub kind: u32,
}

impl Node {
    /// Whether the node is one block.
    pub fn is_leaf(&self) -> bool {
        self.blocks == 1
    }
}

/// One tree of a [`Forest`]: a run of at most `chunk` consecutive blocks of one kind.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tree {
    /// The root node.
    pub root: u32,
    /// First block.
    pub block_begin: u32,
    /// One past the last block.
    pub block_end: u32,
    /// [`KIND_OBJECT`] or [`KIND_OBSTACLE`].
    pub kind: u32,
}

/// The hierarchy over a scene's blocks: trees over runs of at most `chunk` blocks, the
/// object's first, each tree's nodes in depth-first order (a tree with root `r` holds
/// nodes `r..nodes[r].skip`).
#[derive(Clone, Debug, Default)]
pub struct Forest {
    /// Every tree's nodes.
    pub nodes: Vec<Node>,
    /// The trees, in block order.
    pub trees: Vec<Tree>,
    /// Blocks per tree at most.
    pub chunk: u32,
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
        scene.forest = scene.forest(u32::MAX);
        scene.lanes = (0..(scene.object.len() + scene.obstacles.len()) as u32)
            .map(|b| {
                let block = scene.block(b);
                let mut lanes = Lanes {
                    x: [f32::NAN; BLOCK],
                    y: [f32::NAN; BLOCK],
                    z: [f32::NAN; BLOCK],
                };
                for k in 0..block.len as usize {
                    let i = block.start as usize + k;
                    lanes.x[k] = scene.x[i];
                    lanes.y[k] = scene.y[i];
                    lanes.z[k] = scene.z[i];
                }
                lanes
            })
            .collect();
        scene
    }

    /// The block at `index` of the object's blocks followed by the obstacles'.
    pub fn block(&self, index: u32) -> &Block {
        let i = index as usize;
        if i < self.object.len() {
            &self.object[i]
        } else {
            &self.obstacles[i - self.object.len()]
        }
    }

    /// The hierarchy with trees over at most `chunk` blocks each (a tree never mixes object
    /// and obstacle blocks).
    pub fn forest(&self, chunk: u32) -> Forest {
        let chunk = chunk.max(1);
        let mut forest = Forest {
            chunk,
            ..Forest::default()
        };
        let object = self.object.len() as u32;
        let all = object + self.obstacles.len() as u32;
        for (begin, end, kind) in [(0, object, KIND_OBJECT), (object, all, KIND_OBSTACLE)] {
            let mut b = begin;
            while b < end {
                let e = b.saturating_add(chunk).min(end);
                let root = self.build(&mut forest.nodes, b, e, kind);
                forest.trees.push(Tree {
                    root,
                    block_begin: b,
                    block_end: e,
                    kind,
                });
                b = e;
            }
        }
        forest
    }

    /// Appends the subtree over blocks `begin..end` in depth-first order; returns its root.
    fn build(&self, nodes: &mut Vec<Node>, begin: u32, end: u32, kind: u32) -> u32 {
        let index = nodes.len() as u32;
        let start = self.block(begin).start;
        let last = self.block(end - 1);
        let stop = last.start + last.len;
        let (center, radius) = if end - begin == 1 {
            let b = self.block(begin);
            (b.center, b.radius)
        } else {
            let points: Vec<Vec3> = (start..stop).map(|i| self.point(i as usize)).collect();
            bounding_sphere(&points)
        };
        nodes.push(Node {
            center,
            radius,
            right: 0,
            skip: 0,
            block: begin,
            blocks: end - begin,
            points: stop - start,
            start,
            kind,
        });
        if end - begin > 1 {
            let mid = begin + (end - begin).div_ceil(2);
            self.build(nodes, begin, mid, kind);
            nodes[index as usize].right = self.build(nodes, mid, end, kind);
        }
        nodes[index as usize].skip = nodes.len() as u32;
        index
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
                let run: Vec<Vec3> = order[start..start + len]
                    .iter()
                    .map(|&i| points[i as usize])
                    .collect();
                let (center, radius) = bounding_sphere(&run);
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

/// A sphere holding `points`: the centre of their bounding box, and the largest distance
/// from it, grown a little so that f32 rounding cannot leave a point outside.
fn bounding_sphere(points: &[Vec3]) -> (Vec3, f32) {
    let (lo, hi) = crate::cloud::bounds(points);
    let center = (lo + hi) * 0.5;
    let radius = points
        .iter()
        .map(|p| p.distance(center))
        .fold(0.0, f32::max)
        * (1.0 + 1e-5)
        + 1e-7;
    (center, radius)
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
