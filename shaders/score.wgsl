// graspmap's GPU scorer: SPEC §4–5 with one invocation per pose.
//
// CPU twin: src/score/cpu.rs (passes), src/score/measures.rs (measures),
// src/score/hold.rs (holding, hold_probability: SPEC §16) and
// src/score/robust.rs (the means over noise samples), with the same names: apply, rotate,
// sphere_touches, closing, collides, extremes, ray_box_exit, box_unseen, box_occluded,
// occlusion, patches, finish, line_angle, measures, accumulate, robust_mean (score_samples
// in cpu.rs is reduce's CPU side). The cameras'
// depth images (SPEC §10) are built on the CPU (src/score/views.rs) and read here as they
// are. The points arrive in blocks of at most BLOCK points (BLOCK slots each, padded); a
// hierarchy of bounding spheres (src/score/scene.rs) has one tree per chunk of blocks (one
// dispatch each, at most 1 024 blocks by default), and partial results are carried across
// chunks in `states`, so that no invocation loops more than 2 047 + 1 024 × 32 (+ two
// descents) times in a
// dispatch (Mesa's llvmpipe silently stops an invocation after 65 535 loop iterations) and
// no binding outgrows its limit. Twins also of: sphere_between_fingers, sphere_touches_closing, skippable,
// extremes_leaf, outermost_leaf, and of the box gripper's (SPEC §14) sphere_touches_group,
// box_coordinates, in_box, sphere_touches_box, boxes_touched, jaw_boxes, plane_collides and
// plane_clearance (cpu.rs; its box_collides is
// the per-point reference the leaf's box-by-box test agrees with), whose
// boxes (SolidBox, BoxGroup) are prepared by src/gripper (Solid).

const BLOCK: u32 = 32u;
const FAR: f32 = 3.0e38;
const MU_MIN_CAP: f32 = 1.0e6;

const STATUS_OK: u32 = 0u;
const STATUS_COLLISION: u32 = 1u;
const STATUS_EMPTY: u32 = 2u;
const STATUS_DEGENERATE: u32 = 3u;
const STATUS_OCCLUDED: u32 = 4u;

const TILE: u32 = 8u;
const MAX_CAMERAS: u32 = 16u;
const MIN_AXIS_COSINE: f32 = 0.1;
const OCCLUSION_BUDGET: u32 = 16384u;
const OCCLUSION_STACK: u32 = 24u;
const HALF_DIAGONAL: f32 = 0.7072;
const REACH_SLACK: f32 = 1e-4;

const KIND_OBJECT: u32 = 0u;
const OCCLUSION_BOXES: u32 = 50u;
const SKIP_SLACK: f32 = 1e-6;
const NONE: u32 = 4294967295u;

// Rust twins: score::hold::{MAX_HOLD_TERMS, TRANSFORMS}.
const MAX_HOLD_TERMS: u32 = 8u;
const TRANSFORM_LOG: u32 = 1u;

// Rust twin: score::gpu::GpuHoldTerm (score::hold::HoldTerm).
struct HoldTerm {
    feature: u32,
    transform: u32,
    offset: f32,
    lo: f32,
    hi: f32,
    mean: f32,
    scale: f32,
    weight: f32,
}

// Rust twin: score::gpu::GpuParams.
struct Params {
    h: f32,
    outer: f32,
    half_finger_width: f32,
    half_palm_width: f32,
    length: f32,
    palm_depth: f32,
    friction: f32,
    depth: f32,
    com: vec3<f32>,
    half_feature: f32,
    peduncle: vec3<f32>,
    pose_count: u32,
    camera_count: u32,
    margin: f32,
    strict: u32,
    samples: u32,
    z0: f32,
    box_count: u32,
    has_plane: u32,
    _pad0: u32,
    plane: vec4<f32>,
    gravity: vec3<f32>,
    hold_bias: f32,
    grip_ratio: f32,
    torque_scale: f32,
    tips: f32,
    hold_terms: u32,
    terms: array<HoldTerm, MAX_HOLD_TERMS>,
}

// Rust twin: gripper::SolidBox. A point's coordinates along the box's axes are
// (x·q, y·q, z·q); it is in the box when they lie between (x.w, y.w, z.w) and hi.xyz.
struct SolidBox {
    x: vec4<f32>,
    y: vec4<f32>,
    z: vec4<f32>,
    hi: vec4<f32>,
    aabb_lo: vec4<f32>,
    aabb_hi: vec4<f32>,
}

// Rust twin: gripper::BoxGroup (the palm, the "+" finger, the "−" finger).
struct BoxGroup {
    lo: vec3<f32>,
    first: u32,
    hi: vec3<f32>,
    end: u32,
}

// Rust twin: gripper::Solid.
struct Hand {
    groups: array<BoxGroup, 3>,
    boxes: array<SolidBox>,
}

// Rust twin: score::views::Camera.
struct Camera {
    position: vec3<f32>,
    alpha: f32,
    w: vec3<f32>,
    width: u32,
    e1: vec3<f32>,
    height: u32,
    e2: vec3<f32>,
    depth_offset: u32,
    i0: i32,
    j0: i32,
    tiles_x: u32,
    tile_offset: u32,
}

// Rust twin: score::gpu::GpuChunk (score::scene::Tree).
struct Chunk {
    block_begin: u32,
    block_end: u32,
    first: u32,
    root: u32,
}

// Rust twin: score::gpu::GpuNode (score::scene::Node).
struct Node {
    center: vec3<f32>,
    radius: f32,
    right: u32,
    skip: u32,
    block: u32,
    blocks: u32,
    points: u32,
    kind: u32,
    _pad0: u32,
    _pad1: u32,
}

// Rust twin: score::gpu::GpuPose. Each axis carries `axis · origin` in w.
struct PoseFrame {
    c: vec4<f32>,
    b: vec4<f32>,
    a: vec4<f32>,
}

// Rust twin: score::gpu::GpuState (cpu::Extremes and cpu::Patches together).
struct State {
    hit: u32,
    count: u32,
    x_max: f32,
    x_min: f32,
    sum_p1: vec3<f32>,
    count1: u32,
    sum_n1: vec3<f32>,
    occluded: u32,
    sum_p2: vec3<f32>,
    count2: u32,
    sum_n2: vec3<f32>,
    pairs: u32,
    nodes: u32,
    patch_pairs: u32,
    _pad0: u32,
    _pad1: u32,
}

// Rust twin: score::gpu::GpuResult (score::PoseResult).
struct PoseResult {
    p1: vec3<f32>,
    status: u32,
    n1: vec3<f32>,
    width: f32,
    p2: vec3<f32>,
    theta1: f32,
    n2: vec3<f32>,
    theta2: f32,
    fca: f32,
    sd: f32,
    sdw: f32,
    sdl: f32,
    pao: f32,
    q_fs: f32,
    q_fsp: f32,
    fc: f32,
    mu_min: f32,
    q_fw: f32,
    p_ok: f32,
    p_fc: f32,
    fca_mean: f32,
    q_fs_mean: f32,
    q_fsp_mean: f32,
    tau_g: f32,
    grip_ratio: f32,
    tip_depth: f32,
    opposition: f32,
    torque_ratio: f32,
    p_hold: f32,
    pairs: u32,
    nodes: u32,
    patch_pairs: u32,
    evaluations: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> nodes: array<Node>;
@group(0) @binding(2) var<storage, read> poses: array<PoseFrame>;
@group(0) @binding(3) var<storage, read_write> states: array<State>;
@group(0) @binding(4) var<storage, read_write> results: array<PoseResult>;
@group(0) @binding(5) var<storage, read> reach: array<u32>;
@group(1) @binding(0) var<uniform> chunk: Chunk;
@group(1) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(1) @binding(2) var<storage, read> normals: array<vec4<f32>>;
@group(2) @binding(0) var<uniform> cameras: array<Camera, MAX_CAMERAS>;
@group(2) @binding(1) var<storage, read> images: array<f32>;
@group(2) @binding(2) var<storage, read> hand: Hand;

fn apply(f: PoseFrame, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(f.c.xyz, p) - f.c.w, dot(f.b.xyz, p) - f.b.w, dot(f.a.xyz, p) - f.a.w);
}

fn rotate(f: PoseFrame, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(f.c.xyz, v), dot(f.b.xyz, v), dot(f.a.xyz, v));
}

fn sphere_touches_group(g: BoxGroup, q: vec3<f32>, r: f32) -> bool {
    return q.x + r >= g.lo.x && q.x - r <= g.hi.x && q.y + r >= g.lo.y && q.y - r <= g.hi.y && q.z + r >= g.lo.z && q.z - r <= g.hi.z;
}

fn sphere_touches_groups(q: vec3<f32>, r: f32) -> bool {
    return sphere_touches_group(hand.groups[0], q, r) || sphere_touches_group(hand.groups[1], q, r) || sphere_touches_group(hand.groups[2], q, r);
}

fn box_coordinates(b: SolidBox, q: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(b.x.x * q.x + b.x.y * q.y + b.x.z * q.z, b.y.x * q.x + b.y.y * q.y + b.y.z * q.z, b.z.x * q.x + b.z.y * q.y + b.z.z * q.z);
}

fn in_box(b: SolidBox, q: vec3<f32>) -> bool {
    let u = box_coordinates(b, q);
    return u.x >= b.x.w && u.x <= b.hi.x && u.y >= b.y.w && u.y <= b.hi.y && u.z >= b.z.w && u.z <= b.hi.z;
}

fn sphere_touches_box(b: SolidBox, q: vec3<f32>, r: f32) -> bool {
    let u = box_coordinates(b, q);
    return u.x + r >= b.x.w && u.x - r <= b.hi.x && u.y + r >= b.y.w && u.y - r <= b.hi.y && u.z + r >= b.z.w && u.z - r <= b.hi.z;
}

// The boxes of group g a sphere may touch, as bits (box k is bit k of a 64-bit mask).
fn group_touched(g: BoxGroup, q: vec3<f32>, r: f32, mask: vec2<u32>) -> vec2<u32> {
    var m = mask;
    if (sphere_touches_group(g, q, r)) {
        for (var k = g.first; k < g.end; k++) {
            if (sphere_touches_box(hand.boxes[k], q, r)) {
                if (k < 32u) {
                    m.x |= 1u << k;
                } else {
                    m.y |= 1u << (k - 32u);
                }
            }
        }
    }
    return m;
}

fn boxes_touched(q: vec3<f32>, r: f32) -> vec2<u32> {
    var m = vec2<u32>(0u, 0u);
    m = group_touched(hand.groups[0], q, r, m);
    m = group_touched(hand.groups[1], q, r, m);
    m = group_touched(hand.groups[2], q, r, m);
    return m;
}

fn sphere_touches(q: vec3<f32>, r: f32) -> bool {
    if (params.box_count > 0u) {
        return sphere_touches_closing(q, r) || sphere_touches_groups(q, r);
    }
    let x = abs(q.x) - r <= params.outer;
    let fingers = x && abs(q.y) - r <= params.half_finger_width && q.z + r >= params.z0 && q.z - r <= params.length;
    let palm = x && abs(q.y) - r <= params.half_palm_width && q.z + r >= -params.palm_depth && q.z - r < params.z0;
    return fingers || palm;
}

fn sphere_between_fingers(q: vec3<f32>, r: f32) -> bool {
    if (params.box_count > 0u) {
        return !sphere_touches_groups(q, r);
    }
    return q.z - r >= params.z0 && abs(q.x) + r < params.h;
}

fn sphere_touches_closing(q: vec3<f32>, r: f32) -> bool {
    return q.z + r >= params.z0 && q.z - r <= params.length && abs(q.y) - r <= params.half_finger_width && abs(q.x) - r < params.h;
}

fn closing(q: vec3<f32>) -> bool {
    return q.z >= params.z0 && q.z <= params.length && abs(q.y) <= params.half_finger_width && abs(q.x) < params.h;
}

// SPEC §2's jaw (a box gripper's points are tested box by box in extremes_leaf).
fn collides(q: vec3<f32>) -> bool {
    let ax = abs(q.x);
    let ay = abs(q.y);
    let finger = q.z >= params.z0 && q.z <= params.length && ay <= params.half_finger_width && ax >= params.h && ax <= params.outer;
    let palm = q.z >= -params.palm_depth && q.z < params.z0 && ay <= params.half_palm_width && ax <= params.outer;
    return finger || palm;
}

// SPEC §2's finger bodies ("+", "−") and palm as lo, hi pairs in gripper coordinates.
fn jaw_boxes() -> array<vec3<f32>, 6> {
    return array<vec3<f32>, 6>(
        vec3<f32>(params.h, -params.half_finger_width, params.z0),
        vec3<f32>(params.outer, params.half_finger_width, params.length),
        vec3<f32>(-params.outer, -params.half_finger_width, params.z0),
        vec3<f32>(-params.h, params.half_finger_width, params.length),
        vec3<f32>(-params.outer, -params.half_palm_width, -params.palm_depth),
        vec3<f32>(params.outer, params.half_palm_width, params.z0),
    );
}

// Whether a palm or finger box reaches below the top of the support plane (SPEC §15),
// exactly: each box's lowest point along the plane's normal m (in gripper coordinates, or
// in a box gripper's box axes) is the sum over axes of min(m lo, m hi).
fn lowest(m: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    return min(m.x * lo.x, m.x * hi.x) + min(m.y * lo.y, m.y * hi.y) + min(m.z * lo.z, m.z * hi.z);
}

fn plane_collides(f: PoseFrame) -> bool {
    return plane_clearance(f) < 0.0;
}

// How far the gripper's lowest point lies above the plane (negative: below it).
fn plane_clearance(f: PoseFrame) -> f32 {
    let n = rotate(f, params.plane.xyz);
    let base = dot(n, vec3<f32>(f.c.w, f.b.w, f.a.w)) + params.plane.w;
    if (params.box_count == 0u) {
        let j = jaw_boxes();
        return min(min(base + lowest(n, j[0], j[1]), base + lowest(n, j[2], j[3])), base + lowest(n, j[4], j[5]));
    }
    var low = FAR;
    for (var k = 0u; k < params.box_count; k++) {
        let b = hand.boxes[k];
        let m = box_coordinates(b, n);
        low = min(low, base + lowest(m, vec3<f32>(b.x.w, b.y.w, b.z.w), b.hi.xyz));
    }
    return low;
}

// A fresh state, before the first chunk.
fn reset() -> State {
    return State(0u, 0u, -FAR, FAR, vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u, 0u, 0u, 0u, 0u);
}

// How far f32 rounding may move a transformed point of the pose: |o| is the length of the
// frame's (c·o, b·o, a·o).
fn skip_slack(f: PoseFrame) -> f32 {
    return SKIP_SLACK * (1.0 + length(vec3<f32>(f.c.w, f.b.w, f.a.w)));
}

// Whether every point of a node (centre q, radius r in gripper coordinates) lies between the
// fingers, in front of the palm and strictly between the extremes found so far less δ.
fn skippable(st: State, q: vec3<f32>, r: f32) -> bool {
    return sphere_between_fingers(q, r) && q.x + r < st.x_max - params.depth && q.x - r > st.x_min + params.depth;
}

// Classifies a leaf's points into the state: a collision, the closing region's count and range.
fn extremes_leaf(f: PoseFrame, node: Node, st: ptr<function, State>) {
    var hit = false;
    var count = 0u;
    var x_max = -FAR;
    var x_min = FAR;
    let base = (node.block - chunk.block_begin) * BLOCK;
    // Two loops, so that the jaw's adds no loop iteration per point (llvmpipe counts the
    // iterations of loops it skips under a mask too).
    if (params.box_count == 0u) {
        for (var j = 0u; j < node.points; j++) {
            let q = apply(f, points[base + j].xyz);
            let inside = closing(q);
            hit = hit || collides(q);
            if (inside) {
                count += 1u;
                x_max = max(x_max, q.x);
                x_min = min(x_min, q.x);
            }
        }
    } else {
        // The boxes the leaf's sphere may touch (most leaves touch none).
        let touched = boxes_touched(apply(f, node.center), node.radius + skip_slack(f));
        for (var j = 0u; j < node.points; j++) {
            let q = apply(f, points[base + j].xyz);
            let inside = closing(q);
            var bits = touched;
            while (bits.x != 0u || bits.y != 0u) {
                var k = 0u;
                if (bits.x != 0u) {
                    k = firstTrailingBit(bits.x);
                    bits.x &= bits.x - 1u;
                } else {
                    k = 32u + firstTrailingBit(bits.y);
                    bits.y &= bits.y - 1u;
                }
                hit = hit || in_box(hand.boxes[k], q);
            }
            if (inside) {
                count += 1u;
                x_max = max(x_max, q.x);
                x_min = min(x_min, q.x);
            }
        }
    }
    (*st).pairs += node.points;
    if (hit) {
        (*st).hit = 1u;
    }
    if (node.kind == KIND_OBJECT) {
        (*st).count += count;
        (*st).x_max = max((*st).x_max, x_max);
        (*st).x_min = min((*st).x_min, x_min);
    }
}

// Walks down the chunk's tree towards the outermost leaf along the closing axis (side +1:
// largest q_x, -1: smallest), through children that touch the gripper and are not wholly
// outside the closing region's x range; returns that leaf or NONE.
fn outermost_leaf(f: PoseFrame, side: f32, st: ptr<function, State>) -> u32 {
    var i = chunk.root;
    loop {
        let node = nodes[i];
        (*st).nodes += 1u;
        let q = apply(f, node.center);
        if (!sphere_touches(q, node.radius) || abs(q.x) - node.radius >= params.h) {
            return NONE;
        }
        if (node.blocks == 1u) {
            return i;
        }
        let left = nodes[i + 1u];
        let right = nodes[node.right];
        let reach_left = side * apply(f, left.center).x + left.radius;
        let reach_right = side * apply(f, right.center).x + right.radius;
        i = select(node.right, i + 1u, reach_left >= reach_right);
    }
    return NONE;
}

// Pass 1: collisions (object and obstacles) and the closing region's count and x range. An
// object tree first classifies its two outermost leaves along the closing axis, then is
// walked depth first, skipping every node that cannot touch the gripper and every node
// between the fingers, in front of the palm and between the extremes less δ (so count is 0
// exactly when the closing region is empty). Stops at the first collision.
@compute @workgroup_size(64)
fn extremes(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    if (pose >= params.pose_count) {
        return;
    }
    let f = poses[pose];
    var st = states[pose];
    if (chunk.first == 1u) {
        st = reset();
        if (params.has_plane != 0u && plane_collides(f)) {
            st.hit = 1u;
        }
    }
    if (chunk.block_end > chunk.block_begin && st.hit == 0u) {
        let slack = skip_slack(f);
        var seeds = array<u32, 2>(NONE, NONE);
        if (nodes[chunk.root].kind == KIND_OBJECT) {
            seeds[0] = outermost_leaf(f, 1.0, &st);
            seeds[1] = outermost_leaf(f, -1.0, &st);
            if (seeds[1] == seeds[0]) {
                seeds[1] = NONE;
            }
            for (var k = 0u; k < 2u; k++) {
                if (seeds[k] != NONE) {
                    extremes_leaf(f, nodes[seeds[k]], &st);
                }
            }
        }
        var i = chunk.root;
        let end = nodes[i].skip;
        while (i < end && st.hit == 0u) {
            let node = nodes[i];
            st.nodes += 1u;
            let q = apply(f, node.center);
            let r = node.radius;
            let skip = !sphere_touches(q, r) || i == seeds[0] || i == seeds[1] || (sphere_between_fingers(q, r + slack) && (node.kind != KIND_OBJECT || skippable(st, q, r + slack)));
            if (!skip && node.blocks != 1u) {
                i += 1u;
                continue;
            }
            if (!skip) {
                extremes_leaf(f, node, &st);
            }
            i = node.skip;
        }
    }
    states[pose] = st;
}

fn safe(x: f32) -> f32 {
    return select(x, 1e-12, abs(x) < 1e-12);
}

// The distance along d (unnormalised) from o at which the ray leaves the box [lo, hi], or -1.
fn ray_box_exit(o: vec3<f32>, d: vec3<f32>, lo: vec3<f32>, hi: vec3<f32>) -> f32 {
    let inv = vec3<f32>(1.0 / safe(d.x), 1.0 / safe(d.y), 1.0 / safe(d.z));
    let t1 = (lo - o) * inv;
    let t2 = (hi - o) * inv;
    let mn = min(t1, t2);
    let mx = max(t1, t2);
    let near = max(max(mn.x, mn.y), mn.z);
    let far = min(min(mx.x, mx.y), mx.z);
    if (far < max(near, 0.0)) {
        return -1.0;
    }
    return far;
}

// The result of box_unseen: whether the box may reach past the surface, and its footprint.
struct Unseen {
    unseen: bool,
    footprint: f32,
}

// Whether camera k may see the box [lo, hi] (gripper coordinates) reach past its observed
// surface; the box is inflated by a pixel cone's radius at its far corner.
fn box_unseen(k: u32, f: PoseFrame, lo: vec3<f32>, hi: vec3<f32>, steps: ptr<function, u32>) -> Unseen {
    let cam = cameras[k];
    let o = apply(f, cam.position);
    let w = rotate(f, cam.w);
    let e1 = rotate(f, cam.e1);
    let e2 = rotate(f, cam.e2);
    let alpha = cam.alpha;
    var t_far = 0.0;
    var u_lo = FAR;
    var u_hi = -FAR;
    var v_lo = FAR;
    var v_hi = -FAR;
    var whole = false;
    for (var corner = 0u; corner < 8u; corner++) {
        let x = vec3<f32>(
            select(hi.x, lo.x, (corner & 1u) == 0u),
            select(hi.y, lo.y, (corner & 2u) == 0u),
            select(hi.z, lo.z, (corner & 4u) == 0u),
        );
        let d = x - o;
        let dist = length(d);
        t_far = max(t_far, dist);
        let dw = dot(d, w);
        if (dw <= MIN_AXIS_COSINE * dist) {
            whole = true;
        } else {
            let u = dot(d, e1) / dw / alpha;
            let v = dot(d, e2) / dw / alpha;
            u_lo = min(u_lo, u);
            u_hi = max(u_hi, u);
            v_lo = min(v_lo, v);
            v_hi = max(v_hi, v);
        }
    }
    let footprint = alpha * t_far;
    let width = f32(cam.width);
    let height = f32(cam.height);
    var i_lo = 0.0;
    var i_hi = width - 1.0;
    var j_lo = 0.0;
    var j_hi = height - 1.0;
    if (!whole) {
        i_lo = max(floor(u_lo) - f32(cam.i0) - 1.0, 0.0);
        i_hi = min(floor(u_hi) - f32(cam.i0) + 1.0, width - 1.0);
        j_lo = max(floor(v_lo) - f32(cam.j0) - 1.0, 0.0);
        j_hi = min(floor(v_hi) - f32(cam.j0) + 1.0, height - 1.0);
    }
    if (i_lo > i_hi || j_lo > j_hi) {
        return Unseen(false, footprint);
    }
    let ia = u32(i_lo);
    let ib = u32(i_hi);
    let ja = u32(j_lo);
    let jb = u32(j_hi);
    let rho_pixel = alpha * HALF_DIAGONAL;
    let rho_tile = rho_pixel * f32(TILE);
    let grow_pixel = vec3<f32>(t_far * rho_pixel);
    let grow_tile = vec3<f32>(t_far * rho_tile);
    let slack_pixel = 1.0 + rho_pixel * rho_pixel;
    let slack_tile = 1.0 + rho_tile * rho_tile;
    let margin = params.margin;
    let reach_tile = t_far * (1.0 + sqrt(3.0) * rho_tile) * slack_tile * (1.0 + REACH_SLACK);
    for (var ty = ja / TILE; ty <= jb / TILE; ty++) {
        *steps += 1u;
        for (var tx = ia / TILE; tx <= ib / TILE; tx++) {
            *steps += 1u;
            if (*steps > OCCLUSION_BUDGET) {
                return Unseen(true, footprint);
            }
            let nearest = images[cam.tile_offset + ty * cam.tiles_x + tx];
            if (nearest >= FAR || reach_tile <= nearest + margin) {
                continue;
            }
            let u = (f32(cam.i0) + f32(tx * TILE) + 0.5 * f32(TILE)) * alpha;
            let v = (f32(cam.j0) + f32(ty * TILE) + 0.5 * f32(TILE)) * alpha;
            let ray = w + u * e1 + v * e2;
            let exit = ray_box_exit(o, ray, lo - grow_tile, hi + grow_tile);
            if (exit < 0.0 || exit * length(ray) * slack_tile <= nearest + margin) {
                continue;
            }
            for (var j = max(ty * TILE, ja); j <= min(ty * TILE + TILE - 1u, jb); j++) {
                *steps += 1u;
                for (var i = max(tx * TILE, ia); i <= min(tx * TILE + TILE - 1u, ib); i++) {
                    *steps += 1u;
                    if (*steps > OCCLUSION_BUDGET) {
                        return Unseen(true, footprint);
                    }
                    let depth = images[cam.depth_offset + j * cam.width + i];
                    if (depth >= FAR) {
                        continue;
                    }
                    let u = (f32(cam.i0) + f32(i) + 0.5) * alpha;
                    let v = (f32(cam.j0) + f32(j) + 0.5) * alpha;
                    let ray = w + u * e1 + v * e2;
                    let exit = ray_box_exit(o, ray, lo - grow_pixel, hi + grow_pixel);
                    if (exit >= 0.0 && exit * length(ray) * slack_pixel > depth + margin) {
                        return Unseen(true, footprint);
                    }
                }
            }
        }
    }
    return Unseen(false, footprint);
}

// Whether some location of the box [lo, hi] may be unseen by every camera; with several
// cameras, a box each sees partly hidden is halved along its longest side.
fn box_occluded(f: PoseFrame, lo0: vec3<f32>, hi0: vec3<f32>, steps: ptr<function, u32>) -> bool {
    var stack_lo: array<vec3<f32>, OCCLUSION_STACK>;
    var stack_hi: array<vec3<f32>, OCCLUSION_STACK>;
    stack_lo[0] = lo0;
    stack_hi[0] = hi0;
    var n = 1u;
    while (n > 0u) {
        n -= 1u;
        let lo = stack_lo[n];
        let hi = stack_hi[n];
        var hidden = true;
        var footprint = 0.0;
        for (var k = 0u; k < params.camera_count; k++) {
            *steps += 1u;
            let r = box_unseen(k, f, lo, hi, steps);
            footprint = max(footprint, r.footprint);
            if (!r.unseen) {
                hidden = false;
                break;
            }
        }
        if (*steps > OCCLUSION_BUDGET) {
            return true;
        }
        if (!hidden) {
            continue;
        }
        let size = hi - lo;
        if (params.camera_count == 1u || max(max(size.x, size.y), size.z) <= footprint || n + 2u > OCCLUSION_STACK) {
            return true;
        }
        var axis = vec3<f32>(0.0, 0.0, 1.0);
        if (size.x >= size.y && size.x >= size.z) {
            axis = vec3<f32>(1.0, 0.0, 0.0);
        } else if (size.y >= size.z) {
            axis = vec3<f32>(0.0, 1.0, 0.0);
        }
        let mid = (lo + hi) * 0.5;
        stack_lo[n] = lo;
        stack_hi[n] = hi - axis * (hi - mid);
        stack_lo[n + 1u] = lo + axis * (mid - lo);
        stack_hi[n + 1u] = hi;
        n += 2u;
    }
    return false;
}

// Pass 2 (with cameras only): whether the pose reaches unseen space, one invocation per pose.
@compute @workgroup_size(64)
fn occlusion(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    if (pose >= params.pose_count) {
        return;
    }
    var st = states[pose];
    if (st.hit != 0u) {
        return;
    }
    let f = poses[pose];
    var steps = 0u;
    var box_lo: array<vec3<f32>, OCCLUSION_BOXES>;
    var box_hi: array<vec3<f32>, OCCLUSION_BOXES>;
    var count = 0u;
    if (params.box_count == 0u) {
        let j = jaw_boxes();
        box_lo[0] = j[0];
        box_hi[0] = j[1];
        box_lo[1] = j[2];
        box_hi[1] = j[3];
        box_lo[2] = j[4];
        box_hi[2] = j[5];
        count = 3u;
    } else {
        for (var k = 0u; k < params.box_count; k++) {
            box_lo[k] = hand.boxes[k].aabb_lo.xyz;
            box_hi[k] = hand.boxes[k].aabb_hi.xyz;
        }
        count = params.box_count;
    }
    if (params.strict != 0u) {
        if (st.count == 0u) {
            box_lo[count] = vec3<f32>(-params.h, -params.half_finger_width, params.z0);
            box_hi[count] = vec3<f32>(params.h, params.half_finger_width, params.length);
            count += 1u;
        } else {
            let centre = vec3<f32>(0.0, 0.0, 0.5 * (params.z0 + params.length));
            var slack = 0.0;
            for (var k = 0u; k < params.camera_count; k++) {
                let o = apply(f, cameras[k].position);
                slack = max(slack, cameras[k].alpha * distance(o, centre));
            }
            let beyond = params.margin + slack;
            if (st.x_max + beyond < params.h) {
                box_lo[count] = vec3<f32>(st.x_max + beyond, -params.half_finger_width, params.z0);
                box_hi[count] = vec3<f32>(params.h, params.half_finger_width, params.length);
                count += 1u;
            }
            if (st.x_min - beyond > -params.h) {
                box_lo[count] = vec3<f32>(-params.h, -params.half_finger_width, params.z0);
                box_hi[count] = vec3<f32>(st.x_min - beyond, params.half_finger_width, params.length);
                count += 1u;
            }
        }
    }
    for (var b = 0u; b < count; b++) {
        if (box_occluded(f, box_lo[b], box_hi[b], &steps)) {
            st.occluded = 1u;
            break;
        }
    }
    states[pose] = st;
}

// Pass 3: the contact patches q_x ≥ x_max − δ and q_x ≤ x_min + δ of the closing region,
// walking the chunk's tree and skipping every node that cannot reach the closing region or
// lies between the two limits.
@compute @workgroup_size(64)
fn patches(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    if (pose >= params.pose_count) {
        return;
    }
    var st = states[pose];
    if (st.hit != 0u || st.occluded != 0u || st.count == 0u || chunk.block_end == chunk.block_begin || nodes[chunk.root].kind != KIND_OBJECT) {
        return;
    }
    let f = poses[pose];
    let lim1 = st.x_max - params.depth;
    let lim2 = st.x_min + params.depth;
    var i = chunk.root;
    let end = nodes[i].skip;
    while (i < end) {
        let node = nodes[i];
        st.nodes += 1u;
        let qc = apply(f, node.center);
        let r = node.radius;
        let skip = !sphere_touches_closing(qc, r) || (qc.x + r < lim1 && qc.x - r > lim2);
        if (!skip && node.blocks != 1u) {
            i += 1u;
            continue;
        }
        i = node.skip;
        if (skip) {
            continue;
        }
        st.patch_pairs += node.points;
        let base = (node.block - chunk.block_begin) * BLOCK;
        for (var j = 0u; j < node.points; j++) {
            let p = points[base + j].xyz;
            let q = apply(f, p);
            let inside = closing(q);
            let nn = normals[base + j].xyz;
            let nx = dot(f.c.xyz, nn);
            let one = inside && q.x >= lim1;
            let two = inside && q.x <= lim2;
            st.sum_p1 += select(vec3<f32>(0.0), p, one);
            st.sum_n1 += select(vec3<f32>(0.0), select(-nn, nn, nx >= 0.0), one);
            st.count1 += select(0u, 1u, one);
            st.sum_p2 += select(vec3<f32>(0.0), p, two);
            st.sum_n2 += select(vec3<f32>(0.0), select(-nn, nn, nx <= 0.0), two);
            st.count2 += select(0u, 1u, two);
        }
    }
    states[pose] = st;
}

// The angle between the line u and the normal line n (both unit) and its tangent, capped.
fn line_angle(u: vec3<f32>, n: vec3<f32>) -> vec2<f32> {
    let along = abs(dot(u, n));
    let across = length(cross(u, n));
    var tangent = MU_MIN_CAP;
    if (along * MU_MIN_CAP > across) {
        tangent = across / along;
    }
    return vec2<f32>(atan2(across, along), tangent);
}

// Rust twin: score::hold::Hold.
struct Hold {
    tau_g: f32,
    grip_ratio: f32,
    tip_depth: f32,
    opposition: f32,
    torque_ratio: f32,
    p_hold: f32,
}

// A model's probability for the features laid out as score::hold::MODEL_FEATURES.
fn hold_probability(x: array<f32, 9>) -> f32 {
    var features = x;
    var z = params.hold_bias;
    for (var k = 0u; k < params.hold_terms; k++) {
        let t = params.terms[k];
        let v = clamp(features[t.feature], t.lo, t.hi) + t.offset;
        var y = v;
        if (t.transform == TRANSFORM_LOG) {
            y = log(v);
        }
        z += t.weight * (y - t.mean) / t.scale;
    }
    return 1.0 / (1.0 + exp(-z));
}

// SPEC §16's holding features of an ok pose f, then p_hold.
fn holding(f: PoseFrame, p_i: vec3<f32>, n_i: vec3<f32>, p_j: vec3<f32>, n_j: vec3<f32>, mu_min: f32, fca: f32, sd: f32, width: f32) -> Hold {
    let u = normalize(p_j - p_i);
    let mid = 0.5 * (p_i + p_j);
    let tau_g = abs(dot(cross(params.com - mid, params.gravity), u));
    let tip_depth = max(params.tips - (dot(f.a.xyz, mid) - f.a.w), 0.0);
    var h = Hold(tau_g, params.grip_ratio, tip_depth, -dot(n_i, n_j), tau_g * params.torque_scale, 0.0);
    h.p_hold = hold_probability(array<f32, 9>(h.tau_g, h.grip_ratio, h.tip_depth, h.opposition, h.torque_ratio, mu_min, fca, sd, width));
    return h;
}

// SPEC §5 on the contacts p_i, n_i ("+") and p_j, n_j ("−") of the pose f, then §16's
// holding.
fn measures(f: PoseFrame, width: f32, p_i: vec3<f32>, n_i: vec3<f32>, p_j: vec3<f32>, n_j: vec3<f32>) -> PoseResult {
    let b = f.b.xyz;
    let line = p_j - p_i;
    let dist = length(line);
    let u = line / dist;
    let friction = params.friction;
    let a1 = line_angle(u, n_i);
    let a2 = line_angle(u, n_j);
    let theta = max(a1.x, a2.x);
    var fca = 0.0;
    if (theta < friction) {
        fca = (friction - theta) / friction;
    }
    let sd = length(cross(params.com - p_i, params.com - p_j)) / dist;
    let half_w = params.half_finger_width;
    var sdw = 0.0;
    if (sd <= half_w) {
        sdw = (half_w - sd) / half_w;
    }
    let half_l = params.half_feature;
    var sdl = 0.0;
    if (sd <= half_l) {
        sdl = (half_l - sd) / half_l;
    }
    let pao = min(abs(dot(b, params.peduncle)), 1.0);
    var q_fs = 0.0;
    if (fca > 0.0 && sdl > 0.0) {
        q_fs = 0.5 * fca + 0.5 * sdl;
    }
    var q_fsp = 0.0;
    if (sdw > 0.0 && fca > 0.0 && pao > 0.0) {
        q_fsp = (sdw + fca + pao) / 3.0;
    }
    var q_fw = 0.0;
    if (fca > 0.0 && sdw > 0.0) {
        q_fw = 0.5 * fca + 0.5 * sdw;
    }
    let fc = select(0.0, 1.0, theta <= friction);
    let mu_min = max(a1.y, a2.y);
    let h = holding(f, p_i, n_i, p_j, n_j, mu_min, fca, sd, width);
    return PoseResult(p_i, STATUS_OK, n_i, width, p_j, a1.x, n_j, a2.x, fca, sd, sdw, sdl, pao, q_fs, q_fsp, fc, mu_min, q_fw, 0.0, 0.0, 0.0, 0.0, 0.0, h.tau_g, h.grip_ratio, h.tip_depth, h.opposition, h.torque_ratio, h.p_hold, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
}

// Pass 4: status and measures, one invocation per pose.
@compute @workgroup_size(64)
fn finish(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    if (pose >= params.pose_count) {
        return;
    }
    let st = states[pose];
    var r = PoseResult(vec3<f32>(0.0), STATUS_EMPTY, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
    if (st.hit != 0u) {
        r.status = STATUS_COLLISION;
    } else if (st.occluded != 0u) {
        r.status = STATUS_OCCLUDED;
    } else if (st.count > 0u && st.count1 > 0u && st.count2 > 0u) {
        let p_i = st.sum_p1 / f32(st.count1);
        let p_j = st.sum_p2 / f32(st.count2);
        let l1 = length(st.sum_n1);
        let l2 = length(st.sum_n2);
        if (distance(p_i, p_j) < 1e-6 || l1 < 1e-12 || l2 < 1e-12) {
            r.status = STATUS_DEGENERATE;
        } else {
            r = measures(poses[pose], st.x_max - st.x_min, p_i, st.sum_n1 / l1, p_j, st.sum_n2 / l2);
        }
    }
    r.pairs = st.pairs;
    r.nodes = st.nodes;
    r.patch_pairs = st.patch_pairs;
    r.evaluations = 1u;
    results[pose] = r;
}

// Rust twin: score::robust::Accumulator. Running counts and means over a pose's samples.
struct Accumulator {
    n: u32,
    ok: u32,
    fc: u32,
    fca: f32,
    q_fs: f32,
    q_fsp: f32,
}

// Adds one sample's result; the means run (m += (x - m) / n).
fn accumulate(acc: Accumulator, r: PoseResult, reachable: bool) -> Accumulator {
    var a = acc;
    let ok = reachable && r.status == STATUS_OK;
    var fca = 0.0;
    var q_fs = 0.0;
    var q_fsp = 0.0;
    if (ok) {
        a.ok += 1u;
        if (r.fc == 1.0) {
            a.fc += 1u;
        }
        fca = r.fca;
        q_fs = r.q_fs;
        q_fsp = r.q_fsp;
    }
    a.n += 1u;
    let k = f32(a.n);
    a.fca += (fca - a.fca) / k;
    a.q_fs += (q_fs - a.q_fs) / k;
    a.q_fsp += (q_fsp - a.q_fsp) / k;
    return a;
}

// Rust twin: score::robust::Robust.
struct Robust {
    p_ok: f32,
    p_fc: f32,
    fca_mean: f32,
    q_fs_mean: f32,
    q_fsp_mean: f32,
}

// The robust measures of `samples` accumulated samples.
fn robust_mean(acc: Accumulator, samples: u32) -> Robust {
    let s = f32(max(samples, 1u));
    return Robust(f32(acc.ok) / s, f32(acc.fc) / s, acc.fca, acc.q_fs, acc.q_fsp);
}

// a + b, or the largest u32 when that overflows (work counts of one pose and its samples).
fn add_saturating(a: u32, b: u32) -> u32 {
    let s = a + b;
    return select(s, NONE, s < a);
}

// Pass 5 (with pose noise only): SPEC §11's means over each pose's samples, written into the
// pose's own slot. A batch of P poses holds the poses in slots 0..P, then pose p's samples in
// slots P + p·S .. P + (p + 1)·S.
@compute @workgroup_size(64)
fn reduce(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    let samples = params.samples;
    let nominal = params.pose_count / (samples + 1u);
    if (pose >= nominal) {
        return;
    }
    var acc = Accumulator(0u, 0u, 0u, 0.0, 0.0, 0.0);
    var own = results[pose];
    for (var j = 0u; j < samples; j++) {
        let slot = nominal + pose * samples + j;
        let r = results[slot];
        acc = accumulate(acc, r, reach[slot] != 0u);
        own.pairs = add_saturating(own.pairs, r.pairs);
        own.nodes = add_saturating(own.nodes, r.nodes);
        own.patch_pairs = add_saturating(own.patch_pairs, r.patch_pairs);
        own.evaluations += 1u;
    }
    results[pose].pairs = own.pairs;
    results[pose].nodes = own.nodes;
    results[pose].patch_pairs = own.patch_pairs;
    results[pose].evaluations = own.evaluations;
    let m = robust_mean(acc, samples);
    results[pose].p_ok = m.p_ok;
    results[pose].p_fc = m.p_fc;
    results[pose].fca_mean = m.fca_mean;
    results[pose].q_fs_mean = m.q_fs_mean;
    results[pose].q_fsp_mean = m.q_fsp_mean;
}
