//! `map.json`'s content (SPEC §9): the run's inputs, sampling, views, completion, noise,
//! holding, timings and work, as serialisable records.

use std::path::PathBuf;

use serde::Serialize;

use crate::gripper::Gripper;

/// How the poses were made: a grid (`map`) or a file (`score`).
#[derive(Clone, Debug, Serialize)]
pub struct SamplingInfo {
    /// `"grid"` or `"file"`.
    pub kind: String,
    /// `fibonacci:K` or `latlong:NLAT,NLON`, for grids.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub directions: Option<String>,
    /// Directions per shell, for grids.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction_count: Option<usize>,
    /// Rolls per direction, for grids.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolls: Option<usize>,
    /// Shell radii (metres), for grids.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radii: Option<Vec<f32>>,
    /// The poses file, for `score`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub poses_file: Option<PathBuf>,
}

/// Seconds spent in each phase.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Timings {
    /// Reading the file(s), sampling, centre of mass.
    pub load: f64,
    /// Normal estimation (0 when the file's normals were used).
    pub normals: f64,
    /// Scoring the poses.
    pub score: f64,
    /// Writing `map.csv` and `map.json`.
    pub write: f64,
}

/// What `map.json` records of the cameras of a single-view map (SPEC §10).
#[derive(Clone, Debug, Serialize)]
pub struct ViewsInfo {
    /// The cameras' positions.
    pub cameras: Vec<[f32; 3]>,
    /// Each camera's angular pixel `α` (radians).
    pub camera_pixel: Vec<f32>,
    /// Each camera's depth image, width and height in pixels.
    pub image_size: Vec<[u32; 2]>,
    /// `ε` (metres).
    pub occlusion_margin: f32,
    /// `"bodies"` (fingers and palm) or `"strict"` (the closing sweep too).
    pub occlusion: String,
    /// `--complete`: `none`, `mirror`, `symmetry`, `box`, `cylinder` or `auto`.
    pub complete: String,
    /// Points added by mirror completion (counted in `points`).
    pub mirrored_points: usize,
    /// What a fitted completion tried and chose (`--complete` symmetry, box, cylinder, prism
    /// or auto).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub completion: Option<CompletionInfo>,
}

/// What `map.json`'s `views.completion` records (SPEC §10's completion).
#[derive(Clone, Debug, Serialize)]
pub struct CompletionInfo {
    /// The method asked for.
    pub requested: String,
    /// The method used (`auto` resolved; `none` when nothing fitted).
    pub method: String,
    /// Points added by the prediction (counted in `points`).
    pub predicted_points: usize,
    /// The cameras added as having seen them.
    pub virtual_cameras: Vec<[f32; 3]>,
    /// Every prediction tried, with its fit.
    pub candidates: Vec<crate::views::complete::Candidate>,
    /// Why nothing was completed, when nothing was.
    pub note: Option<String>,
    /// Seconds the completion took.
    pub seconds: f64,
}

/// What `map.json` records of the pose noise (SPEC §11).
#[derive(Clone, Debug, Serialize)]
pub struct NoiseInfo {
    /// `[T, DEG]`: σ of the wrist translation (metres) and rotation (degrees).
    pub pose_noise: [f32; 2],
    /// Samples per pose.
    pub noise_samples: usize,
    /// The samples' seed.
    pub seed: u64,
    /// How the samples were drawn.
    pub noise_generator: String,
}

impl NoiseInfo {
    /// The generator, as `map.json` names it.
    pub const GENERATOR: &'static str =
        "splitmix64(seed); per sample 6 standard normals (Box-Muller): t = T*g[0..3], r = DEG*pi/180*g[3..6], R_j = exp([r]x) R";
}

/// What scoring took (`map.json`'s `work`), counted on either backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct WorkInfo {
    /// Pose evaluations (poses and noise samples scored) × points (object and obstacles):
    /// the pairs a scorer without any culling would examine.
    pub pairs_total: u64,
    /// Pose-point pairs the `extremes` pass classified (each at most once per evaluation).
    pub pairs_examined: u64,
    /// Bounding-sphere nodes (blocks and their parents) tested by `extremes` and `patches`.
    pub blocks_tested: u64,
    /// Pairs the `patches` pass re-read (only nodes that may hold a patch point).
    pub patch_pairs_examined: u64,
    /// Poses and noise samples scored.
    pub evaluations: u64,
}

impl WorkInfo {
    /// The counts of `work` against `points` object and obstacle points.
    pub fn new(work: &crate::score::Work, points: usize) -> Self {
        WorkInfo {
            pairs_total: work.evaluations * points as u64,
            pairs_examined: work.pairs,
            blocks_tested: work.nodes,
            patch_pairs_examined: work.patch_pairs,
            evaluations: work.evaluations,
        }
    }

    /// `pairs_examined / pairs_total` (0 when nothing was scored).
    pub fn examined_fraction(&self) -> f64 {
        self.pairs_examined as f64 / (self.pairs_total.max(1)) as f64
    }
}

/// The inputs and run facts recorded in `map.json`.
#[derive(Clone, Debug, Serialize)]
pub struct MapInfo {
    /// The cloud file.
    pub cloud: PathBuf,
    /// The cloud file's length unit.
    pub units: crate::cloud::Units,
    /// Object points scored against.
    pub points: usize,
    /// Obstacle cloud file, when given.
    pub obstacles: Option<PathBuf>,
    /// Obstacle points.
    pub obstacle_points: usize,
    /// The support plane `[a, b, c, d]` (SPEC §15), when one was given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane: Option<[f32; 4]>,
    /// Centre of mass `c_m`.
    pub com: [f32; 3],
    /// How `c_m` was found.
    pub com_source: crate::cloud::ComSource,
    /// `R_max`.
    pub r_max: f32,
    /// Largest object feature `L`.
    pub largest_feature: f32,
    /// Peduncle axis `u_p`.
    pub peduncle: [f32; 3],
    /// The gripper.
    pub gripper: Gripper,
    /// μ.
    pub mu: f32,
    /// δ.
    pub contact_depth: f32,
    /// Where the normals came from.
    pub normals: crate::cloud::NormalsSource,
    /// File normals replaced by estimated ones.
    pub bad_normals: usize,
    /// The pose sampling.
    pub sampling: SamplingInfo,
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// Adapter name or CPU thread count.
    pub adapter: String,
    /// Phase timings.
    pub timings_s: Timings,
    /// What scoring took.
    pub work: WorkInfo,
    /// The cameras, for a single-view map: their keys sit at the top level of `map.json`.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub views: Option<ViewsInfo>,
    /// The pose noise, when the map has SPEC §11's columns: its keys sit at the top level.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseInfo>,
    /// The settings `graspmap batch` made the map with (a rerun compares them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batch_settings: Option<String>,
    /// Holding's inputs and model (SPEC §16).
    pub hold: HoldInfo,
}

/// What `map.json` records of holding (SPEC §16).
#[derive(Clone, Debug, Serialize)]
pub struct HoldInfo {
    /// The object's mass, kg.
    pub mass_kg: f32,
    /// Where the mass came from.
    pub mass_source: String,
    /// Gravity's direction.
    pub gravity: [f32; 3],
    /// Each finger's force, newtons.
    pub force_n: f32,
    /// The model: its file (or `default`), features, and its `trained_on` and `validation`.
    pub model: serde_json::Value,
}

impl HoldInfo {
    /// The record of `hold`.
    pub fn new(hold: &crate::score::HoldParams) -> Self {
        let m = &hold.model;
        HoldInfo {
            mass_kg: hold.mass,
            mass_source: hold.mass_source.clone(),
            gravity: hold.gravity.to_array(),
            force_n: hold.force,
            model: serde_json::json!({
                "source": m.source,
                "features": m.feature_names(),
                "trained_on": m.about["trained_on"],
                "validation": m.about["validation"],
            }),
        }
    }
}
