//! The picture target: a 1024 × 768 picture of a 65 536-pose map (the YCB apple's default
//! map, or the generated apple's) drawn on every wgpu adapter and by the CPU ray caster.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use graspmap::render::{self, Aggregate, MapScene, RenderOptions};
use graspmap::{Backend, Directions, Inputs, Sampling};

fn picture(c: &mut Criterion) {
    let ycb = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ycb/013_apple.ply");
    let dir = std::env::temp_dir().join("graspmap-render-bench");
    std::fs::create_dir_all(&dir).expect("temp folder");
    let path = if ycb.exists() {
        ycb
    } else {
        let p = dir.join("apple.ply");
        let (points, normals) = graspmap::cloud::generate::generate(
            graspmap::cloud::generate::Shape::Apple,
            20_000,
            0.0,
            0,
        );
        std::fs::write(
            &p,
            graspmap::cloud::encode(
                &points,
                Some(&normals),
                graspmap::cloud::CloudFormat::Ply(graspmap::cloud::Encoding::BinaryLe),
            ),
        )
        .expect("writes");
        p
    };
    let mut inputs = Inputs::new(&path);
    inputs.backend = Backend::Cpu;
    let prepared = graspmap::prepare(&inputs).expect("loads");
    let sampling = Sampling {
        directions: Directions::Fibonacci(4096),
        radii: vec![prepared.default_radius()],
        rolls: 16,
    };
    let map = prepared.map(&sampling, &|_| {}).expect("scores");
    let cloud = &prepared.cloud;
    let scene = MapScene::from_map(
        &map,
        &cloud.points,
        &cloud.normals,
        "q_fs",
        Aggregate::Max,
        0,
    )
    .expect("scene");
    let options = RenderOptions {
        cut: true,
        title: "bench".into(),
        ..Default::default()
    };
    let mut group = c.benchmark_group("render");
    group.sample_size(10);
    group.bench_function("apple_65536_poses_1024x768_cpu", |b| {
        b.iter(|| render::render(&scene, &options, Backend::Cpu, None).expect("draws"));
    });
    for adapter in graspmap::gpu::list_adapters() {
        let name = format!(
            "apple_65536_poses_1024x768_gpu_{}",
            adapter.name.split_whitespace().next().unwrap_or("adapter")
        );
        group.bench_function(name, |b| {
            b.iter(|| {
                render::render(&scene, &options, Backend::Gpu, Some(&adapter.name)).expect("draws")
            });
        });
    }
    group.finish();
}

criterion_group!(benches, picture);
criterion_main!(benches);
