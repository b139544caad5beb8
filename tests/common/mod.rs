//! Helpers shared by the integration tests.
#![allow(dead_code, reason = "each test file uses some of the helpers")]

mod cli;

use std::path::PathBuf;

pub(crate) use cli::cli;

use glam::Vec3;
use graspmap::score::Scene;
use graspmap::{Directions, Gripper, Pose, Sampling, ScoreParams};

/// A real YCB scan from `../shared/data/ycb`, or `None` (with a loud message) when it is
/// absent; under CI (`CI=true`) absence is a failure.
pub(crate) fn ycb(name: &str) -> Option<PathBuf> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/ycb")
        .join(name);
    if path.exists() {
        return Some(path);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "{} is missing, and CI=true requires the real data",
            path.display()
        );
    }
    eprintln!(
        "SKIP: {} not found; the real-data test is skipped",
        path.display()
    );
    None
}

/// Runs the graspmap binary with `args`, asserting that it succeeds (its stderr the
/// message when not), and returns its output.
pub(crate) fn graspmap(args: &[&str]) -> std::process::Output {
    cli(args).succeeds()
}

/// A Fibonacci sphere of `n` points with exact normals.
pub(crate) fn sphere(n: usize, radius: f32) -> (Vec<Vec3>, Vec<Vec3>) {
    graspmap::cloud::generate::generate(graspmap::cloud::generate::Shape::Sphere(radius), n, 0.0, 0)
}

/// Scoring parameters for an object centred at the origin.
pub(crate) fn params(largest_feature: f32, contact_depth: f32) -> ScoreParams {
    ScoreParams {
        gripper: Gripper::default(),
        mu: 0.5,
        contact_depth,
        com: Vec3::ZERO,
        largest_feature,
        peduncle: Vec3::Z,
        hold: Default::default(),
    }
}

/// A scene of object points only.
pub(crate) fn scene(points: &[Vec3], normals: &[Vec3]) -> Scene {
    Scene::new(points, normals, &[])
}

/// A fresh temporary folder.
pub(crate) fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

/// The poses of one shell of `directions` Fibonacci directions × `rolls` about `com`.
pub(crate) fn grid(com: Vec3, radius: f32, directions: usize, rolls: usize) -> Vec<Pose> {
    Sampling {
        directions: Directions::Fibonacci(directions),
        radii: vec![radius],
        rolls,
    }
    .poses(com, Vec3::Z)
    .poses
}

/// The generated apple (`n` points) on a square table of `side × side` points every
/// `spacing` metres, centred under it 4 mm below its lowest point.
pub(crate) fn apple_on_table(
    n: usize,
    side: usize,
    spacing: f32,
) -> (Vec<Vec3>, Vec<Vec3>, Vec<Vec3>) {
    use graspmap::cloud::generate::{generate, Shape};
    let (points, normals) = generate(Shape::Apple, n, 0.0, 0);
    let floor = points.iter().map(|p| p.z).fold(f32::INFINITY, f32::min) - 0.004;
    let half = (side as f32 * spacing) / 2.0;
    let table = (0..side * side)
        .map(|i| {
            Vec3::new(
                (i % side) as f32 * spacing - half,
                (i / side) as f32 * spacing - half,
                floor,
            )
        })
        .collect();
    (points, normals, table)
}

/// Whether a wgpu adapter exists for the GPU test `what`. Without one the test prints a
/// loud SKIP and should return; under `GRASPMAP_REQUIRE_GPU=1` that is a failure instead.
pub(crate) fn gpu_or_skip(what: &str) -> bool {
    if !graspmap::gpu::list_adapters().is_empty() {
        return true;
    }
    assert!(
        !gpu_required(),
        "GRASPMAP_REQUIRE_GPU=1 but wgpu finds no adapter ({what})"
    );
    eprintln!("\n***** SKIP: no wgpu adapter; {what} did not run *****\n");
    false
}

/// Whether CI asks for the GPU tests to run (`GRASPMAP_REQUIRE_GPU=1`).
pub(crate) fn gpu_required() -> bool {
    std::env::var("GRASPMAP_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// A scene file of the three generated meshes resting on a 60 × 50 cm table at z = `top`.
pub(crate) fn scene_file(dir: &std::path::Path, top: f32) -> std::path::PathBuf {
    for s in ["apple", "box", "sphere"] {
        let out = dir.join(format!("{s}.ply"));
        graspmap(&["-q", "gen", s, "--mesh", "--out", out.to_str().unwrap()]);
    }
    let lowest = |s: &str| {
        let ((v, _), _) =
            graspmap::cloud::load_mesh(&dir.join(format!("{s}.ply")), graspmap::cloud::Units::M)
                .unwrap();
        v.iter().map(|p| p.z).fold(f32::INFINITY, f32::min)
    };
    let text = format!(
        "[table]\nheight = {top}\nsize = [0.6, 0.5]\n\n[[object]]\nmesh = \"apple.ply\"\nposition = [-0.1, -0.05, {}]\n\n[[object]]\nmesh = \"box.ply\"\nposition = [0.08, 0.07, {}]\nrpy = [0.0, 0.0, 30.0]\n\n[[object]]\nmesh = \"sphere.ply\"\nposition = [0.03, -0.12, {}]\nquaternion = [0.0, 0.0, 0.0, 1.0]\n",
        top - lowest("apple") + 0.001,
        top - lowest("box") + 0.001,
        top - lowest("sphere") + 0.001
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `graspmap scan --scene SCENE --camera CAMERA`: the labelled view, beside the scene file.
pub(crate) fn scan_view(scene: &std::path::Path, camera: &str) -> std::path::PathBuf {
    let view = scene.with_file_name("view.ply");
    graspmap(&[
        "-q",
        "scan",
        "--scene",
        scene.to_str().unwrap(),
        "--camera",
        camera,
        "--out",
        view.to_str().unwrap(),
    ]);
    view
}

/// A `.glb` read back: its JSON document and its binary chunk, the container checked
/// ("glTF", version 2, its length; a JSON chunk, then a BIN chunk of the buffer's length).
pub(crate) fn read_glb(path: &std::path::Path) -> (serde_json::Value, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!((word(4), word(8)), (2, bytes.len()));
    let json_len = word(12);
    assert_eq!(&bytes[16..20], b"JSON");
    let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
    let data = bytes[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec();
    assert_eq!(
        doc["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
        data.len()
    );
    (doc, data)
}

/// The positions of the `.glb` mesh named `mesh`, read through its accessor and buffer view.
pub(crate) fn glb_positions(doc: &serde_json::Value, data: &[u8], mesh: &str) -> Vec<Vec3> {
    let m = doc["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|x| x["name"] == mesh)
        .unwrap_or_else(|| panic!("no mesh {mesh}"));
    let a = &doc["accessors"][m["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize];
    let v = &doc["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let at = v["byteOffset"].as_u64().unwrap() as usize;
    let n = a["count"].as_u64().unwrap() as usize;
    data[at..at + 12 * n]
        .chunks(12)
        .map(|c| {
            let f = |k: usize| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap());
            Vec3::new(f(0), f(1), f(2))
        })
        .collect()
}
