//! Online planning with a persistent GPU scorer: ten freshly "scanned" clouds scored in a
//! loop with one device, one set of pipelines and one set of pose buffers.
//!
//! `cargo run --release --example online` (falls back to the CPU scorer without an adapter).

use std::time::Instant;

use graspmap::cloud::generate::{generate, Shape};
use graspmap::gpu::AdapterFilter;
use graspmap::score::{gpu::GpuScorer, score_cpu, Scene};
use graspmap::{Directions, Gripper, Sampling, ScoreParams};

fn main() -> graspmap::Result<()> {
    let mut scorer = match GpuScorer::new(AdapterFilter::Any, None) {
        Ok(s) => Some(s),
        Err(e) => {
            eprintln!("no GPU ({e}); scoring on the CPU");
            None
        }
    };
    if let Some(s) = &scorer {
        println!(
            "adapter: {} ({}, {})",
            s.adapter().name,
            s.adapter().backend,
            s.adapter().device_type
        );
    }
    let sampling = Sampling {
        directions: Directions::Fibonacci(1024),
        radii: vec![0.045],
        rolls: 8,
    };
    for k in 0..10u64 {
        // A new noisy scan of the apple each time, as a sensor would deliver it.
        let (points, normals) = generate(Shape::Apple, 10_000, 0.0005, k);
        let params = ScoreParams {
            gripper: Gripper::default(),
            mu: 0.5,
            contact_depth: 0.001,
            com: glam::Vec3::ZERO,
            largest_feature: 0.08,
            peduncle: glam::Vec3::Z,
            hold: Default::default(),
        };
        let poses = sampling.poses(params.com, params.peduncle).poses;
        let start = Instant::now();
        let scene = Scene::new(&points, &normals, &[]);
        let results = match scorer.as_mut() {
            Some(s) => {
                s.set_scene(&scene, &params)?;
                s.score(&poses, None, &|_| {})?
            }
            None => score_cpu(&scene, &params, &poses, None, &|_| {}),
        };
        let best = results
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.q_fs.total_cmp(&b.1.q_fs))
            .expect("poses");
        println!(
            "cloud {k}: {} poses in {:.1} ms, best Q_FS {:.3} at pose {}",
            poses.len(),
            start.elapsed().as_secs_f64() * 1e3,
            best.1.q_fs,
            best.0
        );
    }
    Ok(())
}
