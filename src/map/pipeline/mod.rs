//! From files and parameters to a scored [`GraspMap`]: the library call behind `map` and `score`.

use std::path::PathBuf;
use std::time::Instant;

use glam::Vec3;

use crate::cloud::{self, Cloud, LoadOptions};
use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::map::{GraspMap, MapInfo, NoiseInfo, SamplingInfo, Timings, ViewsInfo};
pub use crate::poses::ReachCone;
use crate::poses::{Pose, PoseSet, Sampling};
use crate::score::{Backend, Noise, PoseNoise, PoseResult, Scene, ScoreParams, Scorer, Status};

/// `ε` of SPEC §10 by default: 2 mm.
pub const DEFAULT_OCCLUSION_MARGIN: f32 = 0.002;

/// Clearance of the default shell: the palm face stays this far outside the object's sphere.
pub const DEFAULT_CLEARANCE: f32 = 0.005;

/// How far above a support plane the approach stops the gripper's lowest point (metres).
const PLANE_SLACK: f32 = 0.0005;

/// Where the shells lie (`--radius`).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum RadiusSpec {
    /// One shell at `R_max + 5 mm`.
    #[default]
    Default,
    /// These radii (metres).
    List(Vec<f32>),
    /// Approach until contact: shells every `step` metres (`auto[:STEP]`).
    Auto(f32),
}

impl RadiusSpec {
    /// Parses `R[,R…]`, `auto` or `auto:STEP`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let s = s.trim();
        if s == "auto" {
            return Ok(RadiusSpec::Auto(0.005));
        }
        if let Some(step) = s.strip_prefix("auto:") {
            return step
                .trim()
                .parse::<f32>()
                .map(RadiusSpec::Auto)
                .map_err(|_| format!("'{s}' is not auto:STEP"));
        }
        s.split(',')
            .map(|t| {
                t.trim()
                    .parse::<f32>()
                    .map_err(|_| format!("'{t}' is not a number"))
            })
            .collect::<std::result::Result<_, _>>()
            .map(RadiusSpec::List)
    }
}

/// Where a camera stood (SPEC §10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CameraSource {
    /// At this position, in the cloud's frame and units.
    At(Vec3),
    /// Where the cloud file says: a PCD `VIEWPOINT`, or the `comment camera X Y Z` line of
    /// a PLY written by `graspmap scan`.
    File,
}

impl CameraSource {
    /// Parses `X,Y,Z` or `file`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        if s.trim() == "file" {
            return Ok(CameraSource::File);
        }
        let v: Vec<f32> = s
            .split(',')
            .map(|t| t.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| format!("'{s}' is neither X,Y,Z nor 'file'"))?;
        match v.as_slice() {
            [x, y, z] if v.iter().all(|c| c.is_finite()) => {
                Ok(CameraSource::At(Vec3::new(*x, *y, *z)))
            }
            _ => Err(format!(
                "'{s}' is neither X,Y,Z (three finite numbers) nor 'file'"
            )),
        }
    }
}

pub use crate::views::complete::Completion;

/// What both `map` and `score` take.
#[derive(Clone, Debug)]
pub struct Inputs {
    /// The object's cloud or mesh.
    pub cloud: PathBuf,
    /// How to read it.
    pub load: LoadOptions,
    /// An obstacle cloud (collisions only).
    pub obstacles: Option<PathBuf>,
    /// A support plane no palm or finger box may reach below (SPEC §15).
    pub plane: Option<crate::score::Plane>,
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
    /// The cameras that saw the cloud; none: the cloud is complete (SPEC §10).
    pub cameras: Vec<CameraSource>,
    /// The depth images' angular pixel (radians) [default: median point spacing over the
    /// median distance to each camera].
    pub camera_pixel: Option<f32>,
    /// `ε`: how far behind the observed surface space counts as unseen (metres).
    pub occlusion_margin: f32,
    /// `--occlusion strict`: the closing sweep must be seen too.
    pub strict_occlusion: bool,
    /// Completion of the unseen side; `None`: the command's default (none for maps, auto
    /// for `plan` when it finds a plane).
    pub complete: Option<Completion>,
    /// The wrist's pose error: when set, every pose's noise samples are scored too and
    /// `map.csv` gains SPEC §11's columns.
    pub pose_noise: Option<PoseNoise>,
    /// The object's mass (kg), when known (SPEC §16).
    pub mass: Option<f32>,
    /// kg/m³ times the object's volume, when its mass is not given.
    pub density: f32,
    /// Gravity's direction in the cloud's frame [`(0, 0, −1)`; `plan` gives minus the
    /// support plane's normal].
    pub gravity: Option<Vec3>,
    /// The `p_hold` model.
    pub hold_model: std::sync::Arc<crate::score::HoldModel>,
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
            plane: None,
            cameras: Vec::new(),
            camera_pixel: None,
            occlusion_margin: DEFAULT_OCCLUSION_MARGIN,
            strict_occlusion: false,
            complete: None,
            pose_noise: None,
            mass: None,
            density: DEFAULT_DENSITY,
            gravity: None,
            hold_model: std::sync::Arc::new(crate::score::HoldModel::default()),
        }
    }
}

/// kg/m³ of an object whose mass is not given (SPEC §16): a light household object.
pub const DEFAULT_DENSITY: f32 = 500.0;

/// The object's mass and where it came from (SPEC §16): `mass`, else `density` × the volume
/// of the closed mesh, else of the convex hull of the points together with their shadow on
/// the support plane when there is one, else of the points' hull; a cloud spanning no
/// volume takes its bounding box, each side at least 1 mm.
pub fn object_mass(inputs: &Inputs, cloud: &Cloud) -> Result<(f32, String)> {
    if let Some(m) = inputs.mass {
        return Ok((m, "given".into()));
    }
    let d = inputs.density;
    if !(d.is_finite() && d > 0.0) {
        return Err(Error::invalid(
            "density",
            format!("must be a finite number of kg/m³ > 0, got {d}"),
        ));
    }
    let shadow = "density × the convex hull of the points and their shadow on the plane";
    if let Some(v) = cloud.volume {
        let source = match cloud.com_source {
            crate::cloud::ComSource::Hull => shadow,
            _ => "density × the closed mesh's volume",
        };
        return Ok((d * v as f32, source.into()));
    }
    let source = if inputs.plane.is_some() {
        shadow
    } else {
        "density × the points' convex hull"
    };
    match crate::cloud::hull::shadow_hull(&cloud.points, inputs.plane.as_ref()) {
        Some((v, _)) => Ok((d * v as f32, source.into())),
        None => {
            let (lo, hi) = cloud.bounds();
            let size = (hi - lo).max(Vec3::splat(0.001));
            Ok((
                d * size.x * size.y * size.z,
                "density × the bounding box (the points span no volume)".into(),
            ))
        }
    }
}

/// The holding parameters (SPEC §16) of `inputs` for `cloud`.
pub fn hold_params(inputs: &Inputs, cloud: &Cloud) -> Result<crate::score::HoldParams> {
    let (mass, mass_source) = object_mass(inputs, cloud)?;
    let gravity = inputs.gravity.unwrap_or(Vec3::NEG_Z);
    let Some(gravity) = gravity.try_normalize().filter(|g| g.is_finite()) else {
        return Err(Error::invalid(
            "gravity",
            format!("must be a non-zero finite vector, got {gravity}"),
        ));
    };
    let hold = crate::score::HoldParams {
        mass,
        mass_source,
        gravity,
        force: inputs.gripper.force(),
        model: inputs.hold_model.clone(),
    };
    hold.validate()?;
    Ok(hold)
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
    /// The cameras' positions (the real ones; mirrored ones follow them in the scene).
    pub cameras: Vec<Vec3>,
    /// The first of the real cameras' depth images in `scene.views` (after the virtual
    /// ones of a fitted completion; 0 otherwise).
    pub real_view: usize,
    /// Points added by `--complete mirror` (they are the cloud's last points).
    pub mirrored_points: usize,
    /// The points the camera saw: the cloud's first; the rest are predicted (`--complete`).
    pub observed_points: usize,
    /// What the completion tried and chose, with `--complete` other than none and mirror.
    pub completion: Option<crate::map::CompletionInfo>,
    /// The noise samples of `inputs.pose_noise`, drawn once.
    pub noise: Option<Noise>,
}

/// Loads the cloud and the obstacles and checks every parameter.
pub fn prepare(inputs: &Inputs) -> Result<Prepared> {
    let start = Instant::now();
    check_inputs(inputs)?;
    let cloud = cloud::load(&inputs.cloud, &load_options(inputs))?;
    prepare_loaded(inputs, cloud, start)
}

/// How `inputs` reads its cloud: estimated normals face the first camera given by position
/// (SPEC §15: a view's normals face the camera that took it) unless `--viewpoint` says
/// otherwise.
pub fn load_options(inputs: &Inputs) -> LoadOptions {
    let mut load = inputs.load.clone();
    if load.viewpoint.is_none() {
        load.viewpoint = inputs.cameras.iter().find_map(|c| match c {
            CameraSource::At(p) => Some(*p),
            CameraSource::File => None,
        });
    }
    load
}

/// Like [`prepare`] for an object already in memory (`inputs.cloud` then only names it in
/// messages and in `map.json`); the obstacles are still read from their file.
pub fn prepare_cloud(inputs: &Inputs, cloud: Cloud) -> Result<Prepared> {
    let start = Instant::now();
    check_inputs(inputs)?;
    prepare_loaded(inputs, cloud, start)
}

/// Like [`prepare_cloud`] with the obstacle points in memory too (`inputs.obstacles` is not
/// read): a scene's other objects, seen by the same cameras, so that with cameras the space
/// behind them is unseen too (SPEC §10, §15).
pub fn prepare_parts(inputs: &Inputs, cloud: Cloud, obstacles: Vec<Vec3>) -> Result<Prepared> {
    let start = Instant::now();
    check_inputs(inputs)?;
    prepare_with(inputs, cloud, Some(obstacles), start)
}

fn check_inputs(inputs: &Inputs) -> Result<()> {
    if inputs.peduncle.length() < 1e-6 || !inputs.peduncle.is_finite() {
        return Err(Error::invalid(
            "peduncle",
            "must be a non-zero finite vector",
        ));
    }
    if let Some(noise) = &inputs.pose_noise {
        noise.validate()?;
    }
    if !(inputs.occlusion_margin.is_finite() && inputs.occlusion_margin >= 0.0) {
        return Err(Error::invalid(
            "occlusion_margin",
            format!(
                "must be a finite length ≥ 0, got {}",
                inputs.occlusion_margin
            ),
        ));
    }
    Ok(())
}

fn prepare_loaded(inputs: &Inputs, cloud: Cloud, start: Instant) -> Result<Prepared> {
    prepare_with(inputs, cloud, None, start)
}

fn prepare_with(
    inputs: &Inputs,
    mut cloud: Cloud,
    obstacles: Option<Vec<Vec3>>,
    start: Instant,
) -> Result<Prepared> {
    // Obstacles handed over in memory are a scene's other objects, seen by the same cameras.
    let scene_obstacles = obstacles.is_some();
    let cameras: Vec<Vec3> = inputs
        .cameras
        .iter()
        .map(|c| match c {
            CameraSource::At(p) => Ok(*p),
            CameraSource::File => cloud.viewpoint.ok_or_else(|| Error::BadCloud {
                path: inputs.cloud.clone(),
                message: "the camera was asked for from the file, but it records none (a PCD VIEWPOINT or a PLY 'comment camera X Y Z' line)".into(),
            }),
        })
        .collect::<Result<_>>()?;
    if inputs.complete == Some(Completion::Mirror) && cameras.is_empty() {
        return Err(Error::invalid(
            "complete",
            "mirror completion needs the camera that saw the cloud (`camera`)",
        ));
    }
    let complete = inputs.complete.unwrap_or_default();
    let mut view_positions = cameras.clone();
    let mut real_view = 0;
    let mut mirrored_points = 0;
    let observed_points = cloud.points.len();
    let mut completion = None;
    if complete == Completion::Mirror {
        let up = inputs.peduncle.normalize();
        let observed = cloud.points.len();
        for &cam in &cameras {
            let view = cloud.com - cam;
            let Some(h) = (view - view.dot(up) * up).try_normalize() else {
                return Err(Error::invalid(
                    "complete",
                    "mirror completion needs a camera that does not look along the peduncle axis",
                ));
            };
            let reflect = |p: Vec3| p - 2.0 * (p - cloud.com).dot(h) * h;
            for i in 0..observed {
                let (p, n) = (cloud.points[i], cloud.normals[i]);
                cloud.points.push(reflect(p));
                cloud.normals.push(n - 2.0 * n.dot(h) * h);
            }
            view_positions.push(reflect(cam));
            mirrored_points += observed;
        }
        cloud.r_max = cloud
            .points
            .iter()
            .map(|p| p.distance(cloud.com))
            .fold(0.0f32, f32::max);
    } else if complete != Completion::None {
        let start = Instant::now();
        let done = crate::views::complete::complete(
            complete,
            &crate::views::complete::Input {
                points: &cloud.points,
                normals: &cloud.normals,
                plane: inputs.plane.as_ref(),
                cameras: &cameras,
                margin: inputs.occlusion_margin,
            },
        )?;
        if done.cameras.len() + view_positions.len() > crate::views::depth::MAX_CAMERAS {
            return Err(Error::invalid(
                "complete",
                format!(
                    "{} cameras and their {} virtual ones exceed {}",
                    view_positions.len(),
                    done.cameras.len(),
                    crate::views::depth::MAX_CAMERAS
                ),
            ));
        }
        if !done.points.is_empty() {
            cloud.points.extend_from_slice(&done.points);
            cloud.normals.extend_from_slice(&done.normals);
            view_positions.extend_from_slice(&done.cameras);
            // The completed object's centre of mass and volume, unless the user gave them.
            if matches!(
                cloud.com_source,
                crate::cloud::ComSource::Points | crate::cloud::ComSource::Hull
            ) {
                if let Some((v, c)) =
                    crate::cloud::hull::shadow_hull(&cloud.points, inputs.plane.as_ref())
                {
                    cloud.com = c.as_vec3();
                    cloud.volume = Some(v);
                    cloud.com_source = crate::cloud::ComSource::Hull;
                }
            }
            cloud.r_max = cloud
                .points
                .iter()
                .map(|p| p.distance(cloud.com))
                .fold(0.0f32, f32::max);
        }
        completion = Some(crate::map::CompletionInfo {
            requested: crate::base::names::Named::name(complete).into(),
            method: crate::base::names::Named::name(done.method).into(),
            predicted_points: done.points.len(),
            virtual_cameras: if done.points.is_empty() {
                Vec::new()
            } else {
                done.cameras.iter().map(|c| c.to_array()).collect()
            },
            candidates: done.candidates,
            note: done.note,
            seconds: start.elapsed().as_secs_f64(),
        });
    }
    if !(cloud.com.is_finite() && (2.0 * cloud.r_max).is_finite()) {
        return Err(Error::BadCloud {
            path: inputs.cloud.clone(),
            message: format!(
                "its points lie too far apart to measure in f32 (centre of mass {}, R_max {}): check the units and remove far outliers",
                cloud.com, cloud.r_max
            ),
        });
    }
    let obstacles = match (obstacles, &inputs.obstacles) {
        (Some(points), _) => points,
        (None, Some(path)) => cloud::load_obstacles(path, inputs.load.units)?,
        (None, None) => Vec::new(),
    };
    let params = ScoreParams {
        gripper: inputs.gripper.clone(),
        mu: inputs.mu,
        contact_depth: inputs.contact_depth,
        com: cloud.com,
        largest_feature: inputs.largest_feature.unwrap_or(2.0 * cloud.r_max),
        peduncle: inputs.peduncle.normalize(),
        hold: hold_params(inputs, &cloud)?,
    };
    params.validate()?;
    let mut scene = Scene::new(&cloud.points, &cloud.normals, &obstacles);
    scene.plane = inputs.plane;
    if !view_positions.is_empty() {
        if let Some(a) = inputs.camera_pixel {
            if !(a.is_finite() && a > 0.0) {
                return Err(Error::invalid(
                    "camera_pixel",
                    format!("must be a finite angle > 0 (radians), got {a}"),
                ));
            }
        }
        // A fitted completion's points are sparser than the seen ones: the real cameras keep
        // the seen points' pixel, the virtual ones see at the predicted points' spacing.
        let fitted = cloud.points.len() > observed_points && mirrored_points == 0;
        let spacing = if inputs.camera_pixel.is_some() {
            0.0
        } else if fitted {
            cloud::median_spacing(&cloud.points[..observed_points])
        } else {
            cloud::median_spacing(&cloud.points)
        };
        let mut alphas: Vec<f32> = view_positions
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                inputs.camera_pixel.unwrap_or_else(|| {
                    let a = crate::views::depth::default_pixel(&cloud.points, spacing, c);
                    if fitted && k >= cameras.len() {
                        let sparse = crate::views::complete::MIN_PREDICTED_SPACING.max(spacing);
                        a.max(crate::views::depth::default_pixel(&cloud.points, sparse, c))
                    } else {
                        a
                    }
                })
            })
            .collect();
        if let Some(bad) = alphas.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
            return Err(Error::BadCloud {
                path: inputs.cloud.clone(),
                message: format!(
                    "its points give no usable default angular pixel ({bad}); give `camera_pixel`"
                ),
            });
        }
        // The virtual cameras' coarse images are tested first: a box they see whole needs
        // no look at the real camera's fine one (the answer does not depend on the order).
        if fitted {
            view_positions.rotate_left(cameras.len());
            alphas.rotate_left(cameras.len());
            real_view = view_positions.len() - cameras.len();
        }
        let occluders: &[Vec3] = if scene_obstacles { &obstacles } else { &[] };
        scene.views = crate::views::Views::build_in_scene(
            &cloud.points,
            occluders,
            real_view..real_view + cameras.len(),
            &view_positions,
            &alphas,
            cloud.com,
            inputs.occlusion_margin,
            inputs.strict_occlusion,
        )?;
    }
    let load_seconds = start.elapsed().as_secs_f64() - cloud.normals_seconds;
    Ok(Prepared {
        inputs: inputs.clone(),
        obstacle_points: obstacles.len(),
        cloud,
        scene,
        params,
        load_seconds,
        cameras,
        real_view,
        mirrored_points,
        observed_points,
        completion,
        noise: inputs.pose_noise.map(|n| Noise::new(&n, inputs.reach_cone)),
    })
}

impl Prepared {
    /// What `map.json` records of the cameras (`None` without cameras).
    pub fn views_info(&self) -> Option<ViewsInfo> {
        let views = &self.scene.views;
        let first = self.real_view.min(views.cameras.len());
        let real = &views.cameras[first..(first + self.cameras.len()).min(views.cameras.len())];
        (!self.cameras.is_empty()).then(|| ViewsInfo {
            cameras: self.cameras.iter().map(|c| c.to_array()).collect(),
            camera_pixel: real.iter().map(|c| c.alpha).collect(),
            image_size: real.iter().map(|c| [c.width, c.height]).collect(),
            occlusion_margin: self.inputs.occlusion_margin,
            occlusion: if views.strict { "strict" } else { "bodies" }.into(),
            complete: crate::base::names::Named::name(self.inputs.complete.unwrap_or_default())
                .into(),
            mirrored_points: self.mirrored_points,
            completion: self.completion.clone(),
        })
    }

    /// Writes the object's points and those completion predicted to `path` (`.ply` or
    /// `.pcd`, with a `label` field: 0 seen, 1 predicted; the first camera as the viewpoint).
    pub fn write_completed(&self, path: &std::path::Path) -> Result<()> {
        crate::views::complete::write_completed(
            path,
            &self.cloud.points,
            &self.cloud.normals,
            &self.labels(),
            self.cameras.first().copied().unwrap_or(Vec3::ZERO),
        )
    }

    /// Per point of the cloud, 0 when the camera saw it, 1 when completion predicted it.
    pub fn labels(&self) -> Vec<u32> {
        (0..self.cloud.points.len())
            .map(|i| u32::from(i >= self.observed_points))
            .collect()
    }

    /// Per point of the cloud, whether completion predicted it; `None` when nothing was.
    pub fn predicted_flags(&self) -> Option<Vec<bool>> {
        (self.cloud.points.len() > self.observed_points).then(|| {
            (0..self.cloud.points.len())
                .map(|i| i >= self.observed_points)
                .collect()
        })
    }

    /// Per result, whether a contact lies on a predicted point (the nearest point to either
    /// contact is one the camera did not see); `None` when nothing was predicted.
    pub fn predicted(&self, results: &[PoseResult]) -> Option<Vec<bool>> {
        use kiddo::{ImmutableKdTree, SquaredEuclidean};
        use rayon::prelude::*;
        let points = &self.cloud.points;
        if points.len() == self.observed_points {
            return None;
        }
        let coords: Vec<[f32; 3]> = points.iter().map(|p| p.to_array()).collect();
        let tree: ImmutableKdTree<f32, 3> =
            ImmutableKdTree::new_from_slice(&coords).expect("finite points build a k-d tree");
        let one = std::num::NonZero::new(1).expect("1 > 0");
        let on_predicted = |p: Vec3| {
            tree.query(&p.to_array())
                .nearest_n::<SquaredEuclidean<f32>>(one)
                .execute()
                .first()
                .is_some_and(|n| n.item as usize >= self.observed_points)
        };
        Some(
            results
                .par_iter()
                .map(|r| r.status == Status::Ok && (on_predicted(r.p1) || on_predicted(r.p2)))
                .collect(),
        )
    }

    /// The default shell radius, `R_max + 5 mm`.
    pub fn default_radius(&self) -> f32 {
        self.cloud.r_max + DEFAULT_CLEARANCE
    }

    /// The engine `inputs.backend` and `inputs.adapter` choose, for one or many calls of
    /// the `_with` methods.
    pub fn scorer(&self) -> Result<Scorer> {
        Scorer::new(self.inputs.backend, self.inputs.adapter.as_deref())
    }

    /// The map `map` makes: `directions` × `rolls` on the shells of `radius`.
    pub fn map_grid_with(
        &self,
        scorer: &mut Scorer,
        directions: crate::poses::Directions,
        rolls: usize,
        radius: &RadiusSpec,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<GraspMap> {
        let radii = match radius {
            RadiusSpec::Auto(step) => {
                return self.map_auto_with(scorer, directions, rolls, *step, progress)
            }
            RadiusSpec::Default => vec![self.default_radius()],
            RadiusSpec::List(r) => r.clone(),
        };
        let sampling = Sampling {
            directions,
            radii,
            rolls,
        };
        self.map_with(scorer, &sampling, progress)
    }

    /// Scores every pose of `sampling` about the centre of mass.
    pub fn map(&self, sampling: &Sampling, progress: &(dyn Fn(usize) + Sync)) -> Result<GraspMap> {
        sampling.validate()?;
        self.map_with(&mut self.scorer()?, sampling, progress)
    }

    /// [`Prepared::map`] with an engine kept across calls.
    pub fn map_with(
        &self,
        scorer: &mut Scorer,
        sampling: &Sampling,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<GraspMap> {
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
        self.score_with(scorer, poses, info, progress)
    }

    /// The candidate shells of `--radius auto:STEP`: from the innermost surface point's
    /// distance (the palm touching the object) to `R_max` plus the pad's end (the
    /// fingertips touching the object's bounding sphere), every `step`.
    pub fn auto_radii(&self, step: f32) -> Result<Vec<f32>> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::invalid(
                "radius",
                format!("auto:STEP needs a step > 0, got {step}"),
            ));
        }
        let inner = self
            .cloud
            .points
            .iter()
            .map(|p| p.distance(self.cloud.com))
            .fold(f32::INFINITY, f32::min);
        let pad = self.params.gripper.pad();
        let outer = self.cloud.r_max + pad.z0 + pad.length;
        let mut radii = Vec::new();
        let mut r = inner;
        while r < outer - 1e-6 && radii.len() < 1000 {
            radii.push(r);
            r += step;
        }
        radii.push(outer);
        Ok(radii)
    }

    /// Approach until contact (`--radius auto:STEP`, `plan`'s coarse map): for each
    /// direction and roll, the candidate radii of [`Prepared::auto_radii`] inside out — and,
    /// with a support plane, the deepest radius at which no box reaches below it (so that
    /// the fingertips of a low object's grasp stop at the table) — until one gives an `ok`
    /// pose; the innermost `ok` pose, else the outermost, with its radius. Each round
    /// scores, through `score`, only the poses still without an `ok` one, in grid order.
    pub fn approach(
        &self,
        directions: crate::poses::Directions,
        rolls: usize,
        step: f32,
        mut score: impl FnMut(Vec<Pose>) -> Result<Vec<PoseResult>>,
    ) -> Result<Vec<(Pose, PoseResult, f32)>> {
        let radii = self.auto_radii(step)?;
        let (com, up) = (self.params.com, self.params.peduncle);
        let unit = Sampling {
            directions,
            radii: vec![1.0],
            rolls,
        }
        .poses(com, up)
        .poses;
        let at = |pose: &Pose, r: f32| Pose {
            origin: com + (pose.origin - com) * r,
            rotation: pose.rotation,
        };
        // Each pose's candidate radii, inside out.
        let candidates: Vec<Vec<f32>> = unit
            .iter()
            .map(|pose| {
                let mut c = radii.clone();
                if let Some(plane) = &self.scene.plane {
                    let d = pose.origin - com;
                    let rise = plane.normal.dot(d);
                    if rise > 1e-6 {
                        let h = crate::score::cpu::clearance_of(
                            &self.params,
                            plane,
                            &at(pose, 1.0).frame(),
                        );
                        let r = 1.0 - h / rise + PLANE_SLACK;
                        let last = radii[radii.len() - 1];
                        if r > radii[0] && r < last {
                            c.retain(|&x| x > r);
                            c.insert(0, r);
                        }
                    }
                }
                c
            })
            .collect();
        let mut chosen: Vec<Option<(Pose, PoseResult, f32)>> = vec![None; unit.len()];
        let mut open: Vec<usize> = (0..unit.len()).collect();
        let mut round = 0;
        while !open.is_empty() {
            let poses: Vec<Pose> = open
                .iter()
                .map(|&i| at(&unit[i], candidates[i][round]))
                .collect();
            let scored = score(poses.clone())?;
            let mut still = Vec::new();
            for ((&i, pose), r) in open.iter().zip(poses).zip(scored) {
                let last = round + 1 == candidates[i].len();
                if r.status == Status::Ok || last {
                    chosen[i] = Some((pose, r, candidates[i][round]));
                } else {
                    still.push(i);
                }
            }
            open = still;
            round += 1;
        }
        Ok(chosen
            .into_iter()
            .map(|c| c.expect("every pose chosen"))
            .collect())
    }

    /// Approach until contact (`--radius auto:STEP`): [`Prepared::approach`] over the grid;
    /// the result is a one-shell map whose rows carry a `radius` column.
    pub fn map_auto(
        &self,
        directions: crate::poses::Directions,
        rolls: usize,
        step: f32,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<GraspMap> {
        self.map_auto_with(&mut self.scorer()?, directions, rolls, step, progress)
    }

    /// [`Prepared::map_auto`] with an engine kept across calls.
    pub fn map_auto_with(
        &self,
        scorer: &mut Scorer,
        directions: crate::poses::Directions,
        rolls: usize,
        step: f32,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<GraspMap> {
        Sampling {
            directions,
            radii: vec![self.default_radius()],
            rolls,
        }
        .validate()?;
        let start = Instant::now();
        let mut work = crate::score::Work::default();
        let chosen = self.approach(directions, rolls, step, |poses| {
            let results = self.results_with(scorer, &poses, progress)?;
            work.add(&crate::score::Work::total(&results));
            Ok(results)
        })?;
        let info = SamplingInfo {
            kind: format!("auto:{step}"),
            directions: Some(directions.describe()),
            direction_count: Some(directions.count()),
            rolls: Some(rolls),
            radii: Some(self.auto_radii(step)?),
            poses_file: None,
        };
        let mut poses = PoseSet {
            extra_header: vec!["radius".into()],
            ..Default::default()
        };
        for (i, (pose, _, r)) in chosen.iter().enumerate() {
            poses.poses.push(*pose);
            poses.index.push(crate::poses::GridIndex {
                shell: 0,
                dir: (i / rolls) as i32,
                roll: (i % rolls) as i32,
            });
            poses.extra.push(vec![r.to_string()]);
        }
        let results = chosen.into_iter().map(|(_, r, _)| r).collect();
        let mut map = self.map_of(
            poses,
            results,
            info,
            scorer.engine(),
            start.elapsed().as_secs_f64(),
        );
        map.info.work =
            crate::map::WorkInfo::new(&work, self.cloud.points.len() + self.obstacle_points);
        Ok(map)
    }

    /// Scores the poses of a file (or any pose set) with `info` describing where they came from.
    pub fn score(
        &self,
        poses: PoseSet,
        sampling: SamplingInfo,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<GraspMap> {
        self.score_with(&mut self.scorer()?, poses, sampling, progress)
    }

    /// The results of `poses` in order (those outside the reach cone `unreachable`), without
    /// a map around them: what a planner's inner loop needs.
    pub fn results_with(
        &self,
        scorer: &mut Scorer,
        poses: &[Pose],
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PoseResult>> {
        let reachable: Vec<usize> = (0..poses.len())
            .filter(|&i| {
                self.inputs
                    .reach_cone
                    .is_none_or(|cone| cone.contains(self.params.com, poses[i].origin))
            })
            .collect();
        let subset: Vec<Pose> = reachable.iter().map(|&i| poses[i]).collect();
        let scored = scorer.score(
            &self.scene,
            &self.params,
            &subset,
            self.noise.as_ref(),
            progress,
        )?;
        let mut results = vec![
            PoseResult {
                status: Status::Unreachable,
                ..Default::default()
            };
            poses.len()
        ];
        for (&i, r) in reachable.iter().zip(scored) {
            results[i] = r;
        }
        Ok(results)
    }

    /// [`Prepared::score`] with an engine kept across calls.
    pub fn score_with(
        &self,
        scorer: &mut Scorer,
        poses: PoseSet,
        sampling: SamplingInfo,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<GraspMap> {
        let start = Instant::now();
        let results = self.results_with(scorer, &poses.poses, progress)?;
        Ok(self.map_of(
            poses,
            results,
            sampling,
            scorer.engine(),
            start.elapsed().as_secs_f64(),
        ))
    }

    /// The map of `poses` and their `results`, scored by `engine` in `score_seconds`.
    fn map_of(
        &self,
        poses: PoseSet,
        results: Vec<PoseResult>,
        sampling: SamplingInfo,
        engine: &crate::score::Engine,
        score_seconds: f64,
    ) -> GraspMap {
        let c = &self.cloud;
        let info = MapInfo {
            cloud: self.inputs.cloud.clone(),
            units: self.inputs.load.units,
            points: c.points.len(),
            obstacles: self.inputs.obstacles.clone(),
            obstacle_points: self.obstacle_points,
            plane: self.inputs.plane.map(|p| p.to_array()),
            com: c.com.to_array(),
            com_source: c.com_source,
            r_max: c.r_max,
            largest_feature: self.params.largest_feature,
            peduncle: self.params.peduncle.to_array(),
            gripper: self.params.gripper.clone(),
            mu: self.params.mu,
            contact_depth: self.params.contact_depth,
            normals: c.normals_source,
            bad_normals: c.bad_normals,
            sampling,
            backend: engine.backend.into(),
            adapter: engine.adapter.clone(),
            timings_s: Timings {
                load: self.load_seconds,
                normals: c.normals_seconds,
                score: score_seconds,
                write: 0.0,
            },
            work: crate::map::WorkInfo::new(
                &crate::score::Work::total(&results),
                c.points.len() + self.obstacle_points,
            ),
            views: self.views_info(),
            noise: self.inputs.pose_noise.map(|n| NoiseInfo {
                pose_noise: [n.translation, n.rotation_deg],
                noise_samples: n.samples,
                seed: n.seed,
                noise_generator: NoiseInfo::GENERATOR.into(),
            }),
            batch_settings: None,
            hold: crate::map::HoldInfo::new(&self.params.hold),
        };
        let predicted = self.predicted(&results);
        GraspMap {
            poses,
            results,
            info,
            notice: engine.notice.clone(),
            predicted,
        }
    }
}
