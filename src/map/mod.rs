//! A scored map: poses, results and the run's metadata; `map.csv` and `map.json` (SPEC §9).

pub mod columns;
pub mod decimal;
pub mod folder;
pub mod pipeline;
pub mod poses_csv;
pub mod table;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::base::files::write_atomic;
use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::map::table::{Column, Table};
use crate::poses::{Pose, PoseSet};
use crate::score::{PoseResult, Status};

pub use columns::{COLUMNS, HOLD_COLUMNS, OUTCOME_COLUMNS, ROBUST_COLUMNS};

/// Reads one figure of a result.
pub type Measure = fn(&PoseResult) -> f32;

/// Reads one figure of a pose from the pose and its frame.
type PoseFigure = fn(&Pose, &crate::poses::Frame) -> f32;

/// The result figures of [`COLUMNS`], after `status`, with how to read each.
pub const RESULT_COLUMNS: [(&str, Measure); 25] = [
    ("width", |r| r.width),
    ("p1x", |r| r.p1.x),
    ("p1y", |r| r.p1.y),
    ("p1z", |r| r.p1.z),
    ("n1x", |r| r.n1.x),
    ("n1y", |r| r.n1.y),
    ("n1z", |r| r.n1.z),
    ("p2x", |r| r.p2.x),
    ("p2y", |r| r.p2.y),
    ("p2z", |r| r.p2.z),
    ("n2x", |r| r.n2.x),
    ("n2y", |r| r.n2.y),
    ("n2z", |r| r.n2.z),
    ("theta1", |r| r.theta1),
    ("theta2", |r| r.theta2),
    ("fca", |r| r.fca),
    ("sd", |r| r.sd),
    ("sdw", |r| r.sdw),
    ("sdl", |r| r.sdl),
    ("pao", |r| r.pao),
    ("q_fs", |r| r.q_fs),
    ("q_fsp", |r| r.q_fsp),
    ("fc", |r| r.fc),
    ("mu_min", |r| r.mu_min),
    ("q_fw", |r| r.q_fw),
];

/// The columns of [`HOLD_COLUMNS`], with how to read each from a result.
pub const HOLD_MEASURES: [(&str, Measure); 6] = [
    ("tau_g", |r| r.hold.tau_g),
    ("grip_ratio", |r| r.hold.grip_ratio),
    ("tip_depth", |r| r.hold.tip_depth),
    ("opposition", |r| r.hold.opposition),
    ("torque_ratio", |r| r.hold.torque_ratio),
    ("p_hold", |r| r.hold.p_hold),
];

/// SPEC §5's measures (and `width`, `theta_max`), with how to read each from a result.
pub const MEASURES: [(&str, Measure); 12] = [
    ("fca", |r| r.fca),
    ("sd", |r| r.sd),
    ("sdw", |r| r.sdw),
    ("sdl", |r| r.sdl),
    ("pao", |r| r.pao),
    ("q_fs", |r| r.q_fs),
    ("q_fsp", |r| r.q_fsp),
    ("fc", |r| r.fc),
    ("mu_min", |r| r.mu_min),
    ("q_fw", |r| r.q_fw),
    ("width", |r| r.width),
    ("theta_max", |r| r.theta1.max(r.theta2)),
];

/// Every measure of every map, summarised in `map.json`: [`MEASURES`], then
/// [`HOLD_MEASURES`].
pub fn map_measures() -> impl Iterator<Item = &'static (&'static str, Measure)> {
    MEASURES.iter().chain(HOLD_MEASURES.iter())
}

/// The robust measures (SPEC §11), summarised in `map.json` when the map has pose noise.
pub const ROBUST_MEASURES: [(&str, Measure); 5] = [
    ("p_ok", |r| r.robust.p_ok),
    ("p_fc", |r| r.robust.p_fc),
    ("fca_mean", |r| r.robust.fca_mean),
    ("q_fs_mean", |r| r.robust.q_fs_mean),
    ("q_fsp_mean", |r| r.robust.q_fsp_mean),
];

/// The reader of a measure by its `map.csv` name.
pub fn measure_reader(name: &str) -> Result<Measure> {
    map_measures()
        .chain(&ROBUST_MEASURES)
        .find(|(n, _)| *n == name)
        .map(|(_, f)| *f)
        .ok_or_else(|| {
            let names: Vec<&str> = map_measures()
                .chain(&ROBUST_MEASURES)
                .map(|(n, _)| *n)
                .collect();
            Error::invalid(
                "measure",
                format!("unknown measure '{name}' (one of {})", names.join(", ")),
            )
        })
}

/// The reader of a result figure of `map.csv` by its column name: [`RESULT_COLUMNS`],
/// [`HOLD_MEASURES`] (and `theta_max`, which has no column).
pub fn figure_reader(name: &str) -> Result<Measure> {
    RESULT_COLUMNS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, f)| Ok(*f))
        .unwrap_or_else(|| measure_reader(name))
}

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

/// A scored map.
#[derive(Clone, Debug)]
pub struct GraspMap {
    /// The poses, in pose order.
    pub poses: PoseSet,
    /// One result per pose.
    pub results: Vec<PoseResult>,
    /// Inputs and run facts.
    pub info: MapInfo,
    /// Which engine scored the map, and why (for the user, not the files).
    pub notice: String,
    /// Per pose, whether a contact lies on a predicted point (`--complete`; `None` when
    /// nothing was predicted): `map.csv`'s last column, `predicted`.
    pub predicted: Option<Vec<bool>>,
}

impl GraspMap {
    /// The reader of `measure` (a [`MEASURES`] or [`ROBUST_MEASURES`] name); a robust measure
    /// needs a map scored with pose noise.
    pub fn measure(&self, measure: &str) -> Result<Measure> {
        let get = measure_reader(measure)?;
        if ROBUST_COLUMNS.contains(&measure) && self.info.noise.is_none() {
            return Err(Error::invalid(
                "measure",
                format!(
                    "{measure} is a mean over pose-noise samples (SPEC §11): give `pose_noise`"
                ),
            ));
        }
        Ok(get)
    }

    /// The map's rows as typed columns, in `map.csv`'s order: [`COLUMNS`], then
    /// [`ROBUST_COLUMNS`] with pose noise, then the extra input columns (text; `radius` of
    /// `--radius auto` as a figure), then [`HOLD_COLUMNS`].
    pub fn to_table(&self) -> Table {
        use rayon::prelude::*;
        let poses = &self.poses.poses;
        let index = &self.poses.index;
        let frames: Vec<crate::poses::Frame> = poses.par_iter().map(|p| p.frame()).collect();
        let mut t = Table::default();
        t.push("pose", Column::Int((0..poses.len() as i64).collect()));
        t.push(
            "shell",
            Column::Int(index.iter().map(|g| g.shell as i64).collect()),
        );
        t.push(
            "dir",
            Column::Int(index.iter().map(|g| g.dir as i64).collect()),
        );
        t.push(
            "roll",
            Column::Int(index.iter().map(|g| g.roll as i64).collect()),
        );
        let pose_figures: [(&str, PoseFigure); 13] = [
            ("px", |p, _| p.origin.x),
            ("py", |p, _| p.origin.y),
            ("pz", |p, _| p.origin.z),
            ("qx", |p, _| p.rotation.x),
            ("qy", |p, _| p.rotation.y),
            ("qz", |p, _| p.rotation.z),
            ("qw", |p, _| p.rotation.w),
            ("ax", |_, f| f.a.x),
            ("ay", |_, f| f.a.y),
            ("az", |_, f| f.a.z),
            ("cx", |_, f| f.c.x),
            ("cy", |_, f| f.c.y),
            ("cz", |_, f| f.c.z),
        ];
        // Columns are gathered in parallel, one each.
        let columns: Vec<Vec<f32>> = pose_figures
            .par_iter()
            .map(|(_, get)| poses.iter().zip(&frames).map(|(p, f)| get(p, f)).collect())
            .collect();
        for ((name, _), column) in pose_figures.iter().zip(columns) {
            t.push(*name, Column::Float(column));
        }
        t.push(
            "status",
            Column::Text(
                self.results
                    .par_iter()
                    .map(|r| r.status.name().into())
                    .collect(),
            ),
        );
        let robust: &[(&str, Measure)] = if self.info.noise.is_some() {
            &ROBUST_MEASURES
        } else {
            &[]
        };
        let named: Vec<&(&str, Measure)> = RESULT_COLUMNS.iter().chain(robust).collect();
        let columns: Vec<Vec<f32>> = named
            .par_iter()
            .map(|(_, get)| self.results.iter().map(get).collect())
            .collect();
        for (&&(name, _), column) in named.iter().zip(columns) {
            t.push(name, Column::Float(column));
        }
        for (k, name) in self.poses.extra_header.iter().enumerate() {
            let values: Vec<String> = self
                .poses
                .extra
                .iter()
                .map(|row| row.get(k).cloned().unwrap_or_default())
                .collect();
            let figures: Option<Vec<f32>> = (name == "radius")
                .then(|| values.iter().map(|v| v.parse().ok()).collect())
                .flatten();
            t.push(
                name.clone(),
                figures.map_or(Column::Text(values), Column::Float),
            );
        }
        let columns: Vec<Vec<f32>> = HOLD_MEASURES
            .par_iter()
            .map(|(_, get)| self.results.iter().map(get).collect())
            .collect();
        for (&(name, _), column) in HOLD_MEASURES.iter().zip(columns) {
            t.push(name, Column::Float(column));
        }
        if let Some(predicted) = &self.predicted {
            t.push(
                "predicted",
                Column::Int(predicted.iter().map(|&p| p as i64).collect()),
            );
        }
        t
    }

    /// `map.csv` as text.
    pub fn to_csv(&self) -> String {
        self.to_table().to_csv()
    }

    /// How many poses have each status, every status listed (0 when none has it).
    pub fn counts(&self) -> BTreeMap<Status, usize> {
        let mut counts: BTreeMap<Status, usize> = Status::ALL.iter().map(|s| (*s, 0)).collect();
        for r in &self.results {
            *counts.entry(r.status).or_default() += 1;
        }
        counts
    }

    /// `map.json` as a JSON value: the inputs, and the keys SPEC §9 names.
    pub fn to_json(&self) -> serde_json::Value {
        let counts: BTreeMap<&str, usize> = self
            .counts()
            .into_iter()
            .map(|(s, n)| (s.name(), n))
            .collect();
        let ok: Vec<&PoseResult> = self
            .results
            .iter()
            .filter(|r| r.status == Status::Ok)
            .collect();
        let (mut mean, mut max) = (BTreeMap::new(), BTreeMap::new());
        let robust: &[(&str, Measure)] = if self.info.noise.is_some() {
            &ROBUST_MEASURES
        } else {
            &[]
        };
        for &(name, get) in map_measures().chain(robust) {
            let sum: f64 = ok.iter().map(|r| get(r) as f64).sum();
            mean.insert(
                name,
                if ok.is_empty() {
                    0.0
                } else {
                    sum / ok.len() as f64
                },
            );
            max.insert(name, ok.iter().map(|r| get(r) as f64).fold(0.0, f64::max));
        }
        let score_s = self.info.timings_s.score.max(1e-9);
        let poses = self.results.len();
        let mut json = serde_json::to_value(&self.info).expect("map info serialises");
        let extra = serde_json::json!({
            "poses": poses,
            "throughput": {
                "poses_per_s": poses as f64 / score_s,
                "pairs_per_s": poses as f64 * (self.info.points + self.info.obstacle_points) as f64 / score_s,
                "examined_pairs_per_s": self.info.work.pairs_examined as f64 / score_s,
            },
            "summary": {"counts": counts, "mean": mean, "max": max},
        });
        json.as_object_mut()
            .expect("object")
            .extend(extra.as_object().expect("object").clone());
        json
    }

    /// Writes `dir/map.csv` and `dir/map.json`, each through a temporary file renamed into
    /// place, so that a failed run leaves no partial file; records the write time.
    pub fn write(&mut self, dir: &Path) -> Result<()> {
        let start = std::time::Instant::now();
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        write_atomic(&dir.join("map.csv"), self.to_csv().as_bytes())?;
        self.info.timings_s.write = start.elapsed().as_secs_f64();
        let json = serde_json::to_string_pretty(&self.to_json()).expect("json serialises");
        write_atomic(&dir.join("map.json"), json.as_bytes())
    }

    /// Writes `dir/map.parquet`: [`GraspMap::to_table`]'s typed columns.
    pub fn write_parquet(&self, dir: &Path) -> Result<()> {
        self.to_table().write_parquet(&dir.join("map.parquet"))
    }
}
