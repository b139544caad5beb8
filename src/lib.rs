//! graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.
//!
//! The measures are those of Eizicovits & Berman, "Grasp quality measures based on
//! point-cloud input", as `shared/SPEC.md` defines them. Data flows one way:
//! [`cloud`] (points in) → [`poses`] (poses made) → [`score`] (each pose scored) →
//! [`map`] (the map written); [`pipeline`] ties them together for the CLI and for users.
//!
//! Scoring a grasp straight across a sphere, through its centre:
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
