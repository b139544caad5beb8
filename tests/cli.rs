//! The `graspmap` binary: the file contract, `score` against `map`, and bad input.

mod common;

use std::path::Path;
use std::process::Output;

fn graspmap(args: &[&str]) -> Output {
    common::cli(args).output()
}

fn ok(args: &[&str]) -> String {
    common::cli(args).ok()
}

/// Runs a command that must fail: non-zero exit, no panic, a message containing every
/// `needle`, and no `map.csv` in `out`.
fn fails(args: &[&str], out: &Path, needles: &[&str]) {
    let stderr = common::cli(args).fails();
    for n in needles {
        assert!(
            stderr.contains(n),
            "graspmap {args:?}: '{n}' not in: {stderr}"
        );
    }
    assert!(
        !out.join("map.csv").exists(),
        "graspmap {args:?} left a map.csv"
    );
}

fn rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn score_on_the_poses_of_a_map_reproduces_its_rows() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    ok(&[
        "gen",
        "apple",
        "--points",
        "3000",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let map_dir = dir.path().join("map");
    ok(&[
        "map",
        cloud.to_str().unwrap(),
        "--directions",
        "128",
        "--rolls",
        "4",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        map_dir.to_str().unwrap(),
    ]);
    let score_dir = dir.path().join("score");
    let poses = map_dir.join("map.csv");
    ok(&[
        "score",
        cloud.to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
        "--backend",
        "cpu",
        "--out",
        score_dir.to_str().unwrap(),
    ]);
    let (a, b) = (
        rows(&map_dir.join("map.csv")),
        rows(&score_dir.join("map.csv")),
    );
    assert_eq!(a.len(), 128 * 4 + 1);
    assert_eq!(a[0], b[0], "same columns");
    assert_eq!(a.len(), b.len());
    let oks = a.iter().filter(|r| r[17] == "ok").count();
    assert!(oks > 100, "{oks} ok poses");
    for (ra, rb) in a.iter().zip(&b).skip(1) {
        assert_eq!(ra[0], rb[0]);
        assert_eq!(&rb[1..4], &["-1", "-1", "-1"]);
        assert_eq!(ra[4..], rb[4..], "pose {}", ra[0]);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(map_dir.join("map.json")).unwrap()).unwrap();
    for key in [
        "backend",
        "adapter",
        "poses",
        "points",
        "timings_s",
        "throughput",
        "summary",
    ] {
        assert!(json.get(key).is_some(), "map.json lacks {key}");
    }
    assert_eq!(json["poses"], 512);
    assert_eq!(json["summary"]["counts"]["ok"], oks);
    assert_eq!(json["backend"], "cpu");
    for key in ["load", "normals", "score", "write"] {
        assert!(json["timings_s"][key].is_number(), "timings_s.{key}");
    }
}

#[test]
fn extra_pose_columns_are_carried_through() {
    let dir = common::tempdir();
    let cloud = dir.path().join("sphere.xyz");
    ok(&[
        "gen",
        "sphere",
        "--points",
        "2000",
        "--radius",
        "0.03",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let poses = dir.path().join("poses.csv");
    std::fs::write(&poses, "label,px,py,pz,qx,qy,qz,qw\n\"top, slanted\",0,0,0.07,1,0,0,0\nside,0.07,0,0,0,0.70710677,0,0.70710677\nfar,0,0,5,0,0,0,1.05\n").unwrap();
    let out = dir.path().join("out");
    let o = graspmap(&[
        "score",
        cloud.to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("normalised"),
        "a warning for the 1.05 quaternion"
    );
    let text = std::fs::read_to_string(out.join("map.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The extra column follows today's columns, and SPEC §16's holding columns follow it.
    let hold = graspmap::map::HOLD_COLUMNS.join(",");
    assert!(
        lines[0].ends_with(&format!(",mu_min,q_fw,label,{hold}")),
        "{}",
        lines[0]
    );
    let zeros = ",0".repeat(graspmap::map::HOLD_COLUMNS.len());
    assert!(lines[1].contains(",\"top, slanted\","), "{}", lines[1]);
    assert!(lines[3].contains(",empty,") && lines[3].ends_with(&format!(",far{zeros}")));
}

#[test]
fn gripper_show_prints_toml_that_reads_back() {
    let text = ok(&["gripper", "--show", "jaw-100"]);
    let dir = common::tempdir();
    let path = dir.path().join("g.toml");
    std::fs::write(&path, &text).unwrap();
    assert_eq!(
        graspmap::Gripper::from_toml_file(&path).unwrap(),
        graspmap::Gripper::default()
    );
    assert!(text.contains("opening = 0.1"), "{text}");
}

#[test]
fn a_gripper_force_is_kept_and_recorded_and_changes_only_holding() {
    let dir = common::tempdir();
    let jaw = ok(&["gripper", "--show", "jaw-100"]);
    assert!(
        !jaw.contains("force"),
        "jaw-100 has the default force: {jaw}"
    );
    let path = dir.path().join("strong.toml");
    std::fs::write(&path, format!("{jaw}force = 35.0\n")).unwrap();
    let shown = ok(&["gripper", "--show", path.to_str().unwrap()]);
    assert!(shown.contains("force = 35"), "{shown}");
    let g = graspmap::Gripper::from_toml_file(&path).unwrap();
    assert_eq!(
        (g.force(), graspmap::Gripper::default().force()),
        (35.0, 20.0)
    );
    let cloud = dir.path().join("apple.ply");
    ok(&[
        "gen",
        "apple",
        "--points",
        "1500",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let map = |name: &str, gripper: &str| {
        let out = dir.path().join(name);
        ok(&[
            "map",
            cloud.to_str().unwrap(),
            "--directions",
            "32",
            "--rolls",
            "2",
            "--backend",
            "cpu",
            "--gripper",
            gripper,
            "--no-render",
            "--out",
            out.to_str().unwrap(),
        ]);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
        (std::fs::read(out.join("map.csv")).unwrap(), json)
    };
    let (plain, plain_json) = map("plain", "jaw-100");
    let (strong, strong_json) = map("strong", path.to_str().unwrap());
    // SPEC §5's columns are the same bytes; grip_ratio = 2 μ F / (m g) grows with F.
    let (a, b) = (
        String::from_utf8(plain).unwrap(),
        String::from_utf8(strong).unwrap(),
    );
    let width = graspmap::map::COLUMNS.len();
    let head = |line: &str| line.split(',').take(width).collect::<Vec<_>>().join(",");
    for (x, y) in a.lines().zip(b.lines()) {
        assert_eq!(head(x), head(y), "the force changes no SPEC §5 figure");
    }
    assert!(plain_json["gripper"].get("force").is_none());
    assert_eq!(strong_json["gripper"]["force"], 35.0);
    assert_eq!(
        (
            plain_json["hold"]["force_n"].as_f64(),
            strong_json["hold"]["force_n"].as_f64()
        ),
        (Some(20.0), Some(35.0))
    );
    let ratio = |j: &serde_json::Value| j["summary"]["max"]["grip_ratio"].as_f64().unwrap();
    assert!((ratio(&strong_json) / ratio(&plain_json) - 1.75).abs() < 1e-5);
}

#[test]
fn info_and_demo_run() {
    let dir = common::tempdir();
    let cloud = dir.path().join("cube.pcd");
    ok(&[
        "gen",
        "cube",
        "--points",
        "6000",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let info = ok(&["info", cloud.to_str().unwrap()]);
    assert!(info.contains("57.5 × 57.5 × 57.5 mm"), "{info}");
    let demo = dir.path().join("demo");
    ok(&[
        "demo",
        "--points",
        "2000",
        "--directions",
        "64",
        "--rolls",
        "2",
        "--out",
        demo.to_str().unwrap(),
    ]);
    for f in [
        "apple.ply",
        "cube.ply",
        "apple/map.csv",
        "apple/map.json",
        "cube/map.csv",
        "cube/map.json",
        "scene/scene.toml",
        "scene/view.ply",
        "scene/plan/plan.csv",
    ] {
        assert!(demo.join(f).exists(), "demo wrote no {f}");
    }
    // The scene's plan found its three objects.
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(demo.join("scene/plan/plan.json")).unwrap())
            .unwrap();
    assert_eq!(plan["objects"].as_array().unwrap().len(), 3, "{plan}");
}

#[test]
fn bad_input_fails_cleanly_without_a_map() {
    let dir = common::tempdir();
    let d = dir.path();
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let cloud = d.join("apple.ply");
    let c = cloud.to_str().unwrap();
    ok(&["gen", "apple", "--points", "1000", "--out", c]);
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    fails(
        &["map", "/nonexistent/cloud.ply", "--out", o],
        &out,
        &["/nonexistent/cloud.ply"],
    );
    let las = write("cloud.las", "x");
    fails(
        &["map", &las, "--out", o],
        &out,
        &["cloud.las", "unknown format"],
    );
    let bad_hdr = write(
        "bad.ply",
        "ply\nformat ascii 1.0\nelement vertex\nend_header\n",
    );
    fails(
        &["map", &bad_hdr, "--out", o],
        &out,
        &["bad.ply", "header line 3"],
    );
    let token = write("token.xyz", "0 0 0\n0.1 0 0\n0 zz 0\n");
    fails(
        &["map", &token, "--out", o],
        &out,
        &["token.xyz", "line 3", "zz"],
    );
    let nan = write("nan.xyz", "0 0 0\n0.1 0 0\n0 NaN 0\n");
    fails(&["map", &nan, "--out", o], &out, &["nan.xyz", "point 2"]);
    for (name, body, needle) in [
        ("missing.toml", "opening = 0.1\nfinger_width = 0.02\nfinger_thickness = 0.01\nfinger_length = 0.06\npalm_depth = 0.03\n", "palm_width"),
        ("negative.toml", "opening = 0.1\nfinger_width = 0.02\nfinger_thickness = 0.01\nfinger_length = -0.06\npalm_depth = 0.03\npalm_width = 0.04\n", "finger_length"),
        ("zero.toml", "opening = 0\nfinger_width = 0.02\nfinger_thickness = 0.01\nfinger_length = 0.06\npalm_depth = 0.03\npalm_width = 0.04\n", "opening"),
        ("unknown.toml", "opening = 0.1\nfinger_width = 0.02\nfinger_thickness = 0.01\nfinger_length = 0.06\npalm_depth = 0.03\npalm_width = 0.04\nthumb = 1\n", "thumb"),
        ("force.toml", "opening = 0.1\nfinger_width = 0.02\nfinger_thickness = 0.01\nfinger_length = 0.06\npalm_depth = 0.03\npalm_width = 0.04\nforce = 0\n", "key force"),
    ] {
        let g = write(name, body);
        fails(&["map", c, "--gripper", &g, "--out", o], &out, &[name, needle]);
    }
    fails(
        &["map", c, "--gripper", "jaw-999", "--out", o],
        &out,
        &["jaw-999", "preset"],
    );
    fails(
        &["map", c, "--directions", "0", "--out", o],
        &out,
        &["--directions"],
    );
    fails(&["map", c, "--rolls", "0", "--out", o], &out, &["--rolls"]);
    fails(&["map", c, "--mu", "0", "--out", o], &out, &["--mu"]);
    fails(&["map", c, "--mu", "NaN", "--out", o], &out, &["--mu"]);
    fails(&["map", c, "--mu", "-1", "--out", o], &out, &["--mu"]);
    let no_cols = write("nocols.csv", "px,py,pz,qx,qy,qz\n0,0,0,0,0,0\n");
    fails(
        &["score", c, "--poses", &no_cols, "--out", o],
        &out,
        &["nocols.csv", "qw"],
    );
    let zero_q = write(
        "zeroq.csv",
        "px,py,pz,qx,qy,qz,qw\n0,0,0.1,0,0,0,1\n0,0,0.1,0,0,0,0\n",
    );
    fails(
        &["score", c, "--poses", &zero_q, "--out", o],
        &out,
        &["zeroq.csv", "line 3", "zero quaternion"],
    );
    let far_q = write("farq.csv", "px,py,pz,qx,qy,qz,qw\n0,0,0.1,0,0,0,2\n");
    fails(
        &["score", c, "--poses", &far_q, "--out", o],
        &out,
        &["farq.csv", "line 2"],
    );
}

#[test]
fn gpu_backend_writes_the_cpu_map_and_names_its_adapter() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    ok(&[
        "gen",
        "apple",
        "--points",
        "4000",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let c = cloud.to_str().unwrap();
    let cpu_dir = dir.path().join("cpu");
    ok(&[
        "map",
        c,
        "--directions",
        "256",
        "--rolls",
        "4",
        "--backend",
        "cpu",
        "--out",
        cpu_dir.to_str().unwrap(),
    ]);
    let gpu_dir = dir.path().join("gpu");
    let out = graspmap(&[
        "map",
        c,
        "--directions",
        "256",
        "--rolls",
        "4",
        "--backend",
        "gpu",
        "--out",
        gpu_dir.to_str().unwrap(),
    ]);
    if !common::gpu_or_skip("the CLI GPU test") {
        return;
    }
    assert!(
        out.status.success(),
        "--backend gpu failed with an adapter present: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("scoring on the GPU"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(gpu_dir.join("map.json")).unwrap()).unwrap();
    assert_eq!(json["backend"], "gpu");
    assert!(!json["adapter"].as_str().unwrap().is_empty());
    let (a, b) = (
        rows(&cpu_dir.join("map.csv")),
        rows(&gpu_dir.join("map.csv")),
    );
    assert_eq!(a.len(), b.len());
    for (ra, rb) in a.iter().zip(&b).skip(1) {
        assert_eq!(
            ra[..18],
            rb[..18],
            "pose and status columns of pose {}",
            ra[0]
        );
        for (x, y) in ra[18..].iter().zip(&rb[18..]) {
            let (x, y): (f32, f32) = (x.parse().unwrap(), y.parse().unwrap());
            assert!(
                (x - y).abs() <= 1e-4 * x.abs().max(1.0),
                "pose {}: {x} vs {y}",
                ra[0]
            );
        }
    }
    let missing = dir.path().join("missing");
    fails(
        &[
            "map",
            c,
            "--backend",
            "gpu",
            "--adapter",
            "no-such-gpu-anywhere",
            "--out",
            missing.to_str().unwrap(),
        ],
        &missing,
        &["no-such-gpu-anywhere"],
    );
}

#[test]
fn bench_and_devices_report_every_backend() {
    let devices = ok(&["devices"]);
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    ok(&[
        "gen",
        "apple",
        "--points",
        "2000",
        "--out",
        cloud.to_str().unwrap(),
    ]);
    let text = ok(&[
        "bench",
        cloud.to_str().unwrap(),
        "--directions",
        "64",
        "--rolls",
        "2",
        "--runs",
        "1",
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows[0]["backend"], "cpu");
    assert_eq!(rows[0]["poses"], 128);
    assert_eq!(rows[0]["points"], 2000);
    for r in &rows[1..] {
        assert_eq!(r["backend"], "gpu");
        assert_eq!(r["status_mismatches"], 0);
        // The GPU's measures agree with the CPU's (f32 rounding and atan2 apart).
        assert!(r["max_measure_difference"].as_f64().unwrap() < 1e-4, "{r}");
        assert!(r["seconds"].as_f64().unwrap() > 0.0);
    }
    if common::gpu_required() {
        assert!(
            rows.len() >= 2,
            "GRASPMAP_REQUIRE_GPU=1 but bench found no adapter; devices said: {devices}"
        );
    }
    // With pose noise, each backend reports the samples it scored per second.
    let text = ok(&[
        "bench",
        cloud.to_str().unwrap(),
        "--directions",
        "32",
        "--rolls",
        "2",
        "--runs",
        "1",
        "--pose-noise",
        "0.005,3",
        "--noise-samples",
        "4",
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let noisy = json["rows"].as_array().unwrap();
    assert_eq!(noisy.len(), rows.len());
    for r in noisy {
        assert_eq!(r["noise_samples"], 4);
        let rate = r["pose_samples_per_s"].as_f64().unwrap();
        let poses = r["poses_per_s"].as_f64().unwrap();
        assert!((rate / poses - 4.0).abs() < 1e-9, "{r}");
        assert!(r["p_ok_mismatches"].as_u64().unwrap() <= 1, "{r}");
    }
}

#[test]
fn normals_out_writes_the_normals_used() {
    let dir = common::tempdir();
    let cloud = dir.path().join("sphere.xyz");
    let (points, _) = common::sphere(3000, 0.03);
    std::fs::write(
        &cloud,
        graspmap::cloud::encode(&points, None, graspmap::cloud::CloudFormat::Xyz),
    )
    .unwrap();
    let used = dir.path().join("used.ply");
    let out = dir.path().join("m");
    ok(&[
        "map",
        cloud.to_str().unwrap(),
        "--directions",
        "16",
        "--rolls",
        "1",
        "--no-render",
        "--normals-out",
        used.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let raw = graspmap::cloud::read_raw(&used).unwrap();
    assert_eq!(raw.positions, points);
    let normals = raw.normals.expect("normals written");
    for (p, n) in points.iter().zip(&normals) {
        assert!(
            (n.length() - 1.0).abs() < 1e-5 && n.dot(p.normalize()) > 0.98,
            "{n} at {p}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
    assert_eq!(json["normals"], "estimated");
    // The same as a compressed PCD, when asked: the same values.
    let pcd = dir.path().join("used.pcd");
    ok(&[
        "map",
        cloud.to_str().unwrap(),
        "--directions",
        "16",
        "--rolls",
        "1",
        "--no-render",
        "--normals-out",
        pcd.to_str().unwrap(),
        "--pcd-data",
        "binary_compressed",
        "--out",
        out.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&pcd).unwrap();
    assert!(bytes.windows(22).any(|w| w == b"DATA binary_compressed"));
    let compressed = graspmap::cloud::read_raw(&pcd).unwrap();
    assert_eq!(compressed.positions, points);
    assert_eq!(compressed.normals.as_deref(), Some(&normals[..]));
}

#[test]
fn single_view_flags_scan_and_map_json() {
    let dir = common::tempdir();
    let d = dir.path();
    let s = |p: &str| d.join(p).to_string_lossy().into_owned();
    ok(&["gen", "apple", "--mesh", "--out", &s("apple.ply")]);
    // A camera on the −x side: negative coordinates are values, not flags.
    let out = ok(&[
        "scan",
        &s("apple.ply"),
        "--camera",
        "-0.5,0.1,0.2",
        "--noise",
        "kinect",
        "--out",
        &s("view.pcd"),
    ]);
    assert!(out.contains("points seen from"), "{out}");
    ok(&[
        "map",
        &s("view.pcd"),
        "--camera",
        "file",
        "--directions",
        "256",
        "--rolls",
        "4",
        "--backend",
        "cpu",
        "--no-render",
        "--out",
        &s("m"),
    ]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("m/map.json")).unwrap()).unwrap();
    assert_eq!(json["cameras"][0][0].as_f64().unwrap() as f32, -0.5);
    assert!(json["camera_pixel"][0].as_f64().unwrap() > 0.0);
    assert_eq!(json["occlusion_margin"].as_f64().unwrap() as f32, 0.002);
    let occluded = json["summary"]["counts"]["occluded"].as_u64().unwrap();
    let csv = std::fs::read_to_string(d.join("m/map.csv")).unwrap();
    assert!(
        occluded > 0 && csv.lines().filter(|l| l.contains(",occluded,")).count() as u64 == occluded
    );
    // `best` never picks an occluded pose.
    ok(&["best", &s("m"), "--top", "5", "--out", &s("best")]);
    // The same camera given by hand, strict, a chosen pixel and margin.
    ok(&[
        "score",
        &s("view.pcd"),
        "--poses",
        &s("m/map.csv"),
        "--camera",
        "-0.5,0.1,0.2",
        "--occlusion",
        "strict",
        "--camera-pixel",
        "0.003",
        "--occlusion-margin",
        "0.003",
        "--backend",
        "cpu",
        "--out",
        &s("s"),
    ]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("s/map.json")).unwrap()).unwrap();
    assert_eq!(json["occlusion"], "strict");
    assert_eq!(json["camera_pixel"][0].as_f64().unwrap() as f32, 0.003);
    assert!(json["summary"]["counts"]["occluded"].as_u64().unwrap() >= occluded);
    // Mirror completion needs a camera; a file without one cannot give it.
    fails(
        &[
            "map",
            &s("view.pcd"),
            "--complete",
            "mirror",
            "--out",
            &s("x"),
        ],
        &d.join("x"),
        &["--camera"],
    );
    ok(&["gen", "sphere", "--out", &s("plain.xyz")]);
    fails(
        &["map", &s("plain.xyz"), "--camera", "file", "--out", &s("y")],
        &d.join("y"),
        &["plain.xyz", "camera"],
    );
    fails(
        &["map", &s("view.pcd"), "--camera", "1,2", "--out", &s("z")],
        &d.join("z"),
        &["--camera"],
    );
}

#[test]
fn pose_noise_adds_its_columns_and_every_workflow_reads_them() {
    let dir = common::tempdir();
    let s = |p: &str| dir.path().join(p).to_str().unwrap().to_string();
    ok(&["gen", "apple", "--points", "3000", "--out", &s("apple.ply")]);
    let grid = ["--directions", "64", "--rolls", "4", "--backend", "cpu"];
    let map = |out: &str, extra: &[&str]| {
        let mut args: Vec<String> = vec!["map".into(), s("apple.ply")];
        args.extend(grid.iter().chain(extra).map(|a| a.to_string()));
        args.extend([
            "--quiet".into(),
            "--no-render".into(),
            "--out".into(),
            s(out),
        ]);
        ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    };
    map("plain", &[]);
    map(
        "noisy",
        &[
            "--pose-noise",
            "0.005,3",
            "--noise-samples",
            "16",
            "--seed",
            "4",
        ],
    );
    let (plain, noisy) = (
        rows(&dir.path().join("plain/map.csv")),
        rows(&dir.path().join("noisy/map.csv")),
    );
    // SPEC §11's columns follow SPEC §9's, then SPEC §16's; the pose's own columns are
    // unchanged.
    let n = graspmap::map::COLUMNS.len();
    let hold = graspmap::map::HOLD_COLUMNS.len();
    assert_eq!(noisy[0][..n], plain[0][..n]);
    assert_eq!(
        noisy[0][n..n + 5],
        ["p_ok", "p_fc", "fca_mean", "q_fs_mean", "q_fsp_mean"]
    );
    assert_eq!(noisy[0][n + 5..], plain[0][n..]);
    assert_eq!(plain[0].len(), n + hold);
    for (a, b) in plain.iter().zip(&noisy).skip(1) {
        assert_eq!(a[..n], b[..n]);
        assert_eq!(a[n..], b[n + 5..]);
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("noisy/map.json")).unwrap())
            .unwrap();
    assert_eq!(json["pose_noise"][0].as_f64().unwrap() as f32, 0.005);
    assert_eq!(json["pose_noise"][1], 3.0);
    assert_eq!(json["noise_samples"], 16);
    assert_eq!(json["seed"], 4);
    // The summary's means are over ok poses.
    let ok_rows: Vec<&Vec<String>> = noisy.iter().skip(1).filter(|r| r[17] == "ok").collect();
    let col = noisy[0].iter().position(|h| h == "p_ok").unwrap();
    let mean = ok_rows
        .iter()
        .map(|r| r[col].parse::<f64>().unwrap())
        .sum::<f64>()
        / ok_rows.len() as f64;
    let summary = json["summary"]["mean"]["p_ok"].as_f64().unwrap();
    assert!((summary - mean).abs() < 1e-9, "{summary} vs {mean}");
    assert!(mean > 0.0 && mean < 1.0, "{mean}");
    assert!(json["summary"]["max"]["q_fs_mean"].is_number());
    assert!(
        std::fs::read_to_string(dir.path().join("plain/map.json"))
            .unwrap()
            .find("p_ok")
            .is_none(),
        "a map without --pose-noise has no robust keys"
    );
    // `score` on the map's own poses gives the map's rows, robust columns included: every
    // pose gets the same perturbations.
    ok(&[
        "score",
        &s("apple.ply"),
        "--poses",
        &s("noisy/map.csv"),
        "--pose-noise",
        "0.005,3",
        "--noise-samples",
        "16",
        "--seed",
        "4",
        "--backend",
        "cpu",
        "--out",
        &s("rescored"),
    ]);
    let rescored = rows(&dir.path().join("rescored/map.csv"));
    let width = noisy[0].len();
    assert_eq!(rescored[0][..width], noisy[0][..]);
    for (a, b) in noisy.iter().zip(&rescored).skip(1) {
        assert_eq!(a[4..], b[4..width], "pose {}", a[0]);
    }
    // render, best, compare and validate take the new measures.
    ok(&[
        "render",
        &s("noisy"),
        "--measure",
        "p_ok",
        "--backend",
        "cpu",
        "--out",
        &s("p_ok.png"),
    ]);
    assert!(dir.path().join("p_ok.png").exists());
    let best = ok(&[
        "best",
        &s("noisy"),
        "--measure",
        "q_fs_mean",
        "--top",
        "3",
        "--out",
        &s("best"),
    ]);
    assert!(best.contains("q_fs_mean"), "{best}");
    let compared = ok(&["compare", &s("noisy"), &s("noisy"), "--measure", "p_ok"]);
    assert!(compared.contains("100.0 %"), "{compared}");
    let mut trials = String::from("px,py,pz,qx,qy,qz,qw,q_b,q_s,q_dmg,q_est\n");
    for r in noisy.iter().skip(1).take(5) {
        trials += &format!("{},1,1,5,5\n", r[4..11].join(","));
    }
    std::fs::write(dir.path().join("trials.csv"), trials).unwrap();
    let validated = ok(&[
        "validate",
        &s("apple.ply"),
        "--trials",
        &s("trials.csv"),
        "--measure",
        "p_ok",
        "--pose-noise",
        "0.005,3",
        "--backend",
        "cpu",
        "--out",
        &s("val"),
    ]);
    assert!(validated.contains("p_ok    "), "{validated}");
    // A robust measure without pose noise, and bad noise, fail before anything is written.
    fails(
        &[
            "map",
            &s("apple.ply"),
            "--directions",
            "16",
            "--measure",
            "p_ok",
            "--out",
            &s("bad"),
        ],
        &dir.path().join("bad"),
        &["--pose-noise"],
    );
    fails(
        &[
            "map",
            &s("apple.ply"),
            "--pose-noise",
            "0.005",
            "--out",
            &s("bad"),
        ],
        &dir.path().join("bad"),
        &["T,DEG"],
    );
    fails(
        &[
            "map",
            &s("apple.ply"),
            "--pose-noise",
            "0.005,-1",
            "--out",
            &s("bad"),
        ],
        &dir.path().join("bad"),
        &["--pose-noise", "rotation"],
    );
    fails(
        &[
            "map",
            &s("apple.ply"),
            "--pose-noise",
            "0.005,1",
            "--noise-samples",
            "0",
            "--out",
            &s("bad"),
        ],
        &dir.path().join("bad"),
        &["--noise-samples"],
    );
    let o = graspmap(&[
        "map",
        &s("apple.ply"),
        "--noise-samples",
        "8",
        "--out",
        &s("bad"),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--noise-samples alone is a usage error"
    );
}

#[test]
fn cli_habits_negative_values_broken_pipes_quiet_drivers_and_derived_values() {
    let dir = common::tempdir();
    let s = |p: &str| dir.path().join(p).to_str().unwrap().to_string();
    ok(&["gen", "apple", "--points", "2000", "--out", &s("apple.ply")]);
    // Negative numbers in coordinate and list flags, first component included.
    ok(&[
        "map",
        &s("apple.ply"),
        "--com",
        "-0.012,0.03,0.01",
        "--peduncle",
        "-1,0,0",
        "--reach-cone",
        "-0.5,0,1,80",
        "--directions",
        "256",
        "--rolls",
        "4",
        "--backend",
        "cpu",
        "--no-render",
        "--quiet",
        "--out",
        &s("m"),
    ]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("m/map.json")).unwrap())
            .unwrap();
    assert_eq!(json["com"][0].as_f64().unwrap() as f32, -0.012);
    assert_eq!(json["peduncle"][0], -1.0);
    // A reader that goes away: no panic, exit 0.
    let mut child =
        common::cli(["best", &s("m"), "--top", "1000", "--out", &s("best")]).spawn_piped();
    {
        use std::io::BufRead;
        let mut first = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        assert!(first.contains("pose"), "{first}");
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    // No window-system noise on a headless machine, however XDG_RUNTIME_DIR is set.
    for runtime in [None, Some("/nonexistent/runtime")] {
        let cmd = common::cli(["map", &s("apple.ply"), "--directions", "16", "--rolls", "1"])
            .args(["--no-render", "--out", &s("auto")]);
        let cmd = match runtime {
            None => cmd.env_remove("XDG_RUNTIME_DIR"),
            Some(r) => cmd.env("XDG_RUNTIME_DIR", r),
        };
        let o = cmd.succeeds();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!stderr.contains("XDG_RUNTIME_DIR"), "{stderr}");
    }
    // A value derived from the cloud that cannot be measured names the cloud, not a flag.
    std::fs::write(
        dir.path().join("far.xyz"),
        "0 0 0\n0.01 0 0\n0 0.01 0\n3e38 0 0\n-3e38 0 0.01\n",
    )
    .unwrap();
    fails(
        &["map", &s("far.xyz"), "--out", &s("far")],
        &dir.path().join("far"),
        &["far.xyz", "too far apart"],
    );
    let o = graspmap(&["map", &s("far.xyz"), "--out", &s("far")]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("--largest-feature"));
    // Usage errors exit 2, failures 1.
    assert_eq!(graspmap(&["map"]).status.code(), Some(2));
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn holding_inputs_are_recorded_and_bad_ones_refused_with_nothing_written() {
    let dir = common::tempdir();
    let s = |p: &str| dir.path().join(p).to_str().unwrap().to_string();
    ok(&["gen", "box", "--mesh", "--out", &s("box.ply")]);
    let grid = [
        "--directions",
        "16",
        "--rolls",
        "2",
        "--backend",
        "cpu",
        "--no-render",
    ];
    let map = |out: &str, extra: &[&str]| {
        let mut args = vec!["map", &s("box.ply")[..]]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>();
        args.extend(grid.iter().chain(extra).map(|a| a.to_string()));
        args.extend(["--out".to_string(), s(out)]);
        graspmap(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    assert!(map("default", &[]).status.success());
    let json = |out: &str| -> serde_json::Value {
        serde_json::from_str(
            &std::fs::read_to_string(dir.path().join(out).join("map.json")).unwrap(),
        )
        .unwrap()
    };
    // The 6 × 4 × 10 cm box at 500 kg/m³ (its hull is itself), gravity down, 20 N.
    let h = json("default")["hold"].clone();
    assert!(
        (h["mass_kg"].as_f64().unwrap() - 500.0 * 0.06 * 0.04 * 0.1).abs() < 1e-4,
        "{h}"
    );
    assert!(h["mass_source"].as_str().unwrap().starts_with("density"));
    assert_eq!(h["gravity"], serde_json::json!([0.0, 0.0, -1.0]));
    assert_eq!(h["force_n"], 20.0);
    assert_eq!(h["model"]["source"], "default");
    assert!(map("given", &["--mass", "0.5", "--gravity", "0,-2,0"])
        .status
        .success());
    let h = json("given")["hold"].clone();
    assert_eq!(
        (h["mass_kg"].as_f64(), h["mass_source"].as_str()),
        (Some(0.5), Some("given"))
    );
    assert_eq!(h["gravity"], serde_json::json!([0.0, -1.0, 0.0]));
    for (args, needles) in [
        (vec!["--mass", "0"], vec!["--mass", "kilograms > 0"]),
        (vec!["--mass", "-1"], vec!["--mass"]),
        (vec!["--density", "0"], vec!["--density", "> 0"]),
        (vec!["--gravity", "0,0,0"], vec!["--gravity", "non-zero"]),
    ] {
        let out = format!("bad{}", args.join("_").replace(',', "."));
        let mut a: Vec<String> = vec!["map".into(), s("box.ply")];
        a.extend(grid.iter().chain(&args).map(|x| x.to_string()));
        a.extend(["--out".to_string(), s(&out)]);
        fails(
            &a.iter().map(String::as_str).collect::<Vec<_>>(),
            &dir.path().join(&out),
            &needles,
        );
    }
    let model = graspmap::score::hold::DEFAULT_MODEL;
    for (name, text, key) in [
        ("broken.json", "{\"version\": 1,".to_string(), "line"),
        (
            "v2.json",
            model.replacen("\"version\": 1", "\"version\": 2", 1),
            "key version",
        ),
        (
            "unknown.json",
            model.replacen("\"tip_depth\"", "\"finger_count\"", 1),
            "key features",
        ),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
        let out = format!("out-{name}");
        fails(
            &[
                "map",
                &s("box.ply"),
                "--hold-model",
                &s(name),
                "--out",
                &s(&out),
            ],
            &dir.path().join(&out),
            &["--hold-model", name, key],
        );
    }
    // A model file that reads is used and recorded.
    std::fs::write(dir.path().join("mine.json"), model).unwrap();
    assert!(map("mine", &["--hold-model", &s("mine.json")])
        .status
        .success());
    assert_eq!(json("mine")["hold"]["model"]["source"], s("mine.json"));
    let csv = |out: &str| std::fs::read_to_string(dir.path().join(out).join("map.csv")).unwrap();
    assert_eq!(csv("mine"), csv("default"), "the same model, the same map");
}
