//! From files and parameters to a scored [`GraspMap`]: the library call behind `map` and `score`.

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec3;

use crate::cloud::{self, Cloud, LoadOptions};
use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::map::{GraspMap, MapInfo, SamplingInfo, Timings};
use crate::poses::{PoseSet, Sampling};
use crate::score::{self, Backend, Scene, ScoreParams};

/// Clearance of the default shell: the palm face stays this far outside the object's sphere.
pub const DEFAULT_CLEARANCE: f32 = 0.005;

/// What both `map` and `score` take.
#[derive(Clone, Debug)]
pub struct Inputs {
    /// The object's cloud or mesh.
    pub cloud: PathBuf,
    /// How to read it.
    pub load: LoadOptions,
    /// An obstacle cloud (collisions only).
    pub obstacles: Option<PathBuf>,
    /// The jaw.
    pub gripper: Gripper,
    /// Friction coefficient μ.
    pub mu: f32,
    /// Contact patch depth δ.
    pub contact_depth: f32,
    /// `L`, when the user overrides `2 R_max`.
    pub largest_feature: Option<f32>,
    /// Peduncle axis (normalised here).
    pub peduncle: Vec3,
    /// The scoring engine.
    pub backend: Backend,
    /// A GPU adapter chosen by a part of its name.
    pub adapter: Option<String>,
}

impl Inputs {
    /// Inputs with SPEC §9's defaults for `cloud`.
    pub fn new(cloud: impl Into<PathBuf>) -> Self {
        Inputs {
            cloud: cloud.into(),
            load: LoadOptions::default(),
            obstacles: None,
            gripper: Gripper::default(),
            mu: 0.5,
            contact_depth: 0.001,
            largest_feature: None,
            peduncle: Vec3::Z,
            backend: Backend::Auto,
            adapter: None,
        }
    }
}

/// A loaded object, ready to score any pose set.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The inputs it was made from.
    pub inputs: Inputs,
    /// The object.
    pub cloud: Cloud,
    /// Obstacle points.
    pub obstacle_points: usize,
    /// Points in scoring blocks.
    pub scene: Scene,
    /// Scoring parameters.
    pub params: ScoreParams,
    /// Seconds spent loading (without normals).
    pub load_seconds: f64,
}

/// Loads the cloud and the obstacles and checks every parameter.
pub fn prepare(inputs: &Inputs) -> Result<Prepared> {
    let start = Instant::now();
    if inputs.peduncle.length() < 1e-6 || !inputs.peduncle.is_finite() {
        return Err(Error::invalid("--peduncle", "must be a non-zero finite vector"));
    }
    inputs.gripper.validate().map_err(|(key, m)| Error::invalid(format!("gripper {key}"), m))?;
    let cloud = cloud::load(&inputs.cloud, &inputs.load)?;
    let obstacles = match &inputs.obstacles {
        Some(path) => cloud::load_obstacles(path, inputs.load.units)?,
        None => Vec::new(),
    };
    let params = ScoreParams {
        gripper: inputs.gripper,
        mu: inputs.mu,
        contact_depth: inputs.contact_depth,
        com: cloud.com,
        largest_feature: inputs.largest_feature.unwrap_or(2.0 * cloud.r_max),
        peduncle: inputs.peduncle.normalize(),
    };
    params.validate()?;
    let scene = Scene::new(&cloud.points, &cloud.normals, &obstacles);
    let load_seconds = start.elapsed().as_secs_f64() - cloud.normals_seconds;
    Ok(Prepared { inputs: inputs.clone(), obstacle_points: obstacles.len(), cloud, scene, params, load_seconds })
}

impl Prepared {
    /// The default shell radius, `R_max + 5 mm`.
    pub fn default_radius(&self) -> f32 {
        self.cloud.r_max + DEFAULT_CLEARANCE
    }

    /// Scores every pose of `sampling` about the centre of mass.
    pub fn map(&self, sampling: &Sampling, progress: &(dyn Fn(usize) + Sync)) -> Result<GraspMap> {
        sampling.validate()?;
        let poses = sampling.poses(self.params.com, self.params.peduncle);
        let info = SamplingInfo {
            kind: "grid".into(),
            directions: Some(sampling.directions.describe()),
            direction_count: Some(sampling.directions.count()),
            rolls: Some(sampling.rolls),
            radii: Some(sampling.radii.clone()),
            poses_file: None,
        };
        self.score(poses, info, progress)
    }

    /// Scores the poses of a file (or any pose set) with `info` describing where they came from.
    pub fn score(&self, poses: PoseSet, sampling: SamplingInfo, progress: &(dyn Fn(usize) + Sync)) -> Result<GraspMap> {
        let start = Instant::now();
        let (results, engine) = score::score(&self.scene, &self.params, &poses.poses, self.inputs.backend, self.inputs.adapter.as_deref(), progress)?;
        let score_seconds = start.elapsed().as_secs_f64();
        let c = &self.cloud;
        let info = MapInfo {
            cloud: self.inputs.cloud.clone(),
            units: self.inputs.load.units,
            points: c.points.len(),
            obstacles: self.inputs.obstacles.clone(),
            obstacle_points: self.obstacle_points,
            com: c.com.to_array(),
            com_source: c.com_source,
            r_max: c.r_max,
            largest_feature: self.params.largest_feature,
            peduncle: self.params.peduncle.to_array(),
            gripper: self.params.gripper,
            mu: self.params.mu,
            contact_depth: self.params.contact_depth,
            normals: c.normals_source,
            bad_normals: c.bad_normals,
            sampling,
            backend: engine.backend.into(),
            adapter: engine.adapter.clone(),
            timings_s: Timings { load: self.load_seconds, normals: c.normals_seconds, score: score_seconds, write: 0.0 },
        };
        Ok(GraspMap { poses, results, info, notice: engine.notice })
    }
}
