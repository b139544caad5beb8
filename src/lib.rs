//! graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.
//!
//! The measures are those of Eizicovits & Berman, "Grasp quality measures based on
//! point-cloud input", as `shared/SPEC.md` defines them. Data flows one way, through rooms
//! named after SPEC's concepts (each room imports only the ones before it):
//!
//! [`cloud`] (points in: files, normals, hull, segmentation, scans) → [`gripper`] (the jaw,
//! box grippers, presets) and [`poses`] (poses, sampling, reach) → [`views`] (what a camera
//! did not see: depth images, completion) → [`score`] (each pose scored: the CPU twin, the
//! GPU, holding, robustness) → [`map`] (the scored map, its files, and the
//! [`map::pipeline`] that builds one from files and options) → [`render`] (pictures, pages,
//! glTF) → [`workflows`] (plan, calibrate, validate, compare, best, sweep, batch, bench).
//! Beneath them: [`error`], [`base`] (files written whole, the seeded RNG, names) and
//! [`gpu`] (the device layer of the GPU scorer and renderer); above them [`options`], the
//! one table of options the CLI and Python read.
//!
//! # Score one pose
//!
//! A grasp straight across a sphere, through its centre:
//!
//! ```
//! use glam::Vec3;
//! use graspmap::cloud::generate::{generate, Shape};
//! use graspmap::score::{cpu, Scene};
//! use graspmap::{Gripper, Pose, ScoreParams, Status};
//!
//! let (points, normals) = generate(Shape::Sphere(0.03), 20_000, 0.0, 0);
//! let scene = Scene::new(&points, &normals, &[]);
//! let params = ScoreParams {
//!     gripper: Gripper::default(),
//!     mu: 0.5,
//!     contact_depth: 0.001,
//!     com: Vec3::ZERO,
//!     largest_feature: 0.06,
//!     peduncle: Vec3::Z,
//!     hold: Default::default(),
//! };
//! // From above, fingertips 30 mm past the centre, closing along x.
//! let pose = Pose::from_axes(Vec3::new(0.0, 0.0, 0.03), Vec3::X, -Vec3::Z);
//! let result = cpu::score_pose(&scene, &params, &pose.frame());
//! assert_eq!(result.status, Status::Ok);
//! assert!(result.fca > 0.9 && result.sd < 0.001);
//! ```
//!
//! # Map an object
//!
//! What `graspmap map` does, for points already in memory: the object prepared once, then
//! one shell of 64 directions × 4 rolls scored on the CPU and written as `map.csv` and
//! `map.json`.
//!
//! ```
//! use std::path::Path;
//! use graspmap::cloud::generate::{generate, Shape};
//! use graspmap::cloud::{from_raw, LoadOptions, RawCloud};
//! use graspmap::map::pipeline::prepare_cloud;
//! use graspmap::{Backend, Directions, Inputs, Sampling, Status};
//!
//! let (points, normals) = generate(Shape::Apple, 5_000, 0.0, 0);
//! let raw = RawCloud { positions: points, normals: Some(normals), ..Default::default() };
//! let cloud = from_raw(Path::new("apple"), raw, &LoadOptions::default())?;
//! let mut inputs = Inputs::new("apple");
//! inputs.backend = Backend::Cpu;
//! let prepared = prepare_cloud(&inputs, cloud)?;
//! let sampling = Sampling {
//!     directions: Directions::Fibonacci(64),
//!     radii: vec![prepared.default_radius()],
//!     rolls: 4,
//! };
//! let mut map = prepared.map(&sampling, &|_| {})?;
//! assert_eq!(map.results.len(), 256);
//! assert!(map.results.iter().any(|r| r.status == Status::Ok));
//! let out = std::env::temp_dir().join("graspmap-doc-map");
//! map.write(&out)?;
//! assert!(out.join("map.csv").exists() && out.join("map.json").exists());
//! # Ok::<(), graspmap::Error>(())
//! ```
//!
//! # Plan a grasp in a scene
//!
//! What `graspmap plan` does: a box on a table seen by one depth camera, the table and the
//! object segmented, the object mapped coarsely and refined, its grasps ranked by `p_hold`.
//!
//! ```
//! use std::path::Path;
//! use glam::Vec3;
//! use graspmap::cloud::generate::{mesh, Shape};
//! use graspmap::cloud::scan::{scan_mesh, ScanCamera};
//! use graspmap::cloud::{from_raw, LoadOptions, RawCloud};
//! use graspmap::score::Scorer;
//! use graspmap::workflows::plan::{plan, PlanOptions};
//! use graspmap::{Backend, Inputs};
//!
//! // A 6 × 4 × 10 cm box standing on a 40 cm table at z = 0.
//! let (mut vertices, mut faces) = mesh(Shape::Box(Vec3::new(0.06, 0.04, 0.1)));
//! let lowest = vertices.iter().map(|v| v.z).fold(f32::INFINITY, f32::min);
//! vertices.iter_mut().for_each(|v| v.z += 0.001 - lowest);
//! let base = vertices.len() as u32;
//! vertices.extend([(-0.2, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.2, 0.2)].map(|(x, y)| Vec3::new(x, y, 0.0)));
//! faces.extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
//! let camera = Vec3::new(0.4, 0.0, 0.5);
//! let (points, normals) = scan_mesh(&vertices, &faces, &ScanCamera::new(camera, Vec3::new(0.0, 0.0, 0.05)))?;
//! let raw = RawCloud { positions: points, normals: Some(normals), ..Default::default() };
//! let view = from_raw(Path::new("view"), raw, &LoadOptions::default())?;
//! let mut inputs = Inputs::new("view");
//! inputs.backend = Backend::Cpu;
//! inputs.cameras = vec![graspmap::map::pipeline::CameraSource::At(camera)];
//! let mut scorer = Scorer::new(Backend::Cpu, None)?;
//! let result = plan(&inputs, &view, &PlanOptions::default(), &mut scorer)?;
//! assert_eq!(result.objects.len(), 1);
//! let best = &result.grasps[0];
//! assert!(best.score > 0.5, "p_hold of the first grasp: {}", best.score);
//! # Ok::<(), graspmap::Error>(())
//! ```

pub mod base;
pub mod cloud;
pub mod error;
pub mod gpu;
pub mod gripper;
pub mod map;
pub mod options;
pub mod poses;
pub mod render;
pub mod score;
pub mod views;
pub mod workflows;

pub use cloud::Cloud;
pub use error::{Error, Result};
pub use gripper::Gripper;
pub use map::pipeline::{prepare, Inputs, Prepared};
pub use map::GraspMap;
pub use poses::{Directions, Pose, PoseSet, Sampling};
pub use score::{Backend, PoseResult, ScoreParams, Status};
