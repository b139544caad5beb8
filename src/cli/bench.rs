//! `graspmap bench`: one map scored on every available backend, as a table or JSON.

use std::path::PathBuf;

use clap::Args;
use graspmap::cloud::generate::{write_generated, Shape};
use graspmap::{Directions, Inputs, Sampling};

/// Arguments of `graspmap bench`.
#[derive(Debug, Args)]
pub(crate) struct BenchArgs {
    /// The object [default: the YCB apple at ../shared/data/ycb/013_apple.ply when present, else the generated apple].
    pub cloud: Option<PathBuf>,
    /// Surface points sampled from a mesh input.
    #[arg(long, default_value_t = 20000, value_name = "N")]
    pub sample: usize,
    /// Directions on the Fibonacci sphere.
    #[arg(long, default_value_t = 4096, value_name = "K")]
    pub directions: usize,
    /// Rolls per direction.
    #[arg(long, default_value_t = 16, value_name = "M")]
    pub rolls: usize,
    /// Also score this pose error per pose, σ of the wrist translation in metres and of its rotation in degrees (SPEC §11).
    #[arg(long, value_name = "T,DEG", value_parser = graspmap::score::PoseNoise::parse, allow_hyphen_values = true)]
    pub pose_noise: Option<(f32, f32)>,
    /// Noise samples per pose, with --pose-noise.
    #[arg(long, default_value_t = graspmap::score::robust::DEFAULT_NOISE_SAMPLES, value_name = "S")]
    pub noise_samples: usize,
    /// Seed of the noise samples.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Timed runs per backend, after one warm-up (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub runs: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Runs `graspmap bench`.
pub(super) fn run(args: BenchArgs) -> anyhow::Result<()> {
    let default_apple = PathBuf::from("../shared/data/ycb/013_apple.ply");
    let generated = std::env::temp_dir().join(format!("graspmap-bench-apple-{}.ply", args.sample));
    let (name, path, is_mesh) = match args
        .cloud
        .clone()
        .or_else(|| default_apple.exists().then_some(default_apple))
    {
        Some(p) => {
            let is_mesh = !graspmap::cloud::read_raw(&p)?.faces.is_empty();
            (p.display().to_string(), p, is_mesh)
        }
        None => {
            write_generated(&generated, Shape::Apple, args.sample)?;
            ("generated apple".to_string(), generated, false)
        }
    };
    let mut inputs = Inputs::new(&path);
    if is_mesh {
        inputs.load.sample = Some(args.sample);
    }
    let prepared = graspmap::prepare(&inputs)?;
    let (scene, params, radius) = (&prepared.scene, &prepared.params, prepared.default_radius());
    let sampling = Sampling {
        directions: Directions::Fibonacci(args.directions),
        radii: vec![radius],
        rolls: args.rolls,
    };
    sampling.validate()?;
    let poses = sampling.poses(params.com, params.peduncle).poses;
    let noise = match args.pose_noise {
        Some((t, deg)) => {
            let n = graspmap::score::PoseNoise {
                translation: t,
                rotation_deg: deg,
                samples: args.noise_samples,
                seed: args.seed,
            };
            n.validate()?;
            Some(graspmap::score::Noise::new(&n, None))
        }
        None => None,
    };
    let (rows, failures) =
        graspmap::workflows::bench::bench(scene, params, &poses, noise.as_ref(), args.runs)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({"cloud": name, "runs": args.runs, "rows": rows, "failed_adapters": failures})
            )?
        );
        return Ok(());
    }
    let samples = noise.as_ref().map_or(String::new(), |n| {
        format!(" (and {} noise samples each)", n.samples())
    });
    println!(
        "{name}: {} poses{samples} × {} points, median of {} runs after a warm-up",
        poses.len(),
        scene.total_points(),
        args.runs
    );
    println!(
        "{:<7} {:<48} {:>7} {:>7} {:>9} {:>11} {:>13} {:>10} {:>9} {:>12} {:>8} {:>10} {:>9}",
        "backend",
        "adapter",
        "poses",
        "points",
        "seconds",
        "poses/s",
        "samples/s",
        "pairs/s",
        "examined",
        "nodes/eval",
        "vs cpu",
        "mismatch",
        "max Δ"
    );
    for r in &rows {
        println!(
            "{:<7} {:<48} {:>7} {:>7} {:>9.3} {:>11.0} {:>13.0} {:>10.3e} {:>8.1}% {:>12.1} {:>7.2}× {:>10} {:>9.1e}",
            r.backend,
            r.adapter,
            r.poses,
            r.points,
            r.seconds,
            r.poses_per_s,
            r.pose_samples_per_s,
            r.pairs_per_s,
            100.0 * r.work.examined_fraction(),
            r.work.blocks_tested as f64 / r.work.evaluations.max(1) as f64,
            r.time_vs_cpu,
            r.status_mismatches + r.p_ok_mismatches,
            r.max_measure_difference
        );
    }
    for f in failures {
        eprintln!("warning: adapter not benchmarked: {f}");
    }
    Ok(())
}
