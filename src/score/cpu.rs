//! The CPU twin of `shaders/score.wgsl`: the same passes under the same names —
//! `extremes` (collisions and the closing region's x range), `patches` (the two contact
//! patches) and `finish` (status and measures).

use glam::Vec3;

use super::measures::measures;
use super::scene::{Block, Scene};
use super::{PoseResult, ScoreParams, Status};
use crate::poses::Frame;

/// A pose frame prepared for transforming points: `q = (c·p − c·o, b·p − b·o, a·p − a·o)`.
#[derive(Clone, Copy, Debug)]
pub struct Transform {
    c: Vec3,
    b: Vec3,
    a: Vec3,
    offset: Vec3,
}

impl Transform {
    /// The transform of `frame`.
    pub fn new(frame: &Frame) -> Self {
        let o = frame.origin;
        Transform { c: frame.c, b: frame.b, a: frame.a, offset: Vec3::new(frame.c.dot(o), frame.b.dot(o), frame.a.dot(o)) }
    }

    /// Gripper coordinates of `p`.
    #[inline(always)]
    pub fn apply(&self, x: f32, y: f32, z: f32) -> Vec3 {
        Vec3::new(
            self.c.x * x + self.c.y * y + self.c.z * z - self.offset.x,
            self.b.x * x + self.b.y * y + self.b.z * z - self.offset.y,
            self.a.x * x + self.a.y * y + self.a.z * z - self.offset.z,
        )
    }
}

/// The gripper's regions in gripper coordinates (SPEC §2), as bounds.
#[derive(Clone, Copy, Debug)]
pub struct Regions {
    /// `h = opening / 2`.
    pub h: f32,
    /// `h + T_f`, the outer finger faces.
    pub outer: f32,
    /// `W_f / 2`.
    pub half_finger_width: f32,
    /// `W_p / 2`.
    pub half_palm_width: f32,
    /// `L_f`.
    pub length: f32,
    /// `D_p`.
    pub palm_depth: f32,
}

impl Regions {
    /// The regions of the gripper in `params`.
    pub fn new(params: &ScoreParams) -> Self {
        let g = params.gripper;
        Regions {
            h: g.opening / 2.0,
            outer: g.opening / 2.0 + g.finger_thickness,
            half_finger_width: g.finger_width / 2.0,
            half_palm_width: g.palm_width / 2.0,
            length: g.finger_length,
            palm_depth: g.palm_depth,
        }
    }

    /// Whether a sphere at gripper coordinates `q` with radius `r` can touch the fingers,
    /// the closing region or the palm.
    #[inline]
    pub fn sphere_touches(&self, q: Vec3, r: f32) -> bool {
        let x = q.x.abs() - r <= self.outer;
        let fingers = x && q.y.abs() - r <= self.half_finger_width && q.z + r >= 0.0 && q.z - r <= self.length;
        let palm = x && q.y.abs() - r <= self.half_palm_width && q.z + r >= -self.palm_depth && q.z - r < 0.0;
        fingers || palm
    }

    /// Whether `q` is in the closing region.
    #[inline(always)]
    pub fn closing(&self, q: Vec3) -> bool {
        (q.z >= 0.0) & (q.z <= self.length) & (q.y.abs() <= self.half_finger_width) & (q.x.abs() < self.h)
    }

    /// Whether `q` is in a finger body or the palm.
    #[inline(always)]
    pub fn collides(&self, q: Vec3) -> bool {
        let ax = q.x.abs();
        let ay = q.y.abs();
        let finger = (q.z >= 0.0) & (q.z <= self.length) & (ay <= self.half_finger_width) & (ax >= self.h) & (ax <= self.outer);
        let palm = (q.z >= -self.palm_depth) & (q.z < 0.0) & (ay <= self.half_palm_width) & (ax <= self.outer);
        finger | palm
    }
}

/// Pass 1's result: a collision, and the closing region's count and x range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremes {
    /// Some object or obstacle point is in a finger or the palm.
    pub collision: bool,
    /// Object points in the closing region.
    pub count: u32,
    /// Largest `q_x` in the closing region.
    pub x_max: f32,
    /// Smallest `q_x` in the closing region.
    pub x_min: f32,
}

/// Pass 2's result: sums over the two contact patches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Patches {
    /// Sum of patch+ positions.
    pub sum_p1: Vec3,
    /// Sum of patch+ normals, each flipped to `q_x ≥ 0`.
    pub sum_n1: Vec3,
    /// Points in patch+.
    pub count1: u32,
    /// Sum of patch− positions.
    pub sum_p2: Vec3,
    /// Sum of patch− normals, each flipped to `q_x ≤ 0`.
    pub sum_n2: Vec3,
    /// Points in patch−.
    pub count2: u32,
}

fn block_center(t: &Transform, block: &Block) -> Vec3 {
    t.apply(block.center.x, block.center.y, block.center.z)
}

/// Pass 1: collisions (object and obstacles) and the closing region's extremes. Stops at
/// the first block with a collision.
pub fn extremes(scene: &Scene, regions: &Regions, t: &Transform) -> Extremes {
    let mut ex = Extremes { collision: false, count: 0, x_max: f32::NEG_INFINITY, x_min: f32::INFINITY };
    for block in &scene.object {
        if !regions.sphere_touches(block_center(t, block), block.radius) {
            continue;
        }
        let (mut hit, mut count, mut x_max, mut x_min) = (false, 0u32, f32::NEG_INFINITY, f32::INFINITY);
        let range = block.start as usize..(block.start + block.len) as usize;
        for ((&x, &y), &z) in scene.x[range.clone()].iter().zip(&scene.y[range.clone()]).zip(&scene.z[range]) {
            let q = t.apply(x, y, z);
            let closing = regions.closing(q);
            hit |= regions.collides(q);
            count += closing as u32;
            let qmax = if closing { q.x } else { f32::NEG_INFINITY };
            let qmin = if closing { q.x } else { f32::INFINITY };
            x_max = if qmax > x_max { qmax } else { x_max };
            x_min = if qmin < x_min { qmin } else { x_min };
        }
        if hit {
            ex.collision = true;
            return ex;
        }
        ex.count += count;
        ex.x_max = ex.x_max.max(x_max);
        ex.x_min = ex.x_min.min(x_min);
    }
    for block in &scene.obstacles {
        if !regions.sphere_touches(block_center(t, block), block.radius) {
            continue;
        }
        let range = block.start as usize..(block.start + block.len) as usize;
        if range.into_iter().any(|i| regions.collides(t.apply(scene.x[i], scene.y[i], scene.z[i]))) {
            ex.collision = true;
            return ex;
        }
    }
    ex
}

/// Pass 2: the contact patches `q_x ≥ x_max − δ` and `q_x ≤ x_min + δ` of the closing region.
pub fn patches(scene: &Scene, regions: &Regions, t: &Transform, ex: &Extremes, depth: f32) -> Patches {
    let mut p = Patches::default();
    let (lim1, lim2) = (ex.x_max - depth, ex.x_min + depth);
    for block in &scene.object {
        let q = block_center(t, block);
        let r = block.radius;
        if !regions.sphere_touches(q, r) || (q.x + r < lim1 && q.x - r > lim2) {
            continue;
        }
        for i in block.start as usize..(block.start + block.len) as usize {
            let q = t.apply(scene.x[i], scene.y[i], scene.z[i]);
            if !regions.closing(q) {
                continue;
            }
            let n = scene.normals[i];
            let nx = t.c.dot(n);
            if q.x >= lim1 {
                p.sum_p1 += scene.point(i);
                p.sum_n1 += if nx >= 0.0 { n } else { -n };
                p.count1 += 1;
            }
            if q.x <= lim2 {
                p.sum_p2 += scene.point(i);
                p.sum_n2 += if nx <= 0.0 { n } else { -n };
                p.count2 += 1;
            }
        }
    }
    p
}

/// Status and measures from the two passes.
pub fn finish(params: &ScoreParams, frame: &Frame, ex: &Extremes, p: &Patches) -> PoseResult {
    if ex.collision {
        return PoseResult { status: Status::Collision, ..Default::default() };
    }
    if ex.count == 0 || p.count1 == 0 || p.count2 == 0 {
        return PoseResult { status: Status::Empty, ..Default::default() };
    }
    let p_i = p.sum_p1 / p.count1 as f32;
    let p_j = p.sum_p2 / p.count2 as f32;
    let (l1, l2) = (p.sum_n1.length(), p.sum_n2.length());
    if p_i.distance(p_j) < 1e-6 || l1 < 1e-12 || l2 < 1e-12 {
        return PoseResult { status: Status::Degenerate, ..Default::default() };
    }
    measures(params, frame.b, ex.x_max - ex.x_min, p_i, p.sum_n1 / l1, p_j, p.sum_n2 / l2)
}

/// Scores one pose: `extremes`, then `patches` when the pose is neither a collision nor empty,
/// then `finish`.
pub fn score_pose(scene: &Scene, params: &ScoreParams, frame: &Frame) -> PoseResult {
    let regions = Regions::new(params);
    let t = Transform::new(frame);
    let ex = extremes(scene, &regions, &t);
    let p = if ex.collision || ex.count == 0 { Patches::default() } else { patches(scene, &regions, &t, &ex, params.contact_depth) };
    finish(params, frame, &ex, &p)
}
