//! The speed targets: the default map (4096 directions × 16 rolls) of the YCB apple
//! sampled to 20 000 points, scored on the CPU backend and on every wgpu adapter, and a
//! map with pose noise (1024 directions × 8 rolls × 32 samples).

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use graspmap::gpu::AdapterFilter;
use graspmap::score::gpu::GpuScorer;
use graspmap::{Directions, Inputs, Sampling};

fn apple_map(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ycb/013_apple.ply");
    if !path.exists() {
        eprintln!(
            "SKIP: {} not found; the benchmark needs the YCB apple",
            path.display()
        );
        return;
    }
    let mut inputs = Inputs::new(&path);
    inputs.load.sample = Some(20_000);
    inputs.backend = graspmap::Backend::Cpu;
    let prepared = graspmap::prepare(&inputs).expect("the apple loads");
    let sampling = Sampling {
        directions: Directions::Fibonacci(4096),
        radii: vec![prepared.default_radius()],
        rolls: 16,
    };
    let mut group = c.benchmark_group("score");
    group.sample_size(10);
    group.bench_function("ycb_apple_20k_points_65536_poses_cpu", |b| {
        b.iter(|| prepared.map(&sampling, &|_| {}).expect("scores"));
    });
    // The same map with one camera 0.6 m away (SPEC §10): the issue-8 target is within 1.5×.
    let mut single = inputs.clone();
    single.cameras = vec![graspmap::map::pipeline::CameraSource::At(
        prepared.cloud.com + glam::Vec3::new(0.6, 0.0, 0.1),
    )];
    let single = graspmap::prepare(&single).expect("the apple loads");
    group.bench_function("ycb_apple_20k_points_65536_poses_cpu_one_camera", |b| {
        b.iter(|| single.map(&sampling, &|_| {}).expect("scores"));
    });
    // Robustness to pose error (SPEC §11): 1024 directions × 8 rolls × 32 noise samples of
    // 5 mm and 3°, the issue-9 target being at least 30 000 pose-samples/s on the CPU.
    let mut noisy = inputs.clone();
    noisy.pose_noise = Some(graspmap::score::PoseNoise::new(0.005, 3.0));
    let noisy = graspmap::prepare(&noisy).expect("the apple loads");
    let robust_grid = Sampling {
        directions: Directions::Fibonacci(1024),
        radii: vec![prepared.default_radius()],
        rolls: 8,
    };
    group.bench_function(
        "ycb_apple_20k_points_8192_poses_32_noise_samples_cpu",
        |b| {
            b.iter(|| noisy.map(&robust_grid, &|_| {}).expect("scores"));
        },
    );
    // Real grippers (SPEC §14, issue 20): the Franka Hand preset (1 palm and 4 finger boxes)
    // beside jaw-100 on the same two shells, the default one (where the Franka's wide palm
    // collides often) and one 2.5 cm further out (mostly ok or empty); the target is the
    // Franka within 1.3× of jaw-100.
    let shells = Sampling {
        directions: Directions::Fibonacci(4096),
        radii: vec![prepared.default_radius(), prepared.default_radius() + 0.025],
        rolls: 8,
    };
    for name in ["jaw-100", "franka-hand"] {
        let mut g = inputs.clone();
        g.gripper = graspmap::Gripper::resolve(name).expect("a preset");
        let g = graspmap::prepare(&g).expect("the apple loads");
        group.bench_function(
            format!("ycb_apple_20k_points_2x32768_poses_cpu_{name}"),
            |b| {
                b.iter(|| g.map(&shells, &|_| {}).expect("scores"));
            },
        );
    }
    let poses = sampling
        .poses(prepared.params.com, prepared.params.peduncle)
        .poses;
    let robust_poses = robust_grid
        .poses(prepared.params.com, prepared.params.peduncle)
        .poses;
    for adapter in graspmap::gpu::list_adapters() {
        let Ok(mut scorer) = GpuScorer::new(AdapterFilter::Any, Some(&adapter.name)) else {
            continue;
        };
        let short = adapter.name.split_whitespace().next().unwrap_or("adapter");
        group.bench_function(
            format!("ycb_apple_20k_points_65536_poses_gpu_{short}"),
            |b| {
                b.iter(|| {
                    scorer
                        .set_scene(&prepared.scene, &prepared.params)
                        .expect("uploads");
                    scorer.score(&poses, None, &|_| {}).expect("scores")
                });
            },
        );
        group.bench_function(
            format!("ycb_apple_20k_points_8192_poses_32_noise_samples_gpu_{short}"),
            |b| {
                b.iter(|| {
                    scorer
                        .set_scene(&prepared.scene, &prepared.params)
                        .expect("uploads");
                    scorer
                        .score(&robust_poses, noisy.noise.as_ref(), &|_| {})
                        .expect("scores")
                });
            },
        );
    }
    group.finish();
}

criterion_group!(benches, apple_map);
criterion_main!(benches);
