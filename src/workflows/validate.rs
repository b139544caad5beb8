//! Validation against physical trials (SPEC §7, the paper's Eq. 5 and 6).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::map::pipeline::Prepared;
use crate::map::poses_csv::read_poses_from;
use crate::map::{GraspMap, SamplingInfo};
use crate::poses::PoseSet;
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

/// The grade columns of graded trials besides the pose columns.
pub const GRADE_COLUMNS: [&str; 4] = ["q_b", "q_s", "q_dmg", "q_est"];

/// The ranks whose success `validate` and the physics trials report (SPEC §13).
pub const TOP_K: [usize; 4] = [1, 5, 10, 20];

/// Trials read from a CSV: graded by hand (SPEC §7), executed in a simulator (SPEC §13,
/// `held`/`stable`/`blocked`), or both.
#[derive(Clone, Debug)]
pub struct Trials {
    /// The trial poses (and the columns carried through).
    pub poses: PoseSet,
    /// The grades, when the file has all of `q_b,q_s,q_dmg,q_est`.
    pub grades: Option<Vec<Grades>>,
    /// Whether each trial held the object: `held`, else `q_b` (the paper's task grade).
    pub held: Vec<bool>,
    /// Whether each trial was stable: `stable`, else `q_s`, when the file has either.
    pub stable: Option<Vec<bool>>,
    /// Whether each pose could not be executed as mapped (`blocked`; all false without it).
    pub blocked: Vec<bool>,
}

/// Reads a trials CSV: SPEC §9's pose columns plus `held` (and optional `stable`, `blocked`)
/// as `graspmap-sim` writes them, or the grades `q_b,q_s,q_dmg,q_est`; a value out of
/// range is an error naming the trial's line.
pub fn read_trials(path: &Path) -> Result<(Trials, Vec<String>)> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_trials_from(path, file)
}

/// [`read_trials`] of CSV text from `input` (`path` names it in messages).
pub fn read_trials_from(path: &Path, input: impl std::io::Read) -> Result<(Trials, Vec<String>)> {
    let (poses, warnings) = read_poses_from(path, input)?;
    let position = |name: &str| poses.extra_header.iter().position(|h| h == name);
    let values = |name: &str, range: std::ops::RangeInclusive<u8>| -> Result<Option<Vec<u8>>> {
        let Some(c) = position(name) else {
            return Ok(None);
        };
        let mut out = Vec::with_capacity(poses.extra.len());
        for (i, row) in poses.extra.iter().enumerate() {
            let t = row[c].trim();
            let v = t
                .parse::<u8>()
                .ok()
                .filter(|v| range.contains(v))
                .ok_or_else(|| {
                    Error::parse(
                        path,
                        format!("line {}", i + 2),
                        format!(
                            "{name} must be a whole number in {}..{}, got '{t}'",
                            range.start(),
                            range.end()
                        ),
                    )
                })?;
            out.push(v);
        }
        Ok(Some(out))
    };
    let bools = |v: Vec<u8>| v.into_iter().map(|x| x == 1).collect::<Vec<bool>>();
    let [q_b, q_s] = [values("q_b", 0..=1)?, values("q_s", 0..=1)?];
    let [q_dmg, q_est] = [values("q_dmg", 1..=5)?, values("q_est", 1..=5)?];
    let held = values("held", 0..=1)?;
    let grades = match (&q_b, &q_s, &q_dmg, &q_est) {
        (Some(b), Some(s), Some(d), Some(e)) => Some(
            (0..b.len())
                .map(|i| Grades {
                    q_b: b[i],
                    q_s: s[i],
                    q_dmg: d[i],
                    q_est: e[i],
                })
                .collect(),
        ),
        (None, None, None, None) => None,
        _ => {
            let missing: Vec<&str> = GRADE_COLUMNS
                .iter()
                .filter(|c| position(c).is_none())
                .copied()
                .collect();
            if held.is_none() || q_dmg.is_some() || q_est.is_some() {
                return Err(Error::parse(
                    path,
                    "header",
                    format!(
                        "missing column {} (graded trials need {})",
                        missing.join(","),
                        GRADE_COLUMNS.join(",")
                    ),
                ));
            }
            None
        }
    };
    let held = match held.or(q_b) {
        Some(h) => bools(h),
        None => {
            return Err(Error::parse(
                path,
                "header",
                format!(
                    "missing column held (executed trials, as graspmap-sim writes them) or {} \
                     (graded trials)",
                    GRADE_COLUMNS.join(",")
                ),
            ))
        }
    };
    let stable = values("stable", 0..=1)?.or(q_s).map(bools);
    let blocked = values("blocked", 0..=1)?
        .map(bools)
        .unwrap_or_else(|| vec![false; held.len()]);
    let trials = Trials {
        poses,
        grades,
        held,
        stable,
        blocked,
    };
    Ok((trials, warnings))
}

/// How well one measure ranks the trials by outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ranking {
    /// Success rate of the measure's best k trials, for each k of [`TOP_K`] (fewer when
    /// there are fewer trials), keyed by k.
    pub top: BTreeMap<usize, f64>,
    /// ROC AUC of the measure for the outcome (ties count half); `None` when every trial
    /// has the same outcome.
    pub auc: Option<f64>,
}

/// Ranks `values` (higher is better; ties by position) against `outcome`: the success of
/// the top k and the ROC AUC (the Mann–Whitney statistic with mid-ranks for ties).
pub fn ranking(values: &[f32], outcome: &[bool]) -> Ranking {
    let n = values.len().min(outcome.len());
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
    let mut top = BTreeMap::new();
    for k in TOP_K {
        let k = k.min(n);
        if k > 0 {
            let held = order[..k].iter().filter(|&&i| outcome[i]).count();
            top.insert(k, held as f64 / k as f64);
        }
    }
    let positives = outcome[..n].iter().filter(|&&o| o).count();
    let negatives = n - positives;
    let auc = (positives > 0 && negatives > 0).then(|| {
        // Ascending ranks, 1-based, ties sharing their mid-rank.
        let mut ascending: Vec<usize> = (0..n).collect();
        ascending.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut rank_sum = 0.0;
        let mut i = 0;
        while i < n {
            let mut j = i;
            while j + 1 < n && values[ascending[j + 1]] == values[ascending[i]] {
                j += 1;
            }
            let mid = (i + j) as f64 / 2.0 + 1.0;
            rank_sum += mid * ascending[i..=j].iter().filter(|&&t| outcome[t]).count() as f64;
            i = j + 1;
        }
        let p = positives as f64;
        (rank_sum - p * (p + 1.0) / 2.0) / (p * negatives as f64)
    });
    Ranking { top, auc }
}

/// The measures ranked against the trials' outcomes over the executed `ok` poses.
#[derive(Clone, Debug, Serialize)]
pub struct Outcomes {
    /// Trials whose open gripper already touched the object (not executed as mapped).
    pub blocked: usize,
    /// Executed trials (not blocked) whose pose is `ok` in the map: those ranked below.
    pub executed_ok: usize,
    /// Success rate of those: what a random `ok` pose achieves.
    pub random_ok: Option<f64>,
    /// Success rate of the stable outcome over the same trials, when the file has one.
    pub random_ok_stable: Option<f64>,
    /// Each measure's ranking for `held`.
    pub held: BTreeMap<String, Ranking>,
}

/// The measures whose ranking [`Outcomes`] reports (with the robust columns of a map made
/// with `pose_noise`).
pub const RANKED_MEASURES: [&str; 15] = [
    "fca",
    "sdw",
    "sdl",
    "pao",
    "q_fs",
    "q_fsp",
    "q_fw",
    "fc",
    "mu_min",
    "width",
    "tau_g",
    "tip_depth",
    "opposition",
    "torque_ratio",
    "p_hold",
];

/// The measures for which a lower value is the better grasp: ranked by their negative.
pub const LOWER_IS_BETTER: [&str; 3] = ["mu_min", "tau_g", "torque_ratio"];

/// What `validate` found.
#[derive(Clone, Debug, Serialize)]
pub struct Validation {
    /// The chosen measure.
    pub measure: String,
    /// Eq. 6's tolerance.
    pub tolerance: f32,
    /// Number of trials.
    pub trials: usize,
    /// `Correlated(%)` per measure (the chosen one, FCA, Q_FS and Q_FSP) for graded trials.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub correlated: BTreeMap<String, f64>,
    /// The measures against `held` (SPEC §13).
    pub outcomes: Outcomes,
}

/// Scores every trial pose; computes Eq. 6 for `measure` and, beside it, FCA, Q_FS, Q_FSP
/// when the trials are graded, and every measure's ranking against `held`.
pub fn validate(
    prepared: &Prepared,
    trials: &Trials,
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
    let map = prepared.score(trials.poses.clone(), sampling, &|_| {})?;
    map.measure(measure)?;
    let mut correlated = BTreeMap::new();
    if let Some(grades) = &trials.grades {
        let q_phys: Vec<f32> = grades.iter().map(Grades::q_phys).collect();
        for name in [measure, "fca", "q_fs", "q_fsp"] {
            let get = measure_reader(name)?;
            let q: Vec<f32> = map.results.iter().map(get).collect();
            correlated.insert(name.to_string(), super::correlated(&q_phys, &q, tolerance));
        }
    }
    let outcomes = outcomes(&map, trials)?;
    let validation = Validation {
        measure: measure.into(),
        tolerance,
        trials: trials.held.len(),
        correlated,
        outcomes,
    };
    Ok((map, validation))
}

/// Every measure of `map` (the trials' poses scored) ranked against the trials' outcomes,
/// over the executed trials whose pose is `ok`.
pub fn outcomes(map: &GraspMap, trials: &Trials) -> Result<Outcomes> {
    let mut names: Vec<&str> = RANKED_MEASURES.to_vec();
    if map.info.noise.is_some() {
        names.extend(crate::map::ROBUST_COLUMNS);
    }
    let mut columns = Vec::with_capacity(names.len());
    for name in names {
        let get = measure_reader(name)?;
        columns.push((name, map.results.iter().map(get).collect::<Vec<f32>>()));
    }
    let ok: Vec<bool> = map
        .results
        .iter()
        .map(|r| r.status == crate::score::Status::Ok)
        .collect();
    Ok(rank_outcomes(
        &ok,
        &trials.blocked,
        &trials.held,
        trials.stable.as_deref(),
        &columns,
    ))
}

/// The measure `columns` (one value per trial) ranked against `held` over the trials that
/// count — executed (not `blocked`) and `ok` — with the held (and stable) rate of those: what
/// `validate` and `graspmap.sim` report. A measure of [`LOWER_IS_BETTER`] ranks lowest first.
pub fn rank_outcomes(
    ok: &[bool],
    blocked: &[bool],
    held: &[bool],
    stable: Option<&[bool]>,
    columns: &[(impl AsRef<str>, Vec<f32>)],
) -> Outcomes {
    let rows: Vec<usize> = (0..held.len()).filter(|&i| ok[i] && !blocked[i]).collect();
    let pick = |v: &[bool]| rows.iter().map(|&i| v[i]).collect::<Vec<bool>>();
    let rate = |v: &[bool]| {
        (!v.is_empty()).then(|| v.iter().filter(|&&h| h).count() as f64 / v.len() as f64)
    };
    let counted = pick(held);
    let mut ranked = BTreeMap::new();
    for (name, column) in columns {
        let name = name.as_ref();
        let sign = if LOWER_IS_BETTER.contains(&name) {
            -1.0
        } else {
            1.0
        };
        let values: Vec<f32> = rows.iter().map(|&i| sign * column[i]).collect();
        ranked.insert(name.to_string(), ranking(&values, &counted));
    }
    Outcomes {
        blocked: blocked.iter().filter(|&&b| b).count(),
        executed_ok: rows.len(),
        random_ok: rate(&counted),
        random_ok_stable: stable.and_then(|s| rate(&pick(s))),
        held: ranked,
    }
}

/// `trials.csv`: each trial with its outcome (`held`, `stable` when known, `blocked`), its
/// grades and `q_phys` when graded, status, measures and, when graded, agreement.
pub fn trials_csv(map: &GraspMap, trials: &Trials, validation: &Validation) -> Result<String> {
    let get = measure_reader(&validation.measure)?;
    let graded = trials.grades.as_deref();
    let mut out = String::from("trial,px,py,pz,qx,qy,qz,qw,held,stable,blocked,");
    if graded.is_some() {
        out += "q_b,q_s,q_dmg,q_est,q_phys,";
    }
    let _ = write!(out, "status,fca,q_fs,q_fsp,{}", validation.measure);
    out += if graded.is_some() { ",agree\n" } else { "\n" };
    for (i, (pose, r)) in map.poses.poses.iter().zip(&map.results).enumerate() {
        let (o, q) = (pose.origin, pose.rotation);
        let stable = trials
            .stable
            .as_ref()
            .map_or(String::new(), |s| (s[i] as u8).to_string());
        let _ = write!(
            out,
            "{i},{},{},{},{},{},{},{},{},{stable},{},",
            o.x, o.y, o.z, q.x, q.y, q.z, q.w, trials.held[i] as u8, trials.blocked[i] as u8
        );
        if let Some(grades) = graded {
            let g = grades[i];
            let _ = write!(
                out,
                "{},{},{},{},{},",
                g.q_b,
                g.q_s,
                g.q_dmg,
                g.q_est,
                g.q_phys()
            );
        }
        let value = get(r);
        let _ = write!(
            out,
            "{},{},{},{},{value}",
            r.status.name(),
            r.fca,
            r.q_fs,
            r.q_fsp
        );
        if let Some(grades) = graded {
            let agree = (grades[i].q_phys() - value).abs() <= validation.tolerance + 1e-6;
            let _ = write!(out, ",{}", agree as u8);
        }
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranking_matches_a_pairwise_count() {
        // AUC by brute force over every (held, dropped) pair, ties counting half.
        let values = [0.9, 0.1, 0.5, 0.5, 0.7, 0.0, 0.5, 0.3];
        let held = [true, false, true, false, false, false, true, true];
        let mut wins = 0.0;
        let mut pairs = 0.0;
        for i in 0..8 {
            for j in 0..8 {
                if held[i] && !held[j] {
                    pairs += 1.0;
                    wins += match values[i].partial_cmp(&values[j]).unwrap() {
                        std::cmp::Ordering::Greater => 1.0,
                        std::cmp::Ordering::Equal => 0.5,
                        std::cmp::Ordering::Less => 0.0,
                    };
                }
            }
        }
        let r = ranking(&values, &held);
        assert!((r.auc.unwrap() - wins / pairs).abs() < 1e-12, "{r:?}");
        // Top 5 by value, ties by position: 0.9 (held), 0.7, 0.5 (held), 0.5, 0.5 (held).
        assert_eq!(r.top[&1], 1.0);
        assert_eq!(r.top[&5], 3.0 / 5.0);
        assert_eq!(r.top[&8], 0.5);
        assert!(!r.top.contains_key(&10));
        assert_eq!(ranking(&values, &[true; 8]).auc, None);
    }
}
