//! Fitting a `p_hold` model (SPEC §16) from executed trials: `graspmap calibrate`. The
//! model is a logistic regression on a few transformed holding features (`score::hold`),
//! fitted by Newton's method with an L2 penalty on standardised terms (no random step: the
//! same trials give the same file), and judged by its ROC AUC on each object when fitted
//! on the others (leave one object out).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use crate::error::{Error, Result};
#[cfg(doc)]
use crate::score::hold::MODEL_FEATURES;
use crate::score::hold::{HoldModel, MODEL_VERSION};
use crate::workflows::validate::ranking;

/// How a feature enters the model: its transform, offset and clamp (the same for every fit,
/// so that models of different trials compare term by term).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TermForm {
    /// The feature (a [`MODEL_FEATURES`] name).
    pub feature: &'static str,
    /// `linear` or `log`.
    pub transform: &'static str,
    /// Added after clamping.
    pub offset: f32,
    /// Lower clamp.
    pub min: f32,
    /// Upper clamp.
    pub max: f32,
}

/// Every feature a model may take, with its form (docs/holding.md says why each).
pub const TERM_FORMS: [TermForm; 9] = [
    TermForm {
        feature: "tip_depth",
        transform: "log",
        offset: 0.002,
        min: 0.0,
        max: 0.2,
    },
    TermForm {
        feature: "opposition",
        transform: "linear",
        offset: 0.0,
        min: -1.0,
        max: 1.0,
    },
    TermForm {
        feature: "mu_min",
        transform: "log",
        offset: 0.01,
        min: 0.0,
        max: 10.0,
    },
    TermForm {
        feature: "torque_ratio",
        transform: "log",
        offset: 1.0,
        min: 0.0,
        max: 1000.0,
    },
    TermForm {
        feature: "grip_ratio",
        transform: "log",
        offset: 0.0,
        min: 0.01,
        max: 1000.0,
    },
    TermForm {
        feature: "tau_g",
        transform: "log",
        offset: 0.005,
        min: 0.0,
        max: 1.0,
    },
    TermForm {
        feature: "fca",
        transform: "linear",
        offset: 0.0,
        min: 0.0,
        max: 1.0,
    },
    TermForm {
        feature: "sd",
        transform: "log",
        offset: 0.005,
        min: 0.0,
        max: 1.0,
    },
    TermForm {
        feature: "width",
        transform: "linear",
        offset: 0.0,
        min: 0.0,
        max: 1.0,
    },
];

/// The features of the shipped model and of `calibrate` by default.
pub const DEFAULT_FEATURES: [&str; 8] = [
    "tip_depth",
    "opposition",
    "mu_min",
    "torque_ratio",
    "grip_ratio",
    "width",
    "fca",
    "sd",
];

/// How `calibrate` fits.
#[derive(Clone, Debug)]
pub struct CalibrateOptions {
    /// The model's features (names of [`TERM_FORMS`]).
    pub features: Vec<String>,
    /// The L2 penalty on the standardised weights.
    pub l2: f64,
    /// The command that asked for the fit (recorded in `trained_on`).
    pub command: String,
}

impl Default for CalibrateOptions {
    fn default() -> Self {
        CalibrateOptions {
            features: DEFAULT_FEATURES.iter().map(|s| s.to_string()).collect(),
            l2: 1.0,
            command: String::new(),
        }
    }
}

/// Executed trials: each one's features, outcome and object.
#[derive(Clone, Debug, Default)]
pub struct TrialSet {
    /// Per trial, the value of each feature (in [`CalibrateOptions::features`]' order).
    pub features: Vec<Vec<f32>>,
    /// Whether it held.
    pub held: Vec<bool>,
    /// Its object (the `object` column, else the file's name).
    pub object: Vec<String>,
    /// The grippers named by a `gripper` column.
    pub grippers: Vec<String>,
    /// The files read.
    pub files: Vec<PathBuf>,
}

/// Reads the executed trials of `paths` (`graspmap-sim`'s `trials.csv`, or `picks.csv` with
/// the plan's columns): rows with the model's feature columns and `held` (0/1) or `outcome`
/// (`held`, `dropped`); blocked trials, not-`ok` poses and picks without a grasp are left out.
/// An `object` column names each trial's object (a mesh path counts as its file stem), else
/// the file does.
pub fn read_trials(paths: &[PathBuf], features: &[String]) -> Result<TrialSet> {
    let mut set = TrialSet::default();
    for path in paths {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(file);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| Error::parse(path, "header", e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        let col = |name: &str| header.iter().position(|h| h == name);
        let feature_cols: Vec<usize> = features
            .iter()
            .map(|f| {
                col(f).ok_or_else(|| {
                    Error::parse(
                        path,
                        "header",
                        format!("no column {f} (trials carry the map's columns: map and execute them with this graspmap)"),
                    )
                })
            })
            .collect::<Result<_>>()?;
        let (held_col, outcome_col) = (col("held"), col("outcome"));
        if held_col.is_none() && outcome_col.is_none() {
            return Err(Error::parse(
                path,
                "header",
                "no column held (0/1) or outcome",
            ));
        }
        let (status_col, blocked_col) = (col("status"), col("blocked"));
        let (object_col, gripper_col) = (col("object"), col("gripper"));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let name = path
            .parent()
            .and_then(|p| p.file_name())
            .map(|p| format!("{}/{stem}", p.to_string_lossy()))
            .unwrap_or(stem);
        for (row, record) in reader.records().enumerate() {
            let record = record
                .map_err(|e| Error::parse(path, format!("line {}", row + 2), e.to_string()))?;
            let line = record.position().map_or(row as u64 + 2, |p| p.line());
            let get = |c: usize| record.get(c).unwrap_or("");
            if status_col.is_some_and(|c| get(c) != "ok")
                || blocked_col.is_some_and(|c| get(c) == "1")
            {
                continue;
            }
            let held = match (held_col, outcome_col) {
                (Some(c), _) => match get(c) {
                    "1" => true,
                    "0" => false,
                    other => {
                        return Err(Error::parse(
                            path,
                            format!("line {line}"),
                            format!("held must be 0 or 1, got '{other}'"),
                        ))
                    }
                },
                (None, Some(c)) => match get(c) {
                    "held" => true,
                    "dropped" => false,
                    _ => continue,
                },
                (None, None) => unreachable!("checked above"),
            };
            let values: Vec<f32> = feature_cols
                .iter()
                .zip(features)
                .map(|(&c, f)| {
                    get(c)
                        .parse::<f32>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| {
                            Error::parse(
                                path,
                                format!("line {line}"),
                                format!("{f}: '{}' is not a number", get(c)),
                            )
                        })
                })
                .collect::<Result<_>>()?;
            set.features.push(values);
            set.held.push(held);
            // An object named by its mesh's path (picks.csv) is the same object as its stem.
            let object = object_col.map_or(name.clone(), |c| {
                let v = get(c);
                Path::new(v)
                    .file_stem()
                    .map_or(v.to_string(), |s| s.to_string_lossy().to_string())
            });
            set.object.push(object);
            if let Some(c) = gripper_col {
                let g = get(c).to_string();
                if !set.grippers.contains(&g) {
                    set.grippers.push(g);
                }
            }
        }
        set.files.push(path.clone());
    }
    Ok(set)
}

/// The terms' transformed values of one trial.
fn transformed(forms: &[TermForm], x: &[f32]) -> Vec<f64> {
    forms
        .iter()
        .zip(x)
        .map(|(f, &v)| {
            let v = v.clamp(f.min, f.max) + f.offset;
            if f.transform == "log" {
                (v as f64).ln()
            } else {
                v as f64
            }
        })
        .collect()
}

/// A fitted logistic model: the standardisation and the weights (bias first).
#[derive(Clone, Debug)]
struct Fit {
    mean: Vec<f64>,
    scale: Vec<f64>,
    weights: Vec<f64>,
}

impl Fit {
    fn probability(&self, z: &[f64]) -> f64 {
        let s = self.weights[0]
            + z.iter()
                .enumerate()
                .map(|(k, v)| self.weights[k + 1] * (v - self.mean[k]) / self.scale[k])
                .sum::<f64>();
        1.0 / (1.0 + (-s).exp())
    }
}

/// Newton's method for the L2-penalised logistic regression of `held` on the standardised
/// columns of `x` (the bias unpenalised); 50 steps or until the step is below 1e-10.
fn fit(x: &[Vec<f64>], held: &[bool], l2: f64) -> Fit {
    let n = x.len().max(1) as f64;
    let d = x.first().map_or(0, |r| r.len());
    let mean: Vec<f64> = (0..d)
        .map(|k| x.iter().map(|r| r[k]).sum::<f64>() / n)
        .collect();
    let scale: Vec<f64> = (0..d)
        .map(|k| {
            let v = x.iter().map(|r| (r[k] - mean[k]).powi(2)).sum::<f64>() / n;
            if v > 1e-24 {
                v.sqrt()
            } else {
                1.0
            }
        })
        .collect();
    let z: Vec<Vec<f64>> = x
        .iter()
        .map(|r| {
            std::iter::once(1.0)
                .chain((0..d).map(|k| (r[k] - mean[k]) / scale[k]))
                .collect()
        })
        .collect();
    let m = d + 1;
    let mut w = vec![0.0; m];
    for _ in 0..50 {
        let mut h = vec![vec![0.0; m]; m];
        let mut g = vec![0.0; m];
        for (row, &y) in z.iter().zip(held) {
            let s: f64 = row.iter().zip(&w).map(|(a, b)| a * b).sum();
            let p = 1.0 / (1.0 + (-s).exp());
            let q = p * (1.0 - p);
            for i in 0..m {
                g[i] += (p - y as u8 as f64) * row[i];
                for j in 0..m {
                    h[i][j] += q * row[i] * row[j];
                }
            }
        }
        for i in 1..m {
            g[i] += l2 * w[i];
            h[i][i] += l2;
        }
        let step = solve(h, g);
        let size = step.iter().map(|s| s.abs()).fold(0.0, f64::max);
        for i in 0..m {
            w[i] -= step[i];
        }
        if size < 1e-10 {
            break;
        }
    }
    Fit {
        mean,
        scale,
        weights: w,
    }
}

/// `a⁻¹ b` by Gaussian elimination with partial pivoting (a is positive definite here).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .expect("a row");
        a.swap(c, p);
        b.swap(c, p);
        let pivot = a[c][c];
        if pivot.abs() < 1e-300 {
            continue;
        }
        let row = a[c].clone();
        for r in c + 1..n {
            let f = a[r][c] / pivot;
            for (x, y) in a[r].iter_mut().zip(&row).skip(c) {
                *x -= f * y;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| a[c][k] * x[k]).sum();
        x[c] = if a[c][c].abs() < 1e-300 {
            0.0
        } else {
            (b[c] - s) / a[c][c]
        };
    }
    x
}

/// Fits a model to `trials` and returns its file's JSON (SPEC §16's keys), leave-one-object
/// -out ROC AUC in `validation`.
pub fn calibrate(trials: &TrialSet, options: &CalibrateOptions) -> Result<Value> {
    let forms: Vec<TermForm> = options
        .features
        .iter()
        .map(|f| {
            TERM_FORMS
                .iter()
                .find(|t| t.feature == f)
                .copied()
                .ok_or_else(|| {
                    Error::invalid(
                        "features",
                        format!(
                            "unknown feature '{f}' (one of {})",
                            TERM_FORMS.map(|t| t.feature).join(", ")
                        ),
                    )
                })
        })
        .collect::<Result<_>>()?;
    if forms.is_empty() {
        return Err(Error::invalid("features", "name at least one feature"));
    }
    if !(options.l2.is_finite() && options.l2 >= 0.0) {
        return Err(Error::invalid(
            "l2",
            format!("must be a number ≥ 0, got {}", options.l2),
        ));
    }
    let held = trials.held.iter().filter(|&&h| h).count();
    if held == 0 || held == trials.held.len() {
        return Err(Error::invalid(
            "trials",
            format!(
                "{} executed trials, {held} held: a model needs trials that held and trials that dropped",
                trials.held.len()
            ),
        ));
    }
    let x: Vec<Vec<f64>> = trials
        .features
        .iter()
        .map(|r| transformed(&forms, r))
        .collect();
    let model = fit(&x, &trials.held, options.l2);
    // Leave one object out.
    let mut objects: Vec<&String> = trials.object.iter().collect();
    objects.sort();
    objects.dedup();
    let mut per_object = BTreeMap::new();
    for o in &objects {
        let (train, test): (Vec<usize>, Vec<usize>) =
            (0..x.len()).partition(|&i| &trials.object[i] != *o);
        let train_held: Vec<bool> = train.iter().map(|&i| trials.held[i]).collect();
        if train_held.iter().all(|&h| h) || !train_held.iter().any(|&h| h) {
            continue;
        }
        let f = fit(
            &train.iter().map(|&i| x[i].clone()).collect::<Vec<_>>(),
            &train_held,
            options.l2,
        );
        let p: Vec<f32> = test.iter().map(|&i| f.probability(&x[i]) as f32).collect();
        let outcome: Vec<bool> = test.iter().map(|&i| trials.held[i]).collect();
        let r = ranking(&p, &outcome);
        per_object.insert(
            o.to_string(),
            json!({"trials": test.len(), "held": outcome.iter().filter(|&&h| h).count(), "auc": r.auc, "top10_held": r.top.get(&10).or(r.top.values().last()).copied()}),
        );
    }
    let mut aucs: Vec<f64> = per_object
        .values()
        .filter_map(|v| v["auc"].as_f64())
        .collect();
    aucs.sort_by(f64::total_cmp);
    let median = (!aucs.is_empty()).then(|| {
        let n = aucs.len();
        if n % 2 == 1 {
            aucs[n / 2]
        } else {
            0.5 * (aucs[n / 2 - 1] + aucs[n / 2])
        }
    });
    let all: Vec<f32> = x.iter().map(|z| model.probability(z) as f32).collect();
    let terms: Vec<Value> = forms
        .iter()
        .enumerate()
        .map(|(k, f)| {
            json!({
                "feature": f.feature, "transform": f.transform, "offset": short(f.offset),
                "min": short(f.min), "max": short(f.max), "mean": short(model.mean[k] as f32),
                "scale": short(model.scale[k] as f32), "weight": short(model.weights[k + 1] as f32),
            })
        })
        .collect();
    let doc = json!({
        "version": MODEL_VERSION,
        "kind": "logistic",
        "features": forms.iter().map(|f| f.feature).collect::<Vec<_>>(),
        "parameters": {"bias": short(model.weights[0] as f32), "terms": terms},
        "trained_on": {
            "objects": objects,
            "grippers": trials.grippers,
            "trials": trials.held.len(),
            "held": held,
            "files": trials.files.len(),
            "seed": Value::Null,
            "fit": format!("logistic regression, L2 {} on standardised terms, Newton's method (no random step)", options.l2),
            "command": options.command,
        },
        "validation": {
            "leave_one_object_out": {"median_auc": median, "objects": per_object},
            "in_sample_auc": ranking(&all, &trials.held).auc,
        },
    });
    let text = serde_json::to_string(&doc).expect("json");
    HoldModel::parse(&text, "(the fitted model)")?;
    Ok(doc)
}

/// An f32 as JSON by its shortest decimal (0.2, not 0.20000000298023224): what both
/// scorers read back is the same f32.
fn short(x: f32) -> Value {
    json!(x
        .to_string()
        .parse::<f64>()
        .expect("an f32's text is a number"))
}

/// Reads the trials of `paths`, fits a model and writes it to `out` (whole or not at all).
pub fn calibrate_files(paths: &[PathBuf], out: &Path, options: &CalibrateOptions) -> Result<Value> {
    if paths.is_empty() {
        return Err(Error::invalid("trials", "give at least one trials file"));
    }
    let trials = read_trials(paths, &options.features)?;
    let doc = calibrate(&trials, options)?;
    let text = serde_json::to_string_pretty(&doc).expect("json") + "\n";
    crate::base::files::write_atomic(out, text.as_bytes())?;
    Ok(doc)
}
