//! graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.
//!
//! The measures are those of Eizicovits & Berman, "Grasp quality measures based on
//! point-cloud input", as `shared/SPEC.md` defines them. Data flows one way:
//! [`cloud`] (points in) → [`poses`] (poses made) → [`score`] (each pose scored) →
//! [`map`] (the map written); [`pipeline`] ties them together for the CLI and for users.

pub mod bench;
pub mod cloud;
pub mod error;
pub mod gpu;
pub mod gripper;
pub mod map;
pub mod pipeline;
pub mod poses;
mod rng;
pub mod score;

pub use cloud::Cloud;
pub use error::{Error, Result};
pub use gripper::Gripper;
pub use map::GraspMap;
pub use pipeline::{prepare, Inputs, Prepared};
pub use poses::{Directions, Pose, PoseSet, Sampling};
pub use score::{Backend, PoseResult, ScoreParams, Status};
