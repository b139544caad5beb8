//! Single views (SPEC §10): simulated scans, the `occluded` status on hand-placed poses, and
//! the false-ok rate of single-view maps measured against the whole object.

mod common;

use std::path::{Path, PathBuf};

use glam::Vec3;
use graspmap::cloud::generate::{mesh, Shape};
use graspmap::cloud::scan::{scan_mesh, DepthNoise, ScanCamera};
use graspmap::cloud::{encode_mesh, encode_view, CloudFormat, Encoding};
use graspmap::map::pipeline::{CameraSource, Completion};
use graspmap::score::{cpu, score_cpu, Scene};
use graspmap::views::Views;
use graspmap::{Directions, Inputs, Pose, Sampling, Status};

/// Writes the mesh of `shape` and its scans from `cameras` (merged into one PLY cloud).
fn scanned(dir: &Path, name: &str, shape: Shape, cameras: &[Vec3]) -> (PathBuf, PathBuf) {
    let (vertices, faces) = mesh(shape);
    let mesh_path = dir.join(format!("{name}_mesh.ply"));
    std::fs::write(&mesh_path, encode_mesh(&vertices, None, &faces)).unwrap();
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for &cam in cameras {
        let (p, n) = scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
        points.extend(p);
        normals.extend(n);
    }
    let view_path = dir.join(format!("{name}_view.ply"));
    std::fs::write(
        &view_path,
        encode_view(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
            Some(cameras[0]),
        ),
    )
    .unwrap();
    (mesh_path, view_path)
}

fn inputs(view: &Path, cameras: &[Vec3]) -> Inputs {
    let mut inputs = Inputs::new(view);
    inputs.backend = graspmap::Backend::Cpu;
    inputs.cameras = cameras.iter().map(|&c| CameraSource::At(c)).collect();
    inputs
}

/// Statuses of `poses` scored on the whole object (the mesh sampled to 20 000 points).
fn on_whole(mesh_path: &Path, poses: &[Pose]) -> Vec<Status> {
    let mut whole = Inputs::new(mesh_path);
    whole.load.sample = Some(20_000);
    let whole = graspmap::prepare(&whole).unwrap();
    score_cpu(&whole.scene, &whole.params, poses, None, &|_| {})
        .into_iter()
        .map(|r| r.status)
        .collect()
}

/// (false-ok %, recall %): the share of the view's `ok` poses that collide with the whole
/// object, and the share of the whole object's `ok` poses that the view keeps `ok`.
fn rates(view: &[Status], whole: &[Status]) -> (f64, f64) {
    let ok = view.iter().filter(|s| **s == Status::Ok).count();
    let false_ok = view
        .iter()
        .zip(whole)
        .filter(|(v, w)| **v == Status::Ok && **w == Status::Collision)
        .count();
    let whole_ok = whole.iter().filter(|s| **s == Status::Ok).count();
    let kept = view
        .iter()
        .zip(whole)
        .filter(|(v, w)| **v == Status::Ok && **w == Status::Ok)
        .count();
    (
        100.0 * false_ok as f64 / ok.max(1) as f64,
        100.0 * kept as f64 / whole_ok.max(1) as f64,
    )
}

/// Scores the single view (with or without its camera, on a grid or approaching until
/// contact) and returns its statuses and the whole object's for the same poses.
fn single_view_map(
    mesh_path: &Path,
    view: &Path,
    camera: Option<Vec3>,
    auto: bool,
) -> (Vec<Status>, Vec<Status>) {
    let prepared =
        graspmap::prepare(&inputs(view, &camera.into_iter().collect::<Vec<_>>())).unwrap();
    let directions = Directions::Fibonacci(1024);
    let map = if auto {
        prepared.map_auto(directions, 8, 0.005, &|_| {}).unwrap()
    } else {
        prepared
            .map(
                &Sampling {
                    directions,
                    radii: vec![prepared.default_radius()],
                    rolls: 8,
                },
                &|_| {},
            )
            .unwrap()
    };
    let whole = on_whole(mesh_path, &map.poses.poses);
    (map.results.iter().map(|r| r.status).collect(), whole)
}

#[test]
fn single_views_with_their_camera_are_safe_and_without_it_are_not() {
    let dir = common::tempdir();
    let cases = [
        ("apple", Shape::Apple, Vec3::new(0.6, 0.0, 0.1)),
        ("apple_above", Shape::Apple, Vec3::new(0.2, -0.3, 0.5)),
        ("cube", Shape::Cube, Vec3::new(0.4, 0.3, 0.25)),
        (
            "box",
            Shape::Box(Vec3::new(0.06, 0.04, 0.1)),
            Vec3::new(-0.3, 0.5, 0.1),
        ),
    ];
    for (name, shape, cam) in cases {
        let (mesh_path, view) = scanned(dir.path(), name, shape, &[cam]);
        for auto in [false, true] {
            let (with, whole) = single_view_map(&mesh_path, &view, Some(cam), auto);
            let (false_ok, recall) = rates(&with, &whole);
            let (without, whole_without) = single_view_map(&mesh_path, &view, None, auto);
            let (false_ok_without, _) = rates(&without, &whole_without);
            eprintln!("{name} auto={auto}: with camera false-ok {false_ok:.2} % recall {recall:.1} %; without {false_ok_without:.1} %");
            assert!(
                false_ok <= 1.0,
                "{name} auto={auto}: {false_ok:.2} % of ok poses collide with the whole object"
            );
            assert!(
                recall >= 20.0,
                "{name} auto={auto}: only {recall:.1} % of the whole object's ok poses stay ok"
            );
            assert!(
                false_ok_without >= 10.0,
                "{name} auto={auto}: without the camera only {false_ok_without:.1} % false ok"
            );
        }
    }
}

#[test]
fn two_opposite_cameras_see_a_convex_object_almost_whole() {
    let dir = common::tempdir();
    let cams = [Vec3::new(0.5, 0.0, 0.05), Vec3::new(-0.5, 0.0, -0.05)];
    let (_, view) = scanned(dir.path(), "apple2", Shape::Apple, &cams);
    let sampling = |p: &graspmap::Prepared| Sampling {
        directions: Directions::Fibonacci(1024),
        radii: vec![p.default_radius()],
        rolls: 8,
    };
    let both = graspmap::prepare(&inputs(&view, &cams)).unwrap();
    let with = both.map(&sampling(&both), &|_| {}).unwrap();
    let plain = graspmap::prepare(&inputs(&view, &[])).unwrap();
    let without = plain.map(&sampling(&plain), &|_| {}).unwrap();
    let ok = without
        .results
        .iter()
        .filter(|r| r.status == Status::Ok)
        .count();
    let occluded = with
        .results
        .iter()
        .zip(&without.results)
        .filter(|(w, o)| o.status == Status::Ok && w.status == Status::Occluded)
        .count();
    eprintln!("two cameras: {occluded} of {ok} ok poses occluded");
    assert!(
        ok > 1000 && (occluded as f64) < 0.05 * ok as f64,
        "{occluded} of {ok}"
    );
    // One camera of the two hides far more.
    let one = graspmap::prepare(&inputs(&view, &cams[..1])).unwrap();
    let one = one.map(&sampling(&one), &|_| {}).unwrap();
    assert!(
        one.results
            .iter()
            .filter(|r| r.status == Status::Occluded)
            .count()
            > 4 * occluded.max(10)
    );
}

/// A 30 mm sphere scanned from the cameras, as a scene with their views.
fn sphere_scene(cameras: &[Vec3], strict: bool) -> (Scene, graspmap::ScoreParams) {
    let (vertices, faces) = mesh(Shape::Sphere(0.03));
    let (mut points, mut normals) = (Vec::new(), Vec::new());
    for &cam in cameras {
        let (p, n) = scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
        points.extend(p);
        normals.extend(n);
    }
    let mut scene = Scene::new(&points, &normals, &[]);
    let spacing = graspmap::cloud::median_spacing(&points);
    let alphas: Vec<f32> = cameras
        .iter()
        .map(|&c| graspmap::views::depth::default_pixel(&points, spacing, c))
        .collect();
    scene.views = Views::build(&points, cameras, &alphas, Vec3::ZERO, 0.002, strict).unwrap();
    (scene, common::params(0.06, 0.001))
}

fn status(scene: &Scene, params: &graspmap::ScoreParams, origin: Vec3, c: Vec3, a: Vec3) -> Status {
    cpu::score_pose(
        scene,
        params,
        &Pose::from_axes(origin, c.normalize(), a).frame(),
    )
    .status
}

#[test]
fn hand_placed_poses_against_one_and_two_cameras() {
    let front = Vec3::new(0.5, 0.0, 0.0);
    let back = Vec3::new(-0.5, 0.0, 0.0);
    let (one, params) = sphere_scene(&[front], false);
    let (two, _) = sphere_scene(&[front, back], false);
    let above = Vec3::new(0.0, 0.0, 0.035);
    // From above, closing along the view: the far finger sits in the sphere's shadow.
    assert_eq!(
        status(&one, &params, above, Vec3::X, -Vec3::Z),
        Status::Occluded
    );
    // A second camera behind the sphere sees that space free.
    assert_eq!(status(&two, &params, above, Vec3::X, -Vec3::Z), Status::Ok);
    // From the camera's side, fingers beside the silhouette closing across it.
    assert_eq!(
        status(&one, &params, Vec3::new(0.035, 0.0, 0.0), Vec3::Y, -Vec3::X),
        Status::Ok
    );
    // Closing at 60° to the view: both fingers in seen space, but the far finger's sweep
    // towards its contact crosses the unseen back of the sphere.
    let oblique = Vec3::new(0.5, 0.866, 0.0);
    assert_eq!(status(&one, &params, above, oblique, -Vec3::Z), Status::Ok);
    let (strict, _) = sphere_scene(&[front], true);
    assert_eq!(
        status(&strict, &params, above, oblique, -Vec3::Z),
        Status::Occluded
    );
    // Strict with both cameras: the sweep is seen.
    let (strict_two, _) = sphere_scene(&[front, back], true);
    assert_eq!(
        status(&strict_two, &params, above, oblique, -Vec3::Z),
        Status::Ok
    );
}

#[test]
fn the_box_test_misses_no_unseen_location() {
    // Brute force: points sampled densely in each finger and the palm of random poses; a
    // pose with any unseen sample must be occluded (the test may add, never miss).
    let (scene, params) = sphere_scene(&[Vec3::new(0.5, 0.0, 0.1)], false);
    let g = *params.gripper.as_jaw().expect("jaw-100");
    let (h, outer) = (g.opening / 2.0, g.opening / 2.0 + g.finger_thickness);
    let mut rng = 0x1234_5678_9abc_def0u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 11) as f32 / (1u64 << 53) as f32
    };
    let (mut checked, mut hidden) = (0, 0);
    for _ in 0..400 {
        let a = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
        let c = a.any_orthonormal_vector();
        let pose = Pose::from_axes(-a * (0.04 + 0.03 * next()), c, a);
        let r = cpu::score_pose(&scene, &params, &pose.frame());
        if r.status == Status::Collision {
            continue;
        }
        let f = pose.frame();
        let at = |q: Vec3| f.origin + q.x * f.c + q.y * f.b + q.z * f.a;
        let mut unseen = false;
        for k in 0..4000 {
            let (u, v, w) = (next(), next(), next());
            let q = match k % 3 {
                0 => Vec3::new(
                    h + u * (outer - h),
                    (v - 0.5) * g.finger_width,
                    w * g.finger_length,
                ),
                1 => Vec3::new(
                    -h - u * (outer - h),
                    (v - 0.5) * g.finger_width,
                    w * g.finger_length,
                ),
                _ => Vec3::new(
                    (2.0 * u - 1.0) * outer,
                    (v - 0.5) * g.palm_width,
                    -w * g.palm_depth,
                ),
            };
            unseen |= scene.views.unseen(at(q));
        }
        checked += 1;
        if unseen {
            hidden += 1;
            assert_eq!(
                r.status,
                Status::Occluded,
                "a pose with an unseen finger location"
            );
        }
    }
    assert!(
        checked > 100 && hidden > 20,
        "{checked} poses checked, {hidden} with unseen samples"
    );
}

#[test]
fn scans_lie_on_the_mesh_and_face_the_camera() {
    let size = Vec3::new(0.06, 0.04, 0.1);
    let (vertices, faces) = mesh(Shape::Box(size));
    let cam = Vec3::new(0.3, 0.2, 0.15);
    let (points, normals) =
        scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
    assert!(points.len() > 2000, "{}", points.len());
    let half = size / 2.0;
    for (p, n) in points.iter().zip(&normals) {
        let on_face = (0..3).any(|k| (p[k].abs() - half[k]).abs() < 1e-5)
            && (p.abs() - half).max_element() < 1e-5;
        assert!(on_face, "{p} is not on the box");
        assert!(
            n.dot(cam - *p) > 0.0,
            "normal {n} at {p} faces away from the camera"
        );
    }
    // Three faces are visible from this corner view, and no other.
    for k in 0..3 {
        assert!(
            points.iter().any(|p| (p[k] - half[k]).abs() < 1e-5),
            "face +{k} seen"
        );
        assert!(
            !points
                .iter()
                .any(|p| (p[k] + half[k]).abs() < 1e-5 && (p.abs() - half).max_element() < -1e-4),
            "face −{k} unseen"
        );
    }
}

#[test]
fn a_concave_scan_has_no_points_on_walls_the_camera_cannot_see() {
    let (vertices, faces) = mesh(Shape::Tray);
    // From +x and above: the cavity's far wall (x = −30 mm, facing +x) shows through the
    // opening; its near wall (x = +30 mm, facing −x) cannot be seen.
    let cam = Vec3::new(0.4, 0.0, 0.3);
    let (points, _) = scan_mesh(&vertices, &faces, &ScanCamera::new(cam, Vec3::ZERO)).unwrap();
    let on_wall = |x: f32| {
        points
            .iter()
            .filter(|p| (p.x - x).abs() < 1e-5 && p.y.abs() < 0.03 && p.z < 0.02 - 1e-4)
            .count()
    };
    assert!(
        on_wall(-0.03) > 100,
        "the far inner wall is seen: {}",
        on_wall(-0.03)
    );
    assert_eq!(on_wall(0.03), 0, "the near inner wall faces away");
    assert!(
        points.iter().all(|p| p.x > -0.04 + 1e-4),
        "no outer wall behind the tray"
    );
}

#[test]
fn the_camera_round_trips_through_pcd_and_ply() {
    let dir = common::tempdir();
    let (points, normals) = common::sphere(500, 0.03);
    let cam = Vec3::new(-0.25, 0.5, 0.125);
    for (name, format) in [
        ("v.pcd", CloudFormat::Pcd(graspmap::cloud::PcdData::Binary)),
        ("v.ply", CloudFormat::Ply(Encoding::Ascii)),
    ] {
        let path = dir.path().join(name);
        std::fs::write(
            &path,
            encode_view(&points, Some(&normals), format, Some(cam)),
        )
        .unwrap();
        let cloud = graspmap::cloud::load(&path, &Default::default()).unwrap();
        assert_eq!(cloud.viewpoint, Some(cam), "{name}");
        let prepared = graspmap::prepare(&inputs(&path, &[])).unwrap();
        assert!(prepared.cameras.is_empty());
        let mut from_file = inputs(&path, &[]);
        from_file.cameras = vec![CameraSource::File];
        assert_eq!(
            graspmap::prepare(&from_file).unwrap().cameras,
            vec![cam],
            "{name}"
        );
    }
    // A file without a camera: --camera file is an error naming the file.
    let path = dir.path().join("plain.xyz");
    std::fs::write(
        &path,
        graspmap::cloud::encode(&points, Some(&normals), CloudFormat::Xyz),
    )
    .unwrap();
    let mut from_file = inputs(&path, &[]);
    from_file.cameras = vec![CameraSource::File];
    let err = graspmap::prepare(&from_file).unwrap_err().to_string();
    assert!(err.contains("plain.xyz") && err.contains("camera"), "{err}");
}

#[test]
fn depth_noise_has_the_requested_sigma() {
    // A 1 m plate 5 mm thick, seen face-on from 0.6 m: the error along each ray.
    let (vertices, faces) = mesh(Shape::Box(Vec3::new(0.01, 1.0, 1.0)));
    let cam = Vec3::new(0.6, 0.0, 0.0);
    for (noise, sigma) in [
        (DepthNoise::Sigma(0.003), 0.003),
        (DepthNoise::Kinect, 0.0012 + 0.0019 * 0.04),
    ] {
        let mut camera = ScanCamera::new(cam, Vec3::ZERO);
        camera.noise = noise;
        camera.seed = 7;
        let (points, _) = scan_mesh(&vertices, &faces, &camera).unwrap();
        let errors: Vec<f64> = points
            .iter()
            .map(|p| {
                let ray = (*p - cam).normalize();
                let exact = (0.005 - cam.x) / ray.x;
                (p.distance(cam) - exact) as f64
            })
            .collect();
        let n = errors.len() as f64;
        let mean = errors.iter().sum::<f64>() / n;
        let sd = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        let expected = sigma;
        assert!(
            points.len() > 200_000 && mean.abs() < 3e-5 && (sd / expected - 1.0).abs() < 0.02,
            "{noise:?}: mean {mean}, σ {sd} vs {expected}"
        );
    }
}

#[test]
fn mirror_completion_fills_the_back() {
    let dir = common::tempdir();
    let cam = Vec3::new(0.6, 0.0, 0.1);
    let (mesh_path, view) = scanned(dir.path(), "apple_m", Shape::Apple, &[cam]);
    // Mirroring through the object's true centre of mass (a single view's point centroid
    // lies towards the camera, and a plane through it makes the completed object thin).
    let true_com = graspmap::prepare(&Inputs::new(&mesh_path))
        .unwrap()
        .cloud
        .com;
    let mut mirrored = inputs(&view, &[cam]);
    mirrored.complete = Some(Completion::Mirror);
    mirrored.load.com = Some(true_com);
    let completed = graspmap::prepare(&mirrored).unwrap();
    let mut plain = inputs(&view, &[cam]);
    plain.load.com = Some(true_com);
    let plain = graspmap::prepare(&plain).unwrap();
    assert_eq!(completed.mirrored_points, plain.cloud.points.len());
    assert_eq!(completed.cloud.points.len(), 2 * plain.cloud.points.len());
    // The camera looks along −x (horizontally): the plane is x = c_m.x.
    let observed = plain.cloud.points.len();
    let com = plain.cloud.com;
    for (p, m) in completed.cloud.points[..observed]
        .iter()
        .zip(&completed.cloud.points[observed..])
    {
        assert!(
            (m.x - (2.0 * com.x - p.x)).abs() < 1e-5
                && (m.y - p.y).abs() < 1e-6
                && (m.z - p.z).abs() < 1e-6,
            "{p} → {m}"
        );
    }
    let sampling = Sampling {
        directions: Directions::Fibonacci(1024),
        radii: vec![plain.default_radius()],
        rolls: 8,
    };
    let count =
        |m: &graspmap::GraspMap, s: Status| m.results.iter().filter(|r| r.status == s).count();
    let with = completed.map(&sampling, &|_| {}).unwrap();
    let without = plain.map(&sampling, &|_| {}).unwrap();
    assert!(
        count(&with, Status::Occluded) < count(&without, Status::Occluded) / 2,
        "mirror completion vouches for the back"
    );
    let whole = on_whole(&mesh_path, &with.poses.poses);
    let (false_ok, recall) = rates(
        &with.results.iter().map(|r| r.status).collect::<Vec<_>>(),
        &whole,
    );
    let (plain_false_ok, plain_recall) = rates(
        &without.results.iter().map(|r| r.status).collect::<Vec<_>>(),
        &whole,
    );
    eprintln!("mirror: false-ok {false_ok:.2} %, recall {recall:.1} %; camera alone: {plain_false_ok:.2} %, {plain_recall:.1} %");
    assert!(
        recall > plain_recall + 10.0,
        "mirror completion keeps more of the whole object's ok poses"
    );
    assert!(false_ok < 10.0, "{false_ok}");
}
