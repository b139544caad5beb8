//! The map (SPEC §9): [`GraspMap`], poses with their results and the run's metadata, written
//! as `map.csv`, `map.json` and `map.parquet`; its columns, the measure registry, the typed
//! table both files are written from and read into, a map folder read back ([`folder`]),
//! poses CSVs read in, and the [`pipeline`] that builds a map from files and options.

pub mod columns;
pub mod decimal;
pub mod folder;
mod info;
mod measures;
pub mod pipeline;
pub mod poses_csv;
pub mod table;

use std::collections::BTreeMap;
use std::path::Path;

use crate::base::files::write_atomic;
use crate::error::{Error, Result};
use crate::map::table::{Column, Table};
use crate::poses::{Pose, PoseSet};
use crate::score::{PoseResult, Status};

pub use columns::{COLUMNS, HOLD_COLUMNS, OUTCOME_COLUMNS, ROBUST_COLUMNS};
pub use info::{
    CompletionInfo, HoldInfo, MapInfo, NoiseInfo, SamplingInfo, Timings, ViewsInfo, WorkInfo,
};
pub use measures::{
    figure_reader, map_measures, measure_reader, Measure, HOLD_MEASURES, MEASURES, RESULT_COLUMNS,
    ROBUST_MEASURES,
};

/// Reads one figure of a pose from the pose and its frame.
type PoseFigure = fn(&Pose, &crate::poses::Frame) -> f32;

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
