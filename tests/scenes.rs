//! Scenes (SPEC §15): the support plane as an exact obstacle on both backends.

mod common;

use glam::{Quat, Vec3};
use graspmap::cloud::generate::{generate, Shape};
use graspmap::gpu::AdapterFilter;
use graspmap::score::gpu::GpuScorer;
use graspmap::score::{score_cpu, Plane, Scene, Status};
use graspmap::{Gripper, Pose, PoseResult, ScoreParams};

/// Scores on the CPU and, when an adapter exists, on the GPU; both must agree on statuses.
fn both(scene: &Scene, params: &ScoreParams, poses: &[Pose]) -> Vec<PoseResult> {
    let cpu = score_cpu(scene, params, poses, None, &|_| {});
    if common::gpu_or_skip("the plane on the GPU") {
        let mut gpu = GpuScorer::new(AdapterFilter::Any, None).expect("the GPU scorer starts");
        gpu.set_scene(scene, params).unwrap();
        let got = gpu.score(poses, None, &|_| {}).unwrap();
        for (i, (c, g)) in cpu.iter().zip(&got).enumerate() {
            assert_eq!(c.status, g.status, "pose {i}");
        }
    }
    cpu
}

/// A pose approaching straight down (a = −z) with its origin at height `z`, closing along x.
fn from_above(z: f32) -> Pose {
    Pose {
        origin: Vec3::new(0.0, 0.0, z),
        rotation: Quat::from_rotation_x(std::f32::consts::PI),
    }
}

#[test]
fn a_fingertip_1_mm_under_the_table_collides_and_1_mm_above_does_not() {
    // A 2 cm ball resting on the table z = −0.02; jaw-100's fingertips reach 60 mm past the
    // origin, the Franka's pads end 41.9 mm past it (its lowest box).
    let (points, normals) = common::sphere(4000, 0.02);
    let mut scene = Scene::new(&points, &normals, &[]);
    scene.plane = Some(Plane::parse("0,0,2,0.04").unwrap());
    for (name, reach) in [("jaw-100", 0.06f32), ("franka-hand", 0.0254 + 0.0165)] {
        let mut params = common::params(0.04, 0.001);
        params.gripper = Gripper::resolve(name).unwrap();
        let poses = [
            from_above(-0.02 + reach - 0.001),
            from_above(-0.02 + reach + 0.001),
        ];
        let got = both(&scene, &params, &poses);
        assert_eq!(got[0].status, Status::Collision, "{name}: 1 mm under");
        assert_ne!(
            got[1].status,
            Status::Collision,
            "{name}: 1 mm above: {:?}",
            got[1]
        );
        assert_eq!(got[0].work.pairs, 0, "a pose under the table is not walked");
        // Without the plane neither collides.
        let mut free = scene.clone();
        free.plane = None;
        let got = both(&free, &params, &poses);
        assert!(
            got.iter().all(|r| r.status != Status::Collision),
            "{name}: {got:?}"
        );
    }
}

#[test]
fn the_plane_test_is_the_lowest_corner_of_every_box() {
    // Brute force: every box's eight corners in object coordinates (render's hand_at); a pose
    // collides when one corner is below the plane (a box's lowest point is a corner).
    let (points, normals) = generate(Shape::Sphere(0.01), 200, 0.0, 0);
    let mut scene = Scene::new(&points, &normals, &[]);
    let plane = Plane::parse("0.2,-0.1,1,0.03").unwrap();
    scene.plane = Some(plane);
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let poses: Vec<Pose> = (0..3000)
        .map(|_| Pose {
            origin: Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 0.2,
            rotation: Quat::from_euler(
                glam::EulerRot::ZYX,
                next() * 6.3,
                next() * 6.3,
                next() * 6.3,
            ),
        })
        .collect();
    for name in ["jaw-100", "robotiq-2f-85"] {
        let mut params = common::params(0.02, 0.001);
        params.gripper = Gripper::resolve(name).unwrap();
        let got = both(&scene, &params, &poses);
        let (mut below, mut tested) = (0, 0);
        for (pose, r) in poses.iter().zip(&got) {
            let lowest = graspmap::render::scene::hand_at(&params.gripper, pose)
                .iter()
                .flatten()
                .map(|c| plane.normal.dot(*c) + plane.offset)
                .fold(f32::INFINITY, f32::min);
            if lowest.abs() < 1e-5 {
                continue;
            }
            tested += 1;
            if lowest < 0.0 {
                below += 1;
                assert_eq!(
                    r.status,
                    Status::Collision,
                    "{name}: lowest corner {lowest}"
                );
            } else {
                // Not the plane's collision (that one examines no point).
                assert!(
                    r.work.pairs > 0 || r.status != Status::Collision,
                    "{name}: {r:?}"
                );
            }
        }
        assert!(
            tested > 2900 && below > 300 && below < tested - 300,
            "{name}: {below} of {tested}"
        );
    }
}

#[test]
fn map_takes_a_plane_records_it_and_refuses_a_bad_one() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    let run = |args: &[&str]| common::cli(args).output();
    common::graspmap(&["-q", "gen", "apple", "--out", cloud.to_str().unwrap()]);
    let map = |plane: Option<&str>, out: &str| {
        let out = dir.path().join(out);
        let mut args = vec![
            "-q",
            "map",
            cloud.to_str().unwrap(),
            "--directions",
            "512",
            "--rolls",
            "4",
            "--backend",
            "cpu",
            "--no-render",
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(p) = plane {
            args.extend(["--plane", p]);
        }
        common::graspmap(&args);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
        (
            json["summary"]["counts"]["collision"].as_u64().unwrap(),
            json["plane"].clone(),
        )
    };
    let (free, none) = map(None, "free");
    assert!(none.is_null(), "no plane key without --plane");
    // A table under the apple (z = −0.05, normal up): poses from below now collide.
    let (with, plane) = map(Some("0,0,2,0.1"), "table");
    assert!(with > free + 200, "{free} → {with}");
    let plane: Vec<f64> = plane
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        plane
            .iter()
            .zip([0.0, 0.0, 1.0, 0.05])
            .all(|(a, b)| (a - b).abs() < 1e-6),
        "{plane:?}"
    );
    let done = run(&[
        "map",
        cloud.to_str().unwrap(),
        "--plane",
        "0,0,0,1",
        "--out",
        dir.path().join("bad").to_str().unwrap(),
    ]);
    assert_eq!(done.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&done.stderr).contains("not zero"));
}

/// A table (the plane z = `top`, a `side`-metre square every `spacing`) with three generated
/// objects resting on it; returns the points and each object's index range.
fn table_scene(top: f32) -> (Vec<Vec3>, Vec<std::ops::Range<usize>>) {
    let (side, spacing) = (0.4f32, 0.004f32);
    let n = (side / spacing) as usize;
    let mut points: Vec<Vec3> = (0..n * n)
        .map(|k| {
            Vec3::new(
                (k % n) as f32 * spacing - side / 2.0,
                (k / n) as f32 * spacing - side / 2.0,
                top,
            )
        })
        .collect();
    let mut ranges = Vec::new();
    for (shape, at) in [
        (Shape::Apple, Vec3::new(-0.1, -0.05, 0.0)),
        (
            Shape::Box(Vec3::new(0.05, 0.03, 0.06)),
            Vec3::new(0.08, 0.06, 0.0),
        ),
        (Shape::Sphere(0.025), Vec3::new(0.02, -0.12, 0.0)),
    ] {
        let (p, _) = generate(shape, 3000, 0.0, 1);
        let lowest = p.iter().map(|p| p.z).fold(f32::INFINITY, f32::min);
        let start = points.len();
        points.extend(
            p.iter()
                .map(|q| *q + at + Vec3::new(0.0, 0.0, top + 0.003 - lowest)),
        );
        ranges.push(start..points.len());
    }
    (points, ranges)
}

#[test]
fn a_table_scene_splits_into_its_plane_and_each_object_once() {
    use graspmap::cloud::segment::{segment_plane, SegmentOptions};
    let (points, ranges) = table_scene(0.02);
    for camera in [Some(Vec3::new(0.3, 0.0, 0.6)), None] {
        let s = segment_plane(&points, camera, &SegmentOptions::default()).unwrap();
        let plane = s.plane.expect("a plane");
        assert!(
            plane.normal.angle_between(Vec3::Z) < 1f32.to_radians(),
            "{plane:?}"
        );
        assert!((plane.offset + 0.02).abs() < 0.002, "{plane:?}");
        assert_eq!(
            s.objects.len(),
            3,
            "{:?}",
            s.objects.iter().map(Vec::len).collect::<Vec<_>>()
        );
        for r in &ranges {
            // The object whose points are mostly this range's: ≥ 95 % of it is theirs, and it
            // holds ≥ 80 % of them (the faces within the plane's tolerance of the table, a
            // box's bottom, go to the plane).
            let best = s
                .objects
                .iter()
                .max_by_key(|o| o.iter().filter(|i| r.contains(*i)).count())
                .unwrap();
            let shared = best.iter().filter(|i| r.contains(*i)).count();
            assert!(shared * 100 >= 80 * r.len(), "{shared} of {}", r.len());
            assert!(
                shared * 100 >= 95 * best.len(),
                "{shared} of {}",
                best.len()
            );
        }
    }
    // Same seed, same answer; a bare table has no object; tiny clusters are dropped.
    let o = SegmentOptions::default();
    let a = segment_plane(&points, None, &o).unwrap();
    let b = segment_plane(&points, None, &o).unwrap();
    assert_eq!(a.objects, b.objects);
    let bare: Vec<Vec3> = points[..ranges[0].start].to_vec();
    let s = segment_plane(&bare, None, &o).unwrap();
    assert!(s.plane.is_some() && s.objects.is_empty());
    let s = segment_plane(
        &points,
        None,
        &SegmentOptions {
            min_cluster: 5000,
            ..o
        },
    )
    .unwrap();
    assert!(s.objects.is_empty() && s.dropped > 8000, "{}", s.dropped);
    assert!(segment_plane(
        &points,
        None,
        &SegmentOptions {
            cluster_tolerance: 0.0,
            ..o
        }
    )
    .is_err());
}

#[test]
fn labels_give_the_plane_and_objects_they_name() {
    use graspmap::cloud::segment::segment_labels;
    let (points, ranges) = table_scene(0.0);
    let mut labels = vec![0i64; points.len()];
    for (k, r) in ranges.iter().enumerate() {
        for i in r.clone() {
            labels[i] = k as i64 + 1;
        }
    }
    let s = segment_labels(&points, &labels, None, 50).unwrap();
    assert_eq!(s.objects.len(), 3);
    assert_eq!(s.objects[1], ranges[1].clone().collect::<Vec<_>>());
    let p = s.plane.unwrap();
    assert!(
        p.normal.angle_between(Vec3::Z) < 1e-3 && p.offset.abs() < 1e-4,
        "{p:?}"
    );
    assert!(segment_labels(&points, &labels[1..], None, 50).is_err());
    labels[7] = -1;
    assert!(segment_labels(&points, &labels, None, 50)
        .unwrap_err()
        .to_string()
        .contains("-1"));
}

/// Where the scene's camera is.
const CAMERA: Vec3 = Vec3::new(0.3, 0.0, 0.6);

/// Writes the table scene (normals: +z on the table, the generated ones on the objects) as
/// an ascii PLY recording the camera, and returns each object's points and normals.
fn write_scene(path: &std::path::Path, camera: Vec3) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
    let (points, ranges) = table_scene(0.0);
    let mut normals = vec![Vec3::Z; ranges[0].start];
    let mut objects = Vec::new();
    for (shape, r) in [
        Shape::Apple,
        Shape::Box(Vec3::new(0.05, 0.03, 0.06)),
        Shape::Sphere(0.025),
    ]
    .into_iter()
    .zip(&ranges)
    {
        let (_, n) = generate(shape, 3000, 0.0, 1);
        normals.extend(&n);
        objects.push((points[r.clone()].to_vec(), n));
    }
    let mut text = format!(
        "ply\nformat ascii 1.0\ncomment camera {} {} {}\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n",
        camera.x, camera.y, camera.z, points.len()
    );
    for (p, n) in points.iter().zip(&normals) {
        text += &format!("{} {} {} {} {} {}\n", p.x, p.y, p.z, n.x, n.y, n.z);
    }
    std::fs::write(path, text).unwrap();
    objects
}

#[test]
fn plan_returns_the_best_grasps_none_of_which_hits_the_table_or_another_object() {
    let dir = common::tempdir();
    let scene = dir.path().join("scene.ply");
    let objects = write_scene(&scene, CAMERA);
    let out = dir.path().join("plan");
    let run = |out: &std::path::Path| {
        common::graspmap(&[
            "-q",
            "plan",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--top",
            "6",
            "--out",
            out.to_str().unwrap(),
        ]);
        std::fs::read_to_string(out.join("plan.csv")).unwrap()
    };
    let text = run(&out);
    assert_eq!(
        text,
        run(&dir.path().join("again")),
        "same seed, same plan.csv"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    for stage in ["segment", "coarse", "refine"] {
        assert!(
            json["timings_s"][stage].as_f64().is_some(),
            "{stage}: {json}"
        );
    }
    assert_eq!(json["objects"].as_array().unwrap().len(), 3);
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..3], ["rank", "object", "pose"]);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f32>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    // Rescored on the complete scene — the object's own points, every other object as
    // obstacle points and the table as the plane z = 0 — no returned pose collides.
    let centres: Vec<Vec3> = json["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            let c = o["centre"].as_array().unwrap();
            Vec3::new(
                c[0].as_f64().unwrap() as f32,
                c[1].as_f64().unwrap() as f32,
                c[2].as_f64().unwrap() as f32,
            )
        })
        .collect();
    for row in &rows {
        let label = row[col("object")] as usize;
        // The generated object whose centre is this label's.
        let k = (0..3)
            .min_by(|&a, &b| {
                let m = |i: usize| objects[i].0.iter().sum::<Vec3>() / objects[i].0.len() as f32;
                m(a).distance(centres[label - 1])
                    .total_cmp(&m(b).distance(centres[label - 1]))
            })
            .unwrap();
        let others: Vec<Vec3> = (0..3)
            .filter(|&i| i != k)
            .flat_map(|i| objects[i].0.clone())
            .collect();
        let mut whole = Scene::new(&objects[k].0, &objects[k].1, &others);
        whole.plane = Some(Plane::parse("0,0,1,0").unwrap());
        let mut params = common::params(0.1, 0.001);
        params.com = objects[k].0.iter().sum::<Vec3>() / objects[k].0.len() as f32;
        let pose = Pose {
            origin: Vec3::new(row[col("px")], row[col("py")], row[col("pz")]),
            rotation: Quat::from_xyzw(
                row[col("qx")],
                row[col("qy")],
                row[col("qz")],
                row[col("qw")],
            )
            .normalize(),
        };
        let r = score_cpu(&whole, &params, &[pose], None, &|_| {});
        assert_ne!(r[0].status, Status::Collision, "{row:?}");
    }
    // Scores fall down the table.
    let s = col("score");
    assert!(rows.windows(2).all(|w| w[0][s] >= w[1][s]));
}

#[test]
fn plan_records_the_mass_each_objects_holding_assumes() {
    let dir = common::tempdir();
    let scene = dir.path().join("scene.ply");
    write_scene(&scene, CAMERA);
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "-q",
            "plan",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        common::graspmap(&args);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
        let objects: Vec<(f64, String)> = json["objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                let source = o["mass_source"].as_str().unwrap().to_string();
                (o["mass_kg"].as_f64().unwrap(), source)
            })
            .collect();
        let text = std::fs::read_to_string(out.join("plan.csv")).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        // Each grasp: its object's recorded mass times its grip_ratio, 2 μ F / g.
        let products: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                objects[v[col("object")] as usize - 1].0 * v[col("grip_ratio")]
            })
            .collect();
        assert!(!products.is_empty(), "{name}: no grasp");
        (objects, products)
    };
    let (given, given_products) = run("given", &["--mass", "0.25"]);
    assert!(
        given.iter().all(|(m, s)| *m == 0.25 && s == "given"),
        "{given:?}"
    );
    let constant = given_products[0];
    let (default, default_products) = run("default", &[]);
    let (dense, dense_products) = run("dense", &["--density", "1000"]);
    assert_eq!(default.len(), 3);
    for ((m, s), (m2, _)) in default.iter().zip(&dense) {
        assert!(*m > 0.0 && s.contains("density"), "{m} {s}");
        assert!((m2 / m - 2.0).abs() < 1e-5, "500 → 1000 kg/m³: {m} → {m2}");
    }
    for p in given_products
        .iter()
        .chain(&default_products)
        .chain(&dense_products)
    {
        assert!((p / constant - 1.0).abs() < 1e-4, "{p} against {constant}");
    }
}

/// The first three numbers of a JSON array (`plan.json`'s `centre`, `plane`) as a vector.
fn json_vec3(value: &serde_json::Value) -> Vec3 {
    let c: Vec<f32> = value
        .as_array()
        .unwrap()
        .iter()
        .take(3)
        .map(|v| v.as_f64().unwrap() as f32)
        .collect();
    Vec3::new(c[0], c[1], c[2])
}

/// Writes `points` as an XYZ text file, one point per line.
fn write_xyz<'a>(path: &std::path::Path, points: impl IntoIterator<Item = &'a Vec3>) {
    let text: String = points
        .into_iter()
        .map(|p| format!("{} {} {}\n", p.x, p.y, p.z))
        .collect();
    std::fs::write(path, text).unwrap();
}

/// `--com` is an object's centre of mass: plan records it, its grasps' gravity lever is
/// taken about it, and the mass stays what it was; in a view of several objects it is the
/// nearest one's.
#[test]
fn plan_takes_a_given_centre_of_mass_for_the_object_it_lies_in() {
    let dir = common::tempdir();
    let (points, ranges) = table_scene(0.0);
    let one = dir.path().join("one.xyz");
    write_xyz(
        &one,
        points[..ranges[0].start]
            .iter()
            .chain(&points[ranges[1].clone()]),
    );
    // plan.json and plan.csv of `cloud` planned with `extra`.
    let plan = |cloud: &std::path::Path, name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["-q", "plan", cloud.to_str().unwrap(), "--backend", "cpu"];
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        args.extend_from_slice(extra);
        common::graspmap(&args);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
        (json, std::fs::read_to_string(out.join("plan.csv")).unwrap())
    };
    let run = |name: &str, extra: &[&str]| {
        let (json, csv) = plan(&one, name, &[&["--normals", "estimate"], extra].concat());
        let objects = json["objects"].as_array().unwrap();
        assert_eq!(objects.len(), 1, "{name}: one object");
        let centre = json_vec3(&objects[0]["centre"]);
        let normal = json_vec3(&json["plane"]);
        (centre, objects[0]["mass_kg"].as_f64().unwrap(), normal, csv)
    };
    let (estimated, mass, _, _) = run("estimated", &[]);
    let given = estimated + Vec3::new(0.012, -0.008, 0.01);
    let text = format!("{},{},{}", given.x, given.y, given.z);
    let (centre, given_mass, normal, csv) = run("given", &["--com", &text]);
    assert!(centre.distance(given) < 1e-6, "{centre} against {given}");
    assert!(
        (given_mass / mass - 1.0).abs() < 1e-6,
        "{given_mass} against {mass}"
    );
    // Each grasp's tau_g (SPEC §16) is gravity's lever about its contact line from the given
    // centre: |((c_m − c̄) × ĝ) · u|, gravity towards the table.
    let (p1, p2) = (column(&csv, "p1x"), column(&csv, "p2x"));
    assert!(!p1.is_empty(), "no grasp");
    let (p1y, p1z, p2y, p2z) = (
        column(&csv, "p1y"),
        column(&csv, "p1z"),
        column(&csv, "p2y"),
        column(&csv, "p2z"),
    );
    for (k, tau) in column(&csv, "tau_g").iter().enumerate() {
        let a = Vec3::new(p1[k], p1y[k], p1z[k]);
        let b = Vec3::new(p2[k], p2y[k], p2z[k]);
        let u = (b - a).normalize();
        let lever = ((given - (a + b) / 2.0).cross(-normal.normalize()))
            .dot(u)
            .abs();
        assert!(
            (tau - lever).abs() < 1e-4,
            "grasp {k}: tau_g {tau} against {lever}"
        );
    }
    // In a view of several objects it is the centre of the one whose points come nearest
    // to it; the others keep theirs.
    let scene = dir.path().join("scene.ply");
    write_scene(&scene, CAMERA);
    let centres = |name: &str, extra: &[&str]| -> Vec<Vec3> {
        plan(&scene, name, extra).0["objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| json_vec3(&o["centre"]))
            .collect()
    };
    let before = centres("scene-estimated", &[]);
    assert_eq!(before.len(), 3);
    for (k, c) in before.iter().enumerate() {
        let given = *c + Vec3::new(0.004, 0.003, -0.002);
        let text = format!("{},{},{}", given.x, given.y, given.z);
        let after = centres(&format!("scene-given-{k}"), &["--com", &text]);
        assert_eq!(after.len(), 3);
        for (j, (b, a)) in before.iter().zip(&after).enumerate() {
            if j == k {
                assert!(a.distance(given) < 1e-6, "object {j}: {a} against {given}");
            } else {
                assert!(a.distance(*b) < 1e-6, "object {j} moved: {b} → {a}");
            }
        }
    }
}

/// The table clearance raises the table for the gripper only: each object's completion,
/// volume and mass are those of the table it stands on, and `--completed-out` writes what
/// was scored (seen points 0, predicted 1), as many of each as `plan.json` counts.
#[test]
fn plan_completes_on_the_table_itself_whatever_the_table_clearance() {
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.0);
    let view = common::scan_view(&scene, "0.4,0.0,0.5");
    let run = |clearance: &str| {
        let out = dir.path().join(format!("plan-{clearance}"));
        let completed = dir.path().join(format!("completed-{clearance}.ply"));
        common::graspmap(&[
            "-q",
            "plan",
            view.to_str().unwrap(),
            "--camera",
            "file",
            "--backend",
            "cpu",
            "--table-clearance",
            clearance,
            "--completed-out",
            completed.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
        let objects: Vec<(f64, String, u64, u64)> = json["objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| {
                (
                    o["mass_kg"].as_f64().unwrap(),
                    o["complete"].as_str().unwrap().to_string(),
                    o["points"].as_u64().unwrap(),
                    o["predicted_points"].as_u64().unwrap(),
                )
            })
            .collect();
        let cloud = graspmap::cloud::load(&completed, &Default::default()).unwrap();
        let labels = cloud.labels.unwrap();
        let predicted = labels.iter().filter(|&&l| l == 1).count() as u64;
        let seen = labels.iter().filter(|&&l| l == 0).count() as u64;
        assert_eq!(predicted + seen, labels.len() as u64, "labels 0 or 1");
        assert_eq!(predicted, objects.iter().map(|o| o.3).sum::<u64>());
        assert_eq!(seen, objects.iter().map(|o| o.2).sum::<u64>());
        let lowest = cloud
            .points
            .iter()
            .zip(&labels)
            .filter(|(_, &l)| l == 1)
            .map(|(p, _)| p.z)
            .fold(f32::INFINITY, f32::min);
        (objects, lowest)
    };
    let (near, near_lowest) = run("0.001");
    let (far, far_lowest) = run("0.01");
    assert_eq!(near.len(), 3);
    assert!(near.iter().any(|o| o.3 > 0), "nothing predicted: {near:?}");
    for (a, b) in near.iter().zip(&far) {
        assert!((a.0 / b.0 - 1.0).abs() < 1e-6, "mass: {a:?} against {b:?}");
        assert_eq!((&a.1, a.3), (&b.1, b.3), "completion: {a:?} against {b:?}");
    }
    // The predicted sides reach down to the table (z = 0), not to the raised one.
    assert!(
        near_lowest < 0.002 && far_lowest < 0.002,
        "{near_lowest} {far_lowest}"
    );
    // A format without a label field, or none graspmap writes, is refused before anything
    // is written.
    for (flag, file, said) in [
        ("--completed-out", "c.xyz", ".ply or .pcd"),
        ("--normals-out", "n.obj", ".ply, .xyz"),
    ] {
        let out = dir.path().join("refused");
        let err = common::cli(["plan"])
            .arg(&view)
            .args(["--camera", "file", "--backend", "cpu", flag])
            .arg(dir.path().join(file))
            .arg("--out")
            .arg(&out)
            .fails();
        assert!(err.contains(said), "{flag}: {err}");
        assert!(!out.exists(), "{flag}: plan wrote {}", out.display());
    }
    // `info --complete` names what `--completed-out` writes: without it, it is refused
    // rather than ignored.
    let err = common::cli(["info"])
        .arg(&view)
        .args(["--segment", "plane", "--complete", "box"])
        .fails();
    assert!(err.contains("--completed-out"), "{err}");
    // `info` completes the view as plan's completion does and says, per object, what each
    // prediction tried came to: the method used fits, every other one says why not.
    let printed = common::graspmap(&[
        "info",
        view.to_str().unwrap(),
        "--segment",
        "plane",
        "--complete",
        "auto",
        "--completed-out",
        dir.path().join("info.ply").to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&printed.stdout);
    let used = text
        .lines()
        .find_map(|l| l.strip_prefix("completed:"))
        .and_then(|l| l.split(" (").next())
        .unwrap_or_else(|| panic!("no completed line: {text}"));
    let used: Vec<&str> = used.trim().split(", ").collect();
    assert_eq!(used.len(), near.len(), "{text}");
    for (k, method) in used.iter().enumerate() {
        let lines: Vec<&str> = text
            .lines()
            .filter(|l| l.starts_with(&format!("object {:<4} ", k + 1)) && l.contains(": "))
            .filter(|l| l.contains("fits") || l.contains("not taken"))
            .collect();
        assert!(!lines.is_empty(), "object {}: nothing tried: {text}", k + 1);
        if *method != "none" {
            assert!(
                lines
                    .iter()
                    .any(|l| l.contains(&format!(" {method}: fits"))),
                "object {}: {method}: {text}",
                k + 1
            );
        }
        assert!(
            lines.iter().filter(|l| l.contains("not taken")).all(|l| l
                .split("not taken: ")
                .nth(1)
                .is_some_and(|why| !why.is_empty())),
            "{text}"
        );
    }
}

#[test]
fn plan_says_why_there_is_no_grasp() {
    let dir = common::tempdir();
    let (points, ranges) = table_scene(0.0);
    let bare = dir.path().join("bare.xyz");
    write_xyz(&bare, &points[..ranges[0].start]);
    let out = dir.path().join("bare-plan");
    let said = common::graspmap(&[
        "plan",
        bare.to_str().unwrap(),
        "--backend",
        "cpu",
        "--normals",
        "estimate",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&said.stdout).contains("nothing on it"),
        "{}",
        String::from_utf8_lossy(&said.stdout)
    );
    let csv = std::fs::read_to_string(out.join("plan.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1, "a header and no grasp");
    let scene = dir.path().join("scene.ply");
    write_scene(&scene, CAMERA);
    let out = dir.path().join("small");
    let said = common::graspmap(&[
        "plan",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "--min-cluster",
        "100000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&said.stdout).contains("fewer than 100000"),
        "{}",
        String::from_utf8_lossy(&said.stdout)
    );
}

#[test]
fn clusters_are_the_components_of_the_neighbour_graph() {
    use graspmap::cloud::segment::clusters;
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    // Clumps of points with gaps near the tolerance, so joins and splits are both common.
    let mut points = Vec::new();
    for _ in 0..40 {
        let c = Vec3::new(next(), next(), next()) * 0.3;
        for _ in 0..60 {
            points.push(c + Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5) * 0.03);
        }
    }
    let candidates: Vec<usize> = (0..points.len()).filter(|i| i % 7 != 3).collect();
    // The same clumps with every other one 50 m away: cube indices far apart, neighbours
    // still found.
    let far: Vec<Vec3> = points
        .iter()
        .enumerate()
        .map(|(i, p)| *p + Vec3::X * 50.0 * ((i / 60) % 2) as f32)
        .collect();
    let mut total = 0;
    for (points, tol) in [
        (&points, 0.004f32),
        (&points, 0.01),
        (&points, 0.02),
        (&far, 0.01),
    ] {
        let (got, dropped) = clusters(points, &candidates, tol, 5);
        // Brute force: breadth-first over every pair.
        let mut label = vec![usize::MAX; points.len()];
        let mut want: Vec<Vec<usize>> = Vec::new();
        let mut small = 0;
        for &start in &candidates {
            if label[start] != usize::MAX {
                continue;
            }
            label[start] = want.len();
            let mut members = vec![start];
            let mut k = 0;
            while k < members.len() {
                let p = points[members[k]];
                for &j in &candidates {
                    if label[j] == usize::MAX && p.distance_squared(points[j]) <= tol * tol {
                        label[j] = want.len();
                        members.push(j);
                    }
                }
                k += 1;
            }
            members.sort_unstable();
            if members.len() < 5 {
                small += members.len();
            }
            want.push(members);
        }
        let mut want: Vec<Vec<usize>> = want.into_iter().filter(|m| m.len() >= 5).collect();
        want.sort_by(|a, b| b.len().cmp(&a.len()).then(a[0].cmp(&b[0])));
        assert_eq!(got, want, "tolerance {tol}");
        assert_eq!(dropped, small);
        total += got.len();
    }
    assert!(total > 10, "{total} clusters over the tolerances");
}

#[test]
fn estimated_normals_of_a_view_face_its_camera() {
    // The YCB bowl seen from above and to the side, its normals dropped: estimated with the
    // outward rule, the inside of the bowl faces away from the camera; with --camera, every
    // normal faces it.
    let Some(bowl) = common::ycb("024_bowl.ply") else {
        return;
    };
    let dir = common::tempdir();
    let run = |args: &[&str]| {
        common::graspmap(args);
    };
    let view = dir.path().join("view.ply");
    run(&[
        "-q",
        "scan",
        bowl.to_str().unwrap(),
        "--camera",
        "0.3,0.0,0.4",
        "--out",
        view.to_str().unwrap(),
    ]);
    let points = graspmap::cloud::load(&view, &Default::default())
        .unwrap()
        .points;
    let xyz = dir.path().join("view.xyz");
    std::fs::write(
        &xyz,
        points
            .iter()
            .map(|p| format!("{} {} {}\n", p.x, p.y, p.z))
            .collect::<String>(),
    )
    .unwrap();
    let camera = Vec3::new(0.3, 0.0, 0.4);
    let facing = |extra: &[&str], name: &str| {
        let normals = dir.path().join(format!("{name}.ply"));
        let mut args = vec![
            "-q",
            "map",
            xyz.to_str().unwrap(),
            "--normals",
            "estimate",
            "--directions",
            "64",
            "--rolls",
            "2",
            "--backend",
            "cpu",
            "--no-render",
            "--normals-out",
            normals.to_str().unwrap(),
            "--out",
        ];
        let out = dir.path().join(name);
        args.push(out.to_str().unwrap());
        args.extend(extra);
        run(&args);
        let c = graspmap::cloud::load(&normals, &Default::default()).unwrap();
        c.points
            .iter()
            .zip(&c.normals)
            .filter(|(p, n)| n.dot(camera - **p) >= 0.0)
            .count() as f32
            / c.points.len() as f32
    };
    let outward = facing(&[], "outward");
    let toward = facing(&["--camera", "0.3,0.0,0.4"], "toward");
    assert!(toward > 0.99, "{toward}");
    assert!(
        outward < 0.9,
        "the outward rule turns the bowl's inside away: {outward}"
    );
}

#[test]
fn a_view_planned_with_its_normals_pending_plans_as_with_all_of_them() {
    // The table scene's view read for its points only: `plan` estimates only its objects'
    // normals; they are the full estimate's bit for bit, and so is the plan.
    use graspmap::cloud::{LoadOptions, NormalsMode};
    let dir = common::tempdir();
    let view = common::scan_view(&common::scene_file(dir.path(), 0.02), "0.4,0,0.5");
    let read = |defer_normals| {
        let load = LoadOptions {
            normals: NormalsMode::Estimate,
            defer_normals,
            ..Default::default()
        };
        graspmap::cloud::load(&view, &load).unwrap()
    };
    let (full, pending) = (read(false), read(true));
    assert!(full.pending_normals.is_none() && full.normals.len() == full.points.len());
    assert!(pending.pending_normals.is_some() && pending.normals.is_empty());
    let some: Vec<usize> = (0..full.points.len()).step_by(97).collect();
    let expected: Vec<Vec3> = some.iter().map(|&i| full.normals[i]).collect();
    assert_eq!(pending.normals_at(&some), expected);
    assert_eq!(pending.all_normals().as_ref(), full.normals.as_slice());
    assert_eq!(pending.clone().with_normals().normals, full.normals);
    let mut inputs = graspmap::Inputs::new("view");
    inputs.backend = graspmap::Backend::Cpu;
    inputs.cameras = vec![graspmap::map::pipeline::CameraSource::File];
    let mut scorer = graspmap::score::Scorer::new(graspmap::Backend::Cpu, None).unwrap();
    let options = graspmap::workflows::plan::PlanOptions::default();
    let mut plan = |cloud| {
        let p = graspmap::workflows::plan::plan(&inputs, cloud, &options, &mut scorer).unwrap();
        format!("{:?}", p.grasps)
    };
    let (a, b) = (plan(&full), plan(&pending));
    assert!(a.len() > 100, "{a}");
    assert_eq!(a, b);
}

#[test]
fn scanned_scenes_segment_into_their_table_and_each_labelled_object() {
    use graspmap::cloud::segment::{segment_plane, SegmentOptions};
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.02);
    for (k, camera) in ["0.4,0.0,0.5", "-0.2,0.35,0.45"].iter().enumerate() {
        let view = dir.path().join(format!("view{k}.ply"));
        common::graspmap(&[
            "-q",
            "scan",
            "--scene",
            scene.to_str().unwrap(),
            "--camera",
            camera,
            "--out",
            view.to_str().unwrap(),
        ]);
        let cloud = graspmap::cloud::load(&view, &Default::default()).unwrap();
        let labels = cloud.labels.clone().expect("the view carries labels");
        assert_eq!(labels.len(), cloud.points.len());
        assert!(
            (0..=3).all(|l| labels.contains(&l)),
            "every object and the table are seen"
        );
        let s = segment_plane(&cloud.points, cloud.viewpoint, &SegmentOptions::default()).unwrap();
        let plane = s.plane.unwrap();
        assert!(
            plane.normal.angle_between(Vec3::Z) < 1f32.to_radians(),
            "{plane:?}"
        );
        assert!((plane.offset + 0.02).abs() < 0.002, "{plane:?}");
        assert_eq!(s.objects.len(), 3, "camera {camera}");
        let mut found = Vec::new();
        for o in &s.objects {
            let mut count = [0usize; 4];
            for &i in o {
                count[labels[i] as usize] += 1;
            }
            let (label, n) = count.iter().enumerate().max_by_key(|(_, n)| **n).unwrap();
            assert!(
                label > 0 && *n * 100 >= 95 * o.len(),
                "camera {camera}: {count:?}"
            );
            found.push(label);
        }
        found.sort_unstable();
        assert_eq!(found, [1, 2, 3], "every object found once");
    }
    // A scene file with neither a table nor an object is refused.
    let empty = dir.path().join("empty.toml");
    std::fs::write(&empty, "").unwrap();
    let err = common::cli(["scan", "--scene"])
        .arg(&empty)
        .args(["--camera", "0,0,1", "--out"])
        .arg(dir.path().join("x.ply"))
        .fails();
    assert!(err.contains("neither"), "{err}");
}

#[test]
fn plan_takes_the_labels_of_a_scanned_scene() {
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.0);
    let view = common::scan_view(&scene, "0.4,0.0,0.5");
    let out = dir.path().join("plan");
    common::graspmap(&[
        "-q",
        "plan",
        view.to_str().unwrap(),
        "--segment",
        "labels",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let objects = json["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 3);
    assert_eq!(
        objects
            .iter()
            .map(|o| o["label"].as_u64().unwrap())
            .collect::<Vec<_>>(),
        [1, 2, 3]
    );
    let plane = json["plane"].as_array().unwrap();
    assert!(
        (plane[2].as_f64().unwrap() - 1.0).abs() < 1e-3 && plane[3].as_f64().unwrap().abs() < 1e-3,
        "{plane:?}"
    );
    // A file without labels: a clear error.
    let bare = dir.path().join("bare.xyz");
    std::fs::write(&bare, "0 0 0\n1 0 0\n0 1 0\n").unwrap();
    let err = common::cli(["plan"])
        .arg(&bare)
        .args(["--segment", "labels", "--out"])
        .arg(dir.path().join("x"))
        .fails();
    assert!(err.contains("no label field"), "{err}");
}

#[test]
fn labels_survive_every_ply_and_pcd_encoding() {
    use graspmap::cloud::{encode_labelled, CloudFormat, Encoding, PcdData};
    let dir = common::tempdir();
    let points: Vec<Vec3> = (0..50)
        .map(|i| Vec3::new(i as f32 * 0.01, (i % 7) as f32 * 0.02, 0.3))
        .collect();
    let normals = vec![Vec3::Z; points.len()];
    let labels: Vec<u32> = (0..50).map(|i| (i % 4) as u32 * 1000).collect();
    for (name, format) in [
        ("a.ply", CloudFormat::Ply(Encoding::Ascii)),
        ("b.ply", CloudFormat::Ply(Encoding::BinaryLe)),
        ("c.ply", CloudFormat::Ply(Encoding::BinaryBe)),
        ("a.pcd", CloudFormat::Pcd(PcdData::Ascii)),
        ("b.pcd", CloudFormat::Pcd(PcdData::Binary)),
        ("c.pcd", CloudFormat::Pcd(PcdData::BinaryCompressed)),
    ] {
        let path = dir.path().join(name);
        std::fs::write(
            &path,
            encode_labelled(&points, &normals, &labels, format, CAMERA),
        )
        .unwrap();
        let c = graspmap::cloud::load(&path, &Default::default()).unwrap();
        let want: Vec<i64> = labels.iter().map(|l| *l as i64).collect();
        assert_eq!(c.labels.as_deref(), Some(&want[..]), "{name}");
        assert_eq!(c.points.len(), 50);
        assert_eq!(c.viewpoint, Some(CAMERA), "{name}");
    }
    // A label that is not a whole number is named.
    let bad = dir.path().join("bad.pcd");
    std::fs::write(&bad, "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n0 0 0 1\n1 0 0 1.5\n").unwrap();
    let e = graspmap::cloud::load(&bad, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("label 1.5") && e.contains("point 1"), "{e}");
}

/// The objects of a scene file as surface points, one set per label (1, 2, …): each placed
/// mesh whole, seen or not.
fn whole_objects(scene: &std::path::Path, n: usize) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
    let (vertices, faces, labels) = graspmap::cloud::scan::load_scene(scene).unwrap();
    let top = labels.iter().copied().max().unwrap();
    (1..=top)
        .map(|k| {
            let own: Vec<[u32; 3]> = faces
                .iter()
                .zip(&labels)
                .filter(|(_, l)| **l == k)
                .map(|(f, _)| *f)
                .collect();
            graspmap::cloud::sample_surface(&vertices, &own, n, u64::from(k))
        })
        .collect()
}

#[test]
fn no_grasp_planned_in_a_view_collides_with_the_whole_scene() {
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.0);
    let view = common::scan_view(&scene, "0.4,0.0,0.5");
    let out = dir.path().join("plan");
    common::graspmap(&[
        "-q",
        "plan",
        view.to_str().unwrap(),
        "--camera",
        "file",
        "--backend",
        "cpu",
        "--top",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(out.join("plan.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 5, "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let whole = whole_objects(&scene, 20_000);
    let mean = |p: &[Vec3]| p.iter().sum::<Vec3>() / p.len() as f32;
    let write = |path: &std::path::Path, points: &[Vec3], normals: &[Vec3]| {
        std::fs::write(
            path,
            graspmap::cloud::encode(
                points,
                Some(normals),
                graspmap::cloud::CloudFormat::Ply(graspmap::cloud::Encoding::BinaryLe),
            ),
        )
        .unwrap();
    };
    let mut checked = 0;
    for (o, object) in json["objects"].as_array().unwrap().iter().enumerate() {
        let label = o + 1;
        let centre = json_vec3(&object["centre"]);
        // The placed mesh nearest the centre of the points plan saw.
        let k = (0..whole.len())
            .min_by(|&a, &b| {
                mean(&whole[a].0)
                    .distance(centre)
                    .total_cmp(&mean(&whole[b].0).distance(centre))
            })
            .unwrap();
        let poses: Vec<String> = rows
            .iter()
            .filter(|r| r[col("object")] == label.to_string())
            .map(|r| {
                ["px", "py", "pz", "qx", "qy", "qz", "qw"]
                    .map(|n| r[col(n)].clone())
                    .join(",")
            })
            .collect();
        if poses.is_empty() {
            continue;
        }
        let d = dir.path().join(format!("object{label}"));
        std::fs::create_dir_all(&d).unwrap();
        write(&d.join("object.ply"), &whole[k].0, &whole[k].1);
        let (others, other_normals): (Vec<Vec3>, Vec<Vec3>) = (0..whole.len())
            .filter(|&i| i != k)
            .flat_map(|i| whole[i].0.iter().copied().zip(whole[i].1.iter().copied()))
            .unzip();
        write(&d.join("others.ply"), &others, &other_normals);
        std::fs::write(
            d.join("poses.csv"),
            format!("px,py,pz,qx,qy,qz,qw\n{}\n", poses.join("\n")),
        )
        .unwrap();
        common::graspmap(&[
            "-q",
            "score",
            d.join("object.ply").to_str().unwrap(),
            "--poses",
            d.join("poses.csv").to_str().unwrap(),
            "--obstacles",
            d.join("others.ply").to_str().unwrap(),
            "--plane",
            "0,0,1,0",
            "--backend",
            "cpu",
            "--out",
            d.join("map").to_str().unwrap(),
        ]);
        let map = std::fs::read_to_string(d.join("map").join("map.csv")).unwrap();
        let mh: Vec<&str> = map.lines().next().unwrap().split(',').collect();
        let status = mh.iter().position(|h| *h == "status").unwrap();
        for line in map.lines().skip(1) {
            let s = line.split(',').nth(status).unwrap();
            assert_ne!(s, "collision", "object {label}: {line}");
            checked += 1;
        }
    }
    assert_eq!(checked, 5, "every grasp rescored");
}

/// The best value of `column` among the `ok` rows of a CSV with a `status` column.
fn best_ok(csv: &str, column: &str, only: Option<(&str, &str)>) -> f32 {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (status, value) = (header.iter().position(|h| *h == "status"), col(column));
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|r| status.is_none_or(|s| r[s] == "ok"))
        .filter(|r| only.is_none_or(|(name, want)| r[col(name)] == want))
        .map(|r| r[value].parse::<f32>().unwrap())
        .fold(f32::NEG_INFINITY, f32::max)
}

#[test]
fn plan_finds_nearly_the_best_grasp_a_dense_map_of_each_object_finds() {
    use graspmap::cloud::{encode_mesh, generate::mesh, CloudFormat, Encoding};
    let dir = common::tempdir();
    let mut text = String::from("[table]\nheight = 0.0\nsize = [0.6, 0.5]\n");
    // Rounded objects a single view can grasp: an apple, a larger one tipped over, a sphere,
    // a lying and a standing ellipsoid (the generated meshes scaled).
    for (name, shape, scale, at, rpy) in [
        (
            "apple",
            Shape::Apple,
            Vec3::ONE,
            [-0.15f32, -0.12],
            [0.0f32, 0.0, 0.0],
        ),
        (
            "big_apple",
            Shape::Apple,
            Vec3::splat(1.25),
            [0.0, -0.12],
            [40.0, 0.0, 20.0],
        ),
        (
            "sphere",
            Shape::Sphere(0.03),
            Vec3::ONE,
            [0.15, -0.12],
            [0.0; 3],
        ),
        (
            "ellipsoid",
            Shape::Sphere(0.025),
            Vec3::new(1.5, 0.8, 0.9),
            [-0.1, 0.1],
            [0.0, 0.0, 30.0],
        ),
        (
            "egg",
            Shape::Sphere(0.02),
            Vec3::new(1.0, 1.0, 1.6),
            [0.1, 0.1],
            [0.0; 3],
        ),
    ] {
        let (mut vertices, faces) = mesh(shape);
        for v in &mut vertices {
            *v *= scale;
        }
        let turn = Quat::from_euler(
            glam::EulerRot::ZYX,
            rpy[2].to_radians(),
            rpy[1].to_radians(),
            rpy[0].to_radians(),
        );
        let lowest = vertices
            .iter()
            .map(|v| (turn * *v).z)
            .fold(f32::INFINITY, f32::min);
        std::fs::write(
            dir.path().join(format!("{name}.ply")),
            encode_mesh(&vertices, None, &faces),
        )
        .unwrap();
        text += &format!(
            "\n[[object]]\nmesh = \"{name}.ply\"\nposition = [{}, {}, {}]\nrpy = [{:.1}, {:.1}, {:.1}]\n",
            at[0],
            at[1],
            0.001 - lowest,
            rpy[0],
            rpy[1],
            rpy[2]
        );
    }
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let camera = "0.45,0.0,0.5";
    let view = common::scan_view(&scene, camera);
    let out = dir.path().join("plan");
    common::graspmap(&[
        "-q",
        "plan",
        view.to_str().unwrap(),
        "--segment",
        "labels",
        "--camera",
        "file",
        // Every object's best grasp listed (the ranking is across objects), with no
        // clearance and distinct grasps of any distance, as the dense map has them; ranked
        // by p_hold alone (SPEC §15), as the dense map is.
        "--depth-scale",
        "0",
        "--top",
        "100000",
        "--clearance",
        "0",
        "--table-clearance",
        "0",
        "--min-distance",
        "0",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    let plan_csv = std::fs::read_to_string(out.join("plan.csv")).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let plane: Vec<String> = json["plane"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    // Gravity as plan takes it: minus the plane's normal.
    let gravity: Vec<String> = json["plane"].as_array().unwrap()[..3]
        .iter()
        .map(|v| (-v.as_f64().unwrap()).to_string())
        .collect();
    let cloud = graspmap::cloud::load(&view, &Default::default()).unwrap();
    let labels = cloud.labels.clone().unwrap();
    let ply = |points: Vec<Vec3>, normals: Vec<Vec3>| {
        graspmap::cloud::encode(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
        )
    };
    let mut found = Vec::new();
    for label in 1..=5i64 {
        let pick = |keep: &dyn Fn(i64) -> bool| -> (Vec<Vec3>, Vec<Vec3>) {
            (0..labels.len())
                .filter(|&i| keep(labels[i]))
                .map(|i| (cloud.points[i], cloud.normals[i]))
                .unzip()
        };
        let (points, normals) = pick(&|l| l == label);
        let (others, other_normals) = pick(&|l| l != 0 && l != label);
        let d = dir.path().join(format!("dense{label}"));
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("object.ply"), ply(points, normals)).unwrap();
        std::fs::write(d.join("others.ply"), ply(others, other_normals)).unwrap();
        common::graspmap(&[
            "-q",
            "map",
            d.join("object.ply").to_str().unwrap(),
            "--directions",
            "4096",
            "--rolls",
            "16",
            "--radius",
            "auto",
            "--camera",
            camera,
            "--obstacles",
            d.join("others.ply").to_str().unwrap(),
            "--plane",
            &plane.join(","),
            "--gravity",
            &gravity.join(","),
            "--no-render",
            "--backend",
            "cpu",
            "--out",
            d.join("map").to_str().unwrap(),
        ]);
        let dense = best_ok(
            &std::fs::read_to_string(d.join("map").join("map.csv")).unwrap(),
            "p_hold",
            None,
        );
        let planned = best_ok(&plan_csv, "p_hold", Some(("object", &label.to_string())));
        eprintln!("object {label}: plan {planned}, dense map {dense}");
        found.push((label, planned, dense));
    }
    for (label, planned, dense) in found {
        assert!(dense > 0.0, "object {label}: the dense map finds a grasp");
        assert!(
            planned >= 0.98 * dense,
            "object {label}: plan's best p_hold {planned} < 98 % of the dense map's {dense}"
        );
    }
}

/// The rows of a `plan.csv` as (pose, contact midpoint).
fn planned(csv: &str) -> Vec<(Pose, Vec3)> {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    csv.lines()
        .skip(1)
        .map(|l| {
            let r: Vec<f32> = l
                .split(',')
                .map(|v| v.parse().unwrap_or(f32::NAN))
                .collect();
            let v =
                |names: [&str; 3]| Vec3::new(r[col(names[0])], r[col(names[1])], r[col(names[2])]);
            let pose = Pose {
                origin: v(["px", "py", "pz"]),
                rotation: Quat::from_xyzw(r[col("qx")], r[col("qy")], r[col("qz")], r[col("qw")]),
            };
            (
                pose,
                0.5 * (v(["p1x", "p1y", "p1z"]) + v(["p2x", "p2y", "p2z"])),
            )
        })
        .collect()
}

/// A column of `plan.csv`'s text, row by row.
fn column(csv: &str, name: &str) -> Vec<f32> {
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let c = header.iter().position(|h| *h == name).unwrap();
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn a_die_and_a_plate_on_the_table_get_fingertip_grasps_that_clear_it() {
    use graspmap::cloud::{encode_mesh, generate::mesh};
    // A 17 mm die and a 6 mm plate of 8 × 5 cm, each alone on the table: the palm cannot
    // come within R_max + 5 mm of them and keep its 60 mm fingers above the table, so only
    // fingertip grasps, stopped at the table, take them.
    for (name, size, up) in [
        ("die", Vec3::splat(0.017), "0.008"),
        ("plate", Vec3::new(0.08, 0.05, 0.006), "0.004"),
    ] {
        let dir = common::tempdir();
        let (vertices, faces) = mesh(Shape::Box(size));
        std::fs::write(
            dir.path().join("box.ply"),
            encode_mesh(&vertices, None, &faces),
        )
        .unwrap();
        let scene = dir.path().join("scene.toml");
        std::fs::write(
            &scene,
            format!(
                "[table]\nheight = 0.0\nsize = [0.6, 0.6]\n\n[[object]]\nmesh = \"box.ply\"\nposition = [0.0, 0.0, {}]\n",
                size.z / 2.0
            ),
        )
        .unwrap();
        let view = common::scan_view(&scene, "0.35,0.1,0.35");
        let table = Plane::new(Vec3::Z, 0.0).unwrap();
        let params = common::params(0.1, 0.001);
        // The plan's grasps and how far above the table each keeps the gripper.
        let run = |extra: &[&str]| {
            let out = dir.path().join(format!("plan{}", extra.len()));
            let mut args = vec!["-q", "plan", view.to_str().unwrap(), "--camera", "file"];
            args.extend_from_slice(extra);
            args.extend(["--backend", "cpu", "--out", out.to_str().unwrap()]);
            common::graspmap(&args);
            let text = std::fs::read_to_string(out.join("plan.csv")).unwrap();
            let grasps = planned(&text);
            let heights: Vec<f32> = grasps
                .iter()
                .map(|(pose, _)| graspmap::score::cpu::clearance_of(&params, &table, &pose.frame()))
                .collect();
            (text, grasps, heights)
        };
        let (text, grasps, heights) = run(&[]);
        assert!(!grasps.is_empty(), "{name}: a grasp");
        // --table-clearance (2 mm by default) keeps the whole gripper that far above the
        // table, and a larger one raises the lowest grasp.
        let (_, higher, raised) = run(&["--table-clearance", up]);
        assert!(!higher.is_empty(), "{name}: a grasp {up} m up");
        let lowest = |h: &[f32]| h.iter().copied().fold(f32::INFINITY, f32::min);
        let up: f32 = up.parse().unwrap();
        assert!(lowest(&raised) >= up - 1e-5, "{name}: {raised:?}");
        assert!(lowest(&heights) < up, "{name}: {heights:?}");
        let mu_min = column(&text, "mu_min");
        let mut rescored = 0;
        for (k, ((pose, _), &clearance)) in grasps.iter().zip(&heights).enumerate() {
            assert!(
                (0.002 - 1e-5..0.03).contains(&clearance),
                "{name}: grasp {k}: the fingertips {clearance} m above the table"
            );
            // A pose no friction closes (a contact's normal at 90° or more from the closing,
            // mu_min's 10⁶: a pinch across a corner of the 3 mm by which the prediction is
            // grown) is returned when too few others are ok, and may close on nothing.
            if mu_min[k] >= 1e6 {
                continue;
            }
            rescored += 1;
            // Rescored on the whole box with the table: the pose is ok.
            let (points, normals) = generate(Shape::Box(size), 20_000, 0.0, 0);
            let points: Vec<Vec3> = points.iter().map(|p| *p + Vec3::Z * size.z / 2.0).collect();
            let mut scene = Scene::new(&points, &normals, &[]);
            scene.plane = Some(table);
            let r = score_cpu(&scene, &params, &[*pose], None, &|_| {});
            assert_eq!(
                r[0].status,
                Status::Ok,
                "{name}: grasp {k} on the whole box"
            );
        }
        assert!(rescored > 0, "{name}: every grasp has mu_min 10⁶");
    }
}

#[test]
fn plan_returns_distinct_grasps_unless_told_otherwise() {
    let dir = common::tempdir();
    let scene = dir.path().join("scene.ply");
    write_scene(&scene, CAMERA);
    let run = |name: &str, min: &str| {
        let out = dir.path().join(name);
        common::graspmap(&[
            "-q",
            "plan",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--top",
            "8",
            "--min-distance",
            min,
            "--out",
            out.to_str().unwrap(),
        ]);
        planned(&std::fs::read_to_string(out.join("plan.csv")).unwrap())
    };
    let distinct = run("distinct", "0.02");
    assert_eq!(distinct.len(), 8);
    for (i, a) in distinct.iter().enumerate() {
        for b in &distinct[..i] {
            assert!(
                a.1.distance(b.1) >= 0.02,
                "contact midpoints {} and {} too close",
                a.1,
                b.1
            );
        }
    }
    // Without the distance, the same contacts come back at other rolls and depths.
    let any = run("any", "0");
    let close = any
        .iter()
        .enumerate()
        .any(|(i, a)| any[..i].iter().any(|b| a.1.distance(b.1) < 0.02));
    assert!(close, "some of the best grasps share their contacts");
}

/// A wall of points facing the camera at `x`, across `y0..y1`, `z` 0–4 cm (2 mm apart).
fn wall(x: f32, y0: f32, y1: f32) -> Vec<Vec3> {
    let mut p = Vec::new();
    let mut y = y0;
    while y <= y1 {
        for k in 0..=20 {
            p.push(Vec3::new(x, y, 0.002 * k as f32));
        }
        y += 0.002;
    }
    p
}

/// In a scene another object hides space from the camera too (SPEC §10, §15): a location
/// behind it is unseen for the object planned, though no point of the object's own lies
/// along that ray; a virtual camera (not among the real ones) saw the object alone.
#[test]
fn space_behind_another_object_of_the_scene_is_unseen() {
    let camera = Vec3::new(0.5, 0.0, 0.02);
    let object = wall(0.0, -0.02, 0.02);
    let other = wall(0.2, 0.05, 0.09);
    // On the ray from the camera through the other object's middle, 10 cm behind it.
    let through = Vec3::new(0.2, 0.07, 0.02);
    let behind = camera + (through - camera) * ((0.1 - camera.x) / (through.x - camera.x));
    let alpha = [0.002 / 0.5];
    let views = |occluders: &[Vec3], seen_by: std::ops::Range<usize>| {
        graspmap::views::Views::build_in_scene(
            &object,
            occluders,
            seen_by,
            &[camera],
            &alpha,
            Vec3::ZERO,
            0.002,
            false,
        )
        .unwrap()
    };
    assert!(views(&other, 0..1).unseen(behind), "{behind}");
    assert!(!views(&[], 0..0).unseen(behind));
    assert!(
        !views(&other, 0..0).unseen(behind),
        "a virtual camera saw no occluder"
    );
    // In front of the other object it is seen free.
    let front = camera + (through - camera) * 0.5;
    assert!(!views(&other, 0..1).unseen(front));
    // `prepare_parts` (plan's per-object preparation) hands the other objects to the real
    // cameras.
    let cloud = graspmap::cloud::from_raw(
        std::path::Path::new("object"),
        graspmap::cloud::RawCloud {
            positions: object.clone(),
            normals: Some(vec![Vec3::X; object.len()]),
            faces: Vec::new(),
            colors: None,
            viewpoint: Some(camera),
            labels: None,
        },
        &graspmap::cloud::LoadOptions::default(),
    )
    .unwrap();
    let mut inputs = graspmap::Inputs::new("object");
    inputs.cameras = vec![graspmap::map::pipeline::CameraSource::At(camera)];
    let prepared = graspmap::map::pipeline::prepare_parts(&inputs, cloud.clone(), other).unwrap();
    assert!(prepared.scene.views.unseen(behind));
    let alone = graspmap::map::pipeline::prepare_parts(&inputs, cloud, Vec::new()).unwrap();
    assert!(!alone.scene.views.unseen(behind));
}

/// `--support`'s neighbour counts are the brute-force count: the same object, contact
/// midpoints within 5 mm, approaches within acos 0.7, the grasp itself included.
#[test]
fn support_counts_are_the_brute_force_counts() {
    use graspmap::workflows::plan::{support_counts, Grasp, SUPPORT_COS, SUPPORT_RADIUS};
    let mut state = 7u64;
    let mut u = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let grasps: Vec<Grasp> = (0..600)
        .map(|i| {
            let mid = Vec3::new(u(), u(), u()) * 0.03;
            let axis = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5).normalize_or(Vec3::X);
            let result = PoseResult {
                p1: mid - Vec3::X * 0.02,
                p2: mid + Vec3::X * 0.02,
                ..Default::default()
            };
            Grasp {
                object: 1 + i % 2,
                index: i,
                pose: Pose {
                    origin: mid,
                    rotation: Quat::from_axis_angle(axis, 3.0 * u()),
                },
                result,
                score: u(),
                predicted: false,
                shifted: None,
            }
        })
        .collect();
    let counts = support_counts(&grasps);
    let mid = |g: &Grasp| 0.5 * (g.result.p1 + g.result.p2);
    let a = |g: &Grasp| g.pose.rotation * Vec3::Z;
    for (g, &n) in grasps.iter().zip(&counts) {
        let brute = grasps
            .iter()
            .filter(|h| {
                h.object == g.object
                    && mid(h).distance(mid(g)) < SUPPORT_RADIUS
                    && a(h).dot(a(g)) > SUPPORT_COS
            })
            .count();
        assert_eq!(n, brute);
    }
    assert!(
        counts.iter().all(|&n| n >= 1),
        "a grasp is its own neighbour"
    );
    assert!(counts.iter().any(|&n| n >= 3), "{counts:?}");
}

/// `--support W` ranks by logit(p_hold) + W ln(1 + n): its top 5 are those a brute-force
/// twin picks from every `ok` pose the plan scored (plan's whole pool, `--top` past its size
/// and `--min-distance 0`), counting each pose's neighbours and keeping grasps 2 cm apart;
/// a negative weight, or one with another measure, is refused before anything is written.
#[test]
fn plan_support_ranks_by_p_holds_logit_and_the_neighbours() {
    use graspmap::workflows::plan::{SUPPORT_COS, SUPPORT_RADIUS};
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.0);
    let view = common::scan_view(&scene, "0.4,0.0,0.5");
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "-q",
            "plan",
            view.to_str().unwrap(),
            "--camera",
            "file",
            "--depth-scale",
            "0",
            "--backend",
            "cpu",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        common::graspmap(&args);
        let text = std::fs::read_to_string(out.join("plan.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        (header, rows)
    };
    let (header, pool) = run("pool", &["--top", "1000000", "--min-distance", "0"]);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (object, pose, p_hold) = (col("object"), col("pose"), col("p_hold"));
    let mid = |r: &Vec<f64>| {
        let c = |n: &str| r[col(n)] as f32;
        0.5 * (Vec3::new(c("p1x"), c("p1y"), c("p1z")) + Vec3::new(c("p2x"), c("p2y"), c("p2z")))
    };
    let approach = |r: &Vec<f64>| {
        Vec3::new(
            r[col("ax")] as f32,
            r[col("ay")] as f32,
            r[col("az")] as f32,
        )
    };
    assert!(pool.len() > 50, "{} ok poses", pool.len());
    let w = 3.0f32;
    let mut ranked: Vec<(f32, usize, usize)> = pool
        .iter()
        .map(|r| {
            let n = pool
                .iter()
                .filter(|h| {
                    h[object] == r[object]
                        && mid(h).distance(mid(r)) < SUPPORT_RADIUS
                        && approach(h).dot(approach(r)) > SUPPORT_COS
                })
                .count();
            let p = (r[p_hold] as f32).clamp(1e-6, 1.0 - 1e-6);
            (
                (p / (1.0 - p)).ln() + w * (n as f32).ln_1p(),
                r[object] as usize,
                r[pose] as usize,
            )
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let by_key = |o: usize, i: usize| {
        pool.iter()
            .find(|r| r[object] as usize == o && r[pose] as usize == i)
            .unwrap()
    };
    let mut twin: Vec<(usize, usize)> = Vec::new();
    for &(_, o, i) in &ranked {
        if twin.len() == 5 {
            break;
        }
        let m = mid(by_key(o, i));
        if twin
            .iter()
            .all(|&(a, b)| mid(by_key(a, b)).distance(m) >= 0.02)
        {
            twin.push((o, i));
        }
    }
    let (_, supported) = run("supported", &["--support", "3"]);
    let got: Vec<(usize, usize)> = supported
        .iter()
        .map(|r| (r[object] as usize, r[pose] as usize))
        .collect();
    assert_eq!(got, twin);
    let (_, plain) = run("plain", &[]);
    let plain: Vec<(usize, usize)> = plain
        .iter()
        .map(|r| (r[object] as usize, r[pose] as usize))
        .collect();
    assert_ne!(plain, got, "the neighbours changed nothing on this view");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("supported").join("plan.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["support"].as_f64(), Some(3.0));
    for (args, said) in [
        (&["--support=-1"][..], "support"),
        (&["--support", "0.5", "--measure", "fca"][..], "p_hold"),
    ] {
        let refused = dir.path().join("refused");
        let err = common::cli(["plan"])
            .arg(&view)
            .args(["--camera", "file"])
            .args(args)
            .arg("--out")
            .arg(&refused)
            .fails();
        assert!(err.contains(said), "{args:?}: {err}");
        assert!(!refused.exists());
    }
}

#[test]
fn a_noisy_tables_band_follows_its_noise_so_no_piece_of_it_is_an_object() {
    use graspmap::cloud::scan::{load_scene, scan_mesh_labelled, DepthNoise, ScanCamera};
    use graspmap::cloud::segment::{segment_plane, SegmentOptions, FLAT_BANDS, NOISE_SIGMAS};
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.0);
    let (vertices, faces, labels) = load_scene(&scene).unwrap();
    let mut camera = ScanCamera::new(Vec3::new(0.4, 0.0, 0.5), Vec3::new(0.0, 0.0, 0.03));
    // Noiseless: the band is the tolerance, and the table shows no noise.
    let (points, _, _) = scan_mesh_labelled(&vertices, &faces, &labels, &camera).unwrap();
    let o = SegmentOptions::default();
    let s = segment_plane(&points, Some(camera.position), &o).unwrap();
    assert_eq!(s.objects.len(), 3);
    assert!(
        s.table_noise < 1e-4 && s.plane_band == o.plane_tolerance,
        "{} {}",
        s.table_noise,
        s.plane_band
    );
    // DexNet's noise, in views with its smooth field: the band widens to 3σ of the table's
    // noise, and each object found is mostly an object's points, the three of them found.
    camera.noise = DepthNoise::Dex;
    let mut checked = 0;
    for seed in 0..12 {
        if graspmap::cloud::scan::dex_noise(640, 480, seed)
            .1
            .is_empty()
        {
            continue;
        }
        camera.seed = seed;
        let (points, _, point_labels) =
            scan_mesh_labelled(&vertices, &faces, &labels, &camera).unwrap();
        let s = segment_plane(&points, Some(camera.position), &o).unwrap();
        assert!(
            s.table_noise > 0.002 && s.table_noise < 0.006,
            "seed {seed}: {}",
            s.table_noise
        );
        assert!((s.plane_band - (NOISE_SIGMAS as f32 * s.table_noise).min(0.025)).abs() < 1e-6);
        for idx in &s.objects {
            let on_objects = idx.iter().filter(|&&i| point_labels[i] > 0).count();
            assert!(
                2 * on_objects > idx.len(),
                "seed {seed}: an object of table points"
            );
        }
        assert_eq!(s.objects.len(), 3, "seed {seed}");
        // The band applied: every object rises above FLAT_BANDS bands.
        let p = s.plane.unwrap();
        for idx in &s.objects {
            let top = idx
                .iter()
                .map(|&i| p.normal.dot(points[i]) + p.offset)
                .fold(0.0, f32::max);
            assert!(top > FLAT_BANDS as f32 * s.plane_band);
        }
        checked += 1;
    }
    assert!(checked >= 3, "{checked} views with a field");
}

/// Where a hand moving in along `approach` from 5 cm back stops in the true scene (`dir`'s
/// `true.ply`, the table `z = 0`): the status of the last pose before its first collision.
fn stop_in_truth(dir: &std::path::Path, name: &str, pose: [f32; 7]) -> String {
    let q = Quat::from_xyzw(pose[3], pose[4], pose[5], pose[6]);
    let a = q * Vec3::Z;
    let rows: Vec<String> = (0..=10)
        .rev()
        .map(|k| {
            let o = Vec3::new(pose[0], pose[1], pose[2]) - a * (k as f32 * 0.005);
            format!("{},{},{},{},{},{},{}", o.x, o.y, o.z, q.x, q.y, q.z, q.w)
        })
        .collect();
    let poses = dir.join(format!("{name}.csv"));
    std::fs::write(
        &poses,
        format!("px,py,pz,qx,qy,qz,qw\n{}\n", rows.join("\n")),
    )
    .unwrap();
    let out = dir.join(name);
    common::graspmap(&[
        "-q",
        "score",
        dir.join("true.ply").to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
        "--plane",
        "0,0,1,0",
        "--gripper",
        "franka-hand",
        "--backend",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    let map = std::fs::read_to_string(out.join("map.csv")).unwrap();
    let header: Vec<&str> = map.lines().next().unwrap().split(',').collect();
    let status = header.iter().position(|h| *h == "status").unwrap();
    let statuses: Vec<String> = map
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(status).unwrap().to_string())
        .collect();
    match statuses.iter().position(|s| s == "collision") {
        Some(0) => "blocked".into(),
        Some(k) => statuses[k - 1].clone(),
        None => statuses.last().unwrap().clone(),
    }
}

/// Views of the test scene scaled 3 % about their camera (a depth camera's scale error):
/// `plan --depth-scale 0.03`'s first grasp, executed in the true scene as SPEC §18 does
/// (in along the approach until the first contact), closes on an object more often than
/// the unchecked plan's.
#[test]
fn depth_scale_picks_grasps_that_still_close_on_an_object_when_the_view_is_scaled() {
    let dir = common::tempdir();
    let scene = common::scene_file(dir.path(), 0.0);
    let whole = whole_objects(&scene, 20_000);
    let (points, normals): (Vec<Vec3>, Vec<Vec3>) = whole
        .iter()
        .flat_map(|(p, n)| p.iter().copied().zip(n.iter().copied()))
        .unzip();
    std::fs::write(
        dir.path().join("true.ply"),
        graspmap::cloud::encode(
            &points,
            Some(&normals),
            graspmap::cloud::CloudFormat::Ply(graspmap::cloud::Encoding::BinaryLe),
        ),
    )
    .unwrap();
    let (mut held, mut views) = ([0usize; 2], 0);
    for (c, camera) in [Vec3::new(0.4, 0.0, 0.5), Vec3::new(-0.3, 0.3, 0.45)]
        .into_iter()
        .enumerate()
    {
        let at = format!("{},{},{}", camera.x, camera.y, camera.z);
        let view = common::scan_view(&scene, &at);
        let cloud = graspmap::cloud::load(&view, &Default::default()).unwrap();
        for g in [0.97f32, 1.03] {
            // The depth image `g` times too deep: every point that much farther along its ray.
            let scaled: Vec<Vec3> = cloud
                .points
                .iter()
                .map(|p| camera + g * (*p - camera))
                .collect();
            let path = dir.path().join(format!("view{c}_{g}.ply"));
            std::fs::write(
                &path,
                graspmap::cloud::encode(
                    &scaled,
                    Some(&cloud.normals),
                    graspmap::cloud::CloudFormat::Ply(graspmap::cloud::Encoding::BinaryLe),
                ),
            )
            .unwrap();
            views += 1;
            for (i, scale) in ["0", "0.03"].into_iter().enumerate() {
                let out = dir.path().join(format!("plan{c}_{g}_{scale}"));
                common::graspmap(&[
                    "-q",
                    "plan",
                    path.to_str().unwrap(),
                    "--camera",
                    &at,
                    "--gripper",
                    "franka-hand",
                    "--depth-scale",
                    scale,
                    "--top",
                    "1",
                    "--no-render",
                    "--backend",
                    "cpu",
                    "--out",
                    out.to_str().unwrap(),
                ]);
                let text = std::fs::read_to_string(out.join("plan.csv")).unwrap();
                let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
                let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
                let col = |n: &str| row[header.iter().position(|h| *h == n).unwrap()];
                let pose =
                    ["px", "py", "pz", "qx", "qy", "qz", "qw"].map(|n| col(n).parse().unwrap());
                let status = stop_in_truth(dir.path(), &format!("exec{c}_{g}_{scale}"), pose);
                eprintln!("camera {c}, g {g}, --depth-scale {scale}: {status}");
                held[i] += usize::from(status == "ok");
            }
        }
    }
    // Measured: 1 of 4 unchecked, 4 of 4 checked.
    assert!(
        held[1] > held[0] && held[1] >= views - 1,
        "{held:?} of {views}"
    );
}
