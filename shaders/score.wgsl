// graspmap's GPU scorer: SPEC §4–5 with one invocation per pose.
//
// CPU twin: src/score/cpu.rs (passes) and src/score/measures.rs (measures), with the same
// names: apply, sphere_touches, closing, collides, extremes, patches, finish, line_angle,
// measures. The points arrive in blocks of at most BLOCK points (BLOCK slots each, padded),
// with bounding spheres; a pose skips every block whose sphere cannot touch the gripper.
// The blocks are split into chunks (one dispatch each, at most 256 blocks by default) and
// partial results are carried across chunks in `states`, so that no invocation loops more
// than 256 × 33 = 8 448 times in a dispatch (Mesa's llvmpipe silently stops an invocation after
// 65 535 loop iterations) and no binding outgrows its limit.

const BLOCK: u32 = 32u;
const FAR: f32 = 3.0e38;
const MU_MIN_CAP: f32 = 1.0e6;

const STATUS_OK: u32 = 0u;
const STATUS_COLLISION: u32 = 1u;
const STATUS_EMPTY: u32 = 2u;
const STATUS_DEGENERATE: u32 = 3u;

const KIND_OBJECT: u32 = 0u;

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
}

// Rust twin: score::gpu::GpuChunk.
struct Chunk {
    block_begin: u32,
    block_end: u32,
    first: u32,
    _pad: u32,
}

// Rust twin: score::gpu::GpuBlock.
struct Block {
    center: vec3<f32>,
    radius: f32,
    len: u32,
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
    _pad0: u32,
    sum_p2: vec3<f32>,
    count2: u32,
    sum_n2: vec3<f32>,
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
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> blocks: array<Block>;
@group(0) @binding(2) var<storage, read> poses: array<PoseFrame>;
@group(0) @binding(3) var<storage, read_write> states: array<State>;
@group(0) @binding(4) var<storage, read_write> results: array<PoseResult>;
@group(1) @binding(0) var<uniform> chunk: Chunk;
@group(1) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(1) @binding(2) var<storage, read> normals: array<vec4<f32>>;

fn apply(f: PoseFrame, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(f.c.xyz, p) - f.c.w, dot(f.b.xyz, p) - f.b.w, dot(f.a.xyz, p) - f.a.w);
}

fn sphere_touches(q: vec3<f32>, r: f32) -> bool {
    let x = abs(q.x) - r <= params.outer;
    let fingers = x && abs(q.y) - r <= params.half_finger_width && q.z + r >= 0.0 && q.z - r <= params.length;
    let palm = x && abs(q.y) - r <= params.half_palm_width && q.z + r >= -params.palm_depth && q.z - r < 0.0;
    return fingers || palm;
}

fn closing(q: vec3<f32>) -> bool {
    return q.z >= 0.0 && q.z <= params.length && abs(q.y) <= params.half_finger_width && abs(q.x) < params.h;
}

fn collides(q: vec3<f32>) -> bool {
    let ax = abs(q.x);
    let ay = abs(q.y);
    let finger = q.z >= 0.0 && q.z <= params.length && ay <= params.half_finger_width && ax >= params.h && ax <= params.outer;
    let palm = q.z >= -params.palm_depth && q.z < 0.0 && ay <= params.half_palm_width && ax <= params.outer;
    return finger || palm;
}

// A fresh state, before the first chunk.
fn reset() -> State {
    return State(0u, 0u, -FAR, FAR, vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u);
}

// Pass 1: collisions (object and obstacles) and the closing region's count and x range.
// Stops at the first block with a collision.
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
    }
    for (var b = chunk.block_begin; b < chunk.block_end && st.hit == 0u; b++) {
        let blk = blocks[b];
        if (!sphere_touches(apply(f, blk.center), blk.radius)) {
            continue;
        }
        let base = (b - chunk.block_begin) * BLOCK;
        for (var j = 0u; j < blk.len; j++) {
            let q = apply(f, points[base + j].xyz);
            if (collides(q)) {
                st.hit = 1u;
            }
            if (blk.kind == KIND_OBJECT && closing(q)) {
                st.count += 1u;
                st.x_max = max(st.x_max, q.x);
                st.x_min = min(st.x_min, q.x);
            }
        }
    }
    states[pose] = st;
}

// Pass 2: the contact patches q_x ≥ x_max − δ and q_x ≤ x_min + δ of the closing region.
@compute @workgroup_size(64)
fn patches(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    if (pose >= params.pose_count) {
        return;
    }
    var st = states[pose];
    if (st.hit != 0u || st.count == 0u) {
        return;
    }
    let f = poses[pose];
    let lim1 = st.x_max - params.depth;
    let lim2 = st.x_min + params.depth;
    for (var b = chunk.block_begin; b < chunk.block_end; b++) {
        let blk = blocks[b];
        let qc = apply(f, blk.center);
        let r = blk.radius;
        if (blk.kind != KIND_OBJECT || !sphere_touches(qc, r) || (qc.x + r < lim1 && qc.x - r > lim2)) {
            continue;
        }
        let base = (b - chunk.block_begin) * BLOCK;
        for (var j = 0u; j < blk.len; j++) {
            let p = points[base + j].xyz;
            let q = apply(f, p);
            if (!closing(q)) {
                continue;
            }
            let n = normals[base + j].xyz;
            let nx = dot(f.c.xyz, n);
            if (q.x >= lim1) {
                st.sum_p1 += p;
                st.sum_n1 += select(-n, n, nx >= 0.0);
                st.count1 += 1u;
            }
            if (q.x <= lim2) {
                st.sum_p2 += p;
                st.sum_n2 += select(-n, n, nx <= 0.0);
                st.count2 += 1u;
            }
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

// SPEC §5 on the contacts p_i, n_i ("+") and p_j, n_j ("−") of a pose with y axis b.
fn measures(b: vec3<f32>, width: f32, p_i: vec3<f32>, n_i: vec3<f32>, p_j: vec3<f32>, n_j: vec3<f32>) -> PoseResult {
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
    return PoseResult(p_i, STATUS_OK, n_i, width, p_j, a1.x, n_j, a2.x, fca, sd, sdw, sdl, pao, q_fs, q_fsp, fc, max(a1.y, a2.y), q_fw, 0u, 0u);
}

// Pass 3: status and measures, one invocation per pose.
@compute @workgroup_size(64)
fn finish(@builtin(global_invocation_id) gid: vec3<u32>) {
    let pose = gid.x;
    if (pose >= params.pose_count) {
        return;
    }
    let st = states[pose];
    var r = PoseResult(vec3<f32>(0.0), STATUS_EMPTY, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0u, 0u);
    if (st.hit != 0u) {
        r.status = STATUS_COLLISION;
    } else if (st.count > 0u && st.count1 > 0u && st.count2 > 0u) {
        let p_i = st.sum_p1 / f32(st.count1);
        let p_j = st.sum_p2 / f32(st.count2);
        let l1 = length(st.sum_n1);
        let l2 = length(st.sum_n2);
        if (distance(p_i, p_j) < 1e-6 || l1 < 1e-12 || l2 < 1e-12) {
            r.status = STATUS_DEGENERATE;
        } else {
            r = measures(poses[pose].b.xyz, st.x_max - st.x_min, p_i, st.sum_n1 / l1, p_j, st.sum_n2 / l2);
        }
    }
    results[pose] = r;
}
