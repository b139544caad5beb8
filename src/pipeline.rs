//! From files and parameters to a scored [`GraspMap`]: the library call behind `map` and `score`.

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec3;

use crate::cloud::{self, Cloud, LoadOptions};
use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::map::{GraspMap, MapInfo, SamplingInfo, Timings};
use crate::poses::{Pose, PoseSet, Sampling};
use crate::score::{self, Backend, PoseResult, Scene, ScoreParams, Status};

/// Clearance of the default shell: the palm face stays this far outside the object's sphere.
pub const DEFAULT_CLEARANCE: f32 = 0.005;

/// The wrist positions a robot can reach: a cone about `axis` from the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachCone {
    /// The cone's axis (unit), from the centre of mass towards the robot.
    pub axis: Vec3,
    /// Half the opening angle, in radians.
    pub half_angle: f32,
}

impl ReachCone {
    /// Parses `X,Y,Z,DEG`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let v: Vec<f32> = s.split(',').map(|t| t.trim().parse::<f32>()).collect::<std::result::Result<_, _>>().map_err(|_| format!("'{s}' is not X,Y,Z,DEG"))?;
        match v.as_slice() {
            [x, y, z, deg] if v.iter().all(|c| c.is_finite()) && Vec3::new(*x, *y, *z).length() > 1e-6 && *deg > 0.0 && *deg <= 180.0 => {
                Ok(ReachCone { axis: Vec3::new(*x, *y, *z).normalize(), half_angle: deg.to_radians() })
            }
            _ => Err(format!("'{s}' needs a non-zero axis X,Y,Z and an angle in (0, 180] degrees")),
        }
    }

    /// Whether a wrist at `origin` about `com` lies inside the cone.
    pub fn contains(&self, com: Vec3, origin: Vec3) -> bool {
        let d = origin - com;
        d.length() < 1e-9 || d.normalize().dot(self.axis).clamp(-1.0, 1.0).acos() <= self.half_angle
    }
}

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
    /// Poses whose wrist lies outside this cone are `unreachable` and not scored.
    pub reach_cone: Option<ReachCone>,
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
            reach_cone: None,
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

    /// The candidate shells of `--radius auto:STEP`: from the innermost surface point's
    /// distance to `R_max + 5 mm`, every `step`.
    pub fn auto_radii(&self, step: f32) -> Result<Vec<f32>> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::invalid("--radius", format!("auto:STEP needs a step > 0, got {step}")));
        }
        let inner = self.cloud.points.iter().map(|p| p.distance(self.cloud.com)).fold(f32::INFINITY, f32::min);
        let outer = self.default_radius();
        let mut radii = Vec::new();
        let mut r = inner;
        while r < outer - 1e-6 && radii.len() < 1000 {
            radii.push(r);
            r += step;
        }
        radii.push(outer);
        Ok(radii)
    }

    /// Approach until contact (`--radius auto:STEP`): scores every candidate shell and keeps,
    /// for each direction and roll, the innermost shell whose pose is `ok` (else the
    /// outermost). The result is a one-shell map whose rows carry a `radius` column.
    pub fn map_auto(&self, directions: crate::poses::Directions, rolls: usize, step: f32, progress: &(dyn Fn(usize) + Sync)) -> Result<GraspMap> {
        let radii = self.auto_radii(step)?;
        let sampling = Sampling { directions, radii: radii.clone(), rolls };
        let mut all = self.map(&sampling, progress)?;
        let per_shell = directions.count() * rolls;
        let mut poses = PoseSet { extra_header: vec!["radius".into()], ..Default::default() };
        let mut results = Vec::with_capacity(per_shell);
        for i in 0..per_shell {
            let shell = (0..radii.len()).find(|&s| all.results[s * per_shell + i].status == Status::Ok).unwrap_or(radii.len() - 1);
            let k = shell * per_shell + i;
            let mut index = all.poses.index[k];
            index.shell = 0;
            poses.poses.push(all.poses.poses[k]);
            poses.index.push(index);
            poses.extra.push(vec![radii[shell].to_string()]);
            results.push(all.results[k]);
        }
        all.info.sampling.kind = format!("auto:{step}");
        all.poses = poses;
        all.results = results;
        Ok(all)
    }

    /// Scores the poses of a file (or any pose set) with `info` describing where they came from.
    pub fn score(&self, poses: PoseSet, sampling: SamplingInfo, progress: &(dyn Fn(usize) + Sync)) -> Result<GraspMap> {
        let start = Instant::now();
        let reachable: Vec<usize> = (0..poses.poses.len())
            .filter(|&i| self.inputs.reach_cone.is_none_or(|cone| cone.contains(self.params.com, poses.poses[i].origin)))
            .collect();
        let subset: Vec<Pose> = reachable.iter().map(|&i| poses.poses[i]).collect();
        let (scored, engine) = score::score(&self.scene, &self.params, &subset, self.inputs.backend, self.inputs.adapter.as_deref(), progress)?;
        let mut results = vec![PoseResult { status: Status::Unreachable, ..Default::default() }; poses.poses.len()];
        for (&i, r) in reachable.iter().zip(scored) {
            results[i] = r;
        }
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
