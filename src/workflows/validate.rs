//! Validation against physical trials (SPEC §7, the paper's Eq. 5 and 6).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::map::{GraspMap, SamplingInfo};
use crate::pipeline::Prepared;
use crate::poses::{read_poses_from, PoseSet};
use crate::render::scene::measure_reader;

/// One trial's grades: task completed (0/1), motion stable (0/1), damage and appearance (1..5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Grades {
    /// `Q_B`.
    pub q_b: u8,
    /// `Q_S`.
    pub q_s: u8,
    /// `Q_DMG`.
    pub q_dmg: u8,
    /// `Q_EST`.
    pub q_est: u8,
}

impl Grades {
    /// Eq. 5: `Q_PHYS = 0.1 (Q_DMG + Q_EST)` when `Q_B = Q_S = 1`, else 0.
    pub fn q_phys(&self) -> f32 {
        if self.q_b == 1 && self.q_s == 1 {
            (self.q_dmg + self.q_est) as f32 / 10.0
        } else {
            0.0
        }
    }
}

/// The grade columns a trials CSV needs besides the pose columns.
pub const GRADE_COLUMNS: [&str; 4] = ["q_b", "q_s", "q_dmg", "q_est"];

/// Reads a trials CSV: SPEC §9's pose columns plus `q_b,q_s,q_dmg,q_est`; a grade out of
/// range is an error naming the trial's line.
pub fn read_trials(path: &Path) -> Result<(PoseSet, Vec<Grades>, Vec<String>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_trials_from(path, file)
}

/// [`read_trials`] of CSV text from `input` (`path` names it in messages).
pub fn read_trials_from(
    path: &Path,
    input: impl std::io::Read,
) -> Result<(PoseSet, Vec<Grades>, Vec<String>)> {
    let (poses, warnings) = read_poses_from(path, input)?;
    let col = |name: &str| {
        poses
            .extra_header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    "header",
                    format!("missing column {name} (needs {})", GRADE_COLUMNS.join(",")),
                )
            })
    };
    let idx = [col("q_b")?, col("q_s")?, col("q_dmg")?, col("q_est")?];
    let mut grades = Vec::with_capacity(poses.poses.len());
    for (i, row) in poses.extra.iter().enumerate() {
        let at = format!("line {}", i + 2);
        let mut g = [0u8; 4];
        for (k, &c) in idx.iter().enumerate() {
            let t = row[c].trim();
            let range = if k < 2 { 0..=1 } else { 1..=5 };
            g[k] = t
                .parse::<u8>()
                .ok()
                .filter(|v| range.contains(v))
                .ok_or_else(|| {
                    Error::parse(
                        path,
                        at.clone(),
                        format!(
                            "{} must be a whole number in {}..{}, got '{t}'",
                            GRADE_COLUMNS[k],
                            range.start(),
                            range.end()
                        ),
                    )
                })?;
        }
        grades.push(Grades {
            q_b: g[0],
            q_s: g[1],
            q_dmg: g[2],
            q_est: g[3],
        });
    }
    Ok((poses, grades, warnings))
}

/// What `validate` found.
#[derive(Clone, Debug, Serialize)]
pub struct Validation {
    /// The chosen measure.
    pub measure: String,
    /// Eq. 6's tolerance.
    pub tolerance: f32,
    /// Number of trials.
    pub trials: usize,
    /// `Correlated(%)` per measure: the chosen one, FCA, Q_FS and Q_FSP.
    pub correlated: BTreeMap<String, f64>,
}

/// Scores every trial pose and computes Eq. 6 for `measure` and, beside it, FCA, Q_FS, Q_FSP.
pub fn validate(
    prepared: &Prepared,
    poses: PoseSet,
    grades: &[Grades],
    measure: &str,
    tolerance: f32,
    trials_file: &Path,
) -> Result<(GraspMap, Validation)> {
    measure_reader(measure)?;
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(Error::invalid(
            "tolerance",
            format!("must be ≥ 0, got {tolerance}"),
        ));
    }
    let sampling = SamplingInfo {
        kind: "trials".into(),
        directions: None,
        direction_count: None,
        rolls: None,
        radii: None,
        poses_file: Some(trials_file.into()),
    };
    let map = prepared.score(poses, sampling, &|_| {})?;
    map.measure(measure)?;
    let q_phys: Vec<f32> = grades.iter().map(Grades::q_phys).collect();
    let mut correlated = BTreeMap::new();
    for name in [measure, "fca", "q_fs", "q_fsp"] {
        let get = measure_reader(name)?;
        let q: Vec<f32> = map.results.iter().map(get).collect();
        correlated.insert(name.to_string(), super::correlated(&q_phys, &q, tolerance));
    }
    let validation = Validation {
        measure: measure.into(),
        tolerance,
        trials: grades.len(),
        correlated,
    };
    Ok((map, validation))
}

/// `trials.csv`: each trial with its grades, `q_phys`, status, measures and agreement.
pub fn trials_csv(map: &GraspMap, grades: &[Grades], validation: &Validation) -> Result<String> {
    let get = measure_reader(&validation.measure)?;
    let mut out = format!(
        "trial,px,py,pz,qx,qy,qz,qw,q_b,q_s,q_dmg,q_est,q_phys,status,fca,q_fs,q_fsp,{},agree\n",
        validation.measure
    );
    for (i, ((pose, r), g)) in map
        .poses
        .poses
        .iter()
        .zip(&map.results)
        .zip(grades)
        .enumerate()
    {
        let (o, q) = (pose.origin, pose.rotation);
        let value = get(r);
        let agree = (g.q_phys() - value).abs() <= validation.tolerance + 1e-6;
        let _ = writeln!(
            out,
            "{i},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            o.x,
            o.y,
            o.z,
            q.x,
            q.y,
            q.z,
            q.w,
            g.q_b,
            g.q_s,
            g.q_dmg,
            g.q_est,
            g.q_phys(),
            r.status.name(),
            r.fca,
            r.q_fs,
            r.q_fsp,
            value,
            agree as u8
        );
    }
    Ok(out)
}
