//! The CPU twin of `shaders/score.wgsl`: the same passes under the same names —
//! `extremes` (collisions and the closing region's x range), `occlusion` (finger bodies,
//! palm and, when strict, the closing sweep against the cameras' depth images), `patches`
//! (the two contact patches) and `finish` (status and measures); `score_samples` is the CPU
//! side of `reduce` (the means over a pose's noise samples, SPEC §11).

mod occlusion;
#[cfg(test)]
mod tests;

use glam::Vec3;
use wide::{f32x8, CmpGe, CmpLe, CmpLt};

use super::measures::measures;
use super::robust::{accumulate, robust_mean, Accumulator, Noise, Robust};
use super::scene::{Lanes, Node, Scene, Tree, BLOCK, KIND_OBJECT};
use super::{Plane, PoseResult, ScoreParams, Status, Work};
use crate::gripper::{BoxGroup, Solid, SolidBox};
use crate::poses::{Frame, Pose};
use crate::views::depth::Views;
use occlusion::seen_at_a_glance;
pub use occlusion::{
    box_occluded, box_unseen, occlusion, ray_box_exit, HALF_DIAGONAL, OCCLUSION_BOXES,
    OCCLUSION_BUDGET, OCCLUSION_STACK, REACH_SLACK,
};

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
        Transform {
            c: frame.c,
            b: frame.b,
            a: frame.a,
            offset: Vec3::new(frame.c.dot(o), frame.b.dot(o), frame.a.dot(o)),
        }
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

    /// Gripper coordinates of the [`WIDE`] lanes of `lanes` from lane `k`: the operations of
    /// [`Transform::apply`] in its order, so each lane is its scalar answer bit for bit.
    #[inline(always)]
    pub fn apply_lanes(&self, lanes: &Lanes, k: usize) -> [f32x8; 3] {
        let s = f32x8::splat;
        let lane =
            |a: &[f32; BLOCK]| f32x8::from(<[f32; WIDE]>::try_from(&a[k..k + WIDE]).unwrap());
        let (x, y, z) = (lane(&lanes.x), lane(&lanes.y), lane(&lanes.z));
        [
            s(self.c.x) * x + s(self.c.y) * y + s(self.c.z) * z - s(self.offset.x),
            s(self.b.x) * x + s(self.b.y) * y + s(self.b.z) * z - s(self.offset.y),
            s(self.a.x) * x + s(self.a.y) * y + s(self.a.z) * z - s(self.offset.z),
        ]
    }

    /// Gripper coordinates of the direction `v`.
    #[inline(always)]
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        Vec3::new(self.c.dot(v), self.b.dot(v), self.a.dot(v))
    }
}

/// The gripper's regions in gripper coordinates (SPEC §2, §14), as bounds: SPEC §2's jaw
/// by its planes, or a box gripper's [`Solid`] (then `outer`, `half_palm_width` and
/// `palm_depth` are unused).
#[derive(Clone, Copy, Debug)]
pub struct Regions<'a> {
    /// `h = opening / 2`.
    pub h: f32,
    /// `h + T_f`, the outer finger faces.
    pub outer: f32,
    /// `W_f / 2` (the pad's half width).
    pub half_finger_width: f32,
    /// `W_p / 2`.
    pub half_palm_width: f32,
    /// Where the closing region starts along z: 0 for the jaw, the pad's `z0`.
    pub z0: f32,
    /// Where it ends: `L_f` for the jaw, `z0 + length` for a pad.
    pub length: f32,
    /// `D_p`.
    pub palm_depth: f32,
    /// The contact depth δ.
    pub depth: f32,
    /// A box gripper's boxes; `None` for the jaw.
    pub solid: Option<&'a Solid>,
}

impl<'a> Regions<'a> {
    /// The regions of the gripper in `params`.
    pub fn new(params: &'a ScoreParams) -> Self {
        let g = &params.gripper;
        let half_finger_width = super::measures::Derived::new(params).half_finger_width;
        match g.solid() {
            None => {
                let j = *g.as_jaw().expect("a gripper without boxes is a jaw");
                Regions {
                    h: j.opening / 2.0,
                    outer: j.opening / 2.0 + j.finger_thickness,
                    half_finger_width,
                    half_palm_width: j.palm_width / 2.0,
                    z0: 0.0,
                    length: j.finger_length,
                    palm_depth: j.palm_depth,
                    depth: params.contact_depth,
                    solid: None,
                }
            }
            Some(solid) => {
                let pad = g.pad();
                Regions {
                    h: pad.opening / 2.0,
                    outer: 0.0,
                    half_finger_width,
                    half_palm_width: 0.0,
                    z0: pad.z0,
                    length: pad.z0 + pad.length,
                    palm_depth: 0.0,
                    depth: params.contact_depth,
                    solid: Some(solid),
                }
            }
        }
    }

    /// SPEC §2's finger bodies ("+", "−") and palm as `(lo, hi)` boxes in gripper
    /// coordinates (occlusion and the plane test them whole).
    pub fn jaw_boxes(&self) -> [(Vec3, Vec3); 3] {
        [
            (
                Vec3::new(self.h, -self.half_finger_width, self.z0),
                Vec3::new(self.outer, self.half_finger_width, self.length),
            ),
            (
                Vec3::new(-self.outer, -self.half_finger_width, self.z0),
                Vec3::new(-self.h, self.half_finger_width, self.length),
            ),
            (
                Vec3::new(-self.outer, -self.half_palm_width, -self.palm_depth),
                Vec3::new(self.outer, self.half_palm_width, self.z0),
            ),
        ]
    }

    /// Whether a sphere at gripper coordinates `q` with radius `r` can touch the fingers,
    /// the closing region or the palm.
    #[inline]
    pub fn sphere_touches(&self, q: Vec3, r: f32) -> bool {
        if let Some(solid) = self.solid {
            return self.sphere_touches_closing(q, r) || sphere_touches_groups(solid, q, r);
        }
        let x = q.x.abs() - r <= self.outer;
        let fingers = x
            && q.y.abs() - r <= self.half_finger_width
            && q.z + r >= self.z0
            && q.z - r <= self.length;
        let palm = x
            && q.y.abs() - r <= self.half_palm_width
            && q.z + r >= -self.palm_depth
            && q.z - r < self.z0;
        fingers || palm
    }

    /// Whether no point of a sphere at `q` with radius `r` can be in a finger or the palm:
    /// for the jaw, the sphere lies between the fingers' inner faces and in front of the
    /// palm; for boxes, it touches no group's bounding box.
    #[inline]
    pub fn sphere_between_fingers(&self, q: Vec3, r: f32) -> bool {
        if let Some(solid) = self.solid {
            return !sphere_touches_groups(solid, q, r);
        }
        q.z - r >= self.z0 && q.x.abs() + r < self.h
    }

    /// Whether a sphere at `q` with radius `r` can reach the closing region.
    #[inline]
    pub fn sphere_touches_closing(&self, q: Vec3, r: f32) -> bool {
        q.z + r >= self.z0
            && q.z - r <= self.length
            && q.y.abs() - r <= self.half_finger_width
            && q.x.abs() - r < self.h
    }

    /// Whether `q` is in the closing region.
    #[inline(always)]
    pub fn closing(&self, q: Vec3) -> bool {
        (q.z >= self.z0)
            & (q.z <= self.length)
            & (q.y.abs() <= self.half_finger_width)
            & (q.x.abs() < self.h)
    }

    /// Whether `q` is in a finger body or the palm.
    #[inline(always)]
    pub fn collides(&self, q: Vec3) -> bool {
        if let Some(solid) = self.solid {
            return box_collides(solid, q);
        }
        let ax = q.x.abs();
        let ay = q.y.abs();
        let finger = (q.z >= self.z0)
            & (q.z <= self.length)
            & (ay <= self.half_finger_width)
            & (ax >= self.h)
            & (ax <= self.outer);
        let palm = (q.z >= -self.palm_depth)
            & (q.z < self.z0)
            & (ay <= self.half_palm_width)
            & (ax <= self.outer);
        finger | palm
    }
}

/// Whether a sphere at `q` with radius `r` touches the bounding box of group `g`.
#[inline(always)]
pub fn sphere_touches_group(g: &BoxGroup, q: Vec3, r: f32) -> bool {
    q.x + r >= g.lo[0]
        && q.x - r <= g.hi[0]
        && q.y + r >= g.lo[1]
        && q.y - r <= g.hi[1]
        && q.z + r >= g.lo[2]
        && q.z - r <= g.hi[2]
}

/// Whether a sphere at `q` with radius `r` touches any group's bounding box.
#[inline]
pub fn sphere_touches_groups(solid: &Solid, q: Vec3, r: f32) -> bool {
    solid.groups.iter().any(|g| sphere_touches_group(g, q, r))
}

/// A point's coordinates along the axes of box `b`.
#[inline(always)]
pub fn box_coordinates(b: &SolidBox, q: Vec3) -> Vec3 {
    Vec3::new(
        b.x[0] * q.x + b.x[1] * q.y + b.x[2] * q.z,
        b.y[0] * q.x + b.y[1] * q.y + b.y[2] * q.z,
        b.z[0] * q.x + b.z[1] * q.y + b.z[2] * q.z,
    )
}

/// Whether `q` is in box `b` (the box tested in its own frame, faces included).
#[inline(always)]
pub fn in_box(b: &SolidBox, q: Vec3) -> bool {
    let u = box_coordinates(b, q);
    (u.x >= b.x[3])
        & (u.x <= b.hi[0])
        & (u.y >= b.y[3])
        & (u.y <= b.hi[1])
        & (u.z >= b.z[3])
        & (u.z <= b.hi[2])
}

/// Whether a sphere at `q` with radius `r` may touch box `b`.
#[inline(always)]
pub fn sphere_touches_box(b: &SolidBox, q: Vec3, r: f32) -> bool {
    let u = box_coordinates(b, q);
    u.x + r >= b.x[3]
        && u.x - r <= b.hi[0]
        && u.y + r >= b.y[3]
        && u.y - r <= b.hi[1]
        && u.z + r >= b.z[3]
        && u.z - r <= b.hi[2]
}

/// Whether `q` is in any palm or finger box: each group's bounding box first, then its
/// boxes.
#[inline]
pub fn box_collides(solid: &Solid, q: Vec3) -> bool {
    solid.groups.iter().any(|g| {
        sphere_touches_group(g, q, 0.0)
            && solid.boxes[g.first as usize..g.end as usize]
                .iter()
                .any(|b| in_box(b, q))
    })
}

/// The boxes a sphere at `q` with radius `r` may touch, as bits (box `k` is bit `k`).
#[inline]
pub fn boxes_touched(solid: &Solid, q: Vec3, r: f32) -> u64 {
    let mut mask = 0u64;
    for g in &solid.groups {
        if sphere_touches_group(g, q, r) {
            for k in g.first..g.end {
                if sphere_touches_box(&solid.boxes[k as usize], q, r) {
                    mask |= 1 << k;
                }
            }
        }
    }
    mask
}

/// Pass 1's result: a collision, and the closing region's count and x range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extremes {
    /// Some object or obstacle point is in a finger or the palm.
    pub collision: bool,
    /// Object points found in the closing region: 0 exactly when it holds none (points of a
    /// skipped node are not counted).
    pub count: u32,
    /// Largest `q_x` in the closing region.
    pub x_max: f32,
    /// Smallest `q_x` in the closing region.
    pub x_min: f32,
    /// Points classified (pose-point pairs examined).
    pub pairs: u32,
    /// Hierarchy nodes tested.
    pub nodes: u32,
}

impl Extremes {
    /// Nothing seen yet: no collision, an empty closing region.
    pub fn new() -> Self {
        Extremes {
            collision: false,
            count: 0,
            x_max: f32::NEG_INFINITY,
            x_min: f32::INFINITY,
            pairs: 0,
            nodes: 0,
        }
    }
}

impl Default for Extremes {
    fn default() -> Self {
        Extremes::new()
    }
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
    /// Points re-read.
    pub pairs: u32,
    /// Hierarchy nodes tested.
    pub nodes: u32,
}

/// Relative slack added to a sphere before it is called wholly inside the closing region:
/// a few f32 ulps of the coordinates, so that rounding in the point transforms can never put
/// one of its points outside (`SKIP_SLACK` in `shaders/score.wgsl` too).
pub const SKIP_SLACK: f32 = 1e-6;

/// How far (in metres) f32 rounding may move a transformed point of the pose `t`, a bound
/// used with [`Regions::sphere_between_fingers`].
pub fn skip_slack(t: &Transform) -> f32 {
    SKIP_SLACK * (1.0 + t.offset.length())
}

/// Gripper coordinates of a node's centre.
fn node_center(t: &Transform, node: &Node) -> Vec3 {
    t.apply(node.center.x, node.center.y, node.center.z)
}

/// Whether every point of `node` (centre `q`, radius `r` in gripper coordinates) lies
/// between the fingers, in front of the palm and strictly between the extremes found so far
/// less the contact depth: it can change neither a collision, nor the extremes, nor a patch
/// (and the closing region already holds a point, so its count stays above 0).
fn skippable(regions: &Regions<'_>, ex: &Extremes, q: Vec3, r: f32) -> bool {
    regions.sphere_between_fingers(q, r)
        && q.x + r < ex.x_max - regions.depth
        && q.x - r > ex.x_min + regions.depth
}

/// Lanes processed together by the CPU leaf loops.
pub const WIDE: usize = 8;

/// Classifies a leaf's points into `ex`: a collision, the closing region's count and range.
/// The CPU processes the block's [`BLOCK`] lanes (NaN past its points, which no region test
/// accepts) [`WIDE`] at a time, with the same operations in the same order as
/// [`Transform::apply`], [`Regions::closing`] and [`Regions::collides`], so every lane
/// gets the scalar answer bit for bit.
fn extremes_leaf(
    scene: &Scene,
    regions: &Regions<'_>,
    t: &Transform,
    node: &Node,
    ex: &mut Extremes,
) {
    let lanes = &scene.lanes[node.block as usize];
    let s = f32x8::splat;
    let (zero, length) = (s(regions.z0), s(regions.length));
    let (h, outer) = (s(regions.h), s(regions.outer));
    // A box gripper: the boxes the leaf's sphere may touch (most leaves touch none).
    let touched = regions.solid.map_or(0, |solid| {
        let slack = skip_slack(t);
        boxes_touched(solid, node_center(t, node), node.radius + slack)
    });
    let (hfw, hpw, pd) = (
        s(regions.half_finger_width),
        s(regions.half_palm_width),
        s(-regions.palm_depth),
    );
    let mut hit = f32x8::splat(0.0);
    let mut count = 0u32;
    let mut x_max = s(f32::NEG_INFINITY);
    let mut x_min = s(f32::INFINITY);
    for k in (0..BLOCK).step_by(WIDE) {
        let [qx, qy, qz] = t.apply_lanes(lanes, k);
        let (ax, ay) = (qx.abs(), qy.abs());
        let along = qz.cmp_ge(zero) & qz.cmp_le(length) & ay.cmp_le(hfw);
        let closing = along & ax.cmp_lt(h);
        if let Some(solid) = regions.solid {
            let mut bits = touched;
            while bits != 0 {
                let b = &solid.boxes[bits.trailing_zeros() as usize];
                bits &= bits - 1;
                hit |= in_box_lanes(b, qx, qy, qz);
            }
        } else {
            let finger = along & ax.cmp_ge(h) & ax.cmp_le(outer);
            let palm = qz.cmp_ge(pd) & qz.cmp_lt(zero) & ay.cmp_le(hpw) & ax.cmp_le(outer);
            hit = hit | finger | palm;
        }
        count += closing.move_mask().count_ones();
        x_max = x_max.max(closing.blend(qx, s(f32::NEG_INFINITY)));
        x_min = x_min.min(closing.blend(qx, s(f32::INFINITY)));
    }
    ex.pairs += node.points;
    ex.collision |= hit.any();
    if node.kind == KIND_OBJECT {
        ex.count += count;
        let a = x_max
            .to_array()
            .into_iter()
            .fold(f32::NEG_INFINITY, f32::max);
        let b = x_min.to_array().into_iter().fold(f32::INFINITY, f32::min);
        ex.x_max = ex.x_max.max(a);
        ex.x_min = ex.x_min.min(b);
    }
}

/// [`in_box`] on [`WIDE`] lanes, with its operations in its order.
#[inline(always)]
fn in_box_lanes(b: &SolidBox, qx: f32x8, qy: f32x8, qz: f32x8) -> f32x8 {
    let s = f32x8::splat;
    let ux = s(b.x[0]) * qx + s(b.x[1]) * qy + s(b.x[2]) * qz;
    let uy = s(b.y[0]) * qx + s(b.y[1]) * qy + s(b.y[2]) * qz;
    let uz = s(b.z[0]) * qx + s(b.z[1]) * qy + s(b.z[2]) * qz;
    ux.cmp_ge(s(b.x[3]))
        & ux.cmp_le(s(b.hi[0]))
        & uy.cmp_ge(s(b.y[3]))
        & uy.cmp_le(s(b.hi[1]))
        & uz.cmp_ge(s(b.z[3]))
        & uz.cmp_le(s(b.hi[2]))
}

/// Walks down `tree` from its root towards the outermost leaf along the closing axis
/// (`side` +1: largest `q_x`, −1: smallest), through children that touch the gripper and
/// are not wholly outside the closing region's x range, and returns that leaf (or
/// `u32::MAX`).
fn outermost_leaf(
    scene: &Scene,
    regions: &Regions<'_>,
    t: &Transform,
    tree: &Tree,
    side: f32,
    ex: &mut Extremes,
) -> u32 {
    let nodes = &scene.forest.nodes;
    let mut i = tree.root;
    loop {
        let node = &nodes[i as usize];
        ex.nodes += 1;
        let q = node_center(t, node);
        if !regions.sphere_touches(q, node.radius) || (q.x.abs() - node.radius >= regions.h) {
            return u32::MAX;
        }
        if node.is_leaf() {
            return i;
        }
        let (left, right) = (&nodes[i as usize + 1], &nodes[node.right as usize]);
        let reach = |n: &Node| side * node_center(t, n).x + n.radius;
        i = if reach(left) >= reach(right) {
            i + 1
        } else {
            node.right
        };
    }
}

/// Pass 1: collisions (object and obstacles) and the closing region's extremes. Each object
/// tree first classifies its two outermost leaves along the closing axis (so that the
/// extremes are nearly known), then walks the tree depth first (stackless: a skipped node
/// sends the walk to [`Node::skip`]), skipping every node that
/// cannot touch the gripper and every node between the fingers, in front of the palm and
/// between the extremes less δ (`skippable`; so `count` is 0 exactly when the closing
/// region is empty, not a count of all its points). Stops at the first collision.
pub fn extremes(scene: &Scene, regions: &Regions<'_>, t: &Transform) -> Extremes {
    extremes_and_leaves(scene, regions, t, &mut Vec::new())
}

/// [`extremes`], appending to `leaves` (in the order classified) every object leaf it
/// classifies: they hold every point of both contact patches ([`patches`]).
pub fn extremes_and_leaves(
    scene: &Scene,
    regions: &Regions<'_>,
    t: &Transform,
    leaves: &mut Vec<u32>,
) -> Extremes {
    let mut ex = Extremes::new();
    let nodes = &scene.forest.nodes;
    let slack = skip_slack(t);
    for tree in &scene.forest.trees {
        let mut seeds = [u32::MAX; 2];
        if tree.kind == KIND_OBJECT {
            seeds[0] = outermost_leaf(scene, regions, t, tree, 1.0, &mut ex);
            seeds[1] = outermost_leaf(scene, regions, t, tree, -1.0, &mut ex);
            if seeds[1] == seeds[0] {
                seeds[1] = u32::MAX;
            }
            for seed in seeds.into_iter().filter(|&s| s != u32::MAX) {
                extremes_leaf(scene, regions, t, &nodes[seed as usize], &mut ex);
                leaves.push(seed);
            }
        }
        let mut i = tree.root;
        let end = nodes[i as usize].skip;
        while i < end && !ex.collision {
            let node = &nodes[i as usize];
            ex.nodes += 1;
            let q = node_center(t, node);
            let r = node.radius;
            let skip = !regions.sphere_touches(q, r)
                || i == seeds[0]
                || i == seeds[1]
                || (regions.sphere_between_fingers(q, r + slack)
                    && (node.kind != KIND_OBJECT || skippable(regions, &ex, q, r + slack)));
            if !skip && !node.is_leaf() {
                i += 1;
                continue;
            }
            if !skip {
                extremes_leaf(scene, regions, t, node, &mut ex);
                if node.kind == KIND_OBJECT {
                    leaves.push(i);
                }
            }
            i = node.skip;
        }
        if ex.collision {
            return ex;
        }
    }
    ex
}

/// The lanes of a leaf in each contact patch (closing region, and `q_x ≥ lim1` for patch+,
/// `q_x ≤ lim2` for patch−), as bits, computed [`WIDE`] lanes at a time with the operations
/// of [`Transform::apply`] and [`Regions::closing`] in their order, so each bit is the scalar
/// test's answer; [`patches`] then visits them in point order, so its sums are the scalar
/// ones bit for bit.
fn patch_lanes(
    scene: &Scene,
    regions: &Regions<'_>,
    t: &Transform,
    node: &Node,
    lim1: f32,
    lim2: f32,
) -> (u32, u32) {
    let lanes = &scene.lanes[node.block as usize];
    let s = f32x8::splat;
    let (mut plus, mut minus) = (0u32, 0u32);
    for k in (0..BLOCK).step_by(WIDE) {
        let [qx, qy, qz] = t.apply_lanes(lanes, k);
        let closing = qz.cmp_ge(s(regions.z0))
            & qz.cmp_le(s(regions.length))
            & qy.abs().cmp_le(s(regions.half_finger_width))
            & qx.abs().cmp_lt(s(regions.h));
        plus |= ((closing & qx.cmp_ge(s(lim1))).move_mask() as u32) << k;
        minus |= ((closing & qx.cmp_le(s(lim2))).move_mask() as u32) << k;
    }
    (plus, minus)
}

/// Pass 2: the contact patches `q_x ≥ x_max − δ` and `q_x ≤ x_min + δ` of the closing region.
/// The shader walks the object's trees again, skipping every node that cannot reach the
/// closing region or lies between the two limits; the CPU visits only `leaves`, the object
/// leaves [`extremes_and_leaves`] classified, in depth-first order (sorted here), with the
/// same test per leaf. They hold every patch point: a leaf it did not classify has a node
/// whose sphere misses the gripper's regions (so the closing region), lies between the
/// fingers strictly between limits that only widened since (so between `lim2` and `lim1`),
/// or the pose collides. A node's sphere holds its points with room for f32 rounding
/// (`bounding_sphere`), so a leaf whose ancestor the walk would skip has no patch point
/// either: the sums are the walk's, bit for bit, in its order.
pub fn patches(
    scene: &Scene,
    regions: &Regions<'_>,
    t: &Transform,
    ex: &Extremes,
    leaves: &mut [u32],
) -> Patches {
    let mut p = Patches::default();
    let (lim1, lim2) = (ex.x_max - regions.depth, ex.x_min + regions.depth);
    let nodes = &scene.forest.nodes;
    leaves.sort_unstable();
    for &leaf in leaves.iter() {
        let node = &nodes[leaf as usize];
        p.nodes += 1;
        let q = node_center(t, node);
        let r = node.radius;
        if !regions.sphere_touches_closing(q, r) || (q.x + r < lim1 && q.x - r > lim2) {
            continue;
        }
        p.pairs += node.points;
        let (plus, minus) = patch_lanes(scene, regions, t, node, lim1, lim2);
        let mut candidates = plus | minus;
        while candidates != 0 {
            let lane = candidates.trailing_zeros();
            candidates &= candidates - 1;
            let i = node.start as usize + lane as usize;
            let n = scene.normals[i];
            let nx = t.c.dot(n);
            if plus >> lane & 1 == 1 {
                p.sum_p1 += scene.point(i);
                p.sum_n1 += if nx >= 0.0 { n } else { -n };
                p.count1 += 1;
            }
            if minus >> lane & 1 == 1 {
                p.sum_p2 += scene.point(i);
                p.sum_n2 += if nx <= 0.0 { n } else { -n };
                p.count2 += 1;
            }
        }
    }
    p
}

/// Whether a palm or finger box of the pose `t` reaches below the top of `plane` (SPEC §15),
/// tested exactly: each box's lowest point along the plane's normal. A box `[lo, hi]` in
/// gripper coordinates (the jaw's) or in its own axes (a box gripper's) has its lowest
/// point at `Σ_k min(m_k lo_k, m_k hi_k)`, `m` the normal in those coordinates; the
/// gripper's origin is `n · o + d` above the plane.
pub fn plane_collides(regions: &Regions<'_>, plane: &Plane, t: &Transform) -> bool {
    plane_clearance(regions, plane, t) < 0.0
}

/// How far the gripper's lowest point lies above the plane (negative: below it), the
/// smallest of its boxes' lowest points.
pub fn plane_clearance(regions: &Regions<'_>, plane: &Plane, t: &Transform) -> f32 {
    let n = t.rotate(plane.normal);
    let base = n.dot(t.offset) + plane.offset;
    let lowest = |m: Vec3, lo: Vec3, hi: Vec3| {
        (m.x * lo.x).min(m.x * hi.x) + (m.y * lo.y).min(m.y * hi.y) + (m.z * lo.z).min(m.z * hi.z)
    };
    let r = regions;
    match r.solid {
        None => r
            .jaw_boxes()
            .iter()
            .map(|&(lo, hi)| base + lowest(n, lo, hi))
            .fold(f32::INFINITY, f32::min),
        Some(solid) => solid
            .boxes
            .iter()
            .map(|b| {
                let m = box_coordinates(b, n);
                let lo = Vec3::new(b.x[3], b.y[3], b.z[3]);
                base + lowest(m, lo, Vec3::from_slice(&b.hi[..3]))
            })
            .fold(f32::INFINITY, f32::min),
    }
}

/// [`plane_clearance`] of the pose `frame` for the scorer's gripper.
pub fn clearance_of(params: &ScoreParams, plane: &Plane, frame: &Frame) -> f32 {
    plane_clearance(&Regions::new(params), plane, &Transform::new(frame))
}

/// Status and measures from the passes.
pub fn finish(
    params: &ScoreParams,
    frame: &Frame,
    ex: &Extremes,
    occluded: bool,
    p: &Patches,
) -> PoseResult {
    if ex.collision {
        return PoseResult {
            status: Status::Collision,
            ..Default::default()
        };
    }
    if occluded {
        return PoseResult {
            status: Status::Occluded,
            ..Default::default()
        };
    }
    if ex.count == 0 || p.count1 == 0 || p.count2 == 0 {
        return PoseResult {
            status: Status::Empty,
            ..Default::default()
        };
    }
    let p_i = p.sum_p1 / p.count1 as f32;
    let p_j = p.sum_p2 / p.count2 as f32;
    let (l1, l2) = (p.sum_n1.length(), p.sum_n2.length());
    if p_i.distance(p_j) < 1e-6 || l1 < 1e-12 || l2 < 1e-12 {
        return PoseResult {
            status: Status::Degenerate,
            ..Default::default()
        };
    }
    measures(
        params,
        frame,
        ex.x_max - ex.x_min,
        p_i,
        p.sum_n1 / l1,
        p_j,
        p.sum_n2 / l2,
    )
}

/// What [`score_pose`] would say of a pose that is certainly not `ok`, found at less cost
/// than scoring it: `Collision` when a box reaches below the plane; with `views` (not
/// strict) `Occluded` when a finger body or the palm reaches unseen space, and with several
/// cameras `Collision` when a box holds a point too — which [`score_pose`] reports as
/// `Collision` whenever a point lies in a box. `None` otherwise, and then, with views not
/// strict, the pose certainly reaches no unseen space. A search for `ok` poses (`plan`)
/// drops these unscored. One camera decides occlusion at its first look, so the tree is not
/// walked; with several, a box every camera sees partly hidden is split until one sees it
/// whole, which costs more than the walk for a box inside the object: a pose not seen
/// whole at a glance is walked first, and only tested further when nothing collides.
/// `views` are the scene's (they may have been taken out of it for the scorer).
pub fn certainly_not_ok(
    scene: &Scene,
    views: &Views,
    params: &ScoreParams,
    frame: &Frame,
) -> Option<Status> {
    let regions = Regions::new(params);
    let t = Transform::new(frame);
    if scene
        .plane
        .as_ref()
        .is_some_and(|plane| plane_collides(&regions, plane, &t))
    {
        return Some(Status::Collision);
    }
    if views.cameras.is_empty() || views.strict {
        return None;
    }
    if views.cameras.len() > 1 {
        if seen_at_a_glance(views, &regions, &t) {
            return None;
        }
        if extremes(scene, &regions, &t).collision {
            return Some(Status::Collision);
        }
    }
    occlusion(views, &regions, &t, &Extremes::new()).then_some(Status::Occluded)
}

thread_local! {
    /// The object leaves [`extremes_and_leaves`] classified for the pose being scored, kept
    /// between poses so that scoring allocates nothing.
    static LEAVES: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Scores one pose: the plane (a pose reaching below it collides at once), `extremes`, then `occlusion` unless it collides, then `patches` when
/// the pose is neither a collision, occluded nor empty, then `finish`.
pub fn score_pose(scene: &Scene, params: &ScoreParams, frame: &Frame) -> PoseResult {
    let regions = Regions::new(params);
    let t = Transform::new(frame);
    let (ex, occluded, p) = LEAVES.with_borrow_mut(|leaves| {
        leaves.clear();
        let ex = match &scene.plane {
            Some(plane) if plane_collides(&regions, plane, &t) => Extremes {
                collision: true,
                ..Extremes::new()
            },
            _ => extremes_and_leaves(scene, &regions, &t, leaves),
        };
        let occluded = !ex.collision && occlusion(&scene.views, &regions, &t, &ex);
        let p = if ex.collision || occluded || ex.count == 0 {
            Patches::default()
        } else {
            patches(scene, &regions, &t, &ex, leaves)
        };
        (ex, occluded, p)
    });
    let mut result = finish(params, frame, &ex, occluded, &p);
    result.work = Work {
        evaluations: 1,
        pairs: ex.pairs as u64,
        nodes: (ex.nodes + p.nodes) as u64,
        patch_pairs: p.pairs as u64,
    };
    result
}

/// The CPU side of the `reduce` pass: scores every sample of `pose` (a sample outside the
/// reach cone is not scored and counts 0) and returns their means and the samples' work,
/// without allocating.
pub fn score_samples(
    scene: &Scene,
    params: &ScoreParams,
    pose: &Pose,
    noise: &Noise,
) -> (Robust, Work) {
    let mut acc = Accumulator::default();
    let mut work = Work::default();
    for perturbation in &noise.perturbations {
        let sample = perturbation.apply(pose);
        let reachable = noise.reachable(params.com, &sample);
        let r = if reachable {
            score_pose(scene, params, &sample.frame())
        } else {
            PoseResult::default()
        };
        accumulate(&mut acc, &r, reachable);
        work.add(&r.work);
    }
    (robust_mean(&acc, noise.samples() as u32), work)
}
