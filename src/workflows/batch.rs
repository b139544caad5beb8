//! Many objects, one map each (SPEC §12): inputs gathered from files, folders and
//! manifests, sharded for Slurm job arrays and Kubernetes Indexed Jobs, finished objects
//! skipped on a rerun, one engine for all, a failure reported without stopping the rest.

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::map::pipeline::{Inputs, RadiusSpec};
use crate::poses::Directions;
use crate::score::Scorer;

/// One object of a batch: its cloud and what its manifest row overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The cloud file.
    pub path: PathBuf,
    /// Centre of mass, from a manifest's `com` column.
    pub com: Option<Vec3>,
    /// Peduncle axis, from a manifest's `peduncle` column.
    pub peduncle: Option<Vec3>,
    /// Surface points to sample from a mesh, from a manifest's `sample` column.
    pub sample: Option<usize>,
}

impl Object {
    fn file(path: PathBuf) -> Self {
        Object {
            path,
            com: None,
            peduncle: None,
            sample: None,
        }
    }

    /// The output folder's name: the file name without its extension.
    pub fn stem(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// Whether `path` is a manifest: a CSV file whose header has a `path` column.
fn is_manifest(path: &Path) -> bool {
    if !path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
    {
        return false;
    }
    let Ok(mut reader) = csv::Reader::from_path(path) else {
        return false;
    };
    reader
        .headers()
        .is_ok_and(|h| h.iter().any(|c| c.trim() == "path"))
}

fn parse_vec3(path: &Path, line: usize, column: &str, text: &str) -> Result<Vec3> {
    let v: Vec<f32> = text
        .split([',', ' '])
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            Error::parse(
                path,
                format!("line {line}"),
                format!("{column} '{text}' is not X,Y,Z"),
            )
        })?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(Error::parse(
            path,
            format!("line {line}"),
            format!("{column} '{text}' is not three finite numbers X,Y,Z"),
        )),
    }
}

/// Reads a manifest: a `path` column (relative paths are relative to the manifest's
/// folder) and optional `com`, `peduncle` (`X,Y,Z`, quoted, or `X Y Z`) and `sample`
/// columns; an empty cell keeps the batch's setting.
pub fn read_manifest(path: &Path) -> Result<Vec<Object>> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| Error::parse(path, "file", e.to_string()))?;
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| Error::parse(path, "header", e.to_string()))?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let path_col = col("path")
        .ok_or_else(|| Error::parse(path, "header", "a manifest needs a path column"))?;
    let base = path.parent().unwrap_or(Path::new(""));
    let mut objects = Vec::new();
    for (row, record) in reader.records().enumerate() {
        let line = row + 2;
        let record =
            record.map_err(|e| Error::parse(path, format!("line {line}"), e.to_string()))?;
        let cell = |c: Option<usize>| {
            c.and_then(|i| record.get(i))
                .map(str::trim)
                .filter(|t| !t.is_empty())
        };
        let file = cell(Some(path_col)).ok_or_else(|| {
            Error::parse(
                path,
                format!("line {line}"),
                "the path is empty".to_string(),
            )
        })?;
        let mut object = Object::file(base.join(file));
        if let Some(t) = cell(col("com")) {
            object.com = Some(parse_vec3(path, line, "com", t)?);
        }
        if let Some(t) = cell(col("peduncle")) {
            object.peduncle = Some(parse_vec3(path, line, "peduncle", t)?);
        }
        if let Some(t) = cell(col("sample")) {
            object.sample = Some(t.parse::<usize>().map_err(|_| {
                Error::parse(
                    path,
                    format!("line {line}"),
                    format!("sample '{t}' is not a whole number"),
                )
            })?);
        }
        objects.push(object);
    }
    Ok(objects)
}

/// Every object the inputs name: a cloud file, each cloud file of a folder (not its
/// subfolders), or each row of a manifest; sorted by path, each once.
pub fn gather(inputs: &[PathBuf]) -> Result<Vec<Object>> {
    gather_where(inputs, crate::cloud::is_readable)
}

/// As [`gather`], with `keep` choosing which files of a folder are objects (named files
/// and manifest rows are always taken: a file that is not what the caller needs gets its
/// reader's error, by name).
pub fn gather_where(inputs: &[PathBuf], keep: impl Fn(&Path) -> bool) -> Result<Vec<Object>> {
    let mut objects = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let entries = std::fs::read_dir(input).map_err(|e| Error::io(input, e))?;
            for entry in entries {
                let path = entry.map_err(|e| Error::io(input, e))?.path();
                if path.is_file() && !is_manifest(&path) && keep(&path) {
                    objects.push(Object::file(path));
                }
            }
        } else if is_manifest(input) {
            objects.extend(read_manifest(input)?);
        } else if input.exists() {
            objects.push(Object::file(input.clone()));
        } else {
            return Err(Error::io(
                input,
                std::io::Error::new(std::io::ErrorKind::NotFound, "no such file or folder"),
            ));
        }
    }
    objects.sort_by(|a, b| a.path.cmp(&b.path));
    objects.dedup_by(|a, b| a.path == b.path);
    let mut stems = std::collections::HashMap::new();
    for o in &objects {
        if let Some(other) = stems.insert(o.stem(), &o.path) {
            return Err(Error::invalid(
                "INPUT",
                format!(
                    "{} and {} have the same name {} (one output each): rename one",
                    other.display(),
                    o.path.display(),
                    o.stem()
                ),
            ));
        }
    }
    Ok(objects)
}

/// Which share of the objects one job takes: object `i` (0-based, in sorted order) when
/// `i mod count == index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Every object.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `K/N` (1-based `K`).
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("'{s}' is not K/N"))?;
        let (k, n) = (
            k.trim()
                .parse::<usize>()
                .map_err(|_| format!("'{s}' is not K/N"))?,
            n.trim()
                .parse::<usize>()
                .map_err(|_| format!("'{s}' is not K/N"))?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(format!("'{s}' needs 1 ≤ K ≤ N"));
        }
        Ok(Shard {
            index: k - 1,
            count: n,
        })
    }

    /// The shard of a Slurm job array task (`SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN` of
    /// `SLURM_ARRAY_TASK_COUNT`) or of a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX` of
    /// `shards`), read through `var`.
    pub fn from_env(
        var: impl Fn(&str) -> Option<String>,
        shards: Option<usize>,
    ) -> std::result::Result<Self, String> {
        let number = |name: &str| -> std::result::Result<Option<usize>, String> {
            var(name)
                .map(|v| {
                    v.trim()
                        .parse::<usize>()
                        .map_err(|_| format!("{name}='{v}' is not a whole number"))
                })
                .transpose()
        };
        let shard = if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let count = number("SLURM_ARRAY_TASK_COUNT")?
                .ok_or("SLURM_ARRAY_TASK_ID is set but SLURM_ARRAY_TASK_COUNT is not")?;
            Shard {
                index: id
                    .checked_sub(min)
                    .ok_or("SLURM_ARRAY_TASK_ID is below SLURM_ARRAY_TASK_MIN")?,
                count,
            }
        } else if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            Shard {
                index,
                count: shards.ok_or(
                    "JOB_COMPLETION_INDEX is set: give the Indexed Job's completions as `shards` N",
                )?,
            }
        } else {
            return Err(
                "`shard` auto needs a Slurm job array (SLURM_ARRAY_TASK_ID) or a Kubernetes Indexed Job (JOB_COMPLETION_INDEX)"
                    .into(),
            );
        };
        if shard.count == 0 || shard.index >= shard.count {
            return Err(format!(
                "shard {} of {} is out of range",
                shard.index + 1,
                shard.count
            ));
        }
        Ok(shard)
    }

    /// Whether the `i`-th object (0-based) is this shard's.
    pub fn takes(&self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// `batch.json`, or `batch.K-of-N.json` for one shard of several.
    pub fn report_name(&self) -> String {
        if self.count == 1 {
            "batch.json".into()
        } else {
            format!("batch.{}-of-{}.json", self.index + 1, self.count)
        }
    }
}

/// What every object of a batch is mapped with.
#[derive(Clone, Debug)]
pub struct BatchOptions {
    /// The inputs of every object (`cloud` is replaced by each object's path, and the
    /// manifest's `com`, `peduncle` and `sample` override their fields).
    pub inputs: Inputs,
    /// Directions per shell.
    pub directions: Directions,
    /// Rolls per direction.
    pub rolls: usize,
    /// The shells.
    pub radius: RadiusSpec,
    /// Also write `map.parquet`.
    pub parquet: bool,
    /// Redo finished objects.
    pub force: bool,
    /// This job's share.
    pub shard: Shard,
}

/// One object's outcome in `batch.json`.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectReport {
    /// The cloud file.
    pub path: PathBuf,
    /// Its map folder.
    pub out: PathBuf,
    /// `done`, `skipped` (finished before with the same settings) or `failed`.
    pub status: String,
    /// The error, for a failed object.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Poses in its map (0 when failed).
    pub poses: usize,
    /// Seconds spent on it in this run.
    pub seconds: f64,
}

/// `batch.json`.
#[derive(Clone, Debug, Serialize)]
pub struct BatchReport {
    /// 1-based shard, of `shards`.
    pub shard: usize,
    /// Number of shards.
    pub shards: usize,
    /// What scored the maps.
    pub backend: String,
    /// The adapter, or the CPU threads.
    pub adapter: String,
    /// Objects done, skipped and failed.
    pub counts: std::collections::BTreeMap<String, usize>,
    /// Seconds for the whole run.
    pub seconds: f64,
    /// Every object of this shard, in order.
    pub objects: Vec<ObjectReport>,
}

impl BatchReport {
    /// Objects that failed.
    pub fn failed(&self) -> usize {
        self.counts.get("failed").copied().unwrap_or(0)
    }
}

/// The settings an object's map was made with, as `map.json` records them under
/// `batch_settings`: a rerun skips an object whose map holds the same text.
pub fn settings(inputs: &Inputs, options: &BatchOptions) -> String {
    let mut inputs = inputs.clone();
    // The engine changes how fast, not what.
    inputs.backend = crate::Backend::Auto;
    inputs.adapter = None;
    format!(
        "{inputs:?} directions={:?} rolls={} radius={:?} parquet={}",
        options.directions, options.rolls, options.radius, options.parquet
    )
}

fn finished(dir: &Path, settings: &str, parquet: bool) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join("map.json")) else {
        return false;
    };
    let Ok(json) = serde_json::from_str::<serde_json::Value>(&text) else {
        return false;
    };
    json["batch_settings"].as_str() == Some(settings)
        && dir.join("map.csv").is_file()
        && (!parquet || dir.join("map.parquet").is_file())
}

/// Maps one object into `dir`; returns its pose count.
fn map_object(
    scorer: &mut Scorer,
    inputs: &Inputs,
    options: &BatchOptions,
    settings: String,
    dir: &Path,
) -> Result<usize> {
    let prepared = crate::map::pipeline::prepare(inputs)?;
    let mut map = prepared.map_grid_with(
        scorer,
        options.directions,
        options.rolls,
        &options.radius,
        &|_| {},
    )?;
    map.info.batch_settings = Some(settings);
    if options.parquet {
        map.write_parquet(dir)?;
    }
    // map.json goes last: its settings mark the object finished.
    map.write(dir)?;
    Ok(map.results.len())
}

/// Maps this shard's `objects` into `out/<stem>/` with one engine, skipping objects whose
/// map holds the same settings (unless `force`), and writes `out/batch.json` (or
/// `batch.K-of-N.json`). `progress` is called after each object with its report.
pub fn run(
    objects: &[Object],
    options: &BatchOptions,
    out: &Path,
    progress: &dyn Fn(&ObjectReport),
) -> Result<BatchReport> {
    let start = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut scorer = Scorer::new(options.inputs.backend, options.inputs.adapter.as_deref())?;
    let mut reports = Vec::new();
    for (_, object) in objects
        .iter()
        .enumerate()
        .filter(|(i, _)| options.shard.takes(*i))
    {
        let t = Instant::now();
        let dir = out.join(object.stem());
        let mut inputs = options.inputs.clone();
        inputs.cloud = object.path.clone();
        if let Some(c) = object.com {
            inputs.load.com = Some(c);
        }
        if let Some(p) = object.peduncle {
            inputs.peduncle = p;
        }
        if let Some(n) = object.sample {
            inputs.load.sample = Some(n);
        }
        let settings = settings(&inputs, options);
        let (status, error, poses) = if !options.force && finished(&dir, &settings, options.parquet)
        {
            ("skipped", None, map_poses(&dir))
        } else {
            match map_object(&mut scorer, &inputs, options, settings, &dir) {
                Ok(n) => ("done", None, n),
                Err(e) => ("failed", Some(e.to_string()), 0),
            }
        };
        let report = ObjectReport {
            path: object.path.clone(),
            out: dir,
            status: status.into(),
            error,
            poses,
            seconds: t.elapsed().as_secs_f64(),
        };
        progress(&report);
        reports.push(report);
    }
    let mut counts = std::collections::BTreeMap::new();
    for s in ["done", "skipped", "failed"] {
        counts.insert(
            s.to_string(),
            reports.iter().filter(|r| r.status == s).count(),
        );
    }
    let engine = scorer.engine();
    let report = BatchReport {
        shard: options.shard.index + 1,
        shards: options.shard.count,
        backend: engine.backend.into(),
        adapter: engine.adapter.clone(),
        counts,
        seconds: start.elapsed().as_secs_f64(),
        objects: reports,
    };
    let json = serde_json::to_string_pretty(&report).expect("the report serialises");
    crate::base::files::write_atomic(&out.join(options.shard.report_name()), json.as_bytes())?;
    Ok(report)
}

fn map_poses(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("map.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|j| j["poses"].as_u64())
        .unwrap_or(0) as usize
}
