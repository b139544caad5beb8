//! A scored map: poses, results and the run's metadata; `map.csv` and `map.json` (SPEC §9).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::poses::PoseSet;
use crate::score::{PoseResult, Status};

/// The columns of `map.csv`, in order: SPEC §9's, then `q_fw`; extra input columns follow.
pub const COLUMNS: [&str; 43] = [
    "pose", "shell", "dir", "roll", "px", "py", "pz", "qx", "qy", "qz", "qw", "ax", "ay", "az",
    "cx", "cy", "cz", "status", "width", "p1x", "p1y", "p1z", "n1x", "n1y", "n1z", "p2x", "p2y",
    "p2z", "n2x", "n2y", "n2z", "theta1", "theta2", "fca", "sd", "sdw", "sdl", "pao", "q_fs",
    "q_fsp", "fc", "mu_min", "q_fw",
];

/// Reads one figure of a result.
pub type Measure = fn(&PoseResult) -> f32;

/// The measures summarised in `map.json`, with how to read each from a result.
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

/// The columns SPEC §11 adds after [`COLUMNS`] when the map has pose noise.
pub const ROBUST_COLUMNS: [&str; 5] = ["p_ok", "p_fc", "fca_mean", "q_fs_mean", "q_fsp_mean"];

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
    MEASURES
        .iter()
        .chain(&ROBUST_MEASURES)
        .find(|(n, _)| *n == name)
        .map(|(_, f)| *f)
        .ok_or_else(|| {
            let names: Vec<&str> = MEASURES
                .iter()
                .chain(&ROBUST_MEASURES)
                .map(|(n, _)| *n)
                .collect();
            Error::invalid(
                "--measure",
                format!("unknown measure '{name}' (one of {})", names.join(", ")),
            )
        })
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
    /// `"none"` or `"mirror"`.
    pub complete: String,
    /// Points added by mirror completion (counted in `points`).
    pub mirrored_points: usize,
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
    /// The cameras, for a single-view map: their keys sit at the top level of `map.json`.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub views: Option<ViewsInfo>,
    /// The pose noise, when the map has SPEC §11's columns: its keys sit at the top level.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseInfo>,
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
}

fn push_floats(line: &mut String, values: &[f32]) {
    for v in values {
        // Display of f32 is the shortest text that reads back as the same f32.
        let _ = write!(line, ",{v}");
    }
}

impl GraspMap {
    /// The reader of `measure` (a [`MEASURES`] or [`ROBUST_MEASURES`] name); a robust measure
    /// needs a map scored with pose noise.
    pub fn measure(&self, measure: &str) -> Result<Measure> {
        let get = measure_reader(measure)?;
        if ROBUST_COLUMNS.contains(&measure) && self.info.noise.is_none() {
            return Err(Error::invalid(
                "--measure",
                format!(
                    "{measure} is a mean over pose-noise samples (SPEC §11): give --pose-noise"
                ),
            ));
        }
        Ok(get)
    }

    /// `map.csv` as text.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.results.len() * 300);
        let robust = self.info.noise.is_some();
        out.push_str(&COLUMNS.join(","));
        if robust {
            out.push(',');
            out.push_str(&ROBUST_COLUMNS.join(","));
        }
        for h in &self.poses.extra_header {
            out.push(',');
            out.push_str(&csv_field(h));
        }
        out.push('\n');
        for (i, (pose, r)) in self.poses.poses.iter().zip(&self.results).enumerate() {
            let g = self.poses.index[i];
            let f = pose.frame();
            let q = pose.rotation;
            let _ = write!(out, "{i},{},{},{}", g.shell, g.dir, g.roll);
            push_floats(
                &mut out,
                &[
                    pose.origin.x,
                    pose.origin.y,
                    pose.origin.z,
                    q.x,
                    q.y,
                    q.z,
                    q.w,
                ],
            );
            push_floats(&mut out, &[f.a.x, f.a.y, f.a.z, f.c.x, f.c.y, f.c.z]);
            out.push(',');
            out.push_str(r.status.name());
            let values = [
                r.width, r.p1.x, r.p1.y, r.p1.z, r.n1.x, r.n1.y, r.n1.z, r.p2.x, r.p2.y, r.p2.z,
                r.n2.x, r.n2.y, r.n2.z, r.theta1, r.theta2, r.fca, r.sd, r.sdw, r.sdl, r.pao,
                r.q_fs, r.q_fsp, r.fc, r.mu_min, r.q_fw,
            ];
            push_floats(&mut out, &values);
            if robust {
                let m = &r.robust;
                push_floats(
                    &mut out,
                    &[m.p_ok, m.p_fc, m.fca_mean, m.q_fs_mean, m.q_fsp_mean],
                );
            }
            if let Some(extra) = self.poses.extra.get(i) {
                for v in extra {
                    out.push(',');
                    out.push_str(&csv_field(v));
                }
            }
            out.push('\n');
        }
        out
    }

    /// `map.json` as a JSON value: the inputs, and the keys SPEC §9 names.
    pub fn to_json(&self) -> serde_json::Value {
        let mut counts: BTreeMap<&str, usize> = Status::ALL.iter().map(|s| (s.name(), 0)).collect();
        for r in &self.results {
            *counts.entry(r.status.name()).or_default() += 1;
        }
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
        for &(name, get) in MEASURES.iter().chain(robust) {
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
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder, renamed into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes).map_err(|e| Error::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
