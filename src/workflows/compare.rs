//! Two maps on the same pose grid, or a map and an empirical map: Eq. 6 agreement,
//! Pearson r, mean absolute difference and the per-status confusion.

use std::collections::BTreeMap;
use std::path::Path;

use glam::Vec3;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::map::folder::MapTable;
use crate::render::field::{aggregate, Aggregate, DirectionValue, PoseSample};
use crate::score::Status;

/// What `compare` found.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// The measure compared.
    pub measure: String,
    /// Eq. 6's tolerance.
    pub tolerance: f32,
    /// Poses compared.
    pub poses: usize,
    /// Eq. 6: % of poses with `|a − b| ≤ tolerance`.
    pub agreement_percent: f64,
    /// Pearson's r over the poses.
    pub pearson_r: f64,
    /// Mean of `|a − b|`.
    pub mean_abs_difference: f64,
    /// Map A's status (rows) against map B's (columns); empty for an empirical map.
    pub confusion: BTreeMap<String, BTreeMap<String, usize>>,
    /// Map B's column, when it is not `measure` (an empirical map's `held`, say).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measure_b: Option<String>,
}

/// A map's measure per pose, non-`ok` poses counting 0.
pub fn values(table: &MapTable, measure: &str) -> Result<Vec<f32>> {
    let col = table.column(measure)?;
    Ok(col
        .iter()
        .zip(&table.status)
        .map(|(v, s)| if *s == Status::Ok { *v } else { 0.0 })
        .collect())
}

fn same_grid(a: &MapTable, b: &MapTable) -> Result<()> {
    let mismatch = |why: String| {
        Error::invalid(
            "MAP_B",
            format!(
                "{} and {} are not on the same pose grid: {why}",
                a.path.display(),
                b.path.display()
            ),
        )
    };
    if a.len() != b.len() {
        return Err(mismatch(format!("{} poses against {}", a.len(), b.len())));
    }
    for (i, (p, q)) in a.poses.iter().zip(&b.poses).enumerate() {
        if p.origin.distance(q.origin) > 1e-5 || p.rotation.dot(q.rotation).abs() < 1.0 - 1e-5 {
            return Err(mismatch(format!("pose {i} differs")));
        }
    }
    Ok(())
}

fn summarise(a: &[f32], b: &[f32], measure: &str, tolerance: f32) -> Comparison {
    let mad = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() as f64)
        .sum::<f64>()
        / a.len().max(1) as f64;
    Comparison {
        measure: measure.into(),
        tolerance,
        poses: a.len(),
        agreement_percent: super::correlated(a, b, tolerance),
        pearson_r: super::pearson(a, b),
        mean_abs_difference: mad,
        confusion: BTreeMap::new(),
        measure_b: None,
    }
}

/// Compares two maps pose by pose; an error when their pose grids differ.
pub fn compare_maps(
    a: &MapTable,
    b: &MapTable,
    measure: &str,
    tolerance: f32,
) -> Result<Comparison> {
    compare_columns(a, b, measure, measure, tolerance)
}

/// Compares map A's `measure` with map B's `measure_b` pose by pose (a computed map beside
/// an empirical one's `held`, SPEC §13); an error when their pose grids differ.
pub fn compare_columns(
    a: &MapTable,
    b: &MapTable,
    measure: &str,
    measure_b: &str,
    tolerance: f32,
) -> Result<Comparison> {
    same_grid(a, b)?;
    let (va, vb) = (values(a, measure)?, values(b, measure_b)?);
    let mut c = summarise(&va, &vb, measure, tolerance);
    c.measure_b = (measure_b != measure).then(|| measure_b.to_string());
    for (sa, sb) in a.status.iter().zip(&b.status) {
        *c.confusion
            .entry(sa.name().into())
            .or_default()
            .entry(sb.name().into())
            .or_default() += 1;
    }
    Ok(c)
}

/// Reads an empirical map against `reference`: `pose,quality` rows, or the pose columns
/// and `quality` (matched to the reference's poses). Returns `(pose index, quality)`.
pub fn read_empirical(path: &Path, reference: &MapTable) -> Result<Vec<(usize, f32)>> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| Error::parse(path, "file", e.to_string()))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| Error::parse(path, "header", e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |n: &str| header.iter().position(|h| h == n);
    let quality =
        col("quality").ok_or_else(|| Error::parse(path, "header", "no column quality"))?;
    let pose_cols: Option<Vec<usize>> = ["px", "py", "pz", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|c| col(c))
        .collect();
    let by_index = col("pose");
    let mut out = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let at = format!("line {}", row + 2);
        let record = record.map_err(|e| Error::parse(path, at.clone(), e.to_string()))?;
        let num = |c: usize| {
            record
                .get(c)
                .and_then(|t| t.trim().parse::<f32>().ok())
                .ok_or_else(|| {
                    Error::parse(
                        path,
                        at.clone(),
                        format!("column {}: not a number", header[c]),
                    )
                })
        };
        let q = num(quality)?;
        if !(0.0..=1.0).contains(&q) {
            return Err(Error::parse(
                path,
                at,
                format!("quality {q} is outside [0, 1]"),
            ));
        }
        let index = match (&pose_cols, by_index) {
            (Some(cols), _) => {
                let o = Vec3::new(num(cols[0])?, num(cols[1])?, num(cols[2])?);
                let r = glam::Quat::from_xyzw(
                    num(cols[3])?,
                    num(cols[4])?,
                    num(cols[5])?,
                    num(cols[6])?,
                )
                .normalize();
                reference
                    .poses
                    .iter()
                    .position(|p| {
                        p.origin.distance(o) <= 1e-5 && p.rotation.dot(r).abs() >= 1.0 - 1e-5
                    })
                    .ok_or_else(|| {
                        Error::parse(path, at.clone(), "pose not on the reference map's grid")
                    })?
            }
            (None, Some(c)) => {
                let i = num(c)? as usize;
                if i >= reference.len() {
                    return Err(Error::parse(
                        path,
                        at,
                        format!(
                            "pose {i} is not in the reference map ({} poses)",
                            reference.len()
                        ),
                    ));
                }
                i
            }
            (None, None) => {
                return Err(Error::parse(
                    path,
                    "header",
                    "needs pose,quality or px,py,pz,qx,qy,qz,qw,quality",
                ))
            }
        };
        out.push((index, q));
    }
    Ok(out)
}

/// Compares a map with an empirical map.
pub fn compare_empirical(
    map: &MapTable,
    empirical: &[(usize, f32)],
    measure: &str,
    tolerance: f32,
) -> Result<Comparison> {
    let v = values(map, measure)?;
    let a: Vec<f32> = empirical.iter().map(|(i, _)| v[*i]).collect();
    let b: Vec<f32> = empirical.iter().map(|(_, q)| *q).collect();
    Ok(summarise(&a, &b, measure, tolerance))
}

/// Per-direction values (max over rolls) of per-pose values, for pictures; `com` is the
/// centre of mass the directions are taken about.
pub fn direction_values(
    table: &MapTable,
    per_pose: &[Option<f32>],
    com: Vec3,
) -> Vec<DirectionValue> {
    let samples: Vec<PoseSample> = (0..table.len())
        .map(|i| PoseSample {
            direction: (table.poses[i].origin - com).normalize_or(Vec3::Z),
            shell: table.index[i][0],
            dir: table.index[i][1],
            roll: table.index[i][2],
            value: per_pose[i],
        })
        .collect();
    aggregate(&samples, 0, Aggregate::Max)
}
