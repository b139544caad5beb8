//! One conformance suite, written once and stamped out per backend: the CPU scorer, the
//! WGSL scorer with default sizes, and the WGSL scorer with tiny chunks and batches (so
//! that every case also runs through the multi-chunk, multi-batch path).
//!
//! GPU tests print a loud SKIP when no adapter exists, and fail when
//! `GRASPMAP_REQUIRE_GPU=1`.

mod common;

use glam::{Quat, Vec3};
use graspmap::cloud::generate::{generate, Shape};
use graspmap::gpu::AdapterFilter;
use graspmap::score::cpu::{self, Regions, Transform};
use graspmap::score::gpu::GpuScorer;
use graspmap::score::robust::{Noise, PoseNoise};
use graspmap::score::{score_cpu, Scene};
use graspmap::{Inputs, Pose, PoseResult, ScoreParams, Status};

/// A way to score poses; `None` from `open` means the backend is absent here.
trait Backend {
    fn open() -> Option<Self>
    where
        Self: Sized;
    fn score(&mut self, scene: &Scene, params: &ScoreParams, poses: &[Pose]) -> Vec<PoseResult> {
        self.score_noisy(scene, params, poses, None)
    }
    /// Blocks per tree of the hierarchy the backend walks.
    fn chunk(&self) -> u32 {
        graspmap::score::scene::DEFAULT_CHUNK_BLOCKS
    }
    /// Scores `poses` and, with `noise`, their samples (SPEC §11).
    fn score_noisy(
        &mut self,
        scene: &Scene,
        params: &ScoreParams,
        poses: &[Pose],
        noise: Option<&Noise>,
    ) -> Vec<PoseResult>;
}

struct Cpu;

impl Backend for Cpu {
    fn open() -> Option<Self> {
        Some(Cpu)
    }
    fn score_noisy(
        &mut self,
        scene: &Scene,
        params: &ScoreParams,
        poses: &[Pose],
        noise: Option<&Noise>,
    ) -> Vec<PoseResult> {
        score_cpu(scene, params, poses, noise, &|_| {})
    }
}

fn open_gpu(chunk_blocks: u32, batch: u32) -> Option<GpuScorer> {
    if !common::gpu_or_skip("the GPU conformance test") {
        return None;
    }
    // An adapter exists: a scorer that cannot start (a shader error, say) is a failure.
    Some(
        GpuScorer::with_sizes(AdapterFilter::Any, None, chunk_blocks, batch)
            .expect("the GPU scorer starts"),
    )
}

/// The WGSL scorer with `CHUNK` blocks per dispatch and batches of `BATCH` slots.
struct Gpu<const CHUNK: u32, const BATCH: u32>(GpuScorer);

impl<const CHUNK: u32, const BATCH: u32> Backend for Gpu<CHUNK, BATCH> {
    fn open() -> Option<Self> {
        open_gpu(CHUNK, BATCH).map(Gpu)
    }
    fn chunk(&self) -> u32 {
        CHUNK
    }
    fn score_noisy(
        &mut self,
        scene: &Scene,
        params: &ScoreParams,
        poses: &[Pose],
        noise: Option<&Noise>,
    ) -> Vec<PoseResult> {
        self.0.set_scene(scene, params).expect("scene uploads");
        self.0.score(poses, noise, &|_| {}).expect("GPU scores")
    }
}

/// Default sizes.
type GpuDefault = Gpu<
    { graspmap::score::gpu::DEFAULT_CHUNK_BLOCKS },
    { graspmap::score::gpu::DEFAULT_BATCH_POSES },
>;
/// Tiny chunks and batches: every case also runs through many dispatches and batches.
type GpuTinyChunks = Gpu<3, 97>;

/// Whether some point of the pose lies within `eps` of a region or patch boundary, where
/// f32 rounding may legitimately decide a status or a patch either way.
fn near_boundary(scene: &Scene, params: &ScoreParams, pose: &Pose, eps: f32) -> bool {
    let r = Regions::new(params);
    let t = Transform::new(&pose.frame());
    let ex = cpu::extremes(scene, &r, &t);
    (0..scene.total_points()).any(|i| {
        let q = t.apply(scene.x[i], scene.y[i], scene.z[i]);
        let (ax, ay) = (q.x.abs(), q.y.abs());
        let planes = [
            q.z,
            q.z - r.length,
            q.z + r.palm_depth,
            ay - r.half_finger_width,
            ay - r.half_palm_width,
            ax - r.h,
            ax - r.outer,
            q.x - (ex.x_max - params.contact_depth),
            q.x - (ex.x_min + params.contact_depth),
            q.z - r.z0,
        ];
        // A box gripper's faces, in each box's own frame.
        let faces = r.solid.is_some_and(|solid| {
            solid.boxes.iter().any(|b| {
                let u = cpu::box_coordinates(b, q);
                [
                    u.x - b.x[3],
                    u.x - b.hi[0],
                    u.y - b.y[3],
                    u.y - b.hi[1],
                    u.z - b.z[3],
                    u.z - b.hi[2],
                ]
                .iter()
                .any(|d| d.abs() < eps)
            })
        });
        faces || planes.iter().any(|d| d.abs() < eps)
    })
}

/// A scorer without any culling, the reference of [`check`]: every point of the scene is
/// classified for every pose in point order (no blocks, no hierarchy, no skipping), then the
/// CPU's occlusion test and `finish`.
fn brute_force(scene: &Scene, params: &ScoreParams, poses: &[Pose]) -> Vec<PoseResult> {
    let r = Regions::new(params);
    let object = scene.normals.len();
    poses
        .iter()
        .map(|pose| {
            let frame = pose.frame();
            let t = Transform::new(&frame);
            let q = |i: usize| t.apply(scene.x[i], scene.y[i], scene.z[i]);
            let mut ex = cpu::Extremes::new();
            for i in 0..scene.total_points() {
                let q = q(i);
                ex.collision |= r.collides(q);
                if i < object && r.closing(q) {
                    ex.count += 1;
                    ex.x_max = ex.x_max.max(q.x);
                    ex.x_min = ex.x_min.min(q.x);
                }
            }
            let occluded = !ex.collision && cpu::occlusion(&scene.views, &r, &t, &ex);
            let mut p = cpu::Patches::default();
            if !ex.collision && !occluded {
                let (lim1, lim2) = (
                    ex.x_max - params.contact_depth,
                    ex.x_min + params.contact_depth,
                );
                for i in (0..object).filter(|&i| r.closing(q(i))) {
                    let (x, n) = (q(i).x, scene.normals[i]);
                    let nx = frame.c.dot(n);
                    if x >= lim1 {
                        p.sum_p1 += scene.point(i);
                        p.sum_n1 += if nx >= 0.0 { n } else { -n };
                        p.count1 += 1;
                    }
                    if x <= lim2 {
                        p.sum_p2 += scene.point(i);
                        p.sum_n2 += if nx <= 0.0 { n } else { -n };
                        p.count2 += 1;
                    }
                }
            }
            cpu::finish(params, &frame, &ex, occluded, &p)
        })
        .collect()
}

/// The backend's results against the scorer without culling ([`brute_force`]): identical
/// statuses but for rare boundary poses, every measure within 1e-4 (SD and the contacts
/// within 1e-4 m); every value in range, never NaN; and its work counts consistent (no more
/// pairs examined than the pose has points).
fn check(
    name: &str,
    scene: &Scene,
    params: &ScoreParams,
    poses: &[Pose],
    got: &[PoseResult],
) -> [usize; 6] {
    let reference = brute_force(scene, params, poses);
    assert_eq!(got.len(), reference.len(), "{name}: result count");
    for (i, g) in got.iter().enumerate() {
        let e = g.work.evaluations;
        assert!(
            e >= 1
                && g.work.pairs <= e * scene.total_points() as u64
                && g.work.patch_pairs <= e * scene.normals.len() as u64,
            "{name}: pose {i}: {:?} with {} points",
            g.work,
            scene.total_points()
        );
    }
    let mut boundary = 0;
    let mut counts = [0usize; 6];
    for (i, (g, c)) in got.iter().zip(&reference).enumerate() {
        counts[Status::ALL.iter().position(|s| *s == g.status).unwrap()] += 1;
        for v in [
            g.width, g.theta1, g.theta2, g.fca, g.sd, g.sdw, g.sdl, g.pao, g.q_fs, g.q_fsp, g.fc,
            g.mu_min,
        ] {
            assert!(v.is_finite() && v >= 0.0, "{name}: pose {i}: {g:?}");
        }
        for v in [
            g.fca,
            g.sdw,
            g.sdl,
            g.pao,
            g.q_fs,
            g.q_fsp,
            g.fc,
            g.q_fw,
            g.hold.p_hold,
        ] {
            assert!(v <= 1.0, "{name}: pose {i}: {g:?}");
        }
        let h = &g.hold;
        for v in [h.tau_g, h.grip_ratio, h.tip_depth, h.torque_ratio, h.p_hold] {
            assert!(v.is_finite() && v >= 0.0, "{name}: pose {i}: {g:?}");
        }
        assert!(h.opposition.abs() <= 1.0 + 1e-6, "{name}: pose {i}: {g:?}");
        let relative = |a: f32, b: f32| (a - b).abs() <= 1e-4 * b.abs().max(1.0);
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-4;
        let same = g.status == c.status
            && [
                (g.width, c.width),
                (g.theta1, c.theta1),
                (g.theta2, c.theta2),
                (g.fca, c.fca),
                (g.sd, c.sd),
                (g.sdw, c.sdw),
                (g.sdl, c.sdl),
                (g.pao, c.pao),
                (g.q_fs, c.q_fs),
                (g.q_fsp, c.q_fsp),
                (g.fc, c.fc),
                (g.q_fw, c.q_fw),
            ]
            .iter()
            .all(|(a, b)| close(*a, *b))
            && (g.mu_min - c.mu_min).abs() <= 1e-4 * c.mu_min.max(1.0)
            && [
                (g.hold.tau_g, c.hold.tau_g),
                (g.hold.tip_depth, c.hold.tip_depth),
                (g.hold.opposition, c.hold.opposition),
                (g.hold.p_hold, c.hold.p_hold),
            ]
            .iter()
            .all(|(a, b)| close(*a, *b))
            && relative(g.hold.grip_ratio, c.hold.grip_ratio)
            && relative(g.hold.torque_ratio, c.hold.torque_ratio)
            && [(g.p1, c.p1), (g.p2, c.p2), (g.n1, c.n1), (g.n2, c.n2)]
                .iter()
                .all(|(a, b)| (*a - *b).abs().max_element() <= 1e-4);
        if !same {
            assert!(
                near_boundary(scene, params, &poses[i], 1e-6)
                    || near_occlusion_boundary(scene, params, &poses[i]),
                "{name}: pose {i} differs away from any boundary:\n got {g:?}\n cpu {c:?}"
            );
            boundary += 1;
        }
    }
    assert!(
        boundary * 1000 <= poses.len().max(1000),
        "{name}: {boundary} boundary poses of {} is not rare",
        poses.len()
    );
    if boundary > 0 {
        eprintln!(
            "{name}: {boundary} of {} poses differ at a region or patch boundary",
            poses.len()
        );
    }
    counts
}

/// Whether the pose's occlusion flips when the margin moves by 10 µm: f32 rounding of the
/// depth comparison may then decide it either way.
fn near_occlusion_boundary(scene: &Scene, params: &ScoreParams, pose: &Pose) -> bool {
    if scene.views.cameras.is_empty() {
        return false;
    }
    let statuses: Vec<Status> = [-1e-5f32, 1e-5]
        .iter()
        .map(|d| {
            let mut s = scene.clone();
            s.views.margin = (s.views.margin + d).max(0.0);
            cpu::score_pose(&s, params, &pose.frame()).status
        })
        .collect();
    statuses[0] != statuses[1]
}

use common::grid;

fn random_unit_quat(rng: &mut u64) -> Quat {
    let mut next = || {
        *rng ^= *rng << 13;
        *rng ^= *rng >> 7;
        *rng ^= *rng << 17;
        (*rng >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
    };
    let q = Quat::from_xyzw(next(), next(), next(), next()).normalize();
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

fn seeded_random<B: Backend>(b: &mut B) {
    for seed in 1..=3u64 {
        let mut rng = seed * 0x9E37_79B9;
        let (mut points, mut normals) = generate(Shape::Apple, 3000, 0.001, seed);
        let (box_points, box_normals) =
            generate(Shape::Box(Vec3::new(0.03, 0.05, 0.02)), 1500, 0.0, 0);
        points.extend(box_points.iter().map(|p| *p + Vec3::new(0.03, 0.0, 0.0)));
        normals.extend(box_normals);
        // Random normals on a tenth of the points: the patch flip must cope.
        for n in normals.iter_mut().step_by(10) {
            *n = random_unit_quat(&mut rng) * Vec3::X;
        }
        let scene = Scene::new(&points, &normals, &[]);
        let params = common::params(0.09, 0.001 * seed as f32);
        let poses: Vec<Pose> = (0..2000)
            .map(|_| {
                let q = random_unit_quat(&mut rng);
                let a = q * Vec3::Z;
                let offset = (random_unit_quat(&mut rng) * Vec3::X) * 0.01;
                Pose {
                    origin: -a * (0.02 + 0.04 * (q.x.abs())) + offset,
                    rotation: q,
                }
            })
            .collect();
        let counts = check(
            "seeded random",
            &scene,
            &params,
            &poses,
            &b.score(&scene, &params, &poses),
        );
        assert!(
            counts[0] > 100 && counts[1] > 100,
            "seed {seed}: ok and collision both common: {counts:?}"
        );
    }
}

fn ycb<B: Backend>(b: &mut B) {
    for name in ["013_apple.ply", "077_rubiks_cube.ply"] {
        let Some(path) = common::ycb(name) else {
            return;
        };
        let mut inputs = Inputs::new(&path);
        inputs.load.sample = Some(20_000);
        let prepared = graspmap::prepare(&inputs).unwrap();
        let poses = grid(prepared.params.com, prepared.default_radius(), 1024, 4);
        let counts = check(
            name,
            &prepared.scene,
            &prepared.params,
            &poses,
            &b.score(&prepared.scene, &prepared.params, &poses),
        );
        assert!(counts[0] > poses.len() / 2, "{name}: {counts:?}");
    }
}

fn over_100k_points<B: Backend>(b: &mut B) {
    let (points, normals) = common::sphere(120_000, 0.035);
    let scene = Scene::new(&points, &normals, &[]);
    let params = common::params(0.07, 0.0005);
    let poses = grid(Vec3::ZERO, 0.04, 128, 2);
    let got = b.score(&scene, &params, &poses);
    let counts = check("120 000 points", &scene, &params, &poses, &got);
    assert_eq!(counts[0], poses.len(), "every pose about a sphere is ok");
    // On a sphere every ok pose's contact line passes near the centre: a truncated point
    // loop would miss the far side and put it elsewhere.
    assert!(
        got.iter()
            .all(|r| r.sd < 0.002 && (r.width - 0.07).abs() < 0.001),
        "{:?}",
        got.iter().map(|r| r.width).fold(0.0, f32::max)
    );
}

/// The longest walk a dispatch can take: every point of a full GPU tree (1 024 blocks of 32)
/// lies in the closing region on the plane x = 0, so no node can be skipped (the extremes
/// are 0 and 0) and every pose examines all 32 768 points. A walk cut short by llvmpipe's
/// loop limit would examine fewer and could miss the far points that make the patches.
fn longest_walk<B: Backend>(b: &mut B) {
    let (ny, nz) = (128, 256);
    let points: Vec<Vec3> = (0..ny * nz)
        .map(|k| {
            let (i, j) = (k % ny, k / ny);
            Vec3::new(
                0.0,
                -0.009 + 0.018 * i as f32 / (ny - 1) as f32,
                0.001 + 0.050 * j as f32 / (nz - 1) as f32,
            )
        })
        .collect();
    let normals: Vec<Vec3> = (0..points.len())
        .map(|k| if k % 2 == 0 { Vec3::X } else { -Vec3::X })
        .collect();
    let scene = Scene::new(&points, &normals, &[]);
    assert_eq!(
        scene.object.len() as u32,
        graspmap::score::scene::DEFAULT_CHUNK_BLOCKS,
        "one full GPU tree"
    );
    let params = common::params(0.1, 0.001);
    let poses: Vec<Pose> = (0..64)
        .map(|k| Pose {
            origin: Vec3::new(0.0, 0.0, -0.0001 * k as f32),
            rotation: Quat::IDENTITY,
        })
        .collect();
    let got = b.score(&scene, &params, &poses);
    let counts = check("longest walk", &scene, &params, &poses, &got);
    assert_eq!(
        counts[3],
        poses.len(),
        "both patches are the whole plane: {counts:?}"
    );
    for r in &got {
        assert_eq!(r.work.pairs, points.len() as u64, "{:?}", r.work);
    }
}

/// The longest walk of a box gripper: the plane of [`longest_walk`] with 48 thin boxes
/// beside it (16 palm slabs, 16 finger slabs and their mirror images), each within reach of
/// every leaf's sphere and none holding a point, so every point of every leaf is tested
/// against every box: a chunk too large for llvmpipe's loop limit would examine fewer points.
fn longest_box_walk<B: Backend>(b: &mut B) {
    let (ny, nz) = (128, 256);
    let points: Vec<Vec3> = (0..ny * nz)
        .map(|k| {
            let (i, j) = (k % ny, k / ny);
            Vec3::new(
                0.0,
                -0.009 + 0.018 * i as f32 / (ny - 1) as f32,
                0.001 + 0.050 * j as f32 / (nz - 1) as f32,
            )
        })
        .collect();
    let normals: Vec<Vec3> = (0..points.len())
        .map(|k| if k % 2 == 0 { Vec3::X } else { -Vec3::X })
        .collect();
    let scene = Scene::new(&points, &normals, &[]);
    let slab = |x: f32, k: usize| graspmap::gripper::GripperBox {
        center: [x + 0.0001 * k as f32, 0.0, 0.026],
        size: [0.0005, 0.03, 0.06],
        rpy: [0.0; 3],
    };
    let boxes = graspmap::gripper::Boxes {
        pad: graspmap::gripper::Pad {
            opening: 0.001,
            width: 0.02,
            length: 0.06,
            z0: 0.0,
        },
        palm: (0..16).map(|k| slab(0.0009, k)).collect(),
        finger: (0..16).map(|k| slab(0.0009, k)).collect(),
    };
    let mut params = common::params(0.1, 0.001);
    params.gripper = graspmap::Gripper::from_boxes(boxes, None).unwrap();
    assert_eq!(params.gripper.solid().unwrap().boxes.len(), 48);
    let poses: Vec<Pose> = (0..64)
        .map(|k| Pose {
            origin: Vec3::new(0.0, 0.0, -0.0001 * k as f32),
            rotation: Quat::IDENTITY,
        })
        .collect();
    let got = b.score(&scene, &params, &poses);
    let counts = check("longest box walk", &scene, &params, &poses, &got);
    assert_eq!(counts[1], 0, "no point is in a box: {counts:?}");
    for r in &got {
        assert_eq!(r.work.pairs, points.len() as u64, "{:?}", r.work);
    }
}

fn all_collision_and_all_empty<B: Backend>(b: &mut B) {
    let (points, normals) = generate(Shape::Box(Vec3::splat(0.2)), 20_000, 0.0, 0);
    let scene = Scene::new(&points, &normals, &[]);
    let params = common::params(0.35, 0.001);
    let inside = grid(Vec3::ZERO, 0.11, 256, 4);
    let got = b.score(&scene, &params, &inside);
    let counts = check("all collision", &scene, &params, &inside, &got);
    assert_eq!(counts[1], inside.len(), "{counts:?}");
    // A dense all-collision map stops at the first colliding block: far fewer pairs than
    // the cloud's, and no patch work at all.
    let work = graspmap::score::Work::total(&got);
    let total = inside.len() as u64 * points.len() as u64;
    assert!(work.pairs * 10 < total, "{work:?} of {total}");
    assert_eq!(work.patch_pairs, 0, "{work:?}");
    let far = grid(Vec3::ZERO, 1.0, 256, 4);
    let got = b.score(&scene, &params, &far);
    let counts = check("all empty", &scene, &params, &far, &got);
    assert_eq!(counts[2], far.len(), "{counts:?}");
    // Far from the cloud, a pose tests a few nodes near each tree's root and examines no
    // point.
    let work = graspmap::score::Work::total(&got);
    assert_eq!((work.pairs, work.patch_pairs), (0, 0), "{work:?}");
    let trees = scene.forest(b.chunk()).trees.len() as u64;
    assert!(work.nodes <= far.len() as u64 * trees * 3, "{work:?}");
}

fn obstacles<B: Backend>(b: &mut B) {
    // A table 4 mm under the apple's lowest point.
    let (points, normals, table) = common::apple_on_table(5000, 60, 0.005);
    let scene = Scene::new(&points, &normals, &table);
    let params = common::params(0.08, 0.001);
    let poses = grid(Vec3::ZERO, 0.043, 512, 4);
    let got = b.score(&scene, &params, &poses);
    check("obstacles", &scene, &params, &poses, &got);
    for (pose, r) in poses.iter().zip(&got) {
        // From below, the palm (30 mm behind the wrist at 43 mm) reaches through the table.
        if pose.frame().a.z > 0.7 {
            assert_eq!(
                r.status,
                Status::Collision,
                "a pose approaching from below hits the table"
            );
        }
    }
    // Obstacles only ever add collisions: every other pose scores as without the table.
    let bare = Scene::new(&points, &normals, &[]);
    let without = score_cpu(&bare, &params, &poses, None, &|_| {});
    let mut unchanged = 0;
    for (with, without) in got.iter().zip(&without) {
        if with.status != Status::Collision {
            assert!((with.fca - without.fca).abs() < 1e-4 && with.status == without.status);
            unchanged += 1;
        }
    }
    // The upper hemisphere, minus the rolls whose lower finger reaches the table.
    assert!(
        unchanged > poses.len() / 8,
        "{unchanged} poses clear of the table"
    );
}

/// Single views of the generated apple scanned from one camera, two cameras, and strict.
fn single_view<B: Backend>(b: &mut B) {
    use graspmap::cloud::generate::mesh;
    use graspmap::cloud::scan::{scan_mesh, ScanCamera};
    let (vertices, faces) = mesh(Shape::Apple);
    let cams = [Vec3::new(0.6, 0.0, 0.1), Vec3::new(-0.3, -0.5, -0.2)];
    let mut points = Vec::new();
    let mut normals = Vec::new();
    for &cam in &cams {
        let (p, n) = scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
        points.extend(p);
        normals.extend(n);
    }
    let params = common::params(0.08, 0.001);
    let spacing = graspmap::cloud::median_spacing(&points);
    for (cameras, strict) in [(&cams[..1], false), (&cams[..], false), (&cams[..], true)] {
        let mut scene = Scene::new(&points, &normals, &[]);
        let alphas: Vec<f32> = cameras
            .iter()
            .map(|&c| graspmap::views::depth::default_pixel(&points, spacing, c))
            .collect();
        scene.views =
            graspmap::views::Views::build(&points, cameras, &alphas, Vec3::ZERO, 0.002, strict)
                .unwrap();
        let poses = grid(Vec3::ZERO, 0.045, 1024, 4);
        let name = format!("single view, {} camera(s), strict {strict}", cameras.len());
        let counts = check(
            &name,
            &scene,
            &params,
            &poses,
            &b.score(&scene, &params, &poses),
        );
        let occluded = Status::ALL
            .iter()
            .position(|s| *s == Status::Occluded)
            .unwrap();
        assert!(
            counts[0] > 50 && counts[occluded] > 100,
            "{name}: ok and occluded both common: {counts:?}"
        );
    }
}

/// A single view completed (SPEC §10, `--complete box`): the generated box standing on its
/// table, seen by one camera, its unseen sides predicted and seen by virtual cameras;
/// the predicted points and the extra depth images score alike on every backend.
fn completed_view<B: Backend>(b: &mut B) {
    use graspmap::cloud::generate::mesh;
    use graspmap::cloud::scan::{scan_mesh, ScanCamera};
    let (vertices, faces) = mesh(Shape::Box(Vec3::new(0.06, 0.04, 0.1)));
    let cam = Vec3::new(0.4, 0.25, 0.3);
    let (points, normals) =
        scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
    let cloud = graspmap::cloud::from_raw(
        std::path::Path::new("box view"),
        graspmap::cloud::RawCloud {
            positions: points,
            normals: Some(normals),
            faces: Vec::new(),
            colors: None,
            viewpoint: Some(cam),
            labels: None,
        },
        &graspmap::cloud::LoadOptions::default(),
    )
    .unwrap();
    let mut inputs = Inputs::new("box view");
    inputs.cameras = vec![graspmap::map::pipeline::CameraSource::At(cam)];
    inputs.plane = Some(graspmap::cloud::plane::Plane::new(Vec3::Z, 0.05).unwrap());
    inputs.complete = Some(graspmap::views::complete::Completion::Box);
    let prepared = graspmap::map::pipeline::prepare_cloud(&inputs, cloud).unwrap();
    assert_eq!(
        prepared.scene.views.cameras.len(),
        3,
        "the camera and its virtual ones, one facing each side it did not see"
    );
    // The brute-force twin knows no support plane: the table is tested in `obstacles`.
    let mut scene = prepared.scene.clone();
    scene.plane = None;
    let poses = grid(prepared.params.com, 0.075, 1024, 4);
    let counts = check(
        "completed box view",
        &scene,
        &prepared.params,
        &poses,
        &b.score(&scene, &prepared.params, &poses),
    );
    assert!(counts[0] > 100, "ok poses common: {counts:?}");
}

/// The backend's robust measures against the CPU twin on the same samples: identical but
/// where some sample of the pose lies on a boundary (as `check` allows for a pose), and then
/// rarely; the poses' own results pass `check`.
fn check_robust(
    name: &str,
    scene: &Scene,
    params: &ScoreParams,
    poses: &[Pose],
    noise: &Noise,
    got: &[PoseResult],
) -> usize {
    check(name, scene, params, poses, got);
    let reference = score_cpu(scene, params, poses, Some(noise), &|_| {});
    let mut boundary = 0;
    for (i, (g, c)) in got.iter().zip(&reference).enumerate() {
        let (a, b) = (g.robust, c.robust);
        let same = a.p_ok == b.p_ok
            && a.p_fc == b.p_fc
            && [
                (a.fca_mean, b.fca_mean),
                (a.q_fs_mean, b.q_fs_mean),
                (a.q_fsp_mean, b.q_fsp_mean),
            ]
            .iter()
            .all(|(x, y)| (x - y).abs() <= 1e-4);
        if !same {
            let on_boundary = noise.perturbations.iter().any(|p| {
                let sample = p.apply(&poses[i]);
                near_boundary(scene, params, &sample, 1e-6)
                    || near_occlusion_boundary(scene, params, &sample)
            });
            assert!(
                on_boundary,
                "{name}: pose {i}'s samples differ away from any boundary:\n got {a:?}\n cpu {b:?}"
            );
            boundary += 1;
        }
        for v in [a.p_ok, a.p_fc, a.fca_mean, a.q_fs_mean, a.q_fsp_mean] {
            assert!((0.0..=1.0).contains(&v), "{name}: pose {i}: {a:?}");
        }
    }
    assert!(
        boundary * 100 <= poses.len().max(100),
        "{name}: {boundary} poses of {} with boundary samples is not rare",
        poses.len()
    );
    boundary
}

/// Pose noise (SPEC §11) with a reach cone, obstacles and a camera: the samples agree with
/// the CPU's, and without noise every pose's means are its own measures, bit for bit.
fn pose_noise<B: Backend>(b: &mut B) {
    use graspmap::cloud::generate::mesh;
    use graspmap::cloud::scan::{scan_mesh, ScanCamera};
    let (points, normals, table) = common::apple_on_table(5000, 40, 0.006);
    let params = common::params(0.08, 0.001);
    let cone = graspmap::map::pipeline::ReachCone::parse("0.3,0,1,70").unwrap();
    let draw = |t: f32, deg: f32| PoseNoise {
        translation: t,
        rotation_deg: deg,
        samples: 8,
        seed: 2,
    };
    let noisy = Noise::new(&draw(0.004, 3.0), Some(cone));
    let scene = Scene::new(&points, &normals, &table);
    let mut poses = grid(Vec3::ZERO, 0.043, 256, 4);
    poses.extend(grid(Vec3::ZERO, 0.036, 64, 4));
    let got = b.score_noisy(&scene, &params, &poses, Some(&noisy));
    check_robust("pose noise", &scene, &params, &poses, &noisy, &got);
    let p_ok: Vec<f32> = got.iter().map(|r| r.robust.p_ok).collect();
    assert!(
        p_ok.contains(&1.0) && p_ok.iter().any(|p| *p > 0.0 && *p < 1.0) && p_ok.contains(&0.0),
        "sure, uncertain and hopeless poses all occur"
    );
    // No noise: the means are the pose's own measures exactly, on this backend too.
    let still = Noise::new(&draw(0.0, 0.0), None);
    for (r, n) in b
        .score_noisy(&scene, &params, &poses, Some(&still))
        .iter()
        .zip(b.score(&scene, &params, &poses))
    {
        let ok = (r.status == Status::Ok) as u8 as f32;
        let m = r.robust;
        assert_eq!(r.status, n.status);
        assert_eq!(
            [m.p_ok, m.p_fc, m.fca_mean, m.q_fs_mean, m.q_fsp_mean],
            [ok, ok * r.fc, r.fca, r.q_fs, r.q_fsp],
            "{r:?}"
        );
    }
    // More samples per pose than a tiny batch holds: the batch grows to one pose.
    let many = Noise::new(
        &PoseNoise {
            samples: 150,
            ..draw(0.004, 3.0)
        },
        None,
    );
    let few = &poses[..40];
    let got = b.score_noisy(&scene, &params, few, Some(&many));
    check_robust("150 samples per pose", &scene, &params, few, &many, &got);
    // One camera: an occluded sample is not ok.
    let (vertices, faces) = mesh(Shape::Apple);
    let cam = Vec3::new(0.6, 0.0, 0.1);
    let (seen, seen_normals) =
        scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
    let mut view = Scene::new(&seen, &seen_normals, &[]);
    let alpha =
        graspmap::views::depth::default_pixel(&seen, graspmap::cloud::median_spacing(&seen), cam);
    view.views =
        graspmap::views::Views::build(&seen, &[cam], &[alpha], Vec3::ZERO, 0.002, false).unwrap();
    let noisy = Noise::new(&draw(0.004, 3.0), None);
    let poses = grid(Vec3::ZERO, 0.045, 128, 4);
    let got = b.score_noisy(&view, &params, &poses, Some(&noisy));
    check_robust(
        "pose noise, one camera",
        &view,
        &params,
        &poses,
        &noisy,
        &got,
    );
    assert!(got.iter().any(|r| r.robust.p_ok > 0.0));
}

/// Grippers of several boxes (SPEC §14): two presets and one with rotated boxes in every
/// group, scored about the YCB apple and a generated box at shells that mix collisions and
/// grasps; and jaw-100 written as boxes plus one box that nothing reaches, which takes the
/// box path and must score as jaw-100 does.
fn box_grippers<B: Backend>(b: &mut B) {
    let rotated = graspmap::Gripper::from_toml_str(
        std::path::Path::new("rotated.toml"),
        r#"
[pad]
opening = 0.07
width = 0.02
length = 0.04
z0 = 0.01
[[palm]]
center = [0.0, 0.0, -0.02]
size = [0.12, 0.05, 0.04]
rpy = [0.0, 0.0, 20.0]
[[palm]]
center = [0.0, 0.03, 0.0]
size = [0.03, 0.01, 0.02]
rpy = [15.0, 0.0, 0.0]
[[finger]]
center = [0.06, 0.0, 0.03]
size = [0.02, 0.02, 0.04]
rpy = [0.0, 25.0, 10.0]
[[finger]]
center = [0.05, 0.0, 0.0]
size = [0.01, 0.03, 0.02]
"#,
    )
    .unwrap();
    let (apple, apple_n) = generate(Shape::Apple, 4000, 0.0, 7);
    let (boxp, boxn) = generate(Shape::Box(Vec3::new(0.05, 0.03, 0.04)), 3000, 0.0, 0);
    let mut plus_far = graspmap::gripper::JAW_100.boxes();
    plus_far.palm.push(graspmap::gripper::GripperBox {
        center: [0.0, 0.0, -0.5],
        size: [0.001, 0.001, 0.001],
        rpy: [0.0; 3],
    });
    let plus_far = graspmap::Gripper::from_boxes(plus_far, None).unwrap();
    assert!(
        plus_far.solid().is_some(),
        "the extra box takes the box path"
    );
    for (name, g) in [
        (
            "franka-hand",
            graspmap::Gripper::resolve("franka-hand").unwrap(),
        ),
        (
            "robotiq-2f-85",
            graspmap::Gripper::resolve("robotiq-2f-85").unwrap(),
        ),
        ("rotated boxes", rotated),
        ("jaw-100 as boxes and a far box", plus_far),
    ] {
        for (points, normals) in [(&apple, &apple_n), (&boxp, &boxn)] {
            let scene = Scene::new(points, normals, &[]);
            let mut params = common::params(0.09, 0.001);
            params.gripper = g.clone();
            let mut poses = grid(Vec3::ZERO, 0.025, 400, 4);
            poses.extend(grid(Vec3::ZERO, 0.05, 400, 4));
            let got = b.score(&scene, &params, &poses);
            let counts = check(name, &scene, &params, &poses, &got);
            assert!(counts[0] > 50 && counts[1] > 50, "{name}: {counts:?}");
            if name.starts_with("jaw-100") {
                let mut jaw = params.clone();
                jaw.gripper = graspmap::Gripper::default();
                let want = b.score(&scene, &jaw, &poses);
                assert!(
                    got.iter().zip(&want).all(|(g, w)| g == w),
                    "jaw-100 with a far box scores as jaw-100"
                );
            }
        }
    }
}

macro_rules! conformance {
    ($($module:ident: $backend:ident),*) => {$(
        mod $module {
            use super::*;

            fn run(case: fn(&mut super::$backend)) {
                if let Some(mut b) = <super::$backend as Backend>::open() {
                    case(&mut b);
                }
            }

            #[test]
            fn seeded_random_clouds_and_poses() { run(seeded_random) }
            #[test]
            fn ycb_apple_and_cube() { run(ycb) }
            #[test]
            fn more_than_100k_points() { run(over_100k_points) }
            #[test]
            fn all_collision_and_all_empty_maps() { run(all_collision_and_all_empty) }
            #[test]
            fn obstacles_collide_from_below() { run(obstacles) }
            #[test]
            fn the_longest_walk_is_not_cut_short() { run(longest_walk) }
            #[test]
            fn single_views_occlude() { run(single_view) }
            #[test]
            fn completed_views_agree() { run(completed_view) }
            #[test]
            fn pose_noise_samples_agree() { run(pose_noise) }
            #[test]
            fn box_grippers_agree() { run(box_grippers) }
            #[test]
            fn the_longest_box_walk_is_not_cut_short() { run(longest_box_walk) }
        }
    )*};
}

conformance!(cpu_backend: Cpu, gpu_backend: GpuDefault, gpu_tiny_chunks: GpuTinyChunks);
