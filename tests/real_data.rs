//! Real YCB scans and the generated objects: plausible maps and the cube's symmetry.

mod common;

use glam::Vec3;
use graspmap::cloud::generate::{generate, Shape};
use graspmap::cloud::{encode, CloudFormat, Encoding};
use graspmap::{Directions, Inputs, PoseResult, Sampling, Status};

fn check_plausible(name: &str, results: &[PoseResult]) {
    let ok = results.iter().filter(|r| r.status == Status::Ok).count();
    assert!(
        ok * 2 > results.len(),
        "{name}: only {ok} of {} poses are ok",
        results.len()
    );
    for r in results {
        for (m, v) in [
            ("fca", r.fca),
            ("sdw", r.sdw),
            ("sdl", r.sdl),
            ("pao", r.pao),
            ("q_fs", r.q_fs),
            ("q_fsp", r.q_fsp),
            ("fc", r.fc),
        ] {
            assert!((0.0..=1.0).contains(&v), "{name}: {m} = {v}");
        }
        for v in [r.sd, r.width, r.theta1, r.theta2, r.mu_min] {
            assert!(v.is_finite() && v >= 0.0, "{name}: {r:?}");
        }
    }
    let mean_fca = results.iter().map(|r| r.fca).sum::<f32>() / ok as f32;
    assert!(mean_fca > 0.05, "{name}: mean FCA {mean_fca}");
}

#[test]
fn ycb_apple_and_cube_default_maps_are_plausible() {
    for name in ["013_apple.ply", "077_rubiks_cube.ply"] {
        let Some(path) = common::ycb(name) else {
            return;
        };
        let prepared = graspmap::prepare(&Inputs::new(&path)).unwrap();
        assert_eq!(prepared.cloud.points.len(), 8194);
        let sampling = Sampling {
            directions: Directions::Fibonacci(4096),
            radii: vec![prepared.default_radius()],
            rolls: 16,
        };
        let map = prepared.map(&sampling, &|_| {}).unwrap();
        assert_eq!(map.results.len(), 65536);
        check_plausible(name, &map.results);
        let csv = map.to_csv();
        assert!(
            !csv.contains("NaN") && !csv.contains("inf"),
            "{name}: NaN or inf in map.csv"
        );
    }
}

#[test]
fn ycb_apple_sampled_has_its_volume_centroid_below_the_vertex_centroid() {
    let Some(path) = common::ycb("013_apple.ply") else {
        return;
    };
    let mut inputs = Inputs::new(&path);
    inputs.load.sample = Some(20_000);
    let prepared = graspmap::prepare(&inputs).unwrap();
    let c = &prepared.cloud;
    assert_eq!(c.points.len(), 20_000);
    assert_eq!(c.com_source, graspmap::cloud::ComSource::MeshVolume);
    let raw = graspmap::cloud::read_raw(&path).unwrap();
    let vertex_mean = raw.positions.iter().copied().sum::<Vec3>() / raw.positions.len() as f32;
    // SPEC §1: the apple's vertex centroid sits 7.6 mm above its volume centroid.
    assert!(
        ((vertex_mean.z - c.com.z) - 0.0076).abs() < 0.0005,
        "{} vs {}",
        vertex_mean.z,
        c.com.z
    );
}

#[test]
fn generated_cube_scores_alike_under_quarter_turns_about_z() {
    let (points, normals) = generate(Shape::Cube, 12_000, 0.0, 0);
    let dir = common::tempdir();
    let path = dir.path().join("cube.ply");
    std::fs::write(
        &path,
        encode(
            &points,
            Some(&normals),
            CloudFormat::Ply(Encoding::BinaryLe),
        ),
    )
    .unwrap();
    let prepared = graspmap::prepare(&Inputs::new(&path)).unwrap();
    let (nlat, nlon, rolls) = (12, 24, 4);
    let sampling = Sampling {
        directions: Directions::LatLong { nlat, nlon },
        radii: vec![prepared.default_radius()],
        rolls,
    };
    let map = prepared.map(&sampling, &|_| {}).unwrap();
    check_plausible("generated cube", &map.results);
    let mut worst = 0.0f32;
    for i in 0..nlat {
        for j in 0..nlon {
            for m in 0..rolls {
                let a = &map.results[(i * nlon + j) * rolls + m];
                let b = &map.results[(i * nlon + (j + nlon / 4) % nlon) * rolls + m];
                assert_eq!(a.status, b.status, "lat {i} lon {j} roll {m}");
                worst = worst.max((a.fca - b.fca).abs());
            }
        }
    }
    assert!(
        worst < 0.05,
        "largest FCA difference under a 90° turn: {worst}"
    );
}
