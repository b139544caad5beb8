//! Scoring poses (SPEC §4–5): the shared types, and the choice of backend.

pub mod cpu;
pub mod gpu;
pub mod hold;
pub mod measures;
pub mod robust;
pub mod scene;

use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use rayon::prelude::*;

pub use crate::cloud::plane::Plane;
pub use hold::{Hold, HoldModel, HoldParams};
pub use robust::{Noise, PoseNoise, Robust};
pub use scene::Scene;

use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::poses::Pose;

/// The outcome class of a pose.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Status {
    /// Two contact patches: the measures are computed.
    Ok,
    /// An object or obstacle point lies in a finger or the palm.
    Collision,
    /// No object point lies in the closing region.
    #[default]
    Empty,
    /// The contacts coincide or a patch's normals cancel.
    Degenerate,
    /// The wrist lies outside the reach cone (`--reach-cone`); not scored.
    Unreachable,
    /// A finger or the palm reaches space no camera saw (SPEC §10).
    Occluded,
}

impl Status {
    /// Every status, in the order summaries list them.
    pub const ALL: [Status; 6] = [
        Status::Ok,
        Status::Collision,
        Status::Empty,
        Status::Degenerate,
        Status::Unreachable,
        Status::Occluded,
    ];

    /// The name written in `map.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Collision => "collision",
            Status::Empty => "empty",
            Status::Degenerate => "degenerate",
            Status::Unreachable => "unreachable",
            Status::Occluded => "occluded",
        }
    }

    /// The status a `map.csv` name stands for.
    pub fn from_name(s: &str) -> Option<Self> {
        Status::ALL.into_iter().find(|st| st.name() == s)
    }
}

/// Everything SPEC §4–5 says about one pose; every figure is 0 unless `status` is `Ok`.
/// Two results are equal when their outcomes are: [`PoseResult::work`] (how much culling a
/// backend managed) is left out of the comparison.
#[derive(Clone, Copy, Debug, Default)]
pub struct PoseResult {
    /// The outcome class.
    pub status: Status,
    /// `x_max − x_min` (metres).
    pub width: f32,
    /// The "+" contact `p_i`.
    pub p1: Vec3,
    /// Its normal `n_i`.
    pub n1: Vec3,
    /// The "−" contact `p_j`.
    pub p2: Vec3,
    /// Its normal `n_j`.
    pub n2: Vec3,
    /// `θ_i` (radians).
    pub theta1: f32,
    /// `θ_j` (radians).
    pub theta2: f32,
    /// Force closure angle.
    pub fca: f32,
    /// Stability distance (metres).
    pub sd: f32,
    /// SD normalised by the finger width.
    pub sdw: f32,
    /// SD normalised by the largest object feature.
    pub sdl: f32,
    /// Parallel approach orientation.
    pub pao: f32,
    /// `0.5 FCA + 0.5 SDL`, cropped.
    pub q_fs: f32,
    /// `(SDW + FCA + PAO) / 3`, cropped.
    pub q_fsp: f32,
    /// Dex-Net's two-contact force closure (0 or 1).
    pub fc: f32,
    /// The smallest friction coefficient for force closure.
    pub mu_min: f32,
    /// `(FCA + SDW) / 2`, cropped: the paper's Fig. 4c map ("FCA and SDW_f").
    pub q_fw: f32,
    /// SPEC §11's means over the pose's noise samples; zero unless it was scored with
    /// pose noise.
    pub robust: Robust,
    /// SPEC §16's holding features and `p_hold`.
    pub hold: Hold,
    /// What scoring the pose (and its noise samples) took; not a measure.
    pub work: Work,
}

impl PartialEq for PoseResult {
    fn eq(&self, other: &Self) -> bool {
        self.outcome() == other.outcome()
    }
}

impl PoseResult {
    /// Every field but `work`, for comparisons.
    fn outcome(&self) -> (Status, [f32; 13], [Vec3; 4], Robust, Hold) {
        (
            self.status,
            [
                self.width,
                self.theta1,
                self.theta2,
                self.fca,
                self.sd,
                self.sdw,
                self.sdl,
                self.pao,
                self.q_fs,
                self.q_fsp,
                self.fc,
                self.mu_min,
                self.q_fw,
            ],
            [self.p1, self.n1, self.p2, self.n2],
            self.robust,
            self.hold,
        )
    }
}

/// The work of scoring: pose evaluations, the pose-point pairs they examined, and the
/// hierarchy nodes they tested (`map.json`'s `work`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Work {
    /// Poses and noise samples scored.
    pub evaluations: u64,
    /// Pose-point pairs classified by the `extremes` pass (each pair at most once).
    pub pairs: u64,
    /// Bounding-sphere nodes tested by the `extremes` and `patches` passes.
    pub nodes: u64,
    /// Pairs re-read by the `patches` pass (only nodes that may touch a patch).
    pub patch_pairs: u64,
}

impl Work {
    /// Adds `other` to these counts.
    pub fn add(&mut self, other: &Work) {
        self.evaluations += other.evaluations;
        self.pairs += other.pairs;
        self.nodes += other.nodes;
        self.patch_pairs += other.patch_pairs;
    }

    /// The total over `results`.
    pub fn total(results: &[PoseResult]) -> Work {
        let mut w = Work::default();
        for r in results {
            w.add(&r.work);
        }
        w
    }
}

/// The scoring parameters that are not the points or the poses.
#[derive(Clone, Debug)]
pub struct ScoreParams {
    /// The gripper.
    pub gripper: Gripper,
    /// Friction coefficient μ.
    pub mu: f32,
    /// Contact patch depth δ (metres).
    pub contact_depth: f32,
    /// Centre of mass `c_m`.
    pub com: Vec3,
    /// Largest object feature `L`.
    pub largest_feature: f32,
    /// Peduncle axis `u_p` (unit).
    pub peduncle: Vec3,
    /// What holding needs: mass, gravity, force and the `p_hold` model (SPEC §16).
    pub hold: HoldParams,
}

impl ScoreParams {
    /// Checks μ, δ, L, the peduncle axis and holding's inputs (a [`Gripper`] is valid once
    /// built).
    pub fn validate(&self) -> Result<()> {
        self.hold.validate()?;
        if !(self.mu.is_finite() && self.mu > 0.0) {
            return Err(Error::invalid(
                "mu",
                format!("must be a finite number > 0, got {}", self.mu),
            ));
        }
        if !(self.contact_depth.is_finite() && self.contact_depth >= 0.0) {
            return Err(Error::invalid(
                "contact_depth",
                format!("must be a finite length ≥ 0, got {}", self.contact_depth),
            ));
        }
        if !(self.largest_feature.is_finite() && self.largest_feature > 0.0) {
            return Err(Error::invalid(
                "largest_feature",
                format!("must be a finite length > 0, got {}", self.largest_feature),
            ));
        }
        if !self.com.is_finite() {
            return Err(Error::invalid("com", "must be finite"));
        }
        if (self.peduncle.length() - 1.0).abs() >= 1e-4 || !self.peduncle.is_finite() {
            return Err(Error::invalid("peduncle", "must be a unit vector"));
        }
        Ok(())
    }
}

/// Which engine scores the poses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// A real GPU when one exists, else the CPU.
    #[default]
    Auto,
    /// The CPU reference scorer (rayon).
    Cpu,
    /// The WGSL scorer on a wgpu adapter.
    Gpu,
}

impl crate::base::names::Named for Backend {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Backend::Auto,
            "auto",
            "A real GPU when one exists, else the CPU",
        ),
        (Backend::Cpu, "cpu", "The CPU reference scorer (rayon)"),
        (Backend::Gpu, "gpu", "The WGSL scorer on a wgpu adapter"),
    ];
}

/// What scored a map, for `map.json`, and a one-line notice for the user.
#[derive(Clone, Debug)]
pub struct Engine {
    /// `"cpu"` or `"gpu"`.
    pub backend: &'static str,
    /// The adapter's name, or the CPU thread count.
    pub adapter: String,
    /// Which engine was chosen, and why.
    pub notice: String,
}

/// Scores `poses` on the CPU, in parallel; `progress` is called with the number of poses done.
/// With `noise`, every pose's samples are scored too and their means fill
/// [`PoseResult::robust`]. The results do not depend on the thread count.
pub fn score_cpu(
    scene: &Scene,
    params: &ScoreParams,
    poses: &[Pose],
    noise: Option<&Noise>,
    progress: &(dyn Fn(usize) + Sync),
) -> Vec<PoseResult> {
    let done = AtomicUsize::new(0);
    let mut results = vec![PoseResult::default(); poses.len()];
    // Chunks of at most 256 poses, and at least 16 per thread, so that a short list (a
    // planner's refinement) is shared by every thread too.
    let most = match noise {
        Some(n) => (256 / (n.samples() + 1)).max(1),
        None => 256,
    };
    let chunk = most
        .min(poses.len().div_ceil(16 * rayon::current_num_threads()))
        .max(1);
    results
        .par_chunks_mut(chunk)
        .zip(poses.par_chunks(chunk))
        .for_each(|(out, chunk)| {
            for (r, pose) in out.iter_mut().zip(chunk) {
                *r = cpu::score_pose(scene, params, &pose.frame());
                if let Some(noise) = noise {
                    let (robust, work) = cpu::score_samples(scene, params, pose, noise);
                    r.robust = robust;
                    r.work.add(&work);
                }
            }
            progress(done.fetch_add(chunk.len(), Ordering::Relaxed) + chunk.len());
        });
    results
}

fn cpu_engine(notice: String) -> Engine {
    Engine {
        backend: "cpu",
        adapter: format!("{} threads", rayon::current_num_threads()),
        notice,
    }
}

/// A scoring engine chosen once: the CPU, or a GPU whose device, pipelines and buffers are
/// kept for every later call (a batch of objects, a planner's loop).
pub struct Scorer {
    gpu: Option<gpu::GpuScorer>,
    engine: Engine,
}

impl Scorer {
    /// Chooses the engine. `adapter` picks a GPU adapter by a part of its name. `Auto` uses
    /// a hardware GPU when there is one and the CPU otherwise (a software adapter such as
    /// lavapipe is slower than the CPU scorer); `Gpu` takes any adapter.
    pub fn new(backend: Backend, adapter: Option<&str>) -> Result<Self> {
        let filter = match backend {
            Backend::Cpu => {
                return Ok(Scorer {
                    gpu: None,
                    engine: cpu_engine("scoring on the CPU".into()),
                })
            }
            Backend::Auto => crate::gpu::AdapterFilter::Hardware,
            Backend::Gpu => crate::gpu::AdapterFilter::Any,
        };
        match gpu::GpuScorer::new(filter, adapter) {
            Ok(scorer) => {
                let a = scorer.adapter();
                let engine = Engine {
                    backend: "gpu",
                    adapter: a.name.clone(),
                    notice: format!(
                        "scoring on the GPU: {} ({}, {})",
                        a.name, a.backend, a.device_type
                    ),
                };
                Ok(Scorer {
                    gpu: Some(scorer),
                    engine,
                })
            }
            Err(e) if backend == Backend::Auto => Ok(Scorer {
                gpu: None,
                engine: cpu_engine(format!("auto: {e}; scoring on the CPU")),
            }),
            Err(e) => Err(e),
        }
    }

    /// What scores, and why.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Scores `poses` (and, with `noise`, their samples) against `scene`.
    pub fn score(
        &mut self,
        scene: &Scene,
        params: &ScoreParams,
        poses: &[Pose],
        noise: Option<&Noise>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<PoseResult>> {
        params.validate()?;
        match &mut self.gpu {
            None => Ok(score_cpu(scene, params, poses, noise, progress)),
            Some(gpu) => {
                gpu.set_scene(scene, params)?;
                gpu.score(poses, noise, progress)
            }
        }
    }
}

/// Scores `poses` (and, with `noise`, their samples) with an engine chosen as
/// [`Scorer::new`] chooses it, for one call.
pub fn score(
    scene: &Scene,
    params: &ScoreParams,
    poses: &[Pose],
    noise: Option<&Noise>,
    backend: Backend,
    adapter: Option<&str>,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Vec<PoseResult>, Engine)> {
    params.validate()?;
    let mut scorer = Scorer::new(backend, adapter)?;
    let results = scorer.score(scene, params, poses, noise, progress)?;
    Ok((results, scorer.engine))
}
