//! `graspmap bench`: the same poses scored on every available engine, timed alike.

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::gpu::{list_adapters, AdapterFilter};
use crate::map::{map_measures, WorkInfo};
use crate::poses::Pose;
use crate::score::gpu::GpuScorer;
use crate::score::{score_cpu, Noise, PoseResult, Scene, ScoreParams, Work};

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
    /// Pose-point pairs per second at the median (evaluations × points: the pairs a
    /// scorer without culling would examine).
    pub pairs_per_s: f64,
    /// What one run took (`map.json`'s `work`).
    pub work: WorkInfo,
    /// Pairs the run examined per second at the median.
    pub examined_pairs_per_s: f64,
    /// This engine's median time over the CPU's.
    pub time_vs_cpu: f64,
    /// Poses whose status differs from the CPU's (boundary cases; should be rare).
    pub status_mismatches: usize,
    /// Poses whose `p_ok` differs from the CPU's (samples on a boundary; should be rare).
    pub p_ok_mismatches: usize,
    /// The largest difference from the CPU's value of any `map.json` measure (absolute, or
    /// relative above 1), over the poses of the same status (0 for the CPU's own row).
    pub max_measure_difference: f64,
}

/// The largest difference of any [`map_measures`] value between two result lists, over poses
/// of the same status: absolute up to 1, relative above (so that `mu_min`'s large tangents
/// compare by their digits).
pub fn max_measure_difference(a: &[PoseResult], b: &[PoseResult]) -> f64 {
    a.iter()
        .zip(b)
        .filter(|(x, y)| x.status == y.status)
        .flat_map(|(x, y)| {
            map_measures().map(move |(_, read)| {
                let (u, v) = (read(x) as f64, read(y) as f64);
                (u - v).abs() / u.abs().max(v.abs()).max(1.0)
            })
        })
        .fold(0.0, f64::max)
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
    let row = |backend: &str,
               adapter: String,
               seconds: f64,
               cpu: f64,
               mismatches: (usize, usize, f64),
               results: &[PoseResult]| {
        let work = WorkInfo::new(&Work::total(results), points);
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
            work,
            examined_pairs_per_s: work.pairs_examined as f64 / seconds,
            time_vs_cpu: seconds / cpu,
            status_mismatches: mismatches.0,
            p_ok_mismatches: mismatches.1,
            max_measure_difference: mismatches.2,
        }
    };
    let (cpu_s, reference) =
        time_runs(runs, || Ok(score_cpu(scene, params, poses, noise, &|_| {})))?;
    let mut rows = vec![row(
        "cpu",
        format!("{} threads", rayon::current_num_threads()),
        cpu_s,
        cpu_s,
        (0, 0, 0.0),
        &reference,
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
            max_measure_difference(&results, &reference),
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
            &results,
        ));
    }
    Ok((rows, failures))
}

/// One point of a soak run: after `call` calls, the process's resident memory.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SoakMark {
    /// Calls done.
    pub call: usize,
    /// Points of that call's cloud.
    pub points: usize,
    /// Poses of that call.
    pub poses: usize,
    /// Resident set size (KiB; 0 where /proc/self/statm does not exist).
    pub resident_kib: u64,
    /// Seconds since the first call.
    pub seconds: f64,
}

/// Resident set size in KiB, from /proc/self/statm (0 elsewhere).
pub fn resident_kib() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * 4)
}

/// One persistent [`GpuScorer`] over `calls` calls, each a new cloud (five sizes from 500
/// to 20 000 points, in turn) and a new pose set (32 to 2 044 poses): a mark after the
/// first call, every `every` calls and after the last, passed to `mark` as it is taken.
pub fn soak(calls: usize, every: usize, mark: &mut dyn FnMut(&SoakMark)) -> Result<Vec<SoakMark>> {
    use crate::cloud::generate::{generate, Shape};
    use crate::poses::{Directions, Sampling};
    let mut scorer = GpuScorer::new(AdapterFilter::Any, None)?;
    let clouds: Vec<_> = [500, 2000, 5000, 12_000, 20_000]
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            generate(
                [Shape::Apple, Shape::Cube, Shape::Sphere(0.03)][k % 3],
                n,
                0.0,
                0,
            )
        })
        .collect();
    let params = ScoreParams {
        gripper: crate::Gripper::default(),
        mu: 0.5,
        contact_depth: 0.001,
        com: glam::Vec3::ZERO,
        largest_feature: 0.08,
        peduncle: glam::Vec3::Z,
        hold: Default::default(),
    };
    let start = Instant::now();
    let mut marks = Vec::new();
    for call in 1..=calls {
        let (points, normals) = &clouds[call * 7 % clouds.len()];
        let poses = Sampling {
            directions: Directions::Fibonacci(32 + call * 104_729 % 480),
            radii: vec![0.045],
            rolls: 1 + call % 4,
        }
        .poses(glam::Vec3::ZERO, glam::Vec3::Z)
        .poses;
        scorer.set_scene(&Scene::new(points, normals, &[]), &params)?;
        let results = scorer.score(&poses, None, &|_| {})?;
        debug_assert_eq!(results.len(), poses.len());
        if call == 1 || call % every.max(1) == 0 || call == calls {
            let m = SoakMark {
                call,
                points: points.len(),
                poses: poses.len(),
                resident_kib: resident_kib(),
                seconds: start.elapsed().as_secs_f64(),
            };
            mark(&m);
            marks.push(m);
        }
    }
    Ok(marks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::score::Status;

    #[test]
    fn measure_differences_are_absolute_up_to_one_and_relative_above() {
        let ok = PoseResult {
            status: Status::Ok,
            q_fs: 0.5,
            mu_min: 1000.0,
            ..PoseResult::default()
        };
        let q_fs = PoseResult { q_fs: 0.25, ..ok };
        let mu = PoseResult {
            mu_min: 1001.0,
            ..ok
        };
        let collision = PoseResult {
            status: Status::Collision,
            q_fs: 0.0,
            width: 9.0,
            ..ok
        };
        assert_eq!(max_measure_difference(&[ok], &[ok]), 0.0);
        assert_eq!(max_measure_difference(&[ok], &[q_fs]), 0.25);
        assert_eq!(max_measure_difference(&[mu], &[ok]), 1.0 / 1001.0);
        // Poses of different statuses are the mismatch count's business, not this one's.
        assert_eq!(max_measure_difference(&[ok, ok], &[collision, q_fs]), 0.25);
    }
}
