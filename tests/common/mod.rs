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
