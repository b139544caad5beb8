//! A map folder read back: each `map.csv` row's pose, status and figures by column name,
//! and the `map.json` beside it; its best `ok` poses by a measure (`graspmap best`, the page).

use std::collections::HashMap;
use std::path::Path;

use glam::{Quat, Vec3};

use crate::error::{Error, Result};
use crate::map::table::{Column, Table};
use crate::poses::Pose;
use crate::score::Status;

/// The rows of a `map.csv`.
#[derive(Clone, Debug)]
pub struct MapTable {
    /// The file.
    pub path: std::path::PathBuf,
    /// Column names.
    pub header: Vec<String>,
    /// Each row's pose.
    pub poses: Vec<Pose>,
    /// Each row's status.
    pub status: Vec<Status>,
    /// Each row's `shell, dir, roll`.
    pub index: Vec<[i32; 3]>,
    /// The `map.json` beside `map.csv` (`Null` when there is none).
    pub json: serde_json::Value,
    columns: HashMap<String, Vec<f32>>,
}

/// A `map.json`'s content, `Null` when there is none; bad JSON is an error naming its line.
pub fn read_json(path: &Path) -> Result<serde_json::Value> {
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .map_err(|e| Error::parse(path, format!("line {}", e.line()), e.to_string())),
        Err(_) => Ok(serde_json::Value::Null),
    }
}

/// A map folder's rows (`map.csv`, else `map.parquet`) and `map.json` ([`read_json`]),
/// with the path of `map.csv` for messages.
pub fn read_folder(dir: &Path) -> Result<(std::path::PathBuf, Table, serde_json::Value)> {
    let csv = dir.join("map.csv");
    let parquet = dir.join("map.parquet");
    let table = if csv.is_file() || !parquet.is_file() {
        Table::read_csv(&csv)?
    } else {
        Table::read_parquet(&parquet)?
    };
    Ok((csv, table, read_json(&dir.join("map.json"))?))
}

impl MapTable {
    /// Reads `DIR/map.csv` (or a CSV file given directly).
    pub fn read(path: &Path) -> Result<Self> {
        let path = if path.is_dir() {
            path.join("map.csv")
        } else {
            path.to_path_buf()
        };
        let table = Table::read_csv(&path)?;
        let json = read_json(&path.with_file_name("map.json"))?;
        Self::from_table(&path, &table, json)
    }

    /// The map of `table` and its `map.json` content `json`; `path` names it in messages.
    pub fn from_table(path: &Path, table: &Table, json: serde_json::Value) -> Result<Self> {
        let path = path.to_path_buf();
        let header = table.names.clone();
        let mut columns: HashMap<String, Vec<f32>> = HashMap::new();
        for (name, c) in table.names.iter().zip(&table.columns) {
            if let Some(v) = c.as_f32() {
                columns.insert(name.clone(), v);
            }
        }
        // theta_max, a measure of the registry that map.csv writes as theta1 and theta2.
        if let (Some(a), Some(b), false) = (
            columns.get("theta1"),
            columns.get("theta2"),
            columns.contains_key("theta_max"),
        ) {
            let max = a.iter().zip(b).map(|(a, b)| a.max(*b)).collect();
            columns.insert("theta_max".into(), max);
        }
        let mut status = Vec::new();
        if let Some(Column::Text(names)) = table.get("status") {
            for (row, s) in names.iter().enumerate() {
                status.push(Status::from_name(s).ok_or_else(|| {
                    Error::parse(
                        &path,
                        format!("line {}", row + 2),
                        format!("unknown status '{s}'"),
                    )
                })?);
            }
        }
        let n = status
            .len()
            .max(columns.values().map(Vec::len).max().unwrap_or(0));
        let col = |name: &str| -> Result<Vec<f32>> {
            let c = columns.get(name).cloned().unwrap_or_default();
            if c.len() != n {
                return Err(Error::parse(
                    &path,
                    "header",
                    format!("column {name} is missing or not numeric on every row"),
                ));
            }
            Ok(c)
        };
        let [px, py, pz, qx, qy, qz, qw] = ["px", "py", "pz", "qx", "qy", "qz", "qw"].map(col);
        let (px, py, pz, qx, qy, qz, qw) = (px?, py?, pz?, qx?, qy?, qz?, qw?);
        let poses = (0..n)
            .map(|i| Pose {
                origin: Vec3::new(px[i], py[i], pz[i]),
                rotation: Quat::from_xyzw(qx[i], qy[i], qz[i], qw[i]),
            })
            .collect();
        let grid = |name: &str| {
            columns
                .get(name)
                .filter(|c| c.len() == n)
                .cloned()
                .unwrap_or_else(|| vec![-1.0; n])
        };
        let (s, d, r) = (grid("shell"), grid("dir"), grid("roll"));
        let index = (0..n)
            .map(|i| [s[i] as i32, d[i] as i32, r[i] as i32])
            .collect();
        if status.len() != n {
            status = vec![Status::Ok; n];
        }
        Ok(MapTable {
            path,
            header,
            poses,
            status,
            index,
            json,
            columns,
        })
    }

    /// The centre of mass recorded in `map.json`.
    pub fn com(&self) -> Result<Vec3> {
        let a = self.json["com"]
            .as_array()
            .filter(|a| a.len() == 3 && a.iter().all(|v| v.is_number()));
        let a = a.ok_or_else(|| {
            Error::parse(
                self.path.with_file_name("map.json"),
                "key com",
                "expected [x, y, z]",
            )
        })?;
        let c = |i: usize| a[i].as_f64().unwrap_or(0.0) as f32;
        Ok(Vec3::new(c(0), c(1), c(2)))
    }

    /// The rows.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// A numeric column by name, or an error naming the file.
    pub fn column(&self, name: &str) -> Result<&[f32]> {
        self.columns
            .get(name)
            .map(Vec::as_slice)
            .filter(|c| c.len() == self.len())
            .ok_or_else(|| {
                let hint = if crate::map::ROBUST_COLUMNS.contains(&name) {
                    " (the map was made without `pose_noise`)"
                } else {
                    ""
                };
                Error::parse(
                    &self.path,
                    "header",
                    format!("no numeric column '{name}'{hint}"),
                )
            })
    }
}

/// Two kept grasps must differ by more than this angle, or lie farther apart than the
/// suppression distance.
pub const SUPPRESSION_ANGLE_DEG: f32 = 15.0;

/// Whether two grasps suppress each other: origins at most `d` apart and orientations
/// within [`SUPPRESSION_ANGLE_DEG`].
pub(crate) fn near_duplicate(a: &crate::poses::Pose, b: &crate::poses::Pose, d: f32) -> bool {
    let cos_half = (SUPPRESSION_ANGLE_DEG.to_radians() / 2.0).cos();
    a.origin.distance(b.origin) <= d && a.rotation.dot(b.rotation).abs() >= cos_half
}

/// How `best` chooses.
#[derive(Clone, Debug)]
pub struct BestOptions {
    /// The ranking measure.
    pub measure: String,
    /// How many grasps to keep.
    pub top: usize,
    /// Non-maximum suppression distance (metres), when set.
    pub min_distance: Option<f32>,
}

/// The rows of the best `ok` poses, best first (ties in pose order).
pub fn best(table: &MapTable, options: &BestOptions) -> Result<Vec<usize>> {
    if options.top == 0 {
        return Err(Error::invalid("top", "needs at least 1"));
    }
    if options
        .min_distance
        .is_some_and(|d| !(d.is_finite() && d >= 0.0))
    {
        return Err(Error::invalid("min_distance", "must be a length ≥ 0"));
    }
    let score = table.column(&options.measure)?;
    let mut order: Vec<usize> = (0..table.len())
        .filter(|&i| table.status[i] == Status::Ok)
        .collect();
    order.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
    let mut kept: Vec<usize> = Vec::new();
    for i in order {
        if kept.len() == options.top {
            break;
        }
        let suppressed = options.min_distance.is_some_and(|d| {
            kept.iter()
                .any(|&k| near_duplicate(&table.poses[i], &table.poses[k], d))
        });
        if !suppressed {
            kept.push(i);
        }
    }
    Ok(kept)
}
