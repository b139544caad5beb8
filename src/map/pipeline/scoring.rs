//! A prepared object's poses scored: the default shell, a sampling's map, `--radius auto`'s
//! approach until contact, a poses list, each into a [`GraspMap`].

use std::time::Instant;

use glam::Vec3;

use super::{Prepared, RadiusSpec, DEFAULT_CLEARANCE, PLANE_SLACK};
use crate::error::{Error, Result};
use crate::map::{GraspMap, MapInfo, NoiseInfo, SamplingInfo, Timings, ViewsInfo};
use crate::poses::{Pose, PoseSet, Sampling};
use crate::score::{PoseResult, Scorer, Status};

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
