//! The scorer against closed forms: a sphere, a box, and hand-placed poses of every status.

mod common;

use glam::Vec3;
use graspmap::cloud::generate::{generate, Shape};
use graspmap::score::{cpu, score_cpu};
use graspmap::{Pose, Status};

fn top_down(origin: Vec3, closing: Vec3) -> Pose {
    Pose::from_axes(origin, closing, -Vec3::Z)
}

#[test]
fn sphere_fca_and_sd_match_the_closed_form() {
    let r = 0.03;
    let (points, normals) = common::sphere(400_000, r);
    let scene = common::scene(&points, &normals);
    let params = common::params(2.0 * r, 0.0);
    let friction = 0.5f32.atan();
    let lf = params.gripper.pad().length;
    for h in [0.002f32, 0.005, 0.008, 0.012] {
        for roll in [0.0f32, 0.7, 2.0] {
            let pose = top_down(
                Vec3::new(0.0, 0.0, h + lf),
                Vec3::new(roll.cos(), roll.sin(), 0.0),
            );
            let res = cpu::score_pose(&scene, &params, &pose.frame());
            assert_eq!(res.status, Status::Ok, "h {h} roll {roll}");
            let fca = (friction - (h / r).asin()) / friction;
            assert!(
                (res.fca - fca).abs() < 0.02,
                "h {h}: FCA {} vs closed form {fca}",
                res.fca
            );
            assert!((res.sd - h).abs() < 0.0005, "h {h}: SD {} vs {h}", res.sd);
            assert!(
                (res.width - 2.0 * (r * r - h * h).sqrt()).abs() < 0.0005,
                "width {}",
                res.width
            );
        }
    }
}

#[test]
fn box_across_two_faces_is_force_closure_with_the_offset_as_sd() {
    let size = Vec3::new(0.06, 0.05, 0.04);
    let (points, normals) = generate(Shape::Box(size), 3700, 0.0, 0);
    let scene = common::scene(&points, &normals);
    let params = common::params(size.length(), 0.0005);
    for dy in [0.0f32, 0.004, -0.008, 0.012] {
        let pose = top_down(Vec3::new(0.0, dy, size.z / 2.0 + 0.005), Vec3::X);
        let res = cpu::score_pose(&scene, &params, &pose.frame());
        assert_eq!(res.status, Status::Ok);
        assert!((res.fca - 1.0).abs() < 1e-5, "dy {dy}: FCA {}", res.fca);
        assert!(res.fc == 1.0 && res.mu_min < 1e-5);
        let line_offset = Vec3::new(
            0.0,
            (res.p1.y + res.p2.y) / 2.0,
            (res.p1.z + res.p2.z) / 2.0,
        )
        .length();
        assert!(
            (res.sd - line_offset).abs() < 1e-5,
            "SD {} vs line offset {line_offset}",
            res.sd
        );
        assert!(
            (res.sd - dy.abs()).abs() < 0.0011,
            "SD {} vs dy {dy}",
            res.sd
        );
        assert!((res.width - size.x).abs() < 1e-5);
        let expected_sdw = (0.01 - res.sd).max(0.0) / 0.01;
        assert!((res.sdw - expected_sdw).abs() < 1e-5);
        let q_fw = if expected_sdw > 0.0 {
            0.5 + 0.5 * expected_sdw
        } else {
            0.0
        };
        assert!(
            (res.q_fw - q_fw).abs() < 1e-5,
            "dy {dy}: Q_FW {} vs {q_fw}",
            res.q_fw
        );
        // A vertical approach has b = a × c = −y ⟂ u_p = z: PAO = 0, so Q_FSP is cropped to 0.
        assert!(
            res.pao < 1e-6 && res.q_fsp == 0.0,
            "PAO {} Q_FSP {}",
            res.pao,
            res.q_fsp
        );
        let q_fs = 0.5 * res.fca + 0.5 * (1.0 - res.sd / (size.length() / 2.0));
        assert!(
            (res.q_fs - q_fs).abs() < 1e-5,
            "Q_FS {} vs {q_fs}",
            res.q_fs
        );
    }
}

#[test]
fn hand_placed_poses_get_every_status() {
    let size = Vec3::new(0.06, 0.05, 0.04);
    let (points, normals) = generate(Shape::Box(size), 3700, 0.0, 0);
    let scene = common::scene(&points, &normals);
    let params = common::params(size.length(), 0.001);
    let top = size.z / 2.0;
    let status = |pose: Pose| cpu::score_pose(&scene, &params, &pose.frame()).status;
    assert_eq!(
        status(top_down(Vec3::new(0.0, 0.0, top + 0.005), Vec3::X)),
        Status::Ok
    );
    assert_eq!(
        status(top_down(Vec3::new(0.0, 0.0, top - 0.005), Vec3::X)),
        Status::Collision,
        "palm"
    );
    // Shifted so that only the "+" finger (at +x) lands on the box's +x face, then only the "−".
    assert_eq!(
        status(top_down(Vec3::new(-0.025, 0.0, top + 0.005), Vec3::X)),
        Status::Collision,
        "finger +"
    );
    assert_eq!(
        status(top_down(Vec3::new(0.025, 0.0, top + 0.005), Vec3::X)),
        Status::Collision,
        "finger −"
    );
    assert_eq!(
        status(top_down(Vec3::new(0.0, 0.0, 1.0), Vec3::X)),
        Status::Empty
    );

    // A needle of points on the approach axis: both patches are the same points.
    let needle: Vec<Vec3> = (0..50)
        .map(|i| Vec3::new(0.0, 0.0, i as f32 * 0.001))
        .collect();
    let needle_normals = vec![Vec3::X; needle.len()];
    let s = common::scene(&needle, &needle_normals);
    let res = cpu::score_pose(
        &s,
        &params,
        &top_down(Vec3::new(0.0, 0.0, 0.055), Vec3::X).frame(),
    );
    assert_eq!(res.status, Status::Degenerate, "coincident contacts");
    // Two points whose normals cancel at each extreme.
    let pts = [
        Vec3::new(0.02, 0.0, 0.0),
        Vec3::new(0.02, 0.001, 0.0),
        Vec3::new(-0.02, 0.0, 0.0),
        Vec3::new(-0.02, 0.001, 0.0),
    ];
    let nrm = [Vec3::Y, -Vec3::Y, Vec3::Y, -Vec3::Y];
    let s = common::scene(&pts, &nrm);
    let res = cpu::score_pose(
        &s,
        &params,
        &top_down(Vec3::new(0.0, 0.0, 0.03), Vec3::X).frame(),
    );
    assert_eq!(res.status, Status::Degenerate, "zero normal sum");
    assert_eq!(res.fca, 0.0);
}

#[test]
fn obstacles_collide_but_never_contact() {
    let (points, normals) = common::sphere(5000, 0.03);
    let params = common::params(0.06, 0.001);
    let pose = top_down(Vec3::new(0.0, 0.0, 0.035), Vec3::X);
    let free = cpu::score_pose(&common::scene(&points, &normals), &params, &pose.frame());
    // An obstacle point inside the closing region changes nothing …
    let inside = graspmap::score::Scene::new(&points, &normals, &[Vec3::new(0.045, 0.0, 0.0)]);
    assert_eq!(cpu::score_pose(&inside, &params, &pose.frame()), free);
    // … one in a finger makes the pose a collision.
    let in_finger = graspmap::score::Scene::new(&points, &normals, &[Vec3::new(0.055, 0.0, 0.0)]);
    assert_eq!(
        cpu::score_pose(&in_finger, &params, &pose.frame()).status,
        Status::Collision
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (points, normals) = generate(Shape::Apple, 3000, 0.0, 0);
    let scene = common::scene(&points, &normals);
    let params = common::params(0.08, 0.001);
    let sampling = graspmap::Sampling {
        directions: graspmap::Directions::Fibonacci(200),
        radii: vec![0.045],
        rolls: 4,
    };
    let poses = sampling.poses(Vec3::ZERO, Vec3::Z).poses;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let serial = one.install(|| score_cpu(&scene, &params, &poses, None, &|_| {}));
    let parallel = score_cpu(&scene, &params, &poses, None, &|_| {});
    assert_eq!(serial, parallel);
    assert!(serial.iter().filter(|r| r.status == Status::Ok).count() > 100);
}

#[test]
fn holding_features_of_a_box_pinched_from_above_match_their_closed_forms() {
    use graspmap::score::hold::{hold_probability, HoldParams, STANDARD_GRAVITY};
    // A 6 × 5 × 4 cm box centred at the origin, gripped across x from above with the palm
    // 5 mm over its top: the contacts' midpoint is the top's centre line, 4.5 cm below the
    // palm face.
    let size = Vec3::new(0.06, 0.05, 0.04);
    let (points, normals) = generate(Shape::Box(size), 3700, 0.0, 0);
    let scene = common::scene(&points, &normals);
    let mut params = common::params(size.length(), 0.0005);
    params.hold = HoldParams {
        mass: 0.3,
        // Gravity tilted in the y–z plane: it has a lever about the contact line (along x)
        // for a centre of mass off the line.
        gravity: Vec3::new(0.0, 0.6, -0.8),
        ..HoldParams::default()
    };
    let (mu, force, width) = (params.mu, params.hold.force, params.gripper.pad().width);
    for (dy, com_z) in [(0.0f32, 0.0f32), (0.006, -0.01), (-0.01, 0.005)] {
        params.com = Vec3::new(0.0, 0.0, com_z);
        let palm = size.z / 2.0 + 0.005;
        let pose = top_down(Vec3::new(0.0, dy, palm), Vec3::X);
        let r = cpu::score_pose(&scene, &params, &pose.frame());
        assert_eq!(r.status, Status::Ok);
        let h = r.hold;
        let mid = 0.5 * (r.p1 + r.p2);
        // tau_g = |((c_m − c̄) × ĝ) · u|, u = x: with c̄ = (0, y, z), c_m = (0, 0, com_z),
        // (c_m − c̄) × ĝ has x component (−y)(−0.8) − (com_z − z)(0.6).
        let lever = ((-mid.y) * -0.8 - (com_z - mid.z) * 0.6).abs();
        assert!(
            (h.tau_g - lever).abs() < 1e-6,
            "tau_g {} vs {lever}",
            h.tau_g
        );
        let ratio = 2.0 * mu * force / (0.3 * STANDARD_GRAVITY);
        assert!((h.grip_ratio - ratio).abs() < 1e-5 * ratio);
        let torque = 0.3 * STANDARD_GRAVITY * lever / (mu * force * width);
        assert!((h.torque_ratio - torque).abs() < 1e-5 * torque.max(1.0));
        // The fingertips reach 6 cm below the palm face; the midpoint lies palm − z down.
        let tip = params.gripper.pad().length - (palm - mid.z);
        assert!(
            (h.tip_depth - tip).abs() < 1e-6,
            "tip_depth {} vs {tip}",
            h.tip_depth
        );
        assert!(
            (h.opposition - 1.0).abs() < 1e-5,
            "flat parallel faces face each other"
        );
        let features = [
            h.tau_g,
            h.grip_ratio,
            h.tip_depth,
            h.opposition,
            h.torque_ratio,
            r.mu_min,
            r.fca,
            r.sd,
            r.width,
        ];
        assert_eq!(h.p_hold, hold_probability(&params.hold.model, &features));
        assert!(h.p_hold > 0.0 && h.p_hold < 1.0);
    }
    // Every figure of a pose that is not ok is 0.
    let empty = cpu::score_pose(
        &scene,
        &params,
        &top_down(Vec3::new(0.0, 0.0, 0.3), Vec3::X).frame(),
    );
    assert_eq!(empty.status, Status::Empty);
    assert_eq!(empty.hold, Default::default());
}
