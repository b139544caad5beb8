//! A poses CSV read in (`graspmap score --poses`, SPEC §9): `px,py,pz,qx,qy,qz,qw` and any
//! extra columns, which are carried through to `map.csv`. A `map.csv` read as poses keeps
//! only its pose: its own columns are not carried twice.

use std::path::Path;

use glam::Quat;

use crate::error::{Error, Result};
use crate::poses::{pose_from_values, GridIndex, PoseSet};

/// The columns a poses CSV must have.
pub const POSE_COLUMNS: [&str; 7] = ["px", "py", "pz", "qx", "qy", "qz", "qw"];

/// Reads a poses CSV (`px,py,pz,qx,qy,qz,qw` + extra columns), with warnings for
/// quaternions that needed normalising.
pub fn read_poses_csv(path: &Path) -> Result<(PoseSet, Vec<String>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_poses_from(path, file)
}

/// [`read_poses_csv`] of CSV text from `input` (`path` names it in messages).
pub fn read_poses_from(path: &Path, input: impl std::io::Read) -> Result<(PoseSet, Vec<String>)> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(input);
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(path, e))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut col = [0usize; 7];
    let missing: Vec<&str> = POSE_COLUMNS
        .iter()
        .filter(|c| !header.iter().any(|h| h == *c))
        .copied()
        .collect();
    if !missing.is_empty() {
        return Err(Error::parse(
            path,
            "header",
            format!(
                "missing column(s) {} (needs {})",
                missing.join(", "),
                POSE_COLUMNS.join(",")
            ),
        ));
    }
    for (i, name) in POSE_COLUMNS.iter().enumerate() {
        col[i] = header.iter().position(|h| h == name).expect("checked");
    }
    let carried = ["pose", "shell", "dir", "roll"];
    let extra_cols: Vec<usize> = (0..header.len())
        .filter(|i| {
            !col.contains(i)
                && !carried.contains(&header[*i].as_str())
                && !super::columns::COLUMNS.contains(&header[*i].as_str())
                && !super::columns::ROBUST_COLUMNS.contains(&header[*i].as_str())
                && !super::columns::HOLD_COLUMNS.contains(&header[*i].as_str())
        })
        .collect();
    let mut set = PoseSet {
        extra_header: extra_cols.iter().map(|&i| header[i].clone()).collect(),
        ..Default::default()
    };
    let mut warnings = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let record = record.map_err(|e| csv_error(path, e))?;
        let line = record
            .position()
            .map(|p| p.line())
            .unwrap_or(row as u64 + 2);
        let at = || format!("line {line}");
        let mut v = [0f32; 7];
        for (k, &c) in col.iter().enumerate() {
            let t = record.get(c).unwrap_or("");
            v[k] = t.parse().map_err(|_| {
                Error::parse(
                    path,
                    at(),
                    format!("column {}: '{t}' is not a number", POSE_COLUMNS[k]),
                )
            })?;
            if !v[k].is_finite() {
                return Err(Error::parse(
                    path,
                    at(),
                    format!("column {}: '{t}' is not finite", POSE_COLUMNS[k]),
                ));
            }
        }
        let (pose, normalised) = pose_from_values(v).map_err(|m| Error::parse(path, at(), m))?;
        if normalised {
            warnings.push(format!(
                "{}: {}: quaternion norm {} normalised",
                path.display(),
                at(),
                Quat::from_xyzw(v[3], v[4], v[5], v[6]).length()
            ));
        }
        set.poses.push(pose);
        set.index.push(GridIndex::NONE);
        set.extra.push(
            extra_cols
                .iter()
                .map(|&i| record.get(i).unwrap_or("").to_string())
                .collect(),
        );
    }
    if set.poses.is_empty() {
        return Err(Error::parse(path, "data", "no poses"));
    }
    Ok((set, warnings))
}

fn csv_error(path: &Path, e: csv::Error) -> Error {
    let at = e
        .position()
        .map(|p| format!("line {}", p.line()))
        .unwrap_or_else(|| "csv".into());
    let message = e.to_string();
    match e.into_kind() {
        csv::ErrorKind::Io(io) => Error::io(path, io),
        _ => Error::parse(path, at, message),
    }
}
