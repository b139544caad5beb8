//! An object loaded and checked once ([`Prepared`]): its cloud, obstacles, cameras and
//! completion, the scorer's scene and parameters, ready to score any pose set.

use std::time::Instant;

use glam::Vec3;

use super::{hold_params, CameraSource, Completion, Inputs};
use crate::cloud::{self, Cloud, LoadOptions};
use crate::error::{Error, Result};
use crate::score::{Noise, Scene, ScoreParams};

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
    // A map scores every point: normals left pending are estimated now.
    cloud.fill_normals();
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
