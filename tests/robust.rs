//! Robustness to pose error (SPEC §11) on the CPU backend: no noise gives the pose itself,
//! a stable pose is always ok, a pose on a collision boundary is ok half the time, an
//! independent brute-force Monte Carlo agrees on the YCB apple, the reach cone counts, and
//! the seed decides the bytes. The GPU's agreement with these results is in the
//! conformance suite.

mod common;

use glam::{Quat, Vec3};
use graspmap::cloud::generate::{generate, Shape};
use graspmap::score::robust::{Noise, PoseNoise};
use graspmap::score::{cpu, score_cpu};
use graspmap::{Directions, Inputs, Pose, PoseResult, Sampling, Status};

use common::grid;

fn noise(t: f32, deg: f32, samples: usize, seed: u64) -> Noise {
    let n = PoseNoise {
        translation: t,
        rotation_deg: deg,
        samples,
        seed,
    };
    n.validate().unwrap();
    Noise::new(&n, None)
}

#[test]
fn no_noise_gives_every_pose_its_own_measures_exactly() {
    let (points, normals) = generate(Shape::Apple, 6000, 0.0, 0);
    let scene = common::scene(&points, &normals);
    let params = common::params(0.09, 0.001);
    // A shell close enough that collisions, empties and oks all occur.
    let mut poses = grid(Vec3::ZERO, 0.045, 256, 4);
    poses.extend(grid(Vec3::ZERO, 0.035, 256, 4));
    poses.extend(grid(Vec3::ZERO, 0.2, 16, 2));
    let results = score_cpu(
        &scene,
        &params,
        &poses,
        Some(&noise(0.0, 0.0, 9, 3)),
        &|_| {},
    );
    let nominal = score_cpu(&scene, &params, &poses, None, &|_| {});
    let mut seen = std::collections::BTreeSet::new();
    for (r, n) in results.iter().zip(&nominal) {
        seen.insert(r.status);
        let ok = r.status == Status::Ok;
        let m = r.robust;
        assert_eq!(m.p_ok, if ok { 1.0 } else { 0.0 }, "{r:?}");
        assert_eq!(m.p_fc, if ok { r.fc } else { 0.0 }, "{r:?}");
        assert_eq!(m.fca_mean, r.fca);
        assert_eq!(m.q_fs_mean, r.q_fs);
        assert_eq!(m.q_fsp_mean, r.q_fsp);
        // The pose's own columns are those of a run without noise.
        assert_eq!(
            PoseResult {
                robust: Default::default(),
                ..*r
            },
            *n
        );
    }
    assert!(
        seen.contains(&Status::Ok) && seen.contains(&Status::Collision),
        "{seen:?}"
    );
}

/// A 60 mm cube at the origin (its surface points), and a pose from above with the palm's
/// face `lift` above the top face, closing along x: the fingers clear the sides by 20 mm.
fn cube_from_above(lift: f32) -> (graspmap::score::Scene, graspmap::ScoreParams, Pose) {
    let (points, normals) = generate(Shape::Box(Vec3::splat(0.06)), 20_000, 0.0, 0);
    let top = points.iter().map(|p| p.z).fold(f32::MIN, f32::max);
    let scene = common::scene(&points, &normals);
    let params = common::params(0.1, 0.001);
    let pose = Pose::from_axes(Vec3::new(0.0, 0.0, top + lift), Vec3::X, -Vec3::Z);
    (scene, params, pose)
}

#[test]
fn a_pose_in_a_wide_stable_region_is_always_ok() {
    // Palm 15 mm above the top, fingers 20 mm clear of the sides: 2 mm and 1° of error
    // (about 1 mm at the fingertips) cannot reach a boundary.
    let (scene, params, pose) = cube_from_above(0.015);
    let r = score_cpu(
        &scene,
        &params,
        &[pose],
        Some(&noise(0.002, 1.0, 256, 0)),
        &|_| {},
    )[0];
    assert_eq!(r.status, Status::Ok);
    assert_eq!(r.robust.p_ok, 1.0, "{r:?}");
    // Force closure may fail now and then: a patch at the top edge takes in top-face normals.
    assert!(r.robust.p_fc >= 0.95, "{r:?}");
    // A degree of error tilts the contact line by about as much: FCA drops, but not far.
    assert!(
        r.robust.fca_mean > 0.75 && r.robust.fca_mean < r.fca,
        "{r:?}"
    );
}

#[test]
fn a_pose_on_a_collision_boundary_is_ok_half_the_time() {
    // The palm's face lies on the top face: every sample that moves the wrist towards the
    // cube puts the top face in the palm (a collision); every other one is ok.
    let samples = 400;
    let p_ok = |lift: f32| {
        let (scene, params, pose) = cube_from_above(lift);
        let noise = noise(0.002, 0.0, samples, 7);
        score_cpu(&scene, &params, &[pose], Some(&noise), &|_| {})[0]
            .robust
            .p_ok
    };
    let on = p_ok(0.0);
    let sigma = (0.25 / samples as f32).sqrt();
    assert!(
        (on - 0.5).abs() <= 4.0 * sigma,
        "p_ok {on} is not 0.5 within 4σ = {}",
        4.0 * sigma
    );
    // It is not just any pose: 12 mm (6σ) higher, it is safe.
    assert_eq!(p_ok(0.012), 1.0);
}

/// An independent xorshift64* generator with Box–Muller normals, for the brute force.
struct Xorshift(u64);

impl Xorshift {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (1.0 - self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[test]
fn an_independent_monte_carlo_agrees_on_the_ycb_apple() {
    let Some(path) = common::ycb("013_apple.ply") else {
        return;
    };
    let mut inputs = Inputs::new(&path);
    inputs.load.sample = Some(20_000);
    let (t, deg, samples) = (0.005f32, 3.0f32, 64usize);
    inputs.pose_noise = Some(PoseNoise {
        translation: t,
        rotation_deg: deg,
        samples,
        seed: 11,
    });
    let prepared = graspmap::prepare(&inputs).unwrap();
    let all = grid(prepared.params.com, prepared.default_radius(), 512, 8);
    // 30 poses spread over the sphere and the rolls.
    let poses: Vec<Pose> = (0..30).map(|i| all[i * 136 + i % 8]).collect();
    let got = score_cpu(
        &prepared.scene,
        &prepared.params,
        &poses,
        prepared.noise.as_ref(),
        &|_| {},
    );
    // The brute force: its own generator and seed, 4× the samples, plain loops.
    let brute = samples * 4;
    let mut rng = Xorshift(0x9E37_79B9_7F4A_7C15);
    let mut uncertain = 0;
    for (pose, g) in poses.iter().zip(&got) {
        let (mut ok, mut q_fs, mut q_fs2) = (0usize, 0.0f64, 0.0f64);
        for _ in 0..brute {
            let mut n = || rng.normal() as f32;
            let shift = Vec3::new(n(), n(), n()) * t;
            let turn = Vec3::new(n(), n(), n()) * deg.to_radians();
            let sample = Pose {
                origin: pose.origin + shift,
                rotation: Quat::from_scaled_axis(turn) * pose.rotation,
            };
            let r = cpu::score_pose(&prepared.scene, &prepared.params, &sample.frame());
            if r.status == Status::Ok {
                ok += 1;
                q_fs += r.q_fs as f64;
                q_fs2 += (r.q_fs as f64).powi(2);
            }
        }
        let p = ok as f64 / brute as f64;
        let pooled =
            (p * brute as f64 + g.robust.p_ok as f64 * samples as f64) / (brute + samples) as f64;
        let sigma_p = (pooled * (1.0 - pooled) * (1.0 / samples as f64 + 1.0 / brute as f64))
            .sqrt()
            .max(1e-9);
        assert!(
            (g.robust.p_ok as f64 - p).abs() <= 4.0 * sigma_p,
            "p_ok {} against the brute force's {p} (4σ = {})",
            g.robust.p_ok,
            4.0 * sigma_p
        );
        let mean = q_fs / brute as f64;
        let var = (q_fs2 / brute as f64 - mean * mean).max(0.0);
        let sigma_q = (var * (1.0 / samples as f64 + 1.0 / brute as f64))
            .sqrt()
            .max(1e-6);
        assert!(
            (g.robust.q_fs_mean as f64 - mean).abs() <= 4.0 * sigma_q,
            "q_fs_mean {} against the brute force's {mean} (4σ = {})",
            g.robust.q_fs_mean,
            4.0 * sigma_q
        );
        if p > 0.0 && p < 1.0 {
            uncertain += 1;
        }
    }
    // The comparison means something only if some poses are neither sure nor hopeless.
    assert!(uncertain >= 5, "{uncertain} of 30 poses have 0 < p_ok < 1");
}

#[test]
fn a_sample_outside_the_reach_cone_is_not_ok() {
    let (points, normals) = generate(Shape::Apple, 6000, 0.0, 0);
    let scene = common::scene(&points, &normals);
    let params = common::params(0.09, 0.001);
    let cone = graspmap::map::pipeline::ReachCone::parse("0,0,1,60").unwrap();
    // Poses whose wrists lie near the cone's rim: large noise moves many samples out.
    let poses: Vec<Pose> = grid(Vec3::ZERO, 0.06, 256, 4)
        .into_iter()
        .filter(|p| {
            let angle = p.origin.normalize().dot(Vec3::Z).acos().to_degrees();
            (50.0..60.0).contains(&angle)
        })
        .collect();
    assert!(poses.len() > 10);
    let free = noise(0.01, 5.0, 64, 5);
    let coned = Noise {
        reach_cone: Some(cone),
        ..free.clone()
    };
    let without = score_cpu(&scene, &params, &poses, Some(&free), &|_| {});
    let with = score_cpu(&scene, &params, &poses, Some(&coned), &|_| {});
    let mut fewer = 0;
    for ((pose, a), b) in poses.iter().zip(&without).zip(&with) {
        // The brute force: a sample counts when it is inside the cone and ok.
        let expected = coned
            .perturbations
            .iter()
            .map(|p| p.apply(pose))
            .filter(|s| {
                cone.contains(Vec3::ZERO, s.origin)
                    && cpu::score_pose(&scene, &params, &s.frame()).status == Status::Ok
            })
            .count();
        assert_eq!(b.robust.p_ok, expected as f32 / 64.0);
        assert!(b.robust.p_ok <= a.robust.p_ok);
        fewer += (b.robust.p_ok < a.robust.p_ok) as usize;
    }
    assert!(fewer > poses.len() / 4, "{fewer} of {}", poses.len());
}

#[test]
fn the_seed_decides_the_bytes() {
    let dir = common::tempdir();
    let cloud = dir.path().join("apple.ply");
    graspmap::cloud::generate::write_generated(&cloud, Shape::Apple, 4000).unwrap();
    let csv = |seed: u64| {
        let mut inputs = Inputs::new(&cloud);
        inputs.backend = graspmap::Backend::Cpu;
        inputs.pose_noise = Some(PoseNoise {
            seed,
            ..PoseNoise::new(0.004, 2.0)
        });
        let prepared = graspmap::prepare(&inputs).unwrap();
        let sampling = Sampling {
            directions: Directions::Fibonacci(128),
            radii: vec![prepared.default_radius()],
            rolls: 4,
        };
        prepared.map(&sampling, &|_| {}).unwrap().to_csv()
    };
    let (a, b, c) = (csv(0), csv(0), csv(1));
    assert_eq!(a, b, "the same seed gives the same bytes");
    assert_ne!(a, c, "another seed gives other samples");
    // Only the robust columns differ between seeds.
    let strip = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| l.split(',').take(43).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(strip(&a), strip(&c));
    // And the perturbations themselves are those of the seed.
    let p0 = PoseNoise::new(0.004, 2.0).perturbations();
    let p1 = PoseNoise {
        seed: 1,
        ..PoseNoise::new(0.004, 2.0)
    }
    .perturbations();
    assert_eq!(p0.len(), 32);
    assert!(p0.iter().zip(&p1).all(|(x, y)| x != y));
}

#[test]
fn perturbations_have_the_asked_spread() {
    // σ of each translation component and of each rotation-vector component, from 4096
    // samples: within 5 % (the standard error of a σ estimate is σ/√(2n) ≈ 1.1 %).
    let n = PoseNoise {
        samples: 4096,
        ..PoseNoise::new(0.005, 3.0)
    };
    let p = n.perturbations();
    let sd =
        |v: Vec<f32>| (v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    for axis in 0..3 {
        let t = sd(p.iter().map(|s| s.translation[axis]).collect());
        let r = sd(p
            .iter()
            .map(|s| s.rotation.to_scaled_axis()[axis])
            .collect());
        assert!((t / 0.005 - 1.0).abs() < 0.05, "translation σ {t}");
        assert!((r / 3f64.to_radians() - 1.0).abs() < 0.05, "rotation σ {r}");
    }
}
