//! From files and parameters to a scored [`GraspMap`](crate::map::GraspMap): the library call behind `map` and `score`.

mod prepare;
mod scoring;

use std::path::PathBuf;

use glam::Vec3;

use crate::cloud::{Cloud, LoadOptions};
use crate::error::{Error, Result};
use crate::gripper::Gripper;
pub use crate::poses::ReachCone;
use crate::score::{Backend, PoseNoise};
pub use prepare::{load_options, prepare, prepare_cloud, prepare_parts, Prepared};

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
