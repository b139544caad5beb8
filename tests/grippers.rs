//! Real grippers (SPEC §14): box grippers in TOML, their collision test against brute-force
//! twins, jaw-100 written as boxes, the presets, and import from MJCF and URDF.

mod common;

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, EulerRot, Vec3};
use graspmap::cloud::generate::{generate, Shape};
use graspmap::gripper::import::{import, Format, ImportSpec};
use graspmap::gripper::{Boxes, GripperBox, Solid, JAW_100, PRESETS};
use graspmap::score::cpu::{in_box, Regions};
use graspmap::score::{score_cpu, Scene, Status};
use graspmap::Gripper;

use common::graspmap as run;

/// Whether `q` (gripper coordinates) is in the box, by an independent route: the box's
/// rotation from glam's Euler angles (yaw, pitch, roll about z, y, x), `q` taken into the
/// box frame, compared with the half sizes; also the distance to the nearest face.
fn brute_in_box(b: &GripperBox, q: DVec3) -> (bool, f64) {
    let [r, p, y] = b.rpy.map(|a| (a as f64).to_radians());
    let rot = DQuat::from_euler(EulerRot::ZYX, y, p, r);
    let c = DVec3::from(b.center.map(f64::from));
    let half = DVec3::from(b.size.map(f64::from)) * 0.5;
    let u = rot.inverse() * (q - c);
    let inside = u.abs().cmple(half).all();
    let margin = (u.abs() - half).abs().min_element();
    (inside, margin)
}

fn rng_next(s: &mut u64) -> f64 {
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    (*s >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn a_rotated_box_holds_exactly_the_points_a_brute_force_test_puts_in_it() {
    let finger = GripperBox {
        center: [0.06, 0.01, 0.03],
        size: [0.012, 0.03, 0.05],
        rpy: [17.0, -32.0, 48.0],
    };
    let palm = GripperBox {
        center: [0.0, -0.01, -0.02],
        size: [0.1, 0.04, 0.03],
        rpy: [0.0, 0.0, 12.0],
    };
    let g = Gripper::from_boxes(
        Boxes {
            pad: graspmap::gripper::Pad {
                opening: 0.07,
                width: 0.02,
                length: 0.04,
                z0: 0.0,
            },
            palm: vec![palm],
            finger: vec![finger],
        },
        None,
    )
    .unwrap();
    let solid: &Solid = g.solid().expect("not a jaw");
    assert_eq!(solid.boxes.len(), 3, "palm, + finger, − finger mirrored");
    let mirrored = finger.mirrored();
    let mut s = 0x1234_5678_9abc_def1u64;
    let (mut inside, mut tested) = ([0usize; 3], 0);
    for _ in 0..100_000 {
        let q = DVec3::new(
            -0.1 + 0.2 * rng_next(&mut s),
            -0.05 + 0.1 * rng_next(&mut s),
            -0.05 + 0.12 * rng_next(&mut s),
        );
        let qf = Vec3::new(q.x as f32, q.y as f32, q.z as f32);
        for (k, b) in [palm, finger, mirrored].iter().enumerate() {
            let (want, margin) = brute_in_box(b, qf.as_dvec3());
            if margin < 1e-6 {
                continue;
            }
            tested += 1;
            assert_eq!(in_box(&solid.boxes[k], qf), want, "box {k} at {q:?}");
            inside[k] += want as usize;
        }
    }
    assert!(tested > 290_000, "{tested}");
    assert!(
        inside.iter().all(|&n| n > 500),
        "every box holds points: {inside:?}"
    );
}

/// The jaw-100 map of `cloud` with `gripper`, as `map.csv`'s bytes.
fn map_csv(dir: &Path, cloud: &Path, gripper: &str, name: &str) -> Vec<u8> {
    let out = dir.join(name);
    run(&[
        "-q",
        "map",
        cloud.to_str().unwrap(),
        "--gripper",
        gripper,
        "--directions",
        "1024",
        "--rolls",
        "8",
        "--radius",
        "0.03,0.06",
        "--backend",
        "cpu",
        "--no-render",
        "--out",
        out.to_str().unwrap(),
    ]);
    std::fs::read(out.join("map.csv")).unwrap()
}

#[test]
fn jaw_100_written_as_boxes_maps_to_the_same_bytes_by_either_path() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    run(&["-q", "gen", "apple", "--out", cloud.to_str().unwrap()]);
    let boxes =
        String::from_utf8(run(&["gripper", "--show", "jaw-100", "--boxes"]).stdout).unwrap();
    assert!(boxes.contains("[pad]") && boxes.contains("[[palm]]") && boxes.contains("[[finger]]"));
    let as_boxes = dir.path().join("boxes.toml");
    std::fs::write(&as_boxes, &boxes).unwrap();
    // One more palm box that no point reaches: no longer the jaw's layout, so the box path.
    let far = dir.path().join("far.toml");
    std::fs::write(
        &far,
        format!("{boxes}\n[[palm]]\ncenter = [0.0, 0.0, -0.5]\nsize = [0.001, 0.001, 0.001]\n"),
    )
    .unwrap();
    let far_gripper = Gripper::from_toml_file(&far).unwrap();
    assert!(far_gripper.solid().is_some() && far_gripper.as_jaw().is_none());
    let jaw = map_csv(dir.path(), &cloud, "jaw-100", "jaw");
    assert_eq!(
        jaw,
        map_csv(dir.path(), &cloud, as_boxes.to_str().unwrap(), "boxes")
    );
    assert_eq!(
        jaw,
        map_csv(dir.path(), &cloud, far.to_str().unwrap(), "far")
    );
    let text = String::from_utf8(jaw).unwrap();
    assert!(
        text.contains(",collision,") && text.contains(",ok,"),
        "both statuses occur"
    );
}

#[test]
fn a_second_palm_box_collides_exactly_where_a_point_enters_it() {
    let (points, normals) = generate(Shape::Apple, 6000, 0.0, 3);
    let scene = Scene::new(&points, &normals, &[]);
    // A side plate beside the closing region, tilted.
    let extra = GripperBox {
        center: [0.0, 0.035, 0.03],
        size: [0.03, 0.02, 0.06],
        rpy: [10.0, 20.0, 30.0],
    };
    let mut boxes = JAW_100.boxes();
    boxes.palm.push(extra);
    let mut params = common::params(0.08, 0.001);
    let jaw = params.clone();
    params.gripper = Gripper::from_boxes(boxes, None).unwrap();
    let poses = common::grid(Vec3::ZERO, 0.075, 2000, 8);
    let with = score_cpu(&scene, &params, &poses, None, &|_| {});
    let without = score_cpu(&scene, &jaw, &poses, None, &|_| {});
    let mut entered = 0;
    for (i, pose) in poses.iter().enumerate() {
        let f = pose.frame();
        let q = |p: Vec3| {
            let d = (p - f.origin).as_dvec3();
            DVec3::new(
                d.dot(f.c.as_dvec3()),
                d.dot(f.b.as_dvec3()),
                d.dot(f.a.as_dvec3()),
            )
        };
        let tests: Vec<(bool, f64)> = points.iter().map(|p| brute_in_box(&extra, q(*p))).collect();
        if tests.iter().any(|(_, m)| *m < 1e-6) {
            continue;
        }
        if tests.iter().any(|(inside, _)| *inside) {
            assert_eq!(with[i].status, Status::Collision, "pose {i}");
            entered += (without[i].status != Status::Collision) as usize;
        } else {
            assert_eq!(with[i], without[i], "pose {i}: the box is not reached");
        }
    }
    assert!(
        entered > 100,
        "the extra box turns {entered} poses into collisions"
    );
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn box_grippers_are_checked_with_the_file_and_key_named() {
    let dir = common::tempdir();
    let pad = "[pad]\nopening = 0.08\nwidth = 0.02\nlength = 0.04\nz0 = 0.0\n";
    let finger = "[[finger]]\ncenter = [0.05, 0.0, 0.02]\nsize = [0.02, 0.02, 0.04]\n";
    for (name, text, want) in [
        ("nopad.toml", finger.to_string(), "key pad"),
        (
            "size.toml",
            format!("{pad}[[finger]]\ncenter = [0.05, 0.0, 0.02]\nsize = [0.02, 0.0, 0.04]\n"),
            "key finger[0].size",
        ),
        (
            "reach.toml",
            format!("{pad}[[finger]]\ncenter = [0.04, 0.0, 0.02]\nsize = [0.02, 0.02, 0.04]\n"),
            "closing region",
        ),
        ("nofinger.toml", pad.to_string(), "key finger"),
        (
            "mixed.toml",
            format!("opening = 0.1\n{pad}{finger}"),
            "key opening",
        ),
        (
            "many.toml",
            format!("{pad}{}", finger.repeat(17)),
            "at most 16",
        ),
        (
            "badpad.toml",
            format!("[pad]\nopening = -0.08\nwidth = 0.02\nlength = 0.04\nz0 = 0.0\n{finger}"),
            "key pad.opening",
        ),
    ] {
        let path = write(dir.path(), name, &text);
        let e = Gripper::from_toml_file(&path).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
        let stderr = common::cli(["gripper", "--show"]).arg(&path).fails();
        assert!(stderr.contains(want), "{name}: {stderr}");
    }
    // A finger box whose inner face is the pad's (touching, not reaching in) is fine.
    let ok = write(
        dir.path(),
        "ok.toml",
        &format!("{pad}[[finger]]\ncenter = [0.05, 0.0, 0.02]\nsize = [0.02, 0.02, 0.04]\n"),
    );
    assert!(Gripper::from_toml_file(&ok).is_ok());
}

#[test]
fn every_preset_round_trips_and_maps_the_ycb_apple() {
    let Some(apple) = common::ycb("013_apple.ply") else {
        return;
    };
    let list = String::from_utf8(run(&["gripper", "--list"]).stdout).unwrap();
    let real = PRESETS.iter().filter(|p| p.toml.is_some()).count();
    assert!(real >= 5, "{real} real grippers");
    for p in PRESETS {
        assert!(list.contains(p.name), "{list}");
        let g = Gripper::resolve(p.name).unwrap();
        let again = Gripper::from_toml_str(Path::new("again.toml"), &g.to_toml()).unwrap();
        assert_eq!(g, again, "{}", p.name);
        let mut inputs = graspmap::Inputs::new(&apple);
        inputs.load.sample = Some(4000);
        inputs.gripper = g;
        let prepared = graspmap::prepare(&inputs).unwrap();
        let radius = prepared.default_radius();
        let counts = [0.6f32, 1.0, 1.6].map(|k| {
            let poses = common::grid(prepared.params.com, radius * k, 256, 4);
            let r = score_cpu(&prepared.scene, &prepared.params, &poses, None, &|_| {});
            r.iter().filter(|r| r.status == Status::Ok).count()
        });
        assert!(counts.iter().sum::<usize>() > 50, "{}: {counts:?}", p.name);
    }
}

const MJCF: &str = r#"<mujoco model="test hand">
  <default>
    <default class="g">
      <geom type="box" contype="1" conaffinity="1"/>
      <default class="padc"><geom size="0.005 0.01 0.02"/></default>
      <default class="ghost"><geom contype="0" conaffinity="0"/></default>
    </default>
    <default class="slider"><joint type="slide" axis="1 0 0"/></default>
  </default>
  <worldbody>
    <body name="base" pos="1 2 3" euler="0 0 90" childclass="g">
      <geom name="palm_box" size="0.05 0.02 0.01" pos="0 0 -0.01"/>
      <geom name="palm_cap" type="capsule" fromto="-0.04 0 -0.03 0.04 0 -0.03" size="0.01"/>
      <geom name="ghost" class="ghost" size="1 1 1"/>
      <body name="fp" pos="0 0 0.03">
        <joint name="jp" class="slider"/>
        <geom name="pad_p" class="padc" pos="0.005 0 0"/>
        <geom name="link_p" size="0.005 0.01 0.01" pos="0.015 0 -0.02"/>
        <geom name="tilt_p" size="0.004 0.01 0.005" pos="0.04 0 0.06" euler="0 30 0"/>
        MESH_P
      </body>
      <body name="fm" pos="0 0 0.03" euler="0 0 180">
        <joint name="jm" class="slider"/>
        <geom name="pad_m" class="padc" pos="0.005 0 0"/>
        <geom name="link_m" size="0.005 0.01 0.01" pos="0.015 0 -0.02"/>
        <geom name="tilt_m" size="0.004 0.01 0.005" pos="0.04 0 0.06" euler="0 30 0"/>
        MESH_M
      </body>
    </body>
  </worldbody>
  ASSETS
</mujoco>"#;

fn spec(
    format: Format,
    finger: &str,
    minus: Option<&str>,
    pad: &str,
    joints: &[(&str, f64)],
) -> ImportSpec {
    ImportSpec {
        format,
        palm: None,
        finger: finger.into(),
        finger_minus: minus.map(str::to_string),
        joints: joints.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        pad: pad.into(),
        mesh_boxes: 4,
        skip_missing_meshes: false,
    }
}

fn close(a: &GripperBox, center: [f64; 3], size: [f64; 3], rpy: [f64; 3]) -> bool {
    let near = |x: &[f32; 3], y: [f64; 3], tol: f64| {
        x.iter().zip(y).all(|(a, b)| (*a as f64 - b).abs() <= tol)
    };
    near(&a.center, center, 1e-6) && near(&a.size, size, 1e-6) && near(&a.rpy, rpy, 1e-4)
}

fn expect_boxes(got: &[GripperBox], want: &[([f64; 3], [f64; 3], [f64; 3])]) {
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (c, s, r) in want {
        assert!(
            got.iter().any(|b| close(b, *c, *s, *r)),
            "no box {c:?} {s:?} {r:?} in {got:?}"
        );
    }
}

fn boxes_of(g: &Gripper) -> Boxes {
    match g.shape() {
        graspmap::gripper::Shape::Boxes(b) => b.clone(),
        graspmap::gripper::Shape::Jaw(j) => j.boxes(),
    }
}

#[test]
fn an_mjcf_with_classes_capsules_and_rotations_imports_to_its_boxes() {
    let dir = common::tempdir();
    let text = MJCF
        .replace("MESH_P", "")
        .replace("MESH_M", "")
        .replace("ASSETS", "");
    let file = write(dir.path(), "hand.xml", &text);
    let got = import(
        &file,
        &spec(
            Format::Mjcf,
            "fp",
            Some("fm"),
            "pad_p",
            &[("jp", 0.03), ("jm", 0.03)],
        ),
    )
    .unwrap();
    let b = boxes_of(&got.gripper);
    let p = b.pad;
    assert!((p.opening - 0.06).abs() < 1e-6 && (p.width - 0.02).abs() < 1e-6);
    assert!(
        (p.length - 0.04).abs() < 1e-6 && (p.z0 - 0.01).abs() < 1e-6,
        "{p:?}"
    );
    expect_boxes(
        &b.palm,
        &[
            ([0.0, 0.0, -0.01], [0.1, 0.04, 0.02], [0.0; 3]),
            ([0.0, 0.0, -0.03], [0.1, 0.02, 0.02], [0.0; 3]),
        ],
    );
    expect_boxes(
        &b.finger,
        &[
            ([0.035, 0.0, 0.03], [0.01, 0.02, 0.04], [0.0; 3]),
            ([0.045, 0.0, 0.01], [0.01, 0.02, 0.02], [0.0; 3]),
            ([0.07, 0.0, 0.09], [0.008, 0.02, 0.01], [0.0, 30.0, 0.0]),
        ],
    );
    // Closed fingers: the pads coincide, and the error says how to open them.
    let e = import(&file, &spec(Format::Mjcf, "fp", None, "pad_p", &[])).unwrap_err();
    assert!(e.to_string().contains("--joint"), "{e}");
    // Only the "+" finger open: the origin stays midway between the pads (the fingers are
    // each other's mirror image about it), so the palm sits off centre.
    let one = import(
        &file,
        &spec(Format::Mjcf, "fp", Some("fm"), "pad_p", &[("jp", 0.03)]),
    )
    .unwrap();
    let b = boxes_of(&one.gripper);
    assert!((b.pad.opening - 0.03).abs() < 1e-6, "{:?}", b.pad);
    assert!((b.palm[0].center[0] + 0.015).abs() < 1e-6, "{:?}", b.palm);
    // A "−" finger that is not the mirror image: its link moved.
    let moved = text.replace(
        r#"<geom name="link_m" size="0.005 0.01 0.01" pos="0.015 0 -0.02"/>"#,
        r#"<geom name="link_m" size="0.005 0.01 0.01" pos="0.015 0.005 -0.02"/>"#,
    );
    let moved = write(dir.path(), "moved.xml", &moved);
    let e = import(
        &moved,
        &spec(
            Format::Mjcf,
            "fp",
            Some("fm"),
            "pad_p",
            &[("jp", 0.03), ("jm", 0.03)],
        ),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("mirror"), "{e}");
    let e = import(
        &file,
        &spec(
            Format::Mjcf,
            "fp",
            None,
            "nope",
            &[("jp", 0.03), ("jm", 0.03)],
        ),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("nope") && e.contains("pad_p"), "{e}");
}

#[test]
fn a_urdf_with_origin_rpy_chains_and_a_mimic_joint_imports_to_its_boxes() {
    let dir = common::tempdir();
    let text = r#"<robot name="t">
  <link name="base"><collision><origin xyz="0 0 -0.01" rpy="0 0 0"/><geometry><box size="0.1 0.04 0.02"/></geometry></collision></link>
  <link name="mount"/>
  <link name="lf">
    <collision name="lf_pad"><origin xyz="0.005 0 0"/><geometry><box size="0.01 0.02 0.04"/></geometry></collision>
    <collision><origin xyz="0.015 0 -0.02"/><geometry><cylinder radius="0.005" length="0.02"/></geometry></collision>
  </link>
  <link name="rf">
    <collision name="rf_pad"><origin xyz="0.005 0 0"/><geometry><box size="0.01 0.02 0.04"/></geometry></collision>
    <collision><origin xyz="0.015 0 -0.02"/><geometry><cylinder radius="0.005" length="0.02"/></geometry></collision>
  </link>
  <joint name="m" type="fixed"><parent link="base"/><child link="mount"/><origin xyz="0 0 0.01" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="jl" type="prismatic"><parent link="mount"/><child link="lf"/><origin xyz="0 0 0.02" rpy="0 0 -1.5707963267948966"/><axis xyz="1 0 0"/></joint>
  <joint name="jr" type="prismatic"><parent link="mount"/><child link="rf"/><origin xyz="0 0 0.02" rpy="0 0 1.5707963267948966"/><axis xyz="1 0 0"/><mimic joint="jl"/></joint>
</robot>"#;
    let file = write(dir.path(), "hand.urdf", text);
    let got = import(
        &file,
        &spec(Format::Urdf, "lf", Some("rf"), "lf_pad", &[("jl", 0.03)]),
    )
    .unwrap();
    let b = boxes_of(&got.gripper);
    assert!(
        (b.pad.opening - 0.06).abs() < 1e-6 && (b.pad.z0 - 0.01).abs() < 1e-6,
        "{:?}",
        b.pad
    );
    expect_boxes(&b.palm, &[([0.0, 0.0, -0.01], [0.1, 0.04, 0.02], [0.0; 3])]);
    expect_boxes(
        &b.finger,
        &[
            ([0.035, 0.0, 0.03], [0.01, 0.02, 0.04], [0.0; 3]),
            ([0.045, 0.0, 0.01], [0.01, 0.01, 0.02], [0.0; 3]),
        ],
    );
    // Joints that loop back are an error, not an endless walk.
    let cycle = text.replace(
        r#"<joint name="m" type="fixed"><parent link="base"/>"#,
        r#"<joint name="m" type="fixed"><parent link="lf"/>"#,
    );
    let cycle = write(dir.path(), "cycle.urdf", &cycle);
    let e = import(
        &cycle,
        &spec(Format::Urdf, "lf", Some("rf"), "lf_pad", &[("jl", 0.03)]),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("cycle"), "{e}");
}

/// A closed cylinder mesh along z (radius `r`, length `l`, `n` sides) as OBJ text, and its
/// volume (it is convex: its own hull).
fn cylinder_obj(r: f64, l: f64, n: usize) -> (String, f64) {
    let mut text = String::new();
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        for z in [-l / 2.0, l / 2.0] {
            text += &format!("v {} {} {}\n", r * a.cos(), r * a.sin(), z);
        }
    }
    text += &format!("v 0 0 {}\nv 0 0 {}\n", -l / 2.0, l / 2.0);
    let (bottom, top) = (2 * n + 1, 2 * n + 2);
    for k in 0..n {
        let (a0, a1) = (2 * k + 1, 2 * k + 2);
        let (b0, b1) = (2 * ((k + 1) % n) + 1, 2 * ((k + 1) % n) + 2);
        text += &format!(
            "f {a0} {b0} {b1}\nf {a0} {b1} {a1}\nf {bottom} {b0} {a0}\nf {top} {a1} {b1}\n"
        );
    }
    let volume = 0.5 * n as f64 * r * r * (std::f64::consts::TAU / n as f64).sin() * l;
    (text, volume)
}

#[test]
fn a_mesh_finger_is_covered_by_boxes_holding_every_vertex_and_an_absent_mesh_is_named() {
    let dir = common::tempdir();
    let (obj, volume) = cylinder_obj(0.006, 0.03, 24);
    write(dir.path(), "link.obj", &obj);
    let mesh_geom =
        r#"<geom name="MESHNAME" type="mesh" mesh="link" pos="0.02 0 0.03" euler="90 0 0"/>"#;
    let text = MJCF
        .replace("MESH_P", &mesh_geom.replace("MESHNAME", "mesh_p"))
        .replace("MESH_M", &mesh_geom.replace("MESHNAME", "mesh_m"))
        .replace(
            "ASSETS",
            r#"<asset><mesh name="link" file="link.obj"/></asset>"#,
        );
    let file = write(dir.path(), "hand.xml", &text);
    let joints = [("jp", 0.03), ("jm", 0.03)];
    let got = import(
        &file,
        &spec(Format::Mjcf, "fp", Some("fm"), "pad_p", &joints),
    )
    .unwrap();
    let b = boxes_of(&got.gripper);
    // The mesh's boxes are those beyond the three primitives.
    let cover: Vec<GripperBox> = b.finger[3..].to_vec();
    assert!(!cover.is_empty() && cover.len() <= 4, "{cover:?}");
    let cover_volume: f64 = cover
        .iter()
        .map(|c| c.size.iter().map(|s| *s as f64).product::<f64>())
        .sum();
    assert!(
        cover_volume <= 2.0 * volume,
        "{cover_volume} vs hull {volume}"
    );
    // Every vertex, placed as MuJoCo places it (geom pos, euler 90° about x, in the finger
    // body at x = 0.03 + 0.03, z = 0.03), is in some box.
    let rot = DQuat::from_rotation_x(90f64.to_radians());
    for line in obj.lines().filter(|l| l.starts_with("v ")) {
        let v: Vec<f64> = line[2..]
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        let p = DVec3::new(0.03, 0.0, 0.03)
            + DVec3::new(0.02, 0.0, 0.03)
            + rot * DVec3::new(v[0], v[1], v[2]);
        let inside = cover.iter().any(|c| {
            let (inside, margin) = brute_in_box(c, p);
            inside || margin < 1e-7
        });
        assert!(inside, "vertex {p:?} outside the cover {cover:?}");
    }
    // An absent mesh file is named; --skip-missing-meshes leaves it out with a warning.
    std::fs::remove_file(dir.path().join("link.obj")).unwrap();
    let e = import(
        &file,
        &spec(Format::Mjcf, "fp", Some("fm"), "pad_p", &joints),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link.obj") && e.contains("absent"), "{e}");
    let mut skip = spec(Format::Mjcf, "fp", Some("fm"), "pad_p", &joints);
    skip.skip_missing_meshes = true;
    let got = import(&file, &skip).unwrap();
    assert!(
        got.warnings.iter().any(|w| w.contains("link.obj")),
        "{:?}",
        got.warnings
    );
    assert_eq!(boxes_of(&got.gripper).finger.len(), 3);
}

#[test]
fn menageries_franka_hand_imports_open_with_its_pads_80_mm_apart() {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/grippers/franka_hand.xml");
    if !file.exists() {
        assert!(
            std::env::var("CI").is_err(),
            "{} is missing",
            file.display()
        );
        eprintln!("SKIP: {} not found", file.display());
        return;
    }
    let mut s = spec(
        Format::Mjcf,
        "left_finger",
        Some("right_finger"),
        "left_finger_pad",
        &[("finger_joint1", 0.04), ("finger_joint2", 0.04)],
    );
    s.palm = Some("hand".into());
    let got = import(&file, &s).unwrap();
    let b = boxes_of(&got.gripper);
    assert!((b.pad.opening - 0.08).abs() < 1e-4, "{:?}", b.pad);
    assert!((b.pad.width - 0.0175).abs() < 1e-6 && (b.pad.length - 0.0165).abs() < 1e-6);
    // Only the capsule and the pads collide (contype/conaffinity), so no mesh is needed.
    expect_boxes(&b.palm, &[([0.0, 0.0, -0.04], [0.2, 0.08, 0.08], [0.0; 3])]);
    expect_boxes(
        &b.finger,
        &[([0.04758, 0.0, 0.03365], [0.0152, 0.0175, 0.0165], [0.0; 3])],
    );
    // The CLI writes the same gripper, and the preset's pad is the file's.
    let dir = common::tempdir();
    let out = dir.path().join("franka.toml");
    run(&[
        "gripper",
        "--from-mjcf",
        file.to_str().unwrap(),
        "--palm",
        "hand",
        "--finger",
        "left_finger",
        "--finger-minus",
        "right_finger",
        "--pad",
        "left_finger_pad",
        "--joint",
        "finger_joint1=0.04",
        "--joint",
        "finger_joint2=0.04",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(Gripper::from_toml_file(&out).unwrap(), got.gripper);
    assert_eq!(
        Gripper::resolve("franka-hand").unwrap().pad(),
        got.gripper.pad()
    );
    let regions_ok = {
        let mut p = common::params(0.08, 0.001);
        p.gripper = got.gripper.clone();
        Regions::new(&p).solid.is_some()
    };
    assert!(regions_ok);
}

#[test]
fn box_grippers_with_a_reach_cone_give_the_same_statuses_on_the_cpu_and_the_gpu() {
    if !common::gpu_or_skip("the box-gripper reach-cone comparison") {
        return;
    }
    let Some(apple) = common::ycb("013_apple.ply") else {
        return;
    };
    let dir = common::tempdir();
    for gripper in ["franka-hand", "robotiq-2f-140", "onrobot-rg2"] {
        let mut statuses = Vec::new();
        for backend in ["cpu", "gpu"] {
            let out = dir.path().join(format!("{gripper}-{backend}"));
            run(&[
                "-q",
                "map",
                apple.to_str().unwrap(),
                "--sample",
                "8000",
                "--gripper",
                gripper,
                "--reach-cone",
                "0,0,1,60",
                "--directions",
                "512",
                "--rolls",
                "4",
                "--radius",
                "0.04,0.07",
                "--backend",
                backend,
                "--no-render",
                "--out",
                out.to_str().unwrap(),
            ]);
            let text = std::fs::read_to_string(out.join("map.csv")).unwrap();
            let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
            let col = header.iter().position(|h| *h == "status").unwrap();
            statuses.push(
                text.lines()
                    .skip(1)
                    .map(|l| l.split(',').nth(col).unwrap().to_string())
                    .collect::<Vec<_>>(),
            );
        }
        let differ = statuses[0]
            .iter()
            .zip(&statuses[1])
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            differ * 1000 <= statuses[0].len(),
            "{gripper}: {differ} statuses differ"
        );
        for s in ["ok", "collision", "unreachable"] {
            assert!(statuses[0].iter().any(|x| x == s), "{gripper}: no {s}");
        }
    }
}
