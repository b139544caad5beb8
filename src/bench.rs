//! `graspmap bench`: the same poses scored on every available engine, timed alike.

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::gpu::{list_adapters, AdapterFilter};
use crate::poses::Pose;
use crate::score::gpu::GpuScorer;
use crate::score::{score_cpu, Noise, PoseResult, Scene, ScoreParams};

/// One engine's timing.
#[derive(Clone, Debug, Serialize)]
pub struct BenchRow {
    /// `"cpu"` or `"gpu"`.
    pub backend: String,
    /// Adapter name, or the CPU thread count.
    pub adapter: String,
    /// Poses scored per run.
    pub poses: usize,
    /// Noise samples per pose (0 without pose noise); each is scored like a pose.
    pub noise_samples: usize,
    /// Object and obstacle points.
    pub points: usize,
    /// Median seconds of the timed runs (a GPU run includes uploading the cloud).
    pub seconds: f64,
    /// Poses per second at the median.
    pub poses_per_s: f64,
    /// Noise samples scored per second at the median (0 without pose noise).
    pub pose_samples_per_s: f64,
    /// Pose-point pairs per second at the median.
    pub pairs_per_s: f64,
    /// This engine's median time over the CPU's.
    pub time_vs_cpu: f64,
    /// Poses whose status differs from the CPU's (boundary cases; should be rare).
    pub status_mismatches: usize,
    /// Poses whose `p_ok` differs from the CPU's (samples on a boundary; should be rare).
    pub p_ok_mismatches: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time_runs(
    runs: usize,
    mut f: impl FnMut() -> Result<Vec<PoseResult>>,
) -> Result<(f64, Vec<PoseResult>)> {
    let mut last = f()?;
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs.max(1) {
        let start = Instant::now();
        last = f()?;
        times.push(start.elapsed().as_secs_f64());
    }
    Ok((median(times), last))
}

/// Times the CPU scorer and every wgpu adapter on the same poses (and, with `noise`, their
/// samples): one warm-up, then the median of `runs` runs each. Adapters that fail to open
/// are reported in the second list.
pub fn bench(
    scene: &Scene,
    params: &ScoreParams,
    poses: &[Pose],
    noise: Option<&Noise>,
    runs: usize,
) -> Result<(Vec<BenchRow>, Vec<String>)> {
    params.validate()?;
    let points = scene.total_points();
    let samples = noise.map_or(0, Noise::samples);
    let evaluated = (poses.len() * (samples + 1)) as f64;
    let row =
        |backend: &str, adapter: String, seconds: f64, cpu: f64, mismatches: (usize, usize)| {
            BenchRow {
                backend: backend.into(),
                adapter,
                poses: poses.len(),
                noise_samples: samples,
                points,
                seconds,
                poses_per_s: poses.len() as f64 / seconds,
                pose_samples_per_s: (poses.len() * samples) as f64 / seconds,
                pairs_per_s: evaluated * points as f64 / seconds,
                time_vs_cpu: seconds / cpu,
                status_mismatches: mismatches.0,
                p_ok_mismatches: mismatches.1,
            }
        };
    let (cpu_s, reference) =
        time_runs(runs, || Ok(score_cpu(scene, params, poses, noise, &|_| {})))?;
    let mut rows = vec![row(
        "cpu",
        format!("{} threads", rayon::current_num_threads()),
        cpu_s,
        cpu_s,
        (0, 0),
    )];
    let mut failures = Vec::new();
    for adapter in list_adapters() {
        let mut scorer = match GpuScorer::new(AdapterFilter::Any, Some(&adapter.name)) {
            Ok(s) => s,
            Err(e) => {
                failures.push(format!("{}: {e}", adapter.name));
                continue;
            }
        };
        let (seconds, results) = time_runs(runs, || {
            scorer.set_scene(scene, params)?;
            scorer.score(poses, noise, &|_| {})
        })?;
        let count = |differs: fn(&PoseResult, &PoseResult) -> bool| {
            results
                .iter()
                .zip(&reference)
                .filter(|(a, b)| differs(a, b))
                .count()
        };
        let mismatches = (
            count(|a, b| a.status != b.status),
            count(|a, b| a.robust.p_ok != b.robust.p_ok),
        );
        rows.push(row(
            "gpu",
            format!(
                "{} ({}, {})",
                adapter.name, adapter.backend, adapter.device_type
            ),
            seconds,
            cpu_s,
            mismatches,
        ));
    }
    Ok((rows, failures))
}
